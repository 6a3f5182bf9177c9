/* exec_stage.c -- configuration: decode + validate + prepare into the standby slot.
 *
 * Runs on the comm thread.  The generated decoder (rths_cfg_decode, from
 * firmware/schema/records.toml) checks every record, field, bound and cross-field
 * condition the schema declares and names the field; this file turns the decoded
 * records into module configurations and lets each module's validating prepare /
 * configure have the last word.
 *
 * Memory: the scratch of staging (the decoded records, the model description without
 * its large arrays) lives in the context, one for both slots: staging is reentrant per
 * context.  Everything else is written where it stays or into the slot being staged:
 * the description's K_lin, C and samples are the standby model's own arrays, and its
 * mass and the configuration-time matrices the integrator is built from
 * (rths_model_mats) are views on the standby slot (its model's C; M, K_IP, C_IP, K_init
 * in its integrator pool, which rths_int_prepare consumes before it writes it) -- the
 * active slot is never touched,
 * so a rejected blob leaves it byte-identical (make sizes; docs/architecture.md).  The
 * model's, the integrator's and la's preparation keep file-static work matrices of
 * their own (like la.h): a spin flag serialises staging across contexts, so that
 * contexts in several threads of one process (SIL runs on a threaded Dask worker) may
 * stage at the same time.  Comm thread only; the tick never waits on it. */
#include <math.h>
#include <stdatomic.h>
#include <string.h>

#include "exec_internal.h"
#include "rths/config_blob.h"

/* serialises the libraries' configuration-time statics (see above); never the tick */
static atomic_flag s_prepare_busy = ATOMIC_FLAG_INIT;

/* A rejection: the constant message, the TOML key it names and the record index. */
static rths_status reject(rths_exec *x, const char *why, const char *key, int32_t index,
                          rths_status s) {
  x->stage_why = why;
  x->stage_key = key;
  x->stage_index = index;
  return s;
}

static rths_status reject_cfg(rths_exec *x, rths_status s) {
  const rths_cfg_err *e = &x->stage.err;
  if (!e->def) return reject(x, "configuration rejected", "blob", -1, s);
  return reject(x, e->def->msg, e->def->key, e->index, s);
}

/* TOML key of a model-level rejection by rths_model_prepare */
static const char *model_key(rths_status s) {
  switch (s) {
    case RTHS_E_MODEL_MASS: return "structure.mass";
    case RTHS_E_MODEL_STIFFNESS: return "structure.stiffness_matrix";
    case RTHS_E_MODEL_DAMPING: return "structure.damping";
    case RTHS_E_MODEL_ELEM_TYPE:
    case RTHS_E_MODEL_ELEM_DOF:
    case RTHS_E_MODEL_ELEM_PARAM:
    case RTHS_E_MODEL_CUREE_PARAM: return "element[]";
    case RTHS_E_MODEL_EXP_DOF: return "actuator[].between";
    case RTHS_E_MODEL_LOAD: return "load[]";
    default: return "structure";
  }
}

/* ---- model description from the decoded records ---------------------------------- */

static void take_matrix(double *dst, const rths_cfg_arr *a) {
  for (uint32_t k = 0; k < a->n; ++k) dst[k] = rths_cfg_arr_get(a, k);
}

static rths_status take_samples(rths_model_desc *d, const rths_cfg_arr *a, uint32_t *offset) {
  if (a->n > RTHS_MAX_LOAD_SAMPLES - d->n_samples) return RTHS_E_CAPACITY;
  *offset = d->n_samples;
  for (uint32_t k = 0; k < a->n; ++k) d->samples[d->n_samples + k] = rths_cfg_arr_get(a, k);
  d->n_samples += a->n;
  return RTHS_OK;
}

