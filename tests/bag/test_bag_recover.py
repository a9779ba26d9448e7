"""Crash-safe recording: a recorder killed mid-run (SIGKILL) loses at most one flush period,
`wbrd_bag recover` makes the bag whole for independent readers (rosbags, the mcap library),
bags split by duration/size, and a disk-full or unwritable folder is one clear line."""

import signal
import subprocess
import time

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from rosbags.rosbag2 import Reader as RosbagsReader
from rosbags.typesys import Stores, get_typestore
from wbrd_lab.redrive import _Encoders, _joint_state

from graph_util import NodeProcess, executable, node_args, ramp_joint_state, ros_env, run_json, wait_for
from wbrd_bag.bag_reader import read_messages
from wbrd_bag.bag_writer import BagWriter, qos_yaml
from wbrd_bag.recover import is_complete, recover
from wbrd_common import ros as wros

_js = ramp_joint_state  # measurement k: stamp 0.05 k s, every joint at 0.01 k rad


_ENC = _Encoders()


def _raw(k):
    """Measurement k as CDR bytes (mcap-ros2's encoder: rclpy's serialize_message leaves
    trailing bytes that strict readers such as rosbags reject)."""
    return _ENC.encode("sensor_msgs/msg/JointState", _joint_state(0.05 * k, position=np.full(5, 0.01 * k)))


def _rosbags_read_all(folder):
    """Every message through rosbags (an independent reader), deserialized."""
    ts = get_typestore(Stores.ROS2_JAZZY)
    out = []
    with RosbagsReader(folder) as r:
        for conn, t, raw in r.messages():
            out.append((conn.topic, t, ts.deserialize_cdr(raw, conn.msgtype)))
        assert r.message_count == len(out)
    return out


