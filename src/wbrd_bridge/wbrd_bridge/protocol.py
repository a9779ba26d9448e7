"""RS-232 frame codec between the PC and the TI TIVA TM4C1294 board (paper section 6.2,
Algorithm 2 steps 6-19). Pure: bytes in, bytes out; no serial port, no rclpy.

Algorithm 2 sends, per joint, the PWM high time |u| <= 255 and a direction bit, and the
pump activation. The paper does not print a frame format, so this one is ours (v3,
``PROTOCOL_VERSION``; v3 added the duty-cap and info frames and the cap in telemetry). Every
multi-byte field is big-endian; every bit not listed below is reserved and must be 0 (the
board refuses a command with a reserved bit set, see ``wbrd_bridge.board``).

Command, PC -> board, 14 bytes::

    0-1   0xA5 0x5A        sync
    2     0x01             type
    3     seq              0..255, wraps; must advance 1..127 (mod 256) per accepted frame
    4-8   duty j1..j5      |u| in 0..255 (8-bit PWM, Remark 5), body numbering
    9     direction bits   bit j-1 = 1: joint j driven positive (contract sign); bits 5-7 reserved
    10    pumps            bit 0 rear, bit 1 front; 1 = vacuum on (holding); bits 2-7 reserved
    11    flags            bit 0 enable; 0 = every PWM off whatever bytes 4-8 say
                           bit 1 e-stop request (latches the board's e-stop)
                           bit 2 e-stop reset (clears the latch; only valid with enable = 0)
                           bits 3-7 reserved
    12-13 CRC-16/CCITT-FALSE of bytes 2..11

Duty cap, PC -> board, 6 bytes (the run-time duty cap, e.g. a first-walk profile's)::

    0-1   0xA5 0x5A        sync
    2     0x02             type
    3     cap              counts, 1..255: the board drives |duty| <= min(cap, its compiled
                           cap, ``wbrd_board.duty_cap`` in config/bridge.yaml)
    4-5   CRC-16/CCITT-FALSE of bytes 2..3

    Lowered-only safe: a cap at or below the run-time cap now is accepted at any time and
    clips the duty driven at once; a higher cap only while the board drives no motor
    (watchdog tripped, e-stop latched, a fault, or the last accepted command had enable = 0);
    cap 0 and a raise while driving are refused (``rejected`` counts them). It neither feeds
    the watchdog nor touches the sequence. Answered by a telemetry frame (byte 16: the cap
    in force). **At reset** (power-on, any chip reset) the run-time cap is the compiled cap:
    a PC that asked for a lower one sees the boot frame and the compiled cap in every
    telemetry, re-sends its cap, and must not send enable = 1 until telemetry reports it.

Info request, PC -> board, 6 bytes: ``0xA5 0x5A 0x03 0x00`` + CRC of bytes 2..3 (byte 3
reserved: a request with it set is not answered). Answered by one info frame (no
telemetry); changes nothing.

HIL sensor, PC -> board, 8 bytes (hardware-in-the-loop on a board with no robot attached:
a twin's sensor readings reach the firmware's own rules)::

    0-1   0xA5 0x5A        sync
    2     0x04             type
    3     rear vacuum      kPa below ambient, 0..255
    4     front vacuum     kPa below ambient, 0..255
    5     inputs           bit 0 the e-stop loop open; bits 1-7 reserved
    6-7   CRC-16/CCITT-FALSE of bytes 2..5

    Accepted only by a HIL build (``make -C firmware qemu HIL=1``; telemetry status bit 7
    set): from then on (until reset) the board's vacuum reading is these values, and its
    e-stop input is its own or bit 0; its rules (hysteresis, seal, e-stop latch) decide as
    on the robot. Not answered when accepted. A normal build refuses it (and a HIL build one
    with a reserved bit): ``rejected`` counts it, a telemetry frame answers. It neither feeds
    the watchdog nor touches the sequence.

Telemetry, board -> PC, 19 bytes (a reply to every CRC-valid command or cap frame, accepted
or refused, and unsolicited at the board's telemetry rate, 10 Hz)::

    0-1   0xA5 0x5A        sync
    2     0x84             type (v3; v2 telemetry was 0x82, 18 bytes; v1 0x81, 10 bytes)
    3     seq              of the last command applied (accepted)
    4-8   duty j1..j5      |duty| driven now (0 when disabled, watchdog, e-stop, fault)
    9     direction bits   as in the command, of the duty driven now; bits 5-7 zero
    10    pumps            pump outputs now: bit 0 rear, bit 1 front; bits 2-7 zero
    11    status           bit 0 rear sealed, bit 1 front sealed (vacuum over the threshold,
                           with hysteresis), bit 2 watchdog tripped (PWM off, pumps to the safe
                           state; cleared by the re-arm frame), bit 3 e-stop latched, bit 4 other
                           board fault (a clock fault: the board drives no motor), bit 5 a
                           corrupt frame was seen since the last telemetry, bit 6 a vacuum
                           sensor saturated (at its rail: reported, not a fault); bit 7 a HIL
                           build (it accepts HIL sensor frames)
    12    rear vacuum      kPa below ambient, 0..255
    13    front vacuum     kPa below ambient, 0..255
    14    errors           corrupt frames (CRC), mod 256
    15    rejected         CRC-valid command and cap frames refused (reserved bits, sequence,
                           stale, cap), mod 256
    16    duty cap         counts: the cap in force, min(run-time cap, compiled cap)
    17-18 CRC-16/CCITT-FALSE of bytes 2..16

Boot, board -> PC, 8 bytes: once at power-on before the first telemetry, and before the
telemetry reply to every accepted re-arm frame (watchdog tripped -> armed, so the bridge
learns it at activation)::

    0-1   0xA5 0x5A        sync
    2     0x83             type
    3     reset cause      bit 0 power-on, 1 external (RST pin), 2 brown-out, 3 watchdog (the
                           main loop hung), 4 software reset, 5 fault (the fault handler reset
                           the chip), 6 other (crystal failure, hibernation), 7 unknown (the
                           reset-cause register read 0)
    4     vector           exception number the fault or watchdog handler noted before the
                           reset (3 HardFault, 34 the watchdog interrupt, ...), 0 = none
    5     clock            0 PLL (or the port's clock) running, 1 crystal did not start,
                           2 PLL did not lock: a clock fault, the board stays on its internal
                           16 MHz clock and drives no motor
    6-7   CRC-16/CCITT-FALSE of bytes 2..5

Info, board -> PC, 31 bytes (the answer to an info request)::

    0-1   0xA5 0x5A        sync
    2     0x85             type
    3     protocol         the protocol version the firmware speaks (``PROTOCOL_VERSION``)
    4     compiled cap     counts: ``wbrd_board.duty_cap`` the firmware was built with
    5-28  build            24 bytes ASCII, NUL-padded: the firmware's build identity (the
                           C firmware: ``git describe --always --dirty`` at build time)
    29-30 CRC-16/CCITT-FALSE of bytes 2..28

Algorithm 2 as printed sets d = 1 when sign(u) > 1, which never holds; we send d = 1
for u > 0 (the intent). Duty 0 sends direction 0.

The golden vectors in firmware/test/golden_frames.txt (written by
``python -m wbrd_bridge.golden``) pin these layouts for the C firmware's codec.
"""

