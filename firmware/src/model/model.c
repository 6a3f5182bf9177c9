/* model.c -- numerical substructure: preparation (validate everything, then write) and
 * the per-step restoring force, tangent, actuator map and loads.  See rths/model.h and
 * docs/model.md.  prepare is configuration-time (static scratch, la.h eigen solver);
 * every other function is allocation-free, I/O-free and bounded. */
#include <math.h>
#include <stddef.h>
#include <string.h>
#include "rths/la.h"
#include "rths/model.h"
#include "rths/units.h"

/* configuration-time scratch (prepare is not reentrant, like la.h); the matrices are
 * built in the caller's rths_model_mats (views), the description's large arrays are
 * bound storage (rths_model_desc_bind) */
static double s_w2[RTHS_MAX_DOF];

void rths_model_desc_bind(rths_model_desc *d, double *M, double *K_lin, double *C,
                          double *samples) {
  if (!d) return;
  d->M = M;
  d->K_lin = K_lin;
  d->C = C;
  d->samples = samples;
}

void rths_model_desc_bind_store(rths_model_desc *d, rths_model_desc_store *st) {
  if (!d || !st) return;
  rths_model_desc_bind(d, st->M, st->K_lin, st->C, st->samples);
}

rths_model_mats rths_model_mats_of(rths_model_mats_store *st) {
  rths_model_mats m = {NULL, NULL, NULL, NULL};
  if (st) {
    m.C = st->C;
    m.K_init = st->K_init;
    m.K_IP = st->K_IP;
    m.C_IP = st->C_IP;
  }
  return m;
}

void rths_model_desc_init(rths_model_desc *d) {
  if (!d) return;
  double *Ms = d->M, *K = d->K_lin, *C = d->C, *S = d->samples;
  memset(d, 0, sizeof(*d));
  rths_model_desc_bind(d, Ms, K, C, S);
  const size_t cap = (size_t)RTHS_MAX_DOF * RTHS_MAX_DOF;
  if (Ms) memset(Ms, 0, sizeof(double) * cap);
  if (K) memset(K, 0, sizeof(double) * cap);
  if (C) memset(C, 0, sizeof(double) * cap);
  if (S) memset(S, 0, sizeof(double) * RTHS_MAX_LOAD_SAMPLES);
  d->ag_scale = 1.0;
  for (uint32_t k = 0; k < RTHS_MAX_ACT; ++k) {
    d->act[k].dof_i = -1;
    d->act[k].force_scale = 1.0;
  }
  for (uint32_t k = 0; k < RTHS_MAX_ELEM; ++k) d->elem[k].dof_i = -1;
}

void rths_model_desc_init_n(rths_model_desc *d, uint32_t n) {
  if (!d) return;
  if (n == 0 || n > RTHS_MAX_DOF) {
    rths_model_desc_init(d);
    return;
  }
  d->n = 0; /* the header before the bound arrays */
  const size_t nn = (size_t)n * n;
  if (d->M) memset(d->M, 0, sizeof(double) * nn);
  if (d->K_lin) memset(d->K_lin, 0, sizeof(double) * nn);
  if (d->C) memset(d->C, 0, sizeof(double) * nn);
  memset(d->iota, 0, sizeof(double) * n);
  d->damping = 0;
  d->zeta = 0.0;
  d->mode_a = d->mode_b = 0;
  d->ag_offset = d->ag_count = 0;
  d->ag_dt = 0.0;
  d->ag_scale = 1.0;
  d->n_loads = d->n_samples = d->n_elem = d->n_act = 0;
  for (uint32_t k = 0; k < RTHS_MAX_ACT; ++k) {
    memset(&d->act[k], 0, sizeof d->act[k]);
    d->act[k].dof_i = -1;
    d->act[k].force_scale = 1.0;
  }
}

void rths_model_desc_set_diag_mass(rths_model_desc *d, uint32_t n, const double *mass) {
  if (!d || !d->M || !mass || n > RTHS_MAX_DOF) return;
  memset(d->M, 0, sizeof(double) * (size_t)n * n);
  for (uint32_t i = 0; i < n; ++i) d->M[i + (size_t)i * n] = mass[i];
}

/* ---- validation helpers ------------------------------------------------------------ */
static int finite_n(const double *x, size_t n) {
  for (size_t i = 0; i < n; ++i)
    if (!isfinite(x[i])) return 0;
  return 1;
}

static double max_abs(const double *A, size_t nn) {
  double mx = 0.0;
  for (size_t i = 0; i < nn; ++i)
    if (fabs(A[i]) > mx) mx = fabs(A[i]);
  return mx;
}

