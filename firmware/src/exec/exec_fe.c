/* exec_fe.c -- the FE frame substructure's integration step, dense or sparse
 * (rths/exec_fe.h, docs/fe.md).  prepare is configuration-time code (static scratch);
 * start / predict / correct are tick code: no heap, no system call. */
#include <math.h>
#include <string.h>

#include "rths/exec_fe.h"
#include "rths/la.h"

/* Cost model of the automatic choice (docs/fe.md "Dense or sparse"): a step of the
 * dense path streams its packed matrices (KR with diagonal M: alpha1, C and Mhat^-1,
 * n x pad(n) each) at DENSE_GBS; the sparse path reads its factor twice and pays
 * per-supernode overhead (rths_la_sp_sym.cost, bytes-equivalent) at SPARSE_GBS; both
 * pay the model's sparse products at CSR_GBS and their vector passes (VEC_*_NS per
 * equation).  Calibrated with tests/bench/bench_fe.c ("Dense vs sparse") on this machine,
 * one core, medians of 2000 steps (measured crossover: 26 DOF dense, 72 DOF sparse). */
#define DENSE_GBS 35.0
#define SPARSE_GBS 20.0
#define CSR_GBS 8.0
#define VEC_DENSE_NS 10.0
#define VEC_SPARSE_NS 25.0

static double s_Md[RTHS_MAX_DOF * RTHS_MAX_DOF], s_Cd[RTHS_MAX_DOF * RTHS_MAX_DOF],
    s_Kd[RTHS_MAX_DOF * RTHS_MAX_DOF], s_Cipd[RTHS_MAX_DOF * RTHS_MAX_DOF];

static void to_dense(const rths_la_csr *A, uint32_t n, double *D) {
  memset(D, 0, sizeof(double) * n * n);
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t p = A->ptr[i]; p < A->ptr[i + 1]; ++p) D[i + (size_t)A->ind[p] * n] = A->val[p];
}

static int use_dense(const rths_exec_fe *x) { return x->rep.solver == RTHS_EXEC_FE_DENSE; }

