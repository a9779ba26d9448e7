"""Command-line tools (no ROS): ``wbrd_angles`` and ``wbrd_calibrate``.

wbrd_angles PATH [--literal] [--no-tracking] [--overlay-dir DIR] [--masks-dir DIR]
            [--params FILE ...] [--max-frames N] [--json]
    Runs the pipeline on an image, a folder of images, a video file or a camera
    (/dev/videoN) and prints the angles per frame (deg; "nan" = not trusted), the search kind (full frame or tracking),
    and the rejected blobs with their reasons, for tuning config/vision.yaml.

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
import json
import sys
from collections import Counter
from pathlib import Path
from typing import Any, List, Optional

import cv2
import numpy as np

from wbrd_common.config import config_dir

from . import calibration as cal
from .literal import literal_angles
from .params import VisionConfig, load_vision_config
from .pipeline import MarkerPipeline
from .sources import SourceError, open_path


def _fmt(a) -> str:
    return " ".join(f"{np.degrees(x):+7.2f}" if np.isfinite(x) else "    nan" for x in a)


def _config(params: List[str]) -> VisionConfig:
    return load_vision_config(extra_files=params)


def angles_main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="wbrd_angles", description="Joint angles from marker images.")
    ap.add_argument("path", help="image, folder of images, video file or /dev/videoN")
    ap.add_argument("--literal", action="store_true", help="paper Algorithm 1 as printed")
    ap.add_argument("--no-tracking", action="store_true", help="full-frame detection on every frame")
    ap.add_argument("--params", action="append", default=[], help="extra params file (e.g. calibration)")
    ap.add_argument("--overlay-dir", help="write overlay PNGs here")
    ap.add_argument("--masks-dir", help="write the HSV colour masks of each frame here")
    ap.add_argument("--max-frames", type=int, default=0)
    ap.add_argument("--json", action="store_true", help="one JSON object per frame")
    a = ap.parse_args(argv)
    try:
        cfg = _config(a.params)
        src = open_path(a.path)
    except (SourceError, ValueError) as exc:
        print(f"wbrd_angles: {exc}", file=sys.stderr)
        return 2
    pipe = MarkerPipeline(cfg, tracking=not a.no_tracking)
    from .overlay import draw_overlay

    for d in (a.overlay_dir, a.masks_dir):
        if d:
            Path(d).mkdir(parents=True, exist_ok=True)
    i = 0
    valid = 0
    while True:
        fr = src.read()
        if fr is None or (a.max_frames and i >= a.max_frames):
            break
        rgb, _ = fr
        if a.literal:
            ang, cents = literal_angles(rgb, cfg)
            rec = {
                "frame": i,
                "method": "literal",
                "angles_deg": [float(np.degrees(x)) for x in ang],
                "centroids": len(cents),
            }
            line = f"{i:5d} literal  {_fmt(ang)}  centroids={len(cents)}"
            m = None
        else:
            m = pipe.process(rgb)
            ang = m.angles
            rej = Counter(b.reason for b in m.blobs if b.reason)
            rec = {
                "frame": i,
                "method": "hsv",
                "search": m.search.value,
                "angles_deg": [float(np.degrees(x)) for x in ang],
                "side": m.side,
                "seen": int(m.seen.sum()),
                "rebuilt": int(m.rebuilt.sum()),
                "rejected": dict(rej),
            }
            line = (
                f"{i:5d} {m.search.value:7s} {_fmt(ang)}  side={m.side} seen={int(m.seen.sum())} "
                f"rebuilt={int(m.rebuilt.sum())} rejected={dict(rej) or '-'}"
            )
        valid += int(np.all(np.isfinite(ang)))
        print(json.dumps(rec) if a.json else line, flush=True)
        if a.overlay_dir and m is not None:
            cv2.imwrite(
                str(Path(a.overlay_dir) / f"overlay_{i:05d}.png"),
                cv2.cvtColor(draw_overlay(rgb, m), cv2.COLOR_RGB2BGR),
            )
        if a.masks_dir:
            for c, mk in zip(cfg.palette, pipe.seg.masks(rgb)):
                cv2.imwrite(str(Path(a.masks_dir) / f"mask_{i:05d}_{c}.png"), mk)
        i += 1
    src.close()
    if not a.json:
        print(f"# {i} frames, {valid} with all 5 joints valid")
    return 0 if i else 1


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


def calibrate_main(argv: Optional[List[str]] = None) -> int:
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
            print(f"zero offsets (deg) from {len(samples)} frames: {_fmt(off)}")
    except (ValueError, SourceError) as exc:
        print(f"wbrd_calibrate: {exc}", file=sys.stderr)
        return 2
    print(f"written: {out}  (node: -p calibration_file:={out})")
    return 0


if __name__ == "__main__":
    sys.exit(angles_main())
