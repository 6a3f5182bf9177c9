/* test_corpus_blob.c -- bad-input corpus, configuration blob and rths_exec_stage_blob:
 * framing (magic, version, length, CRC, record tiling, truncation, oversize), a missing
 * RUN record, and the composed configuration (model, integrator, controllers, safety
 * records decoded and prepared by stage_blob).  Every field's own bounds are walked by
 * the schema corpus (tests/firmware/test_schema_walk.c, generated from the schema).  "No state change": before every row a baseline
 * blob (tests/firmware/support/cfg_build.c defaults) is staged and LOADed;
 * after the bad blob the status snapshot (state, config id, last error) is unchanged and
 * LOAD reports RTHS_E_EXEC_NO_CONFIG (nothing was staged). */
#include <string.h>
#include "testutil.h"
#include "blob_build.h"
#include "cfg_build.h"
#include "../corpus/corpus.h"
#include "rths/config_blob.h"
#include "rths/exec.h"

static rths_exec X;
static rths_hal_in in;
static rths_hal_out out;
static uint8_t buf[1u << 16];
static uint8_t big[RTHS_BLOB_MAX + 64]; /* oversized blobs */
static uint8_t base[1u << 15];
static uint32_t base_len;

static void wr_u32(uint8_t *p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = (uint8_t)(v >> (8 * i));
}
static uint32_t rd_u32(const uint8_t *p) {
  return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}
/* recompute the length field and the CRC (so only the intended defect remains) */
static void fix(uint8_t *b, uint32_t len) {
  wr_u32(b + 12, len);
  wr_u32(b + 16, rths_crc32(b + RTHS_BLOB_HEADER, len - RTHS_BLOB_HEADER));
}

/* The baseline: cfg_build's default configuration (3-DOF shear chain, MKR-alpha, MFF,
 * safety limits), with or without its first record (RUN). */
static uint8_t cfg[1u << 15];
static uint32_t cfg_len;

static uint32_t build(uint8_t *b, int with_run) {
  if (!cfg_len) {
    cfg_spec c;
    cfg_default(&c);
    cfg_len = cfg_build(&c, cfg, sizeof cfg);
  }
  memcpy(b, cfg, cfg_len);
  if (with_run) return cfg_len;
  uint32_t off = 0, plen = 0;
  uint16_t tag = 0;
  const uint8_t *p = NULL;
  assert_true(rths_blob_next(cfg, cfg_len, &off, &tag, &p, &plen));
  assert_int_equal(tag, RTHS_TAG_RUN);
  const uint32_t run_end = off; /* first record: RUN */
  memmove(b + RTHS_BLOB_HEADER, cfg + run_end, cfg_len - run_end);
  const uint32_t n = cfg_len - (run_end - RTHS_BLOB_HEADER);
  wr_u32(b + 20, rd_u32(cfg + 20) - 1u);
  fix(b, n);
  return n;
}

static rths_status cmd(rths_cmd c) {
  const uint32_t s = rths_exec_post(&X, c);
  assert_true(s != 0);
  rths_exec_tick(&X, &in, &out);
  rths_status r = RTHS_E_NULL;
  assert_true(rths_exec_result(&X, s, &r));
  return r;
}

