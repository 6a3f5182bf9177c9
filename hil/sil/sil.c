/* sil.c -- lockstep SIL runner: rths_exec_tick + rths_emu_step in one loop.
 * Deterministic: no clocks, no threads; the emulator's PRNG is seeded from the blob. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "rths/config_blob.h"
#include "rths/exec.h"
#include "rths_emu/emu.h"
#include "rths_sil.h"
#include "sil_internal.h"

struct rths_sil {
  rths_exec exec;          /* the firmware context, exactly as on the target */
  void *raw;               /* the allocation (calloc) this struct is aligned in */
  rths_emu *emu;
  rths_emu_config ecfg;
  rths_emu_meas meas;
  double rate;
};

uint32_t rths_sil_channels(void) { return RTHS_TELEM_CHANNELS; }
double rths_sil_rate(const rths_sil *s) { return s->rate; }

static int run_cmd(rths_sil *s, rths_cmd c, rths_status *code);
static void one_tick(rths_sil *s, rths_hal_out *out);

rths_sil *rths_sil_create(const uint8_t *blob, uint32_t len, const char **err, int *code) {
  static const char *k_nomem = "out of memory";
  /* The firmware context is 64-byte aligned (telemetry ring): aligned inside a calloc
   * block.  calloc hands out fresh zero pages for a block this size (mmap) without
   * writing them, and rths_exec_init_zeroed does not write them either: a run touches
   * only the memory its configuration uses, not the context's capacity (12 MiB). */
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
  if (st == RTHS_OK) st = rths_sil_emu_config(blob, len, &s->ecfg, &what);
  if (st == RTHS_OK) st = rths_emu_create(&s->emu, &s->ecfg);
  if (st != RTHS_OK) {
    if (err) *err = what ? what : rths_status_str(st);
    if (code) *code = (int)st;
    if (s->emu) rths_emu_destroy(s->emu);
    free(s->raw);
    return NULL;
  }
  s->rate = 1.0 / s->ecfg.dt;
  memset(&s->meas, 0, sizeof s->meas);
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
  if (s->emu) rths_emu_destroy(s->emu);
  free(s->raw);
}

/* One lockstep period: last readings -> tick -> one emulator step. */
static void one_tick(rths_sil *s, rths_hal_out *out) {
  rths_hal_in in;
  memset(&in, 0, sizeof in);
  in.tick = s->meas.tick;
  for (int k = 0; k < s->ecfg.n_act; ++k) {
    in.disp[k] = s->meas.disp[k];
    in.force[k] = s->meas.force[k];
    in.current[k] = s->meas.current[k];
  }
  in.stale = s->meas.dropped ? 1u : 0u;
  rths_exec_tick(&s->exec, &in, out);
  double cur[RTHS_MAX_ACT];
  for (int k = 0; k < s->ecfg.n_act; ++k) cur[k] = out->cmd_current[k];
  if (rths_emu_step(s->emu, out->cmd_disp, cur, &s->meas) != RTHS_OK) {
    /* a failed physics step is a lab failure: present NaN readings so the firmware's
     * input guards trip exactly as they would on a broken sensor */
    for (int k = 0; k < s->ecfg.n_act; ++k) s->meas.disp[k] = s->meas.force[k] = NAN;
  }
}

/* Post a command and tick until it is answered (one tick). */
static int run_cmd(rths_sil *s, rths_cmd c, rths_status *code) {
  const uint32_t seq = rths_exec_post(&s->exec, c);
  if (!seq) return 0;
  rths_hal_out out;
  one_tick(s, &out);
  return rths_exec_result(&s->exec, seq, code);
}

static size_t drain(rths_sil *s, double *chan, double *truth, size_t n, size_t max) {
  rths_telem_sample ts;
  while (n < max && rths_telem_pop(rths_exec_telem(&s->exec), &ts)) {
    memcpy(chan + n * RTHS_TELEM_CHANNELS, ts.ch, sizeof ts.ch);
    if (truth) {
      double *t = truth + n * RTHS_SIL_TRUTH;
      for (int k = 0; k < 2; ++k) {
        const int a = k < s->ecfg.n_act ? k : 0;
        t[3 * k + 0] = k < s->ecfg.n_act ? s->meas.true_disp[a] : 0.0;
        t[3 * k + 1] = k < s->ecfg.n_act ? s->meas.true_force[a] : 0.0;
        t[3 * k + 2] = k < s->ecfg.n_act ? s->meas.true_vel[a] : 0.0;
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
  rths_hal_out out;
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
    one_tick(s, &out);
    n = drain(s, chan, truth, n, max_samples);
    rths_exec_get_status(&s->exec, &st);
    if (st.state != RTHS_RUN_RUNNING && ++tail > tail_ticks) break;
  }
  rths_exec_get_status(&s->exec, &st);
  if (final_state) *final_state = (int)st.state;
  return (long)n;
}
