/* test_exec_memory.c -- memory by need (issue 17 item 4): the firmware context holds the
 * run state only (the configuration-time matrices are staging scratch shared by both
 * slots), each integrator kind reserves what it needs and a configuration that does not
 * fit is refused by name with the active one untouched, staging from several threads is
 * serialised, and a context on zero pages (rths_exec_init_zeroed) runs exactly as one
 * written by rths_exec_init. */
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "cfg_build.h"
#include "rths/exec.h"
#include "rths/model.h"
#include "testutil.h"

static rths_exec X, Y;
static uint8_t g_blob[2][4u << 20];

/* The round-1 context at the default capacities (256 DOF, 8 actuators, ring 8192 x 67):
 * 25 322 880 bytes (24.15 MiB); the budget is half of it. */
#define ROUND1_EXEC_BYTES 25322880u

static void test_budget(void **st) {
  (void)st;
  print_message("sizeof(rths_exec) %zu B (%.2f MiB), slot %zu B, ring %zu B; staging scratch "
                "%zu B, integrator scratch %zu B (static, one per process)\n",
                sizeof(rths_exec), sizeof(rths_exec) / 1048576.0, sizeof(rths_exec_slot),
                sizeof(rths_telem_ring), rths_exec_stage_scratch_bytes(), rths_int_scratch_bytes());
#if RTHS_MAX_DOF == 256 && RTHS_MAX_ACT == 8 && RTHS_TELEM_RING == 8192 && \
    RTHS_MAX_LOAD_SAMPLES == 131072 && RTHS_MAX_ELEM == 512 && RTHS_INT_POOL_MATS == 3
  assert_true(sizeof(rths_exec) <= ROUND1_EXEC_BYTES / 2);
#endif
  /* the slot's run state: the integrator's pool of RTHS_INT_POOL_MATS matrices, the
   * model's K_lin, the NEWMARK_MOD tangent at its own capacity; no configuration-time
   * matrix (C, K_init, K_IP, C_IP, M) */
  const size_t mat = sizeof(double) * RTHS_MAX_DOF * RTHS_MAX_DOF;
  assert_int_equal(sizeof(((rths_exec_slot *)0)->K_T),
                   sizeof(double) * RTHS_INT_TANGENT_MAX_DOF * RTHS_INT_TANGENT_MAX_DOF);
  assert_int_equal(sizeof(((rths_integrator *)0)->pool), sizeof(double) * RTHS_INT_POOL_DOUBLES);
  assert_true(sizeof(rths_model) < mat + sizeof(double) * RTHS_MAX_LOAD_SAMPLES + mat / 2);
  assert_int_equal(sizeof(rths_model_mats), 4 * mat);
}

static uint32_t chain(uint8_t *buf, uint32_t n, uint32_t kind) {
  cfg_spec c;
  cfg_default(&c);
  c.n = n;
  c.integrator = kind;
  c.zeta = 0.02;
  c.duration = 0.05;
  const uint32_t len = cfg_build(&c, buf, sizeof g_blob[0]);
  assert_true(len > 0);
  return len;
}

static rths_status load(rths_exec *x) {
  const uint32_t s = rths_exec_post(x, RTHS_CMD_LOAD);
  rths_hal_in in;
  rths_hal_out out;
  memset(&in, 0, sizeof in);
  rths_exec_tick(x, &in, &out);
  rths_status r = RTHS_E_NULL;
  assert_true(rths_exec_result(x, s, &r));
  return r;
}

/* every kind with a lumped mass fits at the capacity; the modified Newmark with its
 * initial experimental tangent (Pn, T, M^-1 C: 5 matrices) does not, and is refused with
 * the key named while the active configuration stays loaded */
static void test_kind_needs(void **st) {
  (void)st;
  assert_ok(rths_exec_init(&X));
  for (uint32_t kind = 1; kind <= 5; ++kind) {
    if (kind == 4) continue;
    const uint32_t len = chain(g_blob[0], RTHS_MAX_DOF, kind);
    assert_ok(rths_exec_stage_blob(&X, g_blob[0], len));
    assert_ok(load(&X));
    const rths_exec_slot *s = &X.slot[atomic_load(&X.active)];
    assert_true(rths_int_pool_used(&s->integ) <= RTHS_INT_POOL_DOUBLES);
    assert_true(rths_int_pool_used(&s->integ) > 0);
  }
  rths_exec_status before;
  rths_exec_get_status(&X, &before);
  const uint32_t len = chain(g_blob[1], RTHS_MAX_DOF, 4);
  assert_int_equal(rths_exec_stage_blob(&X, g_blob[1], len), RTHS_E_CAPACITY);
  int32_t idx = 0;
  assert_string_equal(rths_exec_stage_key(&X, &idx), "integrator.kind");
  assert_non_null(strstr(rths_exec_stage_why(&X), "RTHS_INT_POOL_MATS"));
  rths_exec_status after;
  rths_exec_get_status(&X, &after);
  assert_int_equal(after.config_id, before.config_id);
  assert_int_equal(X.slot[atomic_load(&X.active)].valid, 1);
  /* a smaller one of the same kind fits (needs <= 5 * pad(n) * n doubles) */
  const uint32_t len2 = chain(g_blob[1], 64, 4);
  assert_ok(rths_exec_stage_blob(&X, g_blob[1], len2));
  assert_ok(load(&X));
}

