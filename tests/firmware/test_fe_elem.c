/* test_fe_elem.c -- 2D frame elements (rths/fe_elem.h) against theory: the elastic beam's
 * 12EI/L^3, 6EI/L^2, 4EI/L, 2EI/L, EA/L; the P-delta geometric stiffness N/L; zero force
 * under corotational rigid-body motion; a Steel01 zeroLength hinge yielding at My; fiber
 * beams reproducing the elastic beam; global equilibrium of every element's forces;
 * bad descriptions refused with the field named; repeatability and zero heap calls.
 * (Point-by-point agreement with OpenSees: tests/fe/test_elem_opensees.py.) */
#include <string.h>
#include "testutil.h"
#include "alloc_hook.h"
#include "rths/fe_elem.h"

#define TOL_EXACT 1e-12   /* relative: closed forms, round-off only */
#define TOL_RIGID 1e-9    /* corotational rigid motion, relative to EA * 1e-3 */

static const double A_ = 0.012, E_ = 2e11, I_ = 2.5e-4;

static rths_fe_elem_desc beam_desc(uint32_t transf) {
  rths_fe_elem_desc d;
  memset(&d, 0, sizeof d);
  d.type = RTHS_FE_ELASTIC_BEAM;
  d.transf = transf;
  d.A = A_;
  d.E = E_;
  d.I = I_;
  return d;
}

static rths_mat_state pool_c[2048], pool_t[2048];

typedef struct {
  rths_fe_elem e;
  rths_fe_elem_state c, t;
} one;

static void setup(one *o, const rths_fe_elem_desc *d, const double xy[4], const rths_mat_desc *m,
                  uint32_t nm, const rths_sec *s, uint32_t ns) {
  const char *why = NULL;
  const rths_status st = rths_fe_elem_prepare(d, xy, m, nm, s, ns, &o->e, &why);
  if (st != RTHS_OK) print_error("prepare: %s\n", why ? why : "?");
  assert_ok(st);
  const uint32_t n = rths_fe_elem_n_slots(&o->e);
  assert_true(n <= 2048);
  assert_ok(rths_fe_elem_bind(&o->e, &o->c, pool_c, 2048));
  assert_ok(rths_fe_elem_bind(&o->e, &o->t, pool_t, 2048));
  rths_fe_elem_init(&o->e, &o->c);
}

static void step(one *o, const double u[6], double fe[6], double ke[36]) {
  const double v[6] = {0};
  assert_ok(rths_fe_elem_trial(&o->e, &o->c, &o->t, u, v, 1e-3, fe, ke));
  rths_fe_elem_commit(&o->e, &o->c, &o->t);
}

/* sum of forces and of moments about node I vanish */
static void assert_equilibrium(const double xy[4], const double u[6], const double fe[6], double scale) {
  const double xI = xy[0] + u[0], yI = xy[1] + u[1], xJ = xy[2] + u[3], yJ = xy[3] + u[4];
  assert_close(fe[0] + fe[3], 0.0, 1e-9 * scale);
  assert_close(fe[1] + fe[4], 0.0, 1e-9 * scale);
  const double m = fe[2] + fe[5] + (xJ - xI) * fe[4] - (yJ - yI) * fe[3];
  assert_close(m, 0.0, 1e-9 * scale * (1.0 + fabs(xJ - xI) + fabs(yJ - yI)));
}

