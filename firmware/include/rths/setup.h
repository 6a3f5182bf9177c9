/*
 * rths/setup.h -- experimental setup kinematics (rths_ctl_setup_*): the layer between
 * the numerical DOFs of a node and the strokes of the actuators that drive it, with
 * exact large-displacement geometry (OpenFresco's experimental setups as the anchor:
 * ESOneActuator, ESTwoActuators2d, ESThreeActuators2d; docs/control.md "Setups").
 *
 * Geometry (planar, SI: m, rad, N, N m).  A rigid coupler (loading beam) is attached to
 * the node; the node's pose is q = (ux, uy, rz) from its reference position (the origin
 * of the setup's frame).  Actuator i runs from its fixed end (clevis) B_i to the point
 * a_i of the coupler (coordinates in the coupler frame, i.e. relative to the node at
 * rz = 0).  With R(rz) the rotation,
 *     P_i(q) = (ux, uy) + R(rz) a_i,   l_i(q) = |P_i(q) - B_i|,   l0_i = |a_i - B_i| > 0
 *     stroke  s_i(q) = l_i(q) - l0_i                            (extension positive)
 * The setup controls n = 1..3 of the node's DOFs (`dof`, distinct, e.g. {UX, RZ} for two
 * actuators driving translation + rotation through a stiff coupler, the multi-axial
 * RTHS layout; {UX, UY, RZ} for the three-actuator L layout); the other DOFs are held
 * at 0 (the specimen restrains them).  As many actuators as controlled DOFs.
 *
 *   inverse  (DOF displacements -> strokes): s = s(q), closed form, exact.
 *   forward  (measured strokes -> DOF displacements): Newton on s(q) = s_m with the
 *            Jacobian J = ds/dq, EXACTLY n_newton iterations per call (constant time),
 *            warm-started from the previous solution (the first call after configure /
 *            reset starts from the small-angle estimate J0^-1 s_m).
 *   forces   (measured actuator forces f, positive when the actuator pushes along its
 *            extension, -> forces on the model's DOFs): Q = J(q)^T f at the measured pose
 *            (virtual work: Q . dq = f . ds), exact for any rotation.
 * With small_angle = 1 every map is the linearization at q = 0 (J0 = J(0)): the
 * small-angle transformation OpenFresco uses with nlGeom = 0 (its nlGeom = 1 force
 * transformation is "not implemented yet" there: it falls back to the linear one).
 * With the OpenFresco ESTwoActuators2d layout (actuator 0 horizontal at the node, actuator
 * 1 horizontal at height L on the coupler, lengths La0, La1) the inverse map equals its
 * nlGeom = 1 closed form (tested).
 */
#ifndef RTHS_SETUP_H
#define RTHS_SETUP_H

#include <stdint.h>
#include "rths/limits.h"
#include "rths/status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define RTHS_SETUP_N RTHS_SETUP_MAX_DOF

typedef enum {
  RTHS_CTL_SETUP_UX = 0, /* translation x, m (N) */
  RTHS_CTL_SETUP_UY = 1, /* translation y, m (N) */
  RTHS_CTL_SETUP_RZ = 2  /* rotation about z, rad (N m) */
} rths_ctl_setup_dof;

typedef struct {
  double base[2];   /* fixed end B_i in the setup frame, m, finite */
  double attach[2]; /* coupler point a_i relative to the node (rz = 0), m, finite; != base */
} rths_ctl_setup_act;

typedef struct {
  uint32_t n;                          /* controlled DOFs = actuators, 1..RTHS_SETUP_MAX_DOF */
  rths_ctl_setup_dof dof[RTHS_SETUP_N];/* distinct DOFs, controlled DOF j = node DOF dof[j] */
  rths_ctl_setup_act act[RTHS_SETUP_N];
  uint32_t n_newton;                   /* forward iterations per call, 1..RTHS_SETUP_MAX_NEWTON */
  int small_angle;                     /* 0: exact geometry, 1: linearized at q = 0 */
} rths_ctl_setup_config;

typedef struct {
  rths_ctl_setup_config cfg;
  double l0[RTHS_SETUP_N];               /* reference lengths, m */
  double J0[RTHS_SETUP_N * RTHS_SETUP_N];/* ds/dq at q = 0, column-major n x n */
  double q[RTHS_SETUP_N];                /* last forward solution (warm start) */
  int started;                           /* q holds a previous solution */
  double residual;                       /* last forward: max_i |s_i(q) - s_m,i|, m */
  uint32_t n_singular;                   /* forward/force calls that met a singular J */
} rths_ctl_setup;

/* Validate and configure; resets.  Codes: RTHS_E_NULL, RTHS_E_SIZE (n), RTHS_E_CAPACITY,
 * RTHS_E_NONFINITE, RTHS_E_CTL_PARAM (dof, n_newton, small_angle), RTHS_E_CTL_SETUP_GEOM
 * (an actuator of zero length, or J0 singular: the actuators cannot control the chosen
 * DOFs).  *why names the field.  A rejected configuration changes nothing. */
RTHS_MUST_CHECK rths_status rths_ctl_setup_configure(rths_ctl_setup *s, const rths_ctl_setup_config *cfg,
                                                    const char **why);
void rths_ctl_setup_reset(rths_ctl_setup *s);

/* Inverse: q[n] (controlled DOFs, m / rad) -> strokes[n] (m).  Optionally J (n x n,
 * column-major, may be NULL) at q.  Pure (no state change). */
void rths_ctl_setup_inverse(const rths_ctl_setup *s, const double *q, double *strokes, double *J);

/* Forward: measured strokes[n] (m) -> q[n].  Exactly n_newton Newton steps.  Returns the
 * final residual max_i |s_i(q) - strokes_i| (m); a singular Jacobian on the way stops
 * the update (q = last good iterate), counts n_singular and returns HUGE_VAL.  A
 * non-finite stroke returns NaN and leaves the state unchanged. */
double rths_ctl_setup_forward(rths_ctl_setup *s, const double *strokes, double *q);

/* Forces: actuator forces f[n] (N) at the pose q[n] -> DOF forces Q[n] = J(q)^T f
 * (N for translations, N m for the rotation). */
void rths_ctl_setup_forces(const rths_ctl_setup *s, const double *q, const double *f, double *Q);

/* Actuator forces that balance the DOF forces Q at pose q: f = J(q)^-T Q (the inverse
 * of rths_ctl_setup_forces; used to emulate and to test).  RTHS_E_CTL_SETUP_RANGE when
 * J(q) is singular. */
RTHS_MUST_CHECK rths_status rths_ctl_setup_act_forces(const rths_ctl_setup *s, const double *q,
                                                     const double *Q, double *f);

#ifdef __cplusplus
}
#endif
#endif /* RTHS_SETUP_H */
