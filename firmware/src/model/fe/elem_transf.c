/* elem_transf.c -- 2D geometric transformations of the beam elements, with the
 * semantics and arithmetic of OpenSees LinearCrdTransf2d, PDeltaCrdTransf2d and
 * CorotCrdTransf2d (no rigid joint offsets).  Basic system: v = (axial elongation,
 * rotation at I, rotation at J) relative to the chord; q = (N, M_I, M_J).
 * No heap, no I/O, reentrant. */
#include <math.h>
#include "elem_impl.h"

/* T^T kl T for the block-diagonal rotation T = diag(R, R), R = [c s 0; -s c 0; 0 0 1]
 * (local = T global) */
static void rotate_to_global(double c, double s, const double kl[36], double kg[36]) {
  double tmp[36];
  /* tmp = kl * T: columns 0,1 (and 3,4) mix, 2 and 5 pass */
  for (int i = 0; i < 6; ++i) {
    const double *r = &kl[6 * i];
    tmp[6 * i + 0] = r[0] * c - r[1] * s;
    tmp[6 * i + 1] = r[0] * s + r[1] * c;
    tmp[6 * i + 2] = r[2];
    tmp[6 * i + 3] = r[3] * c - r[4] * s;
    tmp[6 * i + 4] = r[3] * s + r[4] * c;
    tmp[6 * i + 5] = r[5];
  }
  /* kg = T^T * tmp */
  for (int j = 0; j < 6; ++j) {
    kg[0 * 6 + j] = c * tmp[0 * 6 + j] - s * tmp[1 * 6 + j];
    kg[1 * 6 + j] = s * tmp[0 * 6 + j] + c * tmp[1 * 6 + j];
    kg[2 * 6 + j] = tmp[2 * 6 + j];
    kg[3 * 6 + j] = c * tmp[3 * 6 + j] - s * tmp[4 * 6 + j];
    kg[4 * 6 + j] = s * tmp[3 * 6 + j] + c * tmp[4 * 6 + j];
    kg[5 * 6 + j] = tmp[5 * 6 + j];
  }
}

/* kl = Tbl^T kb Tbl for a 3x6 basic-local matrix */
static void basic_to_local(const double Tbl[18], const double kb[9], double kl[36]) {
  double kt[18]; /* kb * Tbl (3x6) */
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 6; ++j)
      kt[6 * i + j] = kb[3 * i] * Tbl[j] + kb[3 * i + 1] * Tbl[6 + j] + kb[3 * i + 2] * Tbl[12 + j];
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      kl[6 * i + j] = Tbl[i] * kt[j] + Tbl[6 + i] * kt[6 + j] + Tbl[12 + i] * kt[12 + j];
}

static void corot_Tbl(double ca, double sa, double Ln, double Tbl[18]) {
  Tbl[0] = -ca;      Tbl[1] = -sa;     Tbl[2] = 0.0; Tbl[3] = ca;      Tbl[4] = sa;       Tbl[5] = 0.0;
  Tbl[6] = -sa / Ln; Tbl[7] = ca / Ln; Tbl[8] = 1.0; Tbl[9] = sa / Ln; Tbl[10] = -ca / Ln; Tbl[11] = 0.0;
  Tbl[12] = -sa / Ln; Tbl[13] = ca / Ln; Tbl[14] = 0.0; Tbl[15] = sa / Ln; Tbl[16] = -ca / Ln; Tbl[17] = 1.0;
}

