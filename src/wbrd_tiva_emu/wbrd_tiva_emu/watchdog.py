"""WDT0 (datasheet chapter 20; offsets and bits as in TivaWare ``inc/hw_watchdog.h``),
base 0x40000000, gated by RCGCWD bit 0, interrupt 18 (vector 34; NMI with INTTYPE).

Modelled: LOAD, VALUE, CTL (INTEN starts the counter and can only be cleared by a reset,
RESEN, INTTYPE, WRC reads 1: WDT0 is on the system clock, no write delay), ICR (any write
clears the interrupt and reloads the counter), RIS, MIS, TEST (STALL stored), LOCK
(0x1ACCE551 unlocks, any other value locks; while locked writes to the other registers
are ignored; reads 1 when locked). The counter runs down at the system clock from LOAD;
at zero it sets RIS (interrupt) and reloads; at zero again with RIS still set and RESEN,
it resets the chip (RESC.WDT0).

Not modelled: WDT1 (PIOSC, write-complete delays), stalling under a debugger, the
peripheral ID registers."""

from __future__ import annotations

from typing import Optional

from .peripheral import Peripheral

LOAD, VALUE, CTL, ICR, RIS, MIS, TEST, LOCK = 0x000, 0x004, 0x008, 0x00C, 0x010, 0x014, 0x418, 0xC00
CTL_INTEN, CTL_RESEN, CTL_INTTYPE, CTL_WRC = 1 << 0, 1 << 1, 1 << 2, 1 << 31
UNLOCK = 0x1ACCE551


class Watchdog0(Peripheral):
    name = "WDT0"
    base = 0x40000000
    gate = ("WD", 0)
    irq = 18
    known = {LOAD, VALUE, CTL, ICR, RIS, MIS, TEST, LOCK}

    def __init__(self, chip):
        self.chip = chip
        super().__init__()

    def reset(self) -> None:
        super().reset()
        self.regs[LOAD] = 0xFFFFFFFF
        self.counter = float(0xFFFFFFFF)
        self.locked = False
        self.ris = False
        self.expired_at: Optional[float] = None  # chip time of the reset-causing expiry

    def running(self) -> bool:
        return bool(self.reg(CTL) & CTL_INTEN)

    def irq_line(self) -> bool:
        return self.ris and self.running() and not self.reg(CTL) & CTL_INTTYPE

    def nmi_line(self) -> bool:
        return self.ris and self.running() and bool(self.reg(CTL) & CTL_INTTYPE)

    def time_to_zero(self) -> float:
        if not self.running():
            return float("inf")
        return (self.counter + 1) / self.chip.sysctl.sysclk_hz

    def advance(self, dt: float) -> bool:
        """Count down ``dt`` s of system clock; True when the chip must reset now."""
        if not self.running():
            return False
        counts = dt * self.chip.sysctl.sysclk_hz
        while counts >= self.counter + 1 - 0.01:  # sub-cycle float residue
            counts = max(counts - self.counter - 1, 0.0)
            self.counter = float(self.reg(LOAD))
            if self.ris and self.reg(CTL) & CTL_RESEN:
                return True
            self.ris = True
        self.counter -= counts
        return False

    def read(self, off: int, size: int) -> int:
        if off == VALUE:
            return int(self.counter)
        if off == CTL:
            return self.reg(CTL) | CTL_WRC
        if off == RIS:
            return int(self.ris)
        if off == MIS:
            return int(self.ris and self.running())
        if off == LOCK:
            return int(self.locked)
        return super().read(off, size)

    def write(self, off: int, size: int, value: int) -> None:
        if off == LOCK:
            self.locked = value != UNLOCK
            return
        if self.locked or off in (VALUE, RIS, MIS):
            return
        if off == ICR:
            self.ris = False
            self.counter = float(self.reg(LOAD))
            return
        if off == CTL:
            value = (value & ~CTL_WRC) | (self.reg(CTL) & CTL_INTEN)  # INTEN: set once, until reset
        super().write(off, size, value)
        if off == LOAD:
            self.counter = float(value)