rths_status rths_exec_fe_prepare(rths_exec_fe *x, rths_fe_model *fe, rths_int_sp *sp,
                                 rths_integrator *dn, const rths_exec_fe_config *cfg,
                                 uint32_t *bad_eq) {
  if (!x || !fe || !sp || !cfg) return RTHS_E_NULL;
  if (!fe->prepared) return RTHS_E_EXEC_NO_CONFIG;
  if (cfg->weighting > RTHS_INT_SP_DISP || cfg->commit > RTHS_EXEC_FE_COMMIT_END ||
      cfg->solver > RTHS_EXEC_FE_SPARSE || cfg->start > RTHS_EXEC_FE_START_ZERO_ACCEL)
    return RTHS_E_RANGE;
  /* the zero-acceleration start is OpenSees' (displacement-weighted) form only: the force
   * weighting would carry the fake Q0 = F0 into its first step */
  if (cfg->start == RTHS_EXEC_FE_START_ZERO_ACCEL && cfg->weighting != RTHS_INT_SP_DISP)
    return RTHS_E_RANGE;
  const rths_int_kind k = cfg->kind;
  if (k != RTHS_INT_CR && k != RTHS_INT_KR_ALPHA && k != RTHS_INT_MKR_ALPHA &&
      k != RTHS_INT_NEWMARK_EXPLICIT)
    return RTHS_E_INT_KIND;
  if (cfg->weighting == RTHS_INT_SP_DISP && k != RTHS_INT_KR_ALPHA && k != RTHS_INT_MKR_ALPHA)
    return RTHS_E_INT_KIND;
  const uint32_t n = fe->n_eq;
  rths_int_config ic;
  rths_int_config_init(&ic, k, cfg->dt);
  ic.rho_inf = cfg->rho_inf;
  ic.gamma = cfg->gamma;
  rths_int_params par;
  rths_status s = rths_int_params_of(&ic, &par);
  if (s != RTHS_OK) return s;
  int all_mass = 1;
  for (uint32_t i = 0; i < n; ++i)
    if (!(fe->m[i] > 0.0)) all_mass = 0;
  const int dense_ok = dn && n <= RTHS_MAX_DOF && all_mass && cfg->weighting == RTHS_INT_SP_FORCE;
  if (cfg->solver == RTHS_EXEC_FE_DENSE && !dense_ok) return RTHS_E_CAPACITY;
  memset(&x->rep, 0, sizeof x->rep);
  const rths_la_csr Kip = rths_fe_K_ip(fe), Cip = rths_fe_C_ip(fe), C = rths_fe_C(fe);
  /* products per step: K_lin (u + b v) + the nonlinear elements' K0 v, 12 B per entry */
  const double csr_b = 12.0 * (double)(fe->K_lin_r.nnz + fe->K_lin_n.nnz + fe->K_nl_r.nnz);
  /* the sparse path: always prepared for the report (it also validates P) */
  uint32_t solver = RTHS_EXEC_FE_SPARSE;
  if (cfg->solver != RTHS_EXEC_FE_DENSE) {
    s = rths_int_sp_prepare(sp, &ic, cfg->weighting, n, fe->m, &C, &Kip, &Cip,
                            RTHS_LA_ORDER_NATURAL);
    if (s == RTHS_E_INT_SINGULAR) {
      if (bad_eq) *bad_eq = sp->bad_col;
      return RTHS_E_FE_SINGULAR;
    }
    if (s != RTHS_OK) return s;
    const rths_la_sp_sym *sym = rths_int_sp_symbolic(sp);
    x->rep.sparse_us = (sym->cost / SPARSE_GBS + csr_b / CSR_GBS + VEC_SPARSE_NS * n) * 1e-3;
    x->rep.factor_nnz = sym->n_val;
  }
  if (dense_ok) {
    const double np = (double)RTHS_INT_PAD(n), nn = (double)n;
    const double mats = (k == RTHS_INT_NEWMARK_EXPLICIT) ? 2.0 : 3.0;
    x->rep.dense_us = (mats * nn * np * 8.0 / DENSE_GBS + csr_b / CSR_GBS + VEC_DENSE_NS * nn) * 1e-3;
    if (cfg->solver == RTHS_EXEC_FE_DENSE ||
        (cfg->solver == RTHS_EXEC_FE_AUTO && x->rep.dense_us < x->rep.sparse_us))
      solver = RTHS_EXEC_FE_DENSE;
  }
  if (solver == RTHS_EXEC_FE_DENSE) {
    to_dense(&C, n, s_Cd);
    to_dense(&Kip, n, s_Kd);
    to_dense(&Cip, n, s_Cipd);
    memset(s_Md, 0, sizeof(double) * n * n);
    for (uint32_t i = 0; i < n; ++i) s_Md[i + (size_t)i * n] = fe->m[i];
    s = rths_int_prepare(dn, &ic, n, s_Md, s_Cd, s_Kd, s_Cipd);
    if (s == RTHS_E_INT_SINGULAR) return RTHS_E_FE_SINGULAR;
    if (s != RTHS_OK) return s;
    x->rep.why = (cfg->solver == RTHS_EXEC_FE_DENSE) ? "dense: requested"
                                                     : "dense: predicted faster than sparse";
  } else {
    x->rep.why = (cfg->solver == RTHS_EXEC_FE_SPARSE) ? "sparse: requested"
                 : (n > RTHS_MAX_DOF)                 ? "sparse: n > RTHS_MAX_DOF"
                 : !all_mass                          ? "sparse: a DOF has no mass"
                 : cfg->weighting != RTHS_INT_SP_FORCE ? "sparse: displacement weighting"
                 : !dn                                 ? "sparse: no dense context"
                                                       : "sparse: predicted faster than dense";
  }
  x->rep.solver = solver;
  x->rep.ordering = RTHS_LA_ORDER_AUTO;
  x->fe = fe;
  x->sp = sp;
  x->dn = dn;
  x->cfg = *cfg;
  x->n = n;
  x->n_act = fe->n_act;
  x->started = 0;
  x->phase = 0;
  return RTHS_OK;
}

rths_status rths_exec_fe_start(rths_exec_fe *x, const double *f0) {
  if (!x || !x->fe) return RTHS_E_NULL;
  const uint32_t n = x->n;
  rths_fe_reset(x->fe);
  for (uint32_t i = 0; i < n; ++i) x->Q[i] = 0.0;
  if (f0) rths_fe_act_force(x->fe, f0, x->Q);
  for (uint32_t k = 0; k < x->n_act; ++k) x->f_prev[k] = f0 ? f0[k] : 0.0;
  rths_fe_load(x->fe, 0.0, x->F);
  if (x->cfg.start == RTHS_EXEC_FE_START_ZERO_ACCEL) /* p0 = F0 - Q0 = 0 */
    for (uint32_t i = 0; i < n; ++i) x->Q[i] = x->F[i];
  rths_status s;
  if (use_dense(x))
    s = rths_int_start(x->dn, NULL, NULL, x->Q, x->F);
  else
    s = rths_int_sp_start(x->sp, NULL, NULL, x->Q, x->F);
  if (s != RTHS_OK) return s;
  x->started = 1;
  x->phase = 0;
  return RTHS_OK;
}

rths_status rths_exec_fe_predict(rths_exec_fe *x, double *d_act) {
  if (!x || !x->fe) return RTHS_E_NULL;
  if (!x->started) return RTHS_E_INT_SEQUENCE;
  const rths_status s =
      use_dense(x) ? rths_int_predict(x->dn, x->u1) : rths_int_sp_predict(x->sp, x->u1);
  if (s != RTHS_OK) return s;
  if (d_act) rths_fe_act_disp(x->fe, x->u1, d_act);
  x->phase = 1;
  return RTHS_OK;
}

