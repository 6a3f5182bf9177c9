/* coupled.c -- coupled multi-actuator plants of the emulator (rths_emu/coupled.h). */
#include "rths_emu/coupled.h"

#include <math.h>
#include <stdlib.h>

#include "rths_emu/emu.h"

#define NA RTHS_EMU_COUPLED_MAX_ACT

struct rths_emu_cpl {
  rths_emu_coupled_config c;
  int n;          /* actuators */
  double dt;
  int nsub;
  double l0[NA];
  double y[6];    /* q, qd */
  double p0[NA], v0[NA]; /* piston at the tick start */
  double F[NA];   /* last load-cell forces */
};

static int fin(double x) { return isfinite(x); }

rths_status rths_emu_coupled_check(const rths_emu_coupled_config *c, int n_act, const int *act_kind,
                                   const int *spec_kind, const double *f_max, double dt,
                                   const char **what) {
#define REQ(cond, field)                   \
  do {                                     \
    if (!(cond)) {                         \
      if (what) *what = field;             \
      return RTHS_E_RANGE;                 \
    }                                      \
  } while (0)
  if (!c->on) return RTHS_OK;
  if (n_act < 1 || n_act > NA) {
    if (what) *what = "coupled.n_act";
    return RTHS_E_SIZE;
  }
  for (int i = 0; i < n_act; ++i) {
    REQ(act_kind[i] == RTHS_EMU_ACT_DELAY_LAG, "coupled: actuators must be delay_lag");
    REQ(spec_kind[i] == RTHS_EMU_SPEC_NONE, "coupled: actuators carry no specimen (spec none)");
    REQ(f_max[i] == 0.0, "coupled: actuator f_max must be 0");
    REQ(fin(c->base[i][0]) && fin(c->base[i][1]), "coupled.base");
    REQ(fin(c->attach[i][0]) && fin(c->attach[i][1]), "coupled.attach");
    REQ(hypot(c->attach[i][0] - c->base[i][0], c->attach[i][1] - c->base[i][1]) > 1e-6,
        "coupled.attach (zero length)");
  }
  REQ(fin(c->k_link) && c->k_link > 0.0, "coupled.k_link");
  REQ(fin(c->c_link) && c->c_link >= 0.0, "coupled.c_link");
  for (int j = 0; j < 3; ++j) {
    REQ(fin(c->m[j]) && c->m[j] > 0.0, "coupled.m");
    REQ(fin(c->k[j]) && c->k[j] >= 0.0, "coupled.k");
    REQ(fin(c->c[j]) && c->c[j] >= 0.0, "coupled.c");
  }
  REQ(fin(dt) && dt > 0.0, "dt");
  return RTHS_OK;
#undef REQ
}

/* strokes s and Jacobian G (row i = ds_i/d(ux, uy, rz)) at q */
static void geom(const rths_emu_cpl *p, const double *q, double *s, double G[NA][3]) {
  const double cr = cos(q[2]), sr = sin(q[2]);
  for (int i = 0; i < p->n; ++i) {
    const double *a = p->c.attach[i], *b = p->c.base[i];
    const double rax = cr * a[0] - sr * a[1], ray = sr * a[0] + cr * a[1];
    const double dx = q[0] + rax - b[0], dy = q[1] + ray - b[1];
    const double l = hypot(dx, dy);
    const double ex = dx / l, ey = dy / l;
    s[i] = l - p->l0[i];
    G[i][0] = ex;
    G[i][1] = ey;
    G[i][2] = -ex * ray + ey * rax;
  }
}

/* y' at time fraction tau in [0, 1] of the tick (piston on its Hermite curve) */
static void rhs(const rths_emu_cpl *p, double tau, const double *p1, const double *v1, const double *y,
                double *yd, double *Fout) {
  const double h = p->dt, t2 = tau * tau, t3 = t2 * tau;
  const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + tau, h01 = -2 * t3 + 3 * t2,
               h11 = t3 - t2;
  const double d00 = (6 * t2 - 6 * tau) / h, d10 = 3 * t2 - 4 * tau + 1, d01 = (-6 * t2 + 6 * tau) / h,
               d11 = 3 * t2 - 2 * tau;
  double s[NA], G[NA][3];
  geom(p, y, s, G);
  double Q[3] = {0, 0, 0};
  for (int i = 0; i < p->n; ++i) {
    const double pi = h00 * p->p0[i] + h10 * h * p->v0[i] + h01 * p1[i] + h11 * h * v1[i];
    const double vi = d00 * p->p0[i] + d10 * p->v0[i] + d01 * p1[i] + d11 * v1[i];
    const double sd = G[i][0] * y[3] + G[i][1] * y[4] + G[i][2] * y[5];
    const double F = p->c.k_link * (pi - s[i]) + p->c.c_link * (vi - sd);
    if (Fout) Fout[i] = F;
    for (int j = 0; j < 3; ++j) Q[j] += G[i][j] * F;
  }
  for (int j = 0; j < 3; ++j) {
    yd[j] = y[3 + j];
    yd[3 + j] = (Q[j] - p->c.c[j] * y[3 + j] - p->c.k[j] * y[j]) / p->c.m[j];
  }
}

