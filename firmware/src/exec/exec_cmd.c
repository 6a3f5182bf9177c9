/* exec_cmd.c -- the command mailbox, live gains and the run-state machine.
 *
 * The comm thread posts (rths_exec_post, rths_exec_gains); the tick applies
 * (rths_exec_apply_command, rths_exec_apply_gains) and answers through C11 atomics:
 * no locks.  Legal transitions: rths/exec.h. */
#include <math.h>
#include <string.h>

#include "exec_internal.h"

const char *rths_run_state_name(rths_run_state s) {
  switch (s) {
    case RTHS_RUN_IDLE: return "IDLE";
    case RTHS_RUN_CONFIGURED: return "CONFIGURED";
    case RTHS_RUN_ARMED: return "ARMED";
    case RTHS_RUN_RUNNING: return "RUNNING";
    case RTHS_RUN_DONE: return "DONE";
    case RTHS_RUN_HOLD: return "HOLD";
    case RTHS_RUN_ABORTED: return "ABORTED";
  }
  return "UNKNOWN";
}

rths_status rths_exec_init(rths_exec *x) {
  if (!x) return RTHS_E_NULL;
  memset(x, 0, sizeof *x);
  return rths_exec_init_zeroed(x);
}

rths_status rths_exec_init_zeroed(rths_exec *x) {
  if (!x) return RTHS_E_NULL;
  atomic_init(&x->active, 0);
  atomic_init(&x->standby_ready, 0);
  atomic_init(&x->cmd, 0);
  atomic_init(&x->cmd_seq, 0);
  atomic_init(&x->done_seq, 0);
  atomic_init(&x->done_code, 0);
  atomic_init(&x->st_seq, 0);
  atomic_init(&x->gains_seq, 0);
  atomic_init(&x->gains_done, 0);
  x->state = RTHS_RUN_IDLE;
  rths_telem_ring_init(&x->ring);
  rths_exec_publish_status(x);
  return RTHS_OK;
}

rths_status rths_exec_gains(rths_exec *x, uint32_t kind, uint32_t act, const double *values,
                            uint32_t n) {
  if (!x || (!values && n)) return RTHS_E_NULL;
  const uint32_t seq = atomic_load_explicit(&x->gains_seq, memory_order_relaxed);
  if (atomic_load_explicit(&x->gains_done, memory_order_acquire) != seq) return RTHS_E_EXEC_STATE;
  const rths_exec_slot *s = &x->slot[atomic_load_explicit(&x->active, memory_order_acquire)];
  if (!s->valid || x->state == RTHS_RUN_IDLE) return RTHS_E_EXEC_NO_CONFIG;
  if (act >= s->n_act) return RTHS_E_RANGE;
  if (n < 1 || !isfinite(values[0])) return RTHS_E_CTL_PARAM;
  const rths_exec_act *a = &s->act[act];
  if (kind == RTHS_GAIN_COMP_TAU) {
    if (a->comp_kind < 1 || a->comp_kind > 3) return RTHS_E_CTL_KIND;
    if (!(values[0] >= RTHS_CFG_COMP_TAU_MIN && values[0] <= RTHS_CFG_COMP_TAU_MAX)) return RTHS_E_CTL_PARAM;
  } else if (kind == RTHS_GAIN_ATS_FREEZE) {
    if (a->comp_kind != 5) return RTHS_E_CTL_KIND;
    if (values[0] != 0.0 && values[0] != 1.0) return RTHS_E_CTL_PARAM;
  } else {
    return RTHS_E_CTL_KIND;
  }
  x->gains_kind = kind;
  x->gains_act = act;
  x->gains_value = values[0];
  atomic_store_explicit(&x->gains_seq, seq + 1u, memory_order_release);
  return RTHS_OK;
}

