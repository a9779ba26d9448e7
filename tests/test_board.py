"""The board core's rules (wbrd_bridge.board): reserved bits, sequence window, stale frames
after a watchdog trip and the re-arm frame, e-stop latch/reset, vacuum model with hysteresis,
telemetry fields. Times are exact (the core is pure)."""

import math

import pytest

from wbrd_bridge.board import SEQ_WINDOW, Board
from wbrd_bridge.protocol import FrameDecoder, encode_command, make_frame, stop_frame


def tel(board, now):
    (t,) = FrameDecoder().feed(board.telemetry(now))
    return t


def armed(now=0.0, **kw):
    b = Board(**kw)
    assert b.receive(stop_frame(1), now)  # re-arm: power-on counts as a trip
    return b


def test_power_on_is_tripped_and_refuses_enable_frames():
    b = Board()
    t = tel(b, 0.0)
    assert t.watchdog and t.pumps == (1, 1) and t.duty == (0,) * 5 and t.seq == 0
    (reply,) = b.receive(encode_command([50, 0, 0, 0, 0], (1, 0), 1), 0.01)
    t = FrameDecoder().feed(reply)[0]
    assert t.rejected == 1 and t.watchdog and t.duty == (0,) * 5 and b.applied == []
    b.receive(stop_frame(77), 0.02)  # re-arm with any seq
    b.receive(encode_command([50, 0, 0, 0, 0], (1, 0), 78), 0.03)
    t = tel(b, 0.03)
    assert not t.watchdog and t.seq == 78 and t.duty == (50, 0, 0, 0, 0) and t.pumps == (1, 0)
    assert [c.seq for c in b.applied] == [77, 78] and b.outputs[-1] == ((50, 0, 0, 0, 0), (1, 0))


def test_sequence_window():
    b = armed()  # last seq 1
    b.receive(encode_command([1, 0, 0, 0, 0], (1, 1), 2), 0.01)
    assert b.state.seq == 2 and SEQ_WINDOW == 127
    # from 2: +0 duplicate, +128 and +255 (behind) refused; +127 accepted; then from 129: +127 (wraps to 0)
    for s, accepted in [(2, False), (130, False), (1, False), (129, True), (129, False), (0, True)]:
        n = len(b.applied)
        b.receive(encode_command([s % 200, 0, 0, 0, 0], (1, 1), s), 0.02)
        assert (len(b.applied) == n + 1) == accepted, s
    assert b.state.seq == 0 and b.state.rejected == 4
    assert tel(b, 0.03).rejected == 4


@pytest.mark.parametrize(
    "body_tail", [(0x20, 0, 1), (0, 0x04, 1), (0, 0, 0x08), (0x80, 0, 0), (0, 0x80, 0), (0, 0, 0x80)]
)
def test_reserved_bits_are_refused(body_tail):
    b = armed()
    d, p, f = body_tail
    b.receive(make_frame(bytes([0x01, 2, 10, 0, 0, 0, 0, d, p, f])), 0.01)
    assert b.state.rejected == 1 and b.state.seq == 1 and len(b.applied) == 1
    b.receive(encode_command([10, 0, 0, 0, 0], (1, 1), 2), 0.02)  # the same seq, clean: accepted
    assert b.state.seq == 2 and b.state.duty == (10, 0, 0, 0, 0)


def test_watchdog_timing_and_stale_frames():
    b = armed(watchdog_s=0.25)
    b.receive(encode_command([50, -60, 0, 0, 0], (1, 0), 2), now=0.0)
    b.tick(0.2499)
    assert b.state.duty == (50, -60, 0, 0, 0) and not b.state.watchdog
    b.receive(encode_command([1, 0, 0, 0, 0], (1, 0), 2), now=0.2), b.tick(0.2499)  # refused: no feed
    assert not b.state.watchdog
    b.tick(0.25)
    assert b.state.watchdog and b.state.duty == (0,) * 5 and b.state.pumps == (1, 1)
    # stale: the next frames in sequence do not move a motor
    for s in (3, 4, 5):
        b.receive(encode_command([99, 0, 0, 0, 0], (0, 0), s), 0.3)
    assert b.state.duty == (0,) * 5 and b.state.rejected == 4 and tel(b, 0.3).watchdog
    b.receive(stop_frame(6), 0.31)
    assert not b.state.watchdog and b.state.pumps == (1, 1)
    b.receive(encode_command([99, 0, 0, 0, 0], (0, 0), 7), 0.32)
    assert b.state.duty == (99, 0, 0, 0, 0) and b.state.pumps == (0, 0)


def test_trip_before_a_late_frame():
    """A frame that arrives after the watchdog deadline with no tick in between is stale."""
    b = armed(watchdog_s=0.25)
    b.receive(encode_command([50, 0, 0, 0, 0], (1, 1), 2) + encode_command([1, 0, 0, 0, 0], (1, 1), 3), 0.0)
    b.receive(encode_command([60, 0, 0, 0, 0], (1, 1), 4), 0.26)
    assert b.state.watchdog and b.state.duty == (0,) * 5 and b.state.rejected == 1 and b.state.seq == 3


