/* test_exec_issue16.c -- the LTI cascade, the experimental setup and the online
 * stability indicator inside the tick (configured by their schema records, staged by
 * exec_stage.c, run by exec_tick.c), against toy labs:
 *   - LTI: the command the tick sends is the library cascade (rths_ctl_lti_casc) stepped
 *     on [the target, the measured displacement], bit for bit; no heap over 1e5 ticks;
 *   - setup: the strokes sent are the exact inverse kinematics of the DOF targets, the
 *     telemetered pose is the forward kinematics of the readings, the model receives
 *     J^T f (a two-DOF node whose specimen is J^-T K_e q: the hybrid loop behaves as the
 *     structure with K_n + K_e); no heap;
 *   - indicator: an SDOF loop behind a pure delay beyond the critical delay holds with
 *     reason energy long before the stroke limit; below it, never; its telemetry equals
 *     the library indicator fed the same streams;
 *   - staging refuses what cannot work, naming the key. */
#include <math.h>
#include <string.h>
#include "testutil.h"
#include "alloc_hook.h"
#include "blob_build.h"
#include "cfg_enc_gen.h"
#include "rths/exec.h"
#include "rths/lti.h"
#include "rths/safe_ind.h"
#include "rths/setup.h"
#include "rths/telem_select.h"
#include "rths/units.h"

#ifdef RTHS_SANITIZE
#define LONG_TICKS 20000u
#else
#define LONG_TICKS 100000u
#endif

static rths_exec X;
static uint8_t blob[1u << 20];
static rths_hal_in in;
static rths_hal_out out;
static rths_telem_sample samp;

/* ---- a configuration from its records ------------------------------------------------ */

typedef struct {
  uint32_t n_act;       /* 1: SDOF; 2: a two-DOF node (ux, rz) */
  double rate;
  double m[2], k[2], c[2]; /* numerical mass, stiffness, damping per DOF */
  double k_est[2];
  double load_amp, load_amp2, load_period, load_cycles; /* DOF 0, DOF 1 (N, N m), s */
  int lti;              /* actuator 0: the benchmark's sample cascade (compensator lti) */
  int setup;            /* the two actuators form a setup (ux, rz) */
  int ind;              /* the online stability indicator */
  double stroke;
  /* staging rejections */
  int lti_missing_stage, lti_reads_later, setup_with_mr, setup_disp_scale;
} spec;

static void spec_default(spec *s) {
  memset(s, 0, sizeof *s);
  s->n_act = 1;
  s->rate = 4096.0;
  s->m[0] = s->m[1] = 1000.0;
  s->k[0] = s->k[1] = 3e5;
  s->c[0] = s->c[1] = 2 * 0.02 * sqrt(4e5 * 1000.0);
  s->k_est[0] = s->k_est[1] = 1e5;
  s->load_amp = 200.0;
  s->load_amp2 = 100.0;
  s->load_period = 2 * RTHS_PI / sqrt(4e5 / 1000.0);
  s->load_cycles = 1e9;
  s->stroke = 0.05;
}

static const double B0[2] = {-1.2, 0.0}, A0[2] = {0.0, 0.0}; /* actuator 0 at the node */
static const double B1[2] = {-1.2, 0.6}, A1[2] = {0.0, 0.6}; /* actuator 1 0.6 m above */

