/* test_link_auth.c -- the MAC check and the counter window of rths/link_auth.h.
 *
 * Known answer: the MAC of a fixed message computed by Python's hmac module
 * (host/rths/link/auth.py: mac(bytes(range(32)), 0x01020304, 0x1122334455667788,
 * "RTHS_COMMAND", bytes(range(100)))) -- the host and the target must agree bit for bit. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>

#include <fcntl.h>
#include <sodium.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "rths/link.h"
#include "rths/link_auth.h"
#include "rths_lcm_command.h"
#include "testutil.h"

#define T0_US 1700000000000000LL        /* a CLOCK_REALTIME, us */
#define KEY_ID 0x01020304u

static const char *KAT_HEX = "b9389af639c3205db35eb61fcd57326d2962989ad356add34feb0ef1ec4bd398";

static void key_fill(uint8_t *k, uint8_t base) {
  for (uint32_t i = 0; i < RTHS_AUTH_KEY_BYTES; ++i) k[i] = (uint8_t)(base + i);
}

static void hex2bin(const char *h, uint8_t *out, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    unsigned v;
    assert_int_equal(sscanf(h + 2 * i, "%2x", &v), 1);
    out[i] = (uint8_t)v;
  }
}

static void put_be32(uint8_t *p, uint32_t v) {
  p[0] = (uint8_t)(v >> 24); p[1] = (uint8_t)(v >> 16); p[2] = (uint8_t)(v >> 8); p[3] = (uint8_t)v;
}
static void put_be64(uint8_t *p, uint64_t v) {
  for (int i = 7; i >= 0; --i) { p[i] = (uint8_t)v; v >>= 8; }
}

static void test_mac_known_answer_and_framing(void **st) {
  (void)st;
  uint8_t key[32], msg[100], mac[32], want[32];
  key_fill(key, 0);
  for (int i = 0; i < 100; ++i) msg[i] = (uint8_t)i;
  hex2bin(KAT_HEX, want, 32);
  assert_ok(rths_auth_mac(key, KEY_ID, 0x1122334455667788LL, "RTHS_COMMAND", msg, sizeof msg, mac));
  assert_memory_equal(mac, want, 32);
  /* the MAC field's content is not part of the input (taken as zero) */
  memset(msg + 68, 0xFF, 32);
  assert_ok(rths_auth_mac(key, KEY_ID, 0x1122334455667788LL, "RTHS_COMMAND", msg, sizeof msg, mac));
  assert_memory_equal(mac, want, 32);
  /* framing, built by hand: be32 id | be64 seq | u8 len | channel | msg[0,68) | 0^32 */
  uint8_t buf[4 + 8 + 1 + 12 + 100];
  put_be32(buf, KEY_ID);
  put_be64(buf + 4, 0x1122334455667788ULL);
  buf[12] = 12;
  memcpy(buf + 13, "RTHS_COMMAND", 12);
  for (int i = 0; i < 68; ++i) buf[25 + i] = (uint8_t)i;
  memset(buf + 25 + 68, 0, 32);
  uint8_t ref[32];
  crypto_auth_hmacsha256(ref, buf, sizeof buf, key);
  assert_memory_equal(ref, want, 32);
  /* every input part matters */
  assert_ok(rths_auth_mac(key, KEY_ID + 1u, 0x1122334455667788LL, "RTHS_COMMAND", msg, sizeof msg, mac));
  assert_memory_not_equal(mac, want, 32);
  assert_ok(rths_auth_mac(key, KEY_ID, 0x1122334455667789LL, "RTHS_COMMAND", msg, sizeof msg, mac));
  assert_memory_not_equal(mac, want, 32);
  assert_ok(rths_auth_mac(key, KEY_ID, 0x1122334455667788LL, "RTHS_GAINS", msg, sizeof msg, mac));
  assert_memory_not_equal(mac, want, 32);
  /* bounds */
  assert_int_equal(rths_auth_mac(key, KEY_ID, 1, "RTHS_COMMAND", msg, RTHS_AUTH_TAIL_BYTES + 7u, mac),
                   RTHS_E_LINK_AUTH);
  char longch[RTHS_AUTH_CHANNEL_MAX + 2];
  memset(longch, 'A', sizeof longch - 1);
  longch[sizeof longch - 1] = '\0';
  assert_int_equal(rths_auth_mac(key, KEY_ID, 1, longch, msg, sizeof msg, mac), RTHS_E_LINK_AUTH);
  assert_int_equal(rths_auth_mac(NULL, KEY_ID, 1, "X", msg, sizeof msg, mac), RTHS_E_NULL);
}

