/*
 * rths/fe_model.h -- a 2D finite-element frame as the numerical substructure
 * (docs/fe.md "Model"): nodes (ux, uy, rz), fixities, equalDOF and rigid-diaphragm
 * constraints (eliminated by transformation, as OpenSees' Transformation handler),
 * lumped nodal masses (rotational mass allowed), Rayleigh damping with the INITIAL
 * stiffness (OpenSees `rayleigh alphaM 0 betaKinit 0`), uniform excitation and nodal load
 * patterns on time series, recorders, and the experimental elements (actuators acting on
 * any DOF combination w).  The elements, sections and materials are those of
 * rths/fe_elem.h, rths/fe_section.h, rths/fe_mat.h (OpenSees semantics).
 *
 * Equation of motion in the free equations (after fixities and constraints):
 *   M a + C v + R(u, v) = F(t),   C = alphaM M + betaK sum_{e: Rayleigh} K0_e,
 *   R = K_lin u + sum_{nonlinear e} f_e(u_e, v_e) + sum_k s_k f_meas,k w_k,
 *   F = -sum_x M iota_x ag_x(t) + sum_p series_p(t) P_p.
 * Elements whose force is linear in the displacements (elasticBeamColumn with a Linear
 * transformation; zeroLength / truss / twoNodeLink whose materials are all Elastic with
 * eta = 0) are assembled into the sparse K_lin and never looped over; the others are
 * evaluated every step through rths_fe_elem_trial (a fixed-capacity state pool,
 * committed and trial banks swapped on commit).
 *
 * Equation numbering: node by node, then renumbered by the fill-reducing ordering of the
 * pattern of M + C_ip + K_ip (sparse.h), so the integrator factors it in natural order.
 *
 * Configuration time: fill an rths_fe_desc (rths_fe_desc_init), rths_fe_prepare()
 * validates everything and reports the first bad field (rths_fe_error: constant field
 * name + index); the model is written only when everything is valid (a refused
 * description leaves *m unchanged, except m->prepared which stays as it was).
 * prepare uses static scratch: not reentrant, never from the tick.
 * Per step: rths_fe_internal_force, rths_fe_commit, rths_fe_load, rths_fe_act_disp,
 * rths_fe_act_force, rths_fe_record: no heap, no system call, bounded.
 */
#ifndef RTHS_FE_MODEL_H
#define RTHS_FE_MODEL_H

#include <stdint.h>

#include "rths/fe_elem.h"
#include "rths/fe_mat.h"
#include "rths/fe_section.h"
#include "rths/limits.h"
#include "rths/sparse.h"
#include "rths/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* node DOF components (fix bits 1 << comp) */
enum { RTHS_FE_UX = 0, RTHS_FE_UY = 1, RTHS_FE_RZ = 2 };

/* Multi-point constraints. */
typedef enum {
  RTHS_FE_MPC_EQUAL_DOF = 1,      /* equalDOF rNode cNode dofs: u_c,k = u_r,k for k in dofs */
  RTHS_FE_MPC_RIGID_DIAPHRAGM = 2 /* 2D rigid floor: ux_c = ux_r (nodes at the retained
                                     node's height, |y_c - y_r| <= 1e-9 max(1, |y|) m) */
} rths_fe_mpc_kind;

typedef struct {
  uint32_t kind;        /* rths_fe_mpc_kind */
  uint32_t retained;    /* node index */
  uint32_t constrained; /* node index, != retained */
  uint32_t dofs;        /* EQUAL_DOF: bit mask of components (1 ux, 2 uy, 4 rz), != 0 */
} rths_fe_mpc;

/* Section parts (OpenSees section Fiber contents). */
typedef enum {
  RTHS_FE_PART_RECT = 1,     /* patch rect mat nfy nfz yI zI yJ zJ: v[0..3] */
  RTHS_FE_PART_QUAD = 2,     /* patch quad mat nIJ nJK yI zI yJ zJ yK zK yL zL: v[0..7] */
  RTHS_FE_PART_STRAIGHT = 3, /* layer straight mat n area yS zS yE zE: n1 = n, area, v[0..3] */
  RTHS_FE_PART_FIBER = 4     /* fiber y z area mat: v[0] = y, area */
} rths_fe_part_kind;

