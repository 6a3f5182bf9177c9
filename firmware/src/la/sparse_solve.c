/* sparse_solve.c -- per-step supernodal triangular solves x = (L L^T)^-1 b
 * (rths/sparse.h).  Reentrant, no heap, bounded: the work is fixed by the symbolic
 * factor.
 *
 * Block of supernode J (columns f..l-1, nc = l - f, nr rows below, nt = nc + nr):
 * column-major nt x nc, entry (i, j) at B[i + j nt]; rows 0..nc-1 are the diagonal block
 * (lower part used, upper part zero), rows nc.. are the rows rows[] below.  The factor
 * stores each block in partitioned-inverse form [L_JJ^-1; L_RJ L_JJ^-1]
 * (sparse_factor.c), so that forward and backward are one matrix-vector product per block
 * with independent outputs.  The block's unknowns are worked on in place in y; the rows
 * below, padded to a multiple of RTHS_SP_PAD (dummy row n, zero values), go through a
 * buffer or straight to y; the partial column group sits at columns 0..r-1, so every
 * pass is whole SIMD vectors. */
#include <string.h>

#include "rths/sparse.h"

#if !defined(__GNUC__)
#error "sparse_solve.c needs GCC vector extensions (gcc or clang)"
#endif
#if defined(__AVX__)
#define VW 4
typedef double vd __attribute__((vector_size(32)));
#else
#define VW 2
typedef double vd __attribute__((vector_size(16)));
#endif
#if defined(__FMA__) && defined(__AVX__)
#include <immintrin.h>
/* a*b + c and c - a*b with one rounding (-std=c11 turns off contraction) */
static inline vd vfma(vd a, vd b, vd c) { return (vd)_mm256_fmadd_pd((__m256d)a, (__m256d)b, (__m256d)c); }
static inline vd vfnma(vd a, vd b, vd c) { return (vd)_mm256_fnmadd_pd((__m256d)a, (__m256d)b, (__m256d)c); }
#else
static inline vd vfma(vd a, vd b, vd c) { return a * b + c; }
static inline vd vfnma(vd a, vd b, vd c) { return c - a * b; }
#endif

static inline vd vld(const double *p) {
  vd r;
  memcpy(&r, p, sizeof r);
  return r;
}
static inline void vst(double *p, vd x) { memcpy(p, &x, sizeof x); }
static inline vd vset(double s) {
  vd r;
  for (int k = 0; k < VW; ++k) r[k] = s;
  return r;
}
static inline double hsum(vd x) {
  double s = 0.0;
  for (int k = 0; k < VW; ++k) s += x[k];
  return s;
}

/* Column groups of G (1..4) columns j .. j+G-1 of a block B (column-major, height
 * nt = nc + nr).  The blocks are in partitioned-inverse form (sparse_factor.c): [X; W]
 * with X = L_JJ^-1, W = L_RJ X, so inside a block every output is an independent sum of
 * products of the inputs (no triangular recurrence).  The block's own unknowns are
 * worked on in place in y (d = y + f); the rows below go through a buffer tb (nr) or
 * straight to y.  With the rows below padded to a multiple of 4 and the partial group
 * (nc mod 4 columns) at columns 0..r-1, every segment [j+G, nc) and [nc, nt) is whole
 * vectors, no scalar tail.
 *
 * Forward (groups right to left): a group reads its inputs s_k = d[j+k] (untouched so
 * far: the groups to its right write rows >= their own first column only), sets its
 * triangle rows d[j+k] = sum_{q<=k} X[j+k][j+q] s_q, adds its columns times s to the
 * rows of d below its triangle, and to the rows below the block: MODE 0 stores them in
 * tb (first group of several), 1 adds to tb, 2 subtracts tb + its part from y[rw]
 * (last group of several), 3 subtracts its part from y[rw] (the only group). */
