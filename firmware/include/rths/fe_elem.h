/*
 * rths/fe_elem.h -- 2D frame elements of the finite-element substructure, with OpenSees
 * names and semantics (docs/fe.md "Elements").
 *
 * Every element joins two nodes I and J with 3 DOFs each, in global axes:
 *   ue = (ux_I, uy_I, rz_I, ux_J, uy_J, rz_J)  (m, m, rad),
 * and returns its resisting force fe (N, N, N m; the force the element exerts ON the
 * nodes is -fe: fe is what OpenSees' getResistingForce returns) and, if asked, its
 * tangent ke = d fe / d ue (6x6, row-major).  Displacements are total (from the
 * configuration given to prepare), as in OpenSees.
 *
 * Lifecycle (no heap, no I/O):
 *   configuration time:
 *     rths_fe_elem_prepare(desc, xy, mats, n_mats, secs, n_secs, &elem, &why)
 *     n = rths_fe_elem_n_slots(&elem)  -> size of the element's slice of the model's
 *         material-state pool (rths_mat_state slots: one per material / fiber, plus one
 *         per integration point for forceBeamColumn)
 *     rths_fe_elem_bind(&elem, &committed, pool_c, n); rths_fe_elem_bind(&elem, &trial,
 *         pool_t, n)   (two slices, committed and trial)
 *     rths_fe_elem_init(&elem, &committed)
 *   per step, any number of times (pure function of the committed state, bit for bit):
 *     rths_fe_elem_trial(&elem, &committed, &trial, ue, ve, dt, fe, ke or NULL)
 *   once the step is accepted:
 *     rths_fe_elem_commit(&elem, &committed, &trial)   (copies the header and the slots;
 *     a trial writes every slot, so swapping the two states' roles is equivalent)
 *   K_init / Rayleigh: rths_fe_elem_initial_stiffness, rths_fe_elem_initial_damping.
 *
 * The prepared element keeps pointers to the material table and the section table given
 * to prepare: both must outlive it and must not change.  Units SI.
 */
#ifndef RTHS_FE_ELEM_H
#define RTHS_FE_ELEM_H

#include <stdint.h>
#include "rths/fe_mat.h"
#include "rths/fe_section.h"
#include "rths/limits.h"
#include "rths/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Element types; numeric values are stable (they travel in configurations). */
typedef enum {
  RTHS_FE_ELASTIC_BEAM = 1,  /* element elasticBeamColumn tag i j A E Iz transfTag       */
  RTHS_FE_ZERO_LENGTH = 2,   /* element zeroLength tag i j -mat m.. -dir d.. <-orient> <-doRayleigh> */
  RTHS_FE_DISP_BEAM = 3,     /* element dispBeamColumn tag i j transfTag integrationTag  */
  RTHS_FE_FORCE_BEAM = 4,    /* element forceBeamColumn tag i j transfTag integrationTag <-iter> */
  RTHS_FE_TRUSS = 5,         /* element truss / corotTruss tag i j A matTag <-doRayleigh> */
  RTHS_FE_TWO_NODE_LINK = 6  /* element twoNodeLink tag i j -mat m.. -dir d.. <-orient> <-shearDist> <-doRayleigh> */
} rths_fe_elem_type;

/* Geometric transformations (geomTransf Linear / PDelta / Corotational; no -jntOffset). */
typedef enum {
  RTHS_FE_TRANSF_LINEAR = 1,
  RTHS_FE_TRANSF_PDELTA = 2,
  RTHS_FE_TRANSF_COROT = 3
} rths_fe_transf;

/* Beam integrations (beamIntegration Legendre / Lobatto secTag N). */
typedef enum {
  RTHS_FE_INTEG_LEGENDRE = 1, /* Gauss-Legendre, n_ip 1..RTHS_FE_MAX_IP            */
  RTHS_FE_INTEG_LOBATTO = 2   /* Gauss-Lobatto (end points), n_ip 2..RTHS_FE_MAX_IP */
} rths_fe_integ;

/* Flags (rths_fe_elem_desc.flags). */
#define RTHS_FE_DO_RAYLEIGH 1u /* zeroLength / truss / twoNodeLink: -doRayleigh 1 (beams always) */
#define RTHS_FE_ORIENT 2u      /* zeroLength / twoNodeLink: use desc.orient (else default)      */
#define RTHS_FE_COROT_TRUSS 4u /* truss: corotTruss (large-displacement) instead of truss      */

