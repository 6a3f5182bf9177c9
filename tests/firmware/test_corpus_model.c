/* test_corpus_model.c -- bad-input corpus, model side: record decoding
 * (rths_cfg_decode_model_record) and validation (rths_model_prepare).
 *
 * Each row: description, a mutation of a valid baseline (or a record payload), the
 * exact rths_status (message checked too, tests/corpus/corpus.h).  "No state change":
 *   decode rows  -- the description's counts (n, n_elem, n_loads, n_act, n_samples)
 *                   are unchanged by a rejected record;
 *   prepare rows -- the prepared model is byte for byte the one before the call.
 * Baseline: 3-DOF shear building, Rayleigh damping (modes 1 and 3), ground motion, a
 * ramp and a table load, one element of each of the 6 types, 2 actuators. */
#include <string.h>
#include "testutil.h"
#include "../corpus/corpus.h"
#include "rths/limits.h"
#include "rths/model.h"

static rths_model_desc D;
static rths_model_desc_store DS; /* its K_lin, C, samples (rths_model_desc_bind) */
static rths_model M, SNAP;
static rths_model_mats_store MXS;
static rths_model_mats MX; /* configuration-time matrices (scratch) */

enum { E_LIN, E_BIL, E_BW, E_CU, E_VT, E_MX, N_EL };

static void baseline(rths_model_desc *d) {
  rths_model_desc_init(d);
  const uint32_t n = 3;
  const double m[3] = {1000, 1000, 800}, k = 1e6;
  d->n = n;
  rths_model_desc_set_diag_mass(d, n, m);
  /* shear building: K = k [2 -1 0; -1 2 -1; 0 -1 1] */
  const double K[9] = {2 * k, -k, 0, -k, 2 * k, -k, 0, -k, k};
  memcpy(d->K_lin, K, sizeof K);
  d->damping = RTHS_DAMP_RAYLEIGH;
  d->zeta = 0.05;
  d->mode_a = 1;
  d->mode_b = 3;
  for (uint32_t i = 0; i < n; ++i) d->iota[i] = 1.0;
  /* ground: 4 samples at 0.01 s */
  const double ag[4] = {0.0, 1.0, -1.0, 0.0};
  memcpy(d->samples, ag, sizeof ag);
  d->n_samples = 4;
  d->ag_offset = 0;
  d->ag_count = 4;
  d->ag_dt = 0.01;
  d->ag_scale = 1.0;
  /* a ramp and a table (2 samples after the record) */
  d->n_loads = 2;
  d->loads[0].kind = RTHS_LOAD_RAMP;
  d->loads[0].amplitude = 1e3;
  d->loads[0].period = 0.5;
  d->loads[0].dist[2] = 1.0;
  d->samples[4] = 0.0;
  d->samples[5] = 1.0;
  d->n_samples = 6;
  d->loads[1].kind = RTHS_LOAD_TABLE;
  d->loads[1].amplitude = 1.0;
  d->loads[1].offset = 4;
  d->loads[1].count = 2;
  d->loads[1].dt = 0.1;
  d->loads[1].dist[1] = 1.0;
  /* one element of each type, ground -> DOF 0 or between DOFs */
  d->n_elem = N_EL;
  for (uint32_t e = 0; e < N_EL; ++e) {
    d->elem[e].type = e + 1;
    d->elem[e].dof_i = (int32_t)(e % 3) - 1;
    d->elem[e].dof_j = (int32_t)(e % 3);
  }
  double *p = d->elem[E_LIN].p;
  p[RTHS_LIN_K] = 1e5; p[RTHS_LIN_C] = 10;
  p = d->elem[E_BIL].p;
  p[RTHS_BIL_E] = 1e6; p[RTHS_BIL_FY] = 1e4; p[RTHS_BIL_B] = 0.05;
  p = d->elem[E_BW].p;
  p[RTHS_BW_ALPHA] = 0.1; p[RTHS_BW_K0] = 1e5; p[RTHS_BW_N] = 1; p[RTHS_BW_GAMMA] = 50;
  p[RTHS_BW_BETA] = 50; p[RTHS_BW_A0] = 1; p[RTHS_BW_TOL] = 1e-12; p[RTHS_BW_MAXITER] = 50;
  p = d->elem[E_CU].p; /* seed 002 wall in SI (test_elem_curee.c) */
  p[RTHS_CUREE_F0] = 22241.1; p[RTHS_CUREE_FI] = 2579.97; p[RTHS_CUREE_DU] = 0.096774;
  p[RTHS_CUREE_K0] = 1544600.0; p[RTHS_CUREE_R1] = 0.067; p[RTHS_CUREE_R2] = -0.132;
  p[RTHS_CUREE_R3] = 1.164; p[RTHS_CUREE_R4] = 0.012; p[RTHS_CUREE_ALPHA] = 0.75;
  p[RTHS_CUREE_BETA] = 1.10;
  p = d->elem[E_VT].p;
  p[RTHS_VT_C0] = 1e4; p[RTHS_VT_F] = 2.0;
  p = d->elem[E_MX].p;
  p[RTHS_MX_KD] = 1e6; p[RTHS_MX_CD] = 1e4; p[RTHS_MX_ALPHA] = 0.5; p[RTHS_MX_NSUB] = 0;
  /* actuators: ground -> 0, 1 -> 2 */
  d->n_act = 2;
  d->act[0].dof_i = -1; d->act[0].dof_j = 0; d->act[0].k_est = 1e5;
  d->act[1].dof_i = 1; d->act[1].dof_j = 2; d->act[1].c_est = 100;
}

