"""wbrd_bridge.actuation_cdr: the bridge's exact-shape reader of a serialized Actuation.
Anchor: rclpy's own serializer (every field of random messages read back equal, both byte
orders' encapsulation bytes as rmw_fastrtps writes them); then every bad shape the issue
names (empty, a short or long duty array, truncated, extra bytes) and other types' payloads
on the same topic are refused."""

import random
import struct

import pytest
from rclpy.serialization import serialize_message
from std_msgs.msg import Header

from wbrd_bridge.actuation_cdr import ActuationFormatError, parse_actuation
from wbrd_interfaces.msg import Actuation, BoardState


def _msg(rng: random.Random, frame_id: str = "") -> Actuation:
    m = Actuation()
    m.header.stamp.sec = rng.randrange(-(2**31), 2**31)
    m.header.stamp.nanosec = rng.randrange(10**9)
    m.header.frame_id = frame_id
    m.duty = [rng.randint(-255, 255) for _ in range(5)]
    m.rear_pump, m.front_pump, m.enable = (rng.random() < 0.5 for _ in range(3))
    return m


def _good(frame_id: str = "") -> bytes:
    return serialize_message(_msg(random.Random(7), frame_id))


def test_reads_back_every_field_of_rclpy_serialized_messages():
    rng = random.Random(23)
    for i in range(500):
        fid = "".join(rng.choice("abcxyz_/0") for _ in range(rng.randrange(0, 12)))
        m = _msg(rng, fid)
        data = serialize_message(m)
        for payload in (data, data + bytes(-len(data) % 4)):  # as sent, and padded as Fast DDS delivers it
            a = parse_actuation(payload)
            assert (a.sec, a.nanosec, a.frame_id) == (m.header.stamp.sec, m.header.stamp.nanosec, fid)
            assert list(a.duty) == list(m.duty)
            assert (a.rear_pump, a.front_pump, a.enable) == (m.rear_pump, m.front_pump, m.enable)
            assert a.stamp_ns == m.header.stamp.sec * 10**9 + m.header.stamp.nanosec


def test_big_endian_encapsulation_is_read_too():
    m = _msg(random.Random(1), "ab")
    body = struct.pack(">iII", m.header.stamp.sec, m.header.stamp.nanosec, 3) + b"ab\x00" + b"\x00"
    body += struct.pack(">5h", *m.duty) + bytes([m.rear_pump, m.front_pump, m.enable])
    a = parse_actuation(b"\x00\x00\x00\x00" + body)
    assert list(a.duty) == list(m.duty) and a.frame_id == "ab"


def _duty_at(data: bytes) -> int:
    """Offset of the duty array in a little-endian Actuation payload."""
    (n,) = struct.unpack_from("<I", data, 12)
    off = 16 + n
    return off + (off - 4) % 2


@pytest.mark.parametrize(
    "make, why",
    [
        (lambda g: b"", "shorter than the CDR encapsulation"),
        (lambda g: g[:4], "too short for a header"),
        (lambda g: g[:-1], "has 31"),  # the last bool missing
        (lambda g: g[: _duty_at(g) + 8] + g[_duty_at(g) + 10 :], "where an Actuation"),  # int16[4] duty
        (lambda g: g[: _duty_at(g)] + b"\x07\x00" + g[_duty_at(g) :], "where an Actuation"),  # int16[6] duty
        (lambda g: g + b"\x00" * 5, "where an Actuation"),  # extra fields
        (lambda g: g + b"\x01", "non-zero bytes after"),  # one more (non-zero) byte
        (lambda g: g[:-1] + b"\x02", "bool fields not 0/1"),
        (lambda g: b"\x00\x07" + g[2:], "unknown CDR encapsulation"),
        (lambda g: g[:12] + struct.pack("<I", 10**6) + g[16:], "frame_id length"),
        (lambda g: g[:12] + struct.pack("<I", 0) + g[16:], "frame_id length"),
        (lambda g: g[:8] + struct.pack("<I", 10**9) + g[12:], "nanosec"),
    ],
)
def test_wrong_shapes_are_refused(make, why):
    with pytest.raises(ActuationFormatError, match=why):
        parse_actuation(make(_good()))


def test_a_duty_beyond_the_pwm_range_is_refused():
    g = bytearray(_good())
    struct.pack_into("<h", g, _duty_at(bytes(g)), 300)
    with pytest.raises(ActuationFormatError, match="duty outside"):
        parse_actuation(bytes(g))


def test_other_types_payloads_are_refused():
    """What a hostile or buggy publisher of another shape would put on ``actuation``."""
    h = Header()
    h.frame_id = "x"
    for other in (h, BoardState()):
        with pytest.raises(ActuationFormatError):
            parse_actuation(serialize_message(other))
    # the empty raw message read by rclpy's deserializer: duty [7408]*5 -- here refused
    with pytest.raises(ActuationFormatError):
        parse_actuation(b"")
