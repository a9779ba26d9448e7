/* Host unit tests of the firmware core (cmocka): golden vectors from the Python codec, the
 * decoder fuzz property (100 000 mutated streams), and the board rules of board.py on a
 * simulated millisecond clock. Usage: test_core golden_frames.txt */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "board.h"
#include "crc16.h"
#include "estop.h"
#include "frame.h"
#include "vacuum_model.h"
#include "wbrd_config.h"

static const char *golden_path;

static size_t unhex(const char *s, uint8_t *out, size_t max)
{
    size_t n = 0;
    while (s[0] && s[1] && n < max) {
        unsigned v;
        assert_int_equal(sscanf(s, "%2x", &v), 1);
        out[n++] = (uint8_t)v;
        s += 2;
    }
    return n;
}

static bool decode_one(const uint8_t *bytes, size_t n, wbrd_frame_t *f, uint32_t *crc_errors)
{
    wbrd_decoder_t d;
    wbrd_decoder_init(&d);
    int got = 0;
    for (size_t i = 0; i < n; i++)
        got += wbrd_decoder_push(&d, bytes[i], f);
    *crc_errors = d.crc_errors;
    assert_true(got <= 1);
    return got == 1;
}

/* A golden line's frame: its bytes (of length n), decoded as one frame of the given type. */
static void golden_frame(const char *hex, uint8_t *bytes, size_t n, uint8_t type, wbrd_frame_t *f)
{
    uint32_t errs;
    assert_int_equal(unhex(hex, bytes, 64), n);
    assert_true(decode_one(bytes, n, f, &errs));
    assert_int_equal(f->type, type);
}

