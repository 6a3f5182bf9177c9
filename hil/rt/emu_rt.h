/* emu_rt.h -- rths-emu internals shared by its files (hil/rt only; not a public API). */
#ifndef RTHS_EMU_RT_H
#define RTHS_EMU_RT_H

#include <signal.h>
#include <stdint.h>

#include "rths_lab.h"

#define MAX_EVENTS 4096        /* exchange events logged with their command tick */

extern volatile sig_atomic_t g_quit, g_fresh;

int64_t now_ns(void);
void sleep_until(int64_t t);

/* latency accumulator, ns */
typedef struct {
  double sum;
  int64_t max;
  uint64_t n;
} lat;

void lat_add(lat *l, int64_t v);
double lat_mean_us(const lat *l);

typedef struct {
  const char *io;    /* "shm" | "udp" */
  uint64_t exchanges, missed, skipped, missed_enabled, skipped_enabled, enabled;
  uint64_t overruns, skipped_periods, emu_errors;
  uint64_t io_withheld; /* shm: measurements not published: injected I/O fault (io_error) */
  uint64_t torn;     /* shm: exchanges that found the command block being written (4 tries) */
  uint64_t polled;   /* shm: exchanges that polled for a late target */
  /* udp */
  uint64_t replies;        /* measurement datagrams sent */
  uint64_t dropped;        /* replies withheld by --drop-every (injected reply loss) */
  uint64_t corrupted;      /* replies sent malformed: injected I/O fault (io_error) */
  uint64_t bad;            /* malformed command datagrams received */
  uint64_t old;            /* commands with a seq not above the last one (duplicate, reordered) */
  uint64_t watchdog_trips; /* silences longer than the command's watchdog while enabled */
  uint64_t interlock;      /* replies with the interlock flag (injected E-stop) */
  lat wake;      /* shm: own wake-up latency: wake - deadline */
  lat age;       /* shm: command age when consumed: read time - the target's deadline of that tick;
                    udp: command seen - command sent (CLOCK_REALTIME of both ends) */
  lat oneway;    /* command seen -> measurement published (emulator turnaround) */
  lat loop;      /* shm: target deadline of tick n -> measurement answering cmd n published */
  int fifo, mlock;
  double seconds;
  /* events: shm: the target tick of the last command stepped before a miss ('m'), or of
   * the first command never stepped ('s'); rths-target's command tick c is written by its
   * tick c-1, whose telemetry sample has sequence number c-1 (one sample per tick).
   * udp: the command seq of a dropped ('d') or corrupted ('c') reply, of the first
   * command never received ('s'), of the last command before a watchdog trip ('w');
   * command seq c is written by the target's tick c-1 (telemetry seq c-1) as well. */
  uint32_t n_events;
  uint64_t ev_tick[MAX_EVENTS];
  char ev_kind[MAX_EVENTS];
} stats;

void event(stats *s, uint64_t tick, char kind);

/* The exchange loops: until SIGTERM/SIGINT; 0 ok, 1 runtime failure (printed). */
int emu_run_shm(rths_lab *lab, const char *shm, double rate, double wait_s, stats *st);
int emu_run_udp(rths_lab *lab, const char *spec, double wait_s, uint32_t drop_every, stats *st);

#endif /* RTHS_EMU_RT_H */
