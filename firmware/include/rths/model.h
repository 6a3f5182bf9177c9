/*
 * rths/model.h -- the numerical substructure: M, K_lin, damping, elements, loads and the
 * map to the experimental DOFs (actuators).
 *
 * Equation of motion (seed 001 eq. 1):  M a + C v + R(u, v) = F(t),
 *   R = K_lin u + sum of element forces + sum of measured specimen forces (scaled),
 *   F = -M iota ag(t) + sum of nodal load patterns.
 *
 * Configuration time: bind the description's arrays (rths_model_desc_bind), fill it
 * (rths_model_desc_init sets defaults), then rths_model_prepare() validates EVERYTHING and
 * only then writes the model; a rejected description leaves the model untouched (byte
 * for byte) -- except arrays of the model the caller bound as the description's own.  prepare uses the Eigen
 * routines of la.h (static scratch): not reentrant, never from the tick.
 *
 * Per step (allocation-free, no I/O, bounded time): rths_model_restoring, _commit,
 * _tangent, _exp_disp, _exp_force, _load.
 *
 * Matrices are column-major n x n with leading dimension n (la.h): A[i + j*n], stored
 * in the first n*n entries of the RTHS_MAX_DOF^2 arrays.  Units SI (kg, N/m, N s/m).
 * Details and sources: docs/model.md.
 */
#ifndef RTHS_MODEL_H
#define RTHS_MODEL_H

#include <stdint.h>
#include "rths/element.h"
#include "rths/limits.h"
#include "rths/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Damping of the EOM (C). */
typedef enum {
  RTHS_DAMP_NONE = 0,     /* C = 0 */
  RTHS_DAMP_RAYLEIGH = 1, /* C = a0 M + a1 K_IP, seed 001 eqs. 3-4 */
  RTHS_DAMP_GIVEN = 2     /* C = desc.C (symmetric, finite) */
} rths_damping_kind;

/* Nodal load patterns: F += amplitude * p(t) * dist. */
typedef enum {
  RTHS_LOAD_RAMP = 1,       /* seed 003 eq. 26: p = (t - t0)/T for t0 <= t <= t0 + T, else 0 */
  RTHS_LOAD_SINE_TRAIN = 2, /* seed 003 eq. 29: p = sin(2 pi (t - t0)/T) for t0 <= t <= t0 +
                               n_cycles T, else 0 */
  RTHS_LOAD_TABLE = 3       /* p = samples[offset + k] at t = t0 + k dt, linear
                               interpolation, 0 outside [t0, t0 + (count-1) dt] */
} rths_load_kind;

typedef struct {
  uint32_t kind;      /* rths_load_kind */
  double amplitude;   /* p0, N; finite */
  double t0;          /* start time, s; finite, >= 0 */
  double period;      /* RAMP: duration T (seed: 2 T1); SINE_TRAIN: wave period Tw; s, > 0 */
  double n_cycles;    /* SINE_TRAIN: number of periods (seed: 3); > 0 */
  uint32_t offset;    /* TABLE: first sample in desc.samples */
  uint32_t count;     /* TABLE: number of samples; >= 2 */
  double dt;          /* TABLE: sample interval, s; > 0 */
  double dist[RTHS_MAX_DOF]; /* load-distribution vector (dimensionless), finite */
} rths_load_pattern;

/* One actuator / experimental DOF: d_act = u_j - u_i (i = -1 ground). */
typedef struct {
  int32_t dof_i;      /* -1 .. n-1, != dof_j */
  int32_t dof_j;      /* 0 .. n-1 */
  double k_est;       /* estimated specimen stiffness, N/m; >= 0 (added to K_IP) */
  double c_est;       /* estimated specimen damping, N s/m; >= 0 (added to C_IP) */
  double force_scale; /* model force = force_scale * measured force (seed 003 3.2);
                         finite, != 0; default 1 */
} rths_exp_dof;

