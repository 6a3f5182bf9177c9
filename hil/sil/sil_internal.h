/* sil_internal.h -- emulator records of the configuration blob (tags >= 0x8000). */
#ifndef RTHS_SIL_INTERNAL_H
#define RTHS_SIL_INTERNAL_H
#include <stdint.h>
#include "rths/status.h"
#include "rths_emu/emu.h"

/* The emulator records (tags >= 0x8000) are declared in firmware/schema/records.toml
 * and decoded by the generated rths_cfg_decode (rths/cfg_gen.h). */
/* Builds the emulator configuration from the blob (RUN record gives dt and n_act).
 * On failure *what names the problem. */
rths_status rths_sil_emu_config(const uint8_t *blob, uint32_t len, rths_emu_config *cfg,
                                const char **what);
#endif
