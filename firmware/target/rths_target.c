/* rths_target.c -- rths-target: the firmware on a Linux real-time PC.
 *
 *   RT thread    the firmware's real-time loop (rths/loop.h: rths_loop_step, the same
 *                code as the lockstep SIL runner) with the POSIX clock
 *                (clock_nanosleep(TIMER_ABSTIME) on an absolute CLOCK_MONOTONIC grid at
 *                --rate): hal.read -> rths_exec_tick -> hal.write, tick time, wake-up
 *                latency, overruns, hal errors and stale reads counted there.
 *                SCHED_FIFO + mlockall + prefaulted stack when permitted.
 *   comm thread  (main) LCM: upload, commands, gains, telemetry batches, heartbeat.
 *
 * See docs/target-pc.md. */
#include <errno.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "rths/hal_udp.h"
#include "rths/posix.h"
#include "target.h"
#include "target_check.h"

#define RT_STACK_PREFAULT (256u * 1024u) /* bytes of RT stack touched before the loop */
#define RT_STACK_SIZE (1024u * 1024u)
#define SHUTDOWN_STABLE_SAMPLES 16u      /* hold ramp done: command unchanged this long */

static rths_exec g_exec;                 /* the firmware context (static, ~MBs) */
static tgt g_t;
static volatile sig_atomic_t g_quit;

int64_t tgt_now_ns(void) { return rths_posix_now_ns(); }

void tgt_rt_stats_get(tgt *t, tgt_rt_stats *s) { rths_loop_stats_get(&t->loop, s); }

static void prefault_stack(void) {
  volatile unsigned char buf[RT_STACK_PREFAULT];
  for (size_t k = 0; k < sizeof buf; k += 4096) buf[k] = 0;
}

static void *rt_main(void *arg) {
  tgt *t = (tgt *)arg;
  struct sched_param sp;
  memset(&sp, 0, sizeof sp);
  sp.sched_priority = t->rt_prio;
  const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  if (e == 0) atomic_store(&t->rt_fifo, 1);
  else fprintf(stderr, "rths-target: warning: SCHED_FIFO refused (%s): running without real-time priority\n", strerror(e));
  if (t->cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(t->cpu, &set);
    const int ea = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
    if (ea != 0) fprintf(stderr, "rths-target: warning: CPU affinity %d refused (%s)\n", t->cpu, strerror(ea));
  }
  prefault_stack();

  rths_loop_rebase(&t->loop);
  atomic_store(&t->rt_running, 1);
  while (!atomic_load_explicit(&t->rt_stop, memory_order_relaxed)) rths_loop_step(&t->loop);
  return NULL;
}

static void on_signal(int sig) {
  (void)sig;
  g_quit = 1;
}

static void usage(FILE *f) {
  fprintf(f,
          "usage: rths-target [options]\n"
          "  --rate HZ          tick rate, Hz [256, 20000] (default %.0f); must equal the\n"
          "                     configuration's rate (ARM is refused otherwise)\n"
          "  --lcm-url URL      LCM provider (default %s)\n"
          "  --io SPEC          I/O backend (default loopback):\n"
          "                       loopback   measured displacement = last command, force 0\n"
          "                       shm:NAME   POSIX shared memory, peer rths-emu --shm NAME\n"
          "                       emu:BLOB   the emulated laboratory in-process, built from\n"
          "                                  the emulator records of BLOB (`rths compile\n"
          "                                  TEST.toml BLOB`; rate = --rate)\n"
          "                       udp:HOST:PORT[,local=PORT][,watchdog_ms=MS][,deadline_us=US]\n"
          "                                  a servo controller over UDP: one command\n"
          "                                  datagram per tick, one measurement in reply\n"
          "                                  (--udp-layout; peer rths-emu --io udp:...)\n"
          "  --cpu N            pin the RT thread to CPU N (default: no pinning)\n"
          "  --rt-priority P    SCHED_FIFO priority [1, 99] (default %d)\n"
          "  --check            readiness report of this PC for --rate on --cpu (PREEMPT_RT,\n"
          "                     isolation, governor, clocksource, SCHED_FIFO, mlock, IRQs, a\n"
          "                     measured wake-up latency histogram), each line PASS/WARN/FAIL\n"
          "                     with the fix; exit 0 no FAIL, 1 a FAIL. Reads RTHS_RATE,\n"
          "                     RTHS_CPU, RTHS_RT_PRIORITY from /etc/rths/rths-target.conf\n"
          "                     when present (options win); runs nothing else\n"
          "  --config FILE      with --check: read this configuration file instead\n"
          "  --check-seconds S  with --check: measure S s, [0.1, 3600] (default 10)\n"
          "  --version          print the version and exit\n"
          "  --hold-timeout S   on SIGTERM/SIGINT: wait at most S s for the hold ramp (default 10)\n"
"  --host-timeout S   host lost when no message (command, ping keep-alive, chunk,\n"
          "                     gains) arrives for S s while ARMED/RUNNING, (0, 600] (default 2)\n"
          "  --host-policy P    on host lost: hold (ramp to hold, fault event) | continue\n"
          "                     (fault event only, the run goes on) (default hold)\n"
          "  --key FILE         authentication key file (mode 0600, owned by this user;\n"
          "                     `rths key new`): config, command and gains messages must\n"
          "                     carry its HMAC-SHA256. Without it: UNAUTHENTICATED\n"
          "                     (exit 3: key file refused)\n"
          "  --udp-layout       print the UDP datagram layout (for a lab's controller)\n"
          "  --help             this text\n",
          TGT_DEFAULT_RATE, TGT_DEFAULT_URL, TGT_DEFAULT_PRIO);
}

