"""Recording (MCAP in rosbag2's layout) and rosbag-style replay."""

import time

import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.duration import Duration
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

from graph_util import NodeProcess, node_args, ramp_joint_state, wait_for
from wbrd_bag.bag_reader import read_messages
from wbrd_bag.bag_writer import BagWriter, qos_yaml
from wbrd_bag.schema import message_definition
from wbrd_common import ros as wros

_js = ramp_joint_state  # measurement k: stamp 0.05 k s, every joint at 0.01 k rad


def test_rosbag2_mcap_layout(tmp_path):
    bag = BagWriter(tmp_path / "run")
    bag.add_topic("/wbrd/joint_states", "sensor_msgs/msg/JointState", qos_yaml())
    for k in range(20):
        bag.write(
            "/wbrd/joint_states",
            serialize_message(_js(k)),
            1_000_000_000 + k * 50_000_000,
            999_000_000 + k * 50_000_000,
        )
    bag.close()
    files = list((tmp_path / "run").iterdir())
    assert sorted(f.name for f in files) == ["metadata.yaml", "run_0.mcap"]
    with open(tmp_path / "run" / "run_0.mcap", "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        assert header.profile == "ros2"
        summary = reader.get_summary()
        (schema,) = summary.schemas.values()
        assert schema.name == "sensor_msgs/msg/JointState" and schema.encoding == "ros2msg"
        assert (
            "MSG: std_msgs/Header" in schema.data.decode()
            and "MSG: builtin_interfaces/Time" in schema.data.decode()
        )
        (channel,) = summary.channels.values()
        assert channel.message_encoding == "cdr"
        assert set(channel.metadata) == {"offered_qos_profiles", "topic_type_hash"}
        assert channel.metadata["topic_type_hash"].startswith("RIHS01_")
        assert yaml.safe_load(channel.metadata["offered_qos_profiles"])[0]["reliability"] == "reliable"
        assert summary.statistics.message_count == 20
        decoded = list(reader.iter_decoded_messages())
        assert [round(m.decoded_message.position[0], 6) for m in decoded] == [
            round(0.01 * k, 6) for k in range(20)
        ]
        assert decoded[3].message.log_time - decoded[3].message.publish_time == 1_000_000
        meta = list(reader.iter_metadata())
        assert meta[0].name == "rosbag2" and "serialized_metadata" in meta[0].metadata
    info = yaml.safe_load((tmp_path / "run" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["storage_identifier"] == "mcap" and info["message_count"] == 20
    assert info["topics_with_message_count"][0]["message_count"] == 20


def test_killed_recorder_keeps_what_was_flushed(tmp_path):
    """No close(): as after SIGKILL. What was flushed before must stay readable."""
    bag = BagWriter(tmp_path / "run", flush_period=0.0)
    bag.add_topic("/wbrd/joint_states", "sensor_msgs/msg/JointState", qos_yaml())
    for k in range(10):
        bag.write("/wbrd/joint_states", serialize_message(_js(k)), 10 + k)
    # the object is abandoned here, never closed
    msgs = list(read_messages(tmp_path / "run"))
    assert len(msgs) == 10
    assert deserialize_message(msgs[-1].data, JointState).position[0] == pytest.approx(0.09)


def test_schema_text_for_nested_types():
    text = message_definition("diagnostic_msgs/msg/DiagnosticArray")
    assert text.count("=" * 80 + "\nMSG: ") == 4  # Header, Time, DiagnosticStatus, KeyValue


@pytest.mark.graph
def test_record_then_replay_across_processes(domain, ros, tmp_path):
    """The recorder (its own process) records what this process publishes; the player
    (another process) replays it and the same messages arrive again, in order."""
    rec = NodeProcess(
        "wbrd_bag",
        "wbrd_recorder",
        node_args("wbrd_recorder", "-p", f"output_dir:={tmp_path}", "-p", "bag_name:=gait"),
        domain,
        tmp_path,
    )
    pub = wros.create_pub(ros.node, "joint_states")
    try:
        wait_for(lambda: pub.get_subscription_count() >= 1, 30, ros.spin, "recorder subscription")
        # matched on this side; give the recorder's side the same (DDS matching is not symmetric)
        end = time.monotonic() + 0.5
        while time.monotonic() < end:
            ros.spin(0.05)
        for k in range(30):  # at the graph's rate, 20 Hz
            pub.publish(_js(k))
            end = time.monotonic() + 0.05
            while time.monotonic() < end:
                ros.spin(0.01)
        # every sample acknowledged by the recorder's reader: in its queue (its stop drains it)
        assert pub.wait_for_all_acked(Duration(seconds=20))
    finally:
        assert rec.stop() == 0, rec.log()
    got = [
        deserialize_message(m.data, JointState)
        for m in read_messages(tmp_path / "gait")
        if m.topic == "/wbrd/joint_states"
    ]
    assert [round(m.position[0], 6) for m in got] == [round(0.01 * k, 6) for k in range(30)]

    received = []
    q = wros.reader_qos("joint_states")
    q.depth = 1000  # this test node spins slower than the player publishes
    sub = ros.node.create_subscription(
        JointState, "joint_states", lambda m: received.append(m.position[0]), q
    )
    player = NodeProcess(
        "wbrd_bag",
        "wbrd_player",
        node_args(
            "wbrd_player",
            "-p",
            f"bag:={tmp_path / 'gait'}",
            "-p",
            "rate:=5.0",
            "-p",
            "wait_for:=node:wbrd_test",
            "-p",
            "wait_timeout:=30.0",
        ),
        domain,
        tmp_path,
    )
    try:
        wait_for(lambda: len(received) >= 30 or player.proc.poll() is not None, 60, ros.spin, "replay")
        wait_for(lambda: player.proc.poll() is not None, 30, ros.spin, "player exit")
        assert player.proc.returncode == 0, player.log()
    finally:
        player.stop()
    ros.node.destroy_subscription(sub)
    assert [round(x, 6) for x in received] == [round(0.01 * k, 6) for k in range(30)]