@pytest.mark.graph
def test_sigkill_mid_run_then_recover_loses_under_one_second(domain, ros, tmp_path):
    rec = NodeProcess(
        "wbrd_bag",
        "wbrd_recorder",
        node_args(
            "wbrd_recorder",
            "-p",
            f"output_dir:={tmp_path}",
            "-p",
            "bag_name:=run",
            "-p",
            "parameters_of:=\"\"",
        ),
        domain,
        tmp_path,
    )
    pub = wros.create_pub(ros.node, "joint_states")
    wait_for(lambda: pub.get_subscription_count() >= 1, 30, ros.spin, "recorder subscription")
    end = time.monotonic() + 1.0
    while time.monotonic() < end:
        ros.spin(0.05)
    k = 0
    t_end = time.monotonic() + 4.0
    while time.monotonic() < t_end:  # 20 Hz, like the graph
        pub.publish(_js(k))
        k += 1
        nxt = time.monotonic() + 0.05
        while time.monotonic() < nxt:
            ros.spin(0.01)
    # metadata.yaml is there and current while recording (not only at the end)
    meta = yaml.safe_load((tmp_path / "run" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["relative_file_paths"] == ["run_0.mcap"] and meta["message_count"] > 40
    k_kill = k  # messages 0 .. k_kill - 1 were published before the kill
    rec.proc.send_signal(signal.SIGKILL)  # mid-walk: publishing goes on below
    for _ in range(10):
        pub.publish(_js(k))
        k += 1
        ros.spin(0.05)
    rec.proc.wait(10)
    rec.stop()
    mcap = tmp_path / "run" / "run_0.mcap"
    assert not is_complete(mcap)
    with pytest.raises(Exception, match="magic"):
        _rosbags_read_all(tmp_path / "run")  # what users hit before: "File end magic is invalid"

    report, out = run_json(
        [executable("wbrd_bag", "wbrd_bag"), "recover", tmp_path / "run"], timeout=60, env=ros_env(domain)
    )
    assert report["files"][0]["action"].startswith("rewritten")
    assert is_complete(mcap) and (tmp_path / "run" / "run_0.mcap.torn").is_file()

    msgs = _rosbags_read_all(tmp_path / "run")
    ks = [round(m.position[0] / 0.01) for topic, _, m in msgs if topic == "/wbrd/joint_states"]
    assert ks == list(range(len(ks)))  # whole and in order from the first message
    lost = k_kill - len(ks)
    print(f"recovered {len(ks)} of the {k_kill} messages sent before the kill; lost {lost}")
    # config/recorder.yaml: a killed recorder loses at most flush_period = 0.5 s, 10 messages
    # at 20 Hz; bound: 20 (twice the period, a margin for the kill landing mid-flush)
    assert 0 <= lost <= 20
    # the mcap library reads it whole too (summary, statistics)
    with open(mcap, "rb") as fh:
        r = make_reader(fh)
        assert r.get_summary().statistics.message_count == len(msgs)
        assert sum(1 for _ in r.iter_messages()) == len(msgs)
    meta = yaml.safe_load((tmp_path / "run" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == len(msgs)


def test_recover_keeps_every_flushed_chunk_of_a_torn_file(tmp_path):
    bag = BagWriter(tmp_path / "b", flush_period=1e9, compression="zstd")
    bag.add_topic("/wbrd/joint_states", "sensor_msgs/msg/JointState", qos_yaml())
    for k in range(30):
        bag.write("/wbrd/joint_states", _raw(k), 10**9 + k * 50_000_000)
        if k % 10 == 9:
            bag.flush()
    for k in range(30, 35):  # in the chunk in progress when the writer dies: lost
        bag.write("/wbrd/joint_states", _raw(k), 10**9 + k * 50_000_000)
    with open(tmp_path / "b" / "b_0.mcap", "ab") as fh:  # a chunk cut by the kill
        fh.write(b"\x06" + (5000).to_bytes(8, "little") + b"\x00" * 100)
    recover(tmp_path / "b", backup=False)
    assert not (tmp_path / "b" / "b_0.mcap.torn").exists()
    got = _rosbags_read_all(tmp_path / "b")
    assert [round(m.position[0] / 0.01) for _, _, m in got] == list(range(30))
    assert recover(tmp_path / "b")["files"][0]["action"] == "kept (complete)"


def test_split_by_duration_and_size(tmp_path):
    bag = BagWriter(tmp_path / "d", max_duration=1.0)
    bag.add_topic("/wbrd/joint_states", "sensor_msgs/msg/JointState", qos_yaml())
    for k in range(60):  # 3 s of log time at 20 Hz
        bag.write("/wbrd/joint_states", _raw(k), 10**9 + k * 50_000_000)
    bag.close()
    meta = yaml.safe_load((tmp_path / "d" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["relative_file_paths"] == ["d_0.mcap", "d_1.mcap", "d_2.mcap"]
    assert [f["message_count"] for f in meta["files"]] == [20, 20, 20]
    got = _rosbags_read_all(tmp_path / "d")
    assert [round(m.position[0] / 0.01) for _, _, m in got] == list(range(60))

    bag = BagWriter(tmp_path / "s", max_size=20_000, compression="none", flush_period=0.0)
    bag.add_topic("/wbrd/joint_states", "sensor_msgs/msg/JointState", qos_yaml())
    for k in range(200):
        bag.write("/wbrd/joint_states", _raw(k), 10**9 + k * 50_000_000)
    bag.close()
    files = sorted((tmp_path / "s").glob("*.mcap"))
    assert len(files) >= 3 and all(f.stat().st_size < 40_000 for f in files)
    assert len(list(read_messages(tmp_path / "s"))) == 200
    assert len(_rosbags_read_all(tmp_path / "s")) == 200


def _recorder_run(tmp_path, domain, output_dir, on_failure, publish=None, timeout=30):
    """Start a recorder writing into output_dir; return (exit code or None if still running, stderr)."""
    env = ros_env(domain)
    proc = subprocess.Popen(
        [
            str(executable("wbrd_bag", "wbrd_recorder")),
            *node_args(
                "wbrd_recorder",
                "-p",
                f"output_dir:={output_dir}",
                "-p",
                "bag_name:=run",
                "-p",
                f"on_failure:={on_failure}",
                "-p",
                "parameters_of:=\"\"",
            ),
        ],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        if publish is not None:
            publish(proc)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.send_signal(signal.SIGINT)
            proc.wait(10)
            return None, proc.stderr.read()
        return proc.returncode, proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()


@pytest.mark.graph
def test_unwritable_folder_is_one_clear_line(domain, tmp_path):
    code, err = _recorder_run(tmp_path, domain, "/proc/wbrd_no_such_place", "stop")
    lines = [l for l in err.splitlines() if l.strip()]
    assert code == 5
    assert len(lines) == 1 and "recording failed" in lines[0] and "/proc/wbrd_no_such_place" in lines[0], err
    assert "Traceback" not in err


@pytest.mark.graph
def test_disk_full_mid_run_one_line_and_the_documented_choice(domain, ros, tmp_path):
    """A 300 kB tmpfs fills up while recording: one line; 'stop' exits 5 (the graph stops),
    'continue' keeps running (the walk goes on) and keeps the flushed part readable."""
    mnt = tmp_path / "small"
    mnt.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=300k", "tmpfs", str(mnt)]).returncode != 0:
        pytest.skip("cannot mount a small tmpfs here (needs root)")
    try:
        pub = wros.create_pub(ros.node, "joint_states")

        def flood(proc):
            wait_for(lambda: pub.get_subscription_count() >= 1, 30, ros.spin, "recorder subscription")
            msg = wros.joint_state(wros.sec_to_stamp(0.0), position=np.random.default_rng(0).normal(size=5))
            for k in range(3000):  # ~2 kB of random text each: zstd cannot squeeze it below 300 kB
                msg.name = [np.random.default_rng(k * 5 + i).bytes(200).hex() for i in range(5)]
                pub.publish(msg)
                ros.spin(0.001)
                if proc.poll() is not None:
                    break

        for choice, want in (("stop", 5), ("continue", None)):
            out = mnt / choice
            code, err = _recorder_run(tmp_path, domain, out, choice, publish=flood, timeout=8)
            lines = [
                l
                for l in err.splitlines()
                if l.startswith("[wbrd_recorder]") or "Traceback" in l or "Error" in l
            ]
            assert code == want, err
            assert len(lines) == 1 and "No space left on device" in lines[0], err
            assert ("stopping the graph" in lines[0]) == (choice == "stop")
            for f in out.glob("run/*.mcap"):
                f.unlink()  # free the tmpfs for the next choice
    finally:
        subprocess.run(["umount", str(mnt)])
