/*
 * rths/link_auth.h -- authentication of state-changing LCM messages (target side).
 *
 * Every message on RTHS_CONFIG, RTHS_COMMAND and RTHS_GAINS ends with the same
 * 56-byte tail (firmware/msg/<type>.lcm, big-endian as all LCM fields):
 *
 *     int32 auth_key_id | int32 auth_sender | int64 auth_boot | int64 auth_seq
 *     | byte auth_mac[32]
 *
 * auth_mac = HMAC-SHA256(key, M) with
 *
 *     M = be32(key_id) || be64(seq) || u8(strlen(channel)) || channel
 *         || message[0, len - 32) || 32 zero bytes
 *
 * i.e. over the key id, the counter, the channel name and the whole encoded message
 * with the MAC field zeroed (the fingerprint, every field, the sender and boot ids).
 *
 * Boot binding: the target draws a random 64-bit boot id at start (rths_auth_set_boot)
 * and announces it in its status; the host signs it into auth_boot.  A message whose
 * MAC is valid but whose auth_boot is not this boot's is RTHS_E_LINK_STALE_BOOT (808):
 * nothing captured before a target restart is accepted after it.
 * The 32-byte key and its id come from a key file (rths_auth_load_key).
 *
 * Counter (replay protection, after MAVLink 2 signing): seq is the sender's
 * CLOCK_REALTIME in microseconds, made strictly increasing by the sender.  The target
 * keeps, per sender id, the last accepted seq, and `latest`, the highest accepted seq
 * of any sender (initialised to the target's own clock at start).  A message is
 * accepted when
 *   known sender:  seq > last[sender]                        (replay, reorder: 805)
 *   new sender:    seq > max(latest - window, floor)         (stale session:  805)
 * where window = RTHS_AUTH_WINDOW_US (60 s) and floor is the last seq of the sender
 * evicted most recently from the table of RTHS_AUTH_MAX_SENDERS entries (the oldest
 * entry is evicted), so an evicted sender's old messages stay rejected.  A restarted
 * host (new sender id, current clock) is therefore accepted when its clock is within
 * the window of the target's / the newest accepted counter; a captured message older
 * than the window is never accepted again, even after a target restart.
 *
 * Nothing here allocates; the check does no system call (the key-file loader does).
 * MAC via libsodium crypto_auth_hmacsha256_*, compared with sodium_memcmp (constant
 * time).  See docs/security.md.
 */
#ifndef RTHS_LINK_AUTH_H
#define RTHS_LINK_AUTH_H

#include <stddef.h>
#include <stdint.h>
#include "rths/status.h"

#define RTHS_AUTH_KEY_BYTES 32u                 /* HMAC-SHA256 key, bytes */
#define RTHS_AUTH_MAC_BYTES 32u                 /* auth_mac, bytes */
#define RTHS_AUTH_TAIL_BYTES 56u                /* key id + sender + boot + seq + mac, bytes */
#define RTHS_AUTH_MAX_SENDERS 16u               /* sender ids remembered */
#define RTHS_AUTH_WINDOW_US 60000000LL          /* new-sender window, us (60 s, as MAVLink 2) */
#define RTHS_AUTH_CHANNEL_MAX 64u               /* longest channel name, bytes */
#define RTHS_AUTH_KEYFILE_MAX 4096u             /* largest key file, bytes */

typedef struct {
  int32_t sender;
  int64_t last;            /* last accepted seq, us */
} rths_auth_sender;

typedef struct {
  int enabled;             /* 0: no key (every message passes, UNAUTHENTICATED) */
  uint8_t key[RTHS_AUTH_KEY_BYTES];
  uint32_t key_id;
  int64_t boot;            /* this boot's id (rths_auth_set_boot); 0 until set */
  int64_t window_us;       /* (0, 2^62) */
  int64_t latest;          /* highest accepted seq (or the clock at init), us */
  int64_t floor;           /* last seq of the most recently evicted sender, us */
  uint32_t n;              /* senders in the table */
  rths_auth_sender s[RTHS_AUTH_MAX_SENDERS];
  uint64_t accepted, rejected_auth, rejected_replay, rejected_boot;
} rths_auth;

/* The decoded tail of a message (no check). */
typedef struct {
  uint32_t key_id;
  int32_t sender;
  int64_t boot;
  int64_t seq;
  const uint8_t *mac;      /* points into the message */
} rths_auth_tail;

