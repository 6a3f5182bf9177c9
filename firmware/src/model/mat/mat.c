/* mat.c -- uniaxial materials: validation with the OpenSees parameter named, virgin
 * states, the trial dispatch, Elastic and ElasticPP (see rths/fe_mat.h, docs/fe.md).
 * No heap, no I/O, reentrant. */
#include <float.h>
#include <math.h>
#include <string.h>
#include "rths/element.h"
#include "mat_impl.h"

_Static_assert(sizeof(rths_curee_state) <= sizeof(double) * RTHS_MAT_HIST_WORDS,
               "RTHS_MAT_HIST_WORDS too small for the SAWS/CUREE history");
_Static_assert(RTHS_MAT_MAX_PARAMS >= 17, "Hysteretic needs 17 parameters");

static int fin(double x) { return isfinite(x) != 0; }

/* ---- parameter names (for the NaN/Inf messages) ------------------------------------- */
#define NF(m, n) m ": " n " is NaN or Inf"
static const char *const nf_el[] = {NF("Elastic", "E"), NF("Elastic", "eta")};
static const char *const nf_epp[] = {NF("ElasticPP", "E"), NF("ElasticPP", "epsyP"),
                                     NF("ElasticPP", "epsyN"), NF("ElasticPP", "eps0")};
static const char *const nf_s01[] = {NF("Steel01", "Fy"), NF("Steel01", "E0"), NF("Steel01", "b"),
                                     NF("Steel01", "a1"), NF("Steel01", "a2"), NF("Steel01", "a3"),
                                     NF("Steel01", "a4")};
static const char *const nf_s02[] = {NF("Steel02", "Fy"),  NF("Steel02", "E0"),
                                     NF("Steel02", "b"),   NF("Steel02", "R0"),
                                     NF("Steel02", "cR1"), NF("Steel02", "cR2"),
                                     NF("Steel02", "a1"),  NF("Steel02", "a2"),
                                     NF("Steel02", "a3"),  NF("Steel02", "a4"),
                                     NF("Steel02", "sigInit")};
static const char *const nf_c01[] = {NF("Concrete01", "fpc"), NF("Concrete01", "epsc0"),
                                     NF("Concrete01", "fpcu"), NF("Concrete01", "epsU")};
static const char *const nf_hys[] = {
    NF("Hysteretic", "s1p"),    NF("Hysteretic", "e1p"),     NF("Hysteretic", "s2p"),
    NF("Hysteretic", "e2p"),    NF("Hysteretic", "s3p"),     NF("Hysteretic", "e3p"),
    NF("Hysteretic", "s1n"),    NF("Hysteretic", "e1n"),     NF("Hysteretic", "s2n"),
    NF("Hysteretic", "e2n"),    NF("Hysteretic", "s3n"),     NF("Hysteretic", "e3n"),
    NF("Hysteretic", "pinchX"), NF("Hysteretic", "pinchY"),  NF("Hysteretic", "damage1"),
    NF("Hysteretic", "damage2"), NF("Hysteretic", "beta")};
static const char *const nf_hys2[] = {
    NF("Hysteretic", "s1p"),     NF("Hysteretic", "e1p"),    NF("Hysteretic", "s2p"),
    NF("Hysteretic", "e2p"),     NF("Hysteretic", "s1n"),    NF("Hysteretic", "e1n"),
    NF("Hysteretic", "s2n"),     NF("Hysteretic", "e2n"),    NF("Hysteretic", "pinchX"),
    NF("Hysteretic", "pinchY"),  NF("Hysteretic", "damage1"), NF("Hysteretic", "damage2"),
    NF("Hysteretic", "beta")};
static const char *const nf_vis[] = {NF("Viscous", "C"), NF("Viscous", "alpha"),
                                     NF("Viscous", "minVel")};
#undef NF

