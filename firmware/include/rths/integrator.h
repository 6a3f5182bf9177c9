/*
 * rths/integrator.h -- explicit / non-iterative time integrators for RTHS.
 *
 * The integrator knows matrices and force vectors, not elements: the caller (exec)
 * assembles the restoring force R(u) (numerical + measured experimental) and the load F.
 *
 * Kinds (equations and sources in docs/algorithms.md, ALGORITHMS.md sections 1-3):
 *   RTHS_INT_CR               Chen & Ricles 2008, alpha1 = alpha2 = (M + dt/2 C_ip + dt^2/4 K_ip)^-1 M
 *   RTHS_INT_KR_ALPHA         Kolay & Ricles 2014 (generalized-alpha parameters from rho_inf)
 *   RTHS_INT_MKR_ALPHA        modified KR-alpha, parameters as seed 000 states them (rho_inf
 *                             used directly; UNVERIFIED against the 2016 paper)
 *   RTHS_INT_NEWMARK_MOD      seed 001 eqs. 5-13: Newmark-beta without iteration; the first
 *                             step uses K_ip + K_e0 (initial experimental tangent), later steps
 *                             the numerical tangent and the measured experimental force increment
 *   RTHS_INT_NEWMARK_EXPLICIT beta = 0 (gamma = 1/2 by default): conditionally stable, Omega <= 2
 *
 * Lifecycle (as OpenSees AlphaOS / KRAlphaExplicit, a Linear algorithm):
 *   prepare -> start -> { predict -> correct -> commit }*  (each exactly once per step)
 * Out of order: RTHS_E_INT_SEQUENCE; any call before a successful prepare:
 * RTHS_E_INT_NOT_PREPARED.  Every rejected call leaves the integrator unchanged.
 *
 * Step equations (TP = force-weighted form, chosen for RTHS):
 *   KR / MKR:  v1 = v + dt alpha1 a,  u1 = u + dt v + dt^2 (1/2 + gamma) alpha1 a,
 *              M[(I - alpha3) a1 + alpha3 a] + C[(1-af) v1 + af v]
 *                 + (1-af) R1 + af R0 = (1-af) F1 + af F0
 *   The restoring force is weighted, not the displacement (OpenSees weights u and
 *   evaluates R(u_{1-af})); both are identical for linear R.  In RTHS the specimen is
 *   driven to u1 and its force is measured there, so only the force form is realisable.
 *
 * Memory: the context is large static storage (a pool of RTHS_INT_POOL_MATS padded
 * RTHS_MAX_DOF^2 matrices, a budget from which each kind takes what it needs at its n;
 * a kind that needs more than the budget at this n is refused) -- declare it static.
 * prepare uses file-static scratch (not reentrant, call it from the configuration
 * thread only, like the la.h configuration functions).
 * Per step: no heap, no system calls, a fixed number of matrix-vector products with
 * matrices packed at leading dimension n (see rths_int_step_bytes()).
 */
#ifndef RTHS_INTEGRATOR_H
#define RTHS_INTEGRATOR_H

#include <stddef.h>
#include <stdint.h>

#include "rths/limits.h"
#include "rths/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Per-step matrices are packed with their rows padded to a multiple of RTHS_INT_LDPAD
 * (zero rows) so every column starts aligned for the SIMD kernel. */
#define RTHS_INT_LDPAD 8
#define RTHS_INT_PAD(n) ((((n) + RTHS_INT_LDPAD - 1) / RTHS_INT_LDPAD) * RTHS_INT_LDPAD)
#define RTHS_INT_LDMAX RTHS_INT_PAD(RTHS_MAX_DOF)
/* the context's matrix pool (RTHS_INT_POOL_MATS, limits.h): padded n-column matrices at
 * RTHS_MAX_DOF; a prepared kind takes what it needs (rths_int_pool_used) */
