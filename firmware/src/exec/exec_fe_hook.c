/* exec_fe_hook.c -- an FE frame as the numerical substructure of the tick (docs/fe.md
 * "In the tick"): the fe_* records into an rths_fe_desc, the model and its integration
 * step prepared into the standby slot, the integration step of the tick and the FE
 * recorders in the telemetry's mon channels.
 *
 * Storage: the FE model and the sparse integrator of each slot are large (tens of MB at
 * the default capacities): they live here, once per process, indexed by the slot (one
 * FE-capable exec context per process: the target's, or a SIL runner's).  The dense path
 * uses the slot's own dense integrator. */
#include <math.h>
#include <string.h>

#include "exec_internal.h"

static struct {
  rths_fe_model model[2];
  rths_int_sp sp[2];
  rths_fe_desc desc;
} s_fe;

/* ---- records -> description ----------------------------------------------------------- */

#define BAD(code_, key_, idx_, msg_) \
  do {                               \
    *why = (msg_);                   \
    *key = (key_);                   \
    *index = (int32_t)(idx_);        \
    return (code_);                  \
  } while (0)

/* The model's field names -> the test file's keys, with "[]" where the index is the
 * position in that TOML array (the host's message then reads fe.elements[3].node_j). The
 * FE model's node index is the row of fe.nodes; fix and mass rows are found by node. */
static const char *toml_key(const char *field, int32_t index) {
  static const char *const map[][2] = {
      {"fe.elements", "fe.elements[]"},
      {"fe.elements.node_i", "fe.elements[].nodes"},
      {"fe.elements.node_j", "fe.elements[].nodes"},
      {"fe.elements (RTHS_FE_MAX_SLOTS)", "fe.elements[] (RTHS_FE_MAX_SLOTS)"},
      {"fe.nodes.coords", "fe.nodes[]"},
      {"fe.nodes.fix", "fe.fix (node fe.nodes[])"},
      {"fe.nodes.mass", "fe.mass (node fe.nodes[])"},
      {"fe.materials", "fe.materials[]"},
      {"fe.time_series", "fe.time_series[]"},
      {"fe.excitation.direction", "fe.excitation[].direction"},
      {"fe.excitation.series", "fe.excitation[].series"},
      {"fe.excitation.factor", "fe.excitation[].factor"},
      {"fe.patterns.series", "fe.patterns[].series"},
      {"fe.patterns.loads", "fe.patterns[].loads"},
      {"fe.recorders.element", "fe.recorders[].element"},
      {"fe.recorders.node", "fe.recorders[].node"},
      {"fe.actuators.dofs", "fe.actuators[].dofs"},
      {"fe.actuators", "fe.actuators[]"},
      {"fe.actuators.node", "fe.actuators[].dofs"},
      {"fe.actuators.dof", "fe.actuators[].dofs"},
      {"fe.actuators.weights", "fe.actuators[].dofs"},
      {"fe.actuators.k_est", "actuator[].k_est"},
      {"fe.actuators.c_est", "actuator[].c_est"},
      {"fe.actuators.force_scale", "actuator[].force_scale"},
  };
  if (!field) return "fe";
  if (index < 0) return field;
  for (size_t k = 0; k < sizeof map / sizeof map[0]; ++k)
    if (strcmp(field, map[k][0]) == 0) return map[k][1];
  return field;
}