from __future__ import annotations

import binascii
import math
from dataclasses import dataclass
from typing import Dict, List, Mapping, Optional, Sequence, Tuple, Union

from wbrd_common.contract import DUTY_MAX, N_JOINTS  # 8-bit PWM, 5 joints

PROTOCOL_VERSION = 3
SYNC = b"\xa5\x5a"
TYPE_COMMAND = 0x01
TYPE_CAP = 0x02
TYPE_INFO_REQUEST = 0x03
TYPE_HIL_SENSOR = 0x04
TYPE_TELEMETRY = 0x84
TYPE_BOOT = 0x83
TYPE_INFO = 0x85
COMMAND_LEN = 14
CAP_LEN = 6
INFO_REQUEST_LEN = 6
HIL_SENSOR_LEN = 8
TELEMETRY_LEN = 19
BOOT_LEN = 8
INFO_LEN = 31
BUILD_LEN = 24  # info frame: build identity bytes
_LEN = {
    TYPE_COMMAND: COMMAND_LEN,
    TYPE_CAP: CAP_LEN,
    TYPE_INFO_REQUEST: INFO_REQUEST_LEN,
    TYPE_HIL_SENSOR: HIL_SENSOR_LEN,
    TYPE_TELEMETRY: TELEMETRY_LEN,
    TYPE_BOOT: BOOT_LEN,
    TYPE_INFO: INFO_LEN,
}
MIN_FRAME = 5  # sync, type, CRC
# bytes: the longest frame FrameDecoder looks for when classifying a malformed one (longer
# than every known frame, so one of a known type with a byte too many is found)
MALFORMED_SCAN = max(_LEN.values()) + 1

