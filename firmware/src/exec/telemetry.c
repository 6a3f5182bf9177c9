/* telemetry.c -- channel table strings and the SPSC telemetry ring (by need: variable
 * records in a fixed arena, rths/telemetry.h).  C11 acquire/release atomics: no locks,
 * no system calls. */
#include <stdatomic.h>
#include <stddef.h>
#include <string.h>

#include "rths/telemetry.h"

static const char *const k_names[] = {
#define RTHS_X_TELEM(id, name, unit, desc) name,
    RTHS_TELEM_LIST(RTHS_X_TELEM)
#undef RTHS_X_TELEM
};
static const char *const k_units[] = {
#define RTHS_X_TELEM(id, name, unit, desc) unit,
    RTHS_TELEM_LIST(RTHS_X_TELEM)
#undef RTHS_X_TELEM
};

static const char *const k_descs[] = {
#define RTHS_X_TELEM(id, name, unit, desc) desc,
    RTHS_TELEM_LIST(RTHS_X_TELEM)
#undef RTHS_X_TELEM
};

const char *rths_telem_name(unsigned k) { return k < RTHS_TC_COUNT ? k_names[k] : NULL; }
const char *rths_telem_desc(unsigned k) { return k < RTHS_TC_COUNT ? k_descs[k] : NULL; }
const char *rths_telem_unit(unsigned k) { return k < RTHS_TC_COUNT ? k_units[k] : NULL; }

/* record header word: tag in bits 0-7, channels in bits 8-23 */
enum { REC_DATA = 1, REC_LAYOUT = 2, REC_PAD = 3 };
#define W RTHS_TELEM_WORDS
_Static_assert((W & (W - 1)) == 0, "RTHS_TELEM_ARENA: a power of two");
_Static_assert(RTHS_TELEM_CHANNELS < 65536, "channel count in 16 bits");

static inline uint64_t ld_acq(const volatile uint64_t *p) {
  return atomic_load_explicit((_Atomic uint64_t *)p, memory_order_acquire);
}
static inline uint64_t ld_rlx(const volatile uint64_t *p) {
  return atomic_load_explicit((_Atomic uint64_t *)p, memory_order_relaxed);
}
static inline void st_rel(volatile uint64_t *p, uint64_t v) {
  atomic_store_explicit((_Atomic uint64_t *)p, v, memory_order_release);
}

static void full_layout(uint16_t *idx, uint32_t *n) {
  for (uint32_t k = 0; k < RTHS_TELEM_CHANNELS; ++k) idx[k] = (uint16_t)k;
  *n = RTHS_TELEM_CHANNELS;
}

void rths_telem_ring_init(rths_telem_ring *r) {
  atomic_store_explicit((_Atomic uint64_t *)&r->head, 0, memory_order_relaxed);
  atomic_store_explicit((_Atomic uint64_t *)&r->tail, 0, memory_order_relaxed);
  atomic_store_explicit((_Atomic uint64_t *)&r->pushed, 0, memory_order_relaxed);
  atomic_store_explicit((_Atomic uint64_t *)&r->popped, 0, memory_order_relaxed);
  r->dropped = 0;
  full_layout(r->p_idx, &r->p_n);
  full_layout(r->c_idx, &r->c_n);
  r->p_pending = 0;
}

void rths_telem_set_layout(rths_telem_ring *r, const uint16_t *idx, uint32_t n) {
  if (!idx || n > RTHS_TELEM_CHANNELS) {
    full_layout(r->p_idx, &r->p_n);
  } else {
    for (uint32_t k = 0; k < n; ++k) r->p_idx[k] = idx[k] < RTHS_TELEM_CHANNELS ? idx[k] : 0u;
    r->p_n = n;
  }
  r->p_pending = 1;
}

/* room for a record of len words at word counter *h (tail t): a pad record first when
 * it would cross the arena's end; the record's first word, or -1 when it does not fit */
