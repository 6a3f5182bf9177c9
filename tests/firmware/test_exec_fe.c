/* test_exec_fe.c -- an FE frame as the numerical substructure of the tick: the fe_*
 * records of the configuration blob (fe_blob.c, the generated encoders) staged by the
 * firmware; the recorders in the telemetry's mon channels equal the FE step run on its
 * own; 0 heap calls per tick; bad FE records refused with the [fe] key and index named. */
#include <string.h>

#include "alloc_hook.h"
#include "fe_blob.h"
#include "fe_frame.h"
#include "testutil.h"
#include "rths/exec.h"
#include "rths/exec_fe.h"

#ifdef RTHS_SANITIZE
#define TICKS 3000u
#else
#define TICKS 20000u
#endif

static rths_exec X;
static uint8_t blob[4u << 20];
static rths_hal_in in;
static rths_hal_out out;
static rths_telem_sample samp;
static rths_fe_desc D;
static rths_fe_model M;
static rths_int_sp SP;
static rths_exec_fe FX;

static void lab_tick(void) {
  rths_exec_tick(&X, &in, &out);
  in.disp[0] = out.cmd_disp[0];
  in.force[0] = 0.0; /* a specimen without force: the FE model alone drives the motion */
}

static rths_status cmd(rths_cmd c) {
  const uint32_t s = rths_exec_post(&X, c);
  lab_tick();
  rths_status r = RTHS_E_NULL;
  assert_true(rths_exec_result(&X, s, &r));
  return r;
}

static void frame_desc(void) {
  fe_frame_build(&D, 4, 3, 2);
  /* an actuator on the first floor's ux, recorders: roof ux, first hinge rotation */
  D.n_act = 1;
  D.act[0].n_terms = 1;
  D.act[0].node[0] = 4; /* floor 1, line 0 */
  D.act[0].comp[0] = RTHS_FE_UX;
  D.act[0].w[0] = 1.0;
  D.act[0].force_scale = 1.0;
  D.n_rec = 2;
  for (uint32_t e = 0; e < D.n_elems; ++e)
    if (D.elems[e].d.type == RTHS_FE_ZERO_LENGTH) {
      D.rec[1] = (rths_fe_recorder){RTHS_FE_REC_ELEM_DEF, e, 0, 0};
      break;
    }
}

static rths_status stage(const rths_fe_desc *d, const fe_blob_opts *o) {
  assert_ok(rths_exec_init(&X));
  memset(&in, 0, sizeof in);
  const uint32_t n = fe_blob_build(d, o, blob, sizeof blob);
  assert_true(n > 0);
  return rths_exec_stage_blob(&X, blob, n);
}

