/* What the port shares between a fault (or watchdog) handler and the next boot: a note in
 * SRAM that the startup code neither copies nor zeroes (.noinit), and the safe-output
 * routine each port implements. The reset cause itself is the chip's RESC register
 * (System Control offset 0x05C on the TM4C1294 and the LM3S6965). */
#ifndef WBRD_RESET_NOTE_H
#define WBRD_RESET_NOTE_H
#include <stdint.h>

#include "frame.h"

#define RESET_NOTE_FAULT 0x46415554u /* "FAUT": the fault handler reset the chip */
#define RESET_NOTE_HANG 0x48414E47u  /* "HANG": the watchdog interrupt ran (first time-out) */

/* Note what is about to reset the chip, with the SysTick ms count at that moment. */
void reset_note_set(uint32_t kind, uint32_t vector);
/* Read RESC and the note, clear both (RESC &= ~read, as TI's SysCtlResetCauseClear), and
 * map them to the boot frame's cause bits and vector; *note_ms: the note's ms count. */
void reset_cause_take(wbrd_boot_t *out, uint32_t *note_ms);

/* Port: PWM outputs off, DIR low, pumps holding, by register writes only, touching only
 * peripherals whose clock is on and ready (checked in System Control first), so it cannot
 * fault; callable from any handler with any SP. */
void port_safe_outputs(void);

#endif
