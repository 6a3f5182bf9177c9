/* frame2d.h -- a 2D moment frame assembled from theory (Euler-Bernoulli beam-column
 * stiffness in global coordinates, lumped masses) for the sparse tests and benchmarks.
 * Nodes on a (bays+1) x (stories+1) grid, base fixed, 3 DOFs (ux, uy, rz) per free
 * node numbered floor by floor (natural order).  Triplets are the upper triangle +
 * diagonal (use rths_la_csr_from_triplets(..., sym = 1)). */
#ifndef FRAME2D_H
#define FRAME2D_H
#include <stdint.h>

typedef struct {
  uint32_t stories, bays;
  double h, L;          /* story height, bay width, m */
  double E, Ac, Ic;     /* columns: Pa, m^2, m^4 */
  double Ab, Ib;        /* beams */
  double m_node, j_node; /* lumped translational mass (kg) and rotational mass (kg m^2) */
} frame2d;

/* defaults: 3.5 m stories, 6 m bays, W-shape-like sections, 20 t per node, J = 50 */
void frame2d_init(frame2d *f, uint32_t stories, uint32_t bays);
uint32_t frame2d_ndof(const frame2d *f);
/* upper-triangle triplets of K (capacity: 21 per element, 3 stories*bays+... elements);
 * returns the count, or 0 when cap is too small */
uint32_t frame2d_stiffness(const frame2d *f, uint32_t cap, uint32_t *ti, uint32_t *tj,
                           double *tv);
/* diagonal mass (n entries) */
void frame2d_mass(const frame2d *f, double *m);
/* DOF index of (floor >= 1, column line, component 0..2) */
uint32_t frame2d_dof(const frame2d *f, uint32_t floor, uint32_t line, uint32_t comp);
/* elements: columns + beams */
uint32_t frame2d_nelem(const frame2d *f);
#endif