#define RTHS_INT_POOL_DOUBLES ((size_t)RTHS_INT_POOL_MATS * RTHS_INT_LDMAX * RTHS_MAX_DOF)
/* FUSED kernel: row panels per pool matrix (column envelope of each panel) */
#define RTHS_INT_ENV_MAX 64
typedef struct {
  uint16_t lo[RTHS_INT_ENV_MAX], hi[RTHS_INT_ENV_MAX]; /* nonzero columns [lo, hi) */
} rths_int_env;
enum { RTHS_INT_M_S, RTHS_INT_M_G2, RTHS_INT_M_G1, RTHS_INT_M_PN, RTHS_INT_M_T, RTHS_INT_M_E,
       RTHS_INT_M_E2, RTHS_INT_M_COUNT };
/* where the start (and NEWMARK_MOD's correct) finds E = [M^-1 | -M^-1 C] */
enum { RTHS_INT_E_NONE = 0, RTHS_INT_E_DIAG, RTHS_INT_E_G1, RTHS_INT_E_G2, RTHS_INT_E_MINV_C,
       RTHS_INT_E_OWN };

typedef enum {
  RTHS_INT_CR = 1,
  RTHS_INT_KR_ALPHA = 2,
  RTHS_INT_MKR_ALPHA = 3,
  RTHS_INT_NEWMARK_MOD = 4,
  RTHS_INT_NEWMARK_EXPLICIT = 5
} rths_int_kind;

/* Per-step kernel.  Both give bit-identical results (tests/firmware/test_int_kernel.c). */
typedef enum {
  RTHS_INT_KERNEL_FUSED = 0,   /* default: each matrix stored as contiguous row panels
                                * (one sequential stream per product), the vector work of
                                * a phase fused into one pass with its finiteness checks */
  RTHS_INT_KERNEL_BASELINE = 1 /* the round-1 kernel (column-major panels, one pass per
                                * vector operation): kept as the bench's baseline */
} rths_int_kernel;

typedef struct {
  rths_int_kind kind;
  double dt;      /* integration time step, s; finite, > 0 (RTHS_E_INT_DT) */
  double rho_inf; /* KR_ALPHA, MKR_ALPHA: spectral radius at Omega -> inf, [0, 1]
                     (RTHS_E_INT_RHO); ignored by the other kinds */
  double gamma;   /* NEWMARK_MOD: [0.5, 1]; NEWMARK_EXPLICIT: [0.5, 1]; default 0.5
                     (RTHS_E_INT_PARAM); ignored by CR / KR / MKR */
  double beta;    /* NEWMARK_MOD: [gamma/2, 1] (unconditionally stable range for linear
                     systems); default 0.25 (RTHS_E_INT_PARAM); ignored otherwise
                     (NEWMARK_EXPLICIT has beta = 0) */
  const double *K_e0; /* NEWMARK_MOD: initial experimental tangent K_e0 = sum k_e w w^T,
                         n x n column-major, N/m; NULL = no experimental stiffness.  Used
                         only in the effective stiffness of the FIRST step (seed 001 eq. 5);
                         copied at prepare (not retained).  Ignored by the other kinds. */
  rths_int_kernel kernel; /* per-step kernel; default (0) FUSED (RTHS_E_INT_PARAM if unknown) */
} rths_int_config;

/* Scalar parameters of a kind (Chung-Hulbert convention: alpha_m, alpha_f weight the
 * OLD step).  CR: alpha_m = alpha_f = 0, gamma = 1/2, beta = 1/4 (alpha2 = alpha1). */
typedef struct {
  double alpha_m, alpha_f, gamma, beta;
} rths_int_params;

typedef enum {
  RTHS_INT_PH_NONE = 0,  /* not prepared */
  RTHS_INT_PH_PREPARED,  /* matrices ready, no state: call start */
  RTHS_INT_PH_READY,     /* state at step i committed: predict (or set_tangent) */
  RTHS_INT_PH_PREDICTED, /* u_{i+1} computed: correct */
  RTHS_INT_PH_CORRECTED  /* a_{i+1}, v_{i+1} computed: commit */
} rths_int_phase;

