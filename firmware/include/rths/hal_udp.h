/*
 * rths/hal_udp.h -- UDP servo-controller I/O backend (rths-target --io udp:HOST:PORT).
 *
 * The way OpenFresco's generic UDP control and the xPC-target UDP blocks attach a lab's
 * servo controller: per tick the target sends ONE command datagram and expects ONE
 * measurement datagram in reply before its next tick reads (the reply deadline is one
 * period).  The layout of both datagrams is declared once, in the tables below
 * (RTHS_UDP_CMD_FIELDS, RTHS_UDP_MEAS_FIELDS): the C structs, the encoder/decoder and
 * the documentation for a lab's controller (docs/lab-io.md, printed by
 * `rths-target --udp-layout`) all come from them.
 *
 *   byte order  little-endian; unsigned integers; f64 = IEEE 754 binary64
 *   sizes       command 160 bytes, measurement 224 bytes (RTHS_UDP_NACT = 8 slots
 *               per array; slots beyond the configured actuators are 0)
 *   sequence    the target numbers its commands 1, 2, 3, ... (seq); the controller
 *               answers each with a measurement whose `echo` is that seq and whose
 *               own `seq` counts its measurements
 *   deadline    the reply to command n must have arrived when the target's tick n+1
 *               reads, and at the latest `deadline` after the command was sent (default
 *               half a period): a read that comes earlier than that (the tick after an
 *               overrun starts right after the previous one) waits for the reply until
 *               the deadline, never longer.  A read that finds no reply to the latest command
 *               keeps the previous measurement and flags the period stale, exactly as
 *               the shared-memory backend does when no new block was published (the
 *               firmware bridges stale periods up to the sensor timeout, then trips
 *               SENSOR_LOST); a reply that arrives later is counted late and dropped
 *   errors      a malformed datagram (size, magic, version, slot count) is counted
 *               `bad`; a read that found only bad datagrams returns RTHS_E_HAL (a hal
 *               error of the loop)
 *   watchdog    the command carries `watchdog_us`: the controller holds its actuators
 *               (and sets measurement flag bit 1) when no command with a new seq has
 *               arrived for that long: a silent target (crashed, stopped, network down)
 *               never leaves the rig moving
 *   interlock   measurement flag bit 0 is the hardware E-stop / interlock chain of the
 *               lab (rths_hal_in.interlock): a tripped input is a HOLD (docs/lab-io.md)
 *   sync        command flag bit 1 is the sync output: high during the first
 *               RTHS_UDP_SYNC_TICKS ticks of every run (START), for the lab's own
 *               data acquisition; `time_ns` stamps every command (CLOCK_REALTIME)
 *
 * Core part (this header's rths_hal_udp_*, rths_udp_encode_* / _decode_*): no system
 * calls; the datagrams go through the transport the caller supplies (rths_udp_io).  The
 * sockets are librthsposix's (firmware/src/posix/udp_sock.c: rths_udp_open), used by
 * rths-target and by its peer rths-emu --io udp.
 */
#ifndef RTHS_HAL_UDP_H
#define RTHS_HAL_UDP_H

#include <stdint.h>
#include "rths/hal.h"
#include "rths/limits.h"
#include "rths/status.h"

#define RTHS_UDP_VERSION 1u
#define RTHS_UDP_NACT 8u                 /* slots per array in both datagrams */
#define RTHS_UDP_CMD_MAGIC 0x43555452u   /* "RTUC" little-endian */
#define RTHS_UDP_MEAS_MAGIC 0x4D555452u  /* "RTUM" little-endian */
#define RTHS_UDP_DRAIN 16u               /* datagrams a read takes from the socket at most */
#define RTHS_UDP_SYNC_TICKS 64u          /* sync output high this many ticks from START */
#define RTHS_UDP_WATCHDOG_PERIODS 20u    /* default watchdog: this many periods */

/* command flags / measurement flags */
#define RTHS_UDP_CMD_ENABLE 1u
#define RTHS_UDP_CMD_SYNC 2u
#define RTHS_UDP_MEAS_INTERLOCK 1u
#define RTHS_UDP_MEAS_HOLDING 2u

/* actuators served: the first min(RTHS_MAX_ACT, 8) (a build with more actuators serves
 * only the first 8 over UDP; a new layout version would carry more) */
#define RTHS_UDP_ACT (RTHS_MAX_ACT < RTHS_UDP_NACT ? RTHS_MAX_ACT : RTHS_UDP_NACT)

/* X(kind, name, type, unit, meaning): kind S = one value, A = RTHS_UDP_NACT values;
 * type U16 | U32 | U64 | F64.  The order is the byte order of the datagram. */
