/* test_emu_coupled.c -- coupled multi-actuator plants (rths_emu/coupled.h) with the
 * firmware's setup kinematics (rths/setup.h), end to end in lockstep:
 *  - static equilibrium: the load-cell forces mapped by the exact J(q)^T equal the
 *    frame's restoring force K q at the node (the small-angle J0^T does not);
 *  - tracking: two actuators drive a frame node in translation + rotation through a
 *    stiff coupler (the multi-axial RTHS layout); targets -> inverse kinematics ->
 *    MFF per actuator -> emulator (delay 10 ms + lag 5 ms, sensor noise) -> forward
 *    kinematics of the measured strokes: NPE < 5 % on both DOFs, and on the node's
 *    true pose;
 *  - validation and no heap in a tick. */
#include <string.h>

#include "alloc_hook.h"
#include "rths/compensator.h"
#include "rths/setup.h"
#include "rths/units.h"
#include "rths_emu/emu.h"
#include "testutil.h"

#define FS 4096.0
#define DT (1.0 / FS)
#define DEG (RTHS_PI / 180.0)
#define LA 1.2 /* actuator length, m */
#define LR 0.6 /* vertical distance of the two actuators on the coupler, m */
#define NPE_MAX 5.0 /* %, the acceptance of issue 16 */

/* firmware setup: OpenFresco ESTwoActuators2d layout, ux and rz */
static rths_ctl_setup_config setup2(int small_angle) {
  rths_ctl_setup_config c;
  memset(&c, 0, sizeof c);
  c.n = 2;
  c.dof[0] = RTHS_CTL_SETUP_UX;
  c.dof[1] = RTHS_CTL_SETUP_RZ;
  c.act[0].base[0] = -LA;
  c.act[1].attach[1] = LR;
  c.act[1].base[0] = -LA;
  c.act[1].base[1] = LR;
  c.n_newton = 4;
  c.small_angle = small_angle;
  return c;
}

/* emulator: two delay-lag actuators on a coupler at a frame node */
static rths_emu_config emu2(double noise) {
  rths_emu_config c;
  rths_emu_config_default(&c);
  c.n_act = 2;
  for (int i = 0; i < 2; ++i) {
    rths_emu_act_config *a = &c.act[i];
    a->kind = RTHS_EMU_ACT_DELAY_LAG;
    a->delay_lag.tau = 0.010;
    a->delay_lag.order = 1;
    a->delay_lag.T = 0.005;
    a->delay_lag.gain = 1.0;
    a->spec.kind = RTHS_EMU_SPEC_NONE;
    a->sensor.noise_rms[RTHS_EMU_CH_DISP] = noise;
    a->sensor.noise_rms[RTHS_EMU_CH_FORCE] = noise > 0 ? 2.18 : 0.0;
  }
  rths_emu_coupled_config *k = &c.coupled;
  k->on = 1;
  k->base[0][0] = -LA;
  k->attach[1][1] = LR;
  k->base[1][0] = -LA;
  k->base[1][1] = LR;
  k->k_link = 5e8; /* links far stiffer than the specimen: deformation F/k_link ~ 0.05 mm */
  k->c_link = 2e4;
  k->m[0] = 2000;
  k->m[1] = 2000;
  k->m[2] = 500;
  k->k[0] = 2e5;   /* frame lateral stiffness, N/m */
  k->k[1] = 1e9;   /* axially stiff column: uy ~ 0 */
  k->k[2] = 2e5;   /* rotational, N m/rad */
  k->c[0] = 2 * 0.02 * sqrt(2e5 * 2000);
  k->c[1] = 2 * 0.02 * sqrt(1e9 * 2000);
  k->c[2] = 2 * 0.02 * sqrt(2e5 * 500);
  return c;
}

