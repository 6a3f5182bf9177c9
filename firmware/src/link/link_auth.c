/* link_auth.c -- HMAC-SHA256 of state-changing messages and the per-sender counter
 * window (see rths/link_auth.h, docs/security.md).  libsodium for the MAC and the
 * constant-time comparison; no heap. */
#include <errno.h>
#include <fcntl.h>
#include <sodium.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "rths/link.h"
#include "rths/link_auth.h"

_Static_assert(RTHS_AUTH_MAC_BYTES == RTHS_LINK_MAC_BYTES, "mac size drift");
_Static_assert(RTHS_AUTH_MAC_BYTES == crypto_auth_hmacsha256_BYTES, "HMAC-SHA256 size");
_Static_assert(RTHS_AUTH_KEY_BYTES == crypto_auth_hmacsha256_KEYBYTES, "HMAC-SHA256 key size");

#define FP_BYTES 8u /* LCM fingerprint before the first field */

static uint64_t be64(const uint8_t *p) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | p[i];
  return v;
}
static uint32_t be32(const uint8_t *p) {
  return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | p[3];
}
static void put_be64(uint8_t *p, uint64_t v) {
  for (int i = 7; i >= 0; --i) {
    p[i] = (uint8_t)v;
    v >>= 8;
  }
}

rths_status rths_auth_init(rths_auth *a, const uint8_t *key, uint32_t key_id, int64_t now_us,
                           int64_t window_us) {
  if (!a) return RTHS_E_NULL;
  if (window_us <= 0 || window_us >= (INT64_C(1) << 62) || now_us < 0) return RTHS_E_RANGE;
  if (key && key_id == 0) return RTHS_E_RANGE;
  if (key && sodium_init() < 0) return RTHS_E_LINK_AUTH;
  memset(a, 0, sizeof *a);
  a->window_us = window_us;
  a->latest = now_us;
  if (key) {
    memcpy(a->key, key, RTHS_AUTH_KEY_BYTES);
    a->key_id = key_id;
    a->enabled = 1;
  }
  return RTHS_OK;
}

void rths_auth_set_boot(rths_auth *a, int64_t boot) {
  if (a) a->boot = boot;
}

int64_t rths_auth_random_boot(void) {
  int64_t b = 0;
  if (sodium_init() < 0) return 1;
  while (b <= 0) { /* positive: it prints the same signed and unsigned */
    uint64_t u;
    randombytes_buf(&u, sizeof u);
    b = (int64_t)(u >> 1);
  }
  return b;
}

void rths_auth_wipe(rths_auth *a) {
  if (!a) return;
  sodium_memzero(a->key, sizeof a->key);
  a->enabled = 0;
}

rths_status rths_auth_mac(const uint8_t key[RTHS_AUTH_KEY_BYTES], uint32_t key_id, int64_t seq,
                          const char *channel, const void *msg, uint32_t len,
                          uint8_t mac[RTHS_AUTH_MAC_BYTES]) {
  if (!key || !channel || !msg || !mac) return RTHS_E_NULL;
  const size_t cl = strnlen(channel, RTHS_AUTH_CHANNEL_MAX + 1u);
  if (cl > RTHS_AUTH_CHANNEL_MAX || len < RTHS_AUTH_TAIL_BYTES + FP_BYTES) return RTHS_E_LINK_AUTH;
  uint8_t hdr[4 + 8 + 1];
  hdr[0] = (uint8_t)(key_id >> 24);
  hdr[1] = (uint8_t)(key_id >> 16);
  hdr[2] = (uint8_t)(key_id >> 8);
  hdr[3] = (uint8_t)key_id;
  put_be64(hdr + 4, (uint64_t)seq);
  hdr[12] = (uint8_t)cl;
  static const uint8_t zeros[RTHS_AUTH_MAC_BYTES];
  crypto_auth_hmacsha256_state st;
  crypto_auth_hmacsha256_init(&st, key, RTHS_AUTH_KEY_BYTES);
  crypto_auth_hmacsha256_update(&st, hdr, sizeof hdr);
  crypto_auth_hmacsha256_update(&st, (const uint8_t *)channel, cl);
  crypto_auth_hmacsha256_update(&st, (const uint8_t *)msg, len - RTHS_AUTH_MAC_BYTES);
  crypto_auth_hmacsha256_update(&st, zeros, sizeof zeros);
  crypto_auth_hmacsha256_final(&st, mac);
  sodium_memzero(&st, sizeof st);
  return RTHS_OK;
}