typedef struct {
  uint32_t kind;   /* rths_fe_part_kind */
  uint32_t mat;    /* material index */
  uint32_t n1, n2; /* subdivisions / bar count */
  double area;     /* m^2 (layer bars, single fiber) */
  double v[8];     /* coordinates, m */
} rths_fe_sec_part;

typedef struct {
  uint32_t first_part, n_parts; /* parts[first_part .. first_part + n_parts) */
  uint32_t flags;               /* RTHS_SEC_NO_CENTROID */
  uint32_t reserved;
} rths_fe_sec_desc;

typedef struct {
  uint32_t node_i, node_j; /* node indices (zeroLength: coincident) */
  rths_fe_elem_desc d;     /* type and parameters (fe_elem.h; mat / sec are indices) */
} rths_fe_elem_rec;

/* Time series (OpenSees timeSeries). value(t) = factor * g(t - t_start), 0 for t < t_start. */
typedef enum {
  RTHS_FE_TS_CONSTANT = 1, /* g = 1 */
  RTHS_FE_TS_LINEAR = 2,   /* g = tau */
  RTHS_FE_TS_PATH = 3,     /* samples every dt from tau = 0, linear interpolation; 0 after the
                              last sample (OpenSees Path without -useLast) */
  RTHS_FE_TS_TRIG = 4      /* g = sin(2 pi tau / period + shift) for tau <= t_end - t_start */
} rths_fe_ts_kind;

typedef struct {
  uint32_t kind;          /* rths_fe_ts_kind */
  uint32_t offset, count; /* PATH: samples[offset .. offset + count), count >= 2 */
  double factor;          /* -factor, finite */
  double t_start;         /* s, >= 0 (PATH -startTime, TRIG tStart) */
  double dt;              /* PATH: s, > 0 */
  double period;          /* TRIG: s, > 0 */
  double t_end;           /* TRIG: s, > t_start */
  double shift;           /* TRIG: rad */
} rths_fe_series;

typedef struct {
  uint32_t dir;    /* 1 ux, 2 uy, 3 rz (pattern UniformExcitation dir) */
  uint32_t series; /* time series index (-accel), m/s^2 (rad/s^2 for dir 3) */
  double factor;   /* -fact, finite */
} rths_fe_excite;

typedef struct {
  uint32_t series;            /* time series index */
  uint32_t first_load, n_loads; /* loads[first_load .. first_load + n_loads) */
} rths_fe_pattern;

typedef struct {
  uint32_t node;
  double f[3]; /* N, N, N m */
} rths_fe_nodal_load;

/* Recorders (one value each, read from the committed state). */
typedef enum {
  RTHS_FE_REC_NODE_DISP = 1,   /* index = node, comp 0..2: m or rad (relative) */
  RTHS_FE_REC_NODE_VEL = 2,    /* m/s or rad/s */
  RTHS_FE_REC_NODE_ACCEL = 3,  /* m/s^2 or rad/s^2 (relative) */
  RTHS_FE_REC_ELEM_FORCE = 4,  /* index = element, comp 0..5: global resisting force (N, N m) */
  RTHS_FE_REC_ELEM_DEF = 5,    /* element basic deformation comp 0..2 (zeroLength: per direction) */
  RTHS_FE_REC_ELEM_BASIC = 6,  /* element basic force comp 0..2 */
  RTHS_FE_REC_SECTION_FORCE = 7, /* disp/force beam, ip, comp 0 N, 1 M */
  RTHS_FE_REC_SECTION_DEF = 8,   /* disp/force beam, ip, comp 0 eps0, 1 kappa */
  RTHS_FE_REC_REACTION = 9       /* index = node, comp: sum of the element resisting forces
                                    at the node (OpenSees static reaction), N or N m */
} rths_fe_rec_kind;

typedef struct {
  uint32_t kind;  /* rths_fe_rec_kind */
  uint32_t index; /* node or element */
  uint32_t comp;
  uint32_t ip;    /* section recorders: integration point */
} rths_fe_recorder;

/* Experimental element: an actuator imposes d = sum_k w_k u(node_k, comp_k) and its
 * measured force f enters the equation of motion as force_scale * f * w. */
