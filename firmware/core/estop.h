/* The e-stop input's debounce. The loop is normally closed (the e-stop's auxiliary contact,
 * closed while released): open or cut = stopped. The filtered state takes the first sample
 * as it is (a board that boots with the loop open is stopped at once) and then changes only
 * after `ms` consecutive samples (one per 1 ms tick) of the other state, so a bounce or a
 * spike shorter than that changes nothing. */
#ifndef WBRD_ESTOP_H
#define WBRD_ESTOP_H
#include <stdbool.h>
#include <stdint.h>

typedef struct {
    uint32_t ms;    /* samples of the other state needed to change (>= 1) */
    uint32_t count; /* consecutive samples differing from `open` so far */
    bool open;      /* the filtered state: true = loop open = stopped */
    bool started;
} wbrd_estop_filter_t;

void wbrd_estop_filter_init(wbrd_estop_filter_t *f, uint32_t ms);
/* One raw sample (true = the loop reads open); the filtered state after it. */
bool wbrd_estop_filter_step(wbrd_estop_filter_t *f, bool raw_open);

#endif