/* a signed command message as the host would send it */
static int make_cmd_boot(uint8_t *wire, int cap, const uint8_t *key, uint32_t key_id, int32_t sender,
                         int64_t boot, int64_t seq, const char *ch) {
  rths_lcm_command m;
  memset(&m, 0, sizeof m);
  m.request_id = 99;
  m.cmd = 2; /* ARM */
  m.auth_key_id = (int32_t)key_id;
  m.auth_sender = sender;
  m.auth_boot = boot;
  m.auth_seq = seq;
  const int len = rths_lcm_command_encode(wire, 0, cap, &m);
  assert_true(len > 0);
  uint8_t mac[32];
  assert_ok(rths_auth_mac(key, key_id, seq, ch, wire, (uint32_t)len, mac));
  memcpy(wire + len - 32, mac, 32);
  return len;
}

static int make_cmd(uint8_t *wire, int cap, const uint8_t *key, uint32_t key_id, int32_t sender,
                    int64_t seq, const char *ch) {
  return make_cmd_boot(wire, cap, key, key_id, sender, 0, seq, ch);
}

/* the acceptance state (everything but the reject counters) */
static void same_state(const rths_auth *a, const rths_auth *b) {
  assert_int_equal(a->latest, b->latest);
  assert_int_equal(a->floor, b->floor);
  assert_int_equal(a->n, b->n);
  assert_memory_equal(a->s, b->s, sizeof a->s);
  assert_int_equal(a->accepted, b->accepted);
}

