/* exec_internal.h -- what the exec files share (not a public API).
 *
 *   exec_stage.c  configuration: decode (generated, rths/cfg_gen.h) + prepare into the
 *                 standby slot (comm thread)
 *   exec_cmd.c    command mailbox, live gains, the run-state machine (applied by the tick)
 *   exec_tick.c   the tick: integration step, command path, safety filter
 *   exec_telem.c  the telemetry sample and the status snapshot
 *   exec_io.c     I/O calibration (act_cal) and the force zeroing step before ARM */
#ifndef RTHS_EXEC_INTERNAL_H
#define RTHS_EXEC_INTERNAL_H

#include "rths/cfg_gen.h"
#include "rths/exec.h"

/* exec_cmd.c (tick side) */
rths_status rths_exec_apply_command(rths_exec *x, rths_cmd c, const rths_hal_in *in);
void rths_exec_apply_gains(rths_exec *x, rths_exec_slot *s);
/* move cmd_out towards target by at most arm_velocity / rate per tick */
void rths_exec_ramp_towards(rths_exec *x, const rths_exec_slot *s, const double *target);

/* exec_telem.c (tick side) */
void rths_exec_publish_status(rths_exec *x);
/* one telemetry sample of this tick; t_run = run time of the sample, s */
void rths_exec_push_sample(rths_exec *x, const rths_exec_slot *s, const rths_hal_in *in,
                           const rths_hal_out *out, double t_run);

/* telem_select.c (staging): the channels a configured slot publishes, in table order;
 * writes at most cap of them, returns how many (<= RTHS_TELEM_CHANNELS) */
uint32_t rths_exec_telem_rule(const rths_exec_slot *s, uint16_t *idx, uint32_t cap);

/* exec_io.c */
void rths_exec_stage_cal(rths_exec_slot *s, const rths_cfg *c);           /* staging */
/* the tick's readings in SI: lab itself without act_cal, else *si filled */
const rths_hal_in *rths_exec_cal_in(const rths_exec *x, const rths_hal_in *lab, rths_hal_in *si);
void rths_exec_cal_out(const rths_exec_slot *s, rths_hal_out *out);      /* SI -> lab units */
void rths_exec_zero_start(rths_exec *x, const rths_exec_slot *s);          /* at ARM */
/* ARMED: 1 while the zeroing step averages (the actuators held), 0 once it is done */
int rths_exec_zero_step(rths_exec *x, const rths_exec_slot *s, const rths_hal_in *in);
/* exec_fe_hook.c: an FE frame as the numerical substructure (docs/fe.md) */
RTHS_MUST_CHECK rths_status rths_exec_stage_fe(rths_exec *x, rths_exec_slot *s, const rths_cfg *c,
                                              const char **why, const char **key, int32_t *index);
RTHS_MUST_CHECK rths_status rths_exec_fe_tick_step(rths_exec *x, rths_exec_slot *s,
                                                  const rths_hal_in *in);
void rths_exec_fe_telem(const rths_exec *x, const rths_exec_slot *s, double *ch);

#endif /* RTHS_EXEC_INTERNAL_H */
