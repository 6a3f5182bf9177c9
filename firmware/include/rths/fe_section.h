/*
 * rths/fe_section.h -- 2D fiber sections (OpenSees `section Fiber` + `patch rect`,
 * `patch quad`, `layer straight`, FiberSection2d semantics; docs/fe.md "Fiber sections").
 *
 * A section is a list of fibers (y, A, material index).  Section deformations are the
 * axial strain eps0 at the reference axis and the curvature kappa (1/m); a fiber at y
 * has the strain  eps = eps0 - (y - y_bar) kappa  (OpenSees FiberSection2d: positive
 * curvature compresses +y fibers).  Resultants:
 *   N = sum sigma_i A_i (N),  M = -sum sigma_i A_i (y_i - y_bar) (N m),
 *   ks = [ sum Et A, -sum Et A y ; -sum Et A y, sum Et A y^2 ]  (y measured from y_bar)
 * y_bar is the area centroid sum(A y)/sum(A) (OpenSees' default; `-noCentroid`, i.e.
 * y_bar = 0, is the flag RTHS_SEC_NO_CENTROID).
 *
 * Fibers are generated at configuration time exactly as OpenSees discretizes
 * (same coordinates and areas, summed in the same order), into a caller-owned array.
 * The section keeps a pointer to the fiber array and to the material table: both must
 * outlive it.  The state of a section is one rths_mat_state per fiber, in a caller-owned
 * array (a slice of the model's pool).  No heap, no I/O.
 */
#ifndef RTHS_FE_SECTION_H
#define RTHS_FE_SECTION_H

#include <stdint.h>
#include "rths/fe_mat.h"
#include "rths/limits.h"
#include "rths/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  double y;     /* local coordinate of the fiber (OpenSees fiber yLoc), m */
  double area;  /* fiber area, m^2; > 0 */
  uint32_t mat; /* index into the material table given to rths_sec_prepare */
  uint32_t reserved;
} rths_sec_fiber;

/* Section flags. */
#define RTHS_SEC_NO_CENTROID 1u /* y_bar = 0 (OpenSees section Fiber ... -noCentroid) */

/* A prepared section (built by rths_sec_prepare; read-only afterwards). */
typedef struct {
  const rths_sec_fiber *fib;   /* n_fib fibers (caller-owned) */
  const rths_mat_desc *mats;   /* material table (caller-owned) */
  uint32_t n_fib;              /* 1 .. RTHS_SEC_MAX_FIBERS */
  uint32_t n_mats;
  uint32_t flags;
  uint32_t reserved;
  double y_bar;                /* reference axis (centroid), m */
  double area;                 /* sum of the fiber areas, m^2 */
} rths_sec;

/* ---- fiber generation (configuration time) ---------------------------------------------
 * Each appends the fibers of one patch/layer to fib[*n ...], at most cap in total, and
 * advances *n.  Coordinates are OpenSees' (y, z); a 2D section uses y only (z is needed
 * only for the cell shape: area and centroid).  On failure nothing is appended and
 * *why names the argument.  Codes: RTHS_E_NULL, RTHS_E_NONFINITE, RTHS_E_SEC_PARAM
 * (subdivisions < 1, area <= 0, i.e. vertices not counter-clockwise in (y, z)),
 * RTHS_E_CAPACITY (cap exceeded). */

/* patch rect matTag numSubdivY numSubdivZ yI zI yJ zJ: the quadrilateral I=(yI,zI),
 * (yJ,zI), J=(yJ,zJ), (yI,zJ) subdivided nfy x nfz (OpenSees RectPatch). */
RTHS_MUST_CHECK rths_status rths_sec_patch_rect(uint32_t mat, uint32_t nfy, uint32_t nfz,
                                               double yI, double zI, double yJ, double zJ,
                                               rths_sec_fiber *fib, uint32_t cap,
                                               uint32_t *n, const char **why);

/* patch quad matTag numSubdivIJ numSubdivJK yI zI yJ zJ yK zK yL zL: bilinear map of the
 * natural grid, cells' polygon area and centroid (OpenSees QuadPatch/QuadCell). */
RTHS_MUST_CHECK rths_status rths_sec_patch_quad(uint32_t mat, uint32_t n_ij, uint32_t n_jk,
                                               const double vert[8], rths_sec_fiber *fib,
                                               uint32_t cap, uint32_t *n, const char **why);

/* layer straight matTag numFiber areaFiber yStart zStart yEnd zEnd: numFiber bars equally
 * spaced from start to end (one bar: at the midpoint) (OpenSees StraightReinfLayer). */
RTHS_MUST_CHECK rths_status rths_sec_layer_straight(uint32_t mat, uint32_t n_bars,
                                                   double area, double yS, double zS,
                                                   double yE, double zE,
                                                   rths_sec_fiber *fib, uint32_t cap,
                                                   uint32_t *n, const char **why);

/* ---- section -------------------------------------------------------------------------- */

/* Checks the fibers (count 1..RTHS_SEC_MAX_FIBERS, finite y, area > 0, material index
 * < n_mats, every referenced material valid) and computes y_bar.  Codes: RTHS_E_NULL,
 * RTHS_E_SEC_FIBERS (no fibers, or more than RTHS_SEC_MAX_FIBERS), RTHS_E_NONFINITE,
 * RTHS_E_SEC_PARAM, RTHS_E_SEC_MAT (index out of range), or the material's own code
 * (*why then names the material parameter). */
RTHS_MUST_CHECK rths_status rths_sec_prepare(const rths_sec_fiber *fib, uint32_t n_fib,
                                            const rths_mat_desc *mats, uint32_t n_mats,
                                            uint32_t flags, rths_sec *sec, const char **why);

/* Virgin state of the n_fib fiber states. */
void rths_sec_init(const rths_sec *sec, rths_mat_state *st);

/* Section response at (eps0, kappa) from the committed fiber states: writes the trial
 * fiber states, s = (N, M) and ks (2x2, row-major: [k_aa, k_ab, k_ba, k_bb]) if not NULL.
 * rate_eps0 / rate_kappa are reserved: as OpenSees' FiberSection2d, the fibers get strain
 * rate 0 (a rate-dependent fiber material acts as at rest); dt reaches Maxwell fibers.
 * Codes: RTHS_E_NULL, RTHS_E_NONFINITE, a material code (the first fiber that failed;
 * its trial state is then the committed one). */
RTHS_MUST_CHECK rths_status rths_sec_trial(const rths_sec *sec, const rths_mat_state *committed,
                                          rths_mat_state *trial, double eps0, double kappa,
                                          double rate_eps0, double rate_kappa, double dt,
                                          double s[2], double ks[4]);

/* Initial tangent (OpenSees getInitialTangent: the materials' initial tangents). */
void rths_sec_initial_tangent(const rths_sec *sec, double ks[4]);

/* committed = trial for the n_fib fiber states. */
void rths_sec_commit(const rths_sec *sec, rths_mat_state *committed,
                     const rths_mat_state *trial);

#ifdef __cplusplus
}
#endif
#endif /* RTHS_FE_SECTION_H */
