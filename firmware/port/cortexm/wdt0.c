#include "wdt0.h"

void wdt0_start(uint32_t load)
{
    WDT_LOCK = WDT_UNLOCK;
    WDT_LOAD = load;
    WDT_TEST |= WDT_TEST_STALL;
    WDT_CTL |= WDT_CTL_RESEN;
    WDT_CTL |= WDT_CTL_INTEN;
    WDT_LOCK = 1u;
    NVIC_IPR(IRQ_WDT0) = 0;
    NVIC_ISER0 = 1u << IRQ_WDT0;
}

void wdt0_feed(void)
{
    WDT_LOCK = WDT_UNLOCK;
    WDT_ICR = 1u;
    WDT_LOCK = 1u;
}
