/* Watchdog timer 0, the same block on the TM4C1294 (datasheet chapter 18, TivaWare
 * hw_watchdog.h) and the LM3S6965 (QEMU models it: hw/watchdog/cmsdk-apb-watchdog.c,
 * "luminary-watchdog"), base 0x40000000, IRQ 18. WDT0 counts the system clock; it needs no
 * WRC wait (only WDT1 does). Interrupt on the first time-out, reset on the second. */
#ifndef WBRD_WDT0_H
#define WBRD_WDT0_H
#include <stdint.h>

#include "cortexm_regs.h"

#define WDT0_BASE 0x40000000u
#define WDT_LOAD REG32(WDT0_BASE + 0x000u)
#define WDT_VALUE REG32(WDT0_BASE + 0x004u)
#define WDT_CTL REG32(WDT0_BASE + 0x008u)  /* bit 0 INTEN, 1 RESEN, 2 INTTYPE (0 = normal IRQ) */
#define WDT_ICR REG32(WDT0_BASE + 0x00Cu)  /* any write: clear the interrupt, reload from LOAD */
#define WDT_RIS REG32(WDT0_BASE + 0x010u)
#define WDT_TEST REG32(WDT0_BASE + 0x418u) /* bit 8 STALL: stop counting while the debugger halts the core */
#define WDT_LOCK REG32(WDT0_BASE + 0xC00u) /* 0x1ACCE551 unlocks; any other value locks */
#define WDT_CTL_INTEN (1u << 0)
#define WDT_CTL_RESEN (1u << 1)
#define WDT_TEST_STALL (1u << 8)
#define WDT_UNLOCK 0x1ACCE551u

/* Unlock, LOAD = load, TEST.STALL, CTL.RESEN then CTL.INTEN (starts counting), lock; IRQ 18
 * enabled at the highest priority (the port has clocked WDT0 first). */
void wdt0_start(uint32_t load);
/* Unlock, write ICR (reload), lock. */
void wdt0_feed(void);

#endif
