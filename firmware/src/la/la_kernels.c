/* la_kernels.c -- plain C dense kernels: reentrant, no heap (see la.h). */
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "rths/la.h"

void rths_la_gemv(uint32_t rows, uint32_t cols, double alpha, const double *A, uint32_t lda,
                  const double *x, double beta, double *y) {
  if (beta == 0.0) {
    for (uint32_t i = 0; i < rows; ++i) y[i] = 0.0;
  } else if (beta != 1.0) {
    for (uint32_t i = 0; i < rows; ++i) y[i] *= beta;
  }
  /* Column-oriented axpy form: each y[i] is updated independently, so the compiler
   * vectorizes the inner loop without reassociating any sum. */
  uint32_t j = 0;
  for (; j + 4 <= cols; j += 4) {
    const double *a0 = A + (size_t)j * lda, *a1 = a0 + lda, *a2 = a1 + lda, *a3 = a2 + lda;
    const double x0 = alpha * x[j], x1 = alpha * x[j + 1], x2 = alpha * x[j + 2],
                 x3 = alpha * x[j + 3];
    for (uint32_t i = 0; i < rows; ++i)
      y[i] += a0[i] * x0 + a1[i] * x1 + a2[i] * x2 + a3[i] * x3;
  }
  for (; j < cols; ++j) {
    const double *a = A + (size_t)j * lda;
    const double xj = alpha * x[j];
    for (uint32_t i = 0; i < rows; ++i) y[i] += a[i] * xj;
  }
}

void rths_la_gemm(uint32_t n, const double *A, const double *B, double *C) {
  for (uint32_t j = 0; j < n; ++j)
    rths_la_gemv(n, n, 1.0, A, n, B + (size_t)j * n, 0.0, C + (size_t)j * n);
}

void rths_la_lu_solve(uint32_t n, const double *LU, const int32_t *piv, const double *b,
                      double *x) {
  if (x != b)
    for (uint32_t i = 0; i < n; ++i) x[i] = b[i];
  for (uint32_t k = 0; k < n; ++k) {
    const int32_t p = piv[k];
    if (p != (int32_t)k) {
      const double t = x[k];
      x[k] = x[p];
      x[p] = t;
    }
  }
  /* forward: L unit lower, column oriented */
  for (uint32_t j = 0; j < n; ++j) {
    const double xj = x[j];
    const double *c = LU + (size_t)j * n;
    for (uint32_t i = j + 1; i < n; ++i) x[i] -= c[i] * xj;
  }
  /* backward: U upper */
  for (uint32_t jj = n; jj-- > 0;) {
    const double *c = LU + (size_t)jj * n;
    x[jj] /= c[jj];
    const double xj = x[jj];
    for (uint32_t i = 0; i < jj; ++i) x[i] -= c[i] * xj;
  }
}

void rths_la_axpy(uint32_t n, double alpha, const double *x, double *y) {
  for (uint32_t i = 0; i < n; ++i) y[i] += alpha * x[i];
}

/* Branch-free: Inf / NaN have an all-ones exponent, and adding one exponent unit to
 * the masked exponent carries into bit 63 exactly then; OR over the vector. */
int rths_la_all_finite(uint32_t n, const double *x) {
  const uint64_t E = 0x7ff0000000000000ull, ONE = 0x0010000000000000ull;
  uint64_t bad = 0;
  for (uint32_t i = 0; i < n; ++i) {
    uint64_t w;
    memcpy(&w, x + i, sizeof w);
    bad |= (w & E) + ONE;
  }
  return (bad >> 63) == 0;
}

rths_status rths_la_solve3_spd(const double A[9], const double b[3], double x[3]) {
  const double tr = fabs(A[0]) + fabs(A[4]) + fabs(A[8]);
  const double tiny = 1e-12 * tr;
  if (!(tr > 0.0) || !isfinite(tr)) return RTHS_E_LA_NOT_SPD;
  /* A = L L^T, column-major: A[i + 3j] */
  const double l00sq = A[0];
  if (!(l00sq > tiny)) return RTHS_E_LA_NOT_SPD;
  const double l00 = sqrt(l00sq);
  const double l10 = A[1] / l00, l20 = A[2] / l00;
  const double l11sq = A[4] - l10 * l10;
  if (!(l11sq > tiny)) return RTHS_E_LA_NOT_SPD;
  const double l11 = sqrt(l11sq);
  const double l21 = (A[5] - l20 * l10) / l11;
  const double l22sq = A[8] - l20 * l20 - l21 * l21;
  if (!(l22sq > tiny)) return RTHS_E_LA_NOT_SPD;
  const double l22 = sqrt(l22sq);
  const double y0 = b[0] / l00;
  const double y1 = (b[1] - l10 * y0) / l11;
  const double y2 = (b[2] - l20 * y0 - l21 * y1) / l22;
  x[2] = y2 / l22;
  x[1] = (y1 - l21 * x[2]) / l11;
  x[0] = (y0 - l10 * x[1] - l20 * x[2]) / l00;
  return RTHS_OK;
}