typedef struct {
  uint32_t n_terms; /* 1..RTHS_FE_MAX_ACT_TERMS */
  uint32_t node[RTHS_FE_MAX_ACT_TERMS];
  uint32_t comp[RTHS_FE_MAX_ACT_TERMS];
  double w[RTHS_FE_MAX_ACT_TERMS]; /* dimensionless, finite, not all 0 */
  double k_est;       /* estimated specimen stiffness, N/m, >= 0 (in K_ip) */
  double c_est;       /* estimated specimen damping, N s/m, >= 0 (in C_ip) */
  double force_scale; /* finite, != 0 (default 1) */
} rths_fe_act;

typedef struct {
  uint32_t n_nodes;
  double xy[2 * RTHS_FE_MAX_NODES];   /* m: x, y per node */
  uint8_t fix[RTHS_FE_MAX_NODES];     /* bit comp set: DOF fixed */
  double mass[3 * RTHS_FE_MAX_NODES]; /* kg, kg, kg m^2 per node, >= 0 */
  uint32_t n_mpc;
  rths_fe_mpc mpc[RTHS_FE_MAX_MPC];
  uint32_t n_mats;
  rths_mat_desc mats[RTHS_FE_MAX_MATS];
  uint32_t n_secs, n_parts;
  rths_fe_sec_desc secs[RTHS_FE_MAX_SECS];
  rths_fe_sec_part parts[RTHS_FE_MAX_SEC_PARTS];
  uint32_t n_elems;
  rths_fe_elem_rec elems[RTHS_FE_MAX_ELEMS];
  double alpha_m;     /* Rayleigh alphaM, 1/s, >= 0 */
  double beta_k_init; /* Rayleigh betaKinit (initial stiffness), s, >= 0 */
  uint32_t n_series, n_samples;
  rths_fe_series series[RTHS_FE_MAX_SERIES];
  double samples[RTHS_FE_MAX_SAMPLES];
  uint32_t n_excite;
  rths_fe_excite excite[RTHS_FE_MAX_EXCITE];
  uint32_t n_patterns, n_loads;
  rths_fe_pattern patterns[RTHS_FE_MAX_PATTERNS];
  rths_fe_nodal_load loads[RTHS_FE_MAX_NODAL_LOADS];
  uint32_t n_rec;
  rths_fe_recorder rec[RTHS_FE_MAX_RECORDERS];
  uint32_t n_act;
  rths_fe_act act[RTHS_MAX_ACT];
  uint32_t order; /* rths_la_order for the equation numbering (AUTO) */
} rths_fe_desc;

/* The first refused field: constant name (TOML key path, docs/fe.md) and index. */
typedef struct {
  rths_status code;
  const char *field; /* e.g. "fe.element.node_j", "fe.section.parts" */
  int32_t index;     /* record index (-1: not applicable) */
  const char *why;   /* element / material / section message, or NULL */
} rths_fe_error;

/* A CSR matrix stored inside the model. */
typedef struct {
  uint32_t nnz, off; /* entries, offset in the model's index/value pools */
  uint32_t ptr[RTHS_SP_MAX_N + 1];
} rths_fe_csr;

typedef struct {
  uint32_t kind, index, comp, ip;
  int32_t eq;                 /* node recorders: equation or -1 (fixed) */
  uint32_t first_term, n_terms; /* reactions: terms[] */
} rths_fe_rec_prep;

typedef struct {
  uint32_t n_terms;
  uint32_t eq[RTHS_FE_MAX_ACT_TERMS];
  double w[RTHS_FE_MAX_ACT_TERMS];
  double scale;
} rths_fe_act_prep;

/* A looped zeroLength element with one Steel01 direction, compact for the per-step loop
 * (fe_model.c): its deformation row, equations and material. */
typedef struct {
  double r[6];       /* row tz[0] of the deformation-displacement map */
  int32_t eq[6];     /* equations of the element DOFs, -1 fixed */
  uint32_t mat;      /* material (index in mats[]) */
  uint32_t fast;     /* 1: this looped element takes the compact path */
} rths_fe_hinge;

