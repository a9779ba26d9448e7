/* HAL for the EK-TM4C1294XL LaunchPad (TM4C1294NCPDT). Pin map (firmware/README.md):
 *   UART0   PA0 U0Rx, PA1 U0Tx (the debug USB virtual COM port), 115200 8N1
 *   PWM     j1 PF0 M0PWM0, j2 PF1 M0PWM1, j3 PF2 M0PWM2, j4 PF3 M0PWM3, j5 PG0 M0PWM4; 20 kHz
 *   DIR     j1..j5 PM0..PM4 (1 = positive)
 *   pumps   rear PL0, front PL1 (1 = on)
 *   vacuum  rear AIN0 PE3, front AIN1 PE2: 0..3.3 V = 0..WBRD_VACUUM_FULL_SCALE_KPA below ambient
 *   e-stop  PL2: the e-stop's normally-closed auxiliary contact to GND, internal pull-up:
 *           low = loop closed = run, high = open or cut = stopped
 * NOT yet run on silicon. */
#include "hal.h"
#include "reset_note.h"
#include "systick.h"
#include "tm4c1294_regs.h"
#include "uart0.h"
#include "wbrd_config.h"
#include "wdt0.h"

#define PLL_HZ 120000000u
#define PIOSC_HZ 16000000u
#define PWM_HZ 20000u
#define PWM_PERIOD (PLL_HZ / PWM_HZ) /* 6000 counts, PWM clock = system clock (no divider) */
#define MOSC_POLLS 524288u           /* bounded waits, as TI's driverlib: crystal power-up ... */
#define PLL_POLLS 32768u             /* ... and PLL lock */
#define PUMP_PINS 0x03u              /* PL0, PL1 */
#define ESTOP_PIN 0x04u              /* PL2 */
#define DIR_PINS 0x1Fu               /* PM0..PM4 */

static uint32_t adc_last[2];
static uint32_t core_hz = PIOSC_HZ;
static wbrd_boot_t boot;
static bool pwm_on; /* PWM0 clocked and set up: only then are its registers touched */

/* TI's sequence (driverlib SysCtlClockFreqSet, MOSC + PLL): 25 MHz crystal -> PLL VCO
 * 480 MHz (MINT 96, N 4: 25 / 5 * 96) -> /4 = 120 MHz. The flash/EEPROM timing is raised to
 * the <= 40 MHz row (in force at once: MEMTIMU) before anything changes the clock; the
 * system keeps running on PIOSC (OSCSRC untouched: only PLLSRC = MOSC) until the PLL has
 * locked, and both waits are bounded. Returns a WBRD_CLOCK_* status: on a failure the chip
 * stays on PIOSC (16 MHz) with the slower timing and the crystal or PLL powered down. */
static uint8_t clock_120mhz(void)
{
    SYSCTL_MEMTIM0 = MEMTIM0_40MHZ;
    SYSCTL_RSCLKCFG = (SYSCTL_RSCLKCFG
                       & ~(SYSCTL_RSCLKCFG_PSYSDIV_M | SYSCTL_RSCLKCFG_OSCSRC_M | SYSCTL_RSCLKCFG_PLLSRC_M
                           | SYSCTL_RSCLKCFG_USEPLL))
                      | SYSCTL_RSCLKCFG_MEMTIMU;
    SYSCTL_MOSCCTL = (SYSCTL_MOSCCTL & ~(SYSCTL_MOSCCTL_OSCRNG | SYSCTL_MOSCCTL_PWRDN | SYSCTL_MOSCCTL_NOXTAL))
                     | SYSCTL_MOSCCTL_OSCRNG; /* crystal present, powered, high range (25 MHz) */
    uint32_t n = MOSC_POLLS;
    while (n && !(SYSCTL_RIS & SYSCTL_RIS_MOSCPUPRIS))
        n--;
    if (!n) {
        SYSCTL_MOSCCTL |= SYSCTL_MOSCCTL_PWRDN;
        return WBRD_CLOCK_NO_CRYSTAL;
    }
    SYSCTL_RSCLKCFG |= SYSCTL_RSCLKCFG_PLLSRC_MOSC;
    SYSCTL_PLLFREQ1 = (0u << 8) | 4u;                                         /* Q = 0, N = 4 */
    SYSCTL_PLLFREQ0 = 96u | (SYSCTL_PLLFREQ0 & SYSCTL_PLLFREQ0_PLLPWR);      /* MINT = 96, MFRAC = 0 */
    SYSCTL_MEMTIM0 = MEMTIM0_120MHZ;                                          /* applied with the switch */
    if (SYSCTL_PLLFREQ0 & SYSCTL_PLLFREQ0_PLLPWR)
        SYSCTL_RSCLKCFG |= SYSCTL_RSCLKCFG_NEWFREQ;
    else
        SYSCTL_PLLFREQ0 |= SYSCTL_PLLFREQ0_PLLPWR;
    n = PLL_POLLS;
    while (n && !(SYSCTL_PLLSTAT & SYSCTL_PLLSTAT_LOCK))
        n--;
    if (!n) {
        SYSCTL_PLLFREQ0 &= ~SYSCTL_PLLFREQ0_PLLPWR;
        SYSCTL_MEMTIM0 = MEMTIM0_40MHZ; /* the 120 MHz row was never applied: keep the register true */
        return WBRD_CLOCK_NO_PLL_LOCK;
    }
    SYSCTL_RSCLKCFG = (SYSCTL_RSCLKCFG & ~SYSCTL_RSCLKCFG_PSYSDIV_M) | 3u /* PSYSDIV: /4 */
                      | SYSCTL_RSCLKCFG_OSCSRC_MOSC | SYSCTL_RSCLKCFG_PLLSRC_MOSC | SYSCTL_RSCLKCFG_USEPLL
                      | SYSCTL_RSCLKCFG_MEMTIMU;
    core_hz = PLL_HZ;
    return WBRD_CLOCK_OK;
}

