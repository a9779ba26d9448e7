"""The firmware board in the walking loop (graph mode ``hil`` with ``hil.board`` set). No rclpy.

**Which board.** ``open_board(spec)``: ``qemu`` (the firmware's lm3s6965evb image in
``qemu-system-arm``, its UART0 on a pty), ``tm4c-emu`` (the unmodified TM4C1294 image, the
bytes a lab flashes, under ``wbrd_tiva_emu``) or a serial device (a LaunchPad's debug-USB
port, e.g. ``/dev/ttyACM0``, 115200 8N1 raw). The images default to
``firmware/build/{lm3s6965,tm4c1294}/wbrd_fw.elf`` of the checkout (``make -C firmware qemu
tm4c1294``); ``hil.firmware`` names another.

**How the twin sees what the board applied: a transparent serial tap.** The twin serves a
pty at ``hil.link`` (the bridge's port) and copies bytes both ways, unchanged and in order,
between it and the board's port; on the way it decodes both directions with
``protocol.FrameDecoder``: the PC's command frames (to know which ``seq`` carried
``enable = 1``) and the board's telemetry (what it drives: signed duties, pumps, with the
``seq`` of the last command it applied). The alternative, the twin subscribing to
``board/state``, would put the bridge's publishing (its timer, DDS) between the board's
report and the plant, and lock-step timing would be the bridge's; the tap sees the board's
report the moment the bytes arrive, and the bridge sees exactly the bytes it would see on
the board's own port (the tap adds one pty hop each way: tens of microseconds).

The board answers every CRC-valid command with a telemetry frame. A frame counts as
*applied* (``AppliedFrame``) when the board's telemetry reports a new ``seq`` (or its
watchdog cleared: the re-arm frame); duties and pumps are the telemetry's, never the
command's. A refused command (sequence, stale, reserved bits, e-stop latched) changes no
``seq`` and raises ``rejected``: it is not applied, and the plant keeps what the board
drives. ``wait_answer`` / ``mark`` / ``outputs`` have the meaning of ``TwinBoard``'s, so
the twin's lock-step is the same: after publishing measurement k it waits (``command_timeout``,
wall clock) for the first board-applied frame with ``enable = 1`` after the mark.

A board that resets mid-walk sends its boot frame (counted in ``boots``; its telemetry then
reports the watchdog tripped, duty 0, pumps holding: what the plant gets); one that stops
talking (a fault, a hang) leaves ``outputs`` at its last report until its telemetry resumes
(the board's own safe state is the board's business: the bridge reports the silence).
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import select
import shutil
import socket
import subprocess
import sys
import tempfile
import termios
import threading
import time
import tty
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Callable, Dict, List, Optional, Sequence, Tuple

from wbrd_bridge.protocol import Boot, Command, FrameDecoder, Info, Telemetry, encode_hil_sensor, info_request
from wbrd_bridge.pty_board import AppliedFrame
from wbrd_common.param_files import config_dir

BOARDS = ("qemu", "tm4c-emu")  # or a serial device path
_TARGET = {"qemu": "lm3s6965", "tm4c-emu": "tm4c1294"}
OPEN_TIMEOUT_S = 30.0  # a board process reports its pty within this


def default_image(kind: str) -> Path:
    """``firmware/build/<target>/wbrd_fw.elf`` of the checkout that holds config/."""
    return config_dir().parent / "firmware" / "build" / _TARGET[kind] / "wbrd_fw.elf"


def _open_raw(path: str, baud: bool = False) -> int:
    fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
    tty.setraw(fd, termios.TCSANOW)  # keep the boot frame already queued
    if baud:
        attrs = termios.tcgetattr(fd)
        attrs[4] = attrs[5] = termios.B115200
        termios.tcsetattr(fd, termios.TCSANOW, attrs)
    os.set_blocking(fd, False)
    return fd


def qmp_call(chan: IO[str], cmd: str, **arguments) -> dict:
    """One QMP command on a QEMU monitor socket's text file; its answer (events between are
    skipped; an error answer raises RuntimeError)."""
    chan.write(json.dumps({"execute": cmd, "arguments": arguments}) + "\n")
    chan.flush()
    while True:
        answer = json.loads(chan.readline())
        if "error" in answer:
            raise RuntimeError(f"QMP {cmd}: {answer['error']}")
        if "return" in answer:
            return answer["return"]


class FirmwareBoard:
    """A firmware board's serial port (``fd``), and the process running it, if any."""

    def __init__(self, spec: str, image: str = "", workdir: Optional[str] = None):
        self.spec = spec
        self.proc: Optional[subprocess.Popen] = None
        self._qmp: Optional[socket.socket] = None
        self._own_dir = workdir is None  # a temporary directory of ours (QMP socket, pty link)
        self._dir = Path(workdir or tempfile.mkdtemp(prefix="wbrd_board."))
        if spec in BOARDS:
            self.image = Path(image) if image else default_image(spec)
            if not self.image.is_file():
                raise FileNotFoundError(f"{self.image} not built (make -C firmware qemu tm4c1294)")
            self.path = self._start_qemu() if spec == "qemu" else self._start_tiva()
            self.fd = _open_raw(self.path)
        else:
            self.image = None
            if not os.path.exists(spec):
                raise FileNotFoundError(f"serial port {spec} does not exist")
            self.path = spec
            self.fd = _open_raw(spec, baud=True)

    def describe(self) -> str:
        what = {"qemu": "QEMU lm3s6965evb", "tm4c-emu": "wbrd_tiva_emu (TM4C1294 image)"}
        return f"{what.get(self.spec, 'serial device')} on {self.path}" + (
            f", image {self.image}" if self.image else ""
        )

    def _start_qemu(self) -> str:
        if shutil.which("qemu-system-arm") is None:
            raise FileNotFoundError("qemu-system-arm not installed (bash scripts/setup_firmware.sh)")
        sock = self._dir / "qmp.sock"
        self.proc = subprocess.Popen(
            ["qemu-system-arm", "-M", "lm3s6965evb", "-nographic", "-kernel", str(self.image)]
            + ["-serial", "pty", "-monitor", "none", "-S", "-qmp", f"unix:{sock},server=on,wait=off"],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        assert self.proc.stdout is not None
        m = re.search(r"char device redirected to (/dev/pts/\d+)", self.proc.stdout.readline())
        if not m:
            self.close()
            raise RuntimeError("QEMU did not report its pty")
        deadline = time.monotonic() + OPEN_TIMEOUT_S
        while not sock.exists() and time.monotonic() < deadline:
            select.select([], [], [], 0.01)
        self._qmp = socket.socket(socket.AF_UNIX)
        self._qmp.connect(str(sock))
        self._qmp_file = self._qmp.makefile("rw")
        json.loads(self._qmp_file.readline())  # greeting
        self.qmp("qmp_capabilities")
        self._pending_cont = True  # resumed once the tap reads its port (no boot byte lost)
        return m.group(1)

    def _start_tiva(self) -> str:
        link = self._dir / "tiva"
        # where `ros2 run wbrd_tiva_emu wbrd_tiva_emu` finds it: <prefix>/lib/<pkg>/<exe>
        exe = Path(os.environ.get("WBRD_PREFIX") or sys.prefix) / "lib" / "wbrd_tiva_emu" / "wbrd_tiva_emu"
        cmd = [str(exe) if exe.is_file() else shutil.which("wbrd_tiva_emu") or "wbrd_tiva_emu"]
        self.proc = subprocess.Popen(
            cmd + ["--elf", str(self.image), "--link", str(link)], stdout=subprocess.DEVNULL
        )
        deadline = time.monotonic() + OPEN_TIMEOUT_S
        while not link.exists():
            if time.monotonic() > deadline or self.proc.poll() is not None:
                self.close()
                raise RuntimeError("wbrd_tiva_emu did not create its pty")
            select.select([], [], [], 0.02)
        return str(link)

    def resume(self) -> None:
        """Start a QEMU board created paused (after its port is open: no boot byte lost)."""
        if getattr(self, "_pending_cont", False):
            self.qmp("cont")
            self._pending_cont = False

    def qmp(self, cmd: str, **arguments) -> dict:
        """QEMU only: one QMP command (e.g. ``system_reset``), its answer."""
        if self._qmp is None:
            raise RuntimeError(f"{self.spec}: no QMP (QEMU boards only)")
        return qmp_call(self._qmp_file, cmd, **arguments)

    def close(self) -> None:
        if getattr(self, "fd", None) is not None:
            try:
                os.close(self.fd)
            except OSError:
                pass
            self.fd = None
        if self._qmp is not None:
            self._qmp.close()
            self._qmp = None
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        if self._own_dir:
            shutil.rmtree(self._dir, ignore_errors=True)


@dataclass(frozen=True)
class BoardReport:
    """One telemetry frame of the board, with the host time it arrived."""

    wall: float  # time.time()
    telemetry: Telemetry


class BoardTap:
    """A pty at ``link`` for the bridge, bytes copied both ways to ``board``'s port, both
    directions decoded (see the module docstring). A thread serves it."""

    def __init__(
        self, link: str, board: FirmwareBoard, on_report: Optional[Callable[[Telemetry], None]] = None
    ):
        self.board = board
        self.on_report = on_report
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)  # the slave stays open: no EIO on the master while the bridge reopens
        os.set_blocking(self.master, False)
        self.path = os.ttyname(self.slave)
        self.link = link
        if os.path.islink(link) or os.path.exists(link):
            os.unlink(link)
        self.cond = threading.Condition()
        self.applied: List[AppliedFrame] = []
        self.reports: List[BoardReport] = []
        self.boots: List[Tuple[float, Boot]] = []
        self.infos: List[Info] = []  # the board's answers to info requests (what it runs)
        self.bytes_pc = self.bytes_board = 0
        self._cmds, self._tele = FrameDecoder(), FrameDecoder()
        self._delivered: Dict[int, Command] = {}
        self._prev = (0, True)  # seq, watchdog at power-on
        self._last: Optional[Telemetry] = None
        self._vacuum: Optional[Tuple[float, float]] = None  # to send to a HIL build
        self.hil_frames = 0
        self.t0 = time.monotonic()
        self._running = True
        self._thread = threading.Thread(target=self._loop, name="board_tap", daemon=True)
        self._thread.start()
        board.resume()
        # The bridge's port appears once the board answers: QEMU reads its pty only after its
        # chardev has polled the pty connected (about 1 s after start, measured: the first
        # re-arm frame was applied 0.98 s after it was sent), and frames the bridge sent before
        # were lost (5 re-arm frames, a "sequence stuck" link fault). The probe is the info
        # request, which changes nothing on the board, sent once the board has talked (its UART
        # is up: bytes sent to a booting chip are corrupt frames on its counter).
        deadline = time.monotonic() + OPEN_TIMEOUT_S
        with self.cond:
            while not self.infos:
                if time.monotonic() > deadline:
                    self.close()
                    raise RuntimeError(
                        f"board {board.spec}: no answer to an info request in {OPEN_TIMEOUT_S} s"
                    )
                if self.reports or self.boots:
                    self._write(board.fd, info_request())
                self.cond.wait(0.1)
        os.symlink(self.path, link)

    # ------------------------------------------------------------ the copy loop
    def _loop(self) -> None:
        while self._running:
            fd = self.board.fd
            if fd is None:
                return
            try:
                r, _, _ = select.select([self.master, fd], [], [], 0.02)
            except (OSError, ValueError):
                return
            if self.master in r:
                data = self._read(self.master)
                if data:
                    self._write(fd, data)
                    with self.cond:
                        self.bytes_pc += len(data)
                        for f in self._cmds.feed(data):
                            if isinstance(f, Command):
                                self._delivered[f.seq] = f
            if fd in r:
                data = self._read(fd)
                if data:
                    self._write(self.master, data)  # to the bridge first: the tap adds no wait
                    self._from_board(data)
            self._send_sensor(fd)

    def _send_sensor(self, fd: int) -> None:
        """The pending vacuum to a HIL build, only at a frame boundary of the PC's stream
        (no partial command in the decoder), so no frame of the bridge is split."""
        with self.cond:
            vac, t = self._vacuum, self._last
            if vac is None or t is None or not t.hil or self._cmds.pending():
                return
            self._vacuum = None
            self.hil_frames += 1
        self._write(fd, encode_hil_sensor(vac))

    @staticmethod
    def _read(fd: int) -> bytes:
        try:
            return os.read(fd, 4096)
        except (BlockingIOError, InterruptedError):
            return b""
        except OSError:
            return b""

    @staticmethod
    def _write(fd: int, data: bytes) -> None:
        for _ in range(50):  # a full buffer drains in 0.5 s, else nobody reads: dropped
            try:
                data = data[os.write(fd, data) :]
            except BlockingIOError:
                select.select([], [fd], [], 0.01)
                continue
            except OSError:
                return
            if not data:
                return

    def _from_board(self, data: bytes) -> None:
        wall = time.time()
        with self.cond:
            self.bytes_board += len(data)
            for f in self._tele.feed(data):
                if isinstance(f, Boot):
                    self.boots.append((wall, f))
                    self._prev = (0, True)  # a reset board: power-on state, seq 0
                elif isinstance(f, Telemetry):
                    self._report(wall, f)
                elif isinstance(f, Info):
                    self.infos.append(f)
            self.cond.notify_all()
        if self.on_report is not None and self._last is not None:
            self.on_report(self._last)

    def _report(self, wall: float, t: Telemetry) -> None:
        seq, watchdog = self._prev
        self.reports.append(BoardReport(wall, t))
        if t.seq != seq or (watchdog and not t.watchdog):
            cmd = self._delivered.get(t.seq)
            self.applied.append(
                AppliedFrame(
                    len(self.applied),
                    t.seq,
                    bool(cmd is not None and cmd.enable),
                    tuple(t.duty),
                    (int(t.pumps[0]), int(t.pumps[1])),
                    time.monotonic() - self.t0,
                    wall,
                )
            )
        self._prev = (t.seq, t.watchdog)
        self._last = t

    # ------------------------------------------------------------ the twin's side (TwinBoard's)
    def set_vacuum(self, kpa: Sequence[float]) -> None:
        """The plant's cup vacuum, kPa: sent to a HIL build (its telemetry's bit 7) in a HIL
        sensor frame, between two of the PC's frames; a normal build reads its own input
        (the QEMU port's model, the emulated TM4C's cups) and is sent nothing (it would
        refuse the frame and count it)."""
        with self.cond:
            self._vacuum = (float(kpa[0]), float(kpa[1]))

    def mark(self) -> int:
        with self.cond:
            return len(self.applied)

    def wait_answer(
        self, mark: int, timeout: float, idle: Optional[Callable[[], None]] = None
    ) -> Optional[AppliedFrame]:
        """The first board-applied ``enable = 1`` frame after ``mark``, within ``timeout`` s."""
        deadline = time.monotonic() + timeout
        seen = mark
        while True:
            with self.cond:
                for f in self.applied[seen:]:
                    if f.enable:
                        return f
                seen = len(self.applied)
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                self.cond.wait(min(left, 0.02))
            if idle is not None:
                idle()

    def outputs(self) -> Tuple[Tuple[int, ...], Tuple[int, int]]:
        """What the board reported it drives in its last telemetry (before any: nothing
        driven, pumps holding, the firmware's power-on state)."""
        with self.cond:
            t = self._last
            if t is None:
                return (0,) * 5, (1, 1)
            return tuple(t.duty), (int(t.pumps[0]), int(t.pumps[1]))

    def status(self) -> dict:
        with self.cond:
            t = self._last
            return {
                "board": self.board.spec,
                "frames_accepted": len(self.applied),
                "board_reports": len(self.reports),
                "board_boots": len(self.boots),
                "hil_sensor_frames": self.hil_frames,
                "rejected": -1 if t is None else t.rejected,
                "frame_errors": -1 if t is None else t.errors,
                "watchdog": None if t is None else t.watchdog,
                "estop": None if t is None else t.estop,
            }

    def close(self) -> None:
        self._running = False
        self._thread.join(2.0)
        if os.path.islink(self.link) and os.readlink(self.link) == self.path:
            os.unlink(self.link)
        with contextlib.suppress(OSError):
            os.close(self.master)
        with contextlib.suppress(OSError):
            os.close(self.slave)
        self.board.close()