static uint32_t build(const spec *s) {
  static double mass[4], kmat[4], cmat[4], iota[2], init[2], src[4], A[4], B[4], C[4], D[4];
  blob_builder b;
  bb_init(&b, blob, sizeof blob);
  const uint32_t n = s->n_act;
  rths_cfg_run run;
  rths_cfg_run_default(&run);
  run.rate_hz = s->rate;
  run.duration_s = 1e5;
  run.arm_velocity = 0.05;
  run.n_act = n;
  init[0] = init[1] = 0.0;
  run.init_cmd = (rths_cfg_arr){NULL, init, n};
  cfge_run(&b, &run);
  static double mon_dofs[2] = {0, 1};
  cfge_monitor(&b, &(rths_cfg_monitor){n, {NULL, mon_dofs, n}});
  rths_cfg_model model;
  rths_cfg_model_default(&model);
  model.n = n;
  model.damping = RTHS_CFG_DAMPING_MATRIX;
  cfge_model(&b, &model);
  memset(mass, 0, sizeof mass);
  memset(kmat, 0, sizeof kmat);
  memset(cmat, 0, sizeof cmat);
  for (uint32_t i = 0; i < n; ++i) {
    mass[i + i * n] = s->m[i];
    kmat[i + i * n] = s->k[i];
    cmat[i + i * n] = s->c[i];
    iota[i] = 0.0;
  }
  cfge_mass(&b, &(rths_cfg_mass){{NULL, mass, n * n}});
  cfge_k_lin(&b, &(rths_cfg_k_lin){{NULL, kmat, n * n}});
  cfge_c_given(&b, &(rths_cfg_c_given){{NULL, cmat, n * n}});
  cfge_iota(&b, &(rths_cfg_iota){{NULL, iota, n}});
  for (uint32_t i = 0; i < n; ++i) {
    rths_cfg_load ld;
    rths_cfg_load_default(&ld);
    ld.kind = RTHS_CFG_LOAD_KIND_SINE_TRAIN;
    ld.dof = i;
    ld.amplitude = i == 0 ? s->load_amp : s->load_amp2;
    ld.v.sine_train.period = s->load_period * (i == 0 ? 1.0 : 1.6);
    ld.v.sine_train.cycles = s->load_cycles;
    cfge_load(&b, &ld);
  }
  for (uint32_t k = 0; k < n; ++k) {
    rths_cfg_exp_act act;
    rths_cfg_exp_act_default(&act);
    act.dof_i = -1;
    act.dof_j = (int32_t)k;
    act.k_est = s->k_est[k];
    cfge_exp_act(&b, k, &act);
  }
  rths_cfg_integrator integ;
  rths_cfg_integrator_default(&integ);
  integ.kind = RTHS_CFG_INTEGRATOR_CR;
  cfge_integrator(&b, &integ);
  for (uint32_t k = 0; k < n; ++k) {
    rths_cfg_comp comp;
    rths_cfg_comp_default(&comp);
    comp.kind = (k == 0 && s->lti) ? RTHS_CFG_COMPENSATOR_LTI : RTHS_CFG_COMPENSATOR_NONE;
    cfge_comp(&b, k, &comp);
    rths_cfg_safety safe;
    rths_cfg_safety_default(&safe);
    safe.x_min = -s->stroke;
    safe.x_max = s->stroke;
    safe.v_max = 5.0;
    cfge_safety(&b, k, &safe);
    if (s->setup_disp_scale && k == 0) {
      rths_cfg_act_io io;
      rths_cfg_act_io_default(&io);
      io.disp_scale = 2.0;
      cfge_act_io(&b, k, &io);
    }
  }
  if (s->lti) {
    rths_cfg_lti h;
    rths_cfg_lti_default(&h);
    h.n_stages = 2;
    cfge_lti(&b, 0, &h);
    rths_ctl_lti_casc_config cc;
    rths_ctl_lti_benchmark_sample(&cc, 1.0 / s->rate);
    for (uint32_t g = 0; g < 2; ++g) {
      if (s->lti_missing_stage && g == 1) break;
      const rths_ctl_lti_stage_config *sg = &cc.stage[g];
      rths_cfg_lti_stage r;
      rths_cfg_lti_stage_default(&r);
      r.act = 0;
      r.stage = g;
      r.nx = sg->sys.nx;
      r.nu = sg->sys.nu;
      r.ny = sg->sys.ny;
      for (uint32_t j = 0; j < RTHS_LTI_MAX_IO; ++j) r.src[j] = j < r.nu ? sg->src[j] : 0;
      if (s->lti_reads_later && g == 0) r.src[0] = 2; /* its own output: not an earlier stage */
      r.adc_on = r.dac_on = 1;
      r.adc_q = r.dac_q = sg->adc.q;
      r.adc_lo = r.dac_lo = sg->adc.lo;
      r.adc_hi = r.dac_hi = sg->adc.hi;
      const uint32_t nx = r.nx, nu = r.nu, ny = r.ny;
      r.na = nx * nx;
      r.nb = nx * nu;
      r.nc = ny * nx;
      r.nd = ny * nu;
      r.nl = 0;
      (void)src;
      for (uint32_t q = 0; q < r.na; ++q) A[q] = sg->sys.A[q];
      for (uint32_t q = 0; q < r.nb; ++q) B[q] = sg->sys.B[q];
      for (uint32_t q = 0; q < r.nc; ++q) C[q] = sg->sys.C[q];
      for (uint32_t q = 0; q < r.nd; ++q) D[q] = sg->sys.D[q];
      r.A = (rths_cfg_arr){NULL, A, r.na};
      r.B = (rths_cfg_arr){NULL, B, r.nb};
      r.C = (rths_cfg_arr){NULL, C, r.nc};
      r.D = (rths_cfg_arr){NULL, D, r.nd};
      r.L = (rths_cfg_arr){NULL, NULL, 0};
      cfge_lti_stage(&b, &r);
    }
  }
  if (s->setup) {
    rths_cfg_setup su;
    rths_cfg_setup_default(&su);
    su.n_newton = 4;
    cfge_setup(&b, &su);
    for (uint32_t k = 0; k < 2; ++k) {
      rths_cfg_setup_act sa;
      rths_cfg_setup_act_default(&sa);
      sa.dof = k == 0 ? RTHS_CFG_SETUP_DOF_UX : RTHS_CFG_SETUP_DOF_RZ;
      for (int i = 0; i < 2; ++i) {
        sa.base[i] = k == 0 ? B0[i] : B1[i];
        sa.attach[i] = k == 0 ? A0[i] : A1[i];
      }
      cfge_setup_act(&b, k, &sa);
    }
    if (s->setup_with_mr) {
      rths_cfg_mr mr;
      rths_cfg_mr_default(&mr);
      mr.out_max = 2.0;
      mr.c_e = 1000.0;
      cfge_mr(&b, 1, &mr);
    }
  }
  if (s->ind) {
    static double cexp[2] = {0.0, 0.0};
    rths_cfg_safe_ind si;
    rths_cfg_safe_ind_default(&si);
    si.window = 1.0;
    si.hold = 0.25;
    si.e_min = 1e-3;
    si.c_exp = (rths_cfg_arr){NULL, cexp, n};
    cfge_safe_ind(&b, &si);
  }
  rths_cfg_safety_global sg;
  rths_cfg_safety_global_default(&sg);
  sg.v_hold = 0.05;
  cfge_safety_global(&b, &sg);
  return bb_finish(&b);
}

