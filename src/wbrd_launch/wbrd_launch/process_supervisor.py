"""The launcher's process work: start each node of a plan in its own process group, tee its
output, watch it, and stop the graph in order. Pure (no rclpy).

No orphans: every direct child gets PR_SET_PDEATHSIG (SIGTERM when the launcher dies, even
by SIGKILL), and every node gets a lifeline to the launcher (``wbrd_common.lifeline``) for
the case where ``ros2 run`` sits between the two. Children are spawned from the main thread
only: the kernel sends the parent-death signal when the *thread* that forked them exits.
"""

from __future__ import annotations

import ctypes
import os
import shlex
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence

from .graph_plan import NodeLaunch

PR_SET_PDEATHSIG = 1
PARENT_DEATH_SIGNAL = signal.SIGTERM  # ends `ros2 run` at once; a node on it or on its lifeline
# Ordered stop of one node: (signal, seconds to wait for its whole process group).
STOP_STEPS = ((signal.SIGINT, 5.0), (signal.SIGTERM, 3.0), (signal.SIGKILL, 2.0))
HANDLED_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
POLL = 0.1  # s

_libc = ctypes.CDLL(None, use_errno=True)  # loaded here: the forked child must not import


def _die_with(parent_pid: int):
    """preexec_fn: the parent-death signal, then make sure the parent did not die first."""

    def setup() -> None:
        _libc.prctl(PR_SET_PDEATHSIG, int(PARENT_DEATH_SIGNAL), 0, 0, 0)
        if os.getppid() != parent_pid:
            os._exit(1)

    return setup


def spawn(argv: Sequence[str], env: Dict[str, str], **popen) -> subprocess.Popen:
    """Start ``argv`` in its own session and process group, to die with this process.
    Call from the main thread (see the module docstring)."""
    return subprocess.Popen(
        list(argv), env=env, start_new_session=True, preexec_fn=_die_with(os.getpid()), **popen
    )


def missing_executables(nodes: Sequence[NodeLaunch]) -> List[str]:
    """The plan's executables that are not installed (``ros2 run`` checks its own)."""
    return [n.argv[0] for n in nodes if n.argv[0] != "ros2" and not os.access(n.argv[0], os.X_OK)]


def group_alive(pgid: int) -> bool:
    """Some process of group ``pgid`` still exists."""
    try:
        os.killpg(pgid, 0)
        return True
    except ProcessLookupError:
        return False
    except PermissionError:  # pragma: no cover - a foreign process took the id
        return False


def exit_code(returncode: int) -> int:
    """A Popen return code as a shell would report it (128 + signal when killed)."""
    return 128 - returncode if returncode < 0 else returncode


def _describe(returncode: int) -> str:
    if returncode < 0:
        return f"code {exit_code(returncode)} (killed by {signal.Signals(-returncode).name})"
    return f"code {returncode}"


class Running:
    """One started node: its process (the group leader), log file and output pump."""

    def __init__(self, launch: NodeLaunch, proc: subprocess.Popen, pump: threading.Thread):
        self.launch, self.proc, self.pump = launch, proc, pump
        self.name = launch.name


