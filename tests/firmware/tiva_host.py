"""The TM4C1294 image in-process under ``wbrd_tiva_emu.chip.Chip``, with the PC's end of
its serial line: frames in, frames out stamped with chip time. For tests that need chip
time exactly (no host in the loop) or the chip's insides (registers, pins, faults)."""

from __future__ import annotations

from typing import List, Optional, Tuple

from boards import TM4C_ELF, need

from wbrd_bridge.protocol import Boot, FrameDecoder, Telemetry
from wbrd_tiva_emu.chip import Chip

ESTOP = ("L", 2)  # the e-stop loop input (firmware/README.md, wiring)


class TivaHost:
    def __init__(self, trace: bool = False, **chip_kw):
        need(TM4C_ELF.exists(), f"{TM4C_ELF} not built")
        self.chip = Chip(TM4C_ELF, trace=trace, **chip_kw)
        port, pin = ESTOP
        self.chip.gpio[port].external[pin] = 0  # the loop closed: run
        self.dec = FrameDecoder()
        self.frames: List[Tuple[float, object]] = []
        self.chip.uart0.sink = self._rx

    def _rx(self, data: bytes) -> None:
        self.frames += [(self.chip.now, f) for f in self.dec.feed(data)]

    def telemetry(self) -> List[Tuple[float, Telemetry]]:
        return [(t, f) for t, f in self.frames if isinstance(f, Telemetry)]

    def boots(self) -> List[Tuple[float, Boot]]:
        return [(t, f) for t, f in self.frames if isinstance(f, Boot)]

    def send(self, frame: bytes, run_s: float = 0.01) -> Optional[Telemetry]:
        """Put a frame on the line, run ``run_s`` of chip time; the last telemetry since."""
        n = len(self.frames)
        self.chip.uart0.feed(frame)
        self.chip.run(run_s)
        got = [f for _, f in self.frames[n:] if isinstance(f, Telemetry)]
        return got[-1] if got else None

    def run_until_frame(self, kind: type, limit_s: float) -> Optional[Tuple[float, object]]:
        """Run until a new frame of ``kind`` arrives (within ``limit_s`` of chip time)."""
        n = len(self.frames)

        def got() -> bool:
            return any(isinstance(f, kind) for _, f in self.frames[n:])

        self.chip.run(limit_s, until=got)
        return next(((t, f) for t, f in self.frames[n:] if isinstance(f, kind)), None)
