/*
 * rths/int_sparse.h -- the explicit model-based integrators (CR, KR-alpha, MKR-alpha,
 * explicit Newmark) for large models: sparse matrices, one pre-factored sparse solve per
 * step, no dense A-matrices (docs/fe.md "Sparse path", ALGORITHMS.md 2.6).
 *
 * Same kinds, parameters and lifecycle as rths/integrator.h (prepare -> start ->
 * { predict -> correct -> commit }*), and for every kind the same trajectories as the
 * dense integrator (tests/firmware/test_int_sparse.c: <= 1e-12 of the peak).
 *
 * One-solve forms (alpha_m, alpha_f in the Chung-Hulbert convention, c1 = 1 - alpha_f,
 * c2 = alpha_f - alpha_m; CR: alpha_m = alpha_f = 0, gamma = 1/2, beta = 1/4):
 *   D = M + gamma dt C_ip + beta dt^2 K_ip,   P = c1 D + c2 M
 *     = (1 - alpha_m) M + (1 - alpha_f)(gamma dt C_ip + beta dt^2 K_ip)   (factored once)
 *   state u, v, p = M a, q = D^-1 M a (= alpha1 a)
 *   predict: u1 = u + dt v + dt^2 (1/2 + gamma) q,  v1 = v + dt q   (CR: dt^2 q)
 *            u_a = u + c1 (u1 - u),  v_a = v + c1 (v1 - v)
 *   correct: b = wF - Q - p, with wF = c1 F1 + alpha_f F0 and
 *              FORCE weighting (TP, as the dense integrator): Q = c1 Q(u1, v1) + alpha_f Q0
 *              DISP weighting (OpenSees KRAlphaExplicit):   Q = Q(u_a, v_a)
 *            y = P^-1 b;  q1 = q + y;  p1 = p + (b - c2 M y) / c1
 *   because M (I - alpha3) = M D^-1 P and D^-1 M P^-1 D = P^-1 M (P, D, M commute in
 *   the sense P M^-1 D = D M^-1 P).
 * Explicit Newmark (beta = 0): P = M + gamma dt C (the EOM damping), state u, v, a:
 *   predict: u1 = u + dt v + dt^2/2 a,  v~ = v + (1 - gamma) dt a
 *   correct: a1 = P^-1 (F1 - Q(u1, v~)),  v1 = v~ + gamma dt a1.
 * Q(u, v) = R(u) + C v is the caller's internal force (restoring + damping) at the
 * evaluation point given by rths_int_sp_u_eval / _v_eval after predict (the caller may
 * fuse K_lin u + b K v into one sparse product).  The masses are lumped (diagonal);
 * a DOF may be massless (m = 0) for CR / KR / MKR as long as P is positive definite;
 * explicit Newmark needs every m > 0.  The start needs q0 = D^-1 p0: a second numeric
 * factor of D (same symbolic factor) is kept when c2 != 0.
 *
 * Memory: the context holds two factors of RTHS_SP_MAX_FACTOR doubles and ~14 vectors of
 * RTHS_SP_MAX_N: declare it static.  prepare runs at configuration time (static scratch,
 * sparse.h); the step functions make no heap call and no system call.
 */
#ifndef RTHS_INT_SPARSE_H
#define RTHS_INT_SPARSE_H

#include <stddef.h>
#include <stdint.h>

#include "rths/integrator.h"
#include "rths/sparse.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Which displacement the restoring force of the numerical part is evaluated at. */
typedef enum {
  RTHS_INT_SP_FORCE = 0, /* at u_{i+1}, forces weighted (TP form; the dense integrator) */
  RTHS_INT_SP_DISP = 1   /* at u_alpha = (1 - alpha_f) u_{i+1} + alpha_f u_i (OpenSees) */
} rths_int_sp_weighting;

typedef struct {
  uint32_t magic;
  rths_int_phase phase;
  rths_int_config cfg; /* K_e0 unused */
  rths_int_params par;
  uint32_t weighting;  /* rths_int_sp_weighting */
  uint32_t n;
  uint32_t has_D;      /* D factored separately (c2 != 0) */
  uint32_t cur;        /* bank of the committed state (0 / 1); commit flips it */
  uint64_t step;
  double c1, c2, c_u2; /* 1 - alpha_f, alpha_f - alpha_m, dt^2 coefficient of q */
  uint32_t bad_col;    /* equation that failed the factorization (diagnostic) */
  rths_la_sp_sym sym;  /* symbolic factor of P (= of D) */
  double m[RTHS_SP_MAX_N];     /* lumped masses, kg (>= 0) */
  double minv[RTHS_SP_MAX_N];  /* 1 / m (0 where m = 0) */
  /* two banks: [cur] committed step i, [1 - cur] the step in progress */
  double u[2][RTHS_SP_MAX_N], v[2][RTHS_SP_MAX_N], a[2][RTHS_SP_MAX_N];
  double p[2][RTHS_SP_MAX_N], q[2][RTHS_SP_MAX_N]; /* M a, D^-1 M a (NE: unused) */
  double F[2][RTHS_SP_MAX_N], Q[2][RTHS_SP_MAX_N];
  double ue[RTHS_SP_MAX_N], ve[RTHS_SP_MAX_N], b[RTHS_SP_MAX_N], y[RTHS_SP_MAX_N];
  double work[2 * RTHS_SP_MAX_N + 8];
  _Alignas(64) double P[RTHS_SP_MAX_FACTOR]; /* numeric factor of P */
  _Alignas(64) double D[RTHS_SP_MAX_FACTOR]; /* numeric factor of D (has_D) */
} rths_int_sp;

