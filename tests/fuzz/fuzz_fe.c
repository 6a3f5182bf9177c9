/* fuzz_fe.c -- target: FE material, fiber-section and frame-element validation, and short
 * trial paths of what validates.
 *
 * Byte layout: mode byte (0: material, 1: element), then per mode:
 *   material: type selector, parameter mode (0, 1 sane; 2 sane + one nasty; 3 any),
 *             parameters, then the strain path;
 *   element:  type, transformation, integration, point count, direction/flag bytes, two
 *             materials (as above), a section patch (sane or nasty), node coordinates
 *             (sane or nasty), element scalars, then the displacement path.
 * Invariants:
 *   - validate / prepare return one of their documented codes and set *why on failure;
 *   - rths_mat_init agrees with rths_mat_validate;
 *   - for an accepted material or element and a finite path, a trial returns RTHS_OK with
 *     finite outputs, or a documented failure that leaves the trial at the committed state;
 *   - a trial repeated from the same committed state gives the same bits. */
#include <string.h>
#include "fuzz_util.h"
#include "rths/fe_elem.h"

static int mat_code_ok(rths_status s) {
  return s == RTHS_OK || s == RTHS_E_NULL || s == RTHS_E_MAT_TYPE || s == RTHS_E_NONFINITE ||
         s == RTHS_E_MAT_PARAM;
}

static int elem_code_ok(rths_status s) {
  return s == RTHS_OK || s == RTHS_E_NULL || s == RTHS_E_NONFINITE || s == RTHS_E_FE_ELEM_TYPE ||
         s == RTHS_E_FE_ELEM_TRANSF || s == RTHS_E_FE_ELEM_PARAM || s == RTHS_E_FE_ELEM_GEOM ||
         s == RTHS_E_FE_ELEM_MAT || s == RTHS_E_FE_ELEM_SOLVE || s == RTHS_E_CAPACITY;
}

static int trial_code_ok(rths_status s) {
  return s == RTHS_OK || s == RTHS_E_MAT_SOLVE || s == RTHS_E_NONFINITE ||
         s == RTHS_E_FE_ELEM_SOLVE || s == RTHS_E_FE_ELEM_GEOM || s == RTHS_E_MODEL_ELEM_SOLVE;
}

