/* bench_fe_elements.c -- per-call cost of the FE materials and frame elements (trial +
 * commit, ns), and the state size of each element type.  Indicative only: run on a quiet
 * machine (`build/bench/bench_fe_elements`); prints one line per case:
 *   <name> <ns per call> <state bytes>
 * State bytes = sizeof(rths_fe_elem_state) + 2 x slots x sizeof(rths_mat_state) for an
 * element (committed + trial), sizeof(rths_mat_state) for a material. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include "rths/fe_elem.h"

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts); /* CPU time: less sensitive to a shared machine */
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static rths_mat_desc mat(uint32_t t, const double *p, int n) {
  rths_mat_desc d;
  memset(&d, 0, sizeof d);
  d.type = t;
  for (int i = 0; i < n; ++i) d.p[i] = p[i];
  return d;
}

static volatile double sink;

static void bench_mat(const char *name, const rths_mat_desc *d, double amp) {
  rths_mat_state c, t;
  if (rths_mat_init(d, &c) != RTHS_OK) return;
  enum { N = 400000, P = 4096 };
  static double ep[P], rp[P];
  for (int i = 0; i < P; ++i) {
    ep[i] = amp * sin(0.01 * i) * (1.0 + 0.5 * sin(0.001 * i));
    rp[i] = 0.1 * cos(0.01 * i);
  }
  double s = 0.0, k;
  const double t0 = now_s();
  for (int i = 0; i < N; ++i) {
    if (rths_mat_trial(d, &c, &t, ep[i % P], rp[i % P], 1.0 / 1024, &s, &k) != RTHS_OK) break;
    rths_mat_commit(&c, &t);
    sink += s;
  }
  printf("mat %-14s %8.1f ns %6zu B\n", name, (now_s() - t0) / N * 1e9, sizeof(rths_mat_state));
}

static rths_mat_state pc[4096], pt[4096];

static void bench_elem(const char *name, const rths_fe_elem_desc *d, const rths_mat_desc *m,
                       uint32_t nm, const rths_sec *s, double amp, int with_ke) {
  rths_fe_elem e;
  const char *why = NULL;
  const double xy[4] = {0.0, 0.0, 0.3, 3.5};
  const double xz[4] = {1.0, 1.0, 1.0, 1.0};
  const double *X = d->type == RTHS_FE_ZERO_LENGTH ? xz : xy;
  if (rths_fe_elem_prepare(d, X, m, nm, s, s ? 1 : 0, &e, &why) != RTHS_OK) {
    printf("%s: prepare failed: %s\n", name, why ? why : "?");
    return;
  }
  rths_fe_elem_state c, t;
  const uint32_t n = rths_fe_elem_n_slots(&e);
  if (rths_fe_elem_bind(&e, &c, pc, 4096) != RTHS_OK || rths_fe_elem_bind(&e, &t, pt, 4096) != RTHS_OK)
    return;
  rths_fe_elem_init(&e, &c);
  const int N = n > 50 ? 20000 : 200000;
  enum { P = 4096 };
  static double ap[P];
  for (int i = 0; i < P; ++i) ap[i] = amp * sin(0.005 * i);
  double fe[6], ke[36];
  const double t0 = now_s();
  uint32_t it = 0;
  for (int i = 0; i < N; ++i) {
    const double a = ap[i % P];
    const double u[6] = {0, 0, 0, a, 0.05 * a, 0.3 * a}, v[6] = {0, 0, 0, 0.1, 0, 0};
    if (rths_fe_elem_trial(&e, &c, &t, u, v, 1.0 / 1024, fe, with_ke ? ke : NULL) != RTHS_OK) {
      printf("%s: trial failed at %d\n", name, i);
      return;
    }
    it += t.iters;
    rths_fe_elem_commit(&e, &c, &t);
    sink += fe[3];
  }
  const double ns = (now_s() - t0) / N * 1e9;
  const size_t bytes = sizeof(rths_fe_elem_state) + 2u * n * sizeof(rths_mat_state);
  printf("elem %-34s %9.1f ns %7zu B (slots %u%s)\n", name, ns, bytes, n,
         d->type == RTHS_FE_FORCE_BEAM ? "" : "");
  if (d->type == RTHS_FE_FORCE_BEAM) printf("     mean iterations %.2f\n", (double)it / N);
}

