"""The rosbag-style player across processes: it waits for the subscribers it is told to wait
for (the recorder, a slow-to-appear node), never just any; options and services; --clock."""

import subprocess
import time

import pytest
from bag_testdata import gait_like_bag, index_of
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from graph_util import NodeProcess, executable, node_args, ros_env, wait_for
from wbrd_bag.bag_reader import read_messages
from wbrd_interfaces.srv import Seek, SetRate

pytestmark = pytest.mark.graph
N = 40


def _player(domain, tmp_path, bag, *params):
    args = ["-p", f"bag:={bag}"]
    for p in params:
        args += ["-p", p]
    return NodeProcess("wbrd_bag", "wbrd_player", node_args("wbrd_player", *args), domain, tmp_path)


def _sub(ros, topic, got):
    q = QoSProfile(depth=1000)
    return ros.node.create_subscription(JointState, topic, lambda m: got.append(index_of(m.position[0])), q)


def _finish(ros, player, timeout=60):
    wait_for(lambda: player.proc.poll() is not None, timeout, ros.spin, "player exit")
    for _ in range(10):
        ros.spin(0.02)
    assert player.proc.returncode == 0, player.log()


def test_recorder_on_and_a_slow_subscriber_20_runs_nothing_lost(domain, ros, tmp_path):
    """20 replays in a row with the recorder running, and a subscriber (a fresh node per run)
    that appears 0 to 3 s after the player started: every message reaches both, in order."""
    import rclpy

    bag = gait_like_bag(tmp_path / "src", N)
    rec = NodeProcess(
        "wbrd_bag",
        "wbrd_recorder",
        node_args(
            "wbrd_recorder",
            "-p",
            f"output_dir:={tmp_path}",
            "-p",
            "bag_name:=rec",
            "-p",
            "parameters_of:=\"\"",
        ),
        domain,
        tmp_path,
    )
    try:
        for run in range(20):
            got = []
            player = _player(
                domain,
                tmp_path,
                bag,
                "rate:=20.0",
                f"wait_for:=\"node:wbrd_recorder=all,node:late_{run}\"",
                "wait_timeout:=60.0",
            )
            late = time.monotonic() + (run % 5) * 0.75  # the slow subscriber: 0 .. 3 s late
            while time.monotonic() < late:
                ros.spin(0.05)
            node = rclpy.create_node(f"late_{run}", namespace="/wbrd", context=ros.context)
            ros.executor.add_node(node)
            node.create_subscription(
                JointState,
                "joint_states",
                lambda m, got=got: got.append(index_of(m.position[0])),
                QoSProfile(depth=1000),
            )
            _finish(ros, player)
            ros.executor.remove_node(node)
            node.destroy_node()
            assert got == list(range(N)), f"run {run}: {len(got)} of {N}: {got}\n{player.log()}"
    finally:
        assert rec.stop() == 0, rec.log()
    recorded = [
        index_of(_pos0(m)) for m in read_messages(tmp_path / "rec") if m.topic == "/wbrd/joint_states"
    ]
    assert recorded == list(range(N)) * 20


def _pos0(m):
    from rclpy.serialization import deserialize_message

    return deserialize_message(m.data, JointState).position[0]