static rths_status fe_desc_from_cfg(const rths_cfg *c, rths_fe_desc *d, const char **why,
                                    const char **key, int32_t *index) {
  rths_fe_desc_init(d);
  const rths_cfg_fe_model *fm = &c->fe_model;
  if (c->n_fe_node != fm->n_nodes)
    BAD(RTHS_E_FE_NODE, "fe.nodes", c->n_fe_node, "FE_MODEL.n_nodes differs from the FE_NODE records");
  d->n_nodes = c->n_fe_node;
  for (uint32_t i = 0; i < c->n_fe_node; ++i) {
    rths_cfg_fe_node N;
    if (rths_cfg_get_fe_node(c, i, &N) != RTHS_OK) return RTHS_E_LINK_DECODE;
    d->xy[2 * i] = N.x;
    d->xy[2 * i + 1] = N.y;
    d->fix[i] = (uint8_t)N.fix;
    d->mass[3 * i] = N.mx;
    d->mass[3 * i + 1] = N.my;
    d->mass[3 * i + 2] = N.mr;
  }
  d->n_mpc = c->n_fe_mpc;
  for (uint32_t i = 0; i < c->n_fe_mpc; ++i) {
    rths_cfg_fe_mpc P;
    if (rths_cfg_get_fe_mpc(c, i, &P) != RTHS_OK) return RTHS_E_LINK_DECODE;
    d->mpc[i].kind = (uint32_t)P.kind;
    d->mpc[i].retained = P.retained;
    d->mpc[i].constrained = P.constrained;
    d->mpc[i].dofs = P.dofs;
  }
  d->n_mats = c->n_fe_material;
  for (uint32_t i = 0; i < c->n_fe_material; ++i) {
    rths_cfg_fe_material Mt;
    if (rths_cfg_get_fe_material(c, i, &Mt) != RTHS_OK) return RTHS_E_LINK_DECODE;
    rths_mat_desc *m = &d->mats[i];
    memset(m, 0, sizeof *m);
    m->type = (uint32_t)Mt.type;
    for (uint32_t k = 0; k < Mt.n && k < RTHS_MAT_MAX_PARAMS; ++k) m->p[k] = rths_cfg_arr_get(&Mt.p, k);
    rths_mat_defaults(m, Mt.n);
  }
  d->n_secs = c->n_fe_section;
  for (uint32_t i = 0; i < c->n_fe_section; ++i) {
    rths_cfg_fe_section S;
    if (rths_cfg_get_fe_section(c, i, &S) != RTHS_OK) return RTHS_E_LINK_DECODE;
    d->secs[i].first_part = S.first_part;
    d->secs[i].n_parts = S.n_parts;
    d->secs[i].flags = S.no_centroid ? RTHS_SEC_NO_CENTROID : 0u;
  }
  d->n_parts = c->n_fe_part;
  for (uint32_t i = 0; i < c->n_fe_part; ++i) {
    rths_cfg_fe_part P;
    if (rths_cfg_get_fe_part(c, i, &P) != RTHS_OK) return RTHS_E_LINK_DECODE;
    rths_fe_sec_part *p = &d->parts[i];
    p->kind = (uint32_t)P.kind;
    p->mat = P.material;
    p->n1 = P.n1;
    p->n2 = P.n2;
    p->area = P.area;
    for (int k = 0; k < 8; ++k) p->v[k] = P.v[k];
  }
  d->n_elems = c->n_fe_element;
  for (uint32_t i = 0; i < c->n_fe_element; ++i) {
    rths_cfg_fe_element E;
    if (rths_cfg_get_fe_element(c, i, &E) != RTHS_OK) return RTHS_E_LINK_DECODE;
    rths_fe_elem_rec *e = &d->elems[i];
    memset(e, 0, sizeof *e);
    e->node_i = E.node_i;
    e->node_j = E.node_j;
    e->d.type = (uint32_t)E.type;
    e->d.transf = (uint32_t)E.transf;
    e->d.integ = (uint32_t)E.integ;
    e->d.n_ip = E.n_ip;
    e->d.sec = E.section;
    e->d.n_dir = E.n_dir;
    for (int k = 0; k < 3; ++k) {
      e->d.dir[k] = (uint32_t)E.dir[k];
      e->d.mat[k] = (uint32_t)E.mat[k];
    }
    e->d.flags = E.flags;
    e->d.max_iter = E.max_iter;
    e->d.A = E.A;
    e->d.E = E.E;
    e->d.I = E.I;
    for (int k = 0; k < 4; ++k) e->d.orient[k] = E.orient[k];
    e->d.shear_dist = E.shear_dist;
    e->d.tol = E.tol;
  }
  d->alpha_m = fm->alpha_m;
  d->beta_k_init = fm->beta_k_init;
  d->order = (uint32_t)fm->ordering;
  d->n_series = c->n_fe_series;
  for (uint32_t i = 0; i < c->n_fe_series; ++i) {
    rths_cfg_fe_series S;
    if (rths_cfg_get_fe_series(c, i, &S) != RTHS_OK) return RTHS_E_LINK_DECODE;
    rths_fe_series *s = &d->series[i];
    memset(s, 0, sizeof *s);
    s->kind = (uint32_t)S.kind;
    s->factor = S.factor;
    s->t_start = S.t_start;
    s->dt = S.dt;
    s->period = S.period;
    s->t_end = S.t_end;
    s->shift = S.shift;
    if (S.count > RTHS_FE_MAX_SAMPLES - d->n_samples)
      BAD(RTHS_E_CAPACITY, "fe.time_series[].values", i, "time series values: more than RTHS_FE_MAX_SAMPLES together");
    s->offset = d->n_samples;
    s->count = S.count;
    for (uint32_t k = 0; k < S.count; ++k) d->samples[d->n_samples + k] = rths_cfg_arr_get(&S.values, k);
    d->n_samples += S.count;
  }
  d->n_excite = c->n_fe_excite;
  for (uint32_t i = 0; i < c->n_fe_excite; ++i) {
    rths_cfg_fe_excite X;
    if (rths_cfg_get_fe_excite(c, i, &X) != RTHS_OK) return RTHS_E_LINK_DECODE;
    d->excite[i].dir = X.dir;
    d->excite[i].series = X.series;
    d->excite[i].factor = X.factor;
  }
  uint32_t first = 0;
  d->n_patterns = c->n_fe_pattern;
  for (uint32_t i = 0; i < c->n_fe_pattern; ++i) {
    rths_cfg_fe_pattern P;
    if (rths_cfg_get_fe_pattern(c, i, &P) != RTHS_OK) return RTHS_E_LINK_DECODE;
    d->patterns[i].series = P.series;
    d->patterns[i].first_load = first;
    d->patterns[i].n_loads = P.n_loads;
    first += P.n_loads;
  }
  if (first != c->n_fe_load)
    BAD(RTHS_E_FE_LOAD, "fe.patterns[].loads", -1, "the patterns' load counts differ from the FE_LOAD records");
  d->n_loads = c->n_fe_load;
  for (uint32_t i = 0; i < c->n_fe_load; ++i) {
    rths_cfg_fe_load L;
    if (rths_cfg_get_fe_load(c, i, &L) != RTHS_OK) return RTHS_E_LINK_DECODE;
    d->loads[i].node = L.node;
    d->loads[i].f[0] = L.fx;
    d->loads[i].f[1] = L.fy;
    d->loads[i].f[2] = L.mz;
  }
  d->n_rec = c->n_fe_recorder;
  for (uint32_t i = 0; i < c->n_fe_recorder; ++i) {
    rths_cfg_fe_recorder R;
    if (rths_cfg_get_fe_recorder(c, i, &R) != RTHS_OK) return RTHS_E_LINK_DECODE;
    d->rec[i].kind = (uint32_t)R.kind;
    d->rec[i].index = R.index;
    d->rec[i].comp = R.comp;
    d->rec[i].ip = R.ip;
  }
  d->n_act = c->run.n_act;
  for (uint32_t k = 0; k < c->run.n_act; ++k) {
    if (!c->have_fe_act[k])
      BAD(RTHS_E_FE_ACTUATOR, "fe.actuators", k, "every actuator needs an [[fe.actuators]] entry");
    const rths_cfg_fe_act *A = &c->fe_act[k];
    rths_fe_act *a = &d->act[k];
    a->n_terms = A->n_terms;
    for (uint32_t t = 0; t < A->n_terms && t < RTHS_FE_MAX_ACT_TERMS; ++t) {
      a->node[t] = (uint32_t)rths_cfg_arr_get(&A->node, t);
      a->comp[t] = (uint32_t)rths_cfg_arr_get(&A->comp, t);
      a->w[t] = rths_cfg_arr_get(&A->w, t);
    }
    a->k_est = A->k_est;
    a->c_est = A->c_est;
    a->force_scale = A->force_scale;
  }
  return RTHS_OK;
}