/* Element description (configuration record).  Fields not used by a type are ignored.
 *
 * | type | fields (OpenSees argument) |
 * |---|---|
 * | ELASTIC_BEAM | A (m^2, > 0), E (Pa, > 0), I (= Iz, m^4, > 0), transf |
 * | ZERO_LENGTH  | n_dir 1..3, dir[k] in {1,2,3} distinct (-dir: 1 = local x, 2 = local y, 3 = rz), mat[k] (-mat, index into the material table), flags DO_RAYLEIGH, ORIENT with orient = (x1, x2, yp1, yp2) (-orient x1 x2 0 yp1 yp2 0) |
 * | DISP_BEAM    | transf, integ, n_ip, sec (index into the section table) |
 * | FORCE_BEAM   | as DISP_BEAM, + max_iter (-iter maxIters: 1..RTHS_FE_FB_MAX_ITER), tol (-iter tol: |dv . dSe| in N m, >= 0). tol = 0: exactly max_iter Newton iterations per trial, accepted (fixed cost, the real-time mode); tol > 0: OpenSees' three strategies, bounded by 12 max_iter (rths_fe_elem_trial) |
 * | TRUSS        | A (m^2, > 0), mat[0], flags DO_RAYLEIGH, COROT_TRUSS |
 * | TWO_NODE_LINK| as ZERO_LENGTH, + shear_dist (-shearDist sDratio, [0, 1], OpenSees default 0.5) |
 */
typedef struct {
  uint32_t type;       /* rths_fe_elem_type */
  uint32_t transf;     /* rths_fe_transf (beams) */
  uint32_t integ;      /* rths_fe_integ (disp/force beams) */
  uint32_t n_ip;       /* integration points (disp/force beams) */
  uint32_t sec;        /* section index (disp/force beams; the same section at every point) */
  uint32_t n_dir;      /* directions (zeroLength, twoNodeLink) */
  uint32_t dir[3];     /* OpenSees -dir values 1..3 */
  uint32_t mat[3];     /* material index per direction; truss: mat[0] */
  uint32_t flags;      /* RTHS_FE_* flags */
  uint32_t max_iter;   /* forceBeamColumn: element iterations per trial */
  double A;            /* m^2 */
  double E;            /* Pa */
  double I;            /* m^4 */
  double orient[4];    /* x1, x2, yp1, yp2 (with RTHS_FE_ORIENT) */
  double shear_dist;   /* twoNodeLink sDratio */
  double tol;          /* forceBeamColumn tolerance on |dv . dSe|, N m (0: fixed max_iter) */
} rths_fe_elem_desc;

/* A prepared element (read-only after prepare). */
typedef struct {
  rths_fe_elem_desc d;
  const rths_mat_desc *mats;   /* material table (caller-owned) */
  const rths_sec *sec;         /* section (disp/force beams), caller-owned */
  double L;                    /* initial length, m (0 for zeroLength) */
  double c, s;                 /* direction cosines of the local x axis */
  double kb[9];                /* elastic beam: basic stiffness (row-major 3x3) */
  double tz[3][6];             /* zeroLength / twoNodeLink / truss: rows of the basic
                                  deformation-displacement map per direction */
  double xi[RTHS_FE_MAX_IP];   /* integration points on [0, 1] */
  double wt[RTHS_FE_MAX_IP];   /* weights, sum 1 (times L in the integrals) */
  uint32_t n_slots;            /* material-state slots this element needs */
  uint32_t reserved;
} rths_fe_elem;

/* State of one element: a fixed header plus a slice of the caller's pool.
 * Do not struct-copy (the slice pointer would be shared): use rths_fe_elem_commit. */
typedef struct {
  double ue[6];          /* global displacements of the last trial / commit */
  double v[3];           /* basic deformations (beams; truss/link: per-direction deformations) */
  double q[3];           /* basic forces */
  double kv[9];          /* forceBeamColumn: basic stiffness of the last trial / commit */
  uint32_t iters;        /* forceBeamColumn: iterations used by the last trial */
  uint32_t n_slots;      /* size of the bound slice */
  double resid;          /* forceBeamColumn: |dW| (N m) left after the last trial */
  rths_mat_state *slot;  /* bound slice of the pool (n_slots) */
} rths_fe_elem_state;

/* Prepares an element between nodes at xy = (xI, yI, xJ, yJ) (m).  Checks the description
 * (type, transformation, integration, counts, indices, parameter bounds) and geometry
 * (beams, truss, twoNodeLink with no -orient: length > 0; zeroLength: |J - I| <= 1e-6
 * max(|I|, |J|, 1 m), as OpenSees' LENTOL), computes the constant matrices.  On failure
 * *why names the field (OpenSees argument name).  Codes: RTHS_E_NULL, RTHS_E_NONFINITE,
 * RTHS_E_FE_ELEM_TYPE, RTHS_E_FE_ELEM_TRANSF, RTHS_E_FE_ELEM_PARAM, RTHS_E_FE_ELEM_GEOM,
 * RTHS_E_FE_ELEM_MAT (material/section index out of range or invalid), RTHS_E_CAPACITY. */
