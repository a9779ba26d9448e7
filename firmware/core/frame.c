#include "frame.h"

#include <string.h>

#include "crc16.h"

void wbrd_decoder_init(wbrd_decoder_t *d)
{
    memset(d, 0, sizeof *d);
}

static void drop(wbrd_decoder_t *d, uint8_t n)
{
    memmove(d->buf, d->buf + n, (size_t)(d->len - n));
    d->len = (uint8_t)(d->len - n);
}

static uint8_t frame_len(uint8_t type)
{
    switch (type) {
    case WBRD_TYPE_COMMAND: return WBRD_COMMAND_LEN;
    case WBRD_TYPE_CAP: return WBRD_CAP_LEN;
    case WBRD_TYPE_INFO_REQUEST: return WBRD_INFO_REQUEST_LEN;
    case WBRD_TYPE_HIL_SENSOR: return WBRD_HIL_SENSOR_LEN;
    case WBRD_TYPE_TELEMETRY: return WBRD_TELEMETRY_LEN;
    case WBRD_TYPE_BOOT: return WBRD_BOOT_LEN;
    case WBRD_TYPE_INFO: return WBRD_INFO_LEN;
#ifdef WBRD_TEST_HOOKS
    case WBRD_TYPE_TEST: return WBRD_TEST_LEN;
#endif
    default: return 0;
    }
}

/* |u| j1..j5 and direction bits -> signed duty (direction 1 = positive; |u| 0 -> 0). */
static void signed_duty(const uint8_t *mag, uint8_t direction, int16_t duty[WBRD_N_JOINTS])
{
    for (int j = 0; j < WBRD_N_JOINTS; j++)
        duty[j] = (direction >> j & 1u) ? (int16_t)mag[j] : (int16_t)-mag[j];
}

static void duty_bytes(const int16_t duty[WBRD_N_JOINTS], uint8_t *out)
{
    uint8_t direction = 0;
    for (int j = 0; j < WBRD_N_JOINTS; j++) {
        int16_t u = duty[j];
        out[j] = (uint8_t)(u < 0 ? -u : u);
        if (u > 0)
            direction |= (uint8_t)(1u << j);
    }
    out[WBRD_N_JOINTS] = direction;
}

static void decode_body(const uint8_t *b, wbrd_frame_t *f)
{
    f->type = b[0];
    if (b[0] == WBRD_TYPE_COMMAND) {
        wbrd_command_t *c = &f->u.cmd;
        c->seq = b[1];
        signed_duty(b + 2, b[7], c->duty);
        c->pumps = b[8] & 3u;
        c->enable = b[9] & WBRD_FLAG_ENABLE;
        c->estop = b[9] & WBRD_FLAG_ESTOP;
        c->estop_reset = b[9] & WBRD_FLAG_ESTOP_RESET;
        c->reserved = (uint32_t)(b[7] & WBRD_RESERVED_DIRECTION) << 16 | (uint32_t)(b[8] & WBRD_RESERVED_PUMPS) << 8
                      | (b[9] & WBRD_RESERVED_FLAGS);
    } else if (b[0] == WBRD_TYPE_CAP) {
        f->u.cap = b[1];
    } else if (b[0] == WBRD_TYPE_INFO_REQUEST) {
        f->u.reserved = b[1];
    } else if (b[0] == WBRD_TYPE_HIL_SENSOR) {
        f->u.hil.vacuum_kpa[0] = b[1];
        f->u.hil.vacuum_kpa[1] = b[2];
        f->u.hil.estop_open = b[3] & WBRD_HIL_ESTOP_OPEN;
        f->u.hil.reserved = b[3] & (uint8_t)~WBRD_HIL_ESTOP_OPEN;
    } else if (b[0] == WBRD_TYPE_INFO) {
        f->u.info.protocol = b[1];
        f->u.info.compiled_cap = b[2];
        memcpy(f->u.info.build, b + 3, WBRD_BUILD_LEN);
        f->u.info.build[WBRD_BUILD_LEN] = '\0';
    } else if (b[0] == WBRD_TYPE_BOOT) {
        f->u.boot.cause = b[1];
        f->u.boot.vector = b[2];
        f->u.boot.clock = b[3];
#ifdef WBRD_TEST_HOOKS
    } else if (b[0] == WBRD_TYPE_TEST) {
        f->u.test.op = b[1];
        f->u.test.arg = (uint32_t)b[2] << 24 | (uint32_t)b[3] << 16 | (uint32_t)b[4] << 8 | b[5];
#endif
    } else {
        wbrd_telemetry_t *t = &f->u.tel;
        uint8_t s = b[9];
        t->seq = b[1];
        signed_duty(b + 2, b[7], t->duty);
        t->pumps = b[8] & 3u;
        t->sealed[0] = s & 1u;
        t->sealed[1] = s & 2u;
        t->watchdog = s & 4u;
        t->estop = s & 8u;
        t->fault = s & 16u;
        t->frame_error = s & 32u;
        t->saturated = s & 64u;
        t->hil = s & 128u;
        t->vacuum_kpa[0] = b[10];
        t->vacuum_kpa[1] = b[11];
        t->errors = b[12];
        t->rejected = b[13];
        t->duty_cap = b[14];
    }
}

