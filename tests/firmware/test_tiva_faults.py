"""Faults on the unmodified TM4C1294 image under the instruction-set emulator, in chip time
(no host in the loop), against the behaviour firmware/README.md states ("Fail-safe
mechanics"): an injected HardFault or a corrupted PC -> the safe outputs within 45
instructions of the exception entry, then a software reset whose cause the next boot frame
reports (fault, exception 3); a hung main loop -> WDT0's interrupt makes the outputs safe
one ``hw_watchdog_stage`` (100 ms) after the last feed and its second time-out resets the
chip (watchdog, exception 34); a dead crystal or a PLL that never locks -> the board still
boots on PIOSC, reports the clock fault, clocks no PWM and drives no motor output."""

import pytest
from tiva_host import TivaHost

from wbrd_bridge.protocol import (
    CLOCK_NO_CRYSTAL,
    CLOCK_NO_PLL_LOCK,
    CLOCK_OK,
    RESET_FAULT,
    RESET_POWER_ON,
    RESET_WATCHDOG,
    Boot,
    Telemetry,
    encode_command,
    stop_frame,
)
from wbrd_common import config as cfg
from wbrd_tiva_emu.sysctl import RESC_SW, RESC_WDT0

SAFE = {"pwm": [0] * 5, "dir": [0] * 5, "pumps": [1, 1]}
SAFE_WITHIN_INSTRUCTIONS = 45  # firmware/README.md: the last safe-output store after the entry
FIGURES = {}


def driving(trace=False, **kw) -> TivaHost:
    """A booted, armed board driving every joint with both pumps off."""
    h = TivaHost(trace=trace, **kw)
    h.chip.run(0.05)
    h.send(stop_frame(1))
    t = h.send(encode_command([100, -100, 50, -50, 200], (0, 0), 2))
    assert t.duty == (100, -100, 50, -50, 200)
    out = h.chip.outputs()
    assert out["pwm"] != [0] * 5 and out["dir"] == [1, 0, 1, 0, 1] and out["pumps"] == [0, 0]
    return h


def snapshot_at_reset(h: TivaHost) -> list:
    """[(chip time, RESC cause, outputs, instructions executed)] at each reset, just before it."""
    seen = []
    chip = h.chip
    chip.before_reset.append(lambda cause: seen.append((chip.now, cause, chip.outputs(), chip.icount)))
    return seen


def last_safe_store(h: TivaHost, since: int, until: int) -> int:
    """Instructions from ``since`` to the last store to PWM0, GPIO M or GPIO L (the safe
    state) up to ``until``."""
    stores = [w for w in h.chip.writes if since < w[0] <= until and w[2] in ("PWM0", "GPIOM", "GPIOL")]
    assert stores, "no safe-output store"
    return stores[-1][0] - since


@pytest.mark.parametrize("how", ["hardfault", "bad_pc"])
def test_fault_makes_outputs_safe_then_resets_with_cause(how):
    h = driving(trace=True)
    at_reset = snapshot_at_reset(h)
    chip = h.chip
    chip.run(0.0005)
    start = chip.icount
    if how == "hardfault":
        chip.inject_hardfault()
    else:
        chip.inject_pc(0xDEAD0000)  # a corrupted PC: the fetch faults (HardFault)
    got = h.run_until_frame(Boot, 0.05)
    assert at_reset and at_reset[0][1] == RESC_SW
    n = last_safe_store(h, start, at_reset[0][3])
    FIGURES[f"fault_to_safe_instructions[{how}]"] = n
    assert n <= SAFE_WITHIN_INSTRUCTIONS, n
    assert at_reset[0][2] == SAFE  # what the pins held when the chip reset
    assert got is not None, "no boot frame after the fault"
    _, boot = got
    assert boot == Boot(RESET_FAULT, 3, CLOCK_OK)  # fault, HardFault
    t = h.run_until_frame(Telemetry, 0.05)[1]
    assert t.watchdog and t.duty == (0,) * 5 and t.pumps == (1, 1)
    assert chip.outputs() == SAFE


def test_hung_main_loop_is_reset_by_wdt0():
    stage = float(cfg.load_param_file(cfg.config_dir() / "bridge.yaml", "wbrd_board")["hw_watchdog_stage"])
    h = driving()
    at_reset = snapshot_at_reset(h)
    chip = h.chip
    chip.run(0.0005, until=lambda: chip.sleeping)
    hang = 0x20030000  # "b ." in free SRAM: the main loop spins there, interrupts on
    chip.uc.mem_write(hang, b"\xfe\xe7")
    t0 = chip.now
    chip.inject_pc(hang)
    assert chip.run(2 * stage + 0.05, until=lambda: 34 in chip.scs.active)
    t_safe = chip.now - t0
    assert chip.outputs() == SAFE
    got = h.run_until_frame(Boot, stage + 0.05)
    assert got is not None, "no reset"
    t_reset = at_reset[0][0] - t0
    FIGURES["hang_to_safe_s"], FIGURES["hang_to_reset_s"] = t_safe, t_reset
    assert 0.95 * stage <= t_safe <= stage + 0.002, t_safe  # one stage after the last feed (<= 1 ms before)
    assert 1.95 * stage <= t_reset <= 2 * stage + 0.002, t_reset
    assert at_reset[0][1] == RESC_WDT0 and at_reset[0][2] == SAFE
    assert got[1] == Boot(RESET_WATCHDOG, 34, CLOCK_OK)


@pytest.mark.parametrize("fault", ["dead_crystal", "pll_never_locks"])
def test_clock_fault_no_hang_reported_nothing_driven(fault):
    kw = {"crystal_ok": False} if fault == "dead_crystal" else {"pll_locks": False}
    h = TivaHost(**kw)
    chip = h.chip
    got = h.run_until_frame(Boot, 2.0)
    assert got is not None, "no boot frame: the board hung"
    t_boot, boot = got
    FIGURES[f"boot_s[{fault}]"] = t_boot
    assert boot == Boot(RESET_POWER_ON, 0, CLOCK_NO_CRYSTAL if fault == "dead_crystal" else CLOCK_NO_PLL_LOCK)
    assert chip.sysctl.clock_source == "PIOSC" and chip.sysctl.sysclk_hz == 16e6
    h.send(stop_frame(1))
    t = h.send(encode_command([100, -100, 50, -50, 200], (0, 0), 2))
    assert t.fault and t.duty == (0,) * 5 and t.pumps == (1, 1)
    assert not chip.sysctl.rcgc["PWM"] & 1  # PWM0 never clocked
    for port, pin in chip.PWM_PINS:
        assert chip.gpio[port].driven(pin) is None and chip.gpio[port].function(pin) is None
    assert chip.outputs() == SAFE  # no PWM, DIR low, pumps holding
    assert chip.sysctl.clock_faults == [] and chip.sysctl.timing_faults == []  # stayed on a working clock
    assert chip.sysctl.gating_faults == [] and chip.faults == []
    assert chip.uart0.baud_faults == []  # UART0 programmed for the 16 MHz it runs on


def teardown_module(module):
    if FIGURES:
        print("\ntiva fault figures:", {k: round(v, 4) for k, v in FIGURES.items()})