/* |a_ij - a_ji| <= 1e-10 max|A| (the tolerance of rths_la_check_spd) */
static int symmetric(uint32_t n, const double *A) {
  const double tol = 1e-10 * max_abs(A, (size_t)n * n);
  for (uint32_t j = 0; j < n; ++j)
    for (uint32_t i = j + 1; i < n; ++i)
      if (fabs(A[i + (size_t)j * n] - A[j + (size_t)i * n]) > tol) return 0;
  return 1;
}

static int dof_pair_ok(int32_t i, int32_t j, uint32_t n) {
  if (j < 0 || (uint32_t)j >= n) return 0;
  if (i < -1 || (i >= 0 && (uint32_t)i >= n)) return 0;
  return i != j;
}

/* val * w w^T with w = e_j - e_i (i = -1: ground) */
static void add_ww(double *A, uint32_t n, int32_t i, int32_t j, double val) {
  const size_t J = (size_t)j;
  A[J + J * n] += val;
  if (i >= 0) {
    const size_t I = (size_t)i;
    A[I + I * n] += val;
    A[I + J * n] -= val;
    A[J + I * n] -= val;
  }
}

static int range_in_pool(uint32_t offset, uint32_t count, uint32_t n_samples) {
  return (uint64_t)offset + (uint64_t)count <= (uint64_t)n_samples;
}

static rths_status check_finite(const rths_model_desc *d) {
  const uint32_t n = d->n;
  const size_t nn = (size_t)n * n;
  if (!finite_n(d->M, nn) || !finite_n(d->K_lin, nn) || !finite_n(d->iota, n))
    return RTHS_E_NONFINITE;
  if (d->damping == RTHS_DAMP_GIVEN && !finite_n(d->C, nn)) return RTHS_E_NONFINITE;
  if (d->damping == RTHS_DAMP_RAYLEIGH && !isfinite(d->zeta)) return RTHS_E_NONFINITE;
  if (!finite_n(d->samples, d->n_samples)) return RTHS_E_NONFINITE;
  if (!isfinite(d->ag_dt) || !isfinite(d->ag_scale)) return RTHS_E_NONFINITE;
  for (uint32_t l = 0; l < d->n_loads; ++l) {
    const rths_load_pattern *L = &d->loads[l];
    if (!isfinite(L->amplitude) || !isfinite(L->t0) || !isfinite(L->period) ||
        !isfinite(L->n_cycles) || !isfinite(L->dt) || !finite_n(L->dist, n))
      return RTHS_E_NONFINITE;
  }
  for (uint32_t k = 0; k < d->n_act; ++k) {
    const rths_exp_dof *a = &d->act[k];
    if (!isfinite(a->k_est) || !isfinite(a->c_est) || !isfinite(a->force_scale))
      return RTHS_E_NONFINITE;
  }
  return RTHS_OK;
}

static rths_status check_load(const rths_load_pattern *L, uint32_t n_samples) {
  if (L->t0 < 0.0) return RTHS_E_MODEL_LOAD;
  switch (L->kind) {
    case RTHS_LOAD_RAMP:
      return (L->period > 0.0) ? RTHS_OK : RTHS_E_MODEL_LOAD;
    case RTHS_LOAD_SINE_TRAIN:
      return (L->period > 0.0 && L->n_cycles > 0.0) ? RTHS_OK : RTHS_E_MODEL_LOAD;
    case RTHS_LOAD_TABLE:
      if (!(L->dt > 0.0) || L->count < 2) return RTHS_E_MODEL_LOAD;
      return range_in_pool(L->offset, L->count, n_samples) ? RTHS_OK : RTHS_E_MODEL_LOAD;
    default:
      return RTHS_E_MODEL_LOAD;
  }
}

