/* test_model_prepare.c -- model preparation: validation codes (a rejected description
 * leaves the prepared model byte-for-byte unchanged), K_init / K_IP / C_IP assembly,
 * Rayleigh damping on the seed 001 3-story wall and the seed 003 10-story frame,
 * restoring force / tangent / actuator map, and zero heap over 1e5 steps. */
#include <string.h>
#include "testutil.h"
#include "alloc_hook.h"
#include "rths/la.h"
#include "rths/model.h"
#include "rths/units.h"

#define TOL_RAYLEIGH 1e-12 /* damping ratio at the two chosen modes */
#define TOL_F1 1e-12       /* f1 with the exact story stiffness, relative */
#define TOL_ASM 1e-12      /* assembly, relative to the largest entry */

static rths_model_desc D;
static rths_model_desc_store DS; /* its K_lin, C, samples (rths_model_desc_bind) */
static rths_model M1, SNAP;
static rths_model_mats_store MXS;
static rths_model_mats MX; /* the configuration-time matrices of M1 */
static double Phi[RTHS_MAX_DOF * RTHS_MAX_DOF], W2[RTHS_MAX_DOF];
static double KT[RTHS_MAX_DOF * RTHS_MAX_DOF];

/* unit conversions of seed 001 (Fig. 8 caption): 1 kip = 4448.2216 N, 1 in = 0.0254 m */
#define KIP 4448.2216
#define INCH 0.0254

/* seed 001 Table 5, SI */
static void curee_table5(rths_elem_desc *e, int32_t i, int32_t j) {
  memset(e, 0, sizeof(*e));
  e->type = RTHS_ELEM_CUREE;
  e->dof_i = i;
  e->dof_j = j;
  e->p[RTHS_CUREE_K0] = 8.82 * KIP / INCH;
  e->p[RTHS_CUREE_R1] = 0.067;
  e->p[RTHS_CUREE_R2] = -0.132;
  e->p[RTHS_CUREE_R3] = 1.164;
  e->p[RTHS_CUREE_R4] = 0.012;
  e->p[RTHS_CUREE_F0] = 5.0 * KIP;
  e->p[RTHS_CUREE_FI] = 0.58 * KIP;
  e->p[RTHS_CUREE_DU] = 3.81 * INCH;
  e->p[RTHS_CUREE_ALPHA] = 0.75;
  e->p[RTHS_CUREE_BETA] = 1.10;
}

/* damping ratio of mode r from C: xi = phi^T C phi / (2 w) with phi^T M phi = 1 */
static double modal_xi(uint32_t n, const double *C, const double *phi, double w) {
  double s = 0.0;
  for (uint32_t j = 0; j < n; ++j)
    for (uint32_t i = 0; i < n; ++i) s += phi[i] * C[i + j * n] * phi[j];
  return s / (2.0 * w);
}

/* Seed 001: 3-DOF stacked wall, first story experimental (k_est = K0 of the test wall,
 * 1545 kN/m), stories 2-3 CUREE (Table 5), Rayleigh 5 % at modes 1 and 2 (eqs. 3-4).
 * The seed gives no masses: 2722 kg per floor is assumed (6 kip seismic weight). */
