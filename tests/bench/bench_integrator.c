/* bench_integrator.c -- time per integration step vs DOF for every integrator kind,
 * FUSED kernel (default) against the BASELINE kernel (round 1) in the same run, and
 * against the memory-bandwidth roofline measured in the same run.
 *
 * Step = predict + correct + commit (the caller's restoring-force evaluation is NOT
 * included: R = 0, i.e. a softening-to-zero model, which every kind integrates stably;
 * the loads are precomputed, outside the timed loop).  Matrices read per step:
 * rths_int_step_bytes() (FUSED: only the panels' column envelopes).
 * Bandwidth kernels use the machine's vector width (the ISA the benchmarks are compiled
 * for, -march=native; printed): STREAM triad a = b + s c (24 bytes per element) and a
 * read-only sum (8 register accumulators), over L1-, L2-, L3- and memory-resident
 * buffers (sizes in main()).  A configuration is compared with the
 * read-only roofline of the level its per-step matrix bytes fit in (<= 0.5 L1, <= 0.9 L2,
 * <= 0.5 L3, sysconf); a fraction above 100 % is marked and explained.
 * Output: markdown on stdout.  Runs in ~20-40 s. */
#define _GNU_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "rths/integrator.h"

#if defined(__AVX512F__)
#define BW_BYTES 64
#define ISA "AVX-512F"
#elif defined(__AVX2__)
#define BW_BYTES 32
#define ISA "AVX2"
#elif defined(__AVX__)
#define BW_BYTES 32
#define ISA "AVX"
#elif defined(__SSE2__)
#define BW_BYTES 16
#define ISA "SSE2"
#elif defined(__ARM_NEON)
#define BW_BYTES 16
#define ISA "NEON"
#else
#define BW_BYTES 16
#define ISA "generic (no SIMD macro)"
#endif
#if defined(__FMA__)
#define ISA_FMA " + FMA"
#else
#define ISA_FMA ""
#endif
#define BW_D (BW_BYTES / 8) /* doubles per vector */
typedef double vbw __attribute__((vector_size(BW_BYTES)));

static rths_integrator g_f, g_b; /* FUSED, BASELINE */
static double M[RTHS_MAX_DOF * RTHS_MAX_DOF], K[RTHS_MAX_DOF * RTHS_MAX_DOF],
    C[RTHS_MAX_DOF * RTHS_MAX_DOF];
