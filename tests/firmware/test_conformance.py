"""ONE conformance suite for every face of the board: the Python board core
(wbrd_board_emulator on a pty), the C firmware in QEMU (lm3s6965evb on a pty) and the
TM4C1294 image itself under the instruction-set emulator (wbrd_tiva_emu on a pty). Same
frames, same expected telemetry, same timings (the rules: wbrd_bridge/board.py).

Timings are measured in board time: QEMU's image reports its own millisecond count after
each telemetry (``Link.clock_on``, a test-build frame), so its watchdog and seal times are
held to 10 % of spec whatever the host's load; the Python board's clock is the host's, so
there host time (pty latency included) bounds them from below only, as for the TM4C1294
image, whose chip clock follows the host's (at most 3 ms ahead, slower when the host is
busy)."""

import random
import statistics
import time

import pytest
from boards import Emulator, Link, Qemu, Tiva, build_in_image, watchdog_trip

from wbrd_bridge.board import board_params
from wbrd_bridge.protocol import (
    PROTOCOL_VERSION,
    TYPE_INFO_REQUEST,
    Boot,
    encode_cap,
    encode_command,
    info_request,
    make_frame,
    stop_frame,
)

FIGURES = {}


@pytest.fixture(params=[Emulator, Qemu, Tiva], ids=["emulator", "qemu", "tiva"])
def board(request, tmp_path):
    b = request.param(tmp_path)
    link = Link(b.fd)
    link.name = b.name
    link.estop_button = b.estop_button
    link.power_on_cause = b.power_on_cause
    link.image = b.image
    link.read(0.15)  # the first periodic telemetry: the board runs
    if b.board_clock:
        link.clock_on()
    yield link
    b.close()


def cmd(seq, duty=(0, 0, 0, 0, 0), pumps=(1, 1), **kw):
    return encode_command(list(duty), pumps, seq, **kw)


def test_boot_frame_at_power_on_and_on_each_rearm(board):
    """The boot frame (reset cause, clock) comes before the power-on telemetry, and again
    before the reply to each accepted re-arm frame; not to a frame on an armed board."""
    ((t_boot, boot),) = board.boots
    assert boot == Boot(board.power_on_cause, 0, 0)
    assert t_boot <= board._rx[0][0]  # before (or in the same read as) the first telemetry
    board.exchange(stop_frame(1))
    assert [b for _, b in board.boots] == [boot, boot]
    board.exchange(stop_frame(2))  # armed: a plain reply
    board.exchange(cmd(3, (5, 0, 0, 0, 0)))
    assert len(board.boots) == 2


def test_power_on_rearm_and_commands_applied(board):
    (_, t), *_ = board.read(0.15)
    assert t.watchdog and t.seq == 0 and t.duty == (0,) * 5 and t.pumps == (1, 1)
    assert not (t.estop or t.fault) and t.errors == 0 and t.rejected == 0
    t = board.exchange(stop_frame(1))
    assert not t.watchdog and t.seq == 1 and t.pumps == (1, 1)
    t = board.exchange(cmd(2, (10, -20, 30, -40, 255), (1, 0)))
    assert (t.seq, t.duty, t.pumps, t.watchdog, t.rejected) == (2, (10, -20, 30, -40, 255), (1, 0), False, 0)
    t = board.exchange(
        cmd(3, (10, -20, 30, -40, 255), (0, 1), enable=False)
    )  # enable 0: PWM off, pumps as sent
    assert (t.seq, t.duty, t.pumps) == (3, (0,) * 5, (0, 1))