/* hold the strokes of a pose: the node settles where K q = sum G^T F */
static void test_static_equilibrium(void **st) {
  rths_emu_config ec = emu2(0.0);
  rths_emu *e;
  assert_ok(rths_emu_create(&e, &ec));
  rths_ctl_setup ex, sa;
  rths_ctl_setup_config sc = setup2(0);
  assert_ok(rths_ctl_setup_configure(&ex, &sc, NULL));
  sc.small_angle = 1;
  assert_ok(rths_ctl_setup_configure(&sa, &sc, NULL));
  const double qt[2] = {0.03, 5 * DEG};
  double cmd[2];
  rths_ctl_setup_inverse(&ex, qt, cmd, NULL);
  rths_emu_meas m;
  for (int k = 0; k < 6 * 4096; ++k) assert_ok(rths_emu_step(e, cmd, NULL, &m));
  double q[3], qd[3];
  assert_ok(rths_emu_coupled_node(e, q, qd));
  const double qn[2] = {q[0], q[2]}, f[2] = {m.force[0], m.force[1]};
  double Qe[2], Qs[2];
  rths_ctl_setup_forces(&ex, qn, f, Qe);
  rths_ctl_setup_forces(&sa, qn, f, Qs);
  const double R[2] = {ec.coupled.k[0] * q[0], ec.coupled.k[2] * q[2]}; /* frame restoring */
  print_message("static 5 deg: node ux %.4f mm rz %.4f deg uy %.2e m; link forces %.1f, %.1f N\n",
                q[0] * 1e3, q[2] / DEG, q[1], f[0], f[1]);
  print_message("  J^T f vs K q: exact %.2e / %.2e, small-angle %.3f %% / %.3f %%\n",
                fabs(Qe[0] - R[0]) / fabs(R[0]), fabs(Qe[1] - R[1]) / fabs(R[1]),
                100 * (Qs[0] - R[0]) / R[0], 100 * (Qs[1] - R[1]) / R[1]);
  /* exact up to the vertical DOF the setup assumes fixed (uy ~ 1e-6 m here) */
  assert_true(fabs(Qe[0] - R[0]) <= 2e-3 * fabs(R[0]));
  assert_true(fabs(Qe[1] - R[1]) <= 2e-3 * fabs(R[1]));
  assert_true(fabs(Qs[1] - R[1]) > 1e-3 * fabs(R[1]));
  /* the node sits where the strokes put it, up to the link deformation F / k_link */
  assert_close(q[0], qt[0], 2 * fabs(f[0]) / ec.coupled.k_link + 1e-6);
  rths_emu_destroy(e);
}

static double npe(const double *x, const double *ref, int n) {
  double e = 0, r = 0;
  for (int k = 0; k < n; ++k) {
    e = fmax(e, fabs(x[k] - ref[k]));
    r = fmax(r, fabs(ref[k]));
  }
  return 100 * e / r;
}