/* tick: take a posted gains update; slew compensator delays towards their targets */
void rths_exec_apply_gains(rths_exec *x, rths_exec_slot *s) {
  const uint32_t seq = atomic_load_explicit(&x->gains_seq, memory_order_acquire);
  if (seq != atomic_load_explicit(&x->gains_done, memory_order_relaxed)) {
    if (x->gains_act < s->n_act) {
      rths_exec_act *a = &s->act[x->gains_act];
      if (x->gains_kind == RTHS_GAIN_COMP_TAU) a->tau_target = x->gains_value;
      else if (x->gains_kind == RTHS_GAIN_ATS_FREEZE) rths_ctl_ats_freeze(&a->ats, x->gains_value != 0.0);
    }
    atomic_store_explicit(&x->gains_done, seq, memory_order_release);
  }
  const double max_step = RTHS_EXEC_TAU_SLEW * s->dt;
  for (uint32_t k = 0; k < s->n_act; ++k) {
    rths_exec_act *a = &s->act[k];
    if (a->comp_kind < 1 || a->comp_kind > 3) continue;
    const double d = a->tau_target - a->comp.cfg.tau;
    if (d == 0.0) continue;
    const double step = fabs(d) <= max_step ? d : (d > 0 ? max_step : -max_step);
    if (rths_ctl_comp_set_tau(&a->comp, a->comp.cfg.tau + step) != RTHS_OK) a->tau_target = a->comp.cfg.tau;
  }
}

uint32_t rths_exec_post(rths_exec *x, rths_cmd c) {
  const uint32_t taken = atomic_load_explicit(&x->done_seq, memory_order_acquire);
  if (x->post_seq != taken) return 0; /* previous command still pending */
  const uint32_t seq = x->post_seq + 1u ? x->post_seq + 1u : 1u;
  atomic_store_explicit(&x->cmd, (uint32_t)c, memory_order_relaxed);
  atomic_store_explicit(&x->cmd_seq, seq, memory_order_release);
  x->post_seq = seq;
  return seq;
}

int rths_exec_result(const rths_exec *x, uint32_t seq, rths_status *code) {
  rths_exec *mx = (rths_exec *)x;
  if (atomic_load_explicit(&mx->done_seq, memory_order_acquire) != seq) return 0;
  if (code) *code = (rths_status)atomic_load_explicit(&mx->done_code, memory_order_relaxed);
  return 1;
}

/* Reset every per-run state of the slot (at ARM). */
static void reset_run(rths_exec *x, rths_exec_slot *s, const rths_hal_in *in) {
  for (uint32_t k = 0; k < s->n_act; ++k) {
    rths_exec_act *a = &s->act[k];
    rths_ctl_shape_reset(&a->shape);
    rths_ctl_shape_reset(&a->shape_raw);
    if (a->comp_kind >= 1 && a->comp_kind <= 4) rths_ctl_comp_reset(&a->comp);
    if (a->comp_kind == 5) rths_ctl_ats_reset(&a->ats);
    if (a->comp_kind == 6) rths_ctl_lti_casc_reset(&a->lti);
    a->lti_sat = 0;
    if (a->has_iff) rths_ctl_iff_reset(&a->iff);
    if (a->has_mr) rths_ctl_mr_reset(&a->mr);
    a->target = a->desired = a->target_v = a->target_a = a->qd = a->qd_dot = a->f_desired = a->f_num = 0.0;
    a->last_push = s->init_cmd[k];
    x->cmd_out[k] = in->disp[k];
  }
  if (s->has_model) rths_model_reset(&s->model);
  if (s->has_setup) rths_ctl_setup_reset(&s->setup);
  for (uint32_t j = 0; j < RTHS_SETUP_MAX_DOF; ++j) s->setup_q[j] = 0.0;
  for (uint32_t k = 0; k < RTHS_MAX_ACT; ++k) s->setup_Q[k] = 0.0;
  s->p_diss = 0.0;
  const char *w = NULL;
  if (s->has_ind && rths_safe_ind_configure(&x->ind, &s->ind_cfg, &w) != RTHS_OK) /* validated */
    x->last_error = (uint32_t)RTHS_E_SAFE_IND_PARAM;
  if (rths_safe_configure(&x->safe, &s->safe_cfg, &w) != RTHS_OK) /* validated at staging */
    x->last_error = (uint32_t)RTHS_E_SAFE_PARAM;
  x->started = 0;
  x->overruns_seen = x->overruns;
  x->fault = 0;
  x->fault_tick = 0;
  x->last_error = 0;
}