/* ---- toy labs --------------------------------------------------------------------- */

#define MAXD 256
static double hist[RTHS_MAX_ACT][MAXD];
static uint32_t hpos, delay_ticks = 1;
static double k_e[2];
static double lab_alpha = 1.0;  /* 1: the reading is the command; < 1: a first-order lag */
static double lab_x[RTHS_MAX_ACT];
static rths_ctl_setup lab_geom; /* the lab's own kinematics (exact, 12 Newton steps) */
static int lab_setup;

/* measured = the command of delay_ticks ago; specimen: k_e q (through J^-T in a setup) */
static void lab_tick(void) {
  rths_exec_tick(&X, &in, &out);
  const uint32_t n = X.slot[atomic_load(&X.active)].n_act;
  for (uint32_t k = 0; k < n; ++k) hist[k][hpos % MAXD] = out.cmd_disp[k];
  for (uint32_t k = 0; k < n; ++k) {
    const double u = hist[k][(hpos + MAXD + 1 - delay_ticks) % MAXD];
    lab_x[k] += lab_alpha * (u - lab_x[k]);
    in.disp[k] = lab_x[k];
  }
  hpos++;
  if (lab_setup) {
    double q[3], Q[3], f[3];
    (void)rths_ctl_setup_forward(&lab_geom, in.disp, q);
    Q[0] = k_e[0] * q[0];
    Q[1] = k_e[1] * q[1];
    assert_ok(rths_ctl_setup_act_forces(&lab_geom, q, Q, f));
    in.force[0] = f[0];
    in.force[1] = f[1];
  } else {
    for (uint32_t k = 0; k < n; ++k) in.force[k] = k_e[k] * in.disp[k];
  }
}

