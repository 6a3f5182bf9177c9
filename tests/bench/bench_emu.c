/* bench_emu.c -- cost of one rths_emu_step() tick per emulator model at 4096 Hz
 * (10 mm, 2 Hz sine command; MR command toggling 0/1 V every 0.5 s), CVODE and the own
 * Radau integrator (fast paths, docs/hil.md "Integration") side by side, with the own
 * integrator's work per tick.  The seed 003 case is the SIL's MR damper (1 ms + 100 Hz
 * 2nd-order lag, bang-bang 0 / 2.25 V, 16 um command jitter).
 * Prints a markdown table.  Runs in a few seconds.
 *   bench_emu                 the table
 *   bench_emu --one I TICKS   run case I for TICKS ticks, no output (for callgrind:
 *                             tests/scripts/bench.sh counts the instructions per tick) */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "rths/units.h"
#include "rths_emu/emu.h"

#define FS 4096.0
#define N_TICKS 8192 /* 2 s of emulated time per model */

typedef struct {
  const char *name;
  rths_emu_act_kind act;
  rths_emu_spec_kind spec;
  double m_act;
  int order;
  int force_cvode;
  int seed003; /* the SIL's seed 003 damper and command pattern */
} bench_case;

static const bench_case CASES[] = {
    {"delay-lag (1st order) + MSD", RTHS_EMU_ACT_DELAY_LAG, RTHS_EMU_SPEC_MSD, 0, 1, 0, 0},
    {"delay-lag (1st order) + CUREE + toggle", RTHS_EMU_ACT_DELAY_LAG, RTHS_EMU_SPEC_CUREE, 0, 1, 0, 0},
    {"delay-lag (1st order) + Maxwell (own Radau)", RTHS_EMU_ACT_DELAY_LAG, RTHS_EMU_SPEC_MAXWELL, 0, 1, 0, 0},
    {"delay-lag (1st order) + Maxwell (CVODE)", RTHS_EMU_ACT_DELAY_LAG, RTHS_EMU_SPEC_MAXWELL, 0, 1, 1, 0},
    {"delay-lag (2nd order) + Maxwell (own Radau)", RTHS_EMU_ACT_DELAY_LAG, RTHS_EMU_SPEC_MAXWELL, 0, 2, 0, 0},
    {"delay-lag (2nd order) + Maxwell (CVODE)", RTHS_EMU_ACT_DELAY_LAG, RTHS_EMU_SPEC_MAXWELL, 0, 2, 1, 0},
    {"delay-lag (1st order) + MR (own Radau)", RTHS_EMU_ACT_DELAY_LAG, RTHS_EMU_SPEC_MR, 0, 1, 0, 0},
    {"delay-lag (1st order) + MR (CVODE)", RTHS_EMU_ACT_DELAY_LAG, RTHS_EMU_SPEC_MR, 0, 1, 1, 0},
    {"seed 003 MR damper (own Radau)", RTHS_EMU_ACT_DELAY_LAG, RTHS_EMU_SPEC_MR, 0, 2, 0, 1},
    {"seed 003 MR damper (CVODE)", RTHS_EMU_ACT_DELAY_LAG, RTHS_EMU_SPEC_MR, 0, 2, 1, 1},
    {"benchmark 8.1 + MSD (exact ZOH)", RTHS_EMU_ACT_BENCHMARK, RTHS_EMU_SPEC_MSD, 0, 1, 0, 0},
    {"servo 8.2 + MSD (exact ZOH)", RTHS_EMU_ACT_SERVO, RTHS_EMU_SPEC_MSD, 0, 1, 0, 0},
    {"benchmark 8.1 + Maxwell (CVODE)", RTHS_EMU_ACT_BENCHMARK, RTHS_EMU_SPEC_MAXWELL, 30, 1, 0, 0},
    {"benchmark 8.1 + MR (CVODE)", RTHS_EMU_ACT_BENCHMARK, RTHS_EMU_SPEC_MR, 30, 1, 0, 0},
    {"benchmark 8.1 + CUREE (CVODE)", RTHS_EMU_ACT_BENCHMARK, RTHS_EMU_SPEC_CUREE, 30, 1, 0, 0},
};
#define N_CASES ((int)(sizeof CASES / sizeof CASES[0]))

static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