int main(void) {
  const double s01[] = {2.5e5, 5e7, 0.03, 0, 1, 0, 1};
  const double s02[] = {3.45e8, 2e11, 0.01, 18, 0.925, 0.15, 0, 1, 0, 1, 0};
  const double c01[] = {-30e6, -0.002, -6e6, -0.006};
  const double hys[] = {1e5, 0.002, 1.4e5, 0.01, 1.1e5, 0.03, -1e5, -0.002, -1.4e5, -0.01, -1.1e5, -0.03, 0.7, 0.3, 0.01, 0.01, 0.2};
  const double bw[] = {0.05, 1e6, 2, 5e3, 5e3, 1, 0, 0, 0, 1e-10, 20};
  const double sw[] = {22241.1, 2579.97, 0.096774, 1544600.0, 0.067, -0.132, 1.164, 0.012, 0.75, 1.10};
  const double el[] = {2e11, 0};
  const double epp[] = {2e11, 0.002, -0.002, 0};
  const double vis[] = {1e5, 0.35, 1e-11};
  const double mx[] = {1e6, 1e4, 0.5, 0};
  rths_mat_desc M[] = {mat(RTHS_MAT_ELASTIC, el, 2), mat(RTHS_MAT_ELASTIC_PP, epp, 4),
                       mat(RTHS_MAT_STEEL01, s01, 7), mat(RTHS_MAT_STEEL02, s02, 11),
                       mat(RTHS_MAT_CONCRETE01, c01, 4), mat(RTHS_MAT_HYSTERETIC, hys, 17),
                       mat(RTHS_MAT_BOUCWEN, bw, 11), mat(RTHS_MAT_SAWS, sw, 10),
                       mat(RTHS_MAT_VISCOUS, vis, 3), mat(RTHS_MAT_MAXWELL, mx, 4)};
  const char *names[] = {"Elastic", "ElasticPP", "Steel01", "Steel02", "Concrete01",
                         "Hysteretic", "BoucWen", "SAWS", "Viscous", "Maxwell"};
  const double amps[] = {0.01, 0.01, 0.02, 0.01, 0.004, 0.03, 0.01, 0.08, 0.01, 0.01};
  for (int i = 0; i < 10; ++i) bench_mat(names[i], &M[i], amps[i]);

  /* elements */
  rths_fe_elem_desc d;
  const char *tn[] = {"", "Linear", "PDelta", "Corotational"};
  char buf[64];
  for (uint32_t tr = 1; tr <= 3; ++tr) {
    memset(&d, 0, sizeof d);
    d.type = RTHS_FE_ELASTIC_BEAM;
    d.transf = tr;
    d.A = 0.012;
    d.E = 2e11;
    d.I = 2.5e-4;
    snprintf(buf, sizeof buf, "elasticBeamColumn %s", tn[tr]);
    bench_elem(buf, &d, NULL, 0, NULL, 0.02, 0);
    snprintf(buf, sizeof buf, "elasticBeamColumn %s +ke", tn[tr]);
    bench_elem(buf, &d, NULL, 0, NULL, 0.02, 1);
  }
  rths_mat_desc hm[2] = {M[2], M[0]};
  memset(&d, 0, sizeof d);
  d.type = RTHS_FE_ZERO_LENGTH;
  d.n_dir = 1;
  d.dir[0] = 3;
  bench_elem("zeroLength Steel01 hinge", &d, hm, 2, NULL, 0.02, 0);
  bench_elem("zeroLength Steel01 hinge +ke", &d, hm, 2, NULL, 0.02, 1);
  memset(&d, 0, sizeof d);
  d.type = RTHS_FE_TRUSS;
  d.A = 1e-3;
  d.mat[0] = 1;
  rths_mat_desc tm[2] = {M[0], M[3]};
  bench_elem("truss Steel02", &d, tm, 2, NULL, 0.02, 0);
  d.flags = RTHS_FE_COROT_TRUSS;
  bench_elem("corotTruss Steel02", &d, tm, 2, NULL, 0.02, 0);
  memset(&d, 0, sizeof d);
  d.type = RTHS_FE_TWO_NODE_LINK;
  d.n_dir = 1;
  d.dir[0] = 1;
  d.mat[0] = 0;
  rths_mat_desc lm[1] = {M[9]};
  bench_elem("twoNodeLink Maxwell", &d, lm, 1, NULL, 0.005, 0);
  /* fiber beams: 24-fiber wide-flange section of Steel02, 5 Lobatto points */
  static rths_sec_fiber fib[64];
  uint32_t nf = 0;
  if (rths_sec_patch_rect(0, 8, 1, 0.18, -0.1, 0.2, 0.1, fib, 64, &nf, NULL) != RTHS_OK ||
      rths_sec_patch_rect(0, 8, 1, -0.2, -0.1, -0.18, 0.1, fib, 64, &nf, NULL) != RTHS_OK ||
      rths_sec_patch_rect(0, 8, 1, -0.18, -0.005, 0.18, 0.005, fib, 64, &nf, NULL) != RTHS_OK)
    return 1;
  rths_mat_desc fm[1] = {M[3]};
  rths_sec sec;
  if (rths_sec_prepare(fib, nf, fm, 1, 0, &sec, NULL) != RTHS_OK) return 1;
  for (int kind = 0; kind < 2; ++kind)
    for (uint32_t tr = 1; tr <= 3; tr += 2) {
      memset(&d, 0, sizeof d);
      d.type = kind ? RTHS_FE_FORCE_BEAM : RTHS_FE_DISP_BEAM;
      d.transf = tr;
      d.integ = RTHS_FE_INTEG_LOBATTO;
      d.n_ip = 5;
      d.max_iter = kind ? 2 : 0;
      d.tol = 0.0;
      snprintf(buf, sizeof buf, "%s %s 5x%u%s", kind ? "forceBeamColumn" : "dispBeamColumn", tn[tr], nf,
               kind ? " fixed 2" : "");
      bench_elem(buf, &d, fm, 1, &sec, 0.01, 1);
      if (kind) {
        d.max_iter = 20;
        d.tol = 1e-12;
        snprintf(buf, sizeof buf, "forceBeamColumn %s 5x%u tol 1e-12", tn[tr], nf);
        bench_elem(buf, &d, fm, 1, &sec, 0.01, 1);
      }
    }
  printf("sizes: rths_mat_state %zu B, rths_mat_desc %zu B, rths_fe_elem %zu B, rths_fe_elem_state %zu B, rths_sec %zu B\n",
         sizeof(rths_mat_state), sizeof(rths_mat_desc), sizeof(rths_fe_elem), sizeof(rths_fe_elem_state),
         sizeof(rths_sec));
  return sink == 12345.0;
}
