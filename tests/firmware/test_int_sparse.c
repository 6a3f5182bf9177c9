/* test_int_sparse.c -- the one-solve sparse integrators (rths/int_sparse.h):
 *  - same trajectories as the dense integrator (rths/integrator.h) for every scheme,
 *    <= 1e-12 of the peak, on a 2D frame assembled from theory with Rayleigh damping
 *    and ground motion, linear and with bilinear story braces (force weighting);
 *  - the displacement-weighted form against an independent dense implementation of
 *    OpenSees KRAlphaExplicit's step (ALGORITHMS.md 2.2-2.3) with nonlinear braces;
 *  - lifecycle and refusals; no heap in the step. */
#include <stdlib.h>
#include <string.h>

#include "alloc_hook.h"
#include "frame2d.h"
#include "testutil.h"
#include "rths/element.h"
#include "rths/int_sparse.h"
#include "rths/integrator.h"
#include "rths/la.h"

#define TOL_AGREE 1e-12 /* dense vs sparse, relative to the peak displacement */
#define STEPS 2000

#define NMAX 256
static rths_integrator dense;
static rths_int_sp sp;
static double Md[NMAX * NMAX], Kd[NMAX * NMAX], Cd[NMAX * NMAX];
static double mass[NMAX], iota[NMAX];
static uint32_t ti[60000], tj[60000];
static double tv[60000];
static uint32_t kp[NMAX + 1], ki[20000], cp[NMAX + 1], ci[20000];
static double kv[20000], cv[20000];
static rths_la_csr_buf Kb = {0, 0, NMAX, 20000, kp, ki, kv}, Cb = {0, 0, NMAX, 20000, cp, ci, cv};
static double ud[STEPS][NMAX];
static double u1[NMAX], R[NMAX], F[NMAX], Q[NMAX], tmp[NMAX];
static uint32_t N;
static frame2d fr;
static double a0r, a1r; /* Rayleigh */

/* bilinear braces: ux of floor k+1, line 0, against floor k (ground for k = 0) */
#define NBR 4
static rths_elem_desc br[NBR];
static rths_elem_state brc[NBR], brt[NBR];

static void build(uint32_t S, uint32_t B) {
  frame2d_init(&fr, S, B);
  N = frame2d_ndof(&fr);
  assert_true(N <= NMAX);
  const uint32_t nt = frame2d_stiffness(&fr, 60000, ti, tj, tv);
  assert_ok(rths_la_csr_from_triplets(&Kb, N, nt, ti, tj, tv, 1));
  frame2d_mass(&fr, mass);
  memset(Kd, 0, sizeof Kd);
  memset(Md, 0, sizeof Md);
  for (uint32_t i = 0; i < N; ++i)
    for (uint32_t p = kp[i]; p < kp[i + 1]; ++p) Kd[i + (size_t)ki[p] * N] = kv[p];
  for (uint32_t i = 0; i < N; ++i) {
    Md[i + (size_t)i * N] = mass[i];
    iota[i] = (i % 3 == 0) ? 1.0 : 0.0;
  }
  /* Rayleigh: 5 % at 2 and 20 rad/s */
  const double wa = 2.0, wb = 20.0, z = 0.05;
  a0r = 2 * z * wa * wb / (wa + wb);
  a1r = 2 * z / (wa + wb);
  const rths_la_csr K = rths_la_csr_view(&Kb);
  static uint32_t dp[NMAX + 1], di[NMAX];
  static double dv[NMAX];
  for (uint32_t i = 0; i <= N; ++i) dp[i] = i;
  for (uint32_t i = 0; i < N; ++i) {
    di[i] = i;
    dv[i] = mass[i];
  }
  const rths_la_csr Mc = {N, N, dp, di, dv};
  const rths_la_csr *t[2] = {&Mc, &K};
  const double c[2] = {a0r, a1r};
  assert_ok(rths_la_csr_lincomb(&Cb, 2, c, t));
  for (size_t k = 0; k < (size_t)N * N; ++k) Cd[k] = a0r * Md[k] + a1r * Kd[k];
  for (int e = 0; e < NBR; ++e) {
    memset(&br[e], 0, sizeof br[e]);
    br[e].type = RTHS_ELEM_BILINEAR;
    br[e].dof_i = e == 0 ? -1 : (int32_t)frame2d_dof(&fr, (uint32_t)e, 0, 0);
    br[e].dof_j = (int32_t)frame2d_dof(&fr, (uint32_t)e + 1, 0, 0);
    br[e].p[RTHS_BIL_E] = 2e7;
    br[e].p[RTHS_BIL_FY] = 4e4;
    br[e].p[RTHS_BIL_B] = 0.05;
  }
}

