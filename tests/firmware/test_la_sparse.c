/* test_la_sparse.c -- sparse CSR assembly, orderings, supernodal Cholesky and solve
 * (rths/sparse.h) against dense LU (la.h) and by residuals on frames assembled from
 * theory (support/frame2d.c); refusals of bad patterns and singular matrices; no heap
 * in the per-step kernels. */
#include <stdlib.h>
#include <string.h>

#include "alloc_hook.h"
#include "frame2d.h"
#include "testutil.h"
#include "rths/la.h"
#include "rths/sparse.h"

/* a solve is backward stable: residual / (|A| |x|) is a few eps */
#define TOL_RESIDUAL 1e-14
/* dense LU and sparse Cholesky agree to the conditioning of P = M + dt^2/4 K (~1e3) */
#define TOL_DENSE 1e-12

#define TCAP 600000
static uint32_t ti[TCAP], tj[TCAP];
static double tv[TCAP];
static uint32_t bptr[RTHS_SP_MAX_N + 1], bind[RTHS_SP_MAX_NNZ];
static double bval[RTHS_SP_MAX_NNZ];
static rths_la_csr_buf buf = {0, 0, RTHS_SP_MAX_N, RTHS_SP_MAX_NNZ, bptr, bind, bval};
static rths_la_sp_sym sym;
static double Lv[RTHS_SP_MAX_FACTOR];
static double bvec[RTHS_SP_MAX_N], xvec[RTHS_SP_MAX_N], rvec[RTHS_SP_MAX_N],
    work[2 * RTHS_SP_MAX_N + 8], mass[RTHS_SP_MAX_N];
static double Ad[256 * 256], LU[256 * 256], xd[256];
static int32_t piv[256];

/* P = M + c K of an S x B frame into buf */
static rths_la_csr frame_P(uint32_t S, uint32_t B, double c) {
  frame2d f;
  frame2d_init(&f, S, B);
  const uint32_t n = frame2d_ndof(&f);
  uint32_t nt = frame2d_stiffness(&f, TCAP, ti, tj, tv);
  assert_true(nt > 0);
  for (uint32_t k = 0; k < nt; ++k) tv[k] *= c;
  frame2d_mass(&f, mass);
  for (uint32_t i = 0; i < n; ++i) {
    ti[nt] = tj[nt] = i;
    tv[nt++] = mass[i];
  }
  assert_ok(rths_la_csr_from_triplets(&buf, n, nt, ti, tj, tv, 1));
  return rths_la_csr_view(&buf);
}

static double rel_residual(const rths_la_csr *A, const double *x, const double *b) {
  rths_la_csr_gemv(A, x, rvec, 0);
  double e = 0.0, am = 0.0, xm = 0.0;
  for (uint32_t i = 0; i < A->n; ++i) {
    e = fmax(e, fabs(rvec[i] - b[i]));
    xm = fmax(xm, fabs(x[i]));
  }
  for (uint32_t p = 0; p < A->nnz; ++p) am = fmax(am, fabs(A->val[p]));
  return e / (am * xm);
}

static void test_triplets_sum_and_mirror(void **st) {
  (void)st;
  /* [[4, 1, 0], [1, 5, 2], [0, 2, 6]] from upper triplets with a duplicate */
  const uint32_t i[] = {0, 0, 1, 1, 2, 0};
  const uint32_t j[] = {0, 1, 1, 2, 2, 0};
  const double v[] = {3, 1, 5, 2, 6, 1};
  assert_ok(rths_la_csr_from_triplets(&buf, 3, 6, i, j, v, 1));
  assert_int_equal(buf.nnz, 7);
  const uint32_t eptr[] = {0, 2, 5, 7}, eind[] = {0, 1, 0, 1, 2, 1, 2};
  const double ev[] = {4, 1, 1, 5, 2, 2, 6};
  for (int k = 0; k < 4; ++k) assert_int_equal(bptr[k], eptr[k]);
  for (int k = 0; k < 7; ++k) {
    assert_int_equal(bind[k], eind[k]);
    assert_close(bval[k], ev[k], 0.0);
  }
  const rths_la_csr A = rths_la_csr_view(&buf);
  assert_ok(rths_la_csr_check(&A, 1));
  /* lincomb 2A - A = A */
  static uint32_t p2[4], i2[16];
  static double v2[16];
  rths_la_csr_buf o = {0, 0, 3, 16, p2, i2, v2};
  const rths_la_csr *terms[2] = {&A, &A};
  const double c[2] = {2.0, -1.0};
  assert_ok(rths_la_csr_lincomb(&o, 2, c, terms));
  assert_int_equal(o.nnz, 7);
  for (int k = 0; k < 7; ++k) assert_close(v2[k], ev[k], 0.0);
  /* refusals */
  const uint32_t bad_i[] = {3};
  assert_int_equal(rths_la_csr_from_triplets(&buf, 3, 1, bad_i, j, v, 1), RTHS_E_RANGE);
  const double nan_v[] = {NAN};
  assert_int_equal(rths_la_csr_from_triplets(&buf, 3, 1, i, j, nan_v, 1), RTHS_E_NONFINITE);
  assert_int_equal(rths_la_csr_from_triplets(&buf, RTHS_SP_MAX_N + 1, 0, i, j, v, 1),
                   RTHS_E_CAPACITY);
}

