"""One TM4C1294NCPDT: the firmware's ELF in flash under Unicorn (Thumb, M-class, a
Cortex-M4 CPU model), 256 KB SRAM, the register models on the bus, and chip time.

**Time.** ``now`` is chip time in seconds from power-on. An instruction costs one system
clock cycle (no flash wait states, no bus stalls). Unicorn runs at most ``MAX_RUN``
instructions at a time and says how many it ran only when it ran them all: a run that
ends early (at WFI, a fault, a reset request, a register write that changes the clock or
an interrupt) is counted as taking no time, so each stretch of work before a WFI is short
by up to 4096 cycles (34 us at 120 MHz, 256 us at 16 MHz; a SysTick tick's work is ~360),
except with ``trace=True`` (every instruction counted, slower: for tests that count them). A sleeping core (WFI) skips to the next event: the
SysTick wrap, a UART line event, the watchdog's zero, the crystal or the PLL becoming ready.
A run never goes past the next event, so interrupts are taken at their time.

**Bus.** Flash 0x00000000-0x000FFFFF (read / execute: a write faults), SRAM
0x20000000-0x2003FFFF, the system control space 0xE000E000 (``cortexm.Scs``), and one 4 KB
block per modelled peripheral. Every peripheral access first asks system control whether
the peripheral is clocked (``sysctl.SysCtl.clocked``): if not, the access is dropped (reads
0) and raises a bus fault, escalated to HardFault, as on silicon; ``gating_faults`` records
it. An access anywhere else (an unmodelled peripheral, a bad pointer) faults too and is
recorded in ``faults``.

**The world around the chip.** ``uart0.feed`` / ``uart0.sink``: the PC's end of the
serial line. ``gpio["J"].external[0]``: the e-stop input (see ``estop``). ``cups``: the two
suction cups behind the pumps on PL0 / PL1 and the vacuum sensors on AIN0 / AIN1.
"""

from __future__ import annotations

import functools
import math
import struct
from pathlib import Path
from typing import Callable, Dict, List, Optional, Tuple, Union

from unicorn import (
    UC_ARCH_ARM,
    UC_HOOK_CODE,
    UC_HOOK_INTR,
    UC_MODE_MCLASS,
    UC_MODE_THUMB,
    UC_PROT_EXEC,
    UC_PROT_READ,
    UC_PROT_WRITE,
    Uc,
    UcError,
)
from unicorn import arm_const as A

from . import elf, regs
from .adc import Adc0
from .cortexm import EXC_RETURN_HANDLER_MSP, EXC_RETURN_THREAD_MSP, HARDFAULT, NMI, Scs
from .cups import Cups
from .gpio import PORTS, GpioPort
from .peripheral import Peripheral
from .pwm import Pwm0
from .regs import Regs
from .sysctl import RESC_POR, RESC_SW, RESC_WDT0, SysCtl
from .uart import Uart0
from .watchdog import Watchdog0

FLASH = (0x00000000, 0x100000)
SRAM = (0x20000000, 0x40000)
MAX_RUN = 4096  # instructions per Unicorn run at most: the most a run ending early can lose
MASKED_RUN = 64  # instructions per run while an interrupt waits for PRIMASK to clear
WFI = b"\x30\xbf"
# QEMU's ARM exception numbers as Unicorn passes them to UC_HOOK_INTR (target/arm/cpu.h)
EXCP_EXCEPTION_EXIT = 8
CPU_EXCEPTIONS = {
    1: "undefined instruction",
    3: "prefetch abort",
    4: "data abort",
    8: "EXC_RETURN in thread mode",
    18: "no coprocessor",
    19: "invalid state",
}
FRAME_REGS = [
    A.UC_ARM_REG_R0,
    A.UC_ARM_REG_R1,
    A.UC_ARM_REG_R2,
    A.UC_ARM_REG_R3,
    A.UC_ARM_REG_R12,
    A.UC_ARM_REG_LR,
]
ENTRY_REGS = [*FRAME_REGS, A.UC_ARM_REG_SP, A.UC_ARM_REG_XPSR]


