/*
 * rths/la.h -- dense linear algebra for the firmware, no heap.
 *
 * Storage: every matrix is dense, COLUMN-MAJOR, square n x n with leading dimension
 * n unless stated: element (i, j) is A[i + j * n].  n <= RTHS_MAX_DOF always.
 *
 * Two kinds of functions:
 *  - configuration time (factorizations, inverse, eigenproblem): implemented over Eigen
 *    with fixed capacity and EIGEN_NO_MALLOC (la.cpp).  They use static work storage,
 *    so they are NOT reentrant: call them from one configuration thread only, never
 *    from the tick.
 *  - per-step kernels (gemv, axpy, dot, LU solve): plain C (la_kernels.c), reentrant,
 *    bounded time, safe in the tick.
 */
#ifndef RTHS_LA_H
#define RTHS_LA_H

#include <stdint.h>
#include "rths/limits.h"
#include "rths/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- configuration time (la.cpp, Eigen) ---------------------------------------- */

/* LU with partial pivoting: LU receives the packed factors (unit-lower L below the
 * diagonal, U on and above), piv[k] the row swapped with row k at step k.
 * RTHS_E_LA_SINGULAR if a pivot is below 1e-14 * max|A|. */
RTHS_MUST_CHECK rths_status rths_la_lu_factor(uint32_t n, const double *A, double *LU,
                                             int32_t *piv);

/* Ainv = A^-1 (via LU).  Ainv may alias A. */
RTHS_MUST_CHECK rths_status rths_la_inverse(uint32_t n, const double *A, double *Ainv);

/* Checks that A is symmetric (|a_ij - a_ji| <= 1e-10 max|A|) and positive definite
 * (Cholesky succeeds with positive pivots).  Codes: RTHS_E_LA_NOT_SYMMETRIC,
 * RTHS_E_LA_NOT_SPD, RTHS_E_NONFINITE. */
RTHS_MUST_CHECK rths_status rths_la_check_spd(uint32_t n, const double *A);

/* Symmetric generalized eigenproblem K phi = w2 M phi, M SPD, K symmetric.
 * w2: n eigenvalues ascending (rad^2/s^2 when K in N/m and M in kg).
 * Phi (may be NULL): mass-normalized mode shapes, column k for w2[k] (Phi^T M Phi = I),
 * each with its largest-magnitude entry positive. */
RTHS_MUST_CHECK rths_status rths_la_gen_eig(uint32_t n, const double *K, const double *M,
                                           double *w2, double *Phi);

/* C = A B for n x n matrices (C must not alias A or B). */
void rths_la_gemm(uint32_t n, const double *A, const double *B, double *C);

/* ---- per-step kernels (la_kernels.c, plain C) ------------------------------------ */

/* y = alpha * A x + beta * y, A is rows x cols column-major with leading dim lda.
 * When beta == 0, y is overwritten (NaN in y does not propagate). */
void rths_la_gemv(uint32_t rows, uint32_t cols, double alpha, const double *A, uint32_t lda,
                  const double *x, double beta, double *y);

/* Solve (LU) x = b with the factors from rths_la_lu_factor; x may alias b. */
void rths_la_lu_solve(uint32_t n, const double *LU, const int32_t *piv, const double *b,
                      double *x);

/* y += alpha x */
void rths_la_axpy(uint32_t n, double alpha, const double *x, double *y);

/* 1 when every entry of x[0..n) is finite. */
int rths_la_all_finite(uint32_t n, const double *x);

/* Solve the 3x3 SPD system A x = b by Cholesky (A column-major, 9 entries).
 * RTHS_E_LA_NOT_SPD if a pivot is <= tiny (relative 1e-12 of the trace). */
RTHS_MUST_CHECK rths_status rths_la_solve3_spd(const double A[9], const double b[3],
                                              double x[3]);

#ifdef __cplusplus
}
#endif
#endif /* RTHS_LA_H */
