"""Emulator of the TIVA TM4C1294 board's firmware behaviour (pure, no I/O).

What the PC can rely on from the board: it applies each valid command frame (PWM duty and
direction per joint, pumps), answers with telemetry, and trips a watchdog when no valid
command arrived for ``watchdog_s``: every PWM off, both pumps holding (the safe state), until
the next valid command. Vacuum builds ``vacuum_delay_s`` after a pump switches on.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import List, Optional, Tuple

from .protocol import Command, FrameDecoder, Telemetry, encode_telemetry


@dataclass
class BoardState:
    duty: Tuple[int, ...] = (0, 0, 0, 0, 0)   # signed duty actually driven
    pumps: Tuple[int, int] = (1, 1)           # power-on: both holding
    enabled: bool = False
    watchdog: bool = True
    seq: int = 0
    pump_on_since: List[Optional[float]] = field(default_factory=lambda: [0.0, 0.0])


class Board:
    def __init__(self, watchdog_s: float = 0.25, vacuum_delay_s: float = 0.2, vacuum_kpa: int = 60):
        self.watchdog_s = watchdog_s
        self.vacuum_delay_s = vacuum_delay_s
        self.vacuum_kpa = vacuum_kpa
        self.decoder = FrameDecoder()
        self.state = BoardState()
        self._last_valid: Optional[float] = None
        self._errors_seen = 0
        self.applied: List[Command] = []

    def receive(self, data: bytes, now: float) -> List[bytes]:
        """Bytes from the PC at time ``now`` -> telemetry frames to send back."""
        replies = []
        for frame in self.decoder.feed(data):
            if not isinstance(frame, Command):
                continue
            self._apply(frame, now)
            replies.append(self.telemetry(now))
        return replies

    def _apply(self, cmd: Command, now: float) -> None:
        s = self.state
        s.seq = cmd.seq
        s.enabled = cmd.enable
        s.duty = cmd.duty if cmd.enable else (0,) * 5
        for i, on in enumerate(cmd.pumps):
            if on and not s.pumps[i]:
                s.pump_on_since[i] = now
            if not on:
                s.pump_on_since[i] = None
        s.pumps = cmd.pumps
        s.watchdog = False
        self._last_valid = now
        self.applied.append(cmd)

    def tick(self, now: float) -> None:
        """Watchdog: no valid command for watchdog_s -> PWM off, pumps holding."""
        if self._last_valid is None or now - self._last_valid > self.watchdog_s:
            s = self.state
            if not s.watchdog:
                s.watchdog = True
            s.duty, s.enabled = (0,) * 5, False
            for i in range(2):
                if not s.pumps[i]:
                    s.pump_on_since[i] = now
            s.pumps = (1, 1)

    def vacuum(self, now: float) -> Tuple[bool, bool]:
        return tuple(bool(self.state.pumps[i]) and self.state.pump_on_since[i] is not None
                     and now - self.state.pump_on_since[i] >= self.vacuum_delay_s for i in range(2))

    def telemetry(self, now: float) -> bytes:
        rear, front = self.vacuum(now)
        errs = self.decoder.crc_errors
        t = Telemetry(self.state.seq, rear, front, self.state.watchdog, errs != self._errors_seen,
                      self.vacuum_kpa if rear else 0, self.vacuum_kpa if front else 0, errs)
        self._errors_seen = errs
        return encode_telemetry(t)
