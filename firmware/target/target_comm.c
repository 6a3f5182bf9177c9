/* target_comm.c -- the communication thread of rths-target: LCM requests (chunks,
 * commands, gains) with an acknowledgement for every one, telemetry batches from the
 * firmware ring, the 10 Hz status heartbeat and fault events.
 *
 * Incoming messages are decoded with the hand-checked decoders of rths/link.h into
 * stack/static storage; outgoing ones are encoded with lcm-gen's <type>_encode into
 * static buffers and sent with lcm_publish (no heap per message after init). */
#include <linux/filter.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "rths/config_blob.h"
#include "rths/link.h"
#include "rths/link_auth.h"
#include <sodium.h>
#include "rths_lcm_ack.h"
#include "rths_lcm_chunk_ack.h"
#include "rths_lcm_command.h"
#include "rths_lcm_fault.h"
#include "rths_lcm_status.h"
#include "rths_lcm_telemetry.h"
#include "target.h"

/* ---- static storage --------------------------------------------------------- */
static uint8_t g_blob[RTHS_BLOB_MAX];          /* chunk reassembly */
static rths_link_upload g_up;
static rths_status g_stage_code;               /* result of staging the completed upload */
static uint32_t g_staged_id;                   /* CRC of the staged, not yet loaded config */

static uint8_t g_tx[RTHS_LINK_TELEM_SAMPLES * RTHS_LINK_TELEM_CHANNELS * 8u + 64u];
static double g_rows[RTHS_LINK_TELEM_SAMPLES][RTHS_LINK_TELEM_CHANNELS];
static double *g_rowp[RTHS_LINK_TELEM_SAMPLES];
static uint32_t g_nb;                          /* samples in the pending batch */
static uint64_t g_first;                       /* seq of its first sample */
static int64_t g_batch_t0;                     /* when it was started */
static uint64_t g_sent, g_pub_errors;
static double g_last_a0, g_last_a1;
static uint64_t g_last_seq;

static int64_t g_next_hb;
static uint32_t g_last_fault;
static char g_msg[256];

_Static_assert(RTHS_TELEM_CHANNELS <= RTHS_LINK_TELEM_CHANNELS, "telemetry message too narrow");

/* ---- urgent path (docs/faults.md "Commands under a flood") ----------------
 * A second LCM instance on the main URL's port + 1 takes HOLD, ABORT and PING only,
 * is polled before and between every main-socket message, and answers on its own
 * socket: a flood of the main command channel cannot fill its receive buffer. */
#define TGT_RECV_BUF (8 * 1024 * 1024)     /* main socket receive buffer, bytes (capped by rmem_max) */
static lcm_t *g_urg;                           /* NULL: no urgent path (not udpm) */
static lcm_t *g_reply;                         /* where acks go (the urgent path's own) */
static char g_urg_url[512];
static uint64_t g_urgent_cmds;

static void publish(tgt *t, const char *ch, int n) {
  lcm_t *l = (g_reply && !strcmp(ch, RTHS_CH_ACK)) ? g_reply : t->lcm;
  if (n < 0 || lcm_publish(l, ch, g_tx, (unsigned)n) != 0) g_pub_errors++;
}

/* "udpm://GROUP:PORT?opts" -> the same with PORT + 1; 0 on success */
static int urgent_url_of(const char *url, char *out, size_t cap) {
  if (strncmp(url, "udpm://", 7) != 0) return -1;
  const char *h = url + 7;
  const char *colon = strchr(h, ':');
  const char *q = strchr(h, '?');
  long port = 7667;
  const char *rest = q ? q : "";
  size_t hl;
  if (colon && (!q || colon < q)) {
    char *e = NULL;
    port = strtol(colon + 1, &e, 10);
    if (e == colon + 1 || (*e != '\0' && *e != '?') || port <= 0 || port >= 65535) return -1;
    hl = (size_t)(colon - h);
  } else {
    hl = q ? (size_t)(q - h) : strlen(h);
  }
  const int n = snprintf(out, cap, "udpm://%.*s:%ld%s", (int)hl, h, port + 1, rest);
  return (n > 0 && (size_t)n < cap) ? 0 : -1;
}

