/* test_exec_tick.c -- the composed tick: a full configuration (MKR-alpha with elements,
 * ATS or MFF, MR bang-bang, hybrid-damper IFF, safety, telemetry) driven against a
 * simple lab (the actuator reaches the command one tick late, the specimen is a
 * spring): zero heap over 1e6 ticks, every sample in the ring, faults ramp to hold. */
#include <string.h>
#include "testutil.h"
#include "alloc_hook.h"
#include "cfg_build.h"
#include "rths/exec.h"

#ifdef RTHS_SANITIZE
#define LONG_TICKS 100000u /* ASan/UBSan build: the heap count is not available anyway */
#else
#define LONG_TICKS 1000000u
#endif

static rths_exec X;
static uint8_t blob[2u << 20];
static rths_hal_in in;
static rths_hal_out out;
static double k_spec;
static rths_telem_sample samp;

/* one period of the toy lab: measured = last command; force = k x */
static void lab_tick(void) {
  rths_exec_tick(&X, &in, &out);
  in.disp[0] = out.cmd_disp[0];
  in.force[0] = k_spec * in.disp[0];
  in.current[0] = out.cmd_current[0];
}

static rths_status cmd(rths_cmd c) {
  const uint32_t s = rths_exec_post(&X, c);
  assert_true(s != 0);
  lab_tick();
  rths_status r = RTHS_E_NULL;
  assert_true(rths_exec_result(&X, s, &r));
  return r;
}

static void drain(uint64_t *count) {
  while (rths_telem_pop(rths_exec_telem(&X), &samp)) (*count)++;
}

static void load_cfg(const cfg_spec *c) {
  assert_ok(rths_exec_init(&X));
  memset(&in, 0, sizeof in);
  k_spec = c->k_spec;
  const uint32_t n = cfg_build(c, blob, sizeof blob);
  assert_true(n > 0);
  rths_status st = rths_exec_stage_blob(&X, blob, n);
  if (st != RTHS_OK) print_error("stage: %s (%s)\n", rths_status_str(st), rths_exec_stage_why(&X));
  assert_ok(st);
  assert_ok(cmd(RTHS_CMD_LOAD));
}

static void arm_and_start(void) {
  assert_ok(cmd(RTHS_CMD_ARM));
  for (int k = 0; k < 100000; ++k) {
    const uint32_t s = rths_exec_post(&X, RTHS_CMD_START);
    lab_tick();
    rths_status r;
    assert_true(rths_exec_result(&X, s, &r));
    if (r == RTHS_OK) return;
    assert_int_equal(r, RTHS_E_EXEC_STATE);
  }
  fail_msg("START never accepted");
}

static void full_config(cfg_spec *c, uint32_t comp) {
  cfg_default(c);
  c->comp = comp;
  c->with_mr = 1;
  c->with_iff = 1;
  c->with_bw = 1;
  c->duration = 1e5; /* never DONE within the test */
}

static void run_no_heap(uint32_t comp) {
  cfg_spec c;
  full_config(&c, comp);
  load_cfg(&c);
  arm_and_start();
  uint64_t got = 0;
  drain(&got);
  got = 0;
  alloc_hook_start();
  for (uint32_t k = 0; k < LONG_TICKS; ++k) {
    lab_tick();
    if ((k & 1023u) == 0) drain(&got);
  }
  const size_t allocs = alloc_hook_stop();
  drain(&got);
  if (alloc_hook_available()) assert_int_equal(allocs, 0);
  rths_exec_status st;
  rths_exec_get_status(&X, &st);
  if (st.state != RTHS_RUN_RUNNING)
    print_error("state %u fault %u last_error %u\n", st.state, st.fault, st.last_error);
  assert_int_equal(st.state, RTHS_RUN_RUNNING);
  assert_int_equal(st.telem_dropped, 0);
  assert_int_equal(got, LONG_TICKS); /* one sample per tick, none lost */
  /* the structure moved: the top floor responds to the sine load */
  assert_true(fabs(samp.ch[RTHS_TC_MON2]) > 0.0);
  assert_true(isfinite(samp.ch[RTHS_TC_ACT0_CMD]));
}