/* A description's four large arrays are bound storage (rths_model_desc_bind), not part
 * of the description: a tool or test binds an rths_model_desc_store; exec staging binds
 * the standby slot's own run-state arrays (rths_model.K_lin, .C, .samples), so the
 * decoded matrices and samples are written once, where the model keeps them, and the
 * mass into the standby slot's integrator pool (until the integrator is built). */
typedef struct {
  uint32_t n;                               /* DOFs, 1..RTHS_MAX_DOF */
  double *M;                                /* mass, kg: SPD (bound: RTHS_MAX_DOF^2 doubles) */
  double *K_lin;                            /* linear stiffness, N/m: symmetric, may be 0
                                               (bound: RTHS_MAX_DOF^2 doubles) */
  uint32_t damping;                         /* rths_damping_kind */
  double zeta;                              /* RAYLEIGH: damping ratio at both modes, >= 0 */
  uint32_t mode_a, mode_b;                  /* RAYLEIGH: mode numbers, 1-based, distinct, <= n */
  double *C;                                /* GIVEN: damping, N s/m: symmetric (bound:
                                               RTHS_MAX_DOF^2 doubles) */
  /* ground motion: F -= M iota ag(t); ag(t) = ag_scale * samples[ag_offset + k] at
   * t = k ag_dt, linear interpolation, 0 after the record.  ag_count = 0: none. */
  double iota[RTHS_MAX_DOF];                /* influence vector (dimensionless) */
  uint32_t ag_offset, ag_count;             /* samples in m/s^2 (before ag_scale) */
  double ag_dt;                             /* s, > 0 when ag_count > 0 */
  double ag_scale;                          /* dimensionless, finite (default 1) */
  uint32_t n_loads;                         /* <= RTHS_MAX_LOADS */
  rths_load_pattern loads[RTHS_MAX_LOADS];
  uint32_t n_samples;                       /* used entries of samples, <= RTHS_MAX_LOAD_SAMPLES */
  double *samples;                          /* one pool for every tabulated signal (bound:
                                               RTHS_MAX_LOAD_SAMPLES doubles) */
  uint32_t n_elem;                          /* <= RTHS_MAX_ELEM */
  rths_elem_desc elem[RTHS_MAX_ELEM];
  uint32_t n_act;                           /* <= RTHS_MAX_ACT */
  rths_exp_dof act[RTHS_MAX_ACT];
} rths_model_desc;

/* Storage for a description's K_lin, C and samples (tools, tests). */
typedef struct {
  double M[RTHS_MAX_DOF * RTHS_MAX_DOF];
  double K_lin[RTHS_MAX_DOF * RTHS_MAX_DOF];
  double C[RTHS_MAX_DOF * RTHS_MAX_DOF];
  double samples[RTHS_MAX_LOAD_SAMPLES];
} rths_model_desc_store;

/* Binds the description's arrays (capacity-sized: RTHS_MAX_DOF^2 for M, K_lin and C,
 * RTHS_MAX_LOAD_SAMPLES doubles; M need only hold n^2 when the caller binds it before
 * rths_model_desc_init_n).  K_lin, C and samples may be the arrays of the model being
 * prepared (m->K_lin, m->C, m->samples: exec staging into a standby slot); then a
 * rejected prepare leaves those arrays of m holding the description. */
void rths_model_desc_bind(rths_model_desc *d, double *M, double *K_lin, double *C,
                          double *samples);
void rths_model_desc_bind_store(rths_model_desc *d, rths_model_desc_store *st);

/* The configuration-time matrices of a prepared model: what the integrator is built
 * from (rths_int_prepare), never read by the per-step functions.  Kept out of
 * rths_model (the run state) and given as views on the caller's storage: n x n
 * column-major, leading dimension n (n^2 doubles each, four distinct arrays, none the
 * description's); the mass is the description's d->M.  exec staging points C at the
 * standby model's own m->C and M, K_IP, C_IP (and K_init for NEWMARK_MOD) into the
 * standby slot's integrator pool (consumed by rths_int_prepare before it writes it). */