static int64_t realtime_us(void) {
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

/* ---- acknowledgements ---- */
static void send_ack(tgt *t, int64_t req, int32_t cmd, rths_status code, const char *detail) {
  rths_exec_status st;
  rths_exec_get_status(t->x, &st);
  snprintf(g_msg, sizeof g_msg, "%s%s%s", rths_status_str(code), detail ? ": " : "",
           detail ? detail : "");
  rths_lcm_ack a = {.request_id = req, .cmd = cmd, .code = (int32_t)code,
                    .state = (int32_t)st.state, .message = g_msg};
  publish(t, RTHS_CH_ACK, rths_lcm_ack_encode(g_tx, 0, (int)sizeof g_tx, &a));
}

static void send_chunk_ack(tgt *t, int64_t req, int32_t upload_id, int32_t index, rths_status code,
                           const char *detail) {
  const int complete = g_up.complete && g_up.upload_id == upload_id;
  snprintf(g_msg, sizeof g_msg, "%s%s%s", rths_status_str(code), detail ? ": " : "",
           detail ? detail : "");
  rths_lcm_chunk_ack a = {
      .request_id = req, .upload_id = upload_id, .index = index, .code = (int32_t)code,
      .received = g_up.upload_id == upload_id ? (int32_t)g_up.received : 0,
      .count = g_up.upload_id == upload_id ? (int32_t)g_up.count : 0,
      .complete = (int8_t)complete,
      .config_id = (complete && code == RTHS_OK) ? (int32_t)g_staged_id : 0,
      .message = g_msg};
  publish(t, RTHS_CH_CONFIG_ACK, rths_lcm_chunk_ack_encode(g_tx, 0, (int)sizeof g_tx, &a));
}

/* request id of an undecodable message, when at least its first field is there */
static int64_t peek_request_id(const lcm_recv_buf_t *rb) {
  if (rb->data_size < 16) return 0;
  const uint8_t *p = (const uint8_t *)rb->data + 8;
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | p[i];
  return (int64_t)v;
}

static uint32_t blob_header_crc(const uint8_t *b) {
  return (uint32_t)b[16] | ((uint32_t)b[17] << 8) | ((uint32_t)b[18] << 16) | ((uint32_t)b[19] << 24);
}

/* ---- authentication (docs/security.md, rths/link_auth.h) -------------------
 * Every message on a state-changing channel is checked before it is decoded: with
 * --key a message without a valid MAC and a fresh counter is answered with 804/805
 * (ack or chunk_ack), reported as a fault event, and changes nothing. */
static rths_auth g_auth;

int tgt_auth_setup(tgt *t) {
  uint8_t key[RTHS_AUTH_KEY_BYTES];
  uint32_t key_id = 0;
  rths_status s;
  const int64_t boot = rths_auth_random_boot(); /* announced in status.boot_id */
  if (!t->key_path) {
    fprintf(stderr, "rths-target: WARNING: no --key: running UNAUTHENTICATED - anyone on the "
                    "network can upload, command and move the actuators (status.auth_enabled = 0)\n");
    s = rths_auth_init(&g_auth, NULL, 0, realtime_us(), RTHS_AUTH_WINDOW_US);
    rths_auth_set_boot(&g_auth, boot);
    return s == RTHS_OK ? 0 : -1;
  }
  char err[512];
  s = rths_auth_load_key(t->key_path, key, &key_id, err, sizeof err);
  if (s != RTHS_OK) {
    fprintf(stderr, "rths-target: --key: %s (%s)\n", err, rths_status_str(s));
    return -1;
  }
  s = rths_auth_init(&g_auth, key, key_id, realtime_us(), RTHS_AUTH_WINDOW_US);
  sodium_memzero(key, sizeof key);
  rths_auth_set_boot(&g_auth, boot);
  if (s != RTHS_OK) {
    fprintf(stderr, "rths-target: --key: %s\n", rths_status_str(s));
    return -1;
  }
  fprintf(stderr, "rths-target: authentication on: key id %u from %s (HMAC-SHA256, window %.0f s)\n",
          (unsigned)key_id, t->key_path, (double)RTHS_AUTH_WINDOW_US * 1e-6);
  return 0;
}

/* ---- flood defence: rejected messages are answered at a bounded rate ----------
 * An ack per rejected message up to TGT_REJECT_BURST at once and TGT_REJECT_RATE per
 * second on average (token bucket), a fault event at most every TGT_REJECT_FAULT_NS
 * (naming how many were rejected since the last one).  The rest is counted
 * (status.auth_unanswered) and dropped without any further work. */
#define TGT_REJECT_BURST 32.0
#define TGT_REJECT_RATE 20.0
#define TGT_REJECT_FAULT_NS 500000000LL
static double g_rej_tokens = TGT_REJECT_BURST;
static int64_t g_rej_t;
static int64_t g_rej_fault_t;
static uint64_t g_rej_since_fault, g_unanswered;

static int reject_may_answer(void) {
  const int64_t now = tgt_now_ns();
  g_rej_tokens += (double)(now - g_rej_t) * 1e-9 * TGT_REJECT_RATE;
  if (g_rej_tokens > TGT_REJECT_BURST) g_rej_tokens = TGT_REJECT_BURST;
  g_rej_t = now;
  if (g_rej_tokens < 1.0) return 0;
  g_rej_tokens -= 1.0;
  return 1;
}

static void send_auth_fault(tgt *t, rths_status code, const char *ch, const char *why) {
  g_rej_since_fault++;
  const int64_t now = tgt_now_ns();
  if (g_rej_fault_t != 0 && now - g_rej_fault_t < TGT_REJECT_FAULT_NS) return;
  g_rej_fault_t = now;
  rths_exec_status st;
  rths_exec_get_status(t->x, &st);
  char m[256];
  if (g_rej_since_fault > 1)
    snprintf(m, sizeof m, "%s message rejected: %s (%llu rejected since the last report)", ch,
             why ? why : rths_status_str(code), (unsigned long long)g_rej_since_fault);
  else
    snprintf(m, sizeof m, "%s message rejected: %s", ch, why ? why : rths_status_str(code));
  g_rej_since_fault = 0;
  rths_lcm_fault f = {.utime = realtime_us(), .fault = (int32_t)code, .tick = (int64_t)st.tick,
                      .state = (int32_t)st.state, .message = m};
  publish(t, RTHS_CH_FAULT, rths_lcm_fault_encode(g_tx, 0, (int)sizeof g_tx, &f));
}

/* 1: pass on; 0: rejected and answered (kind: 0 command, 1 gains, 2 chunk) */
static int auth_gate(tgt *t, const lcm_recv_buf_t *rb, const char *ch, int kind) {
  const char *why = NULL;
  const rths_status s = rths_auth_check(&g_auth, ch, rb->data, rb->data_size, &why);
  if (s == RTHS_OK) return 1;
  if (!reject_may_answer()) { /* a flood: counted, dropped */
    g_unanswered++;
    g_rej_since_fault++;
    return 0;
  }
  const int64_t req = peek_request_id(rb); /* unauthenticated: only echoed */
  if (kind == 2) send_chunk_ack(t, req, 0, -1, s, why);
  else send_ack(t, req, kind == 1 ? 1000 : 0, s, why);
  send_auth_fault(t, s, ch, why);
  return 0;
}
/* ---- end authentication ---- */

/* ---- host lost (docs/faults.md) -------------------------------------------
 * Every authenticated message from the host (command incl. the client's ping
 * keep-alive, chunk, gains) refreshes g_host_ns.  While ARMED or RUNNING, a silence
 * longer than --host-timeout is "host lost": a fault event (once per run), and with
 * --host-policy hold a HOLD command (the safety filter ramps to hold at v_hold). */
static int64_t g_host_ns;                      /* last message from the host */
static int g_host_lost;                        /* reported in this run */
static int g_host_hold_pending;                /* HOLD still to be posted */

static void host_seen(void) { g_host_ns = tgt_now_ns(); }

static void host_watch(tgt *t) {
  rths_exec_status st;
  rths_exec_get_status(t->x, &st);
  const int active = st.state == RTHS_RUN_ARMED || st.state == RTHS_RUN_RUNNING;
  if (!active) {
    g_host_lost = 0;
    g_host_hold_pending = 0;
    return;
  }
  const int64_t now = tgt_now_ns();
  if (!g_host_lost && (double)(now - g_host_ns) > t->host_timeout_s * 1e9) {
    g_host_lost = 1;
    g_host_hold_pending = t->host_policy == TGT_HOST_HOLD;
    char m[160];
    snprintf(m, sizeof m, "host lost: no message from the host for %.3g s (policy %s)",
             (double)(now - g_host_ns) * 1e-9, t->host_policy == TGT_HOST_HOLD ? "hold" : "continue");
    fprintf(stderr, "rths-target: %s\n", m);
    rths_lcm_fault f = {.utime = realtime_us(), .fault = (int32_t)RTHS_SAFE_EXTERNAL,
                        .tick = (int64_t)st.tick, .state = (int32_t)st.state, .message = m};
    publish(t, RTHS_CH_FAULT, rths_lcm_fault_encode(g_tx, 0, (int)sizeof g_tx, &f));
  }
  /* posted from here (not waited for): the tick applies it; retried while busy */
  if (g_host_hold_pending && rths_exec_post(t->x, RTHS_CMD_HOLD) != 0) g_host_hold_pending = 0;
}
/* ---- end host lost ---- */

/* ---- handlers ---- */
static void on_chunk(const lcm_recv_buf_t *rb, const char *ch, void *user) {
  (void)ch;
  tgt *t = (tgt *)user;
  if (!auth_gate(t, rb, RTHS_CH_CONFIG, 2)) return; /* authentication */
  host_seen(); /* host lost */
  rths_link_chunk c;
  rths_status s = rths_link_decode_chunk(rb->data, rb->data_size, &c);
  if (s != RTHS_OK) {
    send_chunk_ack(t, peek_request_id(rb), 0, -1, s, "config_chunk rejected");
    return;
  }
  int done = 0;
  s = rths_link_upload_put(&g_up, &c, &done);
  const char *detail = NULL;
  if (s == RTHS_OK && done) {
    g_stage_code = rths_exec_stage_blob(t->x, g_up.buf, g_up.total_len);
    if (g_stage_code == RTHS_OK) {
      g_staged_id = blob_header_crc(g_up.buf);
      detail = "configuration validated and staged; LOAD swaps it in";
    } else {
      /* a rejected stage also discards a previously staged, not yet loaded one */
      g_staged_id = 0;
      /* the rejection names the TOML key (with the actuator / list index filled in) */
      static char why[256];
      int32_t idx = -1;
      const char *key = rths_exec_stage_key(t->x, &idx);
      const char *w = rths_exec_stage_why(t->x);
      const char *b = key ? strstr(key, "[]") : NULL;
      if (w && b && idx >= 0 && strncmp(w, key, strlen(key)) == 0)
        snprintf(why, sizeof why, "%.*s[%d]%s", (int)(b - key), key, (int)idx, w + (b - key) + 2);
      else
        snprintf(why, sizeof why, "%s", w ? w : "configuration failed validation; the active one is unchanged");
      detail = why;
    }
  }
  if (s == RTHS_OK && g_up.complete && g_up.upload_id == c.upload_id) s = g_stage_code;
  else if (s == RTHS_E_LINK_CHECKSUM) detail = "chunk rejected, resend it";
  send_chunk_ack(t, c.request_id, c.upload_id, (int32_t)c.index, s, detail);
}

static void command(tgt *t, const lcm_recv_buf_t *rb, int urgent) {
  if (!auth_gate(t, rb, RTHS_CH_COMMAND, 0)) return; /* authentication */
  host_seen(); /* host lost */
  rths_link_command c;
  rths_status s = rths_link_decode_command(rb->data, rb->data_size, &c);
  if (s != RTHS_OK) {
    send_ack(t, peek_request_id(rb), 0, s, "command rejected");
    return;
  }
  if (urgent) {
    if (c.cmd != RTHS_CMD_HOLD && c.cmd != RTHS_CMD_ABORT && c.cmd != RTHS_LINK_CMD_PING) {
      send_ack(t, c.request_id, c.cmd, RTHS_E_LINK_UNSUPPORTED,
               "the urgent path takes HOLD, ABORT and PING only");
      return;
    }
    g_urgent_cmds++;
  }
  if (c.cmd == RTHS_LINK_CMD_PING) {
    send_ack(t, c.request_id, c.cmd, RTHS_OK, "pong");
    return;
  }
  if (c.cmd < RTHS_CMD_LOAD || c.cmd > RTHS_CMD_DISARM) {
    send_ack(t, c.request_id, c.cmd, RTHS_E_RANGE, "unknown command");
    return;
  }
  if (c.cmd == RTHS_CMD_ARM) {
    /* the configuration's tick rate must be the rate this target runs at */
    const uint32_t a = atomic_load_explicit(&t->x->active, memory_order_acquire);
    const rths_exec_slot *sl = &t->x->slot[a];
    if (sl->valid && (sl->rate_hz > t->rate_hz * (1.0 + 1e-9) || sl->rate_hz < t->rate_hz * (1.0 - 1e-9))) {
      char d[128];
      snprintf(d, sizeof d, "configuration rate %.6g Hz differs from target --rate %.6g Hz",
               sl->rate_hz, t->rate_hz);
      send_ack(t, c.request_id, c.cmd, RTHS_E_EXEC_CONFIG, d);
      return;
    }
  }
  const uint32_t seq = rths_exec_post(t->x, (rths_cmd)c.cmd);
  if (seq == 0) {
    send_ack(t, c.request_id, c.cmd, RTHS_E_EXEC_STATE, "busy: the previous command is not taken yet");
    return;
  }
  rths_status code = RTHS_OK;
  const int64_t until = tgt_now_ns() + TGT_CMD_WAIT_NS;
  int answered = 0;
  while (!(answered = rths_exec_result(t->x, seq, &code)) && tgt_now_ns() < until) {
    struct timespec ts = {0, 50000};
    nanosleep(&ts, NULL);
  }
  if (!answered) {
    send_ack(t, c.request_id, c.cmd, RTHS_E_EXEC_STATE, "the tick did not answer (RT thread stalled)");
    return;
  }
  if (c.cmd == RTHS_CMD_LOAD && code == RTHS_OK) g_staged_id = 0;
  send_ack(t, c.request_id, c.cmd, code, NULL);
  if (c.cmd == RTHS_CMD_ARM && code == RTHS_OK) tgt_chan_publish(t); /* channel table at ARM */
}

static void on_command(const lcm_recv_buf_t *rb, const char *ch, void *user) {
  (void)ch;
  command((tgt *)user, rb, 0);
}

static void on_urgent(const lcm_recv_buf_t *rb, const char *ch, void *user) {
  (void)ch;
  g_reply = g_urg;
  command((tgt *)user, rb, 1);
  g_reply = NULL;
}

static void on_gains(const lcm_recv_buf_t *rb, const char *ch, void *user) {
  (void)ch;
  tgt *t = (tgt *)user;
  if (!auth_gate(t, rb, RTHS_CH_GAINS, 1)) return; /* authentication */
  host_seen(); /* host lost */
  rths_link_gains g;
  rths_status s = rths_link_decode_gains(rb->data, rb->data_size, &g);
  if (s != RTHS_OK) {
    send_ack(t, peek_request_id(rb), 1000, s, "gains rejected");
    return;
  }
  /* validated against the active configuration; the next tick applies it (exec.h) */
  s = g.actuator < 0 ? RTHS_E_RANGE
                     : rths_exec_gains(t->x, (uint32_t)g.kind, (uint32_t)g.actuator, g.values, g.n);
  send_ack(t, g.request_id, 1000 + g.kind, s,
           s == RTHS_OK ? "gains accepted; applied at the next tick (tau slewed)" : rths_status_str(s));
}

/* ---- telemetry ---- */
static void flush_batch(tgt *t) {
  if (g_nb == 0) return;
  rths_lcm_telemetry m = {.first_seq = (int64_t)g_first, .table_id = (int32_t)tgt_chan_id(),
                          .n_samples = (int16_t)g_nb, .n_channels = (int16_t)tgt_chan_count(),
                          .data = g_rowp}; /* the configuration's channels (target_chan.c) */
  publish(t, RTHS_CH_TELEM, rths_lcm_telemetry_encode(g_tx, 0, (int)sizeof g_tx, &m));
  g_sent += g_nb;
  g_nb = 0;
}

static void drain_telem(tgt *t) {
  rths_telem_ring *r = rths_exec_telem(t->x);
  rths_telem_sample s;
  if (tgt_chan_changed(t)) { /* a new configuration: the pending batch keeps its layout */
    flush_batch(t);
    tgt_chan_switch(t);
  }
  while (rths_telem_pop(r, &s)) {
    if (g_nb > 0 && s.seq != g_first + g_nb) flush_batch(t); /* keep batches consecutive */
    if (g_nb == 0) {
      g_first = s.seq;
      g_batch_t0 = tgt_now_ns();
    }
    (void)tgt_chan_pick(s.ch, g_rows[g_nb]);
    g_nb++;
    g_last_a0 = s.ch[RTHS_TC_ACT0_CMD];
    g_last_a1 = s.ch[RTHS_TC_ACT1_CMD];
    g_last_seq = s.seq;
    if (g_nb == RTHS_LINK_TELEM_SAMPLES) flush_batch(t);
  }
  if (g_nb > 0 && tgt_now_ns() - g_batch_t0 > TGT_BATCH_AGE_NS) flush_batch(t);
}

/* ---- heartbeat and faults ---- */
static void send_status(tgt *t) {
  rths_exec_status st;
  tgt_rt_stats rs;
  rths_exec_get_status(t->x, &st);
  tgt_rt_stats_get(t, &rs);
  rths_lcm_status m;
  memset(&m, 0, sizeof m);
  m.utime = realtime_us();
  m.uptime_us = (tgt_now_ns() - t->t0_ns) / 1000;
  m.state = (int32_t)st.state;
  m.state_name = (char *)rths_run_state_name((rths_run_state)st.state);
  m.tick = (int64_t)st.tick;
  m.run_tick = (int64_t)st.run_tick;
  m.rate_hz = t->rate_hz;
  m.overruns = (int64_t)rs.overruns;
  m.last_tick_ns = (int64_t)rs.last_tick_ns;
  m.worst_tick_ns = (int64_t)rs.worst_tick_ns;
  m.mean_tick_ns = rs.ticks ? rs.sum_tick_ns / (double)rs.ticks : 0.0;
  m.worst_wake_ns = (int64_t)rs.worst_wake_ns;
  m.mean_wake_ns = rs.ticks ? rs.sum_wake_ns / (double)rs.ticks : 0.0;
  m.fault = (int32_t)st.fault;
  m.fault_tick = (int64_t)st.fault_tick;
  m.last_error = (int32_t)st.last_error;
  m.telem_seq = (int64_t)st.telem_seq;
  m.telem_dropped = (int64_t)st.telem_dropped;
  m.telem_sent = (int64_t)g_sent;
  m.ats_amp = st.ats_amp;
  m.ats_delay = st.ats_delay;
  m.config_id = (int32_t)st.config_id;
  m.staged_id = (int32_t)g_staged_id;
  m.upload_id = g_up.complete ? 0 : g_up.upload_id;
  m.upload_received = (int32_t)g_up.received;
  m.upload_count = (int32_t)g_up.count;
  m.rt_fifo = (int8_t)atomic_load(&t->rt_fifo);
  m.rt_mlock = (int8_t)t->rt_mlock;
  m.rt_priority = m.rt_fifo ? t->rt_prio : 0;
  m.cpu = t->cpu;
  m.io = (char *)(t->hal.name ? t->hal.name : "?");
  m.heap_calls = (int64_t)tgt_heap_calls();
  m.publish_errors = (int64_t)(g_pub_errors + tgt_chan_errors());
  m.hal_errors = (int64_t)rs.hal_errors;
  m.stale_reads = (int64_t)rs.stale;
  m.auth_enabled = (int8_t)g_auth.enabled; /* authentication */
  m.auth_key_id = (int32_t)g_auth.key_id;
  m.auth_rejected = (int64_t)g_auth.rejected_auth;
  m.replay_rejected = (int64_t)g_auth.rejected_replay;
  m.schema_version = (int32_t)st.schema_version;
  m.boot_id = g_auth.boot;
  m.boot_rejected = (int64_t)g_auth.rejected_boot;
  m.auth_unanswered = (int64_t)g_unanswered;
  m.urgent_commands = (int64_t)g_urgent_cmds;
  publish(t, RTHS_CH_STATUS, rths_lcm_status_encode(g_tx, 0, (int)sizeof g_tx, &m));

  if (st.fault != g_last_fault) {
    g_last_fault = st.fault;
    if (st.fault != 0) {
      snprintf(g_msg, sizeof g_msg, "safety trip %u at tick %llu", st.fault,
               (unsigned long long)st.fault_tick);
      rths_lcm_fault f = {.utime = m.utime, .fault = (int32_t)st.fault,
                          .tick = (int64_t)st.fault_tick, .state = (int32_t)st.state,
                          .message = g_msg};
      publish(t, RTHS_CH_FAULT, rths_lcm_fault_encode(g_tx, 0, (int)sizeof g_tx, &f));
    }
  }
}

/* ---- in-kernel filter (flood defence, docs/faults.md) ----------------------
 * A classic BPF socket filter on liblcm's udpm receive sockets keeps only what the
 * target reads: fragments (LC03), and short messages (LC02) on RTHS_CONFIG, RTHS_GAINS,
 * and RTHS_COMMAND when the payload starts with a command's LCM fingerprint (a
 * malformed command of the right type still reaches the check and is answered 804).
 * Junk on the command channel, and the target's own telemetry and status coming back
 * through multicast loopback, are dropped before liblcm's receive thread wakes up.
 * Offsets from the UDP header: LCM magic at 8, channel name from 16, a command's
 * payload (fingerprint first) at 29. */
#define BE4(a, b, c, d) (((uint32_t)(a) << 24) | ((uint32_t)(b) << 16) | ((uint32_t)(c) << 8) | (uint32_t)(d))
static struct sock_filter g_bpf[] = {
    /*  0 */ BPF_STMT(BPF_LD | BPF_W | BPF_ABS, 8),
    /*  1 */ BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, BE4('L', 'C', '0', '3'), 21, 0),
    /*  2 */ BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, BE4('L', 'C', '0', '2'), 0, 21),
    /*  3 */ BPF_STMT(BPF_LD | BPF_W | BPF_ABS, 16),
    /*  4 */ BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, BE4('R', 'T', 'H', 'S'), 0, 19),
    /*  5 */ BPF_STMT(BPF_LD | BPF_W | BPF_ABS, 20),
    /*  6 */ BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, BE4('_', 'C', 'O', 'M'), 2, 0),
    /*  7 */ BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, BE4('_', 'C', 'O', 'N'), 9, 0),
    /*  8 */ BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, BE4('_', 'G', 'A', 'I'), 10, 15),
    /*  9 */ BPF_STMT(BPF_LD | BPF_W | BPF_ABS, 24),
    /* 10 */ BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, BE4('M', 'A', 'N', 'D'), 0, 13),
    /* 11 */ BPF_STMT(BPF_LD | BPF_B | BPF_ABS, 28),
    /* 12 */ BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, 0, 0, 11),
    /* 13 */ BPF_STMT(BPF_LD | BPF_W | BPF_ABS, 29),
    /* 14 */ BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, 0 /* fingerprint, high word (init) */, 0, 9),
    /* 15 */ BPF_STMT(BPF_LD | BPF_W | BPF_ABS, 33),
    /* 16 */ BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, 0 /* fingerprint, low word (init) */, 6, 7),
    /* 17 */ BPF_STMT(BPF_LD | BPF_W | BPF_ABS, 24),
    /* 18 */ BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, BE4('F', 'I', 'G', 0), 4, 5),
    /* 19 */ BPF_STMT(BPF_LD | BPF_H | BPF_ABS, 24),
    /* 20 */ BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, ('N' << 8) | 'S', 0, 3),
    /* 21 */ BPF_STMT(BPF_LD | BPF_B | BPF_ABS, 26),
    /* 22 */ BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, 0, 0, 1),
    /* 23 */ BPF_STMT(BPF_RET | BPF_K, 0xFFFFFFFFu),
    /* 24 */ BPF_STMT(BPF_RET | BPF_K, 0),
};
static int g_filtered;                         /* sockets that got the filter */

