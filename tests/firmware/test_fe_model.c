/* test_fe_model.c -- the FE frame substructure (rths/fe_model.h) and its integration
 * step (rths/exec_fe.h):
 *  - bad descriptions refused with the field and index named, the model unchanged;
 *  - dense and sparse paths give the same trajectories (<= 1e-12 of the peak) for CR,
 *    KR-alpha, MKR-alpha and explicit Newmark on a frame with yielding hinges;
 *  - an actuator on a "virtual specimen" (a linear spring measured at the command)
 *    equals the same spring as a model element, for both weightings;
 *  - constraint chains are resolved (same trajectory as the unchained formulation);
 *  - linear elements assembled into K_lin give the trajectory of the element loop;
 *  - the compact zeroLength/Steel01 hinge path gives bit for bit the general element
 *    path's trajectory, recorders and committed states, through yielding;
 *  - the Rayleigh damping's power v^T C v (the stability indicator's E_diss) from the
 *    per-step parts equals the quadratic form of the assembled C;
 *  - 0 heap calls per step.  (OpenSees comparisons: tests/fe/test_fe_opensees.py.) */
#include <stdlib.h>
#include <string.h>

#include "alloc_hook.h"
#include "fe_frame.h"
#include "testutil.h"
#include "rths/exec_fe.h"
#include "rths/fe_model.h"

#define TOL_PATHS 1e-12 /* dense vs sparse, relative to the peak */
#define TOL_SAME 1e-13  /* two formulations of the same model */

static rths_fe_desc D, D2;
static rths_fe_model M, M2;
static rths_int_sp SP;
static rths_integrator DN;
static rths_exec_fe X;

/* ---- a small frame: bays+1 columns, stories floors, optional Steel01 beam hinges ---- */
static uint32_t node_at(uint32_t fl, uint32_t ln, uint32_t bays) { return fl * (bays + 1) + ln; }

static uint32_t add_node(rths_fe_desc *d, double x, double y, uint8_t fix, double m, double J) {
  const uint32_t i = d->n_nodes++;
  d->xy[2 * i] = x;
  d->xy[2 * i + 1] = y;
  d->fix[i] = fix;
  d->mass[3 * i] = m;
  d->mass[3 * i + 1] = m;
  d->mass[3 * i + 2] = J;
  return i;
}

static uint32_t add_beam(rths_fe_desc *d, uint32_t i, uint32_t j, double A, double I, uint32_t tr) {
  rths_fe_elem_rec *e = &d->elems[d->n_elems];
  memset(e, 0, sizeof *e);
  e->node_i = i;
  e->node_j = j;
  e->d.type = RTHS_FE_ELASTIC_BEAM;
  e->d.transf = tr;
  e->d.A = A;
  e->d.E = 200e9;
  e->d.I = I;
  return d->n_elems++;
}

static uint32_t add_zl(rths_fe_desc *d, uint32_t i, uint32_t j, uint32_t dir, uint32_t mat) {
  rths_fe_elem_rec *e = &d->elems[d->n_elems];
  memset(e, 0, sizeof *e);
  e->node_i = i;
  e->node_j = j;
  e->d.type = RTHS_FE_ZERO_LENGTH;
  e->d.n_dir = 1;
  e->d.dir[0] = dir;
  e->d.mat[0] = mat;
  return d->n_elems++;
}

static double ag_sample(uint32_t k) {
  const double t = 0.01 * k;
  return 3.0 * sin(2 * M_PI * 1.2 * t) * exp(-0.25 * t) + 1.0 * sin(2 * M_PI * 3.1 * t);
}

