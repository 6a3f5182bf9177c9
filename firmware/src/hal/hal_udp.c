/* hal_udp.c -- UDP servo-controller I/O backend, core part (see rths/hal_udp.h):
 * the datagram layouts, little-endian encoding, sequence / deadline accounting.  No
 * system calls: the datagrams go through the caller's transport (rths_udp_io). */
#include <stddef.h>
#include <string.h>

#include "rths/hal_udp.h"

/* ---- the layout tables, from the field lists ---- */
#define SZ_U16 2u
#define SZ_U32 4u
#define SZ_U64 8u
#define SZ_F64 8u
#define FL_U16 0u
#define FL_U32 0u
#define FL_U64 0u
#define FL_F64 1u
#define CNT_S 1u
#define CNT_A RTHS_UDP_NACT
#define FIELD_CMD(kind, nm, T, unit, doc) {#nm, SZ_##T, FL_##T, CNT_##kind, (uint32_t)offsetof(rths_udp_cmd, nm), unit, doc},
#define FIELD_MEAS(kind, nm, T, unit, doc) {#nm, SZ_##T, FL_##T, CNT_##kind, (uint32_t)offsetof(rths_udp_meas, nm), unit, doc},
#define BYTES(kind, nm, T, unit, doc) +SZ_##T * CNT_##kind

static const rths_udp_field k_cmd[] = {RTHS_UDP_CMD_FIELDS(FIELD_CMD)};
static const rths_udp_field k_meas[] = {RTHS_UDP_MEAS_FIELDS(FIELD_MEAS)};

/* no padding: the struct offsets are the datagram's, its size the datagram's */
_Static_assert(sizeof(rths_udp_cmd) == 0u RTHS_UDP_CMD_FIELDS(BYTES), "rths_udp_cmd has padding");
_Static_assert(sizeof(rths_udp_meas) == 0u RTHS_UDP_MEAS_FIELDS(BYTES), "rths_udp_meas has padding");
_Static_assert(sizeof(rths_udp_cmd) == RTHS_UDP_CMD_SIZE, "RTHS_UDP_CMD_SIZE");
_Static_assert(sizeof(rths_udp_meas) == RTHS_UDP_MEAS_SIZE, "RTHS_UDP_MEAS_SIZE");

const rths_udp_field *rths_udp_layout(int which, uint32_t *n, uint32_t *size) {
  if (n) *n = which ? (uint32_t)(sizeof k_meas / sizeof k_meas[0]) : (uint32_t)(sizeof k_cmd / sizeof k_cmd[0]);
  if (size) *size = which ? RTHS_UDP_MEAS_SIZE : RTHS_UDP_CMD_SIZE;
  return which ? k_meas : k_cmd;
}

/* ---- little-endian conversion, field by field ---- */
static void put_le(uint8_t *p, uint64_t v, uint32_t nb) {
  for (uint32_t k = 0; k < nb; ++k) p[k] = (uint8_t)(v >> (8u * k));
}

static uint64_t get_le(const uint8_t *p, uint32_t nb) {
  uint64_t v = 0;
  for (uint32_t k = 0; k < nb; ++k) v |= (uint64_t)p[k] << (8u * k);
  return v;
}

/* native value of one element at src -> nb little-endian bytes at dst, and back */
static void enc(const rths_udp_field *f, const uint8_t *s, uint8_t *buf) {
  for (uint32_t i = 0; i < f->count; ++i) {
    const uint8_t *src = s + f->offset + i * f->type;
    uint64_t v = 0;
    if (f->type == 2u) {
      uint16_t x;
      memcpy(&x, src, 2);
      v = x;
    } else if (f->type == 4u) {
      uint32_t x;
      memcpy(&x, src, 4);
      v = x;
    } else {
      memcpy(&v, src, 8); /* u64, or the bits of a binary64 */
    }
    put_le(buf + f->offset + i * f->type, v, f->type);
  }
}

