/* mat_steel.c -- Steel01 (bilinear, kinematic + optional isotropic hardening) and
 * Steel02 (Giuffre-Menegotto-Pinto with Filippou isotropic hardening), written from the
 * OpenSees formulations (Steel01.cpp, Steel02.cpp: FEDEAS Steel02.f) so that the
 * arithmetic is the same, step for step, and results agree to round-off.
 * No heap, no I/O, reentrant. */
#include <float.h>
#include <math.h>
#include "mat_impl.h"

#ifndef DBL_EPSILON
#define DBL_EPSILON 2.2204460492503131e-16
#endif

void rths_mat_steel01_virgin(rths_mat_hist *h) {
  h->s01.min_strain = 0.0;
  h->s01.max_strain = 0.0;
  h->s01.shift_p = 1.0;
  h->s01.shift_n = 1.0;
  h->s01.loading = 0;
}

void rths_mat_steel01_step(double fy, double E0, double b, double a1, double a2, double a3,
                           double a4, const rths_mat_committed *c, rths_mat_hist *ht,
                           double eps, double *eps_t, double *sig, double *tan) {
  const rths_mat_hist *hc = c->h;
  double tmin = hc->s01.min_strain, tmax = hc->s01.max_strain;
  double shp = hc->s01.shift_p, shn = hc->s01.shift_n;
  int32_t loading = hc->s01.loading;
  double Ts = c->sig, Tt = c->tan, Te = c->eps;
  const double dStrain = eps - c->eps;
  if (fabs(dStrain) > DBL_EPSILON) {
    Te = eps;
    const double fyOneMinusB = fy * (1.0 - b);
    const double Esh = b * E0;
    const double epsy = fy / E0;
    const double c1 = Esh * Te;
    const double c2 = shn * fyOneMinusB;
    const double c3 = shp * fyOneMinusB;
    const double cc = c->sig + E0 * dStrain;
    const double c1c3 = c1 + c3;
    Ts = (c1c3 < cc) ? c1c3 : cc;
    const double c1c2 = c1 - c2;
    if (c1c2 > Ts) Ts = c1c2;
    Tt = (fabs(Ts - cc) < DBL_EPSILON) ? E0 : Esh;
    /* load reversals update the isotropic shifts (OpenSees determineTrialState) */
    if (loading == 0 && dStrain != 0.0) loading = (dStrain > 0.0) ? 1 : -1;
    if (loading == 1 && dStrain < 0.0) {
      loading = -1;
      if (c->eps > tmax) tmax = c->eps;
      shn = 1.0 + a1 * pow((tmax - tmin) / (2.0 * a2 * epsy), 0.8);
    }
    if (loading == -1 && dStrain > 0.0) {
      loading = 1;
      if (c->eps < tmin) tmin = c->eps;
      shp = 1.0 + a3 * pow((tmax - tmin) / (2.0 * a4 * epsy), 0.8);
    }
  }
  ht->s01.min_strain = tmin;
  ht->s01.max_strain = tmax;
  ht->s01.shift_p = shp;
  ht->s01.shift_n = shn;
  ht->s01.loading = loading;
  *eps_t = Te;
  *sig = Ts;
  *tan = Tt;
}

/* ---- Steel02 ------------------------------------------------------------------------- */
void rths_mat_steel02_virgin(const double *p, rths_mat_state *st) {
  const double Fy = p[RTHS_MAT_S02_FY], E0 = p[RTHS_MAT_S02_E0];
  const double sigini = p[RTHS_MAT_S02_SIGINIT];
  st->h.s02.kon = 0;
  st->h.s02.epsmax = Fy / E0;
  st->h.s02.epsmin = -st->h.s02.epsmax;
  st->h.s02.epspl = 0.0;
  st->h.s02.epss0 = 0.0;
  st->h.s02.sigs0 = 0.0;
  st->h.s02.epsr = 0.0;
  st->h.s02.sigr = 0.0;
  st->tangent = E0;
  st->strain = 0.0;
  st->stress = 0.0;
  if (sigini != 0.0) { /* OpenSees: epsP = sigini / E0, sigP = sigini */
    st->strain = sigini / E0;
    st->stress = sigini;
  }
}