static void braces_reset(void) {
  for (int e = 0; e < NBR; ++e) {
    assert_ok(rths_elem_init(&br[e], &brc[e]));
    brt[e] = brc[e];
  }
}

/* R += brace forces at u (trial from committed) */
static void braces_force(const double *u, double *Rv) {
  for (int e = 0; e < NBR; ++e) {
    const int32_t i = br[e].dof_i, j = br[e].dof_j;
    const double d = u[j] - (i >= 0 ? u[i] : 0.0);
    double f, k;
    assert_ok(rths_elem_trial(&br[e], &brc[e], &brt[e], d, 0.0, 0.0, &f, &k));
    Rv[j] += f;
    if (i >= 0) Rv[i] -= f;
  }
}
static void braces_commit(void) {
  for (int e = 0; e < NBR; ++e) brc[e] = brt[e];
}

static double ag(double t) { return 4.0 * sin(2 * M_PI * 1.1 * t) * exp(-0.3 * t) + 1.5 * sin(2 * M_PI * 3.7 * t); }

static void load(double t, double *Fv) {
  for (uint32_t i = 0; i < N; ++i) Fv[i] = -mass[i] * iota[i] * ag(t);
}

/* K_ip including the braces' initial stiffness */
static void add_brace_k(double *Kip) {
  for (int e = 0; e < NBR; ++e) {
    const int32_t i = br[e].dof_i, j = br[e].dof_j;
    const double k = br[e].p[RTHS_BIL_E];
    Kip[j + (size_t)j * N] += k;
    if (i >= 0) {
      Kip[i + (size_t)i * N] += k;
      Kip[i + (size_t)j * N] -= k;
      Kip[j + (size_t)i * N] -= k;
    }
  }
}

static rths_la_csr kip_csr(int with_braces, rths_la_csr_buf *buf) {
  if (!with_braces) return rths_la_csr_view(&Kb);
  uint32_t nt = 0;
  for (uint32_t i = 0; i < N; ++i)
    for (uint32_t p = kp[i]; p < kp[i + 1]; ++p) {
      ti[nt] = i;
      tj[nt] = ki[p];
      tv[nt++] = kv[p];
    }
  for (int e = 0; e < NBR; ++e) {
    const int32_t i = br[e].dof_i, j = br[e].dof_j;
    const double k = br[e].p[RTHS_BIL_E];
    ti[nt] = tj[nt] = (uint32_t)j;
    tv[nt++] = k;
    if (i >= 0) {
      ti[nt] = tj[nt] = (uint32_t)i;
      tv[nt++] = k;
      ti[nt] = (uint32_t)i;
      tj[nt] = (uint32_t)j;
      tv[nt++] = -k;
      ti[nt] = (uint32_t)j;
      tj[nt] = (uint32_t)i;
      tv[nt++] = -k;
    }
  }
  assert_ok(rths_la_csr_from_triplets(buf, N, nt, ti, tj, tv, 0));
  return rths_la_csr_view(buf);
}

/* dense run (force weighting) -> ud; returns the peak */
static double run_dense(const rths_int_config *cfg, int nl) {
  static double Kip[NMAX * NMAX];
  memcpy(Kip, Kd, sizeof(double) * N * N);
  if (nl) add_brace_k(Kip);
  assert_ok(rths_int_prepare(&dense, cfg, N, Md, Cd, Kip, Cd));
  braces_reset();
  load(0.0, F);
  assert_ok(rths_int_start(&dense, NULL, NULL, NULL, F));
  double peak = 0.0;
  for (int s = 0; s < STEPS; ++s) {
    assert_ok(rths_int_predict(&dense, u1));
    rths_la_gemv(N, N, 1.0, Kd, N, u1, 0.0, R);
    if (nl) braces_force(u1, R);
    load((s + 1) * cfg->dt, F);
    assert_ok(rths_int_correct(&dense, R, F));
    assert_ok(rths_int_commit(&dense));
    if (nl) braces_commit();
    memcpy(ud[s], rths_int_u(&dense), sizeof(double) * N);
    for (uint32_t i = 0; i < N; ++i) peak = fmax(peak, fabs(ud[s][i]));
  }
  return peak;
}

