/* exec_io.c -- the firmware's I/O conversion: per-channel calibration of the readings and
 * commands (record act_cal) and the force zeroing step before ARM.
 *
 *   readings  SI = gain x lab value + offset; the force then minus the zeroing offset
 *   commands  lab value = gain x SI + offset (after the safety filter and the telemetry
 *             sample: everything inside the firmware, and every logged channel, is SI)
 *   zeroing   ARM with zero_force: for zero_ticks ticks the actuators are held where they
 *             are measured while the calibrated force is averaged; the mean is the
 *             load-cell offset (logged: channel act{k}.force_zero), subtracted from then
 *             on; then the ARM ramp starts (START waits for it, as for any ARM ramp).
 * A configuration without act_cal records takes none of these paths (the readings and
 * commands go through untouched, bit for bit). */
#include <string.h>

#include "exec_internal.h"

void rths_exec_stage_cal(rths_exec_slot *s, const rths_cfg *c) {
  s->has_cal = 0;
  s->zero_ticks = 0;
  for (uint32_t k = 0; k < s->n_act; ++k) {
    rths_exec_cal *q = &s->cal[k];
    rths_cfg_act_cal r;
    if (c->have_act_cal[k]) {
      r = c->act_cal[k];
      s->has_cal = 1;
    } else {
      rths_cfg_act_cal_default(&r);
    }
    q->in_gain[0] = r.disp_gain;
    q->in_offset[0] = r.disp_offset;
    q->in_gain[1] = r.force_gain;
    q->in_offset[1] = r.force_offset;
    q->in_gain[2] = r.current_gain;
    q->in_offset[2] = r.current_offset;
    q->out_gain[0] = r.cmd_gain;
    q->out_offset[0] = r.cmd_offset;
    q->out_gain[1] = r.i_cmd_gain;
    q->out_offset[1] = r.i_cmd_offset;
    q->zero_force = c->have_act_cal[k] && r.zero_force;
    if (q->zero_force && r.zero_ticks > s->zero_ticks) s->zero_ticks = r.zero_ticks;
  }
}

const rths_hal_in *rths_exec_cal_in(const rths_exec *x, const rths_hal_in *lab, rths_hal_in *si) {
  const rths_exec_slot *s = &x->slot[atomic_load_explicit(&x->active, memory_order_relaxed)];
  if (!s->valid || !s->has_cal) return lab;
  *si = *lab;
  for (uint32_t k = 0; k < s->n_act; ++k) {
    const rths_exec_cal *q = &s->cal[k];
    si->disp[k] = q->in_gain[0] * lab->disp[k] + q->in_offset[0];
    si->force[k] = q->in_gain[1] * lab->force[k] + q->in_offset[1] - x->force_zero[k];
    si->current[k] = q->in_gain[2] * lab->current[k] + q->in_offset[2];
  }
  return si;
}

void rths_exec_cal_out(const rths_exec_slot *s, rths_hal_out *out) {
  if (!s->valid || !s->has_cal) return;
  for (uint32_t k = 0; k < s->n_act; ++k) {
    const rths_exec_cal *q = &s->cal[k];
    out->cmd_disp[k] = q->out_gain[0] * out->cmd_disp[k] + q->out_offset[0];
    out->cmd_current[k] = q->out_gain[1] * out->cmd_current[k] + q->out_offset[1];
  }
}

void rths_exec_zero_start(rths_exec *x, const rths_exec_slot *s) {
  memset(x->zero_sum, 0, sizeof x->zero_sum);
  memset(x->force_zero, 0, sizeof x->force_zero); /* measured again (or none) each ARM */
  x->zero_left = s->has_cal ? s->zero_ticks : 0u;
}

int rths_exec_zero_step(rths_exec *x, const rths_exec_slot *s, const rths_hal_in *in) {
  if (!x->zero_left) return 0;
  for (uint32_t k = 0; k < s->n_act; ++k)
    if (s->cal[k].zero_force) x->zero_sum[k] += in->force[k]; /* force_zero is 0 meanwhile */
  if (--x->zero_left == 0)
    for (uint32_t k = 0; k < s->n_act; ++k)
      if (s->cal[k].zero_force) x->force_zero[k] = x->zero_sum[k] / (double)s->zero_ticks;
  return 1;
}
