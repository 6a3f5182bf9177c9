/*
 * rths/fe_mat.h -- uniaxial materials of the finite-element substructure, with OpenSees
 * names, parameters and semantics (docs/fe.md "Uniaxial materials").
 *
 * A material maps a strain (or any 1D deformation: a zeroLength spring's elongation in m,
 * a hinge rotation in rad) and its rate to a stress (or force / moment) and a tangent.
 * The units follow the use: in a fiber section strain is dimensionless and stress in Pa;
 * in a zeroLength spring "strain" is in m (or rad) and "stress" in N (or N m).  The
 * tables below give the SI units for the fiber use; for springs read N for Pa and m for
 * strain, as OpenSees does.
 *
 * Lifecycle (no heap, no I/O, reentrant):
 *   rths_mat_validate(desc, &why)     once, at configuration time
 *   rths_mat_init(desc, &state)       virgin state
 *   per step, any number of times:
 *     rths_mat_trial(desc, &committed, &trial, strain, strain_rate, dt, &stress, &tangent)
 *   once the step is accepted: committed = trial (struct copy; rths_mat_commit).
 * A trial is a pure function of (desc, committed, strain, strain_rate, dt): repeating it
 * from the same committed state gives the same bits.  A trial writes every byte of
 * *trial that a later trial or commit reads, so a caller may also double-buffer
 * (swap committed/trial pointers) instead of copying.
 *
 * Parameters are given in OpenSees order (the order of the `uniaxialMaterial` command
 * after the tag), all of them: OpenSees' optional arguments are not optional here, their
 * OpenSees defaults are listed so that an importer can fill them in.
 */
#ifndef RTHS_FE_MAT_H
#define RTHS_FE_MAT_H

#include <stdint.h>
#include "rths/limits.h"
#include "rths/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Material types; the numeric values are stable (they travel in configurations). */
typedef enum {
  RTHS_MAT_ELASTIC = 1,        /* uniaxialMaterial Elastic E eta                             */
  RTHS_MAT_ELASTIC_PP = 2,     /* uniaxialMaterial ElasticPP E epsyP epsyN eps0              */
  RTHS_MAT_STEEL01 = 3,        /* uniaxialMaterial Steel01 Fy E0 b a1 a2 a3 a4               */
  RTHS_MAT_STEEL02 = 4,        /* uniaxialMaterial Steel02 Fy E0 b R0 cR1 cR2 a1 a2 a3 a4 sigInit */
  RTHS_MAT_CONCRETE01 = 5,     /* uniaxialMaterial Concrete01 fpc epsc0 fpcu epsU            */
  RTHS_MAT_HYSTERETIC = 6,     /* uniaxialMaterial Hysteretic, 3-point backbone (17 values)  */
  RTHS_MAT_HYSTERETIC2 = 7,    /* uniaxialMaterial Hysteretic, 2-point backbone (13 values)  */
  RTHS_MAT_BOUCWEN = 8,        /* uniaxialMaterial BoucWen alpha ko n gamma beta Ao deltaA deltaNu deltaEta tol maxNumIter */
  RTHS_MAT_SAWS = 9,           /* uniaxialMaterial SAWS (CUREE) F0 FI DU S0 R1 R2 R3 R4 alpha beta */
  RTHS_MAT_VISCOUS = 10,       /* uniaxialMaterial Viscous C alpha minVel                    */
  RTHS_MAT_MAXWELL = 11        /* nonlinear Maxwell fluid damper K C alpha nsub (rate-dependent) */
} rths_mat_type;

/* ---- parameter indices in rths_mat_desc.p[] (OpenSees order; unit; bounds; default) ----
 * Bounds are enforced by rths_mat_validate; every used parameter must also be finite. */
enum {
  /* Elastic: stress = E strain + eta strain_rate.  (OpenSees' optional Eneg: not supported.) */
  RTHS_MAT_EL_E = 0,    /* E, Pa; finite (may be negative: geometric softening)       */
  RTHS_MAT_EL_ETA = 1,  /* eta, Pa s; >= 0; OpenSees default 0                          */

