"""The HIL sensor frame (protocol.HilSensor): a twin's cup vacuum and e-stop loop reach the
board's own rules — accepted only by a HIL build (``make -C firmware qemu HIL=1``, telemetry
status bit 7; the Python core's ``Board(hil=True)``), refused and counted by a normal one
(the Python board core, the QEMU image, the TM4C1294 image under the emulator)."""

from typing import Callable, List

import pytest
from boards import QEMU_HIL_ELF, Emulator, Link, Qemu, Tiva

from wbrd_bridge.board import Board
from wbrd_bridge.protocol import FrameDecoder, Telemetry, encode_command, encode_hil_sensor, stop_frame


class QemuHil(Qemu):
    """The QEMU image built with HIL=1."""

    name = "qemu-hil"
    image = QEMU_HIL_ELF


@pytest.mark.parametrize("kind", [Emulator, Qemu, Tiva], ids=["emulator", "qemu", "tiva"])
def test_a_normal_build_refuses_and_counts_hil_frames(kind, tmp_path):
    b = kind(tmp_path)
    try:
        link = Link(b.fd)
        link.read(0.15)
        t = link.exchange(stop_frame(1))
        assert not t.hil and t.rejected == 0
        t = link.exchange(encode_hil_sensor((50, 50), estop_open=True))  # answered: refused
        assert t.rejected == 1 and not t.estop and not t.hil
        t = link.exchange(encode_command([5, 0, 0, 0, 0], (0, 0), 2))
        assert t.duty == (5, 0, 0, 0, 0) and not t.estop and t.rejected == 1
    finally:
        b.close()


def hil_rules(send: Callable[[bytes], None], exchange: Callable[[bytes], Telemetry]) -> None:
    """What a HIL build does with the frame (each board kind runs the same steps)."""
    t = exchange(stop_frame(1))
    assert t.hil and t.rejected == 0
    send(encode_hil_sensor((50, 10)))  # accepted: no answer
    t = exchange(encode_command([7, 0, 0, 0, -7], (0, 0), 2))  # pumps off: the model would read 0
    assert t.vacuum_kpa == (50, 10) and t.sealed == (True, False) and t.rejected == 0
    assert t.duty == (7, 0, 0, 0, -7)
    send(encode_hil_sensor((30, 10)))  # between seal_off 25 and seal_on 40: still sealed
    assert exchange(encode_command([7, 0, 0, 0, -7], (0, 0), 3)).sealed == (True, False)
    send(encode_hil_sensor((25, 41)))  # at seal_off / over seal_on
    assert exchange(encode_command([7, 0, 0, 0, -7], (0, 0), 4)).sealed == (False, True)
    send(encode_hil_sensor((25, 41), estop_open=True))  # the loop opens: latched, duty 0
    t = exchange(encode_command([7, 0, 0, 0, -7], (0, 0), 5))
    assert t.estop and t.duty == (0,) * 5 and t.pumps == (1, 1)
    send(encode_hil_sensor((25, 41)))  # closed again: still latched until the reset frame
    assert exchange(encode_command([7, 0, 0, 0, 0], (0, 0), 6)).estop
    t = exchange(encode_command([0] * 5, (1, 1), 7, enable=False, estop_reset=True))
    assert not t.estop


def test_a_hil_build_feeds_the_frame_to_its_rules_qemu(tmp_path):
    b = QemuHil(tmp_path)
    try:
        link = Link(b.fd)
        link.read(0.15)
        hil_rules(lambda f: (link.send(f), link.read(0.005)) and None, lambda f: link.exchange(f))
    finally:
        b.close()


def test_a_hil_build_feeds_the_frame_to_its_rules_python_core():
    board, dec, now = Board(hil=True), FrameDecoder(), [0.0]

    def feed(frame: bytes) -> List[Telemetry]:
        now[0] += 0.005
        out = [f for r in board.receive(frame, now[0]) for f in dec.feed(r) if isinstance(f, Telemetry)]
        board.tick(now[0])
        return out

    def exchange(frame: bytes) -> Telemetry:
        (t,) = feed(frame)
        return t

    def send_only(frame: bytes) -> None:
        assert feed(frame) == []  # accepted: no answer

    hil_rules(send_only, exchange)
