"""The unmodified TM4C1294 image (firmware/build/tm4c1294/wbrd_fw.elf) under the
instruction-set emulator, read at its registers and pins: the PWM0 compare values, output
enables and DIR pins for a range of duties, and every register access of a session
(boot, re-arm, commands, e-stop, watchdog trip) made to a clocked, modelled peripheral."""

import pytest
from tiva_host import TivaHost

from wbrd_bridge.protocol import encode_command, stop_frame

PERIOD = 6000  # counts of the 20 kHz carrier at 120 MHz (firmware/README.md, pin map)


def high_counts(duty: int) -> int:
    """The firmware's duty -> high time (core/board.c wbrd_pwm_outputs), written here again
    as the oracle: |duty| / 255 of the period, rounded."""
    return (abs(duty) * PERIOD + 127) // 255


@pytest.fixture(scope="module")
def host():
    h = TivaHost()
    h.chip.run(0.05)
    t = h.send(stop_frame(1))
    assert t is not None and not t.watchdog
    return h


DUTIES = [
    (0, 0, 0, 0, 0),
    (1, -1, 2, -2, 3),
    (10, -20, 30, -40, 255),
    (-255, 128, -127, 64, -1),
    (200, 200, -200, -200, 100),
]


@pytest.mark.parametrize("duty", DUTIES)
def test_pwm_compare_and_dir_pins(host, duty):
    seq = 2 + DUTIES.index(duty)
    t = host.send(encode_command(list(duty), (1, 0), seq))
    assert t is not None and t.seq == seq and t.duty == duty
    chip = host.chip
    assert chip.sysctl.sysclk_hz == 120e6
    for j, d in enumerate(duty):
        h = high_counts(d)
        assert chip.pwm0.load(j) == PERIOD - 1
        assert chip.pwm0.compare(j) == PERIOD - 1 - min(h, PERIOD - 1), j  # count-down: high from LOAD to CMP
        assert chip.pwm0.enabled(j) == (h > 0), j
        assert chip.pwm_high(j) == (min(h, PERIOD - 1) if h else 0), j  # at the pin (PF0-3, PG0)
    out = chip.outputs()
    assert out["dir"] == [1 if d > 0 else 0 for d in duty]  # PM0-4
    assert out["pumps"] == [1, 0]  # PL0, PL1


def test_every_access_is_to_a_clocked_modelled_peripheral():
    h = TivaHost()
    h.chip.run(0.05)
    h.send(stop_frame(1))
    h.send(encode_command([40, -40, 0, 0, 9], (0, 1), 2))
    h.chip.gpio["L"].external[2] = None  # the e-stop loop opens (debounced 5 ms) ...
    h.chip.run(0.02)
    t = h.send(encode_command([40, 0, 0, 0, 0], (0, 1), 3), run_s=0.02)
    assert t.estop and t.duty == (0,) * 5
    h.chip.gpio["L"].external[2] = 0  # ... closes, reset
    h.chip.run(0.02)
    t = h.send(encode_command([0] * 5, (1, 1), 4, enable=False, estop_reset=True), run_s=0.02)
    assert not t.estop
    h.chip.run(0.4)  # the link watchdog trips
    assert h.telemetry()[-1][1].watchdog
    chip = h.chip
    assert chip.sysctl.gating_faults == []  # no access to an unclocked (or not yet ready) block
    assert chip.faults == [] and chip.unmodelled() == {}
    assert chip.sysctl.timing_faults == [] and chip.sysctl.clock_faults == []  # TI's memory timing
    assert chip.adc0.pin_faults == [] and chip.uart0.baud_faults == []
    assert chip.sysctl.clock_source == "PLL" and chip.sysctl.sysclk_hz == 120e6


def test_uart0_runs_at_the_line_pace():
    """115200 baud 8N1 (10 bits a byte), as UART0 is programmed (IBRD/FBRD from the 120 MHz
    clock): the 14-byte command takes 1.215 ms on the line before the board can decode it,
    its 19-byte reply (protocol v3) 1.649 ms, so the reply's last byte leaves >= 2.86 ms (chip time)
    after the command's first; the firmware's own work adds little (< 1 ms)."""
    h = TivaHost()
    h.chip.run(0.05)
    h.send(stop_frame(1))
    chip = h.chip
    assert abs(chip.uart0.baud() / 115200 - 1) < 0.01
    t0 = chip.now
    chip.uart0.feed(encode_command([5, 0, 0, 0, 0], (1, 1), 2))
    chip.run(0.01)
    done = next(t for t, f in h.telemetry() if t > t0 and f.seq == 2) - t0  # its last byte out
    bits = 10 / 115200
    assert 33 * bits - 1e-6 <= done <= 33 * bits + 0.001, done
