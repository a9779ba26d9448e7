"""HIL latency over the pty: measurement -> the board applying the frame that answers it,
and the serial round trip.

Runs the real controller and bridge nodes (their installed executables, the launcher's
command lines, hw parameters) against the twin's board (``wbrd_sim.twin_board``: the board
core on a pty, in this process). This script stands in for the camera: it publishes
``joint_states`` at the control rate, stamped with the wall clock at publication; the
controller answers each with one actuation, the bridge sends one frame, and the board
applies it. ``measurement_to_board_ms`` = board acceptance time - measurement stamp (the
answer is identified as in HIL: the first enabled frame the board accepts after the
measurement). ``serial_rtt_ms`` = a command frame written to the pty -> its telemetry
reply read back (this process <-> the board thread). Target: median <= 5 ms.

While it waits for the answer this process only waits on the board's condition variable
(its node has nothing to receive): spinning an executor here would hold the GIL the board's
thread needs to read the pty, adding this process's own contention to the figure (it was
about 1-2 ms of the p99 before). The measurement message is built first and stamped right
before it is published, so the figure starts at publication, as the stamp says (until 16 Dec
the stamp was taken before building the JointState, which counted ~0.15 ms of this stand-in's
own cold-cache work in the figure).

Profile of the path (temporary timestamps in the nodes, 300 measurements, 2-core box at load
~0.6, medians): measurement published -> controller callback 1.1-1.25 ms, controller callback
-> actuation published 1.2-1.3 ms (joint_states -> array 0.11, controller step 0.55, message
+ publish 0.5), -> bridge callback 0.7-0.9 ms, bridge callback -> frame written 0.25 ms, ->
board applies 0.3 ms. On this VM every process runs on a cold cache after sleeping for a
control period: the idle controller step takes 12 us back to back and 300-550 us as the first
work after a 50 ms sleep, so the path's cost is the Python it executes; the actuation
message, its checks and the frame codec are plain Python over five numbers for that reason
(numpy's per-call overhead, cold, was ~0.5 ms in the controller's message and ~0.3 ms in the
bridge), and the CRC is the standard library's C one (``binascii.crc_hqx``).

``--board qemu|tm4c-emu|DEV`` measures the firmware board too, in the same run, after the
Python board: the twin's serial tap (``wbrd_sim.board_tap``) between the bridge and the
firmware, the answer being the board's telemetry reporting the frame applied (what the plant
gets in ``walk_twin.sh hil --board``): ``board_ms_median``, ``_p99`` beside the Python board's.

Prints progress on stderr and, as the LAST line of stdout, one JSON object:
measurement_to_board_ms_median, measurement_to_board_ms_p99, serial_rtt_ms_median (+ counts;
with --board also board, board_ms_median, board_ms_p90, board_ms_p99, board_measurements).

    .venv/bin/python benchmarks/hil_latency.py [--count 300] [--board qemu|tm4c-emu|DEV]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=300, help="measurements (and RTT samples)")
    ap.add_argument("--board", default="", help="also the firmware board: qemu | tm4c-emu | a serial device")
    a = ap.parse_args()

    import rclpy
    import serial

    from wbrd_bridge.protocol import FrameDecoder, Telemetry, stop_frame
    from wbrd_common import config as cfg
    from wbrd_common import ros as wros
    from wbrd_launch import graph_plan, launcher
    from wbrd_sim.twin_board import TwinBoard

    config = cfg.config_dir()
    period = cfg.load_robot().control_period
    tmp = Path(tempfile.mkdtemp(prefix="wbrd_hil_latency."))
    link = str(tmp / "tiva")
    board = TwinBoard(
        link,
        watchdog_s=0.25,
        telemetry_rate=10.0,
        seal_on_kpa=40.0,
        seal_off_kpa=25.0,
        vacuum_kpa=(60.0, 60.0),
    )
    base = os.environ.get("WBRD_TEST_DOMAIN_BASE")
    domain = int(base) + 9 if base else random.randint(150, 230)
    env = launcher.node_env(config, domain)
    for k, v in env.items():
        if k.startswith(("ROS_", "FASTDDS_")):
            os.environ[k] = v
    opts = graph_plan.GraphOptions(port=link, record=False)
    nodes = [
        n for n in graph_plan.plan("hw", opts, config=config) if n.name in ("wbrd_controller", "wbrd_bridge")
    ]

    def measure(board, name: str) -> list:
        """The controller and bridge on ``link`` (``board`` serves it): measurement -> the
        board's applied answer, ms, per measurement after a 10-measurement warm-up."""
        procs = [
            subprocess.Popen(
                list(n.argv),
                env=env,
                stdout=open(tmp / f"{n.name}.{name}.log", "wb"),
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
            for n in nodes
        ]
        lat = []
        try:
            ctx = rclpy.Context()
            rclpy.init(context=ctx, domain_id=domain)
            node = rclpy.create_node("wbrd_hil_latency", namespace=graph_plan.contract.NAMESPACE, context=ctx)
            ex = rclpy.executors.SingleThreadedExecutor(context=ctx)
            ex.add_node(node)
            pub = wros.create_pub(node, "joint_states")
            acts = wros.create_pub(node, "actuation")  # noqa: F841  (discovery only)
            deadline = time.monotonic() + 60
            print(f"[hil_latency] {name}: waiting for the controller and the bridge ...", file=sys.stderr)
            while pub.get_subscription_count() == 0 or board.mark() == 0:
                ex.spin_once(timeout_sec=0.05)
                if time.monotonic() > deadline:
                    raise SystemExit("controller / bridge did not come up: see " + str(tmp))
            for _ in range(20):  # warm-up: let every endpoint match
                ex.spin_once(timeout_sec=0.05)
            q = np.zeros(5)
            next_t = time.monotonic()
            for i in range(a.count + 10):
                while time.monotonic() < next_t:
                    ex.spin_once(timeout_sec=max(0.0, next_t - time.monotonic()))
                next_t += period
                msg = wros.joint_state(None, position=q)  # built first: the stamp is the publication's
                mark = board.mark()
                now = time.time()
                msg.header.stamp = wros.sec_to_stamp(now)
                pub.publish(msg)
                f = board.wait_answer(mark, 1.0)
                if f is not None and i >= 10:
                    lat.append((f.wall - now) * 1e3)
                if i % 100 == 0:
                    print(f"[hil_latency] {name}: {i}/{a.count + 10} measurements", file=sys.stderr)
            node.destroy_node()
            rclpy.try_shutdown(context=ctx)
        finally:
            for p in procs:
                if p.poll() is None:
                    os.killpg(p.pid, signal.SIGINT)
            for p in procs:
                try:
                    p.wait(10)
                except subprocess.TimeoutExpired:
                    os.killpg(p.pid, signal.SIGKILL)
        return lat

    lat = measure(board, "python")
    rtt = []
    # serial round trip: this process <-> the board's thread, over the same pty; the board's
    # watchdog has tripped once the bridge is gone, so the first frame re-arms with any seq
    deadline = time.monotonic() + 2.0
    while not board.status()["watchdog"] and time.monotonic() < deadline:
        time.sleep(0.01)
    port = serial.serial_for_url(link, 115200, timeout=0)
    dec = FrameDecoder()
    port.read(65536)
    for i in range(a.count):
        t0 = time.perf_counter()
        port.write(stop_frame(i & 0xFF))
        got = False
        while not got and time.perf_counter() - t0 < 0.5:
            got = any(isinstance(f, Telemetry) and f.seq == (i & 0xFF) for f in dec.feed(port.read(4096)))
        if got:
            rtt.append((time.perf_counter() - t0) * 1e3)
    port.close()
    board.close()
    fw = []
    if a.board:
        from wbrd_sim.board_tap import BoardTap, FirmwareBoard

        tap = BoardTap(link, FirmwareBoard(a.board, workdir=str(tmp)))
        try:
            fw = measure(tap, a.board)
        finally:
            tap.close()
    out = {
        "measurement_to_board_ms_median": round(float(np.median(lat)), 3) if lat else None,
        "measurement_to_board_ms_p90": round(float(np.percentile(lat, 90)), 3) if lat else None,
        "measurement_to_board_ms_p99": round(float(np.percentile(lat, 99)), 3) if lat else None,
        "serial_rtt_ms_median": round(float(np.median(rtt)), 3) if rtt else None,
        "measurements": len(lat),
        "rtt_samples": len(rtt),
        "target_median_ms": 5.0,
        "loadavg_1min": round(os.getloadavg()[0], 2),
    }
    if a.board:
        out.update(
            board=a.board,
            board_ms_median=round(float(np.median(fw)), 3) if fw else None,
            board_ms_p90=round(float(np.percentile(fw, 90)), 3) if fw else None,
            board_ms_p99=round(float(np.percentile(fw, 99)), 3) if fw else None,
            board_measurements=len(fw),
        )
    print(json.dumps(out))
    return 0 if lat and rtt and (fw or not a.board) else 1


if __name__ == "__main__":
    sys.exit(main())
