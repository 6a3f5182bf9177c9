/* test_link_wire.c -- the hand-checked decoders of rths/link.h against messages
 * encoded by lcm-gen's own encoders: exact round trip, and every malformed input
 * (truncated, oversized, trailing bytes, wrong fingerprint, lengths beyond their
 * maxima, non-finite gains) rejected with RTHS_E_LINK_DECODE / RTHS_E_NONFINITE. */
#include <string.h>
#include "testutil.h"
#include "alloc_hook.h"
#include "rths/link.h"
#include "rths_lcm_command.h"
#include "rths_lcm_config_chunk.h"
#include "rths_lcm_gains.h"

static uint8_t wire[RTHS_LINK_MSG_MAX + 4096];
static uint8_t payload[RTHS_LINK_CHUNK_MAX + 16];

static int enc_chunk(int32_t n, int32_t count, int32_t csize, int32_t total) {
  for (int32_t k = 0; k < n; ++k) payload[k] = (uint8_t)(k * 7 + 3);
  rths_lcm_config_chunk m;
  memset(&m, 0, sizeof m);
  m.request_id = 0x0102030405060708LL;
  m.upload_id = -5;
  m.index = 2;
  m.count = count;
  m.chunk_size = csize;
  m.total_len = total;
  m.blob_crc = (int32_t)0xDEADBEEFu;
  m.chunk_crc = 0x12345678;
  m.n = n;
  m.data = payload;
  m.auth_seq = 99;
  for (int k = 0; k < 32; ++k) m.auth_mac[k] = (uint8_t)k;
  return rths_lcm_config_chunk_encode(wire, 0, (int)sizeof wire, &m);
}

static void test_chunk_roundtrip(void **st) {
  (void)st;
  const int len = enc_chunk(1000, 3, 1000, 2500);
  assert_true(len > 0);
  rths_link_chunk c;
  if (alloc_hook_available()) alloc_hook_start();
  assert_ok(rths_link_decode_chunk(wire, (uint32_t)len, &c));
  if (alloc_hook_available()) assert_int_equal(alloc_hook_stop(), 0);
  assert_true(c.request_id == 0x0102030405060708LL);
  assert_int_equal(c.upload_id, -5);
  assert_int_equal(c.index, 2);
  assert_int_equal(c.count, 3);
  assert_int_equal(c.chunk_size, 1000);
  assert_int_equal(c.total_len, 2500);
  assert_int_equal(c.blob_crc, 0xDEADBEEFu);
  assert_int_equal(c.chunk_crc, 0x12345678u);
  assert_int_equal(c.n, 1000);
  assert_memory_equal(c.data, payload, 1000);
  assert_true(c.data >= wire && c.data + c.n <= wire + len); /* zero copy into the buffer */
  assert_true(c.auth_seq == 99);
  assert_int_equal(c.auth_mac[31], 31);
}

static void test_chunk_max_size_accepted(void **st) {
  (void)st;
  const int len = enc_chunk((int32_t)RTHS_LINK_CHUNK_MAX, 4096, (int32_t)RTHS_LINK_CHUNK_MAX,
                            8 * 1024 * 1024);
  rths_link_chunk c;
  assert_ok(rths_link_decode_chunk(wire, (uint32_t)len, &c));
  assert_int_equal(c.n, RTHS_LINK_CHUNK_MAX);
}

static void test_chunk_truncated_at_every_length(void **st) {
  (void)st;
  const int len = enc_chunk(100, 3, 100, 250);
  rths_link_chunk c;
  for (int k = 0; k < len; ++k)
    assert_int_equal(rths_link_decode_chunk(wire, (uint32_t)k, &c), RTHS_E_LINK_DECODE);
}

static void test_chunk_trailing_byte_rejected(void **st) {
  (void)st;
  const int len = enc_chunk(100, 3, 100, 250);
  rths_link_chunk c;
  assert_int_equal(rths_link_decode_chunk(wire, (uint32_t)len + 1u, &c), RTHS_E_LINK_DECODE);
}