/* Rows: name, expected code, expression giving the blob length (b = buffer). */
#define BLOB_ROWS(X)                                                                         \
  X("empty input (0 bytes)", RTHS_E_LINK_DECODE, 0)                                          \
  X("shorter than the header (23 bytes)", RTHS_E_LINK_DECODE, (build(b, 1), 23u))   \
  X("header only, no record", RTHS_E_EXEC_CONFIG, (memcpy(b, base, 24), wr_u32(b + 20, 0),   \
                                                  fix(b, 24), 24u))                          \
  X("wrong magic", RTHS_E_LINK_DECODE, (n = build(b, 1), b[0] = 'X', n))            \
  X("magic without NUL", RTHS_E_LINK_DECODE, (n = build(b, 1), b[7] = '!', n))       \
  X("version 0", RTHS_E_LINK_DECODE, (n = build(b, 1), wr_u32(b + 8, 0), n))         \
  X("version 1 (before the schema)", RTHS_E_LINK_DECODE, (n = build(b, 1), wr_u32(b + 8, 1), n))         \
  X("length field > length", RTHS_E_LINK_DECODE,                                             \
    (n = build(b, 1), wr_u32(b + 12, n + 8), n))                                     \
  X("length field < length", RTHS_E_LINK_DECODE,                                             \
    (n = build(b, 1), wr_u32(b + 12, n - 8), n))                                     \
  X("truncated by one byte", RTHS_E_LINK_DECODE, (n = build(b, 1), n - 1))           \
  X("truncated by one record", RTHS_E_LINK_DECODE, (n = build(b, 1), n - 24))        \
  X("truncated mid-payload, length and CRC fixed", RTHS_E_LINK_DECODE,                      \
    (n = build(b, 1), fix(b, n - 12), n - 12))                                       \
  X("truncated after a record header, length and CRC fixed", RTHS_E_LINK_DECODE,            \
    (n = build(b, 1), fix(b, n - 16), n - 16))                                       \
  X("CRC field wrong", RTHS_E_LINK_CHECKSUM, (n = build(b, 1), b[16] ^= 1u, n))      \
  X("payload bit flipped", RTHS_E_LINK_CHECKSUM, (n = build(b, 1), b[40] ^= 0x80u, n)) \
  X("record header bit flipped", RTHS_E_LINK_CHECKSUM, (n = build(b, 1), b[28] ^= 1u, n)) \
  X("record count + 1", RTHS_E_LINK_DECODE,                                                  \
    (n = build(b, 1), wr_u32(b + 20, rd_u32(b + 20) + 1), n))                        \
  X("record count - 1", RTHS_E_LINK_DECODE,                                                  \
    (n = build(b, 1), wr_u32(b + 20, rd_u32(b + 20) - 1), n))                        \
  X("record count 0xFFFFFFFF", RTHS_E_LINK_DECODE,                                           \
    (n = build(b, 1), wr_u32(b + 20, 0xFFFFFFFFu), n))                               \
  X("record length beyond the end", RTHS_E_LINK_DECODE,                                      \
    (n = build(b, 1), wr_u32(b + 28, 4096), fix(b, n), n))                           \
  X("record length 0xFFFFFFFF", RTHS_E_LINK_DECODE,                                          \
    (n = build(b, 1), wr_u32(b + 28, 0xFFFFFFFFu), fix(b, n), n))                    \
  X("record length 0xFFFFFFF9 (padding wraps)", RTHS_E_LINK_DECODE,                          \
    (n = build(b, 1), wr_u32(b + 28, 0xFFFFFFF9u), fix(b, n), n))                    \
  X("last record not padded to 8 bytes", RTHS_E_LINK_DECODE,                                 \
    (n = build(b, 1), b[n] = 0x01, b[n + 1] = 0x80, b[n + 2] = b[n + 3] = 0,          \
     wr_u32(b + n + 4, 4), memset(b + n + 8, 0, 4), wr_u32(b + 20, rd_u32(b + 20) + 1),       \
     fix(b, n + 12), n + 12))                                                                \
  X("4 trailing bytes", RTHS_E_LINK_DECODE, (n = build(b, 1), memset(b + n, 0, 4),   \
                                             fix(b, n + 4), n + 4))                          \
  X("half a record header at the end", RTHS_E_LINK_DECODE,                                   \
    (n = build(b, 1), memset(b + n, 0, 8), wr_u32(b + 20, rd_u32(b + 20) + 1),       \
     fix(b, n + 4), n + 4))                                                                  \
  X("no RUN record", RTHS_E_EXEC_CONFIG, build(b, 0))

#define ROW_CASE(name, code, expr) case __COUNTER__ - BASE: return (expr);
static uint32_t make_row(size_t row, uint8_t *b) {
  uint32_t n = 0;
  (void)n;
  enum { BASE = __COUNTER__ + 1 };
  switch (row) {
    BLOB_ROWS(ROW_CASE)
    default: return 0;
  }
}
#define ROW_TAB(name, code, expr) {name, code},
static const struct {
  const char *name;
  rths_status want;
} rows[] = {BLOB_ROWS(ROW_TAB)};
#define N_ROWS (sizeof rows / sizeof rows[0])

static rths_exec_status st0;

static void setup_baseline(void) {
  assert_ok(rths_exec_init(&X));
  memset(&in, 0, sizeof in);
  base_len = build(base, 1);
  const rths_status s = rths_exec_stage_blob(&X, base, base_len);
  if (s != RTHS_OK) print_error("baseline blob rejected (%d): update the corpus baseline\n", (int)s);
  assert_ok(s);
  assert_ok(cmd(RTHS_CMD_LOAD));
  rths_exec_get_status(&X, &st0);
  assert_int_equal(st0.state, RTHS_RUN_CONFIGURED);
  assert_int_equal(st0.config_id, rths_crc32(base + 24, base_len - 24));
}

