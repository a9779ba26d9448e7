#include "app.h"

#include "board.h"
#include "estop.h"
#include "hal.h"
#include "wbrd_config.h"

static wbrd_board_t board; /* static, not on the stack: no heap, bounded stack */
static wbrd_estop_filter_t estop;

#ifdef WBRD_TEST_HOOKS
static bool clock_frames; /* WBRD_TEST_CLOCK_ON: each telemetry followed by the board's ms */

static void test_frame(uint8_t op, uint32_t arg)
{
    uint8_t f[WBRD_TEST_LEN];
    wbrd_encode_test(op, arg, f);
    hal_uart_write(f, sizeof f);
}

static void sent_telemetry(uint32_t now)
{
    if (clock_frames)
        test_frame(WBRD_TEST_CLOCK, now);
}
#else
static void sent_telemetry(uint32_t now) { (void)now; }
#endif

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
    wbrd_estop_filter_init(&estop, WBRD_ESTOP_DEBOUNCE_MS);
    hal_init();
    hal_boot_info(&board.boot);
    board.fault_input = hal_fault_input();
    wbrd_board_tick(&board, 0, board.vacuum_q8);
    apply_outputs();
    uint32_t ticked = hal_millis(), last_tx = ticked;
    uint8_t tx[WBRD_REPLY_MAX];
    /* Power-on: the boot frame (reset cause, clock), then telemetry (watchdog tripped,
     * seq 0), before any reply: a PC whose port stays open across a board reset sees the
     * reset and its cause even if its next frame re-arms the board. */
    wbrd_board_boot_frame(&board, tx);
    hal_uart_write(tx, WBRD_BOOT_LEN);
    wbrd_board_telemetry_frame(&board, tx);
    hal_uart_write(tx, WBRD_TELEMETRY_LEN);
#ifdef WBRD_TEST_HOOKS
    uint32_t hang_ms;
    if (hal_test_hang_ms(&hang_ms))
        test_frame(WBRD_TEST_HANG_MS, hang_ms);
#endif
    for (;;) {
        uint32_t now = hal_millis();
        if (ticked != now)
            hal_watchdog_feed(); /* only a loop that runs and sees the tick advance feeds it */
        while (ticked != now) {  /* every millisecond, also the ones a slow loop missed */
            uint16_t vac[2];
            ticked++;
            board.estop_input = wbrd_estop_filter_step(&estop, hal_estop_open());
            board.fault_input = hal_fault_input();
            hal_read_vacuum(vac);
            board.saturated_input = hal_sensor_saturated();
            wbrd_board_tick(&board, ticked, vac);
        }
        int c;
        while ((c = hal_uart_getc()) >= 0) {
            uint8_t op;
            size_t n = wbrd_board_rx(&board, (uint8_t)c, tx, &op);
            if (n) {
                hal_uart_write(tx, n);
                sent_telemetry(now);
                last_tx = now;
            }
#ifdef WBRD_TEST_HOOKS
            if (op == WBRD_TEST_CLOCK_ON)
                clock_frames = true;
            else if (op)
                hal_test_inject(op);
#else
            (void)op;
#endif
        }
        if (now - last_tx >= WBRD_TELEMETRY_PERIOD_MS) {
            wbrd_board_telemetry_frame(&board, tx);
            hal_uart_write(tx, WBRD_TELEMETRY_LEN);
            sent_telemetry(now);
            last_tx = now;
        }
        apply_outputs();
        hal_idle();
    }
}
