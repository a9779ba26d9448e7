"""The two faces of the board the tests talk to over a real pty: the Python board core
served by ``wbrd_board_emulator``, and the C firmware in QEMU (lm3s6965evb).

``Emulator`` / ``Qemu``: one board on a pty, for the conformance suite (test_conformance.py).
``fault_board(kind, tmp)``: a board of either kind behind the bridge's port path
``tmp/tiva``, with the faults tests/bridge/test_bridge_faults.py injects (``FaultBoard``).

A board kind for the conformance suite is a class with ``name``, ``power_on_cause`` (the
boot frame's reset cause after a power-on: protocol.RESET_*), ``board_clock`` (True when it
answers ``Link.clock_on``'s test frame with its own ms count, so timings are checked in board
time), ``image`` (the firmware ELF it runs, None for the Python core), ``fd`` (the raw pty the tests
read and write), ``estop_button(pressed)`` (True = the e-stop loop open) and ``close()``; add it to test_conformance.py's ``board`` fixture params.
"""

from __future__ import annotations

import itertools
import json
import os
import re
import select
import shutil
import signal
import socket
import subprocess
import termios
import threading
import time
import tty
from pathlib import Path
from typing import Dict, List, Optional, Tuple, Union

import pytest

from graph_util import ROOT, board_emulator, executable, ros_env, wait_for
from wbrd_bridge.protocol import (
    Boot,
    Command,
    FrameDecoder,
    Info,
    RawFrame,
    Telemetry,
    encode_command,
    make_frame,
    stop_frame,
)
from wbrd_sim.board_tap import qmp_call

FIRMWARE = ROOT / "firmware"
QEMU_ELF = FIRMWARE / "build" / "lm3s6965" / "wbrd_fw.elf"
HOST_DECODE = FIRMWARE / "build" / "host" / "wbrd_decode"
TM4C_ELF = FIRMWARE / "build" / "tm4c1294" / "wbrd_fw.elf"
QEMU_HIL_ELF = FIRMWARE / "build" / "lm3s6965-hil" / "wbrd_fw.elf"  # make -C firmware qemu HIL=1

# The QEMU image's test frame (firmware/core/frame.h, WBRD_TEST_HOOKS; absent from the TM4C1294
# image): sync, 0x7E, op, 32-bit big-endian argument, CRC.
TEST_TYPE, TEST_LEN = 0x7E, 10
TEST_FAULT, TEST_HANG, TEST_CLOCK_ON = 1, 2, 3  # PC -> board
TEST_CLOCK, TEST_HANG_MS = 0x81, 0x82  # board -> PC: board ms of the telemetry just sent; hang -> watchdog ms


def build_in_image(build: str, elf: Optional[Path]) -> bool:
    """The build identity a board's info frame reported is the one compiled into the image it
    runs (``elf``; the generated header may be newer than a stale image), NUL-terminated in
    its read-only data; the Python board core (``elf`` None) reports its own."""
    if elf is None:
        return build == "python-board-core"
    return bool(build) and build != "unknown" and build.encode() + b"\0" in elf.read_bytes()


def hook_frame(op: int, arg: int = 0) -> bytes:
    return make_frame(bytes([TEST_TYPE, op]) + arg.to_bytes(4, "big"))


def need(ok: bool, what: str) -> None:
    """Skip (fail under WBRD_REQUIRE_FIRMWARE=1, as `make -C firmware qemu-test` sets) when a
    firmware artefact is missing."""
    if ok:
        return
    msg = f"{what} (bash scripts/setup_firmware.sh && make -C firmware qemu test)"
    if os.environ.get("WBRD_REQUIRE_FIRMWARE") == "1":
        pytest.fail(msg)
    pytest.skip(msg)


