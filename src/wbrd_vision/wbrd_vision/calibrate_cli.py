"""wbrd_calibrate: camera, plane, zero-offset and white-balance calibration, no ROS (the
maths is :mod:`wbrd_vision.calibration`).

wbrd_calibrate intrinsics --images DIR|--camera DEV [--frames N] --pattern 9x6 --square 0.025 [--out F]
wbrd_calibrate homography --image-points "u,v;u,v;u,v;u,v" --plane-points "x,z;x,z;x,z;x,z" [--out F]
wbrd_calibrate zero --source PATH|DEV [--frames N] [--out F]
wbrd_calibrate white --source PATH|DEV [--frames N] [--out F]
    white: R, G, B gains that make the reference frames' floor grey (the per-channel median of
    each frame, median over the frames), written as calibration.white_balance.
    Write calibration.* into F (default config/vision_calibration.yaml), a ROS params file
    the node reads with ``-p calibration_file:=F``; existing entries are kept.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any, List, Optional

import numpy as np

from wbrd_common.config import config_dir

from . import calibration as cal
from .angles_cli import format_degrees
from .params import load_vision_config
from .pipeline import MarkerPipeline
from .sources import SourceError, open_path


# ---------------------------------------------------------------------- calibrate
def _points(text: str) -> np.ndarray:
    try:
        pts = [[float(v) for v in p.split(",")] for p in text.strip().split(";") if p.strip()]
        arr = np.asarray(pts, float)
    except ValueError:
        arr = np.zeros((0,))
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"points must look like 'a,b;c,d;...', got {text!r}")
    return arr


def _frames(path: str, n: int):
    src = open_path(path)
    out: List[Any] = []
    while not n or len(out) < n:
        fr = src.read()
        if fr is None:
            break
        out.append(fr[0])
    src.close()
    return out


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(
        prog="wbrd_calibrate", description="Camera / plane / zero-offset calibration."
    )
    sub = ap.add_subparsers(dest="cmd", required=True)
    default_out = str(config_dir() / "vision_calibration.yaml")
    pi = sub.add_parser("intrinsics", help="cv2.calibrateCamera from checkerboard views")
    g = pi.add_mutually_exclusive_group(required=True)
    g.add_argument("--images", help="folder of checkerboard images")
    g.add_argument("--camera", help="live camera (/dev/videoN)")
    pi.add_argument("--frames", type=int, default=20)
    pi.add_argument("--pattern", default="9x6", help="inner corners, cols x rows")
    pi.add_argument("--square", type=float, default=0.025, help="square size, m")
    ph = sub.add_parser("homography", help="image -> robot plane from >= 4 reference points")
    ph.add_argument("--image-points", required=True, help="'u,v;u,v;u,v;u,v' (px)")
    ph.add_argument("--plane-points", required=True, help="'x,z;x,z;x,z;x,z' (m, x forward, z up)")
    pz = sub.add_parser("zero", help="per-joint offsets with the robot held at its zero pose")
    pz.add_argument("--source", required=True, help="folder, video, image or /dev/videoN")
    pz.add_argument("--frames", type=int, default=40)
    pw = sub.add_parser("white", help="white-balance gains from frames of the (mostly empty) floor")
    pw.add_argument("--source", required=True, help="folder, video, image or /dev/videoN")
    pw.add_argument("--frames", type=int, default=10)
    for p in (pi, ph, pz, pw):
        p.add_argument("--out", default=default_out)
    a = ap.parse_args(argv)
    out = Path(a.out)
    try:
        if a.cmd == "intrinsics":
            cols, rows = (int(x) for x in a.pattern.lower().split("x"))
            imgs = _frames(a.images or a.camera, 0 if a.images else a.frames)
            r = cal.calibrate_intrinsics(imgs, (cols, rows), a.square)
            cal.write_calibration(out, {"camera_matrix": r["camera_matrix"], "dist_coeffs": r["dist_coeffs"]})
            print(f"intrinsics from {r['views']} views, rms {r['rms']:.3f} px, size {r['image_size']}")
            print(f"K = {np.array2string(r['camera_matrix'], precision=2)}")
        elif a.cmd == "homography":
            calib = cal.read_calibration(out) if out.is_file() else None
            h = cal.plane_homography(_points(a.image_points), _points(a.plane_points), calib)
            cal.write_calibration(out, {"homography": h})
            print(f"homography = {np.array2string(h, precision=5)}")
        elif a.cmd == "white":
            gains = cal.white_balance_gains(list(_frames(a.source, a.frames)))
            cal.write_calibration(out, {"white_balance": gains})
            print(f"white balance gains (R, G, B): {' '.join(f'{g:.4f}' for g in gains)}")
        else:
            extra = [str(out)] if out.is_file() else []
            cfg = load_vision_config(
                extra_files=extra, overrides={"calibration": {"zero_offsets_deg": [0.0] * 5}}
            )
            pipe = MarkerPipeline(cfg)
            samples = [pipe.process(im).angles for im in _frames(a.source, a.frames)]
            off = cal.zero_offsets(samples)
            cal.write_calibration(out, {"zero_offsets_deg": np.degrees(off)})
            print(f"zero offsets (deg) from {len(samples)} frames: {format_degrees(off)}")
    except (ValueError, SourceError) as exc:
        print(f"wbrd_calibrate: {exc}", file=sys.stderr)
        return 2
    print(f"written: {out}  (node: -p calibration_file:={out})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
