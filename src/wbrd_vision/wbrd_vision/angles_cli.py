"""wbrd_angles: the marker pipeline on recorded or live frames, no ROS (the pipeline itself
is :mod:`wbrd_vision.pipeline`).

wbrd_angles PATH [--literal] [--no-tracking] [--overlay-dir DIR] [--masks-dir DIR]
            [--params FILE ...] [--max-frames N] [--json]
    Runs the pipeline on an image, a folder of images, a video file or a camera
    (/dev/videoN) and prints the angles per frame (deg; "nan" = not trusted), the search kind
    (full frame or tracking), and the rejected blobs with their reasons, for tuning
    config/vision.yaml.
wbrd_angles --bag BAG [--params FILE ...] [--json] [--plot PNG]
    Re-vision of a recorded run: the frames the camera node measured (camera/compressed) run
    through the pipeline again with config/vision.yaml + the params files, compared frame by
    frame with the joint_states recorded: per joint RMS / max difference (deg) and the frames
    whose validity differs; "identical" when the re-vision reproduces the recording exactly;
    --plot: the difference per joint over the run as a PNG.
    Exit 0, or 1 when the bag holds no frames.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path
from typing import List, Optional

import cv2
import numpy as np

from .literal import literal_angles
from .params import VisionConfig, load_vision_config
from .pipeline import MarkerPipeline
from .sources import SourceError, open_path


def format_degrees(a) -> str:
    """Angles (rad) as one line of degrees, \"nan\" where not trusted."""
    return " ".join(f"{np.degrees(x):+7.2f}" if np.isfinite(x) else "    nan" for x in a)


def _config(params: List[str]) -> VisionConfig:
    return load_vision_config(extra_files=params)


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="wbrd_angles", description="Joint angles from marker images.")
    ap.add_argument("path", nargs="?", help="image, folder of images, video file or /dev/videoN")
    ap.add_argument("--bag", help="re-vision of a recorded run (its camera/compressed frames)")
    ap.add_argument("--plot", help="--bag: write the difference per joint over time to this PNG")
    ap.add_argument("--literal", action="store_true", help="paper Algorithm 1 as printed")
    ap.add_argument("--no-tracking", action="store_true", help="full-frame detection on every frame")
    ap.add_argument("--params", action="append", default=[], help="extra params file (e.g. calibration)")
    ap.add_argument("--overlay-dir", help="write overlay PNGs here")
    ap.add_argument("--masks-dir", help="write the HSV colour masks of each frame here")
    ap.add_argument("--max-frames", type=int, default=0)
    ap.add_argument("--json", action="store_true", help="one JSON object per frame")
    a = ap.parse_args(argv)
    if (a.path is None) == (a.bag is None):
        ap.error("give PATH or --bag BAG")
    if a.bag:
        return _revision(a)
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
            line = f"{i:5d} literal  {format_degrees(ang)}  centroids={len(cents)}"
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
                f"{i:5d} {m.search.value:7s} {format_degrees(ang)}  side={m.side} seen={int(m.seen.sum())} "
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


def _plot(rev, path: Path) -> None:
    """Re-measured minus recorded angle per joint (deg) against the frame stamps."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 4))
    t = rev.stamps - rev.stamps[0] if len(rev.stamps) else rev.stamps
    for j in range(5):
        ax.plot(t, np.degrees(rev.again[:, j] - rev.recorded[:, j]), lw=1, label=f"joint_{j + 1}")
    ax.set_xlabel("time since the first frame [s]")
    ax.set_ylabel("re-vision - recorded [deg]")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)


def _revision(a) -> int:
    from .revision import revise

    try:
        rev = revise(Path(a.bag), _config(a.params))
    except (ValueError, OSError) as exc:
        print(f"wbrd_angles: {exc}", file=sys.stderr)
        return 2
    s = rev.summary()
    if a.plot:
        _plot(rev, Path(a.plot))
    if a.json:
        print(json.dumps(s))
    else:

        def col(v):
            return " ".join("    -" if x is None else f"{x:5.3f}" for x in v)

        print(
            f"re-vision of {a.bag}: {s['compared']} of {s['frames']} frames compared (params: {a.params or '-'})"
        )
        print(f"  rms diff deg   {col(s['rms_diff_deg'])}")
        print(f"  max diff deg   {col(s['max_diff_deg'])}")
        print(f"  validity differs {s['validity_differs']}  identical: {s['identical']}")
        for n in s["notes"]:
            print(f"  note: {n}")
    return 0 if s["frames"] else 1


if __name__ == "__main__":
    sys.exit(main())
