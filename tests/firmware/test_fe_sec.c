/* test_fe_sec.c -- 2D fiber sections (rths/fe_section.h) against theory: fiber
 * generation (counts, areas, centroids), the elastic section's EA and EI of the fiber
 * discretization, the centroid shift, and bad input refused with the argument named. */
#include <string.h>
#include "testutil.h"
#include "rths/fe_section.h"

#define TOL_EXACT 1e-12

static rths_sec_fiber fib[RTHS_SEC_MAX_FIBERS];

static rths_mat_desc elastic(double E) {
  rths_mat_desc d;
  memset(&d, 0, sizeof d);
  d.type = RTHS_MAT_ELASTIC;
  d.p[RTHS_MAT_EL_E] = E;
  return d;
}

static void test_patch_rect_and_layer(void **st) {
  (void)st;
  uint32_t n = 0;
  const char *why = NULL;
  /* b = 0.3 (z), h = 0.5 (y), 10 x 3 fibers */
  assert_ok(rths_sec_patch_rect(0, 10, 3, -0.25, -0.15, 0.25, 0.15, fib, RTHS_SEC_MAX_FIBERS, &n, &why));
  assert_int_equal(n, 30);
  double A = 0.0;
  for (uint32_t i = 0; i < n; ++i) {
    assert_rel(fib[i].area, 0.05 * 0.1, TOL_EXACT);
    A += fib[i].area;
  }
  assert_rel(A, 0.15, TOL_EXACT);
  assert_rel(fib[0].y, -0.25 + 0.025, TOL_EXACT); /* first cell along IJ (y) */
  assert_rel(fib[9].y, 0.25 - 0.025, TOL_EXACT);
  /* layer: 3 bars from y = 0.2 to y = -0.2 (z ignored); one bar: the midpoint */
  assert_ok(rths_sec_layer_straight(1, 3, 5e-4, 0.2, -0.1, -0.2, 0.1, fib, RTHS_SEC_MAX_FIBERS, &n, &why));
  assert_int_equal(n, 33);
  assert_rel(fib[30].y, 0.2, TOL_EXACT);
  assert_close(fib[31].y, 0.0, 1e-15);
  assert_rel(fib[32].y, -0.2, TOL_EXACT);
  assert_int_equal(fib[32].mat, 1);
  assert_ok(rths_sec_layer_straight(1, 1, 5e-4, 0.2, 0.0, 0.1, 0.0, fib, RTHS_SEC_MAX_FIBERS, &n, &why));
  assert_rel(fib[33].y, 0.15, TOL_EXACT);
  /* quad patch: a trapezoid's total area and first moment (polygon formulas) */
  uint32_t m = 0;
  const double v[8] = {-0.2, -0.1, 0.2, -0.2, 0.2, 0.2, -0.2, 0.1}; /* I J K L, counter-clockwise */
  assert_ok(rths_sec_patch_quad(0, 8, 4, v, fib, RTHS_SEC_MAX_FIBERS, &m, &why));
  double Aq = 0.0, Qq = 0.0;
  for (uint32_t i = 0; i < m; ++i) {
    Aq += fib[i].area;
    Qq += fib[i].area * fib[i].y;
  }
  /* trapezoid: heights 0.2 at y = -0.2 and 0.4 at y = 0.2 over a width of 0.4 */
  assert_rel(Aq, 0.5 * (0.2 + 0.4) * 0.4, 1e-12);
  const double ybar = 0.4 * (0.2 + 2 * 0.4) / (3 * (0.2 + 0.4)) - 0.2; /* centroid of a trapezoid */
  assert_rel(Qq / Aq, ybar, 1e-12);
}

