/*
 * emu.c -- the emulated laboratory (see rths_emu/emu.h): configuration, actuator
 * models, specimens, sensors and faults.  CVODE (BDF + dense + analytic Jacobian)
 * integrates the models with continuous states; it is set up in rths_emu_create()
 * and only re-initialised (no allocation) in rths_emu_step().  A Maxwell or MR
 * specimen under displacement control uses the own Radau IIA integrator (rd_*)
 * unless cfg.force_cvode is set.
 */
#include "rths_emu/emu.h"

#include <complex.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "rths/units.h"
#include "rths_emu/rng.h"

#define MAX_STATES 8    /* x, v, F, w1, w2 + 3 specimen states */
#define MAX_SPEC_STATES 3
#define STALL_HALVINGS 8 /* force-limited displacement control: 1/2 .. 1/256, then 0 */

/* own integrator's nominal local tolerances: relative, and absolute per model */
#define RD_RTOL 1e-9
#define RD_ATOL_MAXWELL 1e-6 /* N, as CVODE's */
#define RD_ATOL_MR 1e-12     /* m (z, y), as CVODE's */

/* unit conversions for the 8.2 defaults */
#define IN_M 0.0254
#define IN3_M3 (IN_M * IN_M * IN_M)
#define PSI_PA 6894.757293168361

/* in-loop state indices */
enum { IX = 0, IV = 1, IF = 2, IW = 3, IW2 = 4 };

typedef struct {
  double R, Rx, Rv, Rs[MAX_SPEC_STATES];
  double sd[MAX_SPEC_STATES], sdx[MAX_SPEC_STATES], sdv[MAX_SPEC_STATES];
  double sds[MAX_SPEC_STATES][MAX_SPEC_STATES];
} spec_out;

/* the own Radau integrator's state, kept from tick to tick (rd_run) */
typedef struct {
  int m;                   /* states: 1 (Maxwell f) or 2 (MR z, y) */
  double atol[2], rtol;    /* internal tolerances (RADAU5's mapping of the nominal ones) */
  double fnewt;            /* Newton stop, fraction of the tolerance */
  double h;                /* step to try next, s (0: the tick) */
  double J[4];             /* Jacobian of the factorizations */
  int jac_ok;              /* J may be reused */
  int lu_ok;               /* the factorizations are valid */
  double lu_h;             /* step of the factorizations */
  double e1[4], e2r[4], e2i[4]; /* (u1/h - J)^-1, ((alph + i beta)/h - J)^-1 */
  double u_jac;            /* MR command when J was evaluated (regime) */
  double cont[6], hold;    /* collocation polynomial of the last step (predictor) */
  int cont_ok, first;
  double f0[2], yend[2];   /* g at the end of the last tick, and the state there */
  int f0_ok;
  double faccon;           /* Newton convergence factor (carried, as in RADAU5) */
  double eh, ec[3];        /* MR: exp(-eta c_j h) for the step eh */
  double ec_dt[3];         /* MR: the same for h = dt */
  double K;                /* MR, n = 2: beta + gamma sr sz */
  int n2;                  /* MR: n == 2 (|z| branch handled as an event) */
  int sr, sz;              /* MR: branches |r| = sr r, |z| = sz z */
  rths_emu_solver_stats st; /* counters */
} rd_state;

typedef struct {
  rths_emu_act_config c; /* copy of the configuration (parameters as used) */
  int inloop;
  /* in-loop coefficients: w' (bench: w'' ) driven by e = gain x_c - x */
  double gain, a1b0, beta1, beta2, a2, a3, g_s, tau_v, w_max;
  int nv;         /* valve states: 2 (bench) or 1 (servo) */
  /* The valve is linear: w = G(gain x_c) - G(x).  The part driven by the held command,
   * wp, is advanced in closed form (so the ZOH jump never reaches CVODE); CVODE
   * integrates the part driven by x (states IW, IW2). */
  double wp0[2], wsig, wom; /* wp at the tick start; bench: pole real part, |imag| */
  int wosc;                 /* bench: 1 underdamped (cos/sin), 0 overdamped (cosh/sinh) */
  double m_s, M;  /* specimen mass, total moving mass (in-loop) */
  double c_tog;   /* toggle damper coefficient C0 f^2 */
  rths_emu_curee cur;
  int ns, off_s, n; /* specimen states, their offset, CVODE size */
  /* displacement-control fast paths (docs/hil.md "Integration"; cfg.force_cvode = 1 turns
   * them off).  fast = 1: the Maxwell force is advanced by the own Radau IIA integrator
   * (rd_*); fast = 3: MR, the current driver u' = -eta (u - u_cmd) is solved in closed
   * form and z, y (ncs = 2) by the Radau integrator.  CVODE is still created: its
   * vectors hold the states, and rhs/jac stay consistent for these layouts. */
  int fast, ncs;    /* ncs: specimen states held by CVODE */
  double mx_ia;     /* Maxwell 1/alpha */
  int mx_k2;        /* 2 (1/alpha - 1) when a small integer (alpha = 0.4: 3), else -1 */
  double mr_u0;     /* MR current-driver state at the tick start, V */
  rd_state rd;      /* own integrator (fast = 1, 3) */
  /* CVODE */
  void *cv;
  N_Vector y, ysave, atol;
  SUNMatrix J;
  SUNLinearSolver LS;
  /* per-tick inputs seen by the right-hand side */
  double xc, ucmd, ucmd_prev;
  double hx0, hv0, hx1, hv1, h; /* Hermite motion (displacement control) */
  /* delay-lag */
  double *fifo;  /* RTHS_EMU_MAX_DELAY samples */
  int fifo_pos, nd;
  double frac, lag_e, phi[4], gam[2], ly, lyd;
  /* exact path for a linear in-loop model (MSD / no specimen, no flow/relief limit) */
  int exact;
  double lphi[25], lgam[5], lc, lk, ylin[5];
  /* motion at the end of the last tick */
  double x, v, a, f_lc, f_act, u;
  /* sensors */
  double last_out[RTHS_EMU_N_CH];
  long cv_steps, cv_steps_base;
  int cv_err; /* first CVODE error code (0 = none) */
  double t0, t1; /* CVODE time at the start and end of the tick, s (tick * dt) */
  int reinit; /* states changed outside CVODE: CVodeReInit before the next step */
} act_t;

struct rths_emu {
  rths_emu_config cfg;
  SUNContext ctx;
  rths_emu_rng noise;
  uint64_t tick;
  act_t act[RTHS_EMU_MAX_ACT];
  rths_emu_cpl *cpl; /* coupled plant (coupled.c), NULL when off */
};

/* ------------------------------------------------------------------ parameter sets */

void rths_emu_bench_nominal(rths_emu_bench_param *p) {
  memset(p, 0, sizeof *p);
  p->gain = 1.0261;
  p->a1b0 = 2.1283e13;
  p->a2 = 4.2297e6;
  p->beta1 = 425.0;
  p->beta2 = 9.9976e4;
  p->a3 = 3.3;
  p->perturb = 0;
  p->sigma_beta1 = 3.3;
  p->sigma_beta2 = 3.3e3;
  p->sigma_a3 = 1.3;
  p->sigma_ke = 5e4;
}

void rths_emu_bench_specimen(rths_emu_msd_param *m) {
  m->m = 29.13;
  m->k = 1.190e6;
  m->c = 2.0 * 0.0097 * sqrt(m->k * m->m); /* zeta_e = 0.0097 -> 114.2 N s/m [D] */
}

void rths_emu_servo_carrion_spencer(rths_emu_servo_param *p) {
  p->K_p = 3.0e-3 / IN_M;                  /* 3.0 mA/in */
  p->tau_v = 0.00332;
  p->k_v = 1.0;
  p->K_q = 23.01 * IN3_M3 / 1e-3;          /* in^3/s/mA -> m^3/s/A */
  p->K_c = 1.36e-5 * IN3_M3 / PSI_PA;      /* in^3/s/psi -> m^3/s/Pa */
  p->A = 0.751 * IN_M * IN_M;
  p->C_l = 5.89e-6 * IN3_M3 / PSI_PA;
  p->V_t = 48.66 * IN3_M3;
  p->beta_e = 95958.0 * PSI_PA;
}

void rths_emu_mr_spencer1997(rths_emu_mr_param *p) {
  /* ALGORITHMS.md 5.1 [M] (cm units) -> SI */
  p->c0a = 21.0 * 100.0;
  p->c0b = 3.50 * 100.0;
  p->k0 = 46.9 * 100.0;
  p->c1a = 283.0 * 100.0;
  p->c1b = 2.95 * 100.0;
  p->k1 = 5.00 * 100.0;
  p->x0 = 14.3 / 100.0;
  p->alpha_a = 140.0 * 100.0;
  p->alpha_b = 695.0 * 100.0;
  p->n = 2.0;
  p->gamma = 363.0 * pow(100.0, p->n);
  p->beta = 363.0 * pow(100.0, p->n);
  p->A = 301.0;
  p->eta = 190.0;
  p->v_max = 2.25;
}

void rths_emu_maxwell_taylor600(rths_emu_maxwell_param *p) {
  p->C_D = 773e3;
  p->alpha = 0.4;
  p->K_D = 1e8;
}

void rths_emu_config_default(rths_emu_config *cfg) {
  memset(cfg, 0, sizeof *cfg);
  cfg->dt = 1.0 / 4096.0;
  cfg->n_act = 1;
  cfg->seed = 1;
  cfg->cv_rtol = 1e-6;
  for (int i = 0; i < RTHS_EMU_MAX_ACT; i++) {
    rths_emu_act_config *a = &cfg->act[i];
    a->kind = RTHS_EMU_ACT_DELAY_LAG;
    rths_emu_bench_nominal(&a->bench);
    rths_emu_servo_carrion_spencer(&a->servo);
    a->delay_lag.tau = 0.012;
    a->delay_lag.order = 1;
    a->delay_lag.T = 0.005;
    a->delay_lag.wn = 2.0 * RTHS_PI * 30.0;
    a->delay_lag.zeta = 0.7;
    a->delay_lag.gain = 1.0;
    a->m_act = 0.0;
    a->spec.kind = RTHS_EMU_SPEC_MSD;
    rths_emu_bench_specimen(&a->spec.msd);
    rths_emu_maxwell_taylor600(&a->spec.maxwell);
    rths_emu_mr_spencer1997(&a->spec.mr);
    rths_emu_curee_seed001(&a->spec.curee);
    a->spec.toggle_C0 = 0.0;
    a->spec.toggle_f = 1.58;
    a->sensor.noise_rms[RTHS_EMU_CH_DISP] = 1.6e-5;
    a->sensor.noise_rms[RTHS_EMU_CH_FORCE] = 2.18;
    a->sensor.noise_rms[RTHS_EMU_CH_CURRENT] = 0.0;
    a->sensor.full_scale[RTHS_EMU_CH_DISP] = 0.25;
    a->sensor.full_scale[RTHS_EMU_CH_FORCE] = 1e5;
    a->sensor.full_scale[RTHS_EMU_CH_CURRENT] = 5.0;
  }
}

/* ------------------------------------------------------------------ validation */

#define REQ(cond, field)     \
  do {                       \
    if (!(cond)) {           \
      if (what) *what = field; \
      return RTHS_E_RANGE;   \
    }                        \
  } while (0)

static int fin(double x) { return isfinite(x); }

