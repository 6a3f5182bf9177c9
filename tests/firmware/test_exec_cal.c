/* test_exec_cal.c -- the firmware's I/O calibration (record act_cal, exec_io.c) and the
 * force zeroing step before ARM:
 *   - readings in lab units become SI: disp = g_d raw + o_d, force = g_f raw + o_f,
 *     current = g_i raw + o_i, in every logged channel and in what the firmware uses;
 *   - commands leave in lab units: raw = g_c cmd + o_c (after the safety filter and the
 *     telemetry sample, which are SI);
 *   - zeroing: ARM holds the actuator for zero_ticks ticks, averages the calibrated force
 *     (the mean of a ramp 700 .. 899 N here: 799.5 N), logs it (act0.force_zero) and
 *     subtracts it; START is refused meanwhile; the ARM ramp follows;
 *   - a configuration without act_cal passes readings and commands bit for bit. */
#include <string.h>
#include "testutil.h"
#include "blob_build.h"
#include "cfg_enc_gen.h"
#include "rths/exec.h"
#include "../../firmware/src/exec/exec_internal.h" /* rths_exec_cal_in */

#define RATE 1000.0
#define ZERO_TICKS 200u

static rths_exec X;
static uint8_t buf[4096];
static rths_hal_in in;
static rths_hal_out out;
static rths_telem_sample samp;

static uint32_t make_blob(int cal, int zero) {
  blob_builder b;
  bb_init(&b, buf, sizeof buf);
  static double init_cmd[1] = {0.003};
  rths_cfg_run run;
  rths_cfg_run_default(&run);
  run.rate_hz = RATE;
  run.duration_s = 1.0;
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
  if (cal) {
    rths_cfg_act_cal c;
    rths_cfg_act_cal_default(&c);
    c.disp_gain = 1e-3;    /* the LVDT reads mm */
    c.disp_offset = 0.002; /* m at 0 mm */
    c.force_gain = 100.0;  /* N per V */
    c.force_offset = 20.0; /* N at 0 V */
    c.current_gain = 0.5;
    c.current_offset = 0.0;
    c.cmd_gain = 400.0;    /* V per m */
    c.cmd_offset = -1.0;   /* V at 0 m */
    c.zero_force = (uint32_t)zero;
    c.zero_ticks = ZERO_TICKS;
    cfge_act_cal(&b, 0, &c);
  }
  return bb_finish(&b);
}

static rths_status cmd(rths_cmd c) {
  const uint32_t s = rths_exec_post(&X, c);
  assert_true(s != 0);
  rths_exec_tick(&X, &in, &out);
  rths_status r = RTHS_E_NULL;
  assert_true(rths_exec_result(&X, s, &r));
  return r;
}

static int last_sample(void) {
  int got = 0;
  while (rths_telem_pop(rths_exec_telem(&X), &samp)) got = 1;
  return got;
}

static void load(int cal, int zero) {
  assert_ok(rths_exec_init(&X));
  memset(&in, 0, sizeof in);
  const uint32_t n = make_blob(cal, zero);
  assert_ok(rths_exec_stage_blob(&X, buf, n));
  assert_ok(cmd(RTHS_CMD_LOAD));
}

static void test_readings_and_commands_are_calibrated(void **st) {
  (void)st;
  load(1, 0);
  in.disp[0] = 1.5;   /* mm -> 1.5e-3 + 0.002 = 0.0035 m */
  in.force[0] = 2.0;  /* V -> 220 N */
  in.current[0] = 0.8;/* -> 0.4 A */
  rths_exec_tick(&X, &in, &out);
  assert_true(last_sample());
  assert_close(samp.ch[RTHS_TC_ACT0_DISP], 0.0035, 1e-15);
  assert_close(samp.ch[RTHS_TC_ACT0_FORCE], 220.0, 1e-12);
  /* act0.i_meas is published only with an MR damper (rths/telem_select.h) and the ring
   * stores what the configuration publishes (by need): it reads 0 here, and the
   * calibrated current is checked in the firmware's calibrated readings (exec_io.c) */
  assert_close(samp.ch[RTHS_TC_ACT0_I_MEAS], 0.0, 0.0);
  {
    rths_hal_in si;
    const rths_hal_in *r = rths_exec_cal_in(&X, &in, &si);
    assert_true(r == &si);
    assert_close(r->current[0], 0.4, 1e-15);
  }
  /* ARM: the ramp starts at the measured 3.5 mm (SI), towards 3 mm; the command leaves
   * as 400 V/m x cmd - 1 V */
  assert_ok(cmd(RTHS_CMD_ARM));
  assert_true(last_sample());
  double prev = samp.ch[RTHS_TC_ACT0_CMD];
  assert_close(prev, 0.0035 - 1e-5, 1e-15);               /* first ramp step from 3.5 mm */
  for (int k = 0; k < 10; ++k) {
    rths_exec_tick(&X, &in, &out);
    assert_true(last_sample());
    const double si = samp.ch[RTHS_TC_ACT0_CMD];
    assert_close(si, prev - 1e-5, 1e-15);                  /* ramping down at 10 um/tick */
    assert_close(out.cmd_disp[0], 400.0 * si - 1.0, 1e-12); /* lab units out */
    prev = si;
  }
  assert_close(samp.ch[RTHS_TC_ACT0_FORCE_ZERO], 0.0, 0.0);   /* no zeroing configured */
}

