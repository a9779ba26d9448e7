"""The graph script ros2_ws/wbrd_graph.sh (which execs wbrd_launch.launcher): usage errors,
--dry-run, clean stop, crash handling, and no orphans (kill -9, terminal closed)."""

import fcntl
import os
import shlex
import shutil
import signal
import subprocess
import termios
import threading
import time

import pytest

from graph_util import CONFIG, NO_DDS, ROOT, VENV, ros_env, start_graph, wait_for, wait_nodes_up

SCRIPT = ROOT / "ros2_ws" / "wbrd_graph.sh"
SIM_NODES = ("wbrd_sim", "wbrd_controller")  # sim --no-record --measurement joint_states
FULL_SIM_NODES = (*SIM_NODES, "wbrd_camera", "wbrd_recorder")


def _run(*args, timeout=30):
    return subprocess.run(
        ["bash", str(SCRIPT), *args], capture_output=True, text=True, timeout=timeout, env=ros_env(NO_DDS)
    )


def test_unknown_mode_prints_usage_and_exits_2():
    r = _run("fly")
    assert r.returncode == 2
    assert "unknown mode 'fly'" in r.stderr and "usage:" in r.stderr


@pytest.mark.parametrize(
    "args,msg",
    [
        (["hw"], "needs --port"),
        (["hw", "--port", "/dev/does-not-exist"], "does not exist"),
        (["replay"], "needs --bag"),
        (["sim", "--controller", "lqr"], "--controller must be"),
        (["sim", "--cycles", "two"], "--cycles must be"),
        (["sim", "--bogus"], "unknown option"),
    ],
)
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
    proc = start_graph(
        "sim",
        "--no-record",
        "--measurement",
        "joint_states",
        "--no-exit-when-done",
        *args,
        log_dir=tmp_path / "logs",
        env=env,
    )
    marker = str(cfg / "robot.yaml")
    wait_nodes_up(domain, SIM_NODES, 60, alive=lambda: proc.poll() is None)
    return proc, marker


def _kill(proc) -> None:
    """A failed test must not leave its graph running (it loads the box for every later
    test): SIGKILL to the launcher; PR_SET_PDEATHSIG and the lifelines stop its nodes."""
    if proc.poll() is None:
        proc.kill()
        proc.wait(30)


@pytest.mark.graph
def test_sigterm_stops_every_node(tmp_path, domain):
    proc, marker = _start_graph(tmp_path, domain=domain)
    try:
        assert proc.poll() is None, proc.stdout.read()
        pids = _node_pids(marker)
        assert len(pids) >= 2
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=60)
    finally:
        _kill(proc)
    assert proc.returncode == 143, out
    assert "stopping the graph" in out
    assert _node_pids(marker) == [], f"node processes left behind:\n{out}"


@pytest.mark.graph
def test_crashed_node_stops_the_script_and_is_named(tmp_path, domain):
    proc, marker = _start_graph(tmp_path, domain=domain)
    try:
        sim = [
            p for p in _node_pids(marker) if "wbrd_sim" in open(f"/proc/{p}/cmdline").read().split("\0")[1]
        ]
        assert sim, "wbrd_sim not found"
        os.kill(sim[0], signal.SIGKILL)
        out, _ = proc.communicate(timeout=60)
    finally:
        _kill(proc)
    assert proc.returncode != 0
    assert "node wbrd_sim exited with code" in out, out
    assert _node_pids(marker) == [], f"node processes left behind:\n{out}"


@pytest.mark.graph
def test_duration_limit_stops_the_graph_cleanly(tmp_path, domain):
    proc, marker = _start_graph(tmp_path, "--duration", "5", domain=domain)
    try:
        out, _ = proc.communicate(timeout=90)
    finally:
        _kill(proc)
    assert proc.returncode == 0, out
    assert "--duration 5 s reached" in out  # the launcher's own clock said so
    assert _node_pids(marker) == []