static void test_golden_vectors(void **state)
{
    (void)state;
    FILE *fp = fopen(golden_path, "r");
    assert_non_null(fp);
    char line[512], hex[256];
    int counts[8] = {0}, noncanonical = 0, x_crc_errors = 0, hil_vectors = 0;
    while (fgets(line, sizeof line, fp)) {
        uint8_t bytes[64], enc[WBRD_FRAME_MAX];
        char build[64];
        int v[21];
        unsigned x;
        wbrd_frame_t f;
        uint32_t errs;
        if (line[0] == '#')
            continue;
        if (line[0] == 'K') {
            assert_int_equal(sscanf(line, "K %255s %x", hex, &x), 2);
            assert_int_equal(crc16_ccitt(bytes, unhex(hex, bytes, sizeof bytes), 0xFFFF), x);
            counts[0]++;
        } else if (line[0] == 'C') {
            assert_int_equal(sscanf(line, "C %255s %d %d %d %d %d %d %d %d %d %d %d %x", hex, &v[0], &v[1], &v[2],
                                    &v[3], &v[4], &v[5], &v[6], &v[7], &v[8], &v[9], &v[10], &x), 13);
            size_t n = unhex(hex, bytes, sizeof bytes);
            assert_int_equal(n, WBRD_COMMAND_LEN);
            assert_true(decode_one(bytes, n, &f, &errs));
            const wbrd_command_t *c = &f.u.cmd;
            assert_int_equal(f.type, WBRD_TYPE_COMMAND);
            assert_int_equal(c->seq, v[0]);
            for (int j = 0; j < 5; j++)
                assert_int_equal(c->duty[j], v[1 + j]);
            assert_int_equal(c->pumps, v[6] | v[7] << 1);
            assert_int_equal(c->enable, v[8]);
            assert_int_equal(c->estop, v[9]);
            assert_int_equal(c->estop_reset, v[10]);
            assert_int_equal(c->reserved, x);
            wbrd_encode_command(c, enc); /* re-encodes byte for byte, reserved bits included */
            noncanonical += memcmp(enc, bytes, WBRD_COMMAND_LEN) != 0;
            counts[1]++;
        } else if (line[0] == 'T') {
            assert_int_equal(sscanf(line, "T %255s %d %d %d %d %d %d %d %d %d %d %d %d %d %d %d %d %d %d %d %d %d", hex,
                                    &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &v[6], &v[7], &v[8], &v[9], &v[10],
                                    &v[11], &v[12], &v[13], &v[14], &v[15], &v[16], &v[17], &v[18], &v[19], &v[20]),
                             22);
            size_t n = unhex(hex, bytes, sizeof bytes);
            assert_int_equal(n, WBRD_TELEMETRY_LEN);
            assert_true(decode_one(bytes, n, &f, &errs));
            const wbrd_telemetry_t *t = &f.u.tel;
            assert_int_equal(f.type, WBRD_TYPE_TELEMETRY);
            assert_int_equal(t->seq, v[0]);
            for (int j = 0; j < 5; j++)
                assert_int_equal(t->duty[j], v[1 + j]);
            assert_int_equal(t->pumps, v[6] | v[7] << 1);
            assert_int_equal(t->vacuum_kpa[0], v[8]);
            assert_int_equal(t->vacuum_kpa[1], v[9]);
            assert_int_equal(t->sealed[0], v[10]);
            assert_int_equal(t->sealed[1], v[11]);
            assert_int_equal(t->watchdog, v[12]);
            assert_int_equal(t->estop, v[13]);
            assert_int_equal(t->fault, v[14]);
            assert_int_equal(t->frame_error, v[15]);
            assert_int_equal(t->errors, v[16]);
            assert_int_equal(t->rejected, v[17]);
            assert_int_equal(t->saturated, v[18]);
            assert_int_equal(t->duty_cap, v[19]);
            assert_int_equal(t->hil, v[20]);
            wbrd_encode_telemetry(t, enc);
            assert_memory_equal(enc, bytes, WBRD_TELEMETRY_LEN);
            counts[2]++;
        } else if (line[0] == 'B') {
            assert_int_equal(sscanf(line, "B %255s %d %d %d", hex, &v[0], &v[1], &v[2]), 4);
            size_t n = unhex(hex, bytes, sizeof bytes);
            assert_int_equal(n, WBRD_BOOT_LEN);
            assert_true(decode_one(bytes, n, &f, &errs));
            assert_int_equal(f.type, WBRD_TYPE_BOOT);
            assert_int_equal(f.u.boot.cause, v[0]);
            assert_int_equal(f.u.boot.vector, v[1]);
            assert_int_equal(f.u.boot.clock, v[2]);
            wbrd_encode_boot(&f.u.boot, enc);
            assert_memory_equal(enc, bytes, WBRD_BOOT_LEN);
            counts[4]++;
        } else if (line[0] == 'P' || line[0] == 'Q') { /* cap frame, info request: one byte */
            bool cap = line[0] == 'P';
            size_t n = cap ? WBRD_CAP_LEN : WBRD_INFO_REQUEST_LEN;
            assert_int_equal(sscanf(line + 1, " %255s %d", hex, &v[0]), 2);
            golden_frame(hex, bytes, n, cap ? WBRD_TYPE_CAP : WBRD_TYPE_INFO_REQUEST, &f);
            assert_int_equal(cap ? f.u.cap : f.u.reserved, v[0]);
            if (cap)
                wbrd_encode_cap(f.u.cap, enc);
            else
                wbrd_encode_info_request(enc);
            if (cap || !v[0]) /* a request with its reserved byte set has no encoder */
                assert_memory_equal(enc, bytes, n);
            counts[cap ? 5 : 6]++;
        } else if (line[0] == 'H') { /* HIL sensor frame */
            assert_int_equal(sscanf(line, "H %255s %d %d %d %x", hex, &v[0], &v[1], &v[2], &x), 5);
            golden_frame(hex, bytes, WBRD_HIL_SENSOR_LEN, WBRD_TYPE_HIL_SENSOR, &f);
            assert_int_equal(f.u.hil.vacuum_kpa[0], v[0]);
            assert_int_equal(f.u.hil.vacuum_kpa[1], v[1]);
            assert_int_equal(f.u.hil.estop_open, v[2]);
            assert_int_equal(f.u.hil.reserved, x);
            wbrd_encode_hil_sensor(&f.u.hil, enc);
            assert_memory_equal(enc, bytes, WBRD_HIL_SENSOR_LEN);
            hil_vectors++;
        } else if (line[0] == 'I') {
            assert_int_equal(sscanf(line, "I %255s %d %d %63s", hex, &v[0], &v[1], build), 4);
            golden_frame(hex, bytes, WBRD_INFO_LEN, WBRD_TYPE_INFO, &f);
            assert_int_equal(f.u.info.protocol, v[0]);
            assert_int_equal(f.u.info.compiled_cap, v[1]);
            assert_string_equal(f.u.info.build, strcmp(build, "-") ? build : "");
            wbrd_encode_info(&f.u.info, enc);
            assert_memory_equal(enc, bytes, WBRD_INFO_LEN);
            counts[7]++;
        } else if (line[0] == 'X') {
            assert_int_equal(sscanf(line, "X %255s", hex), 1);
            size_t n = unhex(hex, bytes, sizeof bytes);
            assert_false(decode_one(bytes, n, &f, &errs));
            x_crc_errors += (int)errs;
            counts[3]++;
        }
    }
    fclose(fp);
    printf("golden: %d CRC, %d command, %d telemetry, %d boot, %d cap, %d info request, %d info, %d corrupt "
           "vectors\n", counts[0], counts[1], counts[2], counts[4], counts[5], counts[6], counts[7], counts[3]);
    assert_int_equal(counts[0], 3);
    assert_int_equal(counts[1], 13);
    assert_int_equal(counts[2], 9);
    assert_int_equal(counts[4], 5);
    assert_int_equal(counts[5], 4);
    assert_int_equal(counts[6], 2);
    assert_int_equal(counts[7], 3);
    assert_int_equal(counts[3], 7);
    assert_int_equal(hil_vectors, 4);
    assert_int_equal(x_crc_errors, 7);
    assert_int_equal(noncanonical, 1); /* seq 17: a direction bit on a zero duty decodes to 0 */
}

