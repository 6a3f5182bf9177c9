/* fe_capi.c -- test-only C API over the FE model and its integration step, for Python
 * (ctypes: tests/fe/fe_model_ctypes.py): build an rths_fe_desc record by record, prepare,
 * run N steps (numerical substructure alone, or with "virtual specimens": linear springs
 * k_spec at the actuators, measured exactly at the commanded displacement), read the
 * recorders.  One model at a time (static storage).  Not part of the firmware. */
#include <stdint.h>
#include <string.h>
#include <time.h>

#include "rths/exec_fe.h"
#include "rths/fe_model.h"

static rths_fe_desc D;
static rths_fe_model M;
static rths_int_sp SP;
static rths_integrator DN;
static rths_exec_fe X;
static rths_fe_error E;
static uint32_t bad_eq;

void fe_reset(void);
int fe_node(double x, double y, int fix, double mx, double my, double mr);
int fe_mpc(int kind, int r, int c, int dofs);
int fe_mat(int type, int np, const double *p);
int fe_section(int flags);
int fe_part(int kind, int mat, int n1, int n2, double area, const double *v, int nv);
int fe_elem(int ni, int nj, int type, int transf, int integ, int n_ip, int sec, int n_dir,
            const int *dir, const int *mat, int flags, int max_iter, double A, double Em,
            double I, const double *orient, double shear_dist, double tol);
void fe_rayleigh(double am, double bk);
int fe_series(int kind, double factor, double t_start, double dt, double period, double t_end,
              double shift, const double *values, int count);
int fe_excite(int dir, int series, double factor);
int fe_pattern(int series);
int fe_load(int node, double fx, double fy, double mz);
int fe_recorder(int kind, int index, int comp, int ip);
int fe_actuator(int n_terms, const int *node, const int *comp, const double *w, double k_est,
                double c_est, double scale);
void fe_order(int order);
int fe_prepare(int kind, double dt, double rho, double gamma, int weighting, int commit,
               int solver, int start);
const char *fe_err_field(void);
int fe_err_index(void);
const char *fe_err_why(void);
unsigned fe_bad_eq(void);
int fe_info(unsigned *n_eq, unsigned *solver, double *dense_us, double *sparse_us,
            unsigned long long *factor_nnz, unsigned *n_nl, const char **why);
int fe_eq(int node, int comp);
int fe_run(int steps, const double *k_spec, double *rec, double *u_out, double *ns_out);
int fe_run_forces(int steps, const double *f, double *rec, double *u_out);
unsigned long long fe_sizeof_model(void);
int fe_a0(double *out);

void fe_reset(void) {
  rths_fe_desc_init(&D);
  memset(&E, 0, sizeof E);
}

int fe_node(double x, double y, int fix, double mx, double my, double mr) {
  const uint32_t i = D.n_nodes;
  if (i >= RTHS_FE_MAX_NODES) { D.n_nodes = RTHS_FE_MAX_NODES + 1; return -1; }
  D.xy[2 * i] = x;
  D.xy[2 * i + 1] = y;
  D.fix[i] = (uint8_t)fix;
  D.mass[3 * i] = mx;
  D.mass[3 * i + 1] = my;
  D.mass[3 * i + 2] = mr;
  D.n_nodes++;
  return (int)i;
}

int fe_mpc(int kind, int r, int c, int dofs) {
  if (D.n_mpc >= RTHS_FE_MAX_MPC) return -1;
  rths_fe_mpc *m = &D.mpc[D.n_mpc];
  m->kind = (uint32_t)kind;
  m->retained = (uint32_t)r;
  m->constrained = (uint32_t)c;
  m->dofs = (uint32_t)dofs;
  return (int)D.n_mpc++;
}

