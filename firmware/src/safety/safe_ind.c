/* safe_ind.c -- online energy-based stability indicator (rths/safe_ind.h). */
#include <math.h>
#include <stddef.h>
#include "rths/safe_ind.h"

static rths_status bad(const char **why, const char *field) {
  if (why) *why = field;
  return RTHS_E_SAFE_IND_PARAM;
}

rths_status rths_safe_ind_configure(rths_safe_ind *s, const rths_safe_ind_config *c, const char **why) {
  if (!s) {
    if (why) *why = "null";
    return RTHS_E_NULL;
  }
  const rths_status st = rths_safe_ind_check(c, why);
  if (st != RTHS_OK) return st;
  s->cfg = *c;
  rths_safe_ind_reset(s);
  return RTHS_OK;
}

rths_status rths_safe_ind_check(const rths_safe_ind_config *c, const char **why) {
  if (!c) {
    if (why) *why = "null";
    return RTHS_E_NULL;
  }
  if (c->n_act < 1 || c->n_act > RTHS_MAX_ACT) return bad(why, "n_act");
  if (!(isfinite(c->dt) && c->dt >= 1e-6 && c->dt <= 0.1)) return bad(why, "dt");
  if (c->window < 16 || c->window > RTHS_SAFE_IND_WINDOW) return bad(why, "window");
  if (!(isfinite(c->threshold) && c->threshold > 0.0)) return bad(why, "threshold");
  if (!(isfinite(c->e_min) && c->e_min >= 0.0)) return bad(why, "e_min");
  if (!(isfinite(c->e_floor) && c->e_floor > 0.0)) return bad(why, "e_floor");
  if (c->hold_ticks < 1 || c->hold_ticks > c->window) return bad(why, "hold_ticks");
  for (uint32_t i = 0; i < c->n_act; ++i)
    if (!(isfinite(c->c_exp[i]) && c->c_exp[i] >= 0.0)) return bad(why, "c_exp");
  return RTHS_OK;
}

void rths_safe_ind_reset(rths_safe_ind *s) {
  for (uint32_t k = 0; k < RTHS_SAFE_IND_WINDOW; ++k) s->ring_inj[k] = s->ring_dis[k] = 0.0;
  s->pos = s->filled = 0;
  s->s_inj = s->s_dis = s->r_inj = s->r_dis = 0.0;
  s->r_n = 0;
  for (uint32_t i = 0; i < RTHS_MAX_ACT; ++i) s->xn_prev[i] = s->xm_prev[i] = s->f_prev[i] = 0.0;
  s->started = 0;
  s->above = 0;
  s->rho = s->e_inj = s->e_diss = s->rho_max = 0.0;
  s->tripped = 0;
  s->tick = s->trip_tick = 0;
  s->n_nonfinite = 0;
}

int rths_safe_ind_update(rths_safe_ind *s, const double *x_n, const double *x_m, const double *f_m,
                         double p_diss) {
  const rths_safe_ind_config *c = &s->cfg;
  const uint32_t n = c->n_act;
  ++s->tick;
  int fin = isfinite(p_diss);
  for (uint32_t i = 0; i < n; ++i) fin &= isfinite(x_n[i]) && isfinite(x_m[i]) && isfinite(f_m[i]);
  if (!fin) {
    ++s->n_nonfinite;
    return s->tripped;
  }
  if (!s->started) {
    for (uint32_t i = 0; i < n; ++i) {
      s->xn_prev[i] = x_n[i];
      s->xm_prev[i] = x_m[i];
      s->f_prev[i] = f_m[i];
    }
    s->started = 1;
    return s->tripped;
  }
  double inj = 0.0, dis = (p_diss > 0.0 ? p_diss : 0.0) * c->dt;
  for (uint32_t i = 0; i < n; ++i) {
    const double dxm = x_m[i] - s->xm_prev[i], dxn = x_n[i] - s->xn_prev[i];
    inj += 0.5 * (f_m[i] + s->f_prev[i]) * (dxm - dxn);
    dis += c->c_exp[i] * dxm * dxm / c->dt;
    s->xn_prev[i] = x_n[i];
    s->xm_prev[i] = x_m[i];
    s->f_prev[i] = f_m[i];
  }
  /* sliding window: add the newest, drop the oldest */
  const uint32_t W = c->window;
  if (s->filled == W) {
    s->s_inj -= s->ring_inj[s->pos];
    s->s_dis -= s->ring_dis[s->pos];
  } else {
    ++s->filled;
  }
  s->ring_inj[s->pos] = inj;
  s->ring_dis[s->pos] = dis;
  s->pos = s->pos + 1 == W ? 0 : s->pos + 1;
  s->s_inj += inj;
  s->s_dis += dis;
  /* exact re-synchronization: after W additions the fresh sums ARE the window's sums */
  s->r_inj += inj;
  s->r_dis += dis;
  if (++s->r_n == W) {
    s->s_inj = s->r_inj;
    s->s_dis = s->r_dis;
    s->r_inj = s->r_dis = 0.0;
    s->r_n = 0;
  }
  s->e_inj = s->s_inj;
  s->e_diss = s->s_dis;
  s->rho = s->e_inj / (s->e_diss + c->e_floor);
  const int armed = s->filled == W && s->e_inj > c->e_min;
  if (armed && s->rho > s->rho_max) s->rho_max = s->rho;
  if (armed && s->rho > c->threshold) {
    if (s->above < UINT32_MAX) ++s->above;
  } else {
    s->above = 0;
  }
  if (!s->tripped && s->above >= c->hold_ticks) {
    s->tripped = 1;
    s->trip_tick = s->tick;
  }
  return s->tripped;
}