rths_status rths_fe_transf_basic(const rths_fe_elem *e, const double ug[6], rths_fe_tr *t) {
  const double c = e->c, s = e->s, L = e->L;
  t->ul14 = 0.0;
  t->Ln = L;
  t->ca = 1.0;
  t->sa = 0.0;
  if (e->d.transf == RTHS_FE_TRANSF_COROT) {
    const double ul0 = c * ug[0] + s * ug[1], ul1 = c * ug[1] - s * ug[0], ul2 = ug[2];
    const double ul3 = c * ug[3] + s * ug[4], ul4 = c * ug[4] - s * ug[3], ul5 = ug[5];
    const double Lx = L + (ul3 - ul0), Ly = ul4 - ul1;
    const double Ln = sqrt(Lx * Lx + Ly * Ly);
    if (!(Ln > 0.0)) return RTHS_E_FE_ELEM_GEOM;
    t->Ln = Ln;
    t->ca = Lx / Ln;
    t->sa = Ly / Ln;
    const double alpha = atan2(t->sa, t->ca);
    t->v[0] = Ln - L;
    t->v[1] = ul2 - alpha;
    t->v[2] = ul5 - alpha;
    return RTHS_OK;
  }
  const double oneOverL = 1.0 / L, sl = s * oneOverL, cl = c * oneOverL;
  t->v[0] = -c * ug[0] - s * ug[1] + c * ug[3] + s * ug[4];
  t->v[1] = -sl * ug[0] + cl * ug[1] + ug[2] + sl * ug[3] - cl * ug[4];
  t->v[2] = t->v[1] + ug[5] - ug[2];
  if (e->d.transf == RTHS_FE_TRANSF_PDELTA) {
    const double ul1 = -s * ug[0] + c * ug[1], ul4 = -s * ug[3] + c * ug[4];
    t->ul14 = ul1 - ul4;
  }
  return RTHS_OK;
}

void rths_fe_transf_basic_vel(const rths_fe_elem *e, const double ug[6], const double vg[6],
                              double vb[3]) {
  const double c = e->c, s = e->s, L = e->L;
  if (e->d.transf == RTHS_FE_TRANSF_COROT) { /* CorotCrdTransf2d::getBasicTrialVel */
    const double ul0 = c * ug[0] + s * ug[1], ul1 = c * ug[1] - s * ug[0];
    const double ul3 = c * ug[3] + s * ug[4], ul4 = c * ug[4] - s * ug[3];
    const double Lx = L + (ul3 - ul0), Ly = ul4 - ul1, Ln2 = Lx * Lx + Ly * Ly;
    const double vl0 = c * vg[0] + s * vg[1], vl1 = c * vg[1] - s * vg[0];
    const double vl3 = c * vg[3] + s * vg[4], vl4 = c * vg[4] - s * vg[3];
    const double Lxd = vl3 - vl0, Lyd = vl4 - vl1;
    vb[0] = (Lx * Lxd + Ly * Lyd) / sqrt(Ln2);
    vb[1] = vg[2] - (Lx * Lyd - Ly * Lxd) / Ln2;
    vb[2] = vg[5] + vb[1] - vg[2];
    return;
  }
  const double oneOverL = 1.0 / L, sl = s * oneOverL, cl = c * oneOverL;
  vb[0] = -c * vg[0] - s * vg[1] + c * vg[3] + s * vg[4];
  vb[1] = -sl * vg[0] + cl * vg[1] + vg[2] + sl * vg[3] - cl * vg[4];
  vb[2] = vb[1] + vg[5] - vg[2];
}

void rths_fe_transf_force(const rths_fe_elem *e, const rths_fe_tr *t, const double q[3],
                          double fe[6]) {
  const double c = e->c, s = e->s;
  double pl[6];
  if (e->d.transf == RTHS_FE_TRANSF_COROT) {
    double Tbl[18];
    corot_Tbl(t->ca, t->sa, t->Ln, Tbl);
    for (int j = 0; j < 6; ++j) pl[j] = Tbl[j] * q[0] + Tbl[6 + j] * q[1] + Tbl[12 + j] * q[2];
  } else {
    const double oneOverL = 1.0 / e->L;
    const double V = oneOverL * (q[1] + q[2]);
    pl[0] = -q[0];
    pl[1] = V;
    pl[2] = q[1];
    pl[3] = q[0];
    pl[4] = -V;
    pl[5] = q[2];
    if (e->d.transf == RTHS_FE_TRANSF_PDELTA) { /* leaning-column effect */
      const double NoverL = t->ul14 * q[0] * oneOverL;
      pl[1] += NoverL;
      pl[4] -= NoverL;
    }
  }
  fe[0] = c * pl[0] - s * pl[1];
  fe[1] = s * pl[0] + c * pl[1];
  fe[3] = c * pl[3] - s * pl[4];
  fe[4] = s * pl[3] + c * pl[4];
  fe[2] = pl[2];
  fe[5] = pl[5];
}

