/* bench_lti.c -- ns per tick of the LTI controller block (rths/lti.h) at 4, 8 and 16
 * states (2 inputs [reference, measured], 1 output, and 4 x 4 at 16 states), and of the
 * RTHS benchmark's sample controller cascade (lead + PI with 18-bit converters).
 * Mean over 1e6 ticks; prints a markdown section.  Indicative on a shared machine. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include "rths/lti.h"

#define N 1000000L

static double now_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static rths_ctl_lti blk;
static rths_ctl_lti_casc casc;
static volatile double sink;

/* a stable nx-state system: A = 0.9 * rotation blocks (rho 0.9), dense B, C, D */
static int make(uint32_t nx, uint32_t nu, uint32_t ny) {
  rths_ctl_lti_config c;
  memset(&c, 0, sizeof c);
  c.nx = nx;
  c.nu = nu;
  c.ny = ny;
  for (uint32_t i = 0; i < nx; ++i)
    for (uint32_t j = 0; j < nx; ++j) c.A[i + j * nx] = (i == j ? 0.5 : 0.02 * sin(1.0 + i + 3.0 * j));
  for (uint32_t k = 0; k < nx * nu; ++k) c.B[k] = sin(0.3 * k);
  for (uint32_t k = 0; k < nx * ny; ++k) c.C[k] = cos(0.2 * k);
  for (uint32_t k = 0; k < nu * ny; ++k) c.D[k] = 0.1;
  c.saturate = 1;
  for (uint32_t i = 0; i < ny; ++i) {
    c.y_min[i] = -10;
    c.y_max[i] = 10;
  }
  return rths_ctl_lti_configure(&blk, &c, NULL) == RTHS_OK;
}

static double time_block(uint32_t nu) {
  double u[4] = {0, 0, 0, 0}, y[4];
  const double t0 = now_ns();
  for (long k = 0; k < N; ++k) {
    u[0] = (double)(k & 1023) * 1e-4;
    if (nu > 1) u[1] = u[0] * 0.99;
    rths_ctl_lti_step(&blk, u, y);
    sink = y[0];
  }
  return (now_ns() - t0) / N;
}

int main(void) {
  printf("### LTI controller block (bench_lti)\n\n");
  printf("Mean ns per tick over %ld ticks (`rths_ctl_lti_step`, output saturation on).\n\n", N);
  printf("| states | inputs x outputs | ns / tick |\n|---|---|---|\n");
  const uint32_t nxs[3] = {4, 8, 16};
  for (int i = 0; i < 3; ++i) {
    if (!make(nxs[i], 2, 1)) return 1;
    printf("| %u | 2 x 1 | %.1f |\n", nxs[i], time_block(2));
  }
  if (!make(16, 4, 4)) return 1;
  printf("| 16 | 4 x 4 | %.1f |\n", time_block(4));
  rths_ctl_lti_casc_config cc;
  rths_ctl_lti_benchmark_sample(&cc, 1.0 / 4096);
  if (rths_ctl_lti_casc_configure(&casc, &cc, NULL) != RTHS_OK) return 1;
  double y;
  const double t0 = now_ns();
  for (long k = 0; k < N; ++k) {
    const double ext[2] = {(double)(k & 1023) * 1e-5, (double)(k & 1023) * 0.99e-5};
    rths_ctl_lti_casc_step(&casc, ext, &y);
    sink = y;
  }
  printf("| benchmark sample controller (lead + PI, 4 converters) | 2 x 1 | %.1f |\n",
         (now_ns() - t0) / N);
  return 0;
}
