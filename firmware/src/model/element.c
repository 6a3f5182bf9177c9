/* element.c -- story-shear elements: linear, bilinear, Bouc-Wen, CUREE, viscous toggle,
 * Maxwell.  Each runs the uniaxial-material kernel of the same law (model/mat, fe_mat.h)
 * with the story deformation d as the strain: LINEAR = Elastic, BILINEAR = Steel01
 * without isotropic hardening, BOUCWEN = BoucWen, CUREE = SAWS (curee.c),
 * VISCOUS_TOGGLE = Viscous with alpha 1 and C = C0 f^2, MAXWELL = Maxwell.
 * No heap, no I/O, reentrant.  See rths/element.h and docs/model.md. */
#include <math.h>
#include <string.h>
#include "rths/element.h"
#include "rths/units.h"
#include "mat/mat_impl.h"

static int fin(double x) { return isfinite(x) != 0; }


/* number of parameters used by each type (for the NaN/Inf check) */
static uint32_t n_params(uint32_t type) {
  switch (type) {
    case RTHS_ELEM_LINEAR: return 2;
    case RTHS_ELEM_BILINEAR: return 3;
    case RTHS_ELEM_BOUCWEN: return 11;
    case RTHS_ELEM_CUREE: return 10;
    case RTHS_ELEM_VISCOUS_TOGGLE: return 2;
    case RTHS_ELEM_MAXWELL: return 4;
    default: return 0;
  }
}

static rths_status validate_params(const rths_elem_desc *e) {
  const double *p = e->p;
  uint32_t np = n_params(e->type);
  if (np == 0) return RTHS_E_MODEL_ELEM_TYPE;
  for (uint32_t i = 0; i < np; ++i)
    if (!fin(p[i])) return RTHS_E_NONFINITE;
  switch (e->type) {
    case RTHS_ELEM_LINEAR:
      /* k may be negative (geometric softening); a negative dashpot would add energy */
      if (p[RTHS_LIN_C] < 0.0) return RTHS_E_MODEL_ELEM_PARAM;
      return RTHS_OK;
    case RTHS_ELEM_BILINEAR:
      if (!(p[RTHS_BIL_E] > 0.0) || !(p[RTHS_BIL_FY] > 0.0)) return RTHS_E_MODEL_ELEM_PARAM;
      /* b = 1 is no yield at all (use LINEAR); b < 0 softening is not bounded */
      if (!(p[RTHS_BIL_B] >= 0.0 && p[RTHS_BIL_B] < 1.0)) return RTHS_E_MODEL_ELEM_PARAM;
      return RTHS_OK;
    case RTHS_ELEM_BOUCWEN:
      return rths_mat_check_boucwen(p, NULL) == RTHS_OK ? RTHS_OK : RTHS_E_MODEL_ELEM_PARAM;
    case RTHS_ELEM_CUREE:
      return rths_elem_curee_validate(p);
    case RTHS_ELEM_VISCOUS_TOGGLE:
      if (p[RTHS_VT_C0] < 0.0) return RTHS_E_MODEL_ELEM_PARAM;
      return RTHS_OK;
    case RTHS_ELEM_MAXWELL:
      return rths_mat_check_maxwell(p, NULL) == RTHS_OK ? RTHS_OK : RTHS_E_MODEL_ELEM_PARAM;
    default:
      return RTHS_E_MODEL_ELEM_TYPE;
  }
}

rths_status rths_elem_validate(const rths_elem_desc *desc, uint32_t n_dof) {
  if (!desc) return RTHS_E_NULL;
  if (n_params(desc->type) == 0) return RTHS_E_MODEL_ELEM_TYPE;
  if (desc->dof_j < 0 || (uint32_t)desc->dof_j >= n_dof) return RTHS_E_MODEL_ELEM_DOF;
  if (desc->dof_i < -1 || (desc->dof_i >= 0 && (uint32_t)desc->dof_i >= n_dof))
    return RTHS_E_MODEL_ELEM_DOF;
  if (desc->dof_i == desc->dof_j) return RTHS_E_MODEL_ELEM_DOF;
  return validate_params(desc);
}

rths_status rths_elem_init(const rths_elem_desc *desc, rths_elem_state *st) {
  if (!desc || !st) return RTHS_E_NULL;
  rths_status s = validate_params(desc);
  if (s != RTHS_OK) return s;
  memset(st, 0, sizeof(*st));
  st->k = rths_elem_initial_stiffness(desc);
  switch (desc->type) {
    case RTHS_ELEM_BILINEAR:
      rths_mat_steel01_virgin(&st->s);
      break;
    case RTHS_ELEM_CUREE:
      rths_elem_curee_init(desc->p, &st->s.cu);
      break;
    case RTHS_ELEM_MAXWELL:
      st->s.mx.nsub = (uint32_t)desc->p[RTHS_MX_NSUB];
      if (st->s.mx.nsub == 0) st->s.mx.nsub = RTHS_MX_NSUB_DEFAULT;
      break;
    default:
      break;
  }
  return RTHS_OK;
}

double rths_elem_initial_stiffness(const rths_elem_desc *desc) {
  if (!desc) return 0.0;
  const double *p = desc->p;
  switch (desc->type) {
    case RTHS_ELEM_LINEAR: return p[RTHS_LIN_K];
    case RTHS_ELEM_BILINEAR: return p[RTHS_BIL_E];
    case RTHS_ELEM_BOUCWEN:
      return p[RTHS_BW_ALPHA] * p[RTHS_BW_K0] +
             (1.0 - p[RTHS_BW_ALPHA]) * p[RTHS_BW_K0] * p[RTHS_BW_A0];
    case RTHS_ELEM_CUREE: return p[RTHS_CUREE_K0];
    default: return 0.0;
  }
}

