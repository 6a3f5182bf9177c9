/* target_check.c -- `rths-target --check`: is this PC fit for the configured rate?
 *
 * A readiness report a lab runs before trusting a target PC (docs/target-pc.md
 * "Readiness check"). Every line is PASS, WARN or FAIL with the fix:
 *   kernel        PREEMPT_RT or not (uname -v, /sys/kernel/realtime)
 *   machine       bare metal or a hypervisor (CPUID hypervisor flag)
 *   rt-cpu        the CPU the RT thread will use (--cpu / RTHS_CPU) exists
 *   isolation     that CPU is in isolcpus (/sys/devices/system/cpu/isolated) and nohz_full
 *   governor      cpufreq governor of that CPU (performance wanted)
 *   c-states      idle states deeper than the period's budget enabled on that CPU
 *   clocksource   tsc wanted (hpet/acpi_pm are slow to read; kvm-clock is a VM's)
 *   rt-throttle   kernel.sched_rt_runtime_us
 *   sched-fifo    SCHED_FIFO at the configured priority permitted (tried, not guessed)
 *   mlock         mlockall(MCL_CURRENT | MCL_FUTURE) permitted (tried, then undone)
 *   irq-affinity  device interrupts that may land on that CPU (/proc/irq/N/smp_affinity_list)
 *   latency       its own loop, like cyclictest: clock_nanosleep(TIMER_ABSTIME) on an
 *                 absolute grid at the rate, SCHED_FIFO + mlock + pinned when permitted;
 *                 wake-up latency = wake time - deadline, histogram 0.1 us bins to 10 ms
 *
 * Settings come from the service's configuration file (RTHS_RATE, RTHS_CPU,
 * RTHS_RT_PRIORITY in /etc/rths/rths-target.conf, or --config FILE), command-line
 * options override. Exit 0: no FAIL (WARN allowed), 1: at least one FAIL, 2: usage.
 * This is start-up code of the application, not the tick: it may allocate and call
 * the system freely (but does not need to: everything is static). */
#include <ctype.h>
#include <stdarg.h>
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/utsname.h>
#include <time.h>
#include <unistd.h>

#include "target.h"
#include "target_check.h"

#define CHK_CONFIG_DEFAULT "/etc/rths/rths-target.conf"
#define CHK_BIN_NS 100                   /* histogram bin width, ns */
#define CHK_BINS 100000u                 /* 0.1 us bins up to 10 ms; above: overflow */
#define CHK_SECONDS_DEFAULT 10.0
#define CHK_SECONDS_MAX 3600.0
#define CHK_PASS_FRACTION 0.25           /* latency PASS: max < 25 % of the period */

typedef enum { CHK_PASS = 0, CHK_WARN = 1, CHK_FAIL = 2 } chk_level;
static const char *const k_level[] = {"PASS", "WARN", "FAIL"};

typedef struct {
  double rate_hz;
  int cpu;          /* -1: none chosen */
  int rt_prio;
  double seconds;
  const char *config;
  int config_read;  /* 1 read, 0 absent, -1 unreadable */
} chk_opts;

static unsigned g_count[3];
static uint32_t g_hist[CHK_BINS];  /* wake-up latency histogram (static: ~400 KB) */

