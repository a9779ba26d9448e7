"""Fast paths into Unicorn's C library, skipping the Python binding's per-call layers
(type dispatch, wrappers), which cost more than the emulated work of a SysTick tick: the
32-bit core registers (``uc_reg_read`` / ``uc_reg_write`` and their batch forms; r0-r15,
xPSR, PRIMASK ...) and MMIO callbacks (``uc_mmio_map`` with plain ctypes callbacks)."""

from __future__ import annotations

import ctypes
from typing import List, Sequence, Tuple

from unicorn import Uc
from unicorn.unicorn_py3 import unicorn as _binding

_lib = _binding.uclib


class Regs:
    def __init__(self, uc: Uc):
        self._h = uc._uch
        self._one = ctypes.c_uint32()
        self._one_ref = ctypes.byref(self._one)

    def read(self, reg: int) -> int:
        _lib.uc_reg_read(self._h, reg, self._one_ref)
        return self._one.value

    def write(self, reg: int, value: int) -> None:
        self._one.value = value & 0xFFFFFFFF
        _lib.uc_reg_write(self._h, reg, self._one_ref)

    def reader(self, regs: Sequence[int]):
        """A function reading ``regs`` at once (one C call): returns their values."""
        n = len(regs)
        ids = (ctypes.c_int * n)(*regs)
        vals = (ctypes.c_uint32 * n)()
        ptrs = (ctypes.c_void_p * n)(*[ctypes.addressof(vals) + 4 * i for i in range(n)])

        def read() -> List[int]:
            _lib.uc_reg_read_batch(self._h, ids, ptrs, n)
            return list(vals)

        return read

    def writer(self, regs: Sequence[int]):
        """A function writing ``regs`` at once from a sequence of values."""
        n = len(regs)
        ids = (ctypes.c_int * n)(*regs)
        vals = (ctypes.c_uint32 * n)()
        ptrs = (ctypes.c_void_p * n)(*[ctypes.addressof(vals) + 4 * i for i in range(n)])

        def write(values: Sequence[int]) -> None:
            for i, v in enumerate(values):
                vals[i] = v & 0xFFFFFFFF
            _lib.uc_reg_write_batch(self._h, ids, ptrs, n)

        return write


def pairs(values: Sequence[Tuple[int, int]]) -> Tuple[List[int], List[int]]:
    return [r for r, _ in values], [v for _, v in values]


def mmio_map(uc: Uc, address: int, size: int, read, write) -> tuple:
    """Map ``read(offset, size) -> int`` / ``write(offset, size, value)`` on
    [address, address + size); returns the ctypes callbacks (keep them referenced)."""
    rd = _binding.MMIO_READ_CFUNC(lambda h, off, sz, ud: read(off, sz))
    wr = _binding.MMIO_WRITE_CFUNC(lambda h, off, sz, val, ud: write(off, sz, val))
    status = _lib.uc_mmio_map(uc._uch, address, size, rd, 0, wr, 0)
    if status != 0:
        raise RuntimeError(f"uc_mmio_map({address:#x}, {size:#x}) failed: {status}")
    return rd, wr
