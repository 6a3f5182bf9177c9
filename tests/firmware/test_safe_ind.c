/* test_safe_ind.c -- online energy stability indicator (rths/safe_ind.h).
 *
 * An SDOF RTHS loop: numerical m x'' + c x' + k_n x = F - f_m (explicit Newmark at the
 * tick, the measured force of the same tick, as an RTHS loop runs), specimen spring k_e
 * (+ optional dashpot c_e) behind an actuator that is a pure delay of d ticks.  The
 * critical delay comes from the SDOF stability theory (host/rths/stability.py
 * continuous_critical_delay, the same formula here): tau_c = 7.9 ms for the numbers
 * below.  Beyond it the indicator must trip HOLD (through the safety filter, reason
 * ENERGY) before the stroke limit would; below it it must never trip. */
#include <string.h>
#include "alloc_hook.h"
#include "testutil.h"
#include "rths/safe_ind.h"
#include "rths/safety.h"
#include "rths/units.h"

#define DT (1.0 / 4096)
#define M 1000.0    /* kg */
#define KN 3.0e5    /* N/m, numerical */
#define KE 1.0e5    /* N/m, specimen */
#define ZETA 0.02
#define STROKE 0.05 /* m: the displacement limit of the safety filter */
#define MAXD 4096

/* continuous critical delay of m x'' + c x' + k_n x + k_e x(t - tau) = 0 */
static double critical_delay(double m, double c, double kn, double ke) {
  const double a = m * m, b = c * c - 2 * m * kn, cc = kn * kn - ke * ke;
  const double W = (-b + sqrt(b * b - 4 * a * cc)) / (2 * a), w = sqrt(W);
  return fmod(atan2(c * w, m * W - kn) + 2 * RTHS_PI, 2 * RTHS_PI) / w;
}

static double cdamp(void) { return 2 * ZETA * sqrt(M * (KN + KE)); }

typedef struct {
  double t_ind;    /* s, indicator trip (-1: none) */
  double t_lim;    /* s, the safety filter's displacement-limit trip (-1: none) */
  double x_at_ind; /* m, max |x_m| up to the indicator trip */
  double rho_max;
  int hold_reason; /* safety filter reason at the end */
  double x_max;    /* m, max |x_m| over the run */
} run_out;

static rths_safe_ind ind;
static rths_safe_state safe;

/* One RTHS run of T seconds: delay d ticks, specimen dashpot ce (declared to the
 * indicator when declare = 1), initial displacement x0, sine load amplitude F0 at f Hz.
 * use_ind = 0: the indicator runs but does not trip the filter (to see when the
 * stroke limit would trip). */
static run_out run(int d, double ce, int declare, double x0, double F0, double f, double T,
                   int use_ind) {
  rths_safe_ind_config ic = {0};
  ic.n_act = 1;
  ic.dt = DT;
  ic.window = 4096; /* 1 s: three periods of the 3.2 Hz mode */
  ic.threshold = 1.0;
  ic.e_min = 1e-3;
  ic.e_floor = 1e-3;
  ic.hold_ticks = 1024; /* 0.25 s: longer than the 2 w ripple of a partial-period window */
  ic.c_exp[0] = declare ? ce : 0.0;
  assert_ok(rths_safe_ind_configure(&ind, &ic, NULL));
  rths_safe_config sc;
  memset(&sc, 0, sizeof sc);
  sc.n_act = 1;
  sc.dt = DT;
  sc.v_hold = 0.05;
  sc.overrun_budget = 1000;
  sc.act[0].x_min = -STROKE;
  sc.act[0].x_max = STROKE;
  sc.act[0].v_max = 10.0;
  sc.act[0].i_max = 1.0;
  assert_ok(rths_safe_configure(&safe, &sc, NULL));
  static double fifo[MAXD];
  for (int k = 0; k < MAXD; ++k) fifo[k] = x0;
  const double c = cdamp();
  double x = x0, v = 0, xm = x0, xm_prev = x0, fm = KE * x0;
  double a = (-c * v - KN * x - fm) / M;
  run_out o = {-1, -1, 0, 0, 0, 0};
  const long N = (long)(T / DT);
  for (long k = 0; k < N; ++k) {
    const double t = (k + 1) * DT;
    /* explicit Newmark (gamma = 1/2): displacement first, the command goes out */
    x = x + DT * v + 0.5 * DT * DT * a;
    const double vp = v + DT * a;
    /* the safety filter between the command and the actuator */
    const double u_req = x;
    rths_safe_input si = {&u_req, &xm, &fm, NULL, 0};
    rths_safe_output so;
    rths_safe_filter(&safe, &si, &so);
    /* actuator: pure delay of the SENT command */
    fifo[k % MAXD] = so.u_cmd[0];
    xm_prev = xm;
    xm = fifo[(k - d + MAXD * 4) % MAXD];
    if (k < d) xm = x0;
    fm = KE * xm + ce * (xm - xm_prev) / DT;
    if (safe.tripped && o.t_lim < 0 &&
        (safe.reason == RTHS_SAFE_STROKE_CMD || safe.reason == RTHS_SAFE_STROKE_MEAS))
      o.t_lim = t;
    o.x_max = fmax(o.x_max, fabs(xm));
    const double F = F0 * sin(2 * RTHS_PI * f * t);
    const double anew = (F - c * vp - KN * x - fm) / M;
    v = v + 0.5 * DT * (a + anew);
    a = anew;
    const int tr = rths_safe_ind_update(&ind, &x, &xm, &fm, c * v * v);
    if (tr && o.t_ind < 0) {
      o.t_ind = t;
      if (use_ind) rths_safe_trip(&safe, RTHS_SAFE_ENERGY, 0);
    }
    if (o.t_ind < 0) o.x_at_ind = fmax(o.x_at_ind, fabs(xm));
  }
  o.rho_max = ind.rho_max;
  o.hold_reason = safe.tripped ? (int)safe.reason : 0;
  return o;
}

