/* The hardware abstraction: the only thing a port implements (port/<target>/hal_*.c).
 * Everything above it (core/) is portable C11 with no heap and no vendor library. */
#ifndef WBRD_HAL_H
#define WBRD_HAL_H
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "frame.h"

#define HAL_N_PWM 5

/* Clocks, UART (115200 8N1, interrupt-driven ring buffers), PWM, GPIO, ADC, 1 kHz tick,
 * the hardware watchdog. Reads (and clears) the reset cause first. On a clock failure it
 * stays on a working clock, sets up the UART only and never drives a motor output. */
void hal_init(void);
/* Why the chip last reset and how its clock came up (valid after hal_init): the
 * WBRD_RESET_* bits, the exception number of the fault that reset it (0 = none) and a
 * WBRD_CLOCK_* status (frame.h: the boot frame carries them). */
void hal_boot_info(wbrd_boot_t *out);
/* Milliseconds since hal_init (the 1 kHz SysTick count; wraps after 49 days). */
uint32_t hal_millis(void);
/* Next received byte, or -1 when the receive ring is empty. */
int hal_uart_getc(void);
/* Queue bytes for sending (drops what does not fit in the transmit ring). */
void hal_uart_write(const uint8_t *data, size_t n);
/* PWM period in counts (the 20 kHz carrier). */
uint32_t hal_pwm_period(void);
/* High time per PWM output in counts (0..period), direction pins (bit j = joint j+1
 * positive), pump outputs (bit 0 rear, bit 1 front; 1 = on). */
void hal_set_outputs(const uint32_t high[HAL_N_PWM], uint8_t dir_bits, uint8_t pumps);
/* Vacuum per cup in kPa * 256 below ambient; called once per millisecond tick. */
void hal_read_vacuum(uint16_t q8[2]);
/* Board inputs, raw (the core debounces the e-stop): the e-stop loop open (normally
 * closed: open or cut = stopped), a vacuum sensor at its rail (saturated), any other
 * board fault (the clock). */
bool hal_estop_open(void);
bool hal_sensor_saturated(void);
bool hal_fault_input(void);
/* Feed the hardware watchdog (only the main loop calls it, once per new millisecond). */
void hal_watchdog_feed(void);
/* Sleep until the next interrupt. */
void hal_idle(void);
#ifdef WBRD_TEST_HOOKS
/* Test builds only (never the TM4C1294 image): WBRD_TEST_FAULT = a HardFault, WBRD_TEST_HANG
 * = the main loop hangs (frame.h). After a hang reset, true and the ms from the injection to
 * the watchdog interrupt (board time). */
void hal_test_inject(uint8_t op);
bool hal_test_hang_ms(uint32_t *ms);
#endif

#endif
