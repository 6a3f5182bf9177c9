/* test_emu_speed_equiv.c -- the displacement-control fast paths of the emulator
 * (docs/hil.md "Integration") reproduce the CVODE path (cfg.force_cvode = 1) on
 * scenario-like motions:
 *  - Maxwell damper (seed 000 scenario: K_D = 1e8 N/m, 10 ms delay + 25 Hz 2nd-order
 *    lag, 1024 Hz): own Radau IIA integrator vs CVODE at a tight tolerance;
 *  - Spencer MR damper (seed 003 scenario: 1 ms + 100 Hz lag, 4096 Hz, bang-bang
 *    current 0 / 2.25 V): closed-form current driver + Radau IIA on (z, y) vs the
 *    3-state CVODE model (which restarts at every current switch).
 * The fast paths must be closer to a tight CVODE reference (rtol 1e-10) than the
 * default CVODE path (rtol 1e-6) is, and as close as that reference is to itself
 * (CVODE at rtol 1e-10 vs 1e-12: 4e-9 Maxwell, 2e-8 MR, measured).  The work of the
 * own integrator (RADAU5 form: embedded error estimate, Jacobian kept across ticks,
 * events at the Bouc-Wen kinks) is checked from its counters. */
#include <math.h>
#include <stdlib.h>

#include "rths/units.h"
#include "rths_emu/emu.h"
#include "testutil.h"

#define TOL_EQ_MAXWELL 2e-8 /* max |f_fast - f_cvode| / max |f| (CVODE at rtol 1e-10);
                             * measured 3.7e-9 (the step-doubling Radau: 3.6e-9) */
#define TOL_EQ_MR 1e-7      /* same, MR: measured 2.0e-8 (step doubling: 5.7e-7;
                             * default CVODE: 3.6e-6) */
#define TOL_EQ_U 1e-7       /* V: current driver, closed form vs CVODE at rtol 1e-10 */
#define TOL_FAST_DEFAULT 1e-4 /* fast path vs CVODE at the default rtol 1e-6 */

/* earthquake-like command: sum of sines 0.4 .. 6 Hz (peak ~ 25 mm) plus a 16 um
 * tick-to-tick jitter like the sensor noise that reaches the command in the loop */
static double motion(int k, double dt, uint32_t *lcg) {
  static const double f[] = {0.4, 0.9, 1.7, 2.9, 4.3, 6.0};
  static const double amp[] = {8e-3, 7e-3, 5e-3, 3e-3, 1.5e-3, 1e-3};
  static const double ph[] = {0.0, 1.1, 2.3, 0.7, 4.0, 5.5};
  double t = k * dt, x = 0.0;
  for (int i = 0; i < 6; i++) x += amp[i] * sin(2.0 * RTHS_PI * f[i] * t + ph[i]);
  *lcg = *lcg * 1664525u + 1013904223u;
  double r = (double)(*lcg >> 8) / 16777216.0 - 0.5; /* U(-0.5, 0.5) */
  return x + 16e-6 * 3.4641016 * r;                  /* rms 16 um */
}

/* bang-bang current: on while the (noise-free) command and its rate have the same sign
 * (a semi-active clipped-optimal-like pattern: switches a few times per cycle) */
static double current(int k, double dt) {
  double t = k * dt;
  double x = sin(2.0 * RTHS_PI * 1.3 * t) + 0.4 * sin(2.0 * RTHS_PI * 3.1 * t);
  double v = 1.3 * cos(2.0 * RTHS_PI * 1.3 * t) + 0.4 * 3.1 * cos(2.0 * RTHS_PI * 3.1 * t);
  return x * v > 0.0 ? 2.25 : 0.0;
}

typedef struct {
  double fmax, dmax, umax;
  long steps;
  rths_emu_solver_stats st; /* own integrator's counters (fast emulator) */
} cmp_out;