static void test_elastic_beam_closed_form(void **st) {
  (void)st;
  const double L = 4.0, xy[4] = {0, 0, L, 0};
  rths_fe_elem_desc d = beam_desc(RTHS_FE_TRANSF_LINEAR);
  one o;
  setup(&o, &d, xy, NULL, 0, NULL, 0);
  double ke[36], k0[36], fe[6];
  rths_fe_elem_initial_stiffness(&o.e, k0);
  const double u[6] = {1e-4, -2e-3, 1e-3, 3e-4, 1e-3, -2e-3};
  step(&o, u, fe, ke);
  const double EI = E_ * I_;
  assert_rel(ke[6 * 0 + 0], E_ * A_ / L, TOL_EXACT);
  assert_rel(ke[6 * 1 + 1], 12 * EI / (L * L * L), TOL_EXACT);
  assert_rel(ke[6 * 1 + 2], 6 * EI / (L * L), TOL_EXACT);
  assert_rel(ke[6 * 2 + 2], 4 * EI / L, TOL_EXACT);
  assert_rel(ke[6 * 2 + 5], 2 * EI / L, TOL_EXACT);
  assert_rel(ke[6 * 1 + 4], -12 * EI / (L * L * L), TOL_EXACT);
  for (int i = 0; i < 36; ++i) assert_close(ke[i], k0[i], 1e-12 * E_ * A_ / L);
  for (int i = 0; i < 6; ++i) { /* linear: fe = K u */
    double r = 0.0;
    for (int j = 0; j < 6; ++j) r += ke[6 * i + j] * u[j];
    assert_close(fe[i], r, 1e-10 * E_ * A_ / L * 1e-3);
  }
  assert_equilibrium(xy, (const double[6]){0}, fe, E_ * A_ / L * 1e-3);
  assert_int_equal(rths_fe_elem_n_slots(&o.e), 0);
  assert_int_equal(rths_fe_elem_rayleigh(&o.e), 1);
}

/* PDelta adds N/L on the transverse DOFs (N the axial force of the trial) */
static void test_pdelta_geometric(void **st) {
  (void)st;
  const double L = 3.0, xy[4] = {0, 0, 0, L}; /* a column */
  rths_fe_elem_desc dl = beam_desc(RTHS_FE_TRANSF_LINEAR), dp = beam_desc(RTHS_FE_TRANSF_PDELTA);
  one ol, op;
  setup(&ol, &dl, xy, NULL, 0, NULL, 0);
  double kl[36], kp[36], fl[6], fp[6];
  const double u[6] = {0, 0, 0, 0.02, -1e-3, 0}; /* shortening 1 mm, sway 20 mm */
  step(&ol, u, fl, kl);
  setup(&op, &dp, xy, NULL, 0, NULL, 0);
  step(&op, u, fp, kp);
  const double N = E_ * A_ / L * -1e-3; /* compression, q0 < 0 */
  /* the column's local transverse direction is global x */
  assert_rel(kp[6 * 0 + 0] - kl[6 * 0 + 0], N / L, 1e-9);
  assert_rel(kp[6 * 0 + 3] - kl[6 * 0 + 3], -N / L, 1e-9);
  assert_rel(kp[6 * 3 + 3] - kl[6 * 3 + 3], N / L, 1e-9);
  assert_close(kp[6 * 1 + 1] - kl[6 * 1 + 1], 0.0, 1e-6);
  /* the leaning-column shear: N (u_J - u_I)/L in x */
  assert_rel(fp[3] - fl[3], N * 0.02 / L, 1e-9);
}

