/* test_ctl_setup.c -- experimental setup kinematics (rths/setup.h): forward(inverse(q))
 * = q over the stroke range for one, two and three actuators, OpenFresco's
 * ESTwoActuators2d nlGeom closed form, the exact force transformation against the
 * small-angle one at 5 degrees, validation, zero heap. */
#include <string.h>
#include "alloc_hook.h"
#include "testutil.h"
#include "rths/setup.h"
#include "rths/units.h"

#define TOL_RT 1e-12   /* round trip, m and rad */
#define TOL_OF 1e-15   /* same closed form, rounding only (m) */
#define DEG (RTHS_PI / 180.0)

#define LA 1.2  /* actuator length, m */
#define LR 0.6  /* rigid link (vertical distance between the two actuators), m */

/* one actuator inclined 30 degrees to the controlled x translation */
static rths_ctl_setup_config one(void) {
  rths_ctl_setup_config c;
  memset(&c, 0, sizeof c);
  c.n = 1;
  c.dof[0] = RTHS_CTL_SETUP_UX;
  c.act[0].base[0] = -LA * cos(30 * DEG);
  c.act[0].base[1] = -LA * sin(30 * DEG);
  c.n_newton = 8;
  return c;
}

/* OpenFresco ESTwoActuators2d, actuators left: actuator 0 horizontal at the node,
 * actuator 1 horizontal at height L on the coupler; controls ux and rz */
static rths_ctl_setup_config two(void) {
  rths_ctl_setup_config c;
  memset(&c, 0, sizeof c);
  c.n = 2;
  c.dof[0] = RTHS_CTL_SETUP_UX;
  c.dof[1] = RTHS_CTL_SETUP_RZ;
  c.act[0].base[0] = -LA;
  c.act[1].attach[1] = LR;
  c.act[1].base[0] = -LA;
  c.act[1].base[1] = LR;
  c.n_newton = 8;
  return c;
}

/* three actuators in an L: one horizontal on the coupler, two vertical under it */
static rths_ctl_setup_config three(void) {
  rths_ctl_setup_config c;
  memset(&c, 0, sizeof c);
  c.n = 3;
  c.dof[0] = RTHS_CTL_SETUP_UX;
  c.dof[1] = RTHS_CTL_SETUP_UY;
  c.dof[2] = RTHS_CTL_SETUP_RZ;
  c.act[0].attach[1] = 0.3;
  c.act[0].base[0] = -1.5;
  c.act[0].base[1] = 0.3;
  c.act[1].attach[0] = -0.5;
  c.act[1].base[0] = -0.5;
  c.act[1].base[1] = -1.0;
  c.act[2].attach[0] = 0.5;
  c.act[2].base[0] = 0.5;
  c.act[2].base[1] = -1.0;
  c.n_newton = 8;
  return c;
}

/* forward(inverse(q)) = q from a cold start (small-angle estimate), 8 Newton steps */
static double round_trip(rths_ctl_setup_config c, const double *lo, const double *hi, int m) {
  rths_ctl_setup s;
  assert_ok(rths_ctl_setup_configure(&s, &c, NULL));
  const uint32_t n = c.n;
  double worst = 0, smax = 0;
  int idx[3] = {0, 0, 0};
  for (;;) {
    double q[3], str[3], back[3];
    for (uint32_t j = 0; j < n; ++j) q[j] = lo[j] + (hi[j] - lo[j]) * idx[j] / (m - 1);
    rths_ctl_setup_inverse(&s, q, str, NULL);
    rths_ctl_setup_reset(&s);
    const double res = rths_ctl_setup_forward(&s, str, back);
    assert_true(res <= 1e-13);
    for (uint32_t j = 0; j < n; ++j) {
      worst = fmax(worst, fabs(back[j] - q[j]));
      smax = fmax(smax, fabs(str[j]));
    }
    uint32_t j = 0;
    while (j < n && ++idx[j] == m) idx[j++] = 0;
    if (j == n) break;
  }
  print_message("%u actuator(s): round trip worst %.3g over strokes up to %.3f m\n", n, worst, smax);
  return worst;
}

static void test_round_trip(void **st) {
  const double lo1[1] = {-0.25}, hi1[1] = {0.25};
  assert_true(round_trip(one(), lo1, hi1, 101) <= TOL_RT);
  const double lo2[2] = {-0.2, -10 * DEG}, hi2[2] = {0.2, 10 * DEG};
  assert_true(round_trip(two(), lo2, hi2, 41) <= TOL_RT);
  const double lo3[3] = {-0.2, -0.05, -10 * DEG}, hi3[3] = {0.2, 0.05, 10 * DEG};
  assert_true(round_trip(three(), lo3, hi3, 15) <= TOL_RT);
}

