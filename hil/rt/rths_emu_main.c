/* rths_emu_main.c -- rths-emu: the emulated laboratory as its own real-time process.
 *
 * Two ways to attach (the exchange loops are emu_shm.c and emu_udp.c):
 *   --io shm:NAME (or --shm NAME)  the peer of rths-target --io shm:NAME, described here;
 *   --io udp:HOST:PORT             the peer of rths-target --io udp:HOST:PORT, as a lab's
 *                                  servo controller (command-driven: emu_udp.c).
 *
 * Over shm it is the peer of rths-target's shm backend (rths/hal_shm.h): it maps the shared region,
 * and at a fixed rate (clock_nanosleep on absolute CLOCK_MONOTONIC deadlines) reads the
 * latest command block the target wrote, advances the emulator one tick with it and
 * publishes the measurement block (reflective-memory style: sequence counters, no locks).
 * The emulated laboratory is built from the configuration blob with rths_lab_create()
 * (hil/include/rths_lab.h), i.e. the very records and code the lockstep SIL runner uses.
 * Its I/O faults: interlock sets the measurement block's interlock word; io_error
 * withholds the measurement of that exchange (shared memory has no error path: the
 * target sees a stale period).
 *
 * Phase.  The target writes its command at the start of each of its periods (grid
 * G + n P, P = round(1e9/rate) ns, plus its wake-up latency).  rths-emu first locks onto
 * that grid (busy-polls the command sequence for CAL_TICKS changes and takes the earliest
 * arrival modulo P), then wakes at G + n P + P/2: the command of tick n is there, and the
 * measurement is published before the target reads at G + (n+1) P.  When the command
 * has not advanced at the wake-up (target late), rths-emu polls until GUARD before the
 * target's next deadline; if it still has not advanced, the exchange is missed: the
 * emulator steps with the held command (a DAC holds its value; the lab keeps real time).
 * With every exchange made the data equal the lockstep SIL run (same command sequence,
 * same emulator steps).
 *
 * The emulated specimen keeps its state from run to run (as a real one); SIGHUP
 * re-creates the emulator from the blob (a fresh specimen).
 *
 * Counted: exchanges, missed exchanges (the target's command sequence did not advance
 * since the previous exchange), skipped commands (it advanced by more than one tick),
 * both also for ticks with enable = 1 (the target is ARMED/RUNNING); own overruns;
 * latencies (below).  Summary on stderr at SIGTERM/SIGINT and, with --stats FILE, as JSON.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <math.h>
#include <sched.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#include "emu_rt.h"
#include "rths/posix.h"
#include "rths_lab.h"

#define WAIT_TARGET_S 30.0     /* give up when no target writes within this (0: forever) */

volatile sig_atomic_t g_quit, g_fresh;
static void on_signal(int sig) { (void)sig; g_quit = 1; }
static void on_hup(int sig) { (void)sig; g_fresh = 1; }

int64_t now_ns(void) { return rths_posix_now_ns(); }

void sleep_until(int64_t t) {
  struct timespec ts = {.tv_sec = (time_t)(t / 1000000000LL), .tv_nsec = (long)(t % 1000000000LL)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR && !g_quit) {
  }
}

void lat_add(lat *l, int64_t v) {
  l->sum += (double)v;
  if (v > l->max) l->max = v;
  l->n++;
}

double lat_mean_us(const lat *l) { return l->n ? l->sum / (double)l->n / 1e3 : 0.0; }

void event(stats *s, uint64_t tick, char kind) {
  if (s->n_events < MAX_EVENTS) {
    s->ev_tick[s->n_events] = tick;
    s->ev_kind[s->n_events] = kind;
    s->n_events++;
  }
}