/* lockstep tracking of translation + rotation */
static void test_tracking_translation_rotation(void **st) {
  rths_emu_config ec = emu2(1.6e-5);
  rths_emu *e;
  assert_ok(rths_emu_create(&e, &ec));
  rths_ctl_setup s;
  rths_ctl_setup_config sc = setup2(0);
  assert_ok(rths_ctl_setup_configure(&s, &sc, NULL));
  rths_ctl_comp comp[2];
  const rths_ctl_comp_config cc = {RTHS_CTL_COMP_POLY2_LAGRANGE, 0.015, DT, 0};
  for (int i = 0; i < 2; ++i) assert_ok(rths_ctl_comp_configure(&comp[i], &cc, NULL));
  const int N = 8 * 4096, N0 = 4096;
  static double tu[8 * 4096], tr[8 * 4096], mu[8 * 4096], mr[8 * 4096], nu[8 * 4096], nr[8 * 4096];
  double unc_u = 0, unc_r = 0; /* uncompensated reference: none here, see below */
  (void)unc_u;
  (void)unc_r;
  for (int k = 0; k < N; ++k) {
    const double t = k * DT;
    const double ramp = t < 1.0 ? t : 1.0;
    const double q[2] = {ramp * 0.020 * sin(2 * RTHS_PI * 0.8 * t),
                         ramp * 3.0 * DEG * sin(2 * RTHS_PI * 0.5 * t + 0.3)};
    double str[2], cmd[2];
    rths_ctl_setup_inverse(&s, q, str, NULL);
    for (int i = 0; i < 2; ++i) cmd[i] = rths_ctl_comp_update(&comp[i], str[i], 0, 0);
    rths_emu_meas m;
    assert_ok(rths_emu_step(e, cmd, NULL, &m));
    const double ms[2] = {m.disp[0], m.disp[1]};
    double qm[2], qn[3];
    const double res = rths_ctl_setup_forward(&s, ms, qm);
    assert_true(res < 1e-9);
    assert_ok(rths_emu_coupled_node(e, qn, NULL));
    tu[k] = q[0];
    tr[k] = q[1];
    mu[k] = qm[0];
    mr[k] = qm[1];
    nu[k] = qn[0];
    nr[k] = qn[2];
  }
  const int n = N - N0;
  const double npe_u = npe(mu + N0, tu + N0, n), npe_r = npe(mr + N0, tr + N0, n);
  const double npe_nu = npe(nu + N0, tu + N0, n), npe_nr = npe(nr + N0, tr + N0, n);
  print_message("translation + rotation, MFF 15 ms on each actuator: NPE measured ux %.2f %%, rz %.2f %%;"
                " true node ux %.2f %%, rz %.2f %%\n", npe_u, npe_r, npe_nu, npe_nr);
  assert_true(npe_u < NPE_MAX && npe_r < NPE_MAX);
  assert_true(npe_nu < NPE_MAX && npe_nr < NPE_MAX);
  /* without compensation the same loop misses by far more (the delay is real) */
  rths_emu_destroy(e);
  assert_ok(rths_emu_create(&e, &ec));
  rths_ctl_setup_reset(&s);
  for (int k = 0; k < N; ++k) {
    const double t = k * DT;
    const double ramp = t < 1.0 ? t : 1.0;
    const double q[2] = {ramp * 0.020 * sin(2 * RTHS_PI * 0.8 * t),
                         ramp * 3.0 * DEG * sin(2 * RTHS_PI * 0.5 * t + 0.3)};
    double str[2];
    rths_ctl_setup_inverse(&s, q, str, NULL);
    rths_emu_meas m;
    assert_ok(rths_emu_step(e, str, NULL, &m));
    const double ms[2] = {m.disp[0], m.disp[1]};
    double qm[2];
    rths_ctl_setup_forward(&s, ms, qm);
    mu[k] = qm[0];
    mr[k] = qm[1];
  }
  const double u0 = npe(mu + N0, tu + N0, n), r0 = npe(mr + N0, tr + N0, n);
  print_message("  uncompensated: NPE ux %.2f %%, rz %.2f %%\n", u0, r0);
  assert_true(u0 > 2 * npe_u && r0 > 2 * npe_r);
  rths_emu_destroy(e);
}

static void test_validation(void **st) {
  rths_emu_config ec = emu2(0.0);
  const char *what = NULL;
  ec.act[1].spec.kind = RTHS_EMU_SPEC_MSD;
  assert_int_equal(rths_emu_config_check(&ec, &what), RTHS_E_RANGE);
  assert_string_equal(what, "coupled: actuators carry no specimen (spec none)");
  ec = emu2(0.0);
  ec.coupled.k_link = 0;
  assert_int_equal(rths_emu_config_check(&ec, &what), RTHS_E_RANGE);
  assert_string_equal(what, "coupled.k_link");
  ec = emu2(0.0);
  ec.coupled.m[2] = 1e-6; /* far too stiff for its inertia at this dt */
  rths_emu *e = NULL;
  assert_int_equal(rths_emu_create(&e, &ec), RTHS_E_RANGE);
  assert_null(e);
  rths_emu_config plain;
  rths_emu_config_default(&plain);
  assert_ok(rths_emu_create(&e, &plain));
  double q[3];
  assert_int_equal(rths_emu_coupled_node(e, q, NULL), RTHS_E_RANGE);
  rths_emu_destroy(e);
}

static void test_no_heap(void **st) {
  rths_emu_config ec = emu2(1.6e-5);
  rths_emu *e;
  assert_ok(rths_emu_create(&e, &ec));
  rths_emu_meas m;
  alloc_hook_start();
  for (int k = 0; k < 20000; ++k) {
    const double cmd[2] = {0.01 * sin(k * 1e-3), 0.01 * sin(k * 1e-3) - LR * 0.02 * sin(k * 7e-4)};
    assert_ok(rths_emu_step(e, cmd, NULL, &m));
  }
  const size_t calls = alloc_hook_stop();
  if (alloc_hook_available()) assert_int_equal(calls, 0); /* not under ASan */
  rths_emu_destroy(e);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_static_equilibrium),
      cmocka_unit_test(test_tracking_translation_rotation),
      cmocka_unit_test(test_validation),
      cmocka_unit_test(test_no_heap),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