RESET_POWER_ON = 0x01
RESET_EXTERNAL = 0x02
RESET_BROWN_OUT = 0x04
RESET_WATCHDOG = 0x08
RESET_SOFTWARE = 0x10
RESET_FAULT = 0x20
RESET_OTHER = 0x40
RESET_UNKNOWN = 0x80
RESET_NAMES = {
    RESET_POWER_ON: "power-on",
    RESET_EXTERNAL: "external reset pin",
    RESET_BROWN_OUT: "brown-out",
    RESET_WATCHDOG: "watchdog (main loop hung)",
    RESET_SOFTWARE: "software reset",
    RESET_FAULT: "fault",
    RESET_OTHER: "other (crystal failure, hibernation)",
    RESET_UNKNOWN: "unknown (reset-cause register read 0)",
}
CLOCK_OK = 0
CLOCK_NO_CRYSTAL = 1
CLOCK_NO_PLL_LOCK = 2
CLOCK_NAMES = {
    CLOCK_OK: "ok",
    CLOCK_NO_CRYSTAL: "crystal did not start",
    CLOCK_NO_PLL_LOCK: "PLL did not lock",
}
_VECTOR_NAMES = {
    2: "NMI",
    3: "HardFault",
    4: "MemManage",
    5: "BusFault",
    6: "UsageFault",
    34: "watchdog interrupt",
}

FLAG_ENABLE = 0x01
FLAG_ESTOP = 0x02
FLAG_ESTOP_RESET = 0x04
RESERVED_DIRECTION = 0xE0
RESERVED_PUMPS = 0xFC
RESERVED_FLAGS = 0xF8


class ProtocolError(ValueError):
    """A command that cannot be encoded (the caller must go to its safe state)."""


def crc16_ccitt(data: bytes, crc: int = 0xFFFF) -> int:
    """CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, no reflection, no final xor (the
    standard library's ``binascii.crc_hqx`` is exactly this CRC, in C; the firmware computes
    it bit by bit; tests/bridge/test_bridge.py checks this one against a bit-by-bit reference)."""
    return binascii.crc_hqx(bytes(data), crc)


def make_frame(body: bytes) -> bytes:
    """Sync + body (type byte first) + CRC: any body, also one the encoders refuse."""
    return SYNC + body + crc16_ccitt(body).to_bytes(2, "big")


@dataclass(frozen=True)
class Command:
    seq: int
    duty: Tuple[int, ...]  # signed, -255..255, body numbering
    pumps: Tuple[int, int]  # (rear, front), 1 = holding
    enable: bool = True
    estop: bool = False  # e-stop request
    estop_reset: bool = False  # e-stop reset (valid with enable = False only)
    reserved: int = 0  # reserved bits seen: direction << 16 | pumps << 8 | flags