  /* ElasticPP: elastic-perfectly plastic, plastic strain updated on commit (OpenSees). */
  RTHS_MAT_EPP_E = 0,     /* E, Pa; > 0                                                 */
  RTHS_MAT_EPP_EPSYP = 1, /* epsyP, yield strain in tension; > 0                        */
  RTHS_MAT_EPP_EPSYN = 2, /* epsyN, yield strain in compression; < 0; default -epsyP    */
  RTHS_MAT_EPP_EPS0 = 3,  /* eps0, initial strain; finite; default 0                    */

  /* Steel01: bilinear, kinematic hardening, optional isotropic hardening a1..a4. */
  RTHS_MAT_S01_FY = 0, /* Fy, Pa; > 0                                                   */
  RTHS_MAT_S01_E0 = 1, /* E0, Pa; > 0                                                   */
  RTHS_MAT_S01_B = 2,  /* b, hardening ratio; 0 <= b < 1                                */
  RTHS_MAT_S01_A1 = 3, /* a1, isotropic hardening, compression; >= 0; default 0         */
  RTHS_MAT_S01_A2 = 4, /* a2; > 0; default 1                                            */
  RTHS_MAT_S01_A3 = 5, /* a3, isotropic hardening, tension; >= 0; default 0             */
  RTHS_MAT_S01_A4 = 6, /* a4; > 0; default 1                                            */

  /* Steel02: Giuffre-Menegotto-Pinto with Filippou isotropic hardening. */
  RTHS_MAT_S02_FY = 0,      /* Fy, Pa; > 0                                              */
  RTHS_MAT_S02_E0 = 1,      /* E0, Pa; > 0                                              */
  RTHS_MAT_S02_B = 2,       /* b; 0 <= b < 1                                            */
  RTHS_MAT_S02_R0 = 3,      /* R0; > 0; default 15 (10..20 typical)                     */
  RTHS_MAT_S02_CR1 = 4,     /* cR1; >= 0; default 0.925                                 */
  RTHS_MAT_S02_CR2 = 5,     /* cR2; > 0; default 0.15                                   */
  RTHS_MAT_S02_A1 = 6,      /* a1; >= 0; default 0                                      */
  RTHS_MAT_S02_A2 = 7,      /* a2; > 0; default 1                                       */
  RTHS_MAT_S02_A3 = 8,      /* a3; >= 0; default 0                                      */
  RTHS_MAT_S02_A4 = 9,      /* a4; > 0; default 1                                       */
  RTHS_MAT_S02_SIGINIT = 10, /* sigInit, initial stress, Pa; |sigInit| < Fy; default 0  */

  /* Concrete01: Kent-Scott-Park envelope, no tension, Karsan-Jirsa unloading.  Signs as
   * OpenSees: any sign accepted, all four are made negative (compression). */
  RTHS_MAT_C01_FPC = 0,   /* fpc, peak compressive stress, Pa; != 0                     */
  RTHS_MAT_C01_EPSC0 = 1, /* epsc0, strain at peak; != 0                                */
  RTHS_MAT_C01_FPCU = 2,  /* fpcu, crushing stress, Pa; |fpcu| <= |fpc|                 */
  RTHS_MAT_C01_EPSU = 3,  /* epsU, strain at crushing; |epsU| > |epsc0|                 */