static void gpio_out(uint32_t port, uint32_t pins)
{
    GPIO_DIR(port) |= pins;
    GPIO_DEN(port) |= pins;
}

static void pwm_init(void)
{
    SYSCTL_RCGCPWM |= 1u;
    while (!(SYSCTL_PRPWM & 1u)) {
    }
    GPIO_AFSEL(GPIO_F) |= 0x0Fu;
    GPIO_PCTL(GPIO_F) = (GPIO_PCTL(GPIO_F) & ~0xFFFFu) | 0x6666u; /* PF0-PF3: M0PWM0-3 */
    GPIO_DEN(GPIO_F) |= 0x0Fu;
    GPIO_AFSEL(GPIO_G) |= 0x01u;
    GPIO_PCTL(GPIO_G) = (GPIO_PCTL(GPIO_G) & ~0xFu) | 0x6u;       /* PG0: M0PWM4 */
    GPIO_DEN(GPIO_G) |= 0x01u;
    PWM_CC = 0;                                                   /* PWM clock = system clock */
    for (uint32_t g = 0; g < 3; g++) {
        PWM_GEN_CTL(g) = 0;
        PWM_GEN_LOAD(g) = PWM_PERIOD - 1u;
        PWM_GEN_GENA(g) = PWM_GENA_LOAD_HIGH_CMPAD_LOW;
        PWM_GEN_GENB(g) = PWM_GENB_LOAD_HIGH_CMPBD_LOW;
        PWM_GEN_CMPA(g) = PWM_PERIOD - 1u;
        PWM_GEN_CMPB(g) = PWM_PERIOD - 1u;
        PWM_GEN_CTL(g) = 1u;
    }
    PWM_ENABLE = 0; /* outputs low until a duty is set */
    pwm_on = true;
}

static void adc_init(void)
{
    SYSCTL_RCGCADC |= 1u;
    while (!(SYSCTL_PRADC & 1u)) {
    }
    GPIO_AFSEL(GPIO_E) |= 0x0Cu; /* PE2, PE3 analog */
    GPIO_DEN(GPIO_E) &= ~0x0Cu;
    GPIO_AMSEL(GPIO_E) |= 0x0Cu;
    ADC_CC = 1u;                 /* PIOSC */
    ADC_ACTSS &= ~(1u << 1);
    ADC_EMUX &= ~(0xFu << 4);    /* SS1: processor trigger */
    ADC_SSMUX1 = (1u << 4) | 0u; /* step 0 AIN0 (rear), step 1 AIN1 (front) */
    ADC_SSCTL1 = (1u << 5) | (1u << 6); /* step 1: END, IE */
    ADC_ACTSS |= 1u << 1;
    ADC_PSSI = 1u << 1;
}

