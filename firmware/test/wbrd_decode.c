/* Host tool: a byte stream on stdin -> one line per decoded frame on stdout, in the golden
 * file's format without the hex ("C seq d1..d5 rear front enable estop reset reserved" /
 * "T ...", "P cap", "Q reserved", "H rear front estop_open reserved", "I protocol cap build"), then "E <corrupt frames>". tests/firmware/test_c_codec.py feeds it the same
 * streams as the Python FrameDecoder and compares. */
#include <stdio.h>

#include "frame.h"

int main(void)
{
    wbrd_decoder_t d;
    wbrd_frame_t f;
    int c;
    wbrd_decoder_init(&d);
    while ((c = getchar()) != EOF) {
        if (!wbrd_decoder_push(&d, (uint8_t)c, &f))
            continue;
        if (f.type == WBRD_TYPE_BOOT) {
            printf("B %u %u %u\n", f.u.boot.cause, f.u.boot.vector, f.u.boot.clock);
        } else if (f.type == WBRD_TYPE_CAP) {
            printf("P %u\n", f.u.cap);
        } else if (f.type == WBRD_TYPE_INFO_REQUEST) {
            printf("Q %u\n", f.u.reserved);
        } else if (f.type == WBRD_TYPE_HIL_SENSOR) {
            printf("H %u %u %d %x\n", f.u.hil.vacuum_kpa[0], f.u.hil.vacuum_kpa[1], f.u.hil.estop_open, f.u.hil.reserved);
        } else if (f.type == WBRD_TYPE_INFO) {
            printf("I %u %u %s\n", f.u.info.protocol, f.u.info.compiled_cap, f.u.info.build[0] ? f.u.info.build : "-");
        } else if (f.type == WBRD_TYPE_COMMAND) {
            const wbrd_command_t *m = &f.u.cmd;
            printf("C %u %d %d %d %d %d %u %u %d %d %d %x\n", m->seq, m->duty[0], m->duty[1], m->duty[2], m->duty[3],
                   m->duty[4], m->pumps & 1u, m->pumps >> 1, m->enable, m->estop, m->estop_reset,
                   (unsigned)m->reserved);
        } else {
            const wbrd_telemetry_t *t = &f.u.tel;
            printf("T %u %d %d %d %d %d %u %u %u %u %d %d %d %d %d %d %u %u", t->seq, t->duty[0], t->duty[1],
                   t->duty[2], t->duty[3], t->duty[4], t->pumps & 1u, t->pumps >> 1, t->vacuum_kpa[0],
                   t->vacuum_kpa[1], t->sealed[0], t->sealed[1], t->watchdog, t->estop, t->fault, t->frame_error,
                   t->errors, t->rejected);
            printf(" %d %u %d\n", t->saturated, t->duty_cap, t->hil);
        }
    }
    printf("E %u\n", (unsigned)d.crc_errors);
    return 0;
}
