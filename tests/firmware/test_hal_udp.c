/* test_hal_udp.c -- the UDP servo-controller backend (rths/hal_udp.h) over real loopback
 * sockets (127.0.0.1; librthsposix): the layout byte for byte, the reply deadline with
 * the shared-memory stale handling, late / lost / malformed / foreign / duplicate
 * replies counted exactly, the interlock flag, the sync output at START. */
#include <pthread.h>
#include <string.h>
#include <time.h>

#include "testutil.h"
#include "rths/posix.h"
#include "rths/hal_udp.h"

static rths_udp_sock tsock, csock; /* target, controller */
static rths_udp_io tio, cio;
static rths_hal_udp U;
static rths_hal hal;

static int setup(void **st) {
  (void)st;
  assert_ok(rths_udp_listen(&csock, "127.0.0.1", 0)); /* a free port (parallel test runs) */
  const uint16_t port = rths_udp_local_port(&csock);
  assert_true(port > 0);
  assert_ok(rths_udp_open(&tsock, "127.0.0.1", port, 0));
  rths_udp_sock_io(&tsock, &tio);
  rths_udp_sock_io(&csock, &cio);
  assert_ok(rths_hal_udp_attach(&U, &tio, 5000, 0, &hal));
  return 0;
}

static int teardown(void **st) {
  (void)st;
  rths_udp_close(&tsock);
  rths_udp_close(&csock);
  return 0;
}

/* controller: receive one command (it is already queued: loopback delivers in sendto) */
static rths_udp_cmd ctl_recv(void) {
  uint8_t b[512];
  const int n = cio.recv(cio.ctx, b, sizeof b);
  assert_int_equal(n, RTHS_UDP_CMD_SIZE);
  rths_udp_cmd c;
  assert_ok(rths_udp_decode_cmd(b, (uint32_t)n, &c));
  return c;
}

static void ctl_reply(uint64_t mseq, uint64_t echo, double d0, uint32_t flags) {
  rths_udp_meas m;
  memset(&m, 0, sizeof m);
  m.magic = RTHS_UDP_MEAS_MAGIC;
  m.version = RTHS_UDP_VERSION;
  m.n_act = RTHS_UDP_NACT;
  m.seq = mseq;
  m.echo = echo;
  m.flags = flags;
  m.disp[0] = d0;
  m.force[0] = 1000.0 * d0;
  m.current[1] = 0.5;
  uint8_t b[RTHS_UDP_MEAS_SIZE];
  assert_int_equal(rths_udp_encode_meas(&m, b), RTHS_UDP_MEAS_SIZE);
  assert_int_equal(cio.send(cio.ctx, b, RTHS_UDP_MEAS_SIZE), 0);
}

static void tgt_write(double cmd0, uint32_t enable, uint32_t state) {
  rths_hal_out o;
  memset(&o, 0, sizeof o);
  o.cmd_disp[0] = cmd0;
  o.cmd_current[0] = 0.25;
  o.enable = enable;
  o.state = state;
  assert_ok(hal.write(hal.ctx, &o));
}

static void test_layout_bytes(void **st) {
  (void)st;
  uint32_t n = 0, size = 0;
  const rths_udp_field *f = rths_udp_layout(0, &n, &size);
  assert_int_equal(size, 160);
  assert_string_equal(f[n - 1].name, "cmd_current");
  assert_int_equal(f[n - 1].offset, 96);
  f = rths_udp_layout(1, &n, &size);
  assert_int_equal(size, 224);
  assert_string_equal(f[4].name, "echo");
  assert_int_equal(f[4].offset, 16);
  /* little-endian on the wire, whatever the host */
  rths_udp_cmd c;
  memset(&c, 0, sizeof c);
  c.magic = RTHS_UDP_CMD_MAGIC;
  c.version = 1;
  c.n_act = 8;
  c.seq = 0x0102030405060708ull;
  c.cmd_disp[0] = 1.0; /* 0x3FF0000000000000 */
  uint8_t b[RTHS_UDP_CMD_SIZE];
  rths_udp_encode_cmd(&c, b);
  assert_memory_equal(b, "RTUC", 4);
  assert_int_equal(b[4], 1);
  assert_int_equal(b[6], 8);
  assert_int_equal(b[8], 0x08);
  assert_int_equal(b[15], 0x01);
  assert_int_equal(b[32 + 7], 0x3F);
  assert_int_equal(b[32 + 6], 0xF0);
  rths_udp_cmd d;
  assert_ok(rths_udp_decode_cmd(b, sizeof b, &d));
  assert_memory_equal(&c, &d, sizeof c);
  /* refused: size, magic, version, slot count */
  assert_int_equal(rths_udp_decode_cmd(b, sizeof b - 1, &d), RTHS_E_LINK_DECODE);
  b[4] = 2;
  assert_int_equal(rths_udp_decode_cmd(b, sizeof b, &d), RTHS_E_LINK_DECODE);
  b[4] = 1;
  b[6] = 7;
  assert_int_equal(rths_udp_decode_cmd(b, sizeof b, &d), RTHS_E_LINK_DECODE);
  b[6] = 8;
  b[0] = 'X';
  assert_int_equal(rths_udp_decode_cmd(b, sizeof b, &d), RTHS_E_LINK_DECODE);
  uint8_t mb[RTHS_UDP_MEAS_SIZE];
  rths_udp_meas m;
  memset(&m, 0, sizeof m);
  m.magic = RTHS_UDP_MEAS_MAGIC;
  m.version = 1;
  m.n_act = 8;
  m.echo = 77;
  m.force[7] = -2.5;
  rths_udp_encode_meas(&m, mb);
  assert_memory_equal(mb, "RTUM", 4);
  rths_udp_meas m2;
  assert_ok(rths_udp_decode_meas(mb, sizeof mb, &m2));
  assert_memory_equal(&m, &m2, sizeof m);
}

