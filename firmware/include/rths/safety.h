/*
 * rths/safety.h -- per-tick actuator safety filter (rths_safe_*).
 *
 * rths_safe_filter() takes the requested commands and the measurements of every
 * actuator and returns the commands to send.  Checks, per actuator (0 disables a
 * check where stated):
 *   NONFINITE    any input (request, measured position, force, MR request) NaN/Inf
 *   STROKE_CMD   requested command outside [x_min, x_max]
 *   STROKE_MEAS  measured position outside [x_min, x_max]
 *   VEL_CMD      |u_req^k - u_req^{k-1}| / dt > v_max
 *   VEL_MEAS     |x_m^k - x_m^{k-1}| / dt > v_max_meas          (0: off)
 *   ACC_CMD      |u_req^k - 2 u_req^{k-1} + u_req^{k-2}| / dt^2 > a_max  (0: off)
 *   FORCE        |f_m| > f_max                                   (0: off)
 *   JUMP         |x_m^k - x_m^{k-1}| > jump_max (one tick)       (0: off)
 *   STUCK        x_m unchanged (|dx_m| <= stuck_eps each tick) for stuck_ticks ticks
 *                while the sent command moved by more than stuck_move   (0: off)
 *   OVERRUN      overruns reported by the caller, summed, exceed overrun_budget
 *   EXTERNAL     rths_safe_trip() (operator stop, integrator fault, ...)
 *   SENSOR_LOST  rths_safe_trip() by exec: the backend flagged its readings stale for
 *                more consecutive ticks than the configured sensor timeout
 *   ENERGY       rths_safe_trip() by exec: the online energy stability indicator
 *                (rths/safe_ind.h) found the loop injecting more energy than the
 *                numerical substructure dissipates
 *   INTERLOCK    rths_safe_trip() by exec: the lab's hardware E-stop / interlock input
 *                (rths_hal_in.interlock) is tripped
 * Command rate limit (no trip): the sent command changes by at most rate_max dt per
 * tick (0: off).  MR requests are clamped to [0, i_max].
 * Any trip (first trip wins: its reason, tick and actuator are kept): every actuator
 * ramps from its last sent command to a hold position -- its MEASURED position at the
 * trip, clamped to the stroke; for a sensor fault of the tripping actuator (NONFINITE,
 * STROKE_MEAS, VEL_MEAS, JUMP) its last plausible (previous) reading, for STUCK its last
 * sent command -- at v_hold, so |delta u_cmd| <=
 * v_hold dt every tick (no command jump); MR outputs go to i_safe.  The filter keeps
 * running (outputs, tick count, logging) in the held state until rths_safe_reset().
 */
#ifndef RTHS_SAFETY_H
#define RTHS_SAFETY_H

#include <stdint.h>
#include "rths/limits.h"
#include "rths/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
  RTHS_SAFE_OK = 0,
  RTHS_SAFE_NONFINITE,
  RTHS_SAFE_STROKE_CMD,
  RTHS_SAFE_STROKE_MEAS,
  RTHS_SAFE_VEL_CMD,
  RTHS_SAFE_VEL_MEAS,
  RTHS_SAFE_ACC_CMD,
  RTHS_SAFE_FORCE,
  RTHS_SAFE_JUMP,
  RTHS_SAFE_STUCK,
  RTHS_SAFE_OVERRUN,
  RTHS_SAFE_EXTERNAL,
  RTHS_SAFE_SENSOR_LOST, /* the I/O backend delivered no new sample for too long (exec) */
  RTHS_SAFE_ENERGY,      /* online energy stability indicator (rths/safe_ind.h) tripped */
  RTHS_SAFE_INTERLOCK,   /* the hardware E-stop / interlock input is tripped (exec) */
  RTHS_SAFE_N_REASONS
} rths_safe_reason;