static void test_full_tick_no_heap_ats(void **st) {
  (void)st;
  run_no_heap(5);
}

static void test_full_tick_no_heap_mff(void **st) {
  (void)st;
  run_no_heap(2);
}

/* A non-finite force reading trips the safety filter: HOLD, reason recorded, the
 * command ramps at <= v_hold dt per tick, telemetry keeps flowing. */
static void test_nan_force_ramps_to_hold(void **st) {
  (void)st;
  cfg_spec c;
  cfg_default(&c);
  c.comp = 0;
  c.load_amp = 2e4;
  load_cfg(&c);
  arm_and_start();
  for (int k = 0; k < 4096; ++k) lab_tick();
  const double before = out.cmd_disp[0];
  in.force[0] = NAN;
  rths_exec_tick(&X, &in, &out);
  rths_exec_status s;
  rths_exec_get_status(&X, &s);
  assert_int_equal(s.state, RTHS_RUN_HOLD);
  assert_int_equal(s.fault, RTHS_SAFE_NONFINITE);
  const double vdt = 0.05 / c.rate + 1e-15; /* v_hold = 0.05 m/s (SAFETY_GLOBAL) */
  assert_true(fabs(out.cmd_disp[0] - before) <= vdt);
  double prev = out.cmd_disp[0];
  uint64_t n0 = rths_telem_count(rths_exec_telem(&X));
  const uint64_t d0 = rths_exec_telem(&X)->dropped;
  for (int k = 0; k < 2000; ++k) {
    lab_tick();
    assert_true(fabs(out.cmd_disp[0] - prev) <= vdt);
    prev = out.cmd_disp[0];
  }
  /* every sample stored, or the ring (by need, RTHS_TELEM_ARENA) full and counting */
  assert_true(rths_telem_count(rths_exec_telem(&X)) >= n0 + 2000 ||
              rths_exec_telem(&X)->dropped > d0);
  /* START is illegal now; RESET returns to CONFIGURED */
  assert_int_equal(cmd(RTHS_CMD_START), RTHS_E_EXEC_STATE);
  assert_ok(cmd(RTHS_CMD_RESET));
}

/* An integrator that diverges (explicit Newmark far beyond Omega = 2) is caught: the
 * step error is recorded and the actuator holds instead of following inf/NaN. */
static void test_divergence_holds(void **st) {
  (void)st;
  cfg_spec c;
  cfg_default(&c);
  c.integrator = 5; /* explicit Newmark: Omega = omega dt must be <= 2 */
  c.k = 1e12;       /* omega ~ 6e4 rad/s at 4096 Hz: Omega ~ 15 */
  c.comp = 0;
  c.zeta = 0;
  c.stroke = 10.0;  /* the schema's largest stroke and velocity: the state blows up inside */
  c.v_max = 100.0;  /* the integrator long before (Omega ~ 15 grows ~200x per step) */
  load_cfg(&c);
  arm_and_start();
  rths_exec_status s;
  int k = 0;
  for (; k < 100000; ++k) {
    lab_tick();
    rths_exec_get_status(&X, &s);
    if (s.state != RTHS_RUN_RUNNING) break;
    assert_true(isfinite(out.cmd_disp[0]));
  }
  assert_int_equal(s.state, RTHS_RUN_HOLD);
  assert_true(s.last_error == RTHS_E_INT_DIVERGED || s.fault != 0);
  for (int j = 0; j < 100; ++j) {
    lab_tick();
    assert_true(isfinite(out.cmd_disp[0]));
  }
}

/* The backend flags periods without a new sample (stale): a short loss is bridged, a
 * loss longer than the sensor timeout (64 ticks by default) trips SENSOR_LOST. */