static rths_status validate(const rths_model_desc *d) {
  const uint32_t n = d->n;
  if (n == 0) return RTHS_E_SIZE;
  if (n > RTHS_MAX_DOF || d->n_elem > RTHS_MAX_ELEM || d->n_act > RTHS_MAX_ACT ||
      d->n_loads > RTHS_MAX_LOADS || d->n_samples > RTHS_MAX_LOAD_SAMPLES)
    return RTHS_E_CAPACITY;
  rths_status s = check_finite(d);
  if (s != RTHS_OK) return s;
  /* mass: SPD (Cholesky) */
  if (rths_la_check_spd(n, d->M) != RTHS_OK) return RTHS_E_MODEL_MASS;
  /* linear stiffness: symmetric, no negative diagonal entry */
  if (!symmetric(n, d->K_lin)) return RTHS_E_MODEL_STIFFNESS;
  for (uint32_t i = 0; i < n; ++i)
    if (d->K_lin[i + (size_t)i * n] < 0.0) return RTHS_E_MODEL_STIFFNESS;
  /* damping */
  switch (d->damping) {
    case RTHS_DAMP_NONE: break;
    case RTHS_DAMP_RAYLEIGH:
      if (!(d->zeta >= 0.0)) return RTHS_E_MODEL_DAMPING;
      if (d->mode_a < 1 || d->mode_a > n || d->mode_b < 1 || d->mode_b > n ||
          d->mode_a == d->mode_b)
        return RTHS_E_MODEL_DAMPING;
      break;
    case RTHS_DAMP_GIVEN:
      if (!symmetric(n, d->C)) return RTHS_E_MODEL_DAMPING;
      break;
    default:
      return RTHS_E_MODEL_DAMPING;
  }
  /* elements */
  for (uint32_t k = 0; k < d->n_elem; ++k) {
    s = rths_elem_validate(&d->elem[k], n);
    if (s != RTHS_OK) return s;
  }
  /* experimental DOFs */
  for (uint32_t k = 0; k < d->n_act; ++k) {
    const rths_exp_dof *a = &d->act[k];
    if (!dof_pair_ok(a->dof_i, a->dof_j, n)) return RTHS_E_MODEL_EXP_DOF;
    if (a->k_est < 0.0 || a->c_est < 0.0 || a->force_scale == 0.0) return RTHS_E_RANGE;
  }
  /* loads */
  if (d->ag_count > 0) {
    if (!(d->ag_dt > 0.0) || d->ag_count < 2 ||
        !range_in_pool(d->ag_offset, d->ag_count, d->n_samples))
      return RTHS_E_MODEL_LOAD;
  }
  for (uint32_t l = 0; l < d->n_loads; ++l) {
    s = check_load(&d->loads[l], d->n_samples);
    if (s != RTHS_OK) return s;
  }
  return RTHS_OK;
}

