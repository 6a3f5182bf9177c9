/* target.h -- rths-target internals shared by its files (not a public API). */
#ifndef RTHS_TARGET_H
#define RTHS_TARGET_H

#include <stdatomic.h>
#include <stdint.h>
#include <lcm/lcm.h>

#include "rths/exec.h"
#include "rths/hal.h"

#define TGT_DEFAULT_URL "udpm://239.255.76.67:7667?ttl=0"
#define TGT_DEFAULT_RATE 4096.0
#define TGT_DEFAULT_PRIO 80
#define TGT_HEARTBEAT_NS 100000000LL  /* status at 10 Hz */
#define TGT_CMD_WAIT_NS 200000000LL   /* the tick answers a command within this, else busy */
#define TGT_HOST_TIMEOUT_S 2.0       /* host lost after this silence (default) */
#define TGT_HOST_HOLD 0
#define TGT_HOST_CONTINUE 1
#define TGT_BATCH_AGE_NS 50000000LL   /* a partial telemetry batch is sent after this */

/* RT-thread statistics, published by the RT thread every tick (seqlock) */
typedef struct {
  uint64_t ticks;
  uint64_t overruns;        /* periods missed: the tick ended after the next deadline */
  uint64_t last_tick_ns, worst_tick_ns;
  double sum_tick_ns;
  uint64_t worst_wake_ns;   /* wake-up latency: wake time - deadline */
  double sum_wake_ns;
  uint64_t hal_errors;      /* read/write returned an error */
  uint64_t stale;           /* reads with no new sample */
} tgt_rt_stats;

typedef struct {
  /* options */
  double rate_hz;
  const char *lcm_url;
  const char *io_spec;
  const char *key_path;     /* --key: authentication key file (NULL: unauthenticated) */
  int cpu;                  /* -1: no affinity */
  int rt_prio;
  double hold_timeout_s;
  /* ---- host lost (docs/faults.md) ---- */
  double host_timeout_s;    /* --host-timeout: s without a host message while ARMED/RUNNING */
  int host_policy;          /* --host-policy: TGT_HOST_HOLD | TGT_HOST_CONTINUE */
  /* ---- end host lost ---- */

  /* run time */
  rths_exec *x;
  rths_hal hal;
  lcm_t *lcm;
  _Atomic int rt_stop;
  _Atomic int rt_running;
  _Atomic int rt_fifo;      /* SCHED_FIFO obtained */
  int rt_mlock;             /* mlockall succeeded */
  int64_t t0_ns;            /* CLOCK_MONOTONIC at start */

  _Atomic uint32_t stat_seq;
  tgt_rt_stats stat;
} tgt;

int64_t tgt_now_ns(void);
uint64_t tgt_heap_calls(void);   /* heap_count.c */
void tgt_rt_stats_get(tgt *t, tgt_rt_stats *s);

/* I/O backends (target_io.c): parse --io and open; 0 ok, else prints why */
int tgt_io_open(tgt *t, const char *spec);
void tgt_io_close(tgt *t);

/* communication (target_comm.c) */
/* authentication: load --key (or warn that there is none); 0 ok, else prints why */
int tgt_auth_setup(tgt *t);
int tgt_comm_init(tgt *t);
void tgt_comm_step(tgt *t, int timeout_ms);  /* handle LCM, telemetry, heartbeat */
void tgt_comm_flush(tgt *t);                 /* publish what the ring holds */
void tgt_comm_fini(tgt *t);
/* last command telemetry values seen (for the shutdown ramp check) */
void tgt_comm_last_cmd(const tgt *t, double *a0, double *a1, uint64_t *seq);

/* ---- channels with names on the bus (target_chan.c) ---- */
void tgt_chan_init(tgt *t);                  /* the list of the active configuration */
int tgt_chan_changed(const tgt *t);          /* the active configuration is not the list's */
void tgt_chan_switch(tgt *t);                /* rebuild the list and publish the table */
void tgt_chan_publish(tgt *t);               /* the channel_table message (RTHS_CHANNELS) */
void tgt_chan_periodic(tgt *t, int64_t now); /* the table again every second */
uint32_t tgt_chan_pick(const double *full, double *row); /* row <- the list's channels; n */
uint32_t tgt_chan_count(void);
uint32_t tgt_chan_id(void);                  /* telemetry.table_id */
uint64_t tgt_chan_errors(void);              /* publish failures of the table */
/* ---- end channels ---- */

#endif /* RTHS_TARGET_H */