uint32_t rths_mat_n_params(uint32_t type) {
  switch (type) {
    case RTHS_MAT_ELASTIC: return 2;
    case RTHS_MAT_ELASTIC_PP: return 4;
    case RTHS_MAT_STEEL01: return 7;
    case RTHS_MAT_STEEL02: return 11;
    case RTHS_MAT_CONCRETE01: return 4;
    case RTHS_MAT_HYSTERETIC: return 17;
    case RTHS_MAT_HYSTERETIC2: return 13;
    case RTHS_MAT_BOUCWEN: return 11;
    case RTHS_MAT_SAWS: return 10;
    case RTHS_MAT_VISCOUS: return 3;
    case RTHS_MAT_MAXWELL: return 4;
    default: return 0;
  }
}

const char *rths_mat_name(uint32_t type) {
  switch (type) {
    case RTHS_MAT_ELASTIC: return "Elastic";
    case RTHS_MAT_ELASTIC_PP: return "ElasticPP";
    case RTHS_MAT_STEEL01: return "Steel01";
    case RTHS_MAT_STEEL02: return "Steel02";
    case RTHS_MAT_CONCRETE01: return "Concrete01";
    case RTHS_MAT_HYSTERETIC: return "Hysteretic";
    case RTHS_MAT_HYSTERETIC2: return "Hysteretic";
    case RTHS_MAT_BOUCWEN: return "BoucWen";
    case RTHS_MAT_SAWS: return "SAWS";
    case RTHS_MAT_VISCOUS: return "Viscous";
    case RTHS_MAT_MAXWELL: return "Maxwell";
    default: return "unknown";
  }
}

static rths_status check_finite(const double *p, uint32_t n, const char *const *names,
                                const char **why) {
  for (uint32_t i = 0; i < n; ++i)
    if (!fin(p[i])) {
      if (why) *why = names[i];
      return RTHS_E_NONFINITE;
    }
  return RTHS_OK;
}

#define BAD(msg)             \
  do {                       \
    if (why) *why = msg;     \
    return RTHS_E_MAT_PARAM; \
  } while (0)

static rths_status check_hysteretic(const double *q, const char **why) {
  if (!(q[RTHS_MAT_HYS_E1P] > 0.0)) BAD("Hysteretic: e1p must be > 0");
  if (!(q[RTHS_MAT_HYS_S1P] > 0.0)) BAD("Hysteretic: s1p must be > 0");
  if (!(q[RTHS_MAT_HYS_E2P] > q[RTHS_MAT_HYS_E1P])) BAD("Hysteretic: e2p must be > e1p");
  if (!(q[RTHS_MAT_HYS_E3P] > q[RTHS_MAT_HYS_E2P])) BAD("Hysteretic: e3p must be > e2p");
  if (!(q[RTHS_MAT_HYS_E1N] < 0.0)) BAD("Hysteretic: e1n must be < 0");
  if (!(q[RTHS_MAT_HYS_S1N] < 0.0)) BAD("Hysteretic: s1n must be < 0");
  if (!(q[RTHS_MAT_HYS_E2N] < q[RTHS_MAT_HYS_E1N])) BAD("Hysteretic: e2n must be < e1n");
  if (!(q[RTHS_MAT_HYS_E3N] < q[RTHS_MAT_HYS_E2N])) BAD("Hysteretic: e3n must be < e2n");
  if (!(q[RTHS_MAT_HYS_PINCHX] >= 0.0 && q[RTHS_MAT_HYS_PINCHX] <= 1.0))
    BAD("Hysteretic: pinchX must be in [0, 1]");
  if (!(q[RTHS_MAT_HYS_PINCHY] >= 0.0 && q[RTHS_MAT_HYS_PINCHY] <= 1.0))
    BAD("Hysteretic: pinchY must be in [0, 1]");
  if (!(q[RTHS_MAT_HYS_DAMAGE1] >= 0.0)) BAD("Hysteretic: damage1 must be >= 0");
  if (!(q[RTHS_MAT_HYS_DAMAGE2] >= 0.0)) BAD("Hysteretic: damage2 must be >= 0");
  if (!(q[RTHS_MAT_HYS_BETA] >= 0.0)) BAD("Hysteretic: beta must be >= 0");
  return RTHS_OK;
}