rths_status rths_exec_model_desc(const rths_cfg *c, rths_model_desc *d, const char **why) {
  if (why) *why = NULL;
  if (!c || !d || !d->K_lin || !d->C || !d->samples) return RTHS_E_NULL;
  if (!c->have_model || !c->have_mass) {
    if (why) *why = "no MODEL / MASS record";
    return RTHS_E_EXEC_CONFIG;
  }
  rths_model_desc_init_n(d, c->model.n);
  d->n = c->model.n;
  d->damping = (uint32_t)c->model.damping;
  d->zeta = c->model.zeta;
  d->mode_a = c->model.mode_a;
  d->mode_b = c->model.mode_b;
  take_matrix(d->M, &c->mass.values);
  if (c->have_k_lin) take_matrix(d->K_lin, &c->k_lin.values);
  if (c->have_c_given) take_matrix(d->C, &c->c_given.values);
  if (c->have_iota) take_matrix(d->iota, &c->iota.values);
  if (c->have_ground) {
    d->ag_dt = c->ground.dt;
    d->ag_scale = c->ground.scale;
    d->ag_count = c->ground.count;
    if (take_samples(d, &c->ground.accel, &d->ag_offset) != RTHS_OK) {
      if (why) *why = "ground_motion.file: more samples than RTHS_MAX_LOAD_SAMPLES";
      return RTHS_E_CAPACITY;
    }
  }
  for (uint32_t i = 0; i < c->n_load; ++i) {
    rths_cfg_load L;
    if (rths_cfg_get_load(c, i, &L) != RTHS_OK) return RTHS_E_LINK_DECODE;
    rths_load_pattern *P = &d->loads[d->n_loads];
    memset(P, 0, sizeof *P);
    P->kind = (uint32_t)L.kind;
    P->dist[L.dof] = 1.0;
    P->amplitude = L.amplitude;
    P->t0 = L.t0;
    switch (L.kind) {
      case RTHS_CFG_LOAD_KIND_RAMP:
        P->period = L.v.ramp.t_ramp;
        break;
      case RTHS_CFG_LOAD_KIND_SINE_TRAIN:
        P->period = L.v.sine_train.period;
        P->n_cycles = L.v.sine_train.cycles;
        break;
      case RTHS_CFG_LOAD_KIND_TABLE:
        P->dt = L.v.table.dt;
        P->count = L.v.table.count;
        if (take_samples(d, &L.v.table.values, &P->offset) != RTHS_OK) {
          if (why) *why = "load[].values: the ground motion and the load tables together hold more samples than RTHS_MAX_LOAD_SAMPLES";
          return RTHS_E_CAPACITY;
        }
        break;
    }
    d->n_loads++;
  }
  for (uint32_t i = 0; i < c->n_element; ++i) {
    rths_cfg_element E;
    if (rths_cfg_get_element(c, i, &E) != RTHS_OK) return RTHS_E_LINK_DECODE;
    rths_elem_desc *e = &d->elem[d->n_elem];
    memset(e, 0, sizeof *e);
    e->type = (uint32_t)E.type;
    e->dof_i = E.dof_i;
    e->dof_j = E.dof_j;
    (void)rths_cfg_element_params(&E, e->p, RTHS_ELEM_MAX_PARAMS);
    d->n_elem++;
  }
  for (uint32_t k = 0; k < c->run.n_act && c->have_exp_act[k]; ++k) {
    const rths_cfg_exp_act *a = &c->exp_act[k];
    d->act[k].dof_i = a->dof_i;
    d->act[k].dof_j = a->dof_j;
    d->act[k].k_est = a->k_est;
    d->act[k].c_est = a->c_est;
    d->act[k].force_scale = a->force_scale;
  }
  d->n_act = c->run.n_act;
  return RTHS_OK;
}

/* ---- per-actuator controllers ------------------------------------------------------ */

_Static_assert(sizeof(((rths_cfg_lti_stage *)0)->src) / sizeof(uint32_t) == RTHS_LTI_MAX_IO,
               "records.toml lti_stage.src holds RTHS_LTI_MAX_IO entries");

static void take_arr(double *dst, const rths_cfg_arr *a) {
  for (uint32_t k = 0; k < a->n; ++k) dst[k] = rths_cfg_arr_get(a, k);
}

static rths_ctl_lti_conv conv_of(uint32_t on, double q, double lo, double hi) {
  rths_ctl_lti_conv v = {(int)on, q, lo, hi};
  return v;
}

/* Compensator kind lti: the actuator's cascade from its LTI record and its stage records
 * (external inputs: bus 0 = the shaped target, bus 1 = the measured displacement, m). */