static void dec(const rths_udp_field *f, const uint8_t *buf, uint8_t *s) {
  for (uint32_t i = 0; i < f->count; ++i) {
    const uint64_t v = get_le(buf + f->offset + i * f->type, f->type);
    uint8_t *dst = s + f->offset + i * f->type;
    if (f->type == 2u) {
      const uint16_t x = (uint16_t)v;
      memcpy(dst, &x, 2);
    } else if (f->type == 4u) {
      const uint32_t x = (uint32_t)v;
      memcpy(dst, &x, 4);
    } else {
      memcpy(dst, &v, 8);
    }
  }
}

uint32_t rths_udp_encode_cmd(const rths_udp_cmd *c, uint8_t buf[RTHS_UDP_CMD_SIZE]) {
  for (size_t k = 0; k < sizeof k_cmd / sizeof k_cmd[0]; ++k) enc(&k_cmd[k], (const uint8_t *)c, buf);
  return RTHS_UDP_CMD_SIZE;
}

uint32_t rths_udp_encode_meas(const rths_udp_meas *m, uint8_t buf[RTHS_UDP_MEAS_SIZE]) {
  for (size_t k = 0; k < sizeof k_meas / sizeof k_meas[0]; ++k) enc(&k_meas[k], (const uint8_t *)m, buf);
  return RTHS_UDP_MEAS_SIZE;
}

rths_status rths_udp_decode_cmd(const uint8_t *buf, uint32_t n, rths_udp_cmd *c) {
  if (!buf || !c) return RTHS_E_NULL;
  if (n != RTHS_UDP_CMD_SIZE) return RTHS_E_LINK_DECODE;
  rths_udp_cmd t;
  for (size_t k = 0; k < sizeof k_cmd / sizeof k_cmd[0]; ++k) dec(&k_cmd[k], buf, (uint8_t *)&t);
  if (t.magic != RTHS_UDP_CMD_MAGIC || t.version != RTHS_UDP_VERSION || t.n_act != RTHS_UDP_NACT)
    return RTHS_E_LINK_DECODE;
  *c = t;
  return RTHS_OK;
}

rths_status rths_udp_decode_meas(const uint8_t *buf, uint32_t n, rths_udp_meas *m) {
  if (!buf || !m) return RTHS_E_NULL;
  if (n != RTHS_UDP_MEAS_SIZE) return RTHS_E_LINK_DECODE;
  rths_udp_meas t;
  for (size_t k = 0; k < sizeof k_meas / sizeof k_meas[0]; ++k) dec(&k_meas[k], buf, (uint8_t *)&t);
  if (t.magic != RTHS_UDP_MEAS_MAGIC || t.version != RTHS_UDP_VERSION || t.n_act != RTHS_UDP_NACT)
    return RTHS_E_LINK_DECODE;
  *m = t;
  return RTHS_OK;
}

/* ---- the target side as an rths_hal backend ---- */

/* take every pending datagram; 1 when the reply to the latest command was among them,
 * *bad set when a malformed one (or a socket error) was */
static int drain(rths_hal_udp *u, int *bad) {
  int fresh = 0;
  for (uint32_t k = 0; k < RTHS_UDP_DRAIN; ++k) {
    const int r = u->io.recv(u->io.ctx, u->buf, (uint32_t)sizeof u->buf);
    if (r == 0) break;
    if (r < 0) { /* a socket error: an I/O failure of this period */
      *bad = 1;
      break;
    }
    rths_udp_meas m;
    if (rths_udp_decode_meas(u->buf, (uint32_t)r, &m) != RTHS_OK) {
      u->n.bad++;
      *bad = 1;
      continue;
    }
    if (m.echo > u->seq || m.echo == 0) {
      u->n.foreign++;
      continue;
    }
    if (m.echo < u->seq) {
      u->n.late++;
      continue;
    }
    if (u->answered == u->seq) { /* a second reply to the latest command */
      u->n.duplicates++;
      continue;
    }
    u->answered = u->seq;
    u->last = m;
    u->n.replies++;
    if (m.flags & RTHS_UDP_MEAS_INTERLOCK) u->n.interlock++;
    if (m.flags & RTHS_UDP_MEAS_HOLDING) u->n.holding++;
    fresh = 1;
  }
  return fresh;
}