/* ---- staging ---------------------------------------------------------------------------- */

rths_status rths_exec_stage_fe(rths_exec *x, rths_exec_slot *s, const rths_cfg *c,
                               const char **why, const char **key, int32_t *index) {
  *why = NULL;
  *key = "fe";
  *index = -1;
  const uint32_t sb = (uint32_t)(s - x->slot);
  if (c->have_model)
    BAD(RTHS_E_EXEC_CONFIG, "fe", -1, "a test has either [structure] (MODEL) or [fe] (FE_MODEL), not both");
  for (uint32_t k = 0; k < c->run.n_act; ++k) {
    if (c->have_iff[k])
      BAD(RTHS_E_CTL_PARAM, "actuator[].iff", k, "[actuator.iff] is not available with an FE model");
    if (c->have_comp[k] && c->comp[k].kind == RTHS_CFG_COMPENSATOR_STATES)
      BAD(RTHS_E_CTL_PARAM, "actuator[].compensator.kind", k,
          "compensator kind states is not available with an FE model (use ff, mff or ats)");
  }
  rths_status st = fe_desc_from_cfg(c, &s_fe.desc, why, key, index);
  if (st != RTHS_OK) return st;
  rths_fe_error err;
  st = rths_fe_prepare(&s_fe.model[sb], &s_fe.desc, &err);
  if (st != RTHS_OK) {
    *why = err.why ? err.why : rths_status_str(st);
    *key = toml_key(err.field, err.index);
    *index = err.index;
    return st;
  }
  rths_exec_fe_config fc;
  memset(&fc, 0, sizeof fc);
  fc.kind = (rths_int_kind)c->integrator.kind;
  fc.dt = s->dt_int;
  fc.rho_inf = c->integrator.rho_inf;
  fc.gamma = c->integrator.gamma;
  const int kr = fc.kind == RTHS_INT_KR_ALPHA || fc.kind == RTHS_INT_MKR_ALPHA;
  fc.weighting = kr ? (uint32_t)c->fe_model.weighting : (uint32_t)RTHS_INT_SP_FORCE;
  fc.commit = (uint32_t)c->fe_model.commit;
  fc.solver = (uint32_t)c->fe_model.solver;
  fc.start = (uint32_t)c->fe_model.start;
  uint32_t bad = UINT32_MAX;
  st = rths_exec_fe_prepare(&s->fe_step, &s_fe.model[sb], &s_fe.sp[sb], &s->integ, &fc, &bad);
  if (st != RTHS_OK) {
    *why = st == RTHS_E_FE_SINGULAR
               ? "the FE model's integration matrix is singular: a mechanism, or a DOF with neither mass nor stiffness"
           : st == RTHS_E_INT_KIND ? "integrator kind not available with an FE model (cr, kr-alpha, mkr-alpha, newmark-explicit; displacement weighting: kr-alpha, mkr-alpha)"
           : st == RTHS_E_RANGE ? "fe.solver: start = \"zero_accel\" needs weighting = \"displacement\""
                                : "the FE model's integrator rejected its parameters";
    *key = st == RTHS_E_RANGE ? "fe.solver.start" : st == RTHS_E_FE_SINGULAR ? "fe.nodes" : "integrator";
    *index = (int32_t)bad;
    return st;
  }
  return RTHS_OK;
}