typedef struct {
  double x_min, x_max; /* stroke, m: finite, x_min < x_max */
  double v_max;        /* command velocity limit, m/s: finite, > 0 */
  double v_max_meas;   /* measured velocity limit, m/s: finite, >= 0 (0: off) */
  double a_max;        /* command acceleration limit, m/s^2: finite, >= 0 (0: off) */
  double f_max;        /* force limit, N: finite, >= 0 (0: off) */
  double rate_max;     /* command rate limit, m/s: finite, >= 0 (0: off) */
  double jump_max;     /* measured jump per tick, m: finite, >= 0 (0: off) */
  uint32_t stuck_ticks;/* ticks without sensor change (0: off), <= 1e7 */
  double stuck_eps;    /* m: finite, >= 0; "unchanged" means |dx_m| <= stuck_eps */
  double stuck_move;   /* m: finite, > 0 when stuck_ticks > 0 */
  double i_max;        /* MR current (or voltage) limit, A: finite, >= 0 */
  double i_safe;       /* MR safe current, A: 0 <= i_safe <= i_max */
} rths_safe_act_limits;

typedef struct {
  uint32_t n_act;          /* 1..RTHS_MAX_ACT */
  double dt;               /* tick, s: finite, 1e-6 <= dt <= 0.1 */
  double v_hold;           /* ramp-to-hold velocity, m/s: finite, > 0 */
  uint32_t overrun_budget; /* overruns tolerated (the next one trips) */
  rths_safe_act_limits act[RTHS_MAX_ACT];
} rths_safe_config;

typedef struct {
  const double *u_req;  /* requested commands, m [n_act] */
  const double *x_meas; /* measured positions, m [n_act] */
  const double *f_meas; /* measured forces, N [n_act] (may be NULL: not checked) */
  const double *i_req;  /* requested MR currents, A [n_act] (may be NULL) */
  uint32_t overruns;    /* overruns since the previous call */
} rths_safe_input;

typedef struct {
  double u_cmd[RTHS_MAX_ACT]; /* commands to send, m */
  double i_cmd[RTHS_MAX_ACT]; /* MR currents to send, A */
  int tripped;                /* 1 once any check tripped */
} rths_safe_output;

typedef struct {
  rths_safe_config cfg;
  uint64_t tick;                  /* calls since reset */
  int tripped;
  rths_safe_reason reason;        /* first trip */
  uint64_t trip_tick;             /* tick of the first trip */
  uint32_t trip_act;              /* actuator of the first trip (0 for OVERRUN/EXTERNAL) */
  uint32_t overruns;              /* summed overruns */
  int started;                    /* previous samples exist */
  double u_prev[RTHS_MAX_ACT];    /* last sent command */
  double ur1[RTHS_MAX_ACT], ur2[RTHS_MAX_ACT]; /* last two requested commands */
  uint32_t n_req;                 /* requests seen (saturates at 2) */
  double xm_prev[RTHS_MAX_ACT];   /* last finite measured position */
  uint32_t stuck_n[RTHS_MAX_ACT]; /* ticks without sensor change */
  double u_at_change[RTHS_MAX_ACT]; /* sent command when the sensor last changed */
  double hold[RTHS_MAX_ACT];      /* hold positions after a trip */
  int hold_set;                   /* hold positions computed */
  uint32_t n_rate_clamped;        /* ticks where the rate limit engaged */
} rths_safe_state;

/* Codes: RTHS_E_NULL, RTHS_E_SAFE_PARAM (any field; *why names it).  Bad config
 * changes nothing.  Resets the state. */
RTHS_MUST_CHECK rths_status rths_safe_configure(rths_safe_state *s, const rths_safe_config *cfg,
                                               const char **why);
/* Clears the trip and the history (re-arm). */
void rths_safe_reset(rths_safe_state *s);

/* Per tick: requested commands + measurements -> commands to send.  Returns 1 when the
 * filter is in the tripped (held) state after this call, 0 otherwise.  s, in, out,
 * in->u_req and in->x_meas must not be NULL.  On the first call after configure/reset
 * the previous command is taken as the measured position (mid-stroke if that is not
 * finite), so the rate limit and the hold ramp start from where the actuator is. */
int rths_safe_filter(rths_safe_state *s, const rths_safe_input *in, rths_safe_output *out);

/* External trip (e.g. operator stop, integrator diverged): recorded if first; takes
 * effect at the next rths_safe_filter call. */
void rths_safe_trip(rths_safe_state *s, rths_safe_reason reason, uint32_t act);

/* Constant name of a reason ("ok", "nonfinite", "stroke_cmd", ...). */
const char *rths_safe_reason_str(rths_safe_reason r);

#ifdef __cplusplus
}
#endif
#endif /* RTHS_SAFETY_H */