static rths_status cmd(rths_cmd c) {
  const uint32_t s = rths_exec_post(&X, c);
  assert_true(s != 0);
  lab_tick();
  rths_status r = RTHS_E_NULL;
  assert_true(rths_exec_result(&X, s, &r));
  return r;
}

static void load(const spec *s) {
  assert_ok(rths_exec_init(&X));
  memset(&in, 0, sizeof in);
  memset(hist, 0, sizeof hist);
  memset(lab_x, 0, sizeof lab_x);
  hpos = 0;
  k_e[0] = s->k_est[0];
  k_e[1] = s->k_est[1];
  lab_setup = s->setup;
  if (s->setup) {
    rths_ctl_setup_config g = {0};
    g.n = 2;
    g.dof[0] = RTHS_CTL_SETUP_UX;
    g.dof[1] = RTHS_CTL_SETUP_RZ;
    memcpy(g.act[0].base, B0, sizeof B0);
    memcpy(g.act[0].attach, A0, sizeof A0);
    memcpy(g.act[1].base, B1, sizeof B1);
    memcpy(g.act[1].attach, A1, sizeof A1);
    g.n_newton = 12;
    assert_ok(rths_ctl_setup_configure(&lab_geom, &g, NULL));
  }
  const uint32_t len = build(s);
  assert_true(len > 0);
  const rths_status st = rths_exec_stage_blob(&X, blob, len);
  if (st != RTHS_OK) print_error("stage: %s (%s)\n", rths_status_str(st), rths_exec_stage_why(&X));
  assert_ok(st);
  assert_ok(cmd(RTHS_CMD_LOAD));
  assert_ok(cmd(RTHS_CMD_ARM));
  for (int k = 0; k < 100000; ++k) {
    const uint32_t q = rths_exec_post(&X, RTHS_CMD_START);
    lab_tick();
    rths_status r;
    assert_true(rths_exec_result(&X, q, &r));
    if (r == RTHS_OK) return;
  }
  fail_msg("START never accepted");
}

static int next_sample(void) { return rths_telem_pop(rths_exec_telem(&X), &samp); }

/* ---- LTI -------------------------------------------------------------------------- */

static void test_lti_cascade_in_the_tick_is_the_library(void **st) {
  (void)st;
  spec s;
  spec_default(&s);
  s.lti = 1;
  s.k_est[0] = 0.0;                  /* a free actuator (no specimen force) */
  lab_alpha = 1.0 - exp(-1.0 / (4096.0 * 0.01)); /* ... with a 10 ms first-order lag */
  load(&s);
  rths_ctl_lti_casc_config cc;
  rths_ctl_lti_benchmark_sample(&cc, 1.0 / s.rate);
  for (uint32_t g = 0; g < 2; ++g) cc.stage[g].sys.rho_max = 1.000000001; /* as the record's */
  static rths_ctl_lti_casc ref;
  assert_ok(rths_ctl_lti_casc_configure(&ref, &cc, NULL));
  while (next_sample()) {
  }
  uint32_t compared = 0, moved = 0;
  alloc_hook_start();
  for (uint32_t k = 0; k < LONG_TICKS; ++k) {
    const double disp = in.disp[0];
    lab_tick();
    while (next_sample()) {
      if (samp.ch[RTHS_TC_STATE] != RTHS_RUN_RUNNING) continue;
      const double ext[2] = {samp.ch[RTHS_TC_ACT0_TARGET], disp};
      double y = 0.0;
      (void)rths_ctl_lti_casc_step(&ref, ext, &y);
      if (y != samp.ch[RTHS_TC_ACT0_CMD]) {
        print_error("tick %u: exec %.17g, library %.17g\n", k, samp.ch[RTHS_TC_ACT0_CMD], y);
        fail();
      }
      compared++;
      if (fabs(y) > 1e-4) moved++;
    }
  }
  const size_t allocs = alloc_hook_stop();
  lab_alpha = 1.0;
  if (alloc_hook_available()) assert_int_equal(allocs, 0);
  assert_int_equal(compared, LONG_TICKS);
  assert_true(moved > LONG_TICKS / 4); /* the sine load drives the node */
  rths_exec_status es;
  rths_exec_get_status(&X, &es);
  assert_int_equal(es.state, RTHS_RUN_RUNNING);
}

