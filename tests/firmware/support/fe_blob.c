/* fe_blob.c -- see fe_blob.h. */
#include "fe_blob.h"

#include <string.h>

#include "blob_build.h"
#include "cfg_enc_gen.h"

void fe_blob_opts_default(fe_blob_opts *o) {
  memset(o, 0, sizeof *o);
  o->rate_hz = 1024.0;
  o->duration_s = 10.0;
  o->n_sub = 1;
  o->integrator = RTHS_CFG_INTEGRATOR_KR_ALPHA;
  o->rho_inf = 0.8;
  o->weighting = RTHS_CFG_FE_WEIGHTING_DISPLACEMENT;
  o->stroke = 0.5;
  o->v_max = 5.0;
}

/* Counts over a capacity (the fuzz target's) are written as they are: a list gets that many
 * records (past the description's arrays the last entry repeats), an array field keeps its
 * count with the values that exist, so the firmware sees the over-capacity description. */
#define CL(i, cap) ((i) < (cap) ? (i) : (cap) - 1u)

uint32_t fe_blob_build(const rths_fe_desc *d, const fe_blob_opts *o, uint8_t *buf, uint32_t cap) {
  blob_builder b;
  bb_init(&b, buf, cap);
  static double init[RTHS_MAX_ACT + 1];
  rths_cfg_run run;
  rths_cfg_run_default(&run);
  run.rate_hz = o->rate_hz;
  run.n_sub = o->n_sub;
  run.duration_s = o->duration_s;
  run.arm_velocity = 0.05;
  run.n_act = d->n_act > 0 ? d->n_act : 1;
  run.init_cmd = (rths_cfg_arr){NULL, init, run.n_act < RTHS_MAX_ACT + 1u ? run.n_act : RTHS_MAX_ACT + 1u};
  cfge_run(&b, &run);
  rths_cfg_fe_model fm;
  rths_cfg_fe_model_default(&fm);
  fm.n_nodes = d->n_nodes;
  fm.alpha_m = d->alpha_m;
  fm.beta_k_init = d->beta_k_init;
  fm.ordering = (rths_cfg_enum_fe_order)d->order;
  fm.weighting = (rths_cfg_enum_fe_weighting)o->weighting;
  fm.commit = (rths_cfg_enum_fe_commit)o->commit;
  fm.solver = (rths_cfg_enum_fe_solver)o->solver;
  fm.start = (rths_cfg_enum_fe_start)o->start;
  cfge_fe_model(&b, &fm);
  for (uint32_t n_ = 0; n_ < d->n_nodes; ++n_) {
    const uint32_t i = CL(n_, RTHS_FE_MAX_NODES);
    rths_cfg_fe_node n = {d->xy[2 * i], d->xy[2 * i + 1], d->fix[i], d->mass[3 * i],
                          d->mass[3 * i + 1], d->mass[3 * i + 2]};
    cfge_fe_node(&b, &n);
  }
  for (uint32_t n_ = 0; n_ < d->n_mpc; ++n_) {
    const uint32_t i = CL(n_, RTHS_FE_MAX_MPC);
    rths_cfg_fe_mpc m = {(rths_cfg_enum_fe_mpc)d->mpc[i].kind, d->mpc[i].retained,
                         d->mpc[i].constrained, d->mpc[i].dofs};
    cfge_fe_mpc(&b, &m);
  }
  for (uint32_t n_ = 0; n_ < d->n_mats; ++n_) {
    const uint32_t i = CL(n_, RTHS_FE_MAX_MATS);
    const uint32_t np = rths_mat_n_params(d->mats[i].type);
    rths_cfg_fe_material m = {(rths_cfg_enum_fe_mat)d->mats[i].type, np,
                              {NULL, d->mats[i].p, np}};
    cfge_fe_material(&b, &m);
  }
  for (uint32_t n_ = 0; n_ < d->n_secs; ++n_) {
    const uint32_t i = CL(n_, RTHS_FE_MAX_SECS);
    rths_cfg_fe_section s = {(d->secs[i].flags & RTHS_SEC_NO_CENTROID) ? 1u : 0u,
                             d->secs[i].first_part, d->secs[i].n_parts};
    cfge_fe_section(&b, &s);
  }
  for (uint32_t n_ = 0; n_ < d->n_parts; ++n_) {
    const rths_fe_sec_part *p = &d->parts[CL(n_, RTHS_FE_MAX_SEC_PARTS)];
    rths_cfg_fe_part q;
    q.kind = (rths_cfg_enum_fe_part)p->kind;
    q.material = p->mat;
    q.n1 = p->n1;
    q.n2 = p->n2;
    q.area = p->area;
    for (int k = 0; k < 8; ++k) q.v[k] = p->v[k];
    cfge_fe_part(&b, &q);
  }
  for (uint32_t n_ = 0; n_ < d->n_elems; ++n_) {
    const rths_fe_elem_rec *e = &d->elems[CL(n_, RTHS_FE_MAX_ELEMS)];
    rths_cfg_fe_element E;
    rths_cfg_fe_element_default(&E);
    E.type = (rths_cfg_enum_fe_elem)e->d.type;
    E.node_i = e->node_i;
    E.node_j = e->node_j;
    E.transf = (rths_cfg_enum_fe_transf)e->d.transf;
    E.integ = (rths_cfg_enum_fe_integ)e->d.integ;
    E.n_ip = e->d.n_ip;
    E.section = e->d.sec;
    E.n_dir = e->d.n_dir;
    for (int k = 0; k < 3; ++k) {
      E.dir[k] = e->d.dir[k];
      E.mat[k] = e->d.mat[k];
    }
    E.flags = e->d.flags;
    E.max_iter = e->d.max_iter;
    E.A = e->d.A;
    E.E = e->d.E;
    E.I = e->d.I;
    for (int k = 0; k < 4; ++k) E.orient[k] = e->d.orient[k];
    E.shear_dist = e->d.shear_dist;
    E.tol = e->d.tol;
    cfge_fe_element(&b, &E);
  }
  for (uint32_t n_ = 0; n_ < d->n_series; ++n_) {
    const rths_fe_series *s = &d->series[CL(n_, RTHS_FE_MAX_SERIES)];
    const uint32_t off = s->offset < RTHS_FE_MAX_SAMPLES ? s->offset : RTHS_FE_MAX_SAMPLES;
    const uint32_t cnt = s->count < RTHS_FE_MAX_SAMPLES - off ? s->count : RTHS_FE_MAX_SAMPLES - off;
    rths_cfg_fe_series S = {(rths_cfg_enum_fe_series)s->kind, s->factor, s->t_start, s->dt,
                            s->period, s->t_end, s->shift, s->count,
                            {NULL, d->samples + off, cnt}};
    cfge_fe_series(&b, &S);
  }
  for (uint32_t n_ = 0; n_ < d->n_excite; ++n_) {
    const uint32_t i = CL(n_, RTHS_FE_MAX_EXCITE);
    rths_cfg_fe_excite X = {d->excite[i].dir, d->excite[i].series, d->excite[i].factor};
    cfge_fe_excite(&b, &X);
  }
  for (uint32_t n_ = 0; n_ < d->n_patterns; ++n_) {
    const uint32_t i = CL(n_, RTHS_FE_MAX_PATTERNS);
    rths_cfg_fe_pattern P = {d->patterns[i].series, d->patterns[i].n_loads};
    cfge_fe_pattern(&b, &P);
  }
  for (uint32_t n_ = 0; n_ < d->n_loads; ++n_) {
    const uint32_t i = CL(n_, RTHS_FE_MAX_NODAL_LOADS);
    rths_cfg_fe_load L = {d->loads[i].node, d->loads[i].f[0], d->loads[i].f[1], d->loads[i].f[2]};
    cfge_fe_load(&b, &L);
  }
  for (uint32_t n_ = 0; n_ < d->n_rec; ++n_) {
    const uint32_t i = CL(n_, RTHS_FE_MAX_RECORDERS);
    rths_cfg_fe_recorder R = {(rths_cfg_enum_fe_rec)d->rec[i].kind, d->rec[i].index,
                              d->rec[i].comp, d->rec[i].ip};
    cfge_fe_recorder(&b, &R);
  }
  static double nodes[RTHS_FE_MAX_ACT_TERMS], comps[RTHS_FE_MAX_ACT_TERMS];
  for (uint32_t k = 0; k < d->n_act && k <= RTHS_MAX_ACT; ++k) {
    const rths_fe_act *a = &d->act[CL(k, RTHS_MAX_ACT)];
    const uint32_t nt = a->n_terms < RTHS_FE_MAX_ACT_TERMS ? a->n_terms : RTHS_FE_MAX_ACT_TERMS;
    for (uint32_t t = 0; t < nt; ++t) {
      nodes[t] = a->node[t];
      comps[t] = a->comp[t];
    }
    rths_cfg_fe_act A = {a->n_terms, {NULL, nodes, nt}, {NULL, comps, nt},
                         {NULL, a->w, nt}, a->k_est, a->c_est, a->force_scale};
    cfge_fe_act(&b, k, &A);
  }
  rths_cfg_integrator integ;
  rths_cfg_integrator_default(&integ);
  integ.kind = (rths_cfg_enum_integrator)o->integrator;
  integ.rho_inf = o->rho_inf;
  cfge_integrator(&b, &integ);
  for (uint32_t k = 0; k < run.n_act; ++k) {
    rths_cfg_safety safe;
    rths_cfg_safety_default(&safe);
    safe.x_min = -o->stroke;
    safe.x_max = o->stroke;
    safe.v_max = o->v_max;
    cfge_safety(&b, k, &safe);
  }
  rths_cfg_safety_global sg;
  rths_cfg_safety_global_default(&sg);
  sg.v_hold = 0.05;
  sg.overrun_budget = 1000000000u;
  cfge_safety_global(&b, &sg);
  return bb_finish(&b);
}