rths_status rths_emu_coupled_create(rths_emu_cpl **out, const rths_emu_coupled_config *c, int n_act,
                                    double dt) {
  if (!out || !c) return RTHS_E_NULL;
  *out = NULL;
  rths_emu_cpl *p = calloc(1, sizeof *p);
  if (!p) return RTHS_E_HAL;
  p->c = *c;
  p->n = n_act;
  p->dt = dt;
  for (int i = 0; i < n_act; ++i)
    p->l0[i] = hypot(c->attach[i][0] - c->base[i][0], c->attach[i][1] - c->base[i][1]);
  /* highest frequency: per DOF (k_j + k_link sum_i G_ij^2 (1 + lever)) / m_j, at q = 0 */
  double s[NA], G[NA][3], q0[3] = {0, 0, 0};
  geom(p, q0, s, G);
  double w2 = 0.0;
  for (int j = 0; j < 3; ++j) {
    double kk = c->k[j];
    for (int i = 0; i < n_act; ++i)
      kk += c->k_link * (fabs(G[i][0]) + fabs(G[i][1]) + fabs(G[i][2])) * fabs(G[i][j]);
    w2 = fmax(w2, kk / c->m[j]);
  }
  /* damping adds (c_j + c_link ...)/m_j to the spectrum's reach (same lever estimate) */
  double cm = 0.0;
  for (int j = 0; j < 3; ++j) {
    double cc = c->c[j];
    for (int i = 0; i < n_act; ++i)
      cc += c->c_link * (fabs(G[i][0]) + fabs(G[i][1]) + fabs(G[i][2])) * fabs(G[i][j]);
    cm = fmax(cm, cc / c->m[j]);
  }
  const double wmax = sqrt(w2) + cm;
  int nsub = (int)ceil(wmax * dt / 0.5);
  if (nsub < 1) nsub = 1;
  if (nsub > RTHS_EMU_COUPLED_MAX_SUB) {
    free(p);
    return RTHS_E_RANGE;
  }
  p->nsub = nsub;
  *out = p;
  return RTHS_OK;
}

void rths_emu_coupled_destroy(rths_emu_cpl *p) { free(p); }

rths_status rths_emu_coupled_step(rths_emu_cpl *p, const double *p1, const double *v1, double *F) {
  const int m = p->nsub;
  const double h = 1.0 / m; /* in tick fractions */
  double k1[6], k2[6], k3[6], k4[6], yt[6];
  for (int s = 0; s < m; ++s) {
    const double t0 = s * h;
    rhs(p, t0, p1, v1, p->y, k1, NULL);
    for (int j = 0; j < 6; ++j) yt[j] = p->y[j] + 0.5 * h * p->dt * k1[j];
    rhs(p, t0 + 0.5 * h, p1, v1, yt, k2, NULL);
    for (int j = 0; j < 6; ++j) yt[j] = p->y[j] + 0.5 * h * p->dt * k2[j];
    rhs(p, t0 + 0.5 * h, p1, v1, yt, k3, NULL);
    for (int j = 0; j < 6; ++j) yt[j] = p->y[j] + h * p->dt * k3[j];
    rhs(p, t0 + h, p1, v1, yt, k4, NULL);
    for (int j = 0; j < 6; ++j) p->y[j] += h * p->dt / 6.0 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]);
  }
  double yd[6];
  rhs(p, 1.0, p1, v1, p->y, yd, p->F);
  for (int i = 0; i < p->n; ++i) {
    p->p0[i] = p1[i];
    p->v0[i] = v1[i];
    F[i] = p->F[i];
  }
  for (int j = 0; j < 6; ++j)
    if (!isfinite(p->y[j])) return RTHS_E_HAL;
  return RTHS_OK;
}

void rths_emu_coupled_state(const rths_emu_cpl *p, double q[3], double qd[3]) {
  for (int j = 0; j < 3; ++j) {
    if (q) q[j] = p->y[j];
    if (qd) qd[j] = p->y[3 + j];
  }
}

int rths_emu_coupled_nsub(const rths_emu_cpl *p) { return p->nsub; }
