/* test_fe_mat.c -- uniaxial materials (rths/fe_mat.h) against theory: slopes, yield
 * points, envelopes, the invalid parameters each refused with the OpenSees parameter
 * named, repeatability bit for bit, zero heap calls.  (Point-by-point agreement with
 * OpenSees: tests/fe/test_mat_opensees.py.) */
#include <string.h>
#include "testutil.h"
#include "alloc_hook.h"
#include "rths/fe_mat.h"

#define TOL_EXACT 1e-12  /* relative: closed forms, round-off only */
#define TOL_S02_ASYM 2e-3 /* Steel02 vs its hardening asymptote 20 epsy past yield (R = 20) */

static rths_mat_desc mk(uint32_t type, const double *p, uint32_t n) {
  rths_mat_desc d;
  memset(&d, 0, sizeof d);
  d.type = type;
  for (uint32_t i = 0; i < n; ++i) d.p[i] = p[i];
  return d;
}

/* one accepted point: trial + commit */
static double at(const rths_mat_desc *d, rths_mat_state *c, double eps, double rate, double *tan) {
  rths_mat_state t;
  double s, k;
  assert_ok(rths_mat_trial(d, c, &t, eps, rate, 1e-3, &s, &k));
  rths_mat_commit(c, &t);
  if (tan) *tan = k;
  return s;
}

static void test_elastic_and_viscous(void **st) {
  (void)st;
  const double pe[] = {2.1e11, 3e7};
  rths_mat_desc e = mk(RTHS_MAT_ELASTIC, pe, 2);
  rths_mat_state c;
  assert_ok(rths_mat_init(&e, &c));
  double k;
  assert_rel(at(&e, &c, 1e-3, -0.2, &k), 2.1e11 * 1e-3 - 3e7 * 0.2, TOL_EXACT);
  assert_rel(k, 2.1e11, TOL_EXACT);
  assert_rel(rths_mat_damp_tangent(&e, &c), 3e7, TOL_EXACT);
  const double pv[] = {5e4, 0.35, 1e-11};
  rths_mat_desc v = mk(RTHS_MAT_VISCOUS, pv, 3);
  assert_ok(rths_mat_init(&v, &c));
  assert_rel(at(&v, &c, 0.0, -0.3, &k), -5e4 * pow(0.3, 0.35), TOL_EXACT);
  assert_close(k, 0.0, 0.0);
  assert_rel(rths_mat_damp_tangent(&v, &c), 0.35 * 5e4 * pow(0.3, 0.35 - 1.0), TOL_EXACT);
  assert_close(rths_mat_initial_damp_tangent(&v), 0.0, 0.0); /* alpha != 1: unbounded at rest */
}

/* Steel01: E0 up to Fy, b E0 beyond; elastic unloading over 2 Fy (kinematic) */
static void test_steel01_slopes(void **st) {
  (void)st;
  const double Fy = 345e6, E0 = 2e11, b = 0.02, ey = Fy / E0;
  const double p[] = {Fy, E0, b, 0.0, 1.0, 0.0, 1.0};
  rths_mat_desc d = mk(RTHS_MAT_STEEL01, p, 7);
  rths_mat_state c;
  assert_ok(rths_mat_init(&d, &c));
  double k;
  assert_rel(at(&d, &c, 0.5 * ey, 0, &k), 0.5 * Fy, TOL_EXACT);
  assert_rel(k, E0, TOL_EXACT);
  assert_rel(at(&d, &c, 4.0 * ey, 0, &k), Fy + b * E0 * 3.0 * ey, TOL_EXACT);
  assert_rel(k, b * E0, TOL_EXACT);
  const double smax = Fy + b * E0 * 3.0 * ey;
  /* unload 1.5 epsy: elastic */
  assert_rel(at(&d, &c, 2.5 * ey, 0, &k), smax - 1.5 * Fy, TOL_EXACT);
  assert_rel(k, E0, TOL_EXACT);
  /* reverse yield at smax - 2 Fy, i.e. at strain 4 ey - 2 ey */
  assert_rel(at(&d, &c, 2.0 * ey, 0, &k), smax - 2.0 * Fy, 1e-10);
  at(&d, &c, 0.0, 0, &k);
  assert_rel(k, b * E0, TOL_EXACT);
  assert_rel(rths_mat_initial_tangent(&d), E0, TOL_EXACT);
}