def test_vacuum_seal_time(board):
    """Pumps off until both cups read 0 kPa, then rear on: sealed (>= 40 kPa of 60, tau
    0.1 s) 0.1 ln 3 = 0.110 s of board time later: within 10 % in QEMU's board time, never
    sooner on the Python board (host time); the level goes on to >= 55 kPa; the front stays
    unsealed."""
    seq = 1
    t = board.exchange(cmd(seq, pumps=(0, 0), enable=False))
    end = time.monotonic() + 3.0
    while t.vacuum_kpa != (0, 0) and time.monotonic() < end:  # the cups vent
        seq += 1
        t = board.exchange(cmd(seq, pumps=(0, 0)), window=0.01)
    assert t.vacuum_kpa == (0, 0) and t.sealed == (False, False)
    seq += 1
    on_seq = seq
    sent = board.send(cmd(seq, pumps=(1, 0)))
    t0 = None if board.clock else sent  # board time: the reply that shows the pump on
    sealed_at, peak = None, 0
    while peak < 55 and time.monotonic() - sent < 2.0:
        seq += 1
        board.send(cmd(seq, pumps=(1, 0)))
        for at, t in board.read_timed(0.004):
            if t0 is None and t.seq == on_seq:
                t0 = at
            assert not t.sealed[1] and t.vacuum_kpa[1] == 0
            peak = max(peak, t.vacuum_kpa[0])
            if t.sealed[0] and sealed_at is None:
                assert t0 is not None
                sealed_at = at - t0
                assert 40 <= t.vacuum_kpa[0] <= 42
    FIGURES[f"seal_s[{board.name}]"] = sealed_at
    assert sealed_at is not None, "never sealed"
    spec = board_params()["vacuum_tau_s"] * 1.0986  # tau ln 3 (60 kPa level, 40 kPa threshold)
    if board.clock:
        assert 0.9 * spec <= sealed_at <= 1.1 * spec, sealed_at
    else:
        assert sealed_at >= 0.9 * spec, sealed_at
    assert peak >= 55  # 60 (1 - e^-3) = 57 after 0.3 s of board time


def test_watchdog_trip_timing(board):
    """No accepted frame for 0.25 s (config/bridge.yaml) -> PWM off, pumps holding: within
    10 % in QEMU's board time, never sooner on the Python board. Probed every ~2 ms with
    duplicates (refused: they do not feed the watchdog); host-time figures:
    benchmarks/firmware_watchdog.py."""
    spec = board_params()["watchdog_s"]
    tripped_at, t, before = watchdog_trip(board, 1, limit_s=1.0, board_time=board.clock)
    FIGURES[f"watchdog_s[{board.name}]"] = tripped_at
    assert before and all(b.duty == (50, 0, 0, 0, -50) for b in before)
    assert t is not None and t.duty == (0,) * 5 and t.pumps == (1, 1) and t.seq == 2
    assert tripped_at is not None, "no trip"
    if board.clock:
        assert 0.9 * spec <= tripped_at <= 1.1 * spec, tripped_at
    else:
        assert tripped_at >= spec - 0.005, tripped_at


def until_tripped(board, limit_s=2.0):
    """Wait (without sending) until the board's periodic telemetry reports the watchdog."""
    end = time.monotonic() + limit_s
    while time.monotonic() < end:
        if any(t.watchdog for _, t in board.read(0.02)):
            return
    raise AssertionError(f"no watchdog trip within {limit_s} s")


def test_stale_frames_after_a_trip(board):
    board.exchange(stop_frame(1))
    board.exchange(cmd(2, (40, 0, 0, 0, 0), (0, 0)))
    until_tripped(board)
    rejected = board.exchange(stop_frame(2)).rejected  # duplicate enable 0 frame: accepted as the re-arm
    t = board.exchange(cmd(3, (40, 0, 0, 0, 0), (0, 0)))
    assert not t.watchdog and t.duty == (40, 0, 0, 0, 0) and t.rejected == rejected == 0
    until_tripped(board)
    for s in (4, 5, 6):  # the next frames in sequence, but stale: refused
        t = board.exchange(cmd(s, (99, 0, 0, 0, 0), (0, 0)))
        assert t.watchdog and t.duty == (0,) * 5 and t.pumps == (1, 1) and t.seq == 3
    assert t.rejected == 3
    t = board.exchange(stop_frame(200))  # re-arm with any seq
    assert not t.watchdog and t.seq == 200
    t = board.exchange(cmd(201, (99, 0, 0, 0, 0), (0, 0)))
    assert t.duty == (99, 0, 0, 0, 0) and t.pumps == (0, 0) and t.rejected == 3


def test_sequence_window(board):
    board.exchange(stop_frame(10))
    # from 10: +0 duplicate, -1 behind, +128 refused; +127 accepted; from 137: +127 wraps to 8
    expected = [
        (10, False),
        (9, False),
        (10 + 128, False),
        (10 + 127, True),
        (10 + 127, False),
        (10 + 254, True),
    ]
    rejected = 0
    for seq, accepted in expected:
        t = board.exchange(cmd(seq & 0xFF, (seq & 0x7F, 0, 0, 0, 0)))
        rejected += not accepted
        assert t.rejected == rejected, seq
        if accepted:
            assert t.seq == seq & 0xFF and t.duty[0] == seq & 0x7F
    assert t.seq == 8 and t.rejected == 4