static void expect_unchanged(const char *name) {
  rths_exec_status st1;
  rths_exec_get_status(&X, &st1);
  if (st1.state != st0.state || st1.config_id != st0.config_id || st1.last_error != st0.last_error) {
    print_error("case '%s': the rejected blob changed the active status\n", name);
    fail();
  }
  if (cmd(RTHS_CMD_LOAD) != RTHS_E_EXEC_NO_CONFIG) {
    print_error("case '%s': LOAD after the rejected blob did not report NO_CONFIG\n", name);
    fail();
  }
  rths_exec_get_status(&X, &st1);
  if (st1.config_id != st0.config_id) {
    print_error("case '%s': config id changed\n", name);
    fail();
  }
}

static void test_blob_rows(void **st) {
  (void)st;
  for (size_t i = 0; i < N_ROWS; ++i) {
    setup_baseline();
    memset(buf, 0, sizeof buf);
    const uint32_t len = make_row(i, buf);
    /* the bytes in an exact-size block, so the sanitizer build sees any over-read */
    uint8_t *exact = malloc(len ? len : 1);
    memcpy(exact, buf, len);
    const rths_status got = rths_exec_stage_blob(&X, exact, len);
    free(exact);
    CORPUS_EXPECT(rows[i].name, got, rows[i].want, NULL);
    if (!rths_exec_stage_why(&X)) {
      print_error("case '%s': rejected without naming the cause (rths_exec_stage_why)\n", rows[i].name);
      fail();
    }
    expect_unchanged(rows[i].name);
  }
  print_message("# blob rows: %zu\n", N_ROWS);
}

/* rows that need more than a buffer: NULL, oversize, a pending swap */
static void test_blob_special(void **st) {
  (void)st;
  setup_baseline();
  CORPUS_EXPECT("NULL blob", rths_exec_stage_blob(&X, NULL, 100), RTHS_E_NULL, NULL);
  expect_unchanged("NULL blob");

  /* oversize: a header that declares RTHS_BLOB_MAX + 8 bytes, and really is that long */
  setup_baseline();
  const uint32_t nb = build(big, 1), over = RTHS_BLOB_MAX + 8u;
  memset(big + nb, 0, over - nb);
  big[nb] = 0x01; /* one emulator record 0x8001 fills the rest */
  big[nb + 1] = 0x80;
  wr_u32(big + nb + 4, over - nb - 8);
  wr_u32(big + 20, rd_u32(big + 20) + 1);
  fix(big, over);
  CORPUS_EXPECT("blob of RTHS_BLOB_MAX + 8 bytes", rths_exec_stage_blob(&X, big, over),
                RTHS_E_LINK_DECODE, NULL);
  expect_unchanged("oversize blob");
  /* ... while exactly RTHS_BLOB_MAX is accepted (the limit is inclusive) */
  wr_u32(big + nb + 4, RTHS_BLOB_MAX - nb - 8);
  fix(big, RTHS_BLOB_MAX);
  assert_ok(rths_exec_stage_blob(&X, big, RTHS_BLOB_MAX));

  /* a bad blob while a good one waits for LOAD.  Framing errors are rejected before
   * anything is touched: the waiting one stays and LOAD takes it.  A record error comes
   * after stage_blob took the standby slot back: the waiting one is withdrawn too
   * (restage until LOAD), the active one stays. */
  setup_baseline();
  assert_ok(rths_exec_stage_blob(&X, base, base_len));
  uint32_t n2 = build(buf, 1);
  buf[40] ^= 1u;
  CORPUS_EXPECT("framing error while a swap is pending", rths_exec_stage_blob(&X, buf, n2),
                RTHS_E_LINK_CHECKSUM, NULL);
  assert_ok(cmd(RTHS_CMD_LOAD));
  setup_baseline();
  assert_ok(rths_exec_stage_blob(&X, base, base_len));
  n2 = build(buf, 0); /* no RUN record */
  CORPUS_EXPECT("record error while a swap is pending", rths_exec_stage_blob(&X, buf, n2),
                RTHS_E_EXEC_CONFIG, NULL);
  expect_unchanged("record error while a swap is pending");
}

