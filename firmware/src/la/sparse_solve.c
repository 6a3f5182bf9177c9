/* sparse_solve.c -- per-step supernodal triangular solves x = (L L^T)^-1 b
 * (rths/sparse.h).  Reentrant, no heap, bounded: the work is fixed by the symbolic
 * factor.
 *
 * Block of supernode J (columns f..l-1, nc = l - f, nr rows below, nt = nc + nr):
 * column-major nt x nc, entry (i, j) at B[i + j nt]; rows 0..nc-1 are the diagonal block
 * (lower part used, its diagonal holds 1/L_jj), rows nc.. are the rows rows[] below.
 * A contiguous buffer t = [x_f .. x_{l-1}, x_rows...] makes every column operation one
 * contiguous axpy (forward) or dot product (backward), four columns per pass; the rows
 * below are padded to a multiple of RTHS_SP_PAD (dummy row n, zero values) and the
 * partial column group goes first, so every pass is whole SIMD vectors. */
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

/* Column groups of G (1..4) columns j .. j+G-1 of a block B (height nt) on the block
 * buffer t = [the block's unknowns; its rows below].  The partial group (nc mod 4
 * columns) comes first, so with the rows below padded to a multiple of 4 every segment
 * [j+G, nt) has a length that is a multiple of 4: whole vectors, no scalar tail. */
static inline __attribute__((always_inline)) void fwd_group(double *restrict t,
                                                            const double *restrict B,
                                                            uint32_t nt, uint32_t j,
                                                            const int G) {
  const double *c[4];
  double sv[4];
#pragma GCC unroll 4
  for (int k = 0; k < G; ++k) c[k] = B + (size_t)(j + (uint32_t)k) * nt;
#pragma GCC unroll 4
  for (int k = 0; k < G; ++k) {
    double r = t[j + (uint32_t)k];
#pragma GCC unroll 4
    for (int q = 0; q < k; ++q) r -= c[q][j + (uint32_t)k] * sv[q];
    sv[k] = r * c[k][j + (uint32_t)k];
    t[j + (uint32_t)k] = sv[k];
  }
  vd v[4];
#pragma GCC unroll 4
  for (int k = 0; k < G; ++k) v[k] = vset(sv[k]);
  for (uint32_t i = j + (uint32_t)G; i < nt; i += VW) {
    vd x = vld(t + i);
#pragma GCC unroll 4
    for (int k = 0; k < G; ++k) x = vfnma(vld(c[k] + i), v[k], x);
    vst(t + i, x);
  }
}

static inline __attribute__((always_inline)) void bwd_group(double *restrict t,
                                                            const double *restrict B,
                                                            uint32_t nt, uint32_t j,
                                                            const int G) {
  const double *c[4];
#pragma GCC unroll 4
  for (int k = 0; k < G; ++k) c[k] = B + (size_t)(j + (uint32_t)k) * nt;
  vd a[4];
#pragma GCC unroll 4
  for (int k = 0; k < G; ++k) a[k] = vset(0.0);
  for (uint32_t i = j + (uint32_t)G; i < nt; i += VW) {
    const vd x = vld(t + i);
#pragma GCC unroll 4
    for (int k = 0; k < G; ++k) a[k] = vfma(vld(c[k] + i), x, a[k]);
  }
#pragma GCC unroll 4
  for (int k = G - 1; k >= 0; --k) {
    double r = t[j + (uint32_t)k] - hsum(a[k]);
#pragma GCC unroll 4
    for (int q = k + 1; q < G; ++q) r -= c[k][j + (uint32_t)q] * t[j + (uint32_t)q];
    t[j + (uint32_t)k] = r * c[k][j + (uint32_t)k];
  }
}

void rths_la_sp_solve(const rths_la_sp_sym *sym, const double *val, const double *b,
                      double *x, double *work) {
  const uint32_t n = sym->n, ns = sym->ns;
  /* y[0..n) the solution being built, y[n] the dummy row (stays 0), t the block buffer */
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
    const uint32_t r0 = srow[J], nr = srow[J + 1] - r0, nt = nc + nr;
    const double *restrict B = val + sval[J];
    const uint32_t *restrict rw = rows + r0;
    for (uint32_t k = 0; k < nc; ++k) t[k] = y[f + k];
    for (uint32_t k = nc; k < nt; ++k) t[k] = 0.0;
    const uint32_t r = nc & 3u;
    switch (r) {
      case 3: fwd_group(t, B, nt, 0, 3); break;
      case 2: fwd_group(t, B, nt, 0, 2); break;
      case 1: fwd_group(t, B, nt, 0, 1); break;
      default: break;
    }
    for (uint32_t j = r; j < nc; j += 4) fwd_group(t, B, nt, j, 4);
    for (uint32_t k = 0; k < nc; ++k) y[f + k] = t[k];
    const double *restrict tb = t + nc;
    for (uint32_t k = 0; k < nr; k += 4) {
      y[rw[k]] += tb[k];
      y[rw[k + 1]] += tb[k + 1];
      y[rw[k + 2]] += tb[k + 2];
      y[rw[k + 3]] += tb[k + 3];
    }
    y[n] = 0.0;
  }
  /* backward: L^T x = y */
  for (uint32_t J = ns; J-- > 0;) {
    const uint32_t f = first[J], nc = first[J + 1] - f;
    const uint32_t r0 = srow[J], nr = srow[J + 1] - r0, nt = nc + nr;
    const double *restrict B = val + sval[J];
    const uint32_t *restrict rw = rows + r0;
    for (uint32_t k = 0; k < nc; ++k) t[k] = y[f + k];
    double *restrict tb = t + nc;
    for (uint32_t k = 0; k < nr; k += 4) {
      tb[k] = y[rw[k]];
      tb[k + 1] = y[rw[k + 1]];
      tb[k + 2] = y[rw[k + 2]];
      tb[k + 3] = y[rw[k + 3]];
    }
    const uint32_t r = nc & 3u;
    for (uint32_t j = nc; j >= r + 4; j -= 4) bwd_group(t, B, nt, j - 4, 4);
    switch (r) {
      case 3: bwd_group(t, B, nt, 0, 3); break;
      case 2: bwd_group(t, B, nt, 0, 2); break;
      case 1: bwd_group(t, B, nt, 0, 1); break;
      default: break;
    }
    for (uint32_t k = 0; k < nc; ++k) y[f + k] = t[k];
  }
  if (sym->identity)
    memcpy(x, y, sizeof(double) * n);
  else
    for (uint32_t k = 0; k < n; ++k) x[sym->perm[k]] = y[k];
}

size_t rths_la_sp_solve_bytes(const rths_la_sp_sym *sym) {
  return (size_t)(2 * sym->n_val * sizeof(double) + 2 * (uint64_t)sym->n_rows * sizeof(uint32_t));
}
