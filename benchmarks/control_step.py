#!/usr/bin/env python3
"""Time of one full controller step (observer + law + supervisor, 5 joints).

Runs the H-ADRC (config/control.yaml values: p, adaptive, barrier, sampled-EMF inertia,
nominal D(x_a), G(x_a) from the pure-numpy chain model) in closed loop with the planar model
through a gait phase; only ``WbrdController.step`` is timed (perf_counter_ns). Last stdout
line: JSON with step_us_median and step_us_p99 (target: median <= 60 us on the reference
box). The closed loop is deterministic, so it is run ``--repeat`` times and each step's
time is its minimum over the runs (the timeit convention: the least-disturbed measurement
on a shared box); ``step_us_median_first_run`` is the first run alone. Also the medians of the steps with the law
running (a phase or a switch) and without (idle after the gait: observer, supervisor, EMF).
``--sleep S`` sleeps S seconds before every timed step, as a node does between two
measurements: on this 2-core VM that alone makes a step several times slower (16 Dec, 400
steps, back to back: median 47 / 266 us without, 956 / 966 us with a 50 ms sleep; the
process's code and data leave the caches while it sleeps and the first work after the wake-up
pays for it), which is why the HIL path is priced in the Python it executes
(benchmarks/hil_latency.py).
Usage: benchmarks/control_step.py [--steps 400] [--repeat 5] [--controller hadrc|pd|pid] [--sleep S] [--profile]
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from wbrd_control import params as params_mod
from wbrd_control.controller import WbrdController, renumber
from wbrd_control.planar_model import PlanarPlant


def _run(params, robot, steps, prof, sleep=0.0):
    """One closed-loop run from a fresh controller; (step times in us, law-active flags, modes)."""
    ctrl = WbrdController(params, robot)
    plant = PlanarPlant(robot, mass_scale=1.3)
    rng = np.random.default_rng(0)
    ctrl.start_gait(1)
    T = robot.control_period
    times, active, modes = [], [], set()
    for k in range(steps):
        y = renumber(plant.q, plant.mode) + 0.002 * rng.standard_normal(5)
        if sleep > 0:
            time.sleep(sleep)  # as a node between two measurements (a cold cache after it)
        if prof:
            prof.enable()
        t0 = time.perf_counter_ns()
        res = ctrl.step(k * T, y, None, steady=k * T)
        times.append((time.perf_counter_ns() - t0) / 1000.0)
        if prof:
            prof.disable()
        modes.add(str(res.mode))
        active.append(res.mode.is_active)
        rear, front = res.pumps
        if rear != front:
            plant.switch("a" if rear else "b")
        plant.step(renumber(res.duty, plant.mode), T)
    return times, active, modes


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--controller", default="hadrc", choices=params_mod.CONTROLLERS)
    ap.add_argument("--repeat", type=int, default=5, help="runs of the same sequence (per-step minimum)")
    ap.add_argument("--profile", action="store_true", help="cProfile the timed steps (stderr)")
    ap.add_argument(
        "--sleep", type=float, default=0.0, help="s of sleep before every timed step (cold cache)"
    )
    args = ap.parse_args(argv)
    params, robot = params_mod.load()
    params = params_mod.override(params, {"controller": args.controller})
    prof = None
    if args.profile:
        import cProfile

        prof = cProfile.Profile()
    runs = []
    for r in range(args.repeat):
        us, active, modes = _run(params, robot, args.steps, prof if r == 0 else None, args.sleep)
        runs.append(us)
        print(
            f"[control_step] run {r + 1}/{args.repeat}: median {np.median(us[10:]):.1f} us", file=sys.stderr
        )
    if prof:
        import pstats

        pstats.Stats(prof, stream=sys.stderr).sort_stats("tottime").print_stats(25)
    # the same deterministic sequence every run: each step's least-disturbed time (the timeit
    # convention; the box is shared) and, for comparison, the first run alone
    us = np.min(np.asarray(runs)[:, 10:], axis=0)
    first = np.asarray(runs[0][10:])
    act = np.asarray(active[10:])
    print(
        f"[control_step] {len(us)} steps ({int(act.sum())} with the law running), modes {sorted(modes)}",
        file=sys.stderr,
    )
    print(
        json.dumps(
            {
                "step_us_median": round(float(np.median(us)), 2),
                "step_us_p99": round(float(np.percentile(us, 99)), 2),
                "step_us_mean": round(float(us.mean()), 2),
                "step_us_median_first_run": round(float(np.median(first)), 2),
                "step_us_p99_first_run": round(float(np.percentile(first, 99)), 2),
                "repeat": args.repeat,
                "steps": int(len(us)),
                "step_us_median_law": round(float(np.median(us[act])), 2) if act.any() else None,
                "step_us_median_idle": round(float(np.median(us[~act])), 2) if (~act).any() else None,
                "controller": args.controller,
                "sleep_s": args.sleep,
            }
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