  /* Hysteretic, 3-point backbone (OpenSees HystereticMaterial, 17 values). */
  RTHS_MAT_HYS_S1P = 0, RTHS_MAT_HYS_E1P = 1, /* s1p (Pa), e1p; e1p > 0            */
  RTHS_MAT_HYS_S2P = 2, RTHS_MAT_HYS_E2P = 3, /* s2p, e2p; e2p > e1p               */
  RTHS_MAT_HYS_S3P = 4, RTHS_MAT_HYS_E3P = 5, /* s3p, e3p; e3p > e2p               */
  RTHS_MAT_HYS_S1N = 6, RTHS_MAT_HYS_E1N = 7, /* s1n, e1n; e1n < 0                 */
  RTHS_MAT_HYS_S2N = 8, RTHS_MAT_HYS_E2N = 9, /* s2n, e2n; e2n < e1n               */
  RTHS_MAT_HYS_S3N = 10, RTHS_MAT_HYS_E3N = 11, /* s3n, e3n; e3n < e2n             */
  RTHS_MAT_HYS_PINCHX = 12,  /* pinchX, deformation pinching; [0, 1]               */
  RTHS_MAT_HYS_PINCHY = 13,  /* pinchY, force pinching; [0, 1]                      */
  RTHS_MAT_HYS_DAMAGE1 = 14, /* damage1, ductility damage; >= 0                     */
  RTHS_MAT_HYS_DAMAGE2 = 15, /* damage2, energy damage; >= 0                        */
  RTHS_MAT_HYS_BETA = 16,    /* beta, unloading-stiffness exponent; >= 0; default 0 */
  /* s1p > 0, s1n < 0 (the first segment passes through the origin with slope > 0). */

  /* Hysteretic, 2-point backbone (13 values, OpenSees order): s1p e1p s2p e2p s1n e1n
   * s2n e2n pinchX pinchY damage1 damage2 beta.  OpenSees puts the middle point at the
   * midpoint of the two: the response is that of the 3-point form with
   * (s2, e2) = ((s1 + s2') / 2, (e1 + e2') / 2), (s3, e3) = (s2', e2'). */
  RTHS_MAT_HYS2_S1P = 0, RTHS_MAT_HYS2_E1P = 1, RTHS_MAT_HYS2_S2P = 2, RTHS_MAT_HYS2_E2P = 3,
  RTHS_MAT_HYS2_S1N = 4, RTHS_MAT_HYS2_E1N = 5, RTHS_MAT_HYS2_S2N = 6, RTHS_MAT_HYS2_E2N = 7,
  RTHS_MAT_HYS2_PINCHX = 8, RTHS_MAT_HYS2_PINCHY = 9, RTHS_MAT_HYS2_DAMAGE1 = 10,
  RTHS_MAT_HYS2_DAMAGE2 = 11, RTHS_MAT_HYS2_BETA = 12,

  /* BoucWen (OpenSees BoucWenMaterial; the story element RTHS_ELEM_BOUCWEN of element.h
   * runs the same code).  z has the unit of strain. */
  RTHS_MAT_BW_ALPHA = 0,     /* alpha, post/pre-yield ratio; [0, 1]                     */
  RTHS_MAT_BW_KO = 1,        /* ko, Pa; > 0                                             */
  RTHS_MAT_BW_N = 2,         /* n; [1, 50]                                              */
  RTHS_MAT_BW_GAMMA = 3,     /* gamma; finite, gamma + beta > 0                         */
  RTHS_MAT_BW_BETA = 4,      /* beta; finite                                            */
  RTHS_MAT_BW_AO = 5,        /* Ao; > 0                                                 */
  RTHS_MAT_BW_DELTA_A = 6,   /* deltaA; >= 0                                            */
  RTHS_MAT_BW_DELTA_NU = 7,  /* deltaNu; >= 0                                           */
  RTHS_MAT_BW_DELTA_ETA = 8, /* deltaEta; >= 0                                          */
  RTHS_MAT_BW_TOL = 9,       /* tolerance on z; > 0; OpenSees default 1e-8              */
  RTHS_MAT_BW_MAXITER = 10,  /* maxNumIter; integer 1..200; OpenSees default 20         */

  /* SAWS = CUREE / MSTEW wood wall (OpenSees SAWSMaterial order; the story element
   * RTHS_ELEM_CUREE runs the same code, bounds in docs/model.md 1.5). */
  RTHS_MAT_SAWS_F0 = 0, RTHS_MAT_SAWS_FI = 1, RTHS_MAT_SAWS_DU = 2, RTHS_MAT_SAWS_S0 = 3,
  RTHS_MAT_SAWS_R1 = 4, RTHS_MAT_SAWS_R2 = 5, RTHS_MAT_SAWS_R3 = 6, RTHS_MAT_SAWS_R4 = 7,
  RTHS_MAT_SAWS_ALPHA = 8, RTHS_MAT_SAWS_BETA = 9,