static void test_chunk_wrong_fingerprint(void **st) {
  (void)st;
  const int len = enc_chunk(100, 3, 100, 250);
  rths_link_chunk c;
  for (int b = 0; b < 8; ++b) {
    wire[b] ^= 0x01;
    assert_int_equal(rths_link_decode_chunk(wire, (uint32_t)len, &c), RTHS_E_LINK_DECODE);
    wire[b] ^= 0x01;
  }
  /* a command is not a chunk */
  rths_lcm_command m = {.request_id = 1, .cmd = 2};
  const int cl = rths_lcm_command_encode(wire, 0, (int)sizeof wire, &m);
  assert_int_equal(rths_link_decode_chunk(wire, (uint32_t)cl, &c), RTHS_E_LINK_DECODE);
}

/* n beyond MAX_DATA: encode a legal message, then patch the length field and append
 * bytes so only the limit check can reject it */
static void test_chunk_oversized(void **st) {
  (void)st;
  const int len = enc_chunk(100, 3, 100, 250);
  rths_link_chunk c;
  const uint32_t n_off = 8 + 8 + 4 * 7; /* fingerprint, request_id, 7 int32 before n */
  const uint32_t big = RTHS_LINK_CHUNK_MAX + 1u;
  wire[n_off] = (uint8_t)(big >> 24);
  wire[n_off + 1] = (uint8_t)(big >> 16);
  wire[n_off + 2] = (uint8_t)(big >> 8);
  wire[n_off + 3] = (uint8_t)big;
  const uint32_t total = (uint32_t)len + (big - 100u);
  assert_true(total <= sizeof wire);
  assert_int_equal(rths_link_decode_chunk(wire, total, &c), RTHS_E_LINK_DECODE);
  /* negative and zero n */
  memset(wire + n_off, 0xFF, 4);
  assert_int_equal(rths_link_decode_chunk(wire, (uint32_t)len, &c), RTHS_E_LINK_DECODE);
  memset(wire + n_off, 0x00, 4);
  assert_int_equal(rths_link_decode_chunk(wire, (uint32_t)len, &c), RTHS_E_LINK_DECODE);
  /* a message longer than any legal one is refused before reading */
  assert_int_equal(rths_link_decode_chunk(wire, RTHS_LINK_MSG_MAX + 1u, &c), RTHS_E_LINK_DECODE);
}

static void test_chunk_header_fields_out_of_range(void **st) {
  (void)st;
  rths_link_chunk c;
  int len = enc_chunk(100, 0, 100, 250); /* count 0 */
  assert_int_equal(rths_link_decode_chunk(wire, (uint32_t)len, &c), RTHS_E_LINK_DECODE);
  len = enc_chunk(100, (int32_t)RTHS_LINK_MAX_CHUNKS + 1, 100, 250);
  assert_int_equal(rths_link_decode_chunk(wire, (uint32_t)len, &c), RTHS_E_LINK_DECODE);
  len = enc_chunk(100, 3, (int32_t)RTHS_LINK_CHUNK_MAX + 1, 250);
  assert_int_equal(rths_link_decode_chunk(wire, (uint32_t)len, &c), RTHS_E_LINK_DECODE);
  len = enc_chunk(100, 3, 100, (int32_t)RTHS_BLOB_MAX + 1);
  assert_int_equal(rths_link_decode_chunk(wire, (uint32_t)len, &c), RTHS_E_LINK_DECODE);
}

static void test_command_roundtrip_and_faults(void **st) {
  (void)st;
  rths_lcm_command m;
  memset(&m, 0, sizeof m);
  m.request_id = -42;
  m.cmd = 3;
  m.auth_seq = 7;
  m.auth_mac[0] = 0xAA;
  const int len = rths_lcm_command_encode(wire, 0, (int)sizeof wire, &m);
  assert_int_equal(len, 8 + 8 + 4 + 4 + 4 + 8 + 8 + 32); /* + auth_key_id, auth_sender, auth_boot */
  rths_link_command c;
  assert_ok(rths_link_decode_command(wire, (uint32_t)len, &c));
  assert_true(c.request_id == -42 && c.cmd == 3 && c.auth_seq == 7 && c.auth_mac[0] == 0xAA);
  for (int k = 0; k < len; ++k)
    assert_int_equal(rths_link_decode_command(wire, (uint32_t)k, &c), RTHS_E_LINK_DECODE);
  assert_int_equal(rths_link_decode_command(wire, (uint32_t)len + 1u, &c), RTHS_E_LINK_DECODE);
  wire[3] ^= 0x80;
  assert_int_equal(rths_link_decode_command(wire, (uint32_t)len, &c), RTHS_E_LINK_DECODE);
  assert_int_equal(rths_link_decode_command(NULL, 10, &c), RTHS_E_NULL);
}