RTHS_MUST_CHECK rths_status rths_fe_elem_prepare(const rths_fe_elem_desc *desc,
                                                const double xy[4],
                                                const rths_mat_desc *mats, uint32_t n_mats,
                                                const rths_sec *secs, uint32_t n_secs,
                                                rths_fe_elem *elem, const char **why);

/* Material-state slots the element needs (its slice of the pool):
 * elasticBeamColumn 0; zeroLength / twoNodeLink n_dir; truss 1;
 * dispBeamColumn n_ip * n_fib; forceBeamColumn n_ip * (n_fib + 1). */
uint32_t rths_fe_elem_n_slots(const rths_fe_elem *elem);

/* Binds a state to a pool slice of n slots (n >= rths_fe_elem_n_slots).  Codes:
 * RTHS_E_NULL, RTHS_E_CAPACITY (n too small). */
RTHS_MUST_CHECK rths_status rths_fe_elem_bind(const rths_fe_elem *elem, rths_fe_elem_state *st,
                                             rths_mat_state *slots, uint32_t n);

/* Virgin state (zero displacements; materials at rest).  The state must be bound. */
void rths_fe_elem_init(const rths_fe_elem *elem, rths_fe_elem_state *st);

/* Trial at global displacements ue[6] and velocities ve[6] (for rate-dependent
 * materials), time step dt (s, >= 0, for Maxwell materials).  Writes *trial (bound to a
 * different slice than committed), fe[6] and, if ke is not NULL, ke[36].
 * forceBeamColumn: with tol = 0 exactly max_iter Newton iterations; with tol > 0
 * OpenSees' strategies (Newton max_iter, initial section flexibility 10 max_iter, initial
 * then Newton max_iter; each from the committed state) until |dW| < tol.  Where OpenSees
 * would subdivide the step or fail, the last result is ACCEPTED (trial->resid is the
 * |dW| left, trial->iters the iterations run).  Codes: RTHS_E_NULL (also: committed and
 * trial bound to the same slice), RTHS_E_NONFINITE,
 * RTHS_E_FE_ELEM_GEOM (corotational chord of zero length), RTHS_E_FE_ELEM_SOLVE
 * (singular section or element flexibility), a material code.  On failure *trial is
 * a copy of the committed state and fe / ke are zero: a failed trial is a fault of the
 * step (the caller stops), not something to continue from. */
RTHS_MUST_CHECK rths_status rths_fe_elem_trial(const rths_fe_elem *elem,
                                              const rths_fe_elem_state *committed,
                                              rths_fe_elem_state *trial, const double ue[6],
                                              const double ve[6], double dt, double fe[6],
                                              double ke[36]);

/* committed = trial (header and slots). */
void rths_fe_elem_commit(const rths_fe_elem *elem, rths_fe_elem_state *committed,
                         const rths_fe_elem_state *trial);

/* Initial global stiffness (OpenSees getInitialStiff: materials' initial tangents, no
 * geometric stiffness) into ke[36]. */
void rths_fe_elem_initial_stiffness(const rths_fe_elem *elem, double ke[36]);

/* Initial global damping of the element's own rate-dependent materials (zeroLength,
 * twoNodeLink, truss with Elastic eta or Viscous alpha = 1: OpenSees getDamp's material
 * part, without Rayleigh) into ce[36]; zero for beams. */
void rths_fe_elem_initial_damping(const rths_fe_elem *elem, double ce[36]);

/* 1 if OpenSees applies the stiffness-proportional Rayleigh terms to this element:
 * beams always; zeroLength, truss and twoNodeLink only with -doRayleigh 1
 * (RTHS_FE_DO_RAYLEIGH).  The mass-proportional term belongs to the nodes. */
int rths_fe_elem_rayleigh(const rths_fe_elem *elem);

/* Section deformations (eps0, kappa) and forces (N, M) at integration point ip of a
 * disp/force beam in state st (for recorders).  Codes: RTHS_E_NULL, RTHS_E_RANGE. */
RTHS_MUST_CHECK rths_status rths_fe_elem_section(const rths_fe_elem *elem,
                                                const rths_fe_elem_state *st, uint32_t ip,
                                                double def[2], double force[2]);

/* Integration points (xi on [0, 1]) and weights (sum 1) of OpenSees' Legendre / Lobatto
 * beamIntegration with n points.  Codes: RTHS_E_NULL, RTHS_E_FE_ELEM_PARAM. */
RTHS_MUST_CHECK rths_status rths_fe_integration_points(uint32_t integ, uint32_t n, double *xi,
                                                      double *wt);

#ifdef __cplusplus
}
#endif
#endif /* RTHS_FE_ELEM_H */
