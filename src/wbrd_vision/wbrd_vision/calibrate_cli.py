"""wbrd_calibrate: camera, plane, zero-offset and white-balance calibration, no ROS (the
maths is :mod:`wbrd_vision.calibration`).

wbrd_calibrate intrinsics --images DIR|--camera DEV [--frames N] --pattern 9x6 --square 0.025 [--out F]
wbrd_calibrate homography --image-points "u,v;u,v;u,v;u,v" --plane-points "x,z;x,z;x,z;x,z" [--out F]
wbrd_calibrate homography --markers PATH [--pose=-40,0,80,0,-40] [--origin "x,z"] [--out F]
    --markers: the 7 markers of the robot held at a known pose (joint angles, deg; the rear
    tip at --origin in the plane, m, rear link level) in the first frame of PATH: no typed points.
wbrd_calibrate points IMAGE
    prints the 7 marker centroids found in IMAGE (u,v;... for --image-points; clicked points
    of a saved image work the same way).
wbrd_calibrate zero --source PATH|DEV [--frames N] [--out F]
wbrd_calibrate white --source PATH|DEV [--frames N] [--out F]
    white: R, G, B gains that make the reference frames' floor grey (the per-channel median of
    each frame, median over the frames), written as calibration.white_balance.
    Write calibration.* into F (default config/vision_calibration.yaml, the rig's file: the hw
    graph loads it when it exists), a ROS params file the node reads with
    ``-p calibration_file:=F``; existing entries are kept. Each command records the frames'
    size and the camera (calibration.image_size, calibration.camera_name: the V4L2 card name,
    or --camera-name); writing into a file made for another size or camera is refused.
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
from .sources import SourceError, open_path, v4l2_name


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


def _floats(text: str, n: int) -> List[float]:
    try:
        v = [float(x) for x in text.split(",")]
    except ValueError:
        v = []
    if len(v) != n:
        raise ValueError(f"expected {n} comma-separated numbers, got {text!r}")
    return v


def _size(img) -> List[int]:
    return [int(img.shape[1]), int(img.shape[0])]


def _camera_name(src: str) -> str:
    return v4l2_name(src) if src.startswith("/dev/video") or src.isdigit() else ""


def _marker_points(img) -> np.ndarray:
    """The 7 marker centroids (image px, NaN = not seen; rebuilt ones are NaN) in one frame."""
    m = MarkerPipeline(load_vision_config(), tracking=False).process(img)
    return np.where(m.seen[:, None], m.points, np.nan)


def _marker_homography(img, pose_deg, origin, calib):
    cfg = load_vision_config()
    return cal.marker_homography(_marker_points(img), cfg.link_lengths, np.radians(pose_deg), origin, calib)


def _print_points(path: str) -> int:
    try:
        frames = _frames(path, 1)
        if not frames:
            raise ValueError(f"no frame in {path}")
        pts = _marker_points(frames[0])
    except (ValueError, SourceError) as exc:
        print(f"wbrd_calibrate: {exc}", file=sys.stderr)
        return 2
    print(";".join("nan,nan" if not np.all(np.isfinite(p)) else f"{p[0]:.2f},{p[1]:.2f}" for p in pts))
    return 0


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
    ph = sub.add_parser("homography", help="image -> robot plane from the markers or >= 4 points")
    hg = ph.add_mutually_exclusive_group(required=True)
    hg.add_argument("--markers", help="image, video, folder or /dev/videoN with the robot at --pose")
    hg.add_argument("--image-points", help="'u,v;u,v;u,v;u,v' (px)")
    ph.add_argument("--plane-points", help="'x,z;x,z;x,z;x,z' (m, x forward, z up)")
    ph.add_argument(
        "--pose", default="-40,0,80,0,-40", help="joint angles at the frame, deg (--pose=-40,0,80,0,-40)"
    )
    ph.add_argument("--origin", default="0,0", help="rear tip marker in the plane, m (x, z)")
    pp = sub.add_parser("points", help="print the marker centroids of an image (for --image-points)")
    pp.add_argument("image")
    pz = sub.add_parser("zero", help="per-joint offsets with the robot held at its zero pose")
    pz.add_argument("--source", required=True, help="folder, video, image or /dev/videoN")
    pz.add_argument("--frames", type=int, default=40)
    pw = sub.add_parser("white", help="white-balance gains from frames of the (mostly empty) floor")
    pw.add_argument("--source", required=True, help="folder, video, image or /dev/videoN")
    pw.add_argument("--frames", type=int, default=10)
    for p in (pi, ph, pz, pw):
        p.add_argument("--out", default=default_out)
        p.add_argument(
            "--camera-name", default=None, help="camera recorded in the file (V4L2: its card name)"
        )
    a = ap.parse_args(argv)
    if a.cmd == "points":
        return _print_points(a.image)
    out = Path(a.out)
    src = getattr(a, "images", None) or getattr(a, "camera", None) or getattr(a, "source", None) or a.markers
    ident = {"camera_name": a.camera_name if a.camera_name is not None else _camera_name(src or "")}
    try:
        if a.cmd == "intrinsics":
            cols, rows = (int(x) for x in a.pattern.lower().split("x"))
            imgs = _frames(a.images or a.camera, 0 if a.images else a.frames)
            r = cal.calibrate_intrinsics(imgs, (cols, rows), a.square)
            ident["image_size"] = r["image_size"]
            cal.write_calibration(
                out, {**ident, "camera_matrix": r["camera_matrix"], "dist_coeffs": r["dist_coeffs"]}
            )
            print(f"intrinsics from {r['views']} views, rms {r['rms']:.3f} px, size {r['image_size']}")
            print(f"K = {np.array2string(r['camera_matrix'], precision=2)}")
        elif a.cmd == "homography":
            calib = cal.read_calibration(out) if out.is_file() else None
            if a.markers:
                frame = _frames(a.markers, 1)
                if not frame:
                    raise ValueError(f"no frame in {a.markers}")
                ident["image_size"] = _size(frame[0])
                h, resid = _marker_homography(frame[0], _floats(a.pose, 5), _floats(a.origin, 2), calib)
                print(
                    f"homography from the 7 markers at pose {a.pose} deg: worst residual {resid * 1e3:.2f} mm"
                )
            else:
                if not a.plane_points:
                    raise ValueError("--image-points needs --plane-points")
                h = cal.plane_homography(_points(a.image_points), _points(a.plane_points), calib)
            cal.write_calibration(out, {**ident, "homography": h})
            print(f"homography = {np.array2string(h, precision=5)}")
        elif a.cmd == "white":
            frames = list(_frames(a.source, a.frames))
            gains = cal.white_balance_gains(frames)
            ident["image_size"] = _size(frames[0])
            cal.write_calibration(out, {**ident, "white_balance": gains})
            print(f"white balance gains (R, G, B): {' '.join(f'{g:.4f}' for g in gains)}")
        else:
            extra = [str(out)] if out.is_file() else []
            cfg = load_vision_config(
                extra_files=extra, overrides={"calibration": {"zero_offsets_deg": [0.0] * 5}}
            )
            pipe = MarkerPipeline(cfg)
            frames = _frames(a.source, a.frames)
            samples = [pipe.process(im).angles for im in frames]
            off = cal.zero_offsets(samples, min_valid=min(5, max(len(samples), 1)))  # one frame is enough
            if frames:
                ident["image_size"] = _size(frames[0])
            cal.write_calibration(out, {**ident, "zero_offsets_deg": np.degrees(off)})
            print(f"zero offsets (deg) from {len(samples)} frames: {format_degrees(off)}")
    except (ValueError, SourceError) as exc:
        print(f"wbrd_calibrate: {exc}", file=sys.stderr)
        return 2
    print(f"written: {out}  (node: -p calibration_file:={out})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