@pytest.mark.parametrize("tail", [(0x20, 0, 1), (0, 0x04, 1), (0, 0, 0x09), (0, 0x80, 0), (0, 0, 0x81)])
def test_reserved_bits_refused(board, tail):
    board.exchange(stop_frame(1))
    d, p, f = tail
    t = board.exchange(make_frame(bytes([0x01, 2, 10, 0, 0, 0, 0, d, p, f])))
    assert t.rejected == 1 and t.seq == 1 and t.duty == (0,) * 5
    t = board.exchange(cmd(2, (10, 0, 0, 0, 0)))
    assert t.seq == 2 and t.duty == (10, 0, 0, 0, 0)


def test_estop_latch_and_reset(board):
    board.exchange(stop_frame(1))
    board.exchange(cmd(2, (40, 0, 0, 0, 0), (0, 1)))
    t = board.exchange(cmd(3, (40, 0, 0, 0, 0), (0, 1), estop=True))
    assert t.estop and t.duty == (0,) * 5 and t.pumps == (1, 1) and t.seq == 3
    t = board.exchange(cmd(4, (40, 0, 0, 0, 0), (0, 1)))
    assert t.estop and t.duty == (0,) * 5 and t.seq == 4
    t = board.exchange(cmd(5, estop_reset=True))  # enable = 1: refused
    assert t.estop and t.rejected == 1
    t = board.exchange(cmd(5, enable=False, estop_reset=True))
    assert not t.estop and t.seq == 5
    t = board.exchange(cmd(6, (40, 0, 0, 0, 0), (0, 1)))
    assert t.duty == (40, 0, 0, 0, 0) and t.pumps == (0, 1)


def _until(board, make, pred, tries: int = 40):
    """Exchange ``make(seq)`` frames (seq counting up) until the board's state meets ``pred``;
    returns (state, next seq). A condition, not a wait: the e-stop input is sampled every
    1 ms tick and debounced over 5 ticks, so its change shows in the board's answers within a
    few exchanges (each exchange reads for 20 ms); ``tries`` bounds the loop."""
    seq = make.start
    for _ in range(tries):
        t = board.exchange(make(seq))
        seq += 1
        if pred(t):
            return t, seq
    raise AssertionError(f"the board never met the condition in {tries} exchanges")


class _Frames:
    def __init__(self, start, **kw):
        self.start, self.kw = start, kw

    def __call__(self, seq):
        return cmd(seq, **self.kw)


def test_estop_button_latches_until_released_and_reset(board):
    """The board's e-stop input (emulator: SIGUSR2; QEMU: its gamepad key on PF1, pressed
    over QMP; the TM4C image: the normally-closed loop on PL2 opened) latches the e-stop; a
    reset while it is pressed leaves it latched; once released it stays latched until the
    PC resets it."""
    board.exchange(stop_frame(1))
    t = board.exchange(cmd(2, (40, 0, 0, 0, 0), (0, 1)))
    assert t.duty == (40, 0, 0, 0, 0) and not t.estop
    board.estop_button(True)
    t, seq = _until(board, _Frames(3, duty=(40, 0, 0, 0, 0), pumps=(0, 1)), lambda t: t.estop)
    assert t.duty == (0,) * 5 and t.pumps == (1, 1) and t.seq == seq - 1
    t = board.exchange(cmd(seq, enable=False, estop_reset=True))  # accepted, but the input holds it
    assert t.estop and t.seq == seq and t.rejected == 0
    board.estop_button(False)
    t = board.exchange(cmd(seq + 1, (40, 0, 0, 0, 0), (0, 1)))
    assert t.estop and t.duty == (0,) * 5 and t.seq == seq + 1  # released: still latched
    # the reset clears it once the released input has passed its debounce
    t, seq = _until(board, _Frames(seq + 2, enable=False, estop_reset=True), lambda t: not t.estop)
    t = board.exchange(cmd(seq, (40, 0, 0, 0, 0), (0, 1)))
    assert t.duty == (40, 0, 0, 0, 0) and t.pumps == (0, 1) and not t.estop


def test_garbage_resync(board):
    board.exchange(stop_frame(1))
    bad = bytearray(cmd(2, (77, 0, 0, 0, 0)))
    bad[6] ^= 0x10
    stream = (
        b"\x00\xa5\x5a\x84\xa5garbage\xa5" + bytes(bad) + b"\x5a\xa5" + cmd(2, (66, 0, 0, 0, 0)) + b"\xff" * 3
    )
    t = board.exchange(stream + cmd(3, (55, 0, 0, 0, 0)), window=0.05)
    assert t.seq == 3 and t.duty == (55, 0, 0, 0, 0) and t.rejected == 0
    # two corrupt frames: the false start a5 5a 84 (a telemetry header) and the flipped frame
    assert t.errors == 2 and t.frame_error is False  # flagged in the reply to seq 2, cleared since


