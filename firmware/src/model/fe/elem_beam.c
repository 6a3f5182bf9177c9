/* elem_beam.c -- beam-column elements in the basic system: elasticBeamColumn (OpenSees
 * ElasticBeam2d), dispBeamColumn (DispBeamColumn2d: linear curvature / constant axial
 * strain fields, fiber sections at the integration points) and forceBeamColumn
 * (ForceBeamColumn2d: flexibility formulation, section state determination of
 * Spacone-Filippou-Taucer / Neuenhofer-Filippou, with a FIXED number of element
 * iterations per trial for real time).  No heap, no I/O, reentrant. */
#include <float.h>
#include <math.h>
#include <string.h>
#include "elem_impl.h"

/* forceBeamColumn per-point data kept in the extra slot of each integration point */
enum { FB_VS0 = 0, FB_VS1 = 1, FB_SR0 = 2, FB_SR1 = 3, FB_FS = 4 /* 4 words, row-major */ };

int rths_fe_inv2(const double a[4], double inv[4]) {
  const double det = a[0] * a[3] - a[1] * a[2];
  if (!(fabs(det) > 0.0) || !isfinite(det)) return 0;
  inv[0] = a[3] / det;
  inv[1] = -a[1] / det;
  inv[2] = -a[2] / det;
  inv[3] = a[0] / det;
  return 1;
}

int rths_fe_inv3(const double a[9], double inv[9]) {
  const double c00 = a[4] * a[8] - a[5] * a[7], c01 = a[5] * a[6] - a[3] * a[8];
  const double c02 = a[3] * a[7] - a[4] * a[6];
  const double det = a[0] * c00 + a[1] * c01 + a[2] * c02;
  if (!(fabs(det) > 0.0) || !isfinite(det)) return 0;
  const double id = 1.0 / det;
  inv[0] = c00 * id;
  inv[1] = (a[2] * a[7] - a[1] * a[8]) * id;
  inv[2] = (a[1] * a[5] - a[2] * a[4]) * id;
  inv[3] = c01 * id;
  inv[4] = (a[0] * a[8] - a[2] * a[6]) * id;
  inv[5] = (a[2] * a[3] - a[0] * a[5]) * id;
  inv[6] = c02 * id;
  inv[7] = (a[1] * a[6] - a[0] * a[7]) * id;
  inv[8] = (a[0] * a[4] - a[1] * a[3]) * id;
  return 1;
}

/* ---- elasticBeamColumn -------------------------------------------------------------- */
static void elastic_q(const rths_fe_elem *e, const double v[3], double q[3]) {
  /* ElasticBeam2d::getResistingForce arithmetic */
  const double EoverL = e->d.E / e->L, EAoverL = e->d.A * EoverL;
  const double EIoverL2 = 2.0 * e->d.I * EoverL, EIoverL4 = 2.0 * EIoverL2;
  q[0] = EAoverL * v[0];
  q[1] = EIoverL4 * v[1] + EIoverL2 * v[2];
  q[2] = EIoverL2 * v[1] + EIoverL4 * v[2];
}

/* ---- integration of the section fields ---------------------------------------------- */
static void disp_sec_def(const rths_fe_elem *e, uint32_t ip, const double v[3], double *eps0,
                         double *kappa) {
  const double oneOverL = 1.0 / e->L, xi6 = 6.0 * e->xi[ip];
  *eps0 = oneOverL * v[0];
  *kappa = oneOverL * ((xi6 - 4.0) * v[1] + (xi6 - 2.0) * v[2]);
}