static void test_seed001_wall(void **st) {
  (void)st;
  rths_model_desc_init(&D);
  const uint32_t n = 3;
  const double mass = 6.0 * KIP / RTHS_G0, k0 = 8.82 * KIP / INCH;
  const double mm[3] = {mass, mass, mass};
  D.n = n;
  rths_model_desc_set_diag_mass(&D, n, mm);
  D.damping = RTHS_DAMP_RAYLEIGH;
  D.zeta = 0.05;
  D.mode_a = 1;
  D.mode_b = 2;
  D.n_elem = 2;
  curee_table5(&D.elem[0], 0, 1);
  curee_table5(&D.elem[1], 1, 2);
  D.n_act = 1;
  D.act[0].dof_i = -1;
  D.act[0].dof_j = 0;
  D.act[0].k_est = k0;
  for (uint32_t i = 0; i < n; ++i) D.iota[i] = 1.0;
  assert_ok(rths_model_prepare(&M1, &D, &MX));
  assert_true(M1.M_diag && M1.K_lin_zero);
  /* K_IP is seed 001 eq. 5 with k1^e = k2 = k3 = K0 */
  const double Kref[9] = {2 * k0, -k0, 0, -k0, 2 * k0, -k0, 0, -k0, k0};
  for (int q = 0; q < 9; ++q) assert_close(MX.K_IP[q], Kref[q], TOL_ASM * k0);
  /* K_init excludes the specimen: the first story has no numerical stiffness */
  assert_close(MX.K_init[0], k0, TOL_ASM * k0);
  /* uniform 3-DOF shear building: w_r = 2 sqrt(k/m) sin((2r-1) pi / (2 (2n+1))) */
  for (uint32_t r = 1; r <= n; ++r)
    assert_rel(M1.omega[r - 1], 2 * sqrt(k0 / mass) * sin((2.0 * r - 1) * RTHS_PI / 14.0), 1e-12);
  const double w1 = M1.omega[0], w2 = M1.omega[1];
  assert_rel(M1.a0, 2 * w1 * w2 * 0.05 / (w1 + w2), TOL_RAYLEIGH);
  assert_rel(M1.a1, 2 * 0.05 / (w1 + w2), TOL_RAYLEIGH);
  /* xi_r = a0/(2 w_r) + a1 w_r/2 = zeta at both modes, and from phi^T C phi */
  assert_close(M1.a0 / (2 * w1) + M1.a1 * w1 / 2, 0.05, TOL_RAYLEIGH);
  assert_close(M1.a0 / (2 * w2) + M1.a1 * w2 / 2, 0.05, TOL_RAYLEIGH);
  assert_ok(rths_la_gen_eig(n, MX.K_IP, D.M, W2, Phi));
  assert_close(modal_xi(n, MX.C, Phi, sqrt(W2[0])), 0.05, TOL_RAYLEIGH);
  assert_close(modal_xi(n, MX.C, Phi + n, sqrt(W2[1])), 0.05, TOL_RAYLEIGH);
  assert_true(modal_xi(n, MX.C, Phi + 2 * n, sqrt(W2[2])) > 0.05); /* stiffness-prop. */
}

/* Seed 003: 10-story shear frame, m = 1 kg, k = m (w1 / (2 sin(pi/42)))^2 for f1 = 1 Hz
 * (1767.3 N/m), stories as LINEAR elements; Rayleigh 2 % at modes 1 and 3. */
static void test_seed003_frame(void **st) {
  (void)st;
  const uint32_t n = 10;
  const double kx = pow(2 * RTHS_PI / (2 * sin(RTHS_PI / 42.0)), 2.0);
  assert_close(kx, 1767.3, 0.05);
  const double ks[2] = {kx, 1767.3};
  for (int pass = 0; pass < 2; ++pass) {
    rths_model_desc_init(&D);
    D.n = n;
    double mm[10];
    for (uint32_t i = 0; i < n; ++i) mm[i] = 1.0;
    rths_model_desc_set_diag_mass(&D, n, mm);
    D.n_elem = n;
    for (uint32_t i = 0; i < n; ++i) {
      D.elem[i].type = RTHS_ELEM_LINEAR;
      D.elem[i].dof_i = (int32_t)i - 1;
      D.elem[i].dof_j = (int32_t)i;
      D.elem[i].p[RTHS_LIN_K] = ks[pass];
    }
    D.damping = RTHS_DAMP_RAYLEIGH;
    D.zeta = 0.02;
    D.mode_a = 1;
    D.mode_b = 3;
    assert_ok(rths_model_prepare(&M1, &D, &MX));
    const double f1 = M1.omega[0] / (2 * RTHS_PI);
    if (pass == 0) assert_rel(f1, 1.0, TOL_F1);
    else assert_close(f1, 1.000, 5e-5); /* the seed's rounded k: f1 = 1.000 Hz */
    const double wa = M1.omega[0], wb = M1.omega[2];
    assert_close(M1.a0 / (2 * wa) + M1.a1 * wa / 2, 0.02, TOL_RAYLEIGH);
    assert_close(M1.a0 / (2 * wb) + M1.a1 * wb / 2, 0.02, TOL_RAYLEIGH);
    assert_ok(rths_la_gen_eig(n, MX.K_IP, D.M, W2, Phi));
    assert_close(modal_xi(n, MX.C, Phi, wa), 0.02, TOL_RAYLEIGH);
    assert_close(modal_xi(n, MX.C, Phi + 2 * n, wb), 0.02, TOL_RAYLEIGH);
    /* between the two modes the Rayleigh ratio is below zeta */
    assert_true(modal_xi(n, MX.C, Phi + n, M1.omega[1]) < 0.02);
  }
}