static void test_parse(void **st) {
  (void)st;
  char h[64];
  uint16_t p = 0;
  assert_int_equal(rths_udp_parse("127.0.0.1:9000", h, sizeof h, &p), 0);
  assert_string_equal(h, "127.0.0.1");
  assert_int_equal(p, 9000);
  assert_int_equal(rths_udp_parse("[::1]:7", h, sizeof h, &p), 0);
  assert_string_equal(h, "::1");
  assert_int_equal(p, 7);
  assert_int_equal(rths_udp_parse("localhost", h, sizeof h, &p), -1);
  assert_int_equal(rths_udp_parse("h:0", h, sizeof h, &p), -1);
  assert_int_equal(rths_udp_parse("h:70000", h, sizeof h, &p), -1);
  assert_int_equal(rths_udp_parse(":80", h, sizeof h, &p), -1);
}

static void test_exchange_deadline_and_counts(void **st) {
  (void)st;
  rths_hal_in in;
  memset(&in, 0, sizeof in);
  /* before any command: nothing due, stale, not missed */
  assert_ok(hal.read(hal.ctx, &in));
  assert_int_equal(in.stale, 1);
  assert_int_equal(U.n.missed, 0);

  /* 1: command out, reply in time */
  tgt_write(0.001, 1, 2);
  rths_udp_cmd c = ctl_recv();
  assert_int_equal(c.seq, 1);
  assert_int_equal(c.flags, RTHS_UDP_CMD_ENABLE);
  assert_int_equal(c.watchdog_us, 5000);
  assert_true(c.time_ns > 1600000000ull * 1000000000ull); /* CLOCK_REALTIME: after 2020 */
  assert_true(c.cmd_disp[0] == 0.001 && c.cmd_current[0] == 0.25);
  ctl_reply(1, 1, 0.0009, 0);
  assert_ok(hal.read(hal.ctx, &in));
  assert_int_equal(in.stale, 0);
  assert_true(in.disp[0] == 0.0009 && in.force[0] == 0.9 && in.current[1] == 0.5);
  assert_int_equal(in.tick, 1);

  /* 2: no reply by the deadline: stale, the previous measurement kept */
  tgt_write(0.002, 1, 2);
  assert_int_equal(ctl_recv().seq, 2);
  assert_ok(hal.read(hal.ctx, &in));
  assert_int_equal(in.stale, 1);
  assert_true(in.disp[0] == 0.0009);
  assert_int_equal(U.n.missed, 1);
  assert_int_equal(U.n.first_missed_enabled, 2);

  /* 3: the late reply to 2 arrives with the one to 3: 3 taken, 2 counted late */
  tgt_write(0.003, 1, 2);
  assert_int_equal(ctl_recv().seq, 3);
  ctl_reply(2, 2, 0.0019, 0);
  ctl_reply(3, 3, 0.0029, 0);
  assert_ok(hal.read(hal.ctx, &in));
  assert_int_equal(in.stale, 0);
  assert_true(in.disp[0] == 0.0029);
  assert_int_equal(U.n.late, 1);

  /* 4: reply lost for good: missed, never late */
  tgt_write(0.004, 1, 2);
  (void)ctl_recv();
  assert_ok(hal.read(hal.ctx, &in));
  assert_int_equal(in.stale, 1);

  /* 5: only a malformed datagram: a hal error, *in unchanged */
  tgt_write(0.005, 1, 2);
  (void)ctl_recv();
  const uint8_t junk[RTHS_UDP_MEAS_SIZE] = {1, 2, 3};
  assert_int_equal(cio.send(cio.ctx, junk, sizeof junk), 0);
  rths_hal_in before = in;
  assert_int_equal(hal.read(hal.ctx, &in), RTHS_E_HAL);
  assert_memory_equal(&before, &in, sizeof in);

  /* 6: a reply to a command never sent, then a duplicate: counted, the first taken */
  tgt_write(0.006, 1, 2);
  (void)ctl_recv();
  ctl_reply(6, 99, 9.0, 0);
  ctl_reply(7, 6, 0.0059, RTHS_UDP_MEAS_INTERLOCK);
  ctl_reply(8, 6, 7.0, 0);
  assert_ok(hal.read(hal.ctx, &in));
  assert_true(in.disp[0] == 0.0059);
  assert_int_equal(in.interlock, 1);

  assert_int_equal(U.n.sent, 6);
  assert_int_equal(U.n.replies, 3);          /* 1, 3, 6 */
  assert_int_equal(U.n.missed, 3);           /* 2, 4, 5 */
  assert_int_equal(U.n.late, 1);             /* 2 */
  assert_int_equal(U.n.missed - U.n.late, 2);/* lost: 4 and 5 (5 answered malformed) */
  assert_int_equal(U.n.bad, 1);
  assert_int_equal(U.n.foreign, 1);
  assert_int_equal(U.n.duplicates, 1);
  assert_int_equal(U.n.interlock, 1);
}