static void test_critical_delay(void **st) {
  const double tc = critical_delay(M, cdamp(), KN, KE);
  print_message("SDOF m=%g kg, k_n=%g, k_e=%g N/m, zeta=%g: c=%g N s/m, critical delay %.3f ms\n",
                M, KN, KE, ZETA, cdamp(), tc * 1e3);
  /* the stability boundary equals the derived energy balance: c w = k_e sin(w tau_c) */
  const double a = M * M, b = cdamp() * cdamp() - 2 * M * KN, cc = KN * KN - KE * KE;
  const double w = sqrt((-b + sqrt(b * b - 4 * a * cc)) / (2 * a));
  assert_close(cdamp() * w, KE * sin(w * tc), 1e-9 * KE);
  assert_true(tc > 0.005 && tc < 0.012);
}

/* beyond the critical delay: the indicator trips HOLD with reason ENERGY while the
 * response is still small; the stroke limit (50 mm) would trip much later */
static void test_trips_before_limit(void **st) {
  const double tc = critical_delay(M, cdamp(), KN, KE);
  const int d = (int)ceil(1.5 * tc / DT);
  const run_out off = run(d, 0.0, 0, 0.002, 0.0, 0.0, 30.0, 0);
  const run_out on = run(d, 0.0, 0, 0.002, 0.0, 0.0, 30.0, 1);
  print_message("delay %.2f ms (1.5 tau_c): indicator trips at %.3f s (|x_m| <= %.2f mm, rho_max %.2f); "
                "stroke limit at %.3f s\n", d * DT * 1e3, on.t_ind, on.x_at_ind * 1e3, on.rho_max, off.t_lim);
  assert_true(off.t_lim > 0);          /* the loop does diverge: a stroke trip without it */
  assert_true(off.hold_reason == RTHS_SAFE_STROKE_CMD || off.hold_reason == RTHS_SAFE_STROKE_MEAS);
  assert_true(on.t_ind > 0);
  assert_true(on.t_ind < off.t_lim);   /* before the displacement limit */
  assert_true(on.x_at_ind < 0.5 * STROKE);
  assert_int_equal(on.hold_reason, RTHS_SAFE_ENERGY);
  assert_true(on.x_max < STROKE);      /* HOLD from a small amplitude: the limit never reached */
  /* a stronger instability: 2.5 tau_c, under a resonant load */
  const int d2 = (int)ceil(2.5 * tc / DT);
  const run_out off2 = run(d2, 0.0, 0, 0.0, 200.0, 3.18, 30.0, 0);
  const run_out on2 = run(d2, 0.0, 0, 0.0, 200.0, 3.18, 30.0, 1);
  print_message("delay %.2f ms (2.5 tau_c), 200 N at 3.18 Hz: indicator %.3f s (|x_m| <= %.2f mm), "
                "stroke limit %.3f s\n", d2 * DT * 1e3, on2.t_ind, on2.x_at_ind * 1e3, off2.t_lim);
  assert_true(off2.t_lim > 0 && on2.t_ind > 0 && on2.t_ind < off2.t_lim);
  assert_int_equal(on2.hold_reason, RTHS_SAFE_ENERGY);
}