static void run_pair(const rths_emu_config *base, int n, double rtol_ref, double rtol_fast,
                     cmp_out *o) {
  rths_emu_config cf = *base, cc = *base;
  cf.force_cvode = 0;
  cf.cv_rtol = rtol_fast;
  cc.force_cvode = 1;
  cc.cv_rtol = rtol_ref;
  rths_emu *ef, *ec;
  assert_ok(rths_emu_create(&ef, &cf));
  assert_ok(rths_emu_create(&ec, &cc));
  uint32_t l1 = 12345u, l2 = 12345u;
  o->fmax = o->dmax = o->umax = 0.0;
  for (int k = 0; k < n; k++) {
    double x1 = motion(k, base->dt, &l1), x2 = motion(k, base->dt, &l2), u = current(k, base->dt);
    rths_emu_meas mf, mc;
    assert_ok(rths_emu_step(ef, &x1, &u, &mf));
    assert_ok(rths_emu_step(ec, &x2, &u, &mc));
    o->fmax = fmax(o->fmax, fabs(mc.true_force[0]));
    o->dmax = fmax(o->dmax, fabs(mf.true_force[0] - mc.true_force[0]));
    o->umax = fmax(o->umax, fabs(mf.true_current[0] - mc.true_current[0]));
  }
  o->steps = rths_emu_cvode_steps(ef, 0);
  assert_ok(rths_emu_get_solver_stats(ef, 0, &o->st));
  rths_emu_destroy(ef);
  rths_emu_destroy(ec);
}

static rths_emu_config seed000_like(void) {
  rths_emu_config c;
  rths_emu_config_default(&c);
  c.dt = 1.0 / 1024.0;
  rths_emu_act_config *a = &c.act[0];
  a->kind = RTHS_EMU_ACT_DELAY_LAG;
  a->delay_lag.tau = 0.010;
  a->delay_lag.order = 2;
  a->delay_lag.wn = 157.08;
  a->delay_lag.zeta = 0.7;
  a->delay_lag.gain = 0.92;
  a->spec.kind = RTHS_EMU_SPEC_MAXWELL; /* Taylor 600 kN defaults, K_D = 1e8 N/m */
  return c;
}

static void test_maxwell_fast_matches_cvode(void **st) {
  (void)st;
  rths_emu_config c = seed000_like();
  cmp_out o;
  run_pair(&c, 8192, 1e-10, 1e-6, &o); /* 8 s */
  print_message("Maxwell: peak %.4g N, max |fast - CVODE(1e-10)| = %.3g N (%.3g rel), %.2f steps/tick\n",
                o.fmax, o.dmax, o.dmax / o.fmax, (double)o.steps / 8192.0);
  assert_true(o.fmax > 1e5); /* the motion loads the damper: C_D v^0.4 with v ~ 0.1 m/s */
  assert_true(o.dmax / o.fmax <= TOL_EQ_MAXWELL);
  cmp_out d;
  run_pair(&c, 8192, 1e-6, 1e-6, &d); /* against the default CVODE: CVODE's own error */
  print_message("Maxwell: max |fast - CVODE(1e-6)| = %.3g rel\n", d.dmax / d.fmax);
  assert_true(d.dmax / d.fmax <= TOL_FAST_DEFAULT);
}

static void test_mr_closed_form_current_matches_cvode(void **st) {
  (void)st;
  rths_emu_config c;
  rths_emu_config_default(&c); /* 4096 Hz */
  rths_emu_act_config *a = &c.act[0];
  a->kind = RTHS_EMU_ACT_DELAY_LAG;
  a->delay_lag.tau = 0.001;
  a->delay_lag.order = 2;
  a->delay_lag.wn = 628.3185;
  a->delay_lag.zeta = 0.7;
  a->spec.kind = RTHS_EMU_SPEC_MR;
  a->spec.mr.x0 = 0.0;
  cmp_out o;
  run_pair(&c, 8192, 1e-10, 1e-6, &o); /* 2 s, ~10 current switches */
  print_message("MR: peak %.4g N, max |fast - CVODE(1e-10)| = %.3g N (%.3g rel), |du| %.3g V\n",
                o.fmax, o.dmax, o.dmax / o.fmax, o.umax);
  assert_true(o.fmax > 500.0); /* the MR damper yields: ~1 kN at 2.25 V */
  assert_true(o.dmax / o.fmax <= TOL_EQ_MR);
  assert_true(o.umax <= TOL_EQ_U);
  const rths_emu_solver_stats *w = &o.st;
  print_message("MR work per tick: %.2f steps (%.3f rejected), %.2f Newton, %.2f f evals, %.3f Jacobians, "
                "%.3f factorizations; %ld events\n", (double)w->steps / w->ticks,
                (double)w->rejected / w->ticks, (double)w->newton / w->ticks, (double)w->fevals / w->ticks,
                (double)w->jacobians / w->ticks, (double)w->decompositions / w->ticks, w->events);
  assert_int_equal(w->ticks, 8192);
  /* the step-doubling integrator did 12 Radau solves (each with its own LU) per tick
   * here; embedded estimate: ~2 steps, ~1.7 Newton iterations per step */
  assert_true(w->newton <= 2 * w->accepted + w->rejected);
  assert_true(w->steps <= 3 * w->ticks);
  assert_true(w->jacobians <= w->ticks / 2); /* kept across ticks */
  assert_true(w->events > 100);              /* the command jitter reverses r often */
  cmp_out d;
  run_pair(&c, 8192, 1e-6, 1e-6, &d);
  print_message("MR: max |fast - CVODE(1e-6)| = %.3g rel\n", d.dmax / d.fmax);
  assert_true(d.dmax / d.fmax <= TOL_FAST_DEFAULT);
}