@dataclass(frozen=True)
class Telemetry:
    seq: int  # seq of the last command APPLIED
    duty: Tuple[int, ...]  # 5 signed applied duties, body numbering (0 when disabled/watchdog)
    pumps: Tuple[int, int]  # pump outputs (rear, front), 1 = on
    vacuum_kpa: Tuple[int, int]  # per cup, kPa below ambient, 0..255
    sealed: Tuple[bool, bool]  # per cup, vacuum above threshold (with hysteresis)
    watchdog: bool  # watchdog tripped (PWM off, pumps to the safe state)
    estop: bool  # e-stop latched on the board (e.g. a hardware button, or a command flag)
    fault: bool  # any other board fault
    frame_error: bool  # a corrupt frame was seen since the last telemetry
    errors: int  # corrupt frames, mod 256
    rejected: int  # valid-CRC frames refused (reserved bits, sequence, stale), mod 256
    saturated: bool = False  # a vacuum sensor at its rail (reported, not a fault)
    duty_cap: int = DUTY_MAX  # counts: the cap in force on the board (min(run-time, compiled))
    hil: bool = False  # a HIL build: it accepts HIL sensor frames


@dataclass(frozen=True)
class Cap:
    """The duty-cap frame (PC -> board): the run-time cap, counts."""

    cap: int


@dataclass(frozen=True)
class HilSensor:
    """The HIL sensor frame (PC -> board): a twin's cup vacuum, kPa, and e-stop loop."""

    vacuum_kpa: Tuple[int, int]  # (rear, front), kPa below ambient, 0..255
    estop_open: bool = False
    reserved: int = 0  # inputs bits 1-7 seen (must be 0)


@dataclass(frozen=True)
class InfoRequest:
    """The info request (PC -> board); ``reserved`` is its byte 3 (must be 0)."""

    reserved: int = 0


@dataclass(frozen=True)
class Info:
    """The board's answer to an info request: what firmware it runs."""

    protocol: int  # protocol version the firmware speaks
    compiled_cap: int  # counts: the firmware's compiled duty cap
    build: str  # build identity (git describe of the firmware's source), <= BUILD_LEN ASCII

    def describe(self) -> str:
        return f"protocol v{self.protocol}, build {self.build or '(none)'}, compiled duty cap {self.compiled_cap}"


@dataclass(frozen=True)
class Boot:
    cause: int  # RESET_* bits
    vector: int = 0  # exception number noted by the fault / watchdog handler, 0 = none
    clock: int = CLOCK_OK  # CLOCK_*

    @property
    def alarming(self) -> bool:
        """A reset a lab must look at: a watchdog, fault or brown-out cause, or a clock fault
        (power-on, the reset pin and a software reset are expected)."""
        expected = RESET_POWER_ON | RESET_EXTERNAL | RESET_SOFTWARE
        return bool(self.cause & ~expected) or self.clock != CLOCK_OK

    def describe(self) -> str:
        """One line for a log: the reset cause(s), the exception, the clock."""
        causes = [name for bit, name in RESET_NAMES.items() if self.cause & bit] or ["none reported"]
        text = "reset cause: " + ", ".join(causes)
        if self.vector:
            name = _VECTOR_NAMES.get(
                self.vector, f"IRQ {self.vector - 16}" if self.vector >= 16 else "exception"
            )
            text += f" (exception {self.vector}: {name})"
        text += "; clock: " + CLOCK_NAMES.get(self.clock, f"status {self.clock}")
        return text


def check_duty(duty: Sequence[float]) -> List[float]:
    """Signed duty per joint as N_JOINTS Python floats; ProtocolError for a wrong length,
    NaN/inf or |duty| > 255. (Plain Python: five numbers on the bridge's hot path, where
    numpy's per-call overhead on a cold cache dominated.)"""
    try:
        d = [float(v) for v in duty]
    except (TypeError, ValueError):
        raise ProtocolError(f"need {N_JOINTS} numeric duties, got {duty!r}") from None
    if len(d) != N_JOINTS:
        raise ProtocolError(f"need {N_JOINTS} duties, got {len(d)}")
    if not all(math.isfinite(v) for v in d):
        raise ProtocolError(f"duty contains NaN/inf (or a missing joint): {d}")
    if any(abs(v) > DUTY_MAX for v in d):
        raise ProtocolError(f"|duty| > {DUTY_MAX}: {d}")
    return d


