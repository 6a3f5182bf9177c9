/* sil_check.c -- stage a blob through the firmware's own configuration code, without
 * running it (rths_sil_check): the host's `rths compile` refuses exactly what a target
 * would refuse, with the firmware's message and the TOML key it names. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rths/cfg_gen.h"
#include "rths/exec.h"
#include "rths_emu/emu.h"
#include "rths_sil.h"
#include "sil_internal.h"

/* one staging context per thread (ctypes releases the GIL), allocated on first use */
static _Thread_local rths_exec *g_x;

int rths_sil_check(const uint8_t *blob, uint32_t len, char *msg, uint32_t cap) {
  if (msg && cap) msg[0] = '\0';
  if (!g_x) {
    /* calloc: zero pages that are touched only as far as the staged configurations go
     * (aligned inside the block; the context lives as long as the thread) */
    void *raw = calloc(1, sizeof(rths_exec) + 64u);
    if (!raw) {
      if (msg && cap) snprintf(msg, cap, "out of memory");
      return (int)RTHS_E_CAPACITY;
    }
    g_x = (rths_exec *)(((uintptr_t)raw + 63u) & ~(uintptr_t)63u);
    if (rths_exec_init_zeroed(g_x) != RTHS_OK) return (int)RTHS_E_NULL;
  }
  rths_status st = rths_exec_stage_blob(g_x, blob, len);
  if (st != RTHS_OK) {
    int32_t idx = -1;
    const char *key = rths_exec_stage_key(g_x, &idx);
    const char *why = rths_exec_stage_why(g_x);
    if (msg && cap) {
      char k[160];
      k[0] = '\0';
      if (key) {
        const char *b = strstr(key, "[]");
        if (b && idx >= 0)
          snprintf(k, sizeof k, "%.*s[%d]%s", (int)(b - key), key, (int)idx, b + 2);
        else
          snprintf(k, sizeof k, "%s", key);
      }
      snprintf(msg, cap, "%s%s%s (firmware: %s)", k, k[0] ? ": " : "", why ? why : "rejected",
               rths_status_str(st));
    }
    return (int)st;
  }
  rths_emu_config ecfg;
  const char *what = NULL;
  st = rths_sil_emu_config(blob, len, &ecfg, &what);
  if (st != RTHS_OK) {
    if (msg && cap) snprintf(msg, cap, "emulator: %s (%s)", what ? what : "rejected", rths_status_str(st));
    return (int)st;
  }
  return 0;
}

int rths_sil_decode(const uint8_t *blob, uint32_t len, char *key, uint32_t cap, int *index) {
  static _Thread_local rths_cfg *c;
  if (key && cap) key[0] = '\0';
  if (index) *index = -1;
  if (!c) c = malloc(sizeof *c);
  if (!c) return (int)RTHS_E_CAPACITY;
  const rths_status st = rths_cfg_decode(c, blob, len, RTHS_CFG_FIRMWARE | RTHS_CFG_EMULATOR);
  if (st != RTHS_OK) {
    if (key && cap && c->err.def) snprintf(key, cap, "%s", c->err.def->key);
    if (index) *index = c->err.index;
  }
  return (int)st;
}