/* ---- setup ------------------------------------------------------------------------ */

/* Two coordinates (ux, rz) of a node driven by two actuators (at the node and 0.6 m above
 * it on the coupler); the lab reads back last tick's strokes and returns J^-T K_e q.
 * With explicit CR and the measurement of u_{i+1} correcting step i+1 this hybrid loop
 * is the numerical structure K_n + K_e exactly: the same run with K_e numerical gives
 * the same response to rounding. */
static void setup_spec(spec *s) {
  spec_default(s);
  s->n_act = 2;
  s->setup = 1;
  s->m[1] = 500.0;
  s->c[1] = 2 * 0.02 * sqrt(4e5 * 500.0);
  s->load_amp = 4e3;   /* ~10 mm */
  s->load_amp2 = 2.2e4; /* N m: ~3 degrees */
  s->load_period = 1.0; /* below both modes (3.2 and 4.5 Hz) */
  s->stroke = 0.2;
}

#define SETUP_TICKS 16384u
static double mon_h[SETUP_TICKS][2], cmd_h[SETUP_TICKS][2], pose_h[SETUP_TICKS][2];

static uint32_t record(uint32_t ticks, int setup) {
  uint32_t n = 0;
  while (next_sample()) {
  }
  for (uint32_t k = 0; k < ticks; ++k) {
    lab_tick();
    while (next_sample()) {
      if (samp.ch[RTHS_TC_STATE] != RTHS_RUN_RUNNING || n >= SETUP_TICKS) continue;
      mon_h[n][0] = samp.ch[RTHS_TC_MON0];
      mon_h[n][1] = samp.ch[RTHS_TC_MON0 + 1];
      cmd_h[n][0] = samp.ch[RTHS_TC_ACT0_CMD];
      cmd_h[n][1] = samp.ch[RTHS_TC_ACT0_CMD + RTHS_TC_ACT_STRIDE];
      pose_h[n][0] = setup ? samp.ch[RTHS_TC_SETUP_UX] : 0.0;
      pose_h[n][1] = setup ? samp.ch[RTHS_TC_SETUP_RZ] : 0.0;
      n++;
    }
  }
  return n;
}

static void test_setup_strokes_pose_and_forces(void **st) {
  (void)st;
  spec s;
  setup_spec(&s);
  load(&s);
  alloc_hook_start();
  const uint32_t n = record(SETUP_TICKS, 1);
  const size_t allocs = alloc_hook_stop();
  if (alloc_hook_available()) assert_int_equal(allocs, 0);
  rths_exec_status es;
  rths_exec_get_status(&X, &es);
  if (es.state != RTHS_RUN_RUNNING) print_error("state %u fault %u\n", es.state, es.fault);
  assert_int_equal(es.state, RTHS_RUN_RUNNING);
  assert_true(n > SETUP_TICKS - 8);
  double max_rz = 0.0, max_ux = 0.0, e_pose = 0.0, e_stroke = 0.0;
  for (uint32_t j = 2; j + 1 < n; ++j) {
    /* the strokes sent at row j: the exact inverse of the DOF targets u_{j+1} (= mon of
     * row j + 1, explicit CR); the pose at row j: the forward kinematics of the strokes
     * read back (last tick's command) = u_j */
    double sk[2];
    rths_ctl_setup_inverse(&lab_geom, mon_h[j + 1], sk, NULL);
    e_stroke = fmax(e_stroke, fmax(fabs(sk[0] - cmd_h[j][0]), fabs(sk[1] - cmd_h[j][1])));
    e_pose = fmax(e_pose, fmax(fabs(pose_h[j][0] - mon_h[j][0]), fabs(pose_h[j][1] - mon_h[j][1])));
    max_ux = fmax(max_ux, fabs(mon_h[j][0]));
    max_rz = fmax(max_rz, fabs(mon_h[j][1]));
  }
  static double hy[SETUP_TICKS][2];
  memcpy(hy, mon_h, sizeof hy);
  /* the same structure with K_e numerical (k_est 0 so that K_IP is the same) */
  spec r;
  setup_spec(&r);
  r.setup = 0;
  r.k[0] += r.k_est[0];
  r.k[1] += r.k_est[1];
  r.k_est[0] = r.k_est[1] = 0.0;
  load(&r);
  lab_setup = 0;
  k_e[0] = k_e[1] = 0.0;
  const uint32_t n2 = record(SETUP_TICKS, 0);
  double e_ref = 0.0, peak = 0.0;
  for (uint32_t j = 0; j < n && j < n2; ++j)
    for (int i = 0; i < 2; ++i) {
      e_ref = fmax(e_ref, fabs(hy[j][i] - mon_h[j][i]) / (i == 0 ? max_ux : max_rz));
      peak = fmax(peak, fabs(mon_h[j][i]));
    }
  print_message("# setup: max ux %.2f mm, rz %.2f deg; stroke vs inverse %.2g m, pose vs u %.2g, "
                "hybrid vs numerical K_n + K_e %.2g (relative)\n",
                1e3 * max_ux, max_rz * 180 / RTHS_PI, e_stroke, e_pose, e_ref);
  assert_true(max_rz > 2.0 * RTHS_PI / 180); /* beyond the small-angle range */
  assert_true(e_stroke < 1e-15);
  assert_true(e_pose < 1e-13);
  assert_true(e_ref < 1e-9);
}

