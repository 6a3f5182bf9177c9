/* test_telem_ring.c -- the telemetry ring by need (rths/telemetry.h): a sample stores only
 * the channels of the producer's layout and comes back in table order with exactly those
 * values (bit for bit: NaN payloads, -0, subnormals) and 0 elsewhere; a layout change
 * reaches the consumer in stream order even across many wraps of the arena; the capacity
 * in samples is the arena over the sample's width; a full ring drops and counts, the
 * sequence numbers of the stored samples stay exact; the context stores what
 * rths_exec_telem_select publishes. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "cfg_build.h"
#include "rths/exec.h"
#include "rths/telem_select.h"
#include "testutil.h"

static rths_telem_ring R;
static rths_exec X;
static uint8_t g_blob[1u << 20];

/* a value with a distinct bit pattern per (sample, channel) */
static double val(uint64_t seq, uint32_t ch) {
  switch ((seq + ch) % 7u) {
    case 0: return -0.0;
    case 1: return 5e-324 * (double)(ch + 1u); /* subnormal */
    case 2: {
      const uint64_t b = 0x7ff8000000000000ull | (seq & 0xffffu) | ((uint64_t)ch << 20);
      double d;
      memcpy(&d, &b, sizeof d);
      return d; /* NaN with a payload */
    }
    default: return (double)seq * 1000.0 + (double)ch + 0.25;
  }
}

static void fill(rths_telem_sample *s, uint64_t seq) {
  s->seq = seq;
  for (uint32_t k = 0; k < RTHS_TELEM_CHANNELS; ++k) s->ch[k] = val(seq, k);
}

/* the popped sample: the layout's channels bit for bit, every other channel +0 */
static void check(const rths_telem_sample *s, uint64_t seq, const uint16_t *idx, uint32_t n) {
  assert_int_equal(s->seq, seq);
  uint8_t in[RTHS_TELEM_CHANNELS] = {0};
  for (uint32_t k = 0; k < n; ++k) in[idx ? idx[k] : k] = 1;
  for (uint32_t k = 0; k < RTHS_TELEM_CHANNELS; ++k) {
    const double want = in[k] ? val(seq, k) : 0.0;
    assert_memory_equal(&s->ch[k], &want, sizeof want);
  }
}

static void test_layouts_across_wraps(void **st) {
  (void)st;
  rths_telem_ring_init(&R);
  static const uint16_t a[5] = {0, 3, 7, 40, RTHS_TELEM_CHANNELS - 1};
  static const uint16_t b[2] = {1, 2};
  const uint16_t *lay[3] = {NULL, a, b};
  const uint32_t nl[3] = {RTHS_TELEM_CHANNELS, 5, 2};
  rths_telem_sample s, o;
  uint64_t seq = 0, next = 0;
  /* a producer ahead of the consumer by a varying lag; the layout changes every 997
   * samples: many wraps of the arena, pads of every length */
  uint32_t cur = 0, popped_lay = 0;
  static uint8_t lay_of[1u << 16];
  for (int round = 0; round < 200000; ++round) {
    if (round % 997 == 0) {
      cur = (uint32_t)(round / 997) % 3u;
      rths_telem_set_layout(&R, lay[cur], cur ? nl[cur] : 0u);
    }
    fill(&s, seq);
    assert_int_equal(rths_telem_push(&R, &s), 1);
    lay_of[seq & 0xffffu] = (uint8_t)cur;
    seq++;
    const int lag = (round / 3001) % 2 ? 400 : 3;
    while (seq - next > (uint64_t)lag) {
      assert_int_equal(rths_telem_pop(&R, &o), 1);
      popped_lay = lay_of[next & 0xffffu];
      check(&o, next, lay[popped_lay], nl[popped_lay]);
      next++;
    }
    assert_int_equal(rths_telem_count(&R), seq - next);
  }
  while (rths_telem_pop(&R, &o)) {
    popped_lay = lay_of[next & 0xffffu];
    check(&o, next, lay[popped_lay], nl[popped_lay]);
    next++;
  }
  assert_int_equal(next, seq);
  assert_int_equal(R.dropped, 0);
}

