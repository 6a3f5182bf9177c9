/* test_model_loads.c -- load vector F(t) = -M iota ag(t) + sum p0 p(t) dist:
 * seed 003 eq. 26 ramp and eq. 29 sine train, tabulated loads and the ground-motion
 * record (linear interpolation), with a full (non-diagonal) mass matrix. */
#include <string.h>
#include "testutil.h"
#include "rths/model.h"
#include "rths/units.h"

#define TOL_LOAD 1e-12 /* relative to the amplitude */

static rths_model_desc D;
static rths_model_desc_store DS; /* its K_lin, C, samples (rths_model_desc_bind) */
static rths_model M;
static rths_model_mats_store MXS;
static rths_model_mats MX; /* configuration-time matrices (scratch) */

/* seed 003 10-story frame: the ramp acts at the top floor (eq. 25), T1 = 1 s */
static void test_ramp_and_sine_train(void **st) {
  (void)st;
  rths_model_desc_init(&D);
  const uint32_t n = 10;
  D.n = n;
  double mm[10];
  for (uint32_t i = 0; i < n; ++i) mm[i] = 1.0;
  rths_model_desc_set_diag_mass(&D, n, mm);
  D.n_elem = n;
  for (uint32_t i = 0; i < n; ++i) {
    D.elem[i].type = RTHS_ELEM_LINEAR;
    D.elem[i].dof_i = (int32_t)i - 1;
    D.elem[i].dof_j = (int32_t)i;
    D.elem[i].p[RTHS_LIN_K] = 1767.3;
  }
  const double T1 = 1.0, p0 = 3.0, Tw = 10.0, q0 = 0.7;
  D.n_loads = 2;
  /* eq. 26: p(t) = p0 t/(2 T1) for t <= 2 T1, 0 after; f = p [0 ... 0 1]^T */
  D.loads[0].kind = RTHS_LOAD_RAMP;
  D.loads[0].amplitude = p0;
  D.loads[0].period = 2 * T1;
  D.loads[0].dist[n - 1] = 1.0;
  /* eq. 29: p(t) = p0 sin(2 pi t/Tw) for t <= 3 Tw, 0 after; f = p [0 0 1 0 ...]^T */
  D.loads[1].kind = RTHS_LOAD_SINE_TRAIN;
  D.loads[1].amplitude = q0;
  D.loads[1].period = Tw;
  D.loads[1].n_cycles = 3;
  D.loads[1].dist[2] = 1.0;
  assert_ok(rths_model_prepare(&M, &D, &MX));
  const double ts[] = {0.0, 0.3, 1.0, 1.999, 2.0, 2.0001, 7.5, 29.0, 30.0, 30.01, 100.0};
  double F[10];
  for (size_t k = 0; k < sizeof ts / sizeof ts[0]; ++k) {
    const double t = ts[k];
    rths_model_load(&M, t, F);
    const double ramp = (t <= 2 * T1) ? p0 * t / (2 * T1) : 0.0;
    const double sine = (t <= 3 * Tw) ? q0 * sin(2 * RTHS_PI * t / Tw) : 0.0;
    assert_close(F[n - 1], ramp, TOL_LOAD * p0);
    assert_close(F[2], sine, TOL_LOAD * q0);
    for (uint32_t i = 0; i < n; ++i)
      if (i != 2 && i != n - 1) assert_close(F[i], 0.0, 0.0);
  }
  rths_model_load(&M, 2.0, F);
  assert_close(F[n - 1], p0, TOL_LOAD * p0); /* peak at t = 2 T1 */
  rths_model_load(&M, 2.5, F);
  assert_close(F[2], q0, TOL_LOAD * q0);     /* t = Tw/4 */
  /* a start time shifts the pattern */
  D.loads[0].t0 = 1.0;
  assert_ok(rths_model_prepare(&M, &D, &MX));
  rths_model_load(&M, 2.0, F);
  assert_close(F[n - 1], p0 * 0.5, TOL_LOAD * p0);
  rths_model_load(&M, 0.5, F);
  assert_close(F[n - 1], 0.0, 0.0);
}

/* ground motion with a full M: F = -M iota ag(t), ag linear between samples, scaled,
 * 0 after the record; a nodal table from the same sample pool. */
static void test_ground_motion_and_table(void **st) {
  (void)st;
  rths_model_desc_init(&D);
  D.n = 2;
  const double Mf[4] = {2.0, 0.5, 0.5, 1.0}; /* SPD, non-diagonal */
  memcpy(D.M, Mf, sizeof Mf);
  D.K_lin[0] = 200;
  D.K_lin[1] = -100;
  D.K_lin[2] = -100;
  D.K_lin[3] = 100;
  D.iota[0] = 1.0;
  D.iota[1] = 1.0;
  D.n_samples = 7;
  const double rec[4] = {0.0, 1.0, -2.0, 0.5}; /* m/s^2 at dt = 0.01 s */
  memcpy(D.samples, rec, sizeof rec);
  const double tab[3] = {10.0, 20.0, 0.0};     /* N at dt = 0.5 s */
  memcpy(D.samples + 4, tab, sizeof tab);
  D.ag_offset = 0;
  D.ag_count = 4;
  D.ag_dt = 0.01;
  D.ag_scale = RTHS_G0 / 9.0; /* any scale */
  D.n_loads = 1;
  D.loads[0].kind = RTHS_LOAD_TABLE;
  D.loads[0].amplitude = 2.0;
  D.loads[0].offset = 4;
  D.loads[0].count = 3;
  D.loads[0].dt = 0.5;
  D.loads[0].dist[1] = 1.0;
  assert_ok(rths_model_prepare(&M, &D, &MX));
  assert_false(M.M_diag);
  assert_close(M.Miota[0], 2.5, 1e-15);
  assert_close(M.Miota[1], 1.5, 1e-15);
  const double s = RTHS_G0 / 9.0;
  struct { double t, ag, tab; } c[] = {
      {0.0, 0.0, 10.0},   {0.005, 0.5, 10.1},    {0.015, -0.5, 10.3}, {0.0275, -0.125, 10.55},
      {0.03, 0.5, 10.6},  {0.0301, 0.0, 10.602}, {0.75, 0.0, 10.0},   {1.0, 0.0, 0.0},
      {1.01, 0.0, 0.0},   {-0.1, 0.0, 0.0},
  };
  double F[2];
  for (size_t k = 0; k < sizeof c / sizeof c[0]; ++k) {
    assert_close(rths_model_ground_accel(&M, c[k].t), s * c[k].ag, 1e-12);
    rths_model_load(&M, c[k].t, F);
    assert_close(F[0], -2.5 * s * c[k].ag, 1e-12);
    assert_close(F[1], -1.5 * s * c[k].ag + 2.0 * c[k].tab, 1e-11);
  }
}

int main(void) {
  rths_model_desc_bind_store(&D, &DS);
  MX = rths_model_mats_of(&MXS);
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_ramp_and_sine_train),
      cmocka_unit_test(test_ground_motion_and_table),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
