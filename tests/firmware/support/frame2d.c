/* frame2d.c -- see frame2d.h. */
#include "frame2d.h"

#include <math.h>
#include <string.h>

void frame2d_init(frame2d *f, uint32_t stories, uint32_t bays) {
  memset(f, 0, sizeof *f);
  f->stories = stories;
  f->bays = bays;
  f->h = 3.5;
  f->L = 6.0;
  f->E = 200e9;
  f->Ac = 1.5e-2;
  f->Ic = 5.0e-4;
  f->Ab = 1.0e-2;
  f->Ib = 3.5e-4;
  f->m_node = 2.0e4;
  f->j_node = 50.0;
}

uint32_t frame2d_ndof(const frame2d *f) { return 3u * f->stories * (f->bays + 1u); }

uint32_t frame2d_nelem(const frame2d *f) {
  return f->stories * (f->bays + 1u) + f->stories * f->bays;
}

uint32_t frame2d_dof(const frame2d *f, uint32_t floor, uint32_t line, uint32_t comp) {
  return 3u * ((floor - 1u) * (f->bays + 1u) + line) + comp;
}

/* global 6x6 stiffness of a 2D Euler-Bernoulli element from (x1,y1) to (x2,y2) */
static void beam_k(double E, double A, double I, double dx, double dy, double K[36]) {
  const double L = sqrt(dx * dx + dy * dy), c = dx / L, s = dy / L;
  double k[36] = {0};
  const double ea = E * A / L, a = 12 * E * I / (L * L * L), b = 6 * E * I / (L * L),
               d4 = 4 * E * I / L, d2 = 2 * E * I / L;
#define KL(i, j, v) do { k[(i) * 6 + (j)] = (v); k[(j) * 6 + (i)] = (v); } while (0)
  KL(0, 0, ea); KL(0, 3, -ea); KL(3, 3, ea);
  KL(1, 1, a); KL(1, 2, b); KL(1, 4, -a); KL(1, 5, b);
  KL(2, 2, d4); KL(2, 4, -b); KL(2, 5, d2);
  KL(4, 4, a); KL(4, 5, -b); KL(5, 5, d4);
#undef KL
  double T[36] = {0};
  for (int q = 0; q < 2; ++q) {
    const int o = 3 * q;
    T[(o + 0) * 6 + o + 0] = c;
    T[(o + 0) * 6 + o + 1] = s;
    T[(o + 1) * 6 + o + 0] = -s;
    T[(o + 1) * 6 + o + 1] = c;
    T[(o + 2) * 6 + o + 2] = 1;
  }
  /* K = T^T k T */
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      double sum = 0;
      for (int p = 0; p < 6; ++p)
        for (int q = 0; q < 6; ++q) sum += T[p * 6 + i] * k[p * 6 + q] * T[q * 6 + j];
      K[i * 6 + j] = sum;
    }
}

static uint32_t add_elem(const frame2d *f, const int32_t dofs[6], double A, double I,
                         double dx, double dy, uint32_t cnt, uint32_t cap, uint32_t *ti,
                         uint32_t *tj, double *tv) {
  double K[36];
  beam_k(f->E, A, I, dx, dy, K);
  for (int a = 0; a < 6; ++a)
    for (int b = 0; b < 6; ++b) {
      if (dofs[a] < 0 || dofs[b] < 0 || dofs[a] > dofs[b]) continue;
      if (cnt >= cap) return UINT32_MAX;
      ti[cnt] = (uint32_t)dofs[a];
      tj[cnt] = (uint32_t)dofs[b];
      tv[cnt] = K[a * 6 + b];
      ++cnt;
    }
  return cnt;
}

uint32_t frame2d_stiffness(const frame2d *f, uint32_t cap, uint32_t *ti, uint32_t *tj,
                           double *tv) {
  uint32_t cnt = 0;
  for (uint32_t fl = 1; fl <= f->stories; ++fl)
    for (uint32_t c = 0; c <= f->bays; ++c) {
      int32_t d[6];
      for (uint32_t q = 0; q < 3; ++q) {
        d[q] = (fl == 1) ? -1 : (int32_t)frame2d_dof(f, fl - 1, c, q);
        d[3 + q] = (int32_t)frame2d_dof(f, fl, c, q);
      }
      cnt = add_elem(f, d, f->Ac, f->Ic, 0.0, f->h, cnt, cap, ti, tj, tv);
      if (cnt == UINT32_MAX) return 0;
    }
  for (uint32_t fl = 1; fl <= f->stories; ++fl)
    for (uint32_t c = 0; c < f->bays; ++c) {
      int32_t d[6];
      for (uint32_t q = 0; q < 3; ++q) {
        d[q] = (int32_t)frame2d_dof(f, fl, c, q);
        d[3 + q] = (int32_t)frame2d_dof(f, fl, c + 1, q);
      }
      cnt = add_elem(f, d, f->Ab, f->Ib, f->L, 0.0, cnt, cap, ti, tj, tv);
      if (cnt == UINT32_MAX) return 0;
    }
  return cnt;
}

void frame2d_mass(const frame2d *f, double *m) {
  const uint32_t n = frame2d_ndof(f);
  for (uint32_t i = 0; i < n; ++i) m[i] = (i % 3 == 2) ? f->j_node : f->m_node;
}
