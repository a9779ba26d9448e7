"""Mid-walk faults through the firmware board (graph mode hil, ``--board DEV``). The test owns
the board — the firmware's lm3s6965evb image in QEMU (tests/firmware/boards.py ``Qemu``) —
and hands its pty to the graph as a serial device (``--board /dev/pts/N``, the LaunchPad
path), so it can reset the chip (QMP ``system_reset``) or open its e-stop loop (PF1) while
the twin walks through it. Figures measured 22 Dec 2026 (``-s`` prints them): reset -> the
board's report of its safe outputs 18 ms; e-stop input -> its report of e-stop and duty 0
41 and 72 ms (20 ms debounce + the next frame's reply; two runs). What must follow is what the robot would show: the board's safe
outputs in its telemetry, the bridge's fault, the controller's safe stop."""

import signal
import sys
import time
from pathlib import Path

import pytest
from hil_bag import ns as _ns
from hil_bag import seal_loss_walk
from rclpy.serialization import deserialize_message
from std_msgs.msg import String

from graph_util import start_graph, wait_for
from wbrd_bag.bag_reader import read_messages
from wbrd_bridge.protocol import encode_command, stop_frame
from wbrd_interfaces.msg import Actuation, BoardState

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "firmware"))
from boards import QEMU_HIL_ELF, Link, Qemu, Tiva  # noqa: E402

pytestmark = pytest.mark.graph


