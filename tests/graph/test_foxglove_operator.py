"""End to end through Foxglove's own protocol client: a hil graph with the live Foxglove bridge
(``ros2_ws/wbrd_graph.sh hil --foxglove --foxglove-port P --no-exit-when-done``), and
``foxglove/client/operator.mjs`` -- npm ``@foxglove/ws-protocol``'s ``FoxgloveClient`` run
with Node.js (scripts/setup_node.sh installs both; CI requires them) -- connected with
subprotocol foxglove.sdk.v1. The client lists the advertised services, calls the e-stop, then
the reset, reads the parameters and tries to set one; each effect is checked on the graph
itself (the controller's ``mode``, the board's e-stop flag in ``board/state``), not only in the
services' answers. ``arm`` is not used: it is the controller's newest service."""

import json
import os
import shlex
import shutil
import signal
import subprocess
from typing import List

import pytest
from ws_util import free_port, listening

from graph_util import ROOT, read_json_lines, ros_env, wait_for, wait_nodes_up
from wbrd_common import config as cfg
from wbrd_common import ros as wros
from wbrd_common.operator import OPERATIONS

pytestmark = pytest.mark.graph
SCRIPT = ROOT / "ros2_ws" / "wbrd_graph.sh"
CLIENT = ROOT / "foxglove" / "client"


DOC_COMMANDS = [
    shlex.split(line)
    for line in (ROOT / "docs" / "recording.md").read_text().splitlines()
    if line.startswith("node foxglove/client/operator.mjs ")
]


def _need_client() -> str:
    """node on PATH and foxglove/client/node_modules installed, else a skip (a failure in CI)."""
    node = shutil.which("node")
    if node is None or not (CLIENT / "node_modules" / "@foxglove" / "ws-protocol").is_dir():
        pytest.skip("Node.js or foxglove/client/node_modules missing (bash scripts/setup_node.sh)")
    return node


