"""The RS-232 protocol to the TIVA board, the board's firmware behaviour, and the bridge
node against the board emulator through a real pty."""

import binascii
import math
import time

import numpy as np
import pytest

from graph_util import NodeProcess, board_emulator, node_args, wait_for
from wbrd_bridge.board import Board
from wbrd_bridge.protocol import (
    Command,
    FrameDecoder,
    ProtocolError,
    Telemetry,
    crc16_ccitt,
    encode_command,
    encode_telemetry,
    stop_frame,
)
from wbrd_common import ros as wros


def _crc_bitwise(data: bytes, crc: int = 0xFFFF) -> int:
    """CRC-16/CCITT-FALSE bit by bit, as the firmware computes it."""
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


def test_crc_is_ccitt_false():
    assert crc16_ccitt(b"123456789") == 0x29B1  # the catalogue check value
    rng = np.random.default_rng(3)
    for n in (0, 1, 2, 9, 13, 40, 255):
        data = bytes(rng.integers(0, 256, n, dtype=np.uint8))
        assert crc16_ccitt(data) == _crc_bitwise(data)
        assert crc16_ccitt(data, 0x1D0F) == _crc_bitwise(data, 0x1D0F)  # a running CRC


def test_command_frame_is_byte_exact():
    frame = encode_command([100, -255, 0, 3.4, -1], (1, 0), seq=7)
    body = bytes([0x01, 0x07, 100, 255, 0, 3, 1, 0b01001, 0b01, 0x01])
    assert frame == b"\xa5\x5a" + body + binascii.crc_hqx(body, 0xFFFF).to_bytes(2, "big")
    assert len(frame) == 14
    assert stop_frame(9)[2:12] == bytes([0x01, 9, 0, 0, 0, 0, 0, 0, 0b11, 0x00])


@pytest.mark.parametrize(
    "duty", [[0, 0, math.nan, 0, 0], [0, 256, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0, -255.6]]
)
def test_bad_duty_is_refused(duty):
    with pytest.raises(ProtocolError):
        encode_command(duty, (1, 1), 0)


def test_duty_bytes_round_half_to_even_like_numpy():
    """|u| rounds as numpy's rint (half to even); the direction bit is set for u > 0 only
    when the rounded magnitude is non-zero; arrays, lists and tuples give the same frame."""
    rng = np.random.default_rng(11)
    cases = [np.array([0.5, 1.5, 2.5, -0.5, -2.5]), np.array([254.5, -254.5, 0.4, -0.4, 255.0])]
    cases += [rng.uniform(-255, 255, 5) for _ in range(200)]
    for d in cases:
        mag = np.rint(np.abs(d)).astype(int)
        direction = sum(1 << j for j in range(5) if d[j] > 0 and mag[j] > 0)
        body = bytes([0x01, 3, *mag.tolist(), direction, 0b11, 0x01])
        for form in (d, d.tolist(), tuple(d.tolist())):
            assert encode_command(form, (1, 1), 3) == b"\xa5\x5a" + body + _crc_bitwise(body).to_bytes(
                2, "big"
            )
    with pytest.raises(ProtocolError):
        encode_command([[1], 0, 0, 0, 0], (1, 1), 0)


def test_decoder_resyncs_and_rejects_corrupt_frames():
    good1 = encode_command([1, 2, 3, 4, 5], (1, 0), 1)
    bad = bytearray(encode_command([9, 9, 9, 9, 9], (0, 1), 2))
    bad[6] ^= 0x40
    good2 = encode_telemetry(
        Telemetry(2, (1, 2, 3, 4, 5), (1, 0), (60, 0), (True, False), False, False, False, False, 0, 0)
    )
    stream = b"\x00\xa5garbage\xa5" + good1 + bytes(bad) + b"\x5a\xa5" + good2
    dec = FrameDecoder()
    frames = []
    for i in range(0, len(stream), 5):  # arbitrary chunking, as a serial port delivers it
        frames += dec.feed(stream[i : i + 5])
    assert frames[0] == Command(1, (1, 2, 3, 4, 5), (1, 0), True)
    assert isinstance(frames[1], Telemetry) and frames[1].sealed == (True, False)
    assert len(frames) == 2 and dec.crc_errors == 1


def test_board_watchdog_and_vacuum():
    b = Board(watchdog_s=0.25, vacuum_tau_s=0.1, seal_on_kpa=40)  # seals 0.1 ln 3 = 0.110 s after pump on
    b.receive(stop_frame(0) + encode_command([50, -60, 0, 0, 0], (1, 0), 1), now=0.0)
    b.tick(0.1)
    assert b.state.duty == (50, -60, 0, 0, 0) and b.state.pumps == (1, 0)
    assert b.vacuum(0.1) == (False, False) and b.vacuum(0.25) == (True, False)
    b.tick(0.4)  # no command for > 0.25 s: the safe state
    assert b.state.duty == (0,) * 5 and b.state.pumps == (1, 1) and b.state.watchdog


