"""The README's "Without hardware" block as a user types it: the emulator started by hand in
a plain shell (no DDS settings of ours) and the hw graph started after it meet, because they
share the domain: the hw graph's default domain is ROS's default (0), the one a process
started without ROS_DOMAIN_ID joins, and an exported ROS_DOMAIN_ID (used here, so that
parallel test runs do not meet) applies to both. Before, the graph picked a random domain
and the controller never heard the emulator's joint_states."""

import os
import signal
import subprocess

import pytest

from graph_util import ROOT, executable, next_domain, wait_for
from wbrd_launch import launcher

pytestmark = pytest.mark.graph
SCRIPT = ROOT / "ros2_ws" / "wbrd_graph.sh"


def _user_shell(domain: int):
    """A new user's environment: none of the DDS variables the tests and the launcher set."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("ROS_", "FASTDDS", "FASTRTPS", "RMW_"))}
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    env.pop("WBRD_CONFIG_DIR", None)
    env["ROS_DOMAIN_ID"] = str(domain)
    return env


def test_hw_mode_defaults_to_ros_default_domain():
    assert launcher.default_domain("hw") == 0
    assert "export ROS_DOMAIN_ID=0;" in launcher.join_hint(0, ROOT / "config")


def test_emulator_started_by_hand_meets_the_hw_graph(tmp_path):
    env = _user_shell(next_domain())
    link = tmp_path / "tiva"
    emu = subprocess.Popen(
        [str(executable("wbrd_bridge", "wbrd_board_emulator")), "--link", str(link), "--joint-states"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=env,
    )
    log = tmp_path / "graph.out"
    graph = None
    try:
        wait_for(link.exists, 20, what="emulator pty")
        with open(log, "w") as sink:  # a file: a full pipe would block the script
            graph = subprocess.Popen(
                ["bash", str(SCRIPT), "hw", "--port", str(link), "--measurement", "joint_states", "--start"]
                + ["--no-record", "--log-dir", str(tmp_path / "logs")],
                stdout=sink,
                stderr=subprocess.STDOUT,
                text=True,
                env=env,
            )
        # the flat joint model never reaches the reference: the first phase ends in the stall
        # guard's safe stop (its reason checked below); then the user's Ctrl-C ends it
        wait_for(
            lambda: "-> safe_stop" in log.read_text() or graph.poll() is not None,
            90,
            what="the controller's safe stop",
        )
        graph.send_signal(signal.SIGINT)
        rc = graph.wait(60)
    finally:
        if graph is not None and graph.poll() is None:
            graph.kill()
            graph.wait(30)
        emu.terminate()
        emu.wait(10)
    out = log.read_text()
    assert rc == 130, out[-3000:]  # stopped by the Ctrl-C, not by a node's exit
    assert f"ROS_DOMAIN_ID={env['ROS_DOMAIN_ID']}" in out, out[-2000:]
    assert "other processes join this graph with: export ROS_DOMAIN_ID=" in out
    # the controller heard the emulator: --start armed it and the gait started, and the flat
    # joint model ended the first phase in the stall guard (a joint at the cap that never moves)
    assert "armed: preconditions hold" in out and "mode idle -> b" in out, out[-3000:]
    assert "-> safe_stop" in out and ": stall: joint_" in out, out[-3000:]