/* a small valid model used by the rejection tests */
static void base_desc(void) {
  rths_model_desc_init(&D);
  D.n = 3;
  const double mm[3] = {2.0, 1.5, 1.0};
  rths_model_desc_set_diag_mass(&D, 3, mm);
  const double K[9] = {300, -100, 0, -100, 200, -100, 0, -100, 100};
  memcpy(D.K_lin, K, sizeof K);
  D.damping = RTHS_DAMP_RAYLEIGH;
  D.zeta = 0.05;
  D.mode_a = 1;
  D.mode_b = 2;
  D.n_elem = 1;
  D.elem[0].type = RTHS_ELEM_LINEAR;
  D.elem[0].dof_i = 0;
  D.elem[0].dof_j = 1;
  D.elem[0].p[RTHS_LIN_K] = 50.0;
  D.n_act = 1;
  D.act[0].dof_j = 0;
  D.act[0].k_est = 10.0;
  D.n_samples = 4;
  D.ag_count = 4;
  D.ag_dt = 0.01;
  D.n_loads = 1;
  D.loads[0].kind = RTHS_LOAD_RAMP;
  D.loads[0].amplitude = 1.0;
  D.loads[0].period = 2.0;
}

typedef void (*mutator)(void);
static void m_n0(void) { D.n = 0; }
static void m_ncap(void) { D.n = RTHS_MAX_DOF + 1; }
static void m_ecap(void) { D.n_elem = RTHS_MAX_ELEM + 1; }
static void m_acap(void) { D.n_act = RTHS_MAX_ACT + 1; }
static void m_lcap(void) { D.n_loads = RTHS_MAX_LOADS + 1; }
static void m_scap(void) { D.n_samples = RTHS_MAX_LOAD_SAMPLES + 1; }
static void m_nanM(void) { D.M[4] = NAN; }
static void m_infK(void) { D.K_lin[1] = INFINITY; D.K_lin[3] = INFINITY; }
static void m_nanS(void) { D.samples[2] = NAN; }
static void m_nanL(void) { D.loads[0].dist[1] = NAN; }
static void m_nanA(void) { D.act[0].k_est = NAN; }
static void m_nanE(void) { D.elem[0].p[RTHS_LIN_K] = NAN; }
static void m_massN(void) { D.M[0] = -1.0; }
static void m_massA(void) { D.M[1] = 0.5; }
static void m_ksym(void) { D.K_lin[1] = -90.0; }
static void m_kdiag(void) { D.K_lin[8] = -1.0; }
static void m_zeta(void) { D.zeta = -0.01; }
static void m_mode0(void) { D.mode_a = 0; }
static void m_mode4(void) { D.mode_b = 4; }
static void m_modeq(void) { D.mode_b = 1; }
static void m_dkind(void) { D.damping = 7; }
static void m_cgiven(void) { D.damping = RTHS_DAMP_GIVEN; D.C[1] = 1.0; }
static void m_etype(void) { D.elem[0].type = 0; }
static void m_edof(void) { D.elem[0].dof_j = 3; }
static void m_eparam(void) { D.elem[0].p[RTHS_LIN_C] = -2.0; }
static void m_curee(void) { curee_table5(&D.elem[0], 0, 1); D.elem[0].p[RTHS_CUREE_R2] = 0.1; }
static void m_xdof(void) { D.act[0].dof_j = 5; }
static void m_xdof2(void) { D.act[0].dof_i = 0; }
static void m_xk(void) { D.act[0].k_est = -1.0; }
static void m_xscale(void) { D.act[0].force_scale = 0.0; }
static void m_lkind(void) { D.loads[0].kind = 9; }
static void m_lper(void) { D.loads[0].period = 0.0; }
static void m_lt0(void) { D.loads[0].t0 = -1.0; }
static void m_ltab(void) { D.loads[0].kind = RTHS_LOAD_TABLE; D.loads[0].dt = 0.1;
                           D.loads[0].offset = 3; D.loads[0].count = 2; }