rths_status rths_exec_fe_correct(rths_exec_fe *x, const double *f_meas) {
  if (!x || !x->fe) return RTHS_E_NULL;
  if (x->phase != 1) return RTHS_E_INT_SEQUENCE;
  rths_fe_model *fe = x->fe;
  const uint32_t n = x->n;
  const double dt = x->cfg.dt;
  static const double zero[RTHS_MAX_ACT];
  const double *f = f_meas ? f_meas : zero;
  for (uint32_t k = 0; k < x->n_act; ++k)
    if (!isfinite(f[k])) return RTHS_E_NONFINITE;
  rths_status s;
  if (use_dense(x)) {
    rths_integrator *it = x->dn;
    const double *v1 = rths_int_v_next(it);
    if (!v1) { /* explicit Newmark: v~ = v + (1 - gamma) dt a for rate-dependent elements */
      const double *v = rths_int_v(it), *a = rths_int_a(it);
      const double cv = (1.0 - x->cfg.gamma) * dt;
      for (uint32_t i = 0; i < n; ++i) x->vt[i] = v[i] + cv * a[i];
      v1 = x->vt;
    }
    s = rths_fe_internal_force(fe, x->u1, v1, dt, 0, x->Q);
    if (s != RTHS_OK) return s;
    rths_fe_act_force(fe, f, x->Q);
    rths_fe_load(fe, (double)(rths_int_step(it) + 1u) * dt, x->F);
    if ((s = rths_int_correct(it, x->Q, x->F)) != RTHS_OK) return s;
    if ((s = rths_int_commit(it)) != RTHS_OK) return s;
    rths_fe_commit(fe);
  } else {
    rths_int_sp *it = x->sp;
    const double *ue = rths_int_sp_u_eval(it), *ve = rths_int_sp_v_eval(it);
    s = rths_fe_internal_force(fe, ue, ve, dt, 1, x->Q);
    if (s != RTHS_OK) return s;
    const int disp = x->cfg.weighting == RTHS_INT_SP_DISP;
    if (disp) { /* the measured force at u_{i+1}, weighted like the displacement */
      const double c1 = rths_int_sp_w_new(it), af = rths_int_sp_w_old(it);
      double fw[RTHS_MAX_ACT];
      for (uint32_t k = 0; k < x->n_act; ++k) fw[k] = c1 * f[k] + af * x->f_prev[k];
      rths_fe_act_force(fe, fw, x->Q);
    } else {
      rths_fe_act_force(fe, f, x->Q);
    }
    rths_fe_load(fe, rths_int_sp_t_eval(it), x->F);
    if ((s = rths_int_sp_correct_eval(it, x->Q, x->F)) != RTHS_OK) return s;
    if (disp && x->cfg.commit == RTHS_EXEC_FE_COMMIT_END) {
      /* -updateElemDisp: elements committed at (u_{i+1}, v_{i+1}) */
      s = rths_fe_internal_force(fe, x->u1, rths_int_sp_v_next(it), dt, 0, x->Q);
      if (s != RTHS_OK) return s;
    } else if (disp && fe->has_rate) {
      /* OpenSees' update(): the elements see (u_a, v_{i+1}) before the commit */
      s = rths_fe_internal_force(fe, ue, rths_int_sp_v_next(it), dt, 0, x->Q);
      if (s != RTHS_OK) return s;
    }
    if ((s = rths_int_sp_commit(it)) != RTHS_OK) return s;
    rths_fe_commit(fe);
  }
  for (uint32_t k = 0; k < x->n_act; ++k) x->f_prev[k] = f[k];
  x->phase = 0;
  return RTHS_OK;
}

const double *rths_exec_fe_u(const rths_exec_fe *x) {
  if (!x || !x->fe) return NULL;
  return use_dense(x) ? rths_int_u(x->dn) : rths_int_sp_u(x->sp);
}
const double *rths_exec_fe_v(const rths_exec_fe *x) {
  if (!x || !x->fe) return NULL;
  return use_dense(x) ? rths_int_v(x->dn) : rths_int_sp_v(x->sp);
}
const double *rths_exec_fe_a(const rths_exec_fe *x) {
  if (!x || !x->fe) return NULL;
  return use_dense(x) ? rths_int_a(x->dn) : rths_int_sp_a(x->sp);
}
double rths_exec_fe_time(const rths_exec_fe *x) {
  if (!x || !x->fe) return 0.0;
  return use_dense(x) ? rths_int_time(x->dn) : rths_int_sp_time(x->sp);
}
uint64_t rths_exec_fe_step(const rths_exec_fe *x) {
  if (!x || !x->fe) return 0;
  return use_dense(x) ? rths_int_step(x->dn) : rths_int_sp_step(x->sp);
}
double rths_exec_fe_damping_power(const rths_exec_fe *x) {
  if (!x || !x->fe) return 0.0;
  return rths_fe_damping_power(x->fe, rths_exec_fe_v(x));
}
void rths_exec_fe_record(const rths_exec_fe *x, double *out) {
  if (!x || !x->fe || !out) return;
  rths_fe_record(x->fe, rths_exec_fe_u(x), rths_exec_fe_v(x), rths_exec_fe_a(x), out);
}