static rths_status check_spec(const rths_emu_spec_config *s, const char **what) {
  switch (s->kind) {
    case RTHS_EMU_SPEC_NONE: break;
    case RTHS_EMU_SPEC_MSD:
      REQ(fin(s->msd.m) && s->msd.m >= 0.0, "spec.msd.m");
      REQ(fin(s->msd.c) && s->msd.c >= 0.0, "spec.msd.c");
      REQ(fin(s->msd.k) && s->msd.k >= 0.0, "spec.msd.k");
      break;
    case RTHS_EMU_SPEC_MAXWELL:
      REQ(fin(s->maxwell.C_D) && s->maxwell.C_D > 0.0, "spec.maxwell.C_D");
      REQ(fin(s->maxwell.alpha) && s->maxwell.alpha >= 0.1 && s->maxwell.alpha <= 2.0,
          "spec.maxwell.alpha");
      REQ(fin(s->maxwell.K_D) && s->maxwell.K_D > 0.0, "spec.maxwell.K_D");
      break;
    case RTHS_EMU_SPEC_MR: {
      const rths_emu_mr_param *p = &s->mr;
      const double nn[] = {p->c0a, p->c0b, p->k0, p->c1b, p->k1, p->alpha_a, p->alpha_b,
                           p->gamma, p->beta, p->A};
      for (unsigned i = 0; i < sizeof nn / sizeof nn[0]; i++)
        REQ(fin(nn[i]) && nn[i] >= 0.0, "spec.mr (c0a,c0b,k0,c1b,k1,alpha_a,alpha_b,gamma,beta,A >= 0)");
      REQ(fin(p->c1a) && p->c1a > 0.0, "spec.mr.c1a");
      REQ(fin(p->x0), "spec.mr.x0");
      REQ(fin(p->n) && p->n >= 1.0 && p->n <= 4.0, "spec.mr.n");
      REQ(fin(p->eta) && p->eta > 0.0, "spec.mr.eta");
      REQ(fin(p->v_max) && p->v_max > 0.0, "spec.mr.v_max");
      break;
    }
    case RTHS_EMU_SPEC_CUREE:
      if (rths_emu_curee_check(&s->curee) != RTHS_OK) {
        if (what) *what = "spec.curee";
        return RTHS_E_MODEL_CUREE_PARAM;
      }
      break;
    default:
      if (what) *what = "spec.kind";
      return RTHS_E_RANGE;
  }
  REQ(fin(s->toggle_C0) && s->toggle_C0 >= 0.0, "spec.toggle_C0");
  REQ(s->toggle_C0 == 0.0 || (fin(s->toggle_f) && s->toggle_f > 0.0), "spec.toggle_f");
  return RTHS_OK;
}

static double spec_mass(const rths_emu_spec_config *s) {
  return s->kind == RTHS_EMU_SPEC_MSD ? s->msd.m : 0.0;
}

static rths_status check_act(const rths_emu_act_config *a, double dt, const char **what) {
  REQ(fin(a->m_act) && a->m_act >= 0.0, "act.m_act");
  REQ(fin(a->stroke) && a->stroke >= 0.0, "act.stroke");
  REQ(fin(a->v_max) && a->v_max >= 0.0, "act.v_max");
  REQ(fin(a->f_max) && a->f_max >= 0.0, "act.f_max");
  switch (a->kind) {
    case RTHS_EMU_ACT_BENCHMARK: {
      const rths_emu_bench_param *p = &a->bench;
      REQ(fin(p->gain) && p->gain > 0.0 && p->gain <= 10.0, "act.bench.gain");
      REQ(fin(p->a1b0) && p->a1b0 > 0.0, "act.bench.a1b0");
      REQ(fin(p->a2) && p->a2 >= 0.0, "act.bench.a2");
      REQ(fin(p->beta1) && p->beta1 > 0.0, "act.bench.beta1");
      REQ(fin(p->beta2) && p->beta2 > 0.0, "act.bench.beta2");
      REQ(fin(p->a3) && p->a3 >= 0.0, "act.bench.a3");
      if (p->perturb) {
        REQ(fin(p->sigma_beta1) && p->sigma_beta1 >= 0.0, "act.bench.sigma_beta1");
        REQ(fin(p->sigma_beta2) && p->sigma_beta2 >= 0.0, "act.bench.sigma_beta2");
        REQ(fin(p->sigma_a3) && p->sigma_a3 >= 0.0, "act.bench.sigma_a3");
        REQ(fin(p->sigma_ke) && p->sigma_ke >= 0.0, "act.bench.sigma_ke");
      }
      REQ(a->v_max == 0.0 || p->a2 > 0.0, "act.v_max (needs bench.a2 > 0)");
      REQ(a->m_act + spec_mass(&a->spec) > 0.0, "act.m_act (in-loop: moving mass must be > 0)");
      break;
    }
    case RTHS_EMU_ACT_SERVO: {
      const rths_emu_servo_param *p = &a->servo;
      REQ(fin(p->K_p) && p->K_p > 0.0, "act.servo.K_p");
      REQ(fin(p->tau_v) && p->tau_v > 0.0, "act.servo.tau_v");
      REQ(fin(p->k_v) && p->k_v > 0.0, "act.servo.k_v");
      REQ(fin(p->K_q) && p->K_q > 0.0, "act.servo.K_q");
      REQ(fin(p->K_c) && p->K_c >= 0.0, "act.servo.K_c");
      REQ(fin(p->A) && p->A > 0.0, "act.servo.A");
      REQ(fin(p->C_l) && p->C_l >= 0.0, "act.servo.C_l");
      REQ(fin(p->V_t) && p->V_t > 0.0, "act.servo.V_t");
      REQ(fin(p->beta_e) && p->beta_e > 0.0, "act.servo.beta_e");
      REQ(a->m_act + spec_mass(&a->spec) > 0.0, "act.m_act (in-loop: moving mass must be > 0)");
      break;
    }
    case RTHS_EMU_ACT_DELAY_LAG: {
      const rths_emu_delay_lag_param *p = &a->delay_lag;
      REQ(fin(p->tau) && p->tau >= 0.0, "act.delay_lag.tau");
      if (p->tau / dt > (double)(RTHS_EMU_MAX_DELAY - 2)) {
        if (what) *what = "act.delay_lag.tau (FIFO capacity RTHS_EMU_MAX_DELAY)";
        return RTHS_E_CAPACITY;
      }
      REQ(p->order >= 0 && p->order <= 2, "act.delay_lag.order");
      REQ(p->order != 1 || (fin(p->T) && p->T > 0.0), "act.delay_lag.T");
      REQ(p->order != 2 || (fin(p->wn) && p->wn > 0.0), "act.delay_lag.wn");
      REQ(p->order != 2 || (fin(p->zeta) && p->zeta > 0.0), "act.delay_lag.zeta");
      REQ(fin(p->gain) && p->gain > 0.0 && p->gain <= 10.0, "act.delay_lag.gain");
      break;
    }
    default:
      if (what) *what = "act.kind";
      return RTHS_E_RANGE;
  }
  rths_status s = check_spec(&a->spec, what);
  if (s != RTHS_OK) return s;
  for (int ch = 0; ch < RTHS_EMU_N_CH; ch++) {
    REQ(fin(a->sensor.noise_rms[ch]) && a->sensor.noise_rms[ch] >= 0.0, "act.sensor.noise_rms");
    int b = a->sensor.adc_bits[ch];
    REQ(b == 0 || (b >= 8 && b <= 24), "act.sensor.adc_bits");
    REQ(b == 0 || (fin(a->sensor.full_scale[ch]) && a->sensor.full_scale[ch] > 0.0),
        "act.sensor.full_scale");
  }
  return RTHS_OK;
}

rths_status rths_emu_config_check(const rths_emu_config *cfg, const char **what) {
  if (what) *what = NULL;
  if (!cfg) {
    if (what) *what = "cfg";
    return RTHS_E_NULL;
  }
  REQ(fin(cfg->dt) && cfg->dt > 0.0 && cfg->dt <= 0.1, "dt");
  REQ(fin(cfg->cv_rtol) && cfg->cv_rtol > 0.0 && cfg->cv_rtol <= 1e-2, "cv_rtol");
  if (cfg->n_act < 1 || cfg->n_act > RTHS_EMU_MAX_ACT) {
    if (what) *what = "n_act";
    return RTHS_E_SIZE;
  }
  for (int i = 0; i < cfg->n_act; i++) {
    rths_status s = check_act(&cfg->act[i], cfg->dt, what);
    if (s != RTHS_OK) return s;
  }
  if (cfg->n_faults < 0 || cfg->n_faults > RTHS_EMU_MAX_FAULTS) {
    if (what) *what = "n_faults";
    return RTHS_E_SIZE;
  }
  for (int i = 0; i < cfg->n_faults; i++) {
    const rths_emu_fault *f = &cfg->faults[i];
    REQ(f->kind >= RTHS_EMU_FAULT_DROPOUT && f->kind <= RTHS_EMU_FAULT_INTERLOCK, "faults.kind");
    REQ(f->act >= 0 && f->act < cfg->n_act, "faults.act");
    REQ((int)f->channel >= 0 && (int)f->channel < RTHS_EMU_N_CH, "faults.channel");
    REQ(f->kind == RTHS_EMU_FAULT_SPIKE || f->duration >= 1, "faults.duration");
    REQ(fin(f->value), "faults.value");
  }
  if (cfg->coupled.on) { /* coupled plant: coupled.c checks its own fields */
    int kind[RTHS_EMU_MAX_ACT], spec[RTHS_EMU_MAX_ACT];
    double fmx[RTHS_EMU_MAX_ACT];
    for (int i = 0; i < cfg->n_act; i++) {
      kind[i] = (int)cfg->act[i].kind;
      spec[i] = (int)cfg->act[i].spec.kind;
      fmx[i] = cfg->act[i].f_max;
    }
    return rths_emu_coupled_check(&cfg->coupled, cfg->n_act, kind, spec, fmx, cfg->dt, what);
  }
  return RTHS_OK;
}

/* ------------------------------------------------------------------ specimen physics */

static double sgn(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }

/* Restoring force R(x, v, s) (without specimen inertia), state derivatives and all
 * partial derivatives.  ucmd: MR command (already clamped). */
static void spec_eval(const act_t *a, double x, double v, const double *s, double ucmd,
                      spec_out *o) {
  memset(o, 0, sizeof *o);
  const rths_emu_spec_config *sp = &a->c.spec;
  switch (sp->kind) {
    case RTHS_EMU_SPEC_NONE: break;
    case RTHS_EMU_SPEC_MSD:
      o->R = sp->msd.c * v + sp->msd.k * x;
      o->Rx = sp->msd.k;
      o->Rv = sp->msd.c;
      break;
    case RTHS_EMU_SPEC_MAXWELL: {
      const rths_emu_maxwell_param *p = &sp->maxwell;
      double f = s[0], r = fabs(f / p->C_D);
      if (r < 1e-300) r = 1e-300; /* 1/alpha - 1 < 0 for alpha > 1 */
      double q = pow(r, 1.0 / p->alpha);
      o->R = f;
      o->Rs[0] = 1.0;
      o->sd[0] = p->K_D * (v - sgn(f) * q);
      o->sdv[0] = p->K_D;
      o->sds[0][0] = -p->K_D * q / (p->alpha * r * p->C_D);
      break;
    }
    case RTHS_EMU_SPEC_MR: {
      const rths_emu_mr_param *p = &sp->mr;
      double z = s[0], y = s[1], u = s[2];
      double al = p->alpha_a + p->alpha_b * u, c0 = p->c0a + p->c0b * u,
             c1 = p->c1a + p->c1b * u, D = c0 + c1;
      double yd = (al * z + c0 * v + p->k0 * (x - y)) / D;
      double dyd_z = al / D, dyd_y = -p->k0 / D, dyd_x = p->k0 / D, dyd_v = c0 / D;
      double dyd_u = (p->alpha_b * z + p->c0b * v - yd * (p->c0b + p->c1b)) / D;
      double r = v - yd, az = fabs(z);
      /* n = 2 (the Spencer set): |z|^(n-1) = |z| exactly, without pow (hot in the fast path) */
      double zn1 = p->n == 2.0 ? az : pow(az, p->n - 1.0), zn = zn1 * az;
      double zd = -p->gamma * fabs(r) * z * zn1 - p->beta * r * zn + p->A * r;
      double dzd_r = -p->gamma * sgn(r) * z * zn1 - p->beta * zn + p->A;
      double dzd_z = -p->gamma * fabs(r) * p->n * zn1 - p->beta * r * p->n * zn1 * sgn(z);
      o->sd[0] = zd;
      o->sds[0][0] = dzd_z - dzd_r * dyd_z;
      o->sds[0][1] = -dzd_r * dyd_y;
      o->sds[0][2] = -dzd_r * dyd_u;
      o->sdx[0] = -dzd_r * dyd_x;
      o->sdv[0] = dzd_r * (1.0 - dyd_v);
      o->sd[1] = yd;
      o->sds[1][0] = dyd_z;
      o->sds[1][1] = dyd_y;
      o->sds[1][2] = dyd_u;
      o->sdx[1] = dyd_x;
      o->sdv[1] = dyd_v;
      o->sd[2] = -p->eta * (u - ucmd);
      o->sds[2][2] = -p->eta;
      o->R = c1 * yd + p->k1 * (x - p->x0);
      o->Rs[0] = c1 * dyd_z;
      o->Rs[1] = c1 * dyd_y;
      o->Rs[2] = p->c1b * yd + c1 * dyd_u;
      o->Rx = c1 * dyd_x + p->k1;
      o->Rv = c1 * dyd_v;
      break;
    }
    case RTHS_EMU_SPEC_CUREE:
      o->R = rths_emu_curee_trial(&a->cur, x, &o->Rx);
      break;
  }
  o->R += a->c_tog * v;
  o->Rv += a->c_tog;
}

