/* loop.c -- the one real-time loop around the firmware tick (see rths/loop.h).
 * No system calls: time only through the caller's clock interface. */
#include <string.h>

#include "rths/loop.h"

rths_status rths_loop_init(rths_loop *l, rths_exec *x, const rths_hal *hal,
                           const rths_loop_clock *clk, double rate_hz) {
  if (!l || !x || !hal || !hal->read || !hal->write) return RTHS_E_NULL;
  if (clk && (!clk->now_ns || !clk->sleep_until_ns)) return RTHS_E_NULL;
  if (clk && !(rate_hz >= 256.0 && rate_hz <= 20000.0)) return RTHS_E_RANGE;
  memset(l, 0, sizeof *l);
  atomic_init(&l->pub_seq, 0u);
  l->x = x;
  l->hal = *hal;
  if (clk) {
    l->clk = *clk;
    l->has_clock = 1;
    l->period_ns = (int64_t)(1e9 / rate_hz + 0.5);
    l->next_ns = clk->now_ns(clk->ctx) + l->period_ns;
  }
  return RTHS_OK;
}

void rths_loop_rebase(rths_loop *l) {
  if (l->has_clock) l->next_ns = l->clk.now_ns(l->clk.ctx) + l->period_ns;
}

static void publish(rths_loop *l) {
  const uint32_t q = atomic_load_explicit(&l->pub_seq, memory_order_relaxed);
  atomic_store_explicit(&l->pub_seq, q + 1u, memory_order_relaxed);
  atomic_thread_fence(memory_order_release);
  l->pub = l->st;
  atomic_store_explicit(&l->pub_seq, q + 2u, memory_order_release);
}

void rths_loop_stats_get(const rths_loop *l, rths_loop_stats *s) {
  if (!l->has_clock) { /* lockstep: one thread, the statistics are current */
    *s = l->st;
    return;
  }
  rths_loop *ml = (rths_loop *)l;
  for (;;) {
    const uint32_t a = atomic_load_explicit(&ml->pub_seq, memory_order_acquire);
    if (a & 1u) continue;
    *s = ml->pub;
    atomic_thread_fence(memory_order_acquire);
    if (atomic_load_explicit(&ml->pub_seq, memory_order_relaxed) == a) return;
  }
}

void rths_loop_step(rths_loop *l) {
  rths_loop_stats *st = &l->st;
  if (!l->has_clock) { /* lockstep: no waiting, no timing (the timing fields stay 0) */
    if (l->hal.read(l->hal.ctx, &l->in) != RTHS_OK) {
      st->hal_errors++;
      st->read_errors++;
      l->in.stale = 1;
    }
    if (l->in.stale) st->stale++;
    rths_exec_tick(l->x, &l->in, &l->out);
    if (l->hal.write(l->hal.ctx, &l->out) != RTHS_OK) {
      st->hal_errors++;
      st->write_errors++;
    }
    st->ticks++;
    return;
  }
  const rths_loop_clock *c = &l->clk;
  c->sleep_until_ns(c->ctx, l->next_ns);
  const int64_t wake = c->now_ns(c->ctx) - l->next_ns;
  /* read: on an error the backend left l->in unchanged (the previous reading) */
  if (l->hal.read(l->hal.ctx, &l->in) != RTHS_OK) {
    st->hal_errors++;
    st->read_errors++;
    l->in.stale = 1;
  }
  if (l->in.stale) st->stale++;

  const int64_t t0 = c->now_ns(c->ctx);
  rths_exec_tick(l->x, &l->in, &l->out);
  const uint64_t tick_ns = (uint64_t)(c->now_ns(c->ctx) - t0);

  if (l->hal.write(l->hal.ctx, &l->out) != RTHS_OK) {
    st->hal_errors++;
    st->write_errors++;
  }
  const int64_t t1 = c->now_ns(c->ctx);
  l->next_ns += l->period_ns;
  /* overrun: this period's work ended after the next deadline; skip the missed periods
   * (no burst of catch-up ticks) and count each one */
  while (l->next_ns <= t1) {
    l->next_ns += l->period_ns;
    st->overruns++;
  }
  st->ticks++;
  st->last_tick_ns = tick_ns;
  if (tick_ns > st->worst_tick_ns) st->worst_tick_ns = tick_ns;
  st->sum_tick_ns += (double)tick_ns;
  if (wake > 0 && (uint64_t)wake > st->worst_wake_ns) st->worst_wake_ns = (uint64_t)wake;
  st->sum_wake_ns += (double)(wake > 0 ? wake : 0);
  rths_exec_report_timing(l->x, tick_ns, st->overruns);
  publish(l);
}
