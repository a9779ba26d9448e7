"""The bring-up command against the same boards as the hil walk (issue: HIL on the TIVA):
`ros2_ws/wbrd_graph.sh hil --bringup` runs the twin (the plant, its camera and the camera
node; no controller, no bridge) and `wbrd_bringup --port PORT` drives the board as it would
the robot's: the twin's own board core, and the firmware's QEMU and TM4C1294 HIL images
behind the twin's serial tap (a HIL build takes the twin's cup vacuum; a normal build models
its own cup, so its pump test reports the sensor stuck, as it should). Pumps, polarity and
dead zones as measured on the twin, nothing written.

Measured 22 Dec 2026: every step ok on the twin's board (4.3 s), QEMU's HIL image (7.4 s) and the TM4C1294 HIL image;
polarities as the contract, the 5 joints lift at duty 2-24 counts."""

from __future__ import annotations

import json
import os
import signal
import subprocess

import pytest

from graph_util import ROOT, executable, next_domain, ros_env, start_graph, wait_for

pytestmark = pytest.mark.graph
BUILD = ROOT / "firmware" / "build"


@pytest.mark.parametrize(
    "board",
    [
        [],
        ["--board", "qemu", "--firmware", str(BUILD / "lm3s6965-hil" / "wbrd_fw.elf")],
        ["--board", "tm4c-emu", "--firmware", str(BUILD / "tm4c1294-hil" / "wbrd_fw.elf")],
    ],
    ids=["twin-board", "qemu-hil", "tm4c-emu-hil"],
)
def test_bringup_runs_against_the_hil_boards(board, tmp_path):
    for i, a in enumerate(board):
        if a == "--firmware":
            assert os.path.isfile(board[i + 1]), "make -C firmware all builds the HIL images"
    d = next_domain()
    port = tmp_path / "tiva"
    graph = start_graph(
        "hil",
        "--bringup",
        "--domain",
        str(d),
        "--port",
        str(port),
        "--no-record",
        *board,
        log_dir=tmp_path / "logs",
    )
    try:
        wait_for(lambda: port.exists() or graph.poll() is not None, 120, what="the twin's serial port")
        assert graph.poll() is None, graph.stdout.read()[-3000:]
        report = tmp_path / "bringup.json"
        r = subprocess.run(
            [
                str(executable("wbrd_bridge", "wbrd_bringup")),
                "--port",
                str(port),
                "--yes",
                "--no-write",
                "--report",
                str(report),
                "--timeout",
                "30",
            ],
            capture_output=True,
            text=True,
            timeout=300,
            env=ros_env(d),
        )
        assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
        got = json.loads(report.read_text())
    finally:
        if graph.poll() is None:
            graph.send_signal(signal.SIGINT)
        graph.communicate(timeout=60)
    assert got["ok"] and got["written"] == [] and got["direction_flip"] == [False] * 5
    assert [p["ok"] for p in got["pumps"]] == [True, True]
    assert all(p["vacuum_on_kpa"] >= 40 and p["vacuum_off_kpa"] <= 25 for p in got["pumps"])
    assert [j["ok"] for j in got["joints"]] == [True] * 5
    assert all(j["jog_deg"] < -2.0 for j in got["joints"])  # duty -40 lowers every angle (the contract)