static int udp_port_of(int fd) {
  int type = 0;
  socklen_t tl = sizeof type;
  struct sockaddr_in a;
  socklen_t al = sizeof a;
  if (getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &tl) != 0 || type != SOCK_DGRAM) return -1;
  if (getsockname(fd, (struct sockaddr *)&a, &al) != 0 || a.sin_family != AF_INET) return -1;
  return ntohs(a.sin_port);
}

/* port of a udpm URL (7667 when none is given), -1 for other providers */
static long udpm_port(const char *url) {
  if (strncmp(url, "udpm://", 7) != 0) return -1;
  const char *colon = strchr(url + 7, ':');
  const char *q = strchr(url + 7, '?');
  if (!colon || (q && colon > q)) return 7667;
  return strtol(colon + 1, NULL, 10);
}

static void attach_filters(long port) {
  rths_lcm_command z;
  memset(&z, 0, sizeof z);
  uint8_t fp[128];
  const int n = rths_lcm_command_encode(fp, 0, (int)sizeof fp, &z);
  if (n < 8 || port <= 0) return;
  g_bpf[14].k = BE4(fp[0], fp[1], fp[2], fp[3]);
  g_bpf[16].k = BE4(fp[4], fp[5], fp[6], fp[7]);
  struct sock_fprog prog = {.len = (unsigned short)(sizeof g_bpf / sizeof g_bpf[0]), .filter = g_bpf};
  for (int fd = 0; fd < 1024; ++fd) {
    const int p = udp_port_of(fd);
    if ((p == port || p == port + 1) &&
        setsockopt(fd, SOL_SOCKET, SO_ATTACH_FILTER, &prog, sizeof prog) == 0)
      g_filtered++;
  }
}

