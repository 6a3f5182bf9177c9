/*
 * rths/hal.h -- the I/O interface between the tick and the laboratory.
 *
 * The tick reads one rths_hal_in and writes one rths_hal_out per period.  Backends
 * (loopback, shared memory to rths-emu, UDP to a servo controller, the emulated
 * laboratory of hil/include/rths_lab.h) implement rths_hal; the firmware cannot tell
 * them apart.  One loop drives every backend: rths_loop_step (rths/loop.h).
 * read/write are called from the real-time thread: they must not block, allocate or
 * take locks.  read() returns RTHS_OK with *in filled, or an error with *in unchanged
 * (the loop keeps the previous reading and flags the period stale).
 * Units SI: m, N, A.
 */
#ifndef RTHS_HAL_H
#define RTHS_HAL_H

#include <stdint.h>
#include "rths/limits.h"
#include "rths/status.h"

typedef struct {
  uint64_t tick;                  /* backend's exchange counter (for missed-exchange checks) */
  double disp[RTHS_MAX_ACT];      /* measured actuator displacement, m */
  double force[RTHS_MAX_ACT];     /* measured force (load cell), N */
  double current[RTHS_MAX_ACT];   /* measured MR damper current, A */
  uint32_t stale;                 /* nonzero: the backend had no new sample this period */
  uint32_t interlock;             /* nonzero: the hardware E-stop / interlock input is
                                     tripped (open chain) */
} rths_hal_in;

typedef struct {
  double cmd_disp[RTHS_MAX_ACT];     /* actuator displacement command, m */
  double cmd_current[RTHS_MAX_ACT];  /* MR damper current command, A */
  uint32_t enable;                   /* 1 while the controller drives the actuators */
  uint32_t state;                    /* firmware run state after this period (rths_run_state:
                                        0 IDLE = no configuration loaded yet), set by the tick */
} rths_hal_out;

typedef struct rths_hal {
  void *ctx;
  /* both return RTHS_OK or RTHS_E_HAL; never block */
  rths_status (*read)(void *ctx, rths_hal_in *in);
  rths_status (*write)(void *ctx, const rths_hal_out *out);
  const char *name;
} rths_hal;

#endif /* RTHS_HAL_H */
