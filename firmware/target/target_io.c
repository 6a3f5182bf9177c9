/* target_io.c -- I/O backends selectable with --io.  The backends themselves live below
 * the application: the core's rths_hal implementations (firmware/src/hal/), their
 * system calls in librthsposix (firmware/src/posix/), the emulated laboratory in
 * librthssil (hil/include/rths_lab.h).  This file parses the spec and opens them.
 *   loopback     in-process: measured displacement = last command, force = 0
 *   shm:NAME     POSIX shared memory (rths/hal_shm.h), peer = rths-emu or lab I/O
 *   emu:BLOB     the emulated laboratory in-process (the SIL runner's backend, driven
 *                by the real-time loop): built from BLOB's emulator records
 *   udp:HOST:PORT[,local=PORT][,watchdog_ms=MS][,deadline_us=US]
 *                a servo controller over UDP (rths/hal_udp.h), peer = rths-emu --io udp
 *                or the lab's controller speaking the layout of docs/lab-io.md */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rths/config_blob.h" /* RTHS_BLOB_MAX */
#include "rths/hal_loopback.h"
#include "rths/hal_shm.h"
#include "rths/hal_udp.h"
#include "rths_lab.h"
#include "target.h"

/* ---- loopback ---- */
static rths_hal_loopback g_loop;

static int open_loopback(tgt *t, const char *arg) {
  (void)arg;
  return rths_hal_loopback_attach(&g_loop, &t->hal) == RTHS_OK ? 0 : -1;
}

/* ---- shared memory ---- */
static rths_hal_shm g_shm;
static rths_shm_region *g_region;
static char g_shm_name[256];

static int open_shm(tgt *t, const char *arg) {
  if (!arg || !arg[0]) {
    fprintf(stderr, "rths-target: --io shm:NAME needs a name\n");
    return -1;
  }
  snprintf(g_shm_name, sizeof g_shm_name, "%s%s", arg[0] == '/' ? "" : "/", arg);
  rths_status s = rths_shm_map(g_shm_name, &g_region);
  if (s == RTHS_OK) s = rths_hal_shm_attach(&g_shm, g_region, &t->hal);
  if (s != RTHS_OK) {
    fprintf(stderr, "rths-target: --io shm:%s: %s\n", arg, rths_status_str(s));
    return -1;
  }
  t->hal.name = g_shm_name;
  return 0;
}

static void close_shm(tgt *t) {
  (void)t;
  rths_shm_unmap(g_region);
  g_region = NULL;
}

/* ---- the emulated laboratory, in-process ---- */
static rths_lab *g_lab;
static char g_emu_name[256];