static void usage(FILE *f) {
  fprintf(f,
          "usage: rths-emu --io shm:NAME | --io udp:HOST:PORT --config BLOB [options]\n"
          "  --io shm:NAME      shared-memory region (rths-target --io shm:NAME); --shm NAME\n"
          "                     is the same\n"
          "  --io udp:HOST:PORT listen there as the lab's servo controller (rths-target\n"
          "                     --io udp:HOST:PORT): one reply per command datagram\n"
          "  --config BLOB      configuration blob file (rths compile TEST.toml BLOB): its\n"
          "                     emulator records (tags >= 0x8000) describe the lab\n"
          "  --rate HZ          exchange rate, Hz [256, 20000] (default: the blob's rate);\n"
          "                     must equal the blob's and rths-target's --rate (shm)\n"
          "  --cpu N            pin to CPU N\n"
          "  --rt-priority P    SCHED_FIFO priority [1, 99] (default 70, below rths-target's 80)\n"
          "  --stats FILE       write the summary as JSON at exit\n"
          "  --wait S           give up when no target writes within S s (default 30; 0 forever)\n"
          "  --drop-every K     udp: withhold the reply to every command whose seq is a\n"
          "                     multiple of K while enable is set (injected reply loss)\n"
          "Runs until SIGTERM/SIGINT, then prints the summary; SIGHUP re-creates the\n"
          "emulator (a fresh specimen: otherwise it keeps its state from run to run).\n"
          "Exit: 0 ok, 1 runtime failure (map, socket, emulator, no target within --wait),\n"
          "2 bad option or configuration.\n");
}

static uint8_t *read_file(const char *path, uint32_t *len) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  uint8_t *buf = NULL;
  if (fseek(f, 0, SEEK_END) == 0) {
    const long n = ftell(f);
    if (n > 0 && n <= (long)(64u << 20) && fseek(f, 0, SEEK_SET) == 0) {
      buf = malloc((size_t)n);
      if (buf && fread(buf, 1, (size_t)n, f) != (size_t)n) {
        free(buf);
        buf = NULL;
      }
      *len = (uint32_t)n;
    }
  }
  fclose(f);
  return buf;
}