/* one thread stages into each of two contexts, alternating two configurations, while the
 * static scratch is shared: every staging gives the configuration id of its blob */
typedef struct {
  rths_exec *x;
  int fails;
} worker_arg;
static uint32_t g_len[2], g_crc[2];

static void *worker(void *p) {
  worker_arg *a = p;
  for (int k = 0; k < 40; ++k) {
    const int b = k & 1;
    if (rths_exec_stage_blob(a->x, g_blob[b], g_len[b]) != RTHS_OK) a->fails++;
    const uint32_t sb = 1u - atomic_load(&a->x->active);
    if (a->x->slot[sb].crc != g_crc[b] || !a->x->slot[sb].valid) a->fails++;
  }
  return NULL;
}

static void test_threads(void **st) {
  (void)st;
  g_len[0] = chain(g_blob[0], 40, 3);
  g_len[1] = chain(g_blob[1], 24, 1);
  assert_ok(rths_exec_init(&X));
  assert_ok(rths_exec_init(&Y));
  for (int b = 0; b < 2; ++b) {
    assert_ok(rths_exec_stage_blob(&X, g_blob[b], g_len[b]));
    g_crc[b] = X.slot[1u - atomic_load(&X.active)].crc;
  }
  worker_arg a = {&X, 0}, c = {&Y, 0};
  pthread_t t1, t2;
  assert_int_equal(pthread_create(&t1, NULL, worker, &a), 0);
  assert_int_equal(pthread_create(&t2, NULL, worker, &c), 0);
  pthread_join(t1, NULL);
  pthread_join(t2, NULL);
  assert_int_equal(a.fails, 0);
  assert_int_equal(c.fails, 0);
}

/* a run on a zero-page context (calloc + init_zeroed) equals a run on a written one */
static void run(rths_exec *x, const uint8_t *blob, uint32_t len, double *trace, int ticks) {
  assert_ok(rths_exec_stage_blob(x, blob, len));
  assert_ok(load(x));
  rths_hal_in in;
  rths_hal_out out;
  memset(&in, 0, sizeof in);
  const rths_cmd seq[2] = {RTHS_CMD_ARM, RTHS_CMD_START};
  for (int q = 0; q < 2; ++q) {
    for (int k = 0; k < 4000; ++k) {
      const uint32_t s = rths_exec_post(x, seq[q]);
      rths_exec_tick(x, &in, &out);
      rths_status r;
      if (rths_exec_result(x, s, &r) && r == RTHS_OK) break;
    }
  }
  for (int k = 0; k < ticks; ++k) {
    in.force[0] = -1e6 * in.disp[0];
    rths_exec_tick(x, &in, &out);
    in.disp[0] = out.cmd_disp[0];
    trace[k] = out.cmd_disp[0];
  }
}

static void test_zeroed(void **st) {
  (void)st;
  const uint32_t len = chain(g_blob[0], 10, 3);
  enum { T = 600 };
  static double a[T], b[T];
  assert_ok(rths_exec_init(&X));
  run(&X, g_blob[0], len, a, T);
  void *raw = calloc(1, sizeof(rths_exec) + 64u);
  assert_non_null(raw);
  rths_exec *z = (rths_exec *)(((uintptr_t)raw + 63u) & ~(uintptr_t)63u);
  assert_ok(rths_exec_init_zeroed(z));
  run(z, g_blob[0], len, b, T);
  assert_memory_equal(a, b, sizeof a);
  int moved = 0;
  for (int k = 0; k < T; ++k) moved |= a[k] != 0.0;
  assert_true(moved);
  free(raw);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_budget),
      cmocka_unit_test(test_kind_needs),
      cmocka_unit_test(test_threads),
      cmocka_unit_test(test_zeroed),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
