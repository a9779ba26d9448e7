/* The HAL functions both Cortex-M ports implement the same way: the 1 kHz SysTick count,
 * UART0 through its rings, WFI, feeding WDT0. */
#include "cortexm_regs.h"
#include "hal.h"
#include "systick.h"
#include "uart0.h"
#include "wdt0.h"

uint32_t hal_millis(void) { return systick_millis(); }
int hal_uart_getc(void) { return uart0_getc(); }
void hal_uart_write(const uint8_t *data, size_t n) { uart0_write(data, n); }
void hal_idle(void) { cpu_wfi(); }
void hal_watchdog_feed(void) { wdt0_feed(); }