static uint8_t *read_blob(const char *path, uint32_t *len) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  uint8_t *buf = NULL;
  if (fseek(f, 0, SEEK_END) == 0) {
    const long n = ftell(f);
    if (n > 0 && n <= (long)RTHS_BLOB_MAX && fseek(f, 0, SEEK_SET) == 0) {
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

static int open_emu(tgt *t, const char *arg) {
  if (!arg || !arg[0]) {
    fprintf(stderr, "rths-target: --io emu:BLOB needs a configuration blob (rths compile TEST.toml BLOB)\n");
    return -1;
  }
  uint32_t len = 0;
  uint8_t *blob = read_blob(arg, &len);
  if (!blob) {
    fprintf(stderr, "rths-target: --io emu:%s: cannot read the file (a configuration blob of at most %u bytes)\n",
            arg, (unsigned)RTHS_BLOB_MAX);
    return -1;
  }
  const char *what = NULL;
  const rths_status s = rths_lab_create(&g_lab, blob, len, &what);
  free(blob);
  if (s != RTHS_OK) {
    fprintf(stderr, "rths-target: --io emu:%s: %s (%s)%s\n", arg, what ? what : "emulator",
            rths_status_str(s),
            s == RTHS_E_LINK_DECODE || s == RTHS_E_LINK_CHECKSUM
                ? "; a test description must be compiled first: rths compile TEST.toml BLOB"
                : "");
    return -1;
  }
  const double r = rths_lab_rate(g_lab);
  if (r < t->rate_hz * (1.0 - 1e-9) || r > t->rate_hz * (1.0 + 1e-9)) {
    fprintf(stderr, "rths-target: --io emu:%s: the configuration's rate %.6g Hz differs from --rate %.6g\n",
            arg, r, t->rate_hz);
    rths_lab_destroy(g_lab);
    g_lab = NULL;
    return -1;
  }
  rths_lab_hal(g_lab, &t->hal);
  snprintf(g_emu_name, sizeof g_emu_name, "emu:%s", arg);
  t->hal.name = g_emu_name;
  return 0;
}

static void close_emu(tgt *t) {
  (void)t;
  rths_lab_destroy(g_lab);
  g_lab = NULL;
}

/* ---- UDP servo controller ---- */
static rths_udp_sock g_sock;
static rths_hal_udp g_udp;
static char g_udp_name[300];

static int open_udp(tgt *t, const char *arg) {
  char spec[280], host[256];
  uint16_t port = 0;
  long local = 0;
  double wd_ms = RTHS_UDP_WATCHDOG_PERIODS * 1e3 / t->rate_hz;
  double dl_us = 0.5e6 / t->rate_hz; /* reply deadline: half a period after the send */
  if (!arg || strlen(arg) >= sizeof spec) {
    fprintf(stderr, "rths-target: --io udp:HOST:PORT[,local=PORT][,watchdog_ms=MS][,deadline_us=US]\n");
    return -1;
  }
  strcpy(spec, arg);
  char *opt = strchr(spec, ',');
  if (opt) *opt++ = 0;
  while (opt && *opt) {
    char *next = strchr(opt, ',');
    if (next) *next++ = 0;
    char *end = NULL;
    if (!strncmp(opt, "local=", 6)) {
      local = strtol(opt + 6, &end, 10);
      if (*end || local < 1 || local > 65535) {
        fprintf(stderr, "rths-target: --io udp: local=%s: need a port 1..65535\n", opt + 6);
        return -1;
      }
    } else if (!strncmp(opt, "watchdog_ms=", 12)) {
      wd_ms = strtod(opt + 12, &end);
      if (*end || !(wd_ms >= 0.1 && wd_ms <= 10000.0)) {
        fprintf(stderr, "rths-target: --io udp: watchdog_ms=%s: need [0.1, 10000] ms\n", opt + 12);
        return -1;
      }
    } else if (!strncmp(opt, "deadline_us=", 12)) {
      dl_us = strtod(opt + 12, &end);
      if (*end || !(dl_us >= 0.0 && dl_us <= 1e6 / t->rate_hz)) {
        fprintf(stderr, "rths-target: --io udp: deadline_us=%s: need [0, one period = %.0f] us\n",
                opt + 12, 1e6 / t->rate_hz);
        return -1;
      }
    } else {
      fprintf(stderr, "rths-target: --io udp: unknown option '%s' (local=PORT, watchdog_ms=MS, deadline_us=US)\n", opt);
      return -1;
    }
    opt = next;
  }
  if (rths_udp_parse(spec, host, sizeof host, &port) != 0) {
    fprintf(stderr, "rths-target: --io udp:%s: need HOST:PORT (port 1..65535)\n", arg);
    return -1;
  }
  rths_status s = rths_udp_open(&g_sock, host, port, (uint16_t)local);
  rths_udp_io io;
  rths_udp_sock_io(&g_sock, &io);
  if (s == RTHS_OK) s = rths_hal_udp_attach(&g_udp, &io, (uint32_t)(wd_ms * 1e3 + 0.5),
                                            (uint32_t)(dl_us + 0.5), &t->hal);
  if (s != RTHS_OK) {
    fprintf(stderr, "rths-target: --io udp:%s: %s\n", arg, rths_status_str(s));
    rths_udp_close(&g_sock);
    return -1;
  }
  snprintf(g_udp_name, sizeof g_udp_name, "udp:%s:%u", host, (unsigned)port);
  t->hal.name = g_udp_name;
  fprintf(stderr, "rths-target: udp: watchdog %.3g ms, reply deadline %.0f us, receive buffer %u bytes%s\n",
          wd_ms, dl_us, (unsigned)g_sock.rcvbuf,
          g_sock.rcvbuf < RTHS_UDP_SOCKBUF ? " (less than asked: raise net.core.rmem_max)" : "");
  return 0;
}

static void close_udp(tgt *t) {
  (void)t;
  rths_udp_close(&g_sock);
}

/* at exit (the RT thread has stopped): the exchange counts, one JSON line */
static void report_udp(tgt *t) {
  (void)t;
  const rths_udp_counts *n = &g_udp.n;
  fprintf(stderr,
          "rths-target: udp stats {\"sent\": %llu, \"send_errors\": %llu, \"replies\": %llu, "
          "\"missed\": %llu, \"late\": %llu, \"lost\": %llu, \"bad\": %llu, \"foreign\": %llu, "
          "\"duplicates\": %llu, \"interlock\": %llu, \"holding\": %llu, \"waited\": %llu, "
          "\"watchdog_us\": %u, \"deadline_us\": %.1f, "
          "\"last_seq\": %llu, \"first_missed_enabled\": %llu}\n",
          (unsigned long long)n->sent, (unsigned long long)n->send_errors,
          (unsigned long long)n->replies, (unsigned long long)n->missed, (unsigned long long)n->late,
          (unsigned long long)(n->missed > n->late ? n->missed - n->late : 0),
          (unsigned long long)n->bad, (unsigned long long)n->foreign,
          (unsigned long long)n->duplicates, (unsigned long long)n->interlock,
          (unsigned long long)n->holding, (unsigned long long)n->waited, (unsigned)g_udp.watchdog_us,
          (double)g_udp.deadline_ns / 1e3,
          (unsigned long long)g_udp.seq, (unsigned long long)n->first_missed_enabled);
}

/* ---- the table ---- */
typedef struct {
  const char *prefix; /* "name" or "name:" */
  int (*open)(tgt *t, const char *arg);
  void (*close)(tgt *t);
  void (*report)(tgt *t);
} io_backend;

static const io_backend io_table[] = {
    {"loopback", open_loopback, NULL, NULL},
    {"shm:", open_shm, close_shm, NULL},
    {"emu:", open_emu, close_emu, NULL},
    {"udp:", open_udp, close_udp, report_udp},
};
static const io_backend *g_open;

int tgt_io_open(tgt *t, const char *spec) {
  for (size_t k = 0; k < sizeof io_table / sizeof io_table[0]; ++k) {
    const io_backend *b = &io_table[k];
    const size_t n = strlen(b->prefix);
    const int with_arg = b->prefix[n - 1] == ':';
    if (with_arg ? strncmp(spec, b->prefix, n) == 0 : strcmp(spec, b->prefix) == 0) {
      if (b->open(t, with_arg ? spec + n : NULL) != 0) return -1;
      g_open = b;
      return 0;
    }
  }
  fprintf(stderr, "rths-target: unknown --io '%s' (loopback | shm:NAME | emu:BLOB | udp:HOST:PORT)\n", spec);
  return -1;
}

void tgt_io_report(tgt *t) {
  if (g_open && g_open->report) g_open->report(t);
}

void tgt_io_close(tgt *t) {
  if (g_open && g_open->close) g_open->close(t);
  g_open = NULL;
}
