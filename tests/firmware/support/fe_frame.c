/* fe_frame.c -- see fe_frame.h. */
#include "fe_frame.h"

#include <math.h>
#include <string.h>

uint32_t fe_frame_ndof(uint32_t stories, uint32_t bays, uint32_t hinge_floors) {
  if (hinge_floors > stories) hinge_floors = stories;
  return 3u * stories * (bays + 1u) + 2u * bays * hinge_floors;
}

static uint32_t node(rths_fe_desc *d, double x, double y, uint8_t fix, double m, double J) {
  const uint32_t i = d->n_nodes++;
  d->xy[2 * i] = x;
  d->xy[2 * i + 1] = y;
  d->fix[i] = fix;
  d->mass[3 * i] = m;
  d->mass[3 * i + 1] = m;
  d->mass[3 * i + 2] = J;
  return i;
}

static void beam(rths_fe_desc *d, uint32_t i, uint32_t j, double A, double I) {
  rths_fe_elem_rec *e = &d->elems[d->n_elems++];
  memset(e, 0, sizeof *e);
  e->node_i = i;
  e->node_j = j;
  e->d.type = RTHS_FE_ELASTIC_BEAM;
  e->d.transf = RTHS_FE_TRANSF_LINEAR;
  e->d.A = A;
  e->d.E = 200e9;
  e->d.I = I;
}

uint32_t fe_frame_build(rths_fe_desc *d, uint32_t stories, uint32_t bays, uint32_t hinge_floors) {
  rths_fe_desc_init(d);
  if (hinge_floors > stories) hinge_floors = stories;
  const double h = 3.5, L = 6.0, Ib = 3.5e-4;
  for (uint32_t fl = 0; fl <= stories; ++fl)
    for (uint32_t ln = 0; ln <= bays; ++ln)
      node(d, ln * L, fl * h, fl == 0 ? 7 : 0, fl == 0 ? 0.0 : 2e4, 50.0);
  d->n_mats = 1;
  d->mats[0].type = RTHS_MAT_STEEL01;
  d->mats[0].p[0] = 0.6 * 345e6 * Ib / 0.2; /* My, N m */
  d->mats[0].p[1] = 20.0 * 6.0 * 200e9 * Ib / L;
  d->mats[0].p[2] = 0.02;
  rths_mat_defaults(&d->mats[0], 3);
  for (uint32_t fl = 1; fl <= stories; ++fl)
    for (uint32_t ln = 0; ln <= bays; ++ln)
      beam(d, (fl - 1) * (bays + 1) + ln, fl * (bays + 1) + ln, 1.5e-2, 5e-4);
  uint32_t hinges = 0;
  for (uint32_t fl = 1; fl <= stories; ++fl)
    for (uint32_t b = 0; b < bays; ++b) {
      uint32_t i = fl * (bays + 1) + b, j = i + 1;
      if (fl <= hinge_floors) {
        const uint32_t cn[2] = {i, j};
        uint32_t hn[2];
        for (int k = 0; k < 2; ++k) {
          hn[k] = node(d, d->xy[2 * cn[k]], d->xy[2 * cn[k] + 1], 0, 0.0, 5.0);
          d->mpc[d->n_mpc++] = (rths_fe_mpc){RTHS_FE_MPC_EQUAL_DOF, cn[k], hn[k], 3};
          rths_fe_elem_rec *e = &d->elems[d->n_elems++];
          memset(e, 0, sizeof *e);
          e->node_i = cn[k];
          e->node_j = hn[k];
          e->d.type = RTHS_FE_ZERO_LENGTH;
          e->d.n_dir = 1;
          e->d.dir[0] = 3;
          e->d.mat[0] = 0;
          ++hinges;
        }
        i = hn[0];
        j = hn[1];
      }
      beam(d, i, j, 1.0e-2, Ib);
    }
  d->alpha_m = 0.2;
  d->beta_k_init = 2e-3;
  d->n_samples = 4000; /* 20 s at 200 Hz */
  for (uint32_t k = 0; k < d->n_samples; ++k) {
    const double t = 0.005 * k;
    d->samples[k] = 4.0 * sin(2 * M_PI * 0.9 * t) * exp(-0.1 * t) + 1.5 * sin(2 * M_PI * 3.3 * t);
  }
  d->n_series = 1;
  d->series[0] = (rths_fe_series){RTHS_FE_TS_PATH, 0, d->n_samples, 1.0, 0.0, 0.005, 0, 0, 0};
  d->n_excite = 1;
  d->excite[0] = (rths_fe_excite){1, 0, 1.0};
  d->n_rec = 1;
  d->rec[0] = (rths_fe_recorder){RTHS_FE_REC_NODE_DISP, stories * (bays + 1), 0, 0};
  return hinges;
}