static void m_agdt(void) { D.ag_dt = 0.0; }
static void m_agpool(void) { D.ag_offset = 1; }
static void m_sine(void) { D.loads[0].kind = RTHS_LOAD_SINE_TRAIN; D.loads[0].n_cycles = 0; }

static void test_rejections_leave_model_unchanged(void **st) {
  (void)st;
  struct { mutator f; rths_status code; const char *what; } cases[] = {
      {m_n0, RTHS_E_SIZE, "n = 0"},
      {m_ncap, RTHS_E_CAPACITY, "n > MAX_DOF"},
      {m_ecap, RTHS_E_CAPACITY, "n_elem"},
      {m_acap, RTHS_E_CAPACITY, "n_act"},
      {m_lcap, RTHS_E_CAPACITY, "n_loads"},
      {m_scap, RTHS_E_CAPACITY, "n_samples"},
      {m_nanM, RTHS_E_NONFINITE, "NaN in M"},
      {m_infK, RTHS_E_NONFINITE, "Inf in K"},
      {m_nanS, RTHS_E_NONFINITE, "NaN sample"},
      {m_nanL, RTHS_E_NONFINITE, "NaN dist"},
      {m_nanA, RTHS_E_NONFINITE, "NaN k_est"},
      {m_nanE, RTHS_E_NONFINITE, "NaN elem param"},
      {m_massN, RTHS_E_MODEL_MASS, "M not PD"},
      {m_massA, RTHS_E_MODEL_MASS, "M not symmetric"},
      {m_ksym, RTHS_E_MODEL_STIFFNESS, "K not symmetric"},
      {m_kdiag, RTHS_E_MODEL_STIFFNESS, "K negative diagonal"},
      {m_zeta, RTHS_E_MODEL_DAMPING, "zeta < 0"},
      {m_mode0, RTHS_E_MODEL_DAMPING, "mode 0"},
      {m_mode4, RTHS_E_MODEL_DAMPING, "mode > n"},
      {m_modeq, RTHS_E_MODEL_DAMPING, "equal modes"},
      {m_dkind, RTHS_E_MODEL_DAMPING, "damping kind"},
      {m_cgiven, RTHS_E_MODEL_DAMPING, "given C not symmetric"},
      {m_etype, RTHS_E_MODEL_ELEM_TYPE, "element type"},
      {m_edof, RTHS_E_MODEL_ELEM_DOF, "element dof"},
      {m_eparam, RTHS_E_MODEL_ELEM_PARAM, "element param"},
      {m_curee, RTHS_E_MODEL_CUREE_PARAM, "CUREE r2 > 0"},
      {m_xdof, RTHS_E_MODEL_EXP_DOF, "actuator dof_j"},
      {m_xdof2, RTHS_E_MODEL_EXP_DOF, "actuator i == j"},
      {m_xk, RTHS_E_RANGE, "k_est < 0"},
      {m_xscale, RTHS_E_RANGE, "force_scale 0"},
      {m_lkind, RTHS_E_MODEL_LOAD, "load kind"},
      {m_lper, RTHS_E_MODEL_LOAD, "ramp period 0"},
      {m_lt0, RTHS_E_MODEL_LOAD, "t0 < 0"},
      {m_ltab, RTHS_E_MODEL_LOAD, "table outside pool"},
      {m_agdt, RTHS_E_MODEL_LOAD, "ag_dt 0"},
      {m_agpool, RTHS_E_MODEL_LOAD, "record outside pool"},
      {m_sine, RTHS_E_MODEL_LOAD, "sine n_cycles 0"},
  };
  base_desc();
  assert_ok(rths_model_prepare(&M1, &D, &MX));
  /* advance the prepared model so that its state is not the virgin one */
  double u[3] = {0.01, 0.02, 0.03}, v[3] = {0, 0, 0}, R[3];
  assert_ok(rths_model_restoring(&M1, u, v, 0.01, R));
  rths_model_commit(&M1);
  memcpy(&SNAP, &M1, sizeof(SNAP));
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
    base_desc();
    cases[c].f();
    const rths_status s = rths_model_prepare(&M1, &D, &MX);
    if (s != cases[c].code) print_error("case '%s': got %d\n", cases[c].what, (int)s);
    assert_int_equal(s, cases[c].code);
    assert_int_equal(memcmp(&SNAP, &M1, sizeof(SNAP)), 0);
  }
  assert_int_equal(rths_model_prepare(NULL, &D, &MX), RTHS_E_NULL);
  assert_int_equal(rths_model_prepare(&M1, &D, NULL), RTHS_E_NULL);
}

