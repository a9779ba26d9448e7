"""The TIVA TM4C1294 board's firmware rules as a pure core (no I/O): bytes and times in,
telemetry frames out. The emulator (``wbrd_board_emulator``), a twin-board and the C
firmware (firmware/core/board.c, the same rules, checked by one conformance suite) share it.

Rules, in the order the board applies them to a CRC-valid command frame:

1. **Reserved bits.** A frame with a reserved bit set (direction bits 5-7, pump bits 2-7,
   flag bits 3-7, see ``protocol``) is refused.
2. **E-stop request.** Flag bit 1 latches the e-stop, even if rule 3-5 then refuses the
   frame (an e-stop is never lost to a sequence gap). A board input (``estop_input``, e.g.
   a button) latches it too, as long as it is active.
3. **Reset only when safe.** The e-stop reset bit with enable = 1 is refused.
4. **Stale after a trip.** While the watchdog is tripped (and at power-on) only an
   enable = 0 frame is accepted — the *re-arm* frame, ``protocol.stop_frame``, which the
   bridge sends on activation and whenever telemetry shows the watchdog tripped. It is
   accepted with any seq and starts a fresh sequence. An enable = 1 frame is *stale* and
   refused, so frames queued before or during the outage never move a motor.
5. **Sequence window.** Otherwise a frame is accepted only if its seq is 1..``SEQ_WINDOW``
   (127) ahead of the last accepted seq, mod 256; 0 (duplicate) and 128..255 behind
   (replay) are refused.

A refused frame changes nothing except the ``rejected`` count (and rule 2); it does not
feed the watchdog. An accepted frame feeds the watchdog, becomes the telemetry seq, and
its duty (if enable = 1) and pumps are driven — unless the e-stop is latched or a fault
input is active: then every PWM is 0 and both pumps hold (1, 1). The e-stop latch clears
only on an accepted frame with enable = 0, the reset bit, no request bit, and the input
inactive.

**Watchdog.** No accepted frame for ``watchdog_s`` (trips at the first instant
``now - last_accepted >= watchdog_s``): every PWM off, pumps to ``safe_pumps`` (both
holding), until a re-arm frame (rule 4).

**Vacuum.** Per cup, kPa below ambient: from ``tick(now, vacuum_kpa=...)`` (a sensor or a
twin's plant) or, by default, a first-order model: pump on -> rises to
``vacuum_level_kpa`` with time constant ``vacuum_tau_s``, pump off -> decays to 0 with the
same constant. Sealed with hysteresis: becomes True at >= ``seal_on_kpa``, False at
<= ``seal_off_kpa``. With the defaults (60 kPa, 0.1 s, 40/25 kPa) a cup seals
0.1 * ln(3) = 0.110 s after its pump switches on.

**Duty cap.** The board never drives |duty| above the cap in force, min(run-time cap,
``duty_cap``) (it clips). The run-time cap is set by the PC's cap frame (``protocol.Cap``):
a cap at or below the run-time cap is accepted at any time; a higher one only while the
board drives no motor (watchdog tripped, e-stop latched, a fault, or the last accepted
frame had enable = 0); 0 and a raise while driving are refused (``rejected``). A cap frame
is answered by telemetry (its byte 16: the cap in force), does not feed the watchdog and
does not touch the sequence. At reset (a new ``Board``, as the firmware's power-on or any
chip reset) the run-time cap is ``duty_cap``, the compiled cap: the PC sees it in every
telemetry and re-sends its own.

**Info.** An info request (``protocol.InfoRequest``, byte 3 = 0) is answered by one info
frame: ``PROTOCOL_VERSION``, the compiled cap, the build identity (``build``; the C
firmware's is its ``git describe``).

**HIL sensor.** A HIL build (``hil=True``, the firmware's ``HIL=1``; telemetry bit 7)
accepts the HIL sensor frame (``protocol.HilSensor``): from then on its vacuum reading is
the frame's (over the model or a sensor) and its e-stop input is ``estop_input`` or the
frame's loop bit; the rules above then decide. Not answered when accepted. A normal build
refuses it, as a HIL build one with a reserved bit: ``rejected`` counts it, telemetry
answers. It neither feeds the watchdog nor touches the sequence.

**Boot frame.** ``boot_frame()`` (``protocol.Boot``: reset cause, fault vector, clock) goes
out once at power-on before the first telemetry (``PtyBoard`` sends it), and ``receive``
puts it before the telemetry reply to every accepted re-arm frame.

The constants are those of config/bridge.yaml, section ``wbrd_board`` (``board_params()``),
which the firmware build also compiles in (firmware/tools/gen_config.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple

from wbrd_common import config as cfg

from .protocol import (
    CLOCK_OK,
    PROTOCOL_VERSION,
    RESET_POWER_ON,
    Boot,
    Cap,
    Command,
    FrameDecoder,
    HilSensor,
    Info,
    InfoRequest,
    Telemetry,
    encode_boot,
    encode_info,
    encode_telemetry,
)

N = 5
SEQ_WINDOW = 127
PUMPS_HOLD = (1, 1)


def board_params(cfg_dir=None) -> Dict[str, Any]:
    """``Board`` keyword arguments from config/bridge.yaml, section ``wbrd_board`` (the
    firmware's hardware-only keys, the watchdog stage, debounce and sensor scale, are left out)."""
    p = cfg.load_param_file(
        cfg.config_dir() / "bridge.yaml" if cfg_dir is None else cfg_dir / "bridge.yaml", "wbrd_board"
    )
    return {
        "watchdog_s": float(p["watchdog"]),
        "vacuum_level_kpa": float(p["vacuum_model_kpa"]),
        "vacuum_tau_s": float(p["vacuum_model_tau"]),
        "seal_on_kpa": float(p["seal_on_kpa"]),
        "seal_off_kpa": float(p["seal_off_kpa"]),
        "duty_cap": int(p["duty_cap"]),
    }


@dataclass
class BoardState:
    duty: Tuple[int, ...] = (0,) * N  # signed duty actually driven
    pumps: Tuple[int, int] = PUMPS_HOLD  # pump outputs; power-on: both holding
    seq: int = 0  # seq of the last accepted frame
    watchdog: bool = True  # tripped; power-on counts as tripped
    estop: bool = False  # latched
    fault: bool = False
    vacuum: List[float] = field(default_factory=lambda: [0.0, 0.0])  # kPa
    sealed: List[bool] = field(default_factory=lambda: [False, False])
    rejected: int = 0
    cap: int = 255  # run-time duty cap (the PC's cap frame); in force: min(cap, Board.duty_cap)


class Board:
    def __init__(
        self,
        watchdog_s: float = 0.25,
        vacuum_level_kpa: float = 60.0,
        vacuum_tau_s: float = 0.1,
        seal_on_kpa: float = 40.0,
        seal_off_kpa: float = 25.0,
        safe_pumps: Tuple[int, int] = PUMPS_HOLD,
        duty_cap: int = 255,
        boot: Boot = Boot(RESET_POWER_ON, 0, CLOCK_OK),
        build: str = "python-board-core",
        hil: bool = False,
    ):
        if not 0 <= seal_off_kpa < seal_on_kpa <= 255:
            raise ValueError(
                f"need 0 <= seal_off_kpa < seal_on_kpa <= 255, got {seal_off_kpa}, {seal_on_kpa}"
            )
        if watchdog_s <= 0 or vacuum_tau_s <= 0:
            raise ValueError("watchdog_s and vacuum_tau_s must be > 0")
        if not 0 <= duty_cap <= 255:
            raise ValueError(f"need 0 <= duty_cap <= 255, got {duty_cap}")
        self.duty_cap = int(duty_cap)
        self.boot = boot
        self.build = build
        self.watchdog_s = watchdog_s
        self.vacuum_level_kpa = vacuum_level_kpa
        self.vacuum_tau_s = vacuum_tau_s
        self.seal_on_kpa = seal_on_kpa
        self.seal_off_kpa = seal_off_kpa
        self.safe_pumps = tuple(safe_pumps)
        self.decoder = FrameDecoder()
        self.state = BoardState(pumps=self.safe_pumps, cap=self.duty_cap)  # reset: the compiled cap
        self.sensor_stuck: List[Optional[float]] = [None, None]  # per cup: a broken sensor's reading, kPa
        self.estop_input = False  # a board input (button): latches the e-stop while active
        self.fault_input = False  # any other board fault: PWM off, pumps hold while active
        self.saturated_input = False  # a vacuum sensor at its rail: reported, not a fault
        self.hil = hil  # a HIL build: accepts HIL sensor frames
        self.hil_vacuum: Optional[Tuple[float, float]] = None  # kPa, the last HIL sensor frame's
        self.hil_estop = False  # its e-stop loop bit
        self.applied: List[Command] = []  # every accepted frame, in order
        self.outputs: List[Tuple[Tuple[int, ...], Tuple[int, int]]] = []  # (duty, pumps) driven after each
        self._cmd: Optional[Command] = None  # the last accepted frame
        self._last_valid: Optional[float] = None
        self._t: Optional[float] = None  # time the vacuum model was last advanced to
        self._errors_seen = 0

    # ------------------------------------------------------------ inputs
    def receive(self, data: bytes, now: float) -> List[bytes]:
        """Bytes from the PC at time ``now`` -> telemetry frames to send back (one per
        CRC-valid command frame, accepted or refused)."""
        replies = []
        for frame in self.decoder.feed(data):
            if isinstance(frame, InfoRequest):
                if not frame.reserved:
                    replies.append(self.info_frame())
                continue
            if not isinstance(frame, (Command, Cap, HilSensor)):
                continue
            self.tick(now)  # a trip due before this frame happens first
            if isinstance(frame, HilSensor):
                if self.hil and not frame.reserved:
                    self.hil_vacuum = (float(frame.vacuum_kpa[0]), float(frame.vacuum_kpa[1]))
                    self.hil_estop = frame.estop_open
                    self.tick(now)
                else:
                    self._refuse()
                    replies.append(self.telemetry(now))
                continue
            if isinstance(frame, Cap):
                self.set_cap(frame.cap)
                replies.append(self.telemetry(now))
                continue
            tripped = self.state.watchdog
            if self.handle(frame, now) and tripped:
                replies.append(self.boot_frame())  # re-armed: why the board last reset
            replies.append(self.telemetry(now))
        return replies

    def boot_frame(self) -> bytes:
        return encode_boot(self.boot)

    def info_frame(self) -> bytes:
        return encode_info(Info(PROTOCOL_VERSION, self.duty_cap, self.build))

    @property
    def cap_in_force(self) -> int:
        return min(self.state.cap, self.duty_cap)

    def idle(self) -> bool:
        """The board drives no motor whatever the last frame said."""
        s = self.state
        return s.watchdog or s.estop or s.fault or self._cmd is None or not self._cmd.enable

    def set_cap(self, cap: int) -> bool:
        """One cap frame -> accepted? (lowered-only safe: the module docstring)."""
        s = self.state
        if not 1 <= cap <= 255 or (cap > s.cap and not self.idle()):
            return self._refuse()
        s.cap = cap
        self._drive()
        return True

    def handle(self, cmd: Command, now: float) -> bool:
        """One CRC-valid command frame -> accepted? (the rules of the module docstring)."""
        s = self.state
        if cmd.reserved:
            return self._refuse()
        if cmd.estop:
            s.estop = True
        if cmd.estop_reset and cmd.enable:
            return self._refuse()
        if s.watchdog:
            if cmd.enable:
                return self._refuse()  # stale: the first frame after a trip must re-arm
            s.watchdog = False
        elif not 1 <= (cmd.seq - s.seq) % 256 <= SEQ_WINDOW:
            return self._refuse()
        s.seq = cmd.seq
        self._cmd = cmd
        self._last_valid = now
        if cmd.estop_reset and not cmd.estop and not (self.estop_input or self.hil_estop):
            s.estop = False
        self.applied.append(cmd)
        self._drive()
        self.outputs.append((s.duty, s.pumps))
        return True

    def _refuse(self) -> bool:
        self.state.rejected += 1
        self._drive()
        return False

    def tick(self, now: float, vacuum_kpa: Optional[Sequence[float]] = None) -> None:
        """Advance to ``now``: vacuum (model, or the sensor reading given), inputs,
        watchdog. Call it often (the firmware does every 1 ms)."""
        s = self.state
        dt = 0.0 if self._t is None else max(now - self._t, 0.0)
        self._t = now
        for i in range(2):
            stuck = self.sensor_stuck[i]
            if stuck is not None:
                s.vacuum[i] = float(stuck)
            elif self.hil_vacuum is not None:
                s.vacuum[i] = self.hil_vacuum[i]
            elif vacuum_kpa is not None:
                s.vacuum[i] = float(vacuum_kpa[i])
            else:
                target = self.vacuum_level_kpa if s.pumps[i] else 0.0
                s.vacuum[i] = target + (s.vacuum[i] - target) * math.exp(-dt / self.vacuum_tau_s)
            if s.vacuum[i] >= self.seal_on_kpa:
                s.sealed[i] = True
            elif s.vacuum[i] <= self.seal_off_kpa:
                s.sealed[i] = False
        if self.estop_input or self.hil_estop:
            s.estop = True
        if not s.watchdog and (self._last_valid is None or now - self._last_valid >= self.watchdog_s):
            s.watchdog = True
        self._drive()

    def _drive(self) -> None:
        """Outputs from the last accepted frame and the board's safety states."""
        s = self.state
        s.fault = bool(self.fault_input)
        if s.watchdog:
            s.duty, s.pumps = (0,) * N, self.safe_pumps
        elif s.estop or s.fault:
            s.duty, s.pumps = (0,) * N, PUMPS_HOLD
        else:
            cmd = self._cmd
            assert cmd is not None  # armed implies a command was accepted
            cap = self.cap_in_force
            s.duty = tuple(max(-cap, min(cap, d)) for d in cmd.duty) if cmd.enable else (0,) * N
            s.pumps = tuple(cmd.pumps)

    # ------------------------------------------------------------ outputs
    def vacuum(self, now: float) -> Tuple[bool, bool]:
        """Sealed per cup at ``now``."""
        self.tick(now)
        rear, front = self.state.sealed
        return bool(rear), bool(front)

    def telemetry_fields(self, now: float) -> Telemetry:
        self.tick(now)
        s = self.state
        errs = self.decoder.crc_errors
        t = Telemetry(
            seq=s.seq,
            duty=tuple(s.duty),
            pumps=tuple(s.pumps),
            vacuum_kpa=tuple(min(max(int(round(v)), 0), 255) for v in s.vacuum),
            sealed=tuple(s.sealed),
            watchdog=s.watchdog,
            estop=s.estop,
            fault=s.fault,
            frame_error=errs != self._errors_seen,
            errors=errs & 0xFF,
            rejected=s.rejected & 0xFF,
            saturated=bool(self.saturated_input),
            duty_cap=self.cap_in_force,
            hil=self.hil,
        )
        self._errors_seen = errs
        return t

    def telemetry(self, now: float) -> bytes:
        return encode_telemetry(self.telemetry_fields(now))
