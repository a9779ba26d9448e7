"""System control (TM4C1294NCPDT datasheet chapter 5; offsets and bits as in TI's
TivaWare ``inc/hw_sysctl.h``), base 0x400FE000.

Modelled:
- **Clock gating.** RCGCWD/GPIO/UART/ADC/PWM (0x600 + 4 n) gate each peripheral; PRxx
  (0xA00 + 4 n) reads ready one read after its RCGC bit is set (the firmware's wait loop
  is exercised). ``clocked(gate)`` is what the bus asks before every access: a peripheral
  whose clock is off or not yet ready faults (a bus fault, escalated to HardFault), as on
  silicon, and the access is recorded in ``gating_faults``.
- **Oscillators and PLL.** MOSCCTL (reset NOXTAL | PWRDN): clearing both starts the 25 MHz
  crystal, RIS.MOSCPUPRIS (bit 8) sets ``mosc_startup_s`` later, or never with a dead
  crystal (``crystal_ok = False``). PLLFREQ0/1 (MINT, MFRAC, N, Q, PLLPWR) and
  powering the PLL (PLLFREQ0.PLLPWR 0 -> 1) or RSCLKCFG.NEWFREQ with it powered start a
  lock on the values then in PLLFREQ0/1 and RSCLKCFG.PLLSRC: PLLSTAT.LOCK (and RIS.PLLLRIS, bit 6) ``pll_lock_s``
  later, or never (``pll_locks = False``, or a PLL source that is not running).
- **System clock** from RSCLKCFG: OSCSRC (PIOSC 16 MHz, MOSC 25 MHz) / (OSYSDIV + 1), or
  with USEPLL the VCO fin / ((Q + 1)(N + 1)) * (MINT + MFRAC / 1024) / (PSYSDIV + 1).
  Selecting a source that is not running (MOSC before MOSCPUPRIS, the PLL before LOCK) is
  recorded in ``clock_faults`` and leaves the clock where it was.
- **Memory timing.** MEMTIM0 (reset 0x00100010) takes effect on RSCLKCFG.MEMTIMU; every
  clock change and every update is checked against TI's table (FWS/EWS >= 0 at <= 16 MHz,
  1 / 40, 2 / 60, 3 / 80, 4 / 100, 5 / 120 MHz) and the must-be-one bits
  (SYSCTL_MEMTIM0_MB1 = 0x00100010); a departure is recorded in ``timing_faults``.
- **Reset cause.** RESC (0x05C) accumulates the causes of the resets (POR at power-on,
  SW for SYSRESETREQ, WDT0) until the firmware writes it; it survives every reset but
  power-on.

Not modelled: the low-frequency and hibernation oscillators, run/sleep/deep-sleep clock
gating differences (RCGC only), MOSC failure detection (MOSCCTL.CVAL), brown-out,
the PIOSC calibration, the software reset registers (SRxx)."""

from __future__ import annotations

from typing import Dict, List, Optional, Tuple

from .peripheral import Peripheral

RIS, IMC, MISC, RESC = 0x050, 0x054, 0x058, 0x05C
MOSCCTL, RSCLKCFG, MEMTIM0 = 0x07C, 0x0B0, 0x0C0
PLLFREQ0, PLLFREQ1, PLLSTAT = 0x160, 0x164, 0x168
RCGC = {"WD": 0x600, "GPIO": 0x608, "UART": 0x618, "ADC": 0x638, "PWM": 0x640}
PR = {name: off + 0x400 for name, off in RCGC.items()}  # 0xA00 + ...

RIS_MOSCPUPRIS = 1 << 8
RIS_PLLLRIS = 1 << 6
MOSCCTL_NOXTAL = 1 << 2
MOSCCTL_PWRDN = 1 << 3
RSCLKCFG_MEMTIMU = 1 << 31
RSCLKCFG_NEWFREQ = 1 << 30
RSCLKCFG_USEPLL = 1 << 28
PLLFREQ0_PLLPWR = 1 << 23
MEMTIM0_MB1 = 0x00100010
MEMTIM0_RESET = 0x00100010

