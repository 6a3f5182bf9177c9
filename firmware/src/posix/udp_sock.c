/* udp_sock.c -- the UDP sockets of the udp I/O backend and of its peer (see
 * rths/hal_udp.h).  System calls: socket/bind at configuration time; per tick one
 * non-blocking sendto and recvfrom (MSG_DONTWAIT), and a ppoll bounded by the reply
 * deadline only when a read comes before its reply is due (after an overrun). */
#define _GNU_SOURCE /* ppoll */
#include <errno.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "rths/hal_udp.h"
#include "rths/posix.h"

_Static_assert(sizeof(struct sockaddr_storage) <= sizeof(((rths_udp_sock *)0)->peer), "peer buffer");

int rths_udp_parse(const char *spec, char *host, uint32_t host_cap, uint16_t *port) {
  if (!spec || !host || !port || host_cap < 2) return -1;
  const char *colon;
  const char *h = spec;
  size_t hl;
  if (spec[0] == '[') { /* [v6]:port */
    const char *e = strchr(spec, ']');
    if (!e || e[1] != ':') return -1;
    h = spec + 1;
    hl = (size_t)(e - h);
    colon = e + 1;
  } else {
    colon = strrchr(spec, ':');
    if (!colon) return -1;
    hl = (size_t)(colon - spec);
  }
  if (hl == 0 || hl >= host_cap) return -1;
  char *end = NULL;
  const long p = strtol(colon + 1, &end, 10);
  if (!colon[1] || *end || p < 1 || p > 65535) return -1;
  memcpy(host, h, hl);
  host[hl] = 0;
  *port = (uint16_t)p;
  return 0;
}

static rths_status resolve(const char *host, uint16_t port, int passive, struct sockaddr_storage *sa,
                           socklen_t *len, int *family) {
  struct addrinfo hints, *res = NULL;
  memset(&hints, 0, sizeof hints);
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  hints.ai_flags = passive ? AI_PASSIVE : 0;
  char ps[8];
  snprintf(ps, sizeof ps, "%u", (unsigned)port);
  if (getaddrinfo(host, ps, &hints, &res) != 0 || !res) return RTHS_E_RANGE;
  memcpy(sa, res->ai_addr, res->ai_addrlen);
  *len = res->ai_addrlen;
  *family = res->ai_family;
  freeaddrinfo(res);
  return RTHS_OK;
}

static void big_buffers(rths_udp_sock *s) {
  const int want = (int)RTHS_UDP_SOCKBUF;
  if (setsockopt(s->fd, SOL_SOCKET, SO_RCVBUFFORCE, &want, sizeof want) != 0)
    (void)setsockopt(s->fd, SOL_SOCKET, SO_RCVBUF, &want, sizeof want);
  if (setsockopt(s->fd, SOL_SOCKET, SO_SNDBUFFORCE, &want, sizeof want) != 0)
    (void)setsockopt(s->fd, SOL_SOCKET, SO_SNDBUF, &want, sizeof want);
  int got = 0;
  socklen_t gl = sizeof got;
  if (getsockopt(s->fd, SOL_SOCKET, SO_RCVBUF, &got, &gl) == 0 && got > 0) s->rcvbuf = (uint32_t)got;
}

rths_status rths_udp_open(rths_udp_sock *s, const char *host, uint16_t port, uint16_t local_port) {
  if (!s || !host) return RTHS_E_NULL;
  memset(s, 0, sizeof *s);
  s->fd = -1;
  struct sockaddr_storage sa;
  socklen_t len = 0;
  int fam = 0;
  rths_status st = resolve(host, port, 0, &sa, &len, &fam);
  if (st != RTHS_OK) return st;
  s->fd = socket(fam, SOCK_DGRAM, 0);
  if (s->fd < 0) return RTHS_E_HAL;
  big_buffers(s);
  if (local_port) {
    struct sockaddr_storage la;
    memset(&la, 0, sizeof la);
    socklen_t ll;
    if (fam == AF_INET6) {
      struct sockaddr_in6 *a = (struct sockaddr_in6 *)&la;
      a->sin6_family = AF_INET6;
      a->sin6_port = htons(local_port);
      a->sin6_addr = in6addr_any;
      ll = sizeof *a;
    } else {
      struct sockaddr_in *a = (struct sockaddr_in *)&la;
      a->sin_family = AF_INET;
      a->sin_port = htons(local_port);
      a->sin_addr.s_addr = htonl(INADDR_ANY);
      ll = sizeof *a;
    }
    if (bind(s->fd, (struct sockaddr *)&la, ll) != 0) {
      rths_udp_close(s);
      return RTHS_E_HAL;
    }
  }
  memcpy(s->peer, &sa, len);
  s->peer_len = (uint32_t)len;
  s->from_peer_only = 1;
  return RTHS_OK;
}