/* smooth motion (two sines, no jitter), current 1 V then 0 (one switch): one Radau step
 * per tick nearly everywhere, the Jacobian and factorizations kept across ticks, and
 * every velocity reversal handled as an event (r = 0, then z = 0) */
static void test_mr_smooth_work(void **st) {
  (void)st;
  rths_emu_config c;
  rths_emu_config_default(&c);
  rths_emu_act_config *a = &c.act[0];
  a->kind = RTHS_EMU_ACT_DELAY_LAG;
  a->delay_lag.tau = 0.001;
  a->delay_lag.order = 2;
  a->delay_lag.wn = 628.3185;
  a->delay_lag.zeta = 0.7;
  a->spec.kind = RTHS_EMU_SPEC_MR;
  a->spec.mr.x0 = 0.0;
  rths_emu_config cf = c, cc = c;
  cf.force_cvode = 0;
  cc.force_cvode = 1;
  cc.cv_rtol = 1e-10;
  rths_emu *ef, *ec;
  assert_ok(rths_emu_create(&ef, &cf));
  assert_ok(rths_emu_create(&ec, &cc));
  const int n = 8192; /* 2 s */
  double fpk = 0.0, dmax = 0.0, xprev = 0.0, vprev = 0.0;
  int reversals = 0;
  for (int k = 0; k < n; k++) {
    const double t = k * c.dt;
    double x = 0.010 * sin(2.0 * RTHS_PI * 1.5 * t) + 0.004 * sin(2.0 * RTHS_PI * 3.7 * t + 1.0);
    double u = k < n / 2 ? 1.0 : 0.0;
    rths_emu_meas mf, mc;
    assert_ok(rths_emu_step(ef, &x, &u, &mf));
    assert_ok(rths_emu_step(ec, &x, &u, &mc));
    fpk = fmax(fpk, fabs(mc.true_force[0]));
    dmax = fmax(dmax, fabs(mf.true_force[0] - mc.true_force[0]));
    const double v = x - xprev;
    if (k > 1 && v * vprev < 0.0) reversals++;
    xprev = x;
    vprev = v;
  }
  rths_emu_solver_stats w;
  assert_ok(rths_emu_get_solver_stats(ef, 0, &w));
  rths_emu_destroy(ef);
  rths_emu_destroy(ec);
  print_message("MR smooth: peak %.4g N, max |fast - CVODE(1e-10)| = %.3g rel; per tick %.3f steps, "
                "%.3f Newton, %.4f Jacobians, %.4f factorizations; %ld events, %d reversals\n",
                fpk, dmax / fpk, (double)w.steps / w.ticks, (double)w.newton / w.ticks,
                (double)w.jacobians / w.ticks, (double)w.decompositions / w.ticks, w.events, reversals);
  assert_true(fpk > 500.0);
  assert_true(dmax / fpk <= TOL_EQ_MR);
  assert_true(reversals >= 8);
  assert_true(w.events >= 2 * reversals); /* r = 0 and z = 0 at each reversal */
  assert_true(w.steps <= 1.5 * w.ticks); /* measured 1.30: the z transient after a reversal */
  assert_true(w.newton <= 2 * w.steps);
  assert_true(w.jacobians <= w.ticks / 10);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_maxwell_fast_matches_cvode),
      cmocka_unit_test(test_mr_closed_form_current_matches_cvode),
      cmocka_unit_test(test_mr_smooth_work),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