rths_status rths_auth_tail_read(const void *msg, uint32_t len, rths_auth_tail *t) {
  if (!msg || !t) return RTHS_E_NULL;
  if (len < RTHS_AUTH_TAIL_BYTES + FP_BYTES) return RTHS_E_LINK_AUTH;
  const uint8_t *p = (const uint8_t *)msg + (len - RTHS_AUTH_TAIL_BYTES);
  t->key_id = be32(p);
  t->sender = (int32_t)be32(p + 4);
  t->boot = (int64_t)be64(p + 8);
  t->seq = (int64_t)be64(p + 16);
  t->mac = p + 24;
  return RTHS_OK;
}

rths_status rths_auth_counter(rths_auth *a, int32_t sender, int64_t seq, const char **why) {
  if (!a) return RTHS_E_NULL;
  const char *w = NULL;
  uint32_t k = 0;
  while (k < a->n && a->s[k].sender != sender) ++k;
  if (seq <= 0) {
    w = "counter must be > 0";
  } else if (k < a->n) {
    if (seq <= a->s[k].last)
      w = seq == a->s[k].last ? "counter equal to this sender's last (repeated)"
                              : "counter behind this sender's last";
  } else {
    const int64_t lo = a->latest - a->window_us;
    if (seq <= lo) w = "counter older than the window for a new sender (stale session or host clock behind)";
    else if (seq <= a->floor) w = "counter not ahead of an evicted sender's";
  }
  if (w) {
    if (why) *why = w;
    return RTHS_E_LINK_REPLAY;
  }
  if (k == a->n) {
    if (a->n == RTHS_AUTH_MAX_SENDERS) { /* evict the oldest sender; its counter becomes the floor */
      uint32_t o = 0;
      for (uint32_t j = 1; j < a->n; ++j)
        if (a->s[j].last < a->s[o].last) o = j;
      if (a->s[o].last > a->floor) a->floor = a->s[o].last;
      k = o;
    } else {
      a->n++;
    }
    a->s[k].sender = sender;
  }
  a->s[k].last = seq;
  if (seq > a->latest) a->latest = seq;
  if (why) *why = NULL;
  return RTHS_OK;
}

rths_status rths_auth_check(rths_auth *a, const char *channel, const void *msg, uint32_t len,
                            const char **why) {
  if (!a) return RTHS_E_NULL;
  if (why) *why = NULL;
  if (!a->enabled) return RTHS_OK;
  if (!channel || !msg) return RTHS_E_NULL;
  rths_auth_tail t;
  const char *w = NULL;
  rths_status s = rths_auth_tail_read(msg, len, &t);
  if (s != RTHS_OK) {
    w = "message too short for the authentication fields (truncated)";
  } else if (len > RTHS_LINK_MSG_MAX) { /* bounds the HMAC work a flood can cause */
    s = RTHS_E_LINK_AUTH;
    w = "message larger than any legal one";
  } else if (t.key_id == 0 && t.seq == 0 && t.boot == 0 && sodium_is_zero(t.mac, RTHS_AUTH_MAC_BYTES)) {
    s = RTHS_E_LINK_AUTH;
    w = "unauthenticated message (no MAC) but this target requires one (--key)";
  } else if (t.key_id != a->key_id) {
    s = RTHS_E_LINK_AUTH;
    w = "unknown key id";
  } else {
    uint8_t mac[RTHS_AUTH_MAC_BYTES];
    s = rths_auth_mac(a->key, t.key_id, t.seq, channel, msg, len, mac);
    if (s == RTHS_OK && sodium_memcmp(mac, t.mac, RTHS_AUTH_MAC_BYTES) != 0) {
      s = RTHS_E_LINK_AUTH;
      w = "MAC mismatch (forged, corrupted or wrong key)";
    } else if (s != RTHS_OK) {
      w = "MAC could not be computed";
      s = RTHS_E_LINK_AUTH;
    } else if (t.boot != a->boot) {
      s = RTHS_E_LINK_STALE_BOOT;
      w = "signed for another boot of the target (captured before a restart, or the host has "
          "not seen this boot's status yet)";
    } else {
      s = rths_auth_counter(a, t.sender, t.seq, &w);
    }
  }
  if (s == RTHS_OK) {
    a->accepted++;
  } else {
    if (s == RTHS_E_LINK_REPLAY) a->rejected_replay++;
    else if (s == RTHS_E_LINK_STALE_BOOT) a->rejected_boot++;
    else a->rejected_auth++;
    if (why) *why = w;
  }
  return s;
}