static void summary(FILE *f, const stats *s, int json) {
  if (json) {
    fprintf(f,
            "{\"exchanges\": %llu, \"missed\": %llu, \"skipped\": %llu, \"enabled\": %llu, "
            "\"missed_enabled\": %llu, \"skipped_enabled\": %llu, \"overruns\": %llu, "
            "\"skipped_periods\": %llu, \"torn\": %llu, \"polled\": %llu, \"emu_errors\": %llu, \"io_withheld\": %llu, "
            "\"wake_mean_us\": %.3f, \"wake_max_us\": %.3f, \"age_mean_us\": %.3f, "
            "\"age_max_us\": %.3f, \"oneway_mean_us\": %.3f, \"oneway_max_us\": %.3f, "
            "\"loop_mean_us\": %.3f, \"loop_max_us\": %.3f, \"rt_fifo\": %d, \"rt_mlock\": %d, "
            "\"seconds\": %.3f",
            (unsigned long long)s->exchanges, (unsigned long long)s->missed,
            (unsigned long long)s->skipped, (unsigned long long)s->enabled,
            (unsigned long long)s->missed_enabled, (unsigned long long)s->skipped_enabled,
            (unsigned long long)s->overruns, (unsigned long long)s->skipped_periods,
            (unsigned long long)s->torn, (unsigned long long)s->polled,
            (unsigned long long)s->emu_errors, (unsigned long long)s->io_withheld,
            lat_mean_us(&s->wake), (double)s->wake.max / 1e3,
            lat_mean_us(&s->age), (double)s->age.max / 1e3, lat_mean_us(&s->oneway),
            (double)s->oneway.max / 1e3, lat_mean_us(&s->loop), (double)s->loop.max / 1e3,
            s->fifo, s->mlock, s->seconds);
    fprintf(f,
            ", \"io\": \"%s\", \"replies\": %llu, \"dropped\": %llu, \"corrupted\": %llu, \"bad\": %llu, "
            "\"old\": %llu, \"watchdog_trips\": %llu, \"interlock\": %llu",
            s->io ? s->io : "?", (unsigned long long)s->replies, (unsigned long long)s->dropped,
            (unsigned long long)s->corrupted, (unsigned long long)s->bad, (unsigned long long)s->old,
            (unsigned long long)s->watchdog_trips, (unsigned long long)s->interlock);
    fprintf(f, ", \"events\": [");
    for (uint32_t k = 0; k < s->n_events; ++k)
      fprintf(f, "%s[%llu, \"%c\"]", k ? ", " : "", (unsigned long long)s->ev_tick[k], s->ev_kind[k]);
    fprintf(f, "], \"events_truncated\": %d}\n", s->n_events >= MAX_EVENTS);
    return;
  }
  if (s->io && !strcmp(s->io, "udp")) {
    fprintf(f,
            "rths-emu: udp, %.2f s, %llu commands (%llu with enable), %llu replies, dropped "
            "(injected) %llu, corrupted (injected) %llu, commands never received %llu, "
            "duplicate/old %llu, malformed %llu, watchdog trips %llu, emulator errors %llu; "
            "us mean/max: command sent -> seen %.1f/%.1f, turnaround %.2f/%.2f; SCHED_FIFO %s, mlock %s\n",
            s->seconds, (unsigned long long)s->exchanges, (unsigned long long)s->enabled,
            (unsigned long long)s->replies, (unsigned long long)s->dropped,
            (unsigned long long)s->corrupted, (unsigned long long)s->skipped,
            (unsigned long long)s->old, (unsigned long long)s->bad,
            (unsigned long long)s->watchdog_trips, (unsigned long long)s->emu_errors,
            lat_mean_us(&s->age), (double)s->age.max / 1e3, lat_mean_us(&s->oneway), (double)s->oneway.max / 1e3, s->fifo ? "yes" : "no",
            s->mlock ? "yes" : "no");
    return;
  }
  fprintf(f,
          "rths-emu: %.2f s, %llu exchanges (%llu with enable), missed %llu (%llu with enable), "
          "skipped commands %llu (%llu with enable), own overruns %llu (%llu periods skipped), "
          "exchanges with a torn read %llu, exchanges that polled for a late target %llu, emulator errors %llu\n"
          "rths-emu: latency us mean/max: wake %.1f/%.1f, command age %.1f/%.1f, "
          "one-way (command seen -> measurement published) %.2f/%.2f, "
          "loop (target deadline -> measurement published) %.1f/%.1f; SCHED_FIFO %s, mlock %s\n",
          s->seconds, (unsigned long long)s->exchanges, (unsigned long long)s->enabled,
          (unsigned long long)s->missed, (unsigned long long)s->missed_enabled,
          (unsigned long long)s->skipped, (unsigned long long)s->skipped_enabled,
          (unsigned long long)s->overruns, (unsigned long long)s->skipped_periods,
          (unsigned long long)s->torn, (unsigned long long)s->polled,
          (unsigned long long)s->emu_errors, lat_mean_us(&s->wake), (double)s->wake.max / 1e3,
          lat_mean_us(&s->age), (double)s->age.max / 1e3, lat_mean_us(&s->oneway),
          (double)s->oneway.max / 1e3, lat_mean_us(&s->loop), (double)s->loop.max / 1e3,
          s->fifo ? "yes" : "no", s->mlock ? "yes" : "no");
}