static inline __attribute__((always_inline)) void fwd_group(double *restrict d,
                                                            double *restrict tb,
                                                            double *restrict y,
                                                            const uint32_t *restrict rw,
                                                            const double *restrict B,
                                                            uint32_t nc, uint32_t nt,
                                                            uint32_t j, const int G,
                                                            const int MODE) {
  const double *c[8];
  double sv[8];
#pragma GCC unroll 8
  for (int k = 0; k < G; ++k) {
    c[k] = B + (size_t)(j + (uint32_t)k) * nt;
    sv[k] = d[j + (uint32_t)k];
  }
#pragma GCC unroll 8
  for (int k = 0; k < G; ++k) {
    double r = c[0][j + (uint32_t)k] * sv[0];
#pragma GCC unroll 8
    for (int q = 1; q <= k; ++q) r += c[q][j + (uint32_t)k] * sv[q];
    d[j + (uint32_t)k] = r;
  }
  vd v[8];
#pragma GCC unroll 8
  for (int k = 0; k < G; ++k) v[k] = vset(sv[k]);
  for (uint32_t i = j + (uint32_t)G; i < nc; i += VW) {
    vd x = vld(d + i);
#pragma GCC unroll 8
    for (int k = 0; k < G; ++k) x = vfma(vld(c[k] + i), v[k], x);
    vst(d + i, x);
  }
  for (uint32_t i = nc; i < nt; i += VW) {
    const uint32_t b = i - nc;
    vd x = (MODE == 0 || MODE == 3) ? vset(0.0) : vld(tb + b);
#pragma GCC unroll 8
    for (int k = 0; k < G; ++k) x = vfma(vld(c[k] + i), v[k], x);
    if (MODE <= 1) {
      vst(tb + b, x);
    } else {
#pragma GCC unroll 8
      for (int q = 0; q < VW; ++q) y[rw[b + (uint32_t)q]] -= x[q];
    }
  }
}

/* Backward (groups left to right): on entry d = y_J, tb = -x_R.  Column j's output is
 * the dot product of column j (rows >= j) with [d; tb], so a group reads rows >= j only
 * and writes its own rows after its dot products. */
static inline __attribute__((always_inline)) void bwd_group(double *restrict d,
                                                            const double *restrict tb,
                                                            const double *restrict y,
                                                            const uint32_t *restrict rw,
                                                            const double *restrict B,
                                                            uint32_t nc, uint32_t nt,
                                                            uint32_t j, const int G,
                                                            const int GATHER) {
  const double *c[8];
#pragma GCC unroll 8
  for (int k = 0; k < G; ++k) c[k] = B + (size_t)(j + (uint32_t)k) * nt;
  vd a[8];
#pragma GCC unroll 8
  for (int k = 0; k < G; ++k) a[k] = vset(0.0);
  for (uint32_t i = j + (uint32_t)G; i < nc; i += VW) {
    const vd x = vld(d + i);
#pragma GCC unroll 8
    for (int k = 0; k < G; ++k) a[k] = vfma(vld(c[k] + i), x, a[k]);
  }
  for (uint32_t i = nc; i < nt; i += VW) {
    vd x;
    if (GATHER) { /* the only group: -x_R straight from y */
#pragma GCC unroll 8
      for (int q = 0; q < VW; ++q) x[q] = -y[rw[i - nc + (uint32_t)q]];
    } else {
      x = vld(tb + (i - nc));
    }
#pragma GCC unroll 8
    for (int k = 0; k < G; ++k) a[k] = vfma(vld(c[k] + i), x, a[k]);
  }
  double r[8];
#pragma GCC unroll 8
  for (int k = 0; k < G; ++k) {
    double s = hsum(a[k]);
#pragma GCC unroll 8
    for (int q = G - 1; q >= k; --q) s += c[k][j + (uint32_t)q] * d[j + (uint32_t)q];
    r[k] = s;
  }
#pragma GCC unroll 8
  for (int k = 0; k < G; ++k) d[j + (uint32_t)k] = r[k];
}

/* one group of width w (1..8): forward in the given mode, backward */
#define FWD_CASE(W) \
  case W: fwd_group(d, tb, y, rw, B, nc, nt, j, W, MODE); break;
static inline __attribute__((always_inline)) void fwd_w(double *restrict d, double *restrict tb,
                                                        double *restrict y,
                                                        const uint32_t *restrict rw,
                                                        const double *restrict B, uint32_t nc,
                                                        uint32_t nt, uint32_t j, uint32_t w,
                                                        const int MODE) {
  switch (w) {
    FWD_CASE(8) FWD_CASE(7) FWD_CASE(6) FWD_CASE(5) FWD_CASE(4) FWD_CASE(3) FWD_CASE(2)
    default: fwd_group(d, tb, y, rw, B, nc, nt, j, 1, MODE); break;
  }
}
#define BWD_CASE(W) \
  case W: bwd_group(d, tb, y, rw, B, nc, nt, j, W, GATHER); break;