/* ------------------------------------------------------------------ CVODE callbacks */

static double drive_of(const act_t *a, double w, double *dw) {
  *dw = 1.0;
  if (a->w_max > 0.0 && fabs(w) > a->w_max) {
    *dw = 0.0;
    return w > 0.0 ? a->w_max : -a->w_max;
  }
  return w;
}

static int relief_active(const act_t *a, double F, double Fd) {
  return a->c.f_max > 0.0 && fabs(F) >= a->c.f_max && F * Fd > 0.0;
}

static void hermite(const act_t *a, double t, double *x, double *v) {
  double h = a->h, s = (t - a->t0) / h;
  if (s < 0.0) s = 0.0;
  if (s > 1.0) s = 1.0;
  double s2 = s * s, s3 = s2 * s;
  *x = (2 * s3 - 3 * s2 + 1) * a->hx0 + (s3 - 2 * s2 + s) * h * a->hv0 + (-2 * s3 + 3 * s2) * a->hx1 +
       (s3 - s2) * h * a->hv1;
  *v = ((6 * s2 - 6 * s) * a->hx0 + (-6 * s2 + 6 * s) * a->hx1) / h + (3 * s2 - 4 * s + 1) * a->hv0 +
       (3 * s2 - 2 * s) * a->hv1;
}

/* the command-driven valve part at time t of the current tick: wp = weq + E(tau)(wp0 - weq) */
static void valve_part(const act_t *a, double t, double wp[2]) {
  double tau = t - a->t0;
  if (tau < 0.0) tau = 0.0;
  if (a->nv == 1) {
    double weq = a->g_s * a->xc, e = exp(-tau / a->tau_v);
    wp[0] = weq + e * (a->wp0[0] - weq);
    wp[1] = 0.0;
    return;
  }
  /* bench: A = [[0, 1], [-beta2, -beta1]], B = [0, a1b0], weq = [a1b0 gain x_c/beta2, 0];
   * E = e^(sig tau) (c I + s (A - sig I)), c = cos/cosh(om tau), s = sin/sinh(om tau)/om */
  double weq0 = a->a1b0 * a->gain * a->xc / a->beta2;
  double d0 = a->wp0[0] - weq0, d1 = a->wp0[1];
  double ex = exp(a->wsig * tau), c, sn;
  if (a->wosc) {
    c = cos(a->wom * tau);
    sn = a->wom > 0.0 ? sin(a->wom * tau) / a->wom : tau;
  } else {
    c = cosh(a->wom * tau);
    sn = a->wom > 0.0 ? sinh(a->wom * tau) / a->wom : tau;
  }
  const double m00 = -a->wsig, m01 = 1.0, m10 = -a->beta2, m11 = -a->beta1 - a->wsig;
  wp[0] = weq0 + ex * (c * d0 + sn * (m00 * d0 + m01 * d1));
  wp[1] = ex * (c * d1 + sn * (m10 * d0 + m11 * d1));
}

/* MR current driver u' = -eta (u - u_cmd), u_cmd held over the tick: exact solution */
static double mr_u_at(const act_t *a, double t) {
  double tau = t - a->t0;
  if (tau < 0.0) tau = 0.0;
  return a->ucmd + (a->mr_u0 - a->ucmd) * exp(-a->c.spec.mr.eta * tau);
}

static int rhs(sunrealtype t, N_Vector yv, N_Vector ydv, void *ud) {
  const act_t *a = ud;
  const double *y = N_VGetArrayPointer(yv);
  double *yd = N_VGetArrayPointer(ydv);
  spec_out o;
  if (a->inloop) {
    double x = y[IX], v = y[IV], F = y[IF], dw, wp[2];
    spec_eval(a, x, v, y + a->off_s, a->ucmd, &o);
    valve_part(a, (double)t, wp);
    double Fd = drive_of(a, wp[0] + y[IW], &dw) - a->a3 * F - a->a2 * v;
    if (relief_active(a, F, Fd)) Fd = 0.0;
    yd[IX] = v;
    yd[IV] = (F - o.R) / a->M;
    yd[IF] = Fd;
    if (a->nv == 2) { /* x-driven part: input -x */
      yd[IW] = y[IW2];
      yd[IW2] = -a->a1b0 * x - a->beta2 * y[IW] - a->beta1 * y[IW2];
    } else {
      yd[IW] = (-a->g_s * x - y[IW]) / a->tau_v;
    }
  } else {
    double x, v;
    hermite(a, (double)t, &x, &v);
    if (a->fast >= 2) {
      const double s3[3] = {y[0], y[1], mr_u_at(a, (double)t)};
      spec_eval(a, x, v, s3, a->ucmd, &o);
    } else {
      spec_eval(a, x, v, y, a->ucmd, &o);
    }
  }
  for (int i = 0; i < a->ncs; i++) yd[a->off_s + i] = o.sd[i];
  return 0;
}

static int jac(sunrealtype t, N_Vector yv, N_Vector fy, SUNMatrix Jm, void *ud, N_Vector t1,
               N_Vector t2, N_Vector t3) {
  (void)fy; (void)t1; (void)t2; (void)t3;
  const act_t *a = ud;
  const double *y = N_VGetArrayPointer(yv);
  SUNMatZero(Jm);
#define J(i, j) SM_ELEMENT_D(Jm, (i), (j))
  spec_out o;
  const int k = a->off_s;
  if (a->inloop) {
    double x = y[IX], v = y[IV], F = y[IF], dw, wp[2];
    spec_eval(a, x, v, y + k, a->ucmd, &o);
    valve_part(a, (double)t, wp);
    double Fd = drive_of(a, wp[0] + y[IW], &dw) - a->a3 * F - a->a2 * v;
    J(IX, IV) = 1.0;
    J(IV, IX) = -o.Rx / a->M;
    J(IV, IV) = -o.Rv / a->M;
    J(IV, IF) = 1.0 / a->M;
    for (int j = 0; j < a->ns; j++) J(IV, k + j) = -o.Rs[j] / a->M;
    if (!relief_active(a, F, Fd)) {
      J(IF, IW) = dw;
      J(IF, IF) = -a->a3;
      J(IF, IV) = -a->a2;
    }
    if (a->nv == 2) {
      J(IW, IW2) = 1.0;
      J(IW2, IX) = -a->a1b0;
      J(IW2, IW) = -a->beta2;
      J(IW2, IW2) = -a->beta1;
    } else {
      J(IW, IX) = -a->g_s / a->tau_v;
      J(IW, IW) = -1.0 / a->tau_v;
    }
    for (int i = 0; i < a->ns; i++) {
      J(k + i, IX) = o.sdx[i];
      J(k + i, IV) = o.sdv[i];
      for (int j = 0; j < a->ns; j++) J(k + i, k + j) = o.sds[i][j];
    }
  } else {
    double x, v;
    hermite(a, (double)t, &x, &v);
    if (a->fast >= 2) {
      const double s3[3] = {y[0], y[1], mr_u_at(a, (double)t)};
      spec_eval(a, x, v, s3, a->ucmd, &o);
    } else {
      spec_eval(a, x, v, y, a->ucmd, &o);
    }
    for (int i = 0; i < a->ncs; i++)
      for (int j = 0; j < a->ncs; j++) J(i, j) = o.sds[i][j];
  }
#undef J
  return 0;
}

/* ------------------------------------------------------------------ setup */

static void perturb(double *p, double sigma, rths_emu_rng *r) {
  if (sigma <= 0.0) return;
  double v;
  int tries = 0;
  do {
    v = *p + sigma * rths_emu_rng_normal(r);
  } while (v <= 0.0 && ++tries < 64);
  if (v > 0.0) *p = v;
}

void rths_emu_servo_coeffs(const rths_emu_servo_param *p, double *a2, double *a3, double *b) {
  if (a2) *a2 = 4.0 * p->beta_e * p->A * p->A / p->V_t;
  if (a3) *a3 = 4.0 * p->beta_e * (p->K_c + p->C_l) / p->V_t;
  if (b) *b = 4.0 * p->beta_e * p->A * p->K_q / p->V_t;
}

/* Exact ZOH discretization of x' = A x + B u (n <= ZMAX - 1 states, row-major A):
 * exp([[A, B], [0, 0]] dt) = [[Phi, Gam], [0, 1]], by scaling and squaring with a
 * 24-term Taylor series (configuration time only). */
#define ZMAX 8
static void zoh(int n, const double *A, const double *B, double dt, double *phi, double *gam) {
  const int m = n + 1;
  double M[ZMAX * ZMAX] = {0}, E[ZMAX * ZMAX] = {0}, T[ZMAX * ZMAX] = {0}, W[ZMAX * ZMAX];
  for (int i = 0; i < n; i++) {
    for (int j = 0; j < n; j++) M[i * m + j] = A[i * n + j] * dt;
    M[i * m + n] = B[i] * dt;
  }
  /* Osborne balancing M <- D^-1 M D (powers of 2): the benchmark's entries span 1e0 ..
   * 1e13, which would otherwise cost ~30 squarings and their rounding */
  double D[ZMAX];
  for (int i = 0; i < m; i++) D[i] = 1.0;
  for (int sweep = 0; sweep < 50; sweep++) {
    int changed = 0;
    for (int i = 0; i < m; i++) {
      double r = 0.0, c = 0.0;
      for (int j = 0; j < m; j++)
        if (j != i) { r += fabs(M[i * m + j]); c += fabs(M[j * m + i]); }
      if (r == 0.0 || c == 0.0) continue;
      double f = 1.0;
      while (c < r / 2.0) { c *= 2.0; r /= 2.0; f *= 2.0; }
      while (c >= r * 2.0) { c /= 2.0; r *= 2.0; f /= 2.0; }
      if (f != 1.0) {
        changed = 1;
        D[i] *= f; /* row i / f, column i * f */
        for (int j = 0; j < m; j++) { M[i * m + j] /= f; M[j * m + i] *= f; }
      }
    }
    if (!changed) break;
  }
  double nrm = 0.0;
  for (int i = 0; i < m; i++) {
    double r = 0.0;
    for (int j = 0; j < m; j++) r += fabs(M[i * m + j]);
    nrm = fmax(nrm, r);
  }
  int sq = 0;
  while (nrm > 0.5) { nrm *= 0.5; sq++; }
  const double sc = ldexp(1.0, -sq);
  for (int i = 0; i < m * m; i++) M[i] *= sc;
  for (int i = 0; i < m; i++) E[i * m + i] = T[i * m + i] = 1.0;
  for (int k = 1; k <= 24; k++) {
    for (int i = 0; i < m; i++)
      for (int j = 0; j < m; j++) {
        double s = 0.0;
        for (int l = 0; l < m; l++) s += T[i * m + l] * M[l * m + j];
        W[i * m + j] = s / k;
      }
    memcpy(T, W, sizeof W);
    for (int i = 0; i < m * m; i++) E[i] += T[i];
  }
  for (int q = 0; q < sq; q++) {
    for (int i = 0; i < m; i++)
      for (int j = 0; j < m; j++) {
        double s = 0.0;
        for (int l = 0; l < m; l++) s += E[i * m + l] * E[l * m + j];
        W[i * m + j] = s;
      }
    memcpy(E, W, sizeof W);
  }
  /* undo the balancing: exp(M) = D exp(D^-1 M D) D^-1 */
  for (int i = 0; i < n; i++) {
    for (int j = 0; j < n; j++) phi[i * n + j] = D[i] * E[i * m + j] / D[j];
    gam[i] = D[i] * E[i * m + n] / D[n];
  }
}

