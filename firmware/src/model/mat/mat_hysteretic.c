/* mat_hysteretic.c -- Hysteretic: trilinear backbone, pinching of force (pinchY) and
 * deformation (pinchX), damage from ductility (damage1) and energy (damage2), unloading
 * stiffness degraded with the ductility^-beta; written from OpenSees
 * HystereticMaterial.cpp (a modified Hyster2.f90 by Filippou), same branches and
 * arithmetic.  No heap, no I/O, reentrant. */
#include <float.h>
#include <math.h>
#include "mat_impl.h"

#define POS_INF_STRAIN 1.0e16 /* OpenSees UniaxialMaterial.h */
#define NEG_INF_STRAIN -1.0e16

/* constants of the backbone (OpenSees setEnvelope / energyA) */
typedef struct {
  double m1p, r1p, m2p, r2p, m3p, r3p, m1n, r1n, m2n, r2n, m3n, r3n;
  double pinchX, pinchY, damfc1, damfc2, beta;
  double E1p, E2p, E3p, E1n, E2n, E3n, Eup, Eun, energyA;
} hys_par;

static hys_par hys_params(const double *q) {
  hys_par h;
  h.m1p = q[RTHS_MAT_HYS_S1P]; h.r1p = q[RTHS_MAT_HYS_E1P];
  h.m2p = q[RTHS_MAT_HYS_S2P]; h.r2p = q[RTHS_MAT_HYS_E2P];
  h.m3p = q[RTHS_MAT_HYS_S3P]; h.r3p = q[RTHS_MAT_HYS_E3P];
  h.m1n = q[RTHS_MAT_HYS_S1N]; h.r1n = q[RTHS_MAT_HYS_E1N];
  h.m2n = q[RTHS_MAT_HYS_S2N]; h.r2n = q[RTHS_MAT_HYS_E2N];
  h.m3n = q[RTHS_MAT_HYS_S3N]; h.r3n = q[RTHS_MAT_HYS_E3N];
  h.pinchX = q[RTHS_MAT_HYS_PINCHX];
  h.pinchY = q[RTHS_MAT_HYS_PINCHY];
  h.damfc1 = q[RTHS_MAT_HYS_DAMAGE1];
  h.damfc2 = q[RTHS_MAT_HYS_DAMAGE2];
  h.beta = q[RTHS_MAT_HYS_BETA];
  h.E1p = h.m1p / h.r1p;
  h.E2p = (h.m2p - h.m1p) / (h.r2p - h.r1p);
  h.E3p = (h.m3p - h.m2p) / (h.r3p - h.r2p);
  h.E1n = h.m1n / h.r1n;
  h.E2n = (h.m2n - h.m1n) / (h.r2n - h.r1n);
  h.E3n = (h.m3n - h.m2n) / (h.r3n - h.r2n);
  h.Eup = h.E1p;
  if (h.E2p > h.Eup) h.Eup = h.E2p;
  if (h.E3p > h.Eup) h.Eup = h.E3p;
  h.Eun = h.E1n;
  if (h.E2n > h.Eun) h.Eun = h.E2n;
  if (h.E3n > h.Eun) h.Eun = h.E3n;
  h.energyA = 0.5 * (h.r1p * h.m1p + (h.r2p - h.r1p) * (h.m2p + h.m1p) +
                     (h.r3p - h.r2p) * (h.m3p + h.m2p) + h.r1n * h.m1n +
                     (h.r2n - h.r1n) * (h.m2n + h.m1n) + (h.r3n - h.r2n) * (h.m3n + h.m2n));
  return h;
}

/* The 2-point form: OpenSees' second constructor puts (s2, e2) at the midpoint of the
 * two given points (and computes energyA over the two segments, which equals the
 * three-segment value used here up to round-off). */
