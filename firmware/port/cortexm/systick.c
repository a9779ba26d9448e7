/* The 1 kHz tick shared by both ports. */
#include "systick.h"

#include "cortexm_regs.h"

static volatile uint32_t ms;

void SysTick_Handler(void)
{
    ms++;
}

void systick_init(uint32_t core_hz)
{
    SYST_RVR = core_hz / 1000u - 1u;
    SYST_CVR = 0;
    SCB_SHPR3 = (SCB_SHPR3 & 0x00FFFFFFu) | PRIO_LOW << 24; /* below WDT0 */
    SYST_CSR = SYST_CSR_ENABLE | SYST_CSR_TICKINT | SYST_CSR_CLKSOURCE;
}

uint32_t systick_millis(void)
{
    return ms;
}
