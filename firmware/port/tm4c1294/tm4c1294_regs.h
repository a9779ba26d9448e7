/* TM4C1294NCPDT registers this port uses, written from the datasheet (TI SPMS433) and
 * checked against TI's TivaWare headers (inc/hw_sysctl.h, hw_watchdog.h, hw_gpio.h,
 * hw_pwm.h: addresses and field values), not copied from a vendor SDK. Chapter and
 * register names as in the datasheet. NOT yet checked on silicon. */
#ifndef WBRD_TM4C1294_REGS_H
#define WBRD_TM4C1294_REGS_H
#include "cortexm_regs.h"

/* Chapter 5 "System Control", base 0x400FE000 (register map table 5-9). */
#define SYSCTL_BASE 0x400FE000u
#define SYSCTL_RIS REG32(SYSCTL_BASE + 0x050u)      /* bit 8 MOSCPUPRIS: MOSC powered up */
#define SYSCTL_RESC REG32(SYSCTL_BASE + 0x05Cu)     /* reset cause (read in ../cortexm/reset_note.c) */
#define SYSCTL_MOSCCTL REG32(SYSCTL_BASE + 0x07Cu)  /* bit 2 NOXTAL, bit 3 PWRDN, bit 4 OSCRNG (>10 MHz) */
#define SYSCTL_RSCLKCFG REG32(SYSCTL_BASE + 0x0B0u) /* 31 MEMTIMU, 30 NEWFREQ, 28 USEPLL, 27:24 PLLSRC, 23:20 OSCSRC, 9:0 PSYSDIV */
#define SYSCTL_MEMTIM0 REG32(SYSCTL_BASE + 0x0C0u)  /* 25:22 EBCHT, 21 EBCE, 19:16 EWS, 9:6 FBCHT, 5 FBCE, 3:0 FWS; 20, 4 must be one */
#define SYSCTL_PLLFREQ0 REG32(SYSCTL_BASE + 0x160u) /* 23 PLLPWR, 19:10 MFRAC, 9:0 MINT */
#define SYSCTL_PLLFREQ1 REG32(SYSCTL_BASE + 0x164u) /* 12:8 Q, 4:0 N */
#define SYSCTL_PLLSTAT REG32(SYSCTL_BASE + 0x168u)  /* bit 0 LOCK */
#define SYSCTL_RIS_MOSCPUPRIS (1u << 8)
#define SYSCTL_MOSCCTL_NOXTAL (1u << 2)
#define SYSCTL_MOSCCTL_PWRDN (1u << 3)
#define SYSCTL_MOSCCTL_OSCRNG (1u << 4)
#define SYSCTL_RSCLKCFG_MEMTIMU (1u << 31)
#define SYSCTL_RSCLKCFG_NEWFREQ (1u << 30)
#define SYSCTL_RSCLKCFG_USEPLL (1u << 28)
#define SYSCTL_RSCLKCFG_PLLSRC_M (0xFu << 24)
#define SYSCTL_RSCLKCFG_PLLSRC_MOSC (3u << 24)
#define SYSCTL_RSCLKCFG_OSCSRC_M (0xFu << 20)
#define SYSCTL_RSCLKCFG_OSCSRC_MOSC (3u << 20)
#define SYSCTL_RSCLKCFG_PSYSDIV_M 0x3FFu
#define SYSCTL_PLLFREQ0_PLLPWR (1u << 23)
#define SYSCTL_PLLSTAT_LOCK 1u
/* MEMTIM0 rows (TI's flash/EEPROM timing table, SysCtlClockFreqSet): MB1 = 0x00100010 in all.
 *   <= 16 MHz  FBCHT = EBCHT = 0.5 (0), FBCE = EBCE = 1, FWS = EWS = 0       0x00300030
 *   <= 40 MHz  FBCHT = EBCHT = 1.5 (2), FWS = EWS = 1                         0x00910091
 *   <= 120 MHz FBCHT = EBCHT = 3.5 (6), FWS = EWS = 5                         0x01950195
 * (TI's driverlib table ORs FBCHT_1_5 twice in its 40 MHz row, leaving EBCHT 0.5 there:
 * 0x00110091; this port writes the EEPROM the same 1.5 as the flash, the slower timing.) */
