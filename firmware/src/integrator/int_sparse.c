/* int_sparse.c -- CR, KR-alpha, MKR-alpha and explicit Newmark with one sparse solve
 * per step (rths/int_sparse.h; derivation in docs/fe.md "Sparse path").
 *
 * Per step: one vector pass (predict, with its finiteness check), the caller's internal
 * force, one forward and one backward supernodal triangular solve (rths_la_sp_solve) and
 * two vector passes around it (correct; the displacement-weighted form at the evaluation
 * point fuses the checks and the bank copies into them, correct_disp_eval).  No heap, no
 * system call, no data-dependent branch beyond the finiteness checks. */
/* the per-step vector passes are element-wise (no reassociation, no contraction under
 * -std=c11): vectorizing them changes no bit, and -O2's very-cheap cost model would not */
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("tree-vectorize", "vect-cost-model=dynamic")
#endif
#include <math.h>
#include <string.h>

#include "rths/int_sparse.h"
#include "rths/la.h"

#define RTHS_INT_SP_MAGIC 0x52545350u /* "RTSP" */

/* configuration-time scratch (prepare is not reentrant, like sparse.h) */
static uint32_t s_mptr[RTHS_SP_MAX_N + 1], s_mind[RTHS_SP_MAX_N];
static double s_mval[RTHS_SP_MAX_N];
static uint32_t s_pptr[RTHS_SP_MAX_N + 1], s_pind[RTHS_SP_MAX_NNZ];
static double s_pval[RTHS_SP_MAX_NNZ];
static uint32_t s_dptr[RTHS_SP_MAX_N + 1], s_dind[RTHS_SP_MAX_NNZ];
static double s_dval[RTHS_SP_MAX_NNZ];

static int prepared(const rths_int_sp *it) { return it && it->magic == RTHS_INT_SP_MAGIC; }

static rths_status map_factor_status(rths_status s) {
  return (s == RTHS_E_LA_NOT_SPD) ? RTHS_E_INT_SINGULAR : s;
}

static rths_status check_csr(const rths_la_csr *A, uint32_t n) {
  if (!A) return RTHS_OK;
  if (!A->ptr || !A->ind || !A->val) return RTHS_E_NULL;
  if (A->n != n) return RTHS_E_SIZE;
  return rths_la_csr_check(A, 1);
}