static void frame(rths_fe_desc *d, uint32_t stories, uint32_t bays, int hinges, int rigid,
                  int chain_free) {
  rths_fe_desc_init(d);
  const double h = 3.5, L = 6.0;
  for (uint32_t fl = 0; fl <= stories; ++fl)
    for (uint32_t ln = 0; ln <= bays; ++ln)
      add_node(d, ln * L, fl * h, fl == 0 ? 7 : 0, fl == 0 ? 0.0 : 2e4, 50.0);
  /* materials: Steel01 rotational hinge */
  d->n_mats = 1;
  d->mats[0].type = RTHS_MAT_STEEL01;
  d->mats[0].p[0] = 3.6e5;
  d->mats[0].p[1] = 20 * 6 * 200e9 * 3.5e-4 / L;
  d->mats[0].p[2] = 0.02;
  rths_mat_defaults(&d->mats[0], 3);
  for (uint32_t fl = 1; fl <= stories; ++fl)
    for (uint32_t ln = 0; ln <= bays; ++ln)
      add_beam(d, node_at(fl - 1, ln, bays), node_at(fl, ln, bays), 1.5e-2, 5e-4, RTHS_FE_TRANSF_LINEAR);
  for (uint32_t fl = 1; fl <= stories; ++fl) {
    for (uint32_t b = 0; b < bays; ++b) {
      uint32_t i = node_at(fl, b, bays), j = node_at(fl, b + 1, bays);
      if (hinges) {
        const uint32_t cn[2] = {i, j};
        uint32_t hn[2];
        for (int k = 0; k < 2; ++k) {
          hn[k] = add_node(d, d->xy[2 * cn[k]], d->xy[2 * cn[k] + 1], 0, 0.0, 5.0);
          const uint32_t master = node_at(fl, 0, bays);
          if (rigid && chain_free && cn[k] != master) {
            d->mpc[d->n_mpc++] = (rths_fe_mpc){RTHS_FE_MPC_EQUAL_DOF, master, hn[k], 1};
            d->mpc[d->n_mpc++] = (rths_fe_mpc){RTHS_FE_MPC_EQUAL_DOF, cn[k], hn[k], 2};
          } else {
            d->mpc[d->n_mpc++] = (rths_fe_mpc){RTHS_FE_MPC_EQUAL_DOF, cn[k], hn[k], 3};
          }
          add_zl(d, cn[k], hn[k], 3, 0);
        }
        i = hn[0];
        j = hn[1];
      }
      add_beam(d, i, j, 1.0e-2, 3.5e-4, RTHS_FE_TRANSF_LINEAR);
    }
    if (rigid)
      for (uint32_t ln = 1; ln <= bays; ++ln)
        d->mpc[d->n_mpc++] = (rths_fe_mpc){RTHS_FE_MPC_RIGID_DIAPHRAGM, node_at(fl, 0, bays),
                                           node_at(fl, ln, bays), 0};
  }
  d->alpha_m = 0.2;
  d->beta_k_init = 2e-3;
  d->n_samples = 1200;
  for (uint32_t k = 0; k < d->n_samples; ++k) d->samples[k] = ag_sample(k);
  d->n_series = 1;
  d->series[0] = (rths_fe_series){RTHS_FE_TS_PATH, 0, d->n_samples, 1.0, 0.0, 0.01, 0, 0, 0};
  d->n_excite = 1;
  d->excite[0] = (rths_fe_excite){1, 0, 1.0};
  d->n_rec = 1;
  d->rec[0] = (rths_fe_recorder){RTHS_FE_REC_NODE_DISP, node_at(stories, 0, bays), 0, 0};
}

static rths_exec_fe_config config(rths_int_kind k, double dt, double rho, uint32_t weighting,
                                  uint32_t solver) {
  rths_exec_fe_config c;
  memset(&c, 0, sizeof c);
  c.kind = k;
  c.dt = dt;
  c.rho_inf = rho;
  c.gamma = 0.5;
  c.weighting = weighting;
  c.solver = solver;
  return c;
}

/* run steps; out[s] = roof ux; k_spec: virtual specimen stiffness per actuator */
static double run(rths_exec_fe *x, uint32_t steps, const double *k_spec, double *out) {
  double d[RTHS_MAX_ACT] = {0}, f[RTHS_MAX_ACT] = {0}, rec[RTHS_FE_MAX_RECORDERS], peak = 0.0;
  assert_ok(rths_exec_fe_start(x, f));
  for (uint32_t s = 0; s < steps; ++s) {
    assert_ok(rths_exec_fe_predict(x, d));
    for (uint32_t k = 0; k < x->n_act; ++k) f[k] = k_spec ? k_spec[k] * d[k] : 0.0;
    assert_ok(rths_exec_fe_correct(x, f));
    rths_exec_fe_record(x, rec);
    out[s] = rec[0];
    peak = fmax(peak, fabs(rec[0]));
  }
  return peak;
}

static double maxdiff(const double *a, const double *b, uint32_t n) {
  double e = 0.0;
  for (uint32_t i = 0; i < n; ++i) e = fmax(e, fabs(a[i] - b[i]));
  return e;
}

/* ---- refusals ---------------------------------------------------------------------------- */

