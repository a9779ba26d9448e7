/* Reset handler and vector table for both Cortex-M ports: copy .data, zero .bss, enable
 * the FPU on an M4F hard-float build, call main.
 *
 * Every exception and interrupt without a handler of its own (NMI, HardFault, MemManage,
 * BusFault, UsageFault, SVCall, DebugMonitor, PendSV, every IRQ but UART0) enters
 * fault_entry: it moves SP to the top of RAM (a fault from a broken stack still runs),
 * notes the exception number in RAM that survives the reset (reset_note.c), drives the
 * outputs to the safe state (port_safe_outputs: register writes only, to peripherals the
 * port has clocked) and resets the chip (AIRCR.SYSRESETREQ). The watchdog interrupt
 * (IRQ 18, the first WDT0 time-out) does the same but waits for the watchdog's own reset
 * (its second time-out), so that the next boot reads RESC.WDT0. */
#include <stdint.h>

#include "cortexm_regs.h"
#include "reset_note.h"

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
extern int main(void);
void SysTick_Handler(void);
void UART0_Handler(void);
void fault_entry(void);
void fault_reset(uint32_t ipsr) __attribute__((noreturn, used));

__attribute__((naked)) void fault_entry(void)
{
    __asm volatile("ldr r0, =_estack\n\t"
                   "mov sp, r0\n\t"
                   "mrs r0, ipsr\n\t"
                   "b fault_reset\n\t"
                   ".ltorg");
}

void fault_reset(uint32_t ipsr)
{
    uint32_t vector = ipsr & 0x1FFu;
    port_safe_outputs();
    if (vector == 16u + IRQ_WDT0) {
        reset_note_set(RESET_NOTE_HANG, vector);
        for (;;) { /* outputs safe; the watchdog's second time-out resets the chip */
        }
    }
    reset_note_set(RESET_NOTE_FAULT, vector);
    SCB_AIRCR = AIRCR_VECTKEY | AIRCR_SYSRESETREQ;
    __asm volatile("dsb");
    for (;;) {
    }
}

void Reset_Handler(void)
{
    uint32_t *src = &_sidata;
    for (uint32_t *dst = &_sdata; dst < &_edata;)
        *dst++ = *src++;
    for (uint32_t *dst = &_sbss; dst < &_ebss;)
        *dst++ = 0;
#if defined(__ARM_FP)
    CPACR |= CPACR_CP10_CP11_FULL; /* before any floating-point instruction */
    __asm volatile("dsb\n\tisb");
#endif
    main();
    fault_entry();
}

/* 16 system exceptions + IRQ 0..113: every interrupt the TM4C1294NCPDT has (datasheet
 * table 2-9; the LM3S6965's are a subset). Only SysTick, UART0 (IRQ 5) and WDT0 (IRQ 18,
 * into fault_entry) are ever enabled. */
#define N_IRQ 114
#define F fault_entry
#define F8 F, F, F, F, F, F, F, F
__attribute__((section(".isr_vector"), used)) static void (*const vectors[16 + N_IRQ])(void) = {
    (void (*)(void))(&_estack), /* initial stack pointer */
    Reset_Handler,
    F,          /* NMI */
    F,          /* HardFault */
    F,          /* MemManage */
    F,          /* BusFault */
    F,          /* UsageFault */
    0, 0, 0, 0, /* reserved */
    F,          /* SVCall */
    F,          /* DebugMonitor */
    0,          /* reserved */
    F,          /* PendSV */
    SysTick_Handler,
    F, F, F, F, F,    /* IRQ 0-4: GPIO A-E */
    UART0_Handler,    /* IRQ 5 */
    F, F, F, F, F, F, /* IRQ 6-11 */
    F8, F8, F8, F8, F8, F8, F8, F8, F8, F8, F8, F8, /* IRQ 12-107 */
    F, F, F, F, F, F, /* IRQ 108-113 */
};
_Static_assert(sizeof vectors / sizeof vectors[0] == 16 + N_IRQ, "vector table covers every IRQ");