def test_estop_latch_and_reset():
    b = armed()
    b.receive(encode_command([40, 0, 0, 0, 0], (0, 1), 2), 0.01)
    b.receive(encode_command([40, 0, 0, 0, 0], (0, 1), 3, estop=True), 0.02)
    assert b.state.estop and b.state.duty == (0,) * 5 and b.state.pumps == (1, 1)
    b.receive(encode_command([40, 0, 0, 0, 0], (0, 1), 4), 0.03)  # accepted, feeds, drives nothing
    assert b.state.seq == 4 and b.state.duty == (0,) * 5 and tel(b, 0.03).estop
    b.receive(encode_command([0] * 5, (1, 1), 5, enable=True, estop_reset=True), 0.04)  # reset needs enable 0
    assert b.state.estop and b.state.rejected == 1
    b.receive(
        encode_command([0] * 5, (1, 1), 250, enable=False, estop=True), 0.05
    )  # out of window: still latches
    assert b.state.rejected == 2
    b.receive(encode_command([0] * 5, (1, 1), 5, enable=False, estop_reset=True), 0.06)
    assert not b.state.estop
    b.receive(encode_command([40, 0, 0, 0, 0], (0, 1), 6), 0.07)
    assert b.state.duty == (40, 0, 0, 0, 0) and b.state.pumps == (0, 1)
    # the board input: latched while active, reset refused to clear it until released
    b.estop_input = True
    b.tick(0.08)
    assert b.state.estop and b.state.duty == (0,) * 5
    b.receive(encode_command([0] * 5, (1, 1), 7, enable=False, estop_reset=True), 0.09)
    assert b.state.estop
    b.estop_input = False
    b.receive(encode_command([0] * 5, (1, 1), 8, enable=False, estop_reset=True), 0.10)
    assert not b.state.estop


def test_fault_input_forces_safe_outputs():
    b = armed()
    b.receive(encode_command([40, 0, 0, 0, 0], (0, 0), 2), 0.01)
    b.fault_input = True
    t = tel(b, 0.02)
    assert t.fault and t.duty == (0,) * 5 and t.pumps == (1, 1) and not t.estop
    b.fault_input = False
    assert tel(b, 0.03).duty == (40, 0, 0, 0, 0)


def test_vacuum_first_order_and_hysteresis():
    b = armed(vacuum_level_kpa=60, vacuum_tau_s=0.1, seal_on_kpa=40, seal_off_kpa=25)
    b.receive(encode_command([0] * 5, (0, 0), 2), 0.0)
    b.receive(encode_command([0] * 5, (1, 0), 3), 0.1)  # rear pump on at 0.1 (vacuum 0)
    t_seal = 0.1 + 0.1 * math.log(3)  # 60 (1 - e^-t/tau) = 40
    for now in (0.15, 0.2):
        b.receive(encode_command([0] * 5, (1, 0), b.state.seq + 1), now)
    assert b.state.vacuum[0] == pytest.approx(60 * (1 - math.exp(-1)), abs=1e-9)
    assert tel(b, t_seal - 1e-4).sealed == (False, False)
    t = tel(b, t_seal + 1e-4)
    assert t.sealed == (True, False) and t.vacuum_kpa == (40, 0)
    assert b.state.vacuum[0] == pytest.approx(40.0, abs=0.03)
    assert tel(b, 0.1 + 1.0).vacuum_kpa == (60, 0)
    assert b.state.watchdog  # 1 s without a frame: tripped, pumps held
    b.receive(encode_command([0] * 5, (0, 0), 0, enable=False), 1.1)  # re-arm, pumps off: decays from 60
    t_off = 1.1 + 0.1 * math.log(60 / 25)
    assert tel(b, t_off - 1e-3).sealed[0] and not tel(b, t_off + 1e-3).sealed[0]
    b.tick(1.5, vacuum_kpa=(30, 41))  # a sensor / twin reading instead
    assert b.state.sealed == [False, True] and b.state.vacuum == [30.0, 41.0]


def test_frame_error_flag_and_counts():
    b = armed()
    bad = bytearray(encode_command([1, 2, 3, 4, 5], (1, 1), 2))
    bad[5] ^= 1
    assert b.receive(bytes(bad), 0.01) == []  # no reply to a corrupt frame
    t1, t2 = tel(b, 0.02), tel(b, 0.03)
    assert t1.frame_error and t1.errors == 1 and not t2.frame_error and t2.errors == 1


def test_board_config_is_checked():
    with pytest.raises(ValueError):
        Board(seal_on_kpa=20, seal_off_kpa=25)


def test_duty_cap_boot_frame_and_saturated_sensor():
    """The board clips |duty| to duty_cap; the boot frame precedes the reply to a re-arm
    only; a saturated sensor is reported, not a fault (firmware/test/test_core.c, the same)."""
    from wbrd_bridge.protocol import RESET_FAULT, Boot, FrameDecoder, Telemetry, encode_command, stop_frame

    b = Board(duty_cap=100, boot=Boot(RESET_FAULT, 3))
    first = FrameDecoder().feed(b"".join(b.receive(stop_frame(1), 0.0)))
    assert first[0] == Boot(RESET_FAULT, 3, 0) and isinstance(first[1], Telemetry) and len(first) == 2
    (t,) = FrameDecoder().feed(
        b"".join(b.receive(encode_command([255, -255, 99, -100, 101], (1, 1), 2), 0.01))
    )
    assert t.duty == (100, -100, 99, -100, 100)
    b.saturated_input = True
    t = b.telemetry_fields(0.02)
    assert t.saturated and not t.fault and t.duty == (100, -100, 99, -100, 100)