static void expect_refused(rths_fe_desc *d, rths_status code, const char *field, int32_t index) {
  rths_fe_error err;
  const uint32_t n_before = M.n_eq, prep_before = M.prepared;
  const rths_status s = rths_fe_prepare(&M, d, &err);
  if (s != code || !err.field || strcmp(err.field, field) != 0 || err.index != index)
    print_error("got %d (%s) field %s [%d], expected %d %s [%d]%s%s\n", s, rths_status_str(s),
                err.field ? err.field : "(null)", err.index, code, field, index,
                err.why ? ": " : "", err.why ? err.why : "");
  assert_int_equal(s, code);
  assert_string_equal(err.field, field);
  assert_int_equal(err.index, index);
  assert_int_equal(M.n_eq, n_before); /* the prepared model is untouched */
  assert_int_equal(M.prepared, prep_before);
}

static void test_bad_descriptions_named(void **st) {
  (void)st;
  frame(&D, 2, 2, 1, 0, 0);
  rths_fe_error err;
  assert_ok(rths_fe_prepare(&M, &D, &err));
  const uint32_t ne = D.n_elems;
  /* unknown node */
  memcpy(&D2, &D, sizeof D);
  D2.elems[3].node_j = 999;
  expect_refused(&D2, RTHS_E_FE_NODE, "fe.elements.node_j", 3);
  /* a zeroLength element of non-zero length */
  memcpy(&D2, &D, sizeof D);
  for (uint32_t e = 0; e < ne; ++e)
    if (D2.elems[e].d.type == RTHS_FE_ZERO_LENGTH) {
      D2.xy[2 * D2.elems[e].node_j] += 0.5;
      expect_refused(&D2, RTHS_E_FE_ELEM_GEOM, "fe.elements", (int32_t)e);
      break;
    }
  /* an element whose initial stiffness overflows (found by fuzz_fe_model) */
  memcpy(&D2, &D, sizeof D);
  for (uint32_t e = 0; e < ne; ++e)
    if (D2.elems[e].d.type == RTHS_FE_ELASTIC_BEAM) {
      D2.elems[e].d.E = 1e300;
      D2.elems[e].d.A = 1e300;
      expect_refused(&D2, RTHS_E_NONFINITE, "fe.elements", (int32_t)e);
      break;
    }
  /* a fiber section with no fibers, used by a dispBeamColumn */
  memcpy(&D2, &D, sizeof D);
  D2.n_secs = 1;
  D2.secs[0] = (rths_fe_sec_desc){0, 0, 0, 0};
  expect_refused(&D2, RTHS_E_SEC_FIBERS, "fe.sections.parts", 0);
  /* over capacity */
  memcpy(&D2, &D, sizeof D);
  D2.n_elems = RTHS_FE_MAX_ELEMS + 1;
  expect_refused(&D2, RTHS_E_CAPACITY, "fe.elements", RTHS_FE_MAX_ELEMS + 1);
  memcpy(&D2, &D, sizeof D);
  D2.n_nodes = RTHS_FE_MAX_NODES + 1;
  expect_refused(&D2, RTHS_E_CAPACITY, "fe.nodes", RTHS_FE_MAX_NODES + 1);
  /* constraints: cycle, twice, on a fixed DOF, unknown node */
  memcpy(&D2, &D, sizeof D);
  D2.mpc[D2.n_mpc++] = (rths_fe_mpc){RTHS_FE_MPC_EQUAL_DOF, 4, 5, 1};
  D2.mpc[D2.n_mpc++] = (rths_fe_mpc){RTHS_FE_MPC_EQUAL_DOF, 5, 4, 1};
  {
    const rths_status s = rths_fe_prepare(&M, &D2, &err);
    assert_int_equal(s, RTHS_E_FE_CONSTRAINT);
    assert_non_null(strstr(err.field, "fe.constraints"));
  }
  memcpy(&D2, &D, sizeof D);
  D2.mpc[D2.n_mpc++] = D2.mpc[0];
  expect_refused(&D2, RTHS_E_FE_CONSTRAINT, "fe.constraints.constrained", (int32_t)D2.n_mpc - 1);
  memcpy(&D2, &D, sizeof D);
  D2.mpc[D2.n_mpc++] = (rths_fe_mpc){RTHS_FE_MPC_EQUAL_DOF, 4, 0, 1}; /* node 0 is fixed */
  expect_refused(&D2, RTHS_E_FE_CONSTRAINT, "fe.constraints.dofs", (int32_t)D2.n_mpc - 1);
  memcpy(&D2, &D, sizeof D);
  D2.mpc[0].retained = 5000;
  expect_refused(&D2, RTHS_E_FE_NODE, "fe.constraints.retained", 0);
  /* rigid diaphragm across heights */
  memcpy(&D2, &D, sizeof D);
  D2.mpc[D2.n_mpc++] = (rths_fe_mpc){RTHS_FE_MPC_RIGID_DIAPHRAGM, 3, 6, 0};
  expect_refused(&D2, RTHS_E_FE_CONSTRAINT, "fe.constraints.constrained", (int32_t)D2.n_mpc - 1);
  /* masses, materials, damping, loads, recorders, actuators */
  memcpy(&D2, &D, sizeof D);
  D2.mass[3 * 4] = -1.0;
  expect_refused(&D2, RTHS_E_FE_MASS, "fe.nodes.mass", 4);
  memcpy(&D2, &D, sizeof D);
  D2.mats[0].type = 99;
  expect_refused(&D2, RTHS_E_MAT_TYPE, "fe.materials", 0);
  memcpy(&D2, &D, sizeof D);
  D2.mats[0].p[2] = 1.5; /* Steel01 b */
  expect_refused(&D2, RTHS_E_MAT_PARAM, "fe.materials", 0);
  memcpy(&D2, &D, sizeof D);
  D2.beta_k_init = -1.0;
  expect_refused(&D2, RTHS_E_FE_DAMPING, "fe.damping.beta_k_init", -1);
  memcpy(&D2, &D, sizeof D);
  D2.series[0].count = D2.n_samples + 1;
  expect_refused(&D2, RTHS_E_FE_LOAD, "fe.time_series", 0);
  memcpy(&D2, &D, sizeof D);
  D2.excite[0].series = 3;
  expect_refused(&D2, RTHS_E_FE_LOAD, "fe.excitation.series", 0);
  memcpy(&D2, &D, sizeof D);
  D2.rec[0] = (rths_fe_recorder){RTHS_FE_REC_SECTION_FORCE, 0, 0, 0}; /* elastic beam */
  expect_refused(&D2, RTHS_E_FE_RECORDER, "fe.recorders.element", 0);
  memcpy(&D2, &D, sizeof D);
  D2.n_act = 1;
  D2.act[0].n_terms = 1;
  D2.act[0].node[0] = 0; /* fixed base node */
  D2.act[0].comp[0] = 0;
  D2.act[0].w[0] = 1.0;
  expect_refused(&D2, RTHS_E_FE_ACTUATOR, "fe.actuators.dofs", 0);
  memcpy(&D2, &D, sizeof D);
  D2.n_act = 1;
  D2.act[0].n_terms = 1;
  D2.act[0].node[0] = 4;
  D2.act[0].w[0] = 1.0;
  D2.act[0].force_scale = 0.0;
  expect_refused(&D2, RTHS_E_FE_ACTUATOR, "fe.actuators.force_scale", 0);
  memcpy(&D2, &D, sizeof D);
  D2.xy[7] = NAN;
  expect_refused(&D2, RTHS_E_NONFINITE, "fe.nodes.coords", 3);
  /* everything fixed: no equation */
  memcpy(&D2, &D, sizeof D);
  for (uint32_t i = 0; i < D2.n_nodes; ++i) D2.fix[i] = 7;
  D2.n_mpc = 0;
  expect_refused(&D2, RTHS_E_SIZE, "fe.nodes.fix", -1);
}