static rths_status udp_read(void *ctx, rths_hal_in *in) {
  rths_hal_udp *u = (rths_hal_udp *)ctx;
  int bad = 0;
  int fresh = drain(u, &bad);
  /* not there yet, but not yet due either (this read came early, after an overrun):
   * wait for it until the deadline, never longer */
  if (!fresh && u->seq > 0 && u->answered != u->seq && u->io.now_ns && u->io.wait_until_ns) {
    const int64_t due = u->sent_ns + u->deadline_ns;
    int waited = 0;
    while (!fresh && u->io.now_ns(u->io.ctx) < due) {
      u->io.wait_until_ns(u->io.ctx, due);
      fresh = drain(u, &bad);
      waited = 1;
    }
    u->n.waited += (uint64_t)waited;
  }
  if (!fresh && u->seq > 0 && u->answered != u->seq) {
    u->n.missed++;
    if (u->last_enable && !u->n.first_missed_enabled) u->n.first_missed_enabled = u->seq;
  }
  if (!fresh && bad) return RTHS_E_HAL; /* *in unchanged: the loop counts it, flags stale */
  in->tick = u->last.seq;
  for (uint32_t a = 0; a < RTHS_UDP_ACT; ++a) {
    in->disp[a] = u->last.disp[a];
    in->force[a] = u->last.force[a];
    in->current[a] = u->last.current[a];
  }
  in->stale = fresh ? 0u : 1u;
  in->interlock = (u->last.flags & RTHS_UDP_MEAS_INTERLOCK) ? 1u : 0u;
  return RTHS_OK;
}

static rths_status udp_write(void *ctx, const rths_hal_out *out) {
  rths_hal_udp *u = (rths_hal_udp *)ctx;
  rths_udp_cmd c;
  memset(&c, 0, sizeof c);
  c.magic = RTHS_UDP_CMD_MAGIC;
  c.version = RTHS_UDP_VERSION;
  c.n_act = RTHS_UDP_NACT;
  c.seq = u->seq + 1u;
  c.time_ns = u->io.realtime_ns ? (uint64_t)u->io.realtime_ns(u->io.ctx) : 0u;
  if (out->state == 3u && u->prev_state != 3u) u->sync_left = RTHS_UDP_SYNC_TICKS; /* START */
  u->prev_state = out->state;
  c.flags = (out->enable ? RTHS_UDP_CMD_ENABLE : 0u) | (u->sync_left ? RTHS_UDP_CMD_SYNC : 0u);
  if (u->sync_left) u->sync_left--;
  c.watchdog_us = u->watchdog_us;
  for (uint32_t a = 0; a < RTHS_UDP_ACT; ++a) {
    c.cmd_disp[a] = out->cmd_disp[a];
    c.cmd_current[a] = out->cmd_current[a];
  }
  uint8_t b[RTHS_UDP_CMD_SIZE];
  (void)rths_udp_encode_cmd(&c, b);
  u->seq = c.seq; /* numbered even when the send fails: its reply is then missed */
  u->last_enable = out->enable;
  u->sent_ns = u->io.now_ns ? u->io.now_ns(u->io.ctx) : 0;
  if (u->io.send(u->io.ctx, b, RTHS_UDP_CMD_SIZE) != 0) {
    u->n.send_errors++;
    return RTHS_E_HAL;
  }
  u->n.sent++;
  return RTHS_OK;
}

rths_status rths_hal_udp_attach(rths_hal_udp *u, const rths_udp_io *io, uint32_t watchdog_us,
                                uint32_t deadline_us, rths_hal *hal) {
  if (!u || !io || !hal || !io->send || !io->recv) return RTHS_E_NULL;
  if (watchdog_us == 0 || deadline_us > 1000000u) return RTHS_E_RANGE;
  memset(u, 0, sizeof *u);
  u->io = *io;
  u->watchdog_us = watchdog_us;
  u->deadline_ns = (int64_t)deadline_us * 1000;
  hal->ctx = u;
  hal->read = udp_read;
  hal->write = udp_write;
  hal->name = "udp";
  return RTHS_OK;
}
