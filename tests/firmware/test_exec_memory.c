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

/* main before this work (771738f, with the FE frame path) at the default capacities (256
 * DOF, 8 actuators, ring 8192 x 82 channels): 28 310 144 bytes (27.00 MiB), 9 484 672 per
 * slot (3dec489, before the FE path: 26 786 880 and 8 960 128). */
#define BEFORE_EXEC_BYTES 28310144u
#define BEFORE_SLOT_BYTES 9484672u

static void test_budget(void **st) {
  (void)st;
  print_message("sizeof(rths_exec) %zu B (%.2f MiB), slot %zu B, ring %zu B, staging scratch "
                "%zu B; integrator scratch %zu B (static, one per process)\n",
                sizeof(rths_exec), sizeof(rths_exec) / 1048576.0, sizeof(rths_exec_slot),
                sizeof(rths_telem_ring), sizeof(rths_exec_stage_scratch), rths_int_scratch_bytes());
  const size_t mat = sizeof(double) * RTHS_MAX_DOF * RTHS_MAX_DOF;
#if RTHS_MAX_DOF == 256 && RTHS_MAX_ACT == 8 && RTHS_TELEM_ARENA == 1048576 && \
    RTHS_MAX_LOAD_SAMPLES == 131072 && RTHS_MAX_ELEM == 512 && RTHS_INT_POOL_MATS == 3
  /* issue 17 item 4: at least halved at the default capacities */
  assert_true(sizeof(rths_exec) <= BEFORE_EXEC_BYTES / 2);
  /* per slot: the pool at 3 matrices (was 6), no configuration-time matrix */
  assert_true(sizeof(rths_exec_slot) + 3 * mat <= BEFORE_SLOT_BYTES - 3 * mat / 2);
#endif
  /* the slot's run state: the integrator's pool, the model's K_lin and C (the stability
   * indicator), the NEWMARK_MOD tangent at its own capacity; no configuration-time
   * matrix (M, K_init, K_IP, C_IP) */
  assert_int_equal(sizeof(((rths_exec_slot *)0)->K_T),
                   sizeof(double) * RTHS_INT_TANGENT_MAX_DOF * RTHS_INT_TANGENT_MAX_DOF);
  assert_int_equal(sizeof(((rths_integrator *)0)->pool), sizeof(double) * RTHS_INT_POOL_DOUBLES);
  assert_true(sizeof(rths_model) < 2 * mat + sizeof(double) * RTHS_MAX_LOAD_SAMPLES + mat / 2);
  /* staging scratch: no n x n matrix; the description's M, K_lin, C, samples are the
   * standby slot's arrays and the configuration-time matrices views into the standby
   * slot (4 pointers) */
  assert_int_equal(sizeof(rths_model_mats), 4 * sizeof(double *));
  assert_int_equal(sizeof(rths_model_mats_store), 4 * mat);
  assert_true(sizeof(rths_exec_stage_scratch) < mat / 4);
  /* the ring: its arena and a few cache lines of indices */
  assert_true(sizeof(rths_telem_ring) < RTHS_TELEM_ARENA + 1024);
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

/* each kind lays out only what it needs: with the lumped mass of these chains at most 3
 * padded matrices (CR: alpha1, G2, G1 = M^-1 C, M^-1; KR / MKR: alpha1, C, G1; explicit:
 * G2, G1), so CR / KR / MKR / explicit fit at the capacity in a pool of
 * RTHS_INT_POOL_MATS = 3; NEWMARK_MOD needs up to 6 (Pn, T, M^-1 C): at the capacity it
 * is refused by name (RTHS_E_CAPACITY, integrator.kind) with the active configuration
 * byte-identical, and it runs at the n its need fits (limits.h: 178 for 6 matrices) */
static void test_kind_needs(void **st) {
  (void)st;
  assert_ok(rths_exec_init(&X));
  const size_t mat = (size_t)RTHS_INT_PAD(RTHS_MAX_DOF) * RTHS_MAX_DOF;
  for (uint32_t kind = 1; kind <= 5; ++kind) {
    const int big = kind == 4 && RTHS_INT_POOL_MATS < 6;
    const uint32_t len = chain(g_blob[kind & 1], RTHS_MAX_DOF, kind);
    if (big) {
      const uint32_t a = atomic_load(&X.active);
      static rths_exec_slot before;
      memcpy(&before, &X.slot[a], sizeof before);
      assert_int_equal(rths_exec_stage_blob(&X, g_blob[kind & 1], len), RTHS_E_CAPACITY);
      int32_t idx = 0;
      assert_string_equal(rths_exec_stage_key(&X, &idx), "integrator.kind");
      assert_non_null(strstr(rths_exec_stage_why(&X), "RTHS_INT_POOL_MATS"));
      assert_memory_equal(&before, &X.slot[a], sizeof before);
      uint32_t n = RTHS_MAX_DOF;
      while (6u * RTHS_INT_PAD(n) * n > RTHS_INT_POOL_DOUBLES) --n;
      const uint32_t l2 = chain(g_blob[kind & 1], n, kind);
      assert_ok(rths_exec_stage_blob(&X, g_blob[kind & 1], l2));
      print_message("kind %u refused at %u DOF, staged at %u\n", kind, RTHS_MAX_DOF, n);
    } else {
      assert_ok(rths_exec_stage_blob(&X, g_blob[kind & 1], len));
    }
    assert_ok(load(&X));
    const rths_exec_slot *s = &X.slot[atomic_load(&X.active)];
    const size_t used = rths_int_pool_used(&s->integ);
    print_message("kind %u at %u DOF: %zu doubles of the pool (%.2f matrices)\n", kind,
                  s->model.n, used, (double)used / (double)mat);
    assert_true(used > 0);
    assert_true(used <= (kind == 4 ? 6 : 3) * mat);
  }
}

/* the description's M / K_lin / samples and the configuration-time matrices are written
 * in the standby slot only: a staging rejected late (the integrator refuses NEWMARK_MOD
 * at 210 DOF -- 5 pool matrices -- after the model was prepared in the standby), one
 * refused before decoding (NEWMARK_MOD at the capacity: M, K_init, K_IP, C_IP do not fit
 * the pool) and one rejected early (framing) leave the active configuration
 * byte-identical */
static void test_staging_writes_only_the_standby(void **st) {
  (void)st;
  assert_ok(rths_exec_init(&X));
  const uint32_t len = chain(g_blob[0], 64, 3);
  assert_ok(rths_exec_stage_blob(&X, g_blob[0], len));
  assert_ok(load(&X));
  const uint32_t a = atomic_load(&X.active);
  static rths_exec_slot before;
  memcpy(&before, &X.slot[a], sizeof before);
#if RTHS_MAX_DOF == 256 && RTHS_INT_POOL_MATS == 3
  {
    uint32_t l2 = chain(g_blob[1], 210, 4);
    assert_int_equal(rths_exec_stage_blob(&X, g_blob[1], l2), RTHS_E_CAPACITY);
    assert_memory_equal(&before, &X.slot[a], sizeof before);
    /* the standby holds that model now, and is not valid */
    assert_int_equal(X.slot[1u - a].valid, 0);
    assert_int_equal(X.slot[1u - a].model.n, 210);
    l2 = chain(g_blob[1], RTHS_MAX_DOF, 4);
    assert_int_equal(rths_exec_stage_blob(&X, g_blob[1], l2), RTHS_E_CAPACITY);
    assert_non_null(strstr(rths_exec_stage_why(&X), "K_init"));
    assert_memory_equal(&before, &X.slot[a], sizeof before);
  }
#endif
  g_blob[1][40] ^= 0x5a; /* a corrupted blob */
  assert_true(rths_exec_stage_blob(&X, g_blob[1], 64) != RTHS_OK);
  assert_memory_equal(&before, &X.slot[a], sizeof before);
  /* the standby's model matrices came from the blob: same K_lin as a separate prepare */
  assert_ok(rths_exec_stage_blob(&X, g_blob[0], len));
  const rths_exec_slot *sb = &X.slot[1u - atomic_load(&X.active)];
  assert_memory_equal(sb->model.K_lin, before.model.K_lin, sizeof(double) * 64 * 64);
  assert_memory_equal(sb->model.C, before.model.C, sizeof(double) * 64 * 64);
  assert_memory_equal(sb->integ.pool, before.integ.pool,
                      sizeof(double) * rths_int_pool_used(&before.integ));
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
      cmocka_unit_test(test_staging_writes_only_the_standby),
      cmocka_unit_test(test_threads),
      cmocka_unit_test(test_zeroed),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
