/* elem_impl.h -- internals shared by the frame elements (firmware/src/model/fe/elem_*.c).
 * No heap, no I/O. */
#ifndef RTHS_ELEM_IMPL_H
#define RTHS_ELEM_IMPL_H

#include "rths/fe_elem.h"

/* geometric transformation state of one trial (basic system of the beam) */
typedef struct {
  double v[3];    /* basic deformations: axial elongation, rotations at I and J (chord) */
  double ul14;    /* PDelta: local transverse displacement ul1 - ul4 */
  double Ln;      /* Corotational: deformed chord length */
  double ca, sa;  /* Corotational: chord rotation w.r.t. the local axis */
} rths_fe_tr;

/* Basic deformations from global displacements.  RTHS_E_FE_ELEM_GEOM if a
 * corotational chord collapses. */
rths_status rths_fe_transf_basic(const rths_fe_elem *e, const double ug[6], rths_fe_tr *t);

/* Basic velocities (for rate-dependent sections; unused by fiber sections). */
void rths_fe_transf_basic_vel(const rths_fe_elem *e, const double ug[6], const double vg[6],
                              double vb[3]);

/* Global resisting force from the basic forces q. */
void rths_fe_transf_force(const rths_fe_elem *e, const rths_fe_tr *t, const double q[3],
                          double fe[6]);

/* Global tangent from the basic tangent kb (3x3) and basic forces q (geometric terms). */
void rths_fe_transf_stiff(const rths_fe_elem *e, const rths_fe_tr *t, const double kb[9],
                          const double q[3], double ke[36]);

/* Global initial stiffness (no geometric terms; corotational: undeformed chord). */
void rths_fe_transf_initial_stiff(const rths_fe_elem *e, const double kb[9], double ke[36]);

/* element families (elem_beam.c, elem_link.c) */
rths_status rths_fe_beam_trial(const rths_fe_elem *e, const rths_fe_elem_state *c,
                               rths_fe_elem_state *t, const double ue[6], const double ve[6],
                               double dt, double fe[6], double ke[36]);
void rths_fe_beam_init(const rths_fe_elem *e, rths_fe_elem_state *st);
void rths_fe_beam_initial_basic(const rths_fe_elem *e, double kb[9]);

rths_status rths_fe_link_trial(const rths_fe_elem *e, const rths_fe_elem_state *c,
                               rths_fe_elem_state *t, const double ue[6], const double ve[6],
                               double dt, double fe[6], double ke[36]);
void rths_fe_link_initial(const rths_fe_elem *e, int damping, double ke[36]);

/* 2x2 and 3x3 inverses (row-major); 0 if singular. */
int rths_fe_inv2(const double a[4], double inv[4]);
int rths_fe_inv3(const double a[9], double inv[9]);

#endif /* RTHS_ELEM_IMPL_H */