/* sparse run with the given weighting, compared to ud; returns max |diff| */
static double run_sparse(const rths_int_config *cfg, int nl, uint32_t weighting) {
  static uint32_t xp[NMAX + 1], xi[20000];
  static double xv[20000];
  rths_la_csr_buf xb = {0, 0, NMAX, 20000, xp, xi, xv};
  const rths_la_csr Kip = kip_csr(nl, &xb), C = rths_la_csr_view(&Cb);
  assert_ok(rths_int_sp_prepare(&sp, cfg, weighting, N, mass, &C, &Kip, &C, RTHS_LA_ORDER_AUTO));
  braces_reset();
  load(0.0, F);
  assert_ok(rths_int_sp_start(&sp, NULL, NULL, NULL, F));
  double diff = 0.0;
  const rths_la_csr K = rths_la_csr_view(&Kb);
  for (int s = 0; s < STEPS; ++s) {
    assert_ok(rths_int_sp_predict(&sp, u1));
    const double *ue = rths_int_sp_u_eval(&sp), *ve = rths_int_sp_v_eval(&sp);
    rths_la_csr_gemv(&K, ue, Q, 0);
    if (nl) braces_force(ue, Q);
    rths_la_csr_gemv(&C, ve, Q, 1);
    load((s + 1) * cfg->dt, F);
    assert_ok(rths_int_sp_correct(&sp, Q, F));
    assert_ok(rths_int_sp_commit(&sp));
    if (nl) braces_commit();
    const double *u = rths_int_sp_u(&sp);
    for (uint32_t i = 0; i < N; ++i) diff = fmax(diff, fabs(u[i] - ud[s][i]));
  }
  return diff;
}

typedef struct {
  rths_int_kind kind;
  double rho, gamma, dt;
} scheme;

static const scheme SCHEMES[] = {
    {RTHS_INT_CR, 1.0, 0.5, 1.0 / 256},          {RTHS_INT_KR_ALPHA, 0.0, 0.5, 1.0 / 256},
    {RTHS_INT_KR_ALPHA, 0.5, 0.5, 1.0 / 256},    {RTHS_INT_KR_ALPHA, 0.8, 0.5, 1.0 / 256},
    {RTHS_INT_KR_ALPHA, 1.0, 0.5, 1.0 / 256},    {RTHS_INT_MKR_ALPHA, 0.0, 0.5, 1.0 / 256},
    {RTHS_INT_MKR_ALPHA, 0.75, 0.5, 1.0 / 256},  {RTHS_INT_MKR_ALPHA, 1.0, 0.5, 1.0 / 256},
    /* explicit Newmark: Omega_max = omega_max dt <= 2; the frame's top frequency is
     * ~1.6e3 rad/s (rotations): dt = 1/4096 */
    {RTHS_INT_NEWMARK_EXPLICIT, 0, 0.5, 1.0 / 4096}, {RTHS_INT_NEWMARK_EXPLICIT, 0, 0.6, 1.0 / 4096},
};

static void agree_all(int nl) {
  build(6, 4); /* 90 DOF */
  for (size_t k = 0; k < sizeof SCHEMES / sizeof SCHEMES[0]; ++k) {
    rths_int_config cfg;
    rths_int_config_init(&cfg, SCHEMES[k].kind, SCHEMES[k].dt);
    cfg.rho_inf = SCHEMES[k].rho;
    cfg.gamma = SCHEMES[k].gamma;
    const double peak = run_dense(&cfg, nl);
    const double diff = run_sparse(&cfg, nl, RTHS_INT_SP_FORCE);
    print_message("kind %d rho %.2f gamma %.2f %s: peak %.4e m, dense-sparse %.2e of peak\n",
                  SCHEMES[k].kind, SCHEMES[k].rho, SCHEMES[k].gamma, nl ? "braces" : "linear",
                  peak, diff / peak);
    assert_true(peak > 1e-3 && peak < 1.0); /* a real response, not a blow-up */
    assert_true(diff <= TOL_AGREE * peak);
    if (!nl && SCHEMES[k].kind != RTHS_INT_NEWMARK_EXPLICIT) {
      /* linear: the displacement-weighted form is the same scheme */
      const double d2 = run_sparse(&cfg, nl, RTHS_INT_SP_DISP);
      assert_true(d2 <= TOL_AGREE * peak);
    }
  }
}

