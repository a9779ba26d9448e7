"""The bridge's own reader of a serialized ``wbrd_interfaces/Actuation`` (the CDR bytes a raw
subscription hands over), checking the payload's exact length and shape before any value is
used. Pure: bytes in, values or ActuationFormatError out (no rclpy).

Why: ``Actuation.duty`` is a fixed-size ``int16[5]``, so its CDR has no length prefix and the
deserializer cannot tell a wrong-length payload from a right one: a short duty array arrives
padded with whatever follows, a long one truncated, an empty payload as ``[7408]*5``, and
each is driven when in range. Here a payload is accepted only when it has exactly the
layout of the message (the CDR encapsulation of ROS 2, XCDR1 plain)::

    0-3    encapsulation  00 00 (CDR big-endian) or 00 01 (CDR little-endian), options
                          00 00 .. 00 03 (the low 2 bits may count the end padding)
    4-7    header.stamp.sec       int32
    8-11   header.stamp.nanosec   uint32 (< 1e9)
    12-15  header.frame_id length uint32, the characters + NUL (>= 1), then the characters,
           the NUL last
    then   pad to a 2-byte boundary (offsets count from byte 4), duty int16[5] (|duty| <= 255),
           rear_pump, front_pump, enable: one byte each, 0 or 1
    end    nothing else, but zeros up to a 4-byte boundary of the payload (across processes
           Fast DDS pads it: a 31-byte Actuation arrives as 32 bytes, measured)

tests/bridge/test_actuation_cdr.py anchors this reader on rclpy's own serializer (every
field of random messages read back equal) and refuses each bad shape.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Tuple

from wbrd_common.contract import DUTY_MAX, N_JOINTS

_ENCAPSULATIONS = {b"\x00\x00": ">", b"\x00\x01": "<"}  # CDR_BE, CDR_LE
MAX_FRAME_ID = 256  # bytes: a frame_id longer than this is not ours (and bounds the read)


class ActuationFormatError(ValueError):
    """A payload that is not exactly one Actuation: refused, counted, never driven."""


@dataclass(frozen=True)
class RawActuation:
    sec: int
    nanosec: int
    frame_id: str
    duty: Tuple[int, ...]  # signed counts, body numbering
    rear_pump: bool
    front_pump: bool
    enable: bool

    @property
    def stamp_ns(self) -> int:
        return self.sec * 1_000_000_000 + self.nanosec


def parse_actuation(data: bytes) -> RawActuation:
    """The Actuation in ``data`` (its serialized CDR, encapsulation first), or
    ActuationFormatError naming what is wrong with the payload."""
    n = len(data)
    if n < 4:
        raise ActuationFormatError(f"payload of {n} bytes: shorter than the CDR encapsulation")
    order = _ENCAPSULATIONS.get(bytes(data[0:2]))
    if order is None:
        raise ActuationFormatError(f"unknown CDR encapsulation {bytes(data[0:2]).hex()}")
    options = int.from_bytes(data[2:4], "big")
    if options & ~0x3:
        raise ActuationFormatError(f"unexpected CDR options {options:#06x}")
    if n < 16:
        raise ActuationFormatError(f"payload of {n} bytes: too short for a header")
    sec, nanosec, id_len = struct.unpack_from(order + "iII", data, 4)
    if nanosec >= 1_000_000_000:
        raise ActuationFormatError(f"stamp nanosec {nanosec} >= 1e9")
    if not 1 <= id_len <= MAX_FRAME_ID:
        raise ActuationFormatError(f"frame_id length {id_len} outside 1..{MAX_FRAME_ID}")
    off = 16 + id_len  # absolute offset after the string
    if n < off:
        raise ActuationFormatError(f"payload of {n} bytes: shorter than its frame_id")
    if data[off - 1] != 0:
        raise ActuationFormatError("frame_id not NUL-terminated")
    raw_id = bytes(data[16 : off - 1])
    off += (off - 4) % 2  # int16 alignment, relative to the end of the encapsulation
    end = off + 2 * N_JOINTS + 3
    pad = n - end
    if pad not in (0, -end % 4):
        raise ActuationFormatError(
            f"payload of {n} bytes where an Actuation with this header has {end} "
            f"(a duty array of another length, or extra fields)"
        )
    if any(data[end:]):
        raise ActuationFormatError("non-zero bytes after the last field")
    duty = struct.unpack_from(f"{order}{N_JOINTS}h", data, off)
    if any(abs(d) > DUTY_MAX for d in duty):
        raise ActuationFormatError(f"duty outside [-{DUTY_MAX}, {DUTY_MAX}]: {list(duty)}")
    flags = bytes(data[end - 3 : end])
    if any(b > 1 for b in flags):
        raise ActuationFormatError(f"bool fields not 0/1: {list(flags)}")
    try:
        frame_id = raw_id.decode("utf-8")
    except UnicodeDecodeError:
        raise ActuationFormatError("frame_id is not UTF-8") from None
    return RawActuation(sec, nanosec, frame_id, tuple(duty), bool(flags[0]), bool(flags[1]), bool(flags[2]))
