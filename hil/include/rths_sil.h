/*
 * rths_sil.h -- lockstep software-in-the-loop runner: the firmware tick and the
 * emulated laboratory in one process, faster than real time and deterministic (same
 * blob and seed -> bit-identical output).
 *
 * The runner consumes the very configuration blob the target receives; records with
 * tags >= 0x8000 describe the emulated laboratory (actuator, specimen, sensors, faults).
 * Per tick: the firmware's real-time loop (rths/loop.h, as on rths-target, without a
 * clock) reads the emulated laboratory (rths_lab.h: the readings of the previous tick),
 * ticks, and writes the commands, which drive one emulator step (a DAC/ADC pair in
 * lockstep).  Every telemetry sample
 * is returned (RTHS_TELEM_CHANNELS doubles per sample, channel table of
 * rths/telemetry.h), plus emulator truth channels (RTHS_SIL_TRUTH per sample).
 *
 * C API for the host package (ctypes): create / run / destroy.
 */
#ifndef RTHS_SIL_H
#define RTHS_SIL_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* truth channels per sample: true disp, true force, true velocity of actuators 0 and 1 */
#define RTHS_SIL_TRUTH 6

typedef struct rths_sil rths_sil;

/* Returns NULL on failure with *err set to a constant message (and *code, if not
 * NULL, to the rths_status). */
rths_sil *rths_sil_create(const uint8_t *blob, uint32_t len, const char **err, int *code);

/* Arm, start and run until the run ends (DONE, HOLD or ABORTED) plus `tail_ticks`
 * ticks of hold, or until max_samples samples were produced.  `chan` receives
 * max_samples x RTHS_TELEM_CHANNELS doubles (row per sample), `truth` (may be NULL)
 * max_samples x RTHS_SIL_TRUTH.  Returns the number of samples written, or -1 with
 * *err set.  *final_state receives the run state at the end. */
long rths_sil_run(rths_sil *s, double *chan, double *truth, size_t max_samples,
                  uint32_t tail_ticks, int *final_state, const char **err);

/* I/O counts of the real-time loop since create (the same counters rths-target reports
 * in its status: hal_errors, stale_reads) */
typedef struct {
  uint64_t ticks;         /* periods run (LOAD included) */
  uint64_t hal_errors;    /* backend read or write errors (= read_errors + write_errors) */
  uint64_t read_errors;   /* e.g. an injected I/O fault (emulator fault kind io_error) */
  uint64_t write_errors;  /* e.g. a failed physics step */
  uint64_t stale;         /* periods without a new sample (dropouts, failed reads) */
} rths_sil_io_counts;
void rths_sil_io(const rths_sil *s, rths_sil_io_counts *c);

/* ticks per second of the configuration, and the expected RUNNING samples */
double rths_sil_rate(const rths_sil *s);
uint32_t rths_sil_channels(void);
/* The channels the configuration uses (rths/telem_select.h: what rths-target sends),
 * indices into the whole table in table order: at most cap written, count returned. */
uint32_t rths_sil_channel_subset(const rths_sil *s, uint16_t *idx, uint32_t cap);

/* Channel k of the telemetry table (rths/telemetry.h): name, unit and description,
 * constant strings (any pointer may be NULL).  Returns 0, or -1 when k is past the last
 * defined channel (channels defined <= rths_sil_channels(), the sample width). */
int rths_sil_channel_info(uint32_t k, const char **name, const char **unit, const char **desc);

void rths_sil_destroy(rths_sil *s);

/* Stage `blob` through the firmware's configuration code and the emulator's, without
 * running anything: 0 when both accept it, else the rths_status, with `msg` (cap bytes)
 * naming the TOML key ("actuator[0].ats.window: ...").  Thread-safe (a context per
 * thread). */
int rths_sil_check(const uint8_t *blob, uint32_t len, char *msg, uint32_t cap);

/* The generated configuration decoder alone (rths_cfg_decode, both scopes): 0, or the
 * rths_status with the schema key of the field (cap bytes) and the record index. */
int rths_sil_decode(const uint8_t *blob, uint32_t len, char *key, uint32_t cap, int *index);

#ifdef __cplusplus
}
#endif
#endif
