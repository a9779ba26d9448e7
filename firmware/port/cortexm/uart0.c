#include "uart0.h"

#include "ring.h"

static ring_t rx, tx;

void uart0_init(uint32_t clk_hz, uint32_t baud)
{
    uint32_t div64 = (clk_hz * 4u + baud / 2u) / baud; /* 64 * clk / (16 * baud), rounded */
    UART_CTL = 0;
    UART_IBRD = div64 / 64u;
    UART_FBRD = div64 % 64u;
    UART_LCRH = (3u << 5) | (1u << 4); /* 8 bits, no parity, 1 stop, FIFOs on */
    UART_IFLS = 0;                      /* interrupt at 1/8 full: RX latency stays low */
    UART_ICR = 0x7FFu;
    UART_IM = UART_INT_RX | UART_INT_RT;
    UART_CTL = (1u << 0) | (1u << 8) | (1u << 9);
    NVIC_IPR(IRQ_UART0) = PRIO_LOW; /* below WDT0 */
    NVIC_ISER0 = 1u << IRQ_UART0;
}

static void tx_fill(void)
{
    while (!(UART_FR & UART_FR_TXFF)) {
        int b = ring_get(&tx);
        if (b < 0) {
            UART_IM &= ~UART_INT_TX;
            return;
        }
        UART_DR = (uint32_t)b;
    }
    UART_IM |= UART_INT_TX;
}

void UART0_Handler(void)
{
    uint32_t mis = UART_MIS;
    UART_ICR = mis;
    while (!(UART_FR & UART_FR_RXFE))
        (void)ring_put(&rx, (uint8_t)UART_DR); /* a full ring drops the byte: the CRC catches it */
    if (mis & UART_INT_TX)
        tx_fill();
}

int uart0_getc(void)
{
    return ring_get(&rx);
}

void uart0_write(const uint8_t *data, size_t n)
{
    for (size_t i = 0; i < n; i++)
        (void)ring_put(&tx, data[i]);
    cpu_irq_disable();
    tx_fill();
    cpu_irq_enable();
}