rths_status rths_mat_validate(const rths_mat_desc *d, const char **why) {
  if (!d) {
    if (why) *why = "material description is NULL";
    return RTHS_E_NULL;
  }
  const double *p = d->p;
  rths_status s;
  switch (d->type) {
    case RTHS_MAT_ELASTIC:
      if ((s = check_finite(p, 2, nf_el, why)) != RTHS_OK) return s;
      if (!(p[RTHS_MAT_EL_ETA] >= 0.0)) BAD("Elastic: eta must be >= 0");
      return RTHS_OK;
    case RTHS_MAT_ELASTIC_PP:
      if ((s = check_finite(p, 4, nf_epp, why)) != RTHS_OK) return s;
      if (!(p[RTHS_MAT_EPP_E] > 0.0)) BAD("ElasticPP: E must be > 0");
      if (!(p[RTHS_MAT_EPP_EPSYP] > 0.0)) BAD("ElasticPP: epsyP must be > 0");
      if (!(p[RTHS_MAT_EPP_EPSYN] < 0.0)) BAD("ElasticPP: epsyN must be < 0");
      return RTHS_OK;
    case RTHS_MAT_STEEL01:
      if ((s = check_finite(p, 7, nf_s01, why)) != RTHS_OK) return s;
      if (!(p[RTHS_MAT_S01_FY] > 0.0)) BAD("Steel01: Fy must be > 0");
      if (!(p[RTHS_MAT_S01_E0] > 0.0)) BAD("Steel01: E0 must be > 0");
      if (!(p[RTHS_MAT_S01_B] >= 0.0 && p[RTHS_MAT_S01_B] < 1.0)) BAD("Steel01: b must be in [0, 1)");
      if (!(p[RTHS_MAT_S01_A1] >= 0.0)) BAD("Steel01: a1 must be >= 0");
      if (!(p[RTHS_MAT_S01_A2] > 0.0)) BAD("Steel01: a2 must be > 0");
      if (!(p[RTHS_MAT_S01_A3] >= 0.0)) BAD("Steel01: a3 must be >= 0");
      if (!(p[RTHS_MAT_S01_A4] > 0.0)) BAD("Steel01: a4 must be > 0");
      return RTHS_OK;
    case RTHS_MAT_STEEL02:
      if ((s = check_finite(p, 11, nf_s02, why)) != RTHS_OK) return s;
      if (!(p[RTHS_MAT_S02_FY] > 0.0)) BAD("Steel02: Fy must be > 0");
      if (!(p[RTHS_MAT_S02_E0] > 0.0)) BAD("Steel02: E0 must be > 0");
      if (!(p[RTHS_MAT_S02_B] >= 0.0 && p[RTHS_MAT_S02_B] < 1.0)) BAD("Steel02: b must be in [0, 1)");
      if (!(p[RTHS_MAT_S02_R0] > 0.0)) BAD("Steel02: R0 must be > 0");
      /* R = R0 (1 - cR1 xi / (cR2 + xi)) stays > 0 for every xi >= 0 iff cR1 < 1 */
      if (!(p[RTHS_MAT_S02_CR1] >= 0.0 && p[RTHS_MAT_S02_CR1] < 1.0))
        BAD("Steel02: cR1 must be in [0, 1)");
      if (!(p[RTHS_MAT_S02_CR2] > 0.0)) BAD("Steel02: cR2 must be > 0");
      if (!(p[RTHS_MAT_S02_A1] >= 0.0)) BAD("Steel02: a1 must be >= 0");
      if (!(p[RTHS_MAT_S02_A2] > 0.0)) BAD("Steel02: a2 must be > 0");
      if (!(p[RTHS_MAT_S02_A3] >= 0.0)) BAD("Steel02: a3 must be >= 0");
      if (!(p[RTHS_MAT_S02_A4] > 0.0)) BAD("Steel02: a4 must be > 0");
      if (!(fabs(p[RTHS_MAT_S02_SIGINIT]) < p[RTHS_MAT_S02_FY]))
        BAD("Steel02: |sigInit| must be < Fy");
      return RTHS_OK;
    case RTHS_MAT_CONCRETE01:
      if ((s = check_finite(p, 4, nf_c01, why)) != RTHS_OK) return s;
      if (!(p[RTHS_MAT_C01_FPC] != 0.0)) BAD("Concrete01: fpc must be != 0");
      if (!(p[RTHS_MAT_C01_EPSC0] != 0.0)) BAD("Concrete01: epsc0 must be != 0");
      if (!(fabs(p[RTHS_MAT_C01_FPCU]) <= fabs(p[RTHS_MAT_C01_FPC])))
        BAD("Concrete01: |fpcu| must be <= |fpc|");
      if (!(fabs(p[RTHS_MAT_C01_EPSU]) > fabs(p[RTHS_MAT_C01_EPSC0])))
        BAD("Concrete01: |epsU| must be > |epsc0|");
      return RTHS_OK;
    case RTHS_MAT_HYSTERETIC:
      if ((s = check_finite(p, 17, nf_hys, why)) != RTHS_OK) return s;
      return check_hysteretic(p, why);
    case RTHS_MAT_HYSTERETIC2: {
      if ((s = check_finite(p, 13, nf_hys2, why)) != RTHS_OK) return s;
      /* the 2-point backbone's own names (OpenSees checks e2 > e1, e2n < e1n) */
      if (!(p[RTHS_MAT_HYS2_E1P] > 0.0)) BAD("Hysteretic: e1p must be > 0");
      if (!(p[RTHS_MAT_HYS2_S1P] > 0.0)) BAD("Hysteretic: s1p must be > 0");
      if (!(p[RTHS_MAT_HYS2_E2P] > p[RTHS_MAT_HYS2_E1P])) BAD("Hysteretic: e2p must be > e1p");
      if (!(p[RTHS_MAT_HYS2_E1N] < 0.0)) BAD("Hysteretic: e1n must be < 0");
      if (!(p[RTHS_MAT_HYS2_S1N] < 0.0)) BAD("Hysteretic: s1n must be < 0");
      if (!(p[RTHS_MAT_HYS2_E2N] < p[RTHS_MAT_HYS2_E1N])) BAD("Hysteretic: e2n must be < e1n");
      double q[17];
      rths_mat_hysteretic_expand(p, q);
      return check_hysteretic(q, why);
    }
    case RTHS_MAT_BOUCWEN:
      return rths_mat_check_boucwen(p, why);
    case RTHS_MAT_SAWS:
      return rths_elem_curee_check(p, why);
    case RTHS_MAT_VISCOUS:
      if ((s = check_finite(p, 3, nf_vis, why)) != RTHS_OK) return s;
      if (!(p[RTHS_MAT_VIS_C] >= 0.0)) BAD("Viscous: C must be >= 0");
      if (!(p[RTHS_MAT_VIS_ALPHA] > 0.0 && p[RTHS_MAT_VIS_ALPHA] <= 2.0))
        BAD("Viscous: alpha must be in (0, 2]");
      if (!(p[RTHS_MAT_VIS_MINVEL] > 0.0)) BAD("Viscous: minVel must be > 0");
      return RTHS_OK;
    case RTHS_MAT_MAXWELL:
      return rths_mat_check_maxwell(p, why);
    default:
      if (why) *why = "material type unknown";
      return RTHS_E_MAT_TYPE;
  }
}
#undef BAD