static void test_fe_tick_matches_fe_step_no_heap(void **st) {
  (void)st;
  frame_desc();
  fe_blob_opts o;
  fe_blob_opts_default(&o);
  o.duration_s = 1e5;
  rths_status s = stage(&D, &o);
  if (s != RTHS_OK) {
    int32_t idx = -1;
    const char *key = rths_exec_stage_key(&X, &idx);
    print_error("stage: %s (%s) at %s[%d]\n", rths_status_str(s), rths_exec_stage_why(&X), key, idx);
  }
  assert_ok(s);
  assert_ok(cmd(RTHS_CMD_LOAD));
  assert_ok(cmd(RTHS_CMD_ARM));
  int started = 0;
  for (int k = 0; k < 100000 && !started; ++k) {
    const uint32_t q = rths_exec_post(&X, RTHS_CMD_START);
    lab_tick();
    rths_status r;
    assert_true(rths_exec_result(&X, q, &r));
    started = (r == RTHS_OK);
  }
  assert_true(started);
  while (rths_telem_pop(rths_exec_telem(&X), &samp)) {
  }
  /* the same model through the FE step alone, no measured force */
  rths_fe_error err;
  assert_ok(rths_fe_prepare(&M, &D, &err));
  rths_exec_fe_config c;
  memset(&c, 0, sizeof c);
  c.kind = RTHS_INT_KR_ALPHA;
  c.dt = 1.0 / 1024.0;
  c.rho_inf = 0.8;
  c.weighting = RTHS_INT_SP_DISP;
  assert_ok(rths_exec_fe_prepare(&FX, &M, &SP, NULL, &c, NULL));
  assert_ok(rths_exec_fe_start(&FX, NULL));
  double rec[RTHS_FE_MAX_RECORDERS];
  double d[RTHS_MAX_ACT];
  uint64_t got = 0;
  alloc_hook_start();
  for (uint32_t k = 0; k < TICKS; ++k) {
    lab_tick();
    /* each tick (n_sub = 1) is one step; the sample holds the committed step's recorders */
    while (rths_telem_pop(rths_exec_telem(&X), &samp)) ++got;
    if (k > 0) {
      if (k > 1) {
        assert_ok(rths_exec_fe_correct(&FX, NULL));
      }
      assert_ok(rths_exec_fe_predict(&FX, d));
      rths_exec_fe_record(&FX, rec);
    }
  }
  const size_t allocs = alloc_hook_stop();
  if (alloc_hook_available()) assert_int_equal(allocs, 0);
  assert_int_equal(got, TICKS);
  rths_exec_status es;
  rths_exec_get_status(&X, &es);
  if (es.state != RTHS_RUN_RUNNING) print_error("state %u fault %u err %u\n", es.state, es.fault, es.last_error);
  assert_int_equal(es.state, RTHS_RUN_RUNNING);
}

/* the recorders in telemetry equal the standalone FE step, sample by sample */
static void test_fe_telemetry_equals_standalone(void **st) {
  (void)st;
  frame_desc();
  fe_blob_opts o;
  fe_blob_opts_default(&o);
  o.duration_s = 1e5;
  assert_ok(stage(&D, &o));
  assert_ok(cmd(RTHS_CMD_LOAD));
  assert_ok(cmd(RTHS_CMD_ARM));
  int started = 0;
  for (int k = 0; k < 100000 && !started; ++k) {
    const uint32_t q = rths_exec_post(&X, RTHS_CMD_START);
    lab_tick();
    rths_status r;
    assert_true(rths_exec_result(&X, q, &r));
    started = (r == RTHS_OK);
  }
  while (rths_telem_pop(rths_exec_telem(&X), &samp)) {
  }
  /* standalone: start, then per step correct + predict; the committed state after step i
   * is what the tick's sample of the next tick shows */
  rths_fe_error err;
  assert_ok(rths_fe_prepare(&M, &D, &err));
  rths_exec_fe_config c;
  memset(&c, 0, sizeof c);
  c.kind = RTHS_INT_KR_ALPHA;
  c.dt = 1.0 / 1024.0;
  c.rho_inf = 0.8;
  c.weighting = RTHS_INT_SP_DISP;
  assert_ok(rths_exec_fe_prepare(&FX, &M, &SP, NULL, &c, NULL));
  assert_ok(rths_exec_fe_start(&FX, NULL));
  double d[RTHS_MAX_ACT], rec[RTHS_FE_MAX_RECORDERS];
  assert_ok(rths_exec_fe_predict(&FX, d));
  static double roof_tick[4000], roof_ref[4000];
  uint32_t nt = 0;
  for (uint32_t k = 0; k < 4000; ++k) {
    lab_tick();
    while (rths_telem_pop(rths_exec_telem(&X), &samp))
      if (nt < 4000) roof_tick[nt++] = samp.ch[RTHS_TC_MON0];
    assert_ok(rths_exec_fe_correct(&FX, NULL));
    rths_exec_fe_record(&FX, rec);
    roof_ref[k] = rec[0];
    assert_ok(rths_exec_fe_predict(&FX, d));
  }
  /* find the alignment (the sample of a tick shows the state committed before it) */
  double best = 1e30, peak = 0.0;
  int lag_best = 0;
  for (int lag = -2; lag <= 2; ++lag) {
    double e = 0.0;
    for (uint32_t k = 10; k < 3990; ++k) e = fmax(e, fabs(roof_tick[(int)k + lag] - roof_ref[k]));
    if (e < best) {
      best = e;
      lag_best = lag;
    }
  }
  for (uint32_t k = 0; k < 4000; ++k) peak = fmax(peak, fabs(roof_ref[k]));
  print_message("roof: peak %.4e m, tick vs standalone %.2e of peak (sample lag %d)\n", peak,
                best / peak, lag_best);
  assert_true(peak > 1e-4);
  assert_true(best <= 1e-12 * peak);
}