/* ------------------------------------------------------------------ fuzz */
static uint64_t rng = 0x9E3779B97F4A7C15ull;
static uint32_t rnd(void) /* xorshift64* */
{
    rng ^= rng >> 12;
    rng ^= rng << 25;
    rng ^= rng >> 27;
    return (uint32_t)((rng * 0x2545F4914F6CDD1Dull) >> 32);
}
static uint32_t rnd_below(uint32_t n) { return rnd() % n; }

#define POOL 256
#define MAX_STREAM 256
#define MAX_SENT 8

static void test_decoder_fuzz_100k_streams(void **state)
{
    (void)state;
    static uint8_t pool[POOL][WBRD_TELEMETRY_LEN];
    static uint8_t pool_len[POOL];
    for (int i = 0; i < POOL; i++) {
        if (i < 200) {
            wbrd_command_t c = {.seq = (uint8_t)rnd(), .pumps = (uint8_t)rnd_below(4), .enable = rnd_below(5) != 0};
            for (int j = 0; j < 5; j++)
                c.duty[j] = (int16_t)((int)rnd_below(511) - 255);
            wbrd_encode_command(&c, pool[i]);
            pool_len[i] = WBRD_COMMAND_LEN;
        } else {
            wbrd_telemetry_t t = {.seq = (uint8_t)rnd(), .pumps = 1, .vacuum_kpa = {(uint8_t)rnd(), 7},
                                  .sealed = {true, false}, .estop = true, .frame_error = rnd_below(2),
                                  .errors = (uint8_t)rnd(), .rejected = (uint8_t)rnd()};
            for (int j = 0; j < 5; j++)
                t.duty[j] = (int16_t)((int)rnd_below(511) - 255);
            wbrd_encode_telemetry(&t, pool[i]);
            pool_len[i] = WBRD_TELEMETRY_LEN;
        }
    }
    static const uint8_t alphabet[] = {0xA5, 0x5A, 0x01, 0x84, 0x00, 0xFF};
    wbrd_decoder_t d;
    wbrd_decoder_init(&d);
    static int expected[100000 * (MAX_SENT + 1)];
    long n_sent = 0, n_got = 0, n_corrupt = 0, next_expected = 0;
    for (long s = 0; s < 100000; s++) {
        uint8_t stream[MAX_STREAM];
        int sent[MAX_SENT], ns = 0, len = 0, pieces = 1 + (int)rnd_below(4);
        for (int p = 0; p < pieces; p++) {
            uint32_t r = rnd_below(100);
            if (r < 35) {
                int k = 1 + (int)rnd_below(12);
                for (int i = 0; i < k; i++)
                    stream[len++] = rnd_below(2) ? alphabet[rnd_below(6)] : (uint8_t)rnd();
            } else if (r < 70) {
                int i = (int)rnd_below(POOL);
                memcpy(stream + len, pool[i], pool_len[i]);
                len += pool_len[i];
                sent[ns++] = i;
            } else {
                int i = (int)rnd_below(POOL), n = pool_len[i];
                uint8_t bad[WBRD_TELEMETRY_LEN];
                memcpy(bad, pool[i], (size_t)n);
                int flips = 1 + (int)rnd_below(3), first = 2 + (int)rnd_below((uint32_t)(n - 2 - flips + 1));
                for (int k = 0; k < flips; k++) /* distinct bytes: never a no-op */
                    bad[first + k] ^= (uint8_t)(1u << rnd_below(8));
                if (rnd_below(10) < 3)
                    n = 3 + (int)rnd_below((uint32_t)(n - 3)); /* truncated */
                memcpy(stream + len, bad, (size_t)n);
                len += n;
                n_corrupt++;
            }
        }
        int sentinel = (int)rnd_below(POOL);
        memcpy(stream + len, pool[sentinel], pool_len[sentinel]);
        len += pool_len[sentinel];
        sent[ns++] = sentinel;
        n_sent += ns;
        for (int i = 0; i < ns; i++)
            expected[n_sent - ns + i] = sent[i];
        for (int i = 0; i < len; i++) {
            wbrd_frame_t f;
            if (!wbrd_decoder_push(&d, stream[i], &f))
                continue;
            uint8_t enc[WBRD_TELEMETRY_LEN];
            if (f.type == WBRD_TYPE_COMMAND)
                wbrd_encode_command(&f.u.cmd, enc);
            else
                wbrd_encode_telemetry(&f.u.tel, enc);
            assert_true(next_expected < n_sent); /* nothing invented */
            int e = expected[next_expected++];  /* in order, nothing lost */
            assert_memory_equal(enc, pool[e], pool_len[e]);
            n_got++;
        }
        assert_true(next_expected >= n_sent - ns); /* the previous streams' frames all came out */
    }
    for (unsigned i = 0; i < WBRD_TELEMETRY_LEN; i++) { /* flush: a frame can wait for a longer candidate */
        wbrd_frame_t f;
        assert_false(wbrd_decoder_push(&d, 0, &f));
    }
    printf("fuzz: 100000 streams, %ld frames sent and decoded, %ld corrupt pieces, %u CRC errors\n", n_sent,
           n_corrupt, (unsigned)d.crc_errors);
    assert_int_equal(n_got, n_sent);
    assert_true(n_corrupt > 40000);
}