/* ---- prepare rows: a mutation of the baseline ------------------------------------- */
#define EP(e, i) d->elem[e].p[i]
#define PREP_CASES(X)                                                                      \
  X("n = 0", RTHS_E_SIZE, d->n = 0)                                                         \
  X("n > RTHS_MAX_DOF", RTHS_E_CAPACITY, d->n = RTHS_MAX_DOF + 1)                           \
  X("n_elem > RTHS_MAX_ELEM", RTHS_E_CAPACITY, d->n_elem = RTHS_MAX_ELEM + 1)               \
  X("n_act > RTHS_MAX_ACT", RTHS_E_CAPACITY, d->n_act = RTHS_MAX_ACT + 1)                   \
  X("n_loads > RTHS_MAX_LOADS", RTHS_E_CAPACITY, d->n_loads = RTHS_MAX_LOADS + 1)           \
  X("n_samples > RTHS_MAX_LOAD_SAMPLES", RTHS_E_CAPACITY,                                   \
    d->n_samples = RTHS_MAX_LOAD_SAMPLES + 1)                                               \
  X("NaN in M", RTHS_E_NONFINITE, d->M[4] = NAN)                                            \
  X("Inf in M off-diagonal", RTHS_E_NONFINITE, d->M[1] = INFINITY)                          \
  X("NaN in K_lin", RTHS_E_NONFINITE, d->K_lin[8] = NAN)                                    \
  X("-Inf in K_lin", RTHS_E_NONFINITE, d->K_lin[0] = -INFINITY)                             \
  X("NaN in iota", RTHS_E_NONFINITE, d->iota[2] = NAN)                                      \
  X("NaN in C (GIVEN)", RTHS_E_NONFINITE, d->damping = RTHS_DAMP_GIVEN; d->C[3] = NAN)      \
  X("NaN zeta (Rayleigh)", RTHS_E_NONFINITE, d->zeta = NAN)                                 \
  X("NaN in ground motion", RTHS_E_NONFINITE, d->samples[1] = NAN)                          \
  X("Inf in a table sample", RTHS_E_NONFINITE, d->samples[5] = INFINITY)                    \
  X("NaN ag_dt", RTHS_E_NONFINITE, d->ag_dt = NAN)                                          \
  X("Inf ag_scale", RTHS_E_NONFINITE, d->ag_scale = INFINITY)                               \
  X("NaN load amplitude", RTHS_E_NONFINITE, d->loads[0].amplitude = NAN)                    \
  X("Inf load t0", RTHS_E_NONFINITE, d->loads[0].t0 = INFINITY)                             \
  X("NaN load distribution", RTHS_E_NONFINITE, d->loads[1].dist[0] = NAN)                   \
  X("NaN k_est", RTHS_E_NONFINITE, d->act[0].k_est = NAN)                                   \
  X("Inf force_scale", RTHS_E_NONFINITE, d->act[1].force_scale = INFINITY)                  \
  X("M not symmetric", RTHS_E_MODEL_MASS, d->M[1] = 10.0)                                   \
  X("M negative diagonal", RTHS_E_MODEL_MASS, d->M[4] = -1000.0)                            \
  X("M zero diagonal (massless DOF)", RTHS_E_MODEL_MASS, d->M[8] = 0.0)                     \
  X("M singular coupling [1 1; 1 1]", RTHS_E_MODEL_MASS, d->M[1] = d->M[3] = 1000.0)        \
  X("M indefinite coupling", RTHS_E_MODEL_MASS, d->M[1] = d->M[3] = 2000.0)                 \
  X("K_lin not symmetric", RTHS_E_MODEL_STIFFNESS, d->K_lin[1] = -2e6)                      \
  X("K_lin negative diagonal", RTHS_E_MODEL_STIFFNESS, d->K_lin[8] = -1e6)                  \
  X("damping kind 3", RTHS_E_MODEL_DAMPING, d->damping = 3)                                 \
  X("zeta < 0", RTHS_E_MODEL_DAMPING, d->zeta = -0.01)                                      \
  X("Rayleigh mode_a = 0", RTHS_E_MODEL_DAMPING, d->mode_a = 0)                             \
  X("Rayleigh mode_b > n", RTHS_E_MODEL_DAMPING, d->mode_b = 4)                             \
  X("Rayleigh equal modes", RTHS_E_MODEL_DAMPING, d->mode_b = 1)                            \
  X("Rayleigh mode with zero frequency", RTHS_E_MODEL_DAMPING,                              \
    memset(d->K_lin, 0, sizeof DS.K_lin); d->n_elem = 0; d->n_act = 0)                      \
  X("GIVEN C not symmetric", RTHS_E_MODEL_DAMPING, d->damping = RTHS_DAMP_GIVEN;            \
    d->C[1] = 5.0)                                                                          \
  X("element type 0", RTHS_E_MODEL_ELEM_TYPE, d->elem[E_LIN].type = 0)                      \
  X("element type 7", RTHS_E_MODEL_ELEM_TYPE, d->elem[E_MX].type = 7)                       \
  X("element dof_j = n", RTHS_E_MODEL_ELEM_DOF, d->elem[E_LIN].dof_j = 3)                   \
  X("element dof_j < 0", RTHS_E_MODEL_ELEM_DOF, d->elem[E_LIN].dof_j = -1)                  \
  X("element dof_i = -2", RTHS_E_MODEL_ELEM_DOF, d->elem[E_BIL].dof_i = -2)                 \
  X("element dof_i = n", RTHS_E_MODEL_ELEM_DOF, d->elem[E_BIL].dof_i = 3)                   \
  X("element dof_i = dof_j", RTHS_E_MODEL_ELEM_DOF, d->elem[E_BIL].dof_i = 1)               \
  X("NaN element parameter", RTHS_E_NONFINITE, EP(E_BW, RTHS_BW_GAMMA) = NAN)               \
  X("Inf CUREE parameter", RTHS_E_NONFINITE, EP(E_CU, RTHS_CUREE_K0) = INFINITY)            \
  X("LINEAR c < 0", RTHS_E_MODEL_ELEM_PARAM, EP(E_LIN, RTHS_LIN_C) = -1)                    \
  X("BILINEAR E = 0", RTHS_E_MODEL_ELEM_PARAM, EP(E_BIL, RTHS_BIL_E) = 0)                   \
  X("BILINEAR Fy < 0", RTHS_E_MODEL_ELEM_PARAM, EP(E_BIL, RTHS_BIL_FY) = -1e4)              \
  X("BILINEAR b = 1", RTHS_E_MODEL_ELEM_PARAM, EP(E_BIL, RTHS_BIL_B) = 1.0)                 \
  X("BILINEAR b < 0", RTHS_E_MODEL_ELEM_PARAM, EP(E_BIL, RTHS_BIL_B) = -0.1)                \
  X("BOUCWEN alpha > 1", RTHS_E_MODEL_ELEM_PARAM, EP(E_BW, RTHS_BW_ALPHA) = 1.5)            \
  X("BOUCWEN k0 = 0", RTHS_E_MODEL_ELEM_PARAM, EP(E_BW, RTHS_BW_K0) = 0)                    \
  X("BOUCWEN n < 1", RTHS_E_MODEL_ELEM_PARAM, EP(E_BW, RTHS_BW_N) = 0.5)                    \
  X("BOUCWEN n > 50", RTHS_E_MODEL_ELEM_PARAM, EP(E_BW, RTHS_BW_N) = 51)                    \
  X("BOUCWEN gamma + beta = 0", RTHS_E_MODEL_ELEM_PARAM, EP(E_BW, RTHS_BW_BETA) = -50)      \
  X("BOUCWEN A0 = 0", RTHS_E_MODEL_ELEM_PARAM, EP(E_BW, RTHS_BW_A0) = 0)                    \
  X("BOUCWEN deltaA < 0", RTHS_E_MODEL_ELEM_PARAM, EP(E_BW, RTHS_BW_DELTA_A) = -1e-3)       \
  X("BOUCWEN deltaNu < 0", RTHS_E_MODEL_ELEM_PARAM, EP(E_BW, RTHS_BW_DELTA_NU) = -1e-3)     \
  X("BOUCWEN deltaEta < 0", RTHS_E_MODEL_ELEM_PARAM, EP(E_BW, RTHS_BW_DELTA_ETA) = -1e-3)   \
  X("BOUCWEN tol = 0", RTHS_E_MODEL_ELEM_PARAM, EP(E_BW, RTHS_BW_TOL) = 0)                  \
  X("BOUCWEN maxiter = 0", RTHS_E_MODEL_ELEM_PARAM, EP(E_BW, RTHS_BW_MAXITER) = 0)          \
  X("BOUCWEN maxiter = 201", RTHS_E_MODEL_ELEM_PARAM, EP(E_BW, RTHS_BW_MAXITER) = 201)      \
  X("BOUCWEN maxiter = 2.5", RTHS_E_MODEL_ELEM_PARAM, EP(E_BW, RTHS_BW_MAXITER) = 2.5)      \
  X("CUREE K0 = 0", RTHS_E_MODEL_CUREE_PARAM, EP(E_CU, RTHS_CUREE_K0) = 0)                  \
  X("CUREE F0 < 0", RTHS_E_MODEL_CUREE_PARAM, EP(E_CU, RTHS_CUREE_F0) = -1)                 \
  X("CUREE FI < 0", RTHS_E_MODEL_CUREE_PARAM, EP(E_CU, RTHS_CUREE_FI) = -1)                 \
  X("CUREE delta_u = 0", RTHS_E_MODEL_CUREE_PARAM, EP(E_CU, RTHS_CUREE_DU) = 0)             \
  X("CUREE r1 = 1", RTHS_E_MODEL_CUREE_PARAM, EP(E_CU, RTHS_CUREE_R1) = 1.0)                \
  X("CUREE r2 = 0", RTHS_E_MODEL_CUREE_PARAM, EP(E_CU, RTHS_CUREE_R2) = 0.0)                \
  X("CUREE r3 < r4", RTHS_E_MODEL_CUREE_PARAM, EP(E_CU, RTHS_CUREE_R3) = 0.01)              \
  X("CUREE r4 = 0", RTHS_E_MODEL_CUREE_PARAM, EP(E_CU, RTHS_CUREE_R4) = 0.0)                \
  X("CUREE alpha > 1", RTHS_E_MODEL_CUREE_PARAM, EP(E_CU, RTHS_CUREE_ALPHA) = 1.5)          \
  X("CUREE beta < 1", RTHS_E_MODEL_CUREE_PARAM, EP(E_CU, RTHS_CUREE_BETA) = 0.9)            \
  X("CUREE pinching line above envelope", RTHS_E_MODEL_CUREE_PARAM,                         \
    EP(E_CU, RTHS_CUREE_FI) = 1e6)                                                          \
  X("VISCOUS_TOGGLE C0 < 0", RTHS_E_MODEL_ELEM_PARAM, EP(E_VT, RTHS_VT_C0) = -1)            \
  X("MAXWELL K_D = 0", RTHS_E_MODEL_ELEM_PARAM, EP(E_MX, RTHS_MX_KD) = 0)                   \
  X("MAXWELL C_D < 0", RTHS_E_MODEL_ELEM_PARAM, EP(E_MX, RTHS_MX_CD) = -1e4)                \
  X("MAXWELL alpha < 0.05", RTHS_E_MODEL_ELEM_PARAM, EP(E_MX, RTHS_MX_ALPHA) = 0.04)        \
  X("MAXWELL alpha > 1", RTHS_E_MODEL_ELEM_PARAM, EP(E_MX, RTHS_MX_ALPHA) = 1.2)            \
  X("MAXWELL nsub = 65", RTHS_E_MODEL_ELEM_PARAM, EP(E_MX, RTHS_MX_NSUB) = 65)              \
  X("MAXWELL nsub = 2.5", RTHS_E_MODEL_ELEM_PARAM, EP(E_MX, RTHS_MX_NSUB) = 2.5)            \
  X("actuator dof_j = n", RTHS_E_MODEL_EXP_DOF, d->act[0].dof_j = 3)                        \
  X("actuator dof_j < 0", RTHS_E_MODEL_EXP_DOF, d->act[0].dof_j = -1)                       \
  X("actuator dof_i = -2", RTHS_E_MODEL_EXP_DOF, d->act[1].dof_i = -2)                      \
  X("actuator dof_i = dof_j", RTHS_E_MODEL_EXP_DOF, d->act[1].dof_i = 2)                    \
  X("actuator k_est < 0", RTHS_E_RANGE, d->act[0].k_est = -1.0)                             \
  X("actuator c_est < 0", RTHS_E_RANGE, d->act[1].c_est = -1.0)                             \
  X("actuator force_scale = 0", RTHS_E_RANGE, d->act[1].force_scale = 0.0)                  \
  X("ground ag_dt = 0", RTHS_E_MODEL_LOAD, d->ag_dt = 0.0)                                  \
  X("ground ag_count = 1", RTHS_E_MODEL_LOAD, d->ag_count = 1)                              \
  X("ground record outside the pool", RTHS_E_MODEL_LOAD, d->ag_offset = 3)                  \
  X("load kind 0", RTHS_E_MODEL_LOAD, d->loads[0].kind = 0)                                 \
  X("load kind 4", RTHS_E_MODEL_LOAD, d->loads[0].kind = 4)                                 \
  X("load t0 < 0", RTHS_E_MODEL_LOAD, d->loads[0].t0 = -0.1)                                \
  X("ramp duration 0", RTHS_E_MODEL_LOAD, d->loads[0].period = 0.0)                         \
  X("sine train period < 0", RTHS_E_MODEL_LOAD, d->loads[0].kind = RTHS_LOAD_SINE_TRAIN;    \
    d->loads[0].period = -1.0; d->loads[0].n_cycles = 3)                                    \
  X("sine train 0 cycles", RTHS_E_MODEL_LOAD, d->loads[0].kind = RTHS_LOAD_SINE_TRAIN;      \
    d->loads[0].n_cycles = 0.0)                                                             \
  X("table dt = 0", RTHS_E_MODEL_LOAD, d->loads[1].dt = 0.0)                                \
  X("table count = 1", RTHS_E_MODEL_LOAD, d->loads[1].count = 1)                            \
  X("table outside the pool", RTHS_E_MODEL_LOAD, d->loads[1].offset = 5)                    \
  X("table offset + count wraps uint32", RTHS_E_MODEL_LOAD, d->loads[1].offset = 0xFFFFFFFFu)