/* ---- the integration step of the tick ------------------------------------------------- */

/* measured forces in model units: the FE actuator's force_scale is applied by the model */
static void measured(const rths_exec_slot *s, const rths_hal_in *in, double *f) {
  for (uint32_t k = 0; k < s->n_act; ++k) f[k] = s->act[k].use_force ? in->force[k] : 0.0;
}

/* the actuator targets to the compensators and shapers (exec_tick.c predict_and_push,
 * without the states compensator, which an FE configuration refuses) */
static void push_targets(rths_exec_slot *s, const double *d_act) {
  for (uint32_t k = 0; k < s->n_act; ++k) {
    rths_exec_act *a = &s->act[k];
    double xk = d_act[k];
    if (a->comp_site == RTHS_EXEC_COMP_AT_STEP && (a->comp_kind == 1 || a->comp_kind == 2))
      xk = rths_ctl_comp_update(&a->comp, xk, 0.0, 0.0);
    if (s->n_sub > 1) {
      (void)rths_ctl_shape_push(&a->shape, xk);
      if (a->raw_shaping) (void)rths_ctl_shape_push(&a->shape_raw, d_act[k]);
    } else {
      a->desired = d_act[k];
      const double v_new = (xk - a->last_push) / s->dt;
      a->target_a = (v_new - a->target_v) / s->dt;
      a->target_v = v_new;
      a->target = xk;
    }
    a->last_push = xk;
  }
}

rths_status rths_exec_fe_tick_step(rths_exec *x, rths_exec_slot *s, const rths_hal_in *in) {
  double f[RTHS_MAX_ACT], d[RTHS_MAX_ACT];
  measured(s, in, f);
  rths_status st;
  if (!x->started) {
    st = rths_exec_fe_start(&s->fe_step, f);
    if (st != RTHS_OK) return st;
    for (uint32_t k = 0; k < s->n_act; ++k) {
      if (s->n_sub == 1) continue;
      (void)rths_ctl_shape_push(&s->act[k].shape, s->init_cmd[k]);
      if (s->act[k].raw_shaping) (void)rths_ctl_shape_push(&s->act[k].shape_raw, s->init_cmd[k]);
    }
    x->started = 1;
  } else {
    st = rths_exec_fe_correct(&s->fe_step, f);
    if (st != RTHS_OK) return st;
    /* the stability indicator's E_diss: v^T C v at the committed state, as the dense path */
    if (s->has_ind) s->p_diss = rths_exec_fe_damping_power(&s->fe_step);
  }
  st = rths_exec_fe_predict(&s->fe_step, d);
  if (st != RTHS_OK) return st;
  push_targets(s, d);
  return RTHS_OK;
}

/* ---- telemetry ----------------------------------------------------------------------------- */

void rths_exec_fe_telem(const rths_exec *x, const rths_exec_slot *s, double *ch) {
  if (!x->started || !s->fe_step.fe) return;
  const rths_fe_model *m = s->fe_step.fe;
  double rec[RTHS_FE_MAX_RECORDERS];
  rths_exec_fe_record(&s->fe_step, rec);
  for (uint32_t i = 0; i < m->n_rec && i < RTHS_MAX_MONITOR; ++i) ch[RTHS_TC_MON0 + i] = rec[i];
  if (m->n_excite > 0)
    ch[RTHS_TC_AG] = m->excite[0].factor *
                     rths_fe_series_value(m, m->excite[0].series, rths_exec_fe_time(&s->fe_step));
}
