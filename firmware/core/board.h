/* The board's rules: the C port of src/wbrd_bridge/wbrd_bridge/board.py (same rules, same
 * order; read that module's docstring). Pure: time is a millisecond count given by the
 * caller, vacuum a reading in kPa * 256 given by the caller; no I/O. */
#ifndef WBRD_BOARD_H
#define WBRD_BOARD_H
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "frame.h"

#define WBRD_SEQ_WINDOW 127u  /* accepted: seq 1..127 ahead of the last accepted, mod 256 */
#define WBRD_PUMPS_HOLD 0x3u  /* both pumps on (holding) */
/* the longest reply: boot + telemetry (a re-arm) or the info frame */
#define WBRD_REPLY_MAX (WBRD_INFO_LEN > WBRD_BOOT_LEN + WBRD_TELEMETRY_LEN ? WBRD_INFO_LEN : WBRD_BOOT_LEN + WBRD_TELEMETRY_LEN)

typedef struct {
    uint32_t watchdog_ms;  /* no accepted frame for this long -> trip (default 250) */
    uint8_t safe_pumps;    /* pump outputs on a trip (default both holding) */
    uint16_t seal_on_q8;   /* sealed at >= this vacuum, kPa * 256 (default 40 kPa) */
    uint16_t seal_off_q8;  /* unsealed at <= this (default 25 kPa) */
    uint8_t duty_cap;      /* compiled cap: |duty| driven at most (clipped above; default 255) */
    bool hil;              /* a HIL build (WBRD_HIL, make HIL=1): accepts HIL sensor frames */
} wbrd_board_config_t;

typedef struct {
    wbrd_board_config_t cfg;
    wbrd_decoder_t dec;
    uint32_t now_ms, last_valid_ms;
    wbrd_command_t cmd;     /* the last accepted frame */
    uint8_t seq;            /* its seq */
    bool watchdog, estop, fault;
    bool estop_input, fault_input; /* board inputs, set by the port (e-stop debounced) */
    bool saturated_input;          /* a vacuum sensor at its rail: reported, not a fault */
    wbrd_boot_t boot;              /* reset cause and clock status, set by the port at boot */
    int16_t duty[WBRD_N_JOINTS];   /* driven now */
    uint8_t pumps;                 /* driven now */
    uint16_t vacuum_q8[2];
    bool sealed[2];
    uint8_t rejected;
    uint8_t cap;                   /* run-time cap (the PC's cap frame); reset: cfg.duty_cap */
    uint32_t errors_seen;          /* decoder.crc_errors at the last telemetry */
    uint32_t accepted;             /* frames accepted (for tests) */
    bool hil_active;               /* a HIL sensor frame was accepted: its readings replace the inputs' */
    uint16_t hil_vacuum_q8[2];     /* its vacuum, kPa * 256 */
    bool hil_estop;                /* its e-stop loop bit */
} wbrd_board_t;

/* The constants of config/bridge.yaml (section wbrd_board, via the generated wbrd_config.h). */
void wbrd_board_default_config(wbrd_board_config_t *cfg);
void wbrd_board_init(wbrd_board_t *b, const wbrd_board_config_t *cfg);
/* One HIL sensor frame -> accepted? (HIL builds only, no reserved bit; else refused, counted.) */
bool wbrd_board_hil_sensor(wbrd_board_t *b, const wbrd_hil_sensor_t *h);
/* Advance to now_ms with the current vacuum reading (kPa * 256 per cup): hysteresis,
 * inputs, watchdog. Call every 1 ms. */
void wbrd_board_tick(wbrd_board_t *b, uint32_t now_ms, const uint16_t vacuum_q8[2]);
/* One CRC-valid command frame -> accepted? */
bool wbrd_board_handle(wbrd_board_t *b, const wbrd_command_t *c);
/* One cap frame -> accepted? Lowered-only safe: a cap <= the run-time cap any time, a higher
 * one only while no motor is driven (watchdog, e-stop, fault, last command enable = 0); 0 refused. */
bool wbrd_board_set_cap(wbrd_board_t *b, uint8_t cap);
/* min(run-time cap, compiled cap): what the board clips |duty| to. */
uint8_t wbrd_board_cap_in_force(const wbrd_board_t *b);
void wbrd_board_info_frame(const wbrd_board_t *b, uint8_t out[WBRD_INFO_LEN]);
/* One byte from the PC -> bytes to send back in out (0 = none): after every CRC-valid
 * command or cap frame the telemetry reply (accepted or refused), preceded by the boot frame
 * when a command frame re-armed the board (watchdog tripped -> armed: at activation, the PC
 * learns why the board last reset); after an info request (byte 3 = 0) the info frame. In a
 * test build a test frame sets *test_op (else 0). */
size_t wbrd_board_rx(wbrd_board_t *b, uint8_t byte, uint8_t out[WBRD_REPLY_MAX], uint8_t *test_op);
void wbrd_board_boot_frame(const wbrd_board_t *b, uint8_t out[WBRD_BOOT_LEN]);
void wbrd_board_telemetry(wbrd_board_t *b, wbrd_telemetry_t *t);
void wbrd_board_telemetry_frame(wbrd_board_t *b, uint8_t out[WBRD_TELEMETRY_LEN]);
/* Driven duty -> PWM high-time counts for a period of `period` counts, and direction pins. */
void wbrd_pwm_outputs(const wbrd_board_t *b, uint32_t period, uint32_t high[WBRD_N_JOINTS], uint8_t *dir_bits);

#endif