typedef struct {
  double *C;      /* EOM damping (none / Rayleigh / given), N s/m; built here, then
                     copied to rths_model.C (no copy when it is m->C) */
  double *K_init; /* K_lin + element initial tangents, N/m; NULL: not kept (built in
                     K_IP's storage, then the estimates added: the same K_IP) */
  double *K_IP;   /* K_init + sum k_est w w^T (modes, Rayleigh), N/m */
  double *C_IP;   /* C + element initial damping + sum c_est w w^T, N s/m */
} rths_model_mats;

/* Storage for the four matrices at the capacity (tools, tests) and its views. */
typedef struct {
  double C[RTHS_MAX_DOF * RTHS_MAX_DOF];
  double K_init[RTHS_MAX_DOF * RTHS_MAX_DOF];
  double K_IP[RTHS_MAX_DOF * RTHS_MAX_DOF];
  double C_IP[RTHS_MAX_DOF * RTHS_MAX_DOF];
} rths_model_mats_store;
rths_model_mats rths_model_mats_of(rths_model_mats_store *st);

/* The run state of a prepared model: what the per-step functions read. */
typedef struct {
  uint32_t n;
  int prepared;                             /* 1 after a successful prepare */
  int M_diag;                               /* 1 when M is diagonal */
  int K_lin_zero;                           /* 1 when K_lin is all zero (R skips K_lin u) */
  double K_lin[RTHS_MAX_DOF * RTHS_MAX_DOF]; /* linear stiffness, N/m (R = K_lin u + ...) */
  double C[RTHS_MAX_DOF * RTHS_MAX_DOF];     /* EOM damping, N s/m (= rths_model_mats.C; the
                                               stability indicator's v^T C v per step) */
  uint32_t damping;
  double zeta, a0, a1;                      /* Rayleigh: a0 1/s, a1 s (0 unless RAYLEIGH) */
  double omega[RTHS_MAX_DOF];               /* natural circular frequencies of (K_IP, M), rad/s,
                                               ascending (sqrt of max(w2, 0)) */
  double Miota[RTHS_MAX_DOF];               /* M iota, kg */
  uint32_t ag_offset, ag_count;
  double ag_dt, ag_scale;
  uint32_t n_loads;
  rths_load_pattern loads[RTHS_MAX_LOADS];
  uint32_t n_samples;
  double samples[RTHS_MAX_LOAD_SAMPLES];
  uint32_t n_elem;
  rths_elem_desc elem[RTHS_MAX_ELEM];
  rths_elem_state committed[RTHS_MAX_ELEM];
  rths_elem_state trial[RTHS_MAX_ELEM];
  uint32_t n_act;
  rths_exp_dof act[RTHS_MAX_ACT];
} rths_model;

/* Zeroes d (and its bound arrays; the bindings are kept) and sets the defaults:
 * ag_scale = 1, every act[k].force_scale = 1, act[k].dof_i = -1, elem[k].dof_i = -1. */
void rths_model_desc_init(rths_model_desc *d);

/* rths_model_desc_init for a model of n DOFs (1..RTHS_MAX_DOF): zeroes only what such a
 * model reads -- the header, the first n x n entries of M, K_lin, C and the first n of
 * iota -- and sets the same defaults (O(n^2), not O(capacity): configuration staging).
 * Loads, elements and samples must then be written in full for every entry counted in
 * n_loads, n_elem, n_samples.  n = 0 or > RTHS_MAX_DOF: as rths_model_desc_init. */
void rths_model_desc_init_n(rths_model_desc *d, uint32_t n);

/* M = diag(m[0..n)) (kg), off-diagonals zero. */
void rths_model_desc_set_diag_mass(rths_model_desc *d, uint32_t n, const double *m);

