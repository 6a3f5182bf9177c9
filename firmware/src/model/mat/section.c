/* section.c -- 2D fiber sections: fiber generation as OpenSees discretizes `patch rect`,
 * `patch quad` (QuadPatch / QuadCell) and `layer straight` (StraightReinfLayer), and the
 * FiberSection2d response (see rths/fe_section.h, docs/fe.md).  No heap, no I/O;
 * rths_sec_trial is reentrant. */
#include <math.h>
#include <stddef.h>
#include "rths/fe_section.h"

static int fin(double x) { return isfinite(x) != 0; }

#define FAIL(code, msg)  \
  do {                   \
    if (why) *why = msg; \
    return code;         \
  } while (0)

/* area and centroid of a quadrilateral cell (OpenSees QuadCell::getArea /
 * getCentroidPosition, same loops) */
static void quad_cell(const double v[4][2], double *area, double *cy) {
  double a = 0.0;
  for (int i = 0; i < 4; ++i) {
    const int i1 = (i + 1) % 4;
    a += (v[i1][1] - v[i][1]) * (v[i1][0] + v[i][0]);
  }
  a /= 2.0;
  double CGy = 0.0;
  for (int i = 0; i < 4; ++i) {
    const int i1 = (i + 1) % 4;
    const double yi = v[i][0], zi = v[i][1], yi1 = v[i1][0], zi1 = v[i1][1];
    const double dyi = yi1 - yi, dzi = zi1 - zi;
    const double integ = yi * zi + (yi * dzi + zi * dyi) / 2.0 + dyi * dzi / 3.0;
    CGy -= dyi * integ;
  }
  *area = a;
  *cy = CGy / a;
}

rths_status rths_sec_patch_quad(uint32_t mat, uint32_t n_ij, uint32_t n_jk,
                                const double vert[8], rths_sec_fiber *fib, uint32_t cap,
                                uint32_t *n, const char **why) {
  if (!vert || !fib || !n) FAIL(RTHS_E_NULL, "patch: NULL argument");
  for (int k = 0; k < 8; ++k)
    if (!fin(vert[k])) FAIL(RTHS_E_NONFINITE, "patch: a vertex coordinate is NaN or Inf");
  if (n_ij < 1 || n_jk < 1) FAIL(RTHS_E_SEC_PARAM, "patch: numSubdiv must be >= 1");
  if (*n > cap || (uint64_t)n_ij * n_jk > (uint64_t)(cap - *n))
    FAIL(RTHS_E_CAPACITY, "patch: more fibers than the section array holds");
  const double dXi = 2.0 / n_ij, dEta = 2.0 / n_jk;
  const uint32_t n0 = *n;
  uint32_t k = n0;
  for (uint32_t j = 0; j < n_jk; ++j) {
    for (uint32_t i = 0; i < n_ij; ++i) {
      double cv[4][2];
      cv[0][0] = -1.0 + dXi * i;
      cv[0][1] = -1.0 + dEta * j;
      cv[1][0] = -1.0 + dXi * (i + 1);
      cv[1][1] = cv[0][1];
      cv[2][0] = cv[1][0];
      cv[2][1] = -1.0 + dEta * (j + 1);
      cv[3][0] = cv[0][0];
      cv[3][1] = cv[2][1];
      for (int r = 0; r < 4; ++r) { /* bilinear map of the natural corner */
        const double xi = cv[r][0], eta = cv[r][1];
        const double N[4] = {(1.0 - xi) * (1.0 - eta) / 4.0, (1.0 + xi) * (1.0 - eta) / 4.0,
                             (1.0 + xi) * (1.0 + eta) / 4.0, (1.0 - xi) * (1.0 + eta) / 4.0};
        cv[r][0] = 0.0;
        cv[r][1] = 0.0;
        for (int s = 0; s < 4; ++s) {
          cv[r][0] += N[s] * vert[2 * s];
          cv[r][1] += N[s] * vert[2 * s + 1];
        }
      }
      double a, cy;
      quad_cell((const double(*)[2])cv, &a, &cy);
      if (!(a > 0.0) || !fin(cy)) {
        *n = n0;
        FAIL(RTHS_E_SEC_PARAM,
             "patch: cell area <= 0 (vertices must run counter-clockwise in (y, z))");
      }
      fib[k].y = cy;
      fib[k].area = a;
      fib[k].mat = mat;
      fib[k].reserved = 0;
      ++k;
    }
  }
  *n = k;
  return RTHS_OK;
}

rths_status rths_sec_patch_rect(uint32_t mat, uint32_t nfy, uint32_t nfz, double yI, double zI,
                                double yJ, double zJ, rths_sec_fiber *fib, uint32_t cap,
                                uint32_t *n, const char **why) {
  /* OpenSees OPS_RectPatch: I, (yJ, zI), J, (yI, zJ) */
  const double v[8] = {yI, zI, yJ, zI, yJ, zJ, yI, zJ};
  return rths_sec_patch_quad(mat, nfy, nfz, v, fib, cap, n, why);
}

