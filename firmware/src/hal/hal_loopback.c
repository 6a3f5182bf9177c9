/* hal_loopback.c -- the loopback I/O backend (see rths/hal_loopback.h). */
#include <string.h>

#include "rths/hal_loopback.h"

static rths_status loop_read(void *ctx, rths_hal_in *in) {
  const rths_hal_loopback *l = (const rths_hal_loopback *)ctx;
  if (!l || !in) return RTHS_E_HAL;
  memset(in, 0, sizeof *in);
  in->tick = l->tick;
  memcpy(in->disp, l->last.cmd_disp, sizeof in->disp);
  memcpy(in->current, l->last.cmd_current, sizeof in->current);
  return RTHS_OK;
}

static rths_status loop_write(void *ctx, const rths_hal_out *out) {
  rths_hal_loopback *l = (rths_hal_loopback *)ctx;
  if (!l || !out) return RTHS_E_HAL;
  l->last = *out;
  l->tick++;
  return RTHS_OK;
}

rths_status rths_hal_loopback_attach(rths_hal_loopback *l, rths_hal *hal) {
  if (!l || !hal) return RTHS_E_NULL;
  memset(l, 0, sizeof *l);
  hal->ctx = l;
  hal->read = loop_read;
  hal->write = loop_write;
  hal->name = "loopback";
  return RTHS_OK;
}