void rths_mat_hysteretic_expand(const double *p2, double q[17]) {
  q[RTHS_MAT_HYS_S1P] = p2[RTHS_MAT_HYS2_S1P];
  q[RTHS_MAT_HYS_E1P] = p2[RTHS_MAT_HYS2_E1P];
  q[RTHS_MAT_HYS_S3P] = p2[RTHS_MAT_HYS2_S2P];
  q[RTHS_MAT_HYS_E3P] = p2[RTHS_MAT_HYS2_E2P];
  q[RTHS_MAT_HYS_S2P] = 0.5 * (p2[RTHS_MAT_HYS2_S1P] + p2[RTHS_MAT_HYS2_S2P]);
  q[RTHS_MAT_HYS_E2P] = 0.5 * (p2[RTHS_MAT_HYS2_E1P] + p2[RTHS_MAT_HYS2_E2P]);
  q[RTHS_MAT_HYS_S1N] = p2[RTHS_MAT_HYS2_S1N];
  q[RTHS_MAT_HYS_E1N] = p2[RTHS_MAT_HYS2_E1N];
  q[RTHS_MAT_HYS_S3N] = p2[RTHS_MAT_HYS2_S2N];
  q[RTHS_MAT_HYS_E3N] = p2[RTHS_MAT_HYS2_E2N];
  q[RTHS_MAT_HYS_S2N] = 0.5 * (p2[RTHS_MAT_HYS2_S1N] + p2[RTHS_MAT_HYS2_S2N]);
  q[RTHS_MAT_HYS_E2N] = 0.5 * (p2[RTHS_MAT_HYS2_E1N] + p2[RTHS_MAT_HYS2_E2N]);
  q[RTHS_MAT_HYS_PINCHX] = p2[RTHS_MAT_HYS2_PINCHX];
  q[RTHS_MAT_HYS_PINCHY] = p2[RTHS_MAT_HYS2_PINCHY];
  q[RTHS_MAT_HYS_DAMAGE1] = p2[RTHS_MAT_HYS2_DAMAGE1];
  q[RTHS_MAT_HYS_DAMAGE2] = p2[RTHS_MAT_HYS2_DAMAGE2];
  q[RTHS_MAT_HYS_BETA] = p2[RTHS_MAT_HYS2_BETA];
}

static double posEnvlpStress(const hys_par *h, double strain) {
  if (strain <= 0.0) return 0.0;
  if (strain <= h->r1p) return h->E1p * strain;
  if (strain <= h->r2p) return h->m1p + h->E2p * (strain - h->r1p);
  if (strain <= h->r3p || h->E3p > 0.0) return h->m2p + h->E3p * (strain - h->r2p);
  return h->m3p;
}

static double negEnvlpStress(const hys_par *h, double strain) {
  if (strain >= 0.0) return 0.0;
  if (strain >= h->r1n) return h->E1n * strain;
  if (strain >= h->r2n) return h->m1n + h->E2n * (strain - h->r1n);
  if (strain >= h->r3n || h->E3n > 0.0) return h->m2n + h->E3n * (strain - h->r2n);
  return h->m3n;
}

static double posEnvlpTangent(const hys_par *h, double strain) {
  if (strain < 0.0) return h->E1p * 1.0e-9;
  if (strain <= h->r1p) return h->E1p;
  if (strain <= h->r2p) return h->E2p;
  if (strain <= h->r3p || h->E3p > 0.0) return h->E3p;
  return h->E1p * 1.0e-9;
}

static double negEnvlpTangent(const hys_par *h, double strain) {
  if (strain > 0.0) return h->E1n * 1.0e-9;
  if (strain >= h->r1n) return h->E1n;
  if (strain >= h->r2n) return h->E2n;
  if (strain >= h->r3n || h->E3n > 0.0) return h->E3n;
  return h->E1n * 1.0e-9;
}

static double posEnvlpRotlim(const hys_par *h, double strain) {
  double strainLimit = POS_INF_STRAIN;
  if (strain <= h->r1p) return POS_INF_STRAIN;
  if (strain > h->r1p && strain <= h->r2p && h->E2p < 0.0) strainLimit = h->r1p - h->m1p / h->E2p;
  if (strain > h->r2p && h->E3p < 0.0) strainLimit = h->r2p - h->m2p / h->E3p;
  if (strainLimit == POS_INF_STRAIN) return POS_INF_STRAIN;
  if (posEnvlpStress(h, strainLimit) > 0) return POS_INF_STRAIN;
  return strainLimit;
}

static double negEnvlpRotlim(const hys_par *h, double strain) {
  double strainLimit = NEG_INF_STRAIN;
  if (strain >= h->r1n) return NEG_INF_STRAIN;
  if (strain < h->r1n && strain >= h->r2n && h->E2n < 0.0) strainLimit = h->r1n - h->m1n / h->E2n;
  if (strain < h->r2n && h->E3n < 0.0) strainLimit = h->r2n - h->m2n / h->E3n;
  if (strainLimit == NEG_INF_STRAIN) return NEG_INF_STRAIN;
  if (negEnvlpStress(h, strainLimit) < 0) return NEG_INF_STRAIN;
  return strainLimit;
}

/* trial variables (OpenSees T* members) with the committed ones (C*) */
typedef struct {
  double Tstrain, Tstress, Ttangent, TrotMax, TrotMin, TrotPu, TrotNu, TenergyD;
  int32_t TloadIndicator;
  double Cstrain, Cstress, CrotMax, CrotMin, CenergyD;
} hys_tr;