def _check_pumps(pumps: Sequence[int]) -> int:
    if len(pumps) != 2 or any(p not in (0, 1) for p in pumps):
        raise ProtocolError(f"pumps must be two 0/1 values, got {list(pumps)}")
    return (int(pumps[0]) & 1) | ((int(pumps[1]) & 1) << 1)


def _duty_bytes(d: Sequence[float]) -> List[int]:
    """Signed duty -> [|u| j1..j5, direction bits] (direction 1 for u > 0 only; |u| rounds
    half to even, as numpy's rint)."""
    mag = [int(round(abs(v))) for v in d]
    direction = sum(1 << j for j in range(N_JOINTS) if d[j] > 0 and mag[j] > 0)
    return [*mag, direction]


def _signed_duty(mag: bytes, direction: int) -> Tuple[int, ...]:
    return tuple(0 if m == 0 else (int(m) if direction >> j & 1 else -int(m)) for j, m in enumerate(mag))


def encode_command(
    duty: Sequence[float],
    pumps: Sequence[int],
    seq: int,
    enable: bool = True,
    estop: bool = False,
    estop_reset: bool = False,
) -> bytes:
    """Signed duty per joint -> frame. Non-integer duty rounds to nearest; NaN, a wrong
    length or |duty| > 255 raise ProtocolError (never silently clipped: the controller
    already saturates, so such a value is a bug upstream)."""
    d = check_duty(duty)
    pump_bits = _check_pumps(pumps)
    flags = (
        (FLAG_ENABLE if enable else 0)
        | (FLAG_ESTOP if estop else 0)
        | (FLAG_ESTOP_RESET if estop_reset else 0)
    )
    return make_frame(bytes([TYPE_COMMAND, seq & 0xFF, *_duty_bytes(d), pump_bits, flags]))


def stop_frame(seq: int) -> bytes:
    """The safe state: every PWM off, both pumps holding. Also the board's re-arm frame
    after a watchdog trip (enable = 0)."""
    return encode_command([0] * N_JOINTS, (1, 1), seq, enable=False)


def encode_cap(cap: int) -> bytes:
    """The duty-cap frame: the board drives |duty| <= min(cap, its compiled cap) from now on
    (a raise only while it drives no motor; see the module docstring). ProtocolError for a
    cap outside 1..255. The bridge re-sends it after every boot frame and holds enable = 1
    frames until ``cap_in_force(telemetry, cap)``."""
    if isinstance(cap, bool) or not isinstance(cap, int) or not 1 <= cap <= DUTY_MAX:
        raise ProtocolError(f"duty cap must be an integer 1..{DUTY_MAX}, got {cap!r}")
    return make_frame(bytes([TYPE_CAP, cap]))


def cap_in_force(t: Telemetry, cap: int) -> bool:
    """The board's telemetry shows a cap no higher than ``cap`` in force (the PC may drive)."""
    return t.duty_cap <= cap


def info_request() -> bytes:
    """The info request: the board answers with one ``Info`` frame."""
    return make_frame(bytes([TYPE_INFO_REQUEST, 0]))


def encode_hil_sensor(vacuum_kpa: Sequence[float], estop_open: bool = False) -> bytes:
    """The HIL sensor frame; vacuum rounded and clipped to 0..255 kPa."""
    kpa = [min(max(int(round(float(k))), 0), 255) for k in vacuum_kpa]
    return make_frame(bytes([TYPE_HIL_SENSOR, kpa[0], kpa[1], 1 if estop_open else 0]))