/* Set up.  key: 32 bytes, or NULL for "disabled" (every check passes).
 * now_us: the target's CLOCK_REALTIME, us (the initial `latest`; 0 disables that
 * bound until the first message).  window_us in (0, 2^62).
 * RTHS_E_NULL (a), RTHS_E_RANGE (window, key_id 0), RTHS_E_LINK_AUTH (libsodium
 * could not be initialised). */
RTHS_MUST_CHECK rths_status rths_auth_init(rths_auth *a, const uint8_t *key, uint32_t key_id,
                                           int64_t now_us, int64_t window_us);
/* This boot's id (nonzero; the target draws it with rths_auth_random_boot). */
void rths_auth_set_boot(rths_auth *a, int64_t boot);
/* A random nonzero boot id (libsodium randombytes; a system call: init only). */
int64_t rths_auth_random_boot(void);
/* Wipe the key (sodium_memzero). */
void rths_auth_wipe(rths_auth *a);

/* The MAC of msg[0, len) as defined above (the last 32 bytes are taken as zero).
 * RTHS_E_NULL, RTHS_E_LINK_AUTH (len < RTHS_AUTH_TAIL_BYTES + 8, channel longer than
 * RTHS_AUTH_CHANNEL_MAX). */
RTHS_MUST_CHECK rths_status rths_auth_mac(const uint8_t key[RTHS_AUTH_KEY_BYTES], uint32_t key_id,
                                          int64_t seq, const char *channel, const void *msg,
                                          uint32_t len, uint8_t mac[RTHS_AUTH_MAC_BYTES]);
/* Read the tail.  RTHS_E_LINK_AUTH when len < RTHS_AUTH_TAIL_BYTES + 8 (truncated). */
RTHS_MUST_CHECK rths_status rths_auth_tail_read(const void *msg, uint32_t len, rths_auth_tail *t);

/* The counter rule alone: RTHS_OK and the sender's state advanced, or
 * RTHS_E_LINK_REPLAY (seq <= 0 too) and nothing changed. */
RTHS_MUST_CHECK rths_status rths_auth_counter(rths_auth *a, int32_t sender, int64_t seq,
                                              const char **why);

/* Check one received message on `channel`: tail, key id, MAC (constant-time), then
 * the boot id, then the counter.  The cheap checks come first (length, zero tail, key
 * id): a flood of junk costs no HMAC.  RTHS_OK: authentic and fresh (the counter
 * advanced); else nothing but the reject counters changes:
 *   RTHS_E_LINK_AUTH    truncated, longer than RTHS_LINK_MSG_MAX, unauthenticated (zero
 *                       tail), unknown key id, bad MAC
 *   RTHS_E_LINK_STALE_BOOT  a valid MAC for another (earlier) boot of the target
 *   RTHS_E_LINK_REPLAY  a valid MAC but a counter not ahead (replay, reorder, stale)
 * why (optional): a static human reason.  Disabled: always RTHS_OK. */
RTHS_MUST_CHECK rths_status rths_auth_check(rths_auth *a, const char *channel, const void *msg,
                                            uint32_t len, const char **why);

/* Parse a key file's text: lines "#..." and blank lines ignored, exactly one line
 *     rths-key-v1 <key id, decimal 1..2^32-1> <64 hex digits>
 * RTHS_E_NULL, RTHS_E_LINK_DECODE (anything else). */
RTHS_MUST_CHECK rths_status rths_auth_parse_key(const char *text, size_t len,
                                                uint8_t key[RTHS_AUTH_KEY_BYTES], uint32_t *key_id);
/* Open, check and parse a key file.  Refused unless it is a regular file owned by the
 * effective user with no group/other permission bits (mode 0600 or stricter); checked
 * with fstat on the opened descriptor (opened O_NONBLOCK: a FIFO or device never
 * blocks the start), and unless its folder is writable by nobody but its owner
 * (a world- or group-writable folder lets others swap the file).  err (optional,
 * errlen bytes): the reason; never a key byte.
 *   RTHS_E_LINK_AUTH    cannot open/read, not a regular file, too large
 *   RTHS_E_RANGE        wrong owner or mode (group/other can access it), folder
 *                       writable by group/others
 *   RTHS_E_LINK_DECODE  content (see rths_auth_parse_key) */
RTHS_MUST_CHECK rths_status rths_auth_load_key(const char *path, uint8_t key[RTHS_AUTH_KEY_BYTES],
                                               uint32_t *key_id, char *err, size_t errlen);

#endif /* RTHS_LINK_AUTH_H */