/* strain is the user's strain; the state's strain is OpenSees' eps = strain + sigini/E0 */
void rths_mat_steel02_trial(const double *p, const rths_mat_state *c, rths_mat_state *t,
                            double strain) {
  const double Fy = p[RTHS_MAT_S02_FY], E0 = p[RTHS_MAT_S02_E0], b = p[RTHS_MAT_S02_B];
  const double R0 = p[RTHS_MAT_S02_R0], cR1 = p[RTHS_MAT_S02_CR1], cR2 = p[RTHS_MAT_S02_CR2];
  const double a1 = p[RTHS_MAT_S02_A1], a2 = p[RTHS_MAT_S02_A2];
  const double a3 = p[RTHS_MAT_S02_A3], a4 = p[RTHS_MAT_S02_A4];
  const double sigini = p[RTHS_MAT_S02_SIGINIT];
  const double Esh = b * E0, epsy = Fy / E0;
  const double eps = (sigini != 0.0) ? strain + sigini / E0 : strain;
  const double epsP = c->strain, sigP = c->stress;
  const double deps = eps - epsP;
  double epsmax = c->h.s02.epsmax, epsmin = c->h.s02.epsmin, epspl = c->h.s02.epspl;
  double epss0 = c->h.s02.epss0, sigs0 = c->h.s02.sigs0;
  double epsr = c->h.s02.epsr, sigr = c->h.s02.sigr;
  int32_t kon = c->h.s02.kon;
  double sig, e;

  if (kon == 0 || kon == 3) {
    if (fabs(deps) < 10.0 * DBL_EPSILON) {
      t->h.s02.kon = 3;
      t->strain = eps;
      t->stress = sigini;
      t->tangent = E0;
      return;
    }
    epsmax = epsy;
    epsmin = -epsy;
    if (deps < 0.0) {
      kon = 2;
      epss0 = epsmin;
      sigs0 = -Fy;
      epspl = epsmin;
    } else {
      kon = 1;
      epss0 = epsmax;
      sigs0 = Fy;
      epspl = epsmax;
    }
  }

  if (kon == 2 && deps > 0.0) { /* reversal from compression to tension */
    kon = 1;
    epsr = epsP;
    sigr = sigP;
    if (epsP < epsmin) epsmin = epsP;
    const double d1 = (epsmax - epsmin) / (2.0 * (a4 * epsy));
    const double shft = 1.0 + a3 * pow(d1, 0.8);
    epss0 = (Fy * shft - Esh * epsy * shft - sigr + E0 * epsr) / (E0 - Esh);
    sigs0 = Fy * shft + Esh * (epss0 - epsy * shft);
    epspl = epsmax;
  } else if (kon == 1 && deps < 0.0) { /* reversal from tension to compression */
    kon = 2;
    epsr = epsP;
    sigr = sigP;
    if (epsP > epsmax) epsmax = epsP;
    const double d1 = (epsmax - epsmin) / (2.0 * (a2 * epsy));
    const double shft = 1.0 + a1 * pow(d1, 0.8);
    epss0 = (-Fy * shft + Esh * epsy * shft - sigr + E0 * epsr) / (E0 - Esh);
    sigs0 = -Fy * shft + Esh * (epss0 + epsy * shft);
    epspl = epsmin;
  }

  const double xi = fabs((epspl - epss0) / epsy);
  const double R = R0 * (1.0 - (cR1 * xi) / (cR2 + xi));
  const double epsrat = (eps - epsr) / (epss0 - epsr);
  const double dum1 = 1.0 + pow(fabs(epsrat), R);
  const double dum2 = pow(dum1, (1 / R));
  sig = b * epsrat + (1.0 - b) * epsrat / dum2;
  sig = sig * (sigs0 - sigr) + sigr;
  e = b + (1.0 - b) / (dum1 * dum2);
  e = e * (sigs0 - sigr) / (epss0 - epsr);

  t->h.s02.epsmax = epsmax;
  t->h.s02.epsmin = epsmin;
  t->h.s02.epspl = epspl;
  t->h.s02.epss0 = epss0;
  t->h.s02.sigs0 = sigs0;
  t->h.s02.epsr = epsr;
  t->h.s02.sigr = sigr;
  t->h.s02.kon = kon;
  t->strain = eps;
  t->stress = sig;
  t->tangent = e;
}
