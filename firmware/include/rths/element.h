/*
 * rths/element.h -- story-shear / damper elements of the numerical substructure.
 *
 * An element acts between DOF i and DOF j (dof_i = -1 means ground):
 *   deformation d = u_j - u_i (m), velocity dv = v_j - v_i (m/s);
 *   its force f (N) is assembled as R_j += f, R_i -= f.
 *
 * Lifecycle (no heap, no I/O; reentrant):
 *   rths_elem_validate(desc, n_dof)          once, at configuration time
 *   rths_elem_init(desc, &state)              virgin state (CUREE: delta_int2 bisection here)
 *   per step, any number of times:
 *     rths_elem_trial(desc, &committed, &trial, d, dv, dt, &f, &k)
 *   once the step is accepted: committed = trial (plain struct copy; rths_elem_commit).
 * The trial depends only on the committed state and (d, dv, dt): repeating a trial
 * from the same committed state gives the same answer bit for bit.
 *
 * Equations, parameter tables and sources: docs/model.md (ALGORITHMS.md 6 and 7,
 * seed 001 eq. 18).  All units SI.
 */
#ifndef RTHS_ELEMENT_H
#define RTHS_ELEMENT_H

#include <stdint.h>
#include "rths/fe_mat.h"
#include "rths/limits.h"
#include "rths/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Element types; the numeric values are stable (they travel in configurations). */
typedef enum {
  RTHS_ELEM_LINEAR = 1,         /* f = k d + c dv                                  */
  RTHS_ELEM_BILINEAR = 2,       /* kinematic hardening, ALGORITHMS.md 7.3           */
  RTHS_ELEM_BOUCWEN = 3,        /* Bouc-Wen + Baber-Noori degradation, 7.2         */
  RTHS_ELEM_CUREE = 4,          /* CUREE / MSTEW 10-parameter wood wall, 7.1       */
  RTHS_ELEM_VISCOUS_TOGGLE = 5, /* f = C0 fa^2 dv (seed 001 eq. 18)                */
  RTHS_ELEM_MAXWELL = 6         /* nonlinear fluid damper, spring K_D + dashpot, 6 */
} rths_elem_type;

/* ---- parameter indices in rths_elem_desc.p[], per type (units; bounds) ---------- */
enum {
  /* LINEAR */
  RTHS_LIN_K = 0, /* stiffness k, N/m; finite (may be negative, e.g. P-delta)      */
  RTHS_LIN_C = 1, /* damping c, N s/m; >= 0                                        */
  /* BILINEAR */
  RTHS_BIL_E = 0,  /* elastic stiffness E = k0, N/m; > 0                           */
  RTHS_BIL_FY = 1, /* yield force Fy, N; > 0                                       */
  RTHS_BIL_B = 2,  /* hardening ratio b (E_h = b E); 0 <= b < 1                    */
  /* BOUCWEN (OpenSees BoucWenMaterial form; z has units of m) */
  RTHS_BW_ALPHA = 0,     /* post/pre-yield ratio alpha; 0 <= alpha <= 1            */
  RTHS_BW_K0 = 1,        /* k0, N/m; > 0                                            */
  RTHS_BW_N = 2,         /* exponent n; 1 <= n <= 50                                */
  RTHS_BW_GAMMA = 3,     /* gamma, 1/m^n; finite; gamma + beta > 0 (bounded z)      */
  RTHS_BW_BETA = 4,      /* beta, 1/m^n; finite; gamma + beta > 0                   */
  RTHS_BW_A0 = 5,        /* A0 (dimensionless); > 0                                 */
  RTHS_BW_DELTA_A = 6,   /* deltaA, 1/J; >= 0                                       */
  RTHS_BW_DELTA_NU = 7,  /* deltaNu, 1/J; >= 0                                      */
  RTHS_BW_DELTA_ETA = 8, /* deltaEta, 1/J; >= 0                                     */
  RTHS_BW_TOL = 9,       /* Newton tolerance on z, m; > 0                           */
  RTHS_BW_MAXITER = 10,  /* Newton iteration limit; integer 1..200                  */
  /* CUREE (OpenSees SAWSMaterial order) */
  RTHS_CUREE_F0 = 0,    /* F0, N: intercept of the asymptotic envelope line; > 0    */
  RTHS_CUREE_FI = 1,    /* FI, N: pinching-line intercept; >= 0                     */
  RTHS_CUREE_DU = 2,    /* delta_u, m: displacement at peak force; > 0              */
  RTHS_CUREE_K0 = 3,    /* K0 = S0, N/m: initial stiffness; > 0                     */
  RTHS_CUREE_R1 = 4,    /* r1: asymptotic stiffness ratio; 0 <= r1 < 1              */
  RTHS_CUREE_R2 = 5,    /* r2: post-peak stiffness ratio; < 0                       */
  RTHS_CUREE_R3 = 6,    /* r3: unloading stiffness ratio; > r4 (and > 0)           */
  RTHS_CUREE_R4 = 7,    /* r4: pinching stiffness ratio; 0 < r4 < 1, < r3 (docs)    */
  RTHS_CUREE_ALPHA = 8, /* alpha: reloading stiffness degradation; 0 <= alpha <= 1 */
  RTHS_CUREE_BETA = 9,  /* beta: reloading-target factor; >= 1                      */
  /* VISCOUS_TOGGLE */
  RTHS_VT_C0 = 0, /* damper coefficient C0, N s/m; >= 0                            */
  RTHS_VT_F = 1,  /* displacement amplification factor f; finite                   */
  /* MAXWELL: dF/dt = K_D (dv - sgn(F) |F / C_D|^(1/alpha)) */
  RTHS_MX_KD = 0,    /* series spring K_D, N/m; > 0                                */
  RTHS_MX_CD = 1,    /* dashpot C_D, N (s/m)^alpha; > 0                            */
  RTHS_MX_ALPHA = 2, /* velocity exponent alpha; 0.05 <= alpha <= 1                */
  RTHS_MX_NSUB = 3   /* TR-BDF2 sub-steps per trial; integer 0..64 (0 = default 4) */
};