int fe_mat(int type, int np, const double *p) {
  if (D.n_mats >= RTHS_FE_MAX_MATS || np > RTHS_MAT_MAX_PARAMS) return -1;
  rths_mat_desc *m = &D.mats[D.n_mats];
  memset(m, 0, sizeof *m);
  m->type = (uint32_t)type;
  for (int k = 0; k < np; ++k) m->p[k] = p[k];
  rths_mat_defaults(m, (uint32_t)np);
  return (int)D.n_mats++;
}

int fe_section(int flags) {
  if (D.n_secs >= RTHS_FE_MAX_SECS) return -1;
  D.secs[D.n_secs].first_part = D.n_parts;
  D.secs[D.n_secs].n_parts = 0;
  D.secs[D.n_secs].flags = (uint32_t)flags;
  return (int)D.n_secs++;
}

int fe_part(int kind, int mat, int n1, int n2, double area, const double *v, int nv) {
  if (D.n_secs == 0 || D.n_parts >= RTHS_FE_MAX_SEC_PARTS || nv > 8) return -1;
  rths_fe_sec_part *p = &D.parts[D.n_parts];
  memset(p, 0, sizeof *p);
  p->kind = (uint32_t)kind;
  p->mat = (uint32_t)mat;
  p->n1 = (uint32_t)n1;
  p->n2 = (uint32_t)n2;
  p->area = area;
  for (int k = 0; k < nv; ++k) p->v[k] = v[k];
  D.secs[D.n_secs - 1].n_parts++;
  return (int)D.n_parts++;
}

int fe_elem(int ni, int nj, int type, int transf, int integ, int n_ip, int sec, int n_dir,
            const int *dir, const int *mat, int flags, int max_iter, double A, double Em,
            double I, const double *orient, double shear_dist, double tol) {
  if (D.n_elems >= RTHS_FE_MAX_ELEMS) { D.n_elems = RTHS_FE_MAX_ELEMS + 1; return -1; }
  rths_fe_elem_rec *r = &D.elems[D.n_elems];
  memset(r, 0, sizeof *r);
  r->node_i = (uint32_t)ni;
  r->node_j = (uint32_t)nj;
  rths_fe_elem_desc *d = &r->d;
  d->type = (uint32_t)type;
  d->transf = (uint32_t)transf;
  d->integ = (uint32_t)integ;
  d->n_ip = (uint32_t)n_ip;
  d->sec = (uint32_t)sec;
  d->n_dir = (uint32_t)n_dir;
  for (int k = 0; k < 3; ++k) {
    d->dir[k] = (dir && k < n_dir) ? (uint32_t)dir[k] : 0u;
    d->mat[k] = (mat && k < (n_dir > 0 ? n_dir : 1)) ? (uint32_t)mat[k] : 0u;
  }
  d->flags = (uint32_t)flags;
  d->max_iter = (uint32_t)max_iter;
  d->A = A;
  d->E = Em;
  d->I = I;
  for (int k = 0; k < 4; ++k) d->orient[k] = orient ? orient[k] : 0.0;
  d->shear_dist = shear_dist;
  d->tol = tol;
  return (int)D.n_elems++;
}

void fe_rayleigh(double am, double bk) {
  D.alpha_m = am;
  D.beta_k_init = bk;
}

int fe_series(int kind, double factor, double t_start, double dt, double period, double t_end,
              double shift, const double *values, int count) {
  if (D.n_series >= RTHS_FE_MAX_SERIES) return -1;
  rths_fe_series *s = &D.series[D.n_series];
  memset(s, 0, sizeof *s);
  s->kind = (uint32_t)kind;
  s->factor = factor;
  s->t_start = t_start;
  s->dt = dt;
  s->period = period;
  s->t_end = t_end;
  s->shift = shift;
  if (values && count > 0) {
    if (D.n_samples + (uint32_t)count > RTHS_FE_MAX_SAMPLES) return -1;
    s->offset = D.n_samples;
    s->count = (uint32_t)count;
    memcpy(D.samples + D.n_samples, values, sizeof(double) * (size_t)count);
    D.n_samples += (uint32_t)count;
  }
  return (int)D.n_series++;
}