/* parameters inside the physical range of each type (fe_mat.h bounds), in SI units */
static void sane_mat(fz_reader *r, uint32_t type, double *p) {
  switch (type) {
    case RTHS_MAT_ELASTIC:
      p[0] = fz_f64_log(r, 1e6, 3e11);
      p[1] = fz_f64_in(r, 0.0, 1e6);
      break;
    case RTHS_MAT_ELASTIC_PP:
      p[0] = fz_f64_log(r, 1e6, 3e11);
      p[1] = fz_f64_log(r, 1e-4, 1e-2);
      p[2] = -fz_f64_log(r, 1e-4, 1e-2);
      p[3] = fz_f64_in(r, -1e-3, 1e-3);
      break;
    case RTHS_MAT_STEEL01:
    case RTHS_MAT_STEEL02: {
      p[0] = fz_f64_log(r, 1e5, 1e9);
      p[1] = p[0] / fz_f64_log(r, 1e-4, 1e-2);
      p[2] = fz_f64_in(r, 0.0, 0.2);
      if (type == RTHS_MAT_STEEL01) {
        p[3] = fz_f64_in(r, 0.0, 0.1);
        p[4] = fz_f64_in(r, 0.5, 5.0);
        p[5] = fz_f64_in(r, 0.0, 0.1);
        p[6] = fz_f64_in(r, 0.5, 5.0);
      } else {
        p[3] = fz_f64_in(r, 5.0, 25.0);
        p[4] = fz_f64_in(r, 0.0, 0.95);
        p[5] = fz_f64_in(r, 0.01, 0.5);
        p[6] = fz_f64_in(r, 0.0, 0.1);
        p[7] = fz_f64_in(r, 0.5, 5.0);
        p[8] = fz_f64_in(r, 0.0, 0.1);
        p[9] = fz_f64_in(r, 0.5, 5.0);
        p[10] = fz_f64_in(r, -0.5, 0.5) * p[0];
      }
      break;
    }
    case RTHS_MAT_CONCRETE01:
      p[0] = -fz_f64_log(r, 1e6, 1e8);
      p[1] = -fz_f64_log(r, 1e-3, 5e-3);
      p[2] = p[0] * fz_f64_in(r, 0.0, 1.0);
      p[3] = p[1] * fz_f64_in(r, 1.01, 10.0);
      break;
    case RTHS_MAT_HYSTERETIC:
    case RTHS_MAT_HYSTERETIC2: {
      const int three = (type == RTHS_MAT_HYSTERETIC);
      const int np = three ? 3 : 2;
      double *q = p;
      for (int side = 0; side < 2; ++side) {
        const double sg = side ? -1.0 : 1.0;
        double e = 0.0;
        for (int k = 0; k < np; ++k) {
          e += fz_f64_log(r, 1e-4, 1e-2);
          q[2 * k] = sg * fz_f64_log(r, 1.0, 1e6) * (k == 0 ? 1.0 : fz_f64_in(r, 0.2, 2.0));
          q[2 * k + 1] = sg * e;
        }
        q += 2 * np;
      }
      q[0] = fz_f64_in(r, 0.0, 1.0);
      q[1] = fz_f64_in(r, 0.0, 1.0);
      q[2] = fz_f64_in(r, 0.0, 0.1);
      q[3] = fz_f64_in(r, 0.0, 0.1);
      q[4] = fz_f64_in(r, 0.0, 1.0);
      break;
    }
    case RTHS_MAT_BOUCWEN: {
      p[0] = fz_f64_in(r, 0.0, 1.0);
      p[1] = fz_f64_log(r, 1e3, 1e9);
      p[2] = fz_f64_in(r, 1.0, 5.0);
      const double zu = fz_f64_log(r, 1e-4, 1e-2), sum = 1.0 / pow(zu, p[2]);
      const double frac = fz_f64_in(r, 0.1, 0.9);
      p[3] = frac * sum;
      p[4] = sum - p[3];
      p[5] = 1.0;
      p[6] = p[7] = p[8] = 0.0;
      p[9] = 1e-12;
      p[10] = 50.0;
      break;
    }
    case RTHS_MAT_SAWS: {
      const double d[10] = {22241.1, 2579.97, 0.096774, 1544600.0, 0.067, -0.132, 1.164, 0.012, 0.75, 1.10};
      for (int k = 0; k < 10; ++k) p[k] = d[k] * fz_f64_in(r, 0.8, 1.2);
      if (p[8] > 1.0) p[8] = 1.0;
      break;
    }
    case RTHS_MAT_VISCOUS:
      p[0] = fz_f64_in(r, 0.0, 1e6);
      p[1] = fz_f64_in(r, 0.2, 1.5);
      p[2] = 1e-11;
      break;
    case RTHS_MAT_MAXWELL:
      p[0] = fz_f64_log(r, 1e3, 1e9);
      p[1] = fz_f64_log(r, 1e2, 1e7);
      p[2] = fz_f64_in(r, 0.2, 1.0);
      p[3] = (double)(fz_u8(r) % 9u);
      break;
    default:
      for (int k = 0; k < RTHS_MAT_MAX_PARAMS; ++k) p[k] = fz_f64_in(r, -10.0, 10.0);
      break;
  }
}

static void read_mat(fz_reader *r, rths_mat_desc *d, int *sane) {
  memset(d, 0, sizeof *d);
  d->type = fz_u8(r) % 13u; /* 0 and 12 unknown */
  const uint8_t pm = fz_u8(r) % 4u;
  if (pm < 3) {
    sane_mat(r, d->type, d->p);
    if (pm == 2) {
      const uint32_t k = fz_u8(r) % RTHS_MAT_MAX_PARAMS;
      d->p[k] = fz_f64_any(r, 0.0, 2.0 * fabs(d->p[k]) + 1.0);
    }
  } else {
    for (int k = 0; k < RTHS_MAT_MAX_PARAMS; ++k) d->p[k] = fz_f64_any(r, 0.0, 1e4);
  }
  *sane = pm < 2;
}

