"""The register-block interface every peripheral model implements, and the bus's record
of what the firmware touched. A model holds its registers by offset; ``read`` and ``write``
are called for every access the image makes (Unicorn MMIO callbacks, through the chip's bus,
which first checks the peripheral's clock gate, ``sysctl.SysCtl.clocked``)."""

from __future__ import annotations

from typing import Dict, Optional, Set, Tuple


class Peripheral:
    name = "peripheral"
    base = 0
    size = 0x1000
    # (run-mode clock gating register, bit) in system control, or None: always clocked
    gate: Optional[Tuple[str, int]] = None
    # offsets the model knows; any other access is recorded in ``unmodelled`` (and reads 0)
    known: Set[int] = set()

    def __init__(self) -> None:
        self.regs: Dict[int, int] = {}
        self.unmodelled: Set[int] = set()
        self.reset()

    def reset(self) -> None:
        self.regs = {}

    def reg(self, off: int) -> int:
        return self.regs.get(off, 0)

    def read(self, off: int, size: int) -> int:
        if off not in self.known:
            self.unmodelled.add(off)
        return self.reg(off)

    def write(self, off: int, size: int, value: int) -> None:
        if off not in self.known:
            self.unmodelled.add(off)
        self.regs[off] = value