/* CVODE must not print from the tick: failures are reported as RTHS_E_HAL and the
 * CVODE code is kept for rths_emu_cvode_error(). */
static void cv_silent(int code, const char *module, const char *function, char *msg, void *ud) {
  (void)module; (void)function; (void)msg;
  act_t *a = ud;
  if (a && a->cv_err == 0) a->cv_err = code;
}

static rths_status cvode_setup(rths_emu *emu, act_t *a) {
  const double rtol = emu->cfg.cv_rtol;
  a->y = N_VNew_Serial(a->n, emu->ctx);
  a->ysave = N_VNew_Serial(a->n, emu->ctx);
  a->atol = N_VNew_Serial(a->n, emu->ctx);
  if (!a->y || !a->ysave || !a->atol) return RTHS_E_HAL;
  N_VConst(0.0, a->y);
  double *at = N_VGetArrayPointer(a->atol);
  if (a->inloop) {
    at[IX] = 1e-12;
    at[IV] = 1e-10;
    at[IF] = 1e-6;
    at[IW] = 1e-3;
    if (a->nv == 2) at[IW2] = 1.0;
  }
  const int k = a->off_s;
  switch (a->c.spec.kind) {
    case RTHS_EMU_SPEC_MAXWELL: at[k] = 1e-6; break;
    case RTHS_EMU_SPEC_MR:
      at[k] = 1e-12;
      at[k + 1] = 1e-12;
      if (a->ncs == 3) at[k + 2] = 1e-10;
      break;
    default: break;
  }
  a->cv = CVodeCreate(CV_BDF, emu->ctx);
  if (!a->cv) return RTHS_E_HAL;
  if (CVodeInit(a->cv, rhs, 0.0, a->y) != CV_SUCCESS) return RTHS_E_HAL;
  if (CVodeSVtolerances(a->cv, rtol, a->atol) != CV_SUCCESS) return RTHS_E_HAL;
  a->J = SUNDenseMatrix(a->n, a->n, emu->ctx);
  if (!a->J) return RTHS_E_HAL;
  a->LS = SUNLinSol_Dense(a->y, a->J, emu->ctx);
  if (!a->LS) return RTHS_E_HAL;
  if (CVodeSetLinearSolver(a->cv, a->LS, a->J) != CV_SUCCESS) return RTHS_E_HAL;
  if (CVodeSetJacFn(a->cv, jac) != CV_SUCCESS) return RTHS_E_HAL;
  if (CVodeSetUserData(a->cv, a) != CV_SUCCESS) return RTHS_E_HAL;
  if (CVodeSetErrHandlerFn(a->cv, cv_silent, a) != CV_SUCCESS) return RTHS_E_HAL;
  if (CVodeSetMaxNumSteps(a->cv, 20000) != CV_SUCCESS) return RTHS_E_HAL;
  /* after a restart, start with a fraction of the tick instead of CVODE's estimate */
  if (CVodeSetInitStep(a->cv, emu->cfg.dt / 16.0) != CV_SUCCESS) return RTHS_E_HAL;
  return RTHS_OK;
}

static void rd_setup(act_t *a, double rtol, double atol, double dt);

static rths_status act_setup(rths_emu *emu, act_t *a, rths_emu_rng *draws, double dt) {
  rths_emu_act_config *c = &a->c;
  a->c_tog = c->spec.toggle_C0 > 0.0 ? c->spec.toggle_C0 * c->spec.toggle_f * c->spec.toggle_f : 0.0;
  if (c->spec.kind == RTHS_EMU_SPEC_CUREE) {
    rths_status s = rths_emu_curee_init(&a->cur, &c->spec.curee);
    if (s != RTHS_OK) return s;
  }
  a->ns = c->spec.kind == RTHS_EMU_SPEC_MAXWELL ? 1 : (c->spec.kind == RTHS_EMU_SPEC_MR ? 3 : 0);
  a->m_s = spec_mass(&c->spec);
  a->h = dt;
  if (c->kind == RTHS_EMU_ACT_BENCHMARK || c->kind == RTHS_EMU_ACT_SERVO) {
    a->inloop = 1;
    if (c->kind == RTHS_EMU_ACT_BENCHMARK) {
      rths_emu_bench_param *p = &c->bench;
      if (p->perturb) { /* fixed order of draws: beta1, beta2, a3, k_e */
        perturb(&p->beta1, p->sigma_beta1, draws);
        perturb(&p->beta2, p->sigma_beta2, draws);
        perturb(&p->a3, p->sigma_a3, draws);
        if (c->spec.kind == RTHS_EMU_SPEC_MSD) perturb(&c->spec.msd.k, p->sigma_ke, draws);
      }
      a->gain = p->gain;
      a->a1b0 = p->a1b0;
      a->beta1 = p->beta1;
      a->beta2 = p->beta2;
      a->a2 = p->a2;
      a->a3 = p->a3;
      a->nv = 2;
    } else {
      double b;
      rths_emu_servo_coeffs(&c->servo, &a->a2, &a->a3, &b);
      a->gain = 1.0;
      a->g_s = b * c->servo.k_v * c->servo.K_p;
      a->tau_v = c->servo.tau_v;
      a->nv = 1;
    }
    a->w_max = c->v_max > 0.0 ? a->a2 * c->v_max : 0.0;
    if (a->nv == 2) {
      a->wsig = -0.5 * a->beta1;
      double q = a->wsig * a->wsig - a->beta2;
      a->wosc = q < 0.0;
      a->wom = sqrt(fabs(q));
    }
    a->M = c->m_act + a->m_s;
    a->off_s = 3 + a->nv;
    int lin = c->spec.kind == RTHS_EMU_SPEC_MSD || c->spec.kind == RTHS_EMU_SPEC_NONE;
    if (lin && c->v_max == 0.0 && c->f_max == 0.0 && !emu->cfg.force_cvode) {
      a->exact = 1;
      a->lc = (c->spec.kind == RTHS_EMU_SPEC_MSD ? c->spec.msd.c : 0.0) + a->c_tog;
      a->lk = c->spec.kind == RTHS_EMU_SPEC_MSD ? c->spec.msd.k : 0.0;
      const int n = a->off_s;
      double A[25] = {0}, B[5] = {0};
#define AA(i, j) A[(i) * n + (j)]
      AA(IX, IV) = 1.0;
      AA(IV, IX) = -a->lk / a->M;
      AA(IV, IV) = -a->lc / a->M;
      AA(IV, IF) = 1.0 / a->M;
      AA(IF, IW) = 1.0;
      AA(IF, IF) = -a->a3;
      AA(IF, IV) = -a->a2;
      if (a->nv == 2) {
        AA(IW, IW2) = 1.0;
        AA(IW2, IX) = -a->a1b0;
        AA(IW2, IW) = -a->beta2;
        AA(IW2, IW2) = -a->beta1;
        B[IW2] = a->a1b0 * a->gain;
      } else {
        AA(IW, IX) = -a->g_s / a->tau_v;
        AA(IW, IW) = -1.0 / a->tau_v;
        B[IW] = a->g_s / a->tau_v;
      }
#undef AA
      zoh(n, A, B, dt, a->lphi, a->lgam);
      a->n = n;
      return RTHS_OK; /* no CVODE */
    }
  } else {
    a->inloop = 0;
    a->off_s = 0;
    const rths_emu_delay_lag_param *p = &c->delay_lag;
    a->fifo = calloc(RTHS_EMU_MAX_DELAY, sizeof(double));
    if (!a->fifo) return RTHS_E_HAL;
    double nd = floor(p->tau / dt);
    a->nd = (int)nd;
    a->frac = p->tau / dt - nd;
    if (a->frac < 1e-12) a->frac = 0.0;
    if (p->order == 1) a->lag_e = exp(-dt / p->T);
    if (p->order == 2) {
      const double A[4] = {0.0, 1.0, -p->wn * p->wn, -2.0 * p->zeta * p->wn};
      const double B[2] = {0.0, p->wn * p->wn};
      zoh(2, A, B, dt, a->phi, a->gam);
    }
  }
  a->ncs = a->ns;
  if (!emu->cfg.force_cvode && !a->inloop) {
    /* nominal local tolerances (as CVODE's absolute ones), mapped below as RADAU5 does */
    double rtol = 0.0, atol = 0.0;
    if (c->spec.kind == RTHS_EMU_SPEC_MAXWELL && c->spec.maxwell.alpha <= 1.0) {
      a->fast = 1;
      a->rd.m = 1;
      rtol = RD_RTOL;
      atol = RD_ATOL_MAXWELL;
    }
    if (c->spec.kind == RTHS_EMU_SPEC_MR) {
      a->fast = 3;
      a->ncs = 2;
      a->rd.m = 2;
      rtol = RD_RTOL;
      atol = RD_ATOL_MR;
      a->rd.n2 = c->spec.mr.n == 2.0;
    }
    if (a->fast) rd_setup(a, rtol, atol, dt);
  }
  a->mx_ia = c->spec.kind == RTHS_EMU_SPEC_MAXWELL ? 1.0 / c->spec.maxwell.alpha : 0.0;
  a->mx_k2 = -1;
  {
    double k2 = 2.0 * (a->mx_ia - 1.0);
    if (k2 >= 0.0 && k2 <= 8.0 && fabs(k2 - nearbyint(k2)) < 1e-12) a->mx_k2 = (int)nearbyint(k2);
  }
  a->n = a->off_s + a->ncs;
  if (a->n > 0) return cvode_setup(emu, a);
  return RTHS_OK;
}

static void act_free(act_t *a) {
  if (a->cv) CVodeFree(&a->cv);
  if (a->LS) SUNLinSolFree(a->LS);
  if (a->J) SUNMatDestroy(a->J);
  if (a->y) N_VDestroy(a->y);
  if (a->ysave) N_VDestroy(a->ysave);
  if (a->atol) N_VDestroy(a->atol);
  free(a->fifo);
  memset(a, 0, sizeof *a);
}

void rths_emu_destroy(rths_emu *emu) {
  if (!emu) return;
  for (int i = 0; i < RTHS_EMU_MAX_ACT; i++) act_free(&emu->act[i]);
  rths_emu_coupled_destroy(emu->cpl);
  if (emu->ctx) SUNContext_Free(&emu->ctx);
  free(emu);
}

rths_status rths_emu_create(rths_emu **out, const rths_emu_config *cfg) {
  if (!out) return RTHS_E_NULL;
  *out = NULL;
  rths_status s = rths_emu_config_check(cfg, NULL);
  if (s != RTHS_OK) return s;
  rths_emu *emu = calloc(1, sizeof *emu);
  if (!emu) return RTHS_E_HAL;
  emu->cfg = *cfg;
  if (SUNContext_Create(NULL, &emu->ctx) != 0) {
    free(emu);
    return RTHS_E_HAL;
  }
  rths_emu_rng_seed(&emu->noise, cfg->seed);
  rths_emu_rng draws; /* own stream for parameter draws: noise stays independent */
  rths_emu_rng_seed(&draws, cfg->seed ^ 0xa5a5f00dd00d5a5aULL);
  for (int i = 0; i < cfg->n_act; i++) {
    act_t *a = &emu->act[i];
    a->c = cfg->act[i];
    s = act_setup(emu, a, &draws, cfg->dt);
    if (s != RTHS_OK) {
      rths_emu_destroy(emu);
      return s;
    }
    emu->cfg.act[i] = a->c; /* parameters as drawn */
    /* initial load-cell reading (MR: accumulator preload) */
    spec_out o;
    double s0[MAX_SPEC_STATES] = {0, 0, 0};
    spec_eval(a, 0.0, 0.0, s0, 0.0, &o);
    a->f_lc = o.R;
    a->f_act = a->inloop ? 0.0 : o.R;
  }
  if (cfg->coupled.on) {
    s = rths_emu_coupled_create(&emu->cpl, &cfg->coupled, cfg->n_act, cfg->dt);
    if (s != RTHS_OK) {
      rths_emu_destroy(emu);
      return s;
    }
  }
  *out = emu;
  return RTHS_OK;
}