rths_status rths_exec_apply_command(rths_exec *x, rths_cmd c, const rths_hal_in *in) {
  const rths_run_state st = x->state;
  const uint32_t act = atomic_load_explicit(&x->active, memory_order_relaxed);
  rths_exec_slot *s = &x->slot[act];
  /* E-stop / interlock tripped: nothing may drive the actuators, nothing leaves HOLD */
  if (in->interlock && (c == RTHS_CMD_ARM || c == RTHS_CMD_START ||
                        (st == RTHS_RUN_HOLD && (c == RTHS_CMD_RESET || c == RTHS_CMD_LOAD))))
    return RTHS_E_EXEC_INTERLOCK;
  switch (c) {
    case RTHS_CMD_LOAD:
      if (st == RTHS_RUN_ARMED || st == RTHS_RUN_RUNNING) return RTHS_E_EXEC_STATE;
      {
        uint32_t ready = 1u; /* the comm thread may be taking the slot back to restage */
        if (!atomic_compare_exchange_strong_explicit(&x->standby_ready, &ready, 0u,
                                                     memory_order_acq_rel, memory_order_acquire))
          return RTHS_E_EXEC_NO_CONFIG;
      }
      atomic_store_explicit(&x->active, 1u - act, memory_order_release);
      x->state = RTHS_RUN_CONFIGURED;
      return RTHS_OK;
    case RTHS_CMD_ARM:
      if (st != RTHS_RUN_CONFIGURED) return RTHS_E_EXEC_STATE;
      if (!s->valid) return RTHS_E_EXEC_NO_CONFIG;
      for (uint32_t k = 0; k < s->n_act; ++k)
        if (!isfinite(in->disp[k])) return RTHS_E_NONFINITE; /* cannot ramp from an unknown position */
      reset_run(x, s, in);
      rths_exec_zero_start(x, s); /* exec_io.c: the zeroing step first, if configured */
      memcpy(x->hold_target, s->init_cmd, sizeof x->hold_target);
      x->ramp_done = 0;
      x->state = RTHS_RUN_ARMED;
      return RTHS_OK;
    case RTHS_CMD_START:
      if (st != RTHS_RUN_ARMED) return RTHS_E_EXEC_STATE;
      if (!x->ramp_done || x->safe.tripped) return RTHS_E_EXEC_STATE;
      x->run_tick = 0;
      x->state = RTHS_RUN_RUNNING;
      return RTHS_OK;
    case RTHS_CMD_DISARM:
      if (st != RTHS_RUN_ARMED) return RTHS_E_EXEC_STATE;
      x->state = RTHS_RUN_CONFIGURED;
      return RTHS_OK;
    case RTHS_CMD_STOP:
      if (st != RTHS_RUN_RUNNING) return RTHS_E_EXEC_STATE;
      for (uint32_t k = 0; k < s->n_act; ++k) x->hold_target[k] = x->cmd_out[k];
      x->state = RTHS_RUN_DONE;
      return RTHS_OK;
    case RTHS_CMD_HOLD:
    case RTHS_CMD_ABORT:
      if (st != RTHS_RUN_ARMED && st != RTHS_RUN_RUNNING) return RTHS_E_EXEC_STATE;
      /* the safety filter ramps every actuator to its measured position */
      rths_safe_trip(&x->safe, RTHS_SAFE_EXTERNAL, 0);
      x->state = c == RTHS_CMD_HOLD ? RTHS_RUN_HOLD : RTHS_RUN_ABORTED;
      return RTHS_OK;
    case RTHS_CMD_RESET:
      if (st != RTHS_RUN_DONE && st != RTHS_RUN_HOLD && st != RTHS_RUN_ABORTED)
        return RTHS_E_EXEC_STATE;
      x->state = s->valid ? RTHS_RUN_CONFIGURED : RTHS_RUN_IDLE;
      return RTHS_OK;
    case RTHS_CMD_NONE:
      break;
  }
  return RTHS_E_EXEC_STATE;
}

void rths_exec_ramp_towards(rths_exec *x, const rths_exec_slot *s, const double *target) {
  const double step = s->arm_velocity / s->rate_hz;
  uint32_t done = 1;
  for (uint32_t k = 0; k < s->n_act; ++k) {
    const double d = target[k] - x->cmd_out[k];
    if (fabs(d) <= step) {
      x->cmd_out[k] = target[k];
    } else {
      x->cmd_out[k] += d > 0 ? step : -step;
      done = 0;
    }
  }
  x->ramp_done = done;
}