/* ------------------------------------------------------------------ board rules */
static wbrd_board_t b;
static const uint16_t no_vac[2] = {0, 0};

static wbrd_command_t cmd(uint8_t seq, int16_t d0, uint8_t pumps, bool enable)
{
    wbrd_command_t c = {.seq = seq, .duty = {d0, 0, 0, 0, 0}, .pumps = pumps, .enable = enable};
    return c;
}

/* The rules' numbers as the tests assert them (config/bridge.yaml's defaults; the tests do
 * not follow a lab's edits of the YAML). */
static void spec_config(wbrd_board_config_t *cfg)
{
    cfg->watchdog_ms = 250;
    cfg->safe_pumps = WBRD_PUMPS_HOLD;
    cfg->seal_on_q8 = 40u * 256u;
    cfg->seal_off_q8 = 25u * 256u;
    cfg->duty_cap = 255;
    cfg->hil = false;
}

static void armed(uint32_t now)
{
    wbrd_board_config_t cfg;
    spec_config(&cfg);
    wbrd_board_init(&b, &cfg);
    wbrd_board_tick(&b, now, no_vac);
    wbrd_command_t c = cmd(1, 0, 3, false);
    assert_true(wbrd_board_handle(&b, &c));
}

static bool send(wbrd_command_t c) { return wbrd_board_handle(&b, &c); }

static void test_power_on_needs_rearm(void **state)
{
    (void)state;
    wbrd_board_config_t cfg;
    spec_config(&cfg);
    wbrd_board_init(&b, &cfg);
    assert_true(b.watchdog);
    assert_int_equal(b.pumps, 3);
    assert_false(send(cmd(1, 50, 1, true)));
    assert_int_equal(b.rejected, 1);
    assert_true(send(cmd(77, 0, 3, false)));
    assert_true(send(cmd(78, 50, 1, true)));
    assert_int_equal(b.duty[0], 50);
    assert_int_equal(b.pumps, 1);
    assert_int_equal(b.seq, 78);
}

static void test_sequence_window(void **state)
{
    (void)state;
    armed(0);
    assert_true(send(cmd(2, 1, 3, true)));
    const struct { uint8_t seq; bool ok; } cases[] = {{2, false}, {130, false}, {1, false}, {129, true},
                                                      {129, false}, {0, true}};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++)
        assert_int_equal(send(cmd(cases[i].seq, 5, 3, true)), cases[i].ok);
    assert_int_equal(b.seq, 0);
    assert_int_equal(b.rejected, 4);
}

static void test_reserved_bits(void **state)
{
    (void)state;
    const uint32_t masks[] = {0x200000u, 0x400u, 0x08u, 0x800000u, 0x8000u, 0x80u};
    for (size_t i = 0; i < 6; i++) {
        armed(0);
        wbrd_command_t c = cmd(2, 10, 3, true);
        c.reserved = masks[i];
        assert_false(send(c));
        assert_int_equal(b.rejected, 1);
        assert_int_equal(b.seq, 1);
        assert_true(send(cmd(2, 10, 3, true)));
    }
}

static void test_watchdog_timing_and_stale(void **state)
{
    (void)state;
    armed(0);
    wbrd_board_tick(&b, 10, no_vac);
    assert_true(send(cmd(2, 50, 1, true)));          /* accepted at 10 ms */
    for (uint32_t t = 11; t < 260; t++) {
        wbrd_board_tick(&b, t, no_vac);
        if (t == 200)
            assert_false(send(cmd(2, 1, 1, true)));  /* a refused frame does not feed */
    }
    assert_false(b.watchdog);
    assert_int_equal(b.duty[0], 50);
    wbrd_board_tick(&b, 260, no_vac);                /* 250 ms after the last accepted frame */
    assert_true(b.watchdog);
    assert_int_equal(b.duty[0], 0);
    assert_int_equal(b.pumps, 3);
    for (uint8_t s = 3; s < 6; s++)
        assert_false(send(cmd(s, 99, 0, true)));     /* stale */
    assert_int_equal(b.duty[0], 0);
    assert_int_equal(b.rejected, 4);
    assert_true(send(cmd(6, 0, 3, false)));          /* re-arm */
    assert_false(b.watchdog);
    assert_true(send(cmd(7, 99, 0, true)));
    assert_int_equal(b.duty[0], 99);
    assert_int_equal(b.pumps, 0);
}

