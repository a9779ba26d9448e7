#include "board.h"

#include <string.h>

#include "wbrd_config.h"

void wbrd_board_default_config(wbrd_board_config_t *cfg)
{
    cfg->watchdog_ms = WBRD_WATCHDOG_MS;
    cfg->safe_pumps = WBRD_PUMPS_HOLD;
    cfg->seal_on_q8 = (uint16_t)WBRD_SEAL_ON_Q8;
    cfg->seal_off_q8 = (uint16_t)WBRD_SEAL_OFF_Q8;
    cfg->duty_cap = (uint8_t)WBRD_DUTY_CAP;
#ifdef WBRD_HIL
    cfg->hil = true;
#else
    cfg->hil = false;
#endif
}

static int16_t capped(int16_t u, uint8_t cap)
{
    return u > cap ? (int16_t)cap : u < -cap ? (int16_t)-cap : u;
}

static void drive(wbrd_board_t *b)
{
    b->fault = b->fault_input;
    if (b->watchdog || b->estop || b->fault) {
        memset(b->duty, 0, sizeof b->duty);
        b->pumps = b->watchdog ? b->cfg.safe_pumps : WBRD_PUMPS_HOLD;
        return;
    }
    uint8_t cap = wbrd_board_cap_in_force(b);
    for (int j = 0; j < WBRD_N_JOINTS; j++)
        b->duty[j] = b->cmd.enable ? capped(b->cmd.duty[j], cap) : 0;
    b->pumps = b->cmd.pumps;
}

void wbrd_board_init(wbrd_board_t *b, const wbrd_board_config_t *cfg)
{
    memset(b, 0, sizeof *b);
    b->cfg = *cfg;
    wbrd_decoder_init(&b->dec);
    b->watchdog = true; /* power-on counts as a trip: the first frame must re-arm */
    b->cap = cfg->duty_cap; /* reset: the compiled cap, reported in every telemetry */
    drive(b);
}

void wbrd_board_tick(wbrd_board_t *b, uint32_t now_ms, const uint16_t vacuum_q8[2])
{
    b->now_ms = now_ms;
    for (int i = 0; i < 2; i++) {
        uint16_t v = b->hil_active ? b->hil_vacuum_q8[i] : vacuum_q8[i];
        b->vacuum_q8[i] = v;
        if (v >= b->cfg.seal_on_q8)
            b->sealed[i] = true;
        else if (v <= b->cfg.seal_off_q8)
            b->sealed[i] = false;
    }
    if (b->estop_input || b->hil_estop)
        b->estop = true;
    if (!b->watchdog && now_ms - b->last_valid_ms >= b->cfg.watchdog_ms)
        b->watchdog = true;
    drive(b);
}

static bool refuse(wbrd_board_t *b)
{
    b->rejected++;
    drive(b);
    return false;
}

bool wbrd_board_handle(wbrd_board_t *b, const wbrd_command_t *c)
{
    if (c->reserved)
        return refuse(b);
    if (c->estop)
        b->estop = true;
    if (c->estop_reset && c->enable)
        return refuse(b);
    if (b->watchdog) {
        if (c->enable)
            return refuse(b); /* stale: the first frame after a trip must re-arm */
        b->watchdog = false;
    } else {
        uint8_t ahead = (uint8_t)(c->seq - b->seq);
        if (ahead < 1 || ahead > WBRD_SEQ_WINDOW)
            return refuse(b);
    }
    b->seq = c->seq;
    b->cmd = *c;
    b->last_valid_ms = b->now_ms;
    if (c->estop_reset && !c->estop && !b->estop_input && !b->hil_estop)
        b->estop = false;
    b->accepted++;
    drive(b);
    return true;
}

bool wbrd_board_hil_sensor(wbrd_board_t *b, const wbrd_hil_sensor_t *h)
{
    if (!b->cfg.hil || h->reserved)
        return refuse(b);
    b->hil_active = true;
    for (int i = 0; i < 2; i++)
        b->hil_vacuum_q8[i] = (uint16_t)(h->vacuum_kpa[i] << 8);
    b->hil_estop = h->estop_open;
    return true;
}

uint8_t wbrd_board_cap_in_force(const wbrd_board_t *b)
{
    return b->cap < b->cfg.duty_cap ? b->cap : b->cfg.duty_cap;
}