/* ------------------------------------------------------------------ stepping */

/* Integrate the CVODE states over [t0, t0 + dt].  CVODE keeps its history between
 * ticks (the per-tick input changes only enter high derivatives of the states or a
 * filtered state); it is re-initialised only when a state was changed from outside
 * (end stop, relief clamp, stall retry) or when cfg asks for it. */
static rths_status cv_run(act_t *a, double dt) {
  if (a->reinit) {
    if (CVodeReInit(a->cv, a->t0, a->y) != CV_SUCCESS) return RTHS_E_HAL;
    a->reinit = 0;
    a->cv_steps_base = 0;
  }
  (void)dt;
  const double t1 = a->t1;
  if (CVodeSetStopTime(a->cv, t1) != CV_SUCCESS) return RTHS_E_HAL;
  sunrealtype tret = a->t0;
  int flag = CVode(a->cv, t1, a->y, &tret, CV_NORMAL);
  long ns = 0;
  CVodeGetNumSteps(a->cv, &ns); /* ReInit resets the counter */
  a->cv_steps += ns - a->cv_steps_base;
  a->cv_steps_base = ns;
  if (flag < 0) return RTHS_E_HAL;
  return RTHS_OK;
}

static uint32_t step_exact(act_t *a) {
  uint32_t sat = 0;
  const int n = a->n;
  double *y = a->ylin, yn[5];
  for (int i = 0; i < n; i++) {
    double s = a->lgam[i] * a->xc;
    for (int j = 0; j < n; j++) s += a->lphi[i * n + j] * y[j];
    yn[i] = s;
  }
  memcpy(y, yn, sizeof(double) * (size_t)n);
  if (a->c.stroke > 0.0 && fabs(y[IX]) > a->c.stroke) { /* end stop, inelastic */
    y[IX] = y[IX] > 0.0 ? a->c.stroke : -a->c.stroke;
    if (y[IV] * y[IX] > 0.0) y[IV] = 0.0;
    sat |= 1u;
  }
  double R = a->lc * y[IV] + a->lk * y[IX];
  a->x = y[IX];
  a->v = y[IV];
  a->a = (y[IF] - R) / a->M;
  a->f_act = y[IF];
  a->f_lc = (a->m_s * y[IF] + a->c.m_act * R) / a->M;
  a->u = 0.0;
  return sat;
}

static uint32_t step_inloop(act_t *a, double dt, rths_status *st) {
  uint32_t sat = 0;
  *st = RTHS_OK;
  if (a->exact) return step_exact(a);
  *st = cv_run(a, dt);
  if (*st != RTHS_OK) return 0;
  double *y = N_VGetArrayPointer(a->y);
  if (a->c.stroke > 0.0 && fabs(y[IX]) > a->c.stroke) { /* end stop, inelastic */
    y[IX] = y[IX] > 0.0 ? a->c.stroke : -a->c.stroke;
    if (y[IV] * y[IX] > 0.0) y[IV] = 0.0;
    sat |= 1u;
    a->reinit = 1;
  }
  double wp[2];
  valve_part(a, a->t1, wp);
  a->wp0[0] = wp[0];
  a->wp0[1] = wp[1];
  if (a->w_max > 0.0 && fabs(wp[0] + y[IW]) > a->w_max) sat |= 2u;
  if (a->c.f_max > 0.0 && fabs(y[IF]) >= a->c.f_max) {
    if (fabs(y[IF]) > a->c.f_max) {
      y[IF] = y[IF] > 0.0 ? a->c.f_max : -a->c.f_max;
      a->reinit = 1;
    }
    sat |= 4u;
  }
  spec_out o;
  spec_eval(a, y[IX], y[IV], y + a->off_s, a->ucmd, &o);
  if (a->c.spec.kind == RTHS_EMU_SPEC_CUREE) rths_emu_curee_commit(&a->cur, y[IX]);
  a->x = y[IX];
  a->v = y[IV];
  a->a = (y[IF] - o.R) / a->M;
  a->f_act = y[IF];
  a->f_lc = (a->m_s * y[IF] + a->c.m_act * o.R) / a->M; /* = F - m_act x'' */
  a->u = a->c.spec.kind == RTHS_EMU_SPEC_MR ? y[a->off_s + 2] : 0.0;
  return sat;
}

/* ---- own implicit integrator (fast paths 1 and 3): s' = g(t, s), m = 1 (Maxwell force)
 * or 2 (MR z, y; u in closed form), along the Hermite motion.  3-stage Radau IIA
 * (order 5, L-stable, stiffly accurate) in the form of Hairer & Wanner's RADAU5:
 *  - simplified Newton on the stage increments, transformed by T so that one real and
 *    one complex m x m system are solved per iteration; the stages start from the
 *    collocation polynomial of the previous step (extrapolated), so 1-2 iterations;
 *  - the Jacobian and the two factorizations are kept from step to step and from tick
 *    to tick while the step size is unchanged, the Newton contraction stays below
 *    RD_THET and the regime (MR command, branches below) is unchanged;
 *  - embedded error estimate (one solve with the real matrix, no extra Radau step),
 *    adaptive step size inside the tick (equal sub-steps so that the factorization is
 *    reused), the step size carried over to the next tick;
 *  - MR event handling: |r| and (n = 2) |z| of the Bouc-Wen law are not smooth at
 *    r = 0 (velocity reversal) and z = 0.  Each step integrates the smooth branch
 *    |r| = sr r, |z| = sz z fixed over the step; a sign change of r or z at a stage is
 *    located on the step's collocation polynomial, the step is cut at the root and the
 *    branch switched there, so every step sees an analytic right-hand side and keeps
 *    its order.  A tick boundary (current command switch) is always a step boundary.
 * Tolerances are those of RADAU5 (tol' = 0.1 tol^(2/3) for the order-3 estimate). */
#define RD_M 2            /* states */
#define RD_NIT 7          /* Newton iterations per step */
#define RD_THET 1e-3      /* Newton contraction below which the Jacobian is kept */
#define RD_SAFE 0.9       /* step-size controller (RADAU5 defaults) */
#define RD_FACL 5.0       /* h shrinks at most by 5 ... */
#define RD_FACR 0.125     /* ... and grows at most by 8 per step */
#define RD_HMIN 1e-7      /* smallest step, fraction of the tick: below, the tick fails */
#define RD_EVENTS 16      /* event cuts per tick (then the branch is just followed) */
#define RD_EVTOL 1e-12    /* root of an event located to this fraction of the step */

static const double RD_S6 = 2.449489742783178098; /* sqrt(6) */
#define RD_C1 ((4.0 - RD_S6) / 10.0)
#define RD_C2 ((4.0 + RD_S6) / 10.0)
#define RD_C1M1 (RD_C1 - 1.0)
#define RD_C2M1 (RD_C2 - 1.0)
#define RD_C1MC2 (RD_C1 - RD_C2)
#define RD_DD1 (-(13.0 + 7.0 * RD_S6) / 3.0)
#define RD_DD2 ((-13.0 + 7.0 * RD_S6) / 3.0)
#define RD_DD3 (-1.0 / 3.0)
/* eigenvalues of A^-1: u1 (real), alph +- i beta; T^-1 A^-1 T = diag(u1, [[alph, -beta],
 * [beta, alph]]) (checked to 1e-15 when this was written) */
#define RD_U1 3.6378342527444962
#define RD_ALPH 2.6810828736277523
#define RD_BETA 3.0504301992474105
static const double RD_T[3][3] = {
    {9.1232394870892942792e-02, -0.14125529502095420843, -3.0029194105147424492e-02},
    {0.24171793270710701896, 0.20412935229379993199, 0.38294211275726193779},
    {0.96604818261509293619, 1.0, 0.0}};
static const double RD_TI[3][3] = {
    {4.3255798900631553510, 0.33919925181580986954, 0.54177053993587487119},
    {-4.1787185915519047273, -0.32768282076106238708, 0.47662355450055045196},
    {-0.50287263494578687595, 2.5719269498556054292, -0.59603920482822492497}};

/* inputs at one time point of a step: Hermite velocity and, MR, the coefficients of
 * y' = az z - ky y + b (the current-driver state u enters through them) */
typedef struct { double v, az, ky, b; } rd_pt;

/* the tick's motion as polynomials in s = tau / dt: x = x0 + s (x1 + s (x2 + s x3)) and
 * its velocity; set once per tick */
typedef struct { double x[4], v[3]; } rd_motion;

static double dmax(double a, double b) { return a > b ? a : b; }
static double dmin(double a, double b) { return a < b ? a : b; }

static void rd_motion_set(const act_t *a, rd_motion *mo) {
  const double h = a->h, x0 = a->hx0, x1 = a->hx1, d0 = h * a->hv0, d1 = h * a->hv1;
  mo->x[0] = x0;
  mo->x[1] = d0;
  mo->x[2] = 3.0 * (x1 - x0) - 2.0 * d0 - d1;
  mo->x[3] = 2.0 * (x0 - x1) + d0 + d1;
  mo->v[0] = mo->x[1] / h;
  mo->v[1] = 2.0 * mo->x[2] / h;
  mo->v[2] = 3.0 * mo->x[3] / h;
}

/* the point at the fraction s of the tick; E = exp(-eta tau) (MR current driver) */
static inline __attribute__((always_inline)) void rd_point(const act_t *a, const rd_motion *mo,
                                                            const int m, double s, double E, rd_pt *p) {
  p->v = mo->v[0] + s * (mo->v[1] + s * mo->v[2]);
  if (m == 1) return;
  const double x = mo->x[0] + s * (mo->x[1] + s * (mo->x[2] + s * mo->x[3]));
  const rths_emu_mr_param *q = &a->c.spec.mr;
  const double u = a->ucmd + (a->mr_u0 - a->ucmd) * E;
  const double c0 = q->c0a + q->c0b * u, iD = 1.0 / (c0 + q->c1a + q->c1b * u);
  p->az = (q->alpha_a + q->alpha_b * u) * iD;
  p->ky = q->k0 * iD;
  p->b = (c0 * p->v + q->k0 * x) * iD;
}

/* g(y) at a point, on the branch (sr, sz); J (row-major m x m) if not NULL.
 * m = 1: Maxwell, m = 2: MR */
static inline __attribute__((always_inline)) void rd_g(const act_t *a, const int m, const rd_pt *p,
                                                        const double *y, double *g, double *J) {
  if (m == 1) {
    const rths_emu_maxwell_param *q = &a->c.spec.maxwell;
    double f = y[0], r = fabs(f) / q->C_D;
    if (r < 1e-300) r = 1e-300;
    double q1; /* r^(1/alpha - 1), alpha <= 1: bounded; by sqrt for a half-integer power */
    if (a->mx_k2 >= 0) {
      q1 = a->mx_k2 & 1 ? sqrt(r) : 1.0;
      for (int i = 0; i < a->mx_k2 / 2; i++) q1 *= r;
    } else {
      q1 = pow(r, a->mx_ia - 1.0);
    }
    g[0] = q->K_D * (p->v - sgn(f) * q1 * r);
    if (J) J[0] = -q->K_D * a->mx_ia * q1 / q->C_D;
    return;
  }
  const rths_emu_mr_param *q = &a->c.spec.mr;
  const double z = y[0], yd = p->az * z - p->ky * y[1] + p->b, r = p->v - yd;
  double zd, dzr, dzz; /* z' and its partials in r and (explicitly) z */
  if (a->rd.n2) { /* n = 2: z' = r (A - (beta + gamma sr sz) z^2) */
    const double K = a->rd.K, P = q->A - K * z * z;
    zd = r * P;
    dzr = P;
    dzz = -2.0 * K * z * r;
  } else {
    const double sr = a->rd.sr, az = fabs(z), zn1 = pow(az, q->n - 1.0), zn = zn1 * az;
    zd = -q->gamma * sr * r * z * zn1 - q->beta * r * zn + q->A * r;
    dzr = -q->gamma * sr * z * zn1 - q->beta * zn + q->A;
    dzz = -q->gamma * sr * r * q->n * zn1 - q->beta * r * q->n * zn1 * sgn(z);
  }
  g[0] = zd;
  g[1] = yd;
  if (J) {
    J[0] = dzz - dzr * p->az;
    J[1] = dzr * p->ky;
    J[2] = p->az;
    J[3] = -p->ky;
  }
}

