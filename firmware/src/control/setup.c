/* setup.c -- experimental setup kinematics (rths/setup.h). */
#include <math.h>
#include <stddef.h>
#include "rths/setup.h"

#define NS RTHS_SETUP_N

static rths_status bad(const char **why, const char *field, rths_status st) {
  if (why) *why = field;
  return st;
}

/* full pose (ux, uy, rz) from the controlled DOFs */
static void pose(const rths_ctl_setup_config *c, const double *q, double p[3]) {
  p[0] = p[1] = p[2] = 0.0;
  for (uint32_t j = 0; j < c->n; ++j) p[c->dof[j]] = q[j];
}

/* exact strokes and Jacobian (column-major n x n) at q */
static void exact_map(const rths_ctl_setup *s, const double *q, double *str, double *J) {
  const rths_ctl_setup_config *c = &s->cfg;
  const uint32_t n = c->n;
  double p[3];
  pose(c, q, p);
  const double cr = cos(p[2]), sr = sin(p[2]);
  for (uint32_t i = 0; i < n; ++i) {
    const double *a = c->act[i].attach, *b = c->act[i].base;
    const double rax = cr * a[0] - sr * a[1], ray = sr * a[0] + cr * a[1]; /* R a */
    const double dx = p[0] + rax - b[0], dy = p[1] + ray - b[1];
    const double l = hypot(dx, dy);
    str[i] = l - s->l0[i];
    if (J) {
      const double ex = l > 0.0 ? dx / l : 0.0, ey = l > 0.0 ? dy / l : 0.0;
      const double g[3] = {ex, ey, ex * (-ray) + ey * rax}; /* ds/d(ux, uy, rz) */
      for (uint32_t j = 0; j < n; ++j) J[i + j * n] = g[c->dof[j]];
    }
  }
}

/* x = M^-1 r for n <= 3 by Gaussian elimination with partial pivoting; 0 ok, -1 singular
 * (|pivot| <= 1e-12 of the largest entry).  M (column-major) is not modified. */
static int solve_n(uint32_t n, const double *M, const double *r, double *x) {
  double a[NS][NS + 1], mx = 0.0;
  for (uint32_t i = 0; i < n; ++i) {
    for (uint32_t j = 0; j < n; ++j) {
      a[i][j] = M[i + j * n];
      mx = fmax(mx, fabs(a[i][j]));
    }
    a[i][n] = r[i];
  }
  if (!(mx > 0.0)) return -1;
  for (uint32_t k = 0; k < n; ++k) {
    uint32_t p = k;
    for (uint32_t i = k + 1; i < n; ++i)
      if (fabs(a[i][k]) > fabs(a[p][k])) p = i;
    if (!(fabs(a[p][k]) > 1e-12 * mx)) return -1;
    if (p != k)
      for (uint32_t j = 0; j <= n; ++j) {
        const double t = a[k][j];
        a[k][j] = a[p][j];
        a[p][j] = t;
      }
    for (uint32_t i = k + 1; i < n; ++i) {
      const double f = a[i][k] / a[k][k];
      for (uint32_t j = k; j <= n; ++j) a[i][j] -= f * a[k][j];
    }
  }
  for (uint32_t i = n; i-- > 0;) {
    double v = a[i][n];
    for (uint32_t j = i + 1; j < n; ++j) v -= a[i][j] * x[j];
    x[i] = v / a[i][i];
  }
  return 0;
}

static void transpose(uint32_t n, const double *J, double *Jt) {
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t j = 0; j < n; ++j) Jt[j + i * n] = J[i + j * n];
}

rths_status rths_ctl_setup_configure(rths_ctl_setup *s, const rths_ctl_setup_config *c,
                                     const char **why) {
  if (!s || !c) return bad(why, "null", RTHS_E_NULL);
  if (c->n == 0) return bad(why, "n", RTHS_E_SIZE);
  if (c->n > NS) return bad(why, "n", RTHS_E_CAPACITY);
  if (c->n_newton < 1 || c->n_newton > RTHS_SETUP_MAX_NEWTON) return bad(why, "n_newton", RTHS_E_CTL_PARAM);
  if (c->small_angle != 0 && c->small_angle != 1) return bad(why, "small_angle", RTHS_E_CTL_PARAM);
  unsigned used = 0;
  for (uint32_t j = 0; j < c->n; ++j) {
    if ((unsigned)c->dof[j] > RTHS_CTL_SETUP_RZ) return bad(why, "dof", RTHS_E_CTL_PARAM);
    if (used & (1u << c->dof[j])) return bad(why, "dof (repeated)", RTHS_E_CTL_PARAM);
    used |= 1u << c->dof[j];
  }
  double l0[NS];
  for (uint32_t i = 0; i < c->n; ++i) {
    const rths_ctl_setup_act *a = &c->act[i];
    if (!(isfinite(a->base[0]) && isfinite(a->base[1]))) return bad(why, "act.base", RTHS_E_NONFINITE);
    if (!(isfinite(a->attach[0]) && isfinite(a->attach[1]))) return bad(why, "act.attach", RTHS_E_NONFINITE);
    l0[i] = hypot(a->attach[0] - a->base[0], a->attach[1] - a->base[1]);
    if (!(l0[i] > 1e-6)) return bad(why, "act (zero length)", RTHS_E_CTL_SETUP_GEOM);
  }
  /* J0, and its invertibility (the actuators must control the chosen DOFs) */
  rths_ctl_setup tmp;
  tmp.cfg = *c;
  for (uint32_t i = 0; i < c->n; ++i) tmp.l0[i] = l0[i];
  double q0[NS] = {0}, s0[NS], J0[NS * NS], x[NS];
  exact_map(&tmp, q0, s0, J0);
  if (solve_n(c->n, J0, s0, x) != 0) return bad(why, "act (J0 singular)", RTHS_E_CTL_SETUP_GEOM);
  s->cfg = *c;
  for (uint32_t i = 0; i < NS; ++i) s->l0[i] = i < c->n ? l0[i] : 0.0;
  for (uint32_t k = 0; k < NS * NS; ++k) s->J0[k] = k < c->n * c->n ? J0[k] : 0.0;
  rths_ctl_setup_reset(s);
  return RTHS_OK;
}