/* corotational: a rigid rotation (large) and translation give no force */
static void test_corot_rigid_body(void **st) {
  (void)st;
  const double xy[4] = {0.5, 0.2, 3.1, 2.9};
  const double dx = xy[2] - xy[0], dy = xy[3] - xy[1];
  rths_fe_elem_desc d = beam_desc(RTHS_FE_TRANSF_COROT);
  one o;
  setup(&o, &d, xy, NULL, 0, NULL, 0);
  for (int k = 1; k <= 12; ++k) {
    const double th = 0.25 * k; /* up to 3 rad */
    const double tx = 0.1 * k, ty = -0.05 * k;
    const double u[6] = {tx, ty, th, tx + cos(th) * dx - sin(th) * dy - dx,
                         ty + sin(th) * dx + cos(th) * dy - dy, th};
    double fe[6], ke[36];
    step(&o, u, fe, ke);
    for (int i = 0; i < 6; ++i) assert_close(fe[i], 0.0, TOL_RIGID * E_ * A_ * 1e-3);
  }
  /* a deformed state is in equilibrium in the deformed configuration */
  const double u[6] = {0.01, 0.02, 0.3, -0.2, 0.4, 0.5};
  double fe[6], ke[36];
  step(&o, u, fe, ke);
  assert_equilibrium(xy, u, fe, E_ * A_ * 1e-3);
  /* truss and corotTruss: the truss axial stiffness; corotTruss rigid rotation force-free */
  rths_mat_desc m;
  memset(&m, 0, sizeof m);
  m.type = RTHS_MAT_ELASTIC;
  m.p[0] = 2e11;
  rths_fe_elem_desc t;
  memset(&t, 0, sizeof t);
  t.type = RTHS_FE_TRUSS;
  t.A = 1e-3;
  t.mat[0] = 0;
  const double xh[4] = {0, 0, 2.0, 0};
  setup(&o, &t, xh, &m, 1, NULL, 0);
  step(&o, (const double[6]){0, 0, 0, 1e-3, 0.5, 0}, fe, ke);
  assert_rel(fe[3], 2e11 * 1e-3 * 1e-3 / 2.0, TOL_EXACT);
  assert_rel(ke[6 * 3 + 3], 2e11 * 1e-3 / 2.0, TOL_EXACT);
  t.flags = RTHS_FE_COROT_TRUSS;
  setup(&o, &t, xh, &m, 1, NULL, 0);
  const double th = 1.0;
  step(&o, (const double[6]){0, 0, 0, 2.0 * cos(th) - 2.0, 2.0 * sin(th), 0}, fe, ke);
  for (int i = 0; i < 6; ++i) assert_close(fe[i], 0.0, 1e-9 * 2e11 * 1e-3 * 1e-3);
}

/* Steel01 rotational hinge: elastic to My/k, then b k */
static void test_zero_length_hinge(void **st) {
  (void)st;
  rths_mat_desc m;
  memset(&m, 0, sizeof m);
  m.type = RTHS_MAT_STEEL01;
  const double My = 2.5e5, k = 5e7, b = 0.03;
  const double p[7] = {My, k, b, 0, 1, 0, 1};
  memcpy(m.p, p, sizeof p);
  rths_fe_elem_desc d;
  memset(&d, 0, sizeof d);
  d.type = RTHS_FE_ZERO_LENGTH;
  d.n_dir = 1;
  d.dir[0] = 3;
  d.mat[0] = 0;
  const double xy[4] = {2.0, 3.0, 2.0, 3.0};
  one o;
  setup(&o, &d, xy, &m, 1, NULL, 0);
  double fe[6], ke[36];
  const double ty = My / k;
  step(&o, (const double[6]){0, 0, 0, 0, 0, 0.5 * ty}, fe, ke);
  assert_rel(fe[5], 0.5 * My, TOL_EXACT);
  assert_rel(fe[2], -0.5 * My, TOL_EXACT);
  assert_rel(ke[6 * 5 + 5], k, TOL_EXACT);
  assert_rel(ke[6 * 2 + 5], -k, TOL_EXACT);
  step(&o, (const double[6]){0, 0, 0.001, 0, 0, 0.001 + 3 * ty}, fe, ke);
  assert_rel(fe[5], My + b * k * 2 * ty, TOL_EXACT);
  assert_rel(ke[6 * 5 + 5], b * k, TOL_EXACT);
  assert_close(fe[0], 0.0, 0.0);
  assert_int_equal(rths_fe_elem_rayleigh(&o.e), 0);
  d.flags = RTHS_FE_DO_RAYLEIGH;
  setup(&o, &d, xy, &m, 1, NULL, 0);
  assert_int_equal(rths_fe_elem_rayleigh(&o.e), 1);
  /* twoNodeLink with a length: equilibrium with the shear distance */
  rths_mat_desc el[2];
  memset(el, 0, sizeof el);
  el[0].type = el[1].type = RTHS_MAT_ELASTIC;
  el[0].p[0] = 1e7;
  el[1].p[0] = 3e6;
  rths_fe_elem_desc l;
  memset(&l, 0, sizeof l);
  l.type = RTHS_FE_TWO_NODE_LINK;
  l.n_dir = 2;
  l.dir[0] = 1;
  l.dir[1] = 2;
  l.mat[0] = 0;
  l.mat[1] = 1;
  l.shear_dist = 0.3;
  const double xl[4] = {0, 0, 0.3, 0.4};
  setup(&o, &l, xl, el, 2, NULL, 0);
  const double u[6] = {1e-3, -2e-3, 1e-3, 3e-3, 2e-3, -4e-3};
  step(&o, u, fe, ke);
  assert_equilibrium(xl, (const double[6]){0}, fe, 1e7 * 1e-3); /* small-displacement link */
}