/* event function r (velocity across the Bouc-Wen element) at a point */
static double rd_r(const rd_pt *p, const double *y) { return p->v - (p->az * y[0] - p->ky * y[1] + p->b); }

/* the branch (sr, sz) changed: coefficient of z^2 in z' = r (A - K z^2) (n = 2) */
static void rd_branch(rd_state *rs, const rths_emu_mr_param *q) { rs->K = q->beta + q->gamma * rs->sr * rs->sz; }

/* (c I - J)^-1 for a real (ci = 0) or complex c = cr + i ci: inverse by cofactors (m <= 2) */
static int rd_inv(int m, const double *J, double cr, double ci, double *Ir, double *Ii) {
  if (m == 1) {
    const double ar = cr - J[0], d = ar * ar + ci * ci;
    if (!(d > 0.0) || !isfinite(d)) return -1;
    Ir[0] = ar / d;
    Ii[0] = -ci / d;
    return 0;
  }
  /* M = [[cr - J0 + i ci, -J1], [-J2, cr - J3 + i ci]], det = (a + i ci)(d + i ci) - J1 J2 */
  const double a0 = cr - J[0], d0 = cr - J[3];
  const double detr = a0 * d0 - ci * ci - J[1] * J[2], deti = ci * (a0 + d0);
  const double nn = detr * detr + deti * deti;
  if (!(nn > 0.0) || !isfinite(nn)) return -1;
  const double ir = detr / nn, ii = -deti / nn; /* 1 / det */
  /* inverse = adj / det, adj = [[d0 + i ci, J1], [J2, a0 + i ci]] */
  Ir[0] = d0 * ir - ci * ii; Ii[0] = d0 * ii + ci * ir;
  Ir[1] = J[1] * ir;         Ii[1] = J[1] * ii;
  Ir[2] = J[2] * ir;         Ii[2] = J[2] * ii;
  Ir[3] = a0 * ir - ci * ii; Ii[3] = a0 * ii + ci * ir;
  return 0;
}

static void rd_decompose(act_t *a, double h) {
  rd_state *rs = &a->rd;
  double dummy[RD_M * RD_M];
  const int m = rs->m;
  rs->lu_ok = rd_inv(m, rs->J, RD_U1 / h, 0.0, rs->e1, dummy) == 0 &&
              rd_inv(m, rs->J, RD_ALPH / h, RD_BETA / h, rs->e2r, rs->e2i) == 0;
  rs->lu_h = h;
  rs->st.decompositions++;
}

/* x = M b (real m x m) */
static inline __attribute__((always_inline)) void rd_mv(const int m, const double *M, const double *b,
                                                         double *x) {
  if (m == 1) { x[0] = M[0] * b[0]; return; }
  const double b0 = b[0], b1 = b[1];
  x[0] = M[0] * b0 + M[1] * b1;
  x[1] = M[2] * b0 + M[3] * b1;
}

/* collocation polynomial of a step ending at y1 (RADAU5's CONT):
 * y(s) = y1 + s (c0 + (s - c2m1)(c1 + (s - c1m1) c2)), s in [-1, 0] from the step end */
static inline __attribute__((always_inline)) void rd_cont(const int m, const double Z[3][RD_M],
                                                           double *cont) {
  for (int i = 0; i < m; i++) {
    const double z1 = Z[0][i], z2 = Z[1][i], z3 = Z[2][i];
    const double c1 = (z2 - z3) / RD_C2M1, ak = (z1 - z2) / RD_C1MC2;
    const double ac3 = (ak - z1 / RD_C1) / RD_C2;
    cont[i] = c1;
    cont[m + i] = (ak - c1) / RD_C1M1;
    cont[2 * m + i] = cont[m + i] - ac3;
  }
}

static double rd_dense(int m, const double *cont, const double *y1, int i, double s) {
  return y1[i] + s * (cont[i] + (s - RD_C2M1) * (cont[m + i] + (s - RD_C1M1) * cont[2 * m + i]));
}

/* an MR step [tau, tau + h] (fractions of the tick) with end value y1 and polynomial
 * cont: the event function (0: r, 1: z) at the fraction th of the step, times its branch */
typedef struct {
  const act_t *a;
  const rd_motion *mo;
  double tau, h, E, dt;
  const double *cont, *y1;
} rd_evstep;

static double rd_ev_at(const rd_evstep *e, int kind, double th) {
  const act_t *a = e->a;
  double y[RD_M];
  for (int i = 0; i < 2; i++) y[i] = rd_dense(2, e->cont, e->y1, i, th - 1.0);
  if (kind == 1) return a->rd.sz * y[0];
  rd_pt p;
  rd_point(a, e->mo, 2, (e->tau + th * e->h) / e->dt, e->E * exp(-a->c.spec.mr.eta * th * e->h), &p);
  return a->rd.sr * rd_r(&p, y);
}

/* root of the branch-signed event function in (lo, hi] (value > 0 at lo, < 0 at hi):
 * Illinois regula falsi */
static double rd_root(const rd_evstep *e, int kind, double lo, double flo, double hi, double fhi) {
  int side = 0;
  for (int it = 0; it < 60 && hi - lo > RD_EVTOL; it++) {
    double th = (lo * fhi - hi * flo) / (fhi - flo);
    if (!(th > lo && th < hi)) th = 0.5 * (lo + hi);
    const double f = rd_ev_at(e, kind, th);
    if (f > 0.0) {
      lo = th; flo = f;
      if (side == -1) fhi *= 0.5;
      side = -1;
    } else {
      hi = th; fhi = f;
      if (side == 1) flo *= 0.5;
      side = 1;
    }
  }
  return hi; /* the branch is violated from here on */
}

/* tolerances (nominal rtol, atol mapped as RADAU5 does for its order-3 estimate) and
 * the constant part of the state */
static void rd_setup(act_t *a, double rtol, double atol, double dt) {
  rd_state *rs = &a->rd;
  rs->rtol = 0.1 * pow(rtol, 2.0 / 3.0);
  rs->atol[0] = rs->atol[1] = rs->rtol * atol / rtol;
  rs->fnewt = fmax(10.0 * DBL_EPSILON / rs->rtol, fmin(0.03, sqrt(rs->rtol)));
  rs->faccon = 1.0;
  rs->sr = rs->sz = 1;
  rs->ec[0] = rs->ec[1] = rs->ec[2] = 1.0;
  if (a->fast == 3) {
    const double eta = a->c.spec.mr.eta;
    rs->ec_dt[0] = exp(-eta * RD_C1 * dt);
    rs->ec_dt[1] = exp(-eta * RD_C2 * dt);
    rs->ec_dt[2] = exp(-eta * dt);
    rd_branch(rs, &a->c.spec.mr);
  }
}

static rths_status rd_fail(act_t *a) {
  if (a->cv_err == 0) a->cv_err = CV_CONV_FAILURE;
  a->rd.f0_ok = 0;
  return RTHS_E_HAL;
}

/* exp(-eta c_j h), j = 1..3, for a step h: cached for the tick and for the last other h */
static const double *rd_ec(act_t *a, double h, double dt) {
  rd_state *rs = &a->rd;
  const double eta = a->c.spec.mr.eta;
  if (h == dt) return rs->ec_dt;
  if (h != rs->eh) {
    rs->ec[0] = exp(-eta * RD_C1 * h);
    rs->ec[1] = exp(-eta * RD_C2 * h);
    rs->ec[2] = exp(-eta * h);
    rs->eh = h;
  }
  return rs->ec;
}