/* a free node with neither mass nor element: the integration matrix is singular */
static void test_singular_factor_named(void **st) {
  (void)st;
  frame(&D, 2, 1, 0, 0, 0);
  const uint32_t lone = add_node(&D, 50.0, 50.0, 0, 0.0, 0.0);
  rths_fe_error err;
  assert_ok(rths_fe_prepare(&M, &D, &err));
  const rths_exec_fe_config c = config(RTHS_INT_KR_ALPHA, 0.01, 0.8, RTHS_INT_SP_DISP, 0);
  uint32_t bad = UINT32_MAX;
  assert_int_equal(rths_exec_fe_prepare(&X, &M, &SP, &DN, &c, &bad), RTHS_E_FE_SINGULAR);
  /* the failing equation is one of the lone node's */
  int found = 0;
  for (uint32_t k = 0; k < 3; ++k) found |= (M.eq[3 * lone + k] == (int32_t)bad);
  assert_true(found);
}

/* ---- dense and sparse paths agree ----------------------------------------------------- */

#define STEPS 1000
static double ya[STEPS], yb[STEPS];

/* Dense and sparse round differently (an inverse against a triangular solve).  A frame
 * whose stiff hinge rotations are not damped numerically (rho_inf = 1: CR, KR / MKR at 1)
 * amplifies rounding at every yield event: on the 3 x 2 hinged frame of tests/fe/frames.py, a change
 * of 8e-16 in the record changes the roof history by ~1e-2 of its peak at rho = 1 and by
 * ~4e-13 at rho = 0.9 (measured; this frame is more sensitive still: 2.5e-2 at 0.9).  So the
 * rho = 1 schemes are compared on the elastic
 * frame, the others on the hinged one.  Explicit Newmark needs Omega <= 2: the hinge
 * rotation (k = 1.4e9 N m, J = 5 kg m^2, omega = 1.7e4 rad/s) sets dt = 1e-4 s. */
