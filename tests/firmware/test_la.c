/* test_la.c -- dense linear algebra: LU, inverse, SPD check, generalized eigenproblem,
 * per-step kernels; zero heap at full capacity. */
#include <float.h>
#include <math.h>
#include <string.h>
#include "testutil.h"
#include "alloc_hook.h"
#include "rths/la.h"

static double A[RTHS_MAX_DOF * RTHS_MAX_DOF], B[RTHS_MAX_DOF * RTHS_MAX_DOF],
    LU[RTHS_MAX_DOF * RTHS_MAX_DOF], W[RTHS_MAX_DOF * RTHS_MAX_DOF];
static int32_t piv[RTHS_MAX_DOF];
static double x[RTHS_MAX_DOF], b[RTHS_MAX_DOF], y[RTHS_MAX_DOF], w2[RTHS_MAX_DOF];

/* shear-building stiffness: story stiffness k, n floors, fixed base (column-major) */
static void shear_K(uint32_t n, double k, double *K) {
  memset(K, 0, sizeof(double) * n * n);
  for (uint32_t i = 0; i < n; ++i) {
    K[i + i * n] = (i + 1 < n) ? 2 * k : k;
    if (i + 1 < n) {
      K[i + (i + 1) * n] = -k;
      K[(i + 1) + i * n] = -k;
    }
  }
}

static void test_lu_solve_random(void **st) {
  (void)st;
  const uint32_t n = 37;
  uint64_t s = 12345;
  for (uint32_t k = 0; k < n * n; ++k) {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    A[k] = (double)(s >> 11) / 9007199254740992.0 - 0.5;
  }
  for (uint32_t i = 0; i < n; ++i) x[i] = (double)i - 3.0;
  rths_la_gemv(n, n, 1.0, A, n, x, 0.0, b);
  assert_ok(rths_la_lu_factor(n, A, LU, piv));
  rths_la_lu_solve(n, LU, piv, b, y);
  for (uint32_t i = 0; i < n; ++i) assert_close(y[i], x[i], 1e-10);
  assert_ok(rths_la_inverse(n, A, W));
  rths_la_gemm(n, W, A, B);
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t j = 0; j < n; ++j) assert_close(B[i + j * n], i == j ? 1.0 : 0.0, 1e-10);
}

static void test_singular_and_bad_input(void **st) {
  (void)st;
  double S[4] = {1, 2, 2, 4};
  assert_int_equal(rths_la_lu_factor(2, S, LU, piv), RTHS_E_LA_SINGULAR);
  assert_int_equal(rths_la_inverse(2, S, W), RTHS_E_LA_SINGULAR);
  assert_int_equal(rths_la_lu_factor(RTHS_MAX_DOF + 1, S, LU, piv), RTHS_E_CAPACITY);
  assert_int_equal(rths_la_lu_factor(0, S, LU, piv), RTHS_E_SIZE);
  double N[4] = {1, 0, 0, NAN};
  assert_int_equal(rths_la_check_spd(2, N), RTHS_E_NONFINITE);
  double ns[4] = {1, 0.5, 0.2, 1};
  assert_int_equal(rths_la_check_spd(2, ns), RTHS_E_LA_NOT_SYMMETRIC);
  double ind[4] = {1, 2, 2, 1};  /* eigenvalues 3, -1 */
  assert_int_equal(rths_la_check_spd(2, ind), RTHS_E_LA_NOT_SPD);
}