static void test_check_accepts_signed_rejects_everything_else(void **st) {
  (void)st;
  uint8_t key[32], other[32], wire[256];
  key_fill(key, 7);
  key_fill(other, 8);
  rths_auth a;
  assert_ok(rths_auth_init(&a, key, KEY_ID, T0_US, RTHS_AUTH_WINDOW_US));
  const char *why = NULL;
  int len = make_cmd(wire, sizeof wire, key, KEY_ID, 5, T0_US + 1, RTHS_CH_COMMAND);
  /* the tail is the last 48 bytes and decodes as the fields */
  rths_auth_tail tl;
  assert_ok(rths_auth_tail_read(wire, (uint32_t)len, &tl));
  assert_true(tl.key_id == KEY_ID && tl.sender == 5 && tl.seq == T0_US + 1);
  rths_link_command c;
  assert_ok(rths_link_decode_command(wire, (uint32_t)len, &c));
  assert_true(c.auth_key_id == (int32_t)KEY_ID && c.auth_sender == 5 && c.auth_seq == T0_US + 1);

  assert_ok(rths_auth_check(&a, RTHS_CH_COMMAND, wire, (uint32_t)len, &why));
  assert_null(why);
  assert_int_equal(a.accepted, 1);
  rths_auth ref = a;
  /* replay: identical bytes */
  assert_int_equal(rths_auth_check(&a, RTHS_CH_COMMAND, wire, (uint32_t)len, &why), RTHS_E_LINK_REPLAY);
  assert_non_null(why);
  same_state(&a, &ref);
  /* a single flipped bit anywhere (fingerprint, fields, key id, sender, seq, MAC) */
  for (int k = 0; k < len; ++k) {
    for (int b = 0; b < 8; b += 7) {
      wire[k] ^= (uint8_t)(1u << b);
      assert_int_equal(rths_auth_check(&a, RTHS_CH_COMMAND, wire, (uint32_t)len, NULL), RTHS_E_LINK_AUTH);
      wire[k] ^= (uint8_t)(1u << b);
    }
  }
  same_state(&a, &ref);
  /* truncated: every shorter length (the tail is read from the end) */
  for (int k = 0; k < len; ++k)
    assert_int_equal(rths_auth_check(&a, RTHS_CH_COMMAND, wire, (uint32_t)k, NULL), RTHS_E_LINK_AUTH);
  /* fresh counter but: wrong key, wrong key id, other channel, no MAC at all */
  len = make_cmd(wire, sizeof wire, other, KEY_ID, 5, T0_US + 2, RTHS_CH_COMMAND);
  assert_int_equal(rths_auth_check(&a, RTHS_CH_COMMAND, wire, (uint32_t)len, &why), RTHS_E_LINK_AUTH);
  assert_string_equal(why, "MAC mismatch (forged, corrupted or wrong key)");
  len = make_cmd(wire, sizeof wire, key, KEY_ID + 1u, 5, T0_US + 2, RTHS_CH_COMMAND);
  assert_int_equal(rths_auth_check(&a, RTHS_CH_COMMAND, wire, (uint32_t)len, &why), RTHS_E_LINK_AUTH);
  assert_string_equal(why, "unknown key id");
  len = make_cmd(wire, sizeof wire, key, KEY_ID, 5, T0_US + 2, RTHS_CH_GAINS);
  assert_int_equal(rths_auth_check(&a, RTHS_CH_COMMAND, wire, (uint32_t)len, &why), RTHS_E_LINK_AUTH);
  memset(wire + len - RTHS_AUTH_TAIL_BYTES, 0, RTHS_AUTH_TAIL_BYTES);
  assert_int_equal(rths_auth_check(&a, RTHS_CH_COMMAND, wire, (uint32_t)len, &why), RTHS_E_LINK_AUTH);
  assert_non_null(strstr(why, "unauthenticated"));
  /* longer than any legal message: refused before any HMAC work */
  static uint8_t big[RTHS_LINK_MSG_MAX + 1u];
  assert_int_equal(rths_auth_check(&a, RTHS_CH_CONFIG, big, sizeof big, &why), RTHS_E_LINK_AUTH);
  assert_string_equal(why, "message larger than any legal one");
  same_state(&a, &ref);
  assert_int_equal(a.rejected_replay, 1);
  assert_int_equal(a.rejected_auth, 3u * (uint64_t)len + 5u); /* 2 flips per byte, len truncations, 5 */
  /* a reordered pair: n+2 accepted, then n+1 refused */
  len = make_cmd(wire, sizeof wire, key, KEY_ID, 5, T0_US + 3, RTHS_CH_COMMAND);
  assert_ok(rths_auth_check(&a, RTHS_CH_COMMAND, wire, (uint32_t)len, NULL));
  len = make_cmd(wire, sizeof wire, key, KEY_ID, 5, T0_US + 2, RTHS_CH_COMMAND);
  assert_int_equal(rths_auth_check(&a, RTHS_CH_COMMAND, wire, (uint32_t)len, &why), RTHS_E_LINK_REPLAY);
  assert_string_equal(why, "counter behind this sender's last");
  rths_auth_wipe(&a);
  assert_true(sodium_is_zero(a.key, sizeof a.key));
}

/* boot binding: a message with a valid MAC signed for another boot is 808 and changes
 * nothing; the same message for this boot is accepted; the tail carries the boot id */