/* one tick [t0, t0 + dt] of the own integrator; m = 1 (Maxwell) or 2 (MR) */
static inline __attribute__((always_inline)) rths_status rd_run_m(act_t *a, double dt, const int m) {
  static const double ONE[3] = {1.0, 1.0, 1.0};
  static const double cj[3] = {RD_C1, RD_C2, 1.0};
  rd_state *rs = &a->rd;
  double *y = N_VGetArrayPointer(a->y);
  const double uround = DBL_EPSILON, idt = 1.0 / dt;
  rd_motion mo;
  rd_motion_set(a, &mo);
  rd_pt p0;
  double tau = 0.0, E = 1.0; /* time into the tick, exp(-eta tau) */
  rd_point(a, &mo, m, 0.0, 1.0, &p0);
  if (!rs->f0_ok || y[0] != rs->yend[0] || (m == 2 && y[1] != rs->yend[1])) {
    /* a state set from outside (start, stall retry): no history; branches from the state */
    rs->cont_ok = 0;
    rs->jac_ok = 0;
    if (m == 2) {
      const double r = rd_r(&p0, y);
      if (r != 0.0) rs->sr = r > 0.0 ? 1 : -1;
      if (y[0] != 0.0) rs->sz = y[0] > 0.0 ? 1 : -1;
      rd_branch(rs, &a->c.spec.mr);
    }
    rd_g(a, m, &p0, y, rs->f0, NULL);
    rs->st.fevals++;
    rs->first = 1;
  }
  if (m == 2 && a->ucmd != rs->u_jac) rs->jac_ok = 0; /* current switch: new regime */
  double hd = rs->h > 0.0 ? dmin(rs->h, dt) : dt;
  double h_ev = 0.0; /* > 0: the next step ends at an event root */
  int ev_kind = -1, events = 0, flips = 0, reject = 0;
  for (;;) {
    const double R = dt - tau;
    double h;
    int last = 0;
    if (h_ev > 0.0) {
      h = h_ev;
    } else if (hd >= R * (1.0 - 1e-9)) {
      h = R;
      last = 1;
    } else {
      h = R / ceil(R / hd);
    }
    if (h < RD_HMIN * dt) return rd_fail(a);
    int caljac = 0;
    if (!rs->jac_ok) {
      rd_g(a, m, &p0, y, rs->f0, rs->J); /* f0 again: cheap, and on the current branch */
      rs->st.fevals++;
      rs->st.jacobians++;
      rs->jac_ok = 1;
      rs->u_jac = a->ucmd;
      rs->lu_h = 0.0;
      caljac = 1;
    }
    if (fabs(h - rs->lu_h) > 1e-10 * h) rd_decompose(a, h);
    if (!rs->lu_ok) return rd_fail(a);
    /* stage points */
    const double *ec = m == 2 ? rd_ec(a, h, dt) : ONE;
    rd_pt pj[3];
    for (int j = 0; j < 3; j++) rd_point(a, &mo, m, last && j == 2 ? 1.0 : (tau + cj[j] * h) * idt, E * ec[j], &pj[j]);
    /* starting values: the last step's collocation polynomial, extrapolated */
    double Z[3][RD_M], W[3][RD_M];
    if (rs->cont_ok) {
      const double c3q = h / rs->hold, c1q = RD_C1 * c3q, c2q = RD_C2 * c3q;
      for (int i = 0; i < m; i++) {
        const double k1 = rs->cont[i], k2 = rs->cont[m + i], k3 = rs->cont[2 * m + i];
        Z[0][i] = c1q * (k1 + (c1q - RD_C2M1) * (k2 + (c1q - RD_C1M1) * k3));
        Z[1][i] = c2q * (k1 + (c2q - RD_C2M1) * (k2 + (c2q - RD_C1M1) * k3));
        Z[2][i] = c3q * (k1 + (c3q - RD_C2M1) * (k2 + (c3q - RD_C1M1) * k3));
        for (int j = 0; j < 3; j++) W[j][i] = RD_TI[j][0] * Z[0][i] + RD_TI[j][1] * Z[1][i] + RD_TI[j][2] * Z[2][i];
      }
    } else {
      for (int j = 0; j < 3; j++)
        for (int i = 0; i < m; i++) Z[j][i] = W[j][i] = 0.0;
    }
    double scal[RD_M];
    for (int i = 0; i < m; i++) scal[i] = 1.0 / (rs->atol[i] + rs->rtol * fabs(y[i]));
    /* simplified Newton */
    const double fac1 = RD_U1 / h, alphn = RD_ALPH / h, betan = RD_BETA / h;
    double theta = RD_THET, thqold = 0.0, dynold = 1.0;
    int newt = 0, conv = 0, slow = 0;
    { /* RADAU5 carries faccon^0.8; faccon^0.75 by two square roots */
      const double f = dmax(rs->faccon, uround);
      rs->faccon = sqrt(f * sqrt(f));
    }
    while (newt < RD_NIT) {
      double F[3][RD_M];
      for (int j = 0; j < 3; j++) {
        double Y[RD_M] = {0.0, 0.0};
        for (int i = 0; i < m; i++) Y[i] = y[i] + Z[j][i];
        rd_g(a, m, &pj[j], Y, F[j], NULL);
      }
      rs->st.fevals += 3;
      double r1[RD_M], r2[RD_M], r3[RD_M], d1[RD_M], d2[RD_M], d3[RD_M];
      for (int i = 0; i < m; i++) {
        const double t1 = RD_TI[0][0] * F[0][i] + RD_TI[0][1] * F[1][i] + RD_TI[0][2] * F[2][i];
        const double t2 = RD_TI[1][0] * F[0][i] + RD_TI[1][1] * F[1][i] + RD_TI[1][2] * F[2][i];
        const double t3 = RD_TI[2][0] * F[0][i] + RD_TI[2][1] * F[1][i] + RD_TI[2][2] * F[2][i];
        r1[i] = t1 - fac1 * W[0][i];
        r2[i] = t2 - alphn * W[1][i] + betan * W[2][i];
        r3[i] = t3 - alphn * W[2][i] - betan * W[1][i];
      }
      rd_mv(m, rs->e1, r1, d1);
      { /* (e2r + i e2i)(r2 + i r3) */
        double a1[RD_M], a2[RD_M], a3[RD_M], a4[RD_M];
        rd_mv(m, rs->e2r, r2, a1);
        rd_mv(m, rs->e2i, r3, a2);
        rd_mv(m, rs->e2r, r3, a3);
        rd_mv(m, rs->e2i, r2, a4);
        for (int i = 0; i < m; i++) {
          d2[i] = a1[i] - a2[i];
          d3[i] = a3[i] + a4[i];
        }
      }
      newt++;
      rs->st.newton++;
      double dyno = 0.0;
      for (int i = 0; i < m; i++) {
        const double sc = scal[i];
        dyno += (d1[i] * sc) * (d1[i] * sc) + (d2[i] * sc) * (d2[i] * sc) + (d3[i] * sc) * (d3[i] * sc);
      }
      dyno = sqrt(dyno / (3 * m));
      if (!isfinite(dyno)) break;
      if (newt > 1 && newt < RD_NIT) {
        const double thq = dyno / dynold;
        theta = newt == 2 ? thq : sqrt(thq * thqold);
        thqold = thq;
        if (theta >= 0.99) break;
        rs->faccon = theta / (1.0 - theta);
        double dyth = rs->faccon * dyno / rs->fnewt;
        for (int k = 0; k < RD_NIT - 1 - newt; k++) dyth *= theta;
        if (dyth >= 1.0) { /* would not converge in time: a smaller step */
          const double qn = dmax(1e-4, dmin(20.0, dyth));
          slow = 1;
          hd = 0.8 * pow(qn, -1.0 / (4.0 + RD_NIT - 1 - newt)) * h;
          break;
        }
      }
      dynold = dmax(dyno, uround);
      for (int i = 0; i < m; i++) {
        W[0][i] += d1[i];
        W[1][i] += d2[i];
        W[2][i] += d3[i];
        Z[0][i] = RD_T[0][0] * W[0][i] + RD_T[0][1] * W[1][i] + RD_T[0][2] * W[2][i];
        Z[1][i] = RD_T[1][0] * W[0][i] + RD_T[1][1] * W[1][i] + RD_T[1][2] * W[2][i];
        Z[2][i] = RD_T[2][0] * W[0][i] + W[1][i];
      }
      if (rs->faccon * dyno <= rs->fnewt) { conv = 1; break; }
    }
    rs->st.steps++;
    if (!conv) { /* Newton failed: a fresh Jacobian, else half the step */
      rs->st.rejected++;
      if (!slow) hd = 0.5 * h;
      if (!caljac) rs->jac_ok = 0;
      h_ev = 0.0;
      ev_kind = -1;
      reject = 1;
      continue;
    }
    /* embedded error estimate: (u1/h - J)^-1 (f0 + (dd . Z) / h) */
    double f2[RD_M], cv[RD_M], ev[RD_M], err = 0.0;
    for (int i = 0; i < m; i++) {
      f2[i] = (RD_DD1 * Z[0][i] + RD_DD2 * Z[1][i] + RD_DD3 * Z[2][i]) / h;
      cv[i] = f2[i] + rs->f0[i];
    }
    rd_mv(m, rs->e1, cv, ev);
    for (int i = 0; i < m; i++) err += (ev[i] * scal[i]) * (ev[i] * scal[i]);
    err = dmax(sqrt(err / m), 1e-10);
    if (err >= 1.0 && (rs->first || reject)) { /* filter the stiff components once more */
      double yt[RD_M] = {0.0, 0.0}, ft[RD_M];
      for (int i = 0; i < m; i++) yt[i] = y[i] + ev[i];
      rd_g(a, m, &p0, yt, ft, NULL);
      rs->st.fevals++;
      for (int i = 0; i < m; i++) cv[i] = ft[i] + f2[i];
      rd_mv(m, rs->e1, cv, ev);
      err = 0.0;
      for (int i = 0; i < m; i++) err += (ev[i] * scal[i]) * (ev[i] * scal[i]);
      err = dmax(sqrt(err / m), 1e-10);
    }
    const double fac = dmin(RD_SAFE, RD_SAFE * (1 + 2 * RD_NIT) / (newt + 2 * RD_NIT));
    const double quot = dmax(RD_FACR, dmin(RD_FACL, sqrt(sqrt(err)) / fac));
    double hnew = h / quot;
    if (err >= 1.0) { /* rejected */
      rs->st.rejected++;
      hd = rs->first ? 0.1 * h : hnew;
      if (!caljac) rs->jac_ok = 0;
      h_ev = 0.0;
      ev_kind = -1;
      reject = 1;
      continue;
    }
    double y1[RD_M] = {0.0, 0.0};
    for (int i = 0; i < m; i++) y1[i] = y[i] + Z[2][i];
    /* MR events: the first stage where r or z left its branch */
    if (m == 2 && events < RD_EVENTS) {
      double th_ev = 2.0, cont[3 * RD_M];
      int kind = -1, have_cont = 0;
      for (int k = 0; k < 1 + rs->n2; k++) {
        double lo = 0.0, flo = k == 0 ? rs->sr * rd_r(&p0, y) : rs->sz * y[0];
        for (int j = 0; j < 3; j++) {
          double Y[RD_M] = {0.0, 0.0};
          for (int i = 0; i < m; i++) Y[i] = y[i] + Z[j][i];
          const double f = k == 0 ? rs->sr * rd_r(&pj[j], Y) : rs->sz * Y[0];
          if (f < 0.0) {
            double th = lo;
            if (flo > 0.0) {
              if (!have_cont) { rd_cont(m, Z, cont); have_cont = 1; }
              const rd_evstep es = {a, &mo, tau, h, E, dt, cont, y1};
              th = rd_root(&es, k, lo, flo, cj[j], f);
            }
            if (th < th_ev) { th_ev = th; kind = k; }
            break;
          }
          lo = cj[j];
          flo = f;
        }
      }
      if (kind >= 0) {
        events++;
        rs->st.events++;
        if (th_ev <= 1e-9) { /* leaves the branch at the start: switch it there */
          if (flips < 4) {
            flips++;
            if (kind == 0) rs->sr = -rs->sr; else rs->sz = -rs->sz;
            rd_branch(rs, &a->c.spec.mr);
            rs->jac_ok = 0;
            h_ev = 0.0;
            continue;
          }
        } else if (th_ev < 1.0 - 1e-9) { /* cut the step at the root */
          h_ev = th_ev * h;
          ev_kind = kind;
          continue;
        } else {
          ev_kind = kind; /* the root is the step end */
        }
      }
    }
    /* accept */
    rs->st.accepted++;
    for (int i = 0; i < m; i++) y[i] = y1[i];
    rd_cont(m, Z, rs->cont);
    rs->hold = h;
    rs->cont_ok = 1;
    flips = 0;
    const int switched = ev_kind >= 0; /* the step ends at an event: switch the branch */
    if (switched) {
      if (ev_kind == 0) rs->sr = -rs->sr; else rs->sz = -rs->sz;
      rd_branch(rs, &a->c.spec.mr);
      rs->jac_ok = 0;
    }
    ev_kind = -1;
    h_ev = 0.0;
    p0 = pj[2];
    rd_g(a, m, &p0, y, rs->f0, NULL); /* f at the new point (next error estimate) */
    rs->st.fevals++;
    rs->first = 0;
    if (reject) hnew = dmin(hnew, h);
    reject = 0;
    if (!switched && theta > RD_THET) rs->jac_ok = 0;
    hd = hnew;
    if (last) break;
    tau += h;
    E *= ec[2];
  }
  rs->yend[0] = y[0];
  if (m == 2) rs->yend[1] = y[1];
  rs->f0_ok = 1;
  rs->h = dmin(hd, dt);
  rs->st.ticks++;
  a->cv_steps += 1;
  return RTHS_OK;
}

static rths_status rd_run(act_t *a, double dt) { return a->rd.m == 1 ? rd_run_m(a, dt, 1) : rd_run_m(a, dt, 2); }

/* the specimen force R at the end of the tick (Maxwell, MR: direct; else spec_eval) */
static double spec_force(const act_t *a, double x, double v, const double *s) {
  const rths_emu_spec_config *sp = &a->c.spec;
  if (sp->kind == RTHS_EMU_SPEC_MAXWELL) return s[0] + a->c_tog * v;
  if (sp->kind == RTHS_EMU_SPEC_MR) {
    const rths_emu_mr_param *p = &sp->mr;
    const double z = s[0], y = s[1], u = s[2];
    const double c0 = p->c0a + p->c0b * u, c1 = p->c1a + p->c1b * u;
    const double yd = ((p->alpha_a + p->alpha_b * u) * z + c0 * v + p->k0 * (x - y)) / (c0 + c1);
    return c1 * yd + p->k1 * (x - p->x0) + a->c_tog * v;
  }
  spec_out o;
  spec_eval(a, x, v, s, a->ucmd, &o);
  return o.R;
}

/* advance the specimen along the Hermite motion (x0,v0) -> (x1,v1); force at the end */
static rths_status spec_advance(act_t *a, double dt, double x1, double v1, double a1, double *f) {
  a->hx1 = x1;
  a->hv1 = v1;
  double s0[MAX_SPEC_STATES] = {0, 0, 0};
  const double *s = s0;
  if (a->ns > 0) {
    rths_status st = a->fast == 1 || a->fast == 3 ? rd_run(a, dt) : cv_run(a, dt);
    if (st != RTHS_OK) return st;
    s = N_VGetArrayPointer(a->y);
  }
  if (a->fast >= 2) { /* MR current driver at the tick end, closed form */
    s0[0] = s[0];
    s0[1] = s[1];
    s0[2] = a->ucmd + (a->mr_u0 - a->ucmd) * a->rd.ec_dt[2];
    s = s0;
  }
  *f = a->m_s * a1 + spec_force(a, x1, v1, s);
  return RTHS_OK;
}

