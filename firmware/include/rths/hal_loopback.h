/*
 * rths/hal_loopback.h -- the loopback I/O backend: no laboratory at all.
 *
 * read() returns the previous period's commands as the measurement (displacement =
 * last displacement command, current = last current command), force 0, never stale.
 * For bring-up and soak runs of rths-target (--io loopback) without any I/O.
 */
#ifndef RTHS_HAL_LOOPBACK_H
#define RTHS_HAL_LOOPBACK_H

#include <stdint.h>
#include "rths/hal.h"
#include "rths/status.h"

typedef struct {
  uint64_t tick;       /* writes so far */
  rths_hal_out last;   /* last commands written */
} rths_hal_loopback;

/* Reset *l and fill *hal with this backend.  RTHS_E_NULL. */
RTHS_MUST_CHECK rths_status rths_hal_loopback_attach(rths_hal_loopback *l, rths_hal *hal);

#endif /* RTHS_HAL_LOOPBACK_H */