def _walk_until_phase_a(tmp_path, port: str):
    """The hil graph on the board's serial port ``port``; returns once the gait is in its
    first phase a."""
    proc = start_graph(
        "hil",
        "--start",
        "--board",
        port,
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


# Measured 22 Dec 2026 on the 2-core box with
#   WBRD_TEST_DOMAIN_BASE=224 .venv/bin/python -m pytest -q -s tests/graph/test_hil_board_faults.py
# (it prints the times in ms: they are figures, not assertions: tests assert no wall-clock
# times). Asserted in board reports instead (board/state, one per telemetry): after the
# reset / the e-stop input, how many reports still show a duty before the first safe one.
REPORTS_BEFORE_SAFE = 2  # the reply to the command in flight, and one more on a loaded box


def _driving_before(states, safe):
    """Reports with a non-zero duty before the first report that ``safe`` accepts (None: none is)."""
    for i, s in enumerate(states):
        if safe(s):
            return sum(1 for x in states[:i] if any(x.duty))
    return None


# (The HardFault case once crashed the bridge: rclpy refused its boot-frame log call changing
# severity between calls, power-on then fault; the bridge now logs them from two sites.)
RESET_KINDS = ["qemu-reset", "tiva-hardfault"]


@pytest.mark.parametrize("kind", RESET_KINDS)
def test_a_board_reset_mid_walk_is_a_bridge_fault_with_the_boards_safe_outputs(kind, tmp_path):
    """A chip reset mid-walk (QEMU: QMP system_reset; the emulated TM4C1294: a HardFault,
    wbrd_tiva_emu's SIGUSR1, whose handler drives the outputs safe and resets the chip): the
    board's telemetry shows its power-on state (watchdog, duty 0, pumps holding) and the
    bridge reports a link fault (and, for the HardFault, the boot frame's fault cause), and the
    controller safe-stops. (The bridge re-arms a reset board by itself within ~0.12 s: the
    controller saw its watchdog flag in 4 of 5 QEMU runs on 22 Dec 2026 while it read only the
    last board report at each measurement; it now counts every alarm reported since the last
    measurement.)"""
    board = Qemu(tmp_path) if kind == "qemu-reset" else Tiva(tmp_path)
    try:
        proc, log = _walk_until_phase_a(tmp_path, board.path if kind == "qemu-reset" else str(board.link))
        t_reset = time.time()
        if kind == "qemu-reset":
            board.qmp("system_reset")
        else:
            board.proc.send_signal(signal.SIGUSR1)
        out, _ = proc.communicate(timeout=180)
    finally:
        board.close()
    bridge = (tmp_path / "logs" / "wbrd_bridge.log").read_text()
    assert "link fault: board watchdog tripped while commanding" in bridge, out[-3000:]
    assert bridge.count("board reset cause") >= 2  # the walk's start, and the reset
    if kind == "tiva-hardfault":
        assert "exception 3: HardFault" in bridge, bridge[-3000:]
    states, acts, modes = _after(tmp_path, t_reset)

    def is_safe(s):
        return s.watchdog and not any(s.duty) and s.rear_pump and s.front_pump

    safe = [s for s in states if is_safe(s)]
    assert safe, "no board report of its safe outputs after the reset"
    ms = (_ns(safe[0].header.stamp) / 1e9 - t_reset) * 1000
    stopped = "safe stop" in log.read_text()
    print(
        f"{kind} -> board reports watchdog, duty 0, pumps holding: {ms:.0f} ms; controller stopped: {stopped}"
    )
    n = _driving_before(states, is_safe)
    assert n is not None and n <= REPORTS_BEFORE_SAFE, n
    assert stopped and modes[-1] == "safe_stop", log.read_text()[-2000:]
    assert list(acts[-1].duty) == [0] * 5 and acts[-1].rear_pump and acts[-1].front_pump


def test_estop_at_the_board_input_stops_the_walk_and_stays_latched_across_reset(tmp_path):
    board = Qemu(tmp_path)
    try:
        proc, log = _walk_until_phase_a(tmp_path, board.path)
        t_open = time.time()
        board.estop_button(True)  # the e-stop loop opens at the board's input
        out, _ = proc.communicate(timeout=120)
        assert proc.returncode != 0 and "safe stop" in log.read_text(), out[-3000:]
        # the graph is gone; the board resets with its loop still open. (QEMU's reset also
        # resets its gamepad line to closed, which no wire does: the test opens it again.)
        board.qmp("system_reset")
        link = Link(board.fd)
        link.read(0.2)
        board.estop_button(True)
        link.read(0.1)  # > the 20 ms debounce
        board.estop_button(False)  # the loop closes: the latch must hold
        link.read(0.1)
        held = link.exchange(stop_frame(1), window=0.1)
        cleared = link.exchange(
            encode_command([0] * 5, (1, 1), 2, enable=False, estop_reset=True), window=0.1
        )
    finally:
        board.close()
    states, acts, modes = _after(tmp_path, t_open)

    def is_stopped(s):
        return s.estop and not any(s.duty)

    stopped = [s for s in states if is_stopped(s)]
    assert stopped, "no board report of its e-stop with duty 0"
    ms = (_ns(stopped[0].header.stamp) / 1e9 - t_open) * 1000
    print(f"e-stop input -> board reports e-stop, duty 0: {ms:.0f} ms")
    n = _driving_before(states, is_stopped)
    assert n is not None and n <= REPORTS_BEFORE_SAFE, n
    assert modes[-1] == "safe_stop"
    assert link.boots, "no boot frame after the reset"
    assert held.estop and held.duty == (0,) * 5, held  # latched after the reset, loop closed again
    assert not cleared.estop, cleared  # only the e-stop reset frame clears it


def test_seal_loss_through_injected_vacuum_ends_in_a_safe_stop(tmp_path):
    """Weak cups (config/scenarios/seal_loss.yaml) on the QEMU HIL build: the plant's cup
    vacuum reaches the firmware in HIL sensor frames; the FIRMWARE's hysteresis reports the
    held cup unsealed; the controller stops within two control periods, pumps holding.
    Measured 22 Dec 2026: reported at t = 0.10 s, safe stop at t = 0.15 s (one tick)."""
    assert QEMU_HIL_ELF.exists(), "make -C firmware qemu HIL=1"
    t_lost, t_stop = seal_loss_walk(tmp_path, "--board", "qemu", "--firmware", str(QEMU_HIL_ELF))
    print(f"seal loss through the HIL firmware: reported at t={t_lost:.2f} s, safe stop at t={t_stop:.2f} s")
