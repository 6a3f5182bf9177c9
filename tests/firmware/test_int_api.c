/* test_int_api.c -- every bad input and out-of-order call returns its own code and
 * changes nothing; accessors; rejected prepare keeps the earlier preparation. */
#include <string.h>
#include "testutil.h"
#include "rths/integrator.h"

static rths_integrator g_it, g_snap, g_ref;
static double M[RTHS_MAX_DOF * RTHS_MAX_DOF], K[RTHS_MAX_DOF * RTHS_MAX_DOF],
    C[RTHS_MAX_DOF * RTHS_MAX_DOF], X[RTHS_MAX_DOF * RTHS_MAX_DOF];

static void model(uint32_t n) {
  memset(M, 0, sizeof(double) * n * n);
  memset(K, 0, sizeof(double) * n * n);
  for (uint32_t i = 0; i < n; ++i) {
    M[i + i * n] = 100.0;
    K[i + i * n] = (i + 1 < n) ? 2e5 : 1e5;
    if (i + 1 < n) K[i + (i + 1) * n] = K[(i + 1) + i * n] = -1e5;
  }
  for (uint32_t q = 0; q < n * n; ++q) C[q] = 0.2 * M[q] + 1e-3 * K[q];
}

#define SAME_AS_SNAP() assert_int_equal(memcmp(&g_it, &g_snap, sizeof g_it), 0)

