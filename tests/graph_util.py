"""Helpers for multi-process DDS tests: one ROS domain per test, UDP transport on
loopback (Fast DDS shared-memory files outlive SIGKILL), and waiting for matching
instead of sleeping."""

from __future__ import annotations

import itertools
import json
import os
import signal
import subprocess
import threading
import time
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence

from wbrd_launch.process_supervisor import spawn

from wbrd_common import contract
from wbrd_launch import graph_plan, lifeline

ROOT = Path(__file__).resolve().parents[1]
VENV = ROOT / ".venv"
CONFIG = ROOT / "config"
NS = contract.NAMESPACE
_domains = itertools.count(int(os.environ.get("WBRD_TEST_DOMAIN_BASE", "20")))


def next_domain() -> int:
    """A fresh ROS_DOMAIN_ID for this test (20.. upwards, one per call)."""
    return next(_domains)


def ros_env(domain: int, extra: Optional[Dict[str, str]] = None) -> Dict[str, str]:
    env = dict(os.environ)
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)  # the child venv Python must set itself up
    env.update(
        ROS_DOMAIN_ID=str(domain),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        FASTDDS_BUILTIN_TRANSPORTS="UDPv4",
        FASTRTPS_DEFAULT_PROFILES_FILE=str(CONFIG / "fastdds.xml"),
        PYTHONUNBUFFERED="1",
        WBRD_CONFIG_DIR=str(CONFIG),
    )
    env.update(extra or {})
    return env


def run_walk(
    script: str, *args: str, out: Path, timeout: float = 900, extra_env: Optional[Dict[str, str]] = None
) -> subprocess.CompletedProcess:
    """``script`` (a path under the repo: ros2_ws/wbrd_graph.sh, scripts/walk_twin.sh) run as
    a user runs it, its logs in ``out/logs``; the script picks its own ROS domain."""
    env = ros_env(0, extra_env)
    env.pop("ROS_DOMAIN_ID")
    return subprocess.run(
        ["bash", str(ROOT / script), *args, "--log-dir", str(out / "logs")],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
    )


def executable(pkg: str, exe: str) -> Path:
    """The installed executable, where `ros2 run pkg exe` would find it."""
    path = graph_plan.executable_path(pkg, exe, VENV)
    if not path.exists():
        raise FileNotFoundError(f"{path}: run scripts/setup.sh")
    return path


def node_args(exe: str, *extra: str) -> List[str]:
    """The --ros-args the launcher gives node ``exe`` (wbrd_launch.graph_plan: namespace,
    its own file, robot.yaml), then ``extra`` (e.g. "-p", "key:=value", which wins)."""
    return [*graph_plan.ros_args(exe, config=CONFIG), *extra]


class NodeProcess:
    """A node started as its own process (as the launcher starts one: own process group,
    gone when this test process dies); stops it with SIGINT on close."""

    def __init__(
        self,
        pkg: str,
        exe: str,
        args: Sequence[str],
        domain: int,
        log_dir: Path,
        env: Optional[Dict[str, str]] = None,
    ):
        self.name = exe
        self.log_path = Path(log_dir) / f"{exe}.log"
        self._log = open(self.log_path, "wb")
        env = dict(env or ros_env(domain), **lifeline.launcher_env())
        self.proc = spawn([str(executable(pkg, exe)), *args], env, stdout=self._log, stderr=subprocess.STDOUT)

    def log(self) -> str:
        self._log.flush()
        return self.log_path.read_text(errors="replace")

    def stop(self, timeout: float = 10.0) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        self._log.close()
        return self.proc.returncode


def wait_for(
    cond: Callable[[], bool],
    timeout: float,
    spin: Optional[Callable[[], None]] = None,
    what: str = "condition",
) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if spin:
            spin()
        else:
            time.sleep(0.05)
        if cond():
            return
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


class RosHarness:
    """An rclpy context + node in the test process, on the test's domain."""

    def __init__(self, domain: int, name: str = "wbrd_test"):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        for k, v in ros_env(domain).items():
            if k.startswith(("ROS_", "FASTDDS_", "FASTRTPS_")):
                os.environ[k] = v
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node(name, namespace=NS, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin(self, dt: float = 0.05) -> None:
        self.executor.spin_once(timeout_sec=dt)

    def close(self) -> None:
        import rclpy

        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def board_emulator(tmp_path: Path):
    """The TIVA board emulator on a pty: (process, pty link, list of the JSON lines it prints
    for each applied frame / watchdog trip, filled in the background)."""
    link = Path(tmp_path) / "tiva"
    proc = subprocess.Popen(
        [str(executable("wbrd_bridge", "wbrd_board_emulator")), "--link", str(link)],
        stdout=subprocess.PIPE,
        text=True,
        env=ros_env(0),
    )
    lines: List[dict] = []

    def read() -> None:  # a line that is not one JSON object is kept as such, not fatal to the reader
        for line in proc.stdout:  # type: ignore[union-attr]  # (stdout=PIPE)
            if line.startswith("{"):
                try:
                    lines.append(json.loads(line))
                except ValueError:
                    lines.append({"event": "unparsable", "line": line})

    threading.Thread(target=read, daemon=True).start()
    wait_for(link.exists, 20, what="emulator pty")
    return proc, link, lines