static rths_status configure_lti(rths_exec *x, uint32_t k, const rths_cfg *c, rths_exec_act *a) {
  if (!c->have_lti[k])
    return reject(x, "compensator kind lti needs an [actuator.lti] table", "actuator[].lti",
                  (int32_t)k, RTHS_E_CTL_PARAM);
  const rths_cfg_lti *h = &c->lti[k];
  rths_ctl_lti_casc_config *cc = &x->lti_cfg;
  memset(cc, 0, sizeof *cc);
  cc->n_ext = 2u;
  cc->n_stages = h->n_stages;
  uint32_t seen = 0;
  for (uint32_t i = 0; i < c->n_lti_stage; ++i) {
    rths_cfg_lti_stage g;
    if (rths_cfg_get_lti_stage(c, i, &g) != RTHS_OK) return RTHS_E_LINK_DECODE;
    if (g.act != k) continue;
    if (g.stage >= h->n_stages || ((seen >> g.stage) & 1u))
      return reject(x, "actuator[].lti.stage: a stage position given twice or beyond the cascade's stages",
                    "actuator[].lti.stage", (int32_t)k, RTHS_E_CTL_PARAM);
    seen |= 1u << g.stage;
    rths_ctl_lti_stage_config *sg = &cc->stage[g.stage];
    rths_ctl_lti_config *y = &sg->sys;
    y->nx = g.nx;
    y->nu = g.nu;
    y->ny = g.ny;
    take_arr(y->A, &g.A);
    take_arr(y->B, &g.B);
    take_arr(y->C, &g.C);
    take_arr(y->D, &g.D);
    take_arr(y->L, &g.L);
    y->saturate = g.saturate ? 1 : 0;
    for (uint32_t j = 0; j < g.ny; ++j) {
      y->y_min[j] = g.y_lo;
      y->y_max[j] = g.y_hi;
    }
    y->aw = (rths_ctl_lti_aw)g.aw;
    y->rho_max = h->rho_max;
    for (uint32_t j = 0; j < g.nu; ++j) sg->src[j] = g.src[j];
    sg->adc = conv_of(g.adc_on, g.adc_q, g.adc_lo, g.adc_hi);
    sg->dac = conv_of(g.dac_on, g.dac_q, g.dac_lo, g.dac_hi);
  }
  if (seen != (1u << h->n_stages) - 1u)
    return reject(x, "actuator[].lti.stage: fewer stage records than the cascade's stages",
                  "actuator[].lti.stage", (int32_t)k, RTHS_E_CTL_PARAM);
  const char *w = NULL;
  const rths_status st = rths_ctl_lti_casc_configure_r(&a->lti, cc, x->lti_scratch, &w);
  if (st != RTHS_OK)
    return reject(x, w ? w : "LTI cascade rejected", "actuator[].lti.stage", (int32_t)k, st);
  if (a->lti.n_out != 1u)
    return reject(x, "actuator[].lti.stage: the last stage must have one output (the command)",
                  "actuator[].lti.stage", (int32_t)k, RTHS_E_CTL_PARAM);
  a->comp_site = RTHS_EXEC_COMP_AT_TICK;
  return RTHS_OK;
}

static rths_status configure_comp(rths_exec *x, rths_exec_slot *s, uint32_t k,
                                  const rths_cfg *c, rths_exec_act *a) {
  const char *w = NULL;
  rths_status st;
  a->comp_kind = 0;
  if (!c->have_comp[k]) return RTHS_OK;
  const rths_cfg_comp *r = &c->comp[k];
  a->comp_kind = (uint32_t)r->kind;
  a->comp_site = (rths_exec_comp_site)r->site;
  if (a->comp_kind >= 1 && a->comp_kind <= 4) {
    rths_ctl_comp_config cc;
    memset(&cc, 0, sizeof cc);
    cc.tau = r->tau;
    cc.alpha = 1.0;
    switch (r->kind) {
      case RTHS_CFG_COMPENSATOR_FF: cc.kind = RTHS_CTL_COMP_POLY1; break;
      case RTHS_CFG_COMPENSATOR_MFF:
        cc.kind = r->variant == RTHS_CFG_MFF_VARIANT_TAYLOR ? RTHS_CTL_COMP_POLY2_TAYLOR
                                                            : RTHS_CTL_COMP_POLY2_LAGRANGE;
        break;
      case RTHS_CFG_COMPENSATOR_STATES:
        cc.kind = RTHS_CTL_COMP_STATE;
        a->comp_site = RTHS_EXEC_COMP_AT_STEP;
        break;
      default:
        cc.kind = RTHS_CTL_COMP_INVERSE;
        cc.alpha = r->alpha;
        a->comp_site = RTHS_EXEC_COMP_AT_TICK;
        break;
    }
    if (r->kind == RTHS_CFG_COMPENSATOR_STATES && !s->has_model)
      return reject(x, "compensator kind states needs a model", "actuator[].compensator.kind",
                    (int32_t)k, RTHS_E_CTL_PARAM);
    cc.dt_s = a->comp_site == RTHS_EXEC_COMP_AT_STEP ? s->dt_int : s->dt;
    st = rths_ctl_comp_configure(&a->comp, &cc, &w);
    if (st != RTHS_OK)
      return reject(x, w ? w : "compensator rejected", "actuator[].compensator", (int32_t)k, st);
  } else if (r->kind == RTHS_CFG_COMPENSATOR_ATS) {
    if (!c->have_ats[k])
      return reject(x, "compensator kind ats needs an [actuator.ats] table", "actuator[].ats",
                    (int32_t)k, RTHS_E_CTL_PARAM);
    const rths_cfg_ats *q = &c->ats[k];
    rths_ctl_ats_config ac;
    rths_ctl_ats_defaults(&ac, s->dt, q->a_init[1]);
    ac.q = (uint32_t)floor(q->window * s->rate_hz + 0.5);
    ac.sn = q->sn;
    for (int i = 0; i < 3; ++i) {
      ac.a_init[i] = q->a_init[i];
      ac.a_min[i] = q->a_min[i];
      ac.a_max[i] = q->a_max[i];
      ac.mrc[i] = q->mrc[i];
    }
    ac.trigger = q->trigger;
    ac.filt_order = q->filt_order;
    ac.filt_fc = q->filt_fc;
    ac.deriv = RTHS_CTL_ATS_DERIV_SUPPLIED; /* the shaped target's analytic derivatives */
    st = rths_ctl_ats_configure(&a->ats, &ac, &w);
    if (st != RTHS_OK) return reject(x, w ? w : "ATS rejected", "actuator[].ats", (int32_t)k, st);
    a->comp_site = RTHS_EXEC_COMP_AT_TICK;
  } else if (r->kind == RTHS_CFG_COMPENSATOR_LTI) {
    st = configure_lti(x, k, c, a);
    if (st != RTHS_OK) return st;
  }
  return RTHS_OK;
}