static void test_prepare_errors(void **st) {
  (void)st;
  const uint32_t n = 4;
  model(n);
  rths_int_config c;
  rths_int_config_init(&c, RTHS_INT_KR_ALPHA, 0.01);
  c.rho_inf = 0.8;
  /* before any prepare: every call says not prepared */
  double u[4] = {0}, R[4] = {0}, F[4] = {0};
  assert_int_equal(rths_int_start(&g_it, NULL, NULL, NULL, NULL), RTHS_E_INT_NOT_PREPARED);
  assert_int_equal(rths_int_predict(&g_it, u), RTHS_E_INT_NOT_PREPARED);
  assert_int_equal(rths_int_correct(&g_it, R, F), RTHS_E_INT_NOT_PREPARED);
  assert_int_equal(rths_int_commit(&g_it), RTHS_E_INT_NOT_PREPARED);
  assert_int_equal(rths_int_set_tangent(&g_it, K), RTHS_E_INT_NOT_PREPARED);
  assert_null(rths_int_u(&g_it));
  assert_int_equal(rths_int_n(&g_it), 0);

  assert_ok(rths_int_prepare(&g_it, &c, n, M, C, K, C));
  assert_ok(rths_int_start(&g_it, NULL, NULL, NULL, NULL));
  memcpy(&g_snap, &g_it, sizeof g_it);

  rths_int_config b = c;
  assert_int_equal(rths_int_prepare(NULL, &c, n, M, C, K, C), RTHS_E_NULL);
  assert_int_equal(rths_int_prepare(&g_it, NULL, n, M, C, K, C), RTHS_E_NULL);
  assert_int_equal(rths_int_prepare(&g_it, &c, n, NULL, C, K, C), RTHS_E_NULL);
  b.kind = (rths_int_kind)0;
  assert_int_equal(rths_int_prepare(&g_it, &b, n, M, C, K, C), RTHS_E_INT_KIND);
  b.kind = (rths_int_kind)99;
  assert_int_equal(rths_int_prepare(&g_it, &b, n, M, C, K, C), RTHS_E_INT_KIND);
  const double bad_dt[4] = {0.0, -1e-3, NAN, INFINITY};
  for (int i = 0; i < 4; ++i) {
    b = c;
    b.dt = bad_dt[i];
    assert_int_equal(rths_int_prepare(&g_it, &b, n, M, C, K, C), RTHS_E_INT_DT);
  }
  const double bad_rho[3] = {-0.01, 1.01, NAN};
  for (int i = 0; i < 3; ++i) {
    b = c;
    b.rho_inf = bad_rho[i];
    assert_int_equal(rths_int_prepare(&g_it, &b, n, M, C, K, C), RTHS_E_INT_RHO);
    b.kind = RTHS_INT_MKR_ALPHA;
    assert_int_equal(rths_int_prepare(&g_it, &b, n, M, C, K, C), RTHS_E_INT_RHO);
  }
  /* Newmark gamma in [1/2, 1], beta in [gamma/2, 1] */
  const double bad_gb[4][2] = {{0.4, 0.25}, {1.1, 0.6}, {0.5, 0.2}, {0.5, NAN}};
  for (int i = 0; i < 4; ++i) {
    b = c;
    b.kind = RTHS_INT_NEWMARK_MOD;
    b.gamma = bad_gb[i][0];
    b.beta = bad_gb[i][1];
    assert_int_equal(rths_int_prepare(&g_it, &b, n, M, C, K, C), RTHS_E_INT_PARAM);
  }
  b = c;
  b.kind = RTHS_INT_NEWMARK_EXPLICIT;
  b.gamma = 0.3;
  assert_int_equal(rths_int_prepare(&g_it, &b, n, M, C, K, C), RTHS_E_INT_PARAM);
  assert_int_equal(rths_int_prepare(&g_it, &c, 0, M, C, K, C), RTHS_E_SIZE);
  assert_int_equal(rths_int_prepare(&g_it, &c, RTHS_MAX_DOF + 1, M, C, K, C), RTHS_E_CAPACITY);
  /* non-finite entries in each matrix (and in K_e0 for NEWMARK_MOD) */
  memcpy(X, K, sizeof(double) * n * n);
  X[5] = NAN;
  assert_int_equal(rths_int_prepare(&g_it, &c, n, X, C, K, C), RTHS_E_NONFINITE);
  assert_int_equal(rths_int_prepare(&g_it, &c, n, M, X, K, C), RTHS_E_NONFINITE);
  assert_int_equal(rths_int_prepare(&g_it, &c, n, M, C, X, C), RTHS_E_NONFINITE);
  assert_int_equal(rths_int_prepare(&g_it, &c, n, M, C, K, X), RTHS_E_NONFINITE);
  b = c;
  b.kind = RTHS_INT_NEWMARK_MOD;
  b.K_e0 = X;
  assert_int_equal(rths_int_prepare(&g_it, &b, n, M, C, K, NULL), RTHS_E_NONFINITE);
  /* singular mass (a massless DOF) and singular parameter matrix */
  memcpy(X, M, sizeof(double) * n * n);
  X[3 + 3 * n] = 0.0;
  assert_int_equal(rths_int_prepare(&g_it, &c, n, X, NULL, NULL, NULL), RTHS_E_INT_SINGULAR);
  for (uint32_t q = 0; q < n * n; ++q) X[q] = -M[q] / (0.25 * 0.01 * 0.01);
  b = c;
  b.kind = RTHS_INT_CR; /* D = M + dt^2/4 K_ip = 0 */
  assert_int_equal(rths_int_prepare(&g_it, &b, n, M, NULL, X, NULL), RTHS_E_INT_SINGULAR);
  SAME_AS_SNAP(); /* none of the rejected prepares touched the context */
}

/* run a few steps on g_ref and g_it with the same inputs, compare */
static void steps(rths_integrator *it, uint32_t n, int k0, int k1) {
  double u[8], R[8], F[8];
  for (int s = k0; s < k1; ++s) {
    for (uint32_t i = 0; i < n; ++i) F[i] = 50.0 * sin(0.3 * s + i);
    assert_ok(rths_int_predict_load(it, F, u));
    for (uint32_t i = 0; i < n; ++i) {
      R[i] = 0.0;
      for (uint32_t j = 0; j < n; ++j) R[i] += K[i + j * n] * u[j];
    }
    assert_ok(rths_int_correct(it, R, F));
    assert_ok(rths_int_commit(it));
  }
}

