/* lab.c -- the emulated laboratory and its rths_hal backend (see rths_lab.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "rths/cfg_gen.h"
#include "rths_lab.h"
#include "sil_internal.h"

/* the lab's data acquisition of one actuator: its sensors' true offsets (emu_daq) and the
 * calibration the firmware applies (act_cal), inverted: the lab delivers lab units */
typedef struct {
  double in_gain[3], in_offset[3]; /* act_cal: SI = gain x lab + offset (disp, force, current) */
  double out_gain[2], out_offset[2]; /* act_cal: lab = gain x SI + offset (cmd, i_cmd) */
  double true_offset[3];           /* emu_daq: reading = true + offset (disp, force, -) */
} lab_daq;

struct rths_lab {
  rths_emu_config cfg;
  rths_emu *emu;
  rths_emu_meas meas;    /* latest readings, SI (the emulator's) */
  rths_emu_meas rd;      /* the same as the lab's DAQ delivers them (daq only) */
  uint32_t io;           /* I/O faults of the latest readings (RTHS_LAB_IO_*) */
  uint32_t daq;          /* 1: act_cal or emu_daq records: readings in lab units */
  lab_daq d[RTHS_EMU_MAX_ACT];
};

/* the calibration and sensor offsets of the blob (configuration time) */
static rths_status read_daq(rths_lab *lab, const uint8_t *blob, uint32_t len) {
  rths_cfg *c = malloc(sizeof *c);
  if (!c) return RTHS_E_CAPACITY;
  rths_status s = rths_cfg_decode(c, blob, len, RTHS_CFG_FIRMWARE | RTHS_CFG_EMULATOR);
  if (s == RTHS_OK) {
    for (uint32_t k = 0; k < c->run.n_act && k < RTHS_EMU_MAX_ACT; ++k) {
      lab_daq *d = &lab->d[k];
      rths_cfg_act_cal r;
      if (c->have_act_cal[k]) r = c->act_cal[k];
      else rths_cfg_act_cal_default(&r);
      rths_cfg_emu_daq q;
      if (c->have_emu_daq[k]) q = c->emu_daq[k];
      else rths_cfg_emu_daq_default(&q);
      if (c->have_act_cal[k] || c->have_emu_daq[k]) lab->daq = 1;
      d->in_gain[0] = r.disp_gain;
      d->in_offset[0] = r.disp_offset;
      d->in_gain[1] = r.force_gain;
      d->in_offset[1] = r.force_offset;
      d->in_gain[2] = r.current_gain;
      d->in_offset[2] = r.current_offset;
      d->out_gain[0] = r.cmd_gain;
      d->out_offset[0] = r.cmd_offset;
      d->out_gain[1] = r.i_cmd_gain;
      d->out_offset[1] = r.i_cmd_offset;
      d->true_offset[0] = q.disp_offset;
      d->true_offset[1] = q.force_offset;
      d->true_offset[2] = 0.0;
    }
  }
  free(c);
  return s;
}

rths_status rths_lab_create(rths_lab **out, const uint8_t *blob, uint32_t len, const char **what) {
  if (!out) return RTHS_E_NULL;
  *out = NULL;
  if (!blob) return RTHS_E_NULL;
  rths_lab *lab = calloc(1, sizeof *lab);
  if (!lab) return RTHS_E_CAPACITY;
  rths_status s = rths_sil_emu_config(blob, len, &lab->cfg, what);
  if (s == RTHS_OK) s = read_daq(lab, blob, len);
  if (s == RTHS_OK) s = rths_emu_create(&lab->emu, &lab->cfg);
  if (s != RTHS_OK) {
    rths_lab_destroy(lab);
    return s;
  }
  *out = lab;
  return RTHS_OK;
}

void rths_lab_destroy(rths_lab *lab) {
  if (!lab) return;
  if (lab->emu) rths_emu_destroy(lab->emu);
  free(lab);
}

rths_status rths_lab_renew(rths_lab *lab) {
  if (!lab) return RTHS_E_NULL;
  rths_emu *e = NULL;
  const rths_status s = rths_emu_create(&e, &lab->cfg);
  if (s != RTHS_OK) return s;
  rths_emu_destroy(lab->emu);
  lab->emu = e;
  memset(&lab->meas, 0, sizeof lab->meas);
  memset(&lab->rd, 0, sizeof lab->rd);
  lab->io = 0;
  return RTHS_OK;
}