static int parse_args(tgt *t, int argc, char **argv) {
  t->rate_hz = TGT_DEFAULT_RATE;
  t->lcm_url = TGT_DEFAULT_URL;
  t->io_spec = "loopback";
  t->cpu = -1;
  t->rt_prio = TGT_DEFAULT_PRIO;
  t->hold_timeout_s = 10.0;
  t->host_timeout_s = TGT_HOST_TIMEOUT_S; /* host lost */
  t->host_policy = TGT_HOST_HOLD;
  for (int k = 1; k < argc; ++k) {
    const char *a = argv[k];
    const char *v = k + 1 < argc ? argv[k + 1] : NULL;
    char *end = NULL;
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
      usage(stdout);
      exit(0);
    }
    if (!strcmp(a, "--udp-layout")) {
      rths_udp_print_layout(stdout);
      exit(0);
    }
    if (!v) {
      fprintf(stderr, "rths-target: %s: missing value or unknown option\n", a);
      return -1;
    }
    ++k;
    if (!strcmp(a, "--rate")) {
      t->rate_hz = strtod(v, &end);
      if (*end || !(t->rate_hz >= 256.0 && t->rate_hz <= 20000.0)) {
        fprintf(stderr, "rths-target: --rate %s: need a number in [256, 20000] Hz\n", v);
        return -1;
      }
    } else if (!strcmp(a, "--lcm-url")) {
      t->lcm_url = v;
    } else if (!strcmp(a, "--io")) {
      t->io_spec = v;
    } else if (!strcmp(a, "--cpu")) {
      const long c = strtol(v, &end, 10);
      if (*end || c < 0 || c >= CPU_SETSIZE) {
        fprintf(stderr, "rths-target: --cpu %s: need a CPU number\n", v);
        return -1;
      }
      t->cpu = (int)c;
    } else if (!strcmp(a, "--rt-priority")) {
      const long p = strtol(v, &end, 10);
      if (*end || p < 1 || p > 99) {
        fprintf(stderr, "rths-target: --rt-priority %s: need [1, 99]\n", v);
        return -1;
      }
      t->rt_prio = (int)p;
    } else if (!strcmp(a, "--hold-timeout")) {
      t->hold_timeout_s = strtod(v, &end);
      if (*end || !(t->hold_timeout_s >= 0.0 && t->hold_timeout_s <= 600.0)) {
        fprintf(stderr, "rths-target: --hold-timeout %s: need [0, 600] s\n", v);
        return -1;
      }
    } else if (!strcmp(a, "--host-timeout")) { /* ---- host lost ---- */
      t->host_timeout_s = strtod(v, &end);
      if (*end || !(t->host_timeout_s > 0.0 && t->host_timeout_s <= 600.0)) {
        fprintf(stderr, "rths-target: --host-timeout %s: need (0, 600] s\n", v);
        return -1;
      }
    } else if (!strcmp(a, "--host-policy")) {
      if (!strcmp(v, "hold")) t->host_policy = TGT_HOST_HOLD;
      else if (!strcmp(v, "continue")) t->host_policy = TGT_HOST_CONTINUE;
      else {
        fprintf(stderr, "rths-target: --host-policy %s: need hold | continue\n", v);
        return -1;
      } /* ---- end host lost ---- */
    } else if (!strcmp(a, "--key")) {
      t->key_path = v; /* checked and loaded by tgt_auth_setup */
    } else {
      fprintf(stderr, "rths-target: unknown option %s (see --help)\n", a);
      return -1;
    }
  }
  return 0;
}

/* SIGTERM/SIGINT while ARMED or RUNNING: HOLD, then wait (bounded) until the
 * commands sent stop moving, streaming telemetry and status meanwhile. */