rths_status rths_model_prepare(rths_model *m, const rths_model_desc *d, rths_model_mats *mx) {
  if (!m || !d || !mx) return RTHS_E_NULL;
  if (!d->M || !d->K_lin || !d->C || !d->samples || !mx->C || !mx->K_IP || !mx->C_IP)
    return RTHS_E_NULL;
  rths_status s = validate(d);
  if (s != RTHS_OK) return s;
  const uint32_t n = d->n;
  const size_t nn = (size_t)n * n;
  /* K_init not kept (mx->K_init NULL): built in K_IP's storage, the same K_IP after */
  double *s_Kinit = mx->K_init ? mx->K_init : mx->K_IP, *s_KIP = mx->K_IP, *s_C = mx->C,
         *s_CIP = mx->C_IP;

  /* K_init = K_lin + element initial tangents; K_IP = K_init + sum k_est w w^T */
  memcpy(s_Kinit, d->K_lin, sizeof(double) * nn);
  for (uint32_t k = 0; k < d->n_elem; ++k)
    add_ww(s_Kinit, n, d->elem[k].dof_i, d->elem[k].dof_j,
           rths_elem_initial_stiffness(&d->elem[k]));
  const int kinit_finite = finite_n(s_Kinit, nn);
  if (s_KIP != s_Kinit) memcpy(s_KIP, s_Kinit, sizeof(double) * nn);
  for (uint32_t k = 0; k < d->n_act; ++k)
    add_ww(s_KIP, n, d->act[k].dof_i, d->act[k].dof_j, d->act[k].k_est);

  /* finite inputs can still overflow (k_est or element stiffness near DBL_MAX) */
  if (!kinit_finite || !finite_n(s_KIP, nn)) return RTHS_E_NONFINITE;

  /* modes of (K_IP, M) */
  s = rths_la_gen_eig(n, s_KIP, d->M, s_w2, 0);
  if (s != RTHS_OK) return s;
  /* omega^2 = Inf: a (subnormal) mass far too small for the stiffness */
  if (!finite_n(s_w2, n)) return RTHS_E_MODEL_MASS;

  /* damping */
  double a0 = 0.0, a1 = 0.0;
  if (d->damping != RTHS_DAMP_GIVEN) memset(s_C, 0, sizeof(double) * nn);
  if (d->damping == RTHS_DAMP_RAYLEIGH) {
    const double w2a = s_w2[d->mode_a - 1], w2b = s_w2[d->mode_b - 1];
    if (!(w2a > 0.0) || !(w2b > 0.0)) return RTHS_E_MODEL_DAMPING;
    const double wa = sqrt(w2a), wb = sqrt(w2b);
    if (wa == wb) return RTHS_E_MODEL_DAMPING; /* repeated frequency: a0, a1 not unique */
    a0 = 2.0 * wa * wb * d->zeta / (wa + wb); /* seed 001 eq. 4 */
    a1 = 2.0 * d->zeta / (wa + wb);
    for (size_t i = 0; i < nn; ++i) s_C[i] = a0 * d->M[i] + a1 * s_KIP[i];
  } else if (d->damping == RTHS_DAMP_GIVEN && s_C != d->C) {
    memcpy(s_C, d->C, sizeof(double) * nn);
  }
  memcpy(s_CIP, s_C, sizeof(double) * nn);
  for (uint32_t k = 0; k < d->n_elem; ++k)
    add_ww(s_CIP, n, d->elem[k].dof_i, d->elem[k].dof_j, rths_elem_initial_damping(&d->elem[k]));
  for (uint32_t k = 0; k < d->n_act; ++k)
    add_ww(s_CIP, n, d->act[k].dof_i, d->act[k].dof_j, d->act[k].c_est);

  if (!finite_n(s_C, nn) || !finite_n(s_CIP, nn) || !isfinite(a0) || !isfinite(a1))
    return RTHS_E_NONFINITE;

  /* everything valid: write the model.  Only the parts a model of this size uses are
   * written (a prepare costs O(n^2 + samples + elements), not the capacity); the rest
   * of *m is never read. */
  m->prepared = 0;
  m->n = n;
  if (m->K_lin != d->K_lin) memcpy(m->K_lin, d->K_lin, sizeof(double) * nn);
  if (m->C != s_C) memcpy(m->C, s_C, sizeof(double) * nn);
  m->M_diag = 1;
  m->K_lin_zero = 1;
  for (uint32_t j = 0; j < n; ++j)
    for (uint32_t i = 0; i < n; ++i) {
      if (i != j && d->M[i + (size_t)j * n] != 0.0) m->M_diag = 0;
      if (d->K_lin[i + (size_t)j * n] != 0.0) m->K_lin_zero = 0;
    }
  m->damping = d->damping;
  m->zeta = (d->damping == RTHS_DAMP_RAYLEIGH) ? d->zeta : 0.0;
  m->a0 = a0;
  m->a1 = a1;
  for (uint32_t i = 0; i < n; ++i) m->omega[i] = s_w2[i] > 0.0 ? sqrt(s_w2[i]) : 0.0;
  rths_la_gemv(n, n, 1.0, d->M, n, d->iota, 0.0, m->Miota);
  m->ag_offset = d->ag_offset;
  m->ag_count = d->ag_count;
  m->ag_dt = d->ag_dt;
  m->ag_scale = d->ag_scale;
  m->n_loads = d->n_loads;
  for (uint32_t l = 0; l < d->n_loads; ++l) m->loads[l] = d->loads[l];
  m->n_samples = d->n_samples;
  if (m->samples != d->samples) memcpy(m->samples, d->samples, sizeof(double) * d->n_samples);
  m->n_elem = d->n_elem;
  for (uint32_t k = 0; k < d->n_elem; ++k) {
    m->elem[k] = d->elem[k];
    s = rths_elem_init(&m->elem[k], &m->committed[k]); /* cannot fail: validated */
    if (s != RTHS_OK) {
      m->n = 0;
      return s;
    }
    m->trial[k] = m->committed[k];
  }
  m->n_act = d->n_act;
  for (uint32_t k = 0; k < d->n_act; ++k) m->act[k] = d->act[k];
  m->prepared = 1;
  return RTHS_OK;
}

/* ---- per step ---------------------------------------------------------------------- */
rths_status rths_model_restoring(rths_model *m, const double *u, const double *v, double dt,
                                 double *R) {
  if (!m || !u || !v || !R) return RTHS_E_NULL;
  if (!m->prepared) return RTHS_E_EXEC_NO_CONFIG;
  const uint32_t n = m->n;
  if (!rths_la_all_finite(n, u) || !rths_la_all_finite(n, v) || !isfinite(dt) || dt < 0.0)
    return RTHS_E_NONFINITE;
  if (m->K_lin_zero) {
    for (uint32_t i = 0; i < n; ++i) R[i] = 0.0;
  } else {
    rths_la_gemv(n, n, 1.0, m->K_lin, n, u, 0.0, R);
  }
  for (uint32_t k = 0; k < m->n_elem; ++k) {
    const rths_elem_desc *e = &m->elem[k];
    const int32_t i = e->dof_i, j = e->dof_j;
    const double d = u[j] - (i >= 0 ? u[i] : 0.0);
    const double dv = v[j] - (i >= 0 ? v[i] : 0.0);
    double f, kt;
    rths_status s = rths_elem_trial(e, &m->committed[k], &m->trial[k], d, dv, dt, &f, &kt);
    if (s != RTHS_OK) {
      for (uint32_t q = 0; q <= k; ++q) m->trial[q] = m->committed[q];
      return s;
    }
    R[j] += f;
    if (i >= 0) R[i] -= f;
  }
  return RTHS_OK;
}