/* Build P (and D), order and factor them.  cfg: kind CR / KR_ALPHA / MKR_ALPHA /
 * NEWMARK_EXPLICIT (NEWMARK_MOD: RTHS_E_INT_KIND), dt, rho_inf, gamma as in
 * integrator.h.  n equations (1..RTHS_SP_MAX_N); m: n lumped masses (kg, >= 0);
 * K_ip, C_ip: CR/KR/MKR parameter stiffness (N/m) and damping (N s/m), full symmetric
 * CSR, NULL = 0, ignored by NEWMARK_EXPLICIT; C: EOM damping (N s/m), used only by
 * NEWMARK_EXPLICIT (in P), NULL = 0.  order: RTHS_LA_ORDER_* (AUTO recommended).
 * Codes: RTHS_E_NULL, RTHS_E_INT_KIND/_DT/_RHO/_PARAM, RTHS_E_SIZE, RTHS_E_CAPACITY,
 * RTHS_E_NONFINITE, RTHS_E_RANGE (weighting, negative mass), RTHS_E_LA_PATTERN,
 * RTHS_E_LA_NOT_SYMMETRIC, RTHS_E_INT_SINGULAR (P or D not positive definite; the
 * equation in it->bad_col; NEWMARK_EXPLICIT with a massless DOF).
 * On failure the previous preparation is lost (phase NONE): the sparse context is too
 * large to keep a copy; the caller validates before it prepares. */
RTHS_MUST_CHECK rths_status rths_int_sp_prepare(rths_int_sp *it, const rths_int_config *cfg,
                                               uint32_t weighting, uint32_t n,
                                               const double *m, const rths_la_csr *C,
                                               const rths_la_csr *K_ip,
                                               const rths_la_csr *C_ip, uint32_t order);

/* Initial state at t = 0 from equilibrium: p0 = F0 - Q0, a0 = p0 / m, q0 = D^-1 p0.
 * u0, v0 (NULL = 0), Q0 = R(u0) + C v0 (N, NULL = 0), F0 (N, NULL = 0). */
RTHS_MUST_CHECK rths_status rths_int_sp_start(rths_int_sp *it, const double *u0,
                                             const double *v0, const double *Q0,
                                             const double *F0);

/* u_next = u_{i+1} (m, n entries): the displacement to impose (actuators).  After it,
 * rths_int_sp_u_eval / _v_eval give where Q must be evaluated for correct. */
RTHS_MUST_CHECK rths_status rths_int_sp_predict(rths_int_sp *it, double *u_next);

/* Q_eval = R(u_eval) + C v_eval (N): internal force at the evaluation point, numerical
 * and experimental (for DISP weighting the caller weights the measured force itself:
 * c1 f(u_{i+1}) + alpha_f f(u_i)); F_next = F(t_{i+1}) (N).  One sparse solve. */
RTHS_MUST_CHECK rths_status rths_int_sp_correct(rths_int_sp *it, const double *Q_eval,
                                               const double *F_next);

/* As correct, with the load given at the evaluation time rths_int_sp_t_eval (DISP:
 * t_i + (1 - alpha_f) dt, as OpenSees applies it; otherwise t_{i+1}): for DISP weighting
 * b = F_eval - Q_eval - p (no interpolation of the load between the steps). */
RTHS_MUST_CHECK rths_status rths_int_sp_correct_eval(rths_int_sp *it, const double *Q_eval,
                                                    const double *F_eval);

RTHS_MUST_CHECK rths_status rths_int_sp_commit(rths_int_sp *it);

/* Accessors (NULL / 0 before prepare).  u, v, a: committed state (a = p / m, 0 where
 * m = 0).  u_eval, v_eval: after predict (FORCE or CR: u_{i+1}, v_{i+1}; DISP: u_alpha,
 * v_alpha; NEWMARK_EXPLICIT: u_{i+1}, v~); else NULL.  v_next: v_{i+1} after predict
 * (CR/KR/MKR) or after correct (NEWMARK_EXPLICIT). */
const double *rths_int_sp_u(const rths_int_sp *it);
const double *rths_int_sp_v(const rths_int_sp *it);
const double *rths_int_sp_a(const rths_int_sp *it);
const double *rths_int_sp_u_eval(const rths_int_sp *it);
const double *rths_int_sp_v_eval(const rths_int_sp *it);
const double *rths_int_sp_v_next(const rths_int_sp *it);
uint64_t rths_int_sp_step(const rths_int_sp *it);
/* time of the load for correct_eval, s (see there) */
double rths_int_sp_t_eval(const rths_int_sp *it);
double rths_int_sp_time(const rths_int_sp *it);
uint32_t rths_int_sp_n(const rths_int_sp *it);
/* weights of the new and old step in the load / force weighting: c1 = 1 - alpha_f, alpha_f
 * (CR and NEWMARK_EXPLICIT: 1, 0) */
double rths_int_sp_w_new(const rths_int_sp *it);
double rths_int_sp_w_old(const rths_int_sp *it);
/* bytes of matrix data read per step (factor twice + masses) */
size_t rths_int_sp_step_bytes(const rths_int_sp *it);
const rths_la_sp_sym *rths_int_sp_symbolic(const rths_int_sp *it);

#ifdef __cplusplus
}
#endif
#endif /* RTHS_INT_SPARSE_H */