bool wbrd_board_set_cap(wbrd_board_t *b, uint8_t cap)
{
    bool idle = b->watchdog || b->estop || b->fault || !b->cmd.enable;
    if (cap == 0 || (cap > b->cap && !idle))
        return refuse(b);
    b->cap = cap;
    drive(b);
    return true;
}

void wbrd_board_info_frame(const wbrd_board_t *b, uint8_t out[WBRD_INFO_LEN])
{
    wbrd_info_t i = {.protocol = WBRD_PROTOCOL_VERSION, .compiled_cap = b->cfg.duty_cap};
    const char *id = WBRD_BUILD_ID;
    for (unsigned k = 0; k < WBRD_BUILD_LEN && id[k]; k++)
        i.build[k] = id[k];
    wbrd_encode_info(&i, out);
}

void wbrd_board_telemetry(wbrd_board_t *b, wbrd_telemetry_t *t)
{
    t->seq = b->seq;
    memcpy(t->duty, b->duty, sizeof t->duty);
    t->pumps = b->pumps;
    for (int i = 0; i < 2; i++) {
        uint32_t kpa = ((uint32_t)b->vacuum_q8[i] + 128u) >> 8;
        t->vacuum_kpa[i] = (uint8_t)(kpa > 255u ? 255u : kpa);
        t->sealed[i] = b->sealed[i];
    }
    t->watchdog = b->watchdog;
    t->estop = b->estop;
    t->fault = b->fault;
    t->frame_error = b->dec.crc_errors != b->errors_seen;
    t->saturated = b->saturated_input;
    t->hil = b->cfg.hil;
    t->errors = (uint8_t)b->dec.crc_errors;
    t->rejected = b->rejected;
    t->duty_cap = wbrd_board_cap_in_force(b);
    b->errors_seen = b->dec.crc_errors;
}

void wbrd_board_telemetry_frame(wbrd_board_t *b, uint8_t out[WBRD_TELEMETRY_LEN])
{
    wbrd_telemetry_t t;
    wbrd_board_telemetry(b, &t);
    wbrd_encode_telemetry(&t, out);
}

void wbrd_board_boot_frame(const wbrd_board_t *b, uint8_t out[WBRD_BOOT_LEN])
{
    wbrd_encode_boot(&b->boot, out);
}

size_t wbrd_board_rx(wbrd_board_t *b, uint8_t byte, uint8_t out[WBRD_REPLY_MAX], uint8_t *test_op)
{
    wbrd_frame_t f;
    *test_op = 0;
    if (!wbrd_decoder_push(&b->dec, byte, &f))
        return 0;
#ifdef WBRD_TEST_HOOKS
    if (f.type == WBRD_TYPE_TEST) {
        *test_op = f.u.test.op;
        return 0;
    }
#endif
    if (f.type == WBRD_TYPE_INFO_REQUEST) {
        if (f.u.reserved)
            return 0;
        wbrd_board_info_frame(b, out);
        return WBRD_INFO_LEN;
    }
    if (f.type == WBRD_TYPE_CAP) {
        wbrd_board_set_cap(b, f.u.cap);
        wbrd_board_telemetry_frame(b, out);
        return WBRD_TELEMETRY_LEN;
    }
    if (f.type == WBRD_TYPE_HIL_SENSOR) { /* accepted: no answer; refused: telemetry (rejected + 1) */
        if (wbrd_board_hil_sensor(b, &f.u.hil))
            return 0;
        wbrd_board_telemetry_frame(b, out);
        return WBRD_TELEMETRY_LEN;
    }
    if (f.type != WBRD_TYPE_COMMAND)
        return 0;
    bool tripped = b->watchdog;
    size_t n = 0;
    if (wbrd_board_handle(b, &f.u.cmd) && tripped) {
        wbrd_board_boot_frame(b, out);
        n = WBRD_BOOT_LEN;
    }
    wbrd_board_telemetry_frame(b, out + n);
    return n + WBRD_TELEMETRY_LEN;
}

void wbrd_pwm_outputs(const wbrd_board_t *b, uint32_t period, uint32_t high[WBRD_N_JOINTS], uint8_t *dir_bits)
{
    uint8_t dir = 0;
    for (int j = 0; j < WBRD_N_JOINTS; j++) {
        int16_t u = b->duty[j];
        uint32_t mag = (uint32_t)(u < 0 ? -u : u);
        high[j] = (mag * period + 127u) / 255u;
        if (u > 0)
            dir |= (uint8_t)(1u << j);
    }
    *dir_bits = dir;
}