#define MEMTIM0_16MHZ 0x00300030u
#define MEMTIM0_40MHZ 0x00910091u
#define MEMTIM0_120MHZ 0x01950195u
#define SYSCTL_RCGCWD REG32(SYSCTL_BASE + 0x600u)   /* bit 0 WDT0 */
#define SYSCTL_PRWD REG32(SYSCTL_BASE + 0xA00u)
#define SYSCTL_RCGCGPIO REG32(SYSCTL_BASE + 0x608u) /* bit n: port A B C D E F G H J K L M N P Q */
#define SYSCTL_RCGCUART REG32(SYSCTL_BASE + 0x618u)
#define SYSCTL_RCGCADC REG32(SYSCTL_BASE + 0x638u)
#define SYSCTL_RCGCPWM REG32(SYSCTL_BASE + 0x640u)
#define SYSCTL_PRGPIO REG32(SYSCTL_BASE + 0xA08u)   /* peripheral ready, same bits */
#define SYSCTL_PRUART REG32(SYSCTL_BASE + 0xA18u)
#define SYSCTL_PRADC REG32(SYSCTL_BASE + 0xA38u)
#define SYSCTL_PRPWM REG32(SYSCTL_BASE + 0xA40u)
#define GPIO_BIT_A 0u
#define GPIO_BIT_E 4u
#define GPIO_BIT_F 5u
#define GPIO_BIT_G 6u
#define GPIO_BIT_L 10u
#define GPIO_BIT_M 11u

/* Chapter 10 "General-Purpose Input/Outputs (GPIOs)": AHB apertures (table 10-6). */
#define GPIO_A 0x40058000u
#define GPIO_E 0x4005C000u
#define GPIO_F 0x4005D000u
#define GPIO_G 0x4005E000u
#define GPIO_J 0x40060000u
#define GPIO_L 0x40062000u
#define GPIO_M 0x40063000u
#define GPIO_DATA(p) REG32((p) + 0x3FCu)  /* GPIODATA with address mask bits 9:2 all set */
#define GPIO_DATA_BITS(p, m) REG32((p) + ((m) << 2)) /* GPIODATA touching only the pins in mask m */
#define GPIO_DIR(p) REG32((p) + 0x400u)
#define GPIO_AFSEL(p) REG32((p) + 0x420u)
#define GPIO_PUR(p) REG32((p) + 0x510u)
#define GPIO_DEN(p) REG32((p) + 0x51Cu)
#define GPIO_AMSEL(p) REG32((p) + 0x528u)
#define GPIO_PCTL(p) REG32((p) + 0x52Cu)  /* 4 bits per pin: the alternate function (table 26-5) */

/* Chapter 16 "UART": UART0 registers in ../cortexm/uart0.h; UARTCC (clock source, 0 =
 * system clock) at offset 0xFC8. PA0 U0Rx, PA1 U0Tx: PCTL value 1. */
#define UART0_CC REG32(0x4000C000u + 0xFC8u)

/* Chapter 23 "Pulse Width Modulator (PWM)", PWM0 base 0x40028000 (table 23-4). */
#define PWM0_BASE 0x40028000u
#define PWM_ENABLE REG32(PWM0_BASE + 0x008u)       /* bit n: MnPWMn output enable */
#define PWM_GEN_CTL(g) REG32(PWM0_BASE + 0x040u + 0x40u * (g))  /* bit 0 ENABLE; count-down mode */
#define PWM_GEN_LOAD(g) REG32(PWM0_BASE + 0x050u + 0x40u * (g))
#define PWM_GEN_CMPA(g) REG32(PWM0_BASE + 0x058u + 0x40u * (g))
#define PWM_GEN_CMPB(g) REG32(PWM0_BASE + 0x05Cu + 0x40u * (g))
#define PWM_GEN_GENA(g) REG32(PWM0_BASE + 0x060u + 0x40u * (g))
#define PWM_GEN_GENB(g) REG32(PWM0_BASE + 0x064u + 0x40u * (g))
#define PWM_CC REG32(PWM0_BASE + 0xFC8u)           /* bit 8 USEPWM (divider), 2:0 PWMDIV */
#define PWM_GENA_LOAD_HIGH_CMPAD_LOW ((3u << 2) | (2u << 6))   /* ACTLOAD = 1, ACTCMPAD = 0 */
#define PWM_GENB_LOAD_HIGH_CMPBD_LOW ((3u << 2) | (2u << 10))  /* ACTLOAD = 1, ACTCMPBD = 0 */

/* Chapter 15 "Analog-to-Digital Converter (ADC)", ADC0 base 0x40038000 (table 15-9). */
#define ADC0_BASE 0x40038000u
#define ADC_ACTSS REG32(ADC0_BASE + 0x000u)   /* bit n: sample sequencer n active */
#define ADC_RIS REG32(ADC0_BASE + 0x004u)
#define ADC_ISC REG32(ADC0_BASE + 0x00Cu)
#define ADC_EMUX REG32(ADC0_BASE + 0x014u)    /* 4 bits per sequencer; 0 = processor trigger */
#define ADC_PSSI REG32(ADC0_BASE + 0x028u)    /* bit n: start sequencer n */
#define ADC_SSMUX1 REG32(ADC0_BASE + 0x060u)  /* 4 bits per step: the AIN number */
#define ADC_SSCTL1 REG32(ADC0_BASE + 0x064u)  /* 4 bits per step: D, END, IE, TS */
#define ADC_SSFIFO1 REG32(ADC0_BASE + 0x068u)
#define ADC_CC REG32(ADC0_BASE + 0xFC8u)      /* CS 3:0: 1 = PIOSC (16 MHz) */

#endif