/* rows whose correct code is not what the library returns yet (reported bugs; see
 * tests/corpus/README.md "Known bugs") */
#define KNOWN_CASES(X)                                                                     \
  X("K1: 1 DOF, subnormal mass (omega = Inf)", RTHS_E_MODEL_MASS, "K1",                    \
    d->n = 1; d->M[0] = 5e-309; d->K_lin[0] = 1e4; d->damping = RTHS_DAMP_NONE;            \
    d->n_elem = 0; d->n_act = 0; d->n_loads = 0; d->ag_count = 0)                          \
  X("K1: two c_est of 1e308 on one DOF overflow C_IP", RTHS_E_NONFINITE, "K1",            \
    d->act[0].c_est = 1e308; d->act[1].c_est = 1e308; d->act[1].dof_i = -1;                 \
    d->act[1].dof_j = 0; d->damping = RTHS_DAMP_NONE)

/* row i -> mutation: the switch cases are numbered by __COUNTER__ in row order */
#define ROW_CASE(name, code, body) case __COUNTER__ - BASE: { body; } break;
#define KROW_CASE(name, code, bug, body) case __COUNTER__ - BASE: { body; } break;
static void mutate(size_t row, rths_model_desc *d) {
  enum { BASE = __COUNTER__ + 1 };
  switch (row) {
    PREP_CASES(ROW_CASE)
    KNOWN_CASES(KROW_CASE)
    default: break;
  }
}

