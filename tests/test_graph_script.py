"""The graph script ros2_ws/wbrd_graph.sh: usage errors, clean stop, crash handling."""
import os
import shutil
import signal
import subprocess
import time

import pytest

from graph_util import ROOT, ros_env, wait_for

SCRIPT = ROOT / "ros2_ws" / "wbrd_graph.sh"


def _run(*args, timeout=30):
    return subprocess.run(["bash", str(SCRIPT), *args], capture_output=True, text=True, timeout=timeout,
                          env=ros_env(0))


def test_unknown_mode_prints_usage_and_exits_2():
    r = _run("fly")
    assert r.returncode == 2
    assert "unknown mode 'fly'" in r.stderr and "usage:" in r.stderr


@pytest.mark.parametrize("args,msg", [
    (["hw"], "needs --port"),
    (["hw", "--port", "/dev/does-not-exist"], "does not exist"),
    (["replay"], "needs --bag"),
    (["sim", "--controller", "lqr"], "--controller must be"),
    (["sim", "--cycles", "two"], "--cycles must be"),
    (["sim", "--bogus"], "unknown option"),
])
def test_bad_arguments_exit_2(args, msg):
    r = _run(*args)
    assert r.returncode == 2, r.stderr
    assert msg in r.stderr and "usage:" in r.stderr


def _own_config(tmp_path):
    """A private copy of config/, so this run's node command lines are unique."""
    cfg = tmp_path / "config"
    shutil.copytree(ROOT / "config", cfg)
    return cfg


def _node_pids(marker: str):
    out = subprocess.run(["pgrep", "-f", marker], capture_output=True, text=True).stdout.split()
    return [int(p) for p in out]


def _start_graph(tmp_path, *args, domain):
    cfg = _own_config(tmp_path)
    env = ros_env(domain, {"WBRD_CONFIG_DIR": str(cfg)})
    proc = subprocess.Popen(["bash", str(SCRIPT), "sim", "--no-record", "--measurement", "joint_states",
                             "--no-exit-when-done", "--log-dir", str(tmp_path / "logs"), *args],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    marker = str(cfg / "robot.yaml")
    wait_for(lambda: len(_node_pids(marker)) >= 2 or proc.poll() is not None, 60, what="nodes to start")
    return proc, marker


@pytest.mark.graph
def test_sigterm_stops_every_node(tmp_path, domain):
    proc, marker = _start_graph(tmp_path, domain=domain)
    assert proc.poll() is None, proc.stdout.read()
    pids = _node_pids(marker)
    assert len(pids) >= 2
    time.sleep(2.0)  # let the nodes finish starting up
    proc.send_signal(signal.SIGTERM)
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 143, out
    assert "stopping the graph" in out
    assert _node_pids(marker) == [], f"node processes left behind:\n{out}"


@pytest.mark.graph
def test_crashed_node_stops_the_script_and_is_named(tmp_path, domain):
    proc, marker = _start_graph(tmp_path, domain=domain)
    time.sleep(2.0)
    sim = [p for p in _node_pids(marker)
           if "wbrd_sim" in open(f"/proc/{p}/cmdline").read().split("\0")[1]]
    assert sim, "wbrd_sim not found"
    os.kill(sim[0], signal.SIGKILL)
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode != 0
    assert "node wbrd_sim exited with code" in out, out
    assert _node_pids(marker) == [], f"node processes left behind:\n{out}"


@pytest.mark.graph
def test_duration_limit_stops_the_graph_cleanly(tmp_path, domain):
    t0 = time.monotonic()
    proc, marker = _start_graph(tmp_path, "--duration", "5", domain=domain)
    out, _ = proc.communicate(timeout=90)
    assert proc.returncode == 0, out
    assert "--duration 5 s reached" in out
    assert time.monotonic() - t0 >= 5.0
    assert _node_pids(marker) == []


@pytest.mark.graph
def test_replay_mode_plays_a_recorded_gait_back(tmp_path, domain):
    """bags/gait_hadrc_1cycle (a recorded twin walk) replayed by the graph script and
    recorded again: the same joint states arrive, in order."""
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    from wbrd_bag.bag_reader import read_messages

    fixture = ROOT / "bags" / "gait_hadrc_1cycle"
    r = subprocess.run(["bash", str(SCRIPT), "replay", "--bag", str(fixture), "--rate", "4",
                        "--bag-dir", str(tmp_path / "bags"), "--log-dir", str(tmp_path / "logs")],
                       capture_output=True, text=True, timeout=120, env=ros_env(domain))
    assert r.returncode == 0, r.stderr[-3000:]
    assert "wbrd_player finished" in r.stderr

    def positions(bag):
        return [tuple(deserialize_message(m.data, JointState).position)
                for m in read_messages(bag, topics=["/wbrd/joint_states"])]

    original = positions(fixture)
    (again,) = list((tmp_path / "bags").iterdir())
    replayed = positions(again)
    assert len(original) > 100
    assert replayed == original