static void test_elastic_section(void **st) {
  (void)st;
  uint32_t n = 0;
  const double E = 2e11, b = 0.3, h = 0.5;
  const uint32_t nf = 20;
  assert_ok(rths_sec_patch_rect(0, nf, 1, -h / 2, -b / 2, h / 2, b / 2, fib, RTHS_SEC_MAX_FIBERS, &n, NULL));
  rths_mat_desc m = elastic(E);
  rths_sec s;
  assert_ok(rths_sec_prepare(fib, n, &m, 1, 0, &s, NULL));
  assert_close(s.y_bar, 0.0, 1e-15);
  rths_mat_state c[64], t[64];
  rths_sec_init(&s, c);
  double f[2], ks[4];
  const double eps0 = 1e-4, kappa = 2e-3;
  assert_ok(rths_sec_trial(&s, c, t, eps0, kappa, 0, 0, 0, f, ks));
  /* midpoint fibers: I = b h^3 / 12 (1 - 1/nf^2) */
  const double A = b * h, I = b * h * h * h / 12.0 * (1.0 - 1.0 / (nf * nf));
  assert_rel(ks[0], E * A, TOL_EXACT);
  assert_rel(ks[3], E * I, TOL_EXACT);
  assert_close(ks[1], 0.0, 1e-6 * E * A * h);
  assert_rel(f[0], E * A * eps0, TOL_EXACT);
  assert_rel(f[1], E * I * kappa, 1e-11); /* M = -sum sigma A y with eps = eps0 - y kappa */
  double k0[4];
  rths_sec_initial_tangent(&s, k0);
  assert_rel(k0[3], E * I, TOL_EXACT);
  /* a section shifted by 1 m has the same response about its centroid; with
   * -noCentroid the axial strain at y = 0 couples: N = EA (eps0 + y0 kappa) */
  for (uint32_t i = 0; i < n; ++i) fib[i].y += 1.0;
  assert_ok(rths_sec_prepare(fib, n, &m, 1, 0, &s, NULL));
  assert_rel(s.y_bar, 1.0, 1e-14);
  assert_ok(rths_sec_trial(&s, c, t, eps0, kappa, 0, 0, 0, f, ks));
  assert_rel(f[1], E * I * kappa, 1e-9);
  assert_ok(rths_sec_prepare(fib, n, &m, 1, RTHS_SEC_NO_CENTROID, &s, NULL));
  assert_ok(rths_sec_trial(&s, c, t, eps0, kappa, 0, 0, 0, f, ks));
  assert_rel(f[0], E * A * (eps0 - 1.0 * kappa), 1e-10);
}

static int has(const char *why, const char *s) { return why && strstr(why, s) != NULL; }

static void test_bad_input(void **st) {
  (void)st;
  const char *why = NULL;
  uint32_t n = 0;
  rths_mat_desc m = elastic(2e11);
  rths_sec s;
  assert_int_equal(rths_sec_prepare(fib, 0, &m, 1, 0, &s, &why), RTHS_E_SEC_FIBERS);
  assert_true(has(why, "no fibers"));
  assert_int_equal(rths_sec_prepare(fib, RTHS_SEC_MAX_FIBERS + 1, &m, 1, 0, &s, &why), RTHS_E_SEC_FIBERS);
  /* clockwise vertices: negative cell areas */
  assert_int_equal(rths_sec_patch_rect(0, 2, 2, 0.25, -0.15, -0.25, 0.15, fib, RTHS_SEC_MAX_FIBERS, &n, &why),
                   RTHS_E_SEC_PARAM);
  assert_int_equal(n, 0);
  assert_true(has(why, "counter-clockwise"));
  assert_int_equal(rths_sec_patch_rect(0, 0, 2, -0.25, -0.15, 0.25, 0.15, fib, RTHS_SEC_MAX_FIBERS, &n, &why),
                   RTHS_E_SEC_PARAM);
  assert_true(has(why, "numSubdiv"));
  assert_int_equal(rths_sec_patch_rect(0, 20, 20, -0.25, -0.15, 0.25, 0.15, fib, RTHS_SEC_MAX_FIBERS, &n, &why),
                   RTHS_E_CAPACITY);
  assert_int_equal(rths_sec_layer_straight(0, 3, -1.0, 0, 0, 1, 0, fib, RTHS_SEC_MAX_FIBERS, &n, &why),
                   RTHS_E_SEC_PARAM);
  assert_true(has(why, "areaFiber"));
  assert_ok(rths_sec_layer_straight(3, 3, 1e-4, 0, 0, 1, 0, fib, RTHS_SEC_MAX_FIBERS, &n, &why));
  assert_int_equal(rths_sec_prepare(fib, n, &m, 1, 0, &s, &why), RTHS_E_SEC_MAT);
  assert_true(has(why, "material index"));
  /* a fiber whose material is invalid: the material's own message */
  fib[0].mat = 0;
  fib[1].mat = fib[2].mat = 0;
  m.p[RTHS_MAT_EL_ETA] = -1.0;
  assert_int_equal(rths_sec_prepare(fib, n, &m, 1, 0, &s, &why), RTHS_E_MAT_PARAM);
  assert_true(has(why, "Elastic: eta"));
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_patch_rect_and_layer),
      cmocka_unit_test(test_elastic_section),
      cmocka_unit_test(test_bad_input),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