static int64_t reserve(rths_telem_ring *r, uint64_t *h, uint64_t t, uint64_t len) {
  const uint64_t pos = *h & (W - 1);
  uint64_t start = *h;
  if (W - pos < len) start += W - pos;
  if (start + len - t > W) return -1;
  if (start != *h) r->w[pos] = REC_PAD;
  *h = start + len;
  return (int64_t)(start & (W - 1));
}

int rths_telem_push(rths_telem_ring *r, const rths_telem_sample *s) {
  uint64_t h = ld_rlx(&r->head);
  const uint64_t t = ld_acq(&r->tail);
  const uint32_t n = r->p_n;
  if (r->p_pending) {
    const int64_t q = reserve(r, &h, t, 1u + (n + 3u) / 4u);
    if (q < 0) {
      r->dropped++;
      return 0;
    }
    uint64_t *p = r->w + q;
    p[0] = REC_LAYOUT | (uint64_t)n << 8;
    for (uint32_t k = 0; k < n; k += 4) {
      uint64_t x = 0;
      for (uint32_t j = 0; j < 4 && k + j < n; ++j) x |= (uint64_t)r->p_idx[k + j] << (16 * j);
      p[1 + k / 4] = x;
    }
  }
  const int64_t q = reserve(r, &h, t, 2u + n);
  if (q < 0) { /* nothing published: the layout record is written again next time */
    r->dropped++;
    return 0;
  }
  uint64_t *p = r->w + q;
  p[0] = REC_DATA | (uint64_t)n << 8;
  p[1] = s->seq;
  const uint16_t *idx = r->p_idx;
  for (uint32_t k = 0; k < n; ++k) memcpy(p + 2 + k, s->ch + idx[k], sizeof(double));
  r->p_pending = 0;
  atomic_store_explicit((_Atomic uint64_t *)&r->pushed, ld_rlx(&r->pushed) + 1u, memory_order_relaxed);
  st_rel(&r->head, h);
  return 1;
}

int rths_telem_pop(rths_telem_ring *r, rths_telem_sample *s) {
  uint64_t t = ld_rlx(&r->tail);
  for (;;) {
    const uint64_t h = ld_acq(&r->head);
    if (t == h) return 0;
    const uint64_t pos = t & (W - 1);
    const uint64_t *p = r->w + pos;
    const uint32_t tag = (uint32_t)(p[0] & 0xFFu), n = (uint32_t)((p[0] >> 8) & 0xFFFFu);
    if (tag == REC_PAD) {
      t += W - pos;
      st_rel(&r->tail, t);
      continue;
    }
    if (tag == REC_LAYOUT) {
      for (uint32_t k = 0; k < n && k < RTHS_TELEM_CHANNELS; ++k)
        r->c_idx[k] = (uint16_t)(p[1 + k / 4] >> (16 * (k % 4)));
      r->c_n = n <= RTHS_TELEM_CHANNELS ? n : RTHS_TELEM_CHANNELS;
      t += 1u + (n + 3u) / 4u;
      st_rel(&r->tail, t);
      continue;
    }
    memset(s, 0, sizeof *s);
    s->seq = p[1];
    const uint32_t m = n < r->c_n ? n : r->c_n;
    for (uint32_t k = 0; k < m; ++k) memcpy(s->ch + r->c_idx[k], p + 2 + k, sizeof(double));
    t += 2u + n;
    atomic_store_explicit((_Atomic uint64_t *)&r->popped, ld_rlx(&r->popped) + 1u, memory_order_relaxed);
    st_rel(&r->tail, t);
    return 1;
  }
}

uint64_t rths_telem_count(const rths_telem_ring *r) {
  const uint64_t popped = ld_acq(&r->popped);
  const uint64_t pushed = ld_acq(&r->pushed);
  return pushed - popped;
}

uint64_t rths_telem_capacity(uint32_t n) {
  if (n > RTHS_TELEM_CHANNELS) n = RTHS_TELEM_CHANNELS;
  return W / (2u + n);
}