static void test_dense_sparse_agree_linear(void **st) {
  (void)st;
  agree_all(0);
}
static void test_dense_sparse_agree_braces(void **st) {
  (void)st;
  agree_all(1);
}

/* Independent dense KR-alpha in OpenSees's form (ALGORITHMS.md 2.2-2.3): elements see
 * u_alpha and are committed there; M^ a1 = F_alpha - C v_alpha - R(u_alpha) - M alpha3 a. */
static void test_disp_weighting_vs_opensees_form(void **st) {
  (void)st;
  build(6, 4);
  static double Dm[NMAX * NMAX], Di[NMAX * NMAX], A1[NMAX * NMAX], A3[NMAX * NMAX],
      W[NMAX * NMAX], Mh[NMAX * NMAX], LUh[NMAX * NMAX], Kip[NMAX * NMAX];
  static int32_t pv[NMAX];
  static double u[NMAX], v[NMAX], a[NMAX], ua[NMAX], va[NMAX], y[NMAX], rhs[NMAX], F0[NMAX];
  const double rhos[] = {0.5, 0.9};
  for (int r = 0; r < 2; ++r) {
    rths_int_config cfg;
    rths_int_config_init(&cfg, RTHS_INT_KR_ALPHA, 1.0 / 256);
    cfg.rho_inf = rhos[r];
    rths_int_params p;
    assert_ok(rths_int_params_of(&cfg, &p));
    const double dt = cfg.dt, g = p.gamma, be = p.beta, af = p.alpha_f, am = p.alpha_m;
    memcpy(Kip, Kd, sizeof(double) * N * N);
    add_brace_k(Kip);
    for (size_t k = 0; k < (size_t)N * N; ++k) Dm[k] = Md[k] + g * dt * Cd[k] + be * dt * dt * Kip[k];
    assert_ok(rths_la_inverse(N, Dm, Di));
    rths_la_gemm(N, Di, Md, A1);
    for (size_t k = 0; k < (size_t)N * N; ++k) W[k] = am * Md[k] + af * (g * dt * Cd[k] + be * dt * dt * Kip[k]);
    rths_la_gemm(N, Di, W, A3);
    rths_la_gemm(N, Md, A3, W);
    for (size_t k = 0; k < (size_t)N * N; ++k) Mh[k] = Md[k] - W[k];
    assert_ok(rths_la_lu_factor(N, Mh, LUh, pv));
    braces_reset();
    load(0.0, F0);
    for (uint32_t i = 0; i < N; ++i) {
      u[i] = v[i] = 0.0;
      a[i] = F0[i] / mass[i];
    }
    double peak = 0.0;
    for (int s = 0; s < STEPS; ++s) {
      rths_la_gemv(N, N, 1.0, A1, N, a, 0.0, y);
      for (uint32_t i = 0; i < N; ++i) {
        const double v1 = v[i] + dt * y[i];
        const double uu1 = u[i] + dt * v[i] + dt * dt * (0.5 + g) * y[i];
        ua[i] = (1 - af) * uu1 + af * u[i];
        va[i] = (1 - af) * v1 + af * v[i];
        u[i] = uu1;
        v[i] = v1;
      }
      rths_la_gemv(N, N, 1.0, Kd, N, ua, 0.0, R);
      braces_force(ua, R);
      braces_commit(); /* committed at u_alpha (no -updateElemDisp) */
      load((s + 1) * dt, F);
      rths_la_gemv(N, N, 1.0, Cd, N, va, 0.0, tmp);
      rths_la_gemv(N, N, 1.0, W, N, a, 0.0, y); /* M alpha3 a */
      for (uint32_t i = 0; i < N; ++i) rhs[i] = (1 - af) * F[i] + af * F0[i] - tmp[i] - R[i] - y[i];
      rths_la_lu_solve(N, LUh, pv, rhs, a);
      memcpy(F0, F, sizeof(double) * N);
      memcpy(ud[s], u, sizeof(double) * N);
      for (uint32_t i = 0; i < N; ++i) peak = fmax(peak, fabs(u[i]));
    }
    const double diff = run_sparse(&cfg, 1, RTHS_INT_SP_DISP);
    print_message("OpenSees-form KR rho %.1f with yielding braces: peak %.4e, diff %.2e of peak\n",
                  rhos[r], peak, diff / peak);
    assert_true(diff <= TOL_AGREE * peak);
    /* the braces yielded: the force-weighted form differs visibly */
    const double dtp = run_sparse(&cfg, 1, RTHS_INT_SP_FORCE);
    assert_true(dtp > 1e-6 * peak);
  }
}