static void line(chk_level lv, const char *item, const char *fix, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

static void line(chk_level lv, const char *item, const char *fix, const char *fmt, ...) {
  char msg[768];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  printf("%s  %-13s %s\n", k_level[lv], item, msg);
  if (fix && lv != CHK_PASS) printf("      %-13s fix: %s\n", "", fix);
  g_count[lv]++;
}

/* first line of a file, trailing white space removed; 0 ok */
static int read_line(const char *path, char *buf, size_t n) {
  FILE *f = fopen(path, "r");
  if (!f) return -1;
  if (!fgets(buf, (int)n, f)) buf[0] = 0;
  fclose(f);
  size_t len = strcspn(buf, "\n");
  while (len && isspace((unsigned char)buf[len - 1])) --len;
  buf[len] = 0;
  return 0;
}

/* is CPU `cpu` in a kernel cpu list ("0-2,5,7-8")? */
static int in_cpulist(const char *list, int cpu) {
  const char *p = list;
  while (*p) {
    while (*p == ',' || isspace((unsigned char)*p)) ++p;
    if (!isdigit((unsigned char)*p)) break;
    char *end;
    const long a = strtol(p, &end, 10);
    long b = a;
    p = end;
    if (*p == '-') {
      b = strtol(p + 1, &end, 10);
      p = end;
    }
    if (cpu >= a && cpu <= b) return 1;
  }
  return 0;
}

static int hypervisor_present(void) {
  FILE *f = fopen("/proc/cpuinfo", "r");
  if (!f) return 0;
  char buf[4096];
  int hv = 0;
  while (!hv && fgets(buf, sizeof buf, f))
    if (!strncmp(buf, "flags", 5) && strstr(buf, " hypervisor")) hv = 1;
  fclose(f);
  return hv;
}

/* ---- configuration file (systemd EnvironmentFile syntax: KEY=VALUE, # comments) ---- */
static void strip_quotes(char *v) {
  size_t n = strlen(v);
  while (n && isspace((unsigned char)v[n - 1])) v[--n] = 0;
  if (n >= 2 && (v[0] == '"' || v[0] == '\'') && v[n - 1] == v[0]) {
    memmove(v, v + 1, n - 2);
    v[n - 2] = 0;
  }
}

/* 0 ok, 1 absent, -1 bad value (printed) */
static int read_config(chk_opts *o, int have_rate, int have_cpu, int have_prio) {
  FILE *f = fopen(o->config, "r");
  if (!f) return 1;
  char buf[512];
  int lineno = 0, bad = 0;
  while (fgets(buf, sizeof buf, f)) {
    ++lineno;
    char *s = buf;
    while (isspace((unsigned char)*s)) ++s;
    if (!*s || *s == '#' || *s == ';') continue;
    char *eq = strchr(s, '=');
    if (!eq) continue;
    *eq = 0;
    char *v = eq + 1;
    strip_quotes(v);
    char *end = NULL;
    if (!strcmp(s, "RTHS_RATE") && !have_rate) {
      o->rate_hz = strtod(v, &end);
      if (*end || !(o->rate_hz >= 256.0 && o->rate_hz <= 20000.0)) {
        fprintf(stderr, "rths-target: %s:%d: RTHS_RATE=%s: need a number in [256, 20000] Hz\n", o->config, lineno, v);
        bad = 1;
      }
    } else if (!strcmp(s, "RTHS_CPU") && !have_cpu) {
      const long c = strtol(v, &end, 10);
      if (*end || c < 0 || c >= CPU_SETSIZE) {
        fprintf(stderr, "rths-target: %s:%d: RTHS_CPU=%s: need a CPU number\n", o->config, lineno, v);
        bad = 1;
      } else {
        o->cpu = (int)c;
      }
    } else if (!strcmp(s, "RTHS_RT_PRIORITY") && !have_prio) {
      const long p = strtol(v, &end, 10);
      if (*end || p < 1 || p > 99) {
        fprintf(stderr, "rths-target: %s:%d: RTHS_RT_PRIORITY=%s: need [1, 99]\n", o->config, lineno, v);
        bad = 1;
      } else {
        o->rt_prio = (int)p;
      }
    }
  }
  fclose(f);
  return bad ? -1 : 0;
}

/* the options of a normal run that take a value: accepted and ignored by --check, so
 * that --check can be appended to the service's command line */
static const char *const k_run_opts[] = {"--lcm-url", "--io", "--hold-timeout", "--host-timeout", "--host-policy", "--key"};

static int parse(chk_opts *o, int argc, char **argv) {
  o->rate_hz = TGT_DEFAULT_RATE;
  o->cpu = -1;
  o->rt_prio = TGT_DEFAULT_PRIO;
  o->seconds = CHK_SECONDS_DEFAULT;
  o->config = NULL;
  int have_rate = 0, have_cpu = 0, have_prio = 0;
  for (int k = 1; k < argc; ++k) {
    const char *a = argv[k];
    if (!strcmp(a, "--check")) continue;
    const char *v = k + 1 < argc ? argv[k + 1] : NULL;
    char *end = NULL;
    if (!v) {
      fprintf(stderr, "rths-target: %s: missing value or unknown option\n", a);
      return -1;
    }
    ++k;
    if (!strcmp(a, "--rate")) {
      o->rate_hz = strtod(v, &end);
      have_rate = 1;
      if (*end || !(o->rate_hz >= 256.0 && o->rate_hz <= 20000.0)) {
        fprintf(stderr, "rths-target: --rate %s: need a number in [256, 20000] Hz\n", v);
        return -1;
      }
    } else if (!strcmp(a, "--cpu")) {
      const long c = strtol(v, &end, 10);
      if (*end || c < 0 || c >= CPU_SETSIZE) {
        fprintf(stderr, "rths-target: --cpu %s: need a CPU number\n", v);
        return -1;
      }
      o->cpu = (int)c;
      have_cpu = 1;
    } else if (!strcmp(a, "--rt-priority")) {
      const long p = strtol(v, &end, 10);
      if (*end || p < 1 || p > 99) {
        fprintf(stderr, "rths-target: --rt-priority %s: need [1, 99]\n", v);
        return -1;
      }
      o->rt_prio = (int)p;
      have_prio = 1;
    } else if (!strcmp(a, "--check-seconds")) {
      o->seconds = strtod(v, &end);
      if (*end || !(o->seconds >= 0.1 && o->seconds <= CHK_SECONDS_MAX)) {
        fprintf(stderr, "rths-target: --check-seconds %s: need [0.1, 3600] s\n", v);
        return -1;
      }
    } else if (!strcmp(a, "--config")) {
      o->config = v;
    } else {
      size_t j = 0;
      while (j < sizeof k_run_opts / sizeof k_run_opts[0] && strcmp(a, k_run_opts[j])) ++j;
      if (j == sizeof k_run_opts / sizeof k_run_opts[0]) {
        fprintf(stderr, "rths-target: unknown option %s (see --help)\n", a);
        return -1;
      }
    }
  }
  const int explicit_config = o->config != NULL;
  if (!o->config) o->config = CHK_CONFIG_DEFAULT;
  const int r = read_config(o, have_rate, have_cpu, have_prio);
  if (r < 0) return -1;
  if (r == 1 && explicit_config) {
    fprintf(stderr, "rths-target: --config %s: %s\n", o->config, strerror(errno));
    return -1;
  }
  o->config_read = r == 0;
  return 0;
}

/* ---- the individual checks ---- */
static void check_kernel(void) {
  struct utsname u;
  uname(&u);
  char rt[16] = "";
  const int sys_rt = read_line("/sys/kernel/realtime", rt, sizeof rt) == 0 && rt[0] == '1';
  if (sys_rt || strstr(u.version, "PREEMPT_RT"))
    line(CHK_PASS, "kernel", NULL, "%s: PREEMPT_RT (%s)", u.release, u.version);
  else
    line(CHK_FAIL, "kernel", "apt install linux-image-rt-amd64, reboot into it; `uname -v` then shows PREEMPT_RT",
         "%s: not a PREEMPT_RT kernel (%s): wake-ups of milliseconds are to be expected", u.release, u.version);
}

static void check_machine(void) {
  if (hypervisor_present())
    line(CHK_WARN, "machine", "run the target on bare metal (or pin the VM's vCPUs on a real-time host)",
         "virtual machine (CPUID hypervisor flag): latencies below are the hypervisor's");
  else
    line(CHK_PASS, "machine", NULL, "bare metal (no hypervisor flag)");
}

static int check_cpu(const chk_opts *o) {
  const long n = sysconf(_SC_NPROCESSORS_CONF);
  if (o->cpu < 0) {
    line(CHK_WARN, "rt-cpu", "choose the isolated CPU: RTHS_CPU=N in /etc/rths/rths-target.conf (or --cpu N)",
         "no CPU chosen: the RT thread is not pinned (%ld CPUs)", n);
    return 0;
  }
  if (o->cpu >= n) {
    line(CHK_FAIL, "rt-cpu", "RTHS_CPU / --cpu must name an existing CPU (0 .. nproc-1)",
         "CPU %d does not exist (%ld CPUs)", o->cpu, n);
    return 0;
  }
  line(CHK_PASS, "rt-cpu", NULL, "CPU %d of %ld", o->cpu, n);
  return 1;
}

static void check_isolation(const chk_opts *o, int cpu_ok) {
  char iso[512] = "", nohz[512] = "";
  read_line("/sys/devices/system/cpu/isolated", iso, sizeof iso);
  const int have_nohz = read_line("/sys/devices/system/cpu/nohz_full", nohz, sizeof nohz) == 0;
  char fix[256];
  const int c = cpu_ok ? o->cpu : (int)sysconf(_SC_NPROCESSORS_CONF) - 1;
  snprintf(fix, sizeof fix,
           "kernel command line isolcpus=%d nohz_full=%d rcu_nocbs=%d irqaffinity=<the other CPUs>, then RTHS_CPU=%d",
           c, c, c, c);
  if (!cpu_ok) {
    line(CHK_WARN, "isolation", fix, "isolated CPUs: %s", iso[0] ? iso : "none");
    return;
  }
  if (!in_cpulist(iso, o->cpu)) {
    line(CHK_WARN, "isolation", fix, "CPU %d is not isolated (isolated: %s): the scheduler puts other tasks on it",
         o->cpu, iso[0] ? iso : "none");
    return;
  }
  if (!have_nohz || !in_cpulist(nohz, o->cpu))
    line(CHK_WARN, "isolation", fix, "CPU %d isolated, but not nohz_full (%s): the periodic tick still runs there",
         o->cpu, have_nohz && nohz[0] ? nohz : "none");
  else
    line(CHK_PASS, "isolation", NULL, "CPU %d isolated and nohz_full (isolated: %s)", o->cpu, iso);
}

static void check_governor(const chk_opts *o) {
  const int c = o->cpu >= 0 ? o->cpu : 0;
  char path[128], gov[64];
  snprintf(path, sizeof path, "/sys/devices/system/cpu/cpu%d/cpufreq/scaling_governor", c);
  if (read_line(path, gov, sizeof gov) != 0) {
    line(CHK_WARN, "governor", "check in the BIOS that frequency scaling and turbo are off (no cpufreq driver to ask)",
         "CPU %d: no cpufreq interface (a VM, or frequency under firmware control)", c);
    return;
  }
  if (!strcmp(gov, "performance"))
    line(CHK_PASS, "governor", NULL, "CPU %d: performance", c);
  else
    line(CHK_WARN, "governor",
         "cpupower frequency-set -g performance (Debian linux-cpupower), or echo performance > "
         "/sys/devices/system/cpu/cpu*/cpufreq/scaling_governor",
         "CPU %d: %s: the clock changes under load, ticks take longer after idle", c, gov);
}

static void check_cstates(const chk_opts *o) {
  const int c = o->cpu >= 0 ? o->cpu : 0;
  const double budget_us = 0.05e6 / o->rate_hz; /* 5 % of the period */
  char dir[128];
  snprintf(dir, sizeof dir, "/sys/devices/system/cpu/cpu%d/cpuidle", c);
  DIR *d = opendir(dir);
  if (!d) {
    line(CHK_PASS, "c-states", NULL, "CPU %d: no cpuidle states exposed (idle=poll, or none)", c);
    return;
  }
  char deep[256] = "";
  long worst = 0;
  struct dirent *e;
  while ((e = readdir(d)) != NULL) {
    if (strncmp(e->d_name, "state", 5)) continue;
    char p[512], v[64], name[64] = "?";
    snprintf(p, sizeof p, "%s/%s/disable", dir, e->d_name);
    if (read_line(p, v, sizeof v) == 0 && v[0] == '1') continue;
    snprintf(p, sizeof p, "%s/%s/latency", dir, e->d_name);
    if (read_line(p, v, sizeof v) != 0) continue;
    const long lat = atol(v);
    snprintf(p, sizeof p, "%s/%s/name", dir, e->d_name);
    read_line(p, name, sizeof name);
    if ((double)lat > budget_us) {
      const size_t n = strlen(deep);
      snprintf(deep + n, sizeof deep - n, "%s%s (%ld us)", n ? ", " : "", name, lat);
      if (lat > worst) worst = lat;
    }
  }
  closedir(d);
  if (!deep[0])
    line(CHK_PASS, "c-states", NULL, "CPU %d: no enabled idle state exits slower than %.1f us (5 %% of the period)",
         c, budget_us);
  else
    line(CHK_WARN, "c-states",
         "disable deep C-states in the BIOS, or boot with intel_idle.max_cstate=1 processor.max_cstate=1",
         "CPU %d: enabled idle states slower than %.1f us to exit: %s", c, budget_us, deep);
}

static void check_clocksource(void) {
  char cs[64] = "", avail[256] = "";
  if (read_line("/sys/devices/system/clocksource/clocksource0/current_clocksource", cs, sizeof cs) != 0) {
    line(CHK_WARN, "clocksource", "mount /sys (the check reads /sys/devices/system/clocksource)", "unknown (no /sys)");
    return;
  }
  read_line("/sys/devices/system/clocksource/clocksource0/available_clocksource", avail, sizeof avail);
  if (!strcmp(cs, "tsc"))
    line(CHK_PASS, "clocksource", NULL, "tsc (available: %s)", avail);
  else if (!strcmp(cs, "kvm-clock") || !strcmp(cs, "hyperv_clocksource_tsc_page") || !strcmp(cs, "xen"))
    line(CHK_WARN, "clocksource", "on bare metal the kernel picks tsc; in a VM use an invariant-TSC host",
         "%s: a hypervisor's clock (available: %s)", cs, avail);
  else
    line(CHK_WARN, "clocksource",
         "enable a stable/invariant TSC in the BIOS, boot with tsc=reliable; "
         "echo tsc > /sys/devices/system/clocksource/clocksource0/current_clocksource",
         "%s: slower to read than tsc (available: %s)", cs, avail);
}

static void check_throttle(void) {
  char v[64];
  if (read_line("/proc/sys/kernel/sched_rt_runtime_us", v, sizeof v) != 0) return;
  const long r = atol(v);
  if (r < 0)
    line(CHK_PASS, "rt-throttle", NULL, "kernel.sched_rt_runtime_us = -1 (no RT throttling)");
  else
    line(CHK_PASS, "rt-throttle", NULL,
         "kernel.sched_rt_runtime_us = %ld: a runaway RT thread leaves %.0f %% of each second to others",
         r, 100.0 - (double)r / 1e4);
}

typedef struct {
  int prio;
  int err;
} fifo_try;

static void *try_fifo(void *arg) {
  fifo_try *f = (fifo_try *)arg;
  struct sched_param sp;
  memset(&sp, 0, sizeof sp);
  sp.sched_priority = f->prio;
  f->err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  return NULL;
}

static const char *rlim_str(rlim_t v, char *buf, size_t n) {
  if (v == RLIM_INFINITY) snprintf(buf, n, "unlimited");
  else snprintf(buf, n, "%llu", (unsigned long long)v);
  return buf;
}

static int check_fifo(const chk_opts *o) {
  fifo_try f = {o->rt_prio, 0};
  pthread_t th;
  if (pthread_create(&th, NULL, try_fifo, &f) != 0) {
    line(CHK_FAIL, "sched-fifo", "see the system log", "cannot start a test thread");
    return 0;
  }
  pthread_join(th, NULL);
  struct rlimit rl;
  getrlimit(RLIMIT_RTPRIO, &rl);
  char b[32];
  if (f.err == 0) {
    line(CHK_PASS, "sched-fifo", NULL, "SCHED_FIFO priority %d permitted (uid %d, RLIMIT_RTPRIO %s)", o->rt_prio,
         (int)getuid(), rlim_str(rl.rlim_cur, b, sizeof b));
    return 1;
  }
  line(CHK_FAIL, "sched-fifo",
       "the packaged service has LimitRTPRIO=99; by hand: run as root, or `@rths - rtprio 99` in "
       "/etc/security/limits.d/ for a login shell",
       "SCHED_FIFO priority %d refused (%s; uid %d, RLIMIT_RTPRIO %s)", o->rt_prio, strerror(f.err), (int)getuid(),
       rlim_str(rl.rlim_cur, b, sizeof b));
  return 0;
}

static int check_mlock(void) {
  struct rlimit rl;
  getrlimit(RLIMIT_MEMLOCK, &rl);
  char b[32];
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    munlockall();
    line(CHK_PASS, "mlock", NULL, "mlockall(MCL_CURRENT | MCL_FUTURE) permitted (RLIMIT_MEMLOCK %s)",
         rlim_str(rl.rlim_cur, b, sizeof b));
    return 1;
  }
  const int e = errno;
  line(CHK_FAIL, "mlock",
       "the packaged service has LimitMEMLOCK=infinity; by hand: run as root, or `@rths - memlock unlimited` in "
       "/etc/security/limits.d/ for a login shell",
       "mlockall refused (%s; RLIMIT_MEMLOCK %s): the RT thread may page", strerror(e),
       rlim_str(rl.rlim_cur, b, sizeof b));
  return 0;
}

