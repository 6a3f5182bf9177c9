/* elem_link.c -- elements made of uniaxial materials along fixed directions: zeroLength
 * (OpenSees ZeroLength), twoNodeLink (TwoNodeLink, 2D, with the shear distance) and
 * truss / corotTruss (Truss, CorotTruss).  Each direction k has a row tz[k] of the basic
 * deformation-displacement map computed at prepare (elem_core.c): deformation d_k = tz[k] . ue,
 * force fe = sum_k tz[k] sigma_k (truss: times A), tangent sum_k E_k tz[k] tz[k]^T.
 * No heap, no I/O, reentrant. */
#include <math.h>
#include <string.h>
#include "elem_impl.h"

static double dot6(const double *a, const double *b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5];
}

static uint32_t n_dirs(const rths_fe_elem *e) {
  return e->d.type == RTHS_FE_TRUSS ? 1u : e->d.n_dir;
}

/* corotational truss (OpenSees CorotTruss, 2D): engineering strain (Ln - L)/L along the
 * deformed chord, tangent A E/L n n^T + A sigma/Ln (I - n n^T) on the translations */
static rths_status corot_truss(const rths_fe_elem *e, const rths_fe_elem_state *c,
                               rths_fe_elem_state *t, const double ue[6], const double ve[6],
                               double dt, double fe[6], double ke[36]) {
  const double L = e->L, A = e->d.A;
  const double dx = L * e->c + (ue[3] - ue[0]), dy = L * e->s + (ue[4] - ue[1]);
  const double Ln = sqrt(dx * dx + dy * dy);
  if (!(Ln > 0.0)) return RTHS_E_FE_ELEM_GEOM;
  const double nx = dx / Ln, ny = dy / Ln;
  const double strain = (Ln - L) / L;
  const double rate = (nx * (ve[3] - ve[0]) + ny * (ve[4] - ve[1])) / L;
  double sig, tan;
  const rths_status s = rths_mat_trial(&e->mats[e->d.mat[0]], &c->slot[0], &t->slot[0], strain,
                                       rate, dt, &sig, &tan);
  if (s != RTHS_OK) return s;
  const double N = A * sig;
  const double r[6] = {-nx, -ny, 0.0, nx, ny, 0.0};
  for (int i = 0; i < 6; ++i) fe[i] = N * r[i];
  t->v[0] = Ln - L;
  t->q[0] = N;
  if (ke) {
    const double ka = A * tan / L, kg = N / Ln;
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) ke[6 * i + j] = (ka - kg) * r[i] * r[j];
    /* + kg (I - n n^T) on each node's translations, with the -/+ coupling */
    const double P[4] = {1.0, 0.0, 0.0, 1.0};
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) {
        const double g = kg * P[2 * a + b];
        ke[6 * a + b] += g;
        ke[6 * (a + 3) + b + 3] += g;
        ke[6 * a + b + 3] -= g;
        ke[6 * (a + 3) + b] -= g;
      }
  }
  return RTHS_OK;
}

rths_status rths_fe_link_trial(const rths_fe_elem *e, const rths_fe_elem_state *c,
                               rths_fe_elem_state *t, const double ue[6], const double ve[6],
                               double dt, double fe[6], double ke[36]) {
  if (e->d.type == RTHS_FE_TRUSS && (e->d.flags & RTHS_FE_COROT_TRUSS))
    return corot_truss(e, c, t, ue, ve, dt, fe, ke);
  const uint32_t nd = n_dirs(e);
  const int truss = (e->d.type == RTHS_FE_TRUSS);
  memset(fe, 0, 6 * sizeof(double));
  if (ke) memset(ke, 0, 36 * sizeof(double));
  for (uint32_t k = 0; k < nd; ++k) {
    const double *r = e->tz[k];
    double strain = dot6(r, ue), rate = dot6(r, ve);
    if (truss) { /* Truss: strain = elongation / L, force = A sigma */
      strain /= e->L;
      rate /= e->L;
    }
    double sig, tan;
    const rths_status s = rths_mat_trial(&e->mats[e->d.mat[k]], &c->slot[k], &t->slot[k], strain,
                                         rate, dt, &sig, &tan);
    if (s != RTHS_OK) return s;
    double f = sig, kk = tan;
    if (truss) {
      f = e->d.A * sig;
      kk = e->d.A * tan / e->L;
    }
    t->v[k] = strain;
    t->q[k] = f;
    for (int i = 0; i < 6; ++i) fe[i] += r[i] * f;
    if (ke)
      for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j) ke[6 * i + j] += r[i] * kk * r[j];
  }
  return RTHS_OK;
}

void rths_fe_link_initial(const rths_fe_elem *e, int damping, double ke[36]) {
  memset(ke, 0, 36 * sizeof(double));
  const uint32_t nd = n_dirs(e);
  const int truss = (e->d.type == RTHS_FE_TRUSS);
  for (uint32_t k = 0; k < nd; ++k) {
    const rths_mat_desc *m = &e->mats[e->d.mat[k]];
    double kk = damping ? rths_mat_initial_damp_tangent(m) : rths_mat_initial_tangent(m);
    if (truss) kk = e->d.A * kk / e->L;
    const double *r = e->tz[k];
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) ke[6 * i + j] += r[i] * kk * r[j];
  }
}