/* ---- public ---- */
int tgt_comm_init(tgt *t) {
  rths_link_upload_init(&g_up, g_blob, sizeof g_blob);
  for (uint32_t k = 0; k < RTHS_LINK_TELEM_SAMPLES; ++k) g_rowp[k] = g_rows[k];
  /* a udpm URL without recv_buf_size gets TGT_RECV_BUF: the kernel default (~200 KiB,
   * a few hundred datagrams) overflows within milliseconds under a flood, and then the
   * legitimate messages are dropped with the junk (docs/faults.md) */
  static char url[600];
  const char *u = t->lcm_url;
  if (!strncmp(u, "udpm://", 7) && !strstr(u, "recv_buf_size=")) {
    const int n = snprintf(url, sizeof url, "%s%crecv_buf_size=%d", u, strchr(u, '?') ? '&' : '?',
                           TGT_RECV_BUF);
    if (n > 0 && (size_t)n < sizeof url) u = url;
  }
  t->lcm = lcm_create(u);
  if (!t->lcm) {
    fprintf(stderr, "rths-target: lcm_create(%s) failed (udpm needs a multicast route, e.g. "
                    "ip route add 224.0.0.0/4 dev lo)\n", t->lcm_url);
    return -1;
  }
  if (!lcm_subscribe(t->lcm, RTHS_CH_CONFIG, on_chunk, t) ||
      !lcm_subscribe(t->lcm, RTHS_CH_COMMAND, on_command, t) ||
      !lcm_subscribe(t->lcm, RTHS_CH_GAINS, on_gains, t)) {
    fprintf(stderr, "rths-target: lcm_subscribe failed\n");
    return -1;
  }
  if (urgent_url_of(t->lcm_url, g_urg_url, sizeof g_urg_url) == 0) {
    g_urg = lcm_create(g_urg_url);
    if (!g_urg || !lcm_subscribe(g_urg, RTHS_CH_COMMAND, on_urgent, t)) {
      fprintf(stderr, "rths-target: the urgent command path %s could not be opened\n", g_urg_url);
      return -1;
    }
    fprintf(stderr, "rths-target: urgent path (HOLD, ABORT, PING) on %s\n", g_urg_url);
  }
  attach_filters(udpm_port(t->lcm_url)); /* after the subscriptions: the sockets exist */
  if (g_urg || g_filtered)
    fprintf(stderr, "rths-target: in-kernel filter on %d receive socket(s)\n", g_filtered);
  g_next_hb = tgt_now_ns();
  g_rej_t = g_next_hb;
  g_host_ns = g_next_hb; /* host lost */
  tgt_chan_init(t);      /* channel table */
  return 0;
}