static void check_irqs(const chk_opts *o, int cpu_ok) {
  if (!cpu_ok) {
    line(CHK_WARN, "irq-affinity", "choose the RT CPU (RTHS_CPU / --cpu), then rerun",
         "no RT CPU chosen: not checked");
    return;
  }
  DIR *d = opendir("/proc/irq");
  if (!d) {
    line(CHK_WARN, "irq-affinity", "mount /proc (the check reads /proc/irq)", "unknown (no /proc/irq)");
    return;
  }
  char list[400] = "";
  unsigned n_on = 0, n_all = 0;
  struct dirent *e;
  while ((e = readdir(d)) != NULL) {
    if (!isdigit((unsigned char)e->d_name[0])) continue;
    char p[512], v[256];
    /* effective affinity where the kernel reports it (where the IRQ really goes), else the mask */
    snprintf(p, sizeof p, "/proc/irq/%s/effective_affinity_list", e->d_name);
    if (read_line(p, v, sizeof v) != 0 || !v[0]) {
      snprintf(p, sizeof p, "/proc/irq/%s/smp_affinity_list", e->d_name);
      if (read_line(p, v, sizeof v) != 0) continue;
    }
    ++n_all;
    if (in_cpulist(v, o->cpu)) {
      ++n_on;
      const size_t n = strlen(list);
      if (n < sizeof list - 16) snprintf(list + n, sizeof list - n, "%s%s", n ? " " : "", e->d_name);
    }
  }
  closedir(d);
  char fix[256];
  snprintf(fix, sizeof fix,
           "irqaffinity=<other CPUs> on the kernel command line, or echo <other CPUs> > "
           "/proc/irq/N/smp_affinity_list; stop irqbalance or set IRQBALANCE_BANNED_CPULIST=%d",
           o->cpu);
  if (n_on == 0)
    line(CHK_PASS, "irq-affinity", NULL, "none of %u IRQs may interrupt CPU %d", n_all, o->cpu);
  else
    line(CHK_WARN, "irq-affinity", fix, "%u of %u IRQs may interrupt CPU %d: %s", n_on, n_all, o->cpu, list);
}