static void test_dense_sparse_same_trajectory(void **st) {
  (void)st;
  rths_fe_error err;
  const struct {
    rths_int_kind k;
    double rho, dt;
    int hinges;
  } cases[] = {{RTHS_INT_CR, 1, 0.01, 0},           {RTHS_INT_KR_ALPHA, 1.0, 0.01, 0},
               {RTHS_INT_MKR_ALPHA, 1.0, 0.01, 0},  {RTHS_INT_KR_ALPHA, 0.5, 0.01, 1},
               {RTHS_INT_KR_ALPHA, 0.7, 0.01, 1},   {RTHS_INT_MKR_ALPHA, 0.75, 0.01, 1},
               {RTHS_INT_MKR_ALPHA, 0.0, 0.01, 1},  {RTHS_INT_NEWMARK_EXPLICIT, 0, 1e-4, 1}};
  for (size_t q = 0; q < sizeof cases / sizeof cases[0]; ++q) {
    frame(&D, 3, 2, cases[q].hinges, 0, 0);
    assert_ok(rths_fe_prepare(&M, &D, &err));
    rths_exec_fe_config c = config(cases[q].k, cases[q].dt, cases[q].rho, RTHS_INT_SP_FORCE,
                                   RTHS_EXEC_FE_DENSE);
    assert_ok(rths_exec_fe_prepare(&X, &M, &SP, &DN, &c, NULL));
    assert_int_equal(X.rep.solver, RTHS_EXEC_FE_DENSE);
    const double peak = run(&X, STEPS, NULL, ya);
    c.solver = RTHS_EXEC_FE_SPARSE;
    assert_ok(rths_exec_fe_prepare(&X, &M, &SP, &DN, &c, NULL));
    assert_int_equal(X.rep.solver, RTHS_EXEC_FE_SPARSE);
    (void)run(&X, STEPS, NULL, yb);
    const double e = maxdiff(ya, yb, STEPS);
    print_message("kind %d rho %.2f %s: roof peak %.4e m, dense vs sparse %.2e of peak\n",
                  cases[q].k, cases[q].rho, cases[q].hinges ? "hinged" : "elastic", peak, e / peak);
    assert_true(peak > 1e-3);
    assert_true(e <= TOL_PATHS * peak);
  }
  /* the automatic choice on this small model: predicted costs reported */
  rths_exec_fe_config c = config(RTHS_INT_KR_ALPHA, 0.01, 0.8, RTHS_INT_SP_FORCE, RTHS_EXEC_FE_AUTO);
  assert_ok(rths_exec_fe_prepare(&X, &M, &SP, &DN, &c, NULL));
  print_message("auto: %s (dense %.2f us, sparse %.2f us predicted)\n", X.rep.why, X.rep.dense_us,
                X.rep.sparse_us);
  assert_true(X.rep.dense_us > 0.0 && X.rep.sparse_us > 0.0);
  assert_int_equal(X.rep.solver, X.rep.dense_us < X.rep.sparse_us ? RTHS_EXEC_FE_DENSE : RTHS_EXEC_FE_SPARSE);
  /* displacement weighting is sparse only */
  c.weighting = RTHS_INT_SP_DISP;
  c.solver = RTHS_EXEC_FE_DENSE;
  assert_int_equal(rths_exec_fe_prepare(&X, &M, &SP, &DN, &c, NULL), RTHS_E_CAPACITY);
  c.kind = RTHS_INT_CR;
  c.solver = RTHS_EXEC_FE_SPARSE;
  assert_int_equal(rths_exec_fe_prepare(&X, &M, &SP, &DN, &c, NULL), RTHS_E_INT_KIND);
}

/* ---- experimental element = the same spring in the model ---------------------------- */