class Chip:
    def __init__(
        self,
        image: Union[str, Path, elf.Image],
        crystal_ok: bool = True,
        pll_locks: bool = True,
        trace: bool = False,
    ):
        self.image = image if isinstance(image, elf.Image) else elf.load(image)
        self.now = 0.0
        self.faults: List[Tuple[float, str, int]] = []  # (t, what, pc)
        self.resets: List[Tuple[float, int]] = []  # (t, RESC bits of the cause)
        self.writes: List[
            Tuple[int, float, str, int, int]
        ] = []  # trace: (instructions, t, periph, off, value)
        self.on_reset: List[Callable[[], None]] = []  # called after each reset
        self.before_reset: List[Callable[[int], None]] = []  # called with the cause, before it
        self.icount = 0
        self.trace = trace
        self.sysctl = SysCtl(self, crystal_ok, pll_locks)
        self.scs = Scs(self)
        self.gpio: Dict[str, GpioPort] = {p: GpioPort(p) for p in PORTS}
        self.pwm0 = Pwm0()
        self.uart0 = Uart0(self)
        self.adc0 = Adc0(self)
        self.wdt0 = Watchdog0(self)
        self.peripherals: List[Peripheral] = [
            self.sysctl, self.scs, self.pwm0, self.uart0, self.adc0, self.wdt0, *self.gpio.values(),
        ]  # fmt: skip
        self.cups = Cups(self)
        self.uc = Uc(UC_ARCH_ARM, UC_MODE_THUMB | UC_MODE_MCLASS)
        self.uc.ctl_set_cpu_model(A.UC_CPU_ARM_CORTEX_M4)
        self.regs = Regs(self.uc)
        self._read_entry = self.regs.reader(ENTRY_REGS)
        self._write_return = self.regs.writer([*FRAME_REGS, A.UC_ARM_REG_XPSR, A.UC_ARM_REG_SP])
        self._write_entry = self.regs.writer([A.UC_ARM_REG_SP, A.UC_ARM_REG_LR])
        self.uc.mem_map(FLASH[0], FLASH[1], UC_PROT_READ | UC_PROT_EXEC)
        self.uc.mem_map(SRAM[0], SRAM[1], UC_PROT_READ | UC_PROT_WRITE | UC_PROT_EXEC)
        self._mmio = [
            regs.mmio_map(
                self.uc, p.base, p.size, functools.partial(self._read, p), functools.partial(self._write, p)
            )
            for p in self.peripherals
        ]
        for addr, data in self.image.segments:
            self.uc.mem_write(addr, data)
        flash = bytes(
            self.uc.mem_read(FLASH[0], max(a + len(d) for a, d in self.image.segments if a < FLASH[1]))
        )
        # where the core stops after a WFI in flash (every halfword that could be one: an
        # address that is not an instruction boundary is never a PC)
        self._after_wfi = {i + 2 for i in range(0, len(flash) - 1, 2) if flash[i : i + 2] == WFI}
        # CPU exceptions Unicorn raises (EXC_RETURN, undefined instruction, bad fetch) come
        # to this hook: an exception return is done inside the same Unicorn run
        self.uc.hook_add(UC_HOOK_INTR, self._intr_hook)
        if trace:
            self.uc.hook_add(UC_HOOK_CODE, self._count)
        else:  # (with trace, every instruction's time is counted: no sleeping inside a run)
            for a in sorted(self._after_wfi):
                self.uc.hook_add(UC_HOOK_CODE, self._wfi_hook, begin=a - 2, end=a - 2)
        self._stop = False
        self._stop_pc: Optional[int] = None
        self._clock_changed = False
        self._in_run = self._slept = self._wfi_parked = False
        self._reset_due = 0
        self._limit = 0.0
        self._parked_at: Optional[int] = None
        self._cpu_exception: Optional[Tuple[int, int]] = None
        self._bus_fault: Optional[str] = None
        self.reset(RESC_POR)

    # ---------------------------------------------------------------- bus
    def _count(self, uc, address, size, user_data) -> None:
        self.icount += 1

    def _read(self, p: Peripheral, off: int, size: int) -> int:
        if not self.sysctl.clocked(p.gate):
            self._gated(p, off, "read")
            return 0
        return p.read(off, size) & ((1 << (8 * size)) - 1)

    def _write(self, p: Peripheral, off: int, size: int, value: int) -> None:
        if not self.sysctl.clocked(p.gate):
            self._gated(p, off, "write")
            return
        if self.trace:
            self.writes.append((self.icount, self.now, p.name, off, value))
        p.write(off, size, value)

    def _gated(self, p: Peripheral, off: int, what: str) -> None:
        self.sysctl.gating_faults.append((self.now, p.name, off, what))
        self._bus_fault = f"{what} of {p.name} + {off:#05x} with its clock off"
        self._stop = True  # precise: the stacked PC is the faulting instruction
        self.uc.emu_stop()

    def stop_cpu(self) -> None:
        """End the current Unicorn run after this instruction (called from a register
        write that has an effect the run loop must see at once: a pended interrupt, a reset
        request, a new clock). Unicorn stops with the PC still at the writing instruction,
        whose write has been done: the run loop steps over it (``_run``)."""
        self._stop = True
        self._stop_pc = self.regs.read(A.UC_ARM_REG_PC)
        self.uc.emu_stop()

    def clock_changed(self, old_hz: float, new_hz: float) -> None:
        self.stop_cpu()
        self._clock_changed = True  # UART0 reconfigures once the new clock is in force

    # ---------------------------------------------------------------- reset
    def reset(self, cause: int) -> None:
        """A chip reset: every register model to its reset state, the core from the vector
        table; RESC gains ``cause`` (power-on clears it first). SRAM keeps its contents
        except at power-on."""
        for f in getattr(self, "before_reset", []):
            f(cause)
        if cause & RESC_POR:
            self.sysctl.resc = 0
            self.uc.mem_write(SRAM[0], bytes(SRAM[1]))
        self.sysctl.resc |= cause
        self.resets.append((self.now, cause))
        for p in self.peripherals:
            p.reset()
        for r in range(A.UC_ARM_REG_R0, A.UC_ARM_REG_R12 + 1):
            self.uc.reg_write(r, 0)
        self.uc.reg_write(A.UC_ARM_REG_PRIMASK, 0)
        self.uc.reg_write(A.UC_ARM_REG_XPSR, 1 << 24)  # thread mode, Thumb
        sp, pc = struct.unpack("<II", self.uc.mem_read(0, 8))
        self.uc.reg_write(A.UC_ARM_REG_SP, sp)
        self.uc.reg_write(A.UC_ARM_REG_LR, 0xFFFFFFFF)
        self.uc.reg_write(A.UC_ARM_REG_PC, pc)
        self.pc = pc | 1
        self.sleeping = False
        self._parked_at = None
        self.locked_up = False
        for f in self.on_reset:
            f()

    # ---------------------------------------------------------------- exceptions
    def _vector(self, exc: int) -> int:
        vtor = self.scs.reg(0xD08) & ~0x7F
        return struct.unpack("<I", self.uc.mem_read(vtor + 4 * exc, 4))[0]

    def _lines(self) -> set:
        lines = set()
        if self.uart0.irq_line():
            lines.add(self.uart0.irq)
        if self.wdt0.irq_line():
            lines.add(self.wdt0.irq)
        if self.wdt0.nmi_line() and NMI not in self.scs.active:
            self.scs.pending.add(NMI)
        return lines

    def _unpark(self) -> None:
        """A wake-up of a core parked before its WFI: the WFI has completed."""
        if self._parked_at is not None:
            self.pc = (self._parked_at + 2) | 1
            self._parked_at = None

    def _enter(self, exc: int) -> None:
        self._unpark()
        uc = self.uc
        *regs, sp, xpsr = self._read_entry()
        frame_sp = (sp - 32) & ~7
        if (sp - 32) & 4:
            xpsr |= 1 << 9
        vals = [*regs, self.pc & ~1, xpsr]
        try:
            uc.mem_write(frame_sp, struct.pack("<8I", *vals))
        except UcError:
            self._fault("stacking fault", self.pc)  # the stack itself is bad: lockup below
            self.locked_up = True
            return
        lr = EXC_RETURN_HANDLER_MSP if self.scs.active else EXC_RETURN_THREAD_MSP
        self._write_entry((frame_sp, lr))
        self.regs.write(A.UC_ARM_REG_IPSR, exc)  # handler mode: MRS IPSR reads the exception
        self.scs.pending.discard(exc)
        self.scs.active.append(exc)
        self.pc = self._vector(exc) | 1
        self.sleeping = False

    def _return(self) -> None:
        uc = self.uc
        sp = self.regs.read(A.UC_ARM_REG_SP)
        vals = struct.unpack("<8I", uc.mem_read(sp, 32))
        self._write_return((*vals[:6], vals[7] & ~(1 << 9), sp + 32 + (4 if vals[7] & 1 << 9 else 0)))
        self.scs.active.pop()
        self.pc = vals[6] | 1

    def _intr_hook(self, uc, intno: int, user_data) -> None:
        pc = self.regs.read(A.UC_ARM_REG_PC)
        if intno == EXCP_EXCEPTION_EXIT and self.scs.active and pc & 0xFFFFFFF0 == 0xFFFFFFF0:
            self._return()
            self.regs.write(A.UC_ARM_REG_PC, self.pc)
            return
        self._cpu_exception = (intno, pc)
        uc.emu_stop()

    def _fault(self, what: str, pc: int) -> None:
        self.faults.append((self.now, what, pc))
        if HARDFAULT in self.scs.active or NMI in self.scs.active:
            self.locked_up = True  # a fault in HardFault / NMI: lockup
            return
        self.pc = pc | 1
        self._enter(HARDFAULT)

    def inject_hardfault(self) -> None:
        """Force a HardFault now, as a failing instruction would (for fault tests)."""
        self._fault("injected", self.pc)

    def inject_pc(self, address: int) -> None:
        """Make the next instruction fetch come from ``address`` (a corrupted PC)."""
        self.pc = address | 1
        self.sleeping = False
        self._parked_at = None

    def _take_exceptions(self) -> None:
        lines = self._lines()
        if not self.scs.pending and not lines:
            return
        primask = bool(self.regs.read(A.UC_ARM_REG_PRIMASK) & 1)
        exc = self.scs.next_exception(primask, lines)
        while exc is not None and not self.locked_up:
            xpsr = self.regs.read(A.UC_ARM_REG_XPSR)
            if xpsr & 0x0600FC00:  # inside an IT block: finish it first
                self._run(1)
                xpsr = self.regs.read(A.UC_ARM_REG_XPSR)
                if xpsr & 0x0600FC00:
                    return
            self._enter(exc)
            exc = self.scs.next_exception(False, self._lines())

    # ---------------------------------------------------------------- running
    def next_event(self) -> float:
        return min(
            self.now + self.scs.systick_time_to_wrap(),
            self.now + self.wdt0.time_to_zero(),
            self.uart0.next_event(),
            self.sysctl.next_event(),
        )

    def _advance_to(self, t: float) -> None:
        dt = t - self.now
        if dt <= 0:
            self.uart0.advance(self.now)  # events due now (the unpaced line's time-out)
            return
        self.scs.systick_advance(dt)
        reset = self.wdt0.advance(dt)
        self.now = t
        self.uart0.advance(t)
        self.cups.advance(dt)
        if reset:
            if self._in_run:  # inside Unicorn (the WFI hook): reset once the run has ended
                self._reset_due = RESC_WDT0
                self.uc.emu_stop()
            else:
                self.reset(RESC_WDT0)

    def _wfi_hook(self, uc, address: int, size: int, user_data) -> None:
        """A WFI about to execute: sleep to the next event and take the interrupt it brings
        inside this Unicorn run (no restart per SysTick tick); leave the run (the WFI still
        to execute) when the next event lies beyond the run's time limit."""
        if self._reset_due or self._stop:
            return
        if not self._wake():
            t_next = self.next_event()
            if t_next > self._limit:
                self._wfi_parked = True
                uc.emu_stop()
                return
            self._slept = True
            self._advance_to(t_next)
            if self._reset_due:
                return
        lines = self._lines()
        primask = bool(self.regs.read(A.UC_ARM_REG_PRIMASK) & 1)
        exc = self.scs.next_exception(primask, lines)
        if exc is None:
            return  # woken with the interrupt masked: WFI completes, the run stops after it
        self.pc = (address + 2) | 1  # the return address: after the WFI
        self._enter(exc)
        self.regs.write(A.UC_ARM_REG_PC, self.pc)

    def _run(self, n: int) -> int:
        """At most ``n`` instructions from ``self.pc``; the number counted as executed."""
        self._stop, self._bus_fault, self._stop_pc, self._cpu_exception = False, None, None, None
        self._slept = self._wfi_parked = False
        start = self.icount
        error: Optional[UcError] = None
        self._in_run = True
        try:
            self.uc.emu_start(self.pc, 0xFFFFFFFF, 0, n)
        except UcError as e:
            error = e
        finally:
            self._in_run = False
        pc = self.regs.read(A.UC_ARM_REG_PC)
        if self._reset_due:
            cause, self._reset_due = self._reset_due, 0
            self.reset(cause)
            return 0
        if self._wfi_parked:  # stopped before a WFI (the hook): it sleeps from here
            self.pc = pc | 1
            self.sleeping = True
            self._parked_at = pc & ~1
            return 0
        if self._stop_pc is not None and pc == self._stop_pc and not self._bus_fault:
            pc += self._insn_len(pc)
            self.uc.reg_write(A.UC_ARM_REG_PC, pc | 1)
        self.pc = pc | 1
        if self.trace:
            executed = self.icount - start
        else:
            executed = n if error is None and not (self._stop or self._slept or self._at_wfi(pc)) else 0
        if self._clock_changed:
            self._clock_changed = False
            self.uart0.configure()
        if self._cpu_exception is not None:
            intno, at = self._cpu_exception
            self._fault(f"CPU exception {intno} ({CPU_EXCEPTIONS.get(intno, '?')})", at)
        elif error is not None:
            self._fault(str(error), pc)
        elif self._bus_fault:
            self._fault(self._bus_fault, pc)
        elif self.scs.reset_requested:
            self.reset(RESC_SW)
        elif self._at_wfi(pc):
            self.sleeping = True
        return executed

    def _insn_len(self, pc: int) -> int:
        hw = struct.unpack("<H", self.uc.mem_read(pc & ~1, 2))[0]
        return 4 if hw >> 11 in (0x1D, 0x1E, 0x1F) else 2

    def _at_wfi(self, pc: int) -> bool:
        if pc < FLASH[1]:
            return pc & ~1 in self._after_wfi
        try:
            return bytes(self.uc.mem_read((pc & ~1) - 2, 2)) == WFI
        except UcError:
            return False

    def _wake(self) -> bool:
        cand = set(self.scs.pending) | {16 + n for n in self._lines()}
        return any(e < 16 or e - 16 in self.scs.enabled for e in cand)

    def step(self, t_end: float) -> None:
        """One Unicorn run (or one sleep) that ends by ``t_end`` or at the next event."""
        self._take_exceptions()
        horizon = min(self.next_event(), t_end)
        if self.sleeping or self.locked_up:
            self._advance_to(max(horizon, self.now))
            if self.sleeping and self._wake():
                self.sleeping = False
                self._unpark()
            return
        hz = self.sysctl.sysclk_hz
        n = max(1, min(MAX_RUN, math.ceil((horizon - self.now) * hz)))
        if self.regs.read(A.UC_ARM_REG_PRIMASK) & 1 and self._wake():
            n = min(n, MASKED_RUN)
        self._limit = t_end
        executed = self._run(n)
        self._advance_to(self.now + executed / hz)

    def oversleep(self, t: float) -> bool:
        """A sleeping core stays asleep to chip time ``t`` at once, events and all (the
        real-time server's catch-up when the host fell behind): SysTick wraps meanwhile
        collapse into one pending interrupt, as a pending bit does, so the firmware's
        millisecond count loses them; the peripherals' own time (WDT0, the line) runs on.
        False (and nothing done) when the core is not sleeping."""
        if not self.sleeping or t <= self.now:
            return False
        self._advance_to(t)
        if self.sleeping and self._wake():
            self.sleeping = False
            self._unpark()
        return True

    def run_until(self, t_end: float, until: Optional[Callable[[], bool]] = None) -> bool:
        """Run to chip time ``t_end`` or until ``until()`` holds (True then)."""
        while self.now < t_end:
            if until is not None and until():
                return True
            self.step(t_end)
        return until is not None and until()

    def run(self, seconds: float, until: Optional[Callable[[], bool]] = None) -> bool:
        return self.run_until(self.now + seconds, until)

    # ---------------------------------------------------------------- outputs
    PWM_PINS = [("F", 0), ("F", 1), ("F", 2), ("F", 3), ("G", 0)]  # M0PWM0..4 (PCTL 6)

    def pwm_high(self, n: int) -> Optional[int]:
        """High counts of M0PWMn at its pin (0 when the pin does not carry PWM0)."""
        port, pin = self.PWM_PINS[n]
        if self.gpio[port].function(pin) != 6 or not self.gpio[port].reg(0x51C) >> pin & 1:
            return 0
        return self.pwm0.high_counts(n)

    def outputs(self) -> dict:
        """What the board drives: PWM high counts per joint, DIR PM0-4 and pumps PL0-1
        (None: not driven)."""
        return {
            "pwm": [self.pwm_high(n) for n in range(5)],
            "dir": [self.gpio["M"].driven(p) for p in range(5)],
            "pumps": [self.gpio["L"].driven(p) for p in range(2)],
        }

    def unmodelled(self) -> Dict[str, List[int]]:
        return {p.name: sorted(p.unmodelled) for p in self.peripherals if p.unmodelled}

    def symbol(self, name: str) -> int:
        return self.image.symbol(name)

    def read_u32(self, addr: int) -> int:
        return struct.unpack("<I", self.uc.mem_read(addr, 4))[0]
