/* exec_tick.c -- the tick (see rths/exec.h).
 *
 * The tick composes the pure libraries:
 *   inputs -> integrator (every n_sub ticks: correct with the measured force, commit,
 *   predict the next target) -> shaping -> delay compensation -> controllers (IFF
 *   stroke, MR current) -> safety filter -> outputs -> one telemetry sample.
 * No heap, no system calls, no locks: the comm thread and the tick share only
 * single-writer fields and C11 atomics. */
#include <math.h>
#include <string.h>

#include "exec_internal.h"

/* ======================================================================================
 * The integration step (every n_sub ticks while RUNNING)
 * ====================================================================================== */

/* Experimental force into R (model units): R += force_scale w f for actuators that use it
 * (an actuator of the experimental setup contributes its row of J^T f, setup_measure). */
static void add_exp_force(const rths_exec_slot *s, const rths_hal_in *in, double *R) {
  for (uint32_t k = 0; k < s->n_act; ++k) {
    if (!s->act[k].use_force) continue;
    const double fk = s->act[k].setup_j >= 0 ? s->setup_Q[k] : in->force[k];
    const double f = s->model.act[k].force_scale * fk;
    const int32_t i = s->model.act[k].dof_i, j = s->model.act[k].dof_j;
    R[j] += f;
    if (i >= 0) R[i] -= f;
  }
}

/* Numerical hybrid-damper forces f_n = c_n (w^T v - q_d') (seed 003 eqs. 21-24). */
static void add_hybrid_numerical(rths_exec_slot *s, const double *v, double *R) {
  for (uint32_t k = 0; k < s->n_act; ++k) {
    rths_exec_act *a = &s->act[k];
    if (!a->has_iff || a->c_n == 0.0) continue;
    const int32_t i = s->model.act[k].dof_i, j = s->model.act[k].dof_j;
    const double vd = v[j] - (i >= 0 ? v[i] : 0.0);
    a->f_num = a->c_n * (vd - a->qd_dot);
    R[j] += a->f_num;
    if (i >= 0) R[i] -= a->f_num;
  }
}

/* Inverse kinematics of the experimental setup at step rate: the setup's coordinates
 * (the DOF targets d_act of its actuators) -> their strokes, in place; xs holds the same
 * with the `states` compensation applied in DOF space (-> compensated strokes). */
static void setup_strokes(rths_exec_slot *s, double *xs) {
  double q[RTHS_SETUP_MAX_DOF], qc[RTHS_SETUP_MAX_DOF], st[RTHS_SETUP_MAX_DOF], stc[RTHS_SETUP_MAX_DOF];
  for (uint32_t j = 0; j < s->n_setup; ++j) {
    q[j] = s->d_act[s->setup_act[j]];
    qc[j] = xs[s->setup_act[j]];
  }
  rths_ctl_setup_inverse(&s->setup, q, st, NULL);
  rths_ctl_setup_inverse(&s->setup, qc, stc, NULL);
  for (uint32_t j = 0; j < s->n_setup; ++j) {
    const uint32_t k = s->setup_act[j];
    s->d_act[k] = st[j];
    xs[k] = s->act[k].comp_kind == 3 && s->act[k].comp_site == RTHS_EXEC_COMP_AT_STEP ? stc[j] : st[j];
  }
}

/* Forward kinematics of the measured strokes (a fixed number of warm-started Newton
 * steps) and the forces on the model's DOFs, J(q)^T f, every RUNNING tick. */
static void setup_measure(rths_exec_slot *s, const rths_hal_in *in) {
  double sm[RTHS_SETUP_MAX_DOF], f[RTHS_SETUP_MAX_DOF], q[RTHS_SETUP_MAX_DOF], Q[RTHS_SETUP_MAX_DOF];
  for (uint32_t j = 0; j < s->n_setup; ++j) {
    sm[j] = in->disp[s->setup_act[j]];
    f[j] = in->force[s->setup_act[j]];
  }
  const double r = rths_ctl_setup_forward(&s->setup, sm, q);
  if (isnan(r)) return; /* a non-finite stroke: the input guard keeps the integrator still */
  for (uint32_t j = 0; j < s->n_setup; ++j) s->setup_q[j] = q[j];
  rths_ctl_setup_forces(&s->setup, s->setup_q, f, Q);
  for (uint32_t j = 0; j < s->n_setup; ++j) s->setup_Q[s->setup_act[j]] = Q[j];
}

/* The numerical substructure's dissipated power v^T C v at the committed state (the
 * stability indicator's E_diss; element dashpots are not counted: conservative). */