static rths_status configure_iff(rths_exec *x, rths_exec_slot *s, uint32_t k,
                                 const rths_cfg_iff *r, rths_exec_act *a) {
  const char *w = NULL;
  if (!s->has_model) return reject(x, "[actuator.iff] needs a model", "actuator[].iff", (int32_t)k, RTHS_E_CTL_PARAM);
  rths_status st = rths_ctl_iff_partition(r->c_tot, r->gamma, &a->c_e, &a->c_n);
  if (st != RTHS_OK) return reject(x, "IFF: c_total must be > 0 and gamma in [0, 1]", "actuator[].iff.c_total", (int32_t)k, st);
  a->iff_numerical = r->source == RTHS_CFG_IFF_SOURCE_NUMERICAL ? 1u : 0u;
  rths_ctl_iff_config ic;
  memset(&ic, 0, sizeof ic);
  static const rths_ctl_iff_kind kinds[4] = {RTHS_CTL_IFF_PURE, RTHS_CTL_IFF_FILTERED,
                                             RTHS_CTL_IFF_DRIFT_FREE, RTHS_CTL_IFF_PURE_DRIFT_FREE};
  ic.kind = kinds[r->kind];
  ic.dt = s->dt;
  ic.m = r->m;
  /* ALGORITHMS.md 5.3 fact 5: g = m / c of the force that feeds the law */
  ic.c = a->iff_numerical ? a->c_n : a->c_e;
  ic.omega_q = r->omega_q;
  ic.tau = r->tau;
  if (ic.tau == 0.0 && (ic.kind == RTHS_CTL_IFF_FILTERED || ic.kind == RTHS_CTL_IFF_DRIFT_FREE)) {
    st = rths_ctl_iff_tau_opt(ic.m, r->omega_s, &ic.tau); /* eq. 9 */
    if (st != RTHS_OK) return reject(x, "IFF: eq. 9 needs m < 1 and omega_s > 0", "actuator[].iff.m", (int32_t)k, st);
  }
  ic.tau_f = r->tau_f;
  ic.omega_f = r->omega_f;
  st = rths_ctl_iff_configure(&a->iff, &ic, &w);
  if (st != RTHS_OK) return reject(x, w ? w : "IFF rejected", "actuator[].iff", (int32_t)k, st);
  a->has_iff = 1;
  if (a->iff_numerical) a->use_force = 0; /* gamma = 0 reference: nothing measured enters R */
  return RTHS_OK;
}