/* Steel02: initial slope E0; far past yield on the hardening asymptote Fy + b E0 (e - ey) */
static void test_steel02_asymptote(void **st) {
  (void)st;
  const double Fy = 345e6, E0 = 2e11, b = 0.01, ey = Fy / E0;
  const double p[] = {Fy, E0, b, 20.0, 0.925, 0.15, 0.0, 1.0, 0.0, 1.0, 0.0};
  rths_mat_desc d = mk(RTHS_MAT_STEEL02, p, 11);
  rths_mat_state c;
  assert_ok(rths_mat_init(&d, &c));
  double k;
  at(&d, &c, 1e-3 * ey, 0, &k);
  assert_rel(k, E0, 1e-6);
  const double s = at(&d, &c, 21.0 * ey, 0, &k);
  assert_rel(s, Fy + b * E0 * 20.0 * ey, TOL_S02_ASYM);
  assert_rel(k, b * E0, 0.05);
  /* symmetric: the same from the virgin state in compression */
  rths_mat_state c2;
  assert_ok(rths_mat_init(&d, &c2));
  at(&d, &c2, -1e-3 * ey, 0, &k);
  assert_rel(at(&d, &c2, -21.0 * ey, 0, &k), -s, TOL_EXACT);
}

/* Concrete01: peak exactly at (epsc0, fpc) with zero tangent, line to (epsU, fpcu), flat
 * beyond, no tension */
static void test_concrete01_envelope(void **st) {
  (void)st;
  const double fpc = -30e6, e0 = -0.002, fpcu = -6e6, eu = -0.006;
  const double p[] = {fpc, e0, fpcu, eu};
  rths_mat_desc d = mk(RTHS_MAT_CONCRETE01, p, 4);
  rths_mat_state c;
  assert_ok(rths_mat_init(&d, &c));
  assert_rel(rths_mat_initial_tangent(&d), 2 * fpc / e0, TOL_EXACT);
  double k;
  assert_rel(at(&d, &c, 0.5 * e0, 0, &k), fpc * (2 * 0.5 - 0.25), TOL_EXACT);
  assert_close(at(&d, &c, 0.999 * e0, 0, &k), fpc * (2 * 0.999 - 0.999 * 0.999), 1e-6);
  assert_close(k, 0.0, 2e-3 * fabs(2 * fpc / e0)); /* the parabola's tangent vanishes at the peak */
  assert_rel(at(&d, &c, e0, 0, &k), fpc, TOL_EXACT);
  /* at the peak itself OpenSees takes the descending line's slope */
  assert_rel(k, (fpc - fpcu) / (e0 - eu), TOL_EXACT);
  assert_rel(at(&d, &c, 0.5 * (e0 + eu), 0, &k), 0.5 * (fpc + fpcu), TOL_EXACT);
  assert_rel(k, (fpc - fpcu) / (e0 - eu), TOL_EXACT);
  assert_rel(at(&d, &c, 2 * eu, 0, &k), fpcu, TOL_EXACT);
  assert_close(k, 0.0, 0.0);
  assert_close(at(&d, &c, 0.001, 0, &k), 0.0, 0.0); /* tension: nothing */
  /* positive input values mean the same material (OpenSees makes them negative) */
  const double pp[] = {30e6, 0.002, 6e6, 0.006};
  rths_mat_desc d2 = mk(RTHS_MAT_CONCRETE01, pp, 4);
  assert_ok(rths_mat_init(&d2, &c));
  assert_rel(at(&d2, &c, e0, 0, &k), fpc, TOL_EXACT);
}