static void test_sync_output_at_start(void **st) {
  (void)st;
  assert_ok(rths_hal_udp_attach(&U, &tio, 5000, 0, &hal));
  uint32_t high = 0, first = 0;
  for (uint32_t k = 0; k < 200; ++k) {
    const uint32_t state = k < 10 ? 2u : 3u; /* ARMED, then RUNNING from k = 10 */
    tgt_write(0.0, 1, state);
    const rths_udp_cmd c = ctl_recv();
    if (c.flags & RTHS_UDP_CMD_SYNC) {
      if (!high) first = k;
      high++;
    }
  }
  assert_int_equal(first, 10);
  assert_int_equal(high, RTHS_UDP_SYNC_TICKS);
  rths_hal_in in;
  assert_ok(hal.read(hal.ctx, &in)); /* empty the bookkeeping (no replies: stale) */
}

/* the reply deadline: a read that comes before it waits for the reply, never past it */
static void *late_reply(void *arg) {
  const uint64_t echo = *(const uint64_t *)arg;
  const struct timespec d = {0, 3000000}; /* 3 ms */
  nanosleep(&d, NULL);
  ctl_reply(100 + echo, echo, 0.0042, 0);
  return NULL;
}

static void test_read_waits_until_the_deadline(void **st) {
  (void)st;
  assert_ok(rths_hal_udp_attach(&U, &tio, 5000, 50000, &hal)); /* deadline 50 ms */
  rths_hal_in in;
  memset(&in, 0, sizeof in);
  /* the reply comes 3 ms after the send: the read (right after the write) waits for it */
  tgt_write(0.001, 1, 2);
  uint64_t echo = ctl_recv().seq;
  pthread_t th;
  assert_int_equal(pthread_create(&th, NULL, late_reply, &echo), 0);
  int64_t t0 = rths_posix_now_ns();
  assert_ok(hal.read(hal.ctx, &in));
  int64_t dt = rths_posix_now_ns() - t0;
  pthread_join(th, NULL);
  assert_int_equal(in.stale, 0);
  assert_true(in.disp[0] == 0.0042);
  assert_int_equal(U.n.waited, 1);
  assert_true(dt >= 2000000 && dt < 50000000);
  /* no reply at all: the read returns at the deadline, stale, counted missed */
  tgt_write(0.002, 1, 2);
  (void)ctl_recv();
  t0 = rths_posix_now_ns();
  assert_ok(hal.read(hal.ctx, &in));
  dt = rths_posix_now_ns() - t0;
  assert_int_equal(in.stale, 1);
  assert_int_equal(U.n.missed, 1);
  assert_true(dt >= 49000000 && dt < 500000000);
  /* a reply already due: no waiting */
  tgt_write(0.003, 1, 2);
  (void)ctl_recv();
  const struct timespec d = {0, 60000000};
  nanosleep(&d, NULL);
  t0 = rths_posix_now_ns();
  assert_ok(hal.read(hal.ctx, &in));
  assert_true(rths_posix_now_ns() - t0 < 20000000);
  assert_int_equal(U.n.missed, 2);
  assert_int_equal(U.n.waited, 2);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_layout_bytes),
      cmocka_unit_test(test_parse),
      cmocka_unit_test(test_exchange_deadline_and_counts),
      cmocka_unit_test(test_sync_output_at_start),
      cmocka_unit_test(test_read_waits_until_the_deadline),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
