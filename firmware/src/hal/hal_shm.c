/* hal_shm.c -- POSIX shared-memory I/O backend (see rths/hal_shm.h).
 * Core part: no system calls; the tick path is memcpy + seqlock atomics.  Mapping
 * lives in firmware/src/posix/shm_map.c (librthsposix). */
#include <string.h>

#include "rths/hal_shm.h"

static rths_status shm_read(void *ctx, rths_hal_in *in);
static rths_status shm_write(void *ctx, const rths_hal_out *out);

/* seqlock writer: odd while writing */
static void seq_write(_Atomic uint64_t *seq, void *dst, const void *src, size_t n) {
  const uint64_t q = atomic_load_explicit(seq, memory_order_relaxed);
  atomic_store_explicit(seq, q + 1u, memory_order_relaxed);
  atomic_thread_fence(memory_order_release);
  memcpy(dst, src, n);
  atomic_store_explicit(seq, q + 2u, memory_order_release);
}

/* seqlock reader: 1 and *seq_out when a consistent copy was made */
static int seq_read(_Atomic uint64_t *seq, void *dst, const void *src, size_t n, uint64_t *seq_out) {
  for (unsigned t = 0; t < RTHS_SHM_READ_TRIES; ++t) {
    const uint64_t a = atomic_load_explicit(seq, memory_order_acquire);
    if (a & 1u) continue;
    memcpy(dst, src, n);
    atomic_thread_fence(memory_order_acquire);
    if (atomic_load_explicit(seq, memory_order_relaxed) == a) {
      *seq_out = a;
      return 1;
    }
  }
  return 0;
}

rths_status rths_shm_region_check(rths_shm_region *r) {
  if (!r) return RTHS_E_NULL;
  if (r->magic == 0) { /* fresh (zero-filled) region: the first side writes the header */
    r->version = RTHS_SHM_VERSION;
    r->size = (uint32_t)sizeof *r;
    r->max_act = RTHS_MAX_ACT;
    atomic_thread_fence(memory_order_release);
    r->magic = RTHS_SHM_MAGIC;
  }
  if (r->magic != RTHS_SHM_MAGIC || r->version != RTHS_SHM_VERSION ||
      r->size != sizeof *r || r->max_act != RTHS_MAX_ACT)
    return RTHS_E_SIZE;
  return RTHS_OK;
}

rths_status rths_shm_peer_attach(rths_hal_shm *h, rths_shm_region *r) {
  if (!h || !r) return RTHS_E_NULL;
  const rths_status s = rths_shm_region_check(r);
  if (s != RTHS_OK) return s;
  memset(h, 0, sizeof *h);
  h->r = r;
  h->last_meas_seq = atomic_load_explicit(&r->meas_seq, memory_order_acquire);
  return RTHS_OK;
}

rths_status rths_hal_shm_attach(rths_hal_shm *h, rths_shm_region *r, rths_hal *hal) {
  if (!hal) return RTHS_E_NULL;
  const rths_status s = rths_shm_peer_attach(h, r);
  if (s != RTHS_OK) return s;
  hal->ctx = h;
  hal->read = shm_read;
  hal->write = shm_write;
  hal->name = "shm";
  return RTHS_OK;
}

static rths_status shm_read(void *ctx, rths_hal_in *in) {
  rths_hal_shm *h = (rths_hal_shm *)ctx;
  if (!h || !h->r || !in) return RTHS_E_HAL;
  rths_shm_meas m;
  uint64_t q = 0;
  uint32_t stale = 1;
  if (seq_read(&h->r->meas_seq, &m, &h->r->meas, sizeof m, &q) && q != h->last_meas_seq) {
    h->last = m;
    h->last_meas_seq = q;
    stale = 0;
  }
  if (stale) h->stale_reads++;
  in->tick = h->last.tick;
  memcpy(in->disp, h->last.disp, sizeof in->disp);
  memcpy(in->force, h->last.force, sizeof in->force);
  memcpy(in->current, h->last.current, sizeof in->current);
  in->stale = stale;
  in->interlock = h->last.interlock;
  return RTHS_OK;
}

static rths_status shm_write(void *ctx, const rths_hal_out *out) {
  rths_hal_shm *h = (rths_hal_shm *)ctx;
  if (!h || !h->r || !out) return RTHS_E_HAL;
  rths_shm_cmd c;
  memset(&c, 0, sizeof c);
  c.tick = h->r->cmd.tick + 1u; /* single writer: reading our own last value is safe */
  memcpy(c.cmd_disp, out->cmd_disp, sizeof c.cmd_disp);
  memcpy(c.cmd_current, out->cmd_current, sizeof c.cmd_current);
  c.enable = out->enable;
  seq_write(&h->r->cmd_seq, &h->r->cmd, &c, sizeof c);
  return RTHS_OK;
}

void rths_shm_peer_write_meas(rths_hal_shm *h, const rths_shm_meas *m) {
  if (!h || !h->r || !m) return;
  seq_write(&h->r->meas_seq, &h->r->meas, m, sizeof *m);
}

int rths_shm_peer_read_cmd(rths_hal_shm *h, rths_shm_cmd *c) {
  if (!h || !h->r || !c) return 0;
  uint64_t q = 0;
  return seq_read(&h->r->cmd_seq, c, &h->r->cmd, sizeof *c, &q);
}