/* Maxwell defaults and CUREE constants (documented in docs/model.md). */
#define RTHS_MX_NSUB_DEFAULT 4
#define RTHS_MX_NSUB_MAX 64
#define RTHS_CUREE_K_FAIL_REL 1e-8  /* failed wall: F = 1e-8 K0 d, tangent 1e-8 K0      */
#define RTHS_CUREE_MAX_TRANSITIONS 16

typedef struct {
  uint32_t type;    /* rths_elem_type */
  int32_t dof_i;    /* -1 (ground) .. n-1, != dof_j */
  int32_t dof_j;    /* 0 .. n-1 */
  double p[RTHS_ELEM_MAX_PARAMS]; /* parameters, indices above; unused entries ignored */
} rths_elem_desc;

/* rths_curee_state: see rths/fe_mat.h (the story element and the SAWS material share it). */

/* State of one element, big enough for any type.  d, dv, f, k are the displacement,
 * velocity, force and tangent of the last trial (or of the commit); s is the history,
 * the same union as a material's (rths_mat_hist of fe_mat.h): the story elements run the
 * uniaxial-material code (BOUCWEN = BoucWen, CUREE = SAWS, MAXWELL = Maxwell,
 * VISCOUS_TOGGLE = Viscous with alpha 1, BILINEAR = Steel01 without isotropic hardening,
 * LINEAR = Elastic) with d as the strain. */
typedef struct {
  double d;  /* m   */
  double dv; /* m/s */
  double f;  /* N   */
  double k;  /* N/m, tangent df/dd */
  rths_mat_hist s;
} rths_elem_state;

/* Validates type, DOFs (n_dof DOFs) and parameters.  Codes: RTHS_E_NULL,
 * RTHS_E_MODEL_ELEM_TYPE, RTHS_E_MODEL_ELEM_DOF, RTHS_E_NONFINITE (NaN/Inf in a used
 * parameter), RTHS_E_MODEL_ELEM_PARAM, RTHS_E_MODEL_CUREE_PARAM. */
RTHS_MUST_CHECK rths_status rths_elem_validate(const rths_elem_desc *desc, uint32_t n_dof);

/* Virgin state (zero deformation and force).  Validates the parameters first (DOFs not
 * checked).  CUREE: computes Fu, delta_y, delta_F and delta_int2 (bisection). */
RTHS_MUST_CHECK rths_status rths_elem_init(const rths_elem_desc *desc, rths_elem_state *st);

/* Initial tangent stiffness (N/m) and initial viscous coefficient (N s/m), for K_init /
 * C_IP.  LINEAR k, c; BILINEAR E, 0; BOUCWEN alpha k0 + (1-alpha) k0 A0, 0; CUREE K0, 0;
 * VISCOUS_TOGGLE 0, C0 f^2; MAXWELL 0, 0 (treated explicitly, tangent 0 as OpenSees
 * ViscousDamper; see rths_elem_maxwell_kv_equivalent).  Unknown type: 0. */