rths_status rths_mat_init(const rths_mat_desc *d, rths_mat_state *st) {
  if (!d || !st) return RTHS_E_NULL;
  const rths_status s = rths_mat_validate(d, NULL);
  if (s != RTHS_OK) return s;
  memset(st, 0, sizeof *st);
  const double *p = d->p;
  switch (d->type) {
    case RTHS_MAT_STEEL01:
      rths_mat_steel01_virgin(&st->h);
      break;
    case RTHS_MAT_STEEL02:
      rths_mat_steel02_virgin(p, st);
      break;
    case RTHS_MAT_CONCRETE01:
      rths_mat_concrete01_virgin(p, st);
      break;
    case RTHS_MAT_HYSTERETIC:
      rths_mat_hysteretic_virgin(p, st);
      break;
    case RTHS_MAT_HYSTERETIC2: {
      double q[17];
      rths_mat_hysteretic_expand(p, q);
      rths_mat_hysteretic_virgin(q, st);
      break;
    }
    case RTHS_MAT_SAWS:
      rths_elem_curee_init(p, &st->h.cu);
      break;
    case RTHS_MAT_MAXWELL:
      st->h.mx.nsub = (uint32_t)p[RTHS_MAT_MX_NSUB];
      if (st->h.mx.nsub == 0) st->h.mx.nsub = RTHS_MX_NSUB_DEFAULT;
      break;
    default:
      break;
  }
  if (d->type != RTHS_MAT_STEEL02 && d->type != RTHS_MAT_CONCRETE01 &&
      d->type != RTHS_MAT_HYSTERETIC && d->type != RTHS_MAT_HYSTERETIC2)
    st->tangent = rths_mat_initial_tangent(d);
  return RTHS_OK;
}