void rths_model_commit(rths_model *m) {
  if (!m) return;
  for (uint32_t k = 0; k < m->n_elem; ++k) m->committed[k] = m->trial[k];
}

void rths_model_reset(rths_model *m) {
  if (!m || !m->prepared) return;
  for (uint32_t k = 0; k < m->n_elem; ++k) {
    if (rths_elem_init(&m->elem[k], &m->committed[k]) != RTHS_OK) continue; /* validated */
    m->trial[k] = m->committed[k];
  }
}

void rths_model_tangent(const rths_model *m, double *K_T) {
  if (!m || !K_T) return;
  const uint32_t n = m->n;
  memcpy(K_T, m->K_lin, sizeof(double) * (size_t)n * n);
  for (uint32_t k = 0; k < m->n_elem; ++k)
    add_ww(K_T, n, m->elem[k].dof_i, m->elem[k].dof_j, m->trial[k].k);
}

void rths_model_exp_disp(const rths_model *m, const double *u, double *d_act) {
  if (!m || !u || !d_act) return;
  for (uint32_t k = 0; k < m->n_act; ++k) {
    const int32_t i = m->act[k].dof_i, j = m->act[k].dof_j;
    d_act[k] = u[j] - (i >= 0 ? u[i] : 0.0);
  }
}

void rths_model_exp_force(const rths_model *m, const double *f_meas, double *R) {
  if (!m || !f_meas || !R) return;
  for (uint32_t k = 0; k < m->n_act; ++k) {
    const int32_t i = m->act[k].dof_i, j = m->act[k].dof_j;
    const double f = m->act[k].force_scale * f_meas[k];
    R[j] += f;
    if (i >= 0) R[i] -= f;
  }
}

/* linear interpolation of samples[off .. off+count) at t = t0 + x dt; 0 outside */
static double table_value(const double *samples, uint32_t off, uint32_t count, double dt,
                          double t) {
  if (!(t >= 0.0) || count < 2) return 0.0;
  const double x = t / dt;
  const double last = (double)(count - 1);
  if (x > last) return 0.0;
  if (x == last) return samples[off + count - 1];
  const uint32_t k = (uint32_t)x; /* 0 <= x < count - 1 */
  const double r = x - (double)k;
  return samples[off + k] + r * (samples[off + k + 1] - samples[off + k]);
}

double rths_model_ground_accel(const rths_model *m, double t) {
  if (!m || m->ag_count == 0) return 0.0;
  return m->ag_scale * table_value(m->samples, m->ag_offset, m->ag_count, m->ag_dt, t);
}

double rths_model_pattern_value(const rths_model *m, uint32_t l, double t) {
  if (!m || l >= m->n_loads) return 0.0;
  const rths_load_pattern *L = &m->loads[l];
  const double tau = t - L->t0;
  switch (L->kind) {
    case RTHS_LOAD_RAMP: /* seed 003 eq. 26 */
      return (tau >= 0.0 && tau <= L->period) ? tau / L->period : 0.0;
    case RTHS_LOAD_SINE_TRAIN: /* seed 003 eq. 29 */
      return (tau >= 0.0 && tau <= L->n_cycles * L->period)
                 ? sin(2.0 * RTHS_PI * tau / L->period)
                 : 0.0;
    case RTHS_LOAD_TABLE:
      return table_value(m->samples, L->offset, L->count, L->dt, tau);
    default:
      return 0.0;
  }
}

void rths_model_load(const rths_model *m, double t, double *F) {
  if (!m || !F) return;
  const uint32_t n = m->n;
  const double ag = rths_model_ground_accel(m, t);
  for (uint32_t i = 0; i < n; ++i) F[i] = -m->Miota[i] * ag;
  for (uint32_t l = 0; l < m->n_loads; ++l) {
    const double p = m->loads[l].amplitude * rths_model_pattern_value(m, l, t);
    if (p != 0.0) rths_la_axpy(n, p, m->loads[l].dist, F);
  }
}
