/* sil.c -- lockstep SIL runner: the firmware's real-time loop (rths/loop.h) without a
 * clock, with the emulated laboratory (rths_lab.h) as its I/O backend: exactly the loop
 * rths-target runs, one period per call.
 * Deterministic: no clocks, no threads; the emulator's PRNG is seeded from the blob. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "rths/exec.h"
#include "rths/loop.h"
#include "rths/telem_select.h"
#include "rths_lab.h"
#include "rths_sil.h"

struct rths_sil {
  rths_exec exec;          /* the firmware context, exactly as on the target */
  void *raw;               /* the allocation (calloc) this struct is aligned in */
  rths_loop loop;          /* the real-time loop, exactly as on the target (no clock) */
  rths_lab *lab;
  const rths_emu_meas *meas; /* the lab's latest readings (truth channels) */
  int n_act;
  double rate;
};

uint32_t rths_sil_channels(void) { return RTHS_TELEM_CHANNELS; }
/* the channels the configuration uses, as the target sends them (rths/telem_select.h) */
uint32_t rths_sil_channel_subset(const rths_sil *s, uint16_t *idx, uint32_t cap) {
  return rths_exec_telem_select(&s->exec, idx, cap);
}
double rths_sil_rate(const rths_sil *s) { return s->rate; }

void rths_sil_io(const rths_sil *s, rths_sil_io_counts *c) {
  rths_loop_stats st;
  rths_loop_stats_get(&s->loop, &st);
  c->ticks = st.ticks;
  c->hal_errors = st.hal_errors;
  c->read_errors = st.read_errors;
  c->write_errors = st.write_errors;
  c->stale = st.stale;
}

static int run_cmd(rths_sil *s, rths_cmd c, rths_status *code);

rths_sil *rths_sil_create(const uint8_t *blob, uint32_t len, const char **err, int *code) {
  static const char *k_nomem = "out of memory";
  /* The firmware context is 64-byte aligned (telemetry ring): aligned inside a calloc
   * block.  calloc hands out fresh zero pages for a block this size (mmap) without
   * writing them, and rths_exec_init_zeroed does not write them either: a run touches
   * only the memory its configuration uses, not the context's capacity. */
  void *raw = calloc(1, sizeof(rths_sil) + 64u);
  if (!raw) {
    if (err) *err = k_nomem;
    return NULL;
  }
  rths_sil *s = (rths_sil *)(((uintptr_t)raw + 63u) & ~(uintptr_t)63u);
  s->raw = raw;
  rths_status st = rths_exec_init_zeroed(&s->exec);
  if (st == RTHS_OK) st = rths_exec_stage_blob(&s->exec, blob, len);
  const char *what = NULL;
  if (st == RTHS_OK) st = rths_lab_create(&s->lab, blob, len, &what);
  rths_hal hal;
  if (st == RTHS_OK) {
    rths_lab_hal(s->lab, &hal);
    st = rths_loop_init(&s->loop, &s->exec, &hal, NULL, 0.0);
  }
  if (st != RTHS_OK) {
    if (err) *err = what ? what : rths_status_str(st);
    if (code) *code = (int)st;
    rths_sil_destroy(s);
    return NULL;
  }
  s->rate = rths_lab_rate(s->lab);
  s->meas = rths_lab_meas(s->lab);
  s->n_act = rths_lab_n_act(s->lab);
  rths_status r = RTHS_OK;
  if (!run_cmd(s, RTHS_CMD_LOAD, &r) || r != RTHS_OK) {
    if (err) *err = rths_status_str(r);
    if (code) *code = (int)r;
    rths_sil_destroy(s);
    return NULL;
  }
  if (code) *code = 0;
  return s;
}

void rths_sil_destroy(rths_sil *s) {
  if (!s) return;
  rths_lab_destroy(s->lab);
  free(s->raw);
}

/* Post a command and run one period: the tick answers it. */
static int run_cmd(rths_sil *s, rths_cmd c, rths_status *code) {
  const uint32_t seq = rths_exec_post(&s->exec, c);
  if (!seq) return 0;
  rths_loop_step(&s->loop);
  return rths_exec_result(&s->exec, seq, code);
}

static size_t drain(rths_sil *s, double *chan, double *truth, size_t n, size_t max) {
  rths_telem_sample ts;
  const rths_emu_meas *m = s->meas;
  const int n_act = s->n_act;
  while (n < max && rths_telem_pop(rths_exec_telem(&s->exec), &ts)) {
    memcpy(chan + n * RTHS_TELEM_CHANNELS, ts.ch, sizeof ts.ch);
    if (truth) {
      double *t = truth + n * RTHS_SIL_TRUTH;
      for (int k = 0; k < 2; ++k) {
        const int a = k < n_act ? k : 0;
        t[3 * k + 0] = k < n_act ? m->true_disp[a] : 0.0;
        t[3 * k + 1] = k < n_act ? m->true_force[a] : 0.0;
        t[3 * k + 2] = k < n_act ? m->true_vel[a] : 0.0;
      }
    }
    n++;
  }
  return n;
}

long rths_sil_run(rths_sil *s, double *chan, double *truth, size_t max_samples,
                  uint32_t tail_ticks, int *final_state, const char **err) {
  rths_status r = RTHS_OK;
  size_t n = 0;
  /* telemetry of the LOAD tick is not part of the run */
  rths_telem_sample ts;
  while (rths_telem_pop(rths_exec_telem(&s->exec), &ts)) {
  }
  if (!run_cmd(s, RTHS_CMD_ARM, &r) || r != RTHS_OK) {
    if (err) *err = rths_status_str(r);
    return -1;
  }
  n = drain(s, chan, truth, n, max_samples);
  /* START is accepted once the arm ramp has finished */
  for (;;) {
    if (n >= max_samples) break;
    if (!run_cmd(s, RTHS_CMD_START, &r)) {
      if (err) *err = "command mailbox stuck";
      return -1;
    }
    n = drain(s, chan, truth, n, max_samples);
    if (r == RTHS_OK) break;
    if (r != RTHS_E_EXEC_STATE) {
      if (err) *err = rths_status_str(r);
      return -1;
    }
  }
  rths_exec_status st;
  uint32_t tail = 0;
  while (n < max_samples) {
    rths_loop_step(&s->loop);
    n = drain(s, chan, truth, n, max_samples);
    rths_exec_get_status(&s->exec, &st);
    if (st.state != RTHS_RUN_RUNNING && ++tail > tail_ticks) break;
  }
  rths_exec_get_status(&s->exec, &st);
  if (final_state) *final_state = (int)st.state;
  return (long)n;
}