rths_status rths_int_sp_prepare(rths_int_sp *it, const rths_int_config *cfg,
                                uint32_t weighting, uint32_t n, const double *m,
                                const rths_la_csr *C, const rths_la_csr *K_ip,
                                const rths_la_csr *C_ip, uint32_t order) {
  if (!it || !cfg || !m) return RTHS_E_NULL;
  rths_int_params p;
  rths_status s = rths_int_params_of(cfg, &p);
  if (s != RTHS_OK) return s;
  const rths_int_kind kind = cfg->kind;
  if (kind != RTHS_INT_CR && kind != RTHS_INT_KR_ALPHA && kind != RTHS_INT_MKR_ALPHA &&
      kind != RTHS_INT_NEWMARK_EXPLICIT)
    return RTHS_E_INT_KIND;
  const double dt = cfg->dt;
  if (!(dt > 0.0) || !isfinite(dt)) return RTHS_E_INT_DT;
  if (weighting > RTHS_INT_SP_DISP) return RTHS_E_RANGE;
  if (n == 0) return RTHS_E_SIZE;
  if (n > RTHS_SP_MAX_N) return RTHS_E_CAPACITY;
  for (uint32_t i = 0; i < n; ++i) {
    if (!isfinite(m[i])) return RTHS_E_NONFINITE;
    if (m[i] < 0.0) return RTHS_E_RANGE;
  }
  const int ne = (kind == RTHS_INT_NEWMARK_EXPLICIT);
  if ((s = check_csr(ne ? C : K_ip, n)) != RTHS_OK) return s;
  if ((s = check_csr(ne ? NULL : C_ip, n)) != RTHS_OK) return s;
  if (ne)
    for (uint32_t i = 0; i < n; ++i)
      if (!(m[i] > 0.0)) return RTHS_E_INT_SINGULAR;

  /* from here on the old preparation is overwritten */
  it->magic = 0;
  it->phase = RTHS_INT_PH_NONE;
  for (uint32_t i = 0; i <= n; ++i) s_mptr[i] = i;
  for (uint32_t i = 0; i < n; ++i) {
    s_mind[i] = i;
    s_mval[i] = m[i];
  }
  const rths_la_csr M = {n, n, s_mptr, s_mind, s_mval};
  const double af = p.alpha_f, am = p.alpha_m, g = p.gamma, be = p.beta;
  const double c1 = ne ? 1.0 : 1.0 - af, c2 = ne ? 0.0 : af - am;
  rths_la_csr_buf Pb = {0, 0, RTHS_SP_MAX_N, RTHS_SP_MAX_NNZ, s_pptr, s_pind, s_pval};
  rths_la_csr_buf Db = {0, 0, RTHS_SP_MAX_N, RTHS_SP_MAX_NNZ, s_dptr, s_dind, s_dval};
  const int has_D = !ne && c2 != 0.0;
  if (ne) {
    const rths_la_csr *t[2] = {&M, C};
    const double c[2] = {1.0, g * dt};
    s = rths_la_csr_lincomb(&Pb, C ? 2 : 1, c, t);
  } else {
    const rths_la_csr *t[3] = {&M, C_ip, K_ip};
    const double cp[3] = {1.0 - am, (1.0 - af) * g * dt, (1.0 - af) * be * dt * dt};
    s = rths_la_csr_lincomb(&Pb, 3, cp, t);
    if (s == RTHS_OK && has_D) {
      const double cd[3] = {1.0, g * dt, be * dt * dt};
      s = rths_la_csr_lincomb(&Db, 3, cd, t);
    }
  }
  if (s != RTHS_OK) return s;
  const rths_la_csr P = rths_la_csr_view(&Pb), D = rths_la_csr_view(&Db);
  s = rths_la_sp_analyze(&it->sym, &P, order, NULL);
  if (s != RTHS_OK) return s;
  it->bad_col = UINT32_MAX;
  s = rths_la_sp_factor(&it->sym, &P, it->P, RTHS_SP_MAX_FACTOR, &it->bad_col);
  if (s != RTHS_OK) return map_factor_status(s);
  if (has_D) {
    s = rths_la_sp_factor(&it->sym, &D, it->D, RTHS_SP_MAX_FACTOR, &it->bad_col);
    if (s != RTHS_OK) return map_factor_status(s);
  }
  it->cfg = *cfg;
  it->cfg.K_e0 = NULL;
  it->par = p;
  it->weighting = (kind == RTHS_INT_KR_ALPHA || kind == RTHS_INT_MKR_ALPHA) ? weighting
                                                                           : RTHS_INT_SP_FORCE;
  it->n = n;
  it->has_D = (uint32_t)has_D;
  it->step = 0;
  it->c1 = c1;
  it->c2 = c2;
  it->c_u2 = (kind == RTHS_INT_CR) ? 1.0 : 0.5 + g;
  memcpy(it->m, m, sizeof(double) * n);
  for (uint32_t i = 0; i < n; ++i) it->minv[i] = (m[i] > 0.0) ? 1.0 / m[i] : 0.0;
  it->cur = 0;
  it->phase = RTHS_INT_PH_PREPARED;
  it->magic = RTHS_INT_SP_MAGIC;
  return RTHS_OK;
}

/* 1 when every x[i] is finite: x - x is NaN for NaN and +-Inf (one pass, no branch).
 * Eight independent partial sums: a single accumulator is bound by the add latency
 * (~4 cycles per element; three checks per step were 3 % of a 7000-DOF step). */
static int all_finite(uint32_t n, const double *restrict x) {
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0, s4 = 0.0, s5 = 0.0, s6 = 0.0, s7 = 0.0;
  uint32_t i = 0;
  for (; i + 8 <= n; i += 8) {
    s0 += x[i] - x[i];
    s1 += x[i + 1] - x[i + 1];
    s2 += x[i + 2] - x[i + 2];
    s3 += x[i + 3] - x[i + 3];
    s4 += x[i + 4] - x[i + 4];
    s5 += x[i + 5] - x[i + 5];
    s6 += x[i + 6] - x[i + 6];
    s7 += x[i + 7] - x[i + 7];
  }
  for (; i < n; ++i) s0 += x[i] - x[i];
  return ((s0 + s1) + (s2 + s3)) + ((s4 + s5) + (s6 + s7)) == 0.0;
}

