"""The board check's verdict (``wbrd_board_check``): collected readings in, one line per check
out, each plausible or not. Pure: no serial port, no rclpy (the CLI, ``board_check_cli``,
collects the readings over the port and prints these lines).

What the check reads and what counts as plausible (thresholds: config/bridge.yaml, section
``wbrd_board_check``, and the board's own seal thresholds in section ``wbrd_board``):

- **firmware**: the info frame answers, and its protocol version is this PC's
  (``protocol.PROTOCOL_VERSION``); the build identity and the compiled duty cap are printed.
- **telemetry rate**: the board's unsolicited telemetry, measured while the PC sends nothing,
  within ``rate_min_hz``..``rate_max_hz`` (the firmware sends 10 Hz); and nobody else drives
  the board (its watchdog trips while the check is silent).
- **reset cause**: the boot frame that answers the check's re-arm frame; a watchdog, fault,
  brown-out or "other" cause, or a clock fault, is not plausible (a lab must look at it);
  power-on, the reset pin, a software reset and "unknown" (QEMU's reset-cause register
  reads 0) are; a board fault flag in telemetry is not.
- **e-stop input**: after an e-stop reset frame (enable = 0) the latch stays set only while
  the input holds it: the e-stop must read released (a pressed button or an open loop fails,
  with the hint to release it or check the wiring).
- **vacuum, per cup**: with its pump off (``settle`` s) at most ``seal_off_kpa`` and not
  sealed; with its pump on (``settle`` s, the cup held on a flat surface) sealed, at least
  ``seal_on_kpa``; a sensor at its rail (the saturated flag) is not plausible.
- **link**: during the check the board counted no corrupt and no refused frame, and the PC's
  decoder saw no CRC error.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import List, Optional, Tuple

from wbrd_common import config as cfg
from wbrd_common.typed_config import build, param

from .protocol import (
    CLOCK_OK,
    PROTOCOL_VERSION,
    RESET_BROWN_OUT,
    RESET_FAULT,
    RESET_OTHER,
    RESET_WATCHDOG,
    Boot,
    Info,
)

CUPS = ("rear", "front")
# reset causes a lab must look at before the robot walks (the others are expected)
SUSPECT_RESETS = RESET_WATCHDOG | RESET_FAULT | RESET_BROWN_OUT | RESET_OTHER


@dataclass(frozen=True)
class BoardCheckParams:
    """``wbrd_board_check``'s timings and plausible ranges (config/bridge.yaml, section
    ``wbrd_board_check``)."""

    open_timeout: float = param("keep trying to open the port this long", "s", ge=0.0, le=60.0)
    listen: float = param("listen to the unsolicited telemetry (its rate)", "s", gt=0.2, le=30.0)
    rate_min_hz: float = param("slowest plausible telemetry rate", "Hz", gt=0.0, le=1000.0)
    rate_max_hz: float = param("fastest plausible telemetry rate", "Hz", gt=0.0, le=1000.0)
    reply_timeout: float = param("wait for the board's answer to a frame", "s", gt=0.0, le=10.0)
    frame_period: float = param("safe frames go out this often (< watchdog)", "s", gt=0.0, le=0.2)
    settle: float = param("pumps off (then on) before the cups are read", "s", gt=0.0, le=30.0)


@dataclass(frozen=True)
class Limits:
    """Everything the verdict compares against."""

    params: BoardCheckParams
    seal_on_kpa: float  # wbrd_board.seal_on_kpa: pump on, the cup must reach this (sealed)
    seal_off_kpa: float  # wbrd_board.seal_off_kpa: pump off, the cup must read at most this
    protocol: int = PROTOCOL_VERSION


def load_limits(cfg_dir: Optional[Path] = None) -> Limits:
    path = (cfg.config_dir() if cfg_dir is None else cfg_dir) / "bridge.yaml"
    p = build(
        BoardCheckParams, cfg.load_param_file(path, "wbrd_board_check"), where=f"{path} wbrd_board_check"
    )
    if p.rate_min_hz >= p.rate_max_hz:
        raise cfg.ConfigError(f"{path} wbrd_board_check: need rate_min_hz < rate_max_hz")
    board = cfg.load_param_file(path, "wbrd_board")
    return Limits(p, float(board["seal_on_kpa"]), float(board["seal_off_kpa"]))


@dataclass
class Readings:
    """What the CLI collected (None: not read, e.g. no answer)."""

    port: str = ""
    info: Optional[Info] = None
    rate_hz: Optional[float] = None
    rate_frames: int = 0  # unsolicited telemetry frames the rate is measured over
    driven_by_other: bool = False  # the board stayed armed while the check was silent
    boot: Optional[Boot] = None
    duty_cap: Optional[int] = None  # the cap in force (telemetry)
    fault: bool = False  # a board fault flag in any telemetry
    estop_input: Optional[bool] = None  # True: pressed / loop open (the latch would not clear)
    estop_latched_before: bool = False  # the board's e-stop was latched before the check reset it
    pumps_skipped: str = ""  # why the pumps were not switched (the operator declined, no TTY)
    vacuum_off: Optional[Tuple[int, int]] = None  # kPa, pumps off
    sealed_off: Optional[Tuple[bool, bool]] = None
    vacuum_on: Optional[Tuple[int, int]] = None  # kPa, pumps on
    sealed_on: Optional[Tuple[bool, bool]] = None
    saturated: bool = False  # a vacuum sensor at its rail (any telemetry)
    board_errors: Optional[int] = None  # corrupt frames the board counted during the check
    board_rejected: Optional[int] = None  # frames the board refused during the check
    board_totals: Optional[Tuple[int, int]] = None  # its counters at the end (mod 256)
    pc_crc_errors: int = 0  # CRC errors the PC's decoder saw


@dataclass(frozen=True)
class Check:
    name: str
    reading: str  # what the board showed
    problem: str = ""  # not plausible: why, and what to do ("" = plausible)

    @property
    def ok(self) -> bool:
        return not self.problem


def _firmware(r: Readings, lim: Limits) -> Check:
    if r.info is None:
        return Check(
            "firmware",
            "no info frame",
            "no answer to the info request (no board on the port, or firmware older than protocol v3)",
        )
    text = r.info.describe() + ("" if r.duty_cap is None else f", duty cap in force {r.duty_cap}")
    if r.info.protocol != lim.protocol:
        return Check(
            "firmware",
            text,
            f"the firmware speaks protocol v{r.info.protocol}, this PC v{lim.protocol}: flash the matching firmware (make -C firmware flash)",
        )
    return Check("firmware", text)


def _rate(r: Readings, lim: Limits) -> Check:
    p = lim.params
    want = f"{p.rate_min_hz:g}..{p.rate_max_hz:g} Hz"
    if r.rate_hz is None:
        return Check(
            "telemetry rate",
            "none",
            f"fewer than 2 telemetry frames in {p.listen:g} s (plausible {want}): is the board powered, its firmware flashed, the port right?",
        )
    text = f"{r.rate_hz:.1f} Hz over {r.rate_frames} frames"
    if r.driven_by_other:
        return Check(
            "telemetry rate",
            text,
            "the board stayed armed while the check sent nothing: another program drives it (stop the bridge)",
        )
    if not p.rate_min_hz <= r.rate_hz <= p.rate_max_hz:
        return Check("telemetry rate", text, f"outside the plausible {want}")
    return Check("telemetry rate", text)


def _reset(r: Readings) -> Check:
    if r.boot is None:
        return Check("reset cause", "no boot frame", "no boot frame answered the re-arm frame")
    text = r.boot.describe().removeprefix("reset cause: ")
    if r.boot.cause & SUSPECT_RESETS or r.boot.clock != CLOCK_OK:
        return Check(
            "reset cause",
            text,
            "a reset a lab must look at: find why before a walk, then power-cycle the board",
        )
    if r.fault:
        return Check("reset cause", text, "the board reports a fault (its clock): it drives no motor")
    return Check("reset cause", text)


def _estop(r: Readings) -> Check:
    if r.estop_input is None:
        return Check("e-stop input", "not read", "no telemetry answered the e-stop reset frame")
    if r.estop_input:
        return Check(
            "e-stop input",
            "pressed",
            "the e-stop is pressed (or its loop is open): release it, or check its wiring to the board",
        )
    if r.estop_latched_before:
        return Check("e-stop input", "released (the check cleared the latch the board held)")
    return Check("e-stop input", "released")


def _cup(r: Readings, lim: Limits, i: int) -> Check:
    name = f"{CUPS[i]} cup vacuum"
    if r.pumps_skipped:
        return Check(name, "not read", f"not checked: {r.pumps_skipped}")
    if r.vacuum_off is None or r.vacuum_on is None or r.sealed_off is None or r.sealed_on is None:
        return Check(name, "not read", "no telemetry answered while the pumps were switched")
    off, on = r.vacuum_off[i], r.vacuum_on[i]
    text = f"{off} kPa with its pump off, {on} kPa{' (sealed)' if r.sealed_on[i] else ''} with it on"
    problems = []
    if off > lim.seal_off_kpa or r.sealed_off[i]:
        problems.append(
            f"{off} kPa with its pump off (need <= {lim.seal_off_kpa:g}): its sensor is stuck high or at its rail, or the cup does not vent"
        )
    if on < lim.seal_on_kpa or not r.sealed_on[i]:
        problems.append(
            f"{on} kPa with its pump on (need >= {lim.seal_on_kpa:g}, sealed): its sensor reads 0 (broken, unplugged), the pump or hose leaks, or the cup is not held on a surface"
        )
    return Check(name, text, "; ".join(problems))


def _saturated(r: Readings) -> Check:
    if r.saturated:
        return Check(
            "vacuum sensors",
            "one at its rail",
            "a vacuum sensor reads at its rail (saturated): check its supply and its divider into the ADC range",
        )
    return Check("vacuum sensors", "none at its rail")


def _link(r: Readings) -> Check:
    if r.board_errors is None or r.board_rejected is None:
        return Check("link", "not read", "no telemetry to read the board's counters from")
    totals = (
        f" (board totals mod 256: {r.board_totals[0]} corrupt, {r.board_totals[1]} refused)"
        if r.board_totals
        else ""
    )
    text = f"during the check the board counted {r.board_errors} corrupt and {r.board_rejected} refused frames, the PC {r.pc_crc_errors} CRC errors{totals}"
    ok = r.board_errors == 0 and r.board_rejected == 0 and r.pc_crc_errors == 0
    return Check(
        "link",
        text,
        "" if ok else "frames were lost or refused: check the cable, the baud rate and the ground",
    )


def evaluate(r: Readings, lim: Limits) -> List[Check]:
    """Every check, in the order the CLI prints them."""
    return [
        _firmware(r, lim),
        _rate(r, lim),
        _reset(r),
        _estop(r),
        _cup(r, lim, 0),
        _cup(r, lim, 1),
        _saturated(r),
        _link(r),
    ]


def report_lines(checks: List[Check]) -> List[str]:
    """The readings (one line per check), then one ``FAIL <check>: <why>`` line per failed
    check, then the verdict."""
    lines = [f"{c.name}: {c.reading}" for c in checks]
    failed = [c for c in checks if not c.ok]
    lines += [f"FAIL {c.name}: {c.problem}" for c in failed]
    lines.append(
        f"board check: {'FAILED' if failed else 'PASSED'} ({len(checks) - len(failed)} of {len(checks)} plausible)"
    )
    return lines
