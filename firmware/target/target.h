/* target.h -- rths-target internals shared by its files (not a public API). */
#ifndef RTHS_TARGET_H
#define RTHS_TARGET_H

#include <stdatomic.h>
#include <stdint.h>
#include <lcm/lcm.h>

#include "rths/exec.h"
#include "rths/hal.h"
#include "rths/loop.h"

#define TGT_DEFAULT_URL "udpm://239.255.76.67:7667?ttl=0"
#define TGT_DEFAULT_RATE 4096.0
#define TGT_DEFAULT_PRIO 80
#define TGT_HEARTBEAT_NS 100000000LL  /* status at 10 Hz */
#define TGT_CMD_WAIT_NS 200000000LL   /* the tick answers a command within this, else busy */
#define TGT_HOST_TIMEOUT_S 2.0       /* host lost after this silence (default) */
#define TGT_HOST_HOLD 0
#define TGT_HOST_CONTINUE 1
#define TGT_BATCH_AGE_NS 50000000LL   /* a partial telemetry batch is sent after this */

/* RT-thread statistics: the loop's (rths/loop.h), published every tick (seqlock) */
typedef rths_loop_stats tgt_rt_stats;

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
  rths_hal hal;             /* the I/O backend (--io) */
  rths_loop loop;           /* the real-time loop around the tick (RT thread) */
  lcm_t *lcm;
  _Atomic int rt_stop;
  _Atomic int rt_running;
  _Atomic int rt_fifo;      /* SCHED_FIFO obtained */
  int rt_mlock;             /* mlockall succeeded */
  int64_t t0_ns;            /* CLOCK_MONOTONIC at start */
} tgt;

int64_t tgt_now_ns(void);
uint64_t tgt_heap_calls(void);   /* heap_count.c */
void tgt_rt_stats_get(tgt *t, tgt_rt_stats *s);

/* I/O backends (target_io.c): parse --io and open; 0 ok, else prints why */
int tgt_io_open(tgt *t, const char *spec);
void tgt_io_close(tgt *t);
/* at exit: the backend's own counters on stderr (if it has any) */
void tgt_io_report(tgt *t);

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