typedef struct {
  uint32_t prepared;
  uint32_t n_nodes, n_eq, n_elems, n_nl, n_rayleigh_nl;
  uint32_t has_rate;          /* a nonlinear element has rate-dependent materials */
  uint32_t has_lin_n;         /* linear elements without Rayleigh exist (K_lin_n used) */
  double alpha_m, beta_k;
  int32_t eq[3 * RTHS_FE_MAX_NODES]; /* node DOF -> equation, -1 fixed */
  uint8_t comp[RTHS_SP_MAX_N];       /* component of each equation */
  double m[RTHS_SP_MAX_N];           /* lumped masses, kg / kg m^2 */
  /* per-step matrices (full symmetric CSR in the model's pools) */
  rths_fe_csr K_lin_r, K_lin_n, K_nl_r; /* linear elements with / without Rayleigh,
                                           initial stiffness of the nonlinear ones with */
  uint32_t pool_used;
  uint32_t ind[2 * RTHS_SP_MAX_NNZ];
  double val[2 * RTHS_SP_MAX_NNZ];
  /* elements (prepared element i of the description) */
  rths_fe_elem el[RTHS_FE_MAX_ELEMS];
  int32_t el_eq[RTHS_FE_MAX_ELEMS][6];
  uint8_t el_linear[RTHS_FE_MAX_ELEMS];
  uint32_t nl[RTHS_FE_MAX_ELEMS];     /* indices of the nonlinear elements */
  uint32_t nl_pos[RTHS_FE_MAX_ELEMS]; /* element -> position in nl (UINT32_MAX: linear) */
  uint32_t n_fast;                    /* looped elements on the compact hinge path */
  rths_fe_hinge hinge[RTHS_FE_MAX_ELEMS]; /* by nl position (fast = 0: general path) */
  uint32_t cur;                       /* bank of the committed states (0 / 1) */
  rths_fe_elem_state st[2][RTHS_FE_MAX_ELEMS]; /* by nl position */
  double fe[2][RTHS_FE_MAX_ELEMS][6];          /* element force of the state, by nl position */
  rths_mat_state slots[2][RTHS_FE_MAX_SLOTS];
  uint32_t n_slots;
  /* sections, fibers and the material table the elements point to */
  rths_mat_desc mats[RTHS_FE_MAX_MATS];
  uint32_t n_mats, n_secs, n_fib;
  rths_sec secs[RTHS_FE_MAX_SECS];
  rths_sec_fiber fib[RTHS_FE_MAX_FIBERS];
  /* loads */
  uint32_t n_series, n_samples, n_excite, n_patterns, n_pl;
  rths_fe_series series[RTHS_FE_MAX_SERIES];
  double samples[RTHS_FE_MAX_SAMPLES];
  rths_fe_excite excite[RTHS_FE_MAX_EXCITE];
  double miota[RTHS_FE_MAX_EXCITE][RTHS_SP_MAX_N]; /* M iota_x, kg */
  rths_fe_pattern patterns[RTHS_FE_MAX_PATTERNS];  /* first_load / n_loads into pl_* */
  uint32_t pl_eq[3 * RTHS_FE_MAX_NODAL_LOADS];
  double pl_f[3 * RTHS_FE_MAX_NODAL_LOADS];
  /* recorders and actuators */
  uint32_t n_rec, n_terms;
  rths_fe_rec_prep rec[RTHS_FE_MAX_RECORDERS];
  uint32_t term_el[RTHS_FE_MAX_REACTION_TERMS], term_k[RTHS_FE_MAX_REACTION_TERMS];
  uint32_t n_act;
  rths_fe_act_prep act[RTHS_MAX_ACT];
  double work[RTHS_SP_MAX_N]; /* per-step scratch */
} rths_fe_model;

/* Zeroes d; sets force_scale = 1 for every actuator and order = AUTO. */
void rths_fe_desc_init(rths_fe_desc *d);