static void test_stale_boot_is_refused_with_its_own_code(void **st) {
  (void)st;
  uint8_t key[32], wire[256];
  key_fill(key, 7);
  rths_auth a;
  assert_ok(rths_auth_init(&a, key, KEY_ID, T0_US, RTHS_AUTH_WINDOW_US));
  const int64_t b0 = rths_auth_random_boot(), b1 = rths_auth_random_boot();
  assert_true(b0 > 0 && b1 > 0 && b0 != b1); /* 63 random bits: equal with p = 2^-63 */
  rths_auth_set_boot(&a, b1);                /* the target restarted: boot b0 -> b1 */
  int len = make_cmd_boot(wire, sizeof wire, key, KEY_ID, 5, b0, T0_US + 10, RTHS_CH_COMMAND);
  rths_auth_tail tl;
  assert_ok(rths_auth_tail_read(wire, (uint32_t)len, &tl));
  assert_true(tl.boot == b0 && tl.seq == T0_US + 10 && tl.sender == 5);
  const rths_auth ref = a;
  const char *why = NULL;
  assert_int_equal(rths_auth_check(&a, RTHS_CH_COMMAND, wire, (uint32_t)len, &why), RTHS_E_LINK_STALE_BOOT);
  assert_non_null(strstr(why, "another boot"));
  assert_int_equal((int)RTHS_E_LINK_STALE_BOOT, 808);
  same_state(&a, &ref);
  assert_int_equal(a.rejected_boot, 1);
  assert_int_equal(a.rejected_auth, 0);
  /* the same counter signed for this boot: accepted (the refusal did not advance it) */
  len = make_cmd_boot(wire, sizeof wire, key, KEY_ID, 5, b1, T0_US + 10, RTHS_CH_COMMAND);
  assert_ok(rths_auth_check(&a, RTHS_CH_COMMAND, wire, (uint32_t)len, &why));
  /* a forged message for an old boot (wrong MAC) stays 804, not 808 */
  len = make_cmd_boot(wire, sizeof wire, key, KEY_ID, 5, b0, T0_US + 11, RTHS_CH_COMMAND);
  wire[9] ^= 1;
  assert_int_equal(rths_auth_check(&a, RTHS_CH_COMMAND, wire, (uint32_t)len, &why), RTHS_E_LINK_AUTH);
  rths_auth_wipe(&a);
}

static void test_disabled_passes_everything(void **st) {
  (void)st;
  rths_auth a;
  assert_ok(rths_auth_init(&a, NULL, 0, T0_US, RTHS_AUTH_WINDOW_US));
  const uint8_t junk[3] = {1, 2, 3};
  assert_ok(rths_auth_check(&a, RTHS_CH_COMMAND, junk, sizeof junk, NULL));
  assert_int_equal(a.enabled, 0);
  uint8_t key[32];
  key_fill(key, 1);
  assert_int_equal(rths_auth_init(&a, key, 0, T0_US, RTHS_AUTH_WINDOW_US), RTHS_E_RANGE);
  assert_int_equal(rths_auth_init(&a, key, 1, T0_US, 0), RTHS_E_RANGE);
  assert_int_equal(rths_auth_init(&a, key, 1, -1, RTHS_AUTH_WINDOW_US), RTHS_E_RANGE);
  assert_int_equal(rths_auth_init(NULL, key, 1, T0_US, RTHS_AUTH_WINDOW_US), RTHS_E_NULL);
}

static void test_counter_window(void **st) {
  (void)st;
  uint8_t key[32];
  key_fill(key, 3);
  rths_auth a;
  const int64_t W = RTHS_AUTH_WINDOW_US;
  assert_ok(rths_auth_init(&a, key, 9, T0_US, W));
  rths_auth ref = a;
  const char *why = NULL;
  /* a new sender must be ahead of (target clock - window): the edge is exclusive */
  assert_int_equal(rths_auth_counter(&a, 1, T0_US - W, &why), RTHS_E_LINK_REPLAY);
  assert_non_null(strstr(why, "window"));
  assert_int_equal(rths_auth_counter(&a, 1, 0, NULL), RTHS_E_LINK_REPLAY);
  assert_int_equal(rths_auth_counter(&a, 1, -5, NULL), RTHS_E_LINK_REPLAY);
  same_state(&a, &ref);
  /* a host restarted with its clock 30 s behind: inside the window */
  assert_ok(rths_auth_counter(&a, 1, T0_US - W / 2, NULL));
  assert_int_equal(a.latest, T0_US); /* latest only grows */
  /* known sender: strictly increasing */
  ref = a;
  assert_int_equal(rths_auth_counter(&a, 1, T0_US - W / 2, &why), RTHS_E_LINK_REPLAY);
  assert_int_equal(rths_auth_counter(&a, 1, T0_US - W / 2 - 1, &why), RTHS_E_LINK_REPLAY);
  same_state(&a, &ref);
  assert_ok(rths_auth_counter(&a, 1, T0_US - W / 2 + 1, NULL));
  /* another sender far ahead moves latest; then new senders are judged against it */
  assert_ok(rths_auth_counter(&a, 2, T0_US + 2 * W, NULL));
  assert_int_equal(a.latest, T0_US + 2 * W);
  assert_int_equal(rths_auth_counter(&a, 3, T0_US + W, NULL), RTHS_E_LINK_REPLAY);
  assert_ok(rths_auth_counter(&a, 3, T0_US + W + 1, NULL));
  /* but a known sender is judged only against its own last counter */
  assert_ok(rths_auth_counter(&a, 1, T0_US - W / 2 + 2, NULL));
}

