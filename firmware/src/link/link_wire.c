/* link_wire.c -- hand-checked LCM decoders into caller-owned structs (see rths/link.h).
 * Wire format (LCM): int64 fingerprint, then each field big-endian in declaration
 * order; byte arrays raw; no padding. */
#include <math.h>
#include <string.h>

#include "rths/link.h"
#include "rths_lcm_command.h"
#include "rths_lcm_config_chunk.h"
#include "rths_lcm_gains.h"

/* bounded reader: the first error sticks, later reads return zeros */
typedef struct {
  const uint8_t *p;
  uint32_t n, off;
  int bad;
} rd_t;

static int take(rd_t *r, uint32_t k) {
  if (r->bad || r->n - r->off < k) {
    r->bad = 1;
    return 0;
  }
  return 1;
}
static uint64_t rd_u64(rd_t *r) {
  if (!take(r, 8)) return 0;
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | r->p[r->off + (uint32_t)i];
  r->off += 8;
  return v;
}
static uint32_t rd_u32(rd_t *r) {
  if (!take(r, 4)) return 0;
  const uint8_t *q = r->p + r->off;
  r->off += 4;
  return ((uint32_t)q[0] << 24) | ((uint32_t)q[1] << 16) | ((uint32_t)q[2] << 8) | q[3];
}
static int32_t rd_i32(rd_t *r) { return (int32_t)rd_u32(r); }
static int64_t rd_i64(rd_t *r) { return (int64_t)rd_u64(r); }
static double rd_f64(rd_t *r) {
  const uint64_t u = rd_u64(r);
  double d;
  memcpy(&d, &u, sizeof d);
  return d;
}
static const uint8_t *rd_bytes(rd_t *r, uint32_t k) {
  if (!take(r, k)) return NULL;
  const uint8_t *q = r->p + r->off;
  r->off += k;
  return q;
}
/* fingerprint first, exact length last */
static int rd_start(rd_t *r, const void *buf, uint32_t len, int64_t hash) {
  r->p = (const uint8_t *)buf;
  r->n = len;
  r->off = 0;
  r->bad = 0;
  return rd_i64(r) == hash && !r->bad;
}
static rths_status rd_end(const rd_t *r) {
  return (r->bad || r->off != r->n) ? RTHS_E_LINK_DECODE : RTHS_OK;
}
static void rd_mac(rd_t *r, int32_t *key_id, int32_t *sender, int64_t *boot, int64_t *seq,
                   uint8_t *mac) {
  *key_id = rd_i32(r);
  *sender = rd_i32(r);
  *boot = rd_i64(r);
  *seq = rd_i64(r);
  const uint8_t *m = rd_bytes(r, RTHS_LINK_MAC_BYTES);
  if (m) memcpy(mac, m, RTHS_LINK_MAC_BYTES);
}

_Static_assert(RTHS_LINK_CHUNK_MAX == RTHS_LCM_CONFIG_CHUNK_MAX_DATA, "msg constant drift");
_Static_assert(RTHS_LINK_MAX_CHUNKS == RTHS_LCM_CONFIG_CHUNK_MAX_CHUNKS, "msg constant drift");
_Static_assert(RTHS_LINK_GAINS_MAX == RTHS_LCM_GAINS_MAX_VALUES, "msg constant drift");
_Static_assert(RTHS_LINK_CMD_PING == RTHS_LCM_COMMAND_PING, "msg constant drift");

rths_status rths_link_decode_chunk(const void *buf, uint32_t len, rths_link_chunk *c) {
  if (!buf || !c) return RTHS_E_NULL;
  rd_t r;
  if (len > RTHS_LINK_MSG_MAX) return RTHS_E_LINK_DECODE;
  if (!rd_start(&r, buf, len, __rths_lcm_config_chunk_get_hash())) return RTHS_E_LINK_DECODE;
  c->request_id = rd_i64(&r);
  c->upload_id = rd_i32(&r);
  const int32_t index = rd_i32(&r), count = rd_i32(&r), csize = rd_i32(&r), total = rd_i32(&r);
  c->blob_crc = rd_u32(&r);
  c->chunk_crc = rd_u32(&r);
  const int32_t n = rd_i32(&r);
  if (r.bad || n < 1 || (uint32_t)n > RTHS_LINK_CHUNK_MAX) return RTHS_E_LINK_DECODE;
  if (count < 1 || (uint32_t)count > RTHS_LINK_MAX_CHUNKS || index < 0 || csize < 1 ||
      (uint32_t)csize > RTHS_LINK_CHUNK_MAX || total < 1 || (uint32_t)total > RTHS_BLOB_MAX)
    return RTHS_E_LINK_DECODE;
  c->index = (uint32_t)index;
  c->count = (uint32_t)count;
  c->chunk_size = (uint32_t)csize;
  c->total_len = (uint32_t)total;
  c->n = (uint32_t)n;
  c->data = rd_bytes(&r, c->n);
  rd_mac(&r, &c->auth_key_id, &c->auth_sender, &c->auth_boot, &c->auth_seq, c->auth_mac);
  return rd_end(&r);
}

rths_status rths_link_decode_command(const void *buf, uint32_t len, rths_link_command *c) {
  if (!buf || !c) return RTHS_E_NULL;
  rd_t r;
  if (!rd_start(&r, buf, len, __rths_lcm_command_get_hash())) return RTHS_E_LINK_DECODE;
  c->request_id = rd_i64(&r);
  c->cmd = rd_i32(&r);
  rd_mac(&r, &c->auth_key_id, &c->auth_sender, &c->auth_boot, &c->auth_seq, c->auth_mac);
  return rd_end(&r);
}

rths_status rths_link_decode_gains(const void *buf, uint32_t len, rths_link_gains *g) {
  if (!buf || !g) return RTHS_E_NULL;
  rd_t r;
  if (!rd_start(&r, buf, len, __rths_lcm_gains_get_hash())) return RTHS_E_LINK_DECODE;
  g->request_id = rd_i64(&r);
  g->kind = rd_i32(&r);
  g->actuator = rd_i32(&r);
  const int32_t n = rd_i32(&r);
  if (r.bad || n < 0 || (uint32_t)n > RTHS_LINK_GAINS_MAX) return RTHS_E_LINK_DECODE;
  g->n = (uint32_t)n;
  for (uint32_t k = 0; k < g->n; ++k) g->values[k] = rd_f64(&r);
  rd_mac(&r, &g->auth_key_id, &g->auth_sender, &g->auth_boot, &g->auth_seq, g->auth_mac);
  const rths_status s = rd_end(&r);
  if (s != RTHS_OK) return s;
  for (uint32_t k = 0; k < g->n; ++k)
    if (!isfinite(g->values[k])) return RTHS_E_NONFINITE;
  return RTHS_OK;
}