double rths_mat_initial_tangent(const rths_mat_desc *d) {
  if (!d) return 0.0;
  const double *p = d->p;
  switch (d->type) {
    case RTHS_MAT_ELASTIC: return p[RTHS_MAT_EL_E];
    case RTHS_MAT_ELASTIC_PP: return p[RTHS_MAT_EPP_E];
    case RTHS_MAT_STEEL01: return p[RTHS_MAT_S01_E0];
    case RTHS_MAT_STEEL02: return p[RTHS_MAT_S02_E0];
    case RTHS_MAT_CONCRETE01:
      return 2.0 * (-fabs(p[RTHS_MAT_C01_FPC])) / (-fabs(p[RTHS_MAT_C01_EPSC0]));
    case RTHS_MAT_HYSTERETIC: return p[RTHS_MAT_HYS_S1P] / p[RTHS_MAT_HYS_E1P];
    case RTHS_MAT_HYSTERETIC2: return p[RTHS_MAT_HYS2_S1P] / p[RTHS_MAT_HYS2_E1P];
    case RTHS_MAT_BOUCWEN:
      return p[RTHS_MAT_BW_ALPHA] * p[RTHS_MAT_BW_KO] +
             (1.0 - p[RTHS_MAT_BW_ALPHA]) * p[RTHS_MAT_BW_KO] * p[RTHS_MAT_BW_AO];
    case RTHS_MAT_SAWS: return p[RTHS_MAT_SAWS_S0];
    default: return 0.0;
  }
}

double rths_mat_initial_damp_tangent(const rths_mat_desc *d) {
  if (!d) return 0.0;
  if (d->type == RTHS_MAT_ELASTIC) return d->p[RTHS_MAT_EL_ETA];
  if (d->type == RTHS_MAT_VISCOUS && d->p[RTHS_MAT_VIS_ALPHA] == 1.0) return d->p[RTHS_MAT_VIS_C];
  return 0.0;
}

double rths_mat_damp_tangent(const rths_mat_desc *d, const rths_mat_state *st) {
  if (!d || !st) return 0.0;
  if (d->type == RTHS_MAT_ELASTIC) return d->p[RTHS_MAT_EL_ETA];
  if (d->type == RTHS_MAT_VISCOUS) {
    const double C = d->p[RTHS_MAT_VIS_C], a = d->p[RTHS_MAT_VIS_ALPHA];
    const double minVel = d->p[RTHS_MAT_VIS_MINVEL], ar = fabs(st->strain_rate);
    return a * C * pow(ar < minVel ? minVel : ar, a - 1.0);
  }
  return 0.0;
}

