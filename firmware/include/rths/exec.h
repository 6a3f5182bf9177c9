/*
 * rths/exec.h -- the tick and the run-state machine.
 *
 * Threads: ONE real-time thread calls rths_exec_tick() at the ISR rate.  ONE
 * communication thread stages configurations, posts commands and drains telemetry.
 * They share only single-writer fields and C11 atomics: no locks anywhere.
 *
 *   comm thread                           tick (RT thread)
 *   rths_exec_stage_blob()  -- standby -->  applies RTHS_CMD_LOAD (swap, O(1))
 *   rths_exec_post()        -- mailbox -->  applies the command, writes the result
 *   rths_exec_result()      <-- result --
 *   rths_telem_pop()        <-- ring ----   one sample per tick
 *
 * Run states: IDLE -> CONFIGURED -> ARMED -> RUNNING -> DONE | HOLD | ABORTED.
 * Legal commands per state (anything else: RTHS_E_EXEC_STATE, no effect):
 *   IDLE:        LOAD
 *   CONFIGURED:  LOAD, ARM
 *   ARMED:       START, DISARM (-> CONFIGURED), HOLD, ABORT
 *   RUNNING:     STOP (-> DONE), HOLD, ABORT
 *   DONE, HOLD, ABORTED: RESET (-> CONFIGURED), LOAD (-> CONFIGURED)
 * E-stop / interlock (rths_hal_in.interlock set): ARMED, RUNNING and DONE go to HOLD with
 * the safety reason INTERLOCK; ARM, START, and RESET / LOAD out of HOLD are answered
 * RTHS_E_EXEC_INTERLOCK while it is set.
 * ARM ramps the actuators from the measured position to the initial command at the
 * configured arm velocity; START is accepted once that ramp has finished.
 */
#ifndef RTHS_EXEC_H
#define RTHS_EXEC_H

#include <stddef.h>
#include <stdint.h>
#include "rths/hal.h"
#include "rths/limits.h"
#include "rths/status.h"
#include "rths/telemetry.h"

typedef enum {
  RTHS_RUN_IDLE = 0,
  RTHS_RUN_CONFIGURED = 1,
  RTHS_RUN_ARMED = 2,
  RTHS_RUN_RUNNING = 3,
  RTHS_RUN_DONE = 4,
  RTHS_RUN_HOLD = 5,
  RTHS_RUN_ABORTED = 6
} rths_run_state;

typedef enum {
  RTHS_CMD_NONE = 0,
  RTHS_CMD_LOAD = 1,    /* swap the staged configuration in */
  RTHS_CMD_ARM = 2,
  RTHS_CMD_START = 3,
  RTHS_CMD_STOP = 4,
  RTHS_CMD_HOLD = 5,
  RTHS_CMD_ABORT = 6,
  RTHS_CMD_RESET = 7,
  RTHS_CMD_DISARM = 8
} rths_cmd;

const char *rths_run_state_name(rths_run_state s);

/* Status snapshot (copied out by the comm thread for the heartbeat). */
typedef struct {
  uint32_t state;            /* rths_run_state */
  uint64_t tick;             /* ticks since init */
  uint64_t run_tick;         /* ticks since START */
  uint64_t overruns;         /* reported by the caller (rths_exec_report_timing) */
  uint64_t worst_tick_ns;
  uint32_t fault;            /* safety trip reason, 0 = none */
  uint64_t fault_tick;
  uint32_t last_error;       /* rths_status of the last failed command/step */
  uint64_t telem_dropped;    /* samples the ring could not hold */
  uint64_t telem_seq;        /* next sample sequence number */
  double ats_amp, ats_delay; /* ATS estimates (actuator 0) */
  uint32_t config_id;        /* CRC of the active configuration blob */
  double rate_hz;            /* tick rate of the active configuration, Hz (0: none) */
  uint32_t ramp_done;        /* 1 when the ARM / STOP ramp has reached its target */
  uint32_t schema_version;   /* RTHS_SCHEMA_VERSION of this firmware (configuration records) */
} rths_exec_status;

#include "rths/exec_ctx.h"

RTHS_MUST_CHECK rths_status rths_exec_init(rths_exec *x);

/* rths_exec_init for a context whose bytes are all zero already (static storage, or
 * calloc): the same, without writing the whole context, so that only the memory the
 * staged configurations use is ever touched (resident), not the capacity. */
RTHS_MUST_CHECK rths_status rths_exec_init_zeroed(rths_exec *x);

/* comm thread: decode + validate + prepare into the standby slot.  Rejected: the
 * standby slot is marked empty, the active configuration is untouched. */
RTHS_MUST_CHECK rths_status rths_exec_stage_blob(rths_exec *x, const uint8_t *blob, uint32_t len);

/* comm thread: after a rejected stage, a constant text naming the field (or NULL). */
const char *rths_exec_stage_why(const rths_exec *x);
/* comm thread: after a rejected stage, the TOML key of the field (constant, or NULL) and
 * the index of its record (actuator / list position, -1 none). */
const char *rths_exec_stage_key(const rths_exec *x, int32_t *index);

/* The numerical substructure's description from decoded records (rths_cfg_decode):
 * what staging feeds to rths_model_prepare.  d's K_lin, C and samples must be bound
 * (rths_model_desc_bind; staging binds the standby model's arrays): RTHS_E_NULL if not.
 * RTHS_E_CAPACITY when the ground motion and the load tables together exceed
 * RTHS_MAX_LOAD_SAMPLES (*why names it). */
RTHS_MUST_CHECK rths_status rths_exec_model_desc(const rths_cfg *c, rths_model_desc *d,
                                                const char **why);

/* comm thread: post a command; returns its sequence number (>0), or 0 if the
 * previous command has not been taken by the tick yet. */
uint32_t rths_exec_post(rths_exec *x, rths_cmd c);
/* comm thread: 1 when command `seq` has been processed; *code = its result. */
int rths_exec_result(const rths_exec *x, uint32_t seq, rths_status *code);

/* Live gains (comm thread), applied by the next tick of a configured or running test:
 *   RTHS_GAIN_COMP_TAU  values[0] = compensator delay tau, s, [0, 1]: FF, MFF or states
 *                       compensators; the tick slews tau at RTHS_EXEC_TAU_SLEW (s/s) so the
 *                       command never steps
 *   RTHS_GAIN_ATS_FREEZE values[0] = 1 freeze the ATS coefficients, 0 adapt again
 * Validated against the active configuration: RTHS_E_CTL_KIND (no such controller on
 * that actuator / unknown kind), RTHS_E_CTL_PARAM (value), RTHS_E_RANGE (actuator),
 * RTHS_E_EXEC_NO_CONFIG, RTHS_E_EXEC_STATE (the previous update not yet taken). */
enum { RTHS_GAIN_COMP_TAU = 1, RTHS_GAIN_ATS_FREEZE = 2 };
#define RTHS_EXEC_TAU_SLEW 0.01 /* s of compensator delay per s */
RTHS_MUST_CHECK rths_status rths_exec_gains(rths_exec *x, uint32_t kind, uint32_t act,
                                           const double *values, uint32_t n);

/* RT thread: one period.  in: this period's measurements; out: commands to write. */
void rths_exec_tick(rths_exec *x, const rths_hal_in *in, rths_hal_out *out);

/* RT thread (target): previous tick's execution time and overrun count. */
void rths_exec_report_timing(rths_exec *x, uint64_t tick_ns, uint64_t overruns);

void rths_exec_get_status(const rths_exec *x, rths_exec_status *st);
rths_telem_ring *rths_exec_telem(rths_exec *x);

#endif /* RTHS_EXEC_H */