rths_status rths_int_sp_start(rths_int_sp *it, const double *u0, const double *v0,
                              const double *Q0, const double *F0) {
  if (!it) return RTHS_E_NULL;
  if (!prepared(it)) return RTHS_E_INT_NOT_PREPARED;
  const uint32_t n = it->n;
  if ((u0 && !rths_la_all_finite(n, u0)) || (v0 && !rths_la_all_finite(n, v0)) ||
      (Q0 && !rths_la_all_finite(n, Q0)) || (F0 && !rths_la_all_finite(n, F0)))
    return RTHS_E_NONFINITE;
  const uint32_t c = 0;
  double *p = it->b; /* scratch until accepted */
  for (uint32_t i = 0; i < n; ++i) {
    it->F[c][i] = F0 ? F0[i] : 0.0;
    it->Q[c][i] = Q0 ? Q0[i] : 0.0;
    p[i] = it->F[c][i] - it->Q[c][i];
  }
  if (it->cfg.kind == RTHS_INT_NEWMARK_EXPLICIT) {
    for (uint32_t i = 0; i < n; ++i) it->a[c][i] = p[i] * it->minv[i];
  } else {
    /* q0 = D^-1 p0 (P = c1 D when c2 = 0) */
    if (it->has_D) {
      rths_la_sp_solve(&it->sym, it->D, p, it->q[c], it->work);
    } else {
      rths_la_sp_solve(&it->sym, it->P, p, it->q[c], it->work);
      for (uint32_t i = 0; i < n; ++i) it->q[c][i] *= it->c1;
    }
    if (!all_finite(n, it->q[c])) return RTHS_E_INT_DIVERGED;
    for (uint32_t i = 0; i < n; ++i) {
      it->p[c][i] = p[i];
      it->a[c][i] = p[i] * it->minv[i];
    }
  }
  if (!all_finite(n, it->a[c])) return RTHS_E_INT_DIVERGED;
  for (uint32_t i = 0; i < n; ++i) {
    it->u[c][i] = u0 ? u0[i] : 0.0;
    it->v[c][i] = v0 ? v0[i] : 0.0;
  }
  it->cur = c;
  it->step = 0;
  it->phase = RTHS_INT_PH_READY;
  return RTHS_OK;
}

#if defined(__AVX__)
#define VL 4u /* lanes of one vector */
#else
#define VL 2u
#endif
typedef double v4d __attribute__((vector_size(8 * VL)));
static inline v4d ld4(const double *p) {
  v4d r;
  memcpy(&r, p, sizeof r);
  return r;
}
static inline void st4(double *p, v4d x) { memcpy(p, &x, sizeof x); }
static inline v4d vs(double x) {
  v4d r;
  for (uint32_t k = 0; k < VL; ++k) r[k] = x;
  return r;
}
static inline int lanes_zero(v4d s) {
  double t = 0.0;
  for (uint32_t k = 0; k < VL; ++k) t += s[k];
  return t == 0.0;
}