void hal_init(void)
{
    uint32_t note_ms;
    reset_cause_take(&boot, &note_ms);
    /* Pumps holding and DIR low first, on the reset clock (PIOSC): the cups hold within
     * microseconds of a reset, not after the crystal and PLL waits. */
    SYSCTL_RCGCGPIO |= (1u << GPIO_BIT_A) | (1u << GPIO_BIT_E) | (1u << GPIO_BIT_F) | (1u << GPIO_BIT_G)
                       | (1u << GPIO_BIT_L) | (1u << GPIO_BIT_M);
    SYSCTL_RCGCUART |= 1u;
    SYSCTL_RCGCWD |= 1u;
    while ((SYSCTL_PRGPIO & 0xC71u) != 0xC71u || !(SYSCTL_PRUART & 1u) || !(SYSCTL_PRWD & 1u)) {
    }
    GPIO_DATA_BITS(GPIO_L, PUMP_PINS) = PUMP_PINS; /* pumps on (holding) before the pins become outputs */
    gpio_out(GPIO_L, PUMP_PINS);
    GPIO_DATA_BITS(GPIO_M, DIR_PINS) = 0;
    gpio_out(GPIO_M, DIR_PINS);
    GPIO_PUR(GPIO_L) |= ESTOP_PIN; /* e-stop loop: NC contact to GND; open or cut reads high */
    GPIO_DEN(GPIO_L) |= ESTOP_PIN;
    boot.clock = clock_120mhz();
    if (boot.clock == WBRD_CLOCK_OK)
        pwm_init(); /* a clock fault: PWM0 stays unclocked, its pins inputs (pulled down on the board) */
    adc_init();
    GPIO_AFSEL(GPIO_A) |= 0x03u;
    GPIO_PCTL(GPIO_A) = (GPIO_PCTL(GPIO_A) & ~0xFFu) | 0x11u;
    GPIO_DEN(GPIO_A) |= 0x03u;
    UART0_CC = 0;
    uart0_init(core_hz, 115200u);
    systick_init(core_hz);
    wdt0_start(core_hz / 1000u * WBRD_HW_WATCHDOG_MS);
}

void hal_boot_info(wbrd_boot_t *out) { *out = boot; }
uint32_t hal_pwm_period(void) { return PWM_PERIOD; }

void hal_set_outputs(const uint32_t high[HAL_N_PWM], uint8_t dir_bits, uint8_t pumps)
{
    uint32_t enable = 0;
    for (uint32_t j = 0; pwm_on && j < HAL_N_PWM; j++) {
        uint32_t h = high[j] > PWM_PERIOD - 1u ? PWM_PERIOD - 1u : high[j];
        uint32_t cmp = PWM_PERIOD - 1u - h; /* count-down: high from LOAD until CMP */
        if (j % 2u == 0)
            PWM_GEN_CMPA(j / 2u) = cmp;
        else
            PWM_GEN_CMPB(j / 2u) = cmp;
        if (h)
            enable |= 1u << j;
    }
    if (pwm_on)
        PWM_ENABLE = enable;
    GPIO_DATA_BITS(GPIO_M, DIR_PINS) = pwm_on ? dir_bits & DIR_PINS : 0u;
    GPIO_DATA_BITS(GPIO_L, PUMP_PINS) = pumps & PUMP_PINS;
}

/* PWM0: ENABLE = 0 (every MnPWMn pin low), generators 0-2 stopped (GENn CTL = 0), compares
 * at the zero-duty value; DIR PM0-4 low; pumps PL0-1 high (holding). Each block only if
 * RCGCx and PRx show it clocked and ready: a write to an unclocked block would fault. */
void port_safe_outputs(void)
{
    if ((SYSCTL_RCGCPWM & 1u) && (SYSCTL_PRPWM & 1u)) {
        PWM_ENABLE = 0;
        for (uint32_t g = 0; g < 3u; g++) {
            PWM_GEN_CTL(g) = 0;
            PWM_GEN_CMPA(g) = PWM_PERIOD - 1u;
            PWM_GEN_CMPB(g) = PWM_PERIOD - 1u;
        }
    }
    uint32_t ready = SYSCTL_RCGCGPIO & SYSCTL_PRGPIO;
    if (ready & (1u << GPIO_BIT_M))
        GPIO_DATA_BITS(GPIO_M, DIR_PINS) = 0;
    if (ready & (1u << GPIO_BIT_L))
        GPIO_DATA_BITS(GPIO_L, PUMP_PINS) = PUMP_PINS;
}

void hal_read_vacuum(uint16_t q8[2])
{
    if (ADC_RIS & (1u << 1)) {
        adc_last[0] = ADC_SSFIFO1 & 0xFFFu;
        adc_last[1] = ADC_SSFIFO1 & 0xFFFu;
        ADC_ISC = 1u << 1;
        ADC_PSSI = 1u << 1; /* next conversion, read at the next tick */
    }
    for (int i = 0; i < 2; i++)
        q8[i] = (uint16_t)(adc_last[i] * WBRD_VACUUM_FULL_SCALE_KPA * 256u / 4095u);
}

bool hal_estop_open(void) { return (GPIO_DATA_BITS(GPIO_L, ESTOP_PIN) & ESTOP_PIN) != 0; }
bool hal_sensor_saturated(void)
{
    return adc_last[0] >= WBRD_VACUUM_SATURATED_COUNTS || adc_last[1] >= WBRD_VACUUM_SATURATED_COUNTS;
}
bool hal_fault_input(void) { return boot.clock != WBRD_CLOCK_OK; }