static double dissipated_power(const rths_exec_slot *s) {
  const uint32_t n = s->model.n;
  const double *v = rths_int_v(&s->integ), *C = s->model.C;
  double p = 0.0;
  for (uint32_t j = 0; j < n; ++j) {
    if (v[j] == 0.0) continue;
    double cv = 0.0;
    for (uint32_t i = 0; i < n; ++i) cv += C[i + j * n] * v[i];
    p += cv * v[j];
  }
  return p;
}

/* Predict u_{i+1}, evaluate the numerical restoring force there, push the actuator
 * targets to the shapers. */
static rths_status predict_and_push(rths_exec_slot *s) {
  const uint32_t n = s->model.n;
  const rths_int_kind kind = s->int_cfg.kind;
  rths_status st;
  if (kind == RTHS_INT_NEWMARK_MOD) {
    rths_model_load(&s->model, (double)(rths_int_step(&s->integ) + 1u) * s->dt_int, s->F);
    st = rths_int_predict_load(&s->integ, s->F, s->u1);
  } else {
    st = rths_int_predict(&s->integ, s->u1);
  }
  if (st != RTHS_OK) return st;
  /* velocity at u_{i+1} for rate-dependent numerical elements: the explicit schemes
   * know v_{i+1} at predict time; the Newmark kinds use v_i + dt a_i */
  const double *v = rths_int_v(&s->integ), *acc = rths_int_a(&s->integ);
  if (kind == RTHS_INT_CR || kind == RTHS_INT_KR_ALPHA || kind == RTHS_INT_MKR_ALPHA) {
    memcpy(s->v1, rths_int_v_next(&s->integ), sizeof(double) * n);
  } else {
    for (uint32_t q = 0; q < n; ++q) s->v1[q] = v[q] + s->dt_int * acc[q];
  }
  st = rths_model_restoring(&s->model, s->u1, s->v1, s->dt_int, s->Rnum);
  if (st != RTHS_OK) return st;
  rths_model_exp_disp(&s->model, s->u1, s->d_act);
  /* step-rate compensation: `states` on the DOF states, the polynomials (below) on the
   * actuator targets (strokes, with a setup) */
  double xs[RTHS_MAX_ACT];
  for (uint32_t k = 0; k < s->n_act; ++k) {
    rths_exec_act *a = &s->act[k];
    xs[k] = s->d_act[k];
    if (a->comp_site == RTHS_EXEC_COMP_AT_STEP && a->comp_kind == 3) {
      const int32_t i = s->model.act[k].dof_i, j = s->model.act[k].dof_j;
      const double vd = s->v1[j] - (i >= 0 ? s->v1[i] : 0.0);
      const double ad = acc[j] - (i >= 0 ? acc[i] : 0.0);
      xs[k] = rths_ctl_comp_update(&a->comp, xs[k], vd, ad);
    }
  }
  if (s->has_setup) setup_strokes(s, xs); /* inverse kinematics: DOFs -> strokes, before shaping */
  for (uint32_t k = 0; k < s->n_act; ++k) {
    rths_exec_act *a = &s->act[k];
    double x = xs[k];
    if (a->comp_site == RTHS_EXEC_COMP_AT_STEP && (a->comp_kind == 1 || a->comp_kind == 2))
      x = rths_ctl_comp_update(&a->comp, x, 0.0, 0.0);
    if (s->n_sub > 1) {
      (void)rths_ctl_shape_push(&a->shape, x);
      if (a->raw_shaping) (void)rths_ctl_shape_push(&a->shape_raw, s->d_act[k]);
    } else {
      a->desired = s->d_act[k];
      /* n_sub = 1: no shaping; backward differences of the step targets */
      const double v_new = (x - a->last_push) / s->dt;
      a->target_a = (v_new - a->target_v) / s->dt;
      a->target_v = v_new;
      a->target = x;
    }
    a->last_push = x;
  }
  return RTHS_OK;
}

