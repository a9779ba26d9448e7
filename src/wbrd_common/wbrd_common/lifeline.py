"""A node's lifeline to the launcher that started it (the node side): when the launcher is
gone (killed with SIGKILL, its terminal closed), the node stops itself as the launcher would
have stopped it (SIGINT: safe state, close(); SIGKILL if that does not end it within a grace
time).

Pure (no rclpy). The launcher (``wbrd_launch.lifeline.launcher_env``) puts its pid and its
start time (field 22 of ``/proc/<pid>/stat``, so a recycled pid is not mistaken for it) in
the environment of every node; :func:`start`, called once by every node at start-up
(``wbrd_common.ros.spin_node``), runs a daemon thread that checks them every ``interval``
seconds. The direct child of the launcher also gets PR_SET_PDEATHSIG; the lifeline covers
what that cannot: the node behind ``ros2 run``, which is the launcher's grandchild.

This half stays in wbrd_common because every node runs it and nodes do not depend on the
launcher package; the variable names and :func:`process_start_time` are shared with it.
Outside the launcher (the variables unset) :func:`start` does nothing.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from typing import Callable, Dict, Optional

ENV_PID = "WBRD_LAUNCHER_PID"
ENV_START = "WBRD_LAUNCHER_START"


def process_start_time(pid: int) -> Optional[str]:
    """The start time of process ``pid`` (clock ticks since boot), None if it does not exist
    or is a zombie (it has exited, its parent has not reaped it yet)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            stat = fh.read()
    except OSError:
        return None
    fields = stat[stat.rindex(")") + 2 :].split()  # after "pid (comm) "; comm may hold spaces
    if fields[0] in ("Z", "X"):
        return None
    return fields[19]


def is_alive(pid: int, start_time: Optional[str]) -> bool:
    """Process ``pid`` runs, and (given ``start_time``) is the one that started then."""
    now = process_start_time(pid)
    return now is not None and (start_time is None or now == start_time)


def _stop_self(grace: float) -> None:
    """SIGINT to this process, the graph's own first stop signal (the node's clean stop:
    safe state, close()), and SIGKILL if it is still here ``grace`` seconds later.

    SIGINT rather than SIGTERM: rclpy's SIGINT handler wakes a blocked executor, while a
    Python-level SIGTERM handler only runs when the executor wakes by itself, which a node
    on sim time whose /clock died with the twin may never do.
    """
    os.kill(os.getpid(), signal.SIGINT)
    time.sleep(grace)
    os.kill(os.getpid(), signal.SIGKILL)


def start(
    interval: float = 0.5,
    grace: float = 3.0,
    on_gone: Optional[Callable[[], None]] = None,
    environ: Optional[Dict[str, str]] = None,
) -> Optional[threading.Thread]:
    """Watch the launcher named in the environment; when it is gone call ``on_gone``
    (default: SIGINT to this process, SIGKILL after ``grace`` s). Returns the daemon
    thread, or None when no launcher is named (a node started by hand)."""
    env = os.environ if environ is None else environ
    if not env.get(ENV_PID):
        return None
    pid = int(env[ENV_PID])
    start_time = env.get(ENV_START) or None
    action = on_gone or (lambda: _stop_self(grace))

    def watch() -> None:
        while is_alive(pid, start_time):
            time.sleep(interval)
        action()

    thread = threading.Thread(target=watch, name="wbrd-lifeline", daemon=True)
    thread.start()
    return thread