/* ---- the latency loop ---- */
typedef struct {
  const chk_opts *o;
  int fifo, pinned;
  uint64_t n, missed, overflow, max_ns, sum_ns;
} lat_run;

static void ts_add(struct timespec *ts, int64_t ns) {
  ts->tv_nsec += ns;
  while (ts->tv_nsec >= 1000000000L) {
    ts->tv_nsec -= 1000000000L;
    ts->tv_sec++;
  }
}

static int64_t ts_ns(const struct timespec *ts) { return (int64_t)ts->tv_sec * 1000000000LL + ts->tv_nsec; }

static void *lat_main(void *arg) {
  lat_run *r = (lat_run *)arg;
  const chk_opts *o = r->o;
  struct sched_param sp;
  memset(&sp, 0, sizeof sp);
  sp.sched_priority = o->rt_prio;
  r->fifo = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
  if (o->cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(o->cpu, &set);
    r->pinned = pthread_setaffinity_np(pthread_self(), sizeof set, &set) == 0;
  }
  const int64_t period = (int64_t)(1e9 / o->rate_hz + 0.5);
  const uint64_t want = (uint64_t)(o->seconds * o->rate_hz + 0.5);
  struct timespec next, now;
  clock_gettime(CLOCK_MONOTONIC, &next);
  ts_add(&next, period);
  while (r->n + r->missed < want) {
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL) == EINTR) {}
    clock_gettime(CLOCK_MONOTONIC, &now);
    int64_t w = ts_ns(&now) - ts_ns(&next);
    if (w < 0) w = 0;
    const uint64_t b = (uint64_t)w / CHK_BIN_NS;
    if (b < CHK_BINS) g_hist[b]++;
    else r->overflow++;
    if ((uint64_t)w > r->max_ns) r->max_ns = (uint64_t)w;
    r->sum_ns += (uint64_t)w;
    r->n++;
    ts_add(&next, period);
    /* a wake-up later than the next deadline: the periods in between are missed,
     * skipped as rths-target does (no burst of catch-up wake-ups) */
    while (ts_ns(&next) <= ts_ns(&now)) {
      ts_add(&next, period);
      r->missed++;
    }
  }
  return NULL;
}