static void test_zeroing_before_arm(void **st) {
  (void)st;
  load(1, 1);
  in.disp[0] = 1.0; /* 3 mm: at the initial command already */
  /* ARM: zeroing for ZERO_TICKS ticks; the load cell reads a ramp 700 .. 899 N
   * (6.8 .. 8.79 V) meanwhile: the offset is its mean */
  const uint32_t s0 = rths_exec_post(&X, RTHS_CMD_ARM);
  double sum = 0.0;
  for (uint32_t k = 0; k < ZERO_TICKS; ++k) {
    const double f = 700.0 + (double)k;
    in.force[0] = (f - 20.0) / 100.0;
    sum += f;
    rths_exec_tick(&X, &in, &out);
    if (k == 0) {
      rths_status r;
      assert_true(rths_exec_result(&X, s0, &r));
      assert_ok(r);
    }
    if (k == 10) { /* START refused while zeroing */
      const uint32_t s1 = rths_exec_post(&X, RTHS_CMD_START);
      in.force[0] = (f + 1.0 - 20.0) / 100.0;
      sum += f + 1.0;
      ++k;
      rths_exec_tick(&X, &in, &out);
      rths_status r;
      assert_true(rths_exec_result(&X, s1, &r));
      assert_int_equal(r, RTHS_E_EXEC_STATE);
    }
    assert_true(last_sample());
    assert_close(samp.ch[RTHS_TC_ACT0_CMD], 0.003, 1e-15); /* held where measured */
    if (k + 1 < ZERO_TICKS) assert_close(samp.ch[RTHS_TC_ACT0_FORCE_ZERO], 0.0, 0.0);
  }
  const double zero = sum / ZERO_TICKS;
  assert_close(zero, 799.5, 1e-9);
  assert_close(samp.ch[RTHS_TC_ACT0_FORCE_ZERO], zero, 1e-9);  /* logged */
  /* from now on the force is the load cell minus the offset */
  in.force[0] = (1000.0 - 20.0) / 100.0;
  rths_exec_tick(&X, &in, &out);
  assert_true(last_sample());
  assert_close(samp.ch[RTHS_TC_ACT0_FORCE], 1000.0 - zero, 1e-9);
  assert_close(samp.ch[RTHS_TC_ACT0_FORCE_ZERO], zero, 1e-9);
  /* the ramp (none needed: at the initial command) is done: START */
  assert_ok(cmd(RTHS_CMD_START));
  rths_exec_status s;
  rths_exec_get_status(&X, &s);
  assert_int_equal(s.state, RTHS_RUN_RUNNING);
}

static void test_no_calibration_is_bit_for_bit(void **st) {
  (void)st;
  load(0, 0);
  in.disp[0] = 0.0012345678901234567;
  in.force[0] = -123.456789012345;
  assert_ok(cmd(RTHS_CMD_ARM));
  for (int k = 0; k < 5; ++k) rths_exec_tick(&X, &in, &out);
  assert_true(last_sample());
  assert_true(samp.ch[RTHS_TC_ACT0_DISP] == in.disp[0]);
  assert_true(samp.ch[RTHS_TC_ACT0_FORCE] == in.force[0]);
  assert_true(out.cmd_disp[0] == samp.ch[RTHS_TC_ACT0_CMD]);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_readings_and_commands_are_calibrated),
      cmocka_unit_test(test_zeroing_before_arm),
      cmocka_unit_test(test_no_calibration_is_bit_for_bit),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