static void same_state(const rths_integrator *a, const rths_integrator *b) {
  assert_int_equal(rths_int_step(a), rths_int_step(b));
  for (uint32_t i = 0; i < rths_int_n(a); ++i) {
    assert_true(rths_int_u(a)[i] == rths_int_u(b)[i]);
    assert_true(rths_int_v(a)[i] == rths_int_v(b)[i]);
    assert_true(rths_int_a(a)[i] == rths_int_a(b)[i]);
  }
}

static void test_sequence_errors(void **st) {
  (void)st;
  const uint32_t n = 4;
  model(n);
  const rths_int_kind kinds[5] = {RTHS_INT_CR, RTHS_INT_KR_ALPHA, RTHS_INT_MKR_ALPHA,
                                  RTHS_INT_NEWMARK_MOD, RTHS_INT_NEWMARK_EXPLICIT};
  for (int q = 0; q < 5; ++q) {
    rths_int_config c;
    rths_int_config_init(&c, kinds[q], 0.002);
    c.rho_inf = 0.6;
    assert_ok(rths_int_prepare(&g_it, &c, n, M, C, K, C));
    assert_ok(rths_int_prepare(&g_ref, &c, n, M, C, K, C));
    double u[4], R[4] = {0}, F[4] = {0}, bad[4] = {0, NAN, 0, 0};
    /* prepared but not started */
    assert_int_equal(rths_int_predict_load(&g_it, F, u), RTHS_E_INT_SEQUENCE);
    assert_int_equal(rths_int_correct(&g_it, R, F), RTHS_E_INT_SEQUENCE);
    assert_int_equal(rths_int_commit(&g_it), RTHS_E_INT_SEQUENCE);
    assert_int_equal(rths_int_start(&g_it, bad, NULL, NULL, NULL), RTHS_E_NONFINITE);
    const double u0[4] = {1e-3, 2e-3, 0, -1e-3};
    assert_ok(rths_int_start(&g_it, u0, NULL, NULL, NULL));
    assert_ok(rths_int_start(&g_ref, u0, NULL, NULL, NULL));
    steps(&g_it, n, 0, 3);
    steps(&g_ref, n, 0, 3);
    /* out of order in READY */
    assert_int_equal(rths_int_correct(&g_it, R, F), RTHS_E_INT_SEQUENCE);
    assert_int_equal(rths_int_commit(&g_it), RTHS_E_INT_SEQUENCE);
    if (kinds[q] == RTHS_INT_NEWMARK_MOD) {
      assert_int_equal(rths_int_predict(&g_it, u), RTHS_E_NULL); /* needs the load */
      assert_int_equal(rths_int_predict_load(&g_it, bad, u), RTHS_E_NONFINITE);
    } else {
      assert_int_equal(rths_int_set_tangent(&g_it, K), RTHS_E_INT_KIND);
    }
    assert_int_equal(rths_int_predict_load(&g_it, F, NULL), RTHS_E_NULL);
    same_state(&g_it, &g_ref);
    /* PREDICTED: predict again / commit / set_tangent are out of order; bad R / F */
    for (uint32_t i = 0; i < n; ++i) F[i] = 50.0 * sin(0.3 * 3 + i);
    assert_null(rths_int_v_next(&g_it)); /* READY: no step in progress */
    assert_ok(rths_int_predict_load(&g_it, F, u));
    /* explicit model-based kinds know v_{i+1} at predict: v + dt alpha1 a */
    const int vk = kinds[q] == RTHS_INT_CR || kinds[q] == RTHS_INT_KR_ALPHA ||
                   kinds[q] == RTHS_INT_MKR_ALPHA;
    if (vk)
      assert_non_null(rths_int_v_next(&g_it));
    else
      assert_null(rths_int_v_next(&g_it));
    assert_int_equal(rths_int_predict_load(&g_it, F, u), RTHS_E_INT_SEQUENCE);
    assert_int_equal(rths_int_commit(&g_it), RTHS_E_INT_SEQUENCE);
    if (kinds[q] == RTHS_INT_NEWMARK_MOD)
      assert_int_equal(rths_int_set_tangent(&g_it, K), RTHS_E_INT_SEQUENCE);
    assert_int_equal(rths_int_correct(&g_it, bad, F), RTHS_E_NONFINITE);
    assert_int_equal(rths_int_correct(&g_it, R, bad), RTHS_E_NONFINITE);
    assert_int_equal(rths_int_correct_exp(&g_it, R, F, bad), RTHS_E_NONFINITE);
    assert_int_equal(rths_int_correct(&g_it, NULL, F), RTHS_E_NULL);
    /* finite inputs whose difference F - R overflows: diverged, state untouched */
    const double huge[4] = {1e308, -1e308, 1e308, -1e308}, mhuge[4] = {-1e308, 1e308, -1e308, 1e308};
    assert_int_equal(rths_int_correct(&g_it, huge, mhuge), RTHS_E_INT_DIVERGED);
    for (uint32_t i = 0; i < n; ++i) {
      R[i] = 0.0;
      for (uint32_t j = 0; j < n; ++j) R[i] += K[i + j * n] * u[j];
    }
    double vpred[4] = {0};
    if (vk) memcpy(vpred, rths_int_v_next(&g_it), sizeof vpred);
    assert_ok(rths_int_correct(&g_it, R, F));
    assert_non_null(rths_int_v_next(&g_it));
    if (vk) /* unchanged by correct, and equal to the committed v afterwards */
      assert_int_equal(memcmp(vpred, rths_int_v_next(&g_it), sizeof vpred), 0);
    /* CORRECTED: predict / correct out of order */
    assert_int_equal(rths_int_predict_load(&g_it, F, u), RTHS_E_INT_SEQUENCE);
    assert_int_equal(rths_int_correct(&g_it, R, F), RTHS_E_INT_SEQUENCE);
    assert_ok(rths_int_commit(&g_it));
    if (vk) assert_int_equal(memcmp(vpred, rths_int_v(&g_it), sizeof vpred), 0);
    steps(&g_ref, n, 3, 4);
    /* after all the rejected calls the trajectory is the undisturbed one */
    same_state(&g_it, &g_ref);
    steps(&g_it, n, 4, 20);
    steps(&g_ref, n, 4, 20);
    same_state(&g_it, &g_ref);
    assert_close(rths_int_time(&g_it), 20 * 0.002, 1e-15);
    assert_true(rths_int_step_bytes(&g_it) > 0);
  }
}

