/* Cortex-M3/M4 core registers used by both ports. Source: ARMv7-M Architecture Reference
 * Manual (DDI 0403), section B3.3 "The system timer, SysTick" (SYST_CSR/RVR/CVR),
 * B3.4 "Nested Vectored Interrupt Controller" (NVIC_ISERn), B3.2.20 "Coprocessor Access
 * Control Register, CPACR"; the same addresses in the TM4C1294NCPDT datasheet (SPMS433),
 * chapter 3 "Cortex-M4 Peripherals". */
#ifndef WBRD_CORTEXM_REGS_H
#define WBRD_CORTEXM_REGS_H
#include <stdint.h>

#define REG32(addr) (*(volatile uint32_t *)(addr))

#define SYST_CSR REG32(0xE000E010u)        /* B3.3.3: bit 0 ENABLE, 1 TICKINT, 2 CLKSOURCE (1 = core) */
#define SYST_RVR REG32(0xE000E014u)        /* B3.3.4: reload value, 24 bits */
#define SYST_CVR REG32(0xE000E018u)        /* B3.3.5: current value, write clears */
#define SYST_CSR_ENABLE (1u << 0)
#define SYST_CSR_TICKINT (1u << 1)
#define SYST_CSR_CLKSOURCE (1u << 2)

#define NVIC_ISER0 REG32(0xE000E100u)      /* B3.4.4: bit n enables IRQ n */
#define NVIC_IPR(n) (*(volatile uint8_t *)(0xE000E400u + (n))) /* B3.4.9: IRQ n priority byte, 0 = highest */
#define SCB_SHPR3 REG32(0xE000ED20u)       /* B3.2.12: bits 31:24 SysTick priority */
#define SCB_AIRCR REG32(0xE000ED0Cu)       /* B3.2.6: write VECTKEY | SYSRESETREQ to reset the chip */
#define AIRCR_VECTKEY (0x05FAu << 16)
#define AIRCR_SYSRESETREQ (1u << 2)
#define PRIO_LOW 0x40u                     /* SysTick, UART0; WDT0 stays at 0 and preempts them */
#define CPACR REG32(0xE000ED88u)           /* B3.2.20: CP10, CP11 full access = bits 20-23 */
#define CPACR_CP10_CP11_FULL (0xFu << 20)

#define IRQ_UART0 5u                       /* UART0 is interrupt 5 on the TM4C1294 and the LM3S6965 */
#define IRQ_WDT0 18u                       /* the watchdog(s): interrupt 18 on both */

static inline void cpu_wfi(void) { __asm volatile("wfi"); }
static inline void cpu_irq_disable(void) { __asm volatile("cpsid i" ::: "memory"); }
static inline void cpu_irq_enable(void) { __asm volatile("cpsie i" ::: "memory"); }

#endif