static inline __attribute__((always_inline)) void bwd_w(double *restrict d,
                                                        const double *restrict tb,
                                                        const double *restrict y,
                                                        const uint32_t *restrict rw,
                                                        const double *restrict B, uint32_t nc,
                                                        uint32_t nt, uint32_t j, uint32_t w,
                                                        const int GATHER) {
  switch (w) {
    BWD_CASE(8) BWD_CASE(7) BWD_CASE(6) BWD_CASE(5) BWD_CASE(4) BWD_CASE(3) BWD_CASE(2)
    default: bwd_group(d, tb, y, rw, B, nc, nt, j, 1, GATHER); break;
  }
}

/* column-group widths of the forward and backward passes (4 or 8) */
#ifndef FW
#define FW 4u
#endif
#ifndef BW
#define BW 4u
#endif

void rths_la_sp_solve(const rths_la_sp_sym *sym, const double *val, const double *b,
                      double *x, double *work) {
  const uint32_t n = sym->n, ns = sym->ns;
  /* y[0..n) the solution being built, y[n] the dummy row (stays 0), t the rows below */
  double *restrict y = work, *restrict t = work + n + 1;
  if (sym->identity)
    memcpy(y, b, sizeof(double) * n);
  else
    for (uint32_t k = 0; k < n; ++k) y[k] = b[sym->perm[k]];
  y[n] = 0.0;
  const uint32_t *restrict first = sym->sn_first, *restrict srow = sym->sn_row,
                           *restrict sval = sym->sn_val, *restrict rows = sym->rows;
  /* forward: L y = b */
  for (uint32_t J = 0; J < ns; ++J) {
    const uint32_t f = first[J], nc = first[J + 1] - f;
    const uint32_t r0 = srow[J], nt = nc + (srow[J + 1] - r0);
    const double *restrict B = val + sval[J];
    const uint32_t *restrict rw = rows + r0;
    double *restrict d = y + f;
    const uint32_t r = nc & (FW - 1u);
    /* groups right to left: [nc-FW, nc), ..., [r, r+FW), then [0, r) */
    if (nc <= FW) {
      fwd_w(d, t, y, rw, B, nc, nt, 0, nc, 3);
    } else {
      uint32_t j = nc - FW;
      fwd_group(d, t, y, rw, B, nc, nt, j, FW, 0);
      while (j >= r + FW) {
        j -= FW;
        if (j == 0)
          fwd_group(d, t, y, rw, B, nc, nt, 0, FW, 2);
        else
          fwd_group(d, t, y, rw, B, nc, nt, j, FW, 1);
      }
      if (r) fwd_w(d, t, y, rw, B, nc, nt, 0, r, 2);
    }
    y[n] = 0.0;
  }
  /* backward: L^T x = y */
  for (uint32_t J = ns; J-- > 0;) {
    const uint32_t f = first[J], nc = first[J + 1] - f;
    const uint32_t r0 = srow[J], nr = srow[J + 1] - r0, nt = nc + nr;
    const double *restrict B = val + sval[J];
    const uint32_t *restrict rw = rows + r0;
    double *restrict d = y + f;
    if (nc <= BW) {
      bwd_w(d, t, y, rw, B, nc, nt, 0, nc, 1);
      continue;
    }
    for (uint32_t k = 0; k < nr; k += 4) {
      t[k] = -y[rw[k]];
      t[k + 1] = -y[rw[k + 1]];
      t[k + 2] = -y[rw[k + 2]];
      t[k + 3] = -y[rw[k + 3]];
    }
    const uint32_t r = nc & (BW - 1u);
    if (r) bwd_w(d, t, y, rw, B, nc, nt, 0, r, 0);
    for (uint32_t j = r; j < nc; j += BW) bwd_group(d, t, y, rw, B, nc, nt, j, BW, 0);
  }
  if (sym->identity)
    memcpy(x, y, sizeof(double) * n);
  else
    for (uint32_t k = 0; k < n; ++k) x[sym->perm[k]] = y[k];
}

size_t rths_la_sp_solve_bytes(const rths_la_sp_sym *sym) {
  return (size_t)(2 * sym->n_val * sizeof(double) + 2 * (uint64_t)sym->n_rows * sizeof(uint32_t));
}
