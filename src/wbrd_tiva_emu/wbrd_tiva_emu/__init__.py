"""wbrd_tiva_emu: the board firmware's TM4C1294 image, executed.

``firmware/build/tm4c1294/wbrd_fw.elf`` -- the bytes a lab flashes -- runs under Unicorn
(QEMU's instruction-set emulator as a library; Thumb-2, M-class, Cortex-M4 CPU model) with
a TM4C1294NCPDT register model written from TI's register definitions (the datasheet and
the TivaWare headers: offsets, bits, reset values; no TI code). This is an ISA emulator with
a register model, not silicon: it shows what the image does with the registers it touches,
in the order it touches them, against the behaviour the datasheet states. It cannot show
analog behaviour, timing below an instruction, or anything the model leaves out.

Modules, one per part:
  elf        the image's loadable segments and symbols
  chip       one chip: memory map, the bus (clock-gating check on every access), chip time,
             reset (RESC kept), the run loop; ``outputs()``: what the pins drive
  cortexm    SysTick, NVIC, SCB as registers; exception entry / return, priorities, lockup
  regs       fast paths into Unicorn's C library (core registers, MMIO callbacks)
  sysctl     clock gating (RCGC / PR), crystal and PLL status (a dead crystal, a PLL that
             never locks), system clock, MEMTIM0 against TI's table, RESC
  gpio       ports A-Q (AHB): masked DATA, DIR, AFSEL, PCTL, DEN, pulls, AMSEL
  pwm        PWM0: generator actions -> high counts per output, ENABLE
  uart       UART0: FIFOs at the 115200-baud line's pace, interrupts, baud from the clock
  adc        ADC0: sample sequencers, processor trigger, analog-pin check
  watchdog   WDT0: LOCK, LOAD, interrupt then reset
  cups       the suction cups and vacuum sensors behind PL0/PL1 and AIN0/AIN1
  serve      the ``wbrd_tiva_emu`` executable: UART0 on a pty in real time

**Modelled** (details in each module's docstring): every register the firmware uses, with
clock gating as on silicon (an access to a block whose RCGC bit is off, or whose PR bit is
not yet set, is dropped and faults: bus fault -> HardFault; ``SysCtl.gating_faults``);
the crystal start-up and PLL lock with their failure cases; the system clock the firmware
selects (PIOSC 16 MHz, MOSC 25 MHz, PLL up to 120 MHz) and the flash/EEPROM timing in force
for it (``SysCtl.timing_faults``); RESC across resets (power-on, SYSRESETREQ, WDT0);
SysTick, the NVIC's enables, pending and priorities, exception entry and return with IPSR,
HardFault escalation, lockup; WDT0's two-stage time-out; UART0 bytes in and out at the line's
rate, garbled when the UART's baud is off by more than 2.5 % (``Uart0.baud_faults``); ADC0
readings from the cup model; the pins' drive (DIR/DEN/AFSEL/PCTL) and external levels (the
e-stop loop on PL2). Any access to an address or a register offset the model does not know
is recorded (``Chip.unmodelled()``, ``Chip.faults``), so a test can require none.

**Not modelled**: cycle timing (one cycle per instruction; no wait states, bus stalls or
pipeline; runs ending early count no time, see ``chip``), the FPU's lazy stacking, MPU,
the process stack, BASEPRI/FAULTMASK, priority grouping, debug (DWT/ITM/FPB, halting, WDT
stall), power modes beyond WFI, the low-frequency and hibernation clocks, MOSC failure
detection, brown-out, GPIO interrupts and pad electricals, PWM counters/dead-band/faults,
ADC conversion time and averaging, UART break/parity errors/DMA, WDT1, every peripheral the
firmware does not use (an access to one faults and is recorded).
"""
