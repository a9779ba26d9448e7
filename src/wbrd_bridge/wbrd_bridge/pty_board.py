"""A board core (``wbrd_bridge.board.Board``) served on a pseudo-terminal: the one serial
face of the emulator (``wbrd_board_emulator``) and of the twin's board in HIL mode
(``wbrd_sim.twin_board``). No rclpy.

``PtyBoard.poll(timeout)`` is one turn of the board's main loop, as the firmware runs it:
read what the PC sent, feed it to the board core (replies go straight back), advance the
core (watchdog, vacuum from ``vacuum_kpa`` if set, else the core's model), send the
unsolicited telemetry at ``telemetry_rate`` (the first at once, after the boot frame: the
power-on report, watchdog tripped, as the firmware sends it, so a PC sees a board reset). ``start()`` runs the loop in a thread. Every
accepted frame is appended to ``applied`` (with what the board drives after it and the
time it was applied), under ``cond`` (a threading.Condition: wait on it for new frames).

Fault injection for tests and drills: ``corrupt_rx = True`` flips a bit in every chunk the
board receives (a one-way link fault: the PC's frames all fail the CRC, the telemetry
still gets through).
"""

from __future__ import annotations

import math
import os
import select
import threading
import time
import tty
from dataclasses import dataclass
from typing import Callable, List, Optional, Sequence, Tuple

from .board import Board


@dataclass(frozen=True)
class AppliedFrame:
    index: int  # 0, 1, 2 ... in order of acceptance
    seq: int
    enable: bool
    duty: Tuple[int, ...]  # driven after the frame (0 under watchdog / e-stop / fault)
    pumps: Tuple[int, int]
    t: float  # board time (s since the board started) of its acceptance
    wall: float  # time.time() of its acceptance (for latency figures)


class PtyBoard:
    def __init__(
        self,
        board: Board,
        link: Optional[str] = None,
        telemetry_rate: float = 10.0,
        on_event: Optional[Callable[[dict], None]] = None,
    ):
        if telemetry_rate <= 0:
            raise ValueError("telemetry_rate must be > 0")
        self.board = board
        self.telemetry_period = 1.0 / telemetry_rate
        self.on_event = on_event
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)  # bytes pass untouched (no CR/LF translation, no echo)
        self.path = os.ttyname(self.slave)
        self.link = link
        if link:
            if os.path.islink(link) or os.path.exists(link):
                os.unlink(link)
            os.symlink(self.path, link)
        self.cond = threading.Condition()
        self.applied: List[AppliedFrame] = []
        self.vacuum_kpa: Optional[Sequence[float]] = None
        self.corrupt_rx = False
        self.t0 = time.monotonic()
        self._last_tx = -math.inf  # the power-on telemetry goes out at the first poll
        self._was_tripped = True
        self._running = False
        self._thread: Optional[threading.Thread] = None

    def now(self) -> float:
        return time.monotonic() - self.t0

    def _event(self, **ev) -> None:
        if self.on_event is not None:
            self.on_event(ev)

    def poll(self, timeout: float = 0.002) -> None:
        r, _, _ = select.select([self.master], [], [], timeout)
        with self.cond:
            now = self.now()
            b = self.board
            if r:
                try:
                    data = os.read(self.master, 4096)
                except OSError:
                    data = b""
                if self.corrupt_rx and data:
                    data = (
                        bytes([data[0] ^ 0x10]) + data[1:-1] + bytes([data[-1] ^ 0x01])
                        if len(data) > 1
                        else bytes([data[0] ^ 0x10])
                    )
                n_before, rejected_before = len(b.applied), b.state.rejected
                for reply in b.receive(data, now):
                    self._write(reply)
                    self._last_tx = now
                new = list(zip(b.applied[n_before:], b.outputs[n_before:]))
                for cmd, (duty, pumps) in new:
                    f = AppliedFrame(
                        len(self.applied), cmd.seq, cmd.enable, tuple(duty), tuple(pumps), now, time.time()
                    )
                    self.applied.append(f)
                    self._was_tripped = False
                    self._event(
                        t=round(now, 4), seq=cmd.seq, duty=list(duty), pumps=list(pumps), enable=cmd.enable
                    )
                if b.state.rejected != rejected_before:
                    self._event(t=round(now, 4), event="rejected", count=b.state.rejected - rejected_before)
                if new:
                    self.cond.notify_all()
            b.tick(now, vacuum_kpa=self.vacuum_kpa)
            if b.state.watchdog and not self._was_tripped:
                self._event(
                    t=round(now, 4), event="watchdog", duty=list(b.state.duty), pumps=list(b.state.pumps)
                )
                self._was_tripped = True
            if now - self._last_tx >= self.telemetry_period:
                if self._last_tx == -math.inf:
                    self._write(b.boot_frame())  # power-on: the reset cause first
                self._write(b.telemetry(now))
                self._last_tx = now

    def _write(self, frame: bytes) -> None:
        try:
            os.write(self.master, frame)
        except OSError:  # nobody has the port open and the pty buffer is full: drop
            pass

    def outputs(self) -> Tuple[Tuple[int, ...], Tuple[int, int]]:
        """What the board drives now (duty, pumps)."""
        with self.cond:
            rear, front = self.board.state.pumps
            return tuple(self.board.state.duty), (int(rear), int(front))

    # ------------------------------------------------------------ thread
    def start(self) -> PtyBoard:
        self._running = True
        self._thread = threading.Thread(target=self._loop, name="pty_board", daemon=True)
        self._thread.start()
        return self

    def _loop(self) -> None:
        while self._running:
            self.poll(0.002)

    def close(self) -> None:
        self._running = False
        if self._thread is not None:
            self._thread.join(2.0)
        if self.link and os.path.islink(self.link) and os.readlink(self.link) == self.path:
            os.unlink(self.link)
        for fd in (self.master, self.slave):
            try:
                os.close(fd)
            except OSError:
                pass