static void test_sensor_loss(void **st) {
  (void)st;
  cfg_spec c;
  cfg_default(&c);
  c.comp = 0;
  load_cfg(&c);
  arm_and_start();
  in.stale = 1;
  for (int k = 0; k < 64; ++k) rths_exec_tick(&X, &in, &out); /* reading held */
  in.stale = 0;
  lab_tick();
  rths_exec_status s;
  rths_exec_get_status(&X, &s);
  assert_int_equal(s.state, RTHS_RUN_RUNNING);
  in.stale = 1;
  for (int k = 0; k < 65; ++k) rths_exec_tick(&X, &in, &out);
  rths_exec_get_status(&X, &s);
  assert_int_equal(s.state, RTHS_RUN_HOLD);
  assert_int_equal(s.fault, RTHS_SAFE_SENSOR_LOST);
  in.stale = 0;
}

/* Live gains: the compensator delay is slewed at RTHS_EXEC_TAU_SLEW (no command step),
 * bad updates are refused with their code, ATS freeze only where there is an ATS. */
static void test_live_gains(void **st) {
  (void)st;
  cfg_spec c;
  cfg_default(&c);
  c.comp = 2; /* MFF, tau 10 ms */
  load_cfg(&c);
  arm_and_start();
  const double two = 0.02, bad = 2.0, one = 1.0;
  assert_int_equal(rths_exec_gains(&X, RTHS_GAIN_ATS_FREEZE, 0, &one, 1), RTHS_E_CTL_KIND);
  assert_int_equal(rths_exec_gains(&X, RTHS_GAIN_COMP_TAU, 5, &two, 1), RTHS_E_RANGE);
  assert_int_equal(rths_exec_gains(&X, RTHS_GAIN_COMP_TAU, 0, &bad, 1), RTHS_E_CTL_PARAM);
  assert_int_equal(rths_exec_gains(&X, 99, 0, &two, 1), RTHS_E_CTL_KIND);
  assert_ok(rths_exec_gains(&X, RTHS_GAIN_COMP_TAU, 0, &two, 1));
  assert_int_equal(rths_exec_gains(&X, RTHS_GAIN_COMP_TAU, 0, &two, 1), RTHS_E_EXEC_STATE);
  const rths_exec_slot *s = &X.slot[atomic_load(&X.active)];
  double prev = s->act[0].comp.cfg.tau;
  assert_close(prev, 0.01, 1e-15);
  const double step = RTHS_EXEC_TAU_SLEW / c.rate;
  for (int k = 0; k < 2 * 4096; ++k) {
    lab_tick();
    const double tau = s->act[0].comp.cfg.tau;
    assert_true(tau - prev <= step + 1e-15 && tau >= prev);
    prev = tau;
  }
  assert_close(prev, 0.02, 1e-12); /* 0.01 s at 0.01 s/s: reached after 1 s */
  rths_exec_status ss;
  rths_exec_get_status(&X, &ss);
  assert_int_equal(ss.state, RTHS_RUN_RUNNING);
}

/* A configuration that fails validation leaves the active one in place. */
static void test_rejected_config_keeps_active(void **st) {
  (void)st;
  cfg_spec c;
  cfg_default(&c);
  load_cfg(&c);
  rths_exec_status a, b;
  rths_exec_get_status(&X, &a);
  c.rho_inf = 1.5; /* outside [0, 1] */
  const uint32_t n = cfg_build(&c, blob, sizeof blob);
  assert_int_equal(rths_exec_stage_blob(&X, blob, n), RTHS_E_INT_RHO);
  assert_non_null(rths_exec_stage_why(&X));
  assert_int_equal(cmd(RTHS_CMD_LOAD), RTHS_E_EXEC_NO_CONFIG);
  rths_exec_get_status(&X, &b);
  assert_int_equal(a.config_id, b.config_id);
  assert_int_equal(b.state, RTHS_RUN_CONFIGURED);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_full_tick_no_heap_ats),
      cmocka_unit_test(test_full_tick_no_heap_mff),
      cmocka_unit_test(test_nan_force_ramps_to_hold),
      cmocka_unit_test(test_divergence_holds),
      cmocka_unit_test(test_rejected_config_keeps_active),
      cmocka_unit_test(test_sensor_loss),
      cmocka_unit_test(test_live_gains),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
