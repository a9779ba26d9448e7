"""GPIO ports A-Q on the AHB apertures (datasheet chapter 10; offsets as in TivaWare
``inc/hw_gpio.h``), base 0x40058000 + 0x1000 * index, each gated by its RCGCGPIO bit.

Modelled: GPIODATA with the address mask (offset bits 9:2 select the bits a read returns
and a write changes), DIR, AFSEL, PUR, PDR, DEN, AMSEL, PCTL, LOCK/CR, and the other
configuration registers stored as written. A pin is driven when DIR and DEN are set and
AFSEL is clear (``driven``); an input pin reads its external level (``external``, set by
the harness: the e-stop loop), else its pull-up / pull-down, else 0; a pin without DEN reads
0. Reset: every pin an input, no pull (the JTAG pins PC0-3 keep their debug function).

Not modelled: pin interrupts (IS/IBE/IEV/IM/RIS), drive strength, open drain, the
commit-protected pins' lock, the pad electrical behaviour."""

from __future__ import annotations

from typing import Dict, Optional

from .peripheral import Peripheral

PORTS = "ABCDEFGHJKLMNPQ"  # RCGCGPIO bit order
DIR, AFSEL, PUR, PDR, DEN, LOCK, CR, AMSEL, PCTL = (
    0x400,
    0x420,
    0x510,
    0x514,
    0x51C,
    0x520,
    0x524,
    0x528,
    0x52C,
)
CONFIG = {0x404, 0x408, 0x40C, 0x410, 0x41C, 0x500, 0x504, 0x508, 0x50C, 0x518, 0x530, 0x534}
GPIO_LOCK_KEY = 0x4C4F434B


class GpioPort(Peripheral):
    size = 0x1000

    def __init__(self, letter: str):
        self.letter = letter
        self.index = PORTS.index(letter)
        self.name = f"GPIO{letter}"
        self.base = 0x40058000 + 0x1000 * self.index
        self.gate = ("GPIO", self.index)
        self.known = {DIR, AFSEL, PUR, PDR, DEN, LOCK, CR, AMSEL, PCTL} | CONFIG
        self.external: Dict[int, Optional[int]] = {}
        super().__init__()

    def reset(self) -> None:
        super().reset()
        self.data = 0
        self.regs[CR] = 0xFF
        if self.letter == "C":  # JTAG/SWD: alternate function, digital, pull-up at reset
            self.regs.update({AFSEL: 0x0F, DEN: 0x0F, PUR: 0x0F, PCTL: 0x1111})

    def driven(self, pin: int) -> Optional[int]:
        """The level the port drives on ``pin``, or None (input, alternate function, off)."""
        m = 1 << pin
        if self.reg(DIR) & m and self.reg(DEN) & m and not self.reg(AFSEL) & m:
            return self.data >> pin & 1
        return None

    def level(self, pin: int) -> int:
        """What the pin reads as a digital input."""
        m = 1 << pin
        if not self.reg(DEN) & m:
            return 0
        out = self.driven(pin)
        if out is not None:
            return out
        ext = self.external.get(pin)
        if ext is not None:
            return ext
        return 1 if self.reg(PUR) & m else 0

    def function(self, pin: int) -> Optional[int]:
        """The PCTL alternate function routed to ``pin`` (None: GPIO)."""
        if self.reg(AFSEL) >> pin & 1:
            return self.reg(PCTL) >> (4 * pin) & 0xF
        return None

    def analog(self, pin: int) -> bool:
        m = 1 << pin
        return bool(self.reg(AMSEL) & m and not self.reg(DEN) & m)

    def read(self, off: int, size: int) -> int:
        if off < 0x400:
            mask = off >> 2 & 0xFF
            return sum(self.level(p) << p for p in range(8)) & mask
        if off == LOCK:
            return 0 if self.regs.get(LOCK) == GPIO_LOCK_KEY else 1
        return super().read(off, size)

    def write(self, off: int, size: int, value: int) -> None:
        if off < 0x400:
            mask = off >> 2 & 0xFF
            self.data = (self.data & ~mask | value & mask) & 0xFF
            return
        if off == PUR:
            self.regs[PDR] = self.reg(PDR) & ~value  # a pull-up clears the pull-down
        elif off == PDR:
            self.regs[PUR] = self.reg(PUR) & ~value
        super().write(off, size, value & (0xFFFFFFFF if off in (PCTL, LOCK) else 0xFF))