static void shutdown_hold(tgt *t) {
  rths_exec_status st;
  rths_exec_get_status(t->x, &st);
  if (st.state != RTHS_RUN_ARMED && st.state != RTHS_RUN_RUNNING) return;
  fprintf(stderr, "rths-target: signal while %s: HOLD and ramp\n", rths_run_state_name((rths_run_state)st.state));
  uint32_t seq = 0;
  const int64_t until = tgt_now_ns() + (int64_t)(t->hold_timeout_s * 1e9);
  while (!(seq = rths_exec_post(t->x, RTHS_CMD_HOLD)) && tgt_now_ns() < until) tgt_comm_step(t, 1);
  double a0 = 0, a1 = 0, p0 = 0, p1 = 0;
  uint64_t s = 0, s_stable = 0;
  int have = 0;
  while (tgt_now_ns() < until) {
    tgt_comm_step(t, 2);
    rths_exec_get_status(t->x, &st);
    if (st.state != RTHS_RUN_HOLD && st.state != RTHS_RUN_DONE && st.state != RTHS_RUN_ABORTED) continue;
    tgt_comm_last_cmd(t, &a0, &a1, &s);
    if (!have || a0 != p0 || a1 != p1) {
      have = 1;
      p0 = a0;
      p1 = a1;
      s_stable = s;
    } else if (s >= s_stable + SHUTDOWN_STABLE_SAMPLES) {
      return;
    }
  }
  fprintf(stderr, "rths-target: warning: hold ramp not finished within %.3g s\n", t->hold_timeout_s);
}

int main(int argc, char **argv) {
  tgt *t = &g_t;
  memset(t, 0, sizeof *t);
  for (int k = 1; k < argc; ++k) { /* --version, --check: dispatched before anything starts */
    if (!strcmp(argv[k], "--version")) {
      printf("rths-target %s\n", tgt_version());
      return 0;
    }
    if (!strcmp(argv[k], "--check")) return tgt_check_main(argc, argv);
  }
  if (parse_args(t, argc, argv) != 0) return 2;
  t->x = &g_exec;
  t->t0_ns = tgt_now_ns();
  if (rths_exec_init(t->x) != RTHS_OK) return 1;
  /* ---- authentication (docs/security.md): key refused -> exit 3 ---- */
  if (tgt_auth_setup(t) != 0) return 3;

  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) t->rt_mlock = 1;
  else fprintf(stderr, "rths-target: warning: mlockall failed (%s): memory may page\n", strerror(errno));

  if (t->cpu >= 0) { /* keep the comm thread (and the threads
                     * liblcm starts) off the RT thread's CPU */
    cpu_set_t set;
    if (pthread_getaffinity_np(pthread_self(), sizeof set, &set) == 0) {
      CPU_CLR(t->cpu, &set);
      if (CPU_COUNT(&set) > 0) (void)pthread_setaffinity_np(pthread_self(), sizeof set, &set);
    }
  }
  if (tgt_io_open(t, t->io_spec) != 0) return 2;
  if (tgt_comm_init(t) != 0) {
    tgt_io_close(t);
    return 1;
  }

  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTERM, &sa, NULL);
  sigaction(SIGINT, &sa, NULL);

  /* signals go to the comm thread only: block them while creating the RT thread */
  sigset_t block, old;
  sigemptyset(&block);
  sigaddset(&block, SIGTERM);
  sigaddset(&block, SIGINT);
  pthread_sigmask(SIG_BLOCK, &block, &old);
  rths_loop_clock clk;
  rths_posix_clock(&clk);
  if (rths_loop_init(&t->loop, t->x, &t->hal, &clk, t->rate_hz) != RTHS_OK) {
    fprintf(stderr, "rths-target: cannot set up the real-time loop\n");
    tgt_comm_fini(t);
    tgt_io_close(t);
    return 1;
  }
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  pthread_attr_setstacksize(&attr, RT_STACK_SIZE);
  pthread_t rt;
  const int e = pthread_create(&rt, &attr, rt_main, t);
  pthread_attr_destroy(&attr);
  pthread_sigmask(SIG_SETMASK, &old, NULL);
  if (e != 0) {
    fprintf(stderr, "rths-target: cannot start the RT thread: %s\n", strerror(e));
    tgt_comm_fini(t);
    tgt_io_close(t);
    return 1;
  }
  fprintf(stderr, "rths-target: %.6g Hz, io %s, lcm %s\n", t->rate_hz, t->hal.name, t->lcm_url);

  while (!g_quit) tgt_comm_step(t, 5);

  shutdown_hold(t);
  atomic_store(&t->rt_stop, 1);
  pthread_join(rt, NULL);
  tgt_comm_flush(t);
  tgt_comm_fini(t);
  tgt_io_report(t);
  tgt_io_close(t);
  fprintf(stderr, "rths-target: stopped\n");
  return 0;
}
