#include "app.h"

#include "board.h"
#include "hal.h"

static wbrd_board_t board; /* static, not on the stack: no heap, bounded stack */

static void apply_outputs(void)
{
    uint32_t high[HAL_N_PWM];
    uint8_t dir;
    wbrd_pwm_outputs(&board, hal_pwm_period(), high, &dir);
    hal_set_outputs(high, dir, board.pumps);
}

void wbrd_app_run(void)
{
    wbrd_board_config_t cfg;
    wbrd_board_default_config(&cfg);
    wbrd_board_init(&board, &cfg);
    hal_init();
    apply_outputs();
    uint32_t ticked = hal_millis(), last_tx = ticked;
    uint8_t tx[WBRD_TELEMETRY_LEN];
    /* Power-on telemetry at once (watchdog tripped, seq 0), before any reply: a PC whose
     * port stays open across a board reset sees the reset even if its next frame re-arms
     * the board (the reply to that frame no longer shows the trip). */
    wbrd_board_telemetry_frame(&board, tx);
    hal_uart_write(tx, sizeof tx);
    for (;;) {
        uint32_t now = hal_millis();
        while (ticked != now) { /* every millisecond, also the ones a slow loop missed */
            uint16_t vac[2];
            ticked++;
            board.estop_input = hal_estop_input();
            board.fault_input = hal_fault_input();
            hal_read_vacuum(vac);
            wbrd_board_tick(&board, ticked, vac);
        }
        int c;
        while ((c = hal_uart_getc()) >= 0) {
            if (wbrd_board_rx(&board, (uint8_t)c, tx)) {
                hal_uart_write(tx, sizeof tx);
                last_tx = now;
            }
        }
        if (now - last_tx >= WBRD_TELEMETRY_PERIOD_MS) {
            wbrd_board_telemetry_frame(&board, tx);
            hal_uart_write(tx, sizeof tx);
            last_tx = now;
        }
        apply_outputs();
        hal_idle();
    }
}