static void fuzz_material(fz_reader *r) {
  rths_mat_desc d;
  int sane;
  read_mat(r, &d, &sane);
  const char *why = NULL;
  const rths_status sv = rths_mat_validate(&d, &why);
  FZ_CHECK(mat_code_ok(sv), "validate code %d", (int)sv);
  FZ_CHECK(sv == RTHS_OK || why != NULL, "failure without a message (code %d)", (int)sv);
  rths_mat_state c, t, t2;
  const rths_status si = rths_mat_init(&d, &c);
  FZ_CHECK(si == sv, "validate %d but init %d", (int)sv, (int)si);
  if (si != RTHS_OK) return;
  (void)rths_mat_initial_tangent(&d);
  (void)rths_mat_initial_damp_tangent(&d);
  const uint32_t steps = 1u + fz_u8(r) % 64u;
  /* strains scaled to the material: a few yield strains (or 0.2 m for springs) */
  double e = 0.0;
  for (uint32_t s = 0; s < steps; ++s) {
    const uint8_t how = fz_u8(r);
    if (how & 1u) e = fz_f64_in(r, -0.05, 0.05);
    else e += fz_f64_in(r, -0.002, 0.002);
    const double rate = fz_f64_in(r, -2.0, 2.0), dt = fz_f64_log(r, 1e-5, 1e-2);
    double sg, k, sg2, k2;
    const rths_status st = rths_mat_trial(&d, &c, &t, e, rate, dt, &sg, &k);
#ifdef FE_TRACE
    fprintf(stderr, "step %u e %.17g -> %d s %.17g k %.17g commit %d\n", s, e, (int)st, sg, k, !(how & 4u));
#endif
    FZ_CHECK(trial_code_ok(st), "type %u: trial code %d", d.type, (int)st);
    /* BoucWen: K2 of fuzz_element.c (backward Euler without a root for huge steps);
     * Hysteretic: with damage that shrinks rotMax below the current strain (energyA < 0
     * for non-monotone backbones) OpenSees' own formulas give 0/0 -- measured: OpenSees
     * returns NaN on the same history; the firmware refuses the trial (RTHS_E_NONFINITE)
     * and keeps the committed state, checked below */
    const int nonfinite_possible = d.type == RTHS_MAT_BOUCWEN ||
                                   (d.type == RTHS_MAT_HYSTERETIC || d.type == RTHS_MAT_HYSTERETIC2);
    if (sane && !(nonfinite_possible && st == RTHS_E_NONFINITE) && d.type != RTHS_MAT_BOUCWEN)
      FZ_CHECK(st == RTHS_OK || st == RTHS_E_MAT_SOLVE,
               "type %u: sane trial gave %d at strain %.17g (committed %.17g)\n  p = %.17g %.17g %.17g "
               "%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g",
               d.type, (int)st, e, c.strain, d.p[0], d.p[1], d.p[2], d.p[3], d.p[4], d.p[5], d.p[6],
               d.p[7], d.p[8], d.p[9], d.p[10], d.p[11], d.p[12], d.p[13], d.p[14], d.p[15], d.p[16]);
    if (st != RTHS_OK) {
      FZ_CHECK(memcmp(&t, &c, sizeof t) == 0, "failed trial did not restore the committed state");
      continue;
    }
    FZ_CHECK(isfinite(sg) && isfinite(k), "type %u: non-finite output", d.type);
    if (how & 2u) {
      const rths_status st2 = rths_mat_trial(&d, &c, &t2, e, rate, dt, &sg2, &k2);
      FZ_CHECK(st2 == st && memcmp(&t, &t2, sizeof t) == 0 && memcmp(&sg, &sg2, sizeof sg) == 0,
               "repeated material trial differs");
    }
    if (!(how & 4u)) rths_mat_commit(&c, &t);
  }
}

static rths_sec_fiber g_fib[RTHS_SEC_MAX_FIBERS];
static rths_mat_state g_pc[RTHS_FE_MAX_IP * (RTHS_SEC_MAX_FIBERS + 1)];
static rths_mat_state g_pt[RTHS_FE_MAX_IP * (RTHS_SEC_MAX_FIBERS + 1)];