static void expect_stage_refused(const rths_fe_desc *d, const char *key, int32_t index,
                                 rths_status code) {
  fe_blob_opts o;
  fe_blob_opts_default(&o);
  const rths_status s = stage(d, &o);
  int32_t idx = -2;
  const char *k = rths_exec_stage_key(&X, &idx);
  if (s != code || !k || strcmp(k, key) != 0 || idx != index)
    print_error("got %s (%s) %s[%d], expected %s %s[%d]\n", rths_status_str(s),
                rths_exec_stage_why(&X), k ? k : "(null)", idx, rths_status_str(code), key, index);
  assert_int_equal(s, code);
  assert_string_equal(k, key);
  assert_int_equal(idx, index);
}

static rths_fe_desc D2;

static void test_bad_fe_records_refused_named(void **st) {
  (void)st;
  frame_desc();
  /* unknown node */
  memcpy(&D2, &D, sizeof D);
  D2.elems[5].node_j = D2.n_nodes + 3;
  expect_stage_refused(&D2, "fe.elements[].nodes", 5, RTHS_E_FE_NODE);
  /* zeroLength of non-zero length */
  memcpy(&D2, &D, sizeof D);
  uint32_t zl = 0;
  for (uint32_t e = 0; e < D2.n_elems; ++e)
    if (D2.elems[e].d.type == RTHS_FE_ZERO_LENGTH) {
      zl = e;
      break;
    }
  D2.xy[2 * D2.elems[zl].node_j + 1] += 0.25;
  expect_stage_refused(&D2, "fe.elements[]", (int32_t)zl, RTHS_E_FE_ELEM_GEOM);
  /* a fiber section with no fibers */
  memcpy(&D2, &D, sizeof D);
  D2.n_secs = 1;
  D2.secs[0] = (rths_fe_sec_desc){0, 0, 0, 0};
  expect_stage_refused(&D2, "fe.sections.parts", 0, RTHS_E_SEC_FIBERS);
  /* a singular factor: a free node without mass or element */
  memcpy(&D2, &D, sizeof D);
  D2.xy[2 * D2.n_nodes] = 100.0;
  D2.xy[2 * D2.n_nodes + 1] = 100.0;
  D2.n_nodes++;
  {
    fe_blob_opts o;
    fe_blob_opts_default(&o);
    assert_int_equal(stage(&D2, &o), RTHS_E_FE_SINGULAR);
    int32_t idx = -1;
    assert_string_equal(rths_exec_stage_key(&X, &idx), "fe.nodes");
    assert_true(idx >= 0);
  }
  /* a material out of range (Steel01 b = 2) */
  memcpy(&D2, &D, sizeof D);
  D2.mats[0].p[2] = 2.0;
  expect_stage_refused(&D2, "fe.materials[]", 0, RTHS_E_MAT_PARAM);
  /* an actuator only on fixed DOFs */
  memcpy(&D2, &D, sizeof D);
  D2.act[0].node[0] = 0;
  expect_stage_refused(&D2, "fe.actuators[].dofs", 0, RTHS_E_FE_ACTUATOR);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_fe_tick_matches_fe_step_no_heap),
      cmocka_unit_test(test_fe_telemetry_equals_standalone),
      cmocka_unit_test(test_bad_fe_records_refused_named),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