double rths_elem_initial_damping(const rths_elem_desc *desc) {
  if (!desc) return 0.0;
  const double *p = desc->p;
  switch (desc->type) {
    case RTHS_ELEM_LINEAR: return p[RTHS_LIN_C];
    case RTHS_ELEM_VISCOUS_TOGGLE: return p[RTHS_VT_C0] * p[RTHS_VT_F] * p[RTHS_VT_F];
    default: return 0.0;
  }
}

void rths_elem_commit(rths_elem_state *committed, const rths_elem_state *trial) {
  if (committed && trial && committed != trial) *committed = *trial;
}

static rths_mat_committed committed_of(const rths_elem_state *c) {
  const rths_mat_committed cc = {c->d, c->dv, c->f, c->k, &c->s};
  return cc;
}

rths_status rths_elem_trial(const rths_elem_desc *desc, const rths_elem_state *committed,
                            rths_elem_state *trial, double d, double dv, double dt,
                            double *force, double *tangent) {
  if (!desc || !committed || !trial || !force || !tangent) return RTHS_E_NULL;
  if (!fin(d) || !fin(dv) || !fin(dt) || dt < 0.0) return RTHS_E_NONFINITE;
  const double *p = desc->p;
  rths_status s = RTHS_OK;
  *trial = *committed;
  const rths_mat_committed cc = committed_of(committed);
  switch (desc->type) {
    case RTHS_ELEM_LINEAR: /* Elastic */
      trial->f = p[RTHS_LIN_K] * d + p[RTHS_LIN_C] * dv;
      trial->k = p[RTHS_LIN_K];
      break;
    case RTHS_ELEM_VISCOUS_TOGGLE: /* Viscous, alpha = 1, C = C0 f^2 (seed 001 eq. 18) */
      trial->f = rths_mat_viscous_stress(p[RTHS_VT_C0] * p[RTHS_VT_F] * p[RTHS_VT_F], 1.0, dv);
      trial->k = 0.0;
      break;
    case RTHS_ELEM_BILINEAR: { /* Steel01 (Fy, E0, b, a1..a4 = 0 1 0 1) */
      double d_t;
      rths_mat_steel01_step(p[RTHS_BIL_FY], p[RTHS_BIL_E], p[RTHS_BIL_B], 0.0, 1.0, 0.0, 1.0,
                            &cc, &trial->s, d, &d_t, &trial->f, &trial->k);
      break;
    }
    case RTHS_ELEM_BOUCWEN:
      s = rths_mat_boucwen_step(p, &cc, &trial->s, d, dv, &trial->f, &trial->k);
      if (s != RTHS_OK) s = RTHS_E_MODEL_ELEM_SOLVE;
      break;
    case RTHS_ELEM_CUREE:
      s = rths_elem_curee_trial(p, &committed->s.cu, &trial->s.cu, d, &trial->f, &trial->k);
      break;
    case RTHS_ELEM_MAXWELL:
      s = rths_mat_maxwell_step(p, &cc, &trial->s, dv, dt, &trial->f);
      trial->k = 0.0;
      if (s != RTHS_OK) s = RTHS_E_MODEL_ELEM_SOLVE;
      break;
    default:
      s = RTHS_E_MODEL_ELEM_TYPE;
      break;
  }
  if (s == RTHS_OK && (!fin(trial->f) || !fin(trial->k))) s = RTHS_E_NONFINITE;
  if (s != RTHS_OK) {
    *trial = *committed;
    *force = committed->f;
    *tangent = committed->k;
    return s;
  }
  trial->d = d;
  trial->dv = dv;
  *force = trial->f;
  *tangent = trial->k;
  return RTHS_OK;
}

/* ---- Maxwell -> Kelvin-Voigt equivalent (ALGORITHMS.md 6) ------------------------- */
double rths_elem_maxwell_lambda(double alpha) {
  const double g1 = tgamma(1.0 + 0.5 * alpha);
  return pow(2.0, 2.0 + alpha) * g1 * g1 / tgamma(2.0 + alpha);
}

rths_status rths_elem_maxwell_kv_equivalent(double C_D, double alpha, double K_D, double omega,
                                            double u0, uint32_t mode, double *K_eq,
                                            double *C_eq) {
  if (!K_eq || !C_eq) return RTHS_E_NULL;
  if (!fin(C_D) || !fin(alpha) || !fin(K_D) || !fin(omega) || !fin(u0)) return RTHS_E_NONFINITE;
  if (!(C_D > 0.0) || !(K_D > 0.0) || !(alpha > 0.0 && alpha <= 1.0) || omega < 0.0 || u0 < 0.0)
    return RTHS_E_RANGE;
  if (mode > RTHS_MX_LIN_ENERGY) return RTHS_E_MODEL_ELEM_PARAM;
  const double v0 = omega * u0;
  double c;
  if (alpha == 1.0) {
    c = C_D; /* every linearization of a linear dashpot is C_D */
  } else {
    if (!(v0 > 0.0)) return RTHS_E_RANGE; /* c -> infinity at zero velocity */
    const double va = pow(v0, alpha - 1.0);
    switch (mode) {
      case RTHS_MX_LIN_SECANT: c = C_D * va; break;
      case RTHS_MX_LIN_TANGENT: c = alpha * C_D * va; break;
      default: c = rths_elem_maxwell_lambda(alpha) * C_D * va / RTHS_PI; break;
    }
  }
  const double wl = omega * c / K_D, wl2 = wl * wl;
  *K_eq = K_D * wl2 / (1.0 + wl2);
  *C_eq = c / (1.0 + wl2);
  return RTHS_OK;
}