/* a dispBeamColumn and a forceBeamColumn with an elastic fiber section reproduce the
 * elastic beam (EA, EI of the fibers) exactly: quadratic integrands, Lobatto 3 */
static void test_fiber_beams_elastic(void **st) {
  (void)st;
  static rths_sec_fiber fib[64];
  uint32_t n = 0;
  const double b = 0.3, h = 0.5;
  assert_ok(rths_sec_patch_rect(0, 20, 1, -h / 2, -b / 2, h / 2, b / 2, fib, 64, &n, NULL));
  rths_mat_desc m;
  memset(&m, 0, sizeof m);
  m.type = RTHS_MAT_ELASTIC;
  m.p[0] = E_;
  rths_sec s;
  assert_ok(rths_sec_prepare(fib, n, &m, 1, 0, &s, NULL));
  const double Aeq = b * h, Ieq = b * h * h * h / 12 * (1 - 1.0 / 400);
  rths_fe_elem_desc de = beam_desc(RTHS_FE_TRANSF_LINEAR);
  de.A = Aeq;
  de.I = Ieq;
  const double xy[4] = {0, 0, 3.0, 1.0};
  one oe, od, of;
  double fe0[6], fe1[6], fe2[6], k0[36], k1[36], k2[36];
  const double u[6] = {1e-4, -2e-3, 1e-3, 3e-4, 1e-3, -2e-3};
  setup(&oe, &de, xy, NULL, 0, NULL, 0);
  step(&oe, u, fe0, k0);
  rths_fe_elem_desc dd;
  memset(&dd, 0, sizeof dd);
  dd.type = RTHS_FE_DISP_BEAM;
  dd.transf = RTHS_FE_TRANSF_LINEAR;
  dd.integ = RTHS_FE_INTEG_LEGENDRE;
  dd.n_ip = 3;
  dd.sec = 0;
  setup(&od, &dd, xy, &m, 1, &s, 1);
  step(&od, u, fe1, k1);
  rths_fe_elem_desc df = dd;
  df.type = RTHS_FE_FORCE_BEAM;
  df.integ = RTHS_FE_INTEG_LEGENDRE;
  df.max_iter = 10;
  df.tol = 1e-16;
  setup(&of, &df, xy, &m, 1, &s, 1);
  assert_int_equal(rths_fe_elem_n_slots(&of.e), 3 * (20 + 1));
  step(&of, u, fe2, k2);
  const double fs = E_ * Aeq * 1e-3;
  for (int i = 0; i < 6; ++i) {
    assert_close(fe1[i], fe0[i], 1e-9 * fs);
    assert_close(fe2[i], fe0[i], 1e-9 * fs);
  }
  for (int i = 0; i < 36; ++i) {
    assert_close(k1[i], k0[i], 1e-9 * E_ * Aeq);
    assert_close(k2[i], k0[i], 1e-9 * E_ * Aeq);
  }
  double def[2], frc[2];
  assert_ok(rths_fe_elem_section(&od.e, &od.c, 1, def, frc));
  assert_rel(frc[1], E_ * Ieq * def[1], 1e-9);
}