/* every urgent message waiting (bounded) */
static void drain_urgent(void) {
  for (int k = 0; g_urg && k < 64 && lcm_handle_timeout(g_urg, 0) > 0; ++k) {
  }
}

#define TGT_MAIN_BUDGET 512 /* main-socket messages per step (then telemetry, heartbeat) */
#define TGT_URGENT_EVERY 16 /* main-socket messages between two looks at the urgent socket */

void tgt_comm_step(tgt *t, int timeout_ms) {
  if (g_urg) {
    struct pollfd p[2] = {{.fd = lcm_get_fileno(g_urg), .events = POLLIN},
                          {.fd = lcm_get_fileno(t->lcm), .events = POLLIN}};
    if (poll(p, 2, timeout_ms) > 0) {
      drain_urgent();
      for (int k = 0; k < TGT_MAIN_BUDGET && lcm_handle_timeout(t->lcm, 0) > 0; ++k)
        if (k % TGT_URGENT_EVERY == TGT_URGENT_EVERY - 1)
          drain_urgent(); /* between main messages: the flood cannot starve it */
      drain_urgent();
    }
  } else {
    (void)lcm_handle_timeout(t->lcm, timeout_ms);
  }
  host_watch(t); /* host lost */
  drain_telem(t);
  const int64_t now = tgt_now_ns();
  tgt_chan_periodic(t, now); /* channel table */
  if (now >= g_next_hb) {
    send_status(t);
    g_next_hb += TGT_HEARTBEAT_NS;
    if (g_next_hb < now) g_next_hb = now + TGT_HEARTBEAT_NS; /* after a stall: no burst */
  }
}

void tgt_comm_flush(tgt *t) {
  drain_telem(t);
  flush_batch(t);
  send_status(t);
}

void tgt_comm_last_cmd(const tgt *t, double *a0, double *a1, uint64_t *seq) {
  (void)t;
  *a0 = g_last_a0;
  *a1 = g_last_a1;
  *seq = g_last_seq;
}

void tgt_comm_fini(tgt *t) {
  rths_auth_wipe(&g_auth);
  if (g_urg) lcm_destroy(g_urg);
  g_urg = NULL;
  if (t->lcm) lcm_destroy(t->lcm);
  t->lcm = NULL;
}