def encode_info(i: Info) -> bytes:
    build = i.build.encode("ascii")[:BUILD_LEN].ljust(BUILD_LEN, b"\0")
    return make_frame(bytes([TYPE_INFO, i.protocol & 0xFF, i.compiled_cap & 0xFF]) + build)


def encode_telemetry(t: Telemetry) -> bytes:
    status = (
        (t.sealed[0] << 0)
        | (t.sealed[1] << 1)
        | (t.watchdog << 2)
        | (t.estop << 3)
        | (t.fault << 4)
        | (t.frame_error << 5)
        | (t.saturated << 6)
        | (t.hil << 7)
    )
    kpa = [min(max(int(k), 0), 255) for k in t.vacuum_kpa]
    body = bytes(
        [
            TYPE_TELEMETRY,
            t.seq & 0xFF,
            *_duty_bytes(check_duty(t.duty)),
            _check_pumps(t.pumps),
            status,
            *kpa,
            t.errors & 0xFF,
            t.rejected & 0xFF,
            t.duty_cap & 0xFF,
        ]
    )
    return make_frame(body)


@dataclass(frozen=True)
class RawFrame:
    """A CRC-valid frame of a type the caller registered with ``FrameDecoder(extra_types=...)``
    (e.g. the firmware test build's test frame): its body, type byte first."""

    type: int
    body: bytes


def encode_boot(b: Boot) -> bytes:
    return make_frame(bytes([TYPE_BOOT, b.cause & 0xFF, b.vector & 0xFF, b.clock & 0xFF]))


Frame = Union[Command, Cap, InfoRequest, HilSensor, Telemetry, Boot, Info]


def _decode_body(body: bytes) -> Frame:
    if body[0] == TYPE_BOOT:
        return Boot(body[1], body[2], body[3])
    if body[0] == TYPE_CAP:
        return Cap(body[1])
    if body[0] == TYPE_INFO_REQUEST:
        return InfoRequest(body[1])
    if body[0] == TYPE_HIL_SENSOR:
        return HilSensor((body[1], body[2]), bool(body[3] & 1), body[3] & 0xFE)
    if body[0] == TYPE_INFO:
        return Info(body[1], body[2], body[3:].split(b"\0", 1)[0].decode("ascii", "replace"))
    if body[0] == TYPE_COMMAND:
        direction, pumps, flags = body[7], body[8], body[9]
        reserved = (
            (direction & RESERVED_DIRECTION) << 16 | (pumps & RESERVED_PUMPS) << 8 | (flags & RESERVED_FLAGS)
        )
        return Command(
            body[1],
            _signed_duty(body[2:7], direction),
            (pumps & 1, pumps >> 1 & 1),
            bool(flags & FLAG_ENABLE),
            bool(flags & FLAG_ESTOP),
            bool(flags & FLAG_ESTOP_RESET),
            reserved,
        )
    s = body[9]
    return Telemetry(
        seq=body[1],
        duty=_signed_duty(body[2:7], body[7]),
        pumps=(body[8] & 1, body[8] >> 1 & 1),
        vacuum_kpa=(body[10], body[11]),
        sealed=(bool(s & 1), bool(s & 2)),
        watchdog=bool(s & 4),
        estop=bool(s & 8),
        fault=bool(s & 16),
        frame_error=bool(s & 32),
        errors=body[12],
        rejected=body[13],
        saturated=bool(s & 64),
        duty_cap=body[14],
        hil=bool(s & 128),
    )


