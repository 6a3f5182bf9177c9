/*
 * rths/telem_select.h -- the telemetry channels a configuration uses.
 *
 * A telemetry sample is read in the layout of the whole channel table (rths/telemetry.h:
 * per-actuator channels for every actuator of the build).  What goes on the wire, into
 * the run files and -- per sample -- into the firmware's ring (by need) is the subset the
 * active configuration uses, in table order (computed once when it is staged):
 *   always              t, tick, state, fault, tick_ns
 *   actuator k < n_act  act{k}.target, .cmd, .disp, .force; .i_cmd, .i_meas with an MR damper
 *   ATS on actuator 0   ats.a0 .. ats.delay
 *   monitor.dofs        mon0 .. mon{n_monitor - 1}
 *   IFF on actuator 0   iff.qd;  MR on actuator 0: mr.f_desired
 *   a structural model  ag
 * Without a valid configuration: the whole table.  The target sends the list with the
 * channel_table message (firmware/msg/channel_table.lcm) and batches only these channels;
 * the SIL runner returns the same subset (rths_sil_channel_subset).
 */
#ifndef RTHS_TELEM_SELECT_H
#define RTHS_TELEM_SELECT_H

#include <stdint.h>

#include "rths/exec.h"

/* Channel indices (into the whole table) the active configuration of x uses, in table
 * order: writes at most cap of them to idx and returns how many there are (<=
 * RTHS_TELEM_CHANNELS).  Reads the active slot only (the comm thread may call it; the
 * slot changes on LOAD only).  No allocation, no system call. */
uint32_t rths_exec_telem_select(const rths_exec *x, uint16_t *idx, uint32_t cap);

/* The table id of a channel list: CRC-32 (IEEE) of idx[0..n) as little-endian 16-bit
 * integers (what channel_table.table_id and telemetry.table_id carry). */
uint32_t rths_exec_telem_table_id(const uint16_t *idx, uint32_t n);

#endif /* RTHS_TELEM_SELECT_H */