#define NLOADS 64
static double g_loads[NLOADS][RTHS_MAX_DOF];

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_d(const void *a, const void *b) {
  const double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static inline vbw vload(const double *p) {
  vbw r;
  memcpy(&r, p, sizeof r);
  return r;
}
static inline void vstore(double *p, vbw x) { memcpy(p, &x, sizeof x); }

/* passes over a buffer of `bytes` per timed run: >= ~1 MiB per run, so that the clock
 * overhead (tens of ns) stays below 1 % also for the L1-resident buffers */
static int passes_for(size_t bytes) {
  const size_t p = ((size_t)1 << 20) / (bytes ? bytes : 1);
  return p < 1 ? 1 : (int)p;
}

/* best-of triad bandwidth (vectors of the machine's width), bytes/s */
static double triad(size_t n, int reps) {
  n &= ~(size_t)(BW_D - 1);
  double *a = aligned_alloc(64, n * sizeof(double) * 3);
  if (!a) return 0.0;
  double *b = a + n, *c = b + n;
  for (size_t i = 0; i < n; ++i) {
    a[i] = 0.0;
    b[i] = 1.0;
    c[i] = 2.0;
  }
  const int np = passes_for(24 * n);
  double best = 1e30;
  for (int r = 0; r < reps; ++r) {
    const double t0 = now();
    for (int q = 0; q < np; ++q) {
      for (size_t i = 0; i < n; i += BW_D) vstore(a + i, vload(b + i) + 3.0 * vload(c + i));
      __asm__ volatile("" ::"r"(a) : "memory");
    }
    const double t = (now() - t0) / np;
    if (t < best) best = t;
  }
  const double bw = 24.0 * (double)n / best;
  free(a);
  return bw;
}

/* best-of read-only bandwidth (vectorized sum, 8 register accumulators of the machine's
 * vector width), bytes/s: the matvecs of a step only read their matrices, so this is the
 * roofline */
static double readbw(size_t n, int reps) {
  n &= ~(size_t)(8 * BW_D - 1);
  double *a = aligned_alloc(64, n * sizeof(double));
  if (!a) return 0.0;
  for (size_t i = 0; i < n; ++i) a[i] = 1.0 / (double)(i + 1);
  const int np = passes_for(8 * n);
  double best = 1e30, sink = 0.0;
  for (int r = 0; r < reps; ++r) {
    const double t0 = now();
    vbw s0 = {0}, s1 = {0}, s2 = {0}, s3 = {0}, s4 = {0}, s5 = {0}, s6 = {0}, s7 = {0};
    for (int q = 0; q < np; ++q) {
      for (size_t i = 0; i < n; i += 8 * BW_D) {
        const double *x = a + i;
        s0 += vload(x);
        s1 += vload(x + BW_D);
        s2 += vload(x + 2 * BW_D);
        s3 += vload(x + 3 * BW_D);
        s4 += vload(x + 4 * BW_D);
        s5 += vload(x + 5 * BW_D);
        s6 += vload(x + 6 * BW_D);
        s7 += vload(x + 7 * BW_D);
      }
      __asm__ volatile("" ::"r"(a) : "memory");
    }
    const double t = (now() - t0) / np;
    const vbw s = ((s0 + s1) + (s2 + s3)) + ((s4 + s5) + (s6 + s7));
    for (int l = 0; l < BW_D; ++l) sink += s[l];
    if (t < best) best = t;
  }
  free(a);
  if (sink == 42.0) printf(" ");
  return 8.0 * (double)n / best;
}

static void shear(uint32_t n) {
  memset(M, 0, sizeof(double) * n * n);
  memset(K, 0, sizeof(double) * n * n);
  for (uint32_t i = 0; i < n; ++i) {
    M[i + i * n] = 1000.0;
    K[i + i * n] = (i + 1 < n) ? 2e6 : 1e6;
    if (i + 1 < n) K[i + (i + 1) * n] = K[(i + 1) + i * n] = -1e6;
  }
  for (uint32_t q = 0; q < n * n; ++q) C[q] = 0.3 * M[q] + 1e-3 * K[q];
}

static const char *kind_name(rths_int_kind k) {
  switch (k) {
    case RTHS_INT_CR: return "CR";
    case RTHS_INT_KR_ALPHA: return "KR-alpha";
    case RTHS_INT_MKR_ALPHA: return "MKR-alpha";
    case RTHS_INT_NEWMARK_MOD: return "Newmark-mod";
    default: return "Newmark-explicit";
  }
}

/* seconds per step over `steps` steps (after 50 warm-up steps); < 0 on failure */
static double time_steps(rths_integrator *it, uint32_t n, long steps) {
  static double u[RTHS_MAX_DOF], R[RTHS_MAX_DOF];
  double t0 = 0.0;
  if (rths_int_start(it, NULL, NULL, NULL, NULL) != RTHS_OK) return -1.0;
  for (long w = 0; w < 50 + steps; ++w) {
    if (w == 50) t0 = now();
    const double *F = g_loads[w % NLOADS];
    if (rths_int_predict_load(it, F, u) != RTHS_OK || rths_int_correct(it, R, F) != RTHS_OK ||
        rths_int_commit(it) != RTHS_OK)
      return -1.0;
  }
  (void)n;
  return (now() - t0) / (double)steps;
}

int main(void) {
  /* machine and date */
  char model[256] = "unknown";
  FILE *p = popen("lscpu | sed -n 's/^Model name: *//p'", "r");
  if (p) {
    if (fgets(model, sizeof model, p)) model[strcspn(model, "\n")] = 0;
    pclose(p);
  }
  char date[64];
  const time_t t = time(NULL);
  strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", gmtime(&t));
  printf("## Integrator step time (bench_integrator)\n\n");
  double l1 = (double)sysconf(_SC_LEVEL1_DCACHE_SIZE), l2 = (double)sysconf(_SC_LEVEL2_CACHE_SIZE),
         l3 = (double)sysconf(_SC_LEVEL3_CACHE_SIZE);
  if (!(l1 > 0)) l1 = 32.0 * 1024.0;
  if (!(l2 > 0)) l2 = 1024.0 * 1024.0;
  if (!(l3 > 0)) l3 = 32.0 * 1024.0 * 1024.0;
  printf("- machine: %s; date: %s; L1d %.0f KiB, L2 %.0f KiB, L3 %.0f MiB (sysconf); RTHS_MAX_DOF %d\n",
         model, date, l1 / 1024.0, l2 / 1024.0, l3 / 1048576.0, RTHS_MAX_DOF);
  printf("- vector ISA of this build: %s%s, %d-bit vectors (%d doubles); bandwidth kernels use "
         "that width\n", ISA, ISA_FMA, 8 * BW_BYTES, BW_D);

  /* buffers: L1 3 x 4 KiB (triad) / 12 KiB (read), L2 3 x 64 KiB / 192 KiB (fit a 256 KiB
   * L2 and beyond L1), L3 3 x 8 MiB / 24 MiB, memory 3 x 512 MiB / 1.5 GiB */
  const double bw_l1 = triad(4 * 1024 / 8, 200), bw_l2 = triad(64 * 1024 / 8, 200),
               bw_l3 = triad(8u << 20 >> 3, 20), bw_mem = triad((size_t)512 << 20 >> 3, 3);
  const double rd_l1 = readbw(12 * 1024 / 8, 200), rd_l2 = readbw(192 * 1024 / 8, 200),
               rd_l3 = readbw(24u << 20 >> 3, 20), rd_mem = readbw((size_t)1536 << 20 >> 3, 3);
  printf("- triad bandwidth (reads + writes): L1 %.1f GB/s, L2 %.1f GB/s, L3 %.1f GB/s, memory %.1f GB/s\n",
         bw_l1 * 1e-9, bw_l2 * 1e-9, bw_l3 * 1e-9, bw_mem * 1e-9);
  printf("- read-only bandwidth (the roofline below): L1 %.1f GB/s, L2 %.1f GB/s, L3 %.1f GB/s, "
         "memory %.1f GB/s\n", rd_l1 * 1e-9, rd_l2 * 1e-9, rd_l3 * 1e-9, rd_mem * 1e-9);
  printf("- step = predict + correct + commit, R = 0 (restoring force not included), loads "
         "precomputed; fused and baseline kernels alternate over 7 repeats (median, and min); "
         "the machine is shared: medians vary ~2x between runs\n\n");
  printf("| kind | n | fused us/step (median) | min | baseline us/step | min | speed-up | "
         "fused matrix KiB/step | GB/s | level | %% of read |\n");
  printf("|---|---|---|---|---|---|---|---|---|---|---|\n");

  /* 512 only in a 512-capacity build (make bench builds one: build/dof512) */
  const uint32_t ns[6] = {10, 50, 100, 200, 256, 512};
  const rths_int_kind kinds[5] = {RTHS_INT_CR, RTHS_INT_KR_ALPHA, RTHS_INT_MKR_ALPHA,
                                  RTHS_INT_NEWMARK_MOD, RTHS_INT_NEWMARK_EXPLICIT};
  double mkr[4] = {0.0, 0.0, 0.0, 0.0}; /* 100-DOF MKR: fused med, min, baseline med, min */
  int over = 0;
  for (int q = 0; q < 5; ++q)
    for (int k = 0; k < 6; ++k) {
      const uint32_t n = ns[k];
      if (n > RTHS_MAX_DOF) continue;
      shear(n);
      for (int l = 0; l < NLOADS; ++l)
        for (uint32_t i = 0; i < n; ++i) g_loads[l][i] = 100.0 * sin(1e-3 * l + i);
      rths_int_config cfg;
      rths_int_config_init(&cfg, kinds[q], kinds[q] == RTHS_INT_NEWMARK_EXPLICIT ? 1e-3 : 5e-3);
      cfg.rho_inf = 0.75;
      rths_int_config cb = cfg;
      cfg.kernel = RTHS_INT_KERNEL_FUSED;
      cb.kernel = RTHS_INT_KERNEL_BASELINE;
      const rths_status pf = rths_int_prepare(&g_f, &cfg, n, M, C, K, C);
      if (pf == RTHS_E_CAPACITY) { /* memory by need: the pool's budget (limits.h) */
        uint32_t m = n;
        rths_status pm;
        do { /* the same model at fewer DOFs */
          shear(--m);
          pm = rths_int_prepare(&g_f, &cfg, m, M, C, K, C);
        } while (m > 1 && pm == RTHS_E_CAPACITY);
        printf("| %s | %u | refused: needs more than RTHS_INT_POOL_MATS = %d matrices at this n "
               "(fits up to n = %u) | | | | | | | | |\n",
               kind_name(kinds[q]), n, RTHS_INT_POOL_MATS, m);
        continue;
      }
      if (pf != RTHS_OK || rths_int_prepare(&g_b, &cb, n, M, C, K, C) != RTHS_OK) {
        printf("| %s | %u | prepare failed | | | | | | | | |\n", kind_name(kinds[q]), n);
        continue;
      }
      const size_t bytes = rths_int_step_bytes(&g_f), bytes_b = rths_int_step_bytes(&g_b);
      long steps = (long)(40e6 / (double)bytes_b);
      if (steps < 200) steps = 200;
      if (steps > 20000) steps = 20000;
      double tf[7], tb[7], ratio[7];
      int bad = 0;
      for (int r = 0; r < 7 && !bad; ++r) {
        tf[r] = time_steps(&g_f, n, steps);
        tb[r] = time_steps(&g_b, n, steps);
        if (tf[r] < 0.0 || tb[r] < 0.0) bad = 1;
        ratio[r] = tb[r] / tf[r];
      }
      if (bad) {
        printf("| %s | %u | step failed | | | | | | | | |\n", kind_name(kinds[q]), n);
        continue;
      }
      qsort(tf, 7, sizeof tf[0], cmp_d);
      qsort(tb, 7, sizeof tb[0], cmp_d);
      qsort(ratio, 7, sizeof ratio[0], cmp_d);
      const double ts = tf[3];
      const double gbs = (double)bytes / ts;
      const int in_l1 = (double)bytes <= 0.5 * l1, in_l2 = (double)bytes <= 0.9 * l2,
                in_l3 = (double)bytes <= 0.5 * l3;
      const char *lvl = in_l1 ? "L1" : (in_l2 ? "L2" : (in_l3 ? "L3" : "memory"));
      const double roof = in_l1 ? rd_l1 : (in_l2 ? rd_l2 : (in_l3 ? rd_l3 : rd_mem));
      const double pct = 100.0 * gbs / roof;
      if (pct > 100.0) over = 1;
      printf("| %s | %u | %.2f | %.2f | %.2f | %.2f | %.2fx | %.1f | %.1f | %s | %.0f %%%s |\n",
             kind_name(kinds[q]), n, ts * 1e6, tf[0] * 1e6, tb[3] * 1e6, tb[0] * 1e6, ratio[3],
             (double)bytes / 1024.0, gbs * 1e-9, lvl, pct, pct > 100.0 ? " (*)" : "");
      if (kinds[q] == RTHS_INT_MKR_ALPHA && n == 100) {
        mkr[0] = ts;
        mkr[1] = tf[0];
        mkr[2] = tb[3];
        mkr[3] = tb[0];
      }
    }
  if (over)
    printf("\n(*) above the read-only roofline of the level the matrices fit in: the step also "
           "keeps its vectors and part of the matrices in a faster level (the matrices are read "
           "every step and stay cache-resident), or the roofline run was disturbed by another "
           "job on this shared machine.\n");
  printf("\nGoal: 100-DOF MKR-alpha step well under 5 us (target <= 4 us median, >= 20 %% "
         "faster than the baseline kernel): fused median %.2f us (min %.2f), baseline median "
         "%.2f us (min %.2f): %.0f %% less time per step (%s; %s)\n",
         mkr[0] * 1e6, mkr[1] * 1e6, mkr[2] * 1e6, mkr[3] * 1e6,
         mkr[2] > 0.0 ? 100.0 * (1.0 - mkr[0] / mkr[2]) : 0.0,
         mkr[0] <= 4e-6 ? "<= 4 us met" : "<= 4 us NOT met by the median",
         mkr[0] <= 0.8 * mkr[2] ? ">= 20 % met" : ">= 20 % NOT met");
  return 0;
}
