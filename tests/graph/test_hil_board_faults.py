"""Mid-walk faults through the firmware board (graph mode hil, ``--board DEV``). The test owns
the board — the firmware's lm3s6965evb image in QEMU (tests/firmware/boards.py ``Qemu``) —
and hands its pty to the graph as a serial device (``--board /dev/pts/N``, the LaunchPad
path), so it can reset the chip (QMP ``system_reset``) or open its e-stop loop (PF1) while
the twin walks through it. What must follow is what the robot would show: the board's safe
outputs in its telemetry, the bridge's fault, the controller's safe stop."""

import sys
import time
from pathlib import Path

import pytest
from rclpy.serialization import deserialize_message
from std_msgs.msg import String

from graph_util import start_graph, wait_for
from wbrd_bag.bag_reader import read_messages
from wbrd_bridge.protocol import stop_frame
from wbrd_interfaces.msg import Actuation, BoardState

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "firmware"))
from boards import Link, Qemu  # noqa: E402

pytestmark = pytest.mark.graph


def _ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _walk_until_phase_a(tmp_path, board: Qemu):
    """The hil graph on ``board``'s pty; returns once the gait is in its first phase a."""
    proc = start_graph(
        "hil",
        "--start",
        "--board",
        board.path,
        "--bag-dir",
        str(tmp_path / "bags"),
        log_dir=tmp_path / "logs",
    )
    log = tmp_path / "logs" / "wbrd_controller.log"
    wait_for(lambda: log.exists() and "-> a at t=" in log.read_text(), 300, what="the gait's phase a")
    return proc, log


def _after(tmp_path, t_wall):
    """(board/state reports after wall time t_wall, the actuations, the modes) from the bag."""
    (bag,) = sorted((tmp_path / "bags").iterdir())
    states, acts, modes = [], [], []
    for m in read_messages(bag):
        if m.topic == "/wbrd/board/state":
            states.append(deserialize_message(m.data, BoardState))
        elif m.topic == "/wbrd/actuation":
            acts.append(deserialize_message(m.data, Actuation))
        elif m.topic == "/wbrd/mode":
            modes.append(deserialize_message(m.data, String).data)
    return [s for s in states if _ns(s.header.stamp) / 1e9 >= t_wall], acts, modes


# Measured 22 Dec 2026 on the 2-core box (3 helpers' load) with
#   WBRD_TEST_DOMAIN_BASE=224 .venv/bin/python -m pytest -q -s tests/graph/test_hil_board_faults.py
# (the figures are printed): reset -> the bridge's first board/state with watchdog + duty 0,
# and e-stop input -> first board/state with the e-stop flag and duty 0. Bounds below.
RESET_TO_SAFE_S = 0.5  # the firmware's power-on telemetry follows its reset at once
ESTOP_TO_DUTY0_S = 0.5  # 20 ms debounce + telemetry (the reply to the next frame, <= 50 ms)


def test_qemu_reset_mid_walk_is_a_bridge_fault_and_a_safe_stop(tmp_path):
    board = Qemu(tmp_path)
    try:
        proc, log = _walk_until_phase_a(tmp_path, board)
        t_reset = time.time()
        board.qmp("system_reset")
        out, _ = proc.communicate(timeout=120)
    finally:
        board.close()
    ctl = log.read_text()
    assert proc.returncode != 0 and "safe stop" in ctl, out[-3000:]
    bridge = (tmp_path / "logs" / "wbrd_bridge.log").read_text()
    assert "link fault" in bridge and "board reset cause" in bridge
    states, acts, modes = _after(tmp_path, t_reset)
    safe = [s for s in states if s.watchdog and list(s.duty) == [0] * 5 and s.rear_pump and s.front_pump]
    assert safe, "no board report of its safe outputs after the reset"
    dt = _ns(safe[0].header.stamp) / 1e9 - t_reset
    print(f"QEMU reset -> board reports watchdog, duty 0, pumps holding: {dt * 1000:.0f} ms")
    assert dt <= RESET_TO_SAFE_S
    assert modes[-1] == "safe_stop"
    assert list(acts[-1].duty) == [0] * 5 and acts[-1].rear_pump and acts[-1].front_pump


def test_estop_at_the_board_input_stops_the_walk_and_stays_latched_across_reset(tmp_path):
    board = Qemu(tmp_path)
    try:
        proc, log = _walk_until_phase_a(tmp_path, board)
        t_open = time.time()
        board.estop_button(True)  # the e-stop loop opens at the board's input
        out, _ = proc.communicate(timeout=120)
        assert proc.returncode != 0 and "safe stop" in log.read_text(), out[-3000:]
        # the graph is gone; the loop is still open: the board resets and must come up latched
        board.qmp("system_reset")
        link = Link(board.fd)
        link.read(0.3)
        board.estop_button(False)  # the loop closes again: the latch holds (an e-stop reset frame clears it)
        link.read(0.1)  # > the 20 ms debounce
        after = link.exchange(stop_frame(1), window=0.1)
    finally:
        board.close()
    states, acts, modes = _after(tmp_path, t_open)
    stopped = [s for s in states if s.estop and list(s.duty) == [0] * 5]
    assert stopped, "no board report of its e-stop with duty 0"
    dt = _ns(stopped[0].header.stamp) / 1e9 - t_open
    print(f"e-stop input -> board reports e-stop, duty 0: {dt * 1000:.0f} ms")
    assert dt <= ESTOP_TO_DUTY0_S
    assert modes[-1] == "safe_stop"
    assert link.boots, "no boot frame after the reset"
    assert after.estop and after.duty == (0,) * 5, after  # latched across the reset, loop closed
