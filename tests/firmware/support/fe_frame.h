/* fe_frame.h -- large 2D frames as FE descriptions (rths/fe_model.h) for the benchmarks
 * and tests: a (bays+1) x (stories+1) grid of nodes, fixed base, elasticBeamColumn columns
 * and beams (Linear), zeroLength Steel01 rotational hinges at both ends of the beams of the
 * lowest `hinge_floors` floors (a hinge node tied by equalDOF 1 2, so each hinge adds one
 * DOF), lumped masses with rotational mass, Rayleigh with the initial stiffness, a
 * synthetic ground motion (200 Hz samples, large enough to yield the hinges) and a roof
 * displacement recorder.  Sections: steel W-shape-like, E = 200 GPa. */
#ifndef FE_FRAME_H
#define FE_FRAME_H
#include <stdint.h>
#include "rths/fe_model.h"

/* returns the number of hinges */
uint32_t fe_frame_build(rths_fe_desc *d, uint32_t stories, uint32_t bays, uint32_t hinge_floors);
/* free DOFs of that frame (after the equalDOF elimination) */
uint32_t fe_frame_ndof(uint32_t stories, uint32_t bays, uint32_t hinge_floors);
#endif