static int has(const char *why, const char *s) { return why && strstr(why, s) != NULL; }

static void test_bad_descriptions(void **st) {
  (void)st;
  const char *why = NULL;
  rths_fe_elem e;
  rths_fe_elem_desc d = beam_desc(RTHS_FE_TRANSF_LINEAR);
  const double same[4] = {1.0, 2.0, 1.0, 2.0}, ok[4] = {0, 0, 3, 0};
  assert_int_equal(rths_fe_elem_prepare(&d, same, NULL, 0, NULL, 0, &e, &why), RTHS_E_FE_ELEM_GEOM);
  assert_true(has(why, "length is zero"));
  d.transf = 9;
  assert_int_equal(rths_fe_elem_prepare(&d, ok, NULL, 0, NULL, 0, &e, &why), RTHS_E_FE_ELEM_TRANSF);
  assert_true(has(why, "geomTransf"));
  d = beam_desc(RTHS_FE_TRANSF_LINEAR);
  d.I = 0.0;
  assert_int_equal(rths_fe_elem_prepare(&d, ok, NULL, 0, NULL, 0, &e, &why), RTHS_E_FE_ELEM_PARAM);
  assert_true(has(why, "elasticBeamColumn: Iz"));
  d.type = 77;
  assert_int_equal(rths_fe_elem_prepare(&d, ok, NULL, 0, NULL, 0, &e, &why), RTHS_E_FE_ELEM_TYPE);
  rths_mat_desc m;
  memset(&m, 0, sizeof m);
  m.type = RTHS_MAT_ELASTIC;
  m.p[0] = 1e6;
  rths_fe_elem_desc z;
  memset(&z, 0, sizeof z);
  z.type = RTHS_FE_ZERO_LENGTH;
  z.n_dir = 1;
  z.dir[0] = 1;
  z.mat[0] = 3;
  assert_int_equal(rths_fe_elem_prepare(&z, same, &m, 1, NULL, 0, &e, &why), RTHS_E_FE_ELEM_MAT);
  assert_true(has(why, "-mat"));
  z.mat[0] = 0;
  assert_int_equal(rths_fe_elem_prepare(&z, ok, &m, 1, NULL, 0, &e, &why), RTHS_E_FE_ELEM_GEOM);
  assert_true(has(why, "zeroLength: nodes I and J must coincide"));
  z.dir[0] = 4;
  assert_int_equal(rths_fe_elem_prepare(&z, same, &m, 1, NULL, 0, &e, &why), RTHS_E_FE_ELEM_PARAM);
  assert_true(has(why, "-dir"));
  z.dir[0] = 1;
  z.flags = RTHS_FE_ORIENT;
  z.orient[0] = 1.0;
  z.orient[2] = 2.0; /* x parallel to yp */
  assert_int_equal(rths_fe_elem_prepare(&z, same, &m, 1, NULL, 0, &e, &why), RTHS_E_FE_ELEM_PARAM);
  assert_true(has(why, "-orient"));
  rths_fe_elem_desc f;
  memset(&f, 0, sizeof f);
  f.type = RTHS_FE_FORCE_BEAM;
  f.transf = RTHS_FE_TRANSF_LINEAR;
  f.integ = RTHS_FE_INTEG_LOBATTO;
  f.n_ip = 1;
  f.max_iter = 5;
  assert_int_equal(rths_fe_elem_prepare(&f, ok, &m, 1, NULL, 0, &e, &why), RTHS_E_FE_ELEM_PARAM);
  assert_true(has(why, "Lobatto N"));
  f.n_ip = 5;
  assert_int_equal(rths_fe_elem_prepare(&f, ok, &m, 1, NULL, 0, &e, &why), RTHS_E_FE_ELEM_MAT);
  assert_true(has(why, "section index"));
  /* a state bound to too small a slice */
  rths_fe_elem_state stt;
  z.flags = 0;
  assert_ok(rths_fe_elem_prepare(&z, same, &m, 1, NULL, 0, &e, &why));
  assert_int_equal(rths_fe_elem_bind(&e, &stt, pool_c, 0), RTHS_E_CAPACITY);
}

