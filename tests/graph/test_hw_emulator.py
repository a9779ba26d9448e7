"""End to end: the hw graph without hardware, as the README's "Without hardware" session runs
it. ``wbrd_board_emulator --joint-states`` stands in for the TIVA board (the board core on a
real pty) and for the robot's joints and camera (its joint model publishes ``joint_states``);
``ros2_ws/wbrd_graph.sh hw --port LINK --measurement joint_states --start`` runs the hw
graph's recorder, controller and bridge, with no camera node.

The emulator's joint model lies flat on the floor, which stops every angle at 0, so it cannot
follow a gait: a joint pushed at the duty cap does not move, and the first phase must end in
the stall guard's safe stop (PWM 0, both pumps holding; before this guard existed, the Ts
time-out 9 s into the phase) that the board applies."""

import re
import signal
import subprocess
from collections import Counter

import pytest
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from graph_util import ROOT, board_emulator, ros_env, wait_for
from wbrd_bag.bag_reader import read_messages
from wbrd_interfaces.msg import Actuation, BoardState

pytestmark = pytest.mark.graph
SCRIPT = ROOT / "ros2_ws" / "wbrd_graph.sh"


def _is_safe(line: dict) -> bool:
    """An applied frame of the safe stop: enabled, PWM 0, both pumps holding."""
    return bool(line.get("enable")) and line.get("duty") == [0] * 5 and line.get("pumps") == [1, 1]


def _ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def test_hw_graph_drives_the_emulated_board_until_the_safety_time_out(tmp_path, domain):
    env = ros_env(domain)
    emu, link, applied = board_emulator(tmp_path, "--joint-states", domain=domain, merge_stderr=True)
    out = open(tmp_path / "graph.out", "w")
    graph = None
    try:
        graph = subprocess.Popen(
            ["bash", str(SCRIPT), "hw", "--port", str(link), "--measurement", "joint_states", "--start"]
            + ["--bag-dir", str(tmp_path / "bags"), "--log-dir", str(tmp_path / "logs")],
            env=env,
            stdout=out,
            stderr=subprocess.STDOUT,
        )
        log = tmp_path / "logs" / "wbrd_controller.log"
        wait_for(
            lambda: graph.poll() is not None or (log.exists() and "-> safe_stop" in log.read_text()),
            90,
            what="the controller's safe stop",
        )
        assert graph.poll() is None, (tmp_path / "graph.out").read_text()[-3000:]
        n0 = len(applied)
        wait_for(  # a few answers in safe stop, applied by the board
            lambda: sum(_is_safe(a) for a in applied[n0:]) >= 3,
            30,
            what="three safe frames applied after the safe stop",
        )
    finally:
        if graph is not None and graph.poll() is None:
            graph.send_signal(signal.SIGINT)
            graph.wait(60)
        emu.send_signal(signal.SIGINT)
        emu.wait(20)
        out.close()
    text = (tmp_path / "graph.out").read_text()
    assert graph.returncode == 130, text[-3000:]  # stopped by Ctrl-C, every node cleanly
    assert "wbrd_camera" not in text  # no camera node: the emulator measures
    assert "ignored SIGINT" not in text, text[-3000:]
    ctrl = (tmp_path / "logs" / "wbrd_controller.log").read_text()
    assert re.search(
        r"-> safe_stop at t=[0-9.]+: stall: joint_[1-5] at duty [+-]\d+ \(>= \d+ counts\) for [0-9.]+ s",
        ctrl,
    ), ctrl
    # the board drove the gait's duties, then the safe stop's: PWM 0, both pumps holding
    enabled = [a for a in applied if a.get("enable")]
    assert any(any(a["duty"]) for a in enabled), applied[-5:]
    assert enabled[-1]["duty"] == [0] * 5 and enabled[-1]["pumps"] == [1, 1]
    # the recorded run: one actuation per measurement, each frame applied by the board,
    # and the joint model moved (the gait lifted the free side before the floor stopped it)
    (bag,) = sorted((tmp_path / "bags").iterdir())
    topics = {}
    for m in read_messages(bag):
        topics.setdefault(m.topic, []).append(m)
    meas = [deserialize_message(m.data, JointState) for m in topics["/wbrd/joint_states"]]
    acts = Counter(
        _ns(deserialize_message(m.data, Actuation).header.stamp) for m in topics["/wbrd/actuation"]
    )
    states = [deserialize_message(m.data, BoardState) for m in topics["/wbrd/board/state"]]
    stamps = [_ns(j.header.stamp) for j in meas]
    inner = [t for t in stamps if min(acts) <= t <= max(acts)]
    assert len(inner) >= 40, len(
        inner
    )  # > 2 s at 20 Hz (the stall guard trips 2.5 s into the phase: 61 measured)
    assert [t for t in inner if acts[t] != 1] == []
    reported = {_ns(s.applied_stamp) for s in states}
    # telemetry names the frame it applied: every measurement between the first and the last
    # one the board reported (before: the bridge's reader matching the controller's writer at
    # start; after: the graph's Ctrl-C). Measured 22 Dec 2026 on a clean clone: 67 measurements,
    # 4 before and 5 after, the 58 between them all named (the earlier bound, 90 % of all 67,
    # failed on those edges once the stall guard made the run 2.5 s long)
    named = [t in reported for t in inner]
    assert True in named, named
    first, last = named.index(True), len(named) - 1 - named[::-1].index(True)
    assert all(named[first : last + 1]) and last - first + 1 >= 30, "".join("1" if n else "0" for n in named)
    assert max(abs(v) for j in meas for v in j.position) > 0.01  # rad
