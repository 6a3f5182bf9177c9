/* emu_shm.c -- rths-emu over shared memory: the fixed-rate exchange loop (the peer of
 * rths-target --io shm:NAME; see rths_emu_main.c for the phase and the counts). */
#define _GNU_SOURCE
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "emu_rt.h"
#include "rths/hal_shm.h"

#define CAL_TICKS 64           /* command changes observed to lock onto the target's grid */
#define GUARD_NS 15000         /* stop polling this long before the target's next deadline */
#define MAX_CATCHUP 64         /* periods stepped at once after an own overrun, beyond: skipped */

static uint64_t cmd_seq(const rths_shm_region *r) {
  return atomic_load_explicit(&((rths_shm_region *)r)->cmd_seq, memory_order_acquire);
}

int emu_run_shm(rths_lab *lab, const char *shm, double rate, double wait_s, stats *st) {
  char name[256];
  snprintf(name, sizeof name, "%s%s", shm[0] == '/' ? "" : "/", shm);
  rths_shm_region *reg = NULL;
  rths_hal_shm h;
  rths_status s = rths_shm_map(name, &reg);
  if (s == RTHS_OK) s = rths_shm_peer_attach(&h, reg);
  if (s != RTHS_OK) {
    fprintf(stderr, "rths-emu: --shm %s: %s\n", shm, rths_status_str(s));
    return 1;
  }
  st->io = "shm";
  const int64_t P = (int64_t)(1e9 / rate + 0.5); /* the target's formula: same grid period */
  const int n_act = rths_lab_n_act(lab);
  rths_shm_meas m;
  memset(&m, 0, sizeof m);
  rths_shm_peer_write_meas(&h, &m); /* at rest until the first step */

  /* 1. wait for the target, then lock onto its grid */
  const int64_t t_start = now_ns();
  uint64_t q0 = cmd_seq(reg);
  while (!g_quit && cmd_seq(reg) == q0) {
    if (wait_s > 0.0 && (double)(now_ns() - t_start) > wait_s * 1e9) {
      fprintf(stderr, "rths-emu: no target wrote to %s within %.0f s\n", name, wait_s);
      rths_shm_unmap(reg);
      return 1;
    }
    usleep(1000);
  }
  int64_t ref = 0, best = INT64_MAX;
  for (int k = 0; k < CAL_TICKS && !g_quit;) {
    const uint64_t q = cmd_seq(reg);
    if (q == q0 || (q & 1u)) continue;
    const int64_t t = now_ns();
    q0 = q;
    if (k == 0) ref = t;
    int64_t r = (t - ref) % P; /* arrival offset on the grid through ref */
    if (r > P / 2) r -= P;
    if (r < best) best = r;
    ++k;
  }
  const int64_t G = ref + best; /* earliest arrival: the grid plus the target's least latency */
  int64_t n = (now_ns() - G) / P + 1;
  uint64_t last_tick = 0;
  int have_last = 0;
  rths_shm_cmd c;
  memset(&c, 0, sizeof c);
  double cmd[RTHS_EMU_MAX_ACT], cur[RTHS_EMU_MAX_ACT];
  memset(cmd, 0, sizeof cmd);
  memset(cur, 0, sizeof cur);
  const int64_t t_loop = now_ns();
  const rths_emu_meas *em = rths_lab_readings(lab);

  /* 2. the exchange loop */
  while (!g_quit) {
    const int64_t grid = G + n * P;       /* the target's deadline of the tick we answer */
    const int64_t dl = grid + P / 2;
    sleep_until(dl);
    if (g_quit) break;
    const int64_t tw = now_ns();
    lat_add(&st->wake, tw - dl);
    /* own overrun: whole periods passed since this deadline: the lab keeps time */
    int64_t behind = (tw - dl) / P;
    if (behind > 0) {
      st->overruns++;
      const int64_t steps = behind < MAX_CATCHUP ? behind : MAX_CATCHUP;
      for (int64_t k = 0; k < steps; ++k) {
        if (rths_lab_step(lab, cmd, cur) != RTHS_OK) st->emu_errors++;
      }
      if (behind > steps) st->skipped_periods += (uint64_t)(behind - steps);
      n += behind;
    }
    if (g_fresh) { /* SIGHUP: a fresh specimen (the emulator keeps its state otherwise) */
      g_fresh = 0;
      if (rths_lab_renew(lab) == RTHS_OK) {
        fprintf(stderr, "rths-emu: SIGHUP: emulator re-created (fresh specimen)\n");
      } else {
        st->emu_errors++;
      }
    }
    const int64_t next_grid = G + (n + 1) * P;
    int got = 0, polled = 0, torn = 0;
    int64_t tr = 0;
    for (;;) {
      got = rths_shm_peer_read_cmd(&h, &c);
      tr = now_ns();
      if (!got) torn = 1;
      if (got && (!have_last || c.tick != last_tick)) break;
      if (tr >= next_grid - GUARD_NS) break;
      polled = 1; /* target late: poll until just before its next deadline */
    }
    st->polled += (uint64_t)polled;
    st->torn += (uint64_t)torn;
    const int fresh = got && (!have_last || c.tick != last_tick);
    if (fresh) {
      if (have_last && c.tick > last_tick + 1u) {
        st->skipped += c.tick - last_tick - 1u;
        if (c.enable) st->skipped_enabled += c.tick - last_tick - 1u;
        event(st, last_tick + 1u, 's');
      }
      last_tick = c.tick;
      have_last = 1;
      for (int k = 0; k < n_act; ++k) {
        cmd[k] = c.cmd_disp[k];
        cur[k] = c.cmd_current[k];
      }
      lat_add(&st->age, tr - (G + n * P));
    } else {
      st->missed++;
      if (c.enable) st->missed_enabled++;
      event(st, last_tick, 'm');
    }
    if (c.enable) st->enabled++;
    if (rths_lab_step(lab, cmd, cur) != RTHS_OK) st->emu_errors++; /* readings NaN, as in the SIL */
    m.tick++;
    for (int k = 0; k < n_act; ++k) {
      m.disp[k] = em->disp[k];
      m.force[k] = em->force[k];
      m.current[k] = em->current[k];
    }
    const uint32_t io = rths_lab_io(lab);
    m.interlock = (io & RTHS_LAB_INTERLOCK) ? 1u : 0u;
    if (io & RTHS_LAB_IO_ERROR) st->io_withheld++;
    else rths_shm_peer_write_meas(&h, &m);
    const int64_t tp = now_ns();
    if (fresh) {
      lat_add(&st->oneway, tp - tr);
      lat_add(&st->loop, tp - grid);
    }
    st->exchanges++;
    n++;
  }
  st->seconds = (double)(now_ns() - t_loop) / 1e9;
  rths_shm_unmap(reg);
  return 0;
}