def test_wait_for_times_out_with_a_clear_exit(domain, tmp_path):
    bag = gait_like_bag(tmp_path / "src", 5)
    out = subprocess.run(
        [
            str(executable("wbrd_bag", "wbrd_player")),
            *node_args(
                "wbrd_player",
                "-p",
                f"bag:={bag}",
                "-p",
                "wait_for:=topic:nobody_listens=1",
                "-p",
                "wait_timeout:=1.0",
            ),
        ],
        env=ros_env(domain),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 4, out.stdout + out.stderr
    assert "waited 1 s for: topic /wbrd/nobody_listens (0/1 subscribers)" in out.stdout


def test_topics_exclude_remap_offset_duration(domain, ros, tmp_path):
    bag = gait_like_bag(tmp_path / "src", N, ("joint_states", "reference"))
    got, other = [], []
    subs = [_sub(ros, "replayed", got), _sub(ros, "reference", other), _sub(ros, "joint_states", other)]
    player = _player(
        domain,
        tmp_path,
        bag,
        "rate:=10.0",
        "topics:=\"joint_states|reference\"",
        "exclude:=reference",
        "remap:=\"/wbrd/joint_states:=/wbrd/replayed\"",
        "start_offset:=0.5",
        "duration:=1.0",
        "wait_for:=topic:replayed",
    )
    _finish(ros, player)
    for s in subs:
        ros.node.destroy_subscription(s)
    assert got == list(range(10, 31)) and other == []


def test_loop_plays_again(domain, ros, tmp_path):
    bag = gait_like_bag(tmp_path / "src", 10)
    got = []
    sub = _sub(ros, "joint_states", got)
    player = _player(domain, tmp_path, bag, "rate:=10.0", "loop:=true", "wait_for:=topic:joint_states")
    wait_for(lambda: len(got) >= 35, 60, ros.spin, "three loops")
    assert player.stop() == 0
    ros.node.destroy_subscription(sub)
    assert got[:30] == list(range(10)) * 3


def _call(ros, client, req, timeout=20):
    return ros.call(client, req, timeout)


def test_services_pause_resume_step_rate_seek(domain, ros, tmp_path):
    bag = gait_like_bag(tmp_path / "src", N)
    got = []
    sub = _sub(ros, "joint_states", got)
    player = _player(domain, tmp_path, bag, "start_paused:=true", "wait_for:=topic:joint_states")
    srv = {
        n: ros.node.create_client(t, f"/wbrd/wbrd_player/{n}")
        for n, t in (
            ("play_next", Trigger),
            ("pause", Trigger),
            ("resume", Trigger),
            ("set_rate", SetRate),
            ("seek", Seek),
        )
    }
    for _ in range(3):
        assert _call(ros, srv["play_next"], Trigger.Request()).success
    wait_for(lambda: len(got) >= 3, 20, ros.spin, "three stepped messages")
    # paused: nothing else comes. The condition: one more step's message arrives next, as 3
    # (the player's samples reach us in order, so one published while paused would come first)
    assert _call(ros, srv["play_next"], Trigger.Request()).success
    wait_for(lambda: len(got) >= 4, 20, ros.spin, "the fourth stepped message")
    assert got == [0, 1, 2, 3]
    assert not _call(ros, srv["set_rate"], SetRate.Request(rate=-1.0)).success
    assert _call(ros, srv["set_rate"], SetRate.Request(rate=20.0)).success
    assert not _call(ros, srv["seek"], Seek.Request(offset=100.0)).success
    assert _call(ros, srv["seek"], Seek.Request(offset=1.0)).success
    assert _call(ros, srv["resume"], Trigger.Request()).success
    _finish(ros, player)
    ros.node.destroy_subscription(sub)
    assert got == [0, 1, 2, 3] + list(range(20, N))


def test_clock_drives_a_sim_time_node(domain, ros, tmp_path):
    """With clock the player publishes /clock from the bag's time; a node on use_sim_time
    (this test's node) then reads the bag's time from its own clock."""
    from bag_testdata import T0

    bag = gait_like_bag(tmp_path / "src", N)
    ros.node.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])
    seen = []
    sub = ros.node.create_subscription(
        JointState,
        "joint_states",
        lambda m: seen.append(ros.node.get_clock().now().nanoseconds),
        QoSProfile(depth=1000),
    )
    player = _player(domain, tmp_path, bag, "rate:=4.0", "clock:=true", "wait_for:=topic:joint_states")
    _finish(ros, player)
    ros.node.destroy_subscription(sub)
    assert len(seen) == N
    end = T0 + int((N - 1) * 0.05e9)
    assert all(T0 <= t <= end for t in seen), (seen[0], seen[-1])
    assert seen == sorted(seen) and seen[-1] - seen[0] >= 0.9 * (end - T0)