/* 10-story uniform shear frame: omega_k = 2 sqrt(k/m) sin((2k-1) pi / (2(2n+1))) */
static void test_gen_eig_shear_frame(void **st) {
  (void)st;
  const uint32_t n = 10;
  const double m = 1.0, k = 1767.3;
  shear_K(n, k, A);
  memset(B, 0, sizeof(double) * n * n);
  for (uint32_t i = 0; i < n; ++i) B[i + i * n] = m;
  assert_ok(rths_la_gen_eig(n, A, B, w2, W));
  for (uint32_t r = 1; r <= n; ++r) {
    double wr = 2.0 * sqrt(k / m) * sin((2.0 * r - 1.0) * M_PI / (2.0 * (2.0 * n + 1.0)));
    assert_rel(sqrt(w2[r - 1]), wr, 1e-12);
  }
  assert_rel(sqrt(w2[0]) / (2 * M_PI), 1.000, 1e-4); /* ALGORITHMS.md 5.3: f1 = 1 Hz */
  /* mass normalization Phi^T M Phi = I */
  for (uint32_t a = 0; a < n; ++a)
    for (uint32_t c = 0; c < n; ++c) {
      double s = 0;
      for (uint32_t i = 0; i < n; ++i) s += W[i + a * n] * m * W[i + c * n];
      assert_close(s, a == c ? 1.0 : 0.0, 1e-12);
    }
}

static void test_solve3(void **st) {
  (void)st;
  double S[9] = {4, 1, 0.5, 1, 3, 0.2, 0.5, 0.2, 2};
  double xx[3] = {1, -2, 3}, bb[3], r[3];
  for (int i = 0; i < 3; ++i) bb[i] = S[i] * xx[0] + S[i + 3] * xx[1] + S[i + 6] * xx[2];
  assert_ok(rths_la_solve3_spd(S, bb, r));
  for (int i = 0; i < 3; ++i) assert_close(r[i], xx[i], 1e-13);
  double Z[9] = {1, 1, 1, 1, 1, 1, 1, 1, 1};
  assert_int_equal(rths_la_solve3_spd(Z, bb, r), RTHS_E_LA_NOT_SPD);
}

/* All configuration-time routines at full capacity, with no heap. */
/* rths_la_all_finite (branch-free exponent test): every finite class passes (extremes,
 * subnormals, signed zeros), any Inf / NaN anywhere fails, for every length and position */
static void test_all_finite(void **st) {
  (void)st;
  double x[11] = {0};
  const double fin[6] = {0.0, -0.0, DBL_MAX, -DBL_MAX, 4.9e-324, -2.2250738585072014e-308};
  const double bad[4] = {INFINITY, -INFINITY, NAN, -NAN};
  assert_true(rths_la_all_finite(0, x));
  for (uint32_t n = 1; n <= 11; ++n) {
    for (uint32_t i = 0; i < n; ++i) x[i] = fin[(i + n) % 6];
    assert_true(rths_la_all_finite(n, x));
    for (uint32_t p = 0; p < n; ++p)
      for (int b = 0; b < 4; ++b) {
        const double keep = x[p];
        x[p] = bad[b];
        assert_false(rths_la_all_finite(n, x));
        x[p] = keep;
      }
  }
  uint64_t snan_bits = 0x7ff0000000000001ull; /* signalling NaN */
  memcpy(&x[3], &snan_bits, sizeof snan_bits);
  assert_false(rths_la_all_finite(5, x));
}

static void test_full_capacity_no_heap(void **st) {
  (void)st;
  const uint32_t n = RTHS_MAX_DOF;
  shear_K(n, 1000.0, A);
  memset(B, 0, sizeof(double) * n * n);
  for (uint32_t i = 0; i < n; ++i) B[i + i * n] = 1.0 + 0.01 * i;
  alloc_hook_start();
  assert_ok(rths_la_check_spd(n, B));
  assert_ok(rths_la_lu_factor(n, A, LU, piv));
  assert_ok(rths_la_inverse(n, A, W));
  assert_ok(rths_la_gen_eig(n, A, B, w2, LU));
  size_t allocs = alloc_hook_stop();
  if (alloc_hook_available()) assert_int_equal(allocs, 0);
  /* smallest eigenvalue positive, ascending */
  assert_true(w2[0] > 0);
  for (uint32_t i = 1; i < n; ++i) assert_true(w2[i] >= w2[i - 1]);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_lu_solve_random),
      cmocka_unit_test(test_singular_and_bad_input),
      cmocka_unit_test(test_gen_eig_shear_frame),
      cmocka_unit_test(test_solve3),
      cmocka_unit_test(test_all_finite),
      cmocka_unit_test(test_full_capacity_no_heap),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
