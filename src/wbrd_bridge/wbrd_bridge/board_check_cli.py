"""wbrd_board_check: check a TIVA board on its serial port alone (no ROS graph).

Works on the board, the emulator (``wbrd_board_emulator``) and the QEMU board; needs no
camera, controller or ROS graph:

    wbrd_board_check --port /dev/ttyACM0          # asks before it switches the pumps
    wbrd_board_check --port /tmp/wbrd_tiva --yes  # scripts and tests: no question

It opens the port (exclusively), listens to the board's unsolicited telemetry (its rate),
asks for the firmware's info frame (protocol version, build identity, compiled duty cap),
re-arms the board with the safe frame (every PWM off, both pumps holding) to get its boot
frame (reset cause), sends an e-stop reset (enable = 0) to read the e-stop input, switches
both pumps off and then on (asking first on a terminal; hold each cup on a flat surface),
reads the link's error counters, and leaves the board with both pumps holding (its watchdog
trips when the check stops sending). Interrupted (Ctrl-C), it sends the safe frame (both pumps
holding) before it exits 130; killed, the board's watchdog puts both pumps holding 0.25 s
after the last frame (config/bridge.yaml ``wbrd_board.watchdog``). The e-stop reset it sends
clears a latch the board held from an earlier e-stop request (the report says so). Every frame it sends has enable = 0: it never moves a
motor. Prints one line per check and one ``FAIL`` line per implausible one (the verdict:
``wbrd_bridge.board_check``; thresholds in config/bridge.yaml, sections
``wbrd_board_check`` and ``wbrd_board``); exit 0 only when every check is plausible, 1
otherwise, 2 when the port cannot be opened (it keeps trying for ``open_timeout``). ``--json``: a last line with the readings and
the checks as one JSON object.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from typing import Callable, List, Optional, Sequence, Tuple

from wbrd_common import config as cfg
from wbrd_common.contract import N_JOINTS

from .board_check import Limits, Readings, evaluate, load_limits, report_lines
from .protocol import (
    Boot,
    FrameDecoder,
    Info,
    Telemetry,
    encode_command,
    info_request,
    stop_frame,
)

ESTOP_PROBE_S = 0.1  # e-stop reset frames for this long: the board's input debounce (5 ms) is well inside


class Session:
    """The port, the decoder and what came back (host arrival times)."""

    def __init__(self, ser, frame_period: float):
        self.ser = ser
        self.frame_period = frame_period
        self.dec = FrameDecoder()
        self.tel: List[Tuple[float, Telemetry]] = []
        self.boots: List[Boot] = []
        self.infos: List[Info] = []
        self.crc_base: Optional[int] = None  # decoder CRC errors at the first whole frame
        self.seq = 0

    def read(self, duration: float, until: Optional[Callable[[], bool]] = None) -> None:
        end = time.monotonic() + duration
        while True:
            left = end - time.monotonic()
            if left <= 0 or (until is not None and until()):
                return
            self.ser.timeout = min(left, 0.01)
            data = self.ser.read(4096)
            if not data:
                continue
            at = time.monotonic()
            for f in self.dec.feed(data):
                if self.crc_base is None:
                    self.crc_base = self.dec.crc_errors  # bytes before the first frame: a cut one
                if isinstance(f, Telemetry):
                    self.tel.append((at, f))
                elif isinstance(f, Boot):
                    self.boots.append(f)
                elif isinstance(f, Info):
                    self.infos.append(f)

    def send(self, frame: bytes) -> None:
        self.ser.write(frame)
        self.ser.flush()

    def safe_frames(
        self, pumps: Sequence[int], duration: float, estop_reset: bool = False
    ) -> Optional[Telemetry]:
        """enable = 0 frames (every PWM off) with these pumps, one per frame period, for
        ``duration``; the last telemetry that answers them."""
        n = len(self.tel)
        end = time.monotonic() + duration
        while time.monotonic() < end:
            self.seq = (self.seq + 1) & 0xFF
            self.send(encode_command([0] * N_JOINTS, pumps, self.seq, enable=False, estop_reset=estop_reset))
            self.read(self.frame_period)
        self.read(self.frame_period, until=lambda: len(self.tel) > n)
        return self.tel[-1][1] if len(self.tel) > n else None

    @property
    def pc_crc_errors(self) -> int:
        return self.dec.crc_errors - (self.crc_base or 0)


def _ask(question: str) -> bool:
    print(question + " [y/N] ", end="", file=sys.stderr, flush=True)
    return sys.stdin.readline().strip().lower() in ("y", "yes")


PUMP_QUESTION = (
    "The check switches both pumps OFF for {settle:g} s and then ON (every PWM stays off).\n"
    "Take the robot off any wall and hold each cup on a flat surface. Continue?"
)


def collect(s: Session, lim: Limits, readings: Readings, pumps_ok: Callable[[], str]) -> Readings:
    """Run the check's steps on an open session; ``pumps_ok()`` says why the pumps must not
    be switched ("" = go ahead)."""
    p, r = lim.params, readings
    s.ser.reset_input_buffer()  # a backlog queued before the port was opened is no rate
    s.read(p.listen)
    heard = list(s.tel)
    if len(heard) >= 2 and heard[-1][0] > heard[0][0]:
        r.rate_hz = (len(heard) - 1) / (heard[-1][0] - heard[0][0])
        r.rate_frames = len(heard)
    r.driven_by_other = bool(heard) and not heard[-1][1].watchdog
    s.send(info_request())
    s.read(p.reply_timeout, until=lambda: bool(s.infos))
    r.info = s.infos[0] if s.infos else None
    base = heard[0][1] if heard else None
    n_boots = len(s.boots)
    s.seq = 1
    s.send(stop_frame(s.seq))  # the re-arm frame: the boot frame answers it
    s.read(p.reply_timeout, until=lambda: len(s.boots) > n_boots)
    r.boot = s.boots[n_boots] if len(s.boots) > n_boots else None
    if base is None and s.tel:
        base = s.tel[0][1]
    if s.tel:
        r.estop_latched_before = s.tel[-1][1].estop
    t = s.safe_frames((1, 1), ESTOP_PROBE_S, estop_reset=True)
    r.estop_input = None if t is None else t.estop
    r.pumps_skipped = pumps_ok()
    if not r.pumps_skipped:
        t = s.safe_frames((0, 0), p.settle)
        if t is not None:
            r.vacuum_off, r.sealed_off = tuple(t.vacuum_kpa), tuple(t.sealed)
        t = s.safe_frames((1, 1), p.settle)
        if t is not None:
            r.vacuum_on, r.sealed_on = tuple(t.vacuum_kpa), tuple(t.sealed)
    last = s.safe_frames((1, 1), 0.0)  # both pumps holding; the watchdog trips once we stop
    if last is None and s.tel:
        last = s.tel[-1][1]
    r.saturated = any(t.saturated for _, t in s.tel)
    r.fault = any(t.fault for _, t in s.tel)
    if base is not None and last is not None:
        r.board_errors = (last.errors - base.errors) % 256
        r.board_rejected = (last.rejected - base.rejected) % 256
        r.board_totals = (last.errors, last.rejected)
        r.duty_cap = last.duty_cap
    r.pc_crc_errors = s.pc_crc_errors
    return r


def main(argv=None) -> int:
    doc = __doc__ or ""
    ap = argparse.ArgumentParser(
        prog="wbrd_board_check",
        description=doc.splitlines()[0],
        epilog=doc.split("\n\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--port", required=True, help="the board's serial device (or a pyserial URL)")
    ap.add_argument(
        "--baud", type=int, default=None, help="baud rate (default: config/bridge.yaml wbrd_bridge.baud)"
    )
    ap.add_argument("--yes", action="store_true", help="switch the pumps without asking (scripts, tests)")
    ap.add_argument("--json", action="store_true", help="end with one JSON line: readings and checks")
    a = ap.parse_args(argv)
    import serial  # pyserial (python3-serial); after --help

    lim = load_limits()
    baud = a.baud or int(cfg.load_param_file(cfg.config_dir() / "bridge.yaml", "wbrd_bridge")["baud"])
    deadline = time.monotonic() + lim.params.open_timeout
    while True:  # a port that appears a moment later (an emulator just started, a USB adapter)
        try:
            ser = serial.serial_for_url(a.port, baud, timeout=0.01, write_timeout=1.0, exclusive=True)
            break
        except (serial.SerialException, OSError, ValueError) as e:
            if time.monotonic() >= deadline:
                print(f"wbrd_board_check: cannot open {a.port}: {e}", file=sys.stderr)
                return 2
            time.sleep(0.1)

    def pumps_ok() -> str:
        if a.yes:
            return ""
        if not sys.stdin.isatty():
            return "stdin is not a terminal and --yes was not given"
        return "" if _ask(PUMP_QUESTION.format(settle=lim.params.settle)) else "the operator declined"

    print(f"wbrd_board_check: {a.port} at {baud} baud", flush=True)
    session = Session(ser, lim.params.frame_period)
    try:
        r = collect(session, lim, Readings(port=a.port), pumps_ok)
    except KeyboardInterrupt:  # Ctrl-C mid-check (pumps off?): both pumps holding at once
        session.send(stop_frame((session.seq + 1) & 0xFF))
        print("wbrd_board_check: interrupted; sent the safe frame (every PWM off, both pumps holding)")
        return 130
    finally:
        ser.close()
    checks = evaluate(r, lim)
    for line in report_lines(checks):
        print(line)
    ok = all(c.ok for c in checks)
    if a.json:
        report = {
            "ok": ok,
            "checks": [{**dataclasses.asdict(c), "ok": c.ok} for c in checks],
            "readings": dataclasses.asdict(r),
        }
        print(json.dumps(report))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