int fe_excite(int dir, int series, double factor) {
  if (D.n_excite >= RTHS_FE_MAX_EXCITE) return -1;
  D.excite[D.n_excite].dir = (uint32_t)dir;
  D.excite[D.n_excite].series = (uint32_t)series;
  D.excite[D.n_excite].factor = factor;
  return (int)D.n_excite++;
}

int fe_pattern(int series) {
  if (D.n_patterns >= RTHS_FE_MAX_PATTERNS) return -1;
  D.patterns[D.n_patterns].series = (uint32_t)series;
  D.patterns[D.n_patterns].first_load = D.n_loads;
  D.patterns[D.n_patterns].n_loads = 0;
  return (int)D.n_patterns++;
}

int fe_load(int node, double fx, double fy, double mz) {
  if (D.n_patterns == 0 || D.n_loads >= RTHS_FE_MAX_NODAL_LOADS) return -1;
  rths_fe_nodal_load *l = &D.loads[D.n_loads];
  l->node = (uint32_t)node;
  l->f[0] = fx;
  l->f[1] = fy;
  l->f[2] = mz;
  D.patterns[D.n_patterns - 1].n_loads++;
  return (int)D.n_loads++;
}

int fe_recorder(int kind, int index, int comp, int ip) {
  if (D.n_rec >= RTHS_FE_MAX_RECORDERS) { D.n_rec = RTHS_FE_MAX_RECORDERS + 1; return -1; }
  rths_fe_recorder *r = &D.rec[D.n_rec];
  r->kind = (uint32_t)kind;
  r->index = (uint32_t)index;
  r->comp = (uint32_t)comp;
  r->ip = (uint32_t)ip;
  return (int)D.n_rec++;
}

int fe_actuator(int n_terms, const int *node, const int *comp, const double *w, double k_est,
                double c_est, double scale) {
  if (D.n_act >= RTHS_MAX_ACT || n_terms > RTHS_FE_MAX_ACT_TERMS) return -1;
  rths_fe_act *a = &D.act[D.n_act];
  a->n_terms = (uint32_t)n_terms;
  for (int k = 0; k < n_terms; ++k) {
    a->node[k] = (uint32_t)node[k];
    a->comp[k] = (uint32_t)comp[k];
    a->w[k] = w[k];
  }
  a->k_est = k_est;
  a->c_est = c_est;
  a->force_scale = scale;
  return (int)D.n_act++;
}

void fe_order(int order) { D.order = (uint32_t)order; }

int fe_prepare(int kind, double dt, double rho, double gamma, int weighting, int commit,
               int solver, int start) {
  rths_status s = rths_fe_prepare(&M, &D, &E);
  if (s != RTHS_OK) return (int)s;
  rths_exec_fe_config c;
  memset(&c, 0, sizeof c);
  c.kind = (rths_int_kind)kind;
  c.dt = dt;
  c.rho_inf = rho;
  c.gamma = gamma;
  c.weighting = (uint32_t)weighting;
  c.commit = (uint32_t)commit;
  c.solver = (uint32_t)solver;
  c.start = (uint32_t)start;
  bad_eq = UINT32_MAX;
  s = rths_exec_fe_prepare(&X, &M, &SP, &DN, &c, &bad_eq);
  if (s != RTHS_OK) {
    E.code = s;
    E.field = "fe (integrator)";
    E.index = (int32_t)bad_eq;
    E.why = rths_status_str(s);
  }
  return (int)s;
}

const char *fe_err_field(void) { return E.field ? E.field : ""; }
int fe_err_index(void) { return E.index; }
const char *fe_err_why(void) { return E.why ? E.why : ""; }
unsigned fe_bad_eq(void) { return bad_eq; }

