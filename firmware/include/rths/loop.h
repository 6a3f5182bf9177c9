/*
 * rths/loop.h -- the one real-time loop around the firmware tick.
 *
 * One period of every way the firmware runs is rths_loop_step():
 *
 *   [wait for the period's deadline] -> hal.read -> rths_exec_tick -> hal.write
 *   -> [tick time, wake-up latency, overruns] -> rths_exec_report_timing -> statistics
 *
 * Callers:
 *   rths-target   its RT thread, with the POSIX clock (rths/posix.h: clock_nanosleep on
 *                 absolute CLOCK_MONOTONIC deadlines) and any backend (loopback, shm,
 *                 udp, the in-process emulator);
 *   lockstep SIL  no clock: one period per call, as fast as it goes, deterministic; the
 *                 backend is the emulated laboratory (hil/include/rths_lab.h).
 * The hal-error, stale-read and timing paths are therefore this code in all of them.
 *
 * The loop makes no system call itself: time comes only through the optional clock
 * interface the caller supplies (nothing below firmware/target calls the OS).
 *
 * Backend contract (rths/hal.h): read() fills *in and returns RTHS_OK, or returns an
 * error and leaves *in unchanged; write() returns RTHS_OK or an error.  Neither blocks.
 *
 * Faults:
 *   read error   counted (hal_errors, read_errors); the previous reading is kept and the
 *                period is flagged stale (the firmware bridges stale periods up to the
 *                sensor timeout, then trips SENSOR_LOST: docs/faults.md);
 *   write error  counted (hal_errors, write_errors); the firmware's state is unchanged;
 *   stale        a period without a new sample (flagged by the backend or a failed read)
 *                is counted;
 *   overrun      (clock only) the period's work ended after the next deadline: the missed
 *                periods are skipped (no burst of catch-up ticks) and each one counted;
 *                rths_exec_report_timing passes the count to the safety filter
 *                (overrun budget).
 */
#ifndef RTHS_LOOP_H
#define RTHS_LOOP_H

#include <stdatomic.h>
#include <stdint.h>

#include "rths/exec.h"
#include "rths/hal.h"
#include "rths/status.h"

/* Time for the loop, supplied by the caller (rths_posix_clock() on the target). */
typedef struct rths_loop_clock {
  void *ctx;
  int64_t (*now_ns)(void *ctx);               /* monotonic time, ns */
  void (*sleep_until_ns)(void *ctx, int64_t t_ns); /* returns at or after t_ns */
} rths_loop_clock;

/* Loop statistics since rths_loop_init.  Timing fields stay 0 without a clock. */
typedef struct {
  uint64_t ticks;           /* periods run */
  uint64_t overruns;        /* periods missed: the work ended after the next deadline */
  uint64_t last_tick_ns;    /* execution time of rths_exec_tick, ns: last, worst, sum */
  uint64_t worst_tick_ns;
  double sum_tick_ns;
  uint64_t worst_wake_ns;   /* wake-up latency (wake time - deadline), ns: worst, sum */
  double sum_wake_ns;
  uint64_t hal_errors;      /* read or write returned an error (= read_errors + write_errors) */
  uint64_t stale;           /* periods without a new sample (backend flag or failed read) */
  uint64_t read_errors;
  uint64_t write_errors;
} rths_loop_stats;

typedef struct rths_loop {
  rths_exec *x;
  rths_hal hal;
  rths_loop_clock clk;
  uint32_t has_clock;
  int64_t period_ns;        /* round(1e9 / rate), ns (clock only) */
  int64_t next_ns;          /* deadline of the next period (clock only) */
  rths_hal_in in;           /* this period's reading (the previous one after a read error) */
  rths_hal_out out;         /* this period's commands */
  rths_loop_stats st;       /* RT thread's copy */
  _Atomic uint32_t pub_seq; /* seqlock of pub (odd while written) */
  rths_loop_stats pub;      /* published every period for other threads (clock only) */
} rths_loop;

/* Set up the loop for the firmware context x (initialised) and the backend hal (copied).
 * clk: NULL for lockstep (no waiting, no timing); else rate_hz [256, 20000] gives the
 * period and the first deadline is one period from now.  RTHS_E_NULL, RTHS_E_RANGE. */
RTHS_MUST_CHECK rths_status rths_loop_init(rths_loop *l, rths_exec *x, const rths_hal *hal,
                                          const rths_loop_clock *clk, double rate_hz);

/* Clock only: the next deadline is one period from now (the RT thread calls it right
 * before its first step, after its own set-up). */
void rths_loop_rebase(rths_loop *l);

/* One period (RT thread). */
void rths_loop_step(rths_loop *l);

/* A consistent copy of the statistics: any thread with a clock (published every
 * period); without a clock (lockstep) the caller's own thread. */
void rths_loop_stats_get(const rths_loop *l, rths_loop_stats *s);

#endif /* RTHS_LOOP_H */
