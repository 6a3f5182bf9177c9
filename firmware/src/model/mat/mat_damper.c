/* mat_damper.c -- rate-dependent materials: Viscous (OpenSees ViscousMaterial) and the
 * nonlinear Maxwell fluid damper (spring in series with a power-law dashpot, TR-BDF2;
 * ALGORITHMS.md 6, docs/model.md 1.6).  The one implementation behind the materials and
 * the story elements VISCOUS_TOGGLE and MAXWELL.  No heap, no I/O, reentrant. */
#include <math.h>
#include "mat_impl.h"

#define MX_NSUB_DEFAULT 4 /* = RTHS_MX_NSUB_DEFAULT of element.h */
#define MX_NSUB_MAX 64

static int fin(double x) { return isfinite(x) != 0; }

double rths_mat_viscous_stress(double C, double alpha, double rate) {
  /* OpenSees ViscousMaterial::getStress (its minVel only bounds the damping tangent) */
  const double stress = C * pow(fabs(rate), alpha);
  return (rate < 0.0) ? -stress : stress;
}

/* ---- Maxwell fluid damper (ALGORITHMS.md 6) ------------------------------------------
 * dF/dt = K_D (v(t) - s(F)), s(F) = sgn(F) |F/C_D|^(1/alpha), v linear in the step.
 * TR-BDF2 (gamma = 2 - sqrt 2): second order and L-stable, so a stiff K_D (h lambda
 * >> 1) neither rings nor diverges.  Each stage solves F + c K_D s(F) = r, whose left
 * side is strictly increasing in F: unique root, bracketed by [min(0,r), max(0,r)];
 * safeguarded Newton (bisection when a step leaves the bracket). */
static double mx_s(double F, double C, double q) {
  const double a = pow(fabs(F) / C, q);
  return F > 0.0 ? a : (F < 0.0 ? -a : 0.0);
}

static rths_status mx_solve(double r, double cK, double C, double q, double guess,
                            double *F_out) {
  double lo = (r < 0.0) ? r : 0.0, hi = (r > 0.0) ? r : 0.0;
  if (r == 0.0) { *F_out = 0.0; return RTHS_OK; }
  double F = (guess > lo && guess < hi) ? guess : 0.5 * (lo + hi);
  const double ftol = 4e-16 * fabs(r);
  for (int it = 0; it < 200; ++it) {
    const double x = fabs(F) / C;
    const double xq1 = (q == 1.0) ? 1.0 : pow(x, q - 1.0); /* one pow for s and s' */
    const double sF = (F > 0.0 ? 1.0 : (F < 0.0 ? -1.0 : 0.0)) * xq1 * x;
    const double g = F + cK * sF - r;
    if (g > 0.0) hi = F; else if (g < 0.0) lo = F; else { *F_out = F; return RTHS_OK; }
    const double dg = 1.0 + cK * q * xq1 / C;
    double Fn = F - g / dg;
    if (!(Fn > lo && Fn < hi) || !fin(Fn)) Fn = 0.5 * (lo + hi); /* bisection fallback */
    if (fabs(Fn - F) <= ftol || hi - lo <= ftol) { *F_out = Fn; return RTHS_OK; }
    F = Fn;
  }
  return RTHS_E_MAT_SOLVE;
}

rths_status rths_mat_maxwell_step(const double *p, const rths_mat_committed *c,
                                  rths_mat_hist *ht, double dv, double dt, double *sig) {
  const double K = p[RTHS_MAT_MX_K], C = p[RTHS_MAT_MX_C], q = 1.0 / p[RTHS_MAT_MX_ALPHA];
  const uint32_t ns = c->h->mx.nsub ? c->h->mx.nsub : MX_NSUB_DEFAULT;
  const double g = 2.0 - 1.4142135623730951; /* TR-BDF2 gamma = 2 - sqrt(2) */
  const double w1 = 1.0 / (g * (2.0 - g)), w0 = (1.0 - g) * (1.0 - g) / (g * (2.0 - g));
  const double w2 = (1.0 - g) / (2.0 - g);
  const double v0 = c->rate, h = dt / (double)ns;
  double F = c->sig;
  if (dt > 0.0) {
    for (uint32_t k = 0; k < ns; ++k) {
      const double va = v0 + (dv - v0) * ((double)k / (double)ns);
      const double vb = v0 + (dv - v0) * ((double)(k + 1) / (double)ns);
      const double vg = va + g * (vb - va);
      double Fg, Fb;
      /* stage 1, trapezoidal to t + g h */
      const double c1 = 0.5 * g * h;
      const double r1 = F + c1 * K * (va - mx_s(F, C, q) + vg);
      rths_status s = mx_solve(r1, c1 * K, C, q, F, &Fg);
      if (s != RTHS_OK) return s;
      /* stage 2, BDF2 to t + h */
      const double c2 = w2 * h;
      const double r2 = w1 * Fg - w0 * F + c2 * K * vb;
      s = mx_solve(r2, c2 * K, C, q, Fg, &Fb);
      if (s != RTHS_OK) return s;
      F = Fb;
    }
  }
  /* *ht is a copy of *c->h on entry (both callers copy the state first) */
  ht->mx.nsub = ns;
  *sig = F; /* tangent 0: the force depends on the velocity history, not on d */
  return RTHS_OK;
}


rths_status rths_mat_check_maxwell(const double *p, const char **why) {
  static const char *const nf[4] = {"Maxwell: K is NaN or Inf", "Maxwell: C is NaN or Inf",
                                    "Maxwell: alpha is NaN or Inf", "Maxwell: nsub is NaN or Inf"};
  for (int i = 0; i < 4; ++i)
    if (!fin(p[i])) {
      if (why) *why = nf[i];
      return RTHS_E_NONFINITE;
    }
  if (!(p[RTHS_MAT_MX_K] > 0.0)) {
    if (why) *why = "Maxwell: K must be > 0";
    return RTHS_E_MAT_PARAM;
  }
  if (!(p[RTHS_MAT_MX_C] > 0.0)) {
    if (why) *why = "Maxwell: C must be > 0";
    return RTHS_E_MAT_PARAM;
  }
  /* alpha -> 0 is a friction damper: |F/C|^(1/alpha) overflows; 0.05 is far below the
   * 0.3-1 of real fluid dampers */
  if (!(p[RTHS_MAT_MX_ALPHA] >= 0.05 && p[RTHS_MAT_MX_ALPHA] <= 1.0)) {
    if (why) *why = "Maxwell: alpha must be in [0.05, 1]";
    return RTHS_E_MAT_PARAM;
  }
  const double ns = p[RTHS_MAT_MX_NSUB];
  if (!(ns >= 0.0 && ns <= (double)MX_NSUB_MAX && ns == floor(ns))) {
    if (why) *why = "Maxwell: nsub must be an integer in [0, 64]";
    return RTHS_E_MAT_PARAM;
  }
  return RTHS_OK;
}
