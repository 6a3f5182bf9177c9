/*
 * rths/telemetry.h -- the one channel table.
 *
 * Every telemetry sample (one per tick) carries RTHS_TELEM_CHANNELS doubles in the
 * order of the channel table.  The table is declared once, in the configuration schema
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

/* Lock-free single-producer (tick) single-consumer (comm thread) ring. */
typedef struct {
  rths_telem_sample buf[RTHS_TELEM_RING];
  _Alignas(64) volatile uint64_t head;   /* written by the producer only */
  _Alignas(64) volatile uint64_t tail;   /* written by the consumer only */
  _Alignas(64) uint64_t dropped;         /* producer-side count of samples not stored (ring full) */
} rths_telem_ring;

void rths_telem_ring_init(rths_telem_ring *r);
/* producer: 1 stored, 0 ring full (sample dropped and counted; seq still advances) */
int rths_telem_push(rths_telem_ring *r, const rths_telem_sample *s);
/* consumer: 1 when a sample was copied out */
int rths_telem_pop(rths_telem_ring *r, rths_telem_sample *s);
uint64_t rths_telem_count(const rths_telem_ring *r);

#endif /* RTHS_TELEMETRY_H */