rths_status rths_int_sp_predict(rths_int_sp *it, double *restrict u_next) {
  if (!it || !u_next) return RTHS_E_NULL;
  if (!prepared(it)) return RTHS_E_INT_NOT_PREPARED;
  if (it->phase != RTHS_INT_PH_READY) return RTHS_E_INT_SEQUENCE;
  const uint32_t n = it->n, c = it->cur, t = 1u - c;
  const double dt = it->cfg.dt;
  const double *restrict u = it->u[c], *restrict v = it->v[c];
  double *restrict u1 = it->u[t], *restrict v1 = it->v[t], *restrict ue = it->ue,
                   *restrict ve = it->ve;
  if (it->cfg.kind == RTHS_INT_NEWMARK_EXPLICIT) {
    const double *restrict a = it->a[c];
    const double h = 0.5 * dt * dt, cv = (1.0 - it->par.gamma) * dt;
    for (uint32_t i = 0; i < n; ++i) {
      const double x = u[i] + dt * v[i] + h * a[i];
      u1[i] = x;
      u_next[i] = x;
      ue[i] = x;
      ve[i] = v[i] + cv * a[i];
    }
  } else {
    const double *restrict q = it->q[c];
    const double c2 = dt * dt * it->c_u2, c1 = it->c1;
    if (it->weighting == RTHS_INT_SP_DISP) {
      /* one pass with the finiteness check of u1 (explicit vectors, see correct_disp_eval) */
      const v4d vdt = vs(dt), vc2 = vs(c2), vc1 = vs(c1);
      v4d chk = vs(0.0);
      uint32_t i = 0;
      for (; i + VL <= n; i += VL) {
        const v4d vv = ld4(v + i), qq = ld4(q + i), uu = ld4(u + i);
        const v4d du = vdt * vv + vc2 * qq, dv = vdt * qq, x = uu + du;
        chk += x - x;
        st4(u1 + i, x);
        st4(u_next + i, x);
        st4(v1 + i, vv + dv);
        st4(ue + i, uu + vc1 * du);
        st4(ve + i, vv + vc1 * dv);
      }
      double chs = 0.0;
      for (; i < n; ++i) {
        const double du = dt * v[i] + c2 * q[i], dv = dt * q[i];
        u1[i] = u[i] + du;
        chs += u1[i] - u1[i];
        u_next[i] = u1[i];
        v1[i] = v[i] + dv;
        ue[i] = u[i] + c1 * du;
        ve[i] = v[i] + c1 * dv;
      }
      if (!lanes_zero(chk) || !(chs == 0.0)) return RTHS_E_INT_DIVERGED;
      it->phase = RTHS_INT_PH_PREDICTED;
      return RTHS_OK;
    } else {
      for (uint32_t i = 0; i < n; ++i) {
        const double x = u[i] + dt * v[i] + c2 * q[i], w = v[i] + dt * q[i];
        u1[i] = x;
        u_next[i] = x;
        v1[i] = w;
        ue[i] = x;
        ve[i] = w;
      }
    }
  }
  if (!all_finite(n, u1)) return RTHS_E_INT_DIVERGED;
  it->phase = RTHS_INT_PH_PREDICTED;
  return RTHS_OK;
}

/* The displacement-weighted correct with the load at the evaluation point (OpenSees'
 * KRAlphaExplicit form, the FE path's default), in two fused passes: b = F - Q - p with
 * the finiteness of F and Q and their copies into the bank of the step in progress; after the solve the
 * update of q, p, a with the finiteness of q and p.  Explicit vectors keep both passes
 * vectorized with the checks in them (x - x is 0 for finite x, NaN otherwise: a lane-wise
 * sum is 0 exactly when all were finite, in any order).  The same values as the general
 * code below, bit for bit, and the same codes (RTHS_E_NONFINITE before anything changes). */