static rths_status configure_act(rths_exec *x, rths_exec_slot *s, uint32_t k, const rths_cfg *c) {
  rths_exec_act *a = &s->act[k];
  memset(a, 0, sizeof *a);
  const char *w = NULL;
  rths_status st;
  a->disp_scale = 1.0;
  a->use_force = 1;
  a->setup_j = -1;
  if (c->have_act_io[k]) {
    a->disp_scale = c->act_io[k].disp_scale;
    a->use_force = c->act_io[k].use_force;
  }
  rths_ctl_shape_config shc = {(rths_ctl_shape_mode)s->shape_mode, s->shape_order, s->n_sub, s->dt};
  st = rths_ctl_shape_configure(&a->shape, &shc, &w);
  if (st == RTHS_OK) st = rths_ctl_shape_configure(&a->shape_raw, &shc, &w);
  if (st != RTHS_OK) return reject(x, w ? w : "shaping rejected", "shaping", -1, st);
  st = configure_comp(x, s, k, c, a);
  if (st != RTHS_OK) return st;
  a->tau_target = (a->comp_kind >= 1 && a->comp_kind <= 3) ? a->comp.cfg.tau : 0.0;
  a->raw_shaping = s->n_sub > 1 && a->comp_site == RTHS_EXEC_COMP_AT_STEP &&
                   a->comp_kind >= 1 && a->comp_kind <= 3;
  if (c->have_iff[k]) {
    st = configure_iff(x, s, k, &c->iff[k], a);
    if (st != RTHS_OK) return st;
  }
  if (c->have_mr[k]) {
    const rths_cfg_mr *r = &c->mr[k];
    rths_ctl_mr_config mc;
    mc.kind = r->kind == RTHS_CFG_MR_KIND_BANG_BANG ? RTHS_CTL_MR_BANGBANG_CURRENT
                                                    : RTHS_CTL_MR_CLIPPED_VOLTAGE;
    mc.out_max = r->out_max;
    mc.out_safe = r->out_safe;
    mc.c_e = r->c_e < 0.0 ? a->c_e : r->c_e; /* -1: "auto", gamma c_total */
    mc.force_scale = r->force_scale;
    st = rths_ctl_mr_configure(&a->mr, &mc, &w);
    if (st != RTHS_OK) return reject(x, w ? w : "MR controller rejected", "actuator[].mr", (int32_t)k, st);
    a->has_mr = 1;
  }
  return RTHS_OK;
}

/* ---- integrator and safety --------------------------------------------------------- */

/* The model's mass and configuration-time matrices (rths_model_mats) as views on the
 * standby slot: C is the run state's own m->C (no copy); M, K_IP, C_IP -- and K_init,
 * which only NEWMARK_MOD uses -- are n x n blocks at the start of the slot's integrator
 * pool.  rths_int_prepare reads M / K_IP / C_IP / K_e0 (and the model's C) completely
 * before it writes the pool (it builds the pool in its own scratch and copies it last):
 * no second set of matrices, in the context or outside.  0: they fit; else the blocks
 * needed (NEWMARK_MOD at an n where 4 n x n do not fit in RTHS_INT_POOL_MATS). */
_Static_assert(RTHS_INT_POOL_DOUBLES >= 3u * (size_t)RTHS_MAX_DOF * RTHS_MAX_DOF,
               "the integrator pool holds M, K_IP, C_IP while a slot is staged");
static uint32_t bind_mats(rths_exec *x, rths_exec_slot *s, const rths_cfg *c) {
  const uint32_t n = c->model.n;
  const size_t nn = (size_t)n * n;
  const int k_init = (rths_int_kind)c->integrator.kind == RTHS_INT_NEWMARK_MOD;
  const uint32_t blocks = k_init ? 4u : 3u;
  if (n > RTHS_MAX_DOF || blocks * nn > RTHS_INT_POOL_DOUBLES) return blocks;
  double *p = s->integ.pool;
  rths_model_mats *mx = &x->scratch.mats;
  rths_model_desc_bind(&x->scratch.desc, p, s->model.K_lin, s->model.C, s->model.samples);
  mx->C = s->model.C;
  mx->K_IP = p + nn;
  mx->C_IP = p + 2 * nn;
  mx->K_init = k_init ? p + 3 * nn : NULL;
  return 0;
}