int fe_info(unsigned *n_eq, unsigned *solver, double *dense_us, double *sparse_us,
            unsigned long long *factor_nnz, unsigned *n_nl, const char **why) {
  if (!M.prepared) return -1;
  *n_eq = M.n_eq;
  *solver = X.rep.solver;
  *dense_us = X.rep.dense_us;
  *sparse_us = X.rep.sparse_us;
  *factor_nnz = X.rep.factor_nnz;
  *n_nl = M.n_nl;
  *why = X.rep.why;
  return 0;
}

int fe_eq(int node, int comp) {
  if (!M.prepared || node < 0 || (uint32_t)node >= M.n_nodes || comp < 0 || comp > 2) return -2;
  return M.eq[3 * node + comp];
}

static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return 1e9 * (double)t.tv_sec + (double)t.tv_nsec;
}

/* steps of the model; rec: steps x n_rec (may be NULL); u_out: steps x n_eq (may be NULL);
 * ns_out: wall time of each step (predict + correct), ns (may be NULL) */
int fe_run(int steps, const double *k_spec, double *rec, double *u_out, double *ns_out) {
  double d[RTHS_MAX_ACT], f[RTHS_MAX_ACT];
  for (uint32_t k = 0; k < X.n_act; ++k) f[k] = 0.0;
  rths_status s = rths_exec_fe_start(&X, f);
  if (s != RTHS_OK) return (int)s;
  for (int i = 0; i < steps; ++i) {
    const double t0 = now_ns();
    if ((s = rths_exec_fe_predict(&X, d)) != RTHS_OK) return (int)s;
    for (uint32_t k = 0; k < X.n_act; ++k) f[k] = k_spec ? k_spec[k] * d[k] : 0.0;
    if ((s = rths_exec_fe_correct(&X, f)) != RTHS_OK) return (int)s;
    if (ns_out) ns_out[i] = now_ns() - t0;
    if (rec) rths_exec_fe_record(&X, rec + (size_t)i * M.n_rec);
    if (u_out) memcpy(u_out + (size_t)i * M.n_eq, rths_exec_fe_u(&X), sizeof(double) * M.n_eq);
  }
  return 0;
}

/* the tick's order with given measured forces (a replay of a SIL/HIL run): f holds
 * (steps + 1) x n_act forces; f[0] starts the model, f[i + 1] corrects step i */
int fe_run_forces(int steps, const double *f, double *rec, double *u_out) {
  double d[RTHS_MAX_ACT];
  rths_status s = rths_exec_fe_start(&X, f);
  if (s != RTHS_OK) return (int)s;
  for (int i = 0; i < steps; ++i) {
    if ((s = rths_exec_fe_predict(&X, d)) != RTHS_OK) return (int)s;
    if ((s = rths_exec_fe_correct(&X, f + (size_t)(i + 1) * X.n_act)) != RTHS_OK) return (int)s;
    if (rec) rths_exec_fe_record(&X, rec + (size_t)i * M.n_rec);
    if (u_out) memcpy(u_out + (size_t)i * M.n_eq, rths_exec_fe_u(&X), sizeof(double) * M.n_eq);
  }
  return 0;
}

unsigned long long fe_sizeof_model(void) {
  return (unsigned long long)(sizeof M + sizeof SP + sizeof D + sizeof X);
}

/* equilibrium start at rest: a0 = F(0) / m per node DOF (3 per node, node order; 0 for
 * fixed DOFs and massless equations) -- for OpenSees' setNodeAccel */
int fe_a0(double *out) {
  if (!M.prepared) return -1;
  static double F[RTHS_SP_MAX_N];
  rths_fe_load(&M, 0.0, F);
  for (uint32_t q = 0; q < 3 * M.n_nodes; ++q) {
    const int32_t e = M.eq[q];
    out[q] = (e >= 0 && M.m[e] > 0.0) ? F[e] / M.m[e] : 0.0;
  }
  return 0;
}