static void test_lifecycle_and_refusals(void **st) {
  (void)st;
  build(3, 2);
  const rths_la_csr K = rths_la_csr_view(&Kb), C = rths_la_csr_view(&Cb);
  rths_int_config cfg;
  rths_int_config_init(&cfg, RTHS_INT_KR_ALPHA, 0.01);
  static rths_int_sp fresh;
  assert_int_equal(rths_int_sp_predict(&fresh, u1), RTHS_E_INT_NOT_PREPARED);
  assert_int_equal(rths_int_sp_start(&fresh, NULL, NULL, NULL, NULL), RTHS_E_INT_NOT_PREPARED);
  rths_int_config bad = cfg;
  bad.kind = RTHS_INT_NEWMARK_MOD;
  assert_int_equal(rths_int_sp_prepare(&sp, &bad, 0, N, mass, &C, &K, &C, 0), RTHS_E_INT_KIND);
  bad = cfg;
  bad.rho_inf = 1.5;
  assert_int_equal(rths_int_sp_prepare(&sp, &bad, 0, N, mass, &C, &K, &C, 0), RTHS_E_INT_RHO);
  bad.rho_inf = 1.0;
  bad.dt = -1.0;
  assert_int_equal(rths_int_sp_prepare(&sp, &bad, 0, N, mass, &C, &K, &C, 0), RTHS_E_INT_DT);
  assert_int_equal(rths_int_sp_prepare(&sp, &cfg, 2, N, mass, &C, &K, &C, 0), RTHS_E_RANGE);
  assert_int_equal(rths_int_sp_prepare(&sp, &cfg, 0, RTHS_SP_MAX_N + 1, mass, &C, &K, &C, 0),
                   RTHS_E_CAPACITY);
  /* explicit Newmark needs every mass */
  rths_int_config ne;
  rths_int_config_init(&ne, RTHS_INT_NEWMARK_EXPLICIT, 1e-4);
  const double keep = mass[2];
  mass[2] = 0.0;
  assert_int_equal(rths_int_sp_prepare(&sp, &ne, 0, N, mass, &C, &K, &C, 0), RTHS_E_INT_SINGULAR);
  mass[2] = keep;
  /* a DOF with no mass, damping or stiffness: P singular, equation named */
  static uint32_t zp[NMAX + 1], zi[20000];
  static double zv[20000];
  rths_la_csr_buf zb = {0, 0, NMAX, 20000, zp, zi, zv};
  uint32_t nt = 0;
  for (uint32_t i = 0; i < N; ++i)
    for (uint32_t p = kp[i]; p < kp[i + 1]; ++p) {
      ti[nt] = i;
      tj[nt] = ki[p];
      tv[nt++] = (i == 7 || ki[p] == 7) ? 0.0 : kv[p];
    }
  assert_ok(rths_la_csr_from_triplets(&zb, N, nt, ti, tj, tv, 0));
  const rths_la_csr Kz = rths_la_csr_view(&zb);
  mass[7] = 0.0;
  assert_int_equal(rths_int_sp_prepare(&sp, &cfg, 0, N, mass, NULL, &Kz, NULL, 0), RTHS_E_INT_SINGULAR);
  assert_int_equal(sp.bad_col, 7);
  mass[7] = keep;
  /* sequence */
  assert_ok(rths_int_sp_prepare(&sp, &cfg, 0, N, mass, &C, &K, &C, 0));
  assert_int_equal(rths_int_sp_predict(&sp, u1), RTHS_E_INT_SEQUENCE);
  assert_ok(rths_int_sp_start(&sp, NULL, NULL, NULL, NULL));
  assert_int_equal(rths_int_sp_correct(&sp, Q, F), RTHS_E_INT_SEQUENCE);
  assert_int_equal(rths_int_sp_commit(&sp), RTHS_E_INT_SEQUENCE);
  assert_null(rths_int_sp_u_eval(&sp));
  assert_ok(rths_int_sp_predict(&sp, u1));
  assert_non_null(rths_int_sp_u_eval(&sp));
  assert_int_equal(rths_int_sp_predict(&sp, u1), RTHS_E_INT_SEQUENCE);
  memset(Q, 0, sizeof Q);
  memset(F, 0, sizeof F);
  Q[0] = NAN;
  assert_int_equal(rths_int_sp_correct(&sp, Q, F), RTHS_E_NONFINITE);
  Q[0] = 0.0;
  assert_ok(rths_int_sp_correct(&sp, Q, F));
  assert_ok(rths_int_sp_commit(&sp));
  assert_int_equal(rths_int_sp_step(&sp), 1);
}