static rths_status integration_step(rths_exec *x, rths_exec_slot *s, const rths_hal_in *in) {
  if (s->has_fe) return rths_exec_fe_tick_step(x, s, in); /* FE frame: exec_fe_hook.c */
  const uint32_t n = s->model.n;
  rths_status st;
  const int newmark_mod = s->int_cfg.kind == RTHS_INT_NEWMARK_MOD;
  if (!x->started) {
    /* start from equilibrium at the measured state: u0 = 0, v0 = 0 */
    memset(s->u1, 0, sizeof(double) * n);
    memset(s->v1, 0, sizeof(double) * n);
    st = rths_model_restoring(&s->model, s->u1, s->v1, s->dt_int, s->Rnum);
    if (st != RTHS_OK) return st;
    rths_model_commit(&s->model);
    memset(s->Rexp, 0, sizeof(double) * n);
    add_exp_force(s, in, s->Rexp);
    for (uint32_t q = 0; q < n; ++q) s->R[q] = s->Rnum[q] + s->Rexp[q];
    rths_model_load(&s->model, 0.0, s->F);
    st = newmark_mod ? rths_int_start_exp(&s->integ, NULL, NULL, s->R, s->F, s->Rexp)
                     : rths_int_start(&s->integ, NULL, NULL, s->R, s->F);
    if (st != RTHS_OK) return st;
    /* the first shaping segment starts at the initial position */
    for (uint32_t k = 0; k < s->n_act; ++k) {
      if (s->n_sub == 1) continue;
      (void)rths_ctl_shape_push(&s->act[k].shape, s->init_cmd[k]);
      if (s->act[k].raw_shaping) (void)rths_ctl_shape_push(&s->act[k].shape_raw, s->init_cmd[k]);
    }
    x->started = 1;
    return predict_and_push(s);
  }
  /* correct step i+1 with the force measured now, at (about) the commanded u_{i+1} */
  memset(s->Rexp, 0, sizeof(double) * n);
  add_exp_force(s, in, s->Rexp);
  for (uint32_t q = 0; q < n; ++q) s->R[q] = s->Rnum[q] + s->Rexp[q];
  add_hybrid_numerical(s, s->v1, s->R);
  rths_model_load(&s->model, (double)(rths_int_step(&s->integ) + 1u) * s->dt_int, s->F);
  st = newmark_mod ? rths_int_correct_exp(&s->integ, s->R, s->F, s->Rexp)
                   : rths_int_correct(&s->integ, s->R, s->F);
  if (st != RTHS_OK) return st;
  st = rths_int_commit(&s->integ);
  if (st != RTHS_OK) return st;
  rths_model_commit(&s->model);
  if (s->has_ind) s->p_diss = dissipated_power(s);
  if (newmark_mod && n <= RTHS_INT_TANGENT_MAX_DOF && s->model.n_elem > 0) {
    rths_model_tangent(&s->model, s->K_T);
    st = rths_int_set_tangent(&s->integ, s->K_T);
    if (st != RTHS_OK) return st;
  }
  return predict_and_push(s);
}


/* Online stability indicator, before this tick's step: the reading of this tick answers
 * the command of the previous one, whose uncompensated target is still a->desired (model
 * units); energies in model units (force_scale f, reading / disp_scale).  A trip holds
 * with its own reason (RTHS_SAFE_ENERGY). */
static void indicator_update(rths_exec *x, const rths_exec_slot *s, const rths_hal_in *in) {
  double xn[RTHS_MAX_ACT], xm[RTHS_MAX_ACT], f[RTHS_MAX_ACT];
  for (uint32_t k = 0; k < s->n_act; ++k) {
    const rths_exec_act *a = &s->act[k];
    xn[k] = rths_ctl_iff_command(a->desired, a->qd);
    xm[k] = in->disp[k] / a->disp_scale;
    /* an actuator whose force does not enter the model exchanges no energy with it */
    f[k] = a->use_force ? s->model.act[k].force_scale * in->force[k] : 0.0;
  }
  if (rths_safe_ind_update(&x->ind, xn, xm, f, s->p_diss) && !x->safe.tripped)
    rths_safe_trip(&x->safe, RTHS_SAFE_ENERGY, 0);
}

/* Tick-rate command path of one actuator while RUNNING: shaping -> IFF -> compensation
 * -> scaling; MR current.  Returns the requested displacement command (specimen units). */