rths_status rths_udp_listen(rths_udp_sock *s, const char *host, uint16_t port) {
  if (!s || !host) return RTHS_E_NULL;
  memset(s, 0, sizeof *s);
  s->fd = -1;
  struct sockaddr_storage sa;
  socklen_t len = 0;
  int fam = 0;
  rths_status st = resolve(host, port, 1, &sa, &len, &fam);
  if (st != RTHS_OK) return st;
  s->fd = socket(fam, SOCK_DGRAM, 0);
  if (s->fd < 0) return RTHS_E_HAL;
  const int one = 1;
  (void)setsockopt(s->fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  big_buffers(s);
  if (bind(s->fd, (struct sockaddr *)&sa, len) != 0) {
    rths_udp_close(s);
    return RTHS_E_HAL;
  }
  return RTHS_OK;
}

int rths_udp_wait(rths_udp_sock *s, int64_t timeout_us) {
  struct pollfd p = {.fd = s->fd, .events = POLLIN, .revents = 0};
  const int ms = timeout_us <= 0 ? 0 : (int)((timeout_us + 999) / 1000);
  const int r = poll(&p, 1, ms);
  if (r < 0) return errno == EINTR ? 0 : -1;
  return r > 0 ? 1 : 0;
}

void rths_udp_close(rths_udp_sock *s) {
  if (s && s->fd >= 0) close(s->fd);
  if (s) s->fd = -1;
}

uint16_t rths_udp_local_port(const rths_udp_sock *s) {
  struct sockaddr_storage a;
  socklen_t l = sizeof a;
  if (!s || s->fd < 0 || getsockname(s->fd, (struct sockaddr *)&a, &l) != 0) return 0;
  if (a.ss_family == AF_INET6) return ntohs(((struct sockaddr_in6 *)&a)->sin6_port);
  return ntohs(((struct sockaddr_in *)&a)->sin_port);
}

static int sock_send(void *ctx, const uint8_t *buf, uint32_t n) {
  rths_udp_sock *s = (rths_udp_sock *)ctx;
  if (!s->peer_len) return -1; /* controller side before the first command */
  const ssize_t r = sendto(s->fd, buf, n, MSG_DONTWAIT, (const struct sockaddr *)s->peer,
                           (socklen_t)s->peer_len);
  return r == (ssize_t)n ? 0 : -1;
}

static int same_addr(const struct sockaddr_storage *a, const struct sockaddr_storage *b) {
  if (a->ss_family != b->ss_family) return 0;
  if (a->ss_family == AF_INET) {
    const struct sockaddr_in *x = (const struct sockaddr_in *)a, *y = (const struct sockaddr_in *)b;
    return x->sin_port == y->sin_port && x->sin_addr.s_addr == y->sin_addr.s_addr;
  }
  if (a->ss_family == AF_INET6) {
    const struct sockaddr_in6 *x = (const struct sockaddr_in6 *)a, *y = (const struct sockaddr_in6 *)b;
    return x->sin6_port == y->sin6_port && !memcmp(&x->sin6_addr, &y->sin6_addr, sizeof x->sin6_addr);
  }
  return 0;
}

static int sock_recv(void *ctx, uint8_t *buf, uint32_t cap) {
  rths_udp_sock *s = (rths_udp_sock *)ctx;
  for (;;) {
    struct sockaddr_storage from;
    socklen_t fl = sizeof from;
    const ssize_t r = recvfrom(s->fd, buf, cap, MSG_DONTWAIT, (struct sockaddr *)&from, &fl);
    if (r < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) return 0;
      if (errno == EINTR) continue;
      if (errno == ECONNREFUSED) return 0; /* ICMP from an earlier send: the peer is not up yet */
      return -1;
    }
    if (s->from_peer_only) {
      if (!same_addr(&from, (const struct sockaddr_storage *)s->peer)) continue; /* not our controller */
    } else {
      memcpy(s->peer, &from, fl); /* controller side: answer whoever commands */
      s->peer_len = (uint32_t)fl;
    }
    return (int)r;
  }
}

static int64_t sock_time(void *ctx) {
  (void)ctx;
  return rths_posix_realtime_ns();
}

static int64_t sock_now(void *ctx) {
  (void)ctx;
  return rths_posix_now_ns();
}

/* poll(2) has a millisecond timeout: ppoll's timespec gives the microseconds a reply
 * deadline needs */
static void sock_wait_until(void *ctx, int64_t t_ns) {
  rths_udp_sock *s = (rths_udp_sock *)ctx;
  const int64_t d = t_ns - rths_posix_now_ns();
  if (d <= 0) return;
  struct pollfd p = {.fd = s->fd, .events = POLLIN, .revents = 0};
  const struct timespec ts = {.tv_sec = (time_t)(d / 1000000000LL), .tv_nsec = (long)(d % 1000000000LL)};
  (void)ppoll(&p, 1, &ts, NULL);
}

void rths_udp_sock_io(rths_udp_sock *s, rths_udp_io *io) {
  io->ctx = s;
  io->send = sock_send;
  io->recv = sock_recv;
  io->realtime_ns = sock_time;
  io->now_ns = sock_now;
  io->wait_until_ns = sock_wait_until;
}

static void print_one(FILE *f, int which, const char *title) {
  uint32_t n = 0, size = 0;
  const rths_udp_field *fl = rths_udp_layout(which, &n, &size);
  fprintf(f, "%s (%u bytes, little-endian)\n\n| offset | field | type | count | unit | meaning |\n|---|---|---|---|---|---|\n",
          title, (unsigned)size);
  for (uint32_t k = 0; k < n; ++k) {
    const char *ty = fl[k].is_float ? "f64" : fl[k].type == 2 ? "u16" : fl[k].type == 4 ? "u32" : "u64";
    fprintf(f, "| %u | `%s` | %s | %u | %s | %s |\n", (unsigned)fl[k].offset, fl[k].name, ty,
            (unsigned)fl[k].count, fl[k].unit, fl[k].doc);
  }
}

void rths_udp_print_layout(void *file) {
  FILE *f = (FILE *)file;
  print_one(f, 0, "Command datagram, target -> controller, one per tick");
  fputc('\n', f);
  print_one(f, 1, "Measurement datagram, controller -> target, one reply per command");
}