rths_status rths_sec_layer_straight(uint32_t mat, uint32_t n_bars, double area, double yS,
                                    double zS, double yE, double zE, rths_sec_fiber *fib,
                                    uint32_t cap, uint32_t *n, const char **why) {
  (void)zS;
  (void)zE;
  if (!fib || !n) FAIL(RTHS_E_NULL, "layer: NULL argument");
  if (!fin(area) || !fin(yS) || !fin(zS) || !fin(yE) || !fin(zE))
    FAIL(RTHS_E_NONFINITE, "layer: areaFiber or a coordinate is NaN or Inf");
  if (n_bars < 1) FAIL(RTHS_E_SEC_PARAM, "layer: numFiber must be >= 1");
  if (!(area > 0.0)) FAIL(RTHS_E_SEC_PARAM, "layer: areaFiber must be > 0");
  if (*n > cap || n_bars > cap - *n)
    FAIL(RTHS_E_CAPACITY, "layer: more fibers than the section array holds");
  if (n_bars == 1) {
    fib[*n].y = (yS + yE) / 2;
    fib[*n].area = area;
    fib[*n].mat = mat;
    fib[*n].reserved = 0;
    *n += 1;
    return RTHS_OK;
  }
  const double dy = (yE - yS) / (n_bars - 1);
  for (uint32_t i = 0; i < n_bars; ++i) {
    fib[*n + i].y = yS + dy * i;
    fib[*n + i].area = area;
    fib[*n + i].mat = mat;
    fib[*n + i].reserved = 0;
  }
  *n += n_bars;
  return RTHS_OK;
}

rths_status rths_sec_prepare(const rths_sec_fiber *fib, uint32_t n_fib, const rths_mat_desc *mats,
                             uint32_t n_mats, uint32_t flags, rths_sec *sec, const char **why) {
  if (!fib || !mats || !sec) FAIL(RTHS_E_NULL, "section: NULL argument");
  if (n_fib == 0) FAIL(RTHS_E_SEC_FIBERS, "section: no fibers");
  if (n_fib > RTHS_SEC_MAX_FIBERS)
    FAIL(RTHS_E_SEC_FIBERS, "section: more fibers than RTHS_SEC_MAX_FIBERS");
  if (flags & ~RTHS_SEC_NO_CENTROID) FAIL(RTHS_E_SEC_PARAM, "section: unknown flag");
  double ABar = 0.0, QzBar = 0.0;
  for (uint32_t i = 0; i < n_fib; ++i) {
    if (!fin(fib[i].y) || !fin(fib[i].area))
      FAIL(RTHS_E_NONFINITE, "section: fiber y or area is NaN or Inf");
    if (!(fib[i].area > 0.0)) FAIL(RTHS_E_SEC_PARAM, "section: fiber area must be > 0");
    if (fib[i].mat >= n_mats) FAIL(RTHS_E_SEC_MAT, "section: fiber material index out of range");
    const rths_status s = rths_mat_validate(&mats[fib[i].mat], why);
    if (s != RTHS_OK) return s;
    ABar += fib[i].area;
    QzBar += fib[i].y * fib[i].area;
  }
  sec->fib = fib;
  sec->mats = mats;
  sec->n_fib = n_fib;
  sec->n_mats = n_mats;
  sec->flags = flags;
  sec->reserved = 0;
  sec->area = ABar;
  sec->y_bar = (flags & RTHS_SEC_NO_CENTROID) ? 0.0 : QzBar / ABar;
  return RTHS_OK;
}

void rths_sec_init(const rths_sec *sec, rths_mat_state *st) {
  if (!sec || !st) return;
  for (uint32_t i = 0; i < sec->n_fib; ++i)
    if (rths_mat_init(&sec->mats[sec->fib[i].mat], &st[i]) != RTHS_OK) return; /* validated */
}

rths_status rths_sec_trial(const rths_sec *sec, const rths_mat_state *c, rths_mat_state *t,
                           double eps0, double kappa, double rate_eps0, double rate_kappa,
                           double dt, double s[2], double ks[4]) {
  (void)rate_eps0; /* OpenSees FiberSection2d passes no strain rate to its fibers */
  (void)rate_kappa;
  if (!sec || !c || !t || !s) return RTHS_E_NULL;
  if (!fin(eps0) || !fin(kappa)) return RTHS_E_NONFINITE;
  double k0 = 0.0, k1 = 0.0, k3 = 0.0, s0 = 0.0, s1 = 0.0;
  const double yBar = sec->y_bar;
  for (uint32_t i = 0; i < sec->n_fib; ++i) {
    const rths_sec_fiber *f = &sec->fib[i];
    const double y = f->y - yBar, A = f->area;
    const double strain = eps0 - y * kappa;
    double stress, tangent;
    const rths_status st =
        rths_mat_trial(&sec->mats[f->mat], &c[i], &t[i], strain, 0.0, dt, &stress, &tangent);
    if (st != RTHS_OK) return st;
    const double ks0 = tangent * A;
    const double ks1 = ks0 * -y;
    k0 += ks0;
    k1 += ks1;
    k3 += ks1 * -y;
    const double fs0 = stress * A;
    s0 += fs0;
    s1 += fs0 * -y;
  }
  s[0] = s0;
  s[1] = s1;
  if (ks) {
    ks[0] = k0;
    ks[1] = k1;
    ks[2] = k1;
    ks[3] = k3;
  }
  return RTHS_OK;
}

void rths_sec_initial_tangent(const rths_sec *sec, double ks[4]) {
  if (!sec || !ks) return;
  double k0 = 0.0, k1 = 0.0, k3 = 0.0;
  for (uint32_t i = 0; i < sec->n_fib; ++i) {
    const rths_sec_fiber *f = &sec->fib[i];
    const double y = f->y - sec->y_bar, A = f->area;
    const double ks0 = rths_mat_initial_tangent(&sec->mats[f->mat]) * A;
    const double ks1 = ks0 * -y;
    k0 += ks0;
    k1 += ks1;
    k3 += ks1 * -y;
  }
  ks[0] = k0;
  ks[1] = k1;
  ks[2] = k1;
  ks[3] = k3;
}

void rths_sec_commit(const rths_sec *sec, rths_mat_state *committed, const rths_mat_state *trial) {
  if (!sec || !committed || !trial) return;
  for (uint32_t i = 0; i < sec->n_fib; ++i) committed[i] = trial[i];
}