/* equilibrium start from a displaced, moving state: a0 = M^-1 (F0 - Q0) and q0 = alpha1 a0,
 * so the first step equals the dense one (which forms alpha1 a0 explicitly) */
static void test_start_from_state(void **st) {
  (void)st;
  build(4, 3);
  static double u0[NMAX], v0[NMAX], Q0[NMAX];
  for (uint32_t i = 0; i < N; ++i) {
    u0[i] = 1e-3 * sin(0.3 * i);
    v0[i] = 1e-2 * cos(0.2 * i);
  }
  rths_int_config cfg;
  rths_int_config_init(&cfg, RTHS_INT_KR_ALPHA, 1.0 / 512);
  cfg.rho_inf = 0.6;
  const rths_la_csr K = rths_la_csr_view(&Kb), C = rths_la_csr_view(&Cb);
  assert_ok(rths_int_prepare(&dense, &cfg, N, Md, Cd, Kd, Cd));
  assert_ok(rths_int_sp_prepare(&sp, &cfg, 0, N, mass, &C, &K, &C, 0));
  rths_la_gemv(N, N, 1.0, Kd, N, u0, 0.0, R);
  load(0.0, F);
  assert_ok(rths_int_start(&dense, u0, v0, R, F));
  rths_la_csr_gemv(&K, u0, Q0, 0);
  rths_la_csr_gemv(&C, v0, Q0, 1);
  assert_ok(rths_int_sp_start(&sp, u0, v0, Q0, F));
  const double *ad = rths_int_a(&dense), *as = rths_int_sp_a(&sp);
  for (uint32_t i = 0; i < N; ++i) assert_true(fabs(ad[i] - as[i]) <= 1e-12 * (fabs(ad[i]) + 1.0));
  static double ud1[NMAX], us1[NMAX];
  assert_ok(rths_int_predict(&dense, ud1));
  assert_ok(rths_int_sp_predict(&sp, us1));
  for (uint32_t i = 0; i < N; ++i) assert_true(fabs(ud1[i] - us1[i]) <= 1e-13 * 1e-3 + 1e-15);
}

static void test_step_no_heap(void **st) {
  (void)st;
  build(6, 4);
  rths_int_config cfg;
  rths_int_config_init(&cfg, RTHS_INT_MKR_ALPHA, 1.0 / 1024);
  cfg.rho_inf = 0.75;
  const rths_la_csr K = rths_la_csr_view(&Kb), C = rths_la_csr_view(&Cb);
  assert_ok(rths_int_sp_prepare(&sp, &cfg, RTHS_INT_SP_DISP, N, mass, &C, &K, &C, 0));
  load(0.0, F);
  assert_ok(rths_int_sp_start(&sp, NULL, NULL, NULL, F));
  alloc_hook_start();
  for (int s = 0; s < 1000; ++s) {
    assert_ok(rths_int_sp_predict(&sp, u1));
    rths_la_csr_gemv(&K, rths_int_sp_u_eval(&sp), Q, 0);
    rths_la_csr_gemv(&C, rths_int_sp_v_eval(&sp), Q, 1);
    load((s + 1) * cfg.dt, F);
    assert_ok(rths_int_sp_correct(&sp, Q, F));
    assert_ok(rths_int_sp_commit(&sp));
  }
  assert_int_equal(alloc_hook_stop(), 0);
  assert_true(rths_int_sp_step_bytes(&sp) > 0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_dense_sparse_agree_linear),
      cmocka_unit_test(test_dense_sparse_agree_braces),
      cmocka_unit_test(test_disp_weighting_vs_opensees_form),
      cmocka_unit_test(test_lifecycle_and_refusals),
      cmocka_unit_test(test_start_from_state),
      cmocka_unit_test(test_step_no_heap),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
