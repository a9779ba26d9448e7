/* WBRD protocol v3 frames (layout: src/wbrd_bridge/wbrd_bridge/protocol.py docstring).
 * The decoder is byte-at-a-time and follows exactly the algorithm of the Python
 * FrameDecoder: find the sync word, read the type, wait for the whole frame, check the
 * CRC; on a CRC error drop one byte and rescan (so a frame starting inside a corrupt
 * one is found). No heap; at most one frame per byte pushed. */
#ifndef WBRD_FRAME_H
#define WBRD_FRAME_H
#include <stdbool.h>
#include <stdint.h>

#define WBRD_SYNC0 0xA5u
#define WBRD_SYNC1 0x5Au
#define WBRD_PROTOCOL_VERSION 3u  /* the info frame's byte 3 */
#define WBRD_TYPE_COMMAND 0x01u
#define WBRD_TYPE_CAP 0x02u       /* PC -> board: the run-time duty cap (lowered-only safe) */
#define WBRD_TYPE_INFO_REQUEST 0x03u /* PC -> board: answered by the info frame */
#define WBRD_TYPE_HIL_SENSOR 0x04u /* PC -> board: a twin's vacuum and e-stop loop (HIL builds accept it) */
#define WBRD_TYPE_TELEMETRY 0x84u /* v3 (v2: 0x82, 18 bytes, no cap byte) */
#define WBRD_TYPE_BOOT 0x83u      /* board -> PC: why it reset, how its clock came up */
#define WBRD_TYPE_INFO 0x85u      /* board -> PC: protocol version, compiled cap, build identity */
#define WBRD_COMMAND_LEN 14u
#define WBRD_CAP_LEN 6u
#define WBRD_INFO_REQUEST_LEN 6u
#define WBRD_HIL_SENSOR_LEN 8u
#define WBRD_HIL_ESTOP_OPEN 0x01u /* HIL sensor byte 5 bit 0; bits 1-7 reserved */
#define WBRD_TELEMETRY_LEN 19u
#define WBRD_BOOT_LEN 8u
#define WBRD_INFO_LEN 31u
#define WBRD_BUILD_LEN 24u        /* info frame: build identity, ASCII, NUL-padded */
#define WBRD_FRAME_MAX WBRD_INFO_LEN /* the longest frame */
#ifdef WBRD_TEST_HOOKS
/* Test builds only (the QEMU image; absent from the TM4C1294 image): sync, 0x7E, op, a 32-bit
 * big-endian argument, CRC. PC -> board: WBRD_TEST_FAULT, _HANG, _CLOCK_ON (argument 0);
 * board -> PC: WBRD_TEST_CLOCK (argument: board ms of the telemetry just sent) and
 * WBRD_TEST_HANG_MS (after a hang reset: ms from the injection to the watchdog interrupt). */
#define WBRD_TYPE_TEST 0x7Eu
#define WBRD_TEST_LEN 10u
#define WBRD_TEST_FAULT 1u
#define WBRD_TEST_HANG 2u
#define WBRD_TEST_CLOCK_ON 3u
#define WBRD_TEST_CLOCK 0x81u
#define WBRD_TEST_HANG_MS 0x82u
#endif

/* Reset cause bits (boot frame byte 3), from the chip's reset-cause register (RESC) and the
 * note the fault and watchdog handlers leave in RAM that survives the reset. */
#define WBRD_RESET_POWER_ON 0x01u  /* RESC.POR */
#define WBRD_RESET_EXTERNAL 0x02u  /* RESC.EXT: the RST pin (LaunchPad reset button, debugger) */
#define WBRD_RESET_BROWN_OUT 0x04u /* RESC.BOR */
#define WBRD_RESET_WATCHDOG 0x08u  /* RESC.WDT0 / WDT1: the main loop hung */
#define WBRD_RESET_SOFTWARE 0x10u  /* RESC.SW with no fault note: a requested reset */
#define WBRD_RESET_FAULT 0x20u     /* RESC.SW after the fault handler: vector = the exception */
#define WBRD_RESET_OTHER 0x40u     /* RESC.MOSCFAIL, HSSR, HIB */
#define WBRD_RESET_UNKNOWN 0x80u   /* RESC read 0 */
/* Clock status (boot frame byte 5); not 0 = a clock fault: on PIOSC, no motor output. */
#define WBRD_CLOCK_OK 0u
#define WBRD_CLOCK_NO_CRYSTAL 1u   /* MOSC did not power up within the bounded wait */
#define WBRD_CLOCK_NO_PLL_LOCK 2u  /* the PLL did not lock within the bounded wait */
#define WBRD_N_JOINTS 5