@pytest.mark.graph
def test_bridge_drives_the_board_through_a_pty(domain, ros, tmp_path):
    """One frame per actuation over a real pty; board/state from the telemetry; a bad
    actuation is refused with the safe frame; stopping the bridge leaves the board safe."""
    emu, link, applied = board_emulator(tmp_path)
    bridge = NodeProcess(
        "wbrd_bridge", "wbrd_bridge", node_args("wbrd_bridge", "-p", f"port:={link}"), domain, tmp_path
    )
    states = []
    wros.create_sub(ros.node, "board/state", states.append)
    cmd = wros.create_pub(ros.node, "actuation")

    def now():  # a fresh stamp: the bridge refuses actuations older than max_actuation_age
        return ros.node.get_clock().now().to_msg()

    try:
        wait_for(
            lambda: cmd.get_subscription_count() > 0 and [a for a in applied if "seq" in a],
            30,
            ros.spin,
            "bridge subscription and its activation frame\n" + bridge.log(),
        )
        # the bridge's reader (volatile: nothing written before it matched reaches it) can match
        # this writer seconds after this side sees it (a lost discovery announcement waits
        # for the next): probe until the board applies one of our actuations
        probe = [1, 1, 1, 1, 1]

        def probe_applied():
            cmd.publish(wros.actuation_msg(now(), probe, (1, 0)))
            return any(a.get("enable") and a["duty"] == probe for a in applied)

        wait_for(probe_applied, 30, ros.spin, "the bridge to forward an actuation\n" + bridge.log())
        n_all, n0 = len(applied), len([a for a in applied if "seq" in a])
        sent, stamps = [], []
        for k in range(20):  # 20 actuations at the graph's 20 Hz, stamped now (fresh)
            duty = [10 + k, -20, 30, -40, 255]
            sent.append(duty)
            stamps.append(now())
            cmd.publish(wros.actuation_msg(stamps[-1], duty, (1, 0)))
            end = time.monotonic() + 0.05
            while time.monotonic() < end:
                ros.spin(0.01)
        wait_for(
            lambda: len([a for a in applied[n_all:] if a.get("enable") and a["duty"] != probe]) >= 20,
            10,
            ros.spin,
            "the board to apply 20 frames",
        )
        frames = [a for a in applied if "seq" in a][n0:]
        frames = [f for f in frames if f["duty"] != probe]  # a probe still in flight
        on = [i for i, f in enumerate(frames) if f["enable"]]
        # exactly one enabled frame per actuation, in order; anything else is a safe frame
        # (idle keep-alive, or the command time-out when this process stalls under load)
        assert len(on) == 20
        assert all(
            not frames[i]["enable"] and frames[i]["duty"] == [0] * 5
            for i in range(on[0], on[-1])
            if i not in on
        )
        frames = [frames[i] for i in on]
        assert [f["duty"] for f in frames] == sent
        assert all(f["pumps"] == [1, 0] for f in frames)
        seqs = [f["seq"] for f in frames]
        assert all((b - a) & 0xFF == 1 for a, b in zip(seqs, seqs[1:]))
        # board/state reports what the board applied, with the stamp of that actuation
        wait_for(lambda: any(list(m.duty) == sent[-1] for m in states), 10, ros.spin, "board/state")
        last = [m for m in states if list(m.duty) == sent[-1]][-1]
        assert last.rear_pump and not last.front_pump and not last.watchdog
        assert (last.applied_stamp.sec, last.applied_stamp.nanosec) == (stamps[-1].sec, stamps[-1].nanosec)
        wait_for(lambda: states[-1].rear_sealed, 10, ros.spin, "the rear cup's vacuum")
        # bad input: an actuation out of the PWM range -> refused, safe frame (PWM off, pumps holding)
        n = len(applied)
        bad = wros.actuation_msg(now(), [0] * 5, (1, 0))
        bad.duty[1] = 300
        cmd.publish(bad)
        # (the refusal, then a safe frame: under load the command time-out's safe frame can
        # come first, so waiting for a safe frame alone once raced the refusal's log line)
        wait_for(
            lambda: (
                "refused actuation" in bridge.log()
                and any(
                    a.get("enable") is False and a["duty"] == [0] * 5 and a["pumps"] == [1, 1]
                    for a in applied[n:]
                )
            ),
            10,
            ros.spin,
            "the refusal and the safe frame",
        )
        assert "board reset cause: power-on; clock: ok" in bridge.log()  # the boot frame at activation
    finally:
        rc = bridge.stop()
        emu.terminate()
        emu.wait(10)
    assert rc == 0, bridge.log()
    last = [a for a in applied if "seq" in a][-1]
    assert last["duty"] == [0] * 5 and last["pumps"] == [1, 1], (
        "stopping the bridge must leave the board safe"
    )
