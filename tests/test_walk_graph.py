"""End to end: the main job. The twin walks through the whole node graph (twin -> rendered
camera images -> vision node -> controller -> command + pumps -> twin), every node its
own process, every topic recorded to MCAP; then the recording is checked."""
import subprocess

import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String

from graph_util import ROOT, ros_env
from wbrd_bag.bag_reader import read_messages
from wbrd_common.config import load_robot

CYCLES = 1


def _stamp(m):
    return m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    out = tmp_path_factory.mktemp("walk")
    env = ros_env(0)
    env.pop("ROS_DOMAIN_ID")  # the script picks its own
    r = subprocess.run(["bash", str(ROOT / "ros2_ws" / "wbrd_graph.sh"), "sim", "--cycles", str(CYCLES),
                        "--bag-dir", str(out / "bags"), "--log-dir", str(out / "logs")],
                       capture_output=True, text=True, timeout=900, env=env)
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
    for t in ("camera/image_raw", "joint_states", "command", "pumps", "mode", "reference", "estimate",
              "contact", "sim/joint_states", "sim/advance"):
        assert f"/wbrd/{t}" in topics, f"nothing recorded on {t}"
    assert "/diagnostics" in topics and "/clock" in topics

    meas = [deserialize_message(m.data, JointState) for m in topics["/wbrd/joint_states"]]
    cmds = [deserialize_message(m.data, JointState) for m in topics["/wbrd/command"]]
    truth = [deserialize_message(m.data, JointState) for m in topics["/wbrd/sim/joint_states"]]
    modes = [deserialize_message(m.data, String).data for m in topics["/wbrd/mode"]]
    advance = deserialize_message(topics["/wbrd/sim/advance"][-1].data, Float64).data

    # frame-driven lock-step: one command per measurement, stamped with it
    meas_stamps = {_stamp(m) for m in meas}
    assert len(cmds) >= 0.98 * len(meas)
    assert all(_stamp(c) in meas_stamps for c in cmds)
    assert all(np.all(np.abs(c.effort) <= 255) for c in cmds)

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