#define WBRD_FLAG_ENABLE 0x01u
#define WBRD_FLAG_ESTOP 0x02u
#define WBRD_FLAG_ESTOP_RESET 0x04u
#define WBRD_RESERVED_DIRECTION 0xE0u
#define WBRD_RESERVED_PUMPS 0xFCu
#define WBRD_RESERVED_FLAGS 0xF8u

typedef struct {
    uint8_t seq;
    int16_t duty[WBRD_N_JOINTS]; /* signed, -255..255, body numbering */
    uint8_t pumps;               /* bit 0 rear, bit 1 front */
    bool enable, estop, estop_reset;
    uint32_t reserved;           /* direction << 16 | pumps << 8 | flags, reserved bits only */
} wbrd_command_t;

typedef struct {
    uint8_t seq;
    int16_t duty[WBRD_N_JOINTS];
    uint8_t pumps;
    uint8_t vacuum_kpa[2];
    bool sealed[2];
    bool watchdog, estop, fault, frame_error, saturated;
    bool hil; /* status bit 7: a HIL build (accepts HIL sensor frames) */
    uint8_t errors, rejected;
    uint8_t duty_cap; /* the cap in force, counts */
} wbrd_telemetry_t;

typedef struct {
    uint8_t protocol;                   /* WBRD_PROTOCOL_VERSION of the firmware */
    uint8_t compiled_cap;               /* wbrd_board.duty_cap it was built with */
    char build[WBRD_BUILD_LEN + 1];     /* build identity, NUL-terminated */
} wbrd_info_t;

typedef struct {
    uint8_t vacuum_kpa[2]; /* rear, front: kPa below ambient */
    bool estop_open;       /* the e-stop loop open */
    uint8_t reserved;      /* byte 5 bits 1-7 seen (must be 0) */
} wbrd_hil_sensor_t;

typedef struct {
    uint8_t cause;  /* WBRD_RESET_* bits */
    uint8_t vector; /* exception number of the fault (or watchdog interrupt) before the reset, 0 = none */
    uint8_t clock;  /* WBRD_CLOCK_* */
} wbrd_boot_t;

typedef struct {
    uint8_t type; /* WBRD_TYPE_COMMAND, _CAP, _INFO_REQUEST, _TELEMETRY, _BOOT, _INFO (or _TEST) */
    union {
        wbrd_command_t cmd;
        uint8_t cap;      /* WBRD_TYPE_CAP */
        uint8_t reserved; /* WBRD_TYPE_INFO_REQUEST: its byte 3 (must be 0) */
        wbrd_hil_sensor_t hil; /* WBRD_TYPE_HIL_SENSOR */
        wbrd_telemetry_t tel;
        wbrd_boot_t boot;
        wbrd_info_t info;
        struct {
            uint8_t op;
            uint32_t arg;
        } test;
    } u;
} wbrd_frame_t;

typedef struct {
    uint8_t buf[WBRD_FRAME_MAX];
    uint8_t len;
    uint32_t crc_errors; /* corrupt frames seen */
} wbrd_decoder_t;

void wbrd_decoder_init(wbrd_decoder_t *d);
/* One byte in; true (and *out filled) when it completed a CRC-valid frame. */
bool wbrd_decoder_push(wbrd_decoder_t *d, uint8_t byte, wbrd_frame_t *out);

void wbrd_encode_command(const wbrd_command_t *c, uint8_t out[WBRD_COMMAND_LEN]);
void wbrd_encode_telemetry(const wbrd_telemetry_t *t, uint8_t out[WBRD_TELEMETRY_LEN]);
void wbrd_encode_boot(const wbrd_boot_t *b, uint8_t out[WBRD_BOOT_LEN]);
void wbrd_encode_cap(uint8_t cap, uint8_t out[WBRD_CAP_LEN]);
void wbrd_encode_info_request(uint8_t out[WBRD_INFO_REQUEST_LEN]);
void wbrd_encode_hil_sensor(const wbrd_hil_sensor_t *h, uint8_t out[WBRD_HIL_SENSOR_LEN]);
void wbrd_encode_info(const wbrd_info_t *i, uint8_t out[WBRD_INFO_LEN]);
#ifdef WBRD_TEST_HOOKS
void wbrd_encode_test(uint8_t op, uint32_t arg, uint8_t out[WBRD_TEST_LEN]);
#endif

#endif
