"""The register model itself can fail: a few instructions run from SRAM at power-on (before
the firmware sets anything up) make the departures the model must catch, and the chip must
answer them as silicon would: a store to PWM0 with its clock gated is a bus fault (HardFault:
the firmware's handler makes the outputs safe and resets the chip), a MEMTIM0 without its
must-be-one bits and a switch to an unlocked PLL are recorded."""

from tiva_host import TivaHost

from wbrd_bridge.protocol import CLOCK_OK, RESET_FAULT, RESET_POWER_ON, Boot
from wbrd_tiva_emu.sysctl import RESC_SW

# arm-none-eabi-as -mthumb:
#   ldr r0, =0x400FE0C0 ; ldr r1, =0x01850185 ; str r1, [r0]   MEMTIM0, bits 4 and 20 clear
#   ldr r0, =0x400FE0B0 ; ldr r1, =0x10000003 ; str r1, [r0]   RSCLKCFG: USEPLL, PLL off
#   ldr r0, =0x40028008 ; movs r1, #1 ; str r1, [r0]            PWM0 ENABLE, PWM0 unclocked
#   b .                                                         (then the literal pool)
SNIPPET = bytes.fromhex("044805490160054805490160054801210160fee7c0e00f4085018501b0e00f400300001008800240")
AT = 0x20030000


def test_gated_access_faults_and_departures_are_recorded():
    h = TivaHost()
    chip = h.chip
    chip.uc.mem_write(AT, SNIPPET)
    chip.inject_pc(AT)
    boot = h.run_until_frame(Boot, 0.5)
    gating = chip.sysctl.gating_faults
    assert gating and gating[0][1:] == ("PWM0", 0x008, "write")
    assert chip.faults and "PWM0" in chip.faults[0][1]  # the bus fault, escalated to HardFault
    assert any("must-be-one" in why for _, why in chip.sysctl.timing_faults)
    assert any("USEPLL" in why for _, why in chip.sysctl.clock_faults)
    assert chip.resets[1][1] == RESC_SW  # the firmware's fault handler reset the chip
    # RESC still holds POR (the firmware had not read and cleared it yet) and gains SW
    assert boot is not None and boot[1] == Boot(RESET_FAULT | RESET_POWER_ON, 3, CLOCK_OK)