static rths_status prepare_integrator(rths_exec *x, rths_exec_slot *s, const rths_cfg *c) {
  rths_int_config_init(&s->int_cfg, (rths_int_kind)c->integrator.kind, s->dt_int);
  s->int_cfg.rho_inf = c->integrator.rho_inf;
  s->int_cfg.gamma = c->integrator.gamma;
  s->int_cfg.beta = c->integrator.beta;
  rths_model_mats *mx = &x->scratch.mats;
  /* C_IP + numerical hybrid-damper parts (seed 003 eqs. 21-24), in place */
  const uint32_t n = s->model.n;
  double *C_ip = mx->C_IP;
  for (uint32_t k = 0; k < s->n_act; ++k) {
    const rths_exec_act *a = &s->act[k];
    if (!a->has_iff || a->c_n == 0.0) continue;
    const int32_t i = s->model.act[k].dof_i, j = s->model.act[k].dof_j;
    C_ip[j + j * n] += a->c_n;
    if (i >= 0) {
      C_ip[i + i * n] += a->c_n;
      C_ip[i + j * n] -= a->c_n;
      C_ip[j + i * n] -= a->c_n;
    }
  }
  const double *Kip = mx->K_IP;
  if (s->int_cfg.kind == RTHS_INT_NEWMARK_MOD) {
    /* seed 001 eqs. 5-13: numerical initial tangent + the experimental one for step 1
     * (K_e0 = K_IP - K_init, in place: K_IP itself is not used by this kind) */
    for (uint32_t q = 0; q < n * n; ++q) mx->K_IP[q] = mx->K_IP[q] - mx->K_init[q];
    s->int_cfg.K_e0 = mx->K_IP;
    Kip = mx->K_init;
  }
  rths_status st = rths_int_prepare(&s->integ, &s->int_cfg, n, x->scratch.desc.M, s->model.C, Kip, C_ip);
  s->int_cfg.K_e0 = NULL;
  if (st == RTHS_E_CAPACITY)
    return reject(x, "integrator: this kind needs more per-step matrices at this many DOFs than a "
                     "configuration slot holds (RTHS_INT_POOL_MATS; docs/architecture.md \"Memory\")",
                  "integrator.kind", -1, st);
  if (st != RTHS_OK) return reject(x, "integrator rejected the model or its parameters", "integrator", -1, st);
  return RTHS_OK;
}

static rths_status configure_safety(rths_exec *x, rths_exec_slot *s, const rths_cfg *c) {
  rths_safe_config *sc = &s->safe_cfg;
  memset(sc, 0, sizeof *sc);
  sc->n_act = s->n_act;
  sc->dt = s->dt;
  sc->v_hold = c->have_safety_global ? c->safety_global.v_hold : s->arm_velocity;
  sc->overrun_budget = 0u;
  s->stale_max = RTHS_EXEC_STALE_TICKS_DEFAULT;
  if (c->have_safety_global) {
    s->stale_max = c->safety_global.stale_ticks;
    /* the schema bounds the budget to 2^32 - 1: that value means "never trip" */
    sc->overrun_budget = (uint32_t)c->safety_global.overrun_budget;
  }
  for (uint32_t k = 0; k < s->n_act; ++k) {
    const rths_cfg_safety *r = &c->safety[k];
    rths_safe_act_limits *L = &sc->act[k];
    L->x_min = r->x_min;
    L->x_max = r->x_max;
    L->v_max = r->v_max;
    L->v_max_meas = r->v_max_meas;
    L->a_max = r->a_max;
    L->f_max = r->f_max;
    L->rate_max = r->rate_max;
    L->jump_max = r->jump_max;
    L->stuck_ticks = r->stuck_ticks;
    L->stuck_eps = r->stuck_eps;
    L->stuck_move = r->stuck_move;
    L->i_max = r->i_max;
    L->i_safe = r->i_safe;
  }
  rths_safe_state probe; /* validation only; the tick's state is reset at ARM */
  const char *w = NULL;
  const rths_status st = rths_safe_configure(&probe, sc, &w);
  if (st != RTHS_OK) return reject(x, w ? w : "safety limits invalid", "actuator[].limits", -1, st);
  return RTHS_OK;
}

/* ---- experimental setup and online stability indicator ----------------------------- */

/* The actuators with a SETUP_ACT record drive one node (rths/setup.h): coordinate j is
 * the model DOF actuator setup_act[j] names (its exp_act mapping), in actuator order. */