void rths_ctl_setup_reset(rths_ctl_setup *s) {
  for (uint32_t i = 0; i < NS; ++i) s->q[i] = 0.0;
  s->started = 0;
  s->residual = 0.0;
  s->n_singular = 0;
}

void rths_ctl_setup_inverse(const rths_ctl_setup *s, const double *q, double *str, double *J) {
  const uint32_t n = s->cfg.n;
  if (s->cfg.small_angle) {
    for (uint32_t i = 0; i < n; ++i) {
      double v = 0.0;
      for (uint32_t j = 0; j < n; ++j) v += s->J0[i + j * n] * q[j];
      str[i] = v;
    }
    if (J)
      for (uint32_t k = 0; k < n * n; ++k) J[k] = s->J0[k];
    return;
  }
  exact_map(s, q, str, J);
}

double rths_ctl_setup_forward(rths_ctl_setup *s, const double *str, double *q) {
  const uint32_t n = s->cfg.n;
  for (uint32_t i = 0; i < n; ++i)
    if (!isfinite(str[i])) {
      for (uint32_t j = 0; j < n; ++j) q[j] = NAN;
      return NAN;
    }
  double x[NS] = {0}, r[NS], J[NS * NS], dx[NS];
  if (s->cfg.small_angle || !s->started) { /* linear estimate */
    if (solve_n(n, s->J0, str, x) != 0) { /* cannot happen: J0 checked at configure */
      ++s->n_singular;
      return HUGE_VAL;
    }
    if (s->cfg.small_angle) {
      for (uint32_t j = 0; j < n; ++j) q[j] = s->q[j] = x[j];
      s->started = 1;
      s->residual = 0.0;
      return 0.0;
    }
  } else {
    for (uint32_t j = 0; j < n; ++j) x[j] = s->q[j];
  }
  int singular = 0;
  for (uint32_t it = 0; it < s->cfg.n_newton; ++it) {
    exact_map(s, x, r, J);
    for (uint32_t i = 0; i < n; ++i) r[i] -= str[i];
    if (singular || solve_n(n, J, r, dx) != 0) {
      singular = 1; /* keep the iteration count constant; no further update */
      continue;
    }
    for (uint32_t j = 0; j < n; ++j) x[j] -= dx[j];
  }
  exact_map(s, x, r, NULL);
  double res = 0.0;
  for (uint32_t i = 0; i < n; ++i) res = fmax(res, fabs(r[i] - str[i]));
  int finite = 1;
  for (uint32_t j = 0; j < n; ++j) finite &= isfinite(x[j]) ? 1 : 0;
  if (!finite) { /* diverged: keep the previous solution */
    for (uint32_t j = 0; j < n; ++j) q[j] = s->q[j];
    ++s->n_singular;
    s->residual = HUGE_VAL;
    return HUGE_VAL;
  }
  for (uint32_t j = 0; j < n; ++j) q[j] = s->q[j] = x[j];
  s->started = 1;
  if (singular) {
    ++s->n_singular;
    res = HUGE_VAL;
  }
  s->residual = res;
  return res;
}

void rths_ctl_setup_forces(const rths_ctl_setup *s, const double *q, const double *f, double *Q) {
  const uint32_t n = s->cfg.n;
  double J[NS * NS], str[NS];
  rths_ctl_setup_inverse(s, q, str, J);
  for (uint32_t j = 0; j < n; ++j) {
    double v = 0.0;
    for (uint32_t i = 0; i < n; ++i) v += J[i + j * n] * f[i];
    Q[j] = v;
  }
}

rths_status rths_ctl_setup_act_forces(const rths_ctl_setup *s, const double *q, const double *Q,
                                      double *f) {
  if (!s || !q || !Q || !f) return RTHS_E_NULL;
  const uint32_t n = s->cfg.n;
  double J[NS * NS], Jt[NS * NS], str[NS];
  rths_ctl_setup_inverse(s, q, str, J);
  transpose(n, J, Jt);
  return solve_n(n, Jt, Q, f) == 0 ? RTHS_OK : RTHS_E_CTL_SETUP_RANGE;
}