/* Validates d completely, then prepares m (the run state) and mx (the configuration-time
 * matrices C, K_init, K_IP, C_IP; scratch: its content is undefined after a rejection;
 * mx->C may be m->C, the description's arrays may be m's: see rths_model_desc_bind).
 * Only the first n x n entries (leading dimension n) of each array are written, and of
 * m only what a model of d's size uses.  Codes (checked in this order):
 *  RTHS_E_NULL (also an unbound array of d or mx); RTHS_E_SIZE (n = 0); RTHS_E_CAPACITY (n, n_elem, n_act, n_loads,
 *  n_samples over limits.h); RTHS_E_NONFINITE (NaN/Inf in M, K_lin, C (GIVEN), iota,
 *  used samples, load fields, actuator fields, zeta, ag fields);
 *  RTHS_E_MODEL_MASS (M not SPD); RTHS_E_MODEL_STIFFNESS (K_lin not symmetric);
 *  RTHS_E_MODEL_DAMPING (unknown kind, zeta < 0, modes out of 1..n or equal, GIVEN C not
 *  symmetric, Rayleigh mode frequency <= 0); element codes of rths_elem_validate
 *  (RTHS_E_MODEL_ELEM_TYPE, _ELEM_DOF, _ELEM_PARAM, _CUREE_PARAM);
 *  RTHS_E_MODEL_EXP_DOF (actuator DOFs); RTHS_E_RANGE (k_est < 0, c_est < 0,
 *  force_scale = 0); RTHS_E_MODEL_LOAD (unknown kind, period/dt/n_cycles <= 0, t0 < 0,
 *  table or record outside the pool, count < 2; ag_count > 0 with ag_dt <= 0);
 *  RTHS_E_LA_NO_CONVERGENCE (eigen solver).
 * On success: element states virgin, m->prepared = 1. */
RTHS_MUST_CHECK rths_status rths_model_prepare(rths_model *m, const rths_model_desc *d,
                                              rths_model_mats *mx);

/* Restoring force of the numerical part at the trial state: R = K_lin u + element
 * forces (R[n] overwritten).  u (m), v (m/s), dt (s, >= 0: time since the committed
 * state, used by rate-dependent elements).  Stores the trial element states.
 * Codes: RTHS_E_NULL, RTHS_E_EXEC_NO_CONFIG (m not prepared), RTHS_E_NONFINITE (u, v
 * or dt not finite, dt < 0, or an element result not finite), element codes
 * (RTHS_E_MODEL_ELEM_SOLVE): then the trial states are left at the committed ones. */
RTHS_MUST_CHECK rths_status rths_model_restoring(rths_model *m, const double *u,
                                                const double *v, double dt, double *R);

/* Accepts the last trial: committed element states = trial. */
void rths_model_commit(rths_model *m);

/* Resets every element to its virgin state (committed and trial). */
void rths_model_reset(rths_model *m);

/* K_T = K_lin + sum of the element tangents of the last trial (after commit or
 * prepare: of the committed states) assembled with w w^T.  K_T: n x n, N/m. */
void rths_model_tangent(const rths_model *m, double *K_T);

/* Actuator targets d_act[k] = u[dof_j] - u[dof_i] (m), k < n_act. */
void rths_model_exp_disp(const rths_model *m, const double *u, double *d_act);

/* R += force_scale_k * w_k * f_meas[k] for each actuator (f_meas in N). */
void rths_model_exp_force(const rths_model *m, const double *f_meas, double *R);

/* F(t) = -M iota ag(t) + sum_l amplitude_l p_l(t) dist_l  (N), t in s. */
void rths_model_load(const rths_model *m, double t, double *F);

/* Ground acceleration ag(t) (m/s^2, scaled) and pattern value p_l(t) (dimensionless). */
double rths_model_ground_accel(const rths_model *m, double t);
double rths_model_pattern_value(const rths_model *m, uint32_t l, double t);

#ifdef __cplusplus
}
#endif
#endif /* RTHS_MODEL_H */