/* smallest latency (us, bin upper edge) with at least q of the samples at or below it */
static double percentile_us(const lat_run *r, double q) {
  const uint64_t need = (uint64_t)ceil(q * (double)r->n);
  uint64_t acc = 0;
  for (uint32_t b = 0; b < CHK_BINS; ++b) {
    acc += g_hist[b];
    if (acc >= need && need > 0) return (double)(b + 1u) * CHK_BIN_NS / 1e3;
  }
  return (double)r->max_ns / 1e3;
}

static void check_latency(const chk_opts *o) {
  static lat_run r; /* zeroed */
  memset(g_hist, 0, sizeof g_hist);
  memset(&r, 0, sizeof r);
  r.o = o;
  const int locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  pthread_t th;
  const int e = pthread_create(&th, &attr, lat_main, &r);
  pthread_attr_destroy(&attr);
  if (e != 0) {
    line(CHK_FAIL, "latency", "see the system log", "cannot start the measuring thread (%s)", strerror(e));
    return;
  }
  pthread_join(th, NULL);
  if (locked) munlockall();
  const double period_us = 1e6 / o->rate_hz;
  const double p50 = percentile_us(&r, 0.50), p99 = percentile_us(&r, 0.99), p999 = percentile_us(&r, 0.999);
  const double mx = (double)r.max_ns / 1e3;
  char how[160];
  snprintf(how, sizeof how, "%s, %s, %s", r.fifo ? "SCHED_FIFO" : "SCHED_OTHER (FIFO refused)",
           locked ? "mlocked" : "not mlocked",
           o->cpu < 0 ? "not pinned" : (r.pinned ? "pinned" : "pinning refused"));
  printf("      %-13s %.6g Hz (period %.1f us) for %.3g s, %s: %llu wake-ups, %llu periods missed\n", "", o->rate_hz,
         period_us, o->seconds, how, (unsigned long long)r.n, (unsigned long long)r.missed);
  /* the histogram: counts per latency band, us */
  static const double edges[] = {0, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000};
  const size_t ne = sizeof edges / sizeof edges[0];
  for (size_t k = 0; k < ne; ++k) {
    const uint64_t lo = (uint64_t)(edges[k] * 1e3 / CHK_BIN_NS);
    const uint64_t hi = k + 1 < ne ? (uint64_t)(edges[k + 1] * 1e3 / CHK_BIN_NS) : CHK_BINS;
    uint64_t c = 0;
    for (uint64_t b = lo; b < hi; ++b) c += g_hist[b];
    if (k + 1 == ne) c += r.overflow;
    char band[32];
    if (k + 1 < ne) snprintf(band, sizeof band, "[%g, %g) us", edges[k], edges[k + 1]);
    else snprintf(band, sizeof band, "[%g, inf) us", edges[k]);
    const double frac = r.n ? (double)c / (double)r.n : 0.0;
    int bar = (int)(frac * 40.0 + 0.999);
    if (c == 0) bar = 0;
    char bars[41];
    memset(bars, '#', (size_t)bar);
    bars[bar] = 0;
    printf("      %-13s hist %-16s %8llu %-40s\n", "", band, (unsigned long long)c, bars);
  }
  printf("      %-13s wake-up latency us: p50 %.1f  p99 %.1f  p99.9 %.1f  max %.1f  mean %.1f\n", "", p50, p99, p999,
         mx, r.n ? (double)r.sum_ns / (double)r.n / 1e3 : 0.0);
  const char *fix = "see the lines above: PREEMPT_RT kernel, an isolated CPU (RTHS_CPU), performance governor, "
                    "no deep C-states, IRQs off that CPU; then rerun with a longer --check-seconds";
  if (mx < CHK_PASS_FRACTION * period_us && r.missed == 0)
    line(CHK_PASS, "latency", NULL, "max %.1f us < %.0f %% of the %.1f us period", mx, 100 * CHK_PASS_FRACTION,
         period_us);
  else if (mx < period_us && r.missed == 0)
    line(CHK_WARN, "latency", fix, "max %.1f us: more than %.0f %% of the %.1f us period (little room for the tick)",
         mx, 100 * CHK_PASS_FRACTION, period_us);
  else
    line(CHK_FAIL, "latency", fix, "max %.1f us >= the %.1f us period: %llu periods missed in %.3g s (overruns)", mx,
         period_us, (unsigned long long)r.missed, o->seconds);
}