/* ---- indicator -------------------------------------------------------------------- */

/* SDOF m = 1000 kg, k_n = 3e5, k_e = 1e5 N/m, c 2 % on k_n + k_e, one force cycle at
 * resonance then free, a pure delay of d ticks (the SDOF theory's critical delay: 8.03 ms
 * = 33 ticks at 4096 Hz, docs/control.md 13).  The library indicator fed the same
 * streams (the reading against the previous tick's uncompensated target, v^T C v of the
 * previous step) gives the telemetered ratio. */
static void run_delay(uint32_t d, uint32_t ticks, rths_exec_status *es, double *max_disp, double *ratio_max,
                      double *ratio_err) {
  spec s;
  spec_default(&s);
  s.ind = 1;
  s.load_cycles = 1.0;
  delay_ticks = d;
  load(&s);
  static rths_safe_ind ref;
  const rths_exec_slot *sl = &X.slot[atomic_load(&X.active)];
  assert_ok(rths_safe_ind_configure(&ref, &sl->ind_cfg, NULL));
  *max_disp = *ratio_max = *ratio_err = 0.0;
  double desired = 0.0;
  while (next_sample()) {
  }
  for (uint32_t k = 0; k < ticks; ++k) {
    const double xm = in.disp[0], f = in.force[0], p = sl->p_diss;
    const int fed = X.started && X.state == RTHS_RUN_RUNNING && !X.safe.tripped;
    lab_tick();
    if (fed) (void)rths_safe_ind_update(&ref, &desired, &xm, &f, p);
    while (next_sample()) {
      if (samp.ch[RTHS_TC_STATE] != RTHS_RUN_RUNNING) continue;
      *max_disp = fmax(*max_disp, fabs(xm));
      const double r = samp.ch[RTHS_TC_IND_RATIO];
      *ratio_max = fmax(*ratio_max, r);
      if (ref.filled == ref.cfg.window) *ratio_err = fmax(*ratio_err, fabs(r - ref.rho));
      desired = samp.ch[RTHS_TC_ACT0_TARGET];
    }
  }
  rths_exec_get_status(&X, es);
  delay_ticks = 1;
}

