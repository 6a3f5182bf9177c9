/* test_exec_states.c -- run-state machine: legal transitions, illegal ones rejected
 * with a code and no effect, ramps bounded, config swap only when not running. */
#include <string.h>
#include "testutil.h"
#include "blob_build.h"
#include "cfg_enc_gen.h"
#include "rths/config_blob.h"
#include "rths/exec.h"

static rths_exec X;
static uint8_t buf[4096];
static rths_hal_in in;
static rths_hal_out out;

static uint32_t make_blob(double rate, double dur, double init) {
  blob_builder b;
  bb_init(&b, buf, sizeof buf);
  static double init_cmd[1];
  init_cmd[0] = init;
  rths_cfg_run run;
  rths_cfg_run_default(&run);
  run.rate_hz = rate;
  run.duration_s = dur;
  run.arm_velocity = 0.01;
  run.n_act = 1;
  run.init_cmd = (rths_cfg_arr){NULL, init_cmd, 1};
  cfge_run(&b, &run);
  /* stroke [-0.1, 0.1] m, v_max 1 m/s, the rest off */
  rths_cfg_safety safe;
  rths_cfg_safety_default(&safe);
  safe.x_min = -0.1;
  safe.x_max = 0.1;
  safe.v_max = 1.0;
  safe.i_max = 0.0;
  cfge_safety(&b, 0, &safe);
  return bb_finish(&b);
}

static rths_status cmd(rths_cmd c) {
  uint32_t s = rths_exec_post(&X, c);
  assert_true(s != 0);
  rths_exec_tick(&X, &in, &out);
  rths_status r = RTHS_E_NULL;
  assert_true(rths_exec_result(&X, s, &r));
  return r;
}

static void test_blob_framing(void **st) {
  (void)st;
  uint32_t n = make_blob(1024, 1, 0);
  assert_ok(rths_blob_check(buf, n));
  buf[30] ^= 1;
  assert_int_equal(rths_blob_check(buf, n), RTHS_E_LINK_CHECKSUM);
  buf[30] ^= 1;
  assert_int_equal(rths_blob_check(buf, n - 8), RTHS_E_LINK_DECODE);
  buf[0] = 'X';
  assert_int_equal(rths_blob_check(buf, n), RTHS_E_LINK_DECODE);
}

static void test_transitions(void **st) {
  (void)st;
  assert_ok(rths_exec_init(&X));
  memset(&in, 0, sizeof in);
  /* IDLE: everything but LOAD is illegal; LOAD without a staged config fails */
  assert_int_equal(cmd(RTHS_CMD_ARM), RTHS_E_EXEC_STATE);
  assert_int_equal(cmd(RTHS_CMD_START), RTHS_E_EXEC_STATE);
  assert_int_equal(cmd(RTHS_CMD_LOAD), RTHS_E_EXEC_NO_CONFIG);
  rths_exec_status s;
  rths_exec_get_status(&X, &s);
  assert_int_equal(s.state, RTHS_RUN_IDLE);

  uint32_t n = make_blob(1000, 0.5, 0.002);
  assert_ok(rths_exec_stage_blob(&X, buf, n));
  assert_ok(cmd(RTHS_CMD_LOAD));
  rths_exec_get_status(&X, &s);
  assert_int_equal(s.state, RTHS_RUN_CONFIGURED);
  assert_int_equal(cmd(RTHS_CMD_START), RTHS_E_EXEC_STATE);

  /* ARM ramps from measured 0.0 to 0.002 at 0.01 m/s: 1e-5 m per tick, 200 ticks */
  assert_ok(cmd(RTHS_CMD_ARM));
  assert_int_equal(cmd(RTHS_CMD_START), RTHS_E_EXEC_STATE); /* ramp not finished */
  double prev = out.cmd_disp[0];
  for (int k = 0; k < 250; ++k) {
    rths_exec_tick(&X, &in, &out);
    assert_true(fabs(out.cmd_disp[0] - prev) <= 1e-5 + 1e-15);
    prev = out.cmd_disp[0];
  }
  assert_close(out.cmd_disp[0], 0.002, 1e-15);
  /* staging while armed is fine (standby), but LOAD is refused */
  assert_ok(rths_exec_stage_blob(&X, buf, n));
  assert_int_equal(cmd(RTHS_CMD_LOAD), RTHS_E_EXEC_STATE);
  assert_ok(cmd(RTHS_CMD_START));
  assert_int_equal(cmd(RTHS_CMD_ARM), RTHS_E_EXEC_STATE);
  assert_int_equal(cmd(RTHS_CMD_RESET), RTHS_E_EXEC_STATE);
  for (int k = 0; k < 600; ++k) rths_exec_tick(&X, &in, &out);
  rths_exec_get_status(&X, &s);
  assert_int_equal(s.state, RTHS_RUN_DONE); /* duration 0.5 s at 1000 Hz */
  assert_int_equal(cmd(RTHS_CMD_STOP), RTHS_E_EXEC_STATE);
  assert_ok(cmd(RTHS_CMD_RESET));
  rths_exec_get_status(&X, &s);
  assert_int_equal(s.state, RTHS_RUN_CONFIGURED);
  assert_ok(cmd(RTHS_CMD_LOAD)); /* the standby staged while armed */
}

static void test_bad_blob_changes_nothing(void **st) {
  (void)st;
  assert_ok(rths_exec_init(&X));
  uint32_t n = make_blob(1000, 1, 0);
  assert_ok(rths_exec_stage_blob(&X, buf, n));
  assert_ok(cmd(RTHS_CMD_LOAD));
  rths_exec_status before, after;
  rths_exec_get_status(&X, &before);
  n = make_blob(100, 1, 0); /* rate below 256 Hz */
  assert_int_equal(rths_exec_stage_blob(&X, buf, n), RTHS_E_RANGE);
  assert_int_equal(cmd(RTHS_CMD_LOAD), RTHS_E_EXEC_NO_CONFIG);
  rths_exec_get_status(&X, &after);
  assert_int_equal(after.config_id, before.config_id);
  assert_int_equal(after.state, RTHS_RUN_CONFIGURED);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_blob_framing),
      cmocka_unit_test(test_transitions),
      cmocka_unit_test(test_bad_blob_changes_nothing),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