static void test_estop_latch_and_reset(void **state)
{
    (void)state;
    armed(0);
    assert_true(send(cmd(2, 40, 2, true)));
    wbrd_command_t c = cmd(3, 40, 2, true);
    c.estop = true;
    assert_true(send(c));
    assert_true(b.estop);
    assert_int_equal(b.duty[0], 0);
    assert_int_equal(b.pumps, 3);
    assert_true(send(cmd(4, 40, 2, true)));          /* accepted, drives nothing */
    assert_int_equal(b.duty[0], 0);
    c = cmd(5, 0, 3, true);
    c.estop_reset = true;
    assert_false(send(c));                           /* reset needs enable = 0 */
    c = cmd(250, 0, 3, false);
    c.estop = true;
    assert_false(send(c));                           /* out of window, still latches */
    assert_int_equal(b.rejected, 2);
    c = cmd(5, 0, 3, false);
    c.estop_reset = true;
    assert_true(send(c));
    assert_false(b.estop);
    assert_true(send(cmd(6, 40, 2, true)));
    assert_int_equal(b.duty[0], 40);
    b.estop_input = true;                            /* the button */
    wbrd_board_tick(&b, 1, no_vac);
    assert_true(b.estop);
    c = cmd(7, 0, 3, false);
    c.estop_reset = true;
    assert_true(send(c));
    assert_true(b.estop);                            /* still pressed */
    b.estop_input = false;
    c.seq = 8;
    assert_true(send(c));
    assert_false(b.estop);
}

static void test_vacuum_model_and_hysteresis(void **state)
{
    (void)state;
    wbrd_vacuum_model_t m;
    uint16_t q8[2];
    wbrd_vacuum_model_init(&m, 60, 100);
    armed(0);
    assert_true(send(cmd(2, 0, 1, true)));           /* rear pump on at 0 */
    uint32_t sealed_at = 0, unsealed_at = 0;
    for (uint32_t t = 1; t <= 1000; t++) {
        wbrd_vacuum_model_step(&m, b.pumps, q8);
        wbrd_board_tick(&b, t, q8);
        if (t % 200 == 0)
            assert_true(send(cmd((uint8_t)(2 + t / 200), 0, 1, true)));
        if (b.sealed[0] && !sealed_at)
            sealed_at = t;
    }
    assert_int_equal(sealed_at, 110);                /* 60 (1 - 0.99^t) >= 40: t = 110 (exact exp: 109.9) */
    assert_false(b.sealed[1]);
    wbrd_telemetry_t t;
    wbrd_board_telemetry(&b, &t);
    assert_int_equal(t.vacuum_kpa[0], 60);
    assert_int_equal(t.vacuum_kpa[1], 0);
    assert_true(send(cmd(8, 0, 0, true)));           /* pump off: decays */
    for (uint32_t k = 1001; k <= 1300; k++) {
        wbrd_vacuum_model_step(&m, b.pumps, q8);
        wbrd_board_tick(&b, k, q8);
        if (!b.sealed[0] && !unsealed_at)
            unsealed_at = k - 1000;
        if (k == 1200)
            assert_true(send(cmd(9, 0, 0, true)));
    }
    assert_int_equal(unsealed_at, 88);               /* 60 * 0.99^t <= 25: t = 88 (exact exp: 87.5) */
}

static void test_pwm_outputs(void **state)
{
    (void)state;
    armed(0);
    wbrd_command_t c = {.seq = 2, .duty = {255, -128, 0, 1, -255}, .pumps = 2, .enable = true};
    assert_true(send(c));
    uint32_t high[5];
    uint8_t dir;
    wbrd_pwm_outputs(&b, 6000, high, &dir);
    assert_int_equal(high[0], 6000);
    assert_int_equal(high[1], 3012);
    assert_int_equal(high[2], 0);
    assert_int_equal(high[3], 24);
    assert_int_equal(high[4], 6000);
    assert_int_equal(dir, 0x09);
}

static void test_rx_replies_and_frame_error(void **state)
{
    (void)state;
    armed(0);
    uint8_t frame[WBRD_COMMAND_LEN], out[WBRD_REPLY_MAX], op;
    wbrd_command_t c = cmd(2, 7, 3, true);
    wbrd_encode_command(&c, frame);
    frame[5] ^= 1;
    size_t replies = 0;
    for (unsigned i = 0; i < WBRD_COMMAND_LEN; i++)
        replies += wbrd_board_rx(&b, frame[i], out, &op);
    assert_int_equal(replies, 0);                    /* no reply to a corrupt frame */
    frame[5] ^= 1;
    for (unsigned i = 0; i < WBRD_COMMAND_LEN; i++)
        replies += wbrd_board_rx(&b, frame[i], out, &op);
    assert_int_equal(replies, WBRD_TELEMETRY_LEN);   /* armed: the telemetry reply only */
    assert_int_equal(out[11] & 0x20, 0x20);          /* frame_error */
    assert_int_equal(out[14], 1);                    /* errors */
    assert_int_equal(out[3], 2);
    wbrd_board_telemetry_frame(&b, out);
    assert_int_equal(out[11] & 0x20, 0);
}

