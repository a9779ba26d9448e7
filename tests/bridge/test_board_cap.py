"""The run-time duty cap and the info frame (protocol v3) in the codec and the Python board
core, directly (the same rules on the three board faces: tests/firmware/test_conformance.py;
in C: firmware/test/test_core.c). Independent anchors: the cap frame and the telemetry's cap
byte hand-built here with binascii's CRC (a peer implementation of CRC-16/CCITT-FALSE)."""

import binascii

import pytest

from wbrd_bridge.board import Board
from wbrd_bridge.protocol import (
    PROTOCOL_VERSION,
    Cap,
    FrameDecoder,
    Info,
    InfoRequest,
    ProtocolError,
    Telemetry,
    cap_in_force,
    encode_cap,
    encode_command,
    encode_info,
    info_request,
    stop_frame,
)


def crc(body: bytes) -> bytes:
    return binascii.crc_hqx(body, 0xFFFF).to_bytes(2, "big")


def test_cap_and_info_request_frames_are_byte_exact():
    assert encode_cap(80) == b"\xa5\x5a\x02\x50" + crc(b"\x02\x50")
    assert info_request() == b"\xa5\x5a\x03\x00" + crc(b"\x03\x00")
    (c, q) = FrameDecoder().feed(encode_cap(80) + info_request())
    assert (c, q) == (Cap(80), InfoRequest(0))
    body = b"\x85\x03\xc8" + b"v3-1-gabc".ljust(24, b"\0")
    assert encode_info(Info(3, 200, "v3-1-gabc")) == b"\xa5\x5a" + body + crc(body)
    assert len(encode_info(Info(3, 200, "x" * 30))) == 31
    (i,) = FrameDecoder().feed(encode_info(Info(3, 200, "x" * 30)))
    assert i == Info(3, 200, "x" * 24)  # the build identity is cut at 24 bytes


@pytest.mark.parametrize("bad", [0, 256, -1, 80.0, True, "80"])
def test_encode_cap_refuses_what_is_not_a_cap(bad):
    with pytest.raises(ProtocolError):
        encode_cap(bad)


def test_cap_in_force_is_what_the_bridge_waits_for():
    t = Telemetry(0, (0,) * 5, (1, 1), (0, 0), (False, False), True, False, False, False, 0, 0)
    assert t.duty_cap == 255 and not cap_in_force(t, 80)  # a board fresh from a reset
    t80 = Telemetry(0, (0,) * 5, (1, 1), (0, 0), (False, False), True, False, False, False, 0, 0, False, 80)
    assert cap_in_force(t80, 80) and cap_in_force(t80, 100) and not cap_in_force(t80, 79)


def replies(board: Board, frame: bytes, now: float):
    return FrameDecoder().feed(b"".join(board.receive(frame, now)))


def test_board_core_cap_rules():
    b = Board(duty_cap=200)
    assert b.cap_in_force == 200  # reset: the compiled cap
    (t,) = replies(b, encode_cap(80), 0.0)[-1:]  # idle (power-on, tripped): any cap
    assert t.duty_cap == 80 and t.rejected == 0
    replies(b, stop_frame(1), 0.01)
    (t,) = replies(b, encode_command([255, -255, 10, 0, 0], (1, 0), 2), 0.02)
    assert t.duty == (80, -80, 10, 0, 0)
    (t,) = replies(b, encode_cap(150), 0.03)  # a raise while driving: refused
    assert (t.duty_cap, t.rejected, t.duty[0]) == (80, 1, 80)
    (t,) = replies(b, encode_cap(40), 0.04)  # lowering: at once, no command needed
    assert (t.duty_cap, t.duty[:2], t.seq) == (40, (40, -40), 2)
    assert len(b.applied) == 2  # the cap frames were not commands
    replies(b, encode_command([0] * 5, (1, 1), 3, enable=False), 0.05)
    (t,) = replies(b, encode_cap(255), 0.06)  # idle: a raise, up to the compiled cap
    assert t.duty_cap == 200
    b.state.estop = True  # e-stop latched counts as idle too
    assert b.idle()
    assert Board(duty_cap=200).state.cap == 200  # a new board (a reset): the compiled cap again


def test_board_core_answers_an_info_request_only():
    b = Board(duty_cap=120, build="bench-7")
    (i,) = replies(b, info_request(), 0.0)
    assert i == Info(PROTOCOL_VERSION, 120, "bench-7")
    assert replies(b, b"\xa5\x5a\x03\x01" + crc(b"\x03\x01"), 0.0) == []  # reserved byte set
    assert b.state.rejected == 0 and b.applied == []


def test_a_stuck_sensor_reads_its_value_whatever_the_pump():
    b = Board()
    b.sensor_stuck[0] = 0.0
    replies(b, stop_frame(1), 0.0)
    for k in range(1, 10):
        replies(b, encode_command([0] * 5, (1, 1), 1 + k, enable=False), 0.05 * k)
    t = b.telemetry_fields(0.5)
    assert t.vacuum_kpa[0] == 0 and not t.sealed[0]
    assert t.vacuum_kpa[1] == 60 and t.sealed[1]  # 60 (1 - e^-5): the model's 60 kPa level