double rths_elem_initial_stiffness(const rths_elem_desc *desc);
double rths_elem_initial_damping(const rths_elem_desc *desc);

/* Trial state at deformation d (m), velocity dv (m/s), time step dt (s, >= 0; used by
 * MAXWELL only) from the committed state.  Writes *trial (may not alias committed),
 * *force (N) and *tangent (N/m, df/dd).  Codes: RTHS_E_NULL, RTHS_E_NONFINITE (input or
 * result not finite), RTHS_E_MODEL_ELEM_SOLVE (Newton / path search failed; *trial,
 * *force and *tangent then hold the committed values), RTHS_E_MODEL_ELEM_TYPE. */
RTHS_MUST_CHECK rths_status rths_elem_trial(const rths_elem_desc *desc,
                                           const rths_elem_state *committed,
                                           rths_elem_state *trial, double d, double dv,
                                           double dt, double *force, double *tangent);

/* committed = trial. */
void rths_elem_commit(rths_elem_state *committed, const rths_elem_state *trial);

/* ---- CUREE internals (curee.c), public for tests and the emulator ----------------
 * p is rths_elem_desc.p of a CUREE element. */

/* Parameter checks (each documented in docs/model.md): RTHS_E_NONFINITE,
 * RTHS_E_MODEL_CUREE_PARAM. */
RTHS_MUST_CHECK rths_status rths_elem_curee_validate(const double *p);

/* The same checks naming the parameter (OpenSees SAWS names) in *why (may be NULL);
 * RTHS_E_MAT_PARAM instead of RTHS_E_MODEL_CUREE_PARAM (the SAWS material uses it). */
RTHS_MUST_CHECK rths_status rths_elem_curee_check(const double *p, const char **why);

/* Virgin state and constants Fu, delta_y, delta_F, delta_int2 (bisection on [0, 2 du]).
 * p must have passed rths_elem_curee_validate. */
void rths_elem_curee_init(const double *p, rths_curee_state *st);

/* Trial force (N) and tangent (N/m) at displacement d (m) from the committed state c;
 * t receives the trial state.  RTHS_E_MODEL_ELEM_SOLVE if the path search does not
 * settle within RTHS_CUREE_MAX_TRANSITIONS transitions. */
RTHS_MUST_CHECK rths_status rths_elem_curee_trial(const double *p, const rths_curee_state *c,
                                                 rths_curee_state *t, double d, double *f,
                                                 double *k);

/* ---- Maxwell equivalent Kelvin-Voigt (ALGORITHMS.md 6) ----------------------------- */
typedef enum {
  RTHS_MX_LIN_SECANT = 0,  /* c = C_D v0^(alpha-1), v0 = omega u0             */
  RTHS_MX_LIN_TANGENT = 1, /* c = alpha C_D v0^(alpha-1)                       */
  RTHS_MX_LIN_ENERGY = 2   /* c = lambda C_D (omega u0)^(alpha-1) / pi          */
} rths_mx_lin_mode;

/* Equivalent spring K_eq (N/m) and dashpot C_eq (N s/m) of the Maxwell damper in
 * harmonic motion of amplitude u0 (m) at omega (rad/s): linearize the dashpot to c
 * (mode), then K* = i omega c K_D / (K_D + i omega c):
 *   K_eq = K_D (omega lr)^2 / (1 + (omega lr)^2), C_eq = c / (1 + (omega lr)^2),
 *   lr = c / K_D.  omega = 0: K_eq = 0, C_eq = c (requires alpha = 1).
 * Codes: RTHS_E_NULL, RTHS_E_NONFINITE, RTHS_E_RANGE (C_D, K_D <= 0, alpha outside
 * (0, 1], omega or u0 < 0, or omega u0 = 0 with alpha < 1), RTHS_E_MODEL_ELEM_PARAM
 * (unknown mode). */
RTHS_MUST_CHECK rths_status rths_elem_maxwell_kv_equivalent(double C_D, double alpha,
                                                           double K_D, double omega,
                                                           double u0, uint32_t mode,
                                                           double *K_eq, double *C_eq);

/* lambda(alpha) = 2^(2+alpha) Gamma^2(1 + alpha/2) / Gamma(2 + alpha) (pi at alpha = 1). */
double rths_elem_maxwell_lambda(double alpha);

#ifdef __cplusplus
}
#endif
#endif /* RTHS_ELEMENT_H */
