"""Vision pipeline latency (wbrd_vision): full-frame detection, tracking, literal mode.

Synthetic frames (tests/vision/synth.py) at 640x480 and 1280x720, markers ~70 px apart at
640 (scaled with the width), a smooth gait-like motion so tracking has something to follow.
Prints progress, then one JSON object as the LAST line:
full_640_ms_median, full_640_ms_p99, track_640_ms_median, full_1280_ms_median,
track_1280_ms_median, literal_640_ms_median (+ counts). Targets: <= 2 ms median full frame
and <= 1.2 ms tracking at 640x480.

    .venv/bin/python benchmarks/vision_latency.py [--frames 300]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "vision"))

import synth  # noqa: E402
from wbrd_vision.literal import literal_angles  # noqa: E402
from wbrd_vision.params import load_vision_config  # noqa: E402
from wbrd_vision.pipeline import MarkerPipeline  # noqa: E402


def frames(width, height, n, rng):
    scale = 700.0 * width / 640.0
    out = []
    # a path of poses: interpolate between random poses (smooth motion for tracking)
    keys = [synth.random_pose(rng, width, height, scale, 1) for _ in range(max(2, n // 40 + 2))]
    for i in range(n):
        k, f = divmod(i / 40.0, 1.0)
        k = int(k)
        (t0, p0), (t1, p1) = keys[k], keys[k + 1]
        th = (1 - f) * t0 + f * t1
        pts = (1 - f) * p0 + f * p1
        pts = synth.chain_points(
            th,
            pts[0],
            np.arctan2(*(p0[1] - p0[0])[::-1]) * (1 - f) + np.arctan2(*(p1[1] - p1[0])[::-1]) * f,
            scale,
        )
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        pts += np.array([width, height]) / 2 - (lo + hi) / 2
        out.append(synth.render(pts, th, 1, width, height, scale, rng, synth.Effects()).image)
    return out


def time_ms(fn, imgs, reps):
    t = []
    for _ in range(reps):
        for im in imgs:
            t0 = time.perf_counter()
            fn(im)
            t.append((time.perf_counter() - t0) * 1e3)
    return np.asarray(t)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--reps", type=int, default=3)
    a = ap.parse_args(argv)
    try:
        import cv2

        cv2.setNumThreads(1)  # the node runs on a shared 2-core box; threads only add jitter
    except Exception:
        pass
    cfg = load_vision_config()
    rng = np.random.default_rng(0)
    res = {}
    for w, h in ((640, 480), (1280, 720)):
        print(f"rendering {a.frames} frames at {w}x{h} ...", flush=True)
        imgs = frames(w, h, a.frames, rng)
        full = MarkerPipeline(cfg, tracking=False)
        tf = time_ms(lambda im: (full.reset(), full.process(im)), imgs, a.reps)
        trk = MarkerPipeline(cfg, tracking=True)
        modes = []
        tt = []
        for _ in range(a.reps):
            trk.reset()
            trk.process(imgs[0])
            for im in imgs[1:]:
                t0 = time.perf_counter()
                m = trk.process(im)
                tt.append((time.perf_counter() - t0) * 1e3)
                modes.append(m.search.value)
        tt = np.asarray(tt)
        track_only = tt[np.asarray(modes) == "track"]
        key = str(w)
        res[f"full_{key}_ms_median"] = round(float(np.median(tf)), 3)
        res[f"full_{key}_ms_p99"] = round(float(np.percentile(tf, 99)), 3)
        res[f"track_{key}_ms_median"] = round(float(np.median(track_only if track_only.size else tt)), 3)
        res[f"track_{key}_fraction"] = round(float(np.mean(np.asarray(modes) == "track")), 3)
        print(
            f"{w}x{h}: full median {np.median(tf):.3f} ms p99 {np.percentile(tf, 99):.3f} ms; "
            f"tracking median {res[f'track_{key}_ms_median']:.3f} ms "
            f"({100 * res[f'track_{key}_fraction']:.0f}% of frames tracked)",
            flush=True,
        )
        if w == 640:
            tl = time_ms(lambda im: literal_angles(im, cfg), imgs, a.reps)
            res["literal_640_ms_median"] = round(float(np.median(tl)), 3)
            print(f"literal median {np.median(tl):.3f} ms", flush=True)
    res["frames"] = a.frames
    res["reps"] = a.reps
    print(json.dumps(res))


if __name__ == "__main__":
    main()
