/*
 * rths_emu/coupled.h -- coupled multi-actuator plants for the emulator: the emulator's
 * actuators drive one frame node through links to a rigid coupler (docs/hil.md
 * "Coupled multi-actuator plants").
 *
 * Physics (planar, SI).  The node has 3 DOFs q = (ux, uy, rz) with diagonal mass m
 * (kg, kg, kg m^2), stiffness k (N/m, N/m, N m/rad) and damping c (N s/m, N s/m,
 * N m s/rad) of the frame it belongs to.  A rigid coupler (loading beam) is fixed to
 * the node; actuator i runs from its clevis B_i to the coupler point a_i (the same
 * geometry as the firmware's rths/setup.h: P_i = (ux, uy) + R(rz) a_i,
 * s_i(q) = |P_i - B_i| - |a_i - B_i|).  Each actuator's piston stroke p_i is the
 * emulator's displacement-controlled actuator (RTHS_EMU_ACT_DELAY_LAG: delay, lag,
 * amplitude error, stroke and velocity limits) and reaches the coupler through a stiff
 * axial link (k_link, c_link: clevis pins, load cell, the coupler's own flexibility):
 *     F_i = k_link (p_i - s_i(q)) + c_link (p_i' - s_i'(q))     (load cell, N, + pushes)
 *     M q'' + C q' + K q = sum_i G_i(q)^T F_i,   G_i = ds_i/dq     (exact geometry)
 * The load cell reads F_i, the actuator LVDT reads p_i (the emulator's sensor chain:
 * noise, ADC, faults); the node's pose is not measured (rths_emu_coupled_node gives it
 * to tests).  Within a tick the piston follows the cubic Hermite curve through its
 * (p, p') at the tick ends; the node is advanced by classical RK4 with n_sub substeps,
 * n_sub chosen at creation so that w_max h <= 0.5 (w_max estimated from the link and
 * frame stiffnesses over the node inertias): refused (RTHS_E_RANGE, "coupled.k_link")
 * when more than RTHS_EMU_COUPLED_MAX_SUB substeps would be needed.  No heap in a tick.
 *
 * Restrictions (checked): the coupled actuators are all the emulator's actuators
 * (1..3), of kind DELAY_LAG, with no specimen of their own (SPEC_NONE: the node is the
 * specimen) and no force limit (f_max = 0).
 */
#ifndef RTHS_EMU_COUPLED_H
#define RTHS_EMU_COUPLED_H

#include <stdint.h>
#include "rths/status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define RTHS_EMU_COUPLED_MAX_ACT 3
#define RTHS_EMU_COUPLED_MAX_SUB 256 /* RK4 substeps per tick */

typedef struct {
  int on;                                   /* 0: independent actuators (default) */
  double base[RTHS_EMU_COUPLED_MAX_ACT][2]; /* clevis B_i, m (setup frame) */
  double attach[RTHS_EMU_COUPLED_MAX_ACT][2];/* coupler point a_i relative to the node, m */
  double k_link;  /* N/m, > 0: axial stiffness actuator -> coupler ; e.g. 2e8 */
  double c_link;  /* N s/m, >= 0 */
  double m[3];    /* kg, kg, kg m^2: node mass x, y, rotational inertia, > 0 */
  double k[3];    /* N/m, N/m, N m/rad, >= 0: frame stiffness at the node */
  double c[3];    /* N s/m, N s/m, N m s/rad, >= 0: frame damping */
} rths_emu_coupled_config;

typedef struct rths_emu_cpl rths_emu_cpl;
struct rths_emu_meas;

/* Validate against the emulator's configuration (n_act, actuator kinds); *what names
 * the field ("coupled.k_link", ...).  Codes RTHS_E_RANGE, RTHS_E_SIZE. */
RTHS_MUST_CHECK rths_status rths_emu_coupled_check(const rths_emu_coupled_config *c, int n_act,
                                                  const int *act_kind, const int *spec_kind,
                                                  const double *f_max, double dt, const char **what);
/* Create (allocates) / destroy; the node starts at rest at q = 0. */
RTHS_MUST_CHECK rths_status rths_emu_coupled_create(rths_emu_cpl **out, const rths_emu_coupled_config *c,
                                                   int n_act, double dt);
void rths_emu_coupled_destroy(rths_emu_cpl *p);
/* One tick: the pistons' stroke p1[n] and velocity v1[n] at the tick end (from the
 * actuator models) -> load-cell forces F[n] at the tick end.  No heap. */
rths_status rths_emu_coupled_step(rths_emu_cpl *p, const double *p1, const double *v1, double *F);
/* Node state at the end of the last tick: q = (ux, uy, rz), qd its rate. */
void rths_emu_coupled_state(const rths_emu_cpl *p, double q[3], double qd[3]);
/* RK4 substeps per tick in use. */
int rths_emu_coupled_nsub(const rths_emu_cpl *p);

#ifdef __cplusplus
}
#endif
#endif /* RTHS_EMU_COUPLED_H */