class Link:
    """Frames to the board, telemetry back, with the host time of arrival. Boot frames are
    kept in ``boots`` ((host time, Boot)); the QEMU image's test frames are read too: after
    ``clock_on()`` every telemetry carries the board's own millisecond count (board time),
    and a hang report lands in ``hang_ms``."""

    def __init__(self, fd: int):
        self.fd = fd
        self.dec = FrameDecoder(extra_types={TEST_TYPE: TEST_LEN})
        self.boots: List[Tuple[float, Boot]] = []
        self.infos: List[Info] = []  # answers to info requests
        self.hang_ms: List[int] = []
        self.clock = False
        self._rx: List[list] = []  # [host time, Telemetry, board ms or None]

    def send(self, frame: bytes) -> float:
        """Write a frame; the time just before the write (never after the board got it)."""
        t = time.monotonic()
        os.write(self.fd, frame)
        return t

    def clock_on(self) -> None:
        """QEMU image only: from now on each telemetry is followed by the board's ms count."""
        self.send(hook_frame(TEST_CLOCK_ON))
        self.clock = True
        self.read(0.05)

    def _collect(self, duration: float) -> None:
        end = time.monotonic() + duration
        while True:
            left = end - time.monotonic()
            r, _, _ = select.select([self.fd], [], [], max(left, 0))
            if r:
                t = time.monotonic()
                for f in self.dec.feed(os.read(self.fd, 4096)):
                    if isinstance(f, Telemetry):
                        self._rx.append([t, f, None])
                    elif isinstance(f, Boot):
                        self.boots.append((t, f))
                    elif isinstance(f, Info):
                        self.infos.append(f)
                    elif isinstance(f, RawFrame) and len(f.body) == TEST_LEN - 4:
                        op, arg = f.body[1], int.from_bytes(f.body[2:6], "big")
                        if op == TEST_CLOCK and self._rx and self._rx[-1][2] is None:
                            self._rx[-1][2] = arg
                        elif op == TEST_HANG_MS:
                            self.hang_ms.append(arg)
            elif left <= 0:
                return

    def read(self, duration: float) -> List[Tuple[float, Telemetry]]:
        start = len(self._rx)
        self._collect(duration)
        return [(e[0], e[1]) for e in self._rx[start:]]

    def read_timed(self, duration: float) -> List[Tuple[float, Telemetry]]:
        """As ``read``, with board time (s) in place of host time: the board's ms count
        after ``clock_on()``, else the host's (the Python board's clock is the host's)."""
        start = len(self._rx)
        self._collect(duration)
        if self.clock and len(self._rx) > start and self._rx[-1][2] is None:
            self._collect(0.01)  # the clock frame of the last telemetry is on its way
        if not self.clock:
            return [(e[0], e[1]) for e in self._rx[start:]]
        return [(e[2] / 1000.0, e[1]) for e in self._rx[start:] if e[2] is not None]

    def exchange(self, frame: bytes, window: float = 0.02) -> Telemetry:
        """Send one frame; the board's state after it (the last telemetry in the window:
        the reply, or a periodic one sent after it)."""
        self.read(0)
        self.send(frame)
        got = self.read(window)
        assert got, "no telemetry from the board"
        return got[-1][1]


def watchdog_trip(
    link: Link, seq: int, probe_s: float = 0.002, limit_s: float = 0.5, board_time: bool = False
):
    """Re-arm (``stop_frame(seq)``), send one driving command (seq + 1), then probe every
    ``probe_s`` with duplicates of it (refused: they do not feed the watchdog) until the
    telemetry reports the watchdog tripped. (s from sending the command to the arrival of
    the first tripped telemetry or None, that telemetry, every telemetry before it).
    ``board_time``: s of board time (``Link.read_timed``) from the reply that shows the
    command accepted to the first tripped telemetry."""
    link.exchange(stop_frame(seq & 0xFF))
    drive = encode_command([50, 0, 0, 0, -50], (0, 0), (seq + 1) & 0xFF)
    before: List[Telemetry] = []
    t0: Optional[float] = None
    sent = link.send(drive)
    if not board_time:
        t0 = sent
    while time.monotonic() - sent < limit_s:
        link.send(drive)
        for at, t in link.read_timed(probe_s) if board_time else link.read(probe_s):
            if t.watchdog:
                return (None if t0 is None else at - t0), t, before
            if t0 is None and t.seq == (seq + 1) & 0xFF:
                t0 = at
            before.append(t)
    return None, None, before


class Emulator:
    name = "emulator"
    power_on_cause = 0x01  # protocol.RESET_POWER_ON
    board_clock = False  # its clock is the host's
    image: Optional[Path] = None  # the Python board core: no firmware image

    def __init__(self, tmp: Path):
        link = tmp / "tiva"
        self.proc = subprocess.Popen(
            [str(executable("wbrd_bridge", "wbrd_board_emulator")), "--link", str(link)],
            stdout=subprocess.DEVNULL,
            env=ros_env(0),
        )
        wait_for(link.exists, 20, what="emulator pty")
        self.fd = os.open(link, os.O_RDWR | os.O_NOCTTY)
        tty.setraw(self.fd, termios.TCSANOW)  # not TCSAFLUSH: keep the boot frame already queued
        self._button = False

    def estop_button(self, pressed: bool) -> None:
        """The board's e-stop input (SIGUSR2 toggles it)."""
        if pressed != self._button:
            self.proc.send_signal(signal.SIGUSR2)
            self._button = pressed

    def close(self):
        os.close(self.fd)
        self.proc.terminate()
        self.proc.wait(10)


