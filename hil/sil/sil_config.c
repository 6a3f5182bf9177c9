/* sil_config.c -- the emulator configuration from the blob's emulator records.
 * The generated decoder (rths/cfg_gen.h, from firmware/schema/records.toml) checks every
 * record and field; here the records become an rths_emu_config, with a NaN parameter
 * meaning the emulator's own nominal value (one source of truth: hil/emu/emu.c). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "rths/cfg_gen.h"
#include "sil_internal.h"

static double pick(double v, double dflt) { return isnan(v) ? dflt : v; }

static rths_status bad(const char **what, const char *msg, rths_status code) {
  if (what) *what = msg;
  return code;
}

static void act_model(rths_emu_act_config *a, const rths_cfg_emu_act *r) {
  a->kind = (rths_emu_act_kind)r->kind;
  a->m_act = r->m_act;
  a->stroke = r->stroke;
  a->v_max = r->v_max;
  a->f_max = r->f_max;
  switch (r->kind) {
    case RTHS_CFG_EMU_ACT_BENCHMARK: {
      const rths_cfg_emu_act_benchmark *q = &r->v.benchmark;
      rths_emu_bench_param d, *b = &a->bench;
      rths_emu_bench_nominal(&d);
      b->gain = pick(q->gain, d.gain);
      b->a1b0 = pick(q->a1b0, d.a1b0);
      b->a2 = pick(q->a2, d.a2);
      b->beta1 = pick(q->beta1, d.beta1);
      b->beta2 = pick(q->beta2, d.beta2);
      b->a3 = pick(q->a3, d.a3);
      b->perturb = (int)pick(q->perturb, (double)d.perturb);
      b->sigma_beta1 = pick(q->sigma_beta1, d.sigma_beta1);
      b->sigma_beta2 = pick(q->sigma_beta2, d.sigma_beta2);
      b->sigma_a3 = pick(q->sigma_a3, d.sigma_a3);
      b->sigma_ke = pick(q->sigma_ke, d.sigma_ke);
      break;
    }
    case RTHS_CFG_EMU_ACT_SERVO: {
      const rths_cfg_emu_act_servo *q = &r->v.servo;
      rths_emu_servo_param d, *v = &a->servo;
      rths_emu_servo_carrion_spencer(&d);
      v->K_p = pick(q->K_p, d.K_p);
      v->tau_v = pick(q->tau_v, d.tau_v);
      v->k_v = pick(q->k_v, d.k_v);
      v->K_q = pick(q->K_q, d.K_q);
      v->K_c = pick(q->K_c, d.K_c);
      v->A = pick(q->A, d.A);
      v->C_l = pick(q->C_l, d.C_l);
      v->V_t = pick(q->V_t, d.V_t);
      v->beta_e = pick(q->beta_e, d.beta_e);
      break;
    }
    case RTHS_CFG_EMU_ACT_DELAY_LAG: {
      const rths_cfg_emu_act_delay_lag *q = &r->v.delay_lag;
      rths_emu_delay_lag_param *d = &a->delay_lag;
      d->tau = q->tau;
      d->order = (int)q->order;
      d->T = q->T;
      d->wn = q->wn;
      d->zeta = q->zeta;
      d->gain = q->gain;
      break;
    }
  }
}

static void act_specimen(rths_emu_spec_config *sp, const rths_cfg_emu_spec *r) {
  sp->kind = (rths_emu_spec_kind)r->kind;
  sp->toggle_C0 = r->toggle_c0;
  sp->toggle_f = r->toggle_f;
  switch (r->kind) {
    case RTHS_CFG_EMU_SPEC_NONE: break;
    case RTHS_CFG_EMU_SPEC_MSD:
      sp->msd.m = r->v.msd.m;
      sp->msd.c = r->v.msd.c;
      sp->msd.k = r->v.msd.k;
      break;
    case RTHS_CFG_EMU_SPEC_MAXWELL: {
      rths_emu_maxwell_param d;
      rths_emu_maxwell_taylor600(&d);
      sp->maxwell.C_D = pick(r->v.maxwell.c_d, d.C_D);
      sp->maxwell.alpha = pick(r->v.maxwell.alpha, d.alpha);
      sp->maxwell.K_D = pick(r->v.maxwell.k_d, d.K_D);
      break;
    }
    case RTHS_CFG_EMU_SPEC_CUREE: {
      const rths_cfg_emu_spec_curee *q = &r->v.curee;
      rths_emu_curee_param d, *cu = &sp->curee;
      rths_emu_curee_seed001(&d);
      cu->F0 = pick(q->f0, d.F0);
      cu->FI = pick(q->fi, d.FI);
      cu->du = pick(q->du, d.du);
      cu->K0 = pick(q->k0, d.K0);
      cu->r1 = pick(q->r1, d.r1);
      cu->r2 = pick(q->r2, d.r2);
      cu->r3 = pick(q->r3, d.r3);
      cu->r4 = pick(q->r4, d.r4);
      cu->alpha = pick(q->alpha, d.alpha);
      cu->beta = pick(q->beta, d.beta);
      break;
    }
    case RTHS_CFG_EMU_SPEC_MR: {
      const rths_cfg_emu_spec_mr *q = &r->v.mr;
      rths_emu_mr_param d, *m = &sp->mr;
      rths_emu_mr_spencer1997(&d);
      m->c0a = pick(q->c0a, d.c0a);
      m->c0b = pick(q->c0b, d.c0b);
      m->k0 = pick(q->k0, d.k0);
      m->c1a = pick(q->c1a, d.c1a);
      m->c1b = pick(q->c1b, d.c1b);
      m->k1 = pick(q->k1, d.k1);
      m->x0 = pick(q->x0, d.x0);
      m->alpha_a = pick(q->alpha_a, d.alpha_a);
      m->alpha_b = pick(q->alpha_b, d.alpha_b);
      m->gamma = pick(q->gamma, d.gamma);
      m->beta = pick(q->beta, d.beta);
      m->A = pick(q->A, d.A);
      m->n = pick(q->n, d.n);
      m->eta = pick(q->eta, d.eta);
      m->v_max = pick(q->v_max, d.v_max);
      break;
    }
  }
}

static void act_sensors(rths_emu_sensor_config *se, const rths_cfg_emu_sensor *r) {
  se->noise_rms[RTHS_EMU_CH_DISP] = r->disp_noise;
  se->noise_rms[RTHS_EMU_CH_FORCE] = r->force_noise;
  se->noise_rms[RTHS_EMU_CH_CURRENT] = r->current_noise;
  se->adc_bits[RTHS_EMU_CH_DISP] = (int)r->disp_bits;
  se->adc_bits[RTHS_EMU_CH_FORCE] = (int)r->force_bits;
  se->adc_bits[RTHS_EMU_CH_CURRENT] = (int)r->current_bits;
  se->full_scale[RTHS_EMU_CH_DISP] = r->disp_full_scale;
  se->full_scale[RTHS_EMU_CH_FORCE] = r->force_full_scale;
  se->full_scale[RTHS_EMU_CH_CURRENT] = r->current_full_scale;
}

rths_status rths_sil_emu_config(const uint8_t *blob, uint32_t len, rths_emu_config *cfg,
                                const char **what) {
  rths_cfg *c = malloc(sizeof *c); /* configuration time, host side: not the firmware core */
  if (!c) return bad(what, "out of memory", RTHS_E_CAPACITY);
  rths_status s = rths_cfg_decode(c, blob, len, RTHS_CFG_FIRMWARE | RTHS_CFG_EMULATOR);
  if (s != RTHS_OK) {
    const char *w = rths_cfg_why(c);
    free(c);
    return bad(what, w ? w : "configuration rejected", s);
  }
  rths_emu_config e;
  rths_emu_config_default(&e);
  const rths_emu_act_config def = e.act[0];
  for (int k = 0; k < RTHS_EMU_MAX_ACT; ++k) e.act[k] = def;
  e.dt = 1.0 / c->run.rate_hz;
  e.n_act = (int)c->run.n_act;
  if (c->have_emu_global) {
    e.seed = c->emu_global.seed;
    e.cv_rtol = c->emu_global.rtol;
  }
  for (uint32_t k = 0; k < c->run.n_act; ++k) {
    rths_emu_act_config *a = &e.act[k];
    if (c->have_emu_act[k]) act_model(a, &c->emu_act[k]);
    if (c->have_emu_spec[k]) act_specimen(&a->spec, &c->emu_spec[k]);
    if (c->have_emu_sensor[k]) act_sensors(&a->sensor, &c->emu_sensor[k]);
  }
  if (c->have_emu_coupled) { /* the actuators drive one frame node (rths_emu/coupled.h) */
    const rths_cfg_emu_coupled *q = &c->emu_coupled;
    rths_emu_coupled_config *p = &e.coupled;
    p->on = 1;
    p->k_link = q->k_link;
    p->c_link = q->c_link;
    p->m[0] = q->m_x;
    p->m[1] = q->m_y;
    p->m[2] = q->j_z;
    p->k[0] = q->k_x;
    p->k[1] = q->k_y;
    p->k[2] = q->k_rz;
    p->c[0] = q->c_x;
    p->c[1] = q->c_y;
    p->c[2] = q->c_rz;
    for (uint32_t k = 0; k < c->run.n_act && k < RTHS_EMU_COUPLED_MAX_ACT; ++k) {
      if (!c->have_emu_coupled_act[k]) {
        free(c);
        return bad(what, "emulator.actuator[].coupled: every actuator of the coupled plant needs its geometry",
                   RTHS_E_RANGE);
      }
      for (int i = 0; i < 2; ++i) {
        p->base[k][i] = c->emu_coupled_act[k].base[i];
        p->attach[k][i] = c->emu_coupled_act[k].attach[i];
      }
    }
  }
  e.n_faults = 0;
  for (uint32_t i = 0; i < c->n_emu_fault; ++i) {
    rths_cfg_emu_fault r;
    if (rths_cfg_get_emu_fault(c, i, &r) != RTHS_OK) continue; /* validated: cannot fail */
    rths_emu_fault *f = &e.faults[e.n_faults++];
    f->kind = (rths_emu_fault_kind)r.kind;
    f->tick = r.tick;
    f->duration = (uint32_t)r.duration;
    f->act = (int)r.act;
    f->channel = (rths_emu_channel)r.channel;
    f->value = r.value;
  }
  free(c);
  const char *w = NULL;
  s = rths_emu_config_check(&e, &w);
  if (s != RTHS_OK) return bad(what, w ? w : "emulator configuration invalid", s);
  *cfg = e;
  return RTHS_OK;
}
