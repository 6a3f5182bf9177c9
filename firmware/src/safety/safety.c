/* safety.c -- per-tick actuator safety filter (rths/safety.h). */
#include <math.h>
#include <stddef.h>
#include "rths/safety.h"

static const char *const reason_str[RTHS_SAFE_N_REASONS] = {
    "ok",        "nonfinite", "stroke_cmd", "stroke_meas", "vel_cmd",  "vel_meas",
    "acc_cmd",   "force",     "jump",       "stuck",       "overrun",  "external",
    "sensor_lost", "energy", "interlock"};

const char *rths_safe_reason_str(rths_safe_reason r) {
  return ((unsigned)r < RTHS_SAFE_N_REASONS) ? reason_str[r] : "unknown";
}

static rths_status bad(const char **why, const char *field) {
  if (why) *why = field;
  return RTHS_E_SAFE_PARAM;
}

static int fin_ge0(double x) { return isfinite(x) && x >= 0.0; }

rths_status rths_safe_configure(rths_safe_state *s, const rths_safe_config *c, const char **why) {
  if (!s || !c) {
    if (why) *why = "null";
    return RTHS_E_NULL;
  }
  if (c->n_act < 1 || c->n_act > RTHS_MAX_ACT) return bad(why, "n_act");
  if (!(isfinite(c->dt) && c->dt >= 1e-6 && c->dt <= 0.1)) return bad(why, "dt");
  if (!(isfinite(c->v_hold) && c->v_hold > 0.0)) return bad(why, "v_hold");
  for (uint32_t i = 0; i < c->n_act; ++i) {
    const rths_safe_act_limits *a = &c->act[i];
    if (!(isfinite(a->x_min) && isfinite(a->x_max) && a->x_min < a->x_max))
      return bad(why, "act.x_min/x_max");
    if (!(isfinite(a->v_max) && a->v_max > 0.0)) return bad(why, "act.v_max");
    if (!fin_ge0(a->v_max_meas)) return bad(why, "act.v_max_meas");
    if (!fin_ge0(a->a_max)) return bad(why, "act.a_max");
    if (!fin_ge0(a->f_max)) return bad(why, "act.f_max");
    if (!fin_ge0(a->rate_max)) return bad(why, "act.rate_max");
    if (!fin_ge0(a->jump_max)) return bad(why, "act.jump_max");
    if (a->stuck_ticks > 10000000u) return bad(why, "act.stuck_ticks");
    if (!fin_ge0(a->stuck_eps)) return bad(why, "act.stuck_eps");
    if (!(fin_ge0(a->stuck_move) && (a->stuck_ticks == 0 || a->stuck_move > 0.0)))
      return bad(why, "act.stuck_move");
    if (!fin_ge0(a->i_max)) return bad(why, "act.i_max");
    if (!(fin_ge0(a->i_safe) && a->i_safe <= a->i_max)) return bad(why, "act.i_safe");
  }
  s->cfg = *c;
  rths_safe_reset(s);
  return RTHS_OK;
}

void rths_safe_reset(rths_safe_state *s) {
  s->tick = 0;
  s->tripped = 0;
  s->reason = RTHS_SAFE_OK;
  s->trip_tick = 0;
  s->trip_act = 0;
  s->overruns = 0;
  s->started = 0;
  s->n_req = 0;
  s->hold_set = 0;
  s->n_rate_clamped = 0;
  for (uint32_t i = 0; i < RTHS_MAX_ACT; ++i) {
    s->u_prev[i] = s->ur1[i] = s->ur2[i] = 0.0;
    s->xm_prev[i] = s->u_at_change[i] = s->hold[i] = 0.0;
    s->stuck_n[i] = 0;
  }
}

void rths_safe_trip(rths_safe_state *s, rths_safe_reason reason, uint32_t act) {
  if (s->tripped) return; /* first trip wins */
  s->tripped = 1;
  s->reason = reason;
  s->trip_tick = s->tick;
  s->trip_act = act;
}