@pytest.mark.graph
def test_replay_mode_plays_a_recorded_gait_back(tmp_path, domain):
    """bags/gait_hadrc_1cycle (a recorded twin walk) replayed by the graph script and
    recorded again: the same joint states arrive, in order."""
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    from wbrd_bag.bag_reader import read_messages

    fixture = ROOT / "bags" / "gait_hadrc_1cycle"
    r = subprocess.run(
        [
            "bash",
            str(SCRIPT),
            "replay",
            "--bag",
            str(fixture),
            "--rate",
            "4",
            "--bag-dir",
            str(tmp_path / "bags"),
            "--log-dir",
            str(tmp_path / "logs"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env=ros_env(domain),
    )
    assert r.returncode == 0, r.stderr[-3000:]
    assert "wbrd_player finished" in r.stderr

    def positions(bag):
        return [
            tuple(deserialize_message(m.data, JointState).position)
            for m in read_messages(bag, topics=["/wbrd/joint_states"])
        ]

    original = positions(fixture)
    (again,) = list((tmp_path / "bags").iterdir())
    replayed = positions(again)
    assert len(original) > 100
    assert replayed == original


# ------------------------------------------------------------------ --dry-run
def _commands(text):
    return [shlex.split(line) for line in text.splitlines() if line and not line.startswith("#")]


# The command lines each mode must start, written out by hand from the README's graph table
# and config/ (an independent statement of the plan, not graph_plan.command_lines() again):
# {lib} = .venv/lib, {cfg} = config/, {tmp} = the test's folder.
_NODE = "{lib}/%s --ros-args -r __ns:=/wbrd --params-file {cfg}/%s --params-file {cfg}/robot.yaml"
DRY_RUN = {
    "sim": [
        _NODE % ("wbrd_bag/wbrd_recorder", "recorder.yaml")
        + " -p use_sim_time:=true -p output_dir:={root}/bags/runs",
        _NODE % ("wbrd_control/wbrd_controller", "control.yaml")
        + " -p use_sim_time:=true -p controller:=pd -p cycles:=1 -p auto_start:=true -p exit_when_done:=true",
        _NODE % ("wbrd_vision/wbrd_camera", "vision.yaml") + " -p use_sim_time:=true -p source:=topic",
        _NODE % ("wbrd_sim/wbrd_sim", "sim.yaml")
        + " -p measurement:=image -p real_time_factor:=1.0 -p scenario:={cfg}/scenarios/gearbox.yaml",
    ],
    "hw": [
        _NODE % ("wbrd_bag/wbrd_recorder", "recorder.yaml") + " -p output_dir:={tmp}/bags",
        _NODE % ("wbrd_control/wbrd_controller", "control.yaml")
        + " -p require_arm:=true -p auto_start:=true",
        _NODE % ("wbrd_vision/wbrd_camera", "vision.yaml") + " -p source:=v4l2",
        _NODE % ("wbrd_bridge/wbrd_bridge", "bridge.yaml") + " -p port:={tmp}/tty",
    ],
    "replay": [
        _NODE % ("wbrd_bag/wbrd_player", "recorder.yaml")
        + " -p bag:={root}/bags/gait_hadrc_1cycle -p rate:=4.0 -p 'wait_for:=\"\"'",
    ],
}


@pytest.mark.parametrize("mode", ["sim", "hw", "replay"])
def test_dry_run_prints_every_node_of_the_mode(tmp_path, mode):
    port = tmp_path / "tty"
    port.write_text("")
    bag = ROOT / "bags" / "gait_hadrc_1cycle"
    args = {
        "sim": ["--controller", "pd", "--cycles", "1", "--scenario", "gearbox", "--realtime"],
        "hw": ["--port", str(port), "--start", "--bag-dir", str(tmp_path / "bags")],
        "replay": ["--bag", str(bag), "--rate", "4", "--no-record"],
    }[mode]
    r = _run(mode, *args, "--dry-run")
    assert r.returncode == 0, r.stderr
    fill = dict(lib=VENV / "lib", cfg=CONFIG, tmp=tmp_path, root=ROOT)
    want = [shlex.split(line.format(**fill)) for line in DRY_RUN[mode]]
    assert _commands(r.stdout) == want
    assert not (tmp_path / "bags").exists()  # a dry run starts and creates nothing


# ------------------------------------------------------------------ real runs
def _children(pid):
    out = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout.split()
    return [int(p) for p in out]


def _cmdline(pid):
    with open(f"/proc/{pid}/cmdline") as fh:
        return fh.read().split("\0")[:-1]


def _launch(tmp_path, args, domain, env_extra=None, **popen):
    """The graph script on a private copy of config/ (its nodes' command lines name it);
    its output to a file (a full pipe would block it)."""
    cfg = _own_config(tmp_path)
    env = ros_env(domain, {"WBRD_CONFIG_DIR": str(cfg), **(env_extra or {})})
    popen.setdefault("stdout", open(tmp_path / "graph.out", "w"))
    popen.setdefault("stderr", subprocess.STDOUT)
    proc = subprocess.Popen(
        ["bash", str(SCRIPT), *args, "--log-dir", str(tmp_path / "logs")], env=env, **popen
    )
    return proc, str(cfg / "robot.yaml"), env


def _wait_nodes(proc, marker, n, tmp_path, domain, nodes):
    """``n`` node processes of this run, and ``nodes`` in the ROS graph (rclpy up, lifeline
    armed: wbrd_common.ros.spin_node starts both before the node joins the graph)."""
    wait_for(lambda: len(_node_pids(marker)) >= n or proc.poll() is not None, 60, what=f"{n} node processes")
    assert proc.poll() is None, (tmp_path / "graph.out").read_text()
    wait_nodes_up(domain, nodes, 60, alive=lambda: proc.poll() is None)


def _kill_9_and_time(proc, marker):
    """SIGKILL to the launcher; seconds until no process of the run is left (a figure to
    print: the condition waited on is "no process left", with a generous deadline)."""
    t0 = time.monotonic()
    os.kill(proc.pid, signal.SIGKILL)
    wait_for(lambda: not _node_pids(marker), 30.0, what="no node process left")
    elapsed = time.monotonic() - t0
    proc.wait(10)
    return elapsed


FULL_SIM = ["sim", "--no-exit-when-done"]


@pytest.mark.graph
def test_a_run_starts_exactly_the_dry_run_command_lines(tmp_path, domain):
    args = FULL_SIM + ["--bag-dir", str(tmp_path / "bags")]
    proc, marker, env = _launch(tmp_path, args, domain)
    try:
        _wait_nodes(proc, marker, 4, tmp_path, domain, FULL_SIM_NODES)
        started = sorted(_cmdline(p)[1:] for p in _children(proc.pid))  # [0]: the shebang's python
        for p in _children(proc.pid):
            assert os.getpgid(p) == p, "each node in its own process group"
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(60)
    assert proc.returncode == 130, (tmp_path / "graph.out").read_text()
    dry = subprocess.run(
        ["bash", str(SCRIPT), *args, "--dry-run"], capture_output=True, text=True, env=env, timeout=30
    )
    assert dry.returncode == 0, dry.stderr
    assert started == sorted(_commands(dry.stdout))
    assert len(started) == 4


@pytest.mark.graph
def test_kill_9_of_the_launcher_leaves_no_node(tmp_path, domain, record_property):
    """The full sim graph (recorder, controller, camera, twin); kill -9 of the script's pid
    (= the launcher's): PR_SET_PDEATHSIG and the lifelines stop every node (printed: how long
    it took; the lifeline's interval + grace bound it, 0.5 + 3 s)."""
    proc, marker, _ = _launch(tmp_path, FULL_SIM + ["--bag-dir", str(tmp_path / "bags")], domain)
    _wait_nodes(proc, marker, 4, tmp_path, domain, FULL_SIM_NODES)
    elapsed = _kill_9_and_time(proc, marker)
    record_property("kill9_to_no_process_s", round(elapsed, 2))
    print(f"kill -9 of the launcher -> no node left after {elapsed:.2f} s")
    assert _node_pids(marker) == [], "node processes left behind"


ROS2_STAND_IN = """#!/usr/bin/env bash
# Test stand-in for `ros2 run <pkg> <exe> [args]`: like ros2run it runs the executable as its
# child, so the node is the launcher's grandchild (out of PR_SET_PDEATHSIG's reach).
[[ "$1" == run ]] || { echo "stand-in: only 'ros2 run'" >&2; exit 64; }
exe="{venv}/lib/$2/$3"
shift 3
"$exe" "$@"
rc=$?
exit $rc
"""


@pytest.mark.graph
def test_kill_9_behind_ros2_run_the_lifeline_stops_the_grandchildren(tmp_path, domain, record_property):
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "ros2").write_text(ROS2_STAND_IN.replace("{venv}", str(VENV)))
    (bin_dir / "ros2").chmod(0o755)
    path = f"{bin_dir}:{os.environ['PATH']}"
    proc, marker, _ = _launch(
        tmp_path,
        ["sim", "--no-record", "--measurement", "joint_states", "--no-exit-when-done"],
        domain,
        {"PATH": path},
    )
    _wait_nodes(proc, marker, 4, tmp_path, domain, SIM_NODES)  # 2 x (ros2 stand-in + node)
    ros2 = _children(proc.pid)
    assert len(ros2) == 2 and all(_cmdline(p)[2] == "run" for p in ros2)  # bash ros2 run ...
    nodes = [c for p in ros2 for c in _children(p)]
    assert len(nodes) == 2
    elapsed = _kill_9_and_time(proc, marker)
    record_property("kill9_ros2_run_to_no_process_s", round(elapsed, 2))
    print(f"kill -9 of the launcher (nodes behind ros2 run) -> none left after {elapsed:.2f} s")
    assert _node_pids(marker) == [], "node processes left behind"


@pytest.mark.graph
def test_closing_its_terminal_stops_the_graph(tmp_path, domain):
    """The launcher on a pseudo-terminal (its controlling terminal); closing the terminal
    (SIGHUP, then EIO on every write) stops every node in order, exit 129."""
    master, slave = os.openpty()

    def controlling_tty():  # start_new_session made us a session leader
        fcntl.ioctl(0, termios.TIOCSCTTY, 0)

    proc, marker, _ = _launch(
        tmp_path,
        ["sim", "--no-record", "--measurement", "joint_states", "--no-exit-when-done"],
        domain,
        stdin=slave,
        stdout=slave,
        stderr=slave,
        start_new_session=True,
        preexec_fn=controlling_tty,
    )
    os.close(slave)
    seen, stop = [], threading.Event()

    def drain():
        import select

        while not stop.is_set():
            if select.select([master], [], [], 0.1)[0]:
                try:
                    seen.append(os.read(master, 65536))
                except OSError:
                    return

    reader = threading.Thread(target=drain, daemon=True)
    reader.start()
    _wait_nodes(proc, marker, 2, tmp_path, domain, SIM_NODES)
    stop.set()
    reader.join()
    os.close(master)  # the terminal closes
    proc.wait(60)
    out = b"".join(seen).decode(errors="replace")
    assert proc.returncode == 129, out
    assert _node_pids(marker) == [], f"node processes left behind:\n{out}"
    assert "starting wbrd_sim" in out
    for name in ("wbrd_controller", "wbrd_sim"):
        assert (tmp_path / "logs" / f"{name}.log").is_file()