static rths_status configure_setup(rths_exec *x, rths_exec_slot *s, const rths_cfg *c) {
  s->has_setup = 0;
  s->n_setup = 0;
  rths_ctl_setup_config sc;
  memset(&sc, 0, sizeof sc);
  uint32_t n = 0;
  for (uint32_t k = 0; k < s->n_act; ++k) {
    if (!c->have_setup_act[k]) continue;
    rths_exec_act *a = &s->act[k];
    if (n >= RTHS_SETUP_MAX_DOF)
      return reject(x, "actuator[].setup: more actuators in the setup than RTHS_SETUP_MAX_DOF",
                    "actuator[].setup", (int32_t)k, RTHS_E_CAPACITY);
    if (a->has_iff || a->has_mr)
      return reject(x, "actuator[].setup: an actuator of the setup cannot drive a hybrid or MR damper",
                    "actuator[].setup", (int32_t)k, RTHS_E_CTL_PARAM);
    if (a->disp_scale != 1.0)
      return reject(x, "actuator[].disp_scale must be 1 for an actuator of the setup (strokes are m)",
                    "actuator[].disp_scale", (int32_t)k, RTHS_E_CTL_PARAM);
    const rths_cfg_setup_act *r = &c->setup_act[k];
    sc.dof[n] = (rths_ctl_setup_dof)r->dof;
    for (int i = 0; i < 2; ++i) {
      sc.act[n].base[i] = r->base[i];
      sc.act[n].attach[i] = r->attach[i];
    }
    s->setup_act[n] = k;
    a->setup_j = (int32_t)n;
    ++n;
  }
  if (n == 0) {
    if (c->have_setup)
      return reject(x, "[setup] without an actuator with an [actuator.setup] table", "setup", -1,
                    RTHS_E_CTL_PARAM);
    return RTHS_OK;
  }
  rths_cfg_setup g;
  rths_cfg_setup_default(&g);
  if (c->have_setup) g = c->setup;
  sc.n = n;
  sc.n_newton = g.n_newton;
  sc.small_angle = g.small_angle ? 1 : 0;
  const char *w = NULL;
  const rths_status st = rths_ctl_setup_configure(&s->setup, &sc, &w);
  if (st != RTHS_OK) return reject(x, w ? w : "setup geometry rejected", "actuator[].setup", -1, st);
  s->has_setup = 1;
  s->n_setup = n;
  return RTHS_OK;
}

static rths_status configure_indicator(rths_exec *x, rths_exec_slot *s, const rths_cfg *c) {
  s->has_ind = 0;
  if (!c->have_safe_ind) return RTHS_OK;
  const rths_cfg_safe_ind *r = &c->safe_ind;
  rths_safe_ind_config *ic = &s->ind_cfg;
  memset(ic, 0, sizeof *ic);
  ic->n_act = s->n_act;
  ic->dt = s->dt;
  ic->window = (uint32_t)floor(r->window * s->rate_hz + 0.5);
  ic->threshold = r->threshold;
  ic->e_min = r->e_min;
  ic->e_floor = r->e_floor;
  ic->hold_ticks = (uint32_t)floor(r->hold * s->rate_hz + 0.5);
  for (uint32_t k = 0; k < s->n_act; ++k) ic->c_exp[k] = rths_cfg_arr_get(&r->c_exp, k);
  const char *w = NULL;
  const rths_status st = rths_safe_ind_check(ic, &w); /* the tick's state is configured at ARM */
  if (st != RTHS_OK) return reject(x, w ? w : "stability indicator rejected", "safety.indicator", -1, st);
  s->has_ind = 1;
  return RTHS_OK;
}

/* ---- staging ------------------------------------------------------------------------ */

static rths_status stage_locked(rths_exec *x, const uint8_t *blob, uint32_t len);

rths_status rths_exec_stage_blob(rths_exec *x, const uint8_t *blob, uint32_t len) {
  if (!x || !blob) return RTHS_E_NULL;
  while (atomic_flag_test_and_set_explicit(&s_prepare_busy, memory_order_acquire)) {
  }
  const rths_status st = stage_locked(x, blob, len);
  atomic_flag_clear_explicit(&s_prepare_busy, memory_order_release);
  return st;
}

