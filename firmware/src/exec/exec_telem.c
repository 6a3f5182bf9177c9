/* exec_telem.c -- the status snapshot (seqlock) and the telemetry sample of a tick. */
#include <math.h>
#include <string.h>

#include "exec_internal.h"

void rths_exec_publish_status(rths_exec *x) {
  const uint32_t q = atomic_load_explicit(&x->st_seq, memory_order_relaxed);
  atomic_store_explicit(&x->st_seq, q + 1u, memory_order_relaxed);
  atomic_thread_fence(memory_order_release);
  const rths_exec_slot *s = &x->slot[atomic_load_explicit(&x->active, memory_order_relaxed)];
  x->st.state = (uint32_t)x->state;
  x->st.tick = x->tick;
  x->st.run_tick = x->run_tick;
  x->st.overruns = x->overruns;
  x->st.worst_tick_ns = x->worst_tick_ns;
  x->st.fault = x->fault;
  x->st.fault_tick = x->fault_tick;
  x->st.last_error = x->last_error;
  x->st.telem_dropped = x->ring.dropped;
  x->st.telem_seq = x->telem_seq;
  x->st.config_id = s->valid ? s->crc : 0;
  x->st.rate_hz = s->valid ? s->rate_hz : 0.0;
  x->st.ramp_done = x->ramp_done;
  x->st.schema_version = RTHS_SCHEMA_VERSION;
  if (s->valid && s->n_act > 0 && s->act[0].comp_kind == 5) {
    x->st.ats_amp = 1.0 / s->act[0].ats.a[0];
    x->st.ats_delay = s->act[0].ats.a[1] / s->act[0].ats.a[0];
  } else {
    x->st.ats_amp = 1.0;
    x->st.ats_delay = 0.0;
  }
  atomic_store_explicit(&x->st_seq, q + 2u, memory_order_release);
}

void rths_exec_get_status(const rths_exec *x, rths_exec_status *st) {
  rths_exec *mx = (rths_exec *)x;
  for (;;) {
    const uint32_t a = atomic_load_explicit(&mx->st_seq, memory_order_acquire);
    if (a & 1u) continue;
    *st = mx->st;
    atomic_thread_fence(memory_order_acquire);
    if (atomic_load_explicit(&mx->st_seq, memory_order_relaxed) == a) return;
  }
}

rths_telem_ring *rths_exec_telem(rths_exec *x) { return &x->ring; }

void rths_exec_report_timing(rths_exec *x, uint64_t tick_ns, uint64_t overruns) {
  x->last_tick_ns = tick_ns;
  if (tick_ns > x->worst_tick_ns) x->worst_tick_ns = tick_ns;
  x->overruns = overruns;
}

void rths_exec_push_sample(rths_exec *x, const rths_exec_slot *s, const rths_hal_in *in,
                           const rths_hal_out *out, double t_run) {
  rths_telem_sample ts;
  memset(&ts, 0, sizeof ts);
  ts.seq = x->telem_seq++;
  double *ch = ts.ch;
  ch[RTHS_TC_T] = t_run;
  ch[RTHS_TC_TICK] = (double)x->tick;
  ch[RTHS_TC_STATE] = (double)x->state;
  ch[RTHS_TC_FAULT] = (double)x->fault;
  const int running = x->state == RTHS_RUN_RUNNING && s->valid && s->has_model;
  /* every actuator of the build: the readings are logged before a configuration too */
  for (uint32_t k = 0; k < RTHS_MAX_ACT; ++k) {
    double *c = ch + RTHS_TC_ACT0_TARGET + k * RTHS_TC_ACT_STRIDE;
    const rths_exec_act *a = &s->act[k];
    /* the desired (uncompensated) target, minus the hybrid-damper stroke, specimen units */
    c[0] = running && k < s->n_act ? rths_ctl_iff_command(a->desired, a->qd) * a->disp_scale
                                   : out->cmd_disp[k];
    c[1] = out->cmd_disp[k];
    c[2] = in->disp[k];
    c[3] = in->force[k];
    c[4] = out->cmd_current[k];
    c[5] = in->current[k];
    c[6] = x->force_zero[k]; /* act{k}.force_zero (exec_io.c) */
  }
  if (s->valid && s->n_act > 0 && s->act[0].comp_kind == 5) {
    const rths_ctl_ats *A = &s->act[0].ats;
    ch[RTHS_TC_ATS_A0] = A->a[0];
    ch[RTHS_TC_ATS_A1] = A->a[1];
    ch[RTHS_TC_ATS_A2] = A->a[2];
    ch[RTHS_TC_ATS_AMP] = 1.0 / A->a[0];
    ch[RTHS_TC_ATS_DELAY] = A->a[1] / A->a[0];
  }
  if (s->valid && s->has_fe) {
    rths_exec_fe_telem(x, s, ch); /* FE recorders -> mon0.., ag */
  } else if (s->valid && s->has_model && x->started) {
    /* the committed state u_i and the ground acceleration at its time; with n_sub > 1
     * they are held between integration steps */
    const double *u = rths_int_u(&s->integ);
    for (uint32_t i = 0; i < s->n_monitor; ++i) ch[RTHS_TC_MON0 + i] = u[s->monitor[i]];
    ch[RTHS_TC_AG] = rths_model_ground_accel(&s->model, rths_int_time(&s->integ));
  }
  if (s->valid && s->has_ind) {
    ch[RTHS_TC_IND_RATIO] = x->ind.filled == s->ind_cfg.window ? x->ind.rho : 0.0;
    ch[RTHS_TC_IND_E_INJ] = x->ind.e_inj;
    ch[RTHS_TC_IND_E_DISS] = x->ind.e_diss;
  }
  if (s->valid && s->has_setup)
    for (uint32_t j = 0; j < s->n_setup; ++j) /* UX, UY, RZ are consecutive channels */
      ch[RTHS_TC_SETUP_UX + (uint32_t)s->setup.cfg.dof[j]] = s->setup_q[j];
  ch[RTHS_TC_LTI_SAT] = (double)s->act[0].lti_sat;
  ch[RTHS_TC_IFF_QD] = s->act[0].qd;
  ch[RTHS_TC_MR_F_DESIRED] = s->act[0].f_desired;
  ch[RTHS_TC_TICK_NS] = (double)x->last_tick_ns;
  /* the ring stores the channels the configuration publishes (a layout record on change) */
  const uint32_t lid = s->valid ? s->telem_id : 0u;
  if (lid != x->telem_layout) {
    rths_telem_set_layout(&x->ring, lid ? s->telem_idx : NULL, lid ? s->telem_n : 0u);
    x->telem_layout = lid;
  }
  (void)rths_telem_push(&x->ring, &ts);
}