static double clampd(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

int rths_safe_filter(rths_safe_state *s, const rths_safe_input *in, rths_safe_output *out) {
  const rths_safe_config *c = &s->cfg;
  const uint32_t n = c->n_act;
  const double dt = c->dt;
  /* first call: the "previous command" is where the actuator is */
  if (!s->started) {
    for (uint32_t i = 0; i < n; ++i) {
      const double x = in->x_meas[i];
      s->u_prev[i] = isfinite(x) ? x : 0.5 * (c->act[i].x_min + c->act[i].x_max);
      s->xm_prev[i] = s->u_prev[i];
      s->u_at_change[i] = s->u_prev[i];
    }
  }
  /* overrun budget */
  if (in->overruns > UINT32_MAX - s->overruns)
    s->overruns = UINT32_MAX;
  else
    s->overruns += in->overruns;
  if (s->overruns > c->overrun_budget) rths_safe_trip(s, RTHS_SAFE_OVERRUN, 0);

  /* checks */
  for (uint32_t i = 0; i < n && !s->tripped; ++i) {
    const rths_safe_act_limits *a = &c->act[i];
    const double u = in->u_req[i], x = in->x_meas[i];
    const double f = in->f_meas ? in->f_meas[i] : 0.0;
    const double ir = in->i_req ? in->i_req[i] : 0.0;
    rths_safe_reason r = RTHS_SAFE_OK;
    if (!(isfinite(u) && isfinite(x) && isfinite(f) && isfinite(ir)))
      r = RTHS_SAFE_NONFINITE;
    else if (u < a->x_min || u > a->x_max)
      r = RTHS_SAFE_STROKE_CMD;
    else if (x < a->x_min || x > a->x_max)
      r = RTHS_SAFE_STROKE_MEAS;
    else if (s->n_req >= 1 && fabs(u - s->ur1[i]) > a->v_max * dt)
      r = RTHS_SAFE_VEL_CMD;
    else if (s->started && a->v_max_meas > 0.0 && fabs(x - s->xm_prev[i]) > a->v_max_meas * dt)
      r = RTHS_SAFE_VEL_MEAS;
    else if (s->n_req >= 2 && a->a_max > 0.0 &&
             fabs(u - 2.0 * s->ur1[i] + s->ur2[i]) > a->a_max * dt * dt)
      r = RTHS_SAFE_ACC_CMD;
    else if (a->f_max > 0.0 && fabs(f) > a->f_max)
      r = RTHS_SAFE_FORCE;
    else if (s->started && a->jump_max > 0.0 && fabs(x - s->xm_prev[i]) > a->jump_max)
      r = RTHS_SAFE_JUMP;
    else if (a->stuck_ticks > 0) {
      if (s->started && fabs(x - s->xm_prev[i]) <= a->stuck_eps) {
        if (s->stuck_n[i] < UINT32_MAX) ++s->stuck_n[i];
      } else {
        s->stuck_n[i] = 0;
        s->u_at_change[i] = s->u_prev[i];
      }
      if (s->stuck_n[i] >= a->stuck_ticks && fabs(s->u_prev[i] - s->u_at_change[i]) > a->stuck_move)
        r = RTHS_SAFE_STUCK;
    }
    if (r != RTHS_SAFE_OK) rths_safe_trip(s, r, i);
  }

  if (s->tripped && !s->hold_set) {
    const rths_safe_reason r = s->reason;
    const int sensor_fault = r == RTHS_SAFE_NONFINITE || r == RTHS_SAFE_STROKE_MEAS ||
                             r == RTHS_SAFE_VEL_MEAS || r == RTHS_SAFE_JUMP;
    for (uint32_t i = 0; i < n; ++i) {
      const double x = in->x_meas[i];
      double h = isfinite(x) ? x : s->xm_prev[i];
      if (i == s->trip_act && sensor_fault) h = s->xm_prev[i]; /* last plausible reading */
      if (i == s->trip_act && r == RTHS_SAFE_STUCK) h = s->u_prev[i]; /* sensor stale: stop */
      s->hold[i] = clampd(h, c->act[i].x_min, c->act[i].x_max);
    }
    s->hold_set = 1;
  }

  for (uint32_t i = 0; i < n; ++i) {
    const rths_safe_act_limits *a = &c->act[i];
    double u_send, i_send;
    if (s->tripped) {
      const double step = c->v_hold * dt;
      u_send = s->u_prev[i] + clampd(s->hold[i] - s->u_prev[i], -step, step);
      i_send = a->i_safe;
    } else {
      u_send = in->u_req[i];
      if (a->rate_max > 0.0) {
        const double step = a->rate_max * dt;
        const double d = u_send - s->u_prev[i];
        if (d > step || d < -step) {
          u_send = s->u_prev[i] + clampd(d, -step, step);
          ++s->n_rate_clamped;
        }
      }
      i_send = clampd(in->i_req ? in->i_req[i] : 0.0, 0.0, a->i_max);
    }
    out->u_cmd[i] = u_send;
    out->i_cmd[i] = i_send;
    /* histories (finite values only) */
    const double u = in->u_req[i], x = in->x_meas[i];
    if (isfinite(u)) {
      s->ur2[i] = s->ur1[i];
      s->ur1[i] = u;
    }
    if (isfinite(x)) s->xm_prev[i] = x;
    s->u_prev[i] = u_send;
  }
  if (s->n_req < 2) {
    int all = 1;
    for (uint32_t i = 0; i < n; ++i) all &= isfinite(in->u_req[i]) ? 1 : 0;
    if (all) ++s->n_req;
  }
  if (s->n_req == 1) /* ur2 not valid yet: mirror so the first acceleration is 0 */
    for (uint32_t i = 0; i < n; ++i) s->ur2[i] = s->ur1[i];
  s->started = 1;
  ++s->tick;
  out->tripped = s->tripped;
  return s->tripped;
}