static void positiveIncrement(const hys_par *h, hys_tr *s, double dStrain) {
  double kn = pow(s->CrotMin / h->r1n, h->beta);
  kn = (kn < 1.0) ? 1.0 : 1.0 / kn;
  double kp = pow(s->CrotMax / h->r1p, h->beta);
  kp = (kp < 1.0) ? 1.0 : 1.0 / kp;
  if (s->TloadIndicator == 2) {
    s->TloadIndicator = 1;
    if (s->Cstress <= 0.0) {
      s->TrotNu = s->Cstrain - s->Cstress / (h->Eun * kn);
      const double energy = s->CenergyD - 0.5 * s->Cstress / (h->Eun * kn) * s->Cstress;
      double damfc = 0.0;
      if (s->CrotMin < h->r1n) {
        damfc = h->damfc2 * energy / h->energyA;
        damfc += h->damfc1 * (s->CrotMin - h->r1n) / h->r1n;
      }
      s->TrotMax = s->CrotMax * (1.0 + damfc);
    }
  }
  s->TloadIndicator = 1;
  if (s->TrotMax > POS_INF_STRAIN) s->TrotMax = POS_INF_STRAIN;
  s->TrotMax = (s->TrotMax > h->r1p) ? s->TrotMax : h->r1p;
  const double maxmom = posEnvlpStress(h, s->TrotMax);
  const double rotlim = negEnvlpRotlim(h, s->CrotMin);
  const double rotrel = (rotlim > s->TrotNu) ? rotlim : s->TrotNu;
  const double rotmp2 = s->TrotMax - (1.0 - h->pinchY) * maxmom / (h->Eup * kp);
  const double rotch = rotrel + (rotmp2 - rotrel) * h->pinchX;
  double tmpmo1, tmpmo2;
  if (s->Tstrain < s->TrotNu) {
    s->Ttangent = h->Eun * kn;
    s->Tstress = s->Cstress + s->Ttangent * dStrain;
    if (s->Tstress >= 0.0) {
      s->Tstress = 0.0;
      s->Ttangent = h->Eun * 1.0e-9;
    }
  } else if (s->Tstrain >= s->TrotNu && s->Tstrain < rotch) {
    if (s->Tstrain <= rotrel) {
      s->Tstress = 0.0;
      s->Ttangent = h->Eup * 1.0e-9;
    } else {
      s->Ttangent = maxmom * h->pinchY / (rotch - rotrel);
      tmpmo1 = s->Cstress + h->Eup * kp * dStrain;
      tmpmo2 = (s->Tstrain - rotrel) * s->Ttangent;
      if (tmpmo1 < tmpmo2) {
        s->Tstress = tmpmo1;
        s->Ttangent = h->Eup * kp;
      } else {
        s->Tstress = tmpmo2;
      }
    }
  } else {
    s->Ttangent = (1.0 - h->pinchY) * maxmom / (s->TrotMax - rotch);
    tmpmo1 = s->Cstress + h->Eup * kp * dStrain;
    tmpmo2 = h->pinchY * maxmom + (s->Tstrain - rotch) * s->Ttangent;
    if (tmpmo1 < tmpmo2) {
      s->Tstress = tmpmo1;
      s->Ttangent = h->Eup * kp;
    } else {
      s->Tstress = tmpmo2;
    }
  }
}

static void negativeIncrement(const hys_par *h, hys_tr *s, double dStrain) {
  double kn = pow(s->CrotMin / h->r1n, h->beta);
  kn = (kn < 1.0) ? 1.0 : 1.0 / kn;
  double kp = pow(s->CrotMax / h->r1p, h->beta);
  kp = (kp < 1.0) ? 1.0 : 1.0 / kp;
  if (s->TloadIndicator == 1) {
    s->TloadIndicator = 2;
    if (s->Cstress >= 0.0) {
      s->TrotPu = s->Cstrain - s->Cstress / (h->Eup * kp);
      const double energy = s->CenergyD - 0.5 * s->Cstress / (h->Eup * kp) * s->Cstress;
      double damfc = 0.0;
      if (s->CrotMax > h->r1p) {
        damfc = h->damfc2 * energy / h->energyA;
        damfc += h->damfc1 * (s->CrotMax - h->r1p) / h->r1p;
      }
      s->TrotMin = s->CrotMin * (1.0 + damfc);
    }
  }
  s->TloadIndicator = 2;
  if (s->TrotMin < NEG_INF_STRAIN) s->TrotMin = NEG_INF_STRAIN;
  s->TrotMin = (s->TrotMin < h->r1n) ? s->TrotMin : h->r1n;
  const double minmom = negEnvlpStress(h, s->TrotMin);
  const double rotlim = posEnvlpRotlim(h, s->CrotMax);
  const double rotrel = (rotlim < s->TrotPu) ? rotlim : s->TrotPu;
  const double rotmp2 = s->TrotMin - (1.0 - h->pinchY) * minmom / (h->Eun * kn);
  const double rotch = rotrel + (rotmp2 - rotrel) * h->pinchX;
  double tmpmo1, tmpmo2;
  if (s->Tstrain > s->TrotPu) {
    s->Ttangent = h->Eup * kp;
    s->Tstress = s->Cstress + s->Ttangent * dStrain;
    if (s->Tstress <= 0.0) {
      s->Tstress = 0.0;
      s->Ttangent = h->Eup * 1.0e-9;
    }
  } else if (s->Tstrain <= s->TrotPu && s->Tstrain > rotch) {
    if (s->Tstrain >= rotrel) {
      s->Tstress = 0.0;
      s->Ttangent = h->Eun * 1.0e-9;
    } else {
      s->Ttangent = minmom * h->pinchY / (rotch - rotrel);
      tmpmo1 = s->Cstress + h->Eun * kn * dStrain;
      tmpmo2 = (s->Tstrain - rotrel) * s->Ttangent;
      if (tmpmo1 > tmpmo2) {
        s->Tstress = tmpmo1;
        s->Ttangent = h->Eun * kn;
      } else {
        s->Tstress = tmpmo2;
      }
    }
  } else {
    s->Ttangent = (1.0 - h->pinchY) * minmom / (s->TrotMin - rotch);
    tmpmo1 = s->Cstress + h->Eun * kn * dStrain;
    tmpmo2 = h->pinchY * minmom + (s->Tstrain - rotch) * s->Ttangent;
    if (tmpmo1 > tmpmo2) {
      s->Tstress = tmpmo1;
      s->Ttangent = h->Eun * kn;
    } else {
      s->Tstress = tmpmo2;
    }
  }
}