/* kb += B^T ks B w / L, q += B^T s w (DispBeamColumn2d::getBasicStiff / getResistingForce) */
static void disp_accumulate(const rths_fe_elem *e, uint32_t ip, const double s[2],
                            const double ks[4], double q[3], double kb[9]) {
  const double xi6 = 6.0 * e->xi[ip], wt = e->wt[ip];
  double si = s[0] * wt;
  q[0] += si;
  si = s[1] * wt;
  q[1] += (xi6 - 4.0) * si;
  q[2] += (xi6 - 2.0) * si;
  if (!kb) return;
  const double wti = wt * (1.0 / e->L);
  double ka[2][3] = {{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
  for (int k = 0; k < 2; ++k) ka[k][0] += ks[2 * k + 0] * wti;
  for (int k = 0; k < 2; ++k) {
    const double tmp = ks[2 * k + 1] * wti;
    ka[k][1] += (xi6 - 4.0) * tmp;
    ka[k][2] += (xi6 - 2.0) * tmp;
  }
  for (int k = 0; k < 3; ++k) kb[k] += ka[0][k];
  for (int k = 0; k < 3; ++k) {
    const double tmp = ka[1][k];
    kb[3 + k] += (xi6 - 4.0) * tmp;
    kb[6 + k] += (xi6 - 2.0) * tmp;
  }
}

/* f += b^T fs b wL, ForceBeamColumn2d's fb loops (b = [1 0 0; 0 xi-1 xi]) */
static void fb_flex_add(double xL, double wtL, const double fs[4], double f[9]) {
  const double xL1 = xL - 1.0;
  double fb[2][3] = {{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
  for (int jj = 0; jj < 2; ++jj) fb[jj][0] += fs[2 * jj + 0] * wtL;
  for (int jj = 0; jj < 2; ++jj) {
    const double tmp = fs[2 * jj + 1] * wtL;
    fb[jj][1] += xL1 * tmp;
    fb[jj][2] += xL * tmp;
  }
  for (int jj = 0; jj < 3; ++jj) f[jj] += fb[0][jj];
  for (int jj = 0; jj < 3; ++jj) {
    const double tmp = fb[1][jj];
    f[3 + jj] += xL1 * tmp;
    f[6 + jj] += xL * tmp;
  }
}

static uint32_t n_fib(const rths_fe_elem *e) { return e->sec ? e->sec->n_fib : 0u; }

void rths_fe_beam_initial_basic(const rths_fe_elem *e, double kb[9]) {
  memset(kb, 0, 9 * sizeof(double));
  if (e->d.type == RTHS_FE_ELASTIC_BEAM) {
    memcpy(kb, e->kb, 9 * sizeof(double));
    return;
  }
  double ks[4];
  rths_sec_initial_tangent(e->sec, ks);
  if (e->d.type == RTHS_FE_DISP_BEAM) {
    const double s0[2] = {0.0, 0.0};
    double q[3] = {0.0, 0.0, 0.0};
    for (uint32_t ip = 0; ip < e->d.n_ip; ++ip) disp_accumulate(e, ip, s0, ks, q, kb);
    return;
  }
  /* forceBeamColumn: inverse of the integrated initial flexibility */
  double fs[4], f[9] = {0};
  if (!rths_fe_inv2(ks, fs)) return;
  for (uint32_t ip = 0; ip < e->d.n_ip; ++ip) fb_flex_add(e->xi[ip], e->wt[ip] * e->L, fs, f);
  if (!rths_fe_inv3(f, kb)) memset(kb, 0, 9 * sizeof(double));
}

void rths_fe_beam_init(const rths_fe_elem *e, rths_fe_elem_state *st) {
  const uint32_t nf = n_fib(e);
  if (e->d.type == RTHS_FE_ELASTIC_BEAM) return;
  for (uint32_t ip = 0; ip < e->d.n_ip; ++ip) rths_sec_init(e->sec, &st->slot[ip * nf]);
  if (e->d.type != RTHS_FE_FORCE_BEAM) return;
  /* as OpenSees after its first update at zero displacement: kv = f0^-1, Se = 0, vs = 0,
   * Ssr = 0, fs = initial section flexibility */
  double ks[4], fs[4] = {0.0, 0.0, 0.0, 0.0};
  rths_sec_initial_tangent(e->sec, ks);
  (void)rths_fe_inv2(ks, fs);
  for (uint32_t ip = 0; ip < e->d.n_ip; ++ip) {
    rths_mat_state *x = &st->slot[e->d.n_ip * nf + ip];
    memset(x, 0, sizeof *x);
    for (int k = 0; k < 4; ++k) x->h.w[FB_FS + k] = fs[k];
  }
  rths_fe_beam_initial_basic(e, st->kv);
}

/* Element compatibility iterations of ForceBeamColumn2d::update from the committed state,
 * at most maxit of them.  mode 0: section increments with the current section
 * flexibility (Newton, OpenSees' first strategy); mode 1: with the initial section
 * flexibility fs0 (OpenSees' second strategy, "initial tangent"); mode 2: fs0 on the first
 * iteration, then Newton (OpenSees' third).  tol 0: no early exit.  Returns RTHS_OK with
 * *dW_out = |dW| of the last iteration (converged when < tol), or a failure code. */
static rths_status fb_iterate(const rths_fe_elem *e, const rths_fe_elem_state *c,
                              rths_fe_elem_state *t, const double dv[3], double dt, int mode,
                              const double fs0[4], uint32_t maxit, uint32_t *iters,
                              double *dW_out) {
  const uint32_t nip = e->d.n_ip, nf = n_fib(e);
  const double L = e->L;
  for (uint32_t ip = 0; ip < nip; ++ip) t->slot[nip * nf + ip] = c->slot[nip * nf + ip];
  double Se[3];
  for (int i = 0; i < 3; ++i) Se[i] = c->q[i] + c->kv[3 * i] * dv[0] + c->kv[3 * i + 1] * dv[1] +
                                      c->kv[3 * i + 2] * dv[2];
  double kv[9];
  memcpy(kv, c->kv, sizeof kv);
  double dW = HUGE_VAL;
  uint32_t it;
  for (it = 0; it < maxit; ++it) {
    double f[9] = {0}, vr[3] = {0.0, 0.0, 0.0};
    for (uint32_t ip = 0; ip < nip; ++ip) {
      rths_mat_state *x = &t->slot[nip * nf + ip];
      const double xL = e->xi[ip], xL1 = xL - 1.0, wtL = e->wt[ip] * L;
      const double Ss[2] = {Se[0], xL1 * Se[1] + xL * Se[2]};
      double *vs = &x->h.w[FB_VS0], *Sr = &x->h.w[FB_SR0], *fs = &x->h.w[FB_FS];
      double dSs[2] = {Ss[0] - Sr[0], Ss[1] - Sr[1]};
      const double *fi = (mode == 1 || (mode == 2 && it == 0)) ? fs0 : fs;
      vs[0] += fi[0] * dSs[0] + fi[1] * dSs[1];
      vs[1] += fi[2] * dSs[0] + fi[3] * dSs[1];
      double sr[2], ks[4];
      rths_status st = rths_sec_trial(e->sec, &c->slot[ip * nf], &t->slot[ip * nf], vs[0], vs[1],
                                      0.0, 0.0, dt, sr, ks);
      if (st != RTHS_OK) return st;
      Sr[0] = sr[0];
      Sr[1] = sr[1];
      if (!rths_fe_inv2(ks, fs)) return RTHS_E_FE_ELEM_SOLVE;
      dSs[0] = Ss[0] - Sr[0];
      dSs[1] = Ss[1] - Sr[1];
      const double dvs[2] = {fs[0] * dSs[0] + fs[1] * dSs[1], fs[2] * dSs[0] + fs[3] * dSs[1]};
      fb_flex_add(xL, wtL, fs, f);
      const double d0 = (dvs[0] + vs[0]) * wtL, d1 = (dvs[1] + vs[1]) * wtL;
      vr[0] += d0;
      vr[1] += xL1 * d1;
      vr[2] += xL * d1;
    }
    if (!rths_fe_inv3(f, kv)) return RTHS_E_FE_ELEM_SOLVE;
    const double du[3] = {c->v[0] + dv[0] - vr[0], c->v[1] + dv[1] - vr[1],
                          c->v[2] + dv[2] - vr[2]};
    double dSe[3];
    for (int i = 0; i < 3; ++i)
      dSe[i] = kv[3 * i] * du[0] + kv[3 * i + 1] * du[1] + kv[3 * i + 2] * du[2];
    dW = du[0] * dSe[0] + du[1] * dSe[1] + du[2] * dSe[2];
    for (int i = 0; i < 3; ++i) Se[i] += dSe[i];
    if (!isfinite(dW) || !isfinite(Se[0]) || !isfinite(Se[1]) || !isfinite(Se[2]))
      return RTHS_E_FE_ELEM_SOLVE;
    if (fabs(dW) < e->d.tol) {
      ++it;
      break;
    }
  }
  memcpy(t->q, Se, sizeof Se);
  memcpy(t->kv, kv, sizeof kv);
  *iters = it;
  *dW_out = fabs(dW);
  return RTHS_OK;
}

/* forceBeamColumn trial.
 * tol == 0 ("fixed", HybridFEM-like): exactly max_iter Newton iterations, accepted.
 * tol > 0: OpenSees' strategies in OpenSees' order -- Newton (max_iter iterations),
 * initial section flexibility (10 max_iter), initial on the first iteration then Newton
 * (max_iter) -- each from the committed state, stopping at the first that converges
 * (|dW| < tol); where OpenSees would then subdivide the step (and finally fail), the
 * result of the last strategy that ran to its end is accepted.  At most 12 max_iter
 * iterations: bounded. */
static rths_status force_beam(const rths_fe_elem *e, const rths_fe_elem_state *c,
                              rths_fe_elem_state *t, const double v[3], double dt) {
  const double dv[3] = {v[0] - c->v[0], v[1] - c->v[1], v[2] - c->v[2]};
  if (sqrt(dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2]) <= DBL_EPSILON) {
    /* OpenSees returns at once: the trial is the committed state */
    for (uint32_t i = 0; i < e->n_slots; ++i) t->slot[i] = c->slot[i];
    t->iters = 0;
    t->resid = 0.0;
    return RTHS_OK;
  }
  const uint32_t mi = e->d.max_iter;
  uint32_t it = 0, total = 0;
  double dW = HUGE_VAL;
  rths_status s = fb_iterate(e, c, t, dv, dt, 0, NULL, mi, &it, &dW);
  total += it;
  if (e->d.tol == 0.0 || (s == RTHS_OK && dW < e->d.tol)) {
    t->iters = total;
    t->resid = dW;
    return s;
  }
  double ks0[4], fs0[4];
  rths_sec_initial_tangent(e->sec, ks0);
  if (!rths_fe_inv2(ks0, fs0)) return RTHS_E_FE_ELEM_SOLVE;
  int last_ok = (s == RTHS_OK) ? 0 : -1;
  const int modes[2] = {1, 2};
  const uint32_t budgets[2] = {10u * mi, mi};
  for (int m = 0; m < 2; ++m) {
    s = fb_iterate(e, c, t, dv, dt, modes[m], fs0, budgets[m], &it, &dW);
    total += (s == RTHS_OK) ? it : budgets[m];
    if (s == RTHS_OK) {
      last_ok = modes[m];
      if (dW < e->d.tol) break;
    }
  }
  if (s != RTHS_OK) { /* the last strategy failed: redo the last one that ran through */
    if (last_ok < 0) return s;
    s = fb_iterate(e, c, t, dv, dt, last_ok, fs0, last_ok == 1 ? 10u * mi : mi, &it, &dW);
    if (s != RTHS_OK) return s;
  }
  t->iters = total;
  t->resid = dW;
  return RTHS_OK;
}

rths_status rths_fe_beam_trial(const rths_fe_elem *e, const rths_fe_elem_state *c,
                               rths_fe_elem_state *t, const double ue[6], const double ve[6],
                               double dt, double fe[6], double ke[36]) {
  (void)ve; /* fiber sections pass no strain rate (OpenSees FiberSection2d) */
  rths_fe_tr tr;
  rths_status s = rths_fe_transf_basic(e, ue, &tr);
  if (s != RTHS_OK) return s;
  double kb[9];
  switch (e->d.type) {
    case RTHS_FE_ELASTIC_BEAM:
      elastic_q(e, tr.v, t->q);
      memcpy(kb, e->kb, sizeof kb);
      break;
    case RTHS_FE_DISP_BEAM: {
      const uint32_t nf = n_fib(e);
      double q[3] = {0.0, 0.0, 0.0};
      memset(kb, 0, sizeof kb);
      for (uint32_t ip = 0; ip < e->d.n_ip; ++ip) {
        double eps0, kappa, sr[2], ks[4];
        disp_sec_def(e, ip, tr.v, &eps0, &kappa);
        s = rths_sec_trial(e->sec, &c->slot[ip * nf], &t->slot[ip * nf], eps0, kappa, 0.0, 0.0,
                           dt, sr, ks);
        if (s != RTHS_OK) return s;
        disp_accumulate(e, ip, sr, ks, q, kb);
      }
      memcpy(t->q, q, sizeof q);
      memcpy(t->kv, kb, sizeof kb);
      break;
    }
    case RTHS_FE_FORCE_BEAM:
      s = force_beam(e, c, t, tr.v, dt);
      if (s != RTHS_OK) return s;
      memcpy(kb, t->kv, sizeof kb);
      break;
    default:
      return RTHS_E_FE_ELEM_TYPE;
  }
  memcpy(t->v, tr.v, sizeof tr.v);
  rths_fe_transf_force(e, &tr, t->q, fe);
  if (ke) rths_fe_transf_stiff(e, &tr, kb, t->q, ke);
  return RTHS_OK;
}
