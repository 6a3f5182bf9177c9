/* test_telem_select.c -- the telemetry channels a configuration uses
 * (rths/telem_select.h): the whole table without a configuration; with one, exactly the
 * channels of its parts (actuators, MR, ATS, monitored DOFs, IFF, model), in table
 * order, named as the schema names them; the table id is the CRC-32 of the list (checked
 * against a bitwise CRC-32 written here); a short buffer gets a prefix, the count is whole. */
#include <string.h>
#include "testutil.h"
#include "cfg_build.h"
#include "rths/exec.h"
#include "rths/telem_select.h"

static rths_exec X;
static uint8_t blob[2u << 20];

static void load(const cfg_spec *c) {
  assert_ok(rths_exec_init(&X));
  const uint32_t n = cfg_build(c, blob, sizeof blob);
  assert_true(n > 0);
  assert_ok(rths_exec_stage_blob(&X, blob, n));
  rths_hal_in in;
  rths_hal_out out;
  memset(&in, 0, sizeof in);
  const uint32_t s = rths_exec_post(&X, RTHS_CMD_LOAD);
  assert_true(s != 0);
  rths_exec_tick(&X, &in, &out);
  rths_status r = RTHS_E_NULL;
  assert_true(rths_exec_result(&X, s, &r));
  assert_ok(r);
}

static uint32_t crc32_bitwise(const uint8_t *p, uint32_t n) {
  uint32_t c = 0xFFFFFFFFu;
  for (uint32_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

static void expect(const char *const *names, uint32_t n_exp) {
  uint16_t idx[RTHS_TELEM_CHANNELS];
  const uint32_t n = rths_exec_telem_select(&X, idx, RTHS_TELEM_CHANNELS);
  assert_int_equal(n, n_exp);
  uint8_t le[2 * RTHS_TELEM_CHANNELS];
  for (uint32_t k = 0; k < n; ++k) {
    assert_string_equal(rths_telem_name(idx[k]), names[k]);
    if (k) assert_true(idx[k] > idx[k - 1]); /* table order */
    le[2 * k] = (uint8_t)(idx[k] & 0xFF);
    le[2 * k + 1] = (uint8_t)(idx[k] >> 8);
  }
  assert_int_equal(rths_exec_telem_table_id(idx, n), crc32_bitwise(le, 2 * n));
}

static void test_whole_table_without_configuration(void **st) {
  (void)st;
  assert_ok(rths_exec_init(&X));
  uint16_t idx[RTHS_TELEM_CHANNELS];
  const uint32_t n = rths_exec_telem_select(&X, idx, RTHS_TELEM_CHANNELS);
  assert_int_equal(n, RTHS_TELEM_CHANNELS);
  for (uint32_t k = 0; k < n; ++k) assert_int_equal(idx[k], k);
}

static void test_full_configuration(void **st) {
  (void)st;
  cfg_spec c;
  cfg_default(&c);
  c.comp = 5; /* ATS */
  c.with_mr = 1;
  c.with_iff = 1;
  load(&c);
  static const char *const names[] = {
      "t", "tick", "state", "fault", "act0.target", "act0.cmd", "act0.disp", "act0.force",
      "act0.i_cmd", "act0.i_meas", "ats.a0", "ats.a1", "ats.a2", "ats.amp", "ats.delay",
      "mon0", "mon1", "mon2", "iff.qd", "mr.f_desired", "ag", "tick_ns"};
  expect(names, sizeof names / sizeof names[0]);
}

static void test_plain_configuration(void **st) {
  (void)st;
  cfg_spec c;
  cfg_default(&c);
  c.comp = 2; /* MFF: no ATS channels; no MR, no IFF */
  c.with_mr = 0;
  c.with_iff = 0;
  load(&c);
  static const char *const names[] = {"t", "tick", "state", "fault", "act0.target", "act0.cmd",
                                      "act0.disp", "act0.force", "mon0", "mon1", "mon2", "ag", "tick_ns"};
  expect(names, sizeof names / sizeof names[0]);
}

static void test_short_buffer_gets_a_prefix(void **st) {
  (void)st;
  cfg_spec c;
  cfg_default(&c);
  c.comp = 2;
  load(&c);
  uint16_t idx[4] = {0xFFFF, 0xFFFF, 0xFFFF, 0xFFFF};
  assert_int_equal(rths_exec_telem_select(&X, idx, 3), 13);
  assert_int_equal(idx[0], RTHS_TC_T);
  assert_int_equal(idx[2], RTHS_TC_STATE);
  assert_int_equal(idx[3], 0xFFFF); /* nothing past cap */
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_whole_table_without_configuration),
      cmocka_unit_test(test_full_configuration),
      cmocka_unit_test(test_plain_configuration),
      cmocka_unit_test(test_short_buffer_gets_a_prefix),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
