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
_BASE = int(os.environ.get("WBRD_TEST_DOMAIN_BASE", "20"))
_domains = itertools.count()
MAX_DOMAIN = 232  # the highest ROS_DOMAIN_ID Fast DDS maps to valid UDP ports
NO_DDS = 0  # the ROS_DOMAIN_ID given to commands that never join DDS (reports, pty boards)


def next_domain() -> int:
    """A fresh ROS_DOMAIN_ID for this test: WBRD_TEST_DOMAIN_BASE (default 20) upwards, one
    per call, starting again at the base after MAX_DOMAIN (an earlier test's graph is gone
    by then: every test stops what it started)."""
    if not 0 <= _BASE <= MAX_DOMAIN:
        raise ValueError(f"WBRD_TEST_DOMAIN_BASE={_BASE}: must be 0..{MAX_DOMAIN}")
    return _BASE + next(_domains) % (MAX_DOMAIN + 1 - _BASE)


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
    env = ros_env(NO_DDS, extra_env)
    env.pop("ROS_DOMAIN_ID")
    return subprocess.run(
        ["bash", str(ROOT / script), *args, "--log-dir", str(out / "logs")],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
    )


def start_graph(
    mode: str, *args: str, log_dir: Path, env: Optional[Dict[str, str]] = None
) -> subprocess.Popen:
    """``ros2_ws/wbrd_graph.sh MODE ARGS --log-dir LOG_DIR`` in the background, its output piped
    (text, stderr merged); ``env`` default: the test's DDS settings, the launcher picks the
    domain (unless ARGS give ``--domain``)."""
    if env is None:
        env = ros_env(NO_DDS)
        env.pop("ROS_DOMAIN_ID")
    return subprocess.Popen(
        ["bash", str(ROOT / "ros2_ws" / "wbrd_graph.sh"), mode, *args, "--log-dir", str(log_dir)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
    )


def json_report(stdout: str) -> dict:
    """The report of a command whose last JSON line is its result (benchmarks/, the CLIs'
    --json, bring-up): the last stdout line that starts with "{", parsed."""
    lines = [x for x in stdout.splitlines() if x.startswith("{")]
    if not lines:
        raise AssertionError(f"no JSON line in the output:\n{stdout[-3000:]}")
    return json.loads(lines[-1])


def run_json(cmd: Sequence[str], timeout: float = 600, env: Optional[Dict[str, str]] = None, **kw) -> tuple:
    """Run ``cmd`` (a list; a leading "python" is the venv's) with ros_env(NO_DDS) unless
    ``env`` (give a command that joins DDS its test's domain);
    assert exit 0; (its JSON report, the CompletedProcess)."""
    cmd = [str(VENV / "bin" / "python") if c == "python" and i == 0 else str(c) for i, c in enumerate(cmd)]
    r = subprocess.run(
        cmd, capture_output=True, text=True, timeout=timeout, env=env or ros_env(next_domain()), **kw
    )
    assert r.returncode == 0, f"{' '.join(cmd)} exited {r.returncode}:\n{r.stderr[-3000:]}"
    return json_report(r.stdout), r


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

    def call(self, client, request=None, timeout: float = 20.0):
        """One service call through ``client`` (waits for the service, then the reply);
        the reply. ``request`` defaults to the service type's empty request."""
        wait_for(client.service_is_ready, 30, self.spin, f"service {client.srv_name}")
        fut = client.call_async(request if request is not None else client.srv_type.Request())
        wait_for(fut.done, timeout, self.spin, f"reply of {client.srv_name}")
        return fut.result()

    def call_service(self, srv_type, name: str, request=None, timeout: float = 20.0):
        """Create a client of ``name`` (e.g. "/wbrd/wbrd_sim/reset") and call it once."""
        return self.call(self.node.create_client(srv_type, name), request, timeout)

    def close(self) -> None:
        import rclpy

        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def read_json_lines(stream, into: List[dict]) -> threading.Thread:
    """Read ``stream`` in the background, appending each line that starts with "{" to ``into``
    as a dict; a line that is not one JSON object is kept as ``{"event": "unparsable", "line":
    ...}``, never fatal to the reader (a reader that died on one stopped all later lines)."""

    def read() -> None:
        for line in stream:
            if line.startswith("{"):
                try:
                    into.append(json.loads(line))
                except ValueError:
                    into.append({"event": "unparsable", "line": line})

    t = threading.Thread(target=read, daemon=True)
    t.start()
    return t


def board_emulator(tmp_path: Path, *args: str, domain: Optional[int] = None, merge_stderr: bool = False):
    """The TIVA board emulator on a pty (``wbrd_board_emulator --link tmp/tiva *args``, e.g.
    ``--joint-states`` on ``domain``, whose joint model publishes; else NO_DDS): (process, pty link, list of the JSON lines it prints for
    each applied frame / watchdog trip, filled in the background by read_json_lines)."""
    link = Path(tmp_path) / "tiva"
    proc = subprocess.Popen(
        [str(executable("wbrd_bridge", "wbrd_board_emulator")), "--link", str(link), *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT if merge_stderr else None,
        text=True,
        env=ros_env(NO_DDS if domain is None else domain),
    )
    lines: List[dict] = []
    read_json_lines(proc.stdout, lines)
    wait_for(lambda: link.exists() or proc.poll() is not None, 20, what="emulator pty")
    if not link.exists():
        raise AssertionError(f"wbrd_board_emulator exited with {proc.returncode} before its pty")
    return proc, link, lines


def ros_node_names(h: RosHarness) -> set:
    """The node names (without namespace) the harness's node sees in its domain now."""
    return {name for name, _ in h.node.get_node_names_and_namespaces()}


def wait_nodes_up(
    domain: int, names: Sequence[str], timeout: float = 60, alive: Optional[Callable[[], bool]] = None
) -> None:
    """Wait until every node in ``names`` is in the ROS graph of ``domain`` (a node joins the
    graph only after rclpy.init, its signal handlers and its lifeline: wbrd_common.ros.spin_node),
    failing at once when ``alive()`` turns False (the launcher died)."""
    h = RosHarness(domain, name="wbrd_probe")
    try:

        def up() -> bool:
            if alive is not None and not alive():
                raise AssertionError(f"the graph died before {sorted(names)} were up")
            return set(names) <= ros_node_names(h)

        wait_for(up, timeout, spin=h.spin, what=f"nodes {sorted(names)} in the graph")
    finally:
        h.close()


def ramp_joint_state(k: int, period: float = 0.05, step: float = 0.01):
    """Measurement k of a test stream: stamp k * period, every joint at k * step rad (the
    recorder and recovery tests read k back from position[0])."""
    import numpy as np

    from wbrd_common import ros as wros

    return wros.joint_state(wros.sec_to_stamp(period * k), position=np.full(5, step * k))
