#include "cfg_build.h"

#include <string.h>

#include "blob_build.h"
#include "cfg_enc_gen.h"

void cfg_default(cfg_spec *c) {
  memset(c, 0, sizeof *c);
  c->n = 3;
  c->m = 1000.0;
  c->k = 1.0e6;
  c->zeta = 0.05;
  c->rate = 4096.0;
  c->n_sub = 1;
  c->duration = 10.0;
  c->integrator = 3;
  c->rho_inf = 0.75;
  c->comp = 2;
  c->tau = 0.01;
  c->k_spec = 1.0e6;
  c->load_amp = 1000.0;
  c->load_period = 0.5;
  c->stroke = 0.2;
  c->v_max = 2.0;
}

uint32_t cfg_build(const cfg_spec *c, uint8_t *buf, uint32_t cap) {
  static double mat[256 * 256], iota[256], init[1];
  blob_builder b;
  if (cap < 1024) return 0;
  bb_init(&b, buf, cap);
  const uint32_t n = c->n;

  rths_cfg_run run;
  rths_cfg_run_default(&run);
  run.rate_hz = c->rate;
  run.n_sub = c->n_sub;
  run.duration_s = c->duration;
  run.arm_velocity = 0.05;
  run.n_act = 1;
  init[0] = 0.0;
  run.init_cmd = (rths_cfg_arr){NULL, init, 1};
  cfge_run(&b, &run);

  static double mon_dofs[3];
  mon_dofs[0] = 0;
  mon_dofs[1] = n > 1 ? 1 : 0;
  mon_dofs[2] = n - 1;
  rths_cfg_monitor mon = {3, {NULL, mon_dofs, 3}};
  cfge_monitor(&b, &mon);

  rths_cfg_model model;
  rths_cfg_model_default(&model);
  model.n = n;
  model.damping = c->zeta > 0 && n > 1 ? RTHS_CFG_DAMPING_RAYLEIGH : RTHS_CFG_DAMPING_NONE;
  model.zeta = c->zeta;
  model.mode_a = 1;
  model.mode_b = n > 1 ? 2 : 1;
  cfge_model(&b, &model);

  memset(mat, 0, sizeof(double) * n * n);
  for (uint32_t i = 0; i < n; ++i) mat[i + i * n] = c->m;
  rths_cfg_mass mass = {{NULL, mat, n * n}};
  cfge_mass(&b, &mass);
  for (uint32_t i = 0; i < n; ++i) iota[i] = 1.0;
  rths_cfg_iota io = {{NULL, iota, n}};
  cfge_iota(&b, &io);

  /* stories 2..n numerical (story 1 is the experimental specimen) */
  for (uint32_t s = 1; s < n; ++s) {
    rths_cfg_element e;
    rths_cfg_element_default(&e);
    e.dof_i = (int32_t)s - 1;
    e.dof_j = (int32_t)s;
    if (c->with_bw && s == 1) {
      e.type = RTHS_CFG_ELEMENT_TYPE_BOUCWEN;
      e.v.boucwen = (rths_cfg_element_boucwen){.alpha = 0.1, .k0 = c->k, .n = 1, .gamma = 50,
                                               .beta = 50, .a0 = 1, .tol = 1e-12, .max_iter = 50};
    } else {
      e.type = RTHS_CFG_ELEMENT_TYPE_LINEAR;
      e.v.linear = (rths_cfg_element_linear){.k = c->k, .c = 0.0};
    }
    cfge_element(&b, &e);
  }
  rths_cfg_load ld;
  rths_cfg_load_default(&ld);
  ld.kind = RTHS_CFG_LOAD_KIND_SINE_TRAIN;
  ld.dof = n - 1;
  ld.amplitude = c->load_amp;
  ld.t0 = 0;
  ld.v.sine_train.period = c->load_period;
  ld.v.sine_train.cycles = 1e9;
  cfge_load(&b, &ld);

  rths_cfg_exp_act act;
  rths_cfg_exp_act_default(&act);
  act.dof_i = -1;
  act.dof_j = 0;
  act.k_est = c->k_spec;
  cfge_exp_act(&b, 0, &act);

  rths_cfg_integrator integ;
  rths_cfg_integrator_default(&integ);
  integ.kind = (rths_cfg_enum_integrator)c->integrator;
  integ.rho_inf = c->rho_inf;
  cfge_integrator(&b, &integ);

  rths_cfg_shaping shp;
  rths_cfg_shaping_default(&shp);
  cfge_shaping(&b, &shp);

  rths_cfg_comp comp;
  rths_cfg_comp_default(&comp);
  comp.kind = (rths_cfg_enum_compensator)c->comp;
  comp.tau = c->tau;
  comp.alpha = 2;
  cfge_comp(&b, 0, &comp);
  if (c->comp == 5) {
    const double d = c->tau;
    rths_cfg_ats ats;
    rths_cfg_ats_default(&ats);
    ats.a_init[0] = 1;
    ats.a_init[1] = d;
    ats.a_init[2] = d * d / 2;
    const double lo[3] = {0.7, 0, 0}, hi[3] = {1.3, 0.08, 0.0032};
    for (int i = 0; i < 3; ++i) {
      ats.a_min[i] = lo[i];
      ats.a_max[i] = hi[i];
    }
    cfge_ats(&b, 0, &ats);
  }
  if (c->with_iff) {
    rths_cfg_iff iff;
    rths_cfg_iff_default(&iff);
    iff.kind = RTHS_CFG_IFF_KIND_DRIFT_FREE;
    iff.m = -2.0;
    iff.c_tot = 5000.0;
    iff.gamma = 0.5;
    iff.omega_s = 20.0;
    iff.omega_q = 2.5;
    iff.source = RTHS_CFG_IFF_SOURCE_MEASURED;
    cfge_iff(&b, 0, &iff);
  }
  if (c->with_mr) {
    rths_cfg_mr mr;
    rths_cfg_mr_default(&mr);
    mr.kind = RTHS_CFG_MR_KIND_BANG_BANG;
    mr.out_max = 2.0;
    mr.out_safe = 0.0;
    mr.c_e = c->with_iff ? -1.0 : 2500.0;
    cfge_mr(&b, 0, &mr);
  }
  rths_cfg_safety safe;
  rths_cfg_safety_default(&safe);
  safe.x_min = -c->stroke;
  safe.x_max = c->stroke;
  safe.v_max = c->v_max;
  safe.i_max = 2.0;
  cfge_safety(&b, 0, &safe);
  rths_cfg_safety_global sg;
  rths_cfg_safety_global_default(&sg);
  sg.v_hold = 0.05;
  sg.overrun_budget = 1000000000u;
  cfge_safety_global(&b, &sg);
  return bb_finish(&b);
}