static void test_elastic_pp_and_hysteretic(void **st) {
  (void)st;
  const double p[] = {2e11, 0.002, -0.0015, 0.0};
  rths_mat_desc d = mk(RTHS_MAT_ELASTIC_PP, p, 4);
  rths_mat_state c;
  assert_ok(rths_mat_init(&d, &c));
  double k;
  assert_rel(at(&d, &c, 0.003, 0, &k), 2e11 * 0.002, TOL_EXACT);
  assert_close(k, 0.0, 0.0);
  assert_rel(at(&d, &c, 0.002, 0, &k), 2e11 * (0.002 - 0.001), TOL_EXACT); /* ep = 0.001 */
  assert_rel(at(&d, &c, -0.01, 0, &k), 2e11 * -0.0015, TOL_EXACT);
  /* Hysteretic backbone points; the 2-point form equals the 3-point one with the midpoint */
  const double h3[] = {10.0, 0.01, 11.0, 0.03, 12.0, 0.05, -10.0, -0.01, -11.0, -0.03, -12.0,
                       -0.05, 1.0, 1.0, 0.0, 0.0, 0.0};
  const double h2[] = {10.0, 0.01, 12.0, 0.05, -10.0, -0.01, -12.0, -0.05, 1.0, 1.0, 0.0, 0.0, 0.0};
  rths_mat_desc a = mk(RTHS_MAT_HYSTERETIC, h3, 17), b2 = mk(RTHS_MAT_HYSTERETIC2, h2, 13);
  rths_mat_state ca, cb;
  assert_ok(rths_mat_init(&a, &ca));
  assert_ok(rths_mat_init(&b2, &cb));
  const double path[] = {0.005, 0.01, 0.03, 0.02, 0.06, -0.02, -0.07, 0.0};
  for (int i = 0; i < 8; ++i) {
    double ka, kb;
    const double sa = at(&a, &ca, path[i], 0, &ka), sb = at(&b2, &cb, path[i], 0, &kb);
    assert_rel(sb, sa, 1e-14);
    if (i == 1) assert_rel(sa, 10.0, TOL_EXACT);
    if (i == 2) assert_rel(sa, 11.0, TOL_EXACT);
    if (i == 4) assert_rel(sa, 12.0 + 0.01 * 50.0, TOL_EXACT); /* E3 continues past e3 */
  }
}

static int has(const char *why, const char *s) { return why && strstr(why, s) != NULL; }

static void test_invalid_named(void **st) {
  (void)st;
  const char *why = NULL;
  const double s02[] = {345e6, 2e11, 1.5, 20, 0.925, 0.15, 0, 1, 0, 1, 0};
  rths_mat_desc d = mk(RTHS_MAT_STEEL02, s02, 11);
  assert_int_equal(rths_mat_validate(&d, &why), RTHS_E_MAT_PARAM);
  assert_true(has(why, "Steel02: b"));
  d.p[RTHS_MAT_S02_B] = 0.01;
  d.p[RTHS_MAT_S02_CR2] = NAN;
  assert_int_equal(rths_mat_validate(&d, &why), RTHS_E_NONFINITE);
  assert_true(has(why, "Steel02: cR2 is NaN"));
  d.p[RTHS_MAT_S02_CR2] = 0.15;
  d.p[RTHS_MAT_S02_SIGINIT] = 400e6;
  assert_int_equal(rths_mat_validate(&d, &why), RTHS_E_MAT_PARAM);
  assert_true(has(why, "sigInit"));
  const double c01[] = {-30e6, -0.002, -6e6, -0.001};
  rths_mat_desc c = mk(RTHS_MAT_CONCRETE01, c01, 4);
  assert_int_equal(rths_mat_validate(&c, &why), RTHS_E_MAT_PARAM);
  assert_true(has(why, "Concrete01: |epsU|"));
  const double hy[] = {10, 0.01, 11, 0.005, 12, 0.05, -10, -0.01, -11, -0.03, -12, -0.05, 1, 1, 0, 0, 0};
  rths_mat_desc h = mk(RTHS_MAT_HYSTERETIC, hy, 17);
  assert_int_equal(rths_mat_validate(&h, &why), RTHS_E_MAT_PARAM);
  assert_true(has(why, "Hysteretic: e2p"));
  const double bw[] = {0.05, 1e6, 0.5, 1, 1, 1, 0, 0, 0, 1e-8, 20};
  rths_mat_desc w = mk(RTHS_MAT_BOUCWEN, bw, 11);
  assert_int_equal(rths_mat_validate(&w, &why), RTHS_E_MAT_PARAM);
  assert_true(has(why, "BoucWen: n"));
  const double sw[] = {22241.1, 2579.97, 0.096774, -1.0, 0.067, -0.132, 1.164, 0.012, 0.75, 1.10};
  rths_mat_desc s = mk(RTHS_MAT_SAWS, sw, 10);
  assert_int_equal(rths_mat_validate(&s, &why), RTHS_E_MAT_PARAM);
  assert_true(has(why, "SAWS: S0"));
  const double mx[] = {1e6, 1e4, 0.01, 0};
  rths_mat_desc m = mk(RTHS_MAT_MAXWELL, mx, 4);
  assert_int_equal(rths_mat_validate(&m, &why), RTHS_E_MAT_PARAM);
  assert_true(has(why, "Maxwell: alpha"));
  rths_mat_desc u = mk(99, s02, 1);
  assert_int_equal(rths_mat_validate(&u, &why), RTHS_E_MAT_TYPE);
  /* init refuses what validate refuses and leaves the state alone */
  rths_mat_state stt;
  memset(&stt, 0x5A, sizeof stt);
  assert_int_equal(rths_mat_init(&c, &stt), RTHS_E_MAT_PARAM);
  const unsigned char *bytes = (const unsigned char *)&stt;
  for (size_t i = 0; i < sizeof stt; ++i) assert_int_equal(bytes[i], 0x5A);
  /* defaults fill OpenSees' values */
  const double s02min[] = {345e6, 2e11, 0.01};
  rths_mat_desc dd = mk(RTHS_MAT_STEEL02, s02min, 3);
  rths_mat_defaults(&dd, 3);
  assert_close(dd.p[RTHS_MAT_S02_R0], 15.0, 0.0);
  assert_close(dd.p[RTHS_MAT_S02_A2], 1.0, 0.0);
  assert_ok(rths_mat_validate(&dd, NULL));
}

