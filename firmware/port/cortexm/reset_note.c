#include "reset_note.h"

#include "cortexm_regs.h"
#include "systick.h"

/* TM4C1294NCPDT datasheet table 5-9 / TivaWare hw_sysctl.h: RESC at 0x400FE05C, bits
 * EXT 0, POR 1, BOR 2, WDT0 3, SW 4, WDT1 5, HIB 6, HSSR 12, MOSCFAIL 16. The LM3S6965's
 * RESC has the same address and bits 0-5 (DS-LM3S6965, "Reset Cause"). */
#define SYSCTL_RESC REG32(0x400FE05Cu)
#define RESC_EXT (1u << 0)
#define RESC_POR (1u << 1)
#define RESC_BOR (1u << 2)
#define RESC_WDT0 (1u << 3)
#define RESC_SW (1u << 4)
#define RESC_WDT1 (1u << 5)
#define RESC_OTHER ((1u << 6) | (1u << 12) | (1u << 16))

__attribute__((section(".noinit"))) static volatile uint32_t note_kind, note_vector, note_ms;

void reset_note_set(uint32_t kind, uint32_t vector)
{
    note_vector = vector;
    note_ms = systick_millis();
    note_kind = kind;
}

void reset_cause_take(wbrd_boot_t *out, uint32_t *ms)
{
    *ms = note_ms;
    uint32_t resc = SYSCTL_RESC;
    SYSCTL_RESC = SYSCTL_RESC & ~resc;
    uint32_t kind = note_kind, vector = note_vector;
    note_kind = 0;
    note_vector = 0;
    uint8_t cause = 0;
    if (resc & RESC_POR)
        cause |= WBRD_RESET_POWER_ON;
    if (resc & RESC_EXT)
        cause |= WBRD_RESET_EXTERNAL;
    if (resc & RESC_BOR)
        cause |= WBRD_RESET_BROWN_OUT;
    if (resc & (RESC_WDT0 | RESC_WDT1))
        cause |= WBRD_RESET_WATCHDOG;
    if (resc & RESC_SW)
        cause |= kind == RESET_NOTE_FAULT ? WBRD_RESET_FAULT : WBRD_RESET_SOFTWARE;
    if (resc & RESC_OTHER)
        cause |= WBRD_RESET_OTHER;
    if (!resc)
        cause |= WBRD_RESET_UNKNOWN;
    /* The note counts only when RESC shows the reset it explains (a power cycle may leave
     * SRAM as it was) or when RESC says nothing at all (reads 0: QEMU's lm3s6965 model sets
     * no reset cause; UNKNOWN stays set to say so). */
    bool fault = kind == RESET_NOTE_FAULT && (resc & RESC_SW || !resc);
    bool hang = kind == RESET_NOTE_HANG && (resc & (RESC_WDT0 | RESC_WDT1) || !resc);
    if (!resc && fault)
        cause |= WBRD_RESET_FAULT;
    if (!resc && hang)
        cause |= WBRD_RESET_WATCHDOG;
    bool explained = fault || hang;
    out->cause = cause;
    out->vector = explained ? (uint8_t)vector : 0u;
}