static uint32_t step_delay_lag(act_t *a, double dt, double cmd, rths_status *st) {
  const rths_emu_delay_lag_param *p = &a->c.delay_lag;
  uint32_t sat = 0;
  *st = RTHS_OK;
  /* delay: FIFO of commands, u = cmd[k - nd - frac] */
  a->fifo_pos = (a->fifo_pos + 1) % RTHS_EMU_MAX_DELAY;
  a->fifo[a->fifo_pos] = cmd;
  int i0 = (a->fifo_pos - a->nd + 2 * RTHS_EMU_MAX_DELAY) % RTHS_EMU_MAX_DELAY;
  int i1 = (i0 - 1 + RTHS_EMU_MAX_DELAY) % RTHS_EMU_MAX_DELAY;
  double u = (1.0 - a->frac) * a->fifo[i0] + a->frac * a->fifo[i1];
  /* lag, exact for the input held over the tick */
  const double g = p->gain;
  double x0 = a->x, v0, x1, v1, a1, ly1, lyd1 = 0.0;
  if (p->order == 0) {
    ly1 = u;
    x1 = g * ly1;
    v0 = v1 = (x1 - x0) / dt; /* linear motion between samples */
    a1 = (v1 - a->v) / dt;
  } else if (p->order == 1) {
    v0 = g * (u - a->ly) / p->T; /* velocity just after the input switch */
    ly1 = a->lag_e * a->ly + (1.0 - a->lag_e) * u;
    lyd1 = (u - ly1) / p->T;
    x1 = g * ly1;
    v1 = g * lyd1;
    a1 = -v1 / p->T;
  } else {
    v0 = a->v;
    ly1 = a->phi[0] * a->ly + a->phi[1] * a->lyd + a->gam[0] * u;
    lyd1 = a->phi[2] * a->ly + a->phi[3] * a->lyd + a->gam[1] * u;
    x1 = g * ly1;
    v1 = g * lyd1;
    a1 = g * (p->wn * p->wn * (u - ly1) - 2.0 * p->zeta * p->wn * lyd1);
  }
  int limited = 0;
  if (a->c.v_max > 0.0) {
    double vm = a->c.v_max;
    if (fabs(x1 - x0) > vm * dt) {
      x1 = x0 + (x1 > x0 ? vm : -vm) * dt;
      v1 = x1 > x0 ? vm : -vm;
      limited = 1;
      sat |= 2u;
    }
    if (fabs(v1) > vm) { v1 = v1 > 0.0 ? vm : -vm; limited = 1; sat |= 2u; }
    if (fabs(v0) > vm) v0 = v0 > 0.0 ? vm : -vm;
  }
  if (a->c.stroke > 0.0 && fabs(x1) > a->c.stroke) {
    x1 = x1 > 0.0 ? a->c.stroke : -a->c.stroke;
    v1 = 0.0;
    limited = 1;
    sat |= 1u;
  }
  if (limited) a1 = (v1 - v0) / dt;
  /* specimen, with actuator stall when the force limit is exceeded */
  a->hx0 = x0;
  a->hv0 = a->v; /* continuous velocity across ticks (C1 Hermite motion) */
  if (a->ns > 0) N_VScale(1.0, a->y, a->ysave);
  double f = 0.0, x1f = x1, v1f = v1, frac = 1.0;
  for (int k = 0; k <= STALL_HALVINGS + 1; k++) {
    double xa = x0 + frac * (x1f - x0), va = frac * v1f;
    double aa = k == 0 ? a1 : (va - v0) / dt;
    *st = spec_advance(a, dt, xa, va, aa, &f);
    if (*st != RTHS_OK) return sat;
    x1 = xa; v1 = va; a1 = aa;
    if (a->c.f_max == 0.0 || fabs(f) <= a->c.f_max || k == STALL_HALVINGS + 1) break;
    sat |= 4u;
    limited = 1;
    if (a->ns > 0) {
      N_VScale(1.0, a->ysave, a->y);
      a->reinit = 1;
    }
    frac = k == STALL_HALVINGS ? 0.0 : frac * 0.5;
  }
  /* the lag state follows the real actuator position */
  if (limited) { ly1 = x1 / g; lyd1 = v1 / g; }
  a->ly = ly1;
  a->lyd = lyd1;
  if (a->c.spec.kind == RTHS_EMU_SPEC_CUREE) rths_emu_curee_commit(&a->cur, x1);
  a->x = x1;
  a->v = v1;
  a->a = a1;
  a->f_lc = f;
  a->f_act = f;
  if (a->fast >= 2) {
    a->mr_u0 = a->ucmd + (a->mr_u0 - a->ucmd) * a->rd.ec_dt[2];
    a->u = a->mr_u0;
  } else {
    a->u = a->c.spec.kind == RTHS_EMU_SPEC_MR ? N_VGetArrayPointer(a->y)[2] : 0.0;
  }
  return sat;
}

static double adc(const rths_emu_sensor_config *s, int ch, double v) {
  int b = s->adc_bits[ch];
  if (b == 0 || !isfinite(v)) return v;
  double fs = s->full_scale[ch], q = 2.0 * fs / ldexp(1.0, b);
  if (v < -fs) v = -fs;
  if (v > fs - q) v = fs - q;
  return nearbyint(v / q) * q;
}

rths_status rths_emu_step(rths_emu *emu, const double *cmd_disp, const double *cmd_current,
                          rths_emu_meas *out) {
  if (!emu || !cmd_disp || !out) return RTHS_E_NULL;
  const rths_emu_config *cfg = &emu->cfg;
  const int n = cfg->n_act;
  for (int i = 0; i < n; i++) {
    if (!isfinite(cmd_disp[i])) return RTHS_E_NONFINITE;
    if (cmd_current && !isfinite(cmd_current[i])) return RTHS_E_NONFINITE;
  }
  memset(out, 0, sizeof *out);
  const double dt = cfg->dt;
  rths_status first = RTHS_OK;
  for (int i = 0; i < n; i++) {
    act_t *a = &emu->act[i];
    double uc = cmd_current && a->c.spec.kind == RTHS_EMU_SPEC_MR ? cmd_current[i] : 0.0;
    if (a->c.spec.kind == RTHS_EMU_SPEC_MR) {
      if (uc < 0.0) uc = 0.0;
      if (uc > a->c.spec.mr.v_max) uc = a->c.spec.mr.v_max;
    }
    a->ucmd_prev = a->ucmd;
    a->ucmd = uc;
    /* MR command step: u' jumps (not with the closed-form current driver, fast >= 2) */
    if (a->ucmd != a->ucmd_prev && a->fast < 2) a->reinit = 1;
    a->xc = cmd_disp[i];
    a->t0 = (double)emu->tick * dt;
    a->t1 = (double)(emu->tick + 1) * dt;
    if (cfg->cv_reinit) a->reinit = 1;
    rths_status st;
    uint32_t sat = a->inloop ? step_inloop(a, dt, &st) : step_delay_lag(a, dt, cmd_disp[i], &st);
    if (st != RTHS_OK && first == RTHS_OK) first = st;
    out->saturated |= sat << (4 * i);
    out->true_disp[i] = a->x;
    out->true_vel[i] = a->v;
    out->true_acc[i] = a->a;
    out->true_force[i] = a->f_lc;
    out->act_force[i] = a->f_act;
    out->true_current[i] = a->u;
  }
  if (emu->cpl) { /* coupled plant: the pistons drive the node; load cells read the links */
    double F[RTHS_EMU_MAX_ACT];
    rths_status st = rths_emu_coupled_step(emu->cpl, out->true_disp, out->true_vel, F);
    if (st != RTHS_OK && first == RTHS_OK) first = st;
    for (int i = 0; i < n; i++) out->true_force[i] = out->act_force[i] = F[i];
  }
  /* sensors: fixed draw order (actuator, channel) keeps runs bit-identical */
  for (int i = 0; i < n; i++) {
    act_t *a = &emu->act[i];
    const rths_emu_sensor_config *s = &a->c.sensor;
    const double tv[RTHS_EMU_N_CH] = {out->true_disp[i], out->true_force[i], out->true_current[i]};
    double r[RTHS_EMU_N_CH];
    for (int ch = 0; ch < RTHS_EMU_N_CH; ch++) {
      double v = tv[ch];
      if (s->noise_rms[ch] > 0.0) v += s->noise_rms[ch] * rths_emu_rng_normal(&emu->noise);
      r[ch] = adc(s, ch, v);
    }
    out->disp[i] = r[0];
    out->force[i] = r[1];
    out->current[i] = r[2];
  }
  const uint64_t k = emu->tick;
  for (int j = 0; j < cfg->n_faults; j++) {
    const rths_emu_fault *f = &cfg->faults[j];
    uint64_t len = f->kind == RTHS_EMU_FAULT_SPIKE ? 1 : f->duration;
    if (k < f->tick || k >= f->tick + len) continue;
    if (f->kind >= RTHS_EMU_FAULT_IO_ERROR) continue; /* I/O faults: the backend's (rths_lab.h) */
    double *dst = f->channel == RTHS_EMU_CH_DISP    ? &out->disp[f->act]
                  : f->channel == RTHS_EMU_CH_FORCE ? &out->force[f->act]
                                                    : &out->current[f->act];
    double last = emu->act[f->act].last_out[f->channel];
    uint32_t bit = 1u << (RTHS_EMU_N_CH * f->act + (int)f->channel);
    switch (f->kind) {
      case RTHS_EMU_FAULT_DROPOUT: *dst = last; out->dropped |= bit; break;
      case RTHS_EMU_FAULT_DROPOUT_ZERO: *dst = 0.0; out->dropped |= bit; break;
      case RTHS_EMU_FAULT_NAN: *dst = NAN; break;
      case RTHS_EMU_FAULT_STUCK: *dst = last; break;
      case RTHS_EMU_FAULT_SPIKE: *dst += f->value; break;
      case RTHS_EMU_FAULT_IO_ERROR:
      case RTHS_EMU_FAULT_INTERLOCK: break;
    }
  }
  for (int i = 0; i < n; i++) {
    emu->act[i].last_out[0] = out->disp[i];
    emu->act[i].last_out[1] = out->force[i];
    emu->act[i].last_out[2] = out->current[i];
  }
  emu->tick++;
  out->tick = emu->tick;
  out->t = (double)emu->tick * dt;
  return first;
}

/* ------------------------------------------------------------------ queries, analysis */

rths_status rths_emu_bench_params(const rths_emu *emu, int act, rths_emu_bench_param *p,
                                  rths_emu_msd_param *spec) {
  if (!emu || (!p && !spec)) return RTHS_E_NULL;
  if (act < 0 || act >= emu->cfg.n_act) return RTHS_E_RANGE;
  if (p) *p = emu->cfg.act[act].bench;
  if (spec) *spec = emu->cfg.act[act].spec.msd;
  return RTHS_OK;
}

rths_status rths_emu_coupled_node(const rths_emu *emu, double q[3], double qd[3]) {
  if (!emu) return RTHS_E_NULL;
  if (!emu->cpl) return RTHS_E_RANGE;
  rths_emu_coupled_state(emu->cpl, q, qd);
  return RTHS_OK;
}

int rths_emu_cvode_error(const rths_emu *emu, int act) {
  if (!emu || act < 0 || act >= emu->cfg.n_act) return 0;
  return emu->act[act].cv_err;
}

rths_status rths_emu_get_solver_stats(const rths_emu *emu, int act, rths_emu_solver_stats *st) {
  if (!emu || !st) return RTHS_E_NULL;
  if (act < 0 || act >= emu->cfg.n_act) return RTHS_E_RANGE;
  *st = emu->act[act].rd.st;
  return RTHS_OK;
}

long rths_emu_cvode_steps(const rths_emu *emu, int act) {
  if (!emu || act < 0 || act >= emu->cfg.n_act) return 0;
  return emu->act[act].cv_steps;
}

void rths_emu_bench_freq_response(const rths_emu_bench_param *p, double m, double c, double k,
                                  double f_hz, double *mag, double *phase) {
  double complex s = CMPLX(0.0, 2.0 * RTHS_PI * f_hz);
  double complex den =
      (s * s + p->beta1 * s + p->beta2) * ((s + p->a3) * (m * s * s + c * s + k) + p->a2 * s) + p->a1b0;
  double complex G = p->gain * p->a1b0 / den;
  if (mag) *mag = cabs(G);
  if (phase) *phase = carg(G);
}

void rths_emu_servo_freq_response(const rths_emu_servo_param *p, double m, double c, double k,
                                  double f_hz, double *mag, double *phase) {
  double a2, a3, b;
  rths_emu_servo_coeffs(p, &a2, &a3, &b);
  double gs = b * p->k_v * p->K_p;
  double complex s = CMPLX(0.0, 2.0 * RTHS_PI * f_hz);
  double complex den = (p->tau_v * s + 1.0) * ((s + a3) * (m * s * s + c * s + k) + a2 * s) + gs;
  double complex G = gs / den;
  if (mag) *mag = cabs(G);
  if (phase) *phase = carg(G);
}
