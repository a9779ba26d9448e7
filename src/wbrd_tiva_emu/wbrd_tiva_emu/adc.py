"""ADC0 (datasheet chapter 15; offsets as in TivaWare ``inc/hw_adc.h``), base 0x40038000,
gated by RCGCADC bit 0.

Modelled: sample sequencers 0-3 (SSMUXn, SSCTLn, SSFIFOn, SSFSTATn at 0x40 + 0x20 n),
ACTSS, RIS, IM, ISC, EMUX (processor trigger only), PSSI, CC. A PSSI start of an active
sequencer converts its steps (AIN from SSMUXn, 4 bits per step, up to the step with END)
at once into the sequencer's FIFO (8 / 4 / 4 / 1 deep, overflow dropped) and sets RIS
for a step with IE. A channel reads ``inputs[ain]`` (12-bit counts, set by the harness:
the vacuum sensors) when its pin is analog (AMSEL set, DEN clear: AIN0 = PE3,
AIN1 = PE2, AIN2 = PE1, AIN3 = PE0), else 0, and the access is recorded in ``pin_faults``.

Not modelled: conversion time (results are there at the next instruction), the hardware
averager, comparators, the temperature sensor, differential mode, other triggers, DMA."""

from __future__ import annotations

from collections import deque
from typing import Deque, Dict, List, Tuple

from .peripheral import Peripheral

ACTSS, RIS, IM, ISC, OSTAT, EMUX, USTAT, SSPRI, SPC, PSSI, SAC, CTL, CC = (
    0x000, 0x004, 0x008, 0x00C, 0x010, 0x014, 0x018, 0x020, 0x024, 0x028, 0x030, 0x038, 0xFC8,
)  # fmt: skip
SS_MUX, SS_CTL, SS_FIFO, SS_FSTAT = 0x00, 0x04, 0x08, 0x0C
DEPTH = [8, 4, 4, 1]
AIN_PINS = {0: ("E", 3), 1: ("E", 2), 2: ("E", 1), 3: ("E", 0)}


def ss_off(n: int, reg: int) -> int:
    return 0x40 + 0x20 * n + reg


class Adc0(Peripheral):
    name = "ADC0"
    base = 0x40038000
    gate = ("ADC", 0)

    def __init__(self, chip):
        self.chip = chip
        self.inputs: Dict[int, int] = {}
        self.pin_faults: List[Tuple[float, int]] = []
        self.known = {ACTSS, RIS, IM, ISC, OSTAT, EMUX, USTAT, SSPRI, SPC, PSSI, SAC, CTL, CC} | {
            ss_off(n, r) for n in range(4) for r in (SS_MUX, SS_CTL, SS_FIFO, SS_FSTAT)
        }
        super().__init__()

    def reset(self) -> None:
        super().reset()
        self.regs[SSPRI] = 0x3210
        self.fifo: List[Deque[int]] = [deque() for _ in range(4)]
        self.ris = 0

    def sample(self, ain: int) -> int:
        port, pin = AIN_PINS.get(ain, ("", 0))
        if not port or not self.chip.gpio[port].analog(pin):
            self.pin_faults.append((self.chip.now, ain))
            return 0
        return max(0, min(4095, int(self.inputs.get(ain, 0))))

    def _convert(self, n: int) -> None:
        mux, ctl = self.reg(ss_off(n, SS_MUX)), self.reg(ss_off(n, SS_CTL))
        for step in range(DEPTH[n]):
            if len(self.fifo[n]) < DEPTH[n]:
                self.fifo[n].append(self.sample(mux >> (4 * step) & 0xF))
            bits = ctl >> (4 * step) & 0xF
            if bits & 0x4:  # IE
                self.ris |= 1 << n
            if bits & 0x2:  # END
                return

    def read(self, off: int, size: int) -> int:
        if off == RIS:
            return self.ris
        if off == ISC:
            return self.ris & self.reg(IM)
        for n in range(4):
            if off == ss_off(n, SS_FIFO):
                return self.fifo[n].popleft() if self.fifo[n] else 0
            if off == ss_off(n, SS_FSTAT):
                return (0x100 if not self.fifo[n] else 0) | len(self.fifo[n]) << 4
        return super().read(off, size)

    def write(self, off: int, size: int, value: int) -> None:
        if off == ISC:
            self.ris &= ~value
            return
        if off == PSSI:
            for n in range(4):
                if value >> n & 1 and self.reg(ACTSS) >> n & 1:
                    self._convert(n)
            return
        super().write(off, size, value)