RESC_EXT, RESC_POR, RESC_BOR, RESC_WDT0, RESC_SW, RESC_WDT1 = 0x01, 0x02, 0x04, 0x08, 0x10, 0x20
RESC_MOSCFAIL = 0x10000

PIOSC_HZ = 16e6
MOSC_HZ = 25e6  # the EK-TM4C1294XL's crystal
# TI's flash / EEPROM wait-state table (datasheet "Memory timing", SysCtlClockFreqSet)
WAIT_STATES = [(16e6, 0), (40e6, 1), (60e6, 2), (80e6, 3), (100e6, 4), (120e6, 5)]


def wait_states_needed(hz: float) -> Optional[int]:
    for limit, ws in WAIT_STATES:
        if hz <= limit + 1.0:
            return ws
    return None  # above 120 MHz: no valid timing


class SysCtl(Peripheral):
    name = "SYSCTL"
    base = 0x400FE000
    known = (
        {RIS, IMC, MISC, RESC, MOSCCTL, RSCLKCFG, MEMTIM0, PLLFREQ0, PLLFREQ1, PLLSTAT}
        | set(RCGC.values())
        | set(PR.values())
    )

    def __init__(self, chip, crystal_ok: bool = True, pll_locks: bool = True):
        self.chip = chip
        self.crystal_ok = crystal_ok
        self.pll_locks = pll_locks
        self.mosc_startup_s = 1e-3
        self.pll_lock_s = 0.2e-3
        self.resc = RESC_POR
        self.gating_faults: List[Tuple[float, str, int, str]] = []  # (t, peripheral, offset, r/w)
        self.clock_faults: List[Tuple[float, str]] = []
        self.timing_faults: List[Tuple[float, str]] = []
        super().__init__()

    def reset(self) -> None:
        super().reset()
        self.regs[MOSCCTL] = MOSCCTL_NOXTAL | MOSCCTL_PWRDN
        self.regs[MEMTIM0] = MEMTIM0_RESET
        self.memtim_active = MEMTIM0_RESET
        self.rcgc: Dict[str, int] = {name: 0 for name in RCGC}
        self.ready: Dict[str, int] = {name: 0 for name in RCGC}
        self.mosc_ready_at: Optional[float] = None
        self.pll_lock_at: Optional[float] = None
        self.sysclk_hz = PIOSC_HZ
        self.clock_source = "PIOSC"

    # ---------------------------------------------------------------- status
    def mosc_running(self) -> bool:
        return self.mosc_ready_at is not None and self.chip.now >= self.mosc_ready_at

    def pll_locked(self) -> bool:
        return self.pll_lock_at is not None and self.chip.now >= self.pll_lock_at

    def next_event(self) -> float:
        """The chip time of the next status change (the crystal up, the PLL locked)."""
        ts = [t for t in (self.mosc_ready_at, self.pll_lock_at) if t is not None and t > self.chip.now]
        return min(ts, default=float("inf"))

    def clocked(self, gate: Optional[Tuple[str, int]]) -> bool:
        if gate is None:
            return True
        reg, bit = gate
        return bool(self.rcgc[reg] >> bit & 1 and self.ready[reg] >> bit & 1)

    def pll_vco_hz(self) -> float:
        f0, f1 = self.reg(PLLFREQ0), self.reg(PLLFREQ1)
        mint, mfrac = f0 & 0x3FF, f0 >> 10 & 0x3FF
        n, q = f1 & 0x1F, f1 >> 8 & 0x1F
        return self._osc_hz(self.reg(RSCLKCFG) >> 24 & 0xF) / ((q + 1) * (n + 1)) * (mint + mfrac / 1024)

    def _osc_hz(self, sel: int) -> float:
        return {0: PIOSC_HZ, 3: MOSC_HZ}.get(sel, 0.0)

    def _source_running(self, sel: int) -> bool:
        return sel == 0 or (sel == 3 and self.mosc_running())

    # ---------------------------------------------------------------- registers
    def read(self, off: int, size: int) -> int:
        if off == RIS:
            return (RIS_MOSCPUPRIS if self.mosc_running() else 0) | (RIS_PLLLRIS if self.pll_locked() else 0)
        if off == PLLSTAT:
            return 1 if self.pll_locked() else 0
        if off == RESC:
            return self.resc
        for name, o in RCGC.items():
            if off == o:
                return self.rcgc[name]
        for name, o in PR.items():
            if off == o:
                value = self.ready[name]
                self.ready[name] = self.rcgc[name]  # ready one read after the gate opens
                return value
        if off == RSCLKCFG:
            return self.reg(off) & ~(RSCLKCFG_MEMTIMU | RSCLKCFG_NEWFREQ)
        return super().read(off, size)

    def write(self, off: int, size: int, value: int) -> None:
        now = self.chip.now
        if off == RESC:
            self.resc = value & self.resc  # write 0 clears a cause
            return
        for name, o in RCGC.items():
            if off == o:
                self.rcgc[name] = value
                self.ready[name] &= value  # a gate closed is not ready at once
                return
        if off in (RIS, PLLSTAT) or off in PR.values():
            return  # read-only
        was_powered = self.reg(PLLFREQ0) & PLLFREQ0_PLLPWR
        super().write(off, size, value)
        if off == PLLFREQ0:
            if not value & PLLFREQ0_PLLPWR:
                self.pll_lock_at = None  # powered down
            elif not was_powered:
                self._start_lock(self.reg(RSCLKCFG) >> 24 & 0xF, now)  # powered up: locks
        elif off == MOSCCTL:
            on = not value & (MOSCCTL_NOXTAL | MOSCCTL_PWRDN)
            if on and self.mosc_ready_at is None and self.crystal_ok:
                self.mosc_ready_at = now + self.mosc_startup_s
                self.chip.stop_cpu()  # a new event: the run loop plans its next run
            elif not on:
                self.mosc_ready_at = None
        elif off == MEMTIM0 and value & MEMTIM0_MB1 != MEMTIM0_MB1:
            self.timing_faults.append((now, f"MEMTIM0 = {value:#010x}: must-be-one bits 4, 20 clear"))
        elif off == RSCLKCFG:
            self._rsclkcfg(value, now)

    def _rsclkcfg(self, value: int, now: float) -> None:
        if value & RSCLKCFG_NEWFREQ and self.reg(PLLFREQ0) & PLLFREQ0_PLLPWR:
            self._start_lock(value >> 24 & 0xF, now)
        if value & RSCLKCFG_MEMTIMU:
            self.memtim_active = self.reg(MEMTIM0)
        if value & RSCLKCFG_USEPLL:
            if self.pll_locked():
                self._set_clock(self.pll_vco_hz() / ((value & 0x3FF) + 1), "PLL", now)
            else:
                self.clock_faults.append((now, "USEPLL set while the PLL is not locked"))
        else:
            osc = value >> 20 & 0xF
            if self._source_running(osc):
                self._set_clock(
                    self._osc_hz(osc) / ((value >> 10 & 0x3FF) + 1), {0: "PIOSC", 3: "MOSC"}[osc], now
                )
            else:
                self.clock_faults.append((now, f"OSCSRC {osc} selected while it is not running"))
        self._check_timing(now)

    def _start_lock(self, pllsrc: int, now: float) -> None:
        """PLLPWR set (or NEWFREQ with it set): the PLL (re)locks on the new values."""
        if self.pll_locks and self._source_running(pllsrc):
            self.pll_lock_at = now + self.pll_lock_s
            self.chip.stop_cpu()
        else:
            self.pll_lock_at = None

    def _set_clock(self, hz: float, source: str, now: float) -> None:
        if hz != self.sysclk_hz:
            self.chip.clock_changed(self.sysclk_hz, hz)
        self.sysclk_hz, self.clock_source = hz, source

    def _check_timing(self, now: float) -> None:
        need = wait_states_needed(self.sysclk_hz)
        fws, ews = self.memtim_active & 0xF, self.memtim_active >> 16 & 0xF
        if need is None or fws < need or ews < need:
            self.timing_faults.append(
                (
                    now,
                    f"{self.sysclk_hz / 1e6:.1f} MHz with FWS {fws}, EWS {ews} in force (TI's table: {need})",
                )
            )