/* in a tick: warm start, 3 Newton steps, a 1 Hz translation + rotation at 4096 Hz */
static void test_warm_start_trajectory(void **st) {
  rths_ctl_setup s;
  rths_ctl_setup_config c = two();
  c.n_newton = 3;
  assert_ok(rths_ctl_setup_configure(&s, &c, NULL));
  double worst = 0;
  for (int k = 0; k < 8192; ++k) {
    const double t = k / 4096.0;
    const double q[2] = {0.15 * sin(2 * RTHS_PI * t), 8 * DEG * sin(2 * RTHS_PI * 1.3 * t + 0.4)};
    double str[2], back[2];
    rths_ctl_setup_inverse(&s, q, str, NULL);
    rths_ctl_setup_forward(&s, str, back);
    worst = fmax(worst, fmax(fabs(back[0] - q[0]), fabs(back[1] - q[1])));
  }
  print_message("warm start, 3 iterations per tick: worst error %.3g\n", worst);
  assert_true(worst <= TOL_RT);
}

/* the inverse map equals OpenFresco ESTwoActuators2d::transfTrialDisp (nlGeom = 1,
 * actuators left): act0 = d0, act1 = sqrt((d0 - L sin t + La1)^2 + (L cos t - L)^2) - La1 */
static void test_openfresco_closed_form(void **st) {
  rths_ctl_setup s;
  rths_ctl_setup_config c = two();
  assert_ok(rths_ctl_setup_configure(&s, &c, NULL));
  for (int i = -10; i <= 10; ++i)
    for (int j = -10; j <= 10; ++j) {
      const double d0 = 0.02 * i, th = 1.0 * DEG * j;
      const double q[2] = {d0, th};
      double str[2];
      rths_ctl_setup_inverse(&s, q, str, NULL);
      const double of1 = sqrt(pow(d0 - LR * sin(th) + LA, 2) + pow(LR * cos(th) - LR, 2)) - LA;
      assert_close(str[0], d0, TOL_OF);
      assert_close(str[1], of1, TOL_OF);
    }
  /* small angle = OpenFresco nlGeom = 0: act1 = d0 - L theta; forces f0 = Fx + M/L, f1 = -M/L */
  c.small_angle = 1;
  assert_ok(rths_ctl_setup_configure(&s, &c, NULL));
  const double q[2] = {0.05, 3 * DEG};
  double str[2];
  rths_ctl_setup_inverse(&s, q, str, NULL);
  assert_close(str[1], 0.05 - LR * 3 * DEG, TOL_OF);
  const double Q[2] = {1000.0, 300.0};
  double f[2];
  assert_ok(rths_ctl_setup_act_forces(&s, q, Q, f));
  assert_close(f[0], 1000.0 + 300.0 / LR, 1e-9);
  assert_close(f[1], -300.0 / LR, 1e-9);
}

/* The 5-degree comparison.  Pose ux = 10 mm, rz = 5 deg; the specimen's restoring
 * forces at the node Q = (Fx, M) = (10 kN, 5 kN m); the actuators carry f = J(q)^-T Q.
 * Back to the model's DOFs: the exact transformation J(q)^T f recovers Q (rounding); the
 * small-angle one J0^T f is off by terms of order 1 - cos(5 deg) = 0.38 % (derived: row
 * 1 of J is (e_x, L(e_x cos t + e_y sin t)) vs (1, -L), |e_y| ~ L t^2 / (2 La)). */
static void test_force_transformation_5deg(void **st) {
  rths_ctl_setup ex, sa;
  rths_ctl_setup_config c = two();
  assert_ok(rths_ctl_setup_configure(&ex, &c, NULL));
  c.small_angle = 1;
  assert_ok(rths_ctl_setup_configure(&sa, &c, NULL));
  const double q[2] = {0.010, 5 * DEG};
  const double Q[2] = {10e3, 5e3};
  double f[2], Qe[2], Qs[2];
  assert_ok(rths_ctl_setup_act_forces(&ex, q, Q, f));
  rths_ctl_setup_forces(&ex, q, f, Qe);
  rths_ctl_setup_forces(&sa, q, f, Qs);
  const double ee = fmax(fabs(Qe[0] - Q[0]) / Q[0], fabs(Qe[1] - Q[1]) / Q[1]);
  const double es0 = (Qs[0] - Q[0]) / Q[0], es1 = (Qs[1] - Q[1]) / Q[1];
  /* displacements: small-angle forward of the exact strokes */
  double str[2], qs[2];
  rths_ctl_setup_inverse(&ex, q, str, NULL);
  rths_ctl_setup_forward(&sa, str, qs);
  print_message("5 deg, ux = 10 mm, Q = (10 kN, 5 kN m): actuator forces %.1f N, %.1f N\n", f[0], f[1]);
  print_message("  exact transformation: max rel. error %.3g\n", ee);
  print_message("  small-angle: Fx %+.4f %%, M %+.4f %%; displacements ux %+.4f mm, rz %+.5f deg\n",
                100 * es0, 100 * es1, 1e3 * (qs[0] - q[0]), (qs[1] - q[1]) / DEG);
  assert_true(ee <= 1e-12);
  assert_true(fmax(fabs(es0), fabs(es1)) > 1e-3);  /* a real error at 5 degrees */
  assert_true(fmax(fabs(es0), fabs(es1)) < 5e-2);  /* of the derived order */
}