static void test_counter_eviction_keeps_old_counters_rejected(void **st) {
  (void)st;
  uint8_t key[32];
  key_fill(key, 4);
  rths_auth a;
  assert_ok(rths_auth_init(&a, key, 9, T0_US, RTHS_AUTH_WINDOW_US));
  for (int32_t s = 1; s <= (int32_t)RTHS_AUTH_MAX_SENDERS; ++s) assert_ok(rths_auth_counter(&a, s, T0_US + s, NULL));
  assert_int_equal(a.n, RTHS_AUTH_MAX_SENDERS);
  /* one more sender evicts the oldest (sender 1, last T0+1): floor = T0+1 */
  assert_ok(rths_auth_counter(&a, 100, T0_US + 100, NULL));
  assert_int_equal(a.n, RTHS_AUTH_MAX_SENDERS);
  assert_int_equal(a.floor, T0_US + 1);
  /* sender 1's old message is not accepted as "new", although inside the window */
  const char *why = NULL;
  assert_int_equal(rths_auth_counter(&a, 1, T0_US + 1, &why), RTHS_E_LINK_REPLAY);
  assert_non_null(strstr(why, "evicted"));
  assert_ok(rths_auth_counter(&a, 1, T0_US + 101, NULL));
}

static void test_parse_key(void **st) {
  (void)st;
  uint8_t key[32], want[32];
  uint32_t id = 0;
  key_fill(want, 0x10);
  char hex[65];
  for (int i = 0; i < 32; ++i) snprintf(hex + 2 * i, 3, "%02x", want[i]);
  char text[256];
  snprintf(text, sizeof text, "# comment\n\n  rths-key-v1 4294967295 %s \r\n# end\n", hex);
  assert_ok(rths_auth_parse_key(text, strlen(text), key, &id));
  assert_int_equal(id, 4294967295u);
  assert_memory_equal(key, want, 32);
  static const char *bad[] = {
      "", "# only a comment\n", "rths-key-v1 0 %s\n", "rths-key-v1 4294967296 %s\n",
      "rths-key-v2 1 %s\n", "rths-key-v1 1 %s extra\n", "rths-key-v1 1 %s\nrths-key-v1 2 %s\n",
      "rths-key-v1 1 %.62s\n", "rths-key-v1  %s\n", "rths-key-v11 %s\n", "junk\nrths-key-v1 1 %s\n"};
  for (size_t k = 0; k < sizeof bad / sizeof bad[0]; ++k) {
    snprintf(text, sizeof text, bad[k], hex, hex);
    id = 77;
    assert_int_equal(rths_auth_parse_key(text, strlen(text), key, &id), RTHS_E_LINK_DECODE);
    assert_int_equal(id, 77); /* unchanged */
  }
  snprintf(text, sizeof text, "rths-key-v1 1 %s\n", hex);
  text[20] = 'g';
  assert_int_equal(rths_auth_parse_key(text, strlen(text), key, &id), RTHS_E_LINK_DECODE);
}