int main(int argc, char **argv) {
  const char *io = NULL, *cfg_path = NULL, *stats_path = NULL;
  double rate = 0.0, wait_s = WAIT_TARGET_S;
  int cpu = -1, prio = 70;
  long drop_every = 0;
  char shm_spec[300];
  for (int i = 1; i < argc; ++i) {
    const char *a = argv[i];
    const char *v = i + 1 < argc ? argv[i + 1] : NULL;
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
      usage(stdout);
      return 0;
    }
    if (!v) {
      fprintf(stderr, "rths-emu: %s needs a value\n", a);
      usage(stderr);
      return 2;
    }
    char *end = NULL;
    if (!strcmp(a, "--shm")) {
      snprintf(shm_spec, sizeof shm_spec, "shm:%s", v);
      io = shm_spec;
    } else if (!strcmp(a, "--io")) io = v;
    else if (!strcmp(a, "--config")) cfg_path = v;
    else if (!strcmp(a, "--stats")) stats_path = v;
    else if (!strcmp(a, "--rate")) rate = strtod(v, &end);
    else if (!strcmp(a, "--wait")) wait_s = strtod(v, &end);
    else if (!strcmp(a, "--cpu")) cpu = (int)strtol(v, &end, 10);
    else if (!strcmp(a, "--rt-priority")) prio = (int)strtol(v, &end, 10);
    else if (!strcmp(a, "--drop-every")) drop_every = strtol(v, &end, 10);
    else {
      fprintf(stderr, "rths-emu: unknown option %s\n", a);
      usage(stderr);
      return 2;
    }
    if (end && *end) {
      fprintf(stderr, "rths-emu: bad value for %s: %s\n", a, v);
      return 2;
    }
    ++i;
  }
  if (!io || !cfg_path) {
    fprintf(stderr, "rths-emu: --io (or --shm) and --config are required\n");
    usage(stderr);
    return 2;
  }
  const int is_shm = !strncmp(io, "shm:", 4), is_udp = !strncmp(io, "udp:", 4);
  if ((!is_shm && !is_udp) || !io[4]) {
    fprintf(stderr, "rths-emu: --io %s: need shm:NAME or udp:HOST:PORT\n", io);
    return 2;
  }
  if (prio < 1 || prio > 99 || wait_s < 0.0 || (rate != 0.0 && (rate < 256.0 || rate > 20000.0)) ||
      drop_every < 0 || drop_every > 1000000000L || (drop_every && !is_udp)) {
    fprintf(stderr, "rths-emu: option out of range (--drop-every: udp only, >= 1)\n");
    return 2;
  }

  uint32_t len = 0;
  uint8_t *blob = read_file(cfg_path, &len);
  if (!blob) {
    fprintf(stderr, "rths-emu: cannot read %s\n", cfg_path);
    return 2;
  }
  rths_lab *lab = NULL;
  const char *what = NULL;
  rths_status s = rths_lab_create(&lab, blob, len, &what);
  free(blob);
  if (s != RTHS_OK && what) {
    fprintf(stderr, "rths-emu: %s: %s (%s)\n", cfg_path, what, rths_status_str(s));
    return 2;
  }
  if (s != RTHS_OK) {
    fprintf(stderr, "rths-emu: emulator: %s\n", rths_status_str(s));
    return 1;
  }
  const double blob_rate = rths_lab_rate(lab);
  if (rate == 0.0) rate = blob_rate;
  if (fabs(rate - blob_rate) > 1e-6 * blob_rate) {
    fprintf(stderr, "rths-emu: --rate %.6g differs from the configuration's %.6g Hz\n", rate, blob_rate);
    rths_lab_destroy(lab);
    return 2;
  }

  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigaction(SIGTERM, &sa, NULL);
  sigaction(SIGINT, &sa, NULL);
  sa.sa_handler = on_hup;
  sigaction(SIGHUP, &sa, NULL);

  static stats st; /* the event log is large: not on the stack */
  memset(&st, 0, sizeof st);
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    if (sched_setaffinity(0, sizeof set, &set) != 0)
      fprintf(stderr, "rths-emu: warning: CPU affinity %d refused (%s)\n", cpu, strerror(errno));
  }
  st.mlock = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
  if (!st.mlock) fprintf(stderr, "rths-emu: warning: mlockall refused (%s)\n", strerror(errno));
  struct sched_param sp;
  memset(&sp, 0, sizeof sp);
  sp.sched_priority = prio;
  st.fifo = sched_setscheduler(0, SCHED_FIFO, &sp) == 0;
  if (!st.fifo)
    fprintf(stderr, "rths-emu: warning: SCHED_FIFO refused (%s): running without real-time priority\n",
            strerror(errno));

  const int rc = is_shm ? emu_run_shm(lab, io + 4, rate, wait_s, &st)
                        : emu_run_udp(lab, io + 4, wait_s, (uint32_t)drop_every, &st);
  if (rc != 0) {
    rths_lab_destroy(lab);
    return rc;
  }
  summary(stderr, &st, 0);
  if (stats_path) {
    FILE *f = fopen(stats_path, "w");
    if (f) {
      summary(f, &st, 1);
      fclose(f);
    } else {
      fprintf(stderr, "rths-emu: cannot write %s\n", stats_path);
    }
  }
  rths_lab_destroy(lab);
  return 0;
}