/* virtual work: Q . dq = f . ds for a small displacement (checks J^T, independent of J) */
static void test_virtual_work(void **st) {
  rths_ctl_setup s;
  rths_ctl_setup_config c = three();
  assert_ok(rths_ctl_setup_configure(&s, &c, NULL));
  const double q[3] = {0.07, -0.02, 6 * DEG}, f[3] = {1200, -800, 300}, h = 1e-6;
  double Q[3];
  rths_ctl_setup_forces(&s, q, f, Q);
  for (int j = 0; j < 3; ++j) {
    double qp[3] = {q[0], q[1], q[2]}, qm[3] = {q[0], q[1], q[2]}, sp[3], sm[3];
    qp[j] += h;
    qm[j] -= h;
    rths_ctl_setup_inverse(&s, qp, sp, NULL);
    rths_ctl_setup_inverse(&s, qm, sm, NULL);
    const double w = (f[0] * (sp[0] - sm[0]) + f[1] * (sp[1] - sm[1]) + f[2] * (sp[2] - sm[2])) / (2 * h);
    assert_close(Q[j], w, 1e-6 * fabs(Q[j]) + 1e-6);
  }
}

static void test_validation(void **st) {
  rths_ctl_setup s;
  rths_ctl_setup_config good = two();
  assert_ok(rths_ctl_setup_configure(&s, &good, NULL));
  double str[2] = {0.01, 0.0}, q[2];
  rths_ctl_setup_forward(&s, str, q);
  rths_ctl_setup before;
  memcpy(&before, &s, sizeof s);
  const char *why;
  rths_ctl_setup_config c = good;
  c.act[1].attach[1] = 0.0; /* both at the node: rotation uncontrollable */
  c.act[1].base[1] = 0.0;
  assert_int_equal(rths_ctl_setup_configure(&s, &c, &why), RTHS_E_CTL_SETUP_GEOM);
  assert_string_equal(why, "act (J0 singular)");
  c = good;
  c.act[0].base[0] = 0.0; /* zero length */
  assert_int_equal(rths_ctl_setup_configure(&s, &c, &why), RTHS_E_CTL_SETUP_GEOM);
  assert_string_equal(why, "act (zero length)");
  c = good;
  c.dof[1] = RTHS_CTL_SETUP_UX;
  assert_int_equal(rths_ctl_setup_configure(&s, &c, &why), RTHS_E_CTL_PARAM);
  assert_string_equal(why, "dof (repeated)");
  c = good;
  c.n_newton = 0;
  assert_int_equal(rths_ctl_setup_configure(&s, &c, &why), RTHS_E_CTL_PARAM);
  c = good;
  c.n = 4;
  assert_int_equal(rths_ctl_setup_configure(&s, &c, &why), RTHS_E_CAPACITY);
  c = good;
  c.act[1].base[0] = NAN;
  assert_int_equal(rths_ctl_setup_configure(&s, &c, &why), RTHS_E_NONFINITE);
  assert_memory_equal(&s, &before, sizeof s);
  /* a non-finite stroke changes nothing */
  const double bad[2] = {NAN, 0.0};
  assert_true(isnan(rths_ctl_setup_forward(&s, bad, q)));
  assert_memory_equal(&s, &before, sizeof s);
}

static void test_no_heap(void **st) {
  rths_ctl_setup s;
  rths_ctl_setup_config c = three();
  assert_ok(rths_ctl_setup_configure(&s, &c, NULL));
  alloc_hook_start();
  double acc = 0;
  for (int k = 0; k < 100000; ++k) {
    const double q[3] = {0.1 * sin(k * 1e-3), 0.01 * cos(k * 2e-3), 0.1 * sin(k * 7e-4)};
    double str[3], back[3], Q[3];
    const double f[3] = {100, 200, 300};
    rths_ctl_setup_inverse(&s, q, str, NULL);
    acc += rths_ctl_setup_forward(&s, str, back);
    rths_ctl_setup_forces(&s, back, f, Q);
    acc += Q[0];
  }
  const size_t calls = alloc_hook_stop();
  if (alloc_hook_available()) assert_int_equal(calls, 0); /* not under ASan */
  assert_true(isfinite(acc));
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_round_trip),
      cmocka_unit_test(test_warm_start_trajectory),
      cmocka_unit_test(test_openfresco_closed_form),
      cmocka_unit_test(test_force_transformation_5deg),
      cmocka_unit_test(test_virtual_work),
      cmocka_unit_test(test_validation),
      cmocka_unit_test(test_no_heap),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