static void write_file(const char *path, const char *s, mode_t mode) {
  unlink(path);
  const int fd = open(path, O_WRONLY | O_CREAT | O_EXCL, 0600);
  assert_true(fd >= 0);
  assert_int_equal(write(fd, s, strlen(s)), (ssize_t)strlen(s));
  close(fd);
  assert_int_equal(chmod(path, mode), 0);
}

static void test_load_key_permissions(void **st) {
  (void)st;
  char dir[] = "/tmp/rths_auth_XXXXXX";
  assert_non_null(mkdtemp(dir));
  char path[128], link[128], err[256];
  snprintf(path, sizeof path, "%s/k", dir);
  snprintf(link, sizeof link, "%s/l", dir);
  const char *line = "rths-key-v1 12 000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f\n";
  uint8_t key[32], want[32];
  key_fill(want, 0);
  uint32_t id = 0;
  write_file(path, line, 0600);
  assert_ok(rths_auth_load_key(path, key, &id, err, sizeof err));
  assert_int_equal(id, 12);
  assert_memory_equal(key, want, 32);
  assert_int_equal(chmod(path, 0400), 0); /* stricter is fine */
  assert_ok(rths_auth_load_key(path, key, &id, err, sizeof err));
  static const mode_t refused[] = {0640, 0604, 0644, 0660, 0601, 0610};
  for (size_t k = 0; k < sizeof refused / sizeof refused[0]; ++k) {
    assert_int_equal(chmod(path, refused[k]), 0);
    id = 5;
    assert_int_equal(rths_auth_load_key(path, key, &id, err, sizeof err), RTHS_E_RANGE);
    assert_non_null(strstr(err, "refused"));
    assert_int_equal(id, 5);
  }
  assert_int_equal(chmod(path, 0600), 0);
  assert_int_equal(symlink(path, link), 0); /* a symlink is not followed */
  assert_int_equal(rths_auth_load_key(link, key, &id, err, sizeof err), RTHS_E_LINK_AUTH);
  assert_int_equal(rths_auth_load_key(dir, key, &id, err, sizeof err), RTHS_E_LINK_AUTH);
  unlink(link);
  unlink(path);
  assert_int_equal(rths_auth_load_key(path, key, &id, err, sizeof err), RTHS_E_LINK_AUTH);
  assert_non_null(strstr(err, "cannot open"));
  write_file(path, "not a key\n", 0600);
  assert_int_equal(rths_auth_load_key(path, key, &id, err, sizeof err), RTHS_E_LINK_DECODE);
  unlink(path);
  /* a FIFO is refused at once (opened non-blocking: no writer needed), never read */
  assert_int_equal(mkfifo(path, 0600), 0);
  assert_int_equal(rths_auth_load_key(path, key, &id, err, sizeof err), RTHS_E_LINK_AUTH);
  assert_non_null(strstr(err, "not a regular file"));
  unlink(path);
  /* a key in a folder others (or the group) can write to is refused: they could swap it */
  write_file(path, line, 0600);
  static const mode_t dir_refused[] = {0777, 0773, 0770, 01777};
  for (size_t k = 0; k < sizeof dir_refused / sizeof dir_refused[0]; ++k) {
    assert_int_equal(chmod(dir, dir_refused[k]), 0);
    assert_int_equal(rths_auth_load_key(path, key, &id, err, sizeof err), RTHS_E_RANGE);
    assert_non_null(strstr(err, "can write there"));
    assert_null(strstr(err, "000102")); /* never a key byte in a message */
  }
  assert_int_equal(chmod(dir, 0755), 0);
  assert_ok(rths_auth_load_key(path, key, &id, err, sizeof err));
  unlink(path);
  rmdir(dir);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_mac_known_answer_and_framing),
      cmocka_unit_test(test_check_accepts_signed_rejects_everything_else),
      cmocka_unit_test(test_stale_boot_is_refused_with_its_own_code),
      cmocka_unit_test(test_disabled_passes_everything),
      cmocka_unit_test(test_counter_window),
      cmocka_unit_test(test_counter_eviction_keeps_old_counters_rejected),
      cmocka_unit_test(test_parse_key),
      cmocka_unit_test(test_load_key_permissions),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