typedef struct {
  const char *name;
  rths_status want;
  const char *bug;
} row_info;
#define ROW_TAB(name, code, body) {name, code, NULL},
#define KROW_TAB(name, code, bug, body) {name, code, bug},
static const row_info prep_rows[] = {PREP_CASES(ROW_TAB) KNOWN_CASES(KROW_TAB)};
#define N_PREP (sizeof prep_rows / sizeof prep_rows[0])

static void test_baseline_prepares(void **st) {
  (void)st;
  baseline(&D);
  assert_ok(rths_model_prepare(&M, &D, &MX));
  assert_int_equal(M.prepared, 1);
  assert_int_equal(M.n, 3);
  memcpy(&SNAP, &M, sizeof M);
}

static void test_prepare_rows(void **st) {
  (void)st;
  int fails = 0;
  for (size_t i = 0; i < N_PREP; ++i) {
    baseline(&D);
    mutate(i, &D);
    const rths_status got = rths_model_prepare(&M, &D, &MX);
    CORPUS_EXPECT(prep_rows[i].name, got, prep_rows[i].want, prep_rows[i].bug);
    if (got != RTHS_OK && memcmp(&M, &SNAP, sizeof M) != 0) {
      print_error("case '%s': rejected description changed the model\n", prep_rows[i].name);
      fails++;
    }
    if (got == RTHS_OK) memcpy(&M, &SNAP, sizeof M); /* known-bug row accepted: restore */
  }
  assert_int_equal(fails, 0);
  print_message("# prepare rows: %zu\n", N_PREP);
}