class ProcessSupervisor:
    """Runs a plan: start in order, watch, stop in reverse order; ``run()`` -> exit code."""

    def __init__(
        self,
        nodes: Sequence[NodeLaunch],
        ends_run: Sequence[str],
        env: Dict[str, str],
        log_dir: Path,
        duration: Optional[float] = None,
        after_failure: Optional[Dict[str, Callable[[], object]]] = None,
    ):
        self.nodes, self.ends_run, self.env = list(nodes), tuple(ends_run), env
        self.log_dir, self.duration = Path(log_dir), duration
        # node name -> what to do once everything has stopped, if that node did not end
        # with exit 0 (the recorder: recover its bag)
        self.after_failure = dict(after_failure or {})
        self.running: List[Running] = []
        self.signal: Optional[int] = None
        self._out_lock = threading.Lock()
        self._terminal = True  # False once our stdout/stderr is gone (terminal closed)

    # -------------------------------------------------------------- output
    def _write(self, stream, data: bytes) -> None:
        with self._out_lock:
            if not self._terminal:
                return
            try:
                stream.buffer.write(data)
                stream.buffer.flush()
            except (OSError, ValueError):
                # The terminal is gone (closed: EIO, or a closed pipe): keep running and
                # logging to files without it, and let later writes and the final flush of
                # sys.stdout/stderr go to /dev/null instead of failing the exit code.
                self._terminal = False
                devnull = os.open(os.devnull, os.O_WRONLY)
                for fd in (1, 2):
                    os.dup2(devnull, fd)
                os.close(devnull)

    def say(self, msg: str) -> None:
        self._write(sys.stderr, f"[graph] {msg}\n".encode())

    def _pump(self, name: str, stream, log_path: Path) -> None:
        prefix = f"[{name}] ".encode()
        with open(log_path, "ab") as log:
            for line in iter(stream.readline, b""):
                log.write(line)
                log.flush()
                self._write(sys.stdout, prefix + line)
        stream.close()

    # -------------------------------------------------------------- processes
    def start(self, launch: NodeLaunch) -> Running:
        self.say(f"starting {launch.name}: {shlex.join(launch.argv)}")
        proc = spawn(
            launch.argv, self.env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT
        )
        pump = threading.Thread(
            target=self._pump,
            name=f"pump-{launch.name}",
            daemon=True,
            args=(launch.name, proc.stdout, self.log_dir / f"{launch.name}.log"),
        )
        pump.start()
        r = Running(launch, proc, pump)
        self.running.append(r)
        return r

    def _alive(self, r: Running) -> bool:
        r.proc.poll()  # reap the leader, so a zombie does not count
        return group_alive(r.proc.pid)

    def stop(self, r: Running) -> None:
        """SIGINT to the node's process group, then SIGTERM, then SIGKILL, waiting between."""
        for i, (sig, wait) in enumerate(STOP_STEPS):
            if not self._alive(r):
                break
            if i == 1:
                self.say(f"{r.name} ignored SIGINT, sending SIGTERM")
            elif i == 2:
                self.say(f"{r.name} did not stop, killing it")
            try:
                os.killpg(r.proc.pid, sig)
            except ProcessLookupError:
                break
            deadline = time.monotonic() + wait
            while self._alive(r) and time.monotonic() < deadline:
                time.sleep(0.05)
        r.proc.wait()
        r.pump.join(timeout=2.0)

    def stop_all(self) -> None:
        """Stop every started node, in start order reversed (twin or bridge first, recorder last)."""
        for r in reversed(self.running):
            self.stop(r)
        for r in self.running:
            action = self.after_failure.get(r.name)
            if action is not None and r.proc.returncode != 0:
                action()
        self.say(f"stopped; logs in {self.log_dir}")

    # -------------------------------------------------------------- the run
    def _on_signal(self, signum, _frame) -> None:
        if self.signal is None:
            self.signal = signum

    def run(self) -> int:
        for s in HANDLED_SIGNALS:
            signal.signal(s, self._on_signal)
        t0 = time.monotonic()
        try:
            for launch in self.nodes:
                if self.signal is not None:
                    break
                self.start(launch)
            while True:
                code = self._check(t0)
                if code is not None:
                    return code
                time.sleep(POLL)
        finally:
            self.stop_all()

    def _check(self, t0: float) -> Optional[int]:
        """One look at the graph: the exit code if the run is over, else None."""
        if self.signal is not None:
            self.say(f"{signal.Signals(self.signal).name}: stopping the graph")
            return 128 + self.signal
        for r in self.running:
            rc = r.proc.poll()
            if rc is None:
                continue
            if rc == 0 and r.name in self.ends_run:
                self.say(f"{r.name} finished (exit 0): stopping the graph")
                return 0
            self.say(f"node {r.name} exited with {_describe(rc)}: stopping the rest")
            return exit_code(rc) or 1
        if self.duration is not None and time.monotonic() - t0 >= self.duration:
            self.say(f"--duration {self.duration:g} s reached: stopping the graph")
            return 0
        return None