static void fuzz_element(fz_reader *r) {
  rths_fe_elem_desc d;
  memset(&d, 0, sizeof d);
  d.type = fz_u8(r) % 8u; /* 0, 7 unknown */
  d.transf = fz_u8(r) % 5u;
  d.integ = fz_u8(r) % 4u;
  d.n_ip = fz_u8(r) % 13u;
  d.n_dir = fz_u8(r) % 5u;
  for (int k = 0; k < 3; ++k) {
    d.dir[k] = fz_u8(r) % 5u;
    d.mat[k] = fz_u8(r) % 3u; /* 2 = out of range */
  }
  d.flags = fz_u8(r) % 16u;
  d.max_iter = fz_u8(r) % 60u;
  d.sec = fz_u8(r) % 2u;
  rths_mat_desc m[2];
  int s0, s1;
  read_mat(r, &m[0], &s0);
  read_mat(r, &m[1], &s1);
  const int nasty = (fz_u8(r) & 3u) == 0;
  double xy[4], sc[6];
  for (int k = 0; k < 4; ++k) xy[k] = nasty ? fz_f64_any(r, 0.0, 10.0) : fz_f64_in(r, -10.0, 10.0);
  if ((fz_u8(r) & 3u) == 0) { xy[2] = xy[0]; xy[3] = xy[1]; } /* coincident nodes */
  for (int k = 0; k < 6; ++k) sc[k] = nasty ? fz_f64_any(r, 0.0, 1.0) : fz_f64_log(r, 1e-6, 1e11);
  d.A = sc[0];
  d.E = sc[1];
  d.I = sc[2];
  d.shear_dist = nasty ? sc[3] : fz_f64_in(r, 0.0, 1.0);
  d.tol = nasty ? sc[4] : ((fz_u8(r) & 1u) ? 0.0 : 1e-12);
  for (int k = 0; k < 4; ++k) d.orient[k] = nasty ? fz_f64_any(r, 0.0, 1.0) : fz_f64_in(r, -1.0, 1.0);
  /* a section: one rect patch of the first material, maybe a layer of the second */
  uint32_t nf = 0;
  const char *why = NULL;
  const uint32_t ny = fz_u8(r) % 12u, nz = fz_u8(r) % 3u;
  const double hh = nasty ? fz_f64_any(r, 0.0, 1.0) : fz_f64_in(r, 0.01, 1.0);
  rths_status sp = rths_sec_patch_rect(0, ny, nz, -hh / 2, -0.1, hh / 2, 0.1, g_fib,
                                       RTHS_SEC_MAX_FIBERS, &nf, &why);
  FZ_CHECK(sp == RTHS_OK || sp == RTHS_E_SEC_PARAM || sp == RTHS_E_NONFINITE || sp == RTHS_E_CAPACITY,
           "patch code %d", (int)sp);
  if (fz_u8(r) & 1u) {
    sp = rths_sec_layer_straight(1, fz_u8(r) % 5u, fz_f64_any(r, 1e-4, 1e-3), hh / 2, 0, -hh / 2, 0,
                                 g_fib, RTHS_SEC_MAX_FIBERS, &nf, &why);
    FZ_CHECK(sp == RTHS_OK || sp == RTHS_E_SEC_PARAM || sp == RTHS_E_NONFINITE || sp == RTHS_E_CAPACITY,
             "layer code %d", (int)sp);
  }
  rths_sec sec;
  memset(&sec, 0, sizeof sec);
  const rths_status ss = rths_sec_prepare(g_fib, nf, m, 2, 0, &sec, &why);
  FZ_CHECK(ss == RTHS_OK || ss == RTHS_E_SEC_FIBERS || ss == RTHS_E_SEC_PARAM || ss == RTHS_E_SEC_MAT ||
               ss == RTHS_E_NONFINITE || ss == RTHS_E_MAT_PARAM || ss == RTHS_E_MAT_TYPE,
           "section prepare code %d", (int)ss);
  rths_fe_elem e;
  why = NULL;
  const rths_status sv = rths_fe_elem_prepare(&d, xy, m, 2, &sec, ss == RTHS_OK ? 1u : 0u, &e, &why);
  FZ_CHECK(elem_code_ok(sv), "prepare code %d", (int)sv);
  FZ_CHECK(sv == RTHS_OK || why != NULL, "prepare failure without a message (code %d)", (int)sv);
  if (sv != RTHS_OK) return;
  const uint32_t n = rths_fe_elem_n_slots(&e);
  FZ_CHECK(n <= sizeof g_pc / sizeof g_pc[0], "slots %u over the bound", n);
  rths_fe_elem_state c, t, t2;
  FZ_CHECK(rths_fe_elem_bind(&e, &c, g_pc, n) == RTHS_OK, "bind");
  FZ_CHECK(rths_fe_elem_bind(&e, &t, g_pt, n) == RTHS_OK, "bind");
  rths_fe_elem_init(&e, &c);
  double ke[36];
  rths_fe_elem_initial_stiffness(&e, ke);
  rths_fe_elem_initial_damping(&e, ke);
  const uint32_t steps = 1u + fz_u8(r) % 16u;
  for (uint32_t s = 0; s < steps; ++s) {
    double u[6], v[6], f[6], f2[6];
    for (int k = 0; k < 6; ++k) {
      u[k] = fz_f64_in(r, -0.02, 0.02);
      v[k] = fz_f64_in(r, -0.5, 0.5);
    }
    const rths_status st = rths_fe_elem_trial(&e, &c, &t, u, v, 1e-3, f, ke);
    FZ_CHECK(trial_code_ok(st), "element type %u: trial code %d", d.type, (int)st);
    if (st != RTHS_OK) continue;
    FZ_CHECK(fz_finite_all(f, 6), "element type %u: non-finite force", d.type);
    if (s & 1u) {
      /* the repeat goes to a second trial state bound to the same trial slice */
      FZ_CHECK(rths_fe_elem_bind(&e, &t2, g_pt, n) == RTHS_OK, "bind");
      const rths_status st2 = rths_fe_elem_trial(&e, &c, &t2, u, v, 1e-3, f2, NULL);
      FZ_CHECK(st2 == st && memcmp(f, f2, sizeof f) == 0, "repeated element trial differs");
    }
    rths_fe_elem_commit(&e, &c, &t);
  }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  fz_reader r;
  fz_init(&r, data, size);
  if (fz_u8(&r) & 1u)
    fuzz_element(&r);
  else
    fuzz_material(&r);
  return 0;
}
