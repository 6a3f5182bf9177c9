/*
 * rths_lab.h -- the emulated laboratory: the emulator (rths_emu/emu.h) built from a
 * configuration blob's emulator records (tags >= 0x8000), its scheduled I/O faults, and
 * the laboratory as an rths_hal backend.
 *
 * One piece of code for every place the emulated lab appears:
 *   lockstep SIL       hil/sil/sil.c: rths_lab_hal() driven by rths_loop_step (no clock)
 *   rths-target        --io emu:BLOB: the same backend driven by the target's real-time
 *                      loop (rths/loop.h with the POSIX clock), in-process
 *   rths-emu           the lab as its own process (hil/rt/): rths_lab_step() once per
 *                      exchange, peer of rths-target's shm and udp backends
 *
 * As an rths_hal backend (lockstep, one exchange per period): write() advances the
 * emulator one tick with the commands, the next read() returns the readings of that
 * tick (a DAC/ADC pair: tick n reads the answer to command n-1).  While the firmware is
 * IDLE (no configuration loaded yet, rths_hal_out.state == 0) the lab stays at rest and
 * is not stepped: its first step is the LOAD tick, in the SIL runner and on the target
 * alike, so the emulator's tick counter (fault schedule, noise draws) starts there.
 *
 * I/O faults ([[emulator.fault]] kinds RTHS_EMU_FAULT_IO_ERROR / _INTERLOCK, scheduled in
 * emulator ticks like the sensor faults: tick k = the readings of the k-th step, 0 =
 * the LOAD tick): the backend's read() of affected readings fails with RTHS_E_HAL
 * (leaving *in unchanged: the loop counts a hal error and a stale period), or reports
 * the E-stop / interlock input tripped (rths_hal_in.interlock).  rths-emu applies them
 * to its exchange (rths_lab_io()).
 *
 * A failed physics step (CVODE) is a laboratory failure: write() returns RTHS_E_HAL and
 * the readings become NaN (the firmware's input guards trip as on a broken sensor).
 */
#ifndef RTHS_LAB_H
#define RTHS_LAB_H

#include <stdint.h>

#include "rths/hal.h"
#include "rths/status.h"
#include "rths_emu/emu.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct rths_lab rths_lab;

/* I/O fault flags of the latest readings (rths_lab_io) */
#define RTHS_LAB_IO_ERROR 1u
#define RTHS_LAB_INTERLOCK 2u

/* Build the lab from a configuration blob (allocates).  On failure *out is NULL and
 * *what (may be NULL) names the problem for an emulator-record error. */
RTHS_MUST_CHECK rths_status rths_lab_create(rths_lab **out, const uint8_t *blob, uint32_t len,
                                           const char **what);
void rths_lab_destroy(rths_lab *lab);
/* A fresh specimen: re-create the emulator from the same records (allocates; readings
 * and tick counter back to 0).  On failure the old emulator is kept. */
RTHS_MUST_CHECK rths_status rths_lab_renew(rths_lab *lab);

double rths_lab_rate(const rths_lab *lab);      /* tick rate of the blob's RUN record, Hz */
int rths_lab_n_act(const rths_lab *lab);
const rths_emu_config *rths_lab_config(const rths_lab *lab);

/* One exchange: advance the emulator one tick with the commands (cmd_disp[n_act] m,
 * cmd_current[n_act] A, may be NULL); the readings are rths_lab_meas().  RTHS_E_HAL
 * when the physics step failed (readings NaN).  No heap use. */
RTHS_MUST_CHECK rths_status rths_lab_step(rths_lab *lab, const double *cmd_disp,
                                         const double *cmd_current);
const rths_emu_meas *rths_lab_meas(const rths_lab *lab);
/* The readings as the lab's data acquisition delivers them (what a peer publishes and the
 * backend's read returns): rths_lab_meas() itself, or, with [actuator.calibration]
 * (act_cal) or emulated sensor offsets (emu_daq) in the blob, in lab units: the
 * calibration the firmware applies, inverted, of the readings plus the sensors' true
 * offsets.  Commands given to rths_lab_step are then lab units as well. */
const rths_emu_meas *rths_lab_readings(const rths_lab *lab);
/* I/O faults scheduled for the latest readings: RTHS_LAB_IO_ERROR | RTHS_LAB_INTERLOCK */
uint32_t rths_lab_io(const rths_lab *lab);

/* The lab as an rths_hal backend (name "emu"). */
void rths_lab_hal(rths_lab *lab, rths_hal *hal);

#ifdef __cplusplus
}
#endif
#endif /* RTHS_LAB_H */