void rths_mat_hysteretic_virgin(const double *q, rths_mat_state *st) {
  st->h.hys.rot_max = 0.0;
  st->h.hys.rot_min = 0.0;
  st->h.hys.rot_pu = 0.0;
  st->h.hys.rot_nu = 0.0;
  st->h.hys.energy_d = 0.0;
  st->h.hys.load_ind = 0;
  st->strain = 0.0;
  st->stress = 0.0;
  st->tangent = q[RTHS_MAT_HYS_S1P] / q[RTHS_MAT_HYS_E1P];
}

void rths_mat_hysteretic_trial(const double *q, const rths_mat_state *c, rths_mat_state *t,
                               double strain) {
  /* t is a copy of c (rths_mat_trial) */
  /* OpenSees: virgin and no strain -> nothing to do */
  if (c->h.hys.load_ind == 0 && strain == 0.0) return;
  const double dStrain = strain - c->strain;
  if (fabs(dStrain) < DBL_EPSILON) return; /* revertToLastCommit */
  const hys_par h = hys_params(q);
  hys_tr s;
  s.Cstrain = c->strain;
  s.Cstress = c->stress;
  s.CrotMax = c->h.hys.rot_max;
  s.CrotMin = c->h.hys.rot_min;
  s.CenergyD = c->h.hys.energy_d;
  s.TrotMax = s.CrotMax;
  s.TrotMin = s.CrotMin;
  s.TenergyD = s.CenergyD;
  s.TrotPu = c->h.hys.rot_pu;
  s.TrotNu = c->h.hys.rot_nu;
  s.Tstrain = strain;
  s.Tstress = c->stress;
  s.Ttangent = c->tangent;
  s.TloadIndicator = c->h.hys.load_ind;
  if (s.TloadIndicator == 0) s.TloadIndicator = (dStrain < 0.0) ? 2 : 1;
  if (s.Tstrain >= s.CrotMax) {
    s.TrotMax = s.Tstrain;
    s.Ttangent = posEnvlpTangent(&h, s.Tstrain);
    s.Tstress = posEnvlpStress(&h, s.Tstrain);
    s.TloadIndicator = 1;
  } else if (s.Tstrain <= s.CrotMin) {
    s.TrotMin = s.Tstrain;
    s.Ttangent = negEnvlpTangent(&h, s.Tstrain);
    s.Tstress = negEnvlpStress(&h, s.Tstrain);
    s.TloadIndicator = 2;
  } else {
    if (dStrain < 0.0)
      negativeIncrement(&h, &s, dStrain);
    else if (dStrain > 0.0)
      positiveIncrement(&h, &s, dStrain);
  }
  s.TenergyD = s.CenergyD + 0.5 * (s.Cstress + s.Tstress) * dStrain;
  t->h.hys.rot_max = s.TrotMax;
  t->h.hys.rot_min = s.TrotMin;
  t->h.hys.rot_pu = s.TrotPu;
  t->h.hys.rot_nu = s.TrotNu;
  t->h.hys.energy_d = s.TenergyD;
  t->h.hys.load_ind = s.TloadIndicator;
  t->strain = s.Tstrain;
  t->stress = s.Tstress;
  t->tangent = s.Ttangent;
}