static void test_actuator_equals_model_spring(void **st) {
  (void)st;
  const double k = 4e6;
  for (uint32_t w = RTHS_INT_SP_FORCE; w <= RTHS_INT_SP_DISP; ++w) {
    /* A: an Elastic zeroLength spring from floor-1 node 2 (ux) to a fixed twin node */
    frame(&D, 2, 1, 0, 0, 0);
    const uint32_t twin = add_node(&D, D.xy[2 * 2], D.xy[2 * 2 + 1], 7, 0.0, 0.0); /* at node 2 */
    D.mats[1].type = RTHS_MAT_ELASTIC;
    D.mats[1].p[0] = k;
    D.n_mats = 2;
    add_zl(&D, twin, 2, 1, 1);
    rths_fe_error err;
    assert_ok(rths_fe_prepare(&M, &D, &err));
    rths_exec_fe_config c = config(RTHS_INT_KR_ALPHA, 0.01, 0.7, w, RTHS_EXEC_FE_SPARSE);
    assert_ok(rths_exec_fe_prepare(&X, &M, &SP, &DN, &c, NULL));
    const double peak = run(&X, STEPS, NULL, ya);
    /* B: the same spring as a virtual specimen on an actuator at node 2 ux (k_est = k in
     * the integration parameters, as the element's initial stiffness is in A's) */
    frame(&D2, 2, 1, 0, 0, 0);
    D2.n_act = 1;
    D2.act[0].n_terms = 1;
    D2.act[0].node[0] = 2;
    D2.act[0].comp[0] = 0;
    D2.act[0].w[0] = 1.0;
    D2.act[0].k_est = k;
    assert_ok(rths_fe_prepare(&M2, &D2, &err));
    assert_ok(rths_exec_fe_prepare(&X, &M2, &SP, &DN, &c, NULL));
    const double ks[1] = {k};
    (void)run(&X, STEPS, ks, yb);
    const double e = maxdiff(ya, yb, STEPS);
    print_message("weighting %u: model spring vs virtual specimen %.2e of peak %.3e\n", w,
                  e / peak, peak);
    assert_true(e <= TOL_SAME * 10 * peak);
  }
}

/* ---- constraint chains, merged linear elements ------------------------------------------ */

static void test_chains_and_merging(void **st) {
  (void)st;
  rths_fe_error err;
  const rths_exec_fe_config c = config(RTHS_INT_KR_ALPHA, 0.01, 0.8, RTHS_INT_SP_DISP, 0);
  /* rigid floors + beam-end hinges: hinge -> column node -> floor master (a chain) vs the
   * same constraints without the chain */
  frame(&D, 3, 2, 1, 1, 0);
  assert_ok(rths_fe_prepare(&M, &D, &err));
  assert_ok(rths_exec_fe_prepare(&X, &M, &SP, &DN, &c, NULL));
  const double peak = run(&X, STEPS, NULL, ya);
  frame(&D2, 3, 2, 1, 1, 1);
  assert_ok(rths_fe_prepare(&M2, &D2, &err));
  assert_int_equal(M2.n_eq, M.n_eq);
  assert_ok(rths_exec_fe_prepare(&X, &M2, &SP, &DN, &c, NULL));
  (void)run(&X, STEPS, NULL, yb);
  print_message("chained vs unchained constraints: %.2e of peak\n", maxdiff(ya, yb, STEPS) / peak);
  assert_true(maxdiff(ya, yb, STEPS) <= TOL_SAME * peak);
  /* every element looped (a force recorder on each) vs elastic beams in K_lin (the sums
   * of large cancelling element forces round differently: rho = 0.5 damps the stiff
   * hinge rotations that would amplify it, see test_dense_sparse_same_trajectory) */
  frame(&D, 3, 2, 1, 0, 0);
  assert_ok(rths_fe_prepare(&M, &D, &err));
  assert_true(M.n_nl < M.n_elems);
  const rths_exec_fe_config c5 = config(RTHS_INT_KR_ALPHA, 0.01, 0.5, RTHS_INT_SP_DISP, 0);
  assert_ok(rths_exec_fe_prepare(&X, &M, &SP, &DN, &c5, NULL));
  const double p2 = run(&X, STEPS, NULL, ya);
  memcpy(&D2, &D, sizeof D);
  for (uint32_t e = 0; e < D2.n_elems && D2.n_rec < RTHS_FE_MAX_RECORDERS; ++e)
    D2.rec[D2.n_rec++] = (rths_fe_recorder){RTHS_FE_REC_ELEM_FORCE, e, 0, 0};
  assert_ok(rths_fe_prepare(&M2, &D2, &err));
  assert_true(M2.n_nl > M.n_nl);
  assert_ok(rths_exec_fe_prepare(&X, &M2, &SP, &DN, &c5, NULL));
  (void)run(&X, STEPS, NULL, yb);
  print_message("merged vs looped elastic beams: %.2e of peak\n", maxdiff(ya, yb, STEPS) / p2);
  assert_true(maxdiff(ya, yb, STEPS) <= TOL_SAME * p2);
}

