"""The Cortex-M4 around Unicorn's instruction-set emulator: the system control space
(SysTick, NVIC, SCB; ARMv7-M Architecture Reference Manual, B3) as a register model, and
the exception layer Unicorn does not have: entry (the 8-word frame r0-r3, r12, lr, pc, xPSR
pushed on the main stack, 8-byte aligned with xPSR bit 9 noting the padding; LR =
EXC_RETURN 0xFFFFFFF9, or 0xFFFFFFF1 nested; IPSR = the exception number; PC = the vector)
and return (the branch to an EXC_RETURN address, which Unicorn raises as a CPU exception to
the chip's interrupt hook, pops the frame, IPSR with it).

Exceptions are taken between Unicorn runs (``chip.Chip`` ends a run at every timer or line
event, at WFI, and at a fault), by priority: NMI -2, HardFault -1, the others from SHPR /
NVIC_IPR (lower value first, then lower number); a pending exception preempts when its
priority is below the current execution priority (the active ones', 0 with PRIMASK set).
Faults (an unmapped or unclocked access, an undefined instruction, a bad fetch) escalate
to HardFault (the configurable fault handlers are not modelled); a fault in HardFault or
NMI is a lockup (the core stops; only a reset restarts it). AIRCR.SYSRESETREQ (with VECTKEY
0x05FA) resets the chip (RESC.SW).

Not modelled: the FP extension's lazy stacking (the 26-word frame; no FP instruction may
run in an exception with CONTROL.FPCA set), the process stack (CONTROL.SPSEL), BASEPRI /
FAULTMASK, priority grouping, tail-chaining timing, MPU, DWT/ITM/FPB, sleep-on-exit."""

from __future__ import annotations

from typing import List, Optional, Set

from .peripheral import Peripheral

NMI, HARDFAULT, SVCALL, PENDSV, SYSTICK = 2, 3, 11, 14, 15
EXC_RETURN_THREAD_MSP = 0xFFFFFFF9
EXC_RETURN_HANDLER_MSP = 0xFFFFFFF1
CSR, RVR, CVR, CALIB = 0x010, 0x014, 0x018, 0x01C
ICSR, VTOR, AIRCR, SCR, CCR, SHCSR, CFSR, HFSR, CPACR = (
    0xD04,
    0xD08,
    0xD0C,
    0xD10,
    0xD14,
    0xD24,
    0xD28,
    0xD2C,
    0xD88,
)
CPUID = 0xD00
CPUID_M4_R0P1 = 0x410FC241
VECTKEY = 0x05FA
AIRCR_SYSRESETREQ = 1 << 2
ICSR_PENDSTSET, ICSR_PENDSVSET, ICSR_NMIPENDSET = 1 << 26, 1 << 28, 1 << 31
N_IRQ = 114  # TM4C1294: interrupts 0-113