/* Context: treat as opaque; zero-initialise (static storage) before the first prepare. */
typedef struct {
  uint32_t magic; /* RTHS_INT_MAGIC once prepared */
  rths_int_phase phase;
  rths_int_config cfg; /* copy (K_e0 cleared) */
  rths_int_params par;
  uint32_t n;
  uint32_t ld; /* padded leading dimension RTHS_INT_PAD(n) */
  uint64_t step; /* committed steps */
  /* per-step coefficients */
  double c_u2;    /* dt^2 coefficient of alpha1 a in u1 (1/2 + gamma; CR: 1) */
  double wf1, wf0; /* weights of (F - R) at i+1 and i */
  int g1_diag;    /* G1 is diagonal: applied elementwise */
  int mode;       /* CR / KR step layout (integrator.c) */
  int c_zero;     /* C == 0: G2 products skipped */
  int tangent_set; /* NEWMARK_MOD: P_num was refactored by set_tangent */
  int pm;         /* pool matrices in row-panel layout (FUSED kernel) */
  rths_int_env env[RTHS_INT_M_COUNT]; /* FUSED: column envelope of each panel (zero
                                       * panel columns are skipped: exact) */
  double nm_cv, nm_ca, nm_cdu; /* NEWMARK_MOD velocity-increment coefficients */
  int e1_src, e2_src; /* RTHS_INT_E_*: M^-1 and -M^-1 C of the start (and NEWMARK_MOD) */
  /* matrix offsets into pool (doubles); (size_t)-1: not stored (not needed by the kind,
   * C = 0, a diagonal G1, E found in another matrix) */
  size_t o_S, o_G2, o_G1, o_Pn, o_T, o_E1, o_E2;
  size_t o_tan;      /* NEWMARK_MOD, n <= RTHS_INT_TANGENT_MAX_DOF: the tangent update's
                        copies of M, C and its scratch (integrator.c) */
  size_t pool_used;  /* doubles of pool in use */
  size_t step_bytes; /* matrix bytes read per step */
  /* state */
  double u[RTHS_MAX_DOF], v[RTHS_MAX_DOF], a[RTHS_MAX_DOF];
  double R0[RTHS_MAX_DOF], F0[RTHS_MAX_DOF], Rexp0[RTHS_MAX_DOF], dfe[RTHS_MAX_DOF];
  double u1[RTHS_MAX_DOF], v1[RTHS_MAX_DOF], a1[RTHS_INT_LDMAX];
  double R1[RTHS_MAX_DOF], F1[RTHS_MAX_DOF], dfe1[RTHS_MAX_DOF];
  double du[RTHS_INT_LDMAX]; /* NEWMARK_MOD increment */
  double g1d[RTHS_MAX_DOF]; /* diagonal of G1 when g1_diag */
  double mdiag[RTHS_MAX_DOF]; /* diagonal mass (KR/MKR with lumped M) */
  double minv[RTHS_MAX_DOF];  /* diagonal of M^-1 (as packed) when it is diagonal */
  double z[RTHS_INT_LDMAX];   /* part of a_{i+1} known at predict time */
  double w[3 * RTHS_MAX_DOF]; /* stacked work vector */
  double y[2 * RTHS_INT_LDMAX]; /* stacked products */
  /* the per-step matrices, packed; each kind reserves what it needs:
   *   CR, KR, MKR (lumped M), NEWMARK_EXPLICIT (lumped M): up to 3 matrices
   *   KR / MKR / NEWMARK_EXPLICIT with a general M: up to 6 / 4
   *   NEWMARK_MOD: 3 (Pn) + 1 (T, with K_e0) + 1-2 (E) (+ the tangent region, n <= 32)
   * fewer when C = 0 or G1 is diagonal.  A kind whose matrices do not fit at its n is
   * refused at prepare (RTHS_E_CAPACITY): see RTHS_INT_POOL_MATS (limits.h). */
  _Alignas(64) double pool[RTHS_INT_POOL_DOUBLES];
} rths_integrator;

