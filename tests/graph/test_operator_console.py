"""End to end in hil (the hw graph with the twin behind the serial link as robot + board): the
operator drives the walk with the console, `wbrd_ctl`, run as a user runs it (one process per
command, the graph found by its domain). In order: `status` while idle; `arm` refused with
the reason while a precondition fails (the e-stop latched); `reset`; `arm` + `start` walk (a
phase completes and the twin advances); `estop` mid-walk -> the board reports duty 0 with
its e-stop flag, and every report after that one (the time from the call to that report is
measured by benchmarks/operator_latency.py); `reset` + `arm` + `start` resumes;
`stop` ends in the supervisor's safe stop; `params` reads the running nodes' parameters; and
with no graph on a domain, a clear error."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time

import pytest
from std_msgs.msg import String

from graph_util import NO_DDS, ROOT, RosHarness, executable, next_domain, ros_env, start_graph, wait_for
from wbrd_common import ros as wros

pytestmark = pytest.mark.graph
CTL = executable("wbrd_operator", "wbrd_ctl")


def ctl(domain: int, *args: str, timeout: float = 60) -> tuple:
    """``wbrd_ctl --domain D ARGS --json``: (exit code, its JSON result, stderr)."""
    env = ros_env(domain)
    for k in (
        "ROS_AUTOMATIC_DISCOVERY_RANGE",
        "FASTDDS_BUILTIN_TRANSPORTS",
        "FASTRTPS_DEFAULT_PROFILES_FILE",
    ):
        env.pop(k, None)  # the console's own defaults (the launcher's) must be enough
    r = subprocess.run(
        [str(CTL), "--domain", str(domain), "--json", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
    )
    lines = [line for line in r.stdout.splitlines() if line.startswith("{")]
    return r.returncode, json.loads(lines[-1]) if lines else {}, r.stderr


class Graph:
    """``ros2_ws/wbrd_graph.sh hil`` in the background, and a harness on its domain."""

    def __init__(self, tmp_path, *args: str):
        self.domain = next_domain()
        self.out = tmp_path
        self.proc = start_graph(
            "hil",
            "--domain",
            str(self.domain),
            "--no-exit-when-done",
            "--bag-dir",
            str(tmp_path / "bags"),
            *args,
            log_dir=tmp_path / "logs",
        )
        self.h = RosHarness(self.domain)
        self.modes: list = []
        self.boards: list = []  # (monotonic time of arrival, BoardState)
        self.advance = [0.0]
        n = self.h.node
        n.create_subscription(String, "mode", lambda m: self.modes.append(m.data), wros.reader_qos("mode"))
        wros.create_sub(n, "board/state", lambda m: self.boards.append((time.monotonic(), m)))
        wros.create_sub(n, "sim/advance", lambda m: self.advance.append(m.data))

    def spin_until(self, cond, timeout: float, what: str) -> None:
        wait_for(cond, timeout, self.h.spin, what)

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.h.spin(0.02)

    def close(self) -> str:
        self.h.close()
        if self.proc.poll() is None:
            os.kill(self.proc.pid, signal.SIGINT)
        try:
            out, _ = self.proc.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            out, _ = self.proc.communicate()
        return out


def test_the_console_drives_a_walk_in_hil(tmp_path):
    g = Graph(tmp_path)
    try:
        g.spin_until(lambda: len(g.boards) > 20 and g.modes, 120, "the hil graph up (board reports, mode)")
        d = g.domain
        # --- status while idle
        # a fresh console process sees the graph's processes as DDS discovers them: the ones
        # that must be there (controller, bridge) at once, the others (camera, twin) may come
        # a moment later
        want = {"wbrd_controller", "wbrd_bridge", "wbrd_sim", "wbrd_camera", "wbrd_recorder"}
        seen: list = []

        def status_sees_all() -> bool:
            seen[:] = [ctl(d, "status")]
            return seen[0][0] == 0 and want <= set(seen[0][1].get("nodes", ()))

        wait_for(status_sees_all, 60, what="wbrd_ctl status naming every node")
        rc, st, err = seen[0]
        assert st["mode"] == "idle" and not st["armed"] and st["estop"] == "released"
        assert st["link"].startswith("OK") and st["board"]["sealed"] == [True, True]
        assert all(v > 25 for v in st["board"]["vacuum_kpa"]) and st["board"]["duty"] == [0] * 5
        # --- start without an arm is refused; arm refused while the e-stop is latched
        rc, out, _ = ctl(d, "start")
        assert rc == 1 and "not armed" in out["calls"][0]["message"]
        rc, out, err = ctl(d, "estop")
        assert rc == 0 and [c["outcome"] for c in out["calls"]] == ["ok", "ok"], out
        rc, out, _ = ctl(d, "arm")
        assert rc == 1 and out["calls"][0]["outcome"] == "refused"
        assert "e-stop latched in the controller" in out["calls"][0]["message"], out
        rc, out, _ = ctl(d, "reset")
        assert rc == 0, out
        g.spin_until(
            lambda: g.modes[-1] == "idle" and not g.boards[-1][1].estop, 30, "reset: idle, e-stop clear"
        )
        # --- arm + start walks: a phase completes and the twin advances
        for cmd in ("arm", "start"):
            rc, out, _ = ctl(d, cmd)
            assert rc == 0, out
        watch = subprocess.run(
            [str(CTL), "--domain", str(d), "watch", "--count", "3", "--period", "0.2"],
            capture_output=True,
            text=True,
            timeout=60,
            env=ros_env(d),
        )
        lines = watch.stdout.splitlines()
        assert watch.returncode == 0 and len(lines) == 3, watch.stdout + watch.stderr
        assert all(line.startswith("mode ") and "| e-stop off |" in line for line in lines), lines
        g.spin_until(lambda: "switching" in g.modes, 120, "a phase completed (mode switching)")
        # the harness reads its topics one callback at a time: the twin's advance of that phase
        # can still be queued behind the mode that says it ended
        g.spin_until(lambda: max(g.advance) > 0.02, 30, "the twin advancing 2 cm")
        g.spin_until(lambda: g.modes[-1] in ("a", "b"), 60, "the next phase")
        assert any(any(s.duty) for _, s in g.boards[-40:]), "the board is driving"
        # --- e-stop mid-walk: duty 0 at the board, latched
        k_call = len(g.boards)
        rc, out, _ = ctl(d, "estop")
        assert rc == 0, out
        g.spin_for(1.0)
        after = [s for _, s in g.boards[k_call:]]
        first = next(i for i, s in enumerate(after) if s.estop and not any(s.duty))
        assert after[first + 1 :] and all(not any(s.duty) and s.estop for s in after[first:])
        assert g.modes[-1] == "safe_stop"
        rc, st, _ = ctl(d, "status")
        assert "LATCHED" in st["estop"] and "board" in st["estop"] and "controller" in st["estop"]
        # --- reset + arm + start resumes
        n_switch = g.modes.count("switching")
        for cmd in ("reset", "arm", "start"):
            rc, out, _ = ctl(d, cmd)
            assert rc == 0, (cmd, out)
        g.spin_until(lambda: g.modes[-1] in ("a", "b"), 60, "walking again")
        g.spin_until(lambda: g.modes.count("switching") > n_switch, 120, "a phase completed again")
        # --- stop: the supervisor's safe stop
        rc, out, _ = ctl(d, "stop")
        assert rc == 0 and "safe_stop" in out["calls"][0]["message"], out
        g.spin_until(lambda: g.modes[-1] == "safe_stop", 10, "safe_stop")
        g.spin_for(0.3)  # reports of frames sent before the stop may still be on their way
        k_stop = len(g.boards)
        g.spin_for(0.5)
        assert len(g.boards) > k_stop + 3 and all(not any(s.duty) for _, s in g.boards[k_stop:])
        # --- params
        rc, out, _ = ctl(d, "params", "wbrd_controller", "wbrd_bridge")
        assert rc == 0 and out["params"]["wbrd_controller"]["require_arm"] is True
        assert out["params"]["wbrd_bridge"]["duty_cap"] == 255
    finally:
        log = g.close()
    assert "exited with" not in log.split("SIGINT")[0], log[-3000:]


def test_the_console_says_clearly_when_no_graph_runs():
    rc, out, err = ctl(next_domain(), "status")
    assert rc == 1 and out == {"running": False, "error": out["error"]}
    assert "no WBRD graph is running in namespace /wbrd on ROS_DOMAIN_ID=" in err
    rc, out, err = ctl(next_domain(), "estop")
    assert rc == 1 and "no WBRD graph" in err


def test_the_readme_console_block_runs_as_typed(tmp_path):
    """The README's "Operate a running graph" block, run by bash line by line as typed (only
    its domain, 42, replaced by this test's, and a `wait` for the stopped graph appended)."""
    import re

    text = (ROOT / "README.md").read_text()
    (block,) = [b for b in re.findall(r"```bash\n(.*?)```", text, re.S) if "wbrd_ctl --domain 42" in b]
    d = next_domain()
    script = "set -e\n" + block.replace("--domain 42", f"--domain {d}") + "wait\n"
    env = ros_env(NO_DDS)
    env.pop("ROS_DOMAIN_ID")
    env["WBRD_BAGS"] = str(tmp_path)
    r = subprocess.run(
        [
            "bash",
            "-c",
            script.replace("--no-exit-when-done &", f"--no-exit-when-done --bag-dir {tmp_path} &"),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    out = r.stdout
    assert r.returncode == 0, out[-3000:] + r.stderr[-3000:]
    assert "mode       idle (not armed)" in out and "wbrd_controller: duty_cap = 100" in out
    assert "arm: /wbrd/wbrd_controller/arm ok" in out and "start: /wbrd/wbrd_controller/start_gait ok" in out
    assert "estop: /wbrd/wbrd_bridge/estop ok" in out and "reset: /wbrd/wbrd_controller/reset ok" in out
    assert len([line for line in out.splitlines() if line.startswith("mode ") and "| nodes" in line]) == 5
