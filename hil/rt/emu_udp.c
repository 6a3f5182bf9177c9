/* emu_udp.c -- rths-emu over UDP: the peer of rths-target --io udp:HOST:PORT, as a lab's
 * servo controller would be (the layout of rths/hal_udp.h, docs/lab-io.md).
 *
 * Command-driven, like OpenFresco's generic UDP control: every command datagram advances
 * the emulated lab one tick and is answered at once with one measurement datagram
 * (echo = the command's seq).  With every reply in time the data are those of the
 * lockstep SIL run (tick n reads the answer to command n-1).
 *
 * Watchdog: when no command with a new seq has arrived for the watchdog time the last
 * command carried while it had enable set, the controller holds (the emulated actuator
 * keeps its last command, as a servo controller's hold) and sets flag bit 1 (holding)
 * in its replies until commands resume; each such silence counts one watchdog trip.
 *
 * Injected faults: --drop-every K withholds the reply to every command whose seq is a
 * multiple of K while enable is set (reply loss, counted `dropped`); the lab's I/O faults
 * (rths_lab_io): io_error sends the reply malformed (bad magic: the target counts a hal
 * error), interlock sets flag bit 0. */
#include <stdio.h>
#include <string.h>

#include "emu_rt.h"
#include "rths/hal_udp.h"
#include "rths/posix.h"

#define FIRST_WAIT_US 100000 /* poll slice before the first command, us */

int emu_run_udp(rths_lab *lab, const char *spec, double wait_s, uint32_t drop_every, stats *st) {
  char host[256];
  uint16_t port = 0;
  if (rths_udp_parse(spec, host, sizeof host, &port) != 0) {
    fprintf(stderr, "rths-emu: --io udp:%s: need HOST:PORT (the address rths-target sends to)\n", spec);
    return 1;
  }
  rths_udp_sock sock;
  rths_status s = rths_udp_listen(&sock, host, port);
  if (s != RTHS_OK) {
    fprintf(stderr, "rths-emu: --io udp:%s: %s\n", spec, rths_status_str(s));
    return 1;
  }
  rths_udp_io io;
  rths_udp_sock_io(&sock, &io);
  st->io = "udp";
  fprintf(stderr, "rths-emu: udp: listening on %s, receive buffer %u bytes\n", spec, (unsigned)sock.rcvbuf);
  const int n_act = rths_lab_n_act(lab);
  const rths_emu_meas *em = rths_lab_readings(lab);
  uint8_t buf[RTHS_UDP_CMD_SIZE + 64u], out[RTHS_UDP_MEAS_SIZE];
  rths_udp_cmd c;
  rths_udp_meas m;
  memset(&m, 0, sizeof m);
  m.magic = RTHS_UDP_MEAS_MAGIC;
  m.version = RTHS_UDP_VERSION;
  m.n_act = RTHS_UDP_NACT;
  uint64_t last_seq = 0;
  uint32_t watchdog_us = 0, enabled = 0, holding = 0;
  int64_t t_last = 0;
  const int64_t t_start = now_ns();
  int64_t t_loop = 0;
  while (!g_quit) {
    if (g_fresh) { /* SIGHUP: a fresh specimen */
      g_fresh = 0;
      if (rths_lab_renew(lab) == RTHS_OK) fprintf(stderr, "rths-emu: SIGHUP: emulator re-created (fresh specimen)\n");
      else st->emu_errors++;
    }
    /* wait for a command: until the watchdog of the last one, else in slices */
    int64_t slice = FIRST_WAIT_US;
    if (last_seq && enabled && !holding) {
      slice = (int64_t)watchdog_us - (now_ns() - t_last) / 1000;
      if (slice < 0) slice = 0;
    }
    const int w = rths_udp_wait(&sock, slice);
    if (w < 0) {
      fprintf(stderr, "rths-emu: --io udp: poll failed\n");
      rths_udp_close(&sock);
      return 1;
    }
    if (w == 0) {
      if (!last_seq && wait_s > 0.0 && (double)(now_ns() - t_start) > wait_s * 1e9) {
        fprintf(stderr, "rths-emu: no target sent to %s within %.0f s\n", spec, wait_s);
        rths_udp_close(&sock);
        return 1;
      }
      if (last_seq && enabled && !holding && (now_ns() - t_last) / 1000 >= (int64_t)watchdog_us) {
        holding = 1; /* a silent target: hold */
        st->watchdog_trips++;
        event(st, last_seq, 'w');
        fprintf(stderr, "rths-emu: watchdog: no command for %.1f ms while enabled: holding\n",
                (double)watchdog_us / 1e3);
      }
      continue;
    }
    /* every pending command, in arrival order */
    for (;;) {
      const int r = io.recv(io.ctx, buf, (uint32_t)sizeof buf);
      if (r <= 0) break;
      const int64_t tr = now_ns();
      if (rths_udp_decode_cmd(buf, (uint32_t)r, &c) != RTHS_OK) {
        st->bad++;
        continue;
      }
      if (last_seq && c.seq <= last_seq) {
        st->old++;
        continue;
      }
      if (!t_loop) t_loop = tr;
      if (c.time_ns) lat_add(&st->age, rths_posix_realtime_ns() - (int64_t)c.time_ns); /* one-way: sent -> seen */
      if (last_seq && c.seq > last_seq + 1u) {
        st->skipped += c.seq - last_seq - 1u;
        if (c.flags & RTHS_UDP_CMD_ENABLE) st->skipped_enabled += c.seq - last_seq - 1u;
        event(st, last_seq + 1u, 's');
      }
      last_seq = c.seq;
      t_last = tr;
      watchdog_us = c.watchdog_us;
      enabled = (c.flags & RTHS_UDP_CMD_ENABLE) != 0;
      if (holding) {
        holding = 0;
        fprintf(stderr, "rths-emu: watchdog: commands resumed at seq %llu\n", (unsigned long long)c.seq);
      }
      if (enabled) st->enabled++;
      if (rths_lab_step(lab, c.cmd_disp, c.cmd_current) != RTHS_OK) st->emu_errors++;
      const uint32_t labio = rths_lab_io(lab);
      m.seq++;
      m.echo = c.seq;
      m.flags = ((labio & RTHS_LAB_INTERLOCK) ? RTHS_UDP_MEAS_INTERLOCK : 0u) |
                (holding ? RTHS_UDP_MEAS_HOLDING : 0u);
      for (int k = 0; k < n_act && k < (int)RTHS_UDP_NACT; ++k) {
        m.disp[k] = em->disp[k];
        m.force[k] = em->force[k];
        m.current[k] = em->current[k];
      }
      if (labio & RTHS_LAB_INTERLOCK) st->interlock++;
      st->exchanges++;
      if (drop_every && enabled && c.seq % drop_every == 0) {
        st->dropped++;
        event(st, c.seq, 'd');
        continue;
      }
      (void)rths_udp_encode_meas(&m, out);
      if (labio & RTHS_LAB_IO_ERROR) {
        out[0] ^= 0xFFu; /* bad magic: the target's read fails */
        st->corrupted++;
        event(st, c.seq, 'c');
      }
      if (io.send(io.ctx, out, RTHS_UDP_MEAS_SIZE) != 0) {
        st->emu_errors++;
        continue;
      }
      st->replies++;
      lat_add(&st->oneway, now_ns() - tr);
    }
  }
  st->seconds = t_loop ? (double)(now_ns() - t_loop) / 1e9 : 0.0;
  rths_udp_close(&sock);
  return 0;
}