static size_t rx_frame(const uint8_t *frame, size_t n, uint8_t *out)
{
    size_t got = 0;
    uint8_t op;
    for (size_t i = 0; i < n; i++) {
        size_t k = wbrd_board_rx(&b, frame[i], out, &op);
        if (k)
            got = k;
    }
    return got;
}

static void test_boot_frame_before_the_rearm_reply(void **state)
{
    (void)state;
    wbrd_board_config_t cfg;
    spec_config(&cfg);
    wbrd_board_init(&b, &cfg);
    b.boot = (wbrd_boot_t){.cause = WBRD_RESET_FAULT, .vector = 3, .clock = WBRD_CLOCK_OK};
    uint8_t frame[WBRD_COMMAND_LEN], out[WBRD_REPLY_MAX];
    wbrd_command_t c = cmd(5, 9, 3, true);           /* stale: refused, telemetry only */
    wbrd_encode_command(&c, frame);
    assert_int_equal(rx_frame(frame, sizeof frame, out), WBRD_TELEMETRY_LEN);
    c = cmd(6, 0, 3, false);                         /* the re-arm: boot frame, then telemetry */
    wbrd_encode_command(&c, frame);
    assert_int_equal(rx_frame(frame, sizeof frame, out), WBRD_BOOT_LEN + WBRD_TELEMETRY_LEN);
    const uint8_t boot[WBRD_BOOT_LEN] = {0xA5, 0x5A, 0x83, 0x20, 0x03, 0x00, 0x11, 0xB1}; /* golden B line */
    assert_memory_equal(out, boot, WBRD_BOOT_LEN);
    assert_int_equal(out[WBRD_BOOT_LEN + 2], WBRD_TYPE_TELEMETRY);
    assert_int_equal(out[WBRD_BOOT_LEN + 11] & 0x04, 0); /* watchdog no longer tripped */
    c = cmd(7, 0, 3, false);                         /* armed: telemetry only */
    wbrd_encode_command(&c, frame);
    assert_int_equal(rx_frame(frame, sizeof frame, out), WBRD_TELEMETRY_LEN);
}

static void test_estop_filter_debounce(void **state)
{
    (void)state;
    wbrd_estop_filter_t f;
    wbrd_estop_filter_init(&f, 5);
    assert_false(wbrd_estop_filter_step(&f, false)); /* first sample closed: running at once */
    for (int i = 0; i < 4; i++)
        assert_false(wbrd_estop_filter_step(&f, true)); /* a 4 ms spike: nothing */
    assert_false(wbrd_estop_filter_step(&f, false));
    for (int i = 0; i < 4; i++)
        assert_false(wbrd_estop_filter_step(&f, true));
    assert_true(wbrd_estop_filter_step(&f, true));   /* the 5th open sample in a row: stopped */
    for (int i = 0; i < 4; i++)
        assert_true(wbrd_estop_filter_step(&f, i % 2 == 1)); /* bounce back: still stopped */
    for (int i = 0; i < 4; i++)
        assert_true(wbrd_estop_filter_step(&f, false));
    assert_false(wbrd_estop_filter_step(&f, false)); /* 5 closed in a row: released */
    wbrd_estop_filter_init(&f, 5);
    assert_true(wbrd_estop_filter_step(&f, true));   /* boots with the loop open: stopped at once */
}

static void test_cut_estop_wire_stops_the_motors(void **state)
{
    (void)state;
    wbrd_estop_filter_t f;
    wbrd_estop_filter_init(&f, 5);
    armed(0);
    b.estop_input = wbrd_estop_filter_step(&f, false);
    assert_true(send(cmd(2, 120, 1, true)));
    uint32_t stopped_at = 0;
    for (uint32_t t = 1; t <= 30; t++) {
        b.estop_input = wbrd_estop_filter_step(&f, t >= 10); /* the wire is cut at 10 ms */
        wbrd_board_tick(&b, t, no_vac);
        if (t % 5 == 0)
            send(cmd((uint8_t)(2 + t / 5), 120, 1, true));
        if (b.duty[0] == 0 && !stopped_at)
            stopped_at = t;
    }
    assert_int_equal(stopped_at, 14);                /* 5 open samples: 10..14 ms */
    assert_true(b.estop);
    assert_int_equal(b.pumps, 3);
    uint32_t high[5];
    uint8_t dir;
    wbrd_pwm_outputs(&b, 6000, high, &dir);
    assert_int_equal(high[0], 0);
    assert_int_equal(dir, 0);
    wbrd_command_t c = cmd(20, 0, 3, false);
    c.estop_reset = true;
    assert_true(send(c));
    assert_true(b.estop);                            /* still cut: the reset does not clear it */
    for (uint32_t t = 31; t <= 40; t++) {            /* wire mended: closed again */
        b.estop_input = wbrd_estop_filter_step(&f, false);
        wbrd_board_tick(&b, t, no_vac);
    }
    assert_true(b.estop);                            /* latched until the PC resets it */
    c.seq = 21;
    assert_true(send(c));
    assert_false(b.estop);
}