bool wbrd_decoder_push(wbrd_decoder_t *d, uint8_t byte, wbrd_frame_t *out)
{
    d->buf[d->len++] = byte;
    for (;;) {
        uint8_t i = 0;
        while (i + 1 < d->len && !(d->buf[i] == WBRD_SYNC0 && d->buf[i + 1] == WBRD_SYNC1))
            i++;
        if (i + 1 >= d->len) { /* no sync word: keep a trailing first sync byte only */
            bool keep = d->len && d->buf[d->len - 1] == WBRD_SYNC0;
            drop(d, (uint8_t)(d->len - (keep ? 1 : 0)));
            return false;
        }
        if (i)
            drop(d, i);
        if (d->len < 3)
            return false;
        uint8_t n = frame_len(d->buf[2]);
        if (!n) { /* not a frame start: skip this sync byte */
            drop(d, 1);
            continue;
        }
        if (d->len < n)
            return false;
        uint16_t crc = (uint16_t)(d->buf[n - 2] << 8 | d->buf[n - 1]);
        if (crc16_ccitt(d->buf + 2, n - 4u, 0xFFFFu) != crc) {
            d->crc_errors++;
            drop(d, 1);
            continue;
        }
        decode_body(d->buf + 2, out);
        drop(d, n);
        return true;
    }
}

static void finish(uint8_t *out, uint8_t n)
{
    out[0] = WBRD_SYNC0;
    out[1] = WBRD_SYNC1;
    uint16_t crc = crc16_ccitt(out + 2, n - 4u, 0xFFFFu);
    out[n - 2] = (uint8_t)(crc >> 8);
    out[n - 1] = (uint8_t)crc;
}

void wbrd_encode_command(const wbrd_command_t *c, uint8_t out[WBRD_COMMAND_LEN])
{
    out[2] = WBRD_TYPE_COMMAND;
    out[3] = c->seq;
    duty_bytes(c->duty, out + 4);
    out[9] |= (uint8_t)(c->reserved >> 16);
    out[10] = (uint8_t)((c->pumps & 3u) | (uint8_t)(c->reserved >> 8));
    out[11] = (uint8_t)((c->enable ? WBRD_FLAG_ENABLE : 0) | (c->estop ? WBRD_FLAG_ESTOP : 0)
                        | (c->estop_reset ? WBRD_FLAG_ESTOP_RESET : 0) | (uint8_t)c->reserved);
    finish(out, WBRD_COMMAND_LEN);
}

void wbrd_encode_telemetry(const wbrd_telemetry_t *t, uint8_t out[WBRD_TELEMETRY_LEN])
{
    out[2] = WBRD_TYPE_TELEMETRY;
    out[3] = t->seq;
    duty_bytes(t->duty, out + 4);
    out[10] = t->pumps & 3u;
    out[11] = (uint8_t)(t->sealed[0] | t->sealed[1] << 1 | t->watchdog << 2 | t->estop << 3 | t->fault << 4
                        | t->frame_error << 5 | t->saturated << 6 | t->hil << 7);
    out[12] = t->vacuum_kpa[0];
    out[13] = t->vacuum_kpa[1];
    out[14] = t->errors;
    out[15] = t->rejected;
    out[16] = t->duty_cap;
    finish(out, WBRD_TELEMETRY_LEN);
}

void wbrd_encode_boot(const wbrd_boot_t *b, uint8_t out[WBRD_BOOT_LEN])
{
    out[2] = WBRD_TYPE_BOOT;
    out[3] = b->cause;
    out[4] = b->vector;
    out[5] = b->clock;
    finish(out, WBRD_BOOT_LEN);
}

void wbrd_encode_cap(uint8_t cap, uint8_t out[WBRD_CAP_LEN])
{
    out[2] = WBRD_TYPE_CAP;
    out[3] = cap;
    finish(out, WBRD_CAP_LEN);
}

void wbrd_encode_info_request(uint8_t out[WBRD_INFO_REQUEST_LEN])
{
    out[2] = WBRD_TYPE_INFO_REQUEST;
    out[3] = 0;
    finish(out, WBRD_INFO_REQUEST_LEN);
}

void wbrd_encode_hil_sensor(const wbrd_hil_sensor_t *h, uint8_t out[WBRD_HIL_SENSOR_LEN])
{
    out[2] = WBRD_TYPE_HIL_SENSOR;
    out[3] = h->vacuum_kpa[0];
    out[4] = h->vacuum_kpa[1];
    out[5] = (uint8_t)((h->estop_open ? WBRD_HIL_ESTOP_OPEN : 0) | h->reserved);
    finish(out, WBRD_HIL_SENSOR_LEN);
}

void wbrd_encode_info(const wbrd_info_t *i, uint8_t out[WBRD_INFO_LEN])
{
    out[2] = WBRD_TYPE_INFO;
    out[3] = i->protocol;
    out[4] = i->compiled_cap;
    bool end = false;
    for (unsigned k = 0; k < WBRD_BUILD_LEN; k++) { /* NUL-padded */
        end = end || i->build[k] == '\0';
        out[5 + k] = end ? 0 : (uint8_t)i->build[k];
    }
    finish(out, WBRD_INFO_LEN);
}

#ifdef WBRD_TEST_HOOKS
void wbrd_encode_test(uint8_t op, uint32_t arg, uint8_t out[WBRD_TEST_LEN])
{
    out[2] = WBRD_TYPE_TEST;
    out[3] = op;
    for (int i = 0; i < 4; i++)
        out[4 + i] = (uint8_t)(arg >> (24 - 8 * i));
    finish(out, WBRD_TEST_LEN);
}
#endif