static int cmp(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static int make(const bench_case *bc, rths_emu **e) {
  rths_emu_config c;
  rths_emu_config_default(&c);
  c.force_cvode = bc->force_cvode;
  c.act[0].kind = bc->act;
  c.act[0].spec.kind = bc->spec;
  c.act[0].m_act = bc->m_act;
  c.act[0].delay_lag.order = bc->order;
  if (bc->seed003) {
    c.act[0].delay_lag.tau = 0.001;
    c.act[0].delay_lag.wn = 628.3185;
    c.act[0].delay_lag.zeta = 0.7;
    c.act[0].spec.mr.x0 = 0.0;
  }
  if (bc->act == RTHS_EMU_ACT_SERVO)
    c.act[0].spec.msd = (rths_emu_msd_param){.m = 20.0, .c = 2000.0, .k = 1e6};
  if (bc->spec == RTHS_EMU_SPEC_CUREE) c.act[0].spec.toggle_C0 = 45.55e3;
  return rths_emu_create(e, &c) == RTHS_OK;
}

/* command and current of tick k */
static void input(const bench_case *bc, int k, uint32_t *lcg, double *cmd, double *cur) {
  const double t = k / FS;
  if (!bc->seed003) {
    *cmd = 0.01 * sin(2.0 * RTHS_PI * 2.0 * t);
    *cur = (k / 2048) % 2 ? 1.0 : 0.0;
    return;
  }
  /* sum of sines 0.4 .. 6 Hz (peak ~25 mm) + 16 um rms jitter; bang-bang current on while
   * the command and its rate have the same sign (tests/hil/test_emu_speed_equiv.c) */
  static const double f[] = {0.4, 0.9, 1.7, 2.9, 4.3, 6.0};
  static const double amp[] = {8e-3, 7e-3, 5e-3, 3e-3, 1.5e-3, 1e-3};
  static const double ph[] = {0.0, 1.1, 2.3, 0.7, 4.0, 5.5};
  double x = 0.0;
  for (int i = 0; i < 6; i++) x += amp[i] * sin(2.0 * RTHS_PI * f[i] * t + ph[i]);
  *lcg = *lcg * 1664525u + 1013904223u;
  *cmd = x + 16e-6 * 3.4641016 * ((double)(*lcg >> 8) / 16777216.0 - 0.5);
  const double y = sin(2.0 * RTHS_PI * 1.3 * t) + 0.4 * sin(2.0 * RTHS_PI * 3.1 * t);
  const double v = 1.3 * cos(2.0 * RTHS_PI * 1.3 * t) + 0.4 * 3.1 * cos(2.0 * RTHS_PI * 3.1 * t);
  *cur = y * v > 0.0 ? 2.25 : 0.0;
}

int main(int argc, char **argv) {
  if (argc == 4 && strcmp(argv[1], "--one") == 0) { /* for callgrind */
    const int i = atoi(argv[2]), n = atoi(argv[3]);
    if (i < 0 || i >= N_CASES || n <= 0) return 2;
    rths_emu *e;
    if (!make(&CASES[i], &e)) return 1;
    rths_emu_meas m;
    uint32_t lcg = 12345u;
    for (int k = 0; k < n; k++) {
      double cmd, cur;
      input(&CASES[i], k, &lcg, &cmd, &cur);
      if (rths_emu_step(e, &cmd, &cur, &m) != RTHS_OK) return 1;
    }
    rths_emu_destroy(e);
    return 0;
  }
  if (argc == 2 && strcmp(argv[1], "--list") == 0) {
    for (int i = 0; i < N_CASES; i++) printf("%d\t%s\n", i, CASES[i].name);
    return 0;
  }
  static double dt_ns[N_TICKS];
  printf("## Emulator tick (bench_emu)\n\n");
  printf("| model | mean ns/tick | p50 ns | p99 ns | max ns | CVODE steps/tick | own Radau per tick: "
         "steps / Newton / f evals / Jacobians |\n");
  printf("|---|---|---|---|---|---|---|\n");
  for (int i = 0; i < N_CASES; i++) {
    const bench_case *bc = &CASES[i];
    rths_emu *e;
    if (!make(bc, &e)) {
      printf("| %s | create failed | | | | | |\n", bc->name);
      continue;
    }
    rths_emu_meas m;
    double sum = 0.0;
    int ok = 1;
    uint32_t lcg = 12345u;
    for (int k = 0; k < N_TICKS; k++) {
      double cmd, cur;
      input(bc, k, &lcg, &cmd, &cur);
      double t0 = now_ns();
      rths_status s = rths_emu_step(e, &cmd, &cur, &m);
      dt_ns[k] = now_ns() - t0;
      sum += dt_ns[k];
      if (s != RTHS_OK) ok = 0;
    }
    rths_emu_solver_stats w;
    char work[128] = "-", cv[32];
    snprintf(cv, sizeof cv, "%.2f", (double)rths_emu_cvode_steps(e, 0) / N_TICKS);
    if (rths_emu_get_solver_stats(e, 0, &w) == RTHS_OK && w.ticks > 0) {
      snprintf(cv, sizeof cv, "-"); /* the own integrator counts a tick as one step there */
      snprintf(work, sizeof work, "%.2f / %.2f / %.1f / %.3f", (double)w.steps / w.ticks,
               (double)w.newton / w.ticks, (double)w.fevals / w.ticks, (double)w.jacobians / w.ticks);
    }
    rths_emu_destroy(e);
    qsort(dt_ns, N_TICKS, sizeof(double), cmp);
    printf("| %s%s | %.0f | %.0f | %.0f | %.0f | %s | %s |\n", bc->name, ok ? "" : " (STEP FAILED)",
           sum / N_TICKS, dt_ns[N_TICKS / 2], dt_ns[N_TICKS * 99 / 100], dt_ns[N_TICKS - 1], cv,
           work);
  }
  printf("\n%d ticks per model at %.0f Hz (dt = %.1f us); CVODE: BDF + dense + analytic Jacobian, "
         "rtol 1e-6; own Radau: RADAU5 form (embedded error estimate, Jacobian kept across "
         "ticks, MR branch events).\n", N_TICKS, FS, 1e6 / FS);
  return 0;
}
