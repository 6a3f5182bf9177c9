/* mat_boucwen.c -- Bouc-Wen with Baber-Noori degradation (OpenSees BoucWenMaterial form:
 * backward-Euler residual in z, consistent tangent), ALGORITHMS.md 7.2, docs/model.md 1.4.
 * The one implementation behind the BoucWen material and the story element BOUCWEN.
 * No heap, no I/O, reentrant. */
#include <math.h>
#include "mat_impl.h"

static int fin(double x) { return isfinite(x) != 0; }

static int is_int_in(double x, double lo, double hi) {
  return x >= lo && x <= hi && x == floor(x);
}

static double sgn_os(double x) { return x > 0.0 ? 1.0 : -1.0; } /* OpenSees signum */

typedef struct {
  double n, ga, be, A0, dA, dNu, dEta, kh, dx, cz, ce;
} bw_ctx;

/* backward-Euler residual r(z) = z - cz - Phi(z)/eta(z) dx, e(z) = ce + (1-alpha) k0 dx z,
 * and dr/dz (ALGORITHMS.md 7.2) */
static double bw_res(const bw_ctx *b, double z, double *drdz) {
  const double e = b->ce + b->kh * b->dx * z;
  const double A = b->A0 - b->dA * e, nu = 1.0 + b->dNu * e, eta = 1.0 + b->dEta * e;
  const double psi = b->ga + b->be * sgn_os(b->dx * z);
  const double az = fabs(z), zn = pow(az, b->n);
  const double zn1 = (az > 0.0) ? pow(az, b->n - 1.0) * (z > 0.0 ? 1.0 : -1.0) : 0.0;
  const double phi = A - zn * psi * nu;
  const double e_z = b->kh * b->dx;
  const double phi_z = -b->dA * e_z - b->n * zn1 * psi * nu - zn * psi * b->dNu * e_z;
  *drdz = 1.0 - b->dx * (phi_z * eta - phi * b->dEta * e_z) / (eta * eta);
  return z - b->cz - phi / eta * b->dx;
}

/* Fallback when plain Newton does not converge (large steps, large n, gamma > beta):
 * bracket the root nearest to cz by doubling steps, then Newton safeguarded by
 * bisection.  Returns 1 on success. */
static int bw_bracketed(const bw_ctx *b, double tol, double *z_out) {
  double dr;
  const double r0 = bw_res(b, b->cz, &dr);
  if (!fin(r0)) return 0;
  if (r0 == 0.0) { *z_out = b->cz; return 1; }
  /* towards the root: the Newton direction -r0 / r'(cz); r' ~ 1 holds for small steps
   * only (a large reversal with a steep z^n term makes r' < 0) */
  const double dir = (fin(dr) && dr != 0.0) ? ((r0 / dr > 0.0) ? -1.0 : 1.0)
                                            : ((r0 < 0.0) ? 1.0 : -1.0);
  /* first step: the Newton step length (|r0| when r' is unusable), at least tol */
  const double st0 = (fin(dr) && dr != 0.0) ? fabs(r0 / dr) : fabs(r0);
  double step = st0 > tol ? st0 : tol;
  double lo = b->cz, hi = b->cz, rlo = r0, rhi = r0;
  int found = 0;
  for (int k = 0; k < 80 && !found; ++k, step *= 2.0) {
    const double zt = b->cz + dir * step;
    const double rt = bw_res(b, zt, &dr);
    if (!fin(rt)) return 0;
    if (!(1.0 + b->dEta * (b->ce + b->kh * b->dx * zt) > 0.0)) return 0; /* past the pole eta = 0 */
    if ((rt > 0.0) != (r0 > 0.0) || rt == 0.0) {
      found = 1;
      if (dir > 0.0) { hi = zt; rhi = rt; } else { lo = zt; rlo = rt; }
    } else {
      if (dir > 0.0) { lo = zt; rlo = rt; } else { hi = zt; rhi = rt; }
    }
  }
  if (!found) return 0;
  (void)rhi;
  double z = 0.5 * (lo + hi);
  for (int it = 0; it < 300; ++it) {
    const double r = bw_res(b, z, &dr);
    if (r == 0.0) break;
    if ((r > 0.0) == (rlo > 0.0)) { lo = z; rlo = r; } else { hi = z; }
    double zn = (fin(dr) && dr != 0.0) ? z - r / dr : 0.5 * (lo + hi);
    if (!(zn > lo && zn < hi)) zn = 0.5 * (lo + hi);
    const double dz = fabs(zn - z);
    z = zn;
    if (dz <= tol || !(hi - lo > 0.0) || 0.5 * (lo + hi) == lo || 0.5 * (lo + hi) == hi) break;
  }
  *z_out = z;
  return 1;
}

