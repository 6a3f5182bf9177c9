/* int_amplification.c -- scalar parameters of each kind and the SDOF amplification
 * matrix of the linear scheme (docs/algorithms.md; ALGORITHMS.md 1.2, 2.1, 2.5, 3). */
#include <math.h>
#include <stddef.h>

#include "rths/integrator.h"

void rths_int_config_init(rths_int_config *cfg, rths_int_kind kind, double dt) {
  if (!cfg) return;
  cfg->kind = kind;
  cfg->dt = dt;
  cfg->rho_inf = 1.0;
  cfg->gamma = 0.5;
  cfg->beta = 0.25;
  cfg->K_e0 = NULL;
  cfg->kernel = RTHS_INT_KERNEL_FUSED;
}

rths_status rths_int_params_of(const rths_int_config *cfg, rths_int_params *p) {
  if (!cfg || !p) return RTHS_E_NULL;
  rths_int_params q = {0.0, 0.0, 0.5, 0.25};
  const double r = cfg->rho_inf;
  switch (cfg->kind) {
    case RTHS_INT_CR:
      break;
    case RTHS_INT_KR_ALPHA: /* ALGORITHMS.md 2.1 [V: OS-KR], Chung-Hulbert */
      if (!(r >= 0.0 && r <= 1.0)) return RTHS_E_INT_RHO;
      q.alpha_m = (2.0 * r - 1.0) / (r + 1.0);
      q.alpha_f = r / (r + 1.0);
      q.gamma = 0.5 - q.alpha_m + q.alpha_f;
      q.beta = 0.25 * (1.0 - q.alpha_m + q.alpha_f) * (1.0 - q.alpha_m + q.alpha_f);
      break;
    case RTHS_INT_MKR_ALPHA: /* seed 000 "Integration Parameters", rho_inf used directly */
      if (!(r >= 0.0 && r <= 1.0)) return RTHS_E_INT_RHO;
      q.alpha_m = (2.0 * r * r * r + r * r - 1.0) / (r * r * r + r * r + r + 1.0);
      q.alpha_f = r / (r + 1.0);
      q.gamma = 0.5 - q.alpha_m + q.alpha_f;
      q.beta = 0.5 * (0.5 + q.gamma);
      break;
    case RTHS_INT_NEWMARK_MOD:
      if (!(cfg->gamma >= 0.5 && cfg->gamma <= 1.0)) return RTHS_E_INT_PARAM;
      if (!(cfg->beta >= 0.5 * cfg->gamma && cfg->beta <= 1.0)) return RTHS_E_INT_PARAM;
      q.gamma = cfg->gamma;
      q.beta = cfg->beta;
      break;
    case RTHS_INT_NEWMARK_EXPLICIT:
      if (!(cfg->gamma >= 0.5 && cfg->gamma <= 1.0)) return RTHS_E_INT_PARAM;
      q.gamma = cfg->gamma;
      q.beta = 0.0;
      break;
    default:
      return RTHS_E_INT_KIND;
  }
  *p = q;
  return RTHS_OK;
}

/* One step of the scalar scheme (m = 1, dt = 1, F = 0, R = k u) from x = [u, v, a]. */
static void step1(rths_int_kind kind, const rths_int_params *p, double k, double c,
                  const double x[3], double out[3]) {
  const double u = x[0], v = x[1], a = x[2];
  const double g = p->gamma, b = p->beta, af = p->alpha_f, am = p->alpha_m;
  switch (kind) {
    case RTHS_INT_CR: { /* ALGORITHMS.md 1.1 */
      const double a1 = 1.0 / (1.0 + 0.5 * c + 0.25 * k);
      const double u1 = u + v + a1 * a, v1 = v + a1 * a;
      out[0] = u1;
      out[1] = v1;
      out[2] = -c * v1 - k * u1;
      break;
    }
    case RTHS_INT_KR_ALPHA:
    case RTHS_INT_MKR_ALPHA: { /* ALGORITHMS.md 2.2-2.3, TP weighting */
      const double D = 1.0 + g * c + b * k;
      const double al1 = 1.0 / D, al3 = (am + af * g * c + af * b * k) / D;
      const double y = al1 * a;
      const double u1 = u + v + (0.5 + g) * y, v1 = v + y;
      out[0] = u1;
      out[1] = v1;
      out[2] = (-al3 * a - c * ((1.0 - af) * v1 + af * v) - k * ((1.0 - af) * u1 + af * u)) /
               (1.0 - al3);
      break;
    }
    case RTHS_INT_NEWMARK_MOD: { /* classic Newmark (linear: the modified form is identical) */
      const double up = u + v + (0.5 - b) * a, vp = v + (1.0 - g) * a;
      const double a1 = (-k * up - c * vp) / (1.0 + g * c + b * k);
      out[0] = up + b * a1;
      out[1] = vp + g * a1;
      out[2] = a1;
      break;
    }
    default: { /* NEWMARK_EXPLICIT, ALGORITHMS.md 3.2 */
      const double u1 = u + v + 0.5 * a, vp = v + (1.0 - g) * a;
      const double a1 = (-k * u1 - c * vp) / (1.0 + g * c);
      out[0] = u1;
      out[1] = vp + g * a1;
      out[2] = a1;
      break;
    }
  }
}

rths_status rths_int_amplification(const rths_int_config *cfg, double Omega, double zeta,
                                   double A[9]) {
  if (!cfg || !A) return RTHS_E_NULL;
  rths_int_params p;
  const rths_status s = rths_int_params_of(cfg, &p);
  if (s != RTHS_OK) return s;
  if (!(Omega >= 0.0) || !(zeta >= 0.0) || !isfinite(Omega) || !isfinite(zeta))
    return RTHS_E_RANGE;
  const double k = Omega * Omega, c = 2.0 * zeta * Omega;
  for (int j = 0; j < 3; ++j) {
    double x[3] = {0.0, 0.0, 0.0}, o[3];
    x[j] = 1.0;
    step1(cfg->kind, &p, k, c, x, o);
    for (int i = 0; i < 3; ++i) A[i + 3 * j] = o[i];
  }
  return RTHS_OK;
}

/* Omega -> inf in x = [u, v, a/Omega^2] (dt = 1): alpha1 Omega^2 -> 1/beta,
 * alpha3 -> alpha_f, c/Omega^2 -> 0:
 *   u1 = u + v + (1/2+gamma)/beta abar,  v1 = v + abar/beta,
 *   abar1 = -[alpha_f abar + (1-alpha_f) u1 + alpha_f u] / (1 - alpha_f). */
rths_status rths_int_amplification_limit(const rths_int_config *cfg, double A[9]) {
  if (!cfg || !A) return RTHS_E_NULL;
  if (cfg->kind != RTHS_INT_KR_ALPHA && cfg->kind != RTHS_INT_MKR_ALPHA)
    return RTHS_E_INT_KIND;
  rths_int_params p;
  const rths_status s = rths_int_params_of(cfg, &p);
  if (s != RTHS_OK) return s;
  const double cu = (0.5 + p.gamma) / p.beta, cv = 1.0 / p.beta, af = p.alpha_f;
  const double r0[3] = {1.0, 1.0, cu}; /* u1 row */
  const double r1[3] = {0.0, 1.0, cv}; /* v1 row */
  for (int j = 0; j < 3; ++j) {
    A[0 + 3 * j] = r0[j];
    A[1 + 3 * j] = r1[j];
    const double own = (j == 2 ? af : 0.0) + (j == 0 ? af : 0.0);
    A[2 + 3 * j] = -(own + (1.0 - af) * r0[j]) / (1.0 - af);
  }
  return RTHS_OK;
}