def test_foxglove_client_estops_and_resets_the_hil_graph_and_reads_parameters(tmp_path, domain, ros):
    node = _need_client()
    port = free_port()
    link = tmp_path / "tiva"
    out = open(tmp_path / "graph.out", "w")
    graph = client = None
    doc_runs: List[dict] = []
    modes: List[str] = []
    boards: List[object] = []
    wros.create_sub(ros.node, "mode", lambda m: modes.append(m.data))
    wros.create_sub(ros.node, "board/state", boards.append)
    try:
        graph = subprocess.Popen(
            ["bash", str(SCRIPT), "hil", "--foxglove", "--foxglove-port", str(port), "--port", str(link)]
            + ["--no-exit-when-done", "--no-record", "--log-dir", str(tmp_path / "logs")],
            env=ros_env(domain),
            stdout=out,
            stderr=subprocess.STDOUT,
        )
        alive = lambda: graph.poll() is None  # noqa: E731
        wait_nodes_up(domain, ["wbrd_controller", "wbrd_bridge", "wbrd_foxglove", "wbrd_sim"], 120, alive)
        wait_for(lambda: listening(port), 30, what=f"wbrd_foxglove listening on {port}")
        wait_for(
            lambda: modes[-1:] == ["idle"] and boards and not boards[-1].estop, 60, ros.spin, "idle graph"
        )

        steps = ["call:estop", "wait:estop", "call:reset", "wait:reset", "params"]
        steps.append("set:/wbrd/wbrd_controller.cycles=5")
        client = subprocess.Popen(
            [node, str(CLIENT / "operator.mjs"), f"ws://127.0.0.1:{port}", *steps],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            cwd=CLIENT,
            env={**os.environ, "WBRD_FOXGLOVE_STEP_TIMEOUT_MS": "20000"},
        )
        said: List[dict] = []
        read_json_lines(client.stdout, said)

        def advance(label: str) -> None:
            wait_for(lambda: {"waiting": label} in said or client.poll() is not None, 60, ros.spin, label)
            assert {"waiting": label} in said, said
            client.stdin.write("\n")
            client.stdin.flush()

        wait_for(lambda: {"waiting": "estop"} in said or client.poll() is not None, 60, ros.spin, "e-stop")
        # the e-stop took effect in the graph: the supervisor's safe stop, the board's latch
        wait_for(
            lambda: modes[-1] == "safe_stop" and boards[-1].estop, 20, ros.spin, "safe_stop + board e-stop"
        )
        assert list(boards[-1].duty) == [0] * 5
        advance("estop")
        wait_for(lambda: {"waiting": "reset"} in said or client.poll() is not None, 60, ros.spin, "reset")
        wait_for(
            lambda: modes[-1] == "idle" and not boards[-1].estop, 20, ros.spin, "idle, board e-stop cleared"
        )
        advance("reset")
        assert client.wait(60) == 0, said
        # the docs' commands as typed (docs/recording.md, Foxglove), on this graph's port
        for argv in DOC_COMMANDS:
            r = subprocess.run(
                [node, *(a.replace(":8765", f":{port}") for a in argv[1:])],
                capture_output=True,
                text=True,
                cwd=ROOT,
                timeout=120,
            )
            assert r.returncode == 0, (argv, r.stdout, r.stderr)
            doc_runs.append(json.loads(r.stdout.splitlines()[-1]))
    finally:
        if client is not None and client.poll() is None:
            client.kill()
        if graph is not None and graph.poll() is None:
            graph.send_signal(signal.SIGINT)
            graph.wait(60)
        out.close()
    text = (tmp_path / "graph.out").read_text()
    assert graph.returncode == 130, text[-3000:]
    report = said[-1]
    assert report["server"]["capabilities"][:2] == ["services", "parameters"], report["server"]
    assert report["server"]["supportedEncodings"] == ["json"]
    assert report["services"] == sorted(f"/wbrd/operator/{op}" for op in OPERATIONS)
    estop, _, reset, _, params, refused = report["steps"]
    assert estop["response"]["success"] is True, estop
    assert [(c["service"], c["outcome"]) for c in estop["response"]["calls"]] == [
        ("/wbrd/wbrd_bridge/estop", "ok"),
        ("/wbrd/wbrd_controller/estop", "ok"),
    ]
    assert estop["response"]["message"].splitlines()[0].startswith("estop: /wbrd/wbrd_bridge/estop ok: ")
    assert reset["response"]["success"] is True, reset
    assert [(c["service"], c["outcome"]) for c in reset["response"]["calls"]] == [
        ("/wbrd/wbrd_bridge/estop_reset", "ok"),
        ("/wbrd/wbrd_controller/reset", "ok"),
    ]
    # the running nodes' parameters, read live (their values in force, from config/ and -p)
    ctrl, bridge = cfg.load_node_params("wbrd_controller"), cfg.load_node_params("wbrd_bridge")
    p = params["parameters"]
    assert p["/wbrd/wbrd_controller.controller"] == ctrl["controller"]
    assert p["/wbrd/wbrd_controller.cycles"] == ctrl["cycles"]
    assert p["/wbrd/wbrd_controller.gait.phase_duration"] == ctrl["gait"]["phase_duration"]
    assert p["/wbrd/wbrd_controller.supervisor.ts"] == ctrl["supervisor"]["ts"]
    assert p["/wbrd/wbrd_bridge.port"] == str(link)  # the graph's -p port:=, not the file's
    assert p["/wbrd/wbrd_bridge.duty_cap"] == bridge["duty_cap"]
    assert p["/wbrd/wbrd_sim.scenario"] == cfg.load_node_params("wbrd_sim")["scenario"]
    assert not any(k.startswith("/wbrd/wbrd_foxglove.") for k in p)
    # the set is refused: the value stays, and a Warning status says why
    assert refused["parameters"] == {"/wbrd/wbrd_controller.cycles": ctrl["cycles"]}, refused
    warnings = [s["message"] for s in report["statuses"] if s["level"] == 1]
    assert any("read-only" in m and "/wbrd/wbrd_controller.cycles" in m for m in warnings), report["statuses"]
    # the docs' e-stop, then reset + parameters: each call answered ok
    assert [[st["step"] for st in run["steps"]] for run in doc_runs] == [
        ["call:estop"],
        ["call:reset", "params"],
    ]
    for run in doc_runs:
        for st in run["steps"]:
            assert st.get("response", {"success": True})["success"] is True, st
    assert doc_runs[1]["steps"][1]["parameters"]["/wbrd/wbrd_bridge.port"] == str(link)