/* every ordering, factor and solve of an 8 x 8 frame (216 DOF) equals dense LU */
static void test_frame_vs_dense_all_orders(void **st) {
  (void)st;
  const double dt = 1.0 / 1024;
  const rths_la_csr A = frame_P(8, 8, 0.25 * dt * dt); /* 216 DOF */
  const uint32_t n = A.n;
  assert_true(n <= 256);
  memset(Ad, 0, sizeof Ad);
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t p = A.ptr[i]; p < A.ptr[i + 1]; ++p) Ad[i + (size_t)A.ind[p] * n] = A.val[p];
  assert_ok(rths_la_lu_factor(n, Ad, LU, piv));
  for (uint32_t i = 0; i < n; ++i) bvec[i] = sin(0.37 * i) + 0.1 * (i % 3);
  rths_la_lu_solve(n, LU, piv, bvec, xd);
  double xm = 0.0;
  for (uint32_t i = 0; i < n; ++i) xm = fmax(xm, fabs(xd[i]));
  for (uint32_t o = RTHS_LA_ORDER_AUTO; o <= RTHS_LA_ORDER_ND; ++o) {
    rths_la_sp_report rep;
    assert_ok(rths_la_sp_analyze(&sym, &A, o, &rep));
    if (o != RTHS_LA_ORDER_AUTO) assert_int_equal(sym.order, o);
    assert_true(sym.nnz_l <= sym.n_val && sym.n_val <= sym.n_alloc);
    uint32_t bad = 0;
    assert_ok(rths_la_sp_factor(&sym, &A, Lv, RTHS_SP_MAX_FACTOR, &bad));
    rths_la_sp_solve(&sym, Lv, bvec, xvec, work);
    double e = 0.0;
    for (uint32_t i = 0; i < n; ++i) e = fmax(e, fabs(xvec[i] - xd[i]));
    assert_true(e <= TOL_DENSE * xm);
    assert_true(rel_residual(&A, xvec, bvec) <= TOL_RESIDUAL);
    /* x may alias b */
    memcpy(rvec, bvec, sizeof(double) * n);
    rths_la_sp_solve(&sym, Lv, rvec, rvec, work);
    for (uint32_t i = 0; i < n; ++i) assert_close(rvec[i], xvec[i], 0.0);
  }
}

/* the 7320-DOF frame of ALGORITHMS.md 2.6: nested dissection fill vs RCM and the
 * natural order, and the solve's residual */
static void test_frame_7320_fill_and_residual(void **st) {
  (void)st;
  const double dt = 1.0 / 1024;
  const rths_la_csr A = frame_P(40, 60, 0.25 * dt * dt);
  assert_int_equal(A.n, 7320);
  rths_la_sp_report rep;
  assert_ok(rths_la_sp_analyze(&sym, &A, RTHS_LA_ORDER_AUTO, &rep));
  print_message("7320 DOF: nnz(L) natural %llu, RCM %llu (ALGORITHMS.md 2.6: 713k), ND %llu "
                "(CHOLMOD AMD: 312,468); chosen %u, %u supernodes, %llu stored\n",
                (unsigned long long)rep.nnz_l[1], (unsigned long long)rep.nnz_l[2],
                (unsigned long long)rep.nnz_l[3], sym.order, sym.ns,
                (unsigned long long)sym.n_val);
  assert_int_equal(sym.order, RTHS_LA_ORDER_ND);
  assert_int_equal(rep.n_super, 2440); /* one vertex per free node */
  /* RCM's profile of a 40 x 61-node grid is about n * 97 (ALGORITHMS.md 2.6: 713k) */
  assert_true(rep.nnz_l[2] > 690000 && rep.nnz_l[2] < 740000);
  /* nested dissection within 5 % of AMD (312,468) */
  assert_true(rep.nnz_l[3] < 1.05 * 312468);
  assert_true(rep.nnz_l[1] > rep.nnz_l[2]);
  uint32_t bad = 0;
  assert_ok(rths_la_sp_factor(&sym, &A, Lv, RTHS_SP_MAX_FACTOR, &bad));
  for (uint32_t i = 0; i < A.n; ++i) bvec[i] = cos(0.011 * i) * (1.0 + (i % 3));
  rths_la_sp_solve(&sym, Lv, bvec, xvec, work);
  assert_true(rel_residual(&A, xvec, bvec) <= TOL_RESIDUAL);
}