static double command_path(rths_exec_slot *s, uint32_t k, const rths_hal_in *in, double *i_req) {
  rths_exec_act *a = &s->act[k];
  if (s->n_sub > 1) {
    a->target = rths_ctl_shape_tick(&a->shape, &a->target_v, &a->target_a);
    a->desired = a->raw_shaping ? rths_ctl_shape_tick(&a->shape_raw, NULL, NULL) : a->target;
  }
  /* hybrid damper: stroke q_d from the force that feeds the law */
  if (a->has_iff) {
    const double f = a->iff_numerical ? a->f_num : s->model.act[k].force_scale * in->force[k];
    rths_ctl_iff_out o;
    rths_ctl_iff_update(&a->iff, isfinite(f) ? f : 0.0, &o);
    a->qd = o.q;
    a->qd_dot = o.qd;
  }
  double xt = rths_ctl_iff_command(a->target, a->qd);
  const double vt = a->target_v - a->qd_dot;
  double u = xt;
  if (a->comp_site == RTHS_EXEC_COMP_AT_TICK) {
    if (a->comp_kind == 5) {
      rths_ctl_ats_out o;
      rths_ctl_ats_update(&a->ats, xt * a->disp_scale, vt * a->disp_scale,
                          a->target_a * a->disp_scale, in->disp[k], &o);
      u = o.u_c / a->disp_scale;
    } else if (a->comp_kind == 1 || a->comp_kind == 2 || a->comp_kind == 4) {
      u = rths_ctl_comp_update(&a->comp, xt, 0.0, 0.0);
    } else if (a->comp_kind == 6) {
      /* LTI cascade on [shaped target, measured] in specimen units (m): its output is the
       * command itself */
      const double ext[2] = {xt * a->disp_scale, in->disp[k]};
      double y = 0.0;
      a->lti_sat = (uint32_t)rths_ctl_lti_casc_step(&a->lti, ext, &y);
      u = y / a->disp_scale;
    }
  }
  if (a->has_mr) {
    a->f_desired = rths_ctl_mr_desired_force(&a->mr, a->target_v, a->qd_dot);
    *i_req = rths_ctl_mr_update(&a->mr, a->f_desired, in->force[k]);
  } else {
    *i_req = 0.0;
  }
  return u * a->disp_scale;
}

