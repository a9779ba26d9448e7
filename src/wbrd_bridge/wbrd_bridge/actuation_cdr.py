"""The bridge's own reader of a serialized ``wbrd_interfaces/Actuation`` (the CDR bytes a raw
subscription hands over), checking the payload's exact length and shape before any value is
used. Pure: bytes in, values or ActuationFormatError out (no rclpy).

Why: ``Actuation.duty`` is a fixed-size ``int16[5]``, so its CDR has no length prefix and the
deserializer cannot tell a wrong-length payload from a right one: a short duty array arrives
padded with whatever follows, a long one truncated, an empty payload as ``[7408]*5``, and
each is driven when in range. Here a payload is accepted only when it has exactly the
layout of an Actuation with an empty ``header.frame_id`` (what ``wbrd_common.ros.actuation_msg``,
the one place actuations are built, writes), the CDR encapsulation of ROS 2, XCDR1 plain::

    0-3    encapsulation  00 00 (CDR big-endian) or 00 01 (CDR little-endian), options
                          00 00 .. 00 03 (the low 2 bits may count the end padding)
    4-7    header.stamp.sec       int32
    8-11   header.stamp.nanosec   uint32 (< 1e9)
    12-15  header.frame_id length uint32 = 1 (the empty string's NUL), 16 the NUL
    17     alignment of the int16 array (any value: rclpy's serializer leaves it undefined)
    18-27  duty int16[5], |duty| <= 255
    28-30  rear_pump, front_pump, enable: 0 or 1
    31     end; across processes Fast DDS pads the payload with zeros to a 4-byte boundary
           (a 31-byte Actuation arrives as 32 bytes, measured), so a 32nd byte 0 is accepted

**Why the empty frame_id**: with padding to 4 bytes, lengths alone leave some shapes
ambiguous; at 31 bytes (3 mod 4) every other shape is either refused by its length or reads
with ``enable`` = 0, i.e. is never driven. A duty array of 4 (29 bytes, padded to 32) is the
one that matches: it reads with the enable byte on padding (0) — PWM off; arrays of 3, 6,
7, ... and a payload truncated by 3 bytes or more are refused by length; truncated by 1 or 2
(the last flags missing) it reads with enable 0; extra trailing bytes are refused unless
zero (then the fields read are the message's own).

tests/bridge/test_actuation_cdr.py anchors this reader on rclpy's own serializer (every
field of random messages read back equal), refuses each bad shape and checks that none of
the ambiguous ones reads as enabled.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Tuple

from wbrd_common.contract import DUTY_MAX, N_JOINTS

_ENCAPSULATIONS = {b"\x00\x00": ">", b"\x00\x01": "<"}  # CDR_BE, CDR_LE
SIZE = 31  # bytes of an Actuation with an empty frame_id, encapsulation included
_DUTY = 18  # offset of the duty array
_FLAGS = _DUTY + 2 * N_JOINTS  # offset of rear_pump, front_pump, enable


class ActuationFormatError(ValueError):
    """A payload that is not exactly one Actuation: refused, counted, never driven."""


@dataclass(frozen=True)
class RawActuation:
    sec: int
    nanosec: int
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
    if n not in (SIZE, SIZE + 1):
        raise ActuationFormatError(
            f"payload of {n} bytes where an Actuation has {SIZE} ({SIZE + 1} padded): "
            "a duty array of another length, a truncated payload or extra fields"
        )
    sec, nanosec, id_len = struct.unpack_from(order + "iII", data, 4)
    if id_len != 1 or data[16] != 0:
        raise ActuationFormatError("header.frame_id is not empty (actuation_msg leaves it empty)")
    if nanosec >= 1_000_000_000:
        raise ActuationFormatError(f"stamp nanosec {nanosec} >= 1e9")
    if any(data[SIZE:]):  # (byte 17, the alignment, is not checked: rclpy leaves it undefined)
        raise ActuationFormatError("non-zero padding")
    duty = struct.unpack_from(f"{order}{N_JOINTS}h", data, _DUTY)
    if any(abs(d) > DUTY_MAX for d in duty):
        raise ActuationFormatError(f"duty outside [-{DUTY_MAX}, {DUTY_MAX}]: {list(duty)}")
    flags = bytes(data[_FLAGS : _FLAGS + 3])
    if any(b > 1 for b in flags):
        raise ActuationFormatError(f"bool fields not 0/1: {list(flags)}")
    return RawActuation(sec, nanosec, tuple(duty), bool(flags[0]), bool(flags[1]), bool(flags[2]))
