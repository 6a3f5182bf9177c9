/* test_int_kernel.c -- the FUSED per-step kernel (default: row-panel matrices with
 * column envelopes, one pass per phase) reproduces the BASELINE kernel (round 1) bit
 * for bit: every kind, lumped and consistent mass, zero / Rayleigh damping, n from 1 to
 * 100 (and the capacity), a nonlinear restoring force, NEWMARK_MOD with an initial
 * experimental tangent, the experimental force and tangent updates; the same codes for
 * bad inputs; and the fused kernel reads no more matrix bytes than the baseline. */
#include <math.h>
#include <string.h>

#include "rths/integrator.h"
#include "testutil.h"

static rths_integrator g_f, g_b; /* FUSED, BASELINE */
static double M[RTHS_MAX_DOF * RTHS_MAX_DOF], K[RTHS_MAX_DOF * RTHS_MAX_DOF],
    C[RTHS_MAX_DOF * RTHS_MAX_DOF], KT[RTHS_MAX_DOF * RTHS_MAX_DOF],
    Ke0[RTHS_MAX_DOF * RTHS_MAX_DOF];

/* shear building with n storeys: masses 1000 + 10 i kg (consistent: + 100 kg coupling),
 * stiffness 2e6 / -1e6 N/m, Rayleigh C = 0.3 M + 1e-3 K (or 0) */
static void model(uint32_t n, int consistent, int damped) {
  memset(M, 0, sizeof(double) * n * n);
  memset(K, 0, sizeof(double) * n * n);
  for (uint32_t i = 0; i < n; ++i) {
    M[i + i * n] = 1000.0 + 10.0 * i;
    K[i + i * n] = (i + 1 < n) ? 2e6 : 1e6;
    if (i + 1 < n) {
      K[i + (i + 1) * n] = K[(i + 1) + i * n] = -1e6;
      if (consistent) M[i + (i + 1) * n] = M[(i + 1) + i * n] = 100.0;
    }
  }
  for (uint32_t q = 0; q < n * n; ++q) {
    C[q] = damped ? 0.3 * M[q] + 1e-3 * K[q] : 0.0;
    KT[q] = 0.7 * K[q]; /* a softened tangent for set_tangent */
    Ke0[q] = 0.0;
  }
  for (uint32_t i = 0; i < n; ++i) Ke0[i + i * n] = 2e5; /* experimental springs */
}

/* restoring force: linear + cubic hardening (N) */
static void restoring(uint32_t n, const double *u, double *R, double *Rexp) {
  for (uint32_t i = 0; i < n; ++i) {
    double s = 0.0;
    for (uint32_t j = 0; j < n; ++j) s += K[i + j * n] * u[j];
    Rexp[i] = 2e5 * u[i] + 1e9 * u[i] * u[i] * u[i];
    R[i] = s + Rexp[i];
  }
}

static long g_compared;

static void same_vec(uint32_t n, const double *x, const double *y) {
  for (uint32_t i = 0; i < n; ++i) {
    if (!(x[i] == y[i])) /* == : the two kernels may differ only in the sign of a zero */
      fail_msg("fused %.17g != baseline %.17g at %u", x[i], y[i], i);
    g_compared++;
  }
}

static void run_case(rths_int_kind kind, uint32_t n, int consistent, int damped, int steps) {
  model(n, consistent, damped);
  rths_int_config cf, cb;
  const double dt = kind == RTHS_INT_NEWMARK_EXPLICIT ? 1e-3 : 5e-3;
  rths_int_config_init(&cf, kind, dt);
  cf.rho_inf = 0.75;
  if (kind == RTHS_INT_NEWMARK_MOD) cf.K_e0 = Ke0;
  cb = cf;
  cf.kernel = RTHS_INT_KERNEL_FUSED;
  cb.kernel = RTHS_INT_KERNEL_BASELINE;
  assert_ok(rths_int_prepare(&g_f, &cf, n, M, C, K, C));
  assert_ok(rths_int_prepare(&g_b, &cb, n, M, C, K, C));
  assert_true(rths_int_step_bytes(&g_f) <= rths_int_step_bytes(&g_b));
  static double u0[RTHS_MAX_DOF], v0[RTHS_MAX_DOF], R[RTHS_MAX_DOF], Rx[RTHS_MAX_DOF],
      F[RTHS_MAX_DOF], uf[RTHS_MAX_DOF], ub[RTHS_MAX_DOF];
  for (uint32_t i = 0; i < n; ++i) {
    u0[i] = 1e-3 * sin(0.7 * i);
    v0[i] = 1e-2 * cos(0.3 * i);
  }
  restoring(n, u0, R, Rx);
  assert_ok(rths_int_start_exp(&g_f, u0, v0, R, NULL, Rx));
  assert_ok(rths_int_start_exp(&g_b, u0, v0, R, NULL, Rx));
  same_vec(n, rths_int_a(&g_f), rths_int_a(&g_b));
  for (int k = 0; k < steps; ++k) {
    for (uint32_t i = 0; i < n; ++i) F[i] = 5e3 * sin(0.05 * k + 0.9 * i);
    if (kind == RTHS_INT_NEWMARK_MOD && k == 5 && n <= RTHS_INT_TANGENT_MAX_DOF) {
      assert_ok(rths_int_set_tangent(&g_f, KT));
      assert_ok(rths_int_set_tangent(&g_b, KT));
    }
    assert_ok(rths_int_predict_load(&g_f, F, uf));
    assert_ok(rths_int_predict_load(&g_b, F, ub));
    same_vec(n, uf, ub);
    restoring(n, uf, R, Rx);
    if (k == 3) { /* a rejected correct changes nothing in either */
      const double r0 = R[0];
      R[0] = NAN;
      assert_int_equal(rths_int_correct_exp(&g_f, R, F, Rx), RTHS_E_NONFINITE);
      assert_int_equal(rths_int_correct_exp(&g_b, R, F, Rx), RTHS_E_NONFINITE);
      R[0] = r0;
    }
    assert_ok(rths_int_correct_exp(&g_f, R, F, Rx));
    assert_ok(rths_int_correct_exp(&g_b, R, F, Rx));
    same_vec(n, rths_int_v_next(&g_f), rths_int_v_next(&g_b));
    assert_ok(rths_int_commit(&g_f));
    assert_ok(rths_int_commit(&g_b));
    same_vec(n, rths_int_u(&g_f), rths_int_u(&g_b));
    same_vec(n, rths_int_v(&g_f), rths_int_v(&g_b));
    same_vec(n, rths_int_a(&g_f), rths_int_a(&g_b));
  }
  /* a restart after set_tangent: both back to the prepare-time matrices */
  assert_ok(rths_int_start(&g_f, u0, NULL, NULL, NULL));
  assert_ok(rths_int_start(&g_b, u0, NULL, NULL, NULL));
  for (uint32_t i = 0; i < n; ++i) F[i] = 1e3;
  assert_ok(rths_int_predict_load(&g_f, F, uf));
  assert_ok(rths_int_predict_load(&g_b, F, ub));
  same_vec(n, uf, ub);
}