/* A fresh board (a reset) with this compiled cap, re-armed. */
static void capped_board(uint8_t duty_cap)
{
    wbrd_board_config_t cfg;
    spec_config(&cfg);
    cfg.duty_cap = duty_cap;
    wbrd_board_init(&b, &cfg);
    assert_int_equal(wbrd_board_cap_in_force(&b), duty_cap); /* reset: the compiled cap */
    assert_true(send(cmd(1, 0, 3, false)));
}

static void test_duty_cap_and_saturated_is_no_fault(void **state)
{
    (void)state;
    capped_board(100);
    wbrd_command_t c = {.seq = 2, .duty = {255, -255, 99, -100, 101}, .pumps = 3, .enable = true};
    assert_true(send(c));
    const int16_t want[5] = {100, -100, 99, -100, 100};
    for (int j = 0; j < 5; j++)
        assert_int_equal(b.duty[j], want[j]);
    b.saturated_input = true;
    const uint16_t rail[2] = {255u * 256u, 0};
    wbrd_board_tick(&b, 1, rail);
    wbrd_telemetry_t t;
    wbrd_board_telemetry(&b, &t);
    assert_true(t.saturated);
    assert_false(t.fault);
    assert_int_equal(t.duty[0], 100);                /* still driving */
    b.fault_input = true;                            /* a clock fault is a fault */
    wbrd_board_tick(&b, 2, rail);
    wbrd_board_telemetry(&b, &t);
    assert_true(t.fault);
    assert_int_equal(t.duty[0], 0);
    assert_int_equal(t.pumps, 3);
}

/* The run-time cap (the cap frame): clips every driven duty at once; lowered any time, raised
 * only while no motor is driven; 0 refused; never above the compiled cap; at reset (a fresh
 * init) the compiled cap again. */
static void test_runtime_cap_frame(void **state)
{
    (void)state;
    capped_board(200);
    wbrd_command_t c = {.seq = 2, .duty = {255, -255, 81, -80, 10}, .pumps = 3, .enable = true};
    assert_true(send(c));
    assert_int_equal(b.duty[0], 200);
    uint8_t frame[WBRD_CAP_LEN], out[WBRD_REPLY_MAX];
    wbrd_encode_cap(80, frame);
    assert_int_equal(rx_frame(frame, sizeof frame, out), WBRD_TELEMETRY_LEN); /* the reply: telemetry */
    assert_int_equal(out[2], WBRD_TYPE_TELEMETRY);
    assert_int_equal(out[16], 80);                   /* the cap in force */
    const int16_t want[5] = {80, -80, 80, -80, 10};   /* clipped at once, no new command needed */
    for (int j = 0; j < 5; j++)
        assert_int_equal(b.duty[j], want[j]);
    assert_int_equal(out[4], 80);
    assert_false(wbrd_board_set_cap(&b, 120));       /* a raise while driving: refused */
    assert_false(wbrd_board_set_cap(&b, 0));         /* 0: refused */
    assert_int_equal(b.rejected, 2);
    assert_int_equal(b.cap, 80);
    assert_true(wbrd_board_set_cap(&b, 60));         /* lowering: any time */
    assert_int_equal(b.duty[0], 60);
    c.seq = 3;
    assert_true(send(c));
    assert_int_equal(b.duty[0], 60);
    assert_true(send(cmd(4, 0, 3, false)));          /* enable 0: idle */
    assert_true(wbrd_board_set_cap(&b, 255));        /* a raise while idle: accepted, min with compiled */
    assert_int_equal(wbrd_board_cap_in_force(&b), 200);
    c.seq = 5;
    assert_true(send(c));
    assert_int_equal(b.duty[0], 200);
    uint32_t seq_before = b.seq, accepted = b.accepted;
    assert_true(wbrd_board_set_cap(&b, 30));
    assert_int_equal(b.seq, seq_before);             /* no sequence, no watchdog feed */
    assert_int_equal(b.accepted, accepted);
    capped_board(200);                               /* a reset: the compiled cap again */
    wbrd_telemetry_t t;
    wbrd_board_telemetry(&b, &t);
    assert_int_equal(t.duty_cap, 200);
}