/* below the critical delay it never trips: free vibration and forced response */
static void test_never_on_stable(void **st) {
  const double tc = critical_delay(M, cdamp(), KN, KE);
  const double fr[3] = {0.0, 0.5, 0.8};
  for (int j = 0; j < 3; ++j) {
    const int d = (int)floor(fr[j] * tc / DT);
    const run_out o1 = run(d, 0.0, 0, 0.01, 0.0, 0.0, 20.0, 1);
    const run_out o2 = run(d, 0.0, 0, 0.0, 300.0, 1.5 + j, 20.0, 1);
    print_message("delay %.2f ms (%.1f tau_c): rho_max free %.3f, forced %.3f\n", d * DT * 1e3,
                  fr[j], o1.rho_max, o2.rho_max);
    assert_true(o1.t_ind < 0 && o2.t_ind < 0);
    assert_int_equal(o1.hold_reason, 0);
    assert_int_equal(o2.hold_reason, 0);
  }
  /* 0.5 tau_c with noise-free resonance, and a damped specimen declared to the indicator:
   * 1.2 tau_c of the undamped loop is stable with c_e = 2000 N s/m (tau_c rises) */
  const double ce = 2000.0;
  const double tc2 = critical_delay(M, cdamp() + ce, KN, KE);
  const int d = (int)floor(1.2 * tc / DT);
  assert_true(d * DT < 0.9 * tc2);
  const run_out o3 = run(d, ce, 1, 0.01, 300.0, 3.0, 20.0, 1);
  print_message("delay %.2f ms with c_e = %g declared (tau_c %.2f ms): rho_max %.3f\n", d * DT * 1e3, ce,
                tc2 * 1e3, o3.rho_max);
  assert_true(o3.t_ind < 0);
  const int d4 = (int)floor(0.5 * tc / DT);
  const run_out o4 = run(d4, 0.0, 0, 0.0, 300.0, 3.18, 20.0, 1);
  assert_true(o4.t_ind < 0);
}

/* the window sums: a constant injected power P for W ticks gives E_inj = P W dt exactly,
 * and after the re-synchronizations the running sum equals a direct sum */
static void test_window_sums(void **st) {
  rths_safe_ind_config ic = {0};
  ic.n_act = 1;
  ic.dt = DT;
  ic.window = 100;
  ic.threshold = 1.0;
  ic.e_floor = 1.0;
  ic.hold_ticks = 1;
  assert_ok(rths_safe_ind_configure(&ind, &ic, NULL));
  /* x_m moves at 1 mm/tick while x_n is still, force 3 N: each tick injects 3e-3 J */
  for (int k = 0; k <= 1000; ++k) {
    const double xn = 0.0, xm = 1e-3 * k, f = 3.0;
    rths_safe_ind_update(&ind, &xn, &xm, &f, 0.0);
    if (k >= 100) assert_close(ind.e_inj, 0.3, 1e-12);
  }
  assert_close(ind.rho, 0.3 / 1.0, 1e-12);
}

static void test_validation(void **st) {
  rths_safe_ind_config ic = {0};
  ic.n_act = 1;
  ic.dt = DT;
  ic.window = 4096;
  ic.threshold = 1.0;
  ic.e_floor = 1e-3;
  ic.hold_ticks = 10;
  assert_ok(rths_safe_ind_configure(&ind, &ic, NULL));
  const double x = 0.001, f = 10;
  rths_safe_ind_update(&ind, &x, &x, &f, 0.0);
  static rths_safe_ind before;
  memcpy(&before, &ind, sizeof ind);
  const char *why;
  rths_safe_ind_config c = ic;
  c.window = RTHS_SAFE_IND_WINDOW + 1;
  assert_int_equal(rths_safe_ind_configure(&ind, &c, &why), RTHS_E_SAFE_IND_PARAM);
  assert_string_equal(why, "window");
  c = ic;
  c.threshold = 0;
  assert_int_equal(rths_safe_ind_configure(&ind, &c, &why), RTHS_E_SAFE_IND_PARAM);
  assert_string_equal(why, "threshold");
  c = ic;
  c.hold_ticks = 5000;
  assert_int_equal(rths_safe_ind_configure(&ind, &c, &why), RTHS_E_SAFE_IND_PARAM);
  assert_string_equal(why, "hold_ticks");
  c = ic;
  c.c_exp[0] = -1;
  assert_int_equal(rths_safe_ind_configure(&ind, &c, &why), RTHS_E_SAFE_IND_PARAM);
  assert_string_equal(why, "c_exp");
  assert_memory_equal(&ind, &before, sizeof ind);
  const double nan = NAN;
  rths_safe_ind_update(&ind, &x, &nan, &f, 0.0);
  assert_int_equal(ind.n_nonfinite, 1);
  assert_string_equal(rths_safe_reason_str(RTHS_SAFE_ENERGY), "energy");
}

static void test_no_heap(void **st) {
  rths_safe_ind_config ic = {0};
  ic.n_act = 2;
  ic.dt = DT;
  ic.window = 4096;
  ic.threshold = 1.0;
  ic.e_floor = 1e-3;
  ic.hold_ticks = 10;
  assert_ok(rths_safe_ind_configure(&ind, &ic, NULL));
  alloc_hook_start();
  for (int k = 0; k < 100000; ++k) {
    const double xn[2] = {sin(k * 1e-3), 0}, xm[2] = {sin(k * 1e-3 - 0.01), 0}, f[2] = {xm[0], 1};
    rths_safe_ind_update(&ind, xn, xm, f, 0.1);
  }
  const size_t calls = alloc_hook_stop();
  if (alloc_hook_available()) assert_int_equal(calls, 0); /* not under ASan */
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_critical_delay),  cmocka_unit_test(test_trips_before_limit),
      cmocka_unit_test(test_never_on_stable), cmocka_unit_test(test_window_sums),
      cmocka_unit_test(test_validation),      cmocka_unit_test(test_no_heap),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
