/* posix_clock.c -- the real-time loop's clock (see rths/posix.h). */
#include <errno.h>
#include <time.h>

#include "rths/posix.h"

int64_t rths_posix_now_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

int64_t rths_posix_realtime_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

void rths_posix_sleep_until_ns(int64_t t_ns) {
  const struct timespec ts = {.tv_sec = (time_t)(t_ns / 1000000000LL),
                              .tv_nsec = (long)(t_ns % 1000000000LL)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
  }
}

static int64_t clk_now(void *ctx) {
  (void)ctx;
  return rths_posix_now_ns();
}

static void clk_sleep(void *ctx, int64_t t_ns) {
  (void)ctx;
  rths_posix_sleep_until_ns(t_ns);
}

void rths_posix_clock(rths_loop_clock *c) {
  c->ctx = 0;
  c->now_ns = clk_now;
  c->sleep_until_ns = clk_sleep;
}