/* restoring force, tangent and actuator map on a 3-DOF model against hand assembly */
static void test_restoring_tangent_actuators(void **st) {
  (void)st;
  base_desc();
  D.n_elem = 2;
  D.elem[1].type = RTHS_ELEM_BILINEAR;
  D.elem[1].dof_i = -1;
  D.elem[1].dof_j = 2;
  D.elem[1].p[RTHS_BIL_E] = 1000.0;
  D.elem[1].p[RTHS_BIL_FY] = 5.0;
  D.elem[1].p[RTHS_BIL_B] = 0.1;
  D.act[0].dof_i = 1;
  D.act[0].dof_j = 2;
  D.act[0].c_est = 3.0;
  D.act[0].force_scale = 2.5;
  assert_ok(rths_model_prepare(&M1, &D, &MX));
  /* K_init = K_lin + 50 w01 w01^T + 1000 e2 e2^T; K_IP adds 10 w12 w12^T */
  assert_close(MX.K_init[0], 350.0, 1e-12);
  assert_close(MX.K_init[1 + 1 * 3], 250.0, 1e-12);
  assert_close(MX.K_init[0 + 1 * 3], -150.0, 1e-12);
  assert_close(MX.K_init[2 + 2 * 3], 1100.0, 1e-12);
  assert_close(MX.K_IP[2 + 2 * 3], 1110.0, 1e-12);
  assert_close(MX.K_IP[1 + 2 * 3], -110.0, 1e-12);
  assert_close(MX.C_IP[2 + 2 * 3] - MX.C[2 + 2 * 3], 3.0, 1e-12);
  assert_close(MX.C_IP[1 + 2 * 3] - MX.C[1 + 2 * 3], -3.0, 1e-12);
  /* K_init not kept (mx->K_init = NULL, as exec stages every kind but NEWMARK_MOD):
   * built in K_IP's storage, the same K_IP, C, C_IP and run state bit for bit; and the
   * model's own C as mx->C (exec: no copy) gives the same C */
  {
    static rths_model_mats_store S2;
    static rths_model M2;
    rths_model_mats m2 = rths_model_mats_of(&S2);
    m2.K_init = NULL;
    m2.C = M2.C;
    assert_ok(rths_model_prepare(&M2, &D, &m2));
    assert_memory_equal(S2.K_IP, MX.K_IP, sizeof(double) * 9);
    assert_memory_equal(M2.C, MX.C, sizeof(double) * 9);
    assert_memory_equal(S2.C_IP, MX.C_IP, sizeof(double) * 9);
    assert_memory_equal(M2.omega, M1.omega, sizeof(double) * 3);
    assert_memory_equal(M2.K_lin, M1.K_lin, sizeof(double) * 9);
    m2.K_IP = NULL; /* K_IP is always needed (the modes) */
    assert_int_equal(rths_model_prepare(&M2, &D, &m2), RTHS_E_NULL);
  }
  const double u[3] = {0.01, -0.02, 0.05}, v[3] = {0.1, 0.2, 0.3};
  double R[3];
  assert_ok(rths_model_restoring(&M1, u, v, 0.01, R));
  /* K_lin u = (300*0.01+100*0.02, -1 - 4 - 5, 2 + 5) = (5, -10, 7);
   * linear 50 (u1-u0) = -1.5 -> R1 -1.5, R0 +1.5;
   * bilinear at 0.05: yielded, f = 0.1*1000*0.05 + 0.9*5 = 9.5, k = 100 */
  assert_close(R[0], 5.0 + 1.5, 1e-12);
  assert_close(R[1], -10.0 - 1.5, 1e-12);
  assert_close(R[2], 7.0 + 9.5, 1e-12);
  rths_model_tangent(&M1, KT);
  assert_close(KT[2 + 2 * 3], 100.0 + 100.0, 1e-12);
  assert_close(KT[0], 350.0, 1e-12);
  /* trial not committed: the same trial again gives the same R */
  double R2[3];
  assert_ok(rths_model_restoring(&M1, u, v, 0.01, R2));
  assert_true(R2[0] == R[0] && R2[1] == R[1] && R2[2] == R[2]);
  double d_act[1];
  rths_model_exp_disp(&M1, u, d_act);
  assert_close(d_act[0], 0.07, 1e-15);
  const double fm[1] = {4.0};
  double Rx[3] = {0, 0, 0};
  rths_model_exp_force(&M1, fm, Rx);
  assert_close(Rx[2], 10.0, 0.0);
  assert_close(Rx[1], -10.0, 0.0);
  assert_close(Rx[0], 0.0, 0.0);
  /* non-finite input rejected, states untouched */
  const double bad[3] = {0, NAN, 0};
  assert_int_equal(rths_model_restoring(&M1, bad, v, 0.01, R), RTHS_E_NONFINITE);
  static rths_model blank;
  assert_int_equal(rths_model_restoring(&blank, u, v, 0.01, R), RTHS_E_EXEC_NO_CONFIG);
}