/* a free-free chain (singular) and a negative diagonal are refused with the column */
static void test_singular_and_indefinite_refused(void **st) {
  (void)st;
  const uint32_t n = 50;
  uint32_t nt = 0;
  for (uint32_t i = 0; i < n; ++i) {
    ti[nt] = tj[nt] = i;
    tv[nt++] = (i == 0 || i == n - 1) ? 1.0 : 2.0;
    if (i + 1 < n) {
      ti[nt] = i;
      tj[nt] = i + 1;
      tv[nt++] = -1.0;
    }
  }
  assert_ok(rths_la_csr_from_triplets(&buf, n, nt, ti, tj, tv, 1));
  rths_la_csr A = rths_la_csr_view(&buf);
  for (uint32_t o = RTHS_LA_ORDER_NATURAL; o <= RTHS_LA_ORDER_ND; ++o) {
    assert_ok(rths_la_sp_analyze(&sym, &A, o, NULL));
    uint32_t bad = UINT32_MAX;
    assert_int_equal(rths_la_sp_factor(&sym, &A, Lv, RTHS_SP_MAX_FACTOR, &bad),
                     RTHS_E_LA_NOT_SPD);
    assert_true(bad < n);
  }
  /* grounded chain is SPD; then a negative diagonal at equation 17 */
  bval[0] = 2.0;
  assert_ok(rths_la_sp_analyze(&sym, &A, RTHS_LA_ORDER_NATURAL, NULL));
  assert_ok(rths_la_sp_factor(&sym, &A, Lv, RTHS_SP_MAX_FACTOR, NULL));
  for (uint32_t p = bptr[17]; p < bptr[18]; ++p)
    if (bind[p] == 17) bval[p] = -2.0;
  uint32_t bad = 0;
  assert_int_equal(rths_la_sp_factor(&sym, &A, Lv, RTHS_SP_MAX_FACTOR, &bad), RTHS_E_LA_NOT_SPD);
  assert_int_equal(bad, 17);
  /* capacity of the value array */
  assert_int_equal(rths_la_sp_factor(&sym, &A, Lv, 3, NULL), RTHS_E_CAPACITY);
}

static void test_bad_patterns_refused(void **st) {
  (void)st;
  /* missing diagonal */
  const uint32_t i1[] = {0, 0, 2}, j1[] = {0, 1, 2};
  const double v1[] = {1, 0.1, 1};
  assert_ok(rths_la_csr_from_triplets(&buf, 3, 3, i1, j1, v1, 1));
  rths_la_csr A = rths_la_csr_view(&buf);
  rths_la_sp_sym *keep = &sym;
  const uint32_t n_before = sym.n;
  assert_int_equal(rths_la_sp_analyze(keep, &A, RTHS_LA_ORDER_AUTO, NULL), RTHS_E_LA_PATTERN);
  assert_int_equal(sym.n, n_before); /* unchanged */
  /* structurally unsymmetric */
  const uint32_t i2[] = {0, 1, 2, 0}, j2[] = {0, 1, 2, 2};
  const double v2[] = {1, 1, 1, 0.5};
  assert_ok(rths_la_csr_from_triplets(&buf, 3, 4, i2, j2, v2, 0));
  A = rths_la_csr_view(&buf);
  assert_int_equal(rths_la_sp_analyze(&sym, &A, RTHS_LA_ORDER_AUTO, NULL), RTHS_E_LA_PATTERN);
  assert_int_equal(rths_la_csr_check(&A, 1), RTHS_E_LA_PATTERN);
  /* unknown ordering */
  assert_ok(rths_la_csr_from_triplets(&buf, 3, 3, i2, j2, v2, 1));
  A = rths_la_csr_view(&buf);
  assert_int_equal(rths_la_sp_analyze(&sym, &A, 9, NULL), RTHS_E_RANGE);
  /* factor of a matrix with an entry outside the analyzed (diagonal) pattern */
  assert_ok(rths_la_sp_analyze(&sym, &A, RTHS_LA_ORDER_NATURAL, NULL));
  const uint32_t i3[] = {0, 1, 2, 0}, j3[] = {0, 1, 2, 1};
  const double v3[] = {2, 2, 2, 0.5};
  assert_ok(rths_la_csr_from_triplets(&buf, 3, 4, i3, j3, v3, 1));
  A = rths_la_csr_view(&buf);
  assert_int_equal(rths_la_sp_factor(&sym, &A, Lv, RTHS_SP_MAX_FACTOR, NULL), RTHS_E_LA_PATTERN);
}

/* the per-step kernels make no heap call */
static void test_kernels_no_heap(void **st) {
  (void)st;
  const rths_la_csr A = frame_P(8, 6, 1e-6);
  assert_ok(rths_la_sp_analyze(&sym, &A, RTHS_LA_ORDER_AUTO, NULL));
  assert_ok(rths_la_sp_factor(&sym, &A, Lv, RTHS_SP_MAX_FACTOR, NULL));
  for (uint32_t i = 0; i < A.n; ++i) bvec[i] = 1.0;
  alloc_hook_start();
  for (int k = 0; k < 1000; ++k) {
    rths_la_sp_solve(&sym, Lv, bvec, xvec, work);
    rths_la_csr_gemv(&A, xvec, rvec, k & 1);
  }
  assert_int_equal(alloc_hook_stop(), 0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_triplets_sum_and_mirror),
      cmocka_unit_test(test_frame_vs_dense_all_orders),
      cmocka_unit_test(test_frame_7320_fill_and_residual),
      cmocka_unit_test(test_singular_and_indefinite_refused),
      cmocka_unit_test(test_bad_patterns_refused),
      cmocka_unit_test(test_kernels_no_heap),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