static rths_status correct_disp_eval(rths_int_sp *it, const double *restrict Q_eval,
                                     const double *restrict F_next) {
  const uint32_t n = it->n, c = it->cur, t = 1u - c;
  double *restrict b = it->b, *restrict y = it->y;
  const double *restrict p = it->p[c];
  double *restrict Ft = it->F[t], *restrict Qt = it->Q[t];
  v4d chk = vs(0.0);
  uint32_t i = 0;
  for (; i + VL <= n; i += VL) {
    const v4d f = ld4(F_next + i), q = ld4(Q_eval + i);
    chk += (f - f) + (q - q);
    st4(b + i, f - q - ld4(p + i));
    st4(Ft + i, f);
    st4(Qt + i, q);
  }
  double chs = 0.0;
  for (; i < n; ++i) {
    chs += (F_next[i] - F_next[i]) + (Q_eval[i] - Q_eval[i]);
    b[i] = F_next[i] - Q_eval[i] - p[i];
    Ft[i] = F_next[i];
    Qt[i] = Q_eval[i];
  }
  if (!lanes_zero(chk) || !(chs == 0.0)) return RTHS_E_NONFINITE; /* nothing used yet */
  rths_la_sp_solve(&it->sym, it->P, b, y, it->work);
  const double c2 = it->c2, ic1 = 1.0 / it->c1;
  const double *restrict m = it->m, *restrict minv = it->minv, *restrict q = it->q[c];
  double *restrict p1 = it->p[t], *restrict q1 = it->q[t], *restrict a1 = it->a[t];
  const v4d vc2 = vs(c2), vic1 = vs(ic1);
  v4d chk2 = vs(0.0);
  for (i = 0; i + VL <= n; i += VL) {
    const v4d yy = ld4(y + i);
    const v4d qn = ld4(q + i) + yy, pn = ld4(p + i) + (ld4(b + i) - vc2 * ld4(m + i) * yy) * vic1;
    chk2 += (qn - qn) + (pn - pn);
    st4(q1 + i, qn);
    st4(p1 + i, pn);
    st4(a1 + i, pn * ld4(minv + i));
  }
  double chs2 = 0.0;
  for (; i < n; ++i) {
    const double qn = q[i] + y[i], pn = p[i] + (b[i] - c2 * m[i] * y[i]) * ic1;
    chs2 += (qn - qn) + (pn - pn);
    q1[i] = qn;
    p1[i] = pn;
    a1[i] = pn * minv[i];
  }
  if (!lanes_zero(chk2) || !(chs2 == 0.0)) return RTHS_E_INT_DIVERGED;
  it->phase = RTHS_INT_PH_CORRECTED;
  return RTHS_OK;
}

static rths_status correct(rths_int_sp *it, const double *restrict Q_eval,
                           const double *restrict F_next, int at_eval) {
  if (!it || !Q_eval || !F_next) return RTHS_E_NULL;
  if (!prepared(it)) return RTHS_E_INT_NOT_PREPARED;
  if (it->phase != RTHS_INT_PH_PREDICTED) return RTHS_E_INT_SEQUENCE;
  const uint32_t n = it->n, c = it->cur, t = 1u - c;
  double *restrict b = it->b, *restrict y = it->y;
  if (it->cfg.kind != RTHS_INT_NEWMARK_EXPLICIT && it->weighting == RTHS_INT_SP_DISP && at_eval)
    return correct_disp_eval(it, Q_eval, F_next);
  if (!all_finite(n, Q_eval) || !all_finite(n, F_next)) return RTHS_E_NONFINITE;
  if (it->cfg.kind == RTHS_INT_NEWMARK_EXPLICIT) {
    for (uint32_t i = 0; i < n; ++i) b[i] = F_next[i] - Q_eval[i];
    rths_la_sp_solve(&it->sym, it->P, b, it->a[t], it->work);
    const double gdt = it->par.gamma * it->cfg.dt;
    double *restrict v1 = it->v[t];
    const double *restrict a1 = it->a[t], *restrict ve = it->ve;
    for (uint32_t i = 0; i < n; ++i) v1[i] = ve[i] + gdt * a1[i];
    if (!all_finite(n, v1)) return RTHS_E_INT_DIVERGED;
  } else {
    const double c1 = it->c1, af = 1.0 - c1, c2 = it->c2, ic1 = 1.0 / c1;
    const double *restrict p = it->p[c], *restrict F0 = it->F[c], *restrict Q0 = it->Q[c];
    if (it->weighting == RTHS_INT_SP_DISP && at_eval)
      for (uint32_t i = 0; i < n; ++i) b[i] = F_next[i] - Q_eval[i] - p[i];
    else if (it->weighting == RTHS_INT_SP_DISP)
      for (uint32_t i = 0; i < n; ++i) b[i] = (c1 * F_next[i] + af * F0[i]) - Q_eval[i] - p[i];
    else
      for (uint32_t i = 0; i < n; ++i)
        b[i] = c1 * (F_next[i] - Q_eval[i]) + af * (F0[i] - Q0[i]) - p[i];
    rths_la_sp_solve(&it->sym, it->P, b, y, it->work);
    const double *restrict m = it->m, *restrict minv = it->minv, *restrict q = it->q[c];
    double *restrict p1 = it->p[t], *restrict q1 = it->q[t], *restrict a1 = it->a[t];
    for (uint32_t i = 0; i < n; ++i) { /* no reduction here: the loop vectorizes */
      const double qn = q[i] + y[i], pn = p[i] + (b[i] - c2 * m[i] * y[i]) * ic1;
      q1[i] = qn;
      p1[i] = pn;
      a1[i] = pn * minv[i];
    }
    if (!all_finite(n, q1) || !all_finite(n, p1)) return RTHS_E_INT_DIVERGED;
  }
  memcpy(it->F[t], F_next, sizeof(double) * n);
  memcpy(it->Q[t], Q_eval, sizeof(double) * n);
  it->phase = RTHS_INT_PH_CORRECTED;
  return RTHS_OK;
}