/* every element type present; 1e5 steps of restoring / commit / load / tangent /
 * actuator map with zero heap calls */
static void test_no_heap_all_elements(void **st) {
  (void)st;
  rths_model_desc_init(&D);
  const uint32_t n = 6;
  D.n = n;
  double mm[6] = {1, 1, 1, 1, 1, 1};
  rths_model_desc_set_diag_mass(&D, n, mm);
  D.damping = RTHS_DAMP_RAYLEIGH;
  D.zeta = 0.05;
  D.mode_a = 1;
  D.mode_b = 2;
  D.n_elem = 6;
  rths_elem_desc *e = D.elem;
  e[0].type = RTHS_ELEM_LINEAR; e[0].dof_i = -1; e[0].dof_j = 0;
  e[0].p[RTHS_LIN_K] = 2000; e[0].p[RTHS_LIN_C] = 1;
  e[1].type = RTHS_ELEM_BILINEAR; e[1].dof_i = 0; e[1].dof_j = 1;
  e[1].p[RTHS_BIL_E] = 2000; e[1].p[RTHS_BIL_FY] = 10; e[1].p[RTHS_BIL_B] = 0.05;
  e[2].type = RTHS_ELEM_BOUCWEN; e[2].dof_i = 1; e[2].dof_j = 2;
  e[2].p[RTHS_BW_ALPHA] = 0.1; e[2].p[RTHS_BW_K0] = 2000; e[2].p[RTHS_BW_N] = 2;
  e[2].p[RTHS_BW_GAMMA] = 5e3; e[2].p[RTHS_BW_BETA] = 5e3; e[2].p[RTHS_BW_A0] = 1;
  e[2].p[RTHS_BW_DELTA_A] = 1e-3; e[2].p[RTHS_BW_TOL] = 1e-12; e[2].p[RTHS_BW_MAXITER] = 50;
  curee_table5(&e[3], 2, 3);
  e[3].p[RTHS_CUREE_K0] = 2000; e[3].p[RTHS_CUREE_F0] = 20; e[3].p[RTHS_CUREE_FI] = 2;
  e[3].p[RTHS_CUREE_DU] = 0.05;
  e[4].type = RTHS_ELEM_VISCOUS_TOGGLE; e[4].dof_i = 3; e[4].dof_j = 4;
  e[4].p[RTHS_VT_C0] = 10; e[4].p[RTHS_VT_F] = 1.58;
  e[5].type = RTHS_ELEM_MAXWELL; e[5].dof_i = 4; e[5].dof_j = 5;
  e[5].p[RTHS_MX_KD] = 1e5; e[5].p[RTHS_MX_CD] = 50; e[5].p[RTHS_MX_ALPHA] = 0.5;
  D.K_lin[5 + 5 * n] = 100;
  D.n_act = 1;
  D.act[0].dof_i = 4; D.act[0].dof_j = 5; D.act[0].k_est = 500;
  for (uint32_t i = 0; i < n; ++i) D.iota[i] = 1;
  D.n_samples = 1000;
  for (uint32_t k = 0; k < 1000; ++k) D.samples[k] = sin(0.05 * k);
  D.ag_count = 1000; D.ag_dt = 0.01;
  D.n_loads = 2;
  D.loads[0].kind = RTHS_LOAD_SINE_TRAIN; D.loads[0].amplitude = 1; D.loads[0].period = 1;
  D.loads[0].n_cycles = 3; D.loads[0].dist[5] = 1;
  D.loads[1].kind = RTHS_LOAD_TABLE; D.loads[1].amplitude = 2; D.loads[1].dt = 0.02;
  D.loads[1].count = 500; D.loads[1].offset = 100; D.loads[1].dist[2] = 1;
  assert_ok(rths_model_prepare(&M1, &D, &MX));
  double u[6], v[6], R[6], F[6], da[1];
  const double dt = 1.0 / 1024, fm[1] = {1.0};
  int bad = 0;
  alloc_hook_start();
  for (int s = 0; s < 100000; ++s) {
    const double t = s * dt;
    for (uint32_t i = 0; i < n; ++i) {
      u[i] = 0.02 * (i + 1) * sin(2 * RTHS_PI * 0.5 * t);
      v[i] = 0.02 * (i + 1) * 2 * RTHS_PI * 0.5 * cos(2 * RTHS_PI * 0.5 * t);
    }
    if (rths_model_restoring(&M1, u, v, dt, R) != RTHS_OK) bad++;
    rths_model_exp_disp(&M1, u, da);
    rths_model_exp_force(&M1, fm, R);
    rths_model_commit(&M1);
    rths_model_load(&M1, t, F);
    if ((s & 1023) == 0) rths_model_tangent(&M1, KT);
    if (!rths_la_all_finite(n, R) || !rths_la_all_finite(n, F)) bad++;
  }
  const size_t allocs = alloc_hook_stop();
  if (alloc_hook_available()) assert_int_equal(allocs, 0);
  assert_int_equal(bad, 0);
}

int main(void) {
  rths_model_desc_bind_store(&D, &DS);
  MX = rths_model_mats_of(&MXS);
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_seed001_wall),
      cmocka_unit_test(test_seed003_frame),
      cmocka_unit_test(test_rejections_leave_model_unchanged),
      cmocka_unit_test(test_restoring_tangent_actuators),
      cmocka_unit_test(test_no_heap_all_elements),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
