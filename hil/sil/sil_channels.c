/* sil_channels.c -- the telemetry channel table for the host (ctypes).
 *
 * The host package reads the channel names, units and descriptions through this call
 * instead of parsing a C header of the source tree: the table is compiled into the
 * library it loads, so an installed package and the firmware can never disagree. */
#include <stddef.h>

#include "rths/telemetry.h"
#include "rths_sil.h"

int rths_sil_channel_info(uint32_t k, const char **name, const char **unit, const char **desc) {
  const char *n = rths_telem_name(k);
  if (n == NULL) return -1;
  if (name) *name = n;
  if (unit) *unit = rths_telem_unit(k);
  if (desc) *desc = rths_telem_desc(k);
  return 0;
}