void rths_exec_tick(rths_exec *x, const rths_hal_in *in_lab, rths_hal_out *out) {
  /* 0. the readings in SI (act_cal: calibration, force zeroing; exec_io.c) */
  rths_hal_in in_si;
  const rths_hal_in *in =
      x->slot[atomic_load_explicit(&x->active, memory_order_relaxed)].has_cal
          ? rths_exec_cal_in(x, in_lab, &in_si) : in_lab;
  /* 1. mailbox */
  const uint32_t seq = atomic_load_explicit(&x->cmd_seq, memory_order_acquire);
  if (seq != atomic_load_explicit(&x->done_seq, memory_order_relaxed)) {
    const rths_cmd c = (rths_cmd)atomic_load_explicit(&x->cmd, memory_order_relaxed);
    const rths_status r = rths_exec_apply_command(x, c, in);
    atomic_store_explicit(&x->done_code, (uint32_t)r, memory_order_relaxed);
    atomic_store_explicit(&x->done_seq, seq, memory_order_release);
  }
  rths_exec_slot *s = &x->slot[atomic_load_explicit(&x->active, memory_order_relaxed)];
  if (s->valid) rths_exec_apply_gains(x, s);
  memset(out, 0, sizeof *out);
  double u_req[RTHS_MAX_ACT], i_req[RTHS_MAX_ACT];
  int drive = 0;
  const int tripped_before = x->safe.tripped;
  /* run time of this tick's sample: the integrator state and the ground acceleration
   * logged below belong to run_tick * dt, before the RUNNING branch advances it */
  const double t_run = s->valid ? (double)x->run_tick * s->dt : 0.0;
  /* input guard: a non-finite reading never reaches the integrator (the safety filter
   * trips on it below, with its own reason) */
  int inputs_ok = 1;
  for (uint32_t k = 0; k < s->n_act; ++k)
    if (!isfinite(in->disp[k]) || !isfinite(in->force[k]) || !isfinite(in->current[k])) inputs_ok = 0;
  /* sensor loss: the backend flags a period without fresh data; short losses are
   * bridged with the held reading (skipping an integration step would shift the time
   * base), a longer one trips while the actuator is driven */
  x->stale_run = in->stale ? x->stale_run + 1u : 0u;
  if (s->valid && x->stale_run > s->stale_max && !x->safe.tripped &&
      (x->state == RTHS_RUN_ARMED || x->state == RTHS_RUN_RUNNING))
    rths_safe_trip(&x->safe, RTHS_SAFE_SENSOR_LOST, 0);
  /* the lab's hardware E-stop / interlock (rths_hal_in.interlock): a HOLD with its own
   * reason while the actuators are driven; leaving HOLD (RESET, LOAD) and ARM / START are
   * refused while it is set (rths_exec_apply_command) */
  if (in->interlock && s->valid && !x->safe.tripped &&
      (x->state == RTHS_RUN_ARMED || x->state == RTHS_RUN_RUNNING || x->state == RTHS_RUN_DONE))
    rths_safe_trip(&x->safe, RTHS_SAFE_INTERLOCK, 0);

  /* 2. state */
  switch (x->state) {
    case RTHS_RUN_IDLE:
    case RTHS_RUN_CONFIGURED:
      break;
    case RTHS_RUN_ARMED:
    case RTHS_RUN_DONE:
      /* ramp to the initial command (ARM) or hold the last one (STOP, end of run); at
       * ARM the zeroing step first holds the actuators where they are (exec_io.c) */
      if (x->state != RTHS_RUN_ARMED || !rths_exec_zero_step(x, s, in))
        rths_exec_ramp_towards(x, s, x->hold_target);
      for (uint32_t k = 0; k < s->n_act; ++k) {
        u_req[k] = x->cmd_out[k];
        i_req[k] = s->act[k].has_mr ? rths_ctl_mr_safe(&s->act[k].mr) : 0.0;
      }
      drive = 1;
      break;
    case RTHS_RUN_RUNNING: {
      const uint32_t j = (uint32_t)(x->run_tick % s->n_sub);
      if (s->has_setup) setup_measure(s, in);
      if (s->has_ind && x->started && !x->safe.tripped) indicator_update(x, s, in);
      if (s->has_model && j == 0 && !x->safe.tripped && inputs_ok) {
        const rths_status st = integration_step(x, s, in);
        if (st != RTHS_OK) {
          /* a diverged or rejected step: hold, keep logging, report why */
          if (!x->last_error) x->last_error = (uint32_t)st;
          rths_safe_trip(&x->safe, RTHS_SAFE_EXTERNAL, 0);
        }
      }
      for (uint32_t k = 0; k < s->n_act; ++k) {
        if (s->has_model)
          u_req[k] = command_path(s, k, in, &i_req[k]);
        else {
          u_req[k] = s->init_cmd[k];
          i_req[k] = 0.0;
        }
      }
      x->run_tick++;
      if ((double)x->run_tick * s->dt >= s->duration_s) {
        for (uint32_t k = 0; k < s->n_act; ++k) x->hold_target[k] = x->cmd_out[k];
        x->state = RTHS_RUN_DONE;
      }
      drive = 1;
      break;
    }
    case RTHS_RUN_HOLD:
    case RTHS_RUN_ABORTED:
      for (uint32_t k = 0; k < s->n_act; ++k) {
        u_req[k] = x->cmd_out[k];
        i_req[k] = 0.0;
      }
      drive = 1;
      break;
  }

  /* 3. safety filter: every driven command passes it */
  if (drive && s->valid) {
    /* the safety filter sums overruns "since the previous call" */
    const uint64_t new_overruns = x->overruns - x->overruns_seen;
    x->overruns_seen = x->overruns;
    rths_safe_input si = {u_req, in->disp, in->force, i_req,
                          new_overruns > UINT32_MAX ? UINT32_MAX : (uint32_t)new_overruns};
    rths_safe_output so;
    (void)rths_safe_filter(&x->safe, &si, &so);
    for (uint32_t k = 0; k < s->n_act; ++k) {
      out->cmd_disp[k] = so.u_cmd[k];
      out->cmd_current[k] = so.i_cmd[k];
      if (x->state == RTHS_RUN_RUNNING || x->state == RTHS_RUN_ARMED) {
        /* keep the command path's notion of "sent" (ATS regression, ramps) */
        if (s->act[k].comp_kind == 5 && x->state == RTHS_RUN_RUNNING)
          rths_ctl_ats_sent(&s->act[k].ats, so.u_cmd[k]);
      }
      if (x->state != RTHS_RUN_RUNNING || x->safe.tripped) x->cmd_out[k] = so.u_cmd[k];
      else x->cmd_out[k] = u_req[k];
    }
    if (x->safe.tripped && !tripped_before) {
      x->fault = (uint32_t)x->safe.reason;
      x->fault_tick = x->tick;
      for (uint32_t k = 0; k < s->n_act; ++k)
        if (s->act[k].comp_kind == 5) rths_ctl_ats_freeze(&s->act[k].ats, 1);
      if (x->state == RTHS_RUN_RUNNING || x->state == RTHS_RUN_ARMED || x->state == RTHS_RUN_DONE)
        x->state = RTHS_RUN_HOLD;
    }
    out->enable = 1;
  }

  /* 4. telemetry: one sample per tick, time-stamped with the run time it describes */
  rths_exec_push_sample(x, s, in, out, t_run);

  x->tick++;
  rths_exec_publish_status(x);
  out->state = (uint32_t)x->state; /* the run state after this period, for the I/O (rths/hal.h) */
  if (s->has_cal) rths_exec_cal_out(s, out); /* the commands in lab units (act_cal; exec_io.c) */
}
