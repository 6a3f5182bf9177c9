/*
 * rths/posix.h -- librthsposix: the operating-system side of the target (and of the
 * emulated laboratory's processes), firmware/src/posix/.
 *
 * Everything that makes a system call lives here, never in the firmware core
 * (librthscore: tests/contract/test_core_symbols.py): the loop's clock, the
 * shared-memory mapping of the shm backend (rths/hal_shm.h: rths_shm_map), the UDP
 * sockets of the udp backend (rths/hal_udp.h: rths_udp_open).
 */
#ifndef RTHS_POSIX_H
#define RTHS_POSIX_H

#include <stdint.h>
#include "rths/loop.h"

/* CLOCK_MONOTONIC, ns */
int64_t rths_posix_now_ns(void);
/* CLOCK_REALTIME (UTC, PTP-disciplined where the PC runs ptp4l/phc2sys), ns since 1970 */
int64_t rths_posix_realtime_ns(void);
/* Sleep until the absolute CLOCK_MONOTONIC time t_ns (clock_nanosleep TIMER_ABSTIME,
 * resumed after signals). */
void rths_posix_sleep_until_ns(int64_t t_ns);
/* The loop clock of a real-time process: the two functions above. */
void rths_posix_clock(rths_loop_clock *c);

#endif /* RTHS_POSIX_H */