static rths_status stage_locked(rths_exec *x, const uint8_t *blob, uint32_t len) {
  x->stage_why = NULL;
  x->stage_key = NULL;
  x->stage_index = -1;
  /* framing first: a blob that is not one leaves a staged configuration waiting */
  rths_status st = rths_blob_check(blob, len);
  if (st != RTHS_OK)
    return reject(x, "configuration blob framing (magic, version, length, CRC)", "blob", -1, st);
  /* Take the standby slot back: a configuration staged but not yet loaded is replaced.
   * The tick swaps only if it wins the same compare-exchange (LOAD). */
  uint32_t one = 1u;
  (void)atomic_compare_exchange_strong_explicit(&x->standby_ready, &one, 0u, memory_order_acq_rel,
                                                memory_order_acquire);
  const uint32_t sb = 1u - atomic_load_explicit(&x->active, memory_order_acquire);
  rths_exec_slot *s = &x->slot[sb];
  s->valid = 0;
  rths_cfg *c = &x->stage;
  st = rths_cfg_decode(c, blob, len, RTHS_CFG_FIRMWARE);
  if (st != RTHS_OK) return reject_cfg(x, st);

  const rths_cfg_run *run = &c->run;
  s->rate_hz = run->rate_hz;
  s->dt = 1.0 / run->rate_hz;
  s->n_sub = run->n_sub;
  s->dt_int = s->n_sub * s->dt;
  s->duration_s = run->duration_s;
  s->arm_velocity = run->arm_velocity;
  s->n_act = run->n_act;
  for (uint32_t k = 0; k < s->n_act; ++k) s->init_cmd[k] = rths_cfg_arr_get(&run->init_cmd, k);
  s->n_monitor = 0;
  if (c->have_monitor) {
    s->n_monitor = c->monitor.count;
    for (uint32_t i = 0; i < s->n_monitor; ++i)
      s->monitor[i] = (int32_t)rths_cfg_arr_get(&c->monitor.dof, i);
  }
  s->shape_order = c->have_shaping ? c->shaping.order : 1u;
  s->shape_mode = c->have_shaping ? (uint32_t)c->shaping.mode : (uint32_t)RTHS_CTL_SHAPE_INTERP;

  /* model (optional: without it the actuators hold their initial commands); an FE frame
   * instead of the model record: exec_fe_hook.c */
  s->has_fe = c->have_fe_model;
  s->has_model = c->have_model || c->have_fe_model;
  if (s->has_fe) {
    const char *w = NULL, *k = NULL;
    int32_t i = -1;
    st = rths_exec_stage_fe(x, s, c, &w, &k, &i);
    if (st != RTHS_OK) return reject(x, w ? w : "FE model rejected", k, i, st);
  } else if (s->has_model) {
    const char *w = NULL;
    /* decoded once, where the run state keeps them: K_lin, C, samples of the standby
     * model; the mass and the configuration-time matrices in the standby slot's
     * integrator pool (see bind_mats) */
    if (bind_mats(x, s, c) != 0)
      return reject(x, "integrator: NEWMARK_MOD needs 4 n x n configuration-time matrices "
                       "(M, K_init, K_IP, C_IP) in the standby slot's pool at this many DOFs "
                       "(RTHS_INT_POOL_MATS; docs/architecture.md \"Memory\")",
                    "integrator.kind", -1, RTHS_E_CAPACITY);
    st = rths_exec_model_desc(c, &x->scratch.desc, &w);
    if (st != RTHS_OK)
      return reject(x, w ? w : "model records", w && w[0] == 'g' ? "ground_motion.file" : "load[].values", -1, st);
    st = rths_model_prepare(&s->model, &x->scratch.desc, &x->scratch.mats);
    if (st != RTHS_OK) return reject(x, "model rejected by rths_model_prepare", model_key(st), -1, st);
  } else {
    s->model.prepared = 0;
    s->model.n = 0;
  }
  for (uint32_t k = 0; k < s->n_act; ++k) {
    st = configure_act(x, s, k, c);
    if (st != RTHS_OK) return st;
  }
  if (s->has_model && !s->has_fe) {
    st = prepare_integrator(x, s, c);
    if (st != RTHS_OK) return st;
  }
  st = configure_safety(x, s, c);
  if (st != RTHS_OK) return st;
  st = configure_setup(x, s, c);
  if (st != RTHS_OK) return st;
  st = configure_indicator(x, s, c);
  if (st != RTHS_OK) return st;
  rths_exec_stage_cal(s, c); /* exec_io.c: validated by the decoder (gains nonzero) */

  s->crc = rths_crc32(blob + RTHS_BLOB_HEADER, len - RTHS_BLOB_HEADER);
  s->telem_n = rths_exec_telem_rule(s, s->telem_idx, RTHS_TELEM_CHANNELS);
  if (++x->telem_gen == 0u) x->telem_gen = 1u; /* 0: the whole table (no configuration) */
  s->telem_id = x->telem_gen;
  s->valid = 1;
  atomic_store_explicit(&x->standby_ready, 1, memory_order_release);
  return RTHS_OK;
}

const char *rths_exec_stage_why(const rths_exec *x) { return x->stage_why; }

const char *rths_exec_stage_key(const rths_exec *x, int32_t *index) {
  if (index) *index = x->stage_index;
  return x->stage_key;
}