static void test_gains_roundtrip_and_faults(void **st) {
  (void)st;
  double v[RTHS_LINK_GAINS_MAX + 1];
  for (unsigned k = 0; k <= RTHS_LINK_GAINS_MAX; ++k) v[k] = 0.25 * k - 1.0;
  rths_lcm_gains m;
  memset(&m, 0, sizeof m);
  m.request_id = 5;
  m.kind = 1;
  m.actuator = 0;
  m.n = 3;
  m.values = v;
  int len = rths_lcm_gains_encode(wire, 0, (int)sizeof wire, &m);
  rths_link_gains g;
  assert_ok(rths_link_decode_gains(wire, (uint32_t)len, &g));
  assert_int_equal(g.n, 3);
  for (unsigned k = 0; k < 3; ++k) assert_true(g.values[k] == v[k]); /* bit exact */
  /* n = MAX + 1 (the generated encoder does not check our maximum) */
  m.n = (int32_t)RTHS_LINK_GAINS_MAX + 1;
  len = rths_lcm_gains_encode(wire, 0, (int)sizeof wire, &m);
  assert_int_equal(rths_link_decode_gains(wire, (uint32_t)len, &g), RTHS_E_LINK_DECODE);
  /* NaN value */
  m.n = 2;
  v[1] = NAN;
  len = rths_lcm_gains_encode(wire, 0, (int)sizeof wire, &m);
  assert_int_equal(rths_link_decode_gains(wire, (uint32_t)len, &g), RTHS_E_NONFINITE);
  for (int k = 0; k < len; ++k)
    assert_int_equal(rths_link_decode_gains(wire, (uint32_t)k, &g), RTHS_E_LINK_DECODE);
}

/* every single-byte corruption of a valid chunk: decoded or refused, never read out
 * of bounds (the ASan build checks), and a decoded chunk always lies in the buffer */
static void test_chunk_every_byte_flipped(void **st) {
  (void)st;
  const int len = enc_chunk(200, 3, 200, 500);
  static const uint8_t flips[] = {0x01, 0x80, 0xFF};
  rths_link_chunk c;
  unsigned decoded = 0, refused = 0;
  for (int k = 0; k < len; ++k) {
    for (unsigned f = 0; f < sizeof flips; ++f) {
      wire[k] ^= flips[f];
      const rths_status s = rths_link_decode_chunk(wire, (uint32_t)len, &c);
      if (s == RTHS_OK) {
        decoded++;
        assert_true(c.n >= 1 && c.n <= RTHS_LINK_CHUNK_MAX);
        assert_true(c.data >= wire && c.data + c.n <= wire + len);
      } else {
        assert_int_equal(s, RTHS_E_LINK_DECODE);
        refused++;
      }
      wire[k] ^= flips[f];
    }
  }
  /* fingerprint (8 bytes) and n (4 bytes) flips are always refused */
  assert_true(refused >= 3u * 12u);
  assert_true(decoded > 0);
}

int main(void) {
  const struct CMUnitTest t[] = {
      cmocka_unit_test(test_chunk_roundtrip),
      cmocka_unit_test(test_chunk_max_size_accepted),
      cmocka_unit_test(test_chunk_truncated_at_every_length),
      cmocka_unit_test(test_chunk_trailing_byte_rejected),
      cmocka_unit_test(test_chunk_wrong_fingerprint),
      cmocka_unit_test(test_chunk_oversized),
      cmocka_unit_test(test_chunk_header_fields_out_of_range),
      cmocka_unit_test(test_command_roundtrip_and_faults),
      cmocka_unit_test(test_gains_roundtrip_and_faults),
      cmocka_unit_test(test_chunk_every_byte_flipped),
  };
  return cmocka_run_group_tests(t, NULL, NULL);
}
