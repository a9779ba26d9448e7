"""RS-232 frame codec between the PC and the TI TIVA TM4C1294 board (paper section 6.2,
Algorithm 2 steps 6-19). Pure: bytes in, bytes out; no serial port, no rclpy.

Algorithm 2 sends, per joint, the PWM high time |u| <= 255 and a direction bit, and the
pump activation. The paper does not print a frame format, so this one is ours:

Command, PC -> board, 14 bytes::

    0-1   0xA5 0x5A        sync
    2     0x01             type
    3     seq              0..255, wraps
    4-8   duty j1..j5      |u| in 0..255 (8-bit PWM, Remark 5), body numbering
    9     direction bits   bit j-1 = 1: joint j driven positive (contract sign)
    10    pumps            bit 0 rear, bit 1 front; 1 = vacuum on (holding)
    11    flags            bit 0 enable; 0 = every PWM off whatever bytes 4-8 say
    12-13 CRC-16/CCITT-FALSE of bytes 2..11, big-endian

Telemetry, board -> PC, 10 bytes::

    0-1   0xA5 0x5A        sync
    2     0x81             type
    3     seq              of the last command applied
    4     status           bit 0 rear vacuum sensed, bit 1 front vacuum sensed,
                           bit 2 board watchdog tripped (PWM off, pumps holding),
                           bit 3 a corrupt frame was seen since the last telemetry
    5     rear vacuum      kPa below ambient, 0..255
    6     front vacuum     kPa below ambient
    7     error count      corrupt frames, mod 256
    8-9   CRC-16/CCITT-FALSE of bytes 2..7

Algorithm 2 as printed sets d = 1 when sign(u) > 1, which never holds; we send d = 1
for u > 0 (the intent). Duty 0 sends direction 0.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import List, Sequence, Tuple, Union

import numpy as np

from wbrd_common.contract import DUTY_MAX, N_JOINTS  # 8-bit PWM, 5 joints

SYNC = b"\xa5\x5a"
TYPE_COMMAND = 0x01
TYPE_TELEMETRY = 0x81
COMMAND_LEN = 14
TELEMETRY_LEN = 10
_LEN = {TYPE_COMMAND: COMMAND_LEN, TYPE_TELEMETRY: TELEMETRY_LEN}


class ProtocolError(ValueError):
    """A command that cannot be encoded (the caller must go to its safe state)."""


def crc16_ccitt(data: bytes, crc: int = 0xFFFF) -> int:
    """CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, no reflection, no final xor."""
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


def _frame(body: bytes) -> bytes:
    return SYNC + body + crc16_ccitt(body).to_bytes(2, "big")


@dataclass(frozen=True)
class Command:
    seq: int
    duty: Tuple[int, ...]        # signed, -255..255, body numbering
    pumps: Tuple[int, int]       # (rear, front), 1 = holding
    enable: bool = True


@dataclass(frozen=True)
class Telemetry:
    seq: int
    rear_vacuum: bool
    front_vacuum: bool
    watchdog: bool
    frame_error: bool
    rear_kpa: int
    front_kpa: int
    errors: int


def check_duty(duty: Sequence[float]) -> np.ndarray:
    """Signed duty per joint as an array; ProtocolError for a wrong length, NaN/inf or
    |duty| > 255."""
    d = np.asarray(duty, dtype=float)
    if d.shape != (N_JOINTS,):
        raise ProtocolError(f"need {N_JOINTS} duties, got {d.shape}")
    if not np.all(np.isfinite(d)):
        raise ProtocolError(f"duty contains NaN/inf (or a missing joint): {d.tolist()}")
    if np.any(np.abs(d) > DUTY_MAX):
        raise ProtocolError(f"|duty| > {DUTY_MAX}: {d.tolist()}")
    return d


def encode_command(duty: Sequence[float], pumps: Sequence[int], seq: int, enable: bool = True) -> bytes:
    """Signed duty per joint -> frame. Non-integer duty rounds to nearest; NaN, a wrong
    length or |duty| > 255 raise ProtocolError (never silently clipped: the controller
    already saturates, so such a value is a bug upstream)."""
    d = check_duty(duty)
    if len(pumps) != 2 or any(p not in (0, 1) for p in pumps):
        raise ProtocolError(f"pumps must be two 0/1 values, got {list(pumps)}")
    mag = np.rint(np.abs(d)).astype(int)
    direction = sum(1 << j for j in range(N_JOINTS) if d[j] > 0 and mag[j] > 0)
    pump_bits = (pumps[0] & 1) | ((pumps[1] & 1) << 1)
    body = bytes([TYPE_COMMAND, seq & 0xFF, *mag.tolist(), direction, pump_bits, 1 if enable else 0])
    return _frame(body)


def stop_frame(seq: int) -> bytes:
    """The safe state: every PWM off, both pumps holding."""
    return encode_command([0] * N_JOINTS, (1, 1), seq, enable=False)


def encode_telemetry(t: Telemetry) -> bytes:
    status = (t.rear_vacuum << 0) | (t.front_vacuum << 1) | (t.watchdog << 2) | (t.frame_error << 3)
    body = bytes([TYPE_TELEMETRY, t.seq & 0xFF, status, min(max(t.rear_kpa, 0), 255),
                  min(max(t.front_kpa, 0), 255), t.errors & 0xFF])
    return _frame(body)


def _decode_body(body: bytes) -> Union[Command, Telemetry]:
    if body[0] == TYPE_COMMAND:
        mag, direction = body[2:7], body[7]
        duty = tuple(int(m) if direction >> j & 1 else -int(m) for j, m in enumerate(mag))
        duty = tuple(0 if m == 0 else v for m, v in zip(mag, duty))
        return Command(body[1], duty, (body[8] & 1, body[8] >> 1 & 1), bool(body[9] & 1))
    s = body[2]
    return Telemetry(body[1], bool(s & 1), bool(s & 2), bool(s & 4), bool(s & 8), body[3], body[4], body[5])


class FrameDecoder:
    """Streaming decoder: feed any chunks of bytes, get whole, CRC-checked frames.

    Resynchronises on the sync word after garbage or a corrupt frame; counts both.
    """

    def __init__(self, max_buffer: int = 4096):
        self._buf = bytearray()
        self.crc_errors = 0
        self.dropped_bytes = 0
        self._max = max_buffer

    def feed(self, data: bytes) -> List[Union[Command, Telemetry]]:
        self._buf += data
        out = []
        while True:
            i = self._buf.find(SYNC)
            if i < 0:
                keep = 1 if self._buf.endswith(SYNC[:1]) else 0
                self.dropped_bytes += len(self._buf) - keep
                del self._buf[:len(self._buf) - keep]
                break
            if i:
                self.dropped_bytes += i
                del self._buf[:i]
            if len(self._buf) < 3:
                break
            n = _LEN.get(self._buf[2])
            if n is None:  # not a frame start: skip this sync byte
                self.dropped_bytes += 1
                del self._buf[:1]
                continue
            if len(self._buf) < n:
                break
            frame = bytes(self._buf[:n])
            body = frame[2:-2]
            if crc16_ccitt(body) != int.from_bytes(frame[-2:], "big"):
                self.crc_errors += 1
                self.dropped_bytes += 1
                del self._buf[:1]
                continue
            del self._buf[:n]
            out.append(_decode_body(body))
        if len(self._buf) > self._max:
            self.dropped_bytes += len(self._buf)
            self._buf.clear()
        return out