static void test_info_request(void **state)
{
    (void)state;
    armed(0);
    uint8_t req[WBRD_INFO_REQUEST_LEN], out[WBRD_REPLY_MAX];
    wbrd_encode_info_request(req);
    assert_int_equal(rx_frame(req, sizeof req, out), WBRD_INFO_LEN);
    wbrd_frame_t f;
    uint32_t errs;
    assert_true(decode_one(out, WBRD_INFO_LEN, &f, &errs));
    assert_int_equal(f.type, WBRD_TYPE_INFO);
    assert_int_equal(f.u.info.protocol, WBRD_PROTOCOL_VERSION);
    assert_int_equal(f.u.info.compiled_cap, 255);
    assert_string_equal(f.u.info.build, WBRD_BUILD_ID);
    req[3] = 1; /* byte 3 reserved: not answered */
    uint16_t crc = crc16_ccitt(req + 2, 2, 0xFFFF);
    req[4] = (uint8_t)(crc >> 8);
    req[5] = (uint8_t)crc;
    assert_int_equal(rx_frame(req, sizeof req, out), 0);
    assert_int_equal(b.rejected, 0);
}

/* The HIL sensor frame: a normal build refuses it (counted, answered by telemetry); a HIL
 * build takes its vacuum over the board's reading (hysteresis as ever) and its e-stop loop
 * bit as an input (latched; the reset frame clears it only once the bit is clear). */
static void test_hil_sensor_frame(void **state)
{
    (void)state;
    uint8_t h[WBRD_HIL_SENSOR_LEN], out[WBRD_REPLY_MAX];
    wbrd_hil_sensor_t in = {.vacuum_kpa = {45, 10}};
    wbrd_encode_hil_sensor(&in, h);
    armed(0);
    assert_int_equal(rx_frame(h, sizeof h, out), WBRD_TELEMETRY_LEN); /* normal build: refused */
    assert_int_equal(b.rejected, 1);
    assert_int_equal(out[11] & 0x80, 0); /* telemetry: not a HIL build */
    wbrd_board_tick(&b, 1, no_vac);
    assert_false(b.sealed[0]);
    b.cfg.hil = true;
    assert_int_equal(rx_frame(h, sizeof h, out), 0); /* accepted: no answer */
    wbrd_board_tick(&b, 2, no_vac);
    assert_true(b.sealed[0]);
    assert_false(b.sealed[1]);
    assert_int_equal(b.rejected, 1);
    wbrd_board_telemetry_frame(&b, out);
    assert_int_equal(out[11] & 0x80, 0x80);
    assert_int_equal(out[12], 45);
    in.vacuum_kpa[0] = 25; /* at seal_off: unsealed */
    in.estop_open = true;
    wbrd_encode_hil_sensor(&in, h);
    rx_frame(h, sizeof h, out);
    wbrd_board_tick(&b, 3, no_vac);
    assert_false(b.sealed[0]);
    assert_true(b.estop);
    assert_int_equal(b.duty[0], 0);
    wbrd_command_t reset = cmd(2, 0, 3, false);
    reset.estop_reset = true;
    assert_true(send(reset));
    assert_true(b.estop); /* the loop is still open */
    in.estop_open = false;
    in.reserved = 0x02;
    wbrd_encode_hil_sensor(&in, h);
    assert_int_equal(rx_frame(h, sizeof h, out), WBRD_TELEMETRY_LEN); /* a reserved bit: refused */
    assert_int_equal(b.rejected, 2);
    in.reserved = 0;
    wbrd_encode_hil_sensor(&in, h);
    rx_frame(h, sizeof h, out);
    reset.seq = 3;
    assert_true(send(reset));
    assert_false(b.estop);
}

int main(int argc, char **argv)
{
    golden_path = argc > 1 ? argv[1] : "test/golden_frames.txt";
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_golden_vectors),
        cmocka_unit_test(test_decoder_fuzz_100k_streams),
        cmocka_unit_test(test_power_on_needs_rearm),
        cmocka_unit_test(test_sequence_window),
        cmocka_unit_test(test_reserved_bits),
        cmocka_unit_test(test_watchdog_timing_and_stale),
        cmocka_unit_test(test_estop_latch_and_reset),
        cmocka_unit_test(test_vacuum_model_and_hysteresis),
        cmocka_unit_test(test_pwm_outputs),
        cmocka_unit_test(test_rx_replies_and_frame_error),
        cmocka_unit_test(test_boot_frame_before_the_rearm_reply),
        cmocka_unit_test(test_estop_filter_debounce),
        cmocka_unit_test(test_cut_estop_wire_stops_the_motors),
        cmocka_unit_test(test_duty_cap_and_saturated_is_no_fault),
        cmocka_unit_test(test_runtime_cap_frame),
        cmocka_unit_test(test_info_request),
        cmocka_unit_test(test_hil_sensor_frame),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