/* every element type: repeated trials give the same bits and the loop makes no heap call */
static void test_repeatable_no_heap(void **st) {
  (void)st;
  static rths_sec_fiber fib[64];
  uint32_t n = 0;
  assert_ok(rths_sec_patch_rect(0, 10, 2, -0.2, -0.1, 0.2, 0.1, fib, 64, &n, NULL));
  rths_mat_desc m[2];
  memset(m, 0, sizeof m);
  m[0].type = RTHS_MAT_STEEL02;
  const double p[11] = {3.45e8, 2e11, 0.01, 18, 0.925, 0.15, 0, 1, 0, 1, 0};
  memcpy(m[0].p, p, sizeof p);
  m[1].type = RTHS_MAT_VISCOUS;
  m[1].p[0] = 1e4;
  m[1].p[1] = 0.5;
  m[1].p[2] = 1e-11;
  rths_sec s;
  assert_ok(rths_sec_prepare(fib, n, m, 2, 0, &s, NULL));
  rths_fe_elem_desc D[7];
  memset(D, 0, sizeof D);
  for (int i = 0; i < 3; ++i) D[i] = beam_desc((uint32_t)(i + 1));
  D[3].type = RTHS_FE_DISP_BEAM; D[3].transf = RTHS_FE_TRANSF_COROT; D[3].integ = RTHS_FE_INTEG_LOBATTO; D[3].n_ip = 5;
  D[4] = D[3]; D[4].type = RTHS_FE_FORCE_BEAM; D[4].max_iter = 3; D[4].tol = 0.0;
  D[5].type = RTHS_FE_TRUSS; D[5].A = 1e-3; D[5].flags = RTHS_FE_COROT_TRUSS;
  D[6].type = RTHS_FE_TWO_NODE_LINK; D[6].n_dir = 2; D[6].dir[0] = 1; D[6].dir[1] = 2; D[6].mat[1] = 1; D[6].shear_dist = 0.5;
  const double xy[4] = {0, 0, 3.0, 0.5};
  alloc_hook_start();
  for (int k = 0; k < 7; ++k) {
    one o;
    setup(&o, &D[k], xy, m, 2, &s, 1);
    for (int i = 0; i < 300; ++i) {
      const double a = 0.01 * sin(0.05 * i);
      const double u[6] = {0, 0, 0, 0.1 * a, a, 0.3 * a}, v[6] = {0, 0, 0, 0.01, 0.2 * cos(0.05 * i), 0};
      double f1[6], f2[6], k1[36], k2[36];
      assert_ok(rths_fe_elem_trial(&o.e, &o.c, &o.t, u, v, 1e-3, f1, k1));
      assert_ok(rths_fe_elem_trial(&o.e, &o.c, &o.t, u, v, 1e-3, f2, k2));
      assert_memory_equal(f1, f2, sizeof f1);
      assert_memory_equal(k1, k2, sizeof k1);
      rths_fe_elem_commit(&o.e, &o.c, &o.t);
    }
  }
  const size_t calls = alloc_hook_stop();
  if (alloc_hook_available()) assert_int_equal(calls, 0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_elastic_beam_closed_form),
      cmocka_unit_test(test_pdelta_geometric),
      cmocka_unit_test(test_corot_rigid_body),
      cmocka_unit_test(test_zero_length_hinge),
      cmocka_unit_test(test_fiber_beams_elastic),
      cmocka_unit_test(test_bad_descriptions),
      cmocka_unit_test(test_repeatable_no_heap),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
