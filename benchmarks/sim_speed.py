"""Twin speed: 1 kHz physics with the DC-motor model (no camera) and TinyRenderer frames.

Usage: .venv/bin/python benchmarks/sim_speed.py [--seconds 10] [--frames 40]
Last stdout line: JSON {steps_per_s_1khz, rtf_1khz, fps_320x240, fps_640x480}.
Target: rtf_1khz >= 10 (the twin 10x faster than real time at 1 kHz physics).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from wbrd_sim.params import load_sim_params
from wbrd_sim.plant import Plant
from wbrd_sim.renderer import Renderer


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="sim seconds of physics")
    ap.add_argument("--frames", type=int, default=40, help="frames per resolution")
    a = ap.parse_args()
    params = load_sim_params()
    p = Plant.from_params(params)
    # a moving, loaded chain: rear cup holds, front free, a duty that changes every tick
    p.set_pumps([1, 0])
    ticks = int(round(a.seconds / p.robot.control_period))
    t0 = time.perf_counter()
    for k in range(ticks):
        p.command(-60.0 + 40.0 * np.sin(0.1 * k) * np.array([1.0, -0.5, 1.0, -0.5, 0.3]))
        p.step(p.steps_per_tick)
        if k % 50 == 0:
            print(f"  physics: tick {k}/{ticks}", flush=True)
    wall = time.perf_counter() - t0
    steps = ticks * p.steps_per_tick
    sps = steps / wall
    rtf = (steps * p.dt) / wall
    p.set_pose(np.deg2rad([-40.0, 0.0, 80.0, 0.0, -40.0]))
    fps = {}
    for w, h in ((320, 240), (640, 480)):
        cam = Renderer.from_params(params, w, h)
        cam.render(p.cid)  # warm-up
        t0 = time.perf_counter()
        for _ in range(a.frames):
            cam.render(p.cid)
        fps[f"fps_{w}x{h}"] = a.frames / (time.perf_counter() - t0)
        print(f"  render {w}x{h}: {fps[f'fps_{w}x{h}']:.1f} fps", flush=True)
    p.close()
    print(f"  physics: {sps:.0f} steps/s, rtf {rtf:.1f} (target >= 10)")
    print(
        json.dumps(
            {
                "steps_per_s_1khz": round(sps, 1),
                "rtf_1khz": round(rtf, 2),
                "fps_320x240": round(fps["fps_320x240"], 1),
                "fps_640x480": round(fps["fps_640x480"], 1),
            }
        )
    )


if __name__ == "__main__":
    main()