static void test_tangent_errors(void **st) {
  (void)st;
  const uint32_t n = 4;
  model(n);
  rths_int_config c;
  rths_int_config_init(&c, RTHS_INT_NEWMARK_MOD, 0.01);
  assert_ok(rths_int_prepare(&g_it, &c, n, M, C, K, NULL));
  assert_ok(rths_int_start(&g_it, NULL, NULL, NULL, NULL));
  /* the first step always uses K_ip + K_e0 */
  assert_int_equal(rths_int_set_tangent(&g_it, K), RTHS_E_INT_SEQUENCE);
  double u[4], R[4] = {0}, F[4] = {1, 2, 3, 4};
  assert_ok(rths_int_predict_load(&g_it, F, u));
  assert_ok(rths_int_correct(&g_it, R, F));
  assert_ok(rths_int_commit(&g_it));
  assert_int_equal(rths_int_set_tangent(&g_it, NULL), RTHS_E_NULL);
  memcpy(X, K, sizeof(double) * n * n);
  X[2] = INFINITY;
  assert_int_equal(rths_int_set_tangent(&g_it, X), RTHS_E_NONFINITE);
  /* Kbar = K_T + 2/dt C + 4/dt^2 M = 0, then = a rank-1 matrix of ones */
  memcpy(&g_snap, &g_it, sizeof g_it);
  for (int rank1 = 0; rank1 < 2; ++rank1) {
    for (uint32_t q = 0; q < n * n; ++q)
      X[q] = -(0.5 / (0.25 * 0.01)) * C[q] - M[q] / (0.25 * 1e-4) + (rank1 ? 1e3 : 0.0);
    assert_int_equal(rths_int_set_tangent(&g_it, X), RTHS_E_INT_SINGULAR);
    /* matrices and state unchanged: the per-step matrices lie before the tangent region
     * (o_tan: copies of M and C, the update's scratch Kbar / inverse / new Pn, then the
     * prepare-time Pn) */
    assert_true(g_it.o_tan != (size_t)-1);
    assert_int_equal(memcmp(g_it.pool, g_snap.pool, sizeof(double) * g_it.o_tan), 0);
    assert_int_equal(memcmp(g_it.pool + g_it.o_tan, g_snap.pool + g_it.o_tan, sizeof(double) * 2 * n * n), 0);
    const size_t p0 = g_it.o_tan + 4 * n * n + 3 * RTHS_INT_PAD(n) * n;
    assert_int_equal(memcmp(g_it.pool + p0, g_snap.pool + p0, sizeof(double) * 3 * RTHS_INT_PAD(n) * n), 0);
    assert_int_equal(memcmp(g_it.u, g_snap.u, sizeof g_it.u), 0);
    assert_int_equal(g_it.phase, g_snap.phase);
    assert_int_equal(g_it.tangent_set, g_snap.tangent_set);
  }
  assert_ok(rths_int_set_tangent(&g_it, K));
  /* a restart after a tangent update uses the prepare-time tangent again: a softer
   * tangent, then restart, must give the fresh-prepare trajectory bit for bit */
  for (uint32_t q = 0; q < n * n; ++q) X[q] = 0.5 * K[q];
  assert_ok(rths_int_set_tangent(&g_it, X));
  steps(&g_it, n, 0, 5);
  assert_ok(rths_int_start(&g_it, NULL, NULL, NULL, NULL));
  assert_ok(rths_int_prepare(&g_ref, &c, n, M, C, K, NULL));
  assert_ok(rths_int_start(&g_ref, NULL, NULL, NULL, NULL));
  steps(&g_it, n, 0, 10);
  steps(&g_ref, n, 0, 10);
  same_state(&g_it, &g_ref);
  /* above the tangent-update limit: capacity */
  const uint32_t nb = RTHS_INT_TANGENT_MAX_DOF + 1;
  model(nb);
  assert_ok(rths_int_prepare(&g_it, &c, nb, M, C, K, NULL));
  assert_ok(rths_int_start(&g_it, NULL, NULL, NULL, NULL));
  static double ub[RTHS_MAX_DOF], Rb[RTHS_MAX_DOF], Fb[RTHS_MAX_DOF];
  assert_ok(rths_int_predict_load(&g_it, Fb, ub));
  assert_ok(rths_int_correct(&g_it, Rb, Fb));
  assert_ok(rths_int_commit(&g_it));
  assert_int_equal(rths_int_set_tangent(&g_it, K), RTHS_E_CAPACITY);
}