class Qemu:
    """qemu-system-arm -M lm3s6965evb, started paused so no byte is lost before the pty is
    open, then resumed over QMP. The e-stop input is PF1, where QEMU wires its gamepad key
    Ctrl, read active high by the QEMU port (QEMU drives the line inverted and leaves it
    low until the key's first event): ``estop_button(True)`` sends key down + up (line
    high), ``estop_button(False)`` key down (line low), over QMP."""

    name = "qemu"
    power_on_cause = 0x80  # protocol.RESET_UNKNOWN: QEMU's lm3s6965 RESC always reads 0
    board_clock = True  # the test image reports its ms count (Link.clock_on)
    image: Optional[Path] = QEMU_ELF
    _instances = itertools.count()

    def __init__(self, tmp: Path, icount: Optional[str] = None):
        need(shutil.which("qemu-system-arm") is not None, "qemu-system-arm not installed")
        assert self.image is not None
        need(self.image.exists(), f"{self.image} not built")
        sock = tmp / f"qmp{next(self._instances)}.sock"
        self.proc = subprocess.Popen(
            [
                "qemu-system-arm",
                "-M",
                "lm3s6965evb",
                "-nographic",
                "-kernel",
                str(self.image),
                "-serial",
                "pty",
                "-monitor",
                "none",
                *(["-icount", icount] if icount else []),
                "-S",
                "-qmp",
                f"unix:{sock},server=on,wait=off",
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        try:
            self._connect(sock)
        except BaseException:
            self.proc.kill()  # no QEMU outlives a failed start
            self.proc.wait(10)
            raise

    def _connect(self, sock: Path) -> None:
        assert self.proc.stdout is not None
        line = self.proc.stdout.readline()
        m = re.search(r"char device redirected to (/dev/pts/\d+)", line)
        assert m, f"QEMU did not report its pty: {line!r}"
        self.path = m.group(1)  # the board's serial port, for a tool that opens it itself
        self.fd = os.open(m.group(1), os.O_RDWR | os.O_NOCTTY)
        tty.setraw(self.fd)
        wait_for(sock.exists, 10, what="QMP socket")
        self.qmp_sock = socket.socket(socket.AF_UNIX)
        self.qmp_sock.connect(str(sock))
        self._qmp = self.qmp_sock.makefile("rw")
        json.loads(self._qmp.readline())  # greeting
        self.qmp("qmp_capabilities")
        self.qmp("cont")

    def qmp(self, cmd: str, **arguments) -> dict:
        """One QMP command; its answer (events in between are skipped)."""
        return qmp_call(self._qmp, cmd, **arguments)

    def estop_button(self, pressed: bool) -> None:
        ctrl = {"type": "qcode", "data": "ctrl"}
        downs = (True, False) if pressed else (True,)
        self.qmp(
            "input-send-event", events=[{"type": "key", "data": {"down": d, "key": ctrl}} for d in downs]
        )

    def close(self):
        os.close(self.fd)
        self.qmp_sock.close()
        self.proc.kill()
        self.proc.wait(10)


class Tiva:
    """The TM4C1294 image itself (``TM4C_ELF``, the bytes a lab flashes) under the
    instruction-set emulator ``wbrd_tiva_emu`` (Unicorn + a TM4C1294 register model), its
    UART0 on a pty at the line's 115200 baud. Its e-stop loop (PL2, normally closed) starts
    closed; SIGUSR2 toggles it. RESC reads POR after power-on. Its chip clock follows the
    host's, at most 3 ms ahead (``wbrd_tiva_emu.serve.LEAD_S``), so (as for the Python
    board) host time bounds the board's timings from below, to 3 ms."""

    name = "tiva"
    power_on_cause = 0x01  # protocol.RESET_POWER_ON: the model's RESC.POR
    board_clock = False
    image: Optional[Path] = TM4C_ELF

    def __init__(self, tmp: Path, *args: str):
        need(TM4C_ELF.exists(), f"{TM4C_ELF} not built")
        link = self.link = tmp / "tiva"
        self.proc = subprocess.Popen(
            [
                str(executable("wbrd_tiva_emu", "wbrd_tiva_emu")),
                "--elf",
                str(TM4C_ELF),
                "--link",
                str(link),
                "--unpaced-line",
                *args,
            ],
            stdout=subprocess.DEVNULL,
        )
        try:
            wait_for(link.exists, 30, what="wbrd_tiva_emu pty")
        except BaseException:
            self.proc.kill()
            self.proc.wait(10)
            raise
        self.fd = os.open(link, os.O_RDWR | os.O_NOCTTY)
        tty.setraw(self.fd, termios.TCSANOW)  # keep the boot frame already queued
        self._open = False

    def estop_button(self, pressed: bool) -> None:
        """Open (True) or close the e-stop loop (SIGUSR2 toggles it)."""
        if pressed != self._open:
            self.proc.send_signal(signal.SIGUSR2)
            self._open = pressed

    def close(self):
        os.close(self.fd)
        self.proc.terminate()
        self.proc.wait(10)


# ------------------------------------------------------------------ boards under faults
Applied = List[Dict[str, object]]


class PythonFaultBoard:
    """``wbrd_board_emulator`` on the pty link ``tmp/tiva``; ``applied`` is its JSON log
    (one line per accepted frame with what the board drives after it, refused frames as
    ``{"event": "rejected", "count": n}``, watchdog trips as ``{"event": "watchdog"}``).
    Faults: SIGUSR1 toggles its one-way corruption of the PC's bytes, SIGSTOP/SIGCONT stall
    and resume the process (the board's time runs on), SIGUSR2 toggles its e-stop button;
    a restart is kill -9 and a fresh emulator whose pty the link then names (the bridge's
    port goes away and comes back, as a USB serial adapter's would)."""

    kind = "python"

    def __init__(self, tmp: Path):
        self.tmp = tmp
        self._start()

    def _start(self) -> None:
        self.proc, self.link, self.applied = board_emulator(self.tmp)
        self._corrupt = self._button = False

    def _toggle(self, sig: int) -> None:
        self.proc.send_signal(sig)

    def corrupt(self, on: bool) -> None:
        if on != self._corrupt:
            self._toggle(signal.SIGUSR1)
            self._corrupt = on

    def estop_button(self, pressed: bool) -> None:
        if pressed != self._button:
            self._toggle(signal.SIGUSR2)
            self._button = pressed

    def stall(self) -> None:
        self._toggle(signal.SIGSTOP)

    def resume(self) -> None:
        self._toggle(signal.SIGCONT)

    def restart(self) -> None:
        self.proc.kill()
        self.proc.wait(10)
        self._start()

    def close(self) -> None:
        self.proc.terminate()
        self.proc.wait(10)


def corrupt_chunk(data: bytes) -> bytes:
    """The one-way fault of ``wbrd_bridge.pty_board.PtyBoard.corrupt_rx``: a bit flipped in
    the first and the last byte of every chunk (every frame in it fails its CRC)."""
    if len(data) > 1:
        return bytes([data[0] ^ 0x10]) + data[1:-1] + bytes([data[-1] ^ 0x01])
    return bytes([data[0] ^ 0x10]) if data else data


class Relay:
    """The bridge's port for a board that is not ours to break: a pty pair whose slave the
    link ``link`` names, and a thread copying bytes between its master and the board's pty
    (``attach``). It can corrupt the PC -> board bytes (``corrupt``), and stall the board's
    serial line (``stalled``: the PC's bytes are held and delivered, in order, on resume,
    as a stalled board finds them in its input; what the board sends meanwhile is dropped).

    ``applied`` is the board's log in the emulator's format, read off the board's own
    telemetry (every CRC-valid command gets a reply): a frame was accepted when the reported
    seq changes or the watchdog clears (the re-arm frame; ``enable`` is that of the last
    frame delivered with that seq), refused when the ``rejected`` count rises, and the
    watchdog tripped when its flag sets."""

    def __init__(self, link: Path):
        self.link = link
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)  # bytes pass untouched; the slave stays open: no EIO on the master
        os.set_blocking(self.master, False)
        if link.is_symlink() or link.exists():
            link.unlink()
        link.symlink_to(os.ttyname(self.slave))
        self.lock = threading.Lock()
        self.board_fd: Optional[int] = None
        self.corrupt = False
        self.stalled = False
        self.held = bytearray()
        self.applied: Applied = []
        self.t0 = time.monotonic()
        self._running = True
        self._thread = threading.Thread(target=self._loop, name="relay", daemon=True)
        self._thread.start()

    def attach(self, fd: int) -> None:
        """A (re)started board: fresh decoders, a fresh log, the board at power-on."""
        with self.lock:
            self.board_fd = fd
            self._cmds, self._tele = FrameDecoder(), FrameDecoder()
            self._delivered: Dict[int, Command] = {}
            self._prev = (0, True, 0)  # seq, watchdog, rejected at power-on
            self.applied = []

    def detach(self) -> None:
        with self.lock:
            self.board_fd = None

    def _loop(self) -> None:
        while self._running:
            fds = [self.master] + ([self.board_fd] if self.board_fd is not None else [])
            try:
                r, _, _ = select.select(fds, [], [], 0.01)
            except (OSError, ValueError):  # the board's fd closed under us (restart)
                continue
            with self.lock:
                if self.master in r:
                    try:
                        data = os.read(self.master, 4096)
                    except OSError:
                        data = b""
                    self._to_board(corrupt_chunk(data) if self.corrupt else data)
                fd = self.board_fd
                if fd is not None and fd in r:
                    try:
                        data = os.read(fd, 4096)
                    except OSError:
                        data = b""
                    self._from_board(data)
                if not self.stalled and self.held:
                    held, self.held = bytes(self.held), bytearray()
                    self._to_board(held)

    def _to_board(self, data: bytes) -> None:
        if not data:
            return
        if self.stalled:
            self.held += data
            return
        if self.board_fd is None:
            return  # no board (restarting): the bytes are lost, as on an unplugged line
        try:
            os.write(self.board_fd, data)
        except OSError:
            return
        for f in self._cmds.feed(data):
            if isinstance(f, Command):
                self._delivered[f.seq] = f

    def _from_board(self, data: bytes) -> None:
        for t in self._tele.feed(data):
            if isinstance(t, Telemetry):
                self._log(t)
        if data and not self.stalled:
            try:
                os.write(self.master, data)
            except OSError:  # the pty buffer is full (nobody reads the port): drop
                pass

    def _log(self, t: Telemetry) -> None:
        seq, watchdog, rejected = self._prev
        now = round(time.monotonic() - self.t0, 4)
        if (t.rejected - rejected) % 256:
            self.applied.append({"t": now, "event": "rejected", "count": (t.rejected - rejected) % 256})
        if t.seq != seq or (watchdog and not t.watchdog):
            cmd = self._delivered.get(t.seq)
            self.applied.append(
                {
                    "t": now,
                    "seq": t.seq,
                    "duty": list(t.duty),
                    "pumps": list(t.pumps),
                    "enable": None if cmd is None else cmd.enable,
                }
            )
        if t.watchdog and not watchdog:
            self.applied.append({"t": now, "event": "watchdog", "duty": list(t.duty), "pumps": list(t.pumps)})
        self._prev = (t.seq, t.watchdog, t.rejected)

    def close(self) -> None:
        self._running = False
        self._thread.join(2.0)
        if self.link.is_symlink():
            self.link.unlink()
        for fd in (self.master, self.slave):
            os.close(fd)


class QemuFaultBoard:
    """The firmware in QEMU behind a ``Relay`` on the link ``tmp/tiva``. Faults: the relay
    corrupts the PC's bytes, or stalls the board's serial line (the firmware runs on and its
    time with it, as the emulator's does under SIGSTOP; a SIGSTOP of QEMU would freeze the
    guest's clock too, which no real board does); the button is QEMU's gamepad key on
    PF1 (QMP); a restart is kill -9 and a fresh QEMU behind the same relay (the bridge's port
    stays open, as the LaunchPad's debug-USB serial port does across an MCU reset)."""

    kind = "qemu"

    def __init__(self, tmp: Path):
        self.tmp = tmp
        self.link = tmp / "tiva"
        self.qemu = Qemu(tmp)  # before the relay: skips (or fails) when QEMU is missing
        self.relay = Relay(self.link)
        self.relay.attach(self.qemu.fd)

    @property
    def applied(self) -> Applied:
        return self.relay.applied

    def corrupt(self, on: bool) -> None:
        self.relay.corrupt = on

    def estop_button(self, pressed: bool) -> None:
        self.qemu.estop_button(pressed)

    def stall(self) -> None:
        self.relay.stalled = True

    def resume(self) -> None:
        self.relay.stalled = False

    def restart(self) -> None:
        self.relay.detach()
        self.qemu.close()
        self.qemu = Qemu(self.tmp)
        self.relay.attach(self.qemu.fd)

    def close(self) -> None:
        self.relay.detach()
        self.qemu.close()
        self.relay.close()


FaultBoard = Union[PythonFaultBoard, QemuFaultBoard]
KINDS = ["python", "qemu"]


def fault_board(kind: str, tmp: Path) -> FaultBoard:
    return {"python": PythonFaultBoard, "qemu": QemuFaultBoard}[kind](tmp)