/* Pool doubles the prepared configuration uses (0 before prepare). */
size_t rths_int_pool_used(const rths_integrator *it);
/* Bytes of the configuration-time scratch of rths_int_prepare (file static, one per
 * process: not part of a context). */
size_t rths_int_scratch_bytes(void);

/* Defaults: rho_inf = 1, gamma = 0.5, beta = 0.25, K_e0 = NULL, kernel FUSED. */
void rths_int_config_init(rths_int_config *cfg, rths_int_kind kind, double dt);

/* Scalar parameters of cfg's kind (validates kind, rho_inf, gamma, beta like prepare). */
RTHS_MUST_CHECK rths_status rths_int_params_of(const rths_int_config *cfg,
                                              rths_int_params *p);

/* Build every per-step matrix.  n x n column-major, n in [1, RTHS_MAX_DOF]:
 *   M     mass (kg), invertible (no massless DOF): required
 *   C     damping in the equation of motion (N s/m); NULL = 0
 *   K_ip  stiffness for the integration parameters (N/m): CR, KR, MKR: initial stiffness
 *         (+ experimental estimate K_eq); NEWMARK_MOD: numerical initial tangent (the
 *         experimental one goes in cfg->K_e0); NULL = 0; ignored by NEWMARK_EXPLICIT
 *   C_ip  damping for the integration parameters (N s/m): CR, KR, MKR (C + C_eq);
 *         NULL = 0; ignored by the Newmark kinds (they use C)
 * Codes: RTHS_E_NULL (it, cfg, M), RTHS_E_INT_KIND, RTHS_E_INT_DT, RTHS_E_INT_RHO,
 * RTHS_E_INT_PARAM, RTHS_E_SIZE (n = 0), RTHS_E_CAPACITY (n > RTHS_MAX_DOF, or the kind's
 * matrices at this n do not fit in the pool: RTHS_INT_POOL_MATS),
 * RTHS_E_NONFINITE, RTHS_E_INT_SINGULAR.  On failure *it is unchanged (an earlier
 * preparation stays usable).  Success discards any previous state (phase PREPARED).
 * The inputs M, K_ip, C_ip and cfg->K_e0 may lie in it->pool (exec staging keeps the
 * model's mass and configuration-time matrices there): they are read completely before
 * the pool is written (it is built in the file-static scratch and copied last); then, of
 * course, a failure leaves the pool holding them.  C must not lie in it->pool. */
RTHS_MUST_CHECK rths_status rths_int_prepare(rths_integrator *it, const rths_int_config *cfg,
                                            uint32_t n, const double *M, const double *C,
                                            const double *K_ip, const double *C_ip);

/* Initial state at t = 0: a0 = M^-1 (F0 - C v0 - R0) (always from equilibrium).
 * u0 (m), v0 (m/s), R0 = R(u0) (N), F0 (N): NULL = zero vector.  Allowed in any prepared
 * phase (restarts at step 0 with the prepare-time matrices, also after set_tangent).  _exp: also the measured experimental force at u0 (N),
 * NEWMARK_MOD only (others ignore it), reference of the first force increment. */
RTHS_MUST_CHECK rths_status rths_int_start(rths_integrator *it, const double *u0,
                                          const double *v0, const double *R0,
                                          const double *F0);
RTHS_MUST_CHECK rths_status rths_int_start_exp(rths_integrator *it, const double *u0,
                                              const double *v0, const double *R0,
                                              const double *F0, const double *Rexp0);

/* u_next (m, n entries) = displacement u_{i+1} to impose.  NEWMARK_MOD is implicit in
 * the load: it needs F_{i+1} now (rths_int_predict_load; plain predict -> RTHS_E_NULL);
 * the explicit kinds ignore F_next.  RTHS_E_INT_DIVERGED if u_{i+1} is not finite. */