#define RTHS_UDP_CMD_FIELDS(X)                                                                     \
  X(S, magic, U32, "-", "0x43555452 (\"RTUC\")")                                                 \
  X(S, version, U16, "-", "layout version, 1")                                                     \
  X(S, n_act, U16, "-", "slots per array, 8")                                                      \
  X(S, seq, U64, "-", "command sequence number: 1, 2, 3, ... (+1 per datagram)")                 \
  X(S, time_ns, U64, "ns", "target's CLOCK_REALTIME when sent (UTC since 1970; PTP where run)")   \
  X(S, flags, U32, "-", "bit 0 enable (the firmware drives the actuators), bit 1 sync output")   \
  X(S, watchdog_us, U32, "us", "hold when no new command arrives for this long")                  \
  X(A, cmd_disp, F64, "m", "actuator displacement command, per actuator")                         \
  X(A, cmd_current, F64, "A", "MR damper current command, per actuator")

#define RTHS_UDP_MEAS_FIELDS(X)                                                                    \
  X(S, magic, U32, "-", "0x4D555452 (\"RTUM\")")                                                 \
  X(S, version, U16, "-", "layout version, 1")                                                     \
  X(S, n_act, U16, "-", "slots per array, 8")                                                      \
  X(S, seq, U64, "-", "measurement sequence number of the controller (+1 per datagram)")         \
  X(S, echo, U64, "-", "seq of the command this measurement answers")                            \
  X(S, flags, U32, "-", "bit 0 E-stop / interlock tripped, bit 1 holding (watchdog)")             \
  X(S, state, U32, "-", "controller's own status word (logged, not interpreted)")                  \
  X(A, disp, F64, "m", "measured actuator displacement, per actuator")                            \
  X(A, force, F64, "N", "measured force (load cell), per actuator")                               \
  X(A, current, F64, "A", "measured MR damper current, per actuator")

#define RTHS_UDP_T_U16 uint16_t
#define RTHS_UDP_T_U32 uint32_t
#define RTHS_UDP_T_U64 uint64_t
#define RTHS_UDP_T_F64 double
#define RTHS_UDP_MEMBER_S(name, T) RTHS_UDP_T_##T name;
#define RTHS_UDP_MEMBER_A(name, T) RTHS_UDP_T_##T name[RTHS_UDP_NACT];
#define RTHS_UDP_MEMBER(kind, name, T, unit, doc) RTHS_UDP_MEMBER_##kind(name, T)

/* The datagrams as C structs (native byte order; encode/decode convert).  The fields are
 * ordered so that the struct has no padding: its offsets are the datagram's. */
typedef struct { RTHS_UDP_CMD_FIELDS(RTHS_UDP_MEMBER) } rths_udp_cmd;
typedef struct { RTHS_UDP_MEAS_FIELDS(RTHS_UDP_MEMBER) } rths_udp_meas;

#define RTHS_UDP_CMD_SIZE 160u
#define RTHS_UDP_MEAS_SIZE 224u

/* One field of a layout (for encoders, decoders and the documentation). */
typedef struct {
  const char *name;
  uint32_t type;    /* size in bytes: 2, 4, 8; f64 is flagged by is_float */
  uint32_t is_float;
  uint32_t count;   /* 1 or RTHS_UDP_NACT */
  uint32_t offset;  /* bytes from the start of the datagram */
  const char *unit;
  const char *doc;
} rths_udp_field;

/* The layout tables: which 0 = command, 1 = measurement; *n fields, *size bytes. */
const rths_udp_field *rths_udp_layout(int which, uint32_t *n, uint32_t *size);

/* Encode / decode (little-endian).  encode returns the datagram size; decode returns
 * RTHS_OK, or RTHS_E_LINK_DECODE (size, magic, version or slot count wrong). */
uint32_t rths_udp_encode_cmd(const rths_udp_cmd *c, uint8_t buf[RTHS_UDP_CMD_SIZE]);
uint32_t rths_udp_encode_meas(const rths_udp_meas *m, uint8_t buf[RTHS_UDP_MEAS_SIZE]);
RTHS_MUST_CHECK rths_status rths_udp_decode_cmd(const uint8_t *buf, uint32_t n, rths_udp_cmd *c);
RTHS_MUST_CHECK rths_status rths_udp_decode_meas(const uint8_t *buf, uint32_t n, rths_udp_meas *m);

/* The transport (librthsposix's sockets, or anything else that moves datagrams).
 * Neither call may block. */
typedef struct {
  void *ctx;
  /* 0 sent, < 0 failed */
  int (*send)(void *ctx, const uint8_t *buf, uint32_t n);
  /* > 0 bytes of one datagram, 0 none pending, < 0 failed */
  int (*recv)(void *ctx, uint8_t *buf, uint32_t cap);
  /* CLOCK_REALTIME, ns (may be NULL: time_ns = 0) */
  int64_t (*realtime_ns)(void *ctx);
  /* CLOCK_MONOTONIC, ns, and: wait until a datagram is pending or t_ns has passed.  Both
   * may be NULL: no waiting for the reply (the deadline is then the next read). */
  int64_t (*now_ns)(void *ctx);
  void (*wait_until_ns)(void *ctx, int64_t t_ns);
} rths_udp_io;