/* ---- no heap in the step ------------------------------------------------------------------ */

/* ---- v^T C v from the per-step parts = the assembled Rayleigh C ------------------------ */

static double csr_quad_ref(const rths_la_csr *A, const double *v) {
  double p = 0.0;
  for (uint32_t i = 0; i < A->n; ++i)
    for (uint32_t q = A->ptr[i]; q < A->ptr[i + 1]; ++q) p += v[i] * A->val[q] * v[A->ind[q]];
  return p;
}

static void test_damping_power(void **st) {
  (void)st;
  static double v[RTHS_SP_MAX_N];
  const double coef[][2] = {{0.2, 2e-3}, {0.0, 2e-3}, {0.35, 0.0}, {0.0, 0.0}};
  for (size_t c = 0; c < sizeof coef / sizeof coef[0]; ++c) {
    rths_fe_error err;
    frame(&D, 4, 3, 1, 0, 0); /* elastic beams (K_lin_r) and Steel01 hinges */
    D.alpha_m = coef[c][0];
    D.beta_k_init = coef[c][1];
    for (uint32_t e = 0; e < D.n_elems; ++e) /* half the hinges -doRayleigh 1: K_nl_r too */
      if (D.elems[e].d.type == RTHS_FE_ZERO_LENGTH && (e & 1u)) D.elems[e].d.flags |= RTHS_FE_DO_RAYLEIGH;
    assert_ok(rths_fe_prepare(&M, &D, &err));
    assert_true(M.n_rayleigh_nl > 0);
    const rths_la_csr C = rths_fe_C(&M); /* built at prepare: alphaM M + betaK K0 */
    uint32_t r = 12345u;
    for (uint32_t i = 0; i < M.n_eq; ++i) {
      r = r * 1103515245u + 12345u;
      v[i] = ((double)(r >> 8) / 16777216.0 - 0.5) * 0.4; /* m/s */
    }
    const double want = csr_quad_ref(&C, v), got = rths_fe_damping_power(&M, v);
    print_message("alphaM %.2f betaK %.0e: v^T C v %.6e W, from the parts %.6e W\n", coef[c][0],
                  coef[c][1], want, got);
    if (coef[c][0] == 0.0 && coef[c][1] == 0.0) {
      assert_true(got == 0.0);
      continue;
    }
    assert_true(want > 0.0); /* C is positive semi-definite, v random */
    assert_true(fabs(got - want) <= TOL_SAME * want);
  }
  assert_true(rths_fe_damping_power(NULL, v) == 0.0);
}

static void test_step_no_heap(void **st) {
  (void)st;
  frame(&D, 3, 2, 1, 0, 0);
  /* add a fiber dispBeamColumn: Steel02 rectangle */
  D.mats[D.n_mats] = (rths_mat_desc){RTHS_MAT_STEEL02, 0, {345e6, 200e9, 0.01}};
  rths_mat_defaults(&D.mats[D.n_mats], 3);
  const uint32_t steel = D.n_mats++;
  D.secs[0] = (rths_fe_sec_desc){0, 1, 0, 0};
  D.parts[0] = (rths_fe_sec_part){RTHS_FE_PART_RECT, steel, 8, 1, 0.0, {-0.2, -0.1, 0.2, 0.1}};
  D.n_secs = 1;
  D.n_parts = 1;
  D.elems[0].d.type = RTHS_FE_DISP_BEAM;
  D.elems[0].d.integ = RTHS_FE_INTEG_LEGENDRE;
  D.elems[0].d.n_ip = 3;
  D.elems[0].d.sec = 0;
  D.n_act = 1;
  D.act[0].n_terms = 2;
  D.act[0].node[0] = 4;
  D.act[0].node[1] = 7;
  D.act[0].w[0] = 1.0;
  D.act[0].w[1] = -1.0;
  rths_fe_error err;
  assert_ok(rths_fe_prepare(&M, &D, &err));
  const rths_exec_fe_config c = config(RTHS_INT_KR_ALPHA, 0.01, 0.8, RTHS_INT_SP_DISP, 0);
  assert_ok(rths_exec_fe_prepare(&X, &M, &SP, &DN, &c, NULL));
  double d[RTHS_MAX_ACT], f[RTHS_MAX_ACT] = {0}, rec[RTHS_FE_MAX_RECORDERS];
  assert_ok(rths_exec_fe_start(&X, f));
  alloc_hook_start();
  for (int s = 0; s < 1000; ++s) {
    assert_ok(rths_exec_fe_predict(&X, d));
    f[0] = 1e5 * d[0];
    assert_ok(rths_exec_fe_correct(&X, f));
    rths_exec_fe_record(&X, rec);
  }
  assert_int_equal(alloc_hook_stop(), 0);
}