  /* Viscous: stress = C |rate|^alpha sgn(rate), tangent 0, damping tangent
   * alpha C max(|rate|, minVel)^(alpha-1) (OpenSees ViscousMaterial). */
  RTHS_MAT_VIS_C = 0,      /* C, Pa (s)^alpha; >= 0                                     */
  RTHS_MAT_VIS_ALPHA = 1,  /* alpha; (0, 2]                                             */
  RTHS_MAT_VIS_MINVEL = 2, /* minVel (only for the damping tangent); > 0; default 1e-11 */

  /* Maxwell: spring K in series with the dashpot C |v|^alpha, dF/dt = K (rate - s(F)),
   * TR-BDF2 sub-steps over dt (the story element RTHS_ELEM_MAXWELL runs the same code;
   * docs/model.md 1.6).  Not an OpenSees material (closest: ViscousDamper). */
  RTHS_MAT_MX_K = 0,     /* K, Pa; > 0                                                  */
  RTHS_MAT_MX_C = 1,     /* C, Pa (s)^alpha; > 0                                        */
  RTHS_MAT_MX_ALPHA = 2, /* alpha; [0.05, 1]                                            */
  RTHS_MAT_MX_NSUB = 3   /* sub-steps per trial; integer 0..64 (0 = 4)                  */
};

/* OpenSees default values, for importers (rths_mat_defaults fills them). */
#define RTHS_MAT_S02_R0_DEFAULT 15.0
#define RTHS_MAT_S02_CR1_DEFAULT 0.925
#define RTHS_MAT_S02_CR2_DEFAULT 0.15
#define RTHS_MAT_BW_TOL_DEFAULT 1e-8
#define RTHS_MAT_BW_MAXITER_DEFAULT 20
#define RTHS_MAT_VIS_MINVEL_DEFAULT 1e-11

typedef struct {
  uint32_t type; /* rths_mat_type */
  uint32_t reserved; /* 0 */
  double p[RTHS_MAT_MAX_PARAMS]; /* parameters, indices above; unused entries ignored */
} rths_mat_desc;

/* CUREE / SAWS history (OpenSees HYSTR names in comments) and constants fixed at init. */
typedef struct {
  int32_t path;      /* LPATH 0..14 (0 = failed, permanent) */
  int32_t pprev;     /* LPPREV */
  int32_t yplus;     /* IYPLUS: positive side has left the virgin branch */
  int32_t yminus;    /* IYMINS */
  double dold;       /* DOLD (anchor of the reversal on paths 9-12) */
  double dunp, funp; /* last positive envelope point */
  double dunm, funm; /* last negative envelope point */
  double dmaxp, fmaxp; /* positive reloading target */
  double dmaxm, fmaxm; /* negative reloading target */
  double sp;         /* reloading stiffness K_p */
  /* constants (computed at init) */
  double fu;         /* F(delta_u) */
  double dint2;      /* envelope / upper pinching line intersection (> 0) */
  double dy;         /* F0/K0 */
  double dfail;      /* failure displacement */
} rths_curee_state;

/* Material history, one layout per type (internal to firmware/src/model/mat; public for
 * tests and the story elements).  Size fixed by RTHS_MAT_HIST_WORDS (limits.h). */
typedef union {
  double w[RTHS_MAT_HIST_WORDS];
  struct { double ep; } epp;                       /* ElasticPP plastic strain */
  struct { double min_strain, max_strain, shift_p, shift_n; int32_t loading; } s01;
  struct { double epsmin, epsmax, epspl, epss0, sigs0, epsr, sigr; int32_t kon; } s02;
  struct { double min_strain, end_strain, unload_slope; } c01;
  struct { double rot_max, rot_min, rot_pu, rot_nu, energy_d; int32_t load_ind; } hys;
  struct { double z, e; } bw;                      /* Bouc-Wen z (strain), energy e */
  rths_curee_state cu;                             /* SAWS / CUREE */
  struct { uint32_t nsub; } mx;                    /* Maxwell: resolved sub-step count */
} rths_mat_hist;