def test_round_trip(board):
    board.exchange(stop_frame(1))
    rtts = []
    for s in range(2, 52):
        board.read(0)
        t0 = board.send(cmd(s))
        (at, t), *_ = board.read(0.02)
        assert t.seq == s
        rtts.append(at - t0)
    FIGURES[f"rtt_median_ms[{board.name}]"] = statistics.median(rtts) * 1e3
    assert statistics.median(rtts) < 0.01


def _clip(duty, cap):
    return tuple(max(-cap, min(cap, d)) for d in duty)


def test_duty_cap_frame_clips_every_applied_duty(board):
    """The run-time cap (protocol: cap frame 0x02): at power-on (any reset) the cap in force
    is the compiled one (config/bridge.yaml wbrd_board.duty_cap); a cap of 80 clips the duty
    driven at once and every duty applied after it (40 random frames, each reply checked);
    a raise while driving and a cap of 0 are refused; with enable = 0 (idle) a raise is
    accepted, never above the compiled cap. The cap frame touches neither the sequence nor
    the watchdog (the next command in sequence is accepted)."""
    compiled = board_params()["duty_cap"]
    (_, t), *_ = board.read(0.15)
    assert t.watchdog and t.duty_cap == compiled  # reset: the compiled cap
    board.exchange(stop_frame(1))
    t = board.exchange(cmd(2, (200, -200, 100, -50, 255), (1, 0)))
    assert t.duty == _clip((200, -200, 100, -50, 255), compiled) and t.duty_cap == compiled
    t = board.exchange(encode_cap(80))
    assert (t.duty_cap, t.duty, t.seq, t.rejected) == (80, (80, -80, 80, -50, 80), 2, 0)
    rng = random.Random(23)
    seq = 3
    for _ in range(40):
        duty = tuple(rng.randint(-255, 255) for _ in range(5))
        t = board.exchange(cmd(seq, duty, (1, 0)))
        assert (t.seq, t.duty, t.duty_cap) == (seq, _clip(duty, 80), 80), duty
        assert max(abs(d) for d in t.duty) <= 80
        seq += 1
    t = board.exchange(encode_cap(120))  # a raise while driving: refused
    assert (t.rejected, t.duty_cap, t.duty[0] != 0) == (1, 80, True)
    t = board.exchange(encode_cap(60))  # lowering: any time
    assert t.duty_cap == 60 and max(abs(d) for d in t.duty) <= 60
    t = board.exchange(make_frame(bytes([0x02, 0])))  # cap 0: refused
    assert (t.rejected, t.duty_cap) == (2, 60)
    t = board.exchange(cmd(seq, enable=False))
    seq += 1
    t = board.exchange(encode_cap(255))  # idle: a raise is accepted, up to the compiled cap
    assert (t.rejected, t.duty_cap, t.seq) == (2, compiled, seq - 1)
    t = board.exchange(cmd(seq, (255, -255, 0, 0, 1)))
    assert t.duty == _clip((255, -255, 0, 0, 1), compiled) and t.seq == seq


def test_info_frame_reports_protocol_and_build(board):
    """An info request is answered by one info frame: protocol v3, the compiled cap, the build
    identity (the C images: the git describe they were built from; the Python core its own);
    a request with its reserved byte set is not answered; neither changes the board's state."""
    t0 = board.exchange(stop_frame(1))
    board.send(info_request())
    board.read(0.05)
    (info,) = board.infos
    assert (info.protocol, info.compiled_cap) == (PROTOCOL_VERSION, board_params()["duty_cap"])
    assert build_in_image(info.build, board.image), info.build
    board.send(make_frame(bytes([TYPE_INFO_REQUEST, 1])))
    board.read(0.05)
    assert len(board.infos) == 1
    t = board.exchange(cmd(2, (10, 0, 0, 0, 0)))
    assert (t.seq, t.rejected, t.errors, t.duty[0]) == (2, t0.rejected, t0.errors, 10)


def teardown_module(module):
    if FIGURES:
        print("\nconformance figures:", {k: round(v, 4) for k, v in FIGURES.items() if v is not None})
