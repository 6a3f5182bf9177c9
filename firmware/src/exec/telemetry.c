/* telemetry.c -- channel table strings and the SPSC telemetry ring.
 * The ring uses C11 acquire/release atomics: no locks, no system calls. */
#include <stdatomic.h>
#include <stddef.h>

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

void rths_telem_ring_init(rths_telem_ring *r) {
  atomic_store_explicit((_Atomic uint64_t *)&r->head, 0, memory_order_relaxed);
  atomic_store_explicit((_Atomic uint64_t *)&r->tail, 0, memory_order_relaxed);
  r->dropped = 0;
}

int rths_telem_push(rths_telem_ring *r, const rths_telem_sample *s) {
  const uint64_t h = atomic_load_explicit((_Atomic uint64_t *)&r->head, memory_order_relaxed);
  const uint64_t t = atomic_load_explicit((_Atomic uint64_t *)&r->tail, memory_order_acquire);
  if (h - t >= RTHS_TELEM_RING) {
    r->dropped++;
    return 0;
  }
  r->buf[h & (RTHS_TELEM_RING - 1)] = *s;
  atomic_store_explicit((_Atomic uint64_t *)&r->head, h + 1, memory_order_release);
  return 1;
}

int rths_telem_pop(rths_telem_ring *r, rths_telem_sample *s) {
  const uint64_t t = atomic_load_explicit((_Atomic uint64_t *)&r->tail, memory_order_relaxed);
  const uint64_t h = atomic_load_explicit((_Atomic uint64_t *)&r->head, memory_order_acquire);
  if (t == h) return 0;
  *s = r->buf[t & (RTHS_TELEM_RING - 1)];
  atomic_store_explicit((_Atomic uint64_t *)&r->tail, t + 1, memory_order_release);
  return 1;
}

uint64_t rths_telem_count(const rths_telem_ring *r) {
  const uint64_t h = atomic_load_explicit((_Atomic uint64_t *)&r->head, memory_order_acquire);
  const uint64_t t = atomic_load_explicit((_Atomic uint64_t *)&r->tail, memory_order_acquire);
  return h - t;
}
