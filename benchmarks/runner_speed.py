#!/usr/bin/env python3
"""Runner speed: the same walk through the node graph (ros2_ws/wbrd_graph.sh sim, four
processes over DDS, recorder on) and through the in-process runner (wbrd_inprocess, one
process), same scenario and seed, same box, each timed end to end as a user runs it
(start-up included) and, for the in-process runner, its lock-step loop alone.

Prints progress on stderr and one JSON object as the last stdout line: ``graph_s``,
``inprocess_s`` (end to end), ``inprocess_loop_s``, ``speedup`` (graph_s / inprocess_s),
``speedup_loop``, ``ticks``, ``repeats``.
Usage: benchmarks/runner_speed.py [--controller hadrc] [--cycles 1] [--scenario NAME] [--repeats 1]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controller", default="hadrc")
    ap.add_argument("--cycles", type=int, default=1)
    ap.add_argument("--scenario", default=None)
    ap.add_argument("--repeats", type=int, default=1)
    a = ap.parse_args(argv)
    scen = ["--scenario", a.scenario] if a.scenario else []
    env = dict(os.environ)
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    g, ip, loop, ticks = [], [], [], None
    for k in range(a.repeats):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            r = subprocess.run(
                [
                    "bash",
                    str(ROOT / "ros2_ws" / "wbrd_graph.sh"),
                    "sim",
                    "--controller",
                    a.controller,
                    "--cycles",
                    str(a.cycles),
                    "--measurement",
                    "image",
                    *scen,
                    "--bag-dir",
                    f"{tmp}/bags",
                    "--log-dir",
                    f"{tmp}/logs",
                ],
                capture_output=True,
                text=True,
                timeout=1800,
                env=env,
            )
            g.append(time.perf_counter() - t0)
            if r.returncode != 0:
                print(r.stderr[-2000:], file=sys.stderr)
                raise SystemExit(f"graph run failed (rc {r.returncode})")
        t0 = time.perf_counter()
        r = subprocess.run(
            [
                sys.executable,
                "-m",
                "wbrd_lab.inprocess_cli",
                "--controller",
                a.controller,
                "--cycles",
                str(a.cycles),
                "--measurement",
                "image",
                *scen,
            ],
            capture_output=True,
            text=True,
            timeout=1800,
            env=env,
        )
        ip.append(time.perf_counter() - t0)
        s = json.loads(r.stdout.strip().splitlines()[-1])
        loop.append(s["wall_s"])
        ticks = s["ticks"]
        print(
            f"[runner_speed] {k + 1}/{a.repeats}: graph {g[-1]:.2f} s, in-process {ip[-1]:.2f} s "
            f"(loop {loop[-1]:.2f} s), {ticks} ticks",
            file=sys.stderr,
        )
    med = lambda v: sorted(v)[len(v) // 2]  # noqa: E731
    out = {
        "graph_s": med(g),
        "inprocess_s": med(ip),
        "inprocess_loop_s": med(loop),
        "speedup": med(g) / med(ip),
        "speedup_loop": med(g) / med(loop),
        "ticks": ticks,
        "repeats": a.repeats,
        "controller": a.controller,
        "cycles": a.cycles,
        "scenario": a.scenario or "",
    }
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