class FrameDecoder:
    """Streaming decoder: feed any chunks of bytes, get whole, CRC-checked frames.

    Resynchronises on the sync word after garbage or a corrupt frame; counts both. A
    corrupt frame drops only its first byte, so a frame that starts inside it is found.
    The C firmware's decoder (firmware/core/frame.c) follows exactly this algorithm.

    **Malformed frames by kind** (``malformed``; what a sender that is not the expected
    board sends, CRC-valid), judged from the bytes at hand, never changing what is decoded:
    ``unknown_type`` (a sync word and a type byte not in the table, CRC-valid at some length
    up to ``MALFORMED_SCAN``), ``wrong_length`` (a known type whose CRC fails at its length but
    holds at another: a subset of ``crc_errors``, which counts every CRC failure as the C
    decoder does), and each type in ``unexpected`` (type byte -> kind, e.g. the bridge's
    ``{TYPE_COMMAND: "echoed_command"}``): well-formed, counted under its kind and not returned.
    """

    def __init__(
        self,
        max_buffer: int = 4096,
        extra_types: Optional[Mapping[int, int]] = None,
        unexpected: Optional[Mapping[int, str]] = None,
    ):
        self._len = {**_LEN, **(extra_types or {})}  # type byte -> frame length
        self._unexpected = dict(unexpected or {})
        self.malformed: Dict[str, int] = {
            "unknown_type": 0,
            "wrong_length": 0,
            **{k: 0 for k in self._unexpected.values()},
        }
        self._buf = bytearray()
        self._suspects: List[Tuple[str, Optional[int], bytearray]] = []
        self.crc_errors = 0
        self.dropped_bytes = 0
        self._max = max_buffer

    def pending(self) -> int:
        """Bytes held of a frame not yet complete (0: the stream is at a frame boundary; a
        HIL tap inserts its sensor frame only there)."""
        return len(self._buf)

    def feed(self, data: bytes) -> List[Union[Frame, RawFrame]]:
        self._classify(data)
        self._buf += data
        out = []
        while True:
            i = self._buf.find(SYNC)
            if i < 0:
                keep = 1 if self._buf.endswith(SYNC[:1]) else 0
                self.dropped_bytes += len(self._buf) - keep
                del self._buf[: len(self._buf) - keep]
                break
            if i:
                self.dropped_bytes += i
                del self._buf[:i]
            if len(self._buf) < 3:
                break
            n = self._len.get(self._buf[2])
            if n is None:  # not a frame start: skip this sync byte
                self._suspect("unknown_type", None)
                self.dropped_bytes += 1
                del self._buf[:1]
                continue
            if len(self._buf) < n:
                break
            frame = bytes(self._buf[:n])
            body = frame[2:-2]
            if crc16_ccitt(body) != int.from_bytes(frame[-2:], "big"):
                self.crc_errors += 1
                self._suspect("wrong_length", n)
                self.dropped_bytes += 1
                del self._buf[:1]
                continue
            del self._buf[:n]
            kind = self._unexpected.get(body[0])
            if kind is not None:
                self.malformed[kind] += 1
                continue
            out.append(_decode_body(body) if body[0] in _LEN else RawFrame(body[0], body))
        if len(self._buf) > self._max:
            self.dropped_bytes += len(self._buf)
            self._buf.clear()
        return out

    def _suspect(self, kind: str, length: Optional[int]) -> None:
        """A sync word that starts no valid frame: a malformed frame of ``kind`` if the bytes
        from it are CRC-valid at some length up to MALFORMED_SCAN (other than the type's
        ``length``); judged once that many bytes have come (``_classify``), whatever the
        decoder has consumed meanwhile."""
        if len(self._suspects) < 8:
            self._suspects.append((kind, length, bytearray(self._buf[:MALFORMED_SCAN])))
            self._classify(b"")

    def _classify(self, data: bytes) -> None:
        keep = []
        for kind, length, head in self._suspects:
            head += data[: MALFORMED_SCAN - len(head)]
            hit = any(
                L != length and crc16_ccitt(bytes(head[2 : L - 2])) == int.from_bytes(head[L - 2 : L], "big")
                for L in range(MIN_FRAME, min(len(head), MALFORMED_SCAN) + 1)
            )
            if hit:
                self.malformed[kind] += 1
            elif len(head) < MALFORMED_SCAN:
                keep.append((kind, length, head))
        self._suspects = keep
