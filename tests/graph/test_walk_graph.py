"""End to end: the main job. The twin walks through the whole node graph (twin -> rendered
camera images -> vision node -> controller -> actuation -> twin), every node its
own process, every topic recorded to MCAP; then the recording is checked."""

from collections import Counter

import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String

from graph_util import run_walk
from wbrd_bag import report
from wbrd_bag.bag_reader import read_messages
from wbrd_common.config import load_robot
from wbrd_interfaces.msg import Actuation, BoardState

CYCLES = 1
# Tracking error of the walk (wbrd_bag.report: RMS of ||x - x*|| over the run, the twin's
# ground truth against the reference), measured 22 Dec 2026 with
#   ROS_DOMAIN_ID=181 bash ros2_ws/wbrd_graph.sh sim --cycles 1 --bag-dir DIR && .venv/lib/wbrd_bag/wbrd_report DIR/<bag>
# 0.01429 rad (the in-process runner's figure for the same walk: 0.01361, tests/lab); bound 1.5x.
MEASURED_RMS = 0.01429


def _stamp_of(t):
    return t.sec * 1_000_000_000 + t.nanosec


def _stamp(m):
    return _stamp_of(m.header.stamp)


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    out = tmp_path_factory.mktemp("walk")
    r = run_walk(
        "ros2_ws/wbrd_graph.sh", "sim", "--cycles", str(CYCLES), "--bag-dir", str(out / "bags"), out=out
    )
    bags = sorted((out / "bags").iterdir()) if (out / "bags").exists() else []
    return r, bags, out


def test_graph_finishes_the_gait(walk):
    r, bags, out = walk
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-4000:]
    assert "wbrd_controller finished" in r.stderr
    assert len(bags) == 1 and (bags[0] / "metadata.yaml").is_file()


def test_recorded_walk(walk):
    r, bags, _ = walk
    assert bags, r.stderr[-3000:]
    topics = {}
    for m in read_messages(bags[0]):
        topics.setdefault(m.topic, []).append(m)
    for t in (
        "camera/image_raw",
        "joint_states",
        "actuation",
        "board/state",
        "mode",
        "reference",
        "estimate",
        "sim/contact",
        "sim/joint_states",
        "sim/advance",
    ):
        assert f"/wbrd/{t}" in topics, f"nothing recorded on {t}"
    assert "/diagnostics" in topics and "/clock" in topics

    meas = [deserialize_message(m.data, JointState) for m in topics["/wbrd/joint_states"]]
    cmds = [deserialize_message(m.data, Actuation) for m in topics["/wbrd/actuation"]]
    boards = [deserialize_message(m.data, BoardState) for m in topics["/wbrd/board/state"]]
    truth = [deserialize_message(m.data, JointState) for m in topics["/wbrd/sim/joint_states"]]
    modes = [deserialize_message(m.data, String).data for m in topics["/wbrd/mode"]]
    advance = deserialize_message(topics["/wbrd/sim/advance"][-1].data, Float64).data

    # frame-driven lock-step: exactly one actuation per measurement message, stamped with it.
    # The twin re-sends a measurement (same stamp) whose answer did not come within
    # resend_after (a sample lost while DDS matches endpoints at start-up); the controller
    # answers a repeat with the same actuation. The measurement after the gait's end may go
    # unanswered: the controller exits.
    meas_stamps = Counter(_stamp(m) for m in meas)
    act_stamps = Counter(_stamp(c) for c in cmds)
    resent = sum(meas_stamps.values()) - len(meas_stamps)
    assert resent <= max(3, 0.05 * len(meas_stamps)), f"{resent} measurements re-sent"
    assert set(act_stamps) <= set(meas_stamps)
    # every measurement answered; one answer per copy the controller received (a copy that is
    # re-sent was lost once, before the endpoints had matched)
    assert all(1 <= act_stamps[k] <= meas_stamps[k] for k in act_stamps), "not one answer per measurement"
    assert len(act_stamps) >= len(meas_stamps) - 1
    assert all(c.enable and np.all(np.abs(np.asarray(c.duty)) <= 255) for c in cmds)
    # the twin applied each tick's answer exactly once, duties and pumps together (board/state)
    applied = Counter(_stamp_of(b.applied_stamp) for b in boards)
    assert set(applied) == set(act_stamps) and max(applied.values()) == 1
    by_stamp = {_stamp(c): c for c in cmds}
    for b in boards:
        c = by_stamp[_stamp_of(b.applied_stamp)]
        assert list(b.duty) == list(c.duty) and (b.rear_pump, b.front_pump) == (c.rear_pump, c.front_pump)

    # the hybrid cycle happened, without a safe stop
    assert "a" in modes and "b" in modes and "safe_stop" not in modes, modes
    # it walked toward +x
    assert advance >= 0.09 * CYCLES, f"advanced {advance:.3f} m in {CYCLES} cycle(s)"

    # Table 1 limits never crossed in the twin
    robot = load_robot()
    q = np.array([t.position for t in truth])
    assert np.all(q <= robot.upper) and np.all(q >= robot.lower)

    # the vision node's angles agree with the twin's ground truth at the same stamps
    gt = {_stamp(t): np.array(t.position) for t in truth}
    err = [np.array(m.position) - gt[_stamp(m)] for m in meas if _stamp(m) in gt]
    err = np.array(err)
    valid = np.isfinite(err)
    assert valid.mean() > 0.95
    assert np.sqrt(np.mean(err[valid] ** 2)) < np.deg2rad(1.0)


def test_the_walk_tracks_its_reference_within_its_measured_figure(walk):
    _, bags, _ = walk
    assert bags
    s = report.summarise(report.load_run(bags[0]))
    rms = s["rms_error_rad"]
    print(f"graph walk: rms {rms:.5f} rad (measured {MEASURED_RMS}, bound x1.5)")
    assert s["measured_from"] == "sim/joint_states"  # against the twin's ground truth
    assert 0.5 * MEASURED_RMS <= rms <= 1.5 * MEASURED_RMS


def test_independent_reader_decodes_our_types(walk):
    """rosbags (not our reader, not rclpy) decodes the wbrd_interfaces messages from the
    bag's own ros2msg schemas."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    _, bags, _ = walk
    ours = {
        "/wbrd/actuation": "wbrd_interfaces/msg/Actuation",
        "/wbrd/board/state": "wbrd_interfaces/msg/BoardState",
        "/wbrd/sim/contact": "wbrd_interfaces/msg/Contact",
    }
    counts = {t: 0 for t in ours}
    with AnyReader([bags[0]], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        conns = [c for c in reader.connections if c.topic in ours]
        assert {c.topic: c.msgtype for c in conns} == ours
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            counts[conn.topic] += 1
            if conn.topic == "/wbrd/actuation":
                assert len(msg.duty) == 5 and msg.enable
    ours_py = Counter(m.topic for m in read_messages(bags[0]) if m.topic in ours)
    assert counts == dict(ours_py) and min(counts.values()) > 100