/* Record decoding is generated from the schema and walked field by field by the schema
 * corpus (tests/firmware/test_schema_walk.c); the samples-pool overflow (GROUND + TABLE
 * loads beyond RTHS_MAX_LOAD_SAMPLES) is a composed row in test_corpus_blob.c. */

/* K2 (found by fuzz_element): Bouc-Wen, deltaEta > 0, a large reversal.  Newton stops
 * after maxiter = 3, the bracketed fallback searches in the wrong direction (it assumes
 * r' ~ 1, here r' < 0) and stops at the pole eta = 0 of the residual: the trial is
 * reported RTHS_E_NONFINITE although a finite root exists in (0, z_committed). */
static void test_known_k2_boucwen(void **st) {
  (void)st;
  rths_elem_desc e = {RTHS_ELEM_BOUCWEN, -1, 0,
                      {0, 3684.8082485784162, 11.443762874799726, 4.5637773913000379e+42,
                       -2.151264766897461e+42, 10.000000000000007, 0, 0, 1.5259021896696422e-08,
                       1.0090351833283495e-14, 3}};
  rths_elem_state c, t;
  double f, k;
  assert_ok(rths_elem_validate(&e, 1));
  assert_ok(rths_elem_init(&e, &c));
  assert_ok(rths_elem_trial(&e, &c, &t, 0.0072018005645838098, 0, 1e-5, &f, &k));
  rths_elem_commit(&c, &t);
  const rths_status s = rths_elem_trial(&e, &c, &t, -0.0027981994354161904, -2, 1e-5, &f, &k);
  if (CORPUS_EXPECT("K2: Bouc-Wen large reversal with deltaEta > 0", s, RTHS_OK, "K2"))
    assert_true(isfinite(f) && isfinite(k));
}

int main(void) {
  rths_model_desc_bind_store(&D, &DS);
  MX = rths_model_mats_of(&MXS);
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_baseline_prepares),
      cmocka_unit_test(test_prepare_rows),
      cmocka_unit_test(test_known_k2_boucwen),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
