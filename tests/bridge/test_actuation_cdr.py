"""wbrd_bridge.actuation_cdr: the bridge's exact-shape reader of a serialized Actuation.
Anchor: rclpy's own serializer (every field of random messages read back equal, both byte
orders); then every wrong shape (duty arrays of 0..9, truncations, extra bytes, as sent and
as Fast DDS pads them) is refused or reads as disabled, and other types' payloads are refused."""

import random
import struct

import pytest
from rclpy.serialization import serialize_message
from std_msgs.msg import Header

from wbrd_bridge.actuation_cdr import SIZE, ActuationFormatError, parse_actuation
from wbrd_interfaces.msg import Actuation, BoardState


def _msg(rng: random.Random) -> Actuation:
    m = Actuation()
    m.header.stamp.sec = rng.randrange(-(2**31), 2**31)
    m.header.stamp.nanosec = rng.randrange(10**9)
    m.duty = [rng.randint(-255, 255) for _ in range(5)]
    m.rear_pump, m.front_pump, m.enable = (rng.random() < 0.5 for _ in range(3))
    return m


def test_reads_back_every_field_of_rclpy_serialized_messages():
    rng = random.Random(23)
    for _ in range(2000):
        m = _msg(rng)
        data = serialize_message(m)
        assert len(data) == SIZE
        for payload in (data, data + bytes(1)):  # as sent, and padded as Fast DDS delivers it
            a = parse_actuation(payload)
            assert (a.sec, a.nanosec) == (m.header.stamp.sec, m.header.stamp.nanosec)
            assert list(a.duty) == list(m.duty)
            assert (a.rear_pump, a.front_pump, a.enable) == (m.rear_pump, m.front_pump, m.enable)
            assert a.stamp_ns == m.header.stamp.sec * 10**9 + m.header.stamp.nanosec


def test_big_endian_encapsulation_is_read_too():
    m = _msg(random.Random(1))
    body = struct.pack(">iII", m.header.stamp.sec, m.header.stamp.nanosec, 1) + b"\x00\x00"
    body += struct.pack(">5h", *m.duty) + bytes([m.rear_pump, m.front_pump, m.enable])
    a = parse_actuation(b"\x00\x00\x00\x00" + body)
    assert list(a.duty) == list(m.duty) and a.enable == m.enable


D = 18  # the duty array's offset (empty frame_id)


def _pad4(b: bytes) -> bytes:
    """As Fast DDS delivers a payload across processes: zeros to a 4-byte boundary (measured)."""
    return b + bytes(-len(b) % 4)


def _shapes(g: bytes):
    """Wrong shapes built from a good payload ``g``, as a publisher of another definition
    would write them: duty arrays of 1..9 (the issue's short and long), truncations,
    extra bytes."""
    out = {}
    for n in range(0, 10):
        if n != 5:
            duty = g[D : D + 2 * min(n, 5)] + b"\x07\x00" * max(n - 5, 0)
            out[f"int16[{n}] duty"] = g[:D] + duty + g[D + 10 :]
    for k in range(1, SIZE - 3):
        out[f"truncated by {k}"] = g[:-k]
    for k in (1, 2, 5):
        out[f"{k} extra bytes"] = g + b"\x01" * k
    return out


def test_every_wrong_shape_is_refused_or_reads_disabled():
    """The property the layout gives (see actuation_cdr's docstring), for every shape as
    sent and as Fast DDS pads it, with every combination of pumps and enable."""
    ambiguous = {("int16[4] duty", "padded"), ("truncated by 1", "padded"), ("truncated by 2", "padded")}
    disabled, n = set(), 0
    for flags in range(8):
        m = Actuation()
        m.duty = [100, -100, 100, -100, 100]
        m.rear_pump, m.front_pump, m.enable = (bool(flags >> i & 1) for i in range(3))
        for name, payload in _shapes(serialize_message(m)).items():
            for form, p in (("as sent", payload), ("padded", _pad4(payload))):
                n += 1
                try:
                    a = parse_actuation(p)
                except ActuationFormatError:
                    continue
                assert not a.enable, f"{name} ({form}) reads as an enabled actuation: {a}"
                disabled.add((name, form))
    # only the ambiguous ones ever read (disabled, PWM off), all three of them for some flags
    assert disabled == ambiguous and n == 8 * 2 * 39  # 9 duty lengths, 27 truncations, 3 extras


@pytest.mark.parametrize(
    "make, why",
    [
        (lambda g: b"", "shorter than the CDR encapsulation"),
        (lambda g: g[:4], "where an Actuation has 31"),
        (lambda g: g + b"\x01", "non-zero padding"),
        (lambda g: g[:-1] + b"\x02", "bool fields not 0/1"),
        (lambda g: b"\x00\x07" + g[2:], "unknown CDR encapsulation"),
        (lambda g: b"\x00\x01\x01\x00" + g[4:], "unexpected CDR options"),
        (lambda g: g[:12] + struct.pack("<I", 2) + g[16:], "frame_id is not empty"),
        (lambda g: g[:8] + struct.pack("<I", 10**9) + g[12:], "nanosec"),
    ],
)
def test_bad_fields_are_refused(make, why):
    with pytest.raises(ActuationFormatError, match=why):
        parse_actuation(make(serialize_message(_msg(random.Random(7)))))


def test_a_frame_id_or_a_duty_beyond_the_pwm_range_is_refused():
    m = _msg(random.Random(3))
    m.header.frame_id = "abc"
    with pytest.raises(ActuationFormatError, match="where an Actuation has 31"):
        parse_actuation(serialize_message(m))
    g = bytearray(serialize_message(_msg(random.Random(3))))
    struct.pack_into("<h", g, D, 300)
    with pytest.raises(ActuationFormatError, match="duty outside"):
        parse_actuation(bytes(g))


def test_other_types_payloads_are_refused():
    """What a publisher of another type would put on ``actuation`` (raw)."""
    h = Header()
    h.frame_id = "x"
    for other in (h, Header(), BoardState()):
        with pytest.raises(ActuationFormatError):
            parse_actuation(_pad4(serialize_message(other)))