/* K5 (found by fuzz_exec): the SAFETY_GLOBAL overrun budget was converted to uint32_t
 * without a range check (UB for >= 2^32).  The schema bounds it to [0, 2^32 - 1]; the
 * schema corpus walks NaN, -Inf, -1 and 2^32 (tests/firmware/test_schema_walk.c). */

/* ---- composed configuration: cfg_build variants ------------------------------------ */
#define COMPOSED_ROWS(X)                                                                  \
  X("model: negative floor mass", RTHS_E_MODEL_MASS, c.m = -1000.0)                       \
  X("model: zero floor mass", RTHS_E_MODEL_MASS, c.m = 0.0)                               \
  X("model: NaN floor mass", RTHS_E_NONFINITE, c.m = NAN)                                 \
  X("model: Bouc-Wen k0 = 0", RTHS_E_MODEL_ELEM_PARAM, c.with_bw = 1; c.k = 0.0)          \
  X("model: story stiffness Inf", RTHS_E_NONFINITE, c.k = INFINITY)                       \
  X("model: k_est < 0", RTHS_E_RANGE, c.k_spec = -1.0)                                    \
  X("model: sine load period 0", RTHS_E_MODEL_LOAD, c.load_period = 0.0)                  \
  X("model: load amplitude NaN", RTHS_E_NONFINITE, c.load_amp = NAN)                      \
  X("integrator: kind 0", RTHS_E_INT_KIND, c.integrator = 0)                              \
  X("integrator: kind 6", RTHS_E_INT_KIND, c.integrator = 6)                              \
  X("integrator: rho_inf 1.5", RTHS_E_INT_RHO, c.rho_inf = 1.5)                           \
  X("integrator: rho_inf < 0", RTHS_E_INT_RHO, c.integrator = 2; c.rho_inf = -0.5)        \
  X("compensator: kind 9", RTHS_E_CTL_KIND, c.comp = 9)                                   \
  X("compensator: delay < 0", RTHS_E_CTL_PARAM, c.tau = -0.01)                            \
  X("compensator: delay > 1 s", RTHS_E_CTL_PARAM, c.tau = 2.0)                            \
  X("compensator: delay NaN", RTHS_E_NONFINITE, c.tau = NAN)                              \
  X("safety: zero stroke", RTHS_E_SAFE_PARAM, c.stroke = 0.0)                             \
  X("safety: v_max = 0", RTHS_E_SAFE_PARAM, c.v_max = 0.0)                                \
  X("safety: v_max < 0", RTHS_E_SAFE_PARAM, c.v_max = -1.0)                               \
  X("run: tick rate 100 Hz", RTHS_E_RANGE, c.rate = 100.0)                                \
  X("run: n_sub 0", RTHS_E_RANGE, c.n_sub = 0)                                            \
  X("run: duration 0", RTHS_E_RANGE, c.duration = 0.0)

#define CROW_CASE(name, code, body) case __COUNTER__ - CBASE: { body; } break;
static void make_composed(size_t row, cfg_spec *cp) {
  cfg_spec c;
  cfg_default(&c);
  enum { CBASE = __COUNTER__ + 1 };
  switch (row) {
    COMPOSED_ROWS(CROW_CASE)
    default: break;
  }
  *cp = c;
}
#define CROW_TAB(name, code, body) {name, code},
static const struct {
  const char *name;
  rths_status want;
} crows[] = {COMPOSED_ROWS(CROW_TAB)};
#define N_CROWS (sizeof crows / sizeof crows[0])

static void test_composed_rows(void **st) {
  (void)st;
  for (size_t i = 0; i < N_CROWS; ++i) {
    setup_baseline();
    cfg_spec c;
    make_composed(i, &c);
    const uint32_t len = cfg_build(&c, buf, sizeof buf);
    assert_true(len > 0);
    const rths_status got = rths_exec_stage_blob(&X, buf, len);
    CORPUS_EXPECT(crows[i].name, got, crows[i].want, NULL);
    if (!rths_exec_stage_why(&X)) {
      print_error("case '%s': rejected without naming the cause\n", crows[i].name);
      fail();
    }
    expect_unchanged(crows[i].name);
  }
  print_message("# composed rows: %zu\n", N_CROWS);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_blob_rows),
      cmocka_unit_test(test_blob_special),
      cmocka_unit_test(test_composed_rows),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