/* the compact hinge path (fe_model.c hinge_trial) against the general element path on the
 * same frame: every recorder of every step and the committed states bit for bit */
#define HSTEPS 1500
static double rec_fast[HSTEPS][4], rec_gen[HSTEPS][4];
static void run_hinge_frame(rths_fe_model *m, int general, double (*out)[4]) {
  rths_fe_error err;
  assert_ok(rths_fe_prepare(m, &D, &err));
  assert_true(m->n_fast > 0);
  if (general)
    for (uint32_t p = 0; p < m->n_nl; ++p) m->hinge[p].fast = 0;
  rths_exec_fe_config c = config(RTHS_INT_KR_ALPHA, 1.0 / 1024.0, 0.8, RTHS_INT_SP_DISP,
                                 RTHS_EXEC_FE_SPARSE);
  assert_ok(rths_exec_fe_prepare(&X, m, &SP, NULL, &c, NULL));
  double d[RTHS_MAX_ACT], f[RTHS_MAX_ACT] = {0}, rec[RTHS_FE_MAX_RECORDERS];
  assert_ok(rths_exec_fe_start(&X, f));
  for (uint32_t s = 0; s < HSTEPS; ++s) {
    assert_ok(rths_exec_fe_predict(&X, d));
    assert_ok(rths_exec_fe_correct(&X, f));
    rths_exec_fe_record(&X, rec);
    memcpy(out[s], rec, sizeof out[s]);
  }
}

static void test_fast_hinges_bit_identical(void **st) {
  (void)st;
  const uint32_t hinges = fe_frame_build(&D, 4, 3, 2);
  assert_int_equal(hinges, 12);
  /* recorders: roof ux (fe_frame), a hinge's moment, rotation and global force */
  uint32_t hz = 0;
  while (D.elems[hz].d.type != RTHS_FE_ZERO_LENGTH) ++hz;
  D.rec[1] = (rths_fe_recorder){RTHS_FE_REC_ELEM_BASIC, hz, 0, 0};
  D.rec[2] = (rths_fe_recorder){RTHS_FE_REC_ELEM_DEF, hz, 0, 0};
  D.rec[3] = (rths_fe_recorder){RTHS_FE_REC_ELEM_FORCE, hz, 5, 0};
  D.n_rec = 4;
  run_hinge_frame(&M, 0, rec_fast);
  run_hinge_frame(&M2, 1, rec_gen);
  assert_int_equal(M.n_fast, hinges);
  assert_memory_equal(rec_fast, rec_gen, sizeof rec_fast);
  /* it yielded: the hinge moment reached My */
  double mmax = 0.0;
  for (uint32_t s = 0; s < HSTEPS; ++s) mmax = fmax(mmax, fabs(rec_fast[s][1]));
  assert_true(mmax >= 0.999 * D.mats[0].p[RTHS_MAT_S01_FY]);
  /* committed states of every hinge, field by field */
  for (uint32_t p = 0; p < M.n_nl; ++p) {
    const rths_fe_elem_state *a = &M.st[M.cur][p], *b = &M2.st[M2.cur][p];
    assert_memory_equal(a->ue, b->ue, sizeof a->ue);
    assert_memory_equal(a->v, b->v, sizeof a->v);
    assert_memory_equal(a->q, b->q, sizeof a->q);
    assert_memory_equal(M.fe[M.cur][p], M2.fe[M2.cur][p], sizeof M.fe[0][0]);
    const rths_mat_state *x = a->slot, *y = b->slot;
    assert_true(x->strain == y->strain && x->strain_rate == y->strain_rate &&
                x->stress == y->stress && x->tangent == y->tangent);
    assert_memory_equal(&x->h.s01, &y->h.s01, 4 * sizeof(double) + sizeof(int32_t));
  }
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_bad_descriptions_named),
      cmocka_unit_test(test_singular_factor_named),
      cmocka_unit_test(test_dense_sparse_same_trajectory),
      cmocka_unit_test(test_actuator_equals_model_spring),
      cmocka_unit_test(test_chains_and_merging),
      cmocka_unit_test(test_fast_hinges_bit_identical),
      cmocka_unit_test(test_damping_power),
      cmocka_unit_test(test_step_no_heap),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