/* State of one material.  strain/rate/stress/tangent are those of the last trial (or of
 * the commit); h is the history.  160 bytes at the default RTHS_MAT_HIST_WORDS. */
typedef struct {
  double strain;      /* -, or m / rad for springs */
  double strain_rate; /* 1/s, or m/s / rad/s */
  double stress;      /* Pa, or N / N m */
  double tangent;     /* d stress / d strain */
  rths_mat_hist h;
} rths_mat_state;

/* Number of parameters a type uses (0 for an unknown type). */
uint32_t rths_mat_n_params(uint32_t type);

/* OpenSees name of a type ("Steel02"), "unknown" otherwise. */
const char *rths_mat_name(uint32_t type);

/* Validates type and parameters.  On failure *why (if why != NULL) receives a constant
 * message naming the material and the OpenSees parameter, e.g.
 * "Steel02: b must be in [0, 1)".  Codes: RTHS_E_NULL, RTHS_E_MAT_TYPE, RTHS_E_NONFINITE
 * (NaN/Inf in a used parameter), RTHS_E_MAT_PARAM. */
RTHS_MUST_CHECK rths_status rths_mat_validate(const rths_mat_desc *desc, const char **why);

/* Virgin state (zero strain; Steel02 sigInit as OpenSees).  Validates first (same codes;
 * *st untouched on failure). */
RTHS_MUST_CHECK rths_status rths_mat_init(const rths_mat_desc *desc, rths_mat_state *st);

/* Initial tangent (OpenSees getInitialTangent): Elastic E, ElasticPP E, Steel01/02 E0,
 * Concrete01 2 fpc/epsc0, Hysteretic s1p/e1p, BoucWen alpha ko + (1-alpha) ko Ao, SAWS S0,
 * Viscous 0, Maxwell 0.  0 for an unknown type. */
double rths_mat_initial_tangent(const rths_mat_desc *desc);

/* Initial damping tangent d stress / d rate at rest (for C_init): Elastic eta, Viscous
 * with alpha = 1: C (alpha != 1: 0, the tangent is unbounded or zero at rest), all others
 * 0.  See rths_mat_damp_tangent for the current one. */
double rths_mat_initial_damp_tangent(const rths_mat_desc *desc);

/* Damping tangent of a state (OpenSees getDampTangent): Elastic eta, Viscous
 * alpha C max(|rate|, minVel)^(alpha-1), others 0. */
double rths_mat_damp_tangent(const rths_mat_desc *desc, const rths_mat_state *st);

/* Trial state at strain, strain_rate and time step dt (s, >= 0; used by Maxwell only)
 * from the committed state.  Writes *trial (must not alias committed), *stress, *tangent.
 * Codes: RTHS_E_NULL, RTHS_E_NONFINITE (input or result not finite),
 * RTHS_E_MAT_SOLVE (local Newton / path search failed: *trial, *stress, *tangent then
 * hold the committed values), RTHS_E_MAT_TYPE. */
RTHS_MUST_CHECK rths_status rths_mat_trial(const rths_mat_desc *desc,
                                          const rths_mat_state *committed,
                                          rths_mat_state *trial, double strain,
                                          double strain_rate, double dt, double *stress,
                                          double *tangent);

/* committed = trial. */
void rths_mat_commit(rths_mat_state *committed, const rths_mat_state *trial);

/* Fills the OpenSees defaults of the optional parameters of desc->type (Steel01 a1..a4
 * = 0 1 0 1; Steel02 R0 cR1 cR2 a1..a4 sigInit = 15 0.925 0.15 0 1 0 1 0; BoucWen tol
 * maxNumIter = 1e-8 20; Viscous minVel = 1e-11; ElasticPP eps0 = 0 and epsyN = -epsyP
 * when epsyN is 0; Hysteretic beta = 0) for the entries at index >= n_given. */
void rths_mat_defaults(rths_mat_desc *desc, uint32_t n_given);

#ifdef __cplusplus
}
#endif
#endif /* RTHS_FE_MAT_H */
