#!/usr/bin/env python3
"""Time of one full controller step (observer + law + supervisor, 5 joints), issue 3.

Runs the H-ADRC (config/control.yaml defaults: p, adaptive, barrier, nominal D(x_a) from
pybullet) in closed loop with the planar model through a gait phase; only
``WbrdController.step`` is timed (perf_counter_ns). Last stdout line: JSON with
step_us_median and step_us_p99 (target: median <= 100 us).
Usage: benchmarks/control_step.py [--steps 400] [--controller hadrc|pd|pid]
"""
from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from wbrd_common.config import load_node_params, load_robot
from wbrd_control.controller import WbrdController, renumber
from wbrd_control.planar_model import PlanarPlant


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--controller", default="hadrc")
    args = ap.parse_args(argv)
    robot = load_robot()
    params = load_node_params("wbrd_controller")
    params["controller"] = args.controller
    ctrl = WbrdController(params, robot)
    plant = PlanarPlant(robot, mass_scale=1.3)
    rng = np.random.default_rng(0)
    ctrl.start_gait(1)
    T = robot.control_period
    times = []
    modes = set()
    for k in range(args.steps):
        y = renumber(plant.q, plant.mode) + 0.002 * rng.standard_normal(5)
        t0 = time.perf_counter_ns()
        res = ctrl.step(k * T, y, None, steady=k * T)
        times.append((time.perf_counter_ns() - t0) / 1000.0)
        modes.add(res.mode)
        rear, front = res.pumps
        if rear != front:
            plant.switch("a" if rear else "b")
        plant.step(renumber(res.duty, plant.mode), T)
    ctrl.close()
    us = np.asarray(times[10:])
    print(f"[control_step] {len(us)} steps, modes {sorted(modes)}", file=sys.stderr)
    print(json.dumps({"step_us_median": float(np.median(us)), "step_us_p99": float(np.percentile(us, 99)),
                      "step_us_mean": float(us.mean()), "steps": int(len(us)),
                      "controller": args.controller}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
