"""The bridge's reports as pure functions: FrameDecoder's malformed frames by kind (built by
hand with protocol.make_frame, the CRC anchored in test_bridge.py), and bridge_status's level
and message for each state the node can be in (what is happening now)."""

from wbrd_bridge.bridge_node import cap_duty, new_decoder
from wbrd_bridge.bridge_status import ERROR, OK, WARN, BridgeView, RecentEvents, bridge_status
from wbrd_bridge.protocol import (
    FrameDecoder,
    Telemetry,
    encode_cap,
    encode_command,
    encode_telemetry,
    make_frame,
)

TELE = encode_telemetry(
    Telemetry(3, (10, 0, 0, 0, -5), (1, 1), (50, 50), (True, True), False, False, False, False, 0, 0)
)


def test_malformed_telemetry_is_counted_by_kind_and_good_frames_still_decode():
    dec = new_decoder()
    stream = (
        TELE
        + make_frame(bytes([0x99, 1, 2, 3]))  # unknown type, CRC-valid
        + TELE
        + make_frame(TELE[2:-2] + b"\x00")  # telemetry type with one byte too many (19 bytes)
        + TELE
        + make_frame(TELE[2:-3])  # ... one too few (17 bytes)
        + TELE
        + encode_command([0] * 5, (1, 1), 9, enable=False)  # a command frame echoed by the board
        + TELE
        + encode_cap(80)  # ... and a duty-cap frame
        + TELE[:10]
        + bytes([TELE[10] ^ 0x40])
        + TELE[11:]  # a plain CRC error
        + TELE
    )
    out = []
    for i in range(0, len(stream), 7):  # in chunks, as a serial port hands them over
        out += dec.feed(stream[i : i + 7])
    assert [type(f).__name__ for f in out] == ["Telemetry"] * 6
    assert all(f == out[0] for f in out)
    assert dec.malformed == {"unknown_type": 1, "wrong_length": 2, "echoed_command": 2}
    assert dec.crc_errors == 3  # the two wrong lengths fail their type's CRC too, as the C decoder counts


def test_a_default_decoder_returns_commands_and_counts_no_echo():
    dec = FrameDecoder()
    (c,) = dec.feed(encode_command([1, 0, 0, 0, 0], (1, 0), 4))
    assert c.seq == 4 and dec.malformed == {"unknown_type": 0, "wrong_length": 0}


def test_recent_events_forget_after_the_window():
    r = RecentEvents(5.0)
    r.add(0.0, "crc")
    r.add(1.0, "unknown_type", 2, "two")
    assert r.counts(4.0) == {"crc": 1, "unknown_type": 2} and r.last == "two"
    assert r.counts(5.5) == {"unknown_type": 2}
    assert r.counts(6.5) == {}


def _v(**kw):
    base = dict(port="/dev/ttyUSB0", active=True, port_open=True, window=5.0, malformed_error_rate=1.0)
    return BridgeView(**{**base, **kw})


def test_status_says_what_happens_now():
    assert bridge_status(_v()) == (OK, "forwarding actuations")
    assert bridge_status(_v(active=False)) == (OK, "inactive")
    assert bridge_status(_v(active=False, error="cannot open X: gone")) == (ERROR, "cannot open X: gone")
    # after a board restart: the port closed, the re-open failing -> the current error, not the first
    level, msg = bridge_status(
        _v(
            port_open=False,
            fault="serial read failed: device disconnected",
            error="cannot open /dev/ttyUSB0: [Errno 2] No such file",
            retry_in=0.5,
        )
    )
    assert level == ERROR and msg.startswith("cannot open /dev/ttyUSB0") and "retrying in 0.5 s" in msg
    assert "serial read failed" not in msg
    level, msg = bridge_status(_v(fault="board watchdog tripped", good_reports=1, healthy_reports=3))
    assert level == ERROR and "waiting for the board (1/3 healthy reports)" in msg
    level, msg = bridge_status(_v(estop_reason="~/estop service", fault="x", port_open=False))
    assert (level, msg) == (ERROR, "e-stop latched: ~/estop service")


def test_malformed_telemetry_warns_then_errors_above_the_rate():
    level, msg = bridge_status(_v(malformed={"unknown_type": 1, "crc": 0}))
    assert level == WARN and "unknown_type 1" in msg and "crc" not in msg
    # the rate: 1/s over 5 s -> 5 frames is still a WARN, 6 an ERROR
    assert bridge_status(_v(malformed={"wrong_length": 3, "echoed_command": 2}))[0] == WARN
    level, msg = bridge_status(_v(malformed={"wrong_length": 3, "echoed_command": 3}))
    assert level == ERROR and "6 frames in the last 5 s" in msg and "echoed_command 3" in msg


def test_refused_actuations_warn_with_the_last_reason():
    level, msg = bridge_status(_v(refused={"stale": 42, "superseded": 3}, last_refusal="stale: 9.8 s old"))
    assert level == WARN and "stale 42" in msg and "superseded 3" in msg and "stale: 9.8 s old" in msg
    # a link fault outranks the warnings
    assert bridge_status(_v(refused={"stale": 1}, fault="f"))[0] == ERROR


def test_duty_cap_clips_and_keeps_the_sign():
    assert cap_duty([0.0, 100.0, -100.0, 255.0, -40.0], 80) == ([0.0, 80, -80, 80, -40.0], 3)
    assert cap_duty([255.0] * 5, 255) == ([255.0] * 5, 0)