void rths_mat_commit(rths_mat_state *committed, const rths_mat_state *trial) {
  if (committed && trial && committed != trial) *committed = *trial;
}

/* ElasticPP: OpenSees ElasticPPMaterial; its commitState updates the plastic strain from
 * the trial strain, done here in the trial (the committed state is then the same). */
static void elastic_pp_trial(const double *p, const rths_mat_state *c, rths_mat_state *t,
                             double strain) {
  const double E = p[RTHS_MAT_EPP_E], ezero = p[RTHS_MAT_EPP_EPS0];
  const double fyp = E * p[RTHS_MAT_EPP_EPSYP], fyn = E * p[RTHS_MAT_EPP_EPSYN];
  const double ep = c->h.epp.ep;
  const double sigtrial = E * (strain - ezero - ep);
  const double f = (sigtrial >= 0.0) ? sigtrial - fyp : -sigtrial + fyn;
  const double fYieldSurface = -E * DBL_EPSILON;
  t->strain = strain;
  if (f <= fYieldSurface) {
    t->stress = sigtrial;
    t->tangent = E;
    t->h.epp.ep = ep;
  } else {
    t->stress = (sigtrial > 0.0) ? fyp : fyn;
    t->tangent = 0.0;
    t->h.epp.ep = (sigtrial > 0.0) ? ep + f / E : ep - f / E;
  }
}

rths_status rths_mat_trial(const rths_mat_desc *d, const rths_mat_state *c, rths_mat_state *t,
                           double strain, double rate, double dt, double *stress,
                           double *tangent) {
  if (!d || !c || !t || !stress || !tangent) return RTHS_E_NULL;
  if (!fin(strain) || !fin(rate) || !fin(dt) || dt < 0.0) return RTHS_E_NONFINITE;
  const double *p = d->p;
  rths_status s = RTHS_OK;
  *t = *c;
  const rths_mat_committed cc = {c->strain, c->strain_rate, c->stress, c->tangent, &c->h};
  switch (d->type) {
    case RTHS_MAT_ELASTIC:
      t->strain = strain;
      t->stress = p[RTHS_MAT_EL_E] * strain + p[RTHS_MAT_EL_ETA] * rate;
      t->tangent = p[RTHS_MAT_EL_E];
      break;
    case RTHS_MAT_ELASTIC_PP:
      elastic_pp_trial(p, c, t, strain);
      break;
    case RTHS_MAT_STEEL01:
      rths_mat_steel01_step(p[RTHS_MAT_S01_FY], p[RTHS_MAT_S01_E0], p[RTHS_MAT_S01_B],
                            p[RTHS_MAT_S01_A1], p[RTHS_MAT_S01_A2], p[RTHS_MAT_S01_A3],
                            p[RTHS_MAT_S01_A4], &cc, &t->h, strain, &t->strain, &t->stress,
                            &t->tangent);
      break;
    case RTHS_MAT_STEEL02:
      rths_mat_steel02_trial(p, c, t, strain);
      break;
    case RTHS_MAT_CONCRETE01:
      rths_mat_concrete01_trial(p, c, t, strain);
      break;
    case RTHS_MAT_HYSTERETIC:
      rths_mat_hysteretic_trial(p, c, t, strain);
      break;
    case RTHS_MAT_HYSTERETIC2: {
      double q[17];
      rths_mat_hysteretic_expand(p, q);
      rths_mat_hysteretic_trial(q, c, t, strain);
      break;
    }
    case RTHS_MAT_BOUCWEN:
      s = rths_mat_boucwen_step(p, &cc, &t->h, strain, rate, &t->stress, &t->tangent);
      t->strain = strain;
      break;
    case RTHS_MAT_SAWS:
      s = rths_elem_curee_trial(p, &c->h.cu, &t->h.cu, strain, &t->stress, &t->tangent);
      if (s != RTHS_OK) s = RTHS_E_MAT_SOLVE;
      t->strain = strain;
      break;
    case RTHS_MAT_VISCOUS:
      t->strain = strain;
      t->stress = rths_mat_viscous_stress(p[RTHS_MAT_VIS_C], p[RTHS_MAT_VIS_ALPHA], rate);
      t->tangent = 0.0;
      break;
    case RTHS_MAT_MAXWELL:
      s = rths_mat_maxwell_step(p, &cc, &t->h, rate, dt, &t->stress);
      t->strain = strain;
      t->tangent = 0.0;
      break;
    default:
      s = RTHS_E_MAT_TYPE;
      break;
  }
  if (s == RTHS_OK && (!fin(t->stress) || !fin(t->tangent))) s = RTHS_E_NONFINITE;
  if (s != RTHS_OK) {
    *t = *c;
    *stress = c->stress;
    *tangent = c->tangent;
    return s;
  }
  t->strain_rate = rate;
  *stress = t->stress;
  *tangent = t->tangent;
  return RTHS_OK;
}