/* ---- key file ---- */
static int hexval(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

/* one "rths-key-v1 ID HEX" line [p, e) */
static int parse_line(const char *p, const char *e, uint8_t *key, uint32_t *key_id) {
  static const char tag[] = "rths-key-v1";
  const size_t tl = sizeof tag - 1u;
  if ((size_t)(e - p) < tl || memcmp(p, tag, tl) != 0) return 0;
  p += tl;
  if (p == e || (*p != ' ' && *p != '\t')) return 0;
  while (p < e && (*p == ' ' || *p == '\t')) ++p;
  uint64_t id = 0;
  int nd = 0;
  while (p < e && *p >= '0' && *p <= '9') {
    id = id * 10u + (uint64_t)(*p - '0');
    if (++nd > 10 || id > 0xFFFFFFFFu) return 0;
    ++p;
  }
  if (nd == 0 || id == 0 || p == e || (*p != ' ' && *p != '\t')) return 0;
  while (p < e && (*p == ' ' || *p == '\t')) ++p;
  for (uint32_t k = 0; k < RTHS_AUTH_KEY_BYTES; ++k) {
    if (e - p < 2) return 0;
    const int h = hexval(p[0]), l = hexval(p[1]);
    if (h < 0 || l < 0) return 0;
    key[k] = (uint8_t)(h * 16 + l);
    p += 2;
  }
  while (p < e && (*p == ' ' || *p == '\t' || *p == '\r')) ++p;
  if (p != e) return 0;
  *key_id = (uint32_t)id;
  return 1;
}

rths_status rths_auth_parse_key(const char *text, size_t len, uint8_t key[RTHS_AUTH_KEY_BYTES],
                                uint32_t *key_id) {
  if (!text || !key || !key_id) return RTHS_E_NULL;
  uint8_t k[RTHS_AUTH_KEY_BYTES];
  uint32_t id = 0;
  int found = 0;
  const char *p = text, *end = text + len;
  while (p < end) {
    const char *e = memchr(p, '\n', (size_t)(end - p));
    if (!e) e = end;
    const char *q = p;
    while (q < e && (*q == ' ' || *q == '\t' || *q == '\r')) ++q;
    if (q < e && *q != '#') {
      if (found || memchr(q, '\0', (size_t)(e - q)) || !parse_line(q, e, k, &id)) {
        sodium_memzero(k, sizeof k);
        return RTHS_E_LINK_DECODE;
      }
      found = 1;
    }
    p = e < end ? e + 1 : end;
  }
  if (!found) return RTHS_E_LINK_DECODE;
  memcpy(key, k, sizeof k);
  *key_id = id;
  sodium_memzero(k, sizeof k);
  return RTHS_OK;
}

/* 1 (and err set) when the folder holding path is writable by group or others: anyone
 * who can write there can replace the key file between two starts. */
static int folder_writable_by_others(const char *path, char *err, size_t errlen) {
  char dir[4096];
  const char *slash = strrchr(path, '/');
  if (!slash) {
    dir[0] = '.';
    dir[1] = '\0';
  } else if (slash == path) {
    dir[0] = '/';
    dir[1] = '\0';
  } else {
    const size_t n = (size_t)(slash - path);
    if (n >= sizeof dir) return 0;
    memcpy(dir, path, n);
    dir[n] = '\0';
  }
  struct stat d;
  if (stat(dir, &d) != 0) return 0;
  if (d.st_mode & (S_IWGRP | S_IWOTH)) {
    snprintf(err, errlen, "%s is in folder %s with mode %04o: group/others can write there and "
                          "replace the key; refused (chmod go-w %s, or keep the key in a private folder)",
             path, dir, (unsigned)(d.st_mode & 07777), dir);
    return 1;
  }
  return 0;
}

rths_status rths_auth_load_key(const char *path, uint8_t key[RTHS_AUTH_KEY_BYTES], uint32_t *key_id,
                               char *err, size_t errlen) {
  char dummy[1];
  if (!err || errlen == 0) {
    err = dummy;
    errlen = sizeof dummy;
  }
  err[0] = '\0';
  if (!path || !key || !key_id) return RTHS_E_NULL;
  /* O_NONBLOCK: opening a FIFO (or a device) must not wait for a writer */
  const int fd = open(path, O_RDONLY | O_NOFOLLOW | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
  if (fd < 0) {
    snprintf(err, errlen, "cannot open %s: %s", path, strerror(errno));
    return RTHS_E_LINK_AUTH;
  }
  struct stat sb;
  rths_status s = RTHS_OK;
  if (fstat(fd, &sb) != 0) {
    snprintf(err, errlen, "cannot stat %s: %s", path, strerror(errno));
    s = RTHS_E_LINK_AUTH;
  } else if (!S_ISREG(sb.st_mode)) {
    snprintf(err, errlen, "%s is not a regular file", path);
    s = RTHS_E_LINK_AUTH;
  } else if (sb.st_uid != geteuid()) {
    snprintf(err, errlen, "%s is owned by uid %u, not by the running user (uid %u): refused",
             path, (unsigned)sb.st_uid, (unsigned)geteuid());
    s = RTHS_E_RANGE;
  } else if (sb.st_mode & (S_IRWXG | S_IRWXO)) {
    snprintf(err, errlen, "%s has mode %04o: group/others can access it; refused (chmod 600 %s)",
             path, (unsigned)(sb.st_mode & 07777), path);
    s = RTHS_E_RANGE;
  } else if (folder_writable_by_others(path, err, errlen)) {
    s = RTHS_E_RANGE;
  } else if (sb.st_size <= 0 || (uint64_t)sb.st_size > RTHS_AUTH_KEYFILE_MAX) {
    snprintf(err, errlen, "%s: size %lld bytes, expected 1 .. %u", path, (long long)sb.st_size,
             RTHS_AUTH_KEYFILE_MAX);
    s = RTHS_E_LINK_AUTH;
  }
  if (s == RTHS_OK) {
    char buf[RTHS_AUTH_KEYFILE_MAX];
    size_t n = 0;
    for (;;) {
      const ssize_t r = read(fd, buf + n, sizeof buf - n);
      if (r < 0 && errno == EINTR) continue;
      if (r < 0) {
        snprintf(err, errlen, "cannot read %s: %s", path, strerror(errno));
        s = RTHS_E_LINK_AUTH;
        break;
      }
      if (r == 0 || (n += (size_t)r) == sizeof buf) break;
    }
    if (s == RTHS_OK) {
      s = rths_auth_parse_key(buf, n, key, key_id);
      if (s != RTHS_OK)
        snprintf(err, errlen, "%s: not a key file (expected one line 'rths-key-v1 ID HEX64'; "
                              "create one with `rths key new`)", path);
    }
    sodium_memzero(buf, sizeof buf);
  }
  close(fd);
  return s;
}