/* capacity by need: the arena over (2 + channels) words; then drops, counted */
static void test_capacity_and_drops(void **st) {
  (void)st;
  static const uint16_t sub[24] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11,
                                   12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23};
  const uint32_t widths[3] = {RTHS_TELEM_CHANNELS, 24, 12};
  for (int w = 0; w < 3; ++w) {
    rths_telem_ring_init(&R);
    if (widths[w] != RTHS_TELEM_CHANNELS) rths_telem_set_layout(&R, sub, widths[w]);
    const uint64_t cap = rths_telem_capacity(widths[w]);
    /* the layout record of a subset takes 1 + n/4 words of the arena */
    const uint64_t room = widths[w] == RTHS_TELEM_CHANNELS
                              ? cap
                              : (RTHS_TELEM_WORDS - 1u - (widths[w] + 3u) / 4u) / (2u + widths[w]);
    rths_telem_sample s, o;
    uint64_t seq = 0;
    while (1) {
      fill(&s, seq);
      if (!rths_telem_push(&R, &s)) break;
      seq++;
    }
    print_message("%u channels: %llu samples stored (capacity %llu = %.2f s at 4096 Hz)\n",
                  widths[w], (unsigned long long)seq, (unsigned long long)cap, (double)cap / 4096.0);
    assert_int_equal(seq, room);
    assert_int_equal(R.dropped, 1);
    fill(&s, seq + 1);
    assert_int_equal(rths_telem_push(&R, &s), 0);
    assert_int_equal(R.dropped, 2);
    /* one out, one in: the sequence jumps over the dropped ones */
    assert_int_equal(rths_telem_pop(&R, &o), 1);
    check(&o, 0, widths[w] == RTHS_TELEM_CHANNELS ? NULL : sub, widths[w]);
    fill(&s, seq + 2);
    assert_int_equal(rths_telem_push(&R, &s), 1);
    uint64_t last = 0;
    while (rths_telem_pop(&R, &o)) last = o.seq;
    assert_int_equal(last, seq + 2);
  }
  assert_int_equal(rths_telem_capacity(RTHS_TELEM_CHANNELS), RTHS_TELEM_WORDS / (2u + RTHS_TELEM_CHANNELS));
}

/* the context: samples before a configuration carry the whole table; after LOAD exactly
 * the channels rths_exec_telem_select names (the others 0) */
static void test_context_stores_the_published_subset(void **st) {
  (void)st;
  assert_ok(rths_exec_init(&X));
  rths_hal_in in;
  rths_hal_out out;
  memset(&in, 0, sizeof in);
  for (int k = 0; k < RTHS_MAX_ACT; ++k) in.disp[k] = 1e-3 * (k + 1); /* every reading nonzero */
  rths_exec_tick(&X, &in, &out);
  rths_telem_sample s;
  assert_int_equal(rths_telem_pop(rths_exec_telem(&X), &s), 1);
  for (int k = 0; k < RTHS_MAX_ACT; ++k)
    assert_true(s.ch[RTHS_TC_ACT0_DISP + k * RTHS_TC_ACT_STRIDE] == 1e-3 * (k + 1));
  cfg_spec c;
  cfg_default(&c);
  c.n = 4;
  const uint32_t len = cfg_build(&c, g_blob, sizeof g_blob);
  assert_true(len > 0);
  assert_ok(rths_exec_stage_blob(&X, g_blob, len));
  const uint32_t q = rths_exec_post(&X, RTHS_CMD_LOAD);
  rths_exec_tick(&X, &in, &out);
  rths_status r;
  assert_true(rths_exec_result(&X, q, &r));
  assert_ok(r);
  uint16_t idx[RTHS_TELEM_CHANNELS];
  const uint32_t n = rths_exec_telem_select(&X, idx, RTHS_TELEM_CHANNELS);
  assert_true(n < RTHS_TELEM_CHANNELS);
  uint8_t pub[RTHS_TELEM_CHANNELS] = {0};
  for (uint32_t k = 0; k < n; ++k) pub[idx[k]] = 1;
  rths_exec_tick(&X, &in, &out);
  uint32_t got = 0;
  while (rths_telem_pop(rths_exec_telem(&X), &s)) got++;
  assert_int_equal(got, 2); /* the LOAD tick and this one */
  for (uint32_t k = 0; k < RTHS_TELEM_CHANNELS; ++k)
    if (!pub[k]) assert_true(s.ch[k] == 0.0);
  assert_true(pub[RTHS_TC_ACT0_DISP] && s.ch[RTHS_TC_ACT0_DISP] == 1e-3);
  assert_false(pub[RTHS_TC_ACT0_DISP + (RTHS_MAX_ACT - 1) * RTHS_TC_ACT_STRIDE]);
  assert_true(s.ch[RTHS_TC_TICK] == 2.0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_layouts_across_wraps),
      cmocka_unit_test(test_capacity_and_drops),
      cmocka_unit_test(test_context_stores_the_published_subset),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