class Scs(Peripheral):
    """SysTick (CSR, RVR, CVR, CALIB; clock source core or PIOSC / 4), NVIC (ISER, ICER,
    ISPR, ICPR, IABR, IPR, STIR), SCB (CPUID, ICSR, VTOR, AIRCR, SCR, CCR, SHPR1-3, SHCSR,
    CFSR, HFSR, CPACR and the FP registers stored)."""

    name = "SCS"
    base = 0xE000E000

    def __init__(self, chip):
        self.chip = chip
        self.known = {CSR, RVR, CVR, CALIB, CPUID, ICSR, VTOR, AIRCR, SCR, CCR, SHCSR, CFSR, HFSR, CPACR}
        self.known |= {0x008, 0xD18, 0xD1C, 0xD20, 0xD30, 0xD34, 0xD38, 0xD3C, 0xF00, 0xF34, 0xF38, 0xF3C}
        self.known |= {o + 4 * i for o in (0x100, 0x180, 0x200, 0x280, 0x300) for i in range(8)}
        self.known |= set(range(0x400, 0x400 + N_IRQ))
        super().__init__()

    def reset(self) -> None:
        super().reset()
        self.enabled: Set[int] = set()  # IRQ numbers
        self.pending: Set[int] = set()  # exception numbers
        self.active: List[int] = []  # exception numbers, innermost last
        self.prio = bytearray(16 + N_IRQ)
        self.systick_count = 0.0
        self.reset_requested = False

    # ---------------------------------------------------------------- SysTick
    def systick_hz(self) -> float:
        return self.chip.sysctl.sysclk_hz if self.reg(CSR) & 4 else 16e6 / 4

    def systick_running(self) -> bool:
        return bool(self.reg(CSR) & 1)

    def systick_time_to_wrap(self) -> float:
        if not self.systick_running():
            return float("inf")
        return max(self.systick_count, 0.0) / self.systick_hz()

    def systick_advance(self, dt: float) -> None:
        if not self.systick_running():
            return
        counts = dt * self.systick_hz()
        period = (self.reg(RVR) & 0xFFFFFF) + 1
        while counts >= self.systick_count - 0.01 and self.systick_count > 0:  # sub-cycle float residue
            counts -= self.systick_count
            self.systick_count = float(period)
            counts = max(counts, 0.0)
            self.regs[CSR] = self.reg(CSR) | 1 << 16  # COUNTFLAG
            if self.reg(CSR) & 2:
                self.pending.add(SYSTICK)
        self.systick_count -= counts

    # ---------------------------------------------------------------- exceptions
    def priority(self, exc: int) -> int:
        if exc == NMI:
            return -2
        if exc == HARDFAULT:
            return -1
        return self.prio[exc]

    def execution_priority(self, primask: bool) -> int:
        p = min((self.priority(e) for e in self.active), default=256)
        return min(p, 0) if primask else p

    def next_exception(self, primask: bool, lines: Set[int]) -> Optional[int]:
        """The pending exception to take now, if any (``lines``: IRQs whose line is high)."""
        cand = set(self.pending) | {16 + n for n in lines if n in self.enabled}
        cand = {e for e in cand if e < 16 or e - 16 in self.enabled}
        cand -= set(self.active)
        if not cand:
            return None
        best = min(cand, key=lambda e: (self.priority(e), e))
        return best if self.priority(best) < self.execution_priority(primask) else None

    # ---------------------------------------------------------------- registers
    def read(self, off: int, size: int) -> int:
        if off == CVR:
            return int(self.systick_count) % ((self.reg(RVR) & 0xFFFFFF) + 1)
        if off == CSR:
            v = self.reg(CSR)
            self.regs[CSR] = v & ~(1 << 16)  # COUNTFLAG clears on read
            return v
        if off == CALIB:
            return 0
        if off == CPUID:
            return CPUID_M4_R0P1
        if off == ICSR:
            vect = self.active[-1] if self.active else 0
            return vect | (ICSR_PENDSTSET if SYSTICK in self.pending else 0)
        if off == AIRCR:
            return 0xFA050000 | (self.reg(AIRCR) & 0x700)
        if 0x100 <= off < 0x120 or 0x180 <= off < 0x1A0:
            base = (off & 0x1F) * 8
            return sum(1 << i for i in range(32) if base + i in self.enabled)
        if 0x200 <= off < 0x220 or 0x280 <= off < 0x2A0:
            base = (off & 0x1F) * 8
            return sum(1 << i for i in range(32) if 16 + base + i in self.pending)
        if 0x300 <= off < 0x320:
            base = (off & 0x1F) * 8
            return sum(1 << i for i in range(32) if 16 + base + i in self.active)
        if 0x400 <= off < 0x400 + N_IRQ:
            n = off - 0x400
            return int.from_bytes(self.prio[16 + n : 16 + n + size].ljust(size, b"\0"), "little")
        if 0xD18 <= off < 0xD24:
            n = off - 0xD14
            return int.from_bytes(self.prio[n : n + size].ljust(size, b"\0"), "little")
        return super().read(off, size)

    def write(self, off: int, size: int, value: int) -> None:
        if off == CVR:
            self.systick_count = float((self.reg(RVR) & 0xFFFFFF) + 1)
            self.regs[CSR] = self.reg(CSR) & ~(1 << 16)
            return
        if off == CSR:
            if value & 1 and not self.reg(CSR) & 1 and self.systick_count <= 0:
                self.systick_count = float((self.reg(RVR) & 0xFFFFFF) + 1)
            self.regs[CSR] = value & 7 | self.reg(CSR) & 1 << 16
            return
        if off == AIRCR:
            if value >> 16 == VECTKEY:
                self.regs[AIRCR] = value & 0x700
                if value & AIRCR_SYSRESETREQ:
                    self.reset_requested = True
                    self.chip.stop_cpu()
            return
        if off == ICSR:
            if value & ICSR_PENDSTSET:
                self.pending.add(SYSTICK)
            if value & ICSR_PENDSVSET:
                self.pending.add(PENDSV)
            if value & ICSR_NMIPENDSET:
                self.pending.add(NMI)
            self.chip.stop_cpu()
            return
        if 0x100 <= off < 0x120 or 0x180 <= off < 0x1A0:
            base = (off & 0x1F) * 8
            bits = {base + i for i in range(32) if value >> i & 1}
            self.enabled = self.enabled | bits if off < 0x180 else self.enabled - bits
            self.chip.stop_cpu()  # an enabled, pending interrupt is taken at once
            return
        if 0x200 <= off < 0x220 or 0x280 <= off < 0x2A0:
            base = (off & 0x1F) * 8
            bits = {16 + base + i for i in range(32) if value >> i & 1}
            self.pending = self.pending | bits if off < 0x280 else self.pending - bits
            self.chip.stop_cpu()
            return
        if off == 0xF00:  # STIR
            self.pending.add(16 + (value & 0x1FF))
            self.chip.stop_cpu()
            return
        if 0x400 <= off < 0x400 + N_IRQ:
            n = 16 + off - 0x400
            self.prio[n : n + size] = value.to_bytes(size, "little")[: len(self.prio) - n]
            return
        if 0xD18 <= off < 0xD24:
            n = off - 0xD14
            self.prio[n : n + size] = value.to_bytes(size, "little")
            return
        super().write(off, size, value)