int tgt_check_main(int argc, char **argv) {
  chk_opts o;
  memset(&o, 0, sizeof o);
  if (parse(&o, argc, argv) != 0) return 2;
  memset(g_count, 0, sizeof g_count);
  printf("rths-target %s --check: is this PC fit for %.6g Hz (period %.1f us)?\n", tgt_version(), o.rate_hz,
         1e6 / o.rate_hz);
  printf("      %-13s %s%s; RT CPU %d, SCHED_FIFO priority %d\n", "settings", o.config,
         o.config_read ? "" : " (absent: defaults and options)", o.cpu, o.rt_prio);
  fflush(stdout);
  check_kernel();
  check_machine();
  const int cpu_ok = check_cpu(&o);
  check_isolation(&o, cpu_ok);
  check_governor(&o);
  check_cstates(&o);
  check_clocksource();
  check_throttle();
  check_fifo(&o);
  check_mlock();
  check_irqs(&o, cpu_ok);
  fflush(stdout);
  check_latency(&o);
  printf("summary: %u PASS, %u WARN, %u FAIL: %s\n", g_count[CHK_PASS], g_count[CHK_WARN], g_count[CHK_FAIL],
         g_count[CHK_FAIL] ? "NOT READY for real-time runs"
                           : (g_count[CHK_WARN] ? "usable, see the warnings" : "ready"));
  return g_count[CHK_FAIL] ? 1 : 0;
}