double rths_lab_rate(const rths_lab *lab) { return 1.0 / lab->cfg.dt; }
int rths_lab_n_act(const rths_lab *lab) { return lab->cfg.n_act; }
const rths_emu_config *rths_lab_config(const rths_lab *lab) { return &lab->cfg; }
const rths_emu_meas *rths_lab_meas(const rths_lab *lab) { return &lab->meas; }
const rths_emu_meas *rths_lab_readings(const rths_lab *lab) { return lab->daq ? &lab->rd : &lab->meas; }
uint32_t rths_lab_io(const rths_lab *lab) { return lab->io; }

/* I/O faults scheduled for the readings of emulator tick k */
static uint32_t io_faults(const rths_emu_config *c, uint64_t k) {
  uint32_t io = 0;
  for (int j = 0; j < c->n_faults; ++j) {
    const rths_emu_fault *f = &c->faults[j];
    if (k < f->tick || k >= f->tick + f->duration) continue;
    if (f->kind == RTHS_EMU_FAULT_IO_ERROR) io |= RTHS_LAB_IO_ERROR;
    else if (f->kind == RTHS_EMU_FAULT_INTERLOCK) io |= RTHS_LAB_INTERLOCK;
  }
  return io;
}

/* the commands the lab's controller receives (lab units) as SI, and its readings as the
 * lab's DAQ delivers them: the firmware's act_cal inverted, plus the sensors' offsets */
static void daq_out(rths_lab *lab) {
  rths_emu_meas *r = &lab->rd;
  *r = lab->meas;
  for (int a = 0; a < lab->cfg.n_act; ++a) {
    const lab_daq *d = &lab->d[a];
    r->disp[a] = (lab->meas.disp[a] + d->true_offset[0] - d->in_offset[0]) / d->in_gain[0];
    r->force[a] = (lab->meas.force[a] + d->true_offset[1] - d->in_offset[1]) / d->in_gain[1];
    r->current[a] = (lab->meas.current[a] - d->in_offset[2]) / d->in_gain[2];
  }
}

rths_status rths_lab_step(rths_lab *lab, const double *cmd_disp, const double *cmd_current) {
  const uint64_t k = lab->meas.tick; /* steps so far: this step is tick k */
  static const double zero[RTHS_EMU_MAX_ACT];
  const double *cd = cmd_disp ? cmd_disp : zero, *cc = cmd_current ? cmd_current : zero;
  double si_d[RTHS_EMU_MAX_ACT], si_c[RTHS_EMU_MAX_ACT];
  if (lab->daq) {
    for (int a = 0; a < lab->cfg.n_act; ++a) {
      si_d[a] = (cd[a] - lab->d[a].out_offset[0]) / lab->d[a].out_gain[0];
      si_c[a] = (cc[a] - lab->d[a].out_offset[1]) / lab->d[a].out_gain[1];
    }
    cd = si_d;
    cc = si_c;
  }
  rths_status s = rths_emu_step(lab->emu, cd, cc, &lab->meas);
  if (s != RTHS_OK) {
    /* a failed physics step is a lab failure: NaN readings, so the firmware's input
     * guards trip exactly as they would on a broken sensor */
    for (int a = 0; a < lab->cfg.n_act; ++a) lab->meas.disp[a] = lab->meas.force[a] = NAN;
    s = RTHS_E_HAL;
  }
  if (lab->daq) daq_out(lab);
  lab->io = io_faults(&lab->cfg, k);
  return s;
}

/* ---- the rths_hal backend (lockstep) ---- */

static rths_status lab_read(void *ctx, rths_hal_in *in) {
  const rths_lab *lab = (const rths_lab *)ctx;
  if (lab->io & RTHS_LAB_IO_ERROR) return RTHS_E_HAL; /* *in unchanged */
  const rths_emu_meas *m = lab->daq ? &lab->rd : &lab->meas;
  in->tick = m->tick;
  /* the first n_act entries: the others are never written (0 from the caller's reset) */
  for (int a = 0; a < lab->cfg.n_act; ++a) {
    in->disp[a] = m->disp[a];
    in->force[a] = m->force[a];
    in->current[a] = m->current[a];
  }
  in->stale = m->dropped ? 1u : 0u;
  in->interlock = (lab->io & RTHS_LAB_INTERLOCK) ? 1u : 0u;
  return RTHS_OK;
}

static rths_status lab_write(void *ctx, const rths_hal_out *out) {
  rths_lab *lab = (rths_lab *)ctx;
  if (out->state == 0u) return RTHS_OK; /* IDLE: no configuration yet, the lab at rest */
  return rths_lab_step(lab, out->cmd_disp, out->cmd_current);
}

void rths_lab_hal(rths_lab *lab, rths_hal *hal) {
  hal->ctx = lab;
  hal->read = lab_read;
  hal->write = lab_write;
  hal->name = "emu";
}
