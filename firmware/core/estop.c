#include "estop.h"

void wbrd_estop_filter_init(wbrd_estop_filter_t *f, uint32_t ms)
{
    f->ms = ms ? ms : 1u;
    f->count = 0;
    f->open = true;
    f->started = false;
}

bool wbrd_estop_filter_step(wbrd_estop_filter_t *f, bool raw_open)
{
    if (!f->started) {
        f->started = true;
        f->open = raw_open;
        return f->open;
    }
    if (raw_open == f->open) {
        f->count = 0;
    } else if (++f->count >= f->ms) {
        f->open = raw_open;
        f->count = 0;
    }
    return f->open;
}
