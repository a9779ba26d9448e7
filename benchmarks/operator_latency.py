"""The operator's console and e-stop on a hil graph: how fast ``wbrd_ctl status`` answers,
and the e-stop mid-walk -> the board applying duty 0.

Starts ``ros2_ws/wbrd_graph.sh hil --no-exit-when-done --no-record`` (the hw graph with the
twin behind the serial link as robot + board) and, ``--trials`` times: ``reset``, ``arm``,
``start`` (the operator's operations, ``wbrd_common.ros_operator`` — what ``wbrd_ctl`` and
the Foxglove bridge call), waits until the board drives a non-zero duty, then ``estop`` and
times two things from the moment the operation is called:

* ``estop_call_ms``: the operation answered (the bridge's and the controller's services);
* ``estop_to_board_duty0_ms``: the first ``board/state`` report (the bridge's telemetry of the
  board) with the e-stop flag and every duty 0.

A warm client (the graph discovered once): what an open console or Foxglove sees. Then, with
the graph idle, ``--trials`` fresh ``wbrd_ctl status --json`` processes (what a user types):

* ``status_process_s``: the whole process, Python start-up and rclpy's import included;
* ``status_answered_s``: from the console's module import to its answer (the process's own
  figure, ``answered_in_s``: DDS discovery of the graph and the settle time of its node list).

Prints progress on stderr and, as the LAST line of stdout, one JSON object with the medians
and maxima (+ the trial count).

    .venv/bin/python benchmarks/operator_latency.py [--trials 5]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=5)
    a = ap.parse_args()
    domain = random.randint(150, 200)
    env = dict(os.environ)
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    graph = subprocess.Popen(
        [
            "bash",
            str(ROOT / "ros2_ws/wbrd_graph.sh"),
            "hil",
            "--domain",
            str(domain),
            "--no-exit-when-done",
            "--no-record",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=env,
    )
    from wbrd_operator.ctl_node import Console, _dds_env

    from wbrd_interfaces.msg import BoardState

    _dds_env(domain)
    con = Console(domain, "/wbrd")
    boards: list = []
    con.node.create_subscription(
        BoardState, "board/state", lambda m: boards.append((time.monotonic(), m)), 10
    )
    calls, to_zero = [], []
    try:
        t0 = time.monotonic()
        while not ({"wbrd_controller", "wbrd_bridge"} <= set(con.nodes()) and len(boards) > 20):
            con.spin(0.1)
            if time.monotonic() - t0 > 120:
                raise SystemExit("the hil graph did not come up in 120 s")
        nodes = con.nodes()
        for k in range(a.trials):
            for op in ("reset", "arm", "start"):
                out = con.operation(op, 2.0, nodes)
                while not out.ok and op == "arm":  # the cups re-seal after a stop
                    con.spin(0.2)
                    out = con.operation(op, 2.0, nodes)
                assert out.ok, out.text()
            n0 = len(boards)
            while not any(any(m.duty) for _, m in boards[n0:]):
                con.spin(0.02)
            con.spin(0.5)
            t_call = time.monotonic()
            out = con.operation("estop", 2.0, nodes)
            t_answer = time.monotonic()
            assert out.ok, out.text()
            n1 = len(boards)
            while True:
                hit = [t for t, m in boards[n1:] if m.estop and not any(m.duty)]
                if hit:
                    break
                con.spin(0.005)
            calls.append((t_answer - t_call) * 1e3)
            to_zero.append((hit[0] - t_call) * 1e3)
            print(
                f"trial {k + 1}: call {calls[-1]:.1f} ms, board duty 0 after {to_zero[-1]:.1f} ms",
                file=sys.stderr,
            )
        status_process, status_answered = [], []
        ctl = ROOT / ".venv" / "lib" / "wbrd_operator" / "wbrd_ctl"
        for k in range(a.trials):
            t0 = time.monotonic()
            r = subprocess.run(
                [str(ctl), "--domain", str(domain), "--json", "status"], capture_output=True, text=True
            )
            status_process.append(time.monotonic() - t0)
            got = json.loads(r.stdout.splitlines()[-1])
            assert got["running"] and "wbrd_controller" in got["nodes"], got
            status_answered.append(got["answered_in_s"])
            print(
                f"status {k + 1}: {status_process[-1]:.2f} s process, {status_answered[-1]:.2f} s answered",
                file=sys.stderr,
            )
    finally:
        con.close()
        graph.send_signal(signal.SIGINT)
        graph.wait(60)
    print(
        json.dumps(
            {
                "estop_call_ms_median": round(statistics.median(calls), 1),
                "estop_call_ms_max": round(max(calls), 1),
                "estop_to_board_duty0_ms_median": round(statistics.median(to_zero), 1),
                "estop_to_board_duty0_ms_max": round(max(to_zero), 1),
                "status_process_s_median": round(statistics.median(status_process), 2),
                "status_process_s_max": round(max(status_process), 2),
                "status_answered_s_median": round(statistics.median(status_answered), 2),
                "status_answered_s_max": round(max(status_answered), 2),
                "trials": len(calls),
            }
        )
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
