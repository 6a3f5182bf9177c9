/* mat_impl.h -- internal kernels of the uniaxial materials (firmware/src/model/mat),
 * shared by the materials (rths_mat_trial) and the story elements (element.c).
 *
 * A kernel computes the trial of one material from its committed values (strain eps_c,
 * rate, stress sig_c, tangent tan_c, history hc) into the trial history ht and the
 * outputs.  p is the parameter array in the material's OpenSees order (fe_mat.h).
 * The trial history ht must be a copy of the committed one on entry (rths_mat_trial and
 * rths_elem_trial copy the whole state first); kernels write what changes.  Kernels do
 * not validate: the caller has.  No heap, no I/O, reentrant. */
#ifndef RTHS_MAT_IMPL_H
#define RTHS_MAT_IMPL_H

#include "rths/fe_mat.h"

/* committed values of a material state, as the kernels see them */
typedef struct {
  double eps, rate, sig, tan;
  const rths_mat_hist *h;
} rths_mat_committed;

/* Steel01 (fy, E0, b, a1..a4 passed explicitly so that the story BILINEAR element can
 * use it with a1 = a3 = 0).  Writes *eps_t (OpenSees keeps the committed strain when
 * |d eps| <= DBL_EPSILON), *sig, *tan. */
void rths_mat_steel01_step(double fy, double E0, double b, double a1, double a2, double a3,
                           double a4, const rths_mat_committed *c, rths_mat_hist *ht,
                           double eps, double *eps_t, double *sig, double *tan);
void rths_mat_steel01_virgin(rths_mat_hist *h);

/* Bouc-Wen, p in BoucWen order (= RTHS_BW_* of element.h).  rate gives the direction of
 * the motion when the strain increment is 0.  RTHS_E_MAT_SOLVE if no root. */
rths_status rths_mat_boucwen_step(const double *p, const rths_mat_committed *c,
                                  rths_mat_hist *ht, double eps, double rate, double *sig,
                                  double *tan);

/* Viscous: C |rate|^alpha sgn(rate). */
double rths_mat_viscous_stress(double C, double alpha, double rate);

/* Maxwell, p = (K, C, alpha, nsub).  Uses the committed rate and stress, the trial rate
 * and dt.  RTHS_E_MAT_SOLVE if a stage solve fails. */
rths_status rths_mat_maxwell_step(const double *p, const rths_mat_committed *c,
                                  rths_mat_hist *ht, double rate, double dt, double *sig);

/* Full-state kernels of the materials without a story-element twin: *t must be a copy
 * of *c on entry (rths_mat_trial makes it); they write what changes.  p validated. */
void rths_mat_steel02_virgin(const double *p, rths_mat_state *st);
void rths_mat_steel02_trial(const double *p, const rths_mat_state *c, rths_mat_state *t,
                            double strain);
void rths_mat_concrete01_virgin(const double *p, rths_mat_state *st);
void rths_mat_concrete01_trial(const double *p, const rths_mat_state *c, rths_mat_state *t,
                               double strain);
/* Hysteretic with the 3-point backbone in q[17] (the 2-point form is mapped first by
 * rths_mat_hysteretic_expand). */
void rths_mat_hysteretic_expand(const double *p2, double q[17]);
void rths_mat_hysteretic_virgin(const double *q, rths_mat_state *st);
void rths_mat_hysteretic_trial(const double *q, const rths_mat_state *c, rths_mat_state *t,
                               double strain);

/* Parameter checks shared with element.c; *why (may be NULL) names the parameter.
 * RTHS_E_NONFINITE or RTHS_E_MAT_PARAM. */
rths_status rths_mat_check_boucwen(const double *p, const char **why);
rths_status rths_mat_check_maxwell(const double *p, const char **why);

#endif /* RTHS_MAT_IMPL_H */