/* Validates d and prepares m.  err (may be NULL) receives the first refused field.
 * Codes: RTHS_E_NULL; RTHS_E_CAPACITY (a count over limits.h, the material-state pool,
 * the sparse capacities); RTHS_E_NONFINITE; RTHS_E_FE_NODE (no node, node index out of
 * range, fix bits > 7); RTHS_E_FE_MASS; RTHS_E_FE_CONSTRAINT; RTHS_E_FE_SECTION and the
 * section codes (RTHS_E_SEC_FIBERS: a section with no fibers); the element codes of
 * rths_fe_elem_prepare (RTHS_E_FE_ELEM_GEOM: e.g. a zeroLength of non-zero length, a
 * beam of zero length); the material codes; RTHS_E_FE_DAMPING; RTHS_E_FE_LOAD;
 * RTHS_E_FE_RECORDER; RTHS_E_FE_ACTUATOR; RTHS_E_SIZE (no free equation). */
RTHS_MUST_CHECK rths_status rths_fe_prepare(rths_fe_model *m, const rths_fe_desc *d,
                                           rths_fe_error *err);

/* Matrices for the integrator (built at prepare, kept in static scratch of fe_model.c
 * until the next prepare; configuration time only): full symmetric CSR views in the
 * model's equation numbering.
 *  K_ip: K_lin + initial stiffness of every nonlinear element + sum k_est w w^T, N/m
 *  C_ip: C + element initial damping + sum c_est w w^T, N s/m
 *  C:    Rayleigh C = alphaM M + betaK K0_rayleigh, N s/m (pattern of K0)
 *  P_pattern: union pattern of M, C_ip and K_ip (for the ordering) */
rths_la_csr rths_fe_K_ip(const rths_fe_model *m);
rths_la_csr rths_fe_C_ip(const rths_fe_model *m);
rths_la_csr rths_fe_C(const rths_fe_model *m);

/* Per-step matrices. */
rths_la_csr rths_fe_K_lin(const rths_fe_model *m, int rayleigh);

/* Internal force at (u, v) (equation vectors, m and m/s), time step dt (s, rate
 * elements): Q = R(u, v) (+ C v when rayleigh = 1).  Trial states from the committed
 * ones (any number of calls per step).  Codes: RTHS_E_NULL, RTHS_E_EXEC_NO_CONFIG,
 * RTHS_E_NONFINITE (dt), an element code (the elements check their inputs and results;
 * the sparse products are not checked here: rths_int_sp_correct refuses a non-finite Q). */
RTHS_MUST_CHECK rths_status rths_fe_internal_force(rths_fe_model *m, const double *u,
                                                  const double *v, double dt, int rayleigh,
                                                  double *Q);

/* v^T C v (W) with the Rayleigh C = alphaM M + betaK K0 of the Rayleigh elements (the
 * matrix rths_fe_C builds, here from the per-step parts): the power the model's viscous
 * damping dissipates at velocity v (m/s, n_eq entries).  One read of the per-step
 * Rayleigh stiffness parts, nothing written; element dashpots are not counted (the
 * stability indicator's E_diss, conservative).  0 for NULL or an unprepared model. */
double rths_fe_damping_power(const rths_fe_model *m, const double *v);

/* Accept the last internal_force: committed = trial (bank swap, O(1)). */
void rths_fe_commit(rths_fe_model *m);

/* Virgin element states. */
void rths_fe_reset(rths_fe_model *m);

/* F(t) (N, n_eq entries). */
void rths_fe_load(const rths_fe_model *m, double t, double *F);
double rths_fe_series_value(const rths_fe_model *m, uint32_t s, double t);

/* Actuator targets d[k] = w_k . u (m), k < n_act. */
void rths_fe_act_disp(const rths_fe_model *m, const double *u, double *d);
/* Q += scale_k f[k] w_k (N). */
void rths_fe_act_force(const rths_fe_model *m, const double *f, double *Q);

/* Recorder values out[0 .. n_rec) from the committed state and the integrator's u, v, a
 * (equation vectors; a may be NULL: accelerations 0). */
void rths_fe_record(const rths_fe_model *m, const double *u, const double *v,
                    const double *a, double *out);

/* Node DOF value from an equation vector (0 when fixed). */
double rths_fe_node_value(const rths_fe_model *m, const double *x, uint32_t node,
                          uint32_t comp);

#ifdef __cplusplus
}
#endif
#endif /* RTHS_FE_MODEL_H */
