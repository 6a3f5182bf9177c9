/* test_exec_interlock.c -- the lab's hardware E-stop / interlock input
 * (rths_hal_in.interlock): a tripped input is a HOLD with its own safety reason
 * (INTERLOCK) from ARMED, RUNNING or DONE, ramped at the hold velocity from the measured
 * position (no command jump); while it is set ARM and START are refused and nothing
 * leaves HOLD (RESET, LOAD: RTHS_E_EXEC_INTERLOCK); CONFIGURED is not tripped (nothing
 * is driven); once the input is clear the usual commands work again. */
#include <string.h>
#include "testutil.h"
#include "blob_build.h"
#include "cfg_enc_gen.h"
#include "rths/exec.h"
#include "rths/safety.h"

#define RATE 1000.0
#define V_HOLD 0.005 /* m/s: 5 um per tick at 1000 Hz */

static rths_exec X;
static uint8_t buf[4096];
static rths_hal_in in;
static rths_hal_out out;
static rths_telem_sample samp;

static uint32_t make_blob(double dur, double init) {
  blob_builder b;
  bb_init(&b, buf, sizeof buf);
  static double init_cmd[1];
  init_cmd[0] = init;
  rths_cfg_run run;
  rths_cfg_run_default(&run);
  run.rate_hz = RATE;
  run.duration_s = dur;
  run.arm_velocity = 0.01;
  run.n_act = 1;
  run.init_cmd = (rths_cfg_arr){NULL, init_cmd, 1};
  cfge_run(&b, &run);
  rths_cfg_safety safe;
  rths_cfg_safety_default(&safe);
  safe.x_min = -0.1;
  safe.x_max = 0.1;
  safe.v_max = 1.0;
  safe.i_max = 0.0;
  cfge_safety(&b, 0, &safe);
  rths_cfg_safety_global g;
  rths_cfg_safety_global_default(&g);
  g.v_hold = V_HOLD;
  cfge_safety_global(&b, &g);
  return bb_finish(&b);
}

/* one period of a lab whose actuator follows the command exactly, one tick late */
static void tick(void) {
  rths_exec_tick(&X, &in, &out);
  in.disp[0] = out.cmd_disp[0];
}

static rths_status cmd(rths_cmd c) {
  const uint32_t s = rths_exec_post(&X, c);
  assert_true(s != 0);
  tick();
  rths_status r = RTHS_E_NULL;
  assert_true(rths_exec_result(&X, s, &r));
  return r;
}

static rths_exec_status status(void) {
  rths_exec_status s;
  rths_exec_get_status(&X, &s);
  return s;
}

static void drain(void) {
  while (rths_telem_pop(rths_exec_telem(&X), &samp)) {
  }
}

static void test_interlock_holds_and_keeps_holding(void **st) {
  (void)st;
  assert_ok(rths_exec_init(&X));
  memset(&in, 0, sizeof in);
  const uint32_t n = make_blob(10.0, 0.004);
  assert_ok(rths_exec_stage_blob(&X, buf, n));
  assert_ok(cmd(RTHS_CMD_LOAD));

  /* CONFIGURED: the input is read, nothing is driven, nothing trips; ARM is refused */
  in.interlock = 1;
  for (int k = 0; k < 10; ++k) tick();
  assert_int_equal(status().state, RTHS_RUN_CONFIGURED);
  assert_int_equal(status().fault, 0);
  assert_int_equal(cmd(RTHS_CMD_ARM), RTHS_E_EXEC_INTERLOCK);
  assert_int_equal(status().state, RTHS_RUN_CONFIGURED);
  in.interlock = 0;

  /* ARMED: the ramp to 4 mm (10 um per tick) is cut by the E-stop at 2 mm */
  assert_ok(cmd(RTHS_CMD_ARM));
  while (out.cmd_disp[0] < 0.002) tick();
  assert_int_equal(status().state, RTHS_RUN_ARMED);
  const double at_trip = in.disp[0];
  in.interlock = 1;
  drain();
  tick();
  rths_exec_status s = status();
  assert_int_equal(s.state, RTHS_RUN_HOLD);
  assert_int_equal(s.fault, RTHS_SAFE_INTERLOCK);
  assert_string_equal(rths_safe_reason_str((rths_safe_reason)s.fault), "interlock");
  assert_true(rths_telem_pop(rths_exec_telem(&X), &samp));
  assert_int_equal((int)samp.ch[RTHS_TC_FAULT], RTHS_SAFE_INTERLOCK);
  assert_int_equal((int)samp.ch[RTHS_TC_STATE], RTHS_RUN_HOLD);
  /* held at the measured position: the command never moves more than v_hold dt */
  double prev = out.cmd_disp[0];
  for (int k = 0; k < 500; ++k) {
    tick();
    assert_true(fabs(out.cmd_disp[0] - prev) <= V_HOLD / RATE + 1e-15);
    prev = out.cmd_disp[0];
  }
  assert_close(out.cmd_disp[0], at_trip, 1e-12);

  /* never leaves HOLD while the input is set */
  assert_ok(rths_exec_stage_blob(&X, buf, n));          /* LOAD would otherwise succeed */
  assert_int_equal(cmd(RTHS_CMD_RESET), RTHS_E_EXEC_INTERLOCK);
  assert_int_equal(cmd(RTHS_CMD_LOAD), RTHS_E_EXEC_INTERLOCK);
  assert_int_equal(cmd(RTHS_CMD_ARM), RTHS_E_EXEC_INTERLOCK);
  assert_int_equal(cmd(RTHS_CMD_START), RTHS_E_EXEC_INTERLOCK);
  for (int k = 0; k < 100; ++k) tick();
  assert_int_equal(status().state, RTHS_RUN_HOLD);
  assert_int_equal(status().fault, RTHS_SAFE_INTERLOCK);

  /* cleared: RESET, a new ARM and START work again */
  in.interlock = 0;
  assert_ok(cmd(RTHS_CMD_RESET));
  assert_int_equal(status().state, RTHS_RUN_CONFIGURED);
  assert_ok(cmd(RTHS_CMD_ARM));
  assert_int_equal(status().fault, 0); /* a new run: the last run's trip is cleared at ARM */
  int k = 0;
  while (!status().ramp_done && k++ < 10000) tick();
  assert_ok(cmd(RTHS_CMD_START));
  for (k = 0; k < 100; ++k) tick();
  assert_int_equal(status().state, RTHS_RUN_RUNNING);

  /* RUNNING: the same tick the input trips */
  in.interlock = 1;
  tick();
  s = status();
  assert_int_equal(s.state, RTHS_RUN_HOLD);
  assert_int_equal(s.fault, RTHS_SAFE_INTERLOCK);
  assert_int_equal(s.fault_tick, s.tick - 1);
}

static void test_interlock_in_done_holds(void **st) {
  (void)st;
  assert_ok(rths_exec_init(&X));
  memset(&in, 0, sizeof in);
  assert_ok(rths_exec_stage_blob(&X, buf, make_blob(0.05, 0.0)));
  assert_ok(cmd(RTHS_CMD_LOAD));
  assert_ok(cmd(RTHS_CMD_ARM));
  tick();
  assert_ok(cmd(RTHS_CMD_START));
  for (int k = 0; k < 100; ++k) tick();
  assert_int_equal(status().state, RTHS_RUN_DONE);
  in.interlock = 1;
  tick();
  assert_int_equal(status().state, RTHS_RUN_HOLD);
  assert_int_equal(status().fault, RTHS_SAFE_INTERLOCK);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_interlock_holds_and_keeps_holding),
      cmocka_unit_test(test_interlock_in_done_holds),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