static void test_indicator_holds_beyond_the_critical_delay(void **st) {
  (void)st;
  rths_exec_status es;
  double xmax, rmax, rerr;
  run_delay(50, 40960, &es, &xmax, &rmax, &rerr); /* 12.2 ms = 1.5 x critical */
  print_message("# indicator, 12.2 ms: state %u fault %u at %.3f s, max |x_m| %.2f mm, telemetry vs "
                "library %.2g\n", es.state, es.fault, (double)es.fault_tick / 4096.0, 1e3 * xmax, rerr);
  assert_int_equal(es.state, RTHS_RUN_HOLD);
  assert_int_equal(es.fault, RTHS_SAFE_ENERGY);
  assert_true(xmax < 0.2 * 0.05); /* far from the 50 mm stroke limit */
  assert_true(rerr < 1e-9);
  run_delay(16, 81920, &es, &xmax, &rmax, &rerr); /* 3.9 ms = 0.5 x critical: never */
  print_message("# indicator, 3.9 ms: state %u, ratio max %.3f, telemetry vs library %.2g\n", es.state,
                rmax, rerr);
  assert_int_equal(es.state, RTHS_RUN_RUNNING);
  assert_int_equal(es.fault, 0);
  assert_true(rmax < 1.0);
  assert_true(rerr < 1e-9);
}

/* ---- staging ---------------------------------------------------------------------- */

static void expect_reject(const spec *s, rths_status code, const char *key) {
  assert_ok(rths_exec_init(&X));
  const uint32_t len = build(s);
  const rths_status st = rths_exec_stage_blob(&X, blob, len);
  int32_t idx = -9;
  const char *k = rths_exec_stage_key(&X, &idx);
  if (st != code || !k || strcmp(k, key) != 0)
    print_error("got %s key %s (%s), want %s key %s\n", rths_status_str(st), k ? k : "-",
                rths_exec_stage_why(&X) ? rths_exec_stage_why(&X) : "", rths_status_str(code), key);
  assert_int_equal(st, code);
  assert_string_equal(k, key);
}

static void test_staging_refuses(void **st) {
  (void)st;
  spec s;
  spec_default(&s);
  s.lti = 1;
  s.lti_missing_stage = 1;
  expect_reject(&s, RTHS_E_CTL_PARAM, "actuator[].lti.stage");
  spec_default(&s);
  s.lti = 1;
  s.lti_reads_later = 1;
  expect_reject(&s, RTHS_E_CTL_PARAM, "actuator[].lti.stage");
  spec_default(&s);
  s.n_act = 2;
  s.setup = 1;
  s.setup_with_mr = 1;
  expect_reject(&s, RTHS_E_CTL_PARAM, "actuator[].setup");
  spec_default(&s);
  s.n_act = 2;
  s.setup = 1;
  s.setup_disp_scale = 1;
  expect_reject(&s, RTHS_E_CTL_PARAM, "actuator[].disp_scale");
}


/* ---- telemetry subset ------------------------------------------------------------------ */

/* The channels a configuration publishes (rths_exec_telem_select) include those of its
 * parts: lti.sat with an LTI compensator, the pose coordinates of a setup, the indicator's
 * three; none of them without. */
static int selected(const char *name) {
  uint16_t idx[RTHS_TELEM_CHANNELS];
  const uint32_t n = rths_exec_telem_select(&X, idx, RTHS_TELEM_CHANNELS);
  for (uint32_t k = 0; k < n; ++k)
    if (strcmp(rths_telem_name(idx[k]), name) == 0) return 1;
  return 0;
}

static void test_telemetry_subset_names_the_parts(void **st) {
  (void)st;
  spec s;
  spec_default(&s);
  load(&s);
  assert_false(selected("lti.sat"));
  assert_false(selected("ind.ratio"));
  assert_false(selected("setup.ux"));
  spec_default(&s);
  s.lti = 1;
  s.ind = 1;
  load(&s);
  assert_true(selected("lti.sat"));
  assert_true(selected("ind.ratio") && selected("ind.e_inj") && selected("ind.e_diss"));
  setup_spec(&s);
  load(&s);
  assert_true(selected("setup.ux") && selected("setup.rz"));
  assert_false(selected("setup.uy"));
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_lti_cascade_in_the_tick_is_the_library),
      cmocka_unit_test(test_setup_strokes_pose_and_forces),
      cmocka_unit_test(test_indicator_holds_beyond_the_critical_delay),
      cmocka_unit_test(test_staging_refuses),
      cmocka_unit_test(test_telemetry_subset_names_the_parts),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