rths_status rths_mat_boucwen_step(const double *p, const rths_mat_committed *c,
                                  rths_mat_hist *ht, double d, double dv, double *sig,
                                  double *tan) {
  const double al = p[RTHS_MAT_BW_ALPHA], k0 = p[RTHS_MAT_BW_KO], n = p[RTHS_MAT_BW_N];
  const double ga = p[RTHS_MAT_BW_GAMMA], be = p[RTHS_MAT_BW_BETA], A0 = p[RTHS_MAT_BW_AO];
  const double dA = p[RTHS_MAT_BW_DELTA_A], dNu = p[RTHS_MAT_BW_DELTA_NU], dEta = p[RTHS_MAT_BW_DELTA_ETA];
  const double tol = p[RTHS_MAT_BW_TOL];
  const int maxit = (int)p[RTHS_MAT_BW_MAXITER];
  const double dx = d - c->eps, kh = (1.0 - al) * k0;
  const double cz = c->h->bw.z, ce = c->h->bw.e;
  const bw_ctx bc = {n, ga, be, A0, dA, dNu, dEta, kh, dx, cz, ce};
  double z = cz;
  int conv = (dx == 0.0);
  /* Newton on the backward-Euler residual, started from the committed z (OpenSees
   * starts from 0.01 in the user's units; the converged root is the same, the
   * committed value is unit-free and closer). */
  for (int it = 0; it < maxit && !conv; ++it) {
    double drdz;
    const double r = bw_res(&bc, z, &drdz);
    if (!(fabs(drdz) > 1e-300) || !fin(drdz) || !fin(r)) break;
    const double zn_new = z - r / drdz;
    if (!fin(zn_new)) break;
    conv = fabs(zn_new - z) <= tol;
    z = zn_new;
  }
  if (!conv) {
    if (!bw_bracketed(&bc, tol, &z)) return RTHS_E_MAT_SOLVE;
  }
  const double e = ce + kh * dx * z;
  const double A = A0 - dA * e, nu = 1.0 + dNu * e, eta = 1.0 + dEta * e;
  /* direction of the motion for the tangent: the increment, else the velocity */
  const double dir = (dx != 0.0) ? dx : dv;
  const double psi = ga + be * ((dir * z > 0.0) ? 1.0 : -1.0);
  const double az = fabs(z), zn = pow(az, n);
  const double zn1 = (az > 0.0) ? pow(az, n - 1.0) * (z > 0.0 ? 1.0 : -1.0) : 0.0;
  const double phi = A - zn * psi * nu;
  /* dz/dx by implicit differentiation of r(z, dx) = 0 */
  const double e_z = kh * dx, e_x = kh * z;
  const double phi_z = -dA * e_z - n * zn1 * psi * nu - zn * psi * dNu * e_z;
  const double phi_x = -dA * e_x - zn * psi * dNu * e_x;
  const double eta2 = eta * eta;
  const double r_z = 1.0 - dx * (phi_z * eta - phi * dEta * e_z) / eta2;
  const double r_x = -phi / eta - dx * (phi_x * eta - phi * dEta * e_x) / eta2;
  const double dzdx = -r_x / r_z;
  /* *ht is a copy of *c->h on entry (both callers copy the state first) */
  ht->bw.z = z;
  ht->bw.e = e;
  *sig = al * k0 * d + kh * z;
  *tan = al * k0 + kh * dzdx;
  return RTHS_OK;
}


rths_status rths_mat_check_boucwen(const double *p, const char **why) {
  static const char *const nf[11] = {
      "BoucWen: alpha is NaN or Inf", "BoucWen: ko is NaN or Inf", "BoucWen: n is NaN or Inf",
      "BoucWen: gamma is NaN or Inf", "BoucWen: beta is NaN or Inf", "BoucWen: Ao is NaN or Inf",
      "BoucWen: deltaA is NaN or Inf", "BoucWen: deltaNu is NaN or Inf",
      "BoucWen: deltaEta is NaN or Inf", "BoucWen: tolerance is NaN or Inf",
      "BoucWen: maxNumIter is NaN or Inf"};
  for (int i = 0; i < 11; ++i)
    if (!fin(p[i])) {
      if (why) *why = nf[i];
      return RTHS_E_NONFINITE;
    }
#define BW_BAD(msg)              \
  do {                           \
    if (why) *why = "BoucWen: " msg; \
    return RTHS_E_MAT_PARAM;     \
  } while (0)
  if (!(p[RTHS_MAT_BW_ALPHA] >= 0.0 && p[RTHS_MAT_BW_ALPHA] <= 1.0)) BW_BAD("alpha must be in [0, 1]");
  if (!(p[RTHS_MAT_BW_KO] > 0.0)) BW_BAD("ko must be > 0");
  /* n >= 1 keeps |z|^n differentiable at z = 0 (Newton); 50 is already a sharp bilinear
   * corner and avoids overflow of |z|^n */
  if (!(p[RTHS_MAT_BW_N] >= 1.0 && p[RTHS_MAT_BW_N] <= 50.0)) BW_BAD("n must be in [1, 50]");
  /* gamma + beta > 0: the loading branch saturates at z_u = (A/(gamma+beta))^(1/n) */
  if (!(p[RTHS_MAT_BW_GAMMA] + p[RTHS_MAT_BW_BETA] > 0.0)) BW_BAD("gamma + beta must be > 0");
  if (!(p[RTHS_MAT_BW_AO] > 0.0)) BW_BAD("Ao must be > 0");
  if (p[RTHS_MAT_BW_DELTA_A] < 0.0) BW_BAD("deltaA must be >= 0");
  if (p[RTHS_MAT_BW_DELTA_NU] < 0.0) BW_BAD("deltaNu must be >= 0");
  if (p[RTHS_MAT_BW_DELTA_ETA] < 0.0) BW_BAD("deltaEta must be >= 0");
  if (!(p[RTHS_MAT_BW_TOL] > 0.0)) BW_BAD("tolerance must be > 0");
  if (!is_int_in(p[RTHS_MAT_BW_MAXITER], 1.0, 200.0)) BW_BAD("maxNumIter must be an integer in [1, 200]");
#undef BW_BAD
  return RTHS_OK;
}
