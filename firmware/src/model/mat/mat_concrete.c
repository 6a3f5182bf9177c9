/* mat_concrete.c -- Concrete01: Kent-Scott-Park compressive envelope (parabola to
 * (epsc0, fpc), line to (epsU, fpcu), constant beyond), no tensile strength, unloading
 * and reloading on the Karsan-Jirsa lines; written from OpenSees Concrete01.cpp (same
 * branch structure and arithmetic).  No heap, no I/O, reentrant. */
#include <float.h>
#include <math.h>
#include "mat_impl.h"

typedef struct {
  double fpc, epsc0, fpcu, epscu; /* all <= 0 (compression) */
} c01_par;

static c01_par c01_params(const double *p) {
  c01_par q;
  q.fpc = -fabs(p[RTHS_MAT_C01_FPC]);
  q.epsc0 = -fabs(p[RTHS_MAT_C01_EPSC0]);
  q.fpcu = -fabs(p[RTHS_MAT_C01_FPCU]);
  q.epscu = -fabs(p[RTHS_MAT_C01_EPSU]);
  return q;
}

void rths_mat_concrete01_virgin(const double *p, rths_mat_state *st) {
  const c01_par q = c01_params(p);
  const double Ec0 = 2.0 * q.fpc / q.epsc0;
  st->h.c01.min_strain = 0.0;
  st->h.c01.end_strain = 0.0;
  st->h.c01.unload_slope = Ec0;
  st->strain = 0.0;
  st->stress = 0.0;
  st->tangent = Ec0;
}

/* trial variables of one update (OpenSees T* members) */
typedef struct {
  double strain, stress, tangent, min_strain, end_strain, unload_slope;
} c01_trial;

static void c01_envelope(const c01_par *q, c01_trial *t) {
  if (t->strain > q->epsc0) {
    const double eta = t->strain / q->epsc0;
    t->stress = q->fpc * (2 * eta - eta * eta);
    const double Ec0 = 2.0 * q->fpc / q->epsc0;
    t->tangent = Ec0 * (1.0 - eta);
  } else if (t->strain > q->epscu) {
    t->tangent = (q->fpc - q->fpcu) / (q->epsc0 - q->epscu);
    t->stress = q->fpc + t->tangent * (t->strain - q->epsc0);
  } else {
    t->stress = q->fpcu;
    t->tangent = 0.0;
  }
}

static void c01_unload(const c01_par *q, c01_trial *t) {
  double tempStrain = t->min_strain;
  if (tempStrain < q->epscu) tempStrain = q->epscu;
  const double eta = tempStrain / q->epsc0;
  double ratio = 0.707 * (eta - 2.0) + 0.834;
  if (eta < 2.0) ratio = 0.145 * eta * eta + 0.13 * eta;
  t->end_strain = ratio * q->epsc0;
  const double temp1 = t->min_strain - t->end_strain;
  const double Ec0 = 2.0 * q->fpc / q->epsc0;
  const double temp2 = t->stress / Ec0;
  if (temp1 > -DBL_EPSILON) { /* temp1 should always be negative */
    t->unload_slope = Ec0;
  } else if (temp1 <= temp2) {
    t->end_strain = t->min_strain - temp1;
    t->unload_slope = t->stress / temp1;
  } else {
    t->end_strain = t->min_strain - temp2;
    t->unload_slope = Ec0;
  }
}

static void c01_reload(const c01_par *q, c01_trial *t) {
  if (t->strain <= t->min_strain) {
    t->min_strain = t->strain;
    c01_envelope(q, t);
    c01_unload(q, t);
  } else if (t->strain <= t->end_strain) {
    t->tangent = t->unload_slope;
    t->stress = t->tangent * (t->strain - t->end_strain);
  } else {
    t->stress = 0.0;
    t->tangent = 0.0;
  }
}

void rths_mat_concrete01_trial(const double *p, const rths_mat_state *c, rths_mat_state *t,
                               double strain) {
  const c01_par q = c01_params(p);
  c01_trial T = {c->strain, c->stress, c->tangent, c->h.c01.min_strain, c->h.c01.end_strain,
                 c->h.c01.unload_slope};
  const double dStrain = strain - c->strain;
  if (!(fabs(dStrain) < DBL_EPSILON)) {
    T.strain = strain;
    if (T.strain > 0.0) { /* quick return: no tension */
      T.stress = 0.0;
      T.tangent = 0.0;
    } else {
      const double tempStress = c->stress + T.unload_slope * T.strain - T.unload_slope * c->strain;
      if (strain < c->strain) { /* further into compression */
        c01_reload(&q, &T);
        if (tempStress > T.stress) {
          T.stress = tempStress;
          T.tangent = T.unload_slope;
        }
      } else if (tempStress <= 0.0) { /* towards tension */
        T.stress = tempStress;
        T.tangent = T.unload_slope;
      } else { /* made it into tension */
        T.stress = 0.0;
        T.tangent = 0.0;
      }
    }
  }
  t->h.c01.min_strain = T.min_strain;
  t->h.c01.end_strain = T.end_strain;
  t->h.c01.unload_slope = T.unload_slope;
  t->strain = T.strain;
  t->stress = T.stress;
  t->tangent = T.tangent;
}