/* every type: a trial repeated from the same committed state gives the same bits, does
 * not touch the committed state, and the whole run makes no heap call */
static void test_repeatable_no_heap(void **st) {
  (void)st;
  static const struct { uint32_t t; double p[17]; } M[] = {
      {RTHS_MAT_ELASTIC, {2e11, 1e3}},
      {RTHS_MAT_ELASTIC_PP, {2e11, 0.002, -0.002, 0.0}},
      {RTHS_MAT_STEEL01, {345e6, 2e11, 0.02, 0.01, 1, 0.01, 1}},
      {RTHS_MAT_STEEL02, {345e6, 2e11, 0.01, 18, 0.925, 0.15, 0.02, 1, 0.02, 1, 10e6}},
      {RTHS_MAT_CONCRETE01, {-30e6, -0.002, -6e6, -0.006}},
      {RTHS_MAT_HYSTERETIC, {10, 0.01, 11, 0.03, 12, 0.05, -10, -0.01, -11, -0.03, -12, -0.05, 0.7, 0.3, 0.01, 0.01, 0.2}},
      {RTHS_MAT_HYSTERETIC2, {10, 0.01, 12, 0.05, -10, -0.01, -12, -0.05, 0.7, 0.3, 0.01, 0.01, 0.2}},
      {RTHS_MAT_BOUCWEN, {0.05, 1e6, 2, 5e3, 5e3, 1, 0, 0, 0, 1e-12, 50}},
      {RTHS_MAT_SAWS, {22241.1, 2579.97, 0.096774, 1544600.0, 0.067, -0.132, 1.164, 0.012, 0.75, 1.10}},
      {RTHS_MAT_VISCOUS, {5e4, 0.35, 1e-11}},
      {RTHS_MAT_MAXWELL, {1e6, 1e4, 0.5, 0}},
  };
  alloc_hook_start();
  for (size_t m = 0; m < sizeof M / sizeof M[0]; ++m) {
    rths_mat_desc d = mk(M[m].t, M[m].p, 17);
    assert_ok(rths_mat_validate(&d, NULL));
    rths_mat_state c, t1, t2, cc;
    assert_ok(rths_mat_init(&d, &c));
    for (int i = 0; i < 400; ++i) {
      const double e = 0.01 * sin(0.05 * i) * (1.0 + i / 100.0), r = 0.3 * cos(0.07 * i);
      double s1, k1, s2, k2;
      cc = c;
      assert_ok(rths_mat_trial(&d, &c, &t1, e, r, 1e-3, &s1, &k1));
      assert_ok(rths_mat_trial(&d, &c, &t2, e, r, 1e-3, &s2, &k2));
      assert_memory_equal(&t1, &t2, sizeof t1);
      assert_memory_equal(&s1, &s2, sizeof s1);
      assert_memory_equal(&c, &cc, sizeof c);
      assert_true(isfinite(s1) && isfinite(k1));
      rths_mat_commit(&c, &t1);
    }
  }
  const size_t calls = alloc_hook_stop();
  if (alloc_hook_available()) assert_int_equal(calls, 0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_elastic_and_viscous),
      cmocka_unit_test(test_steel01_slopes),
      cmocka_unit_test(test_steel02_asymptote),
      cmocka_unit_test(test_concrete01_envelope),
      cmocka_unit_test(test_elastic_pp_and_hysteretic),
      cmocka_unit_test(test_invalid_named),
      cmocka_unit_test(test_repeatable_no_heap),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
