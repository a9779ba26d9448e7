"""No orphans, piece by piece: a node's lifeline to the launcher (node side
wbrd_common.lifeline, launcher side wbrd_launch.lifeline) and the parent-death signal of the launcher's
direct children (wbrd_launch.process_supervisor.spawn)."""

import os
import signal
import subprocess
import sys
import textwrap

from wbrd_launch.lifeline import launcher_env

from graph_util import wait_for
from wbrd_common import lifeline

# A stand-in node: the lifeline, and a SIGINT handler that says so and exits 0.
NODE = textwrap.dedent("""
    import signal, sys, time
    from wbrd_common import lifeline
    signal.signal(signal.SIGINT, lambda *_: (print("clean stop", flush=True), sys.exit(0)))
    if sys.argv[1] == "stubborn":
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_BLOCK, [signal.SIGINT])   # say "watching" before any stop
    ok = lifeline.start(interval=0.1, grace=1.0)
    sys.stdout.write(("watching" if ok else "no launcher") + "\\n")
    sys.stdout.flush()
    signal.pthread_sigmask(signal.SIG_UNBLOCK, [signal.SIGINT])
    time.sleep(60)
""")


def _node(env, mode="polite"):
    return subprocess.Popen(
        [sys.executable, "-c", NODE, mode], env={**os.environ, **env}, stdout=subprocess.PIPE, text=True
    )


def _wait_gone(proc, deadline=20.0):
    """Wait for the node to exit (the condition; the deadline only ends a hung test: how fast
    a node stops is the lifeline's interval + grace, not a wall-clock assertion here)."""
    proc.wait(timeout=deadline)


def test_start_time_identifies_a_process():
    me = launcher_env()
    assert me[lifeline.ENV_PID] == str(os.getpid())
    assert lifeline.is_alive(os.getpid(), me[lifeline.ENV_START])
    assert not lifeline.is_alive(os.getpid(), str(int(me[lifeline.ENV_START]) + 1))  # pid reused
    assert lifeline.process_start_time(2**22 + 1) is None


def test_node_stops_cleanly_when_the_launcher_dies():
    launcher = subprocess.Popen(["sleep", "60"])
    node = _node(launcher_env(launcher.pid))
    assert node.stdout.readline().strip() == "watching"
    launcher.kill()
    launcher.wait()
    _wait_gone(node)
    assert node.returncode == 0 and node.stdout.read().strip() == "clean stop"


def test_a_recycled_pid_is_not_the_launcher():
    env = launcher_env()
    env[lifeline.ENV_START] = str(int(env[lifeline.ENV_START]) - 1)  # another process, same pid
    node = _node(env)
    assert node.stdout.readline().strip() == "watching"
    _wait_gone(node)
    assert node.stdout.read().strip() == "clean stop"


def test_a_node_deaf_to_sigint_is_killed_after_the_grace():
    launcher = subprocess.Popen(["sleep", "60"])
    node = _node(launcher_env(launcher.pid), "stubborn")
    assert node.stdout.readline().strip() == "watching"
    launcher.kill()
    launcher.wait()
    _wait_gone(node)
    assert node.returncode == -signal.SIGKILL  # SIGINT ignored: killed after the grace


def test_no_launcher_no_lifeline():
    env = {k: v for k, v in os.environ.items() if not k.startswith("WBRD_LAUNCHER")}
    node = subprocess.Popen(
        [sys.executable, "-c", NODE, "polite"], env=env, stdout=subprocess.PIPE, text=True
    )
    assert node.stdout.readline().strip() == "no launcher"
    node.kill()
    node.wait()


def test_a_direct_child_dies_with_the_launcher():
    """PR_SET_PDEATHSIG: `sleep` has no lifeline, yet it is gone once its parent is killed."""
    parent = subprocess.Popen(
        [
            sys.executable,
            "-c",
            textwrap.dedent("""
        import subprocess, time
        from wbrd_launch.process_supervisor import spawn
        child = spawn(["sleep", "60"], None)
        print(child.pid, flush=True)
        time.sleep(60)
    """),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    child = int(parent.stdout.readline())
    assert lifeline.process_start_time(child) is not None
    assert os.getpgid(child) == child  # its own process group
    parent.kill()
    parent.wait()
    wait_for(lambda: lifeline.process_start_time(child) is None, 20.0, what="the child to die")
