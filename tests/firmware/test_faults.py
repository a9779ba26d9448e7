"""Faults in the firmware itself, in QEMU (lm3s6965evb) through the serial link: an injected
HardFault and an injected main-loop hang (the QEMU image's test frame, firmware/core/frame.h
WBRD_TEST_HOOKS; the TM4C1294 image has no such frame, checked below) reset the chip, and the
next boot reports why in its boot frame, before the power-on telemetry (watchdog tripped,
every PWM 0, both pumps holding). The hang is caught by WDT0 (QEMU models the Stellaris
watchdog): its interrupt makes the outputs safe after one time-out (hw_watchdog_stage in
config/bridge.yaml, checked to 10 % in board time), its second time-out resets the chip."""

import shutil
import subprocess
import time

import pytest
from boards import TEST_FAULT, TEST_HANG, TM4C_ELF, Link, Qemu, hook_frame, need

from wbrd_bridge.board import board_params
from wbrd_bridge.protocol import RESET_FAULT, RESET_WATCHDOG, Boot, encode_cap, encode_command, stop_frame
from wbrd_common import config as cfg

HW_STAGE_S = float(cfg.load_param_file(cfg.config_dir() / "bridge.yaml", "wbrd_board")["hw_watchdog_stage"])


@pytest.fixture(params=["shift=auto"])
def qemu(request, tmp_path):
    q = Qemu(tmp_path, icount=request.param)
    link = Link(q.fd)
    link.read(0.15)
    yield link
    q.close()


def driving(link: Link) -> None:
    """Re-arm and drive: duty on, the rear pump off (so 'pumps holding' after the reset shows)."""
    link.exchange(stop_frame(1))
    t = link.exchange(encode_command([120, -80, 0, 0, 40], (0, 1), 2))
    assert t.duty == (120, -80, 0, 0, 40) and t.pumps == (0, 1) and not t.watchdog


def wait_boot(link: Link, n: int, limit_s: float = 2.0) -> float:
    """Host time at which the n-th boot frame arrived."""
    end = time.monotonic() + limit_s
    while len(link.boots) < n and time.monotonic() < end:
        link.read(0.005)
    assert len(link.boots) >= n, f"no reset within {limit_s} s (boots: {link.boots})"
    return link.boots[n - 1][0]


def after_reset(link: Link) -> None:
    """The power-on telemetry after the reset: nothing driven, pumps holding, re-arm needed."""
    (_, t), *_ = link.read(0.15)
    assert t.watchdog and t.seq == 0 and t.duty == (0,) * 5 and t.pumps == (1, 1)
    t = link.exchange(stop_frame(7))
    assert not t.watchdog and t.seq == 7


def test_hardfault_resets_and_reports_the_fault(qemu):
    driving(qemu)
    n = len(qemu.boots)  # power-on, re-arm
    t0 = qemu.send(hook_frame(TEST_FAULT))
    at = wait_boot(qemu, n + 1)
    boot = qemu.boots[n][1]
    assert boot.cause & RESET_FAULT and boot.vector == 3 and boot.clock == 0, boot
    print(f"\nHardFault -> boot frame after {(at - t0) * 1e3:.1f} ms host time: {boot.describe()}")
    after_reset(qemu)
    assert qemu.boots[-1][1] == boot  # repeated before the re-arm reply


def test_a_reset_mid_walk_brings_the_compiled_cap_back_and_says_so(qemu):
    """The run-time cap after a chip reset (protocol.py: back to the compiled cap, reported):
    cap 80 while driving, a HardFault resets the chip; the boot frame comes first, then every
    telemetry reports the compiled cap (config/bridge.yaml wbrd_board.duty_cap) with the
    watchdog tripped (nothing driven), so a bridge that asked for 80 re-sends it before any
    enable = 1 frame; re-sent, it clips again."""
    compiled = board_params()["duty_cap"]
    driving(qemu)
    t = qemu.exchange(encode_cap(80))
    assert t.duty_cap == 80 and t.duty[0] == 80
    n = len(qemu.boots)
    qemu.send(hook_frame(TEST_FAULT))
    wait_boot(qemu, n + 1)
    after = qemu.read(0.15)
    assert after and all(t.duty_cap == compiled and t.watchdog and t.duty == (0,) * 5 for _, t in after)
    qemu.exchange(stop_frame(7))
    assert qemu.exchange(encode_cap(80)).duty_cap == 80
    t = qemu.exchange(encode_command([120, -80, 0, 0, 40], (0, 1), 8))
    assert t.duty == (80, -80, 0, 0, 40) and t.duty_cap == 80


def test_main_loop_hang_resets_by_the_watchdog(qemu):
    driving(qemu)
    n = len(qemu.boots)
    t0 = qemu.send(hook_frame(TEST_HANG))
    at = wait_boot(qemu, n + 1)
    boot = qemu.boots[n][1]
    assert boot.cause & RESET_WATCHDOG and boot.vector == 16 + 18, boot  # the WDT0 interrupt ran first
    qemu.read(0.05)
    (stage_ms,) = qemu.hang_ms  # board time from the hang to the watchdog interrupt
    print(
        f"\nhang -> watchdog interrupt after {stage_ms} ms board time (spec {HW_STAGE_S * 1e3:.0f}), "
        f"reset seen after {(at - t0) * 1e3:.1f} ms host time: {boot.describe()}"
    )
    assert 0.9 * HW_STAGE_S * 1e3 <= stage_ms <= 1.1 * HW_STAGE_S * 1e3
    after_reset(qemu)


def test_the_tm4c1294_image_has_no_test_frame():
    need(TM4C_ELF.exists(), f"{TM4C_ELF} not built")
    need(shutil.which("arm-none-eabi-nm") is not None, "arm-none-eabi-nm not installed")
    syms = subprocess.run(
        ["arm-none-eabi-nm", str(TM4C_ELF)], capture_output=True, text=True, check=True
    ).stdout
    assert "fault_entry" in syms and "port_safe_outputs" in syms and "wdt0_feed" in syms
    assert "hal_test_inject" not in syms and "wbrd_encode_test" not in syms


def test_boot_frame_describes_itself():
    assert Boot(RESET_FAULT, 3).describe() == "reset cause: fault (exception 3: HardFault); clock: ok"
    assert (
        Boot(0x88, 34, 2).describe()
        == "reset cause: watchdog (main loop hung), unknown (reset-cause register read 0) "
        "(exception 34: watchdog interrupt); clock: PLL did not lock"
    )
