/* HAL for QEMU's lm3s6965evb (Stellaris LM3S6965, Cortex-M3): the real UART0 (same
 * registers and address as the TM4C1294's), SysTick, WDT0 (QEMU's "luminary-watchdog") and
 * RESC; PWM, pumps and vacuum are a stub: the outputs are kept in memory and the vacuum
 * comes from the first-order model (core/vacuum_model.c, the same parameters as the Python
 * board: 60 kPa, tau 100 ms).
 * E-stop loop: PF1, where QEMU wires its gamepad key Ctrl (the EVB's "select" key, qemu
 * hw/arm/stellaris.c), read as the TM4C1294 port reads its normally-closed loop: high =
 * open = stopped. QEMU drives that line inverted (key down = low) and leaves it low until
 * the key's first event, so the loop starts closed whatever the test does first. A test
 * opens the loop with key down + up (line high) and closes it with key down (QMP
 * input-send-event). This port is for QEMU only. */
#include "cortexm_regs.h"
#include "hal.h"
#include "reset_note.h"
#include "systick.h"
#include "uart0.h"
#include "vacuum_model.h"
#include "wbrd_config.h"
#include "wdt0.h"

/* QEMU's Stellaris model clocks the core at 200 MHz / (RCC.SYSDIV + 1); the reset RCC has
 * SYSDIV = 15: 12.5 MHz (qemu hw/arm/stellaris.c, ssys_calculate_system_clock). WDT0 counts
 * the same clock. */
#define CORE_HZ 12500000u
#define PWM_PERIOD 6000u

/* LM3S6965 datasheet (DS-LM3S6965): RCGC0 (System Control 0x100; bit 3 = WDT), RCGC2
 * (0x108; bit 5 = GPIO F), GPIO port F at 0x40025000, GPIODATA with the address mask
 * (offset pin mask << 2), GPIODIR 0x400, GPIODEN 0x51C. */
#define SYSCTL_RCGC0 REG32(0x400FE100u)
#define SYSCTL_RCGC2 REG32(0x400FE108u)
#define GPIO_F 0x40025000u
#define ESTOP_PIN 0x02u /* PF1 */
#define GPIO_F_DATA_ESTOP REG32(GPIO_F + (ESTOP_PIN << 2))
#define GPIO_F_DIR REG32(GPIO_F + 0x400u)
#define GPIO_F_DEN REG32(GPIO_F + 0x51Cu)

static wbrd_vacuum_model_t vacuum;
static volatile uint8_t pumps_out = 0x3u;
static volatile uint32_t pwm_high[HAL_N_PWM];
static volatile uint8_t dir_out;
static wbrd_boot_t boot;
#ifdef WBRD_TEST_HOOKS
#define INJECT_MAGIC 0x494E4A54u /* "INJT" */
__attribute__((section(".noinit"))) static volatile uint32_t inject_magic, inject_ms;
static bool hang_report;
static uint32_t hang_ms;
#endif

void hal_init(void)
{
    uint32_t note_ms;
    reset_cause_take(&boot, &note_ms);
#ifdef WBRD_TEST_HOOKS
    hang_report = inject_magic == INJECT_MAGIC && boot.vector == 16u + IRQ_WDT0;
    hang_ms = note_ms - inject_ms;
    inject_magic = 0;
#else
    (void)note_ms;
#endif
    boot.clock = WBRD_CLOCK_OK; /* the reset clock (QEMU models no crystal or PLL) */
    wbrd_vacuum_model_init(&vacuum, WBRD_VACUUM_MODEL_KPA, WBRD_VACUUM_MODEL_TAU_MS);
    uart0_init(CORE_HZ, 115200u);
    systick_init(CORE_HZ);
    SYSCTL_RCGC2 |= 1u << 5;
    SYSCTL_RCGC0 |= 1u << 3;
    (void)SYSCTL_RCGC2; /* a few cycles before the ports are touched */
    GPIO_F_DIR &= ~(uint32_t)ESTOP_PIN;
    GPIO_F_DEN |= ESTOP_PIN;
    wdt0_start(CORE_HZ / 1000u * WBRD_HW_WATCHDOG_MS);
}

void hal_boot_info(wbrd_boot_t *out) { *out = boot; }
uint32_t hal_pwm_period(void) { return PWM_PERIOD; }

void hal_set_outputs(const uint32_t high[HAL_N_PWM], uint8_t dir_bits, uint8_t pumps)
{
    for (int j = 0; j < HAL_N_PWM; j++)
        pwm_high[j] = high[j];
    dir_out = dir_bits;
    pumps_out = pumps;
}

void port_safe_outputs(void)
{
    for (int j = 0; j < HAL_N_PWM; j++)
        pwm_high[j] = 0;
    dir_out = 0;
    pumps_out = 0x3u;
}

void hal_read_vacuum(uint16_t q8[2]) { wbrd_vacuum_model_step(&vacuum, pumps_out, q8); }
bool hal_estop_open(void) { return (GPIO_F_DATA_ESTOP & ESTOP_PIN) != 0; }
bool hal_sensor_saturated(void) { return false; }
bool hal_fault_input(void) { return false; }

#ifdef WBRD_TEST_HOOKS
void hal_test_inject(uint8_t op)
{
    if (op == WBRD_TEST_FAULT)
        __asm volatile("udf #0"); /* UsageFault, escalated to HardFault (not enabled) */
    if (op == WBRD_TEST_HANG) {
        inject_ms = systick_millis();
        inject_magic = INJECT_MAGIC;
        for (;;) { /* the main loop hangs with interrupts on: SysTick runs, nobody feeds WDT0 */
        }
    }
}

bool hal_test_hang_ms(uint32_t *ms)
{
    *ms = hang_ms;
    return hang_report;
}
#endif
