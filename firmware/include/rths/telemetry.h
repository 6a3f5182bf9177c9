/*
 * rths/telemetry.h -- the one channel table.
 *
 * Every telemetry sample (one per tick) is read as RTHS_TELEM_CHANNELS doubles in the
 * order of the channel table (the ring stores only the channels the configuration
 * publishes).  The table is declared once, in the configuration schema
 * (firmware/schema/records.toml, [[channel]]), and generated into rths/telem_gen.h; the
 * firmware's sample, the SIL runner's output and the host's data file all use it.
 */
#ifndef RTHS_TELEMETRY_H
#define RTHS_TELEMETRY_H

#include <stdint.h>
#include "rths/limits.h"

#include "rths/telem_gen.h" /* RTHS_TELEM_LIST: the table, generated from the schema */

enum {
#define RTHS_X_TELEM(id, name, unit, desc) RTHS_TC_##id,
  RTHS_TELEM_LIST(RTHS_X_TELEM)
#undef RTHS_X_TELEM
  RTHS_TC_COUNT
};

/* channels in one telemetry sample: the whole table (per-actuator channels for every
 * actuator of the build, RTHS_MAX_ACT) */
#define RTHS_TELEM_CHANNELS RTHS_TC_COUNT

typedef struct {
  uint64_t seq;                        /* sample sequence number, 0-based, never reused */
  double ch[RTHS_TELEM_CHANNELS];      /* channels in table order */
} rths_telem_sample;

/* channel name / unit / description for index k (constant strings), NULL past the end */
const char *rths_telem_name(unsigned k);
const char *rths_telem_unit(unsigned k);
const char *rths_telem_desc(unsigned k);

/* Lock-free single-producer (tick) single-consumer (comm thread) ring, by need: an arena
 * of RTHS_TELEM_ARENA bytes of 8-byte words holding variable-length records -- a sample
 * stores only the channels of the producer's current layout (the configuration's
 * published subset, rths/telem_select.h), a layout record precedes the first sample of
 * a new layout, a pad record skips the arena's tail at a wrap.  The consumer gets every
 * sample back in table order (rths_telem_sample): the stored channels at their index,
 * every other channel 0.  No locks, no system calls; acquire/release atomics. */
#define RTHS_TELEM_WORDS (RTHS_TELEM_ARENA / 8u)

typedef struct {
  uint64_t w[RTHS_TELEM_WORDS];          /* the records (doubles stored by bit pattern) */
  _Alignas(64) volatile uint64_t head;   /* words written, producer only */
  volatile uint64_t pushed;              /* samples stored, producer only */
  uint64_t dropped;                      /* producer-side count of samples not stored (ring full) */
  uint32_t p_n, p_pending;               /* producer layout: channels; its record still to write */
  uint16_t p_idx[RTHS_TELEM_CHANNELS];   /* producer layout: table index of each stored channel */
  _Alignas(64) volatile uint64_t tail;   /* words consumed, consumer only */
  volatile uint64_t popped;              /* samples taken, consumer only */
  uint32_t c_n;                          /* consumer layout (from the layout records) */
  uint16_t c_idx[RTHS_TELEM_CHANNELS];
} rths_telem_ring;

/* both layouts: the whole table */
void rths_telem_ring_init(rths_telem_ring *r);
/* producer: the channels of the samples pushed from now on (idx: n table indices <
 * RTHS_TELEM_CHANNELS, each once; NULL: the whole table).  Costs a layout record. */
void rths_telem_set_layout(rths_telem_ring *r, const uint16_t *idx, uint32_t n);
/* producer: 1 stored (the layout's channels of s), 0 ring full (sample dropped and
 * counted; seq still advances) */
int rths_telem_push(rths_telem_ring *r, const rths_telem_sample *s);
/* consumer: 1 when a sample was copied out (its layout's channels; the others 0) */
int rths_telem_pop(rths_telem_ring *r, rths_telem_sample *s);
/* samples in the ring */
uint64_t rths_telem_count(const rths_telem_ring *r);
/* samples of n channels the empty arena holds (capacity by need) */
uint64_t rths_telem_capacity(uint32_t n);

#endif /* RTHS_TELEMETRY_H */