/* local stiffness of the linear/P-delta basic system (PDeltaCrdTransf2d's kl) */
static void linear_local(double L, const double kb[9], double kl[36]) {
  const double oneOverL = 1.0 / L;
  const double kb00 = kb[0], kb01 = kb[1], kb02 = kb[2];
  const double kb10 = kb[3], kb11 = kb[4], kb12 = kb[5];
  const double kb20 = kb[6], kb21 = kb[7], kb22 = kb[8];
#define KL(i, j) kl[6 * (i) + (j)]
  KL(0, 0) = kb00;
  KL(1, 0) = -oneOverL * (kb10 + kb20);
  KL(2, 0) = -kb10;
  KL(3, 0) = -kb00;
  KL(4, 0) = -KL(1, 0);
  KL(5, 0) = -kb20;
  KL(0, 1) = -oneOverL * (kb01 + kb02);
  KL(1, 1) = oneOverL * oneOverL * (kb11 + kb12 + kb21 + kb22);
  KL(2, 1) = oneOverL * (kb11 + kb12);
  KL(3, 1) = -KL(0, 1);
  KL(4, 1) = -KL(1, 1);
  KL(5, 1) = oneOverL * (kb21 + kb22);
  KL(0, 2) = -kb01;
  KL(1, 2) = oneOverL * (kb11 + kb21);
  KL(2, 2) = kb11;
  KL(3, 2) = kb01;
  KL(4, 2) = -KL(1, 2);
  KL(5, 2) = kb21;
  for (int i = 0; i < 6; ++i) {
    KL(i, 3) = -KL(i, 0);
    KL(i, 4) = -KL(i, 1);
  }
  KL(0, 5) = -kb02;
  KL(1, 5) = oneOverL * (kb12 + kb22);
  KL(2, 5) = kb12;
  KL(3, 5) = kb02;
  KL(4, 5) = -KL(1, 5);
  KL(5, 5) = kb22;
#undef KL
}

void rths_fe_transf_stiff(const rths_fe_elem *e, const rths_fe_tr *t, const double kb[9],
                          const double q[3], double ke[36]) {
  double kl[36];
  if (e->d.transf == RTHS_FE_TRANSF_COROT) {
    double Tbl[18];
    corot_Tbl(t->ca, t->sa, t->Ln, Tbl);
    basic_to_local(Tbl, kb, kl);
    /* geometric stiffness of the basic-local map (CorotCrdTransf2d::getGeomStiffMatrix) */
    const double s2 = t->sa * t->sa, c2 = t->ca * t->ca, cs = t->sa * t->ca;
    const double a = q[0] / t->Ln, b = (q[1] + q[2]) / (t->Ln * t->Ln);
    const double g0[4] = {s2, -cs, -cs, c2};                           /* (0,0) (0,1) (1,0) (1,1) */
    const double g12[4] = {-2 * cs, c2 - s2, c2 - s2, 2 * cs};
    for (int r = 0; r < 2; ++r)
      for (int cc = 0; cc < 2; ++cc) {
        const double g = g0[2 * r + cc] * a + g12[2 * r + cc] * b;
        kl[6 * r + cc] += g;             /* (r, c) */
        kl[6 * (r + 3) + cc + 3] += g;   /* (r+3, c+3) */
        kl[6 * r + cc + 3] -= g;         /* (r, c+3) */
        kl[6 * (r + 3) + cc] -= g;       /* (r+3, c) */
      }
  } else {
    linear_local(e->L, kb, kl);
    if (e->d.transf == RTHS_FE_TRANSF_PDELTA) {
      const double NoverL = q[0] / e->L;
      kl[6 * 1 + 1] += NoverL;
      kl[6 * 4 + 4] += NoverL;
      kl[6 * 1 + 4] -= NoverL;
      kl[6 * 4 + 1] -= NoverL;
    }
  }
  rotate_to_global(e->c, e->s, kl, ke);
}

void rths_fe_transf_initial_stiff(const rths_fe_elem *e, const double kb[9], double ke[36]) {
  double kl[36];
  linear_local(e->L, kb, kl); /* = corotational T^T kb T at the undeformed chord */
  rotate_to_global(e->c, e->s, kl, ke);
}