static void test_amplification_errors(void **st) {
  (void)st;
  rths_int_config c;
  rths_int_config_init(&c, RTHS_INT_KR_ALPHA, 0.01);
  double A[9];
  assert_int_equal(rths_int_amplification(NULL, 1.0, 0.0, A), RTHS_E_NULL);
  assert_int_equal(rths_int_amplification(&c, -1.0, 0.0, A), RTHS_E_RANGE);
  assert_int_equal(rths_int_amplification(&c, 1.0, -0.1, A), RTHS_E_RANGE);
  assert_int_equal(rths_int_amplification(&c, NAN, 0.0, A), RTHS_E_RANGE);
  c.rho_inf = 2.0;
  assert_int_equal(rths_int_amplification(&c, 1.0, 0.0, A), RTHS_E_INT_RHO);
  c.kind = RTHS_INT_CR;
  assert_int_equal(rths_int_amplification_limit(&c, A), RTHS_E_INT_KIND);
}

int main(void) {
  const struct CMUnitTest t[] = {
      cmocka_unit_test(test_prepare_errors),
      cmocka_unit_test(test_sequence_errors),
      cmocka_unit_test(test_tangent_errors),
      cmocka_unit_test(test_amplification_errors),
  };
  return cmocka_run_group_tests(t, NULL, NULL);
}
