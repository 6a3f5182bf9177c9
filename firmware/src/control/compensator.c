/* compensator.c -- polynomial, state and inverse delay compensation (rths/compensator.h). */
#include <math.h>
#include <stddef.h>
#include "rths/cfg_gen.h" /* the delay bounds: firmware/schema/records.toml */
#include "rths/compensator.h"

static rths_status bad(const char **why, const char *field, rths_status s) {
  if (why) *why = field;
  return s;
}

rths_status rths_ctl_comp_coeffs(rths_ctl_comp_kind kind, double eta, double c[3]) {
  if (!c) return RTHS_E_NULL;
  if (!(isfinite(eta) && eta >= 0.0 && eta <= 1e6)) return RTHS_E_CTL_PARAM;
  switch (kind) {
    case RTHS_CTL_COMP_POLY1:
      c[0] = 1.0 + eta;
      c[1] = -eta;
      c[2] = 0.0;
      return RTHS_OK;
    case RTHS_CTL_COMP_POLY2_LAGRANGE:
      c[0] = 0.5 * (eta + 1.0) * (eta + 2.0);
      c[1] = -eta * (eta + 2.0);
      c[2] = 0.5 * eta * (eta + 1.0);
      return RTHS_OK;
    case RTHS_CTL_COMP_POLY2_TAYLOR:
      c[0] = 1.0 + eta + 0.5 * eta * eta;
      c[1] = -(eta + eta * eta);
      c[2] = 0.5 * eta * eta;
      return RTHS_OK;
    default:
      return RTHS_E_CTL_KIND;
  }
}

rths_status rths_ctl_comp_configure(rths_ctl_comp *s, const rths_ctl_comp_config *cfg,
                                    const char **why) {
  if (!s || !cfg) return bad(why, "null", RTHS_E_NULL);
  double c[3] = {1.0, 0.0, 0.0};
  switch (cfg->kind) {
    case RTHS_CTL_COMP_NONE:
      break;
    case RTHS_CTL_COMP_POLY1:
    case RTHS_CTL_COMP_POLY2_LAGRANGE:
    case RTHS_CTL_COMP_POLY2_TAYLOR: {
      if (!(isfinite(cfg->tau) && cfg->tau >= RTHS_CFG_COMP_TAU_MIN && cfg->tau <= RTHS_CFG_COMP_TAU_MAX))
        return bad(why, "tau", RTHS_E_CTL_PARAM);
      if (!(isfinite(cfg->dt_s) && cfg->dt_s > 0.0)) return bad(why, "dt_s", RTHS_E_CTL_PARAM);
      rths_status st = rths_ctl_comp_coeffs(cfg->kind, cfg->tau / cfg->dt_s, c);
      if (st != RTHS_OK) return bad(why, "tau/dt_s", st);
      break;
    }
    case RTHS_CTL_COMP_STATE:
      if (!(isfinite(cfg->tau) && cfg->tau >= RTHS_CFG_COMP_TAU_MIN && cfg->tau <= RTHS_CFG_COMP_TAU_MAX))
        return bad(why, "tau", RTHS_E_CTL_PARAM);
      break;
    case RTHS_CTL_COMP_INVERSE:
      if (!(isfinite(cfg->dt_s) && cfg->dt_s > 0.0)) return bad(why, "dt_s", RTHS_E_CTL_PARAM);
      if (!(isfinite(cfg->alpha) && cfg->alpha >= 1.0 && cfg->alpha <= 1e3))
        return bad(why, "alpha", RTHS_E_CTL_PARAM);
      c[0] = cfg->alpha;
      c[1] = -(cfg->alpha - 1.0);
      break;
    default:
      return bad(why, "kind", RTHS_E_CTL_KIND);
  }
  s->cfg = *cfg;
  s->c[0] = c[0];
  s->c[1] = c[1];
  s->c[2] = c[2];
  rths_ctl_comp_reset(s);
  return RTHS_OK;
}

void rths_ctl_comp_reset(rths_ctl_comp *s) {
  for (uint32_t i = 0; i < RTHS_MAX_HIST; ++i) s->hist[i] = 0.0;
  s->n_hist = 0;
  s->last = 0.0;
  s->n_nonfinite = 0;
}

rths_status rths_ctl_comp_set_tau(rths_ctl_comp *s, double tau) {
  if (!s) return RTHS_E_NULL;
  const rths_ctl_comp_kind k = s->cfg.kind;
  if (k != RTHS_CTL_COMP_POLY1 && k != RTHS_CTL_COMP_POLY2_LAGRANGE &&
      k != RTHS_CTL_COMP_POLY2_TAYLOR && k != RTHS_CTL_COMP_STATE)
    return RTHS_E_CTL_KIND;
  if (!(isfinite(tau) && tau >= RTHS_CFG_COMP_TAU_MIN && tau <= RTHS_CFG_COMP_TAU_MAX)) return RTHS_E_CTL_PARAM;
  if (k != RTHS_CTL_COMP_STATE) {
    double c[3];
    const rths_status st = rths_ctl_comp_coeffs(k, tau / s->cfg.dt_s, c);
    if (st != RTHS_OK) return st;
    s->c[0] = c[0];
    s->c[1] = c[1];
    s->c[2] = c[2];
  }
  s->cfg.tau = tau;
  return RTHS_OK;
}

double rths_ctl_comp_update(rths_ctl_comp *s, double x, double v, double a) {
  if (s->cfg.kind == RTHS_CTL_COMP_STATE) {
    if (!(isfinite(x) && isfinite(v) && isfinite(a))) {
      ++s->n_nonfinite;
      return s->last;
    }
    const double t = s->cfg.tau;
    s->last = x + t * v + 0.5 * t * t * a;
    return s->last;
  }
  if (!isfinite(x)) {
    ++s->n_nonfinite;
    return s->last;
  }
  if (s->n_hist == 0) {
    for (uint32_t i = 0; i < RTHS_MAX_HIST; ++i) s->hist[i] = x; /* constant start */
  } else {
    for (uint32_t i = RTHS_MAX_HIST - 1; i > 0; --i) s->hist[i] = s->hist[i - 1];
    s->hist[0] = x;
  }
  if (s->n_hist < RTHS_MAX_HIST) ++s->n_hist;
  s->last = s->c[0] * s->hist[0] + s->c[1] * s->hist[1] + s->c[2] * s->hist[2];
  return s->last;
}