rths_status rths_int_sp_correct(rths_int_sp *it, const double *Q_eval, const double *F_next) {
  return correct(it, Q_eval, F_next, 0);
}

rths_status rths_int_sp_correct_eval(rths_int_sp *it, const double *Q_eval,
                                     const double *F_eval) {
  return correct(it, Q_eval, F_eval, 1);
}

rths_status rths_int_sp_commit(rths_int_sp *it) {
  if (!it) return RTHS_E_NULL;
  if (!prepared(it)) return RTHS_E_INT_NOT_PREPARED;
  if (it->phase != RTHS_INT_PH_CORRECTED) return RTHS_E_INT_SEQUENCE;
  it->cur = 1u - it->cur; /* the bank of step i+1 becomes the committed one */
  it->step++;
  it->phase = RTHS_INT_PH_READY;
  return RTHS_OK;
}

/* ---- accessors --------------------------------------------------------------------- */

const double *rths_int_sp_u(const rths_int_sp *it) { return prepared(it) ? it->u[it->cur] : NULL; }
const double *rths_int_sp_v(const rths_int_sp *it) { return prepared(it) ? it->v[it->cur] : NULL; }
const double *rths_int_sp_a(const rths_int_sp *it) { return prepared(it) ? it->a[it->cur] : NULL; }
const double *rths_int_sp_u_eval(const rths_int_sp *it) {
  return (prepared(it) && (it->phase == RTHS_INT_PH_PREDICTED || it->phase == RTHS_INT_PH_CORRECTED))
             ? it->ue
             : NULL;
}
const double *rths_int_sp_v_eval(const rths_int_sp *it) {
  return (prepared(it) && (it->phase == RTHS_INT_PH_PREDICTED || it->phase == RTHS_INT_PH_CORRECTED))
             ? it->ve
             : NULL;
}
const double *rths_int_sp_v_next(const rths_int_sp *it) {
  if (!prepared(it)) return NULL;
  if (it->phase == RTHS_INT_PH_CORRECTED) return it->v[1u - it->cur];
  if (it->phase == RTHS_INT_PH_PREDICTED && it->cfg.kind != RTHS_INT_NEWMARK_EXPLICIT)
    return it->v[1u - it->cur];
  return NULL;
}
uint64_t rths_int_sp_step(const rths_int_sp *it) { return prepared(it) ? it->step : 0; }
double rths_int_sp_time(const rths_int_sp *it) {
  return prepared(it) ? (double)it->step * it->cfg.dt : 0.0;
}
double rths_int_sp_t_eval(const rths_int_sp *it) {
  if (!prepared(it)) return 0.0;
  const double w = (it->weighting == RTHS_INT_SP_DISP) ? it->c1 : 1.0;
  return ((double)it->step + w) * it->cfg.dt;
}
uint32_t rths_int_sp_n(const rths_int_sp *it) { return prepared(it) ? it->n : 0; }
double rths_int_sp_w_new(const rths_int_sp *it) { return prepared(it) ? it->c1 : 0.0; }
double rths_int_sp_w_old(const rths_int_sp *it) { return prepared(it) ? 1.0 - it->c1 : 0.0; }
size_t rths_int_sp_step_bytes(const rths_int_sp *it) {
  return prepared(it) ? rths_la_sp_solve_bytes(&it->sym) + sizeof(double) * it->n : 0;
}
const rths_la_sp_sym *rths_int_sp_symbolic(const rths_int_sp *it) {
  return prepared(it) ? &it->sym : NULL;
}