static void test_fused_equals_baseline(void **st) {
  (void)st;
  const rths_int_kind kinds[5] = {RTHS_INT_CR, RTHS_INT_KR_ALPHA, RTHS_INT_MKR_ALPHA,
                                  RTHS_INT_NEWMARK_MOD, RTHS_INT_NEWMARK_EXPLICIT};
  const uint32_t ns[6] = {1, 3, 8, 13, 37, 100};
  for (int q = 0; q < 5; ++q)
    for (int k = 0; k < 6; ++k)
      for (int cm = 0; cm < 2; ++cm)
        for (int dm = 0; dm < 2; ++dm) run_case(kinds[q], ns[k], cm, dm, ns[k] > 40 ? 60 : 120);
  print_message("fused == baseline: %ld values compared\n", g_compared);
}

/* at the capacity, the KR path of the bench (lumped mass, banded damping); a consistent
 * mass (6 pool matrices: alpha1, Q, G2, G1, M^-1, M^-1 C) at the largest n the pool
 * (RTHS_INT_POOL_MATS) holds -- larger ones are refused, nothing is half prepared */
static void test_fused_equals_baseline_capacity(void **st) {
  (void)st;
  run_case(RTHS_INT_MKR_ALPHA, RTHS_MAX_DOF, 0, 1, 20);
  uint32_t n = RTHS_MAX_DOF;
  for (;; --n) {
    model(n, 1, 1);
    rths_int_config c;
    rths_int_config_init(&c, RTHS_INT_KR_ALPHA, 5e-3);
    const rths_status s = rths_int_prepare(&g_f, &c, n, M, C, K, C);
    if (s == RTHS_OK) break;
    assert_int_equal(s, RTHS_E_CAPACITY);
    assert_true(n > 1);
  }
  assert_true(6u * RTHS_INT_PAD(n) * n <= RTHS_INT_POOL_DOUBLES);
  assert_true(n == RTHS_MAX_DOF || 6u * RTHS_INT_PAD(n + 1) * (n + 1) > RTHS_INT_POOL_DOUBLES);
  print_message("consistent-mass KR-alpha: largest n in the pool %u\n", n);
  run_case(RTHS_INT_KR_ALPHA, n, 1, 1, 10);
}

/* the envelope: a banded damping matrix is read only inside its band */
static void test_envelope_bytes(void **st) {
  (void)st;
  const uint32_t n = 100;
  model(n, 0, 1);
  rths_int_config cf, cb;
  rths_int_config_init(&cf, RTHS_INT_MKR_ALPHA, 5e-3);
  cf.rho_inf = 0.75;
  cb = cf;
  cb.kernel = RTHS_INT_KERNEL_BASELINE;
  assert_ok(rths_int_prepare(&g_f, &cf, n, M, C, K, C));
  assert_ok(rths_int_prepare(&g_b, &cb, n, M, C, K, C));
  const size_t bf = rths_int_step_bytes(&g_f), bb = rths_int_step_bytes(&g_b);
  print_message("100-DOF MKR-alpha: matrix bytes per step %zu (fused) vs %zu (baseline)\n", bf, bb);
  /* baseline: alpha1, C, G1 at ld 104: 3 * 104 * 100 doubles */
  assert_int_equal(bb, 3u * 104u * 100u * sizeof(double));
  /* C is tridiagonal: each panel reads at most its rows + 2 columns of it */
  assert_true(bf <= bb - 104u * 100u * sizeof(double) / 2);
  rths_int_config bad = cf;
  bad.kernel = (rths_int_kernel)7;
  assert_int_equal(rths_int_prepare(&g_f, &bad, n, M, C, K, C), RTHS_E_INT_PARAM);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_fused_equals_baseline),
      cmocka_unit_test(test_fused_equals_baseline_capacity),
      cmocka_unit_test(test_envelope_bytes),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