RTHS_MUST_CHECK rths_status rths_int_predict(rths_integrator *it, double *u_next);
RTHS_MUST_CHECK rths_status rths_int_predict_load(rths_integrator *it, const double *F_next,
                                                 double *u_next);

/* R_next: total restoring force at u_{i+1} (N), numerical + measured experimental;
 * F_next: external load at t_{i+1} (N).  _exp: Rexp_next = the experimental part of
 * R_next (N), used by NEWMARK_MOD for the force increment of seed 001 eq. 12-13 (NULL =
 * no experimental force; the other kinds ignore it).  RTHS_E_NONFINITE for non-finite
 * inputs, RTHS_E_INT_DIVERGED for a non-finite result (phase stays PREDICTED). */
RTHS_MUST_CHECK rths_status rths_int_correct(rths_integrator *it, const double *R_next,
                                            const double *F_next);
RTHS_MUST_CHECK rths_status rths_int_correct_exp(rths_integrator *it, const double *R_next,
                                                const double *F_next,
                                                const double *Rexp_next);

/* Accept the step: state <- step i+1. */
RTHS_MUST_CHECK rths_status rths_int_commit(rths_integrator *it);

/* NEWMARK_MOD only (others: RTHS_E_INT_KIND): numerical tangent K_T (N/m, n x n) for the
 * following steps (the experimental tangent stays out of it, seed 001 eq. 13).  Allowed in
 * phase READY after the first committed step (the first step always uses K_ip + K_e0):
 * else RTHS_E_INT_SEQUENCE.  n > RTHS_INT_TANGENT_MAX_DOF: RTHS_E_CAPACITY (keep the
 * initial tangent).  RTHS_E_NONFINITE, RTHS_E_INT_SINGULAR; unchanged on failure. */
RTHS_MUST_CHECK rths_status rths_int_set_tangent(rths_integrator *it, const double *K_T);

/* Accessors (NULL / 0 before prepare).  u, v, a: committed state at step i. */
const double *rths_int_u(const rths_integrator *it);
const double *rths_int_v(const rths_integrator *it);
const double *rths_int_a(const rths_integrator *it);
uint64_t rths_int_step(const rths_integrator *it);
/* v_{i+1} (m/s) of the step in progress: CR / KR / MKR know it at predict (phase
 * PREDICTED or CORRECTED), the Newmark kinds only after correct (CORRECTED); else NULL.
 * For rate-dependent numerical elements evaluated at u_{i+1}. */
const double *rths_int_v_next(const rths_integrator *it);
double rths_int_time(const rths_integrator *it); /* step * dt, s */
uint32_t rths_int_n(const rths_integrator *it);
size_t rths_int_step_bytes(const rths_integrator *it); /* matrix bytes read per step */

/* Amplification matrix of the linear scheme for an SDOF m = 1, k = Omega^2, c = 2 zeta
 * Omega (dt = 1, model-based: K_ip = k, C_ip = c, no experimental split): x_{i+1} = A x_i,
 * x = [u, dt v, dt^2 a], A column-major (A[r + 3 c]).  Omega = omega dt >= 0, zeta >= 0
 * (RTHS_E_RANGE); cfg's kind, rho_inf, gamma, beta are used (cfg->dt is not). */
RTHS_MUST_CHECK rths_status rths_int_amplification(const rths_int_config *cfg, double Omega,
                                                  double zeta, double A[9]);

/* KR_ALPHA / MKR_ALPHA: the analytic limit Omega -> infinity of the amplification
 * matrix in the scaled state [u, dt v, a/omega^2] (any zeta).  Others: RTHS_E_INT_KIND. */
RTHS_MUST_CHECK rths_status rths_int_amplification_limit(const rths_int_config *cfg,
                                                        double A[9]);

#ifdef __cplusplus
}
#endif
#endif /* RTHS_INTEGRATOR_H */