/* Counters of the target side (RT thread writes; report at the end). */
typedef struct {
  uint64_t sent;         /* commands sent */
  uint64_t send_errors;  /* send failed (counted as hal errors by the loop) */
  uint64_t replies;      /* replies to the latest command, in time */
  uint64_t missed;       /* reads that found no reply to the latest command (stale) */
  uint64_t late;         /* replies to an older command (arrived after their deadline) */
  uint64_t bad;          /* malformed datagrams */
  uint64_t foreign;      /* replies echoing a command never sent */
  uint64_t duplicates;   /* a second reply to the same command */
  uint64_t interlock;    /* replies with the interlock flag set */
  uint64_t holding;      /* replies with the controller's holding (watchdog) flag set */
  uint64_t waited;       /* reads that waited for a reply (it was not yet due) */
  uint64_t first_missed_enabled; /* seq of the first command sent with enable whose reply
                                    missed its deadline (0: none); its reply would have been
                                    read by the tick that writes command seq + 1 */
} rths_udp_counts;
/* replies that never arrived: missed - late (exact once the peer has answered or
 * dropped everything sent) */

typedef struct {
  rths_udp_io io;
  uint32_t watchdog_us;
  int64_t deadline_ns;               /* reply deadline after the send */
  int64_t sent_ns;                   /* when the latest command was sent (monotonic) */
  uint64_t seq;                      /* last command sent (0: none yet) */
  uint64_t answered;                 /* highest command seq answered in time */
  uint32_t prev_state;               /* run state of the previous write (sync pulse) */
  uint32_t last_enable;              /* enable of the last command sent */
  uint32_t sync_left;                /* ticks of sync output left */
  rths_udp_meas last;                /* latest accepted measurement */
  rths_udp_counts n;
  uint8_t buf[RTHS_UDP_MEAS_SIZE + 64u];
} rths_hal_udp;

/* Target side: reset *u, keep the transport, fill *hal with this backend.
 * watchdog_us: the hold timeout the command tells the controller (> 0); deadline_us:
 * the reply deadline after the send, [0, 1e6] (0: only the next read).  RTHS_E_NULL,
 * RTHS_E_RANGE. */
RTHS_MUST_CHECK rths_status rths_hal_udp_attach(rths_hal_udp *u, const rths_udp_io *io,
                                               uint32_t watchdog_us, uint32_t deadline_us,
                                               rths_hal *hal);

/* ---- sockets (librthsposix, firmware/src/posix/udp_sock.c: system calls) ---- */
typedef struct {
  int fd;
  _Alignas(8) uint8_t peer[128]; /* struct sockaddr_storage of the peer (target: HOST:PORT) */
  uint32_t peer_len;     /* 0: not known yet (controller side: the first sender) */
  uint32_t from_peer_only; /* 1: datagrams from other addresses are ignored */
  uint32_t rcvbuf;       /* effective receive buffer, bytes (RTHS_UDP_SOCKBUF asked) */
} rths_udp_sock;

/* Socket buffers asked for (SO_RCVBUFFORCE where permitted, else up to rmem_max): a
 * process stalled for 100 ms at 4096 Hz has 410 datagrams queued; the Linux default
 * (~208 KiB, ~1 KiB per small datagram) holds ~200. */
#define RTHS_UDP_SOCKBUF (4u * 1024u * 1024u)

/* Target side: a non-blocking socket (ephemeral local port, or local_port when > 0)
 * sending to host:port (numeric or a name; loopback for the tests).  RTHS_E_RANGE (bad
 * address), RTHS_E_HAL (socket/bind failed). */
RTHS_MUST_CHECK rths_status rths_udp_open(rths_udp_sock *s, const char *host, uint16_t port,
                                         uint16_t local_port);
/* Controller side (rths-emu --io udp): bind host:port, reply to whoever sent the last
 * command.  Blocking receive with a timeout (rths_udp_wait). */
RTHS_MUST_CHECK rths_status rths_udp_listen(rths_udp_sock *s, const char *host, uint16_t port);
/* Wait up to timeout_us for a datagram (poll); 1 ready, 0 timeout, < 0 error. */
int rths_udp_wait(rths_udp_sock *s, int64_t timeout_us);
void rths_udp_close(rths_udp_sock *s);
/* The local port the socket is bound to (listen on port 0: the one the kernel chose). */
uint16_t rths_udp_local_port(const rths_udp_sock *s);
/* The transport over the socket (send to the peer, non-blocking receive, CLOCK_REALTIME). */
void rths_udp_sock_io(rths_udp_sock *s, rths_udp_io *io);
/* Parse "HOST:PORT" (HOST may be [v6]); 0 ok. */
int rths_udp_parse(const char *spec, char *host, uint32_t host_cap, uint16_t *port);
/* The layout as documentation tables (markdown), for a lab's controller. */
void rths_udp_print_layout(void *file);

#endif /* RTHS_HAL_UDP_H */
