/*
 * rths/exec_fe.h -- an FE frame (rths/fe_model.h) as the numerical substructure of the
 * tick: the integration step with the experimental elements, on the sparse one-solve
 * integrator (rths/int_sparse.h) or, for small models where it is faster, the dense one
 * (rths/integrator.h).  The choice is automatic and reported (docs/fe.md "Dense or
 * sparse").
 *
 * One integration step (the tick calls it in two halves around the actuator I/O):
 *   rths_exec_fe_predict(x, d_act)   u_{i+1}; actuator targets d_act = w_k . u_{i+1}
 *   ... actuators move, forces f_k are measured at u_{i+1} ...
 *   rths_exec_fe_correct(x, f_meas)  internal force at the evaluation point, the measured
 *                                    forces (s_k f_k w_k), the load; one solve; commit
 * Evaluation point and element commit (cfg.weighting, cfg.commit):
 *   FORCE (TP form, all kinds): elements at (u_{i+1}, v_{i+1}), the integrator weights
 *     the forces c1 Q_{i+1} + alpha_f Q_i; elements committed there.
 *   DISP (KR / MKR: OpenSees KRAlphaExplicit): elements at (u_a, v_a), the load at
 *     t_i + c1 dt, the measured force weighted c1 f_{i+1} + alpha_f f_i (the specimen is
 *     driven to u_{i+1}); elements committed at u_a (COMMIT_ALPHA, OpenSees' default; with
 *     rate-dependent materials re-evaluated at (u_a, v_{i+1}) first, as OpenSees' update)
 *     or at (u_{i+1}, v_{i+1}) (COMMIT_END, -updateElemDisp).
 * No heap, no system call; the solve and the element loop are bounded by the model.
 */
#ifndef RTHS_EXEC_FE_H
#define RTHS_EXEC_FE_H

#include <stdint.h>

#include "rths/fe_model.h"
#include "rths/int_sparse.h"
#include "rths/integrator.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
  RTHS_EXEC_FE_AUTO = 0,   /* the faster one by the cost model (dense only if n <= RTHS_MAX_DOF) */
  RTHS_EXEC_FE_DENSE = 1,  /* dense A-matrices (rths/integrator.h) */
  RTHS_EXEC_FE_SPARSE = 2  /* one sparse solve per step (rths/int_sparse.h) */
} rths_exec_fe_solver;

typedef enum {
  RTHS_EXEC_FE_COMMIT_ALPHA = 0, /* OpenSees KRAlphaExplicit default */
  RTHS_EXEC_FE_COMMIT_END = 1    /* -updateElemDisp */
} rths_exec_fe_commit_mode;

typedef enum {
  RTHS_EXEC_FE_START_EQUILIBRIUM = 0, /* a0 = M^-1 (F0 - Q0): the physical start (default) */
  RTHS_EXEC_FE_START_ZERO_ACCEL = 1   /* a0 = 0: OpenSees KRAlphaExplicit without
                                         setNodeAccel, to reproduce such a script; DISP only */
} rths_exec_fe_start_mode;

typedef struct {
  rths_int_kind kind;  /* CR, KR_ALPHA, MKR_ALPHA, NEWMARK_EXPLICIT */
  double dt;           /* integration step, s */
  double rho_inf;      /* KR / MKR */
  double gamma;        /* NEWMARK_EXPLICIT */
  uint32_t weighting;  /* rths_int_sp_weighting (DISP: KR / MKR only) */
  uint32_t commit;     /* rths_exec_fe_commit_mode (DISP only) */
  uint32_t solver;     /* rths_exec_fe_solver */
  uint32_t start;      /* rths_exec_fe_start_mode */
} rths_exec_fe_config;

/* Why the solver was chosen (constant strings, docs/fe.md). */
typedef struct {
  uint32_t solver;       /* DENSE or SPARSE */
  const char *why;
  double dense_us;       /* predicted step cost of the dense path, us (0: not possible) */
  double sparse_us;      /* predicted step cost of the sparse path, us */
  uint64_t factor_nnz;   /* sparse: stored factor entries */
  uint32_t ordering;     /* rths_la_order of the equation numbering */
} rths_exec_fe_report;

typedef struct {
  rths_fe_model *fe;      /* prepared FE model (caller-owned) */
  rths_int_sp *sp;        /* sparse integrator context (caller-owned, static) */
  rths_integrator *dn;    /* dense integrator context (caller-owned, static; may be NULL) */
  rths_exec_fe_config cfg;
  rths_exec_fe_report rep;
  uint32_t n, n_act, started, phase; /* phase 0 ready, 1 predicted */
  double f_prev[RTHS_MAX_ACT];       /* measured forces of the last step, N */
  double u1[RTHS_SP_MAX_N], Q[RTHS_SP_MAX_N], F[RTHS_SP_MAX_N], vt[RTHS_SP_MAX_N];
} rths_exec_fe;

/* Prepares the integrator for the prepared model fe.  dn may be NULL (sparse only).
 * Codes: RTHS_E_NULL, RTHS_E_EXEC_NO_CONFIG (fe not prepared), RTHS_E_INT_KIND (NEWMARK_MOD;
 * DISP weighting with a kind other than KR / MKR), RTHS_E_RANGE (weighting, commit,
 * solver), RTHS_E_CAPACITY (DENSE forced with n > RTHS_MAX_DOF or no dense context),
 * RTHS_E_FE_SINGULAR (the integration matrix is not positive definite: a mechanism or a
 * DOF with neither mass nor stiffness; *bad_eq names the equation, may be NULL), the
 * integrator codes. */
RTHS_MUST_CHECK rths_status rths_exec_fe_prepare(rths_exec_fe *x, rths_fe_model *fe,
                                                rths_int_sp *sp, rths_integrator *dn,
                                                const rths_exec_fe_config *cfg,
                                                uint32_t *bad_eq);

/* Start at rest with the measured forces f0 (N, n_act; NULL = 0): element states virgin,
 * Q0 = s f0 w, F0 = F(0); from equilibrium (a0 = M^-1 (F0 - Q0)) or, with
 * RTHS_EXEC_FE_START_ZERO_ACCEL, from a0 = 0. */
RTHS_MUST_CHECK rths_status rths_exec_fe_start(rths_exec_fe *x, const double *f0);

/* u_{i+1} and the actuator targets d_act (m, n_act entries; may be NULL). */
RTHS_MUST_CHECK rths_status rths_exec_fe_predict(rths_exec_fe *x, double *d_act);

/* f_meas: measured actuator forces at u_{i+1} (N, n_act; NULL = 0).  Completes the step. */
RTHS_MUST_CHECK rths_status rths_exec_fe_correct(rths_exec_fe *x, const double *f_meas);

/* Committed state (equation vectors), time, step; recorders (fe_model.h). */
const double *rths_exec_fe_u(const rths_exec_fe *x);
const double *rths_exec_fe_v(const rths_exec_fe *x);
const double *rths_exec_fe_a(const rths_exec_fe *x);
double rths_exec_fe_time(const rths_exec_fe *x);
uint64_t rths_exec_fe_step(const rths_exec_fe *x);
void rths_exec_fe_record(const rths_exec_fe *x, double *out);
/* v^T C v (W) at the committed velocity: the Rayleigh damping's dissipated power
 * (rths_fe_damping_power), for the stability indicator; 0 before prepare. */
double rths_exec_fe_damping_power(const rths_exec_fe *x);

#ifdef __cplusplus
}
#endif
#endif /* RTHS_EXEC_FE_H */
