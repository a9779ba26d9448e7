"""Loop rate limit: the highest control rate the twin sustains through rendering + vision +
control with 0 missed ticks (issue 13, item 6). The paper runs 20 Hz; goal 100 Hz in-process.

Two measurements, one JSON object as the LAST stdout line with ``max_rate_hz_inprocess`` and
``max_rate_hz_graph`` (0 = not even the lowest rate tried) plus per-rate figures:

* **in-process**: the in-process runner (``wbrd_lab.inprocess.run``, image mode: twin plant
  at 1 kHz physics -> twin camera render (config/sim.yaml size, dolly, ``camera.roi``) ->
  vision pipeline -> WbrdController core, lock-stepped exactly as the graph, no DDS) with
  ``rates.control_period`` = 1/f for the plant and the controller (which designs its gains
  for that period). A tick is the wall time between two consecutive controller steps: the
  plant's period of physics, the render, the vision and the controller step; a tick longer
  than 1/f is a missed tick (a real-time loop at f would miss its deadline). The first
  tick (one-time set-up: the background render, the first full-frame search) is not
  counted. Each rate runs up to ``--seconds`` of sim time of a gait.
* **graph**: the real graph, ``ros2_ws/wbrd_graph.sh sim --realtime --cycles 1`` with a
  ``--params`` file setting ``rates.control_period`` for every node and (``--graph-deadline
  period``, the default) the twin's ``command_timeout`` to one period, so that, as
  in-process, an actuation later than one period is a missed tick (``--graph-deadline
  config`` keeps sim.yaml's 1 s: only a lost actuation is missed, a much weaker test -- the
  reason an earlier version of this benchmark reported the graph faster than the in-process
  loop). A rate is sustained when the run exits 0, the twin reports 0 missed ticks and the
  sim clock kept up with the wall clock (sim/wall >= 0.95 over the walk, from the bag's
  /clock receive times).

Rates are tried from low to high; the first rate that fails ends the search.

    .venv/bin/python benchmarks/loop_rate.py [--rates 20,25,33.3,40,50,66.7,100] [--seconds 3]
                                             [--no-graph] [--graph-deadline period|config]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def inprocess(rate: float, seconds: float) -> dict:
    from wbrd_lab.inprocess import run

    from wbrd_common.config import ConfigError

    period = 1.0 / rate
    starts: list = []

    def timed(core) -> None:  # the wall time at every controller step = tick boundaries
        step = core.step

        def wrapped(*args, **kwargs):
            starts.append(time.perf_counter())
            return step(*args, **kwargs)

        core.step = wrapped

    with tempfile.TemporaryDirectory(prefix="wbrd_loop_rate_") as tmp:
        rates = Path(tmp) / "rate.yaml"
        rates.write_text(_rate_yaml(period))
        try:
            res = run(
                "hadrc",
                cycles=1,
                measurement="image",
                sim_overrides={"rates": {"control_period": period}},
                control_files=[str(rates)],
                max_ticks=int(round(seconds * rate)),
                on_core=timed,
            )
        except (ConfigError, ValueError) as exc:  # e.g. the gain certificate fails at this period
            return {"rate_hz": rate, "ok": False, "error": f"{exc}".splitlines()[0]}
    spent = np.diff(np.asarray(starts))[1:]  # tick k = steps k..k+1; tick 0 (set-up) not counted
    missed = int(np.count_nonzero(spent > period))
    invalid = int(np.count_nonzero(~np.all(np.isfinite(res.y), axis=1)))
    return {
        "rate_hz": rate,
        "ok": missed == 0 and len(spent) > 0,
        "ticks": int(len(spent)),
        "missed": missed,
        "tick_ms_median": round(1e3 * float(np.median(spent)), 2),
        "tick_ms_p99": round(1e3 * float(np.percentile(spent, 99)), 2),
        "tick_ms_max": round(1e3 * float(np.max(spent)), 2),
        "invalid_measurements": invalid,
        "outcome": res.outcome,
        "advance_m": round(float(res.advance), 4),
    }


def _rate_yaml(period: float, deadline: bool = False) -> str:
    text = f"/**:\n  ros__parameters:\n    rates:\n      control_period: {period!r}\n"
    if deadline:
        text += f"/**/wbrd_sim:\n  ros__parameters:\n    command_timeout: {period!r}\n"
    return text


def _clock_ratio(bag_dir: Path) -> float:
    """sim seconds per wall second over the walk, from /clock (sim stamp) vs its receive time."""
    from mcap.reader import make_reader

    files = sorted(bag_dir.glob("*.mcap"))
    sims, walls = [], []
    with open(files[0], "rb") as f:
        for _, ch, msg in make_reader(f).iter_messages(topics=["/clock"]):
            walls.append(msg.log_time * 1e-9)
            sims.append(_clock_sec(msg.data))
    if len(sims) < 10:
        return float("nan")
    a = len(sims) // 10  # skip the start (discovery, first frames)
    return (sims[-1] - sims[a]) / max(walls[-1] - walls[a], 1e-9)


def _missed_while_controlled(bag_dir: Path) -> tuple:
    """(missed, ticks): measurements (camera frames) after the first answer the twin applied
    (start-up excluded, as in-process) up to the last answer the controller gave, that the
    twin did not apply (its board/state.applied_stamp): the answer came later than the
    twin's deadline. The ticks after the controller's exit (the gait done, the twin still
    ticking until the graph stops) are not control ticks."""
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import Image

    from wbrd_bag.bag_reader import read_messages
    from wbrd_interfaces.msg import Actuation, BoardState

    def ns(st):
        return st.sec * 10**9 + st.nanosec

    frames, acts, applied = set(), set(), set()
    for m in read_messages(bag_dir):
        if m.topic == "/wbrd/camera/image_raw":
            frames.add(ns(deserialize_message(m.data, Image).header.stamp))
        elif m.topic == "/wbrd/actuation":
            acts.add(ns(deserialize_message(m.data, Actuation).header.stamp))
        elif m.topic == "/wbrd/board/state":
            applied.add(ns(deserialize_message(m.data, BoardState).applied_stamp))
    applied.discard(0)
    if not acts or not applied:
        return 0, 0
    ticks = sorted(t for t in frames if min(applied) < t <= max(acts))
    return sum(1 for t in ticks if t not in applied), len(ticks)


def _clock_sec(cdr: bytes) -> float:
    # rosgraph_msgs/Clock CDR: 4-byte encapsulation header, int32 sec, uint32 nanosec
    sec = int.from_bytes(cdr[4:8], "little", signed=True)
    nsec = int.from_bytes(cdr[8:12], "little")
    return sec + nsec * 1e-9


def graph(rate: float, timeout: float, deadline: bool) -> dict:
    period = 1.0 / rate
    with tempfile.TemporaryDirectory(prefix="wbrd_loop_rate_") as tmpdir:
        tmp = Path(tmpdir)
        params = tmp / "rate.yaml"
        params.write_text(_rate_yaml(period, deadline))
        bags, logs = tmp / "bags", tmp / "logs"
        cmd = [
            "bash",
            str(ROOT / "ros2_ws" / "wbrd_graph.sh"),
            "sim",
            "--realtime",
            "--cycles",
            "1",
            "--params",
            str(params),
            "--bag-dir",
            str(bags),
            "--log-dir",
            str(logs),
            "--duration",
            str(timeout),
        ]
        t0 = time.monotonic()
        proc = subprocess.run(
            cmd,
            cwd=ROOT,
            capture_output=True,
            text=True,
            env={k: v for k, v in os.environ.items() if k != "_ROS_WHEELS_BOOTSTRAP_COMPLETE"},
        )
        wall = time.monotonic() - t0
        out = proc.stdout + proc.stderr
        logged = [int(x) for x in re.findall(r"\((\d+) missed so far\)", out)]
        bag = sorted(bags.glob("*")) if bags.exists() else []
        ratio = _clock_ratio(bag[-1]) if bag else float("nan")
        n_missed, ticks = _missed_while_controlled(bag[-1]) if bag else (0, 0)
        ok = proc.returncode == 0 and ticks > 0 and n_missed == 0 and ratio >= 0.95
        return {
            "rate_hz": rate,
            "ok": bool(ok),
            "rc": proc.returncode,
            "missed": n_missed,
            "ticks": ticks,
            "missed_in_twin_log": max(logged) if logged else 0,  # incl. start-up and after the gait
            "sim_per_wall": round(ratio, 3) if np.isfinite(ratio) else None,
            "wall_s": round(wall, 1),
        }


def search(fn, rates, label):
    best, rows = 0.0, []
    for r in rates:
        print(f"[loop_rate] {label}: {r:g} Hz ...", flush=True)
        row = fn(r)
        rows.append(row)
        print(f"[loop_rate] {label}: {json.dumps(row)}", flush=True)
        if not row["ok"]:
            break
        best = r
    return best, rows


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rates", default="20,25,33.3,40,50,66.7,100", help="Hz, tried low to high")
    ap.add_argument("--seconds", type=float, default=3.0, help="in-process: sim seconds per rate")
    ap.add_argument("--graph-timeout", type=float, default=120.0, help="graph: wall seconds per run")
    ap.add_argument("--no-graph", action="store_true", help="skip the graph part")
    ap.add_argument(
        "--graph-deadline",
        choices=("period", "config"),
        default="period",
        help="graph: the twin's command_timeout = one period (as in-process) or sim.yaml's",
    )
    a = ap.parse_args(argv)
    try:
        import cv2

        cv2.setNumThreads(1)
    except ImportError:
        pass
    rates = [float(x) for x in a.rates.split(",")]
    best_in, rows_in = search(lambda r: inprocess(r, a.seconds), rates, "in-process")
    res = {"max_rate_hz_inprocess": best_in}
    if a.no_graph:
        res["max_rate_hz_graph"] = None
        rows_g = []
    else:
        best_g, rows_g = search(
            lambda r: graph(r, a.graph_timeout, a.graph_deadline == "period"), rates, "graph"
        )
        res["max_rate_hz_graph"] = best_g
    res["graph_deadline"] = a.graph_deadline
    res["paper_rate_hz"] = 20.0
    res["goal_inprocess_hz"] = 100.0
    res["inprocess"] = rows_in
    res["graph"] = rows_g
    print(json.dumps(res))


if __name__ == "__main__":
    main()