void rths_mat_defaults(rths_mat_desc *d, uint32_t n_given) {
  if (!d) return;
  double *p = d->p;
  switch (d->type) {
    case RTHS_MAT_ELASTIC:
      if (n_given < 2) p[RTHS_MAT_EL_ETA] = 0.0;
      break;
    case RTHS_MAT_ELASTIC_PP:
      if (n_given < 3) p[RTHS_MAT_EPP_EPSYN] = -p[RTHS_MAT_EPP_EPSYP];
      if (n_given < 4) p[RTHS_MAT_EPP_EPS0] = 0.0;
      break;
    case RTHS_MAT_STEEL01:
      if (n_given < 7) {
        p[RTHS_MAT_S01_A1] = 0.0;
        p[RTHS_MAT_S01_A2] = 1.0;
        p[RTHS_MAT_S01_A3] = 0.0;
        p[RTHS_MAT_S01_A4] = 1.0;
      }
      break;
    case RTHS_MAT_STEEL02:
      if (n_given < 6) {
        p[RTHS_MAT_S02_R0] = RTHS_MAT_S02_R0_DEFAULT;
        p[RTHS_MAT_S02_CR1] = RTHS_MAT_S02_CR1_DEFAULT;
        p[RTHS_MAT_S02_CR2] = RTHS_MAT_S02_CR2_DEFAULT;
      }
      if (n_given < 10) {
        p[RTHS_MAT_S02_A1] = 0.0;
        p[RTHS_MAT_S02_A2] = 1.0;
        p[RTHS_MAT_S02_A3] = 0.0;
        p[RTHS_MAT_S02_A4] = 1.0;
      }
      if (n_given < 11) p[RTHS_MAT_S02_SIGINIT] = 0.0;
      break;
    case RTHS_MAT_HYSTERETIC:
      if (n_given < 17) p[RTHS_MAT_HYS_BETA] = 0.0;
      break;
    case RTHS_MAT_HYSTERETIC2:
      if (n_given < 13) p[RTHS_MAT_HYS2_BETA] = 0.0;
      break;
    case RTHS_MAT_BOUCWEN:
      if (n_given < 10) p[RTHS_MAT_BW_TOL] = RTHS_MAT_BW_TOL_DEFAULT;
      if (n_given < 11) p[RTHS_MAT_BW_MAXITER] = RTHS_MAT_BW_MAXITER_DEFAULT;
      break;
    case RTHS_MAT_VISCOUS:
      if (n_given < 3) p[RTHS_MAT_VIS_MINVEL] = RTHS_MAT_VIS_MINVEL_DEFAULT;
      break;
    case RTHS_MAT_MAXWELL:
      if (n_given < 4) p[RTHS_MAT_MX_NSUB] = 0.0;
      break;
    default:
      break;
  }
}
