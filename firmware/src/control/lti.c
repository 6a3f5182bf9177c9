/* lti.c -- discrete LTI controller block and cascades (rths/lti.h). */
#include <math.h>
#include <stddef.h>
#include <string.h>
#include "rths/lti.h"

#define NX RTHS_LTI_NX
#define NIO RTHS_LTI_NIO
#define QR_MAX_ITS 60 /* per eigenvalue; exceptional shifts every 10 */

static rths_status bad(const char **why, const char *field, rths_status st) {
  if (why) *why = field;
  return st;
}

static int all_finite(uint32_t n, const double *v) {
  for (uint32_t i = 0; i < n; ++i)
    if (!isfinite(v[i])) return 0;
  return 1;
}

/* ---- spectral radius: Hessenberg (elimination with pivoting) + Francis QR -------- */

static double sign_of(double a, double b) { return b >= 0.0 ? fabs(a) : -fabs(a); }

/* Eigenvalues (wr, wi) of the n x n row-indexed matrix a (destroyed). 0 or -1. */
static int hqr(int n, double a[NX][NX], double *wr, double *wi) {
  double anorm = 0.0;
  for (int i = 0; i < n; ++i)
    for (int j = (i > 0 ? i - 1 : 0); j < n; ++j) anorm += fabs(a[i][j]);
  int nn = n - 1, l = 0;
  double t = 0.0;
  while (nn >= 0) {
    int its = 0;
    do {
      for (l = nn; l >= 1; --l) {
        double s = fabs(a[l - 1][l - 1]) + fabs(a[l][l]);
        if (s == 0.0) s = anorm;
        if (fabs(a[l][l - 1]) + s == s) {
          a[l][l - 1] = 0.0;
          break;
        }
      }
      double x = a[nn][nn];
      if (l == nn) { /* one root */
        wr[nn] = x + t;
        wi[nn] = 0.0;
        --nn;
      } else {
        double y = a[nn - 1][nn - 1];
        double w = a[nn][nn - 1] * a[nn - 1][nn];
        if (l == nn - 1) { /* two roots */
          const double p = 0.5 * (y - x);
          const double q = p * p + w;
          double z = sqrt(fabs(q));
          x += t;
          if (q >= 0.0) {
            z = p + sign_of(z, p);
            wr[nn - 1] = wr[nn] = x + z;
            if (z != 0.0) wr[nn] = x - w / z;
            wi[nn - 1] = wi[nn] = 0.0;
          } else {
            wr[nn - 1] = wr[nn] = x + p;
            wi[nn - 1] = -z;
            wi[nn] = z;
          }
          nn -= 2;
        } else {
          if (its >= QR_MAX_ITS) return -1;
          if (its % 10 == 0 && its > 0) { /* exceptional shift */
            t += x;
            for (int i = 0; i <= nn; ++i) a[i][i] -= x;
            const double s = fabs(a[nn][nn - 1]) + fabs(a[nn - 1][nn - 2]);
            y = x = 0.75 * s;
            w = -0.4375 * s * s;
          }
          ++its;
          int m;
          double p = 0.0, q = 0.0, r = 0.0, z;
          for (m = nn - 2; m >= l; --m) {
            z = a[m][m];
            r = x - z;
            double s = y - z;
            p = (r * s - w) / a[m + 1][m] + a[m][m + 1];
            q = a[m + 1][m + 1] - z - r - s;
            r = a[m + 2][m + 1];
            s = fabs(p) + fabs(q) + fabs(r);
            p /= s;
            q /= s;
            r /= s;
            if (m == l) break;
            const double u = fabs(a[m][m - 1]) * (fabs(q) + fabs(r));
            const double v = fabs(p) * (fabs(a[m - 1][m - 1]) + fabs(z) + fabs(a[m + 1][m + 1]));
            if (u + v == v) break;
          }
          for (int i = m + 2; i <= nn; ++i) {
            a[i][i - 2] = 0.0;
            if (i != m + 2) a[i][i - 3] = 0.0;
          }
          for (int k = m; k <= nn - 1; ++k) {
            if (k != m) {
              p = a[k][k - 1];
              q = a[k + 1][k - 1];
              r = (k != nn - 1) ? a[k + 2][k - 1] : 0.0;
              x = fabs(p) + fabs(q) + fabs(r);
              if (x != 0.0) {
                p /= x;
                q /= x;
                r /= x;
              }
            }
            const double s = sign_of(sqrt(p * p + q * q + r * r), p);
            if (s != 0.0) {
              if (k == m) {
                if (l != m) a[k][k - 1] = -a[k][k - 1];
              } else {
                a[k][k - 1] = -s * x;
              }
              p += s;
              x = p / s;
              y = q / s;
              z = r / s;
              q /= p;
              r /= p;
              for (int j = k; j <= nn; ++j) {
                p = a[k][j] + q * a[k + 1][j];
                if (k != nn - 1) {
                  p += r * a[k + 2][j];
                  a[k + 2][j] -= p * z;
                }
                a[k + 1][j] -= p * y;
                a[k][j] -= p * x;
              }
              const int mmin = nn < k + 3 ? nn : k + 3;
              for (int i = l; i <= mmin; ++i) {
                p = x * a[i][k] + y * a[i][k + 1];
                if (k != nn - 1) {
                  p += z * a[i][k + 2];
                  a[i][k + 2] -= p * r;
                }
                a[i][k + 1] -= p * q;
                a[i][k] -= p;
              }
            }
          }
        }
      }
    } while (l < nn - 1);
  }
  return 0;
}

/* Reduce to upper Hessenberg by stabilized elementary similarity transformations. */
static void elmhes(int n, double a[NX][NX]) {
  for (int m = 1; m < n - 1; ++m) {
    double x = 0.0;
    int i = m;
    for (int j = m; j < n; ++j)
      if (fabs(a[j][m - 1]) > fabs(x)) {
        x = a[j][m - 1];
        i = j;
      }
    if (i != m) {
      for (int j = m - 1; j < n; ++j) {
        const double t = a[i][j];
        a[i][j] = a[m][j];
        a[m][j] = t;
      }
      for (int j = 0; j < n; ++j) {
        const double t = a[j][i];
        a[j][i] = a[j][m];
        a[j][m] = t;
      }
    }
    if (x != 0.0) {
      for (i = m + 1; i < n; ++i) {
        double y = a[i][m - 1];
        if (y != 0.0) {
          y /= x;
          a[i][m - 1] = y;
          for (int j = m; j < n; ++j) a[i][j] -= y * a[m][j];
          for (int j = 0; j < n; ++j) a[j][m] += y * a[j][i];
        }
      }
    }
  }
  for (int i = 2; i < n; ++i)
    for (int j = 0; j < i - 1; ++j) a[i][j] = 0.0; /* drop the stored multipliers */
}

rths_status rths_ctl_lti_spectral_radius(uint32_t n, const double *A, double *rho) {
  if (!A || !rho) return RTHS_E_NULL;
  if (n > NX) return RTHS_E_CAPACITY;
  if (!all_finite(n * n, A)) return RTHS_E_NONFINITE;
  if (n == 0) {
    *rho = 0.0;
    return RTHS_OK;
  }
  double a[NX][NX], wr[NX], wi[NX];
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t j = 0; j < n; ++j) a[i][j] = A[i + j * n];
  elmhes((int)n, a);
  if (hqr((int)n, a, wr, wi) != 0) return RTHS_E_LA_NO_CONVERGENCE;
  double r = 0.0;
  for (uint32_t i = 0; i < n; ++i) r = fmax(r, hypot(wr[i], wi[i]));
  *rho = r;
  return RTHS_OK;
}

/* Solve the m x m system M X = R (R: m x nr, column-major ld m) in place by Gaussian
 * elimination with partial pivoting.  0 ok, -1 singular (|pivot| <= 1e-13 max|M|). */
static int solve_small(uint32_t m, double *M, uint32_t nr, double *R) {
  double mx = 0.0;
  for (uint32_t k = 0; k < m * m; ++k) mx = fmax(mx, fabs(M[k]));
  if (!(mx > 0.0)) return -1;
  for (uint32_t c = 0; c < m; ++c) {
    uint32_t p = c;
    for (uint32_t r = c + 1; r < m; ++r)
      if (fabs(M[r + c * m]) > fabs(M[p + c * m])) p = r;
    if (!(fabs(M[p + c * m]) > 1e-13 * mx)) return -1;
    if (p != c) {
      for (uint32_t j = 0; j < m; ++j) {
        const double t = M[c + j * m];
        M[c + j * m] = M[p + j * m];
        M[p + j * m] = t;
      }
      for (uint32_t j = 0; j < nr; ++j) {
        const double t = R[c + j * m];
        R[c + j * m] = R[p + j * m];
        R[p + j * m] = t;
      }
    }
    for (uint32_t r = c + 1; r < m; ++r) {
      const double f = M[r + c * m] / M[c + c * m];
      if (f == 0.0) continue;
      for (uint32_t j = c; j < m; ++j) M[r + j * m] -= f * M[c + j * m];
      for (uint32_t j = 0; j < nr; ++j) R[r + j * m] -= f * R[c + j * m];
    }
  }
  for (uint32_t j = 0; j < nr; ++j)
    for (uint32_t c = m; c-- > 0;) {
      double v = R[c + j * m];
      for (uint32_t k = c + 1; k < m; ++k) v -= M[c + k * m] * R[k + j * m];
      R[c + j * m] = v / M[c + c * m];
    }
  return 0;
}

/* ---- one block ------------------------------------------------------------------ */

rths_status rths_ctl_lti_configure(rths_ctl_lti *s, const rths_ctl_lti_config *c, const char **why) {
  if (!s || !c) return bad(why, "null", RTHS_E_NULL);
  const uint32_t nx = c->nx, nu = c->nu, ny = c->ny;
  if (nx > NX) return bad(why, "nx", RTHS_E_CAPACITY);
  if (nu > NIO) return bad(why, "nu", RTHS_E_CAPACITY);
  if (ny > NIO) return bad(why, "ny", RTHS_E_CAPACITY);
  if (nu == 0) return bad(why, "nu", RTHS_E_SIZE);
  if (ny == 0) return bad(why, "ny", RTHS_E_SIZE);
  if (!all_finite(nx * nx, c->A)) return bad(why, "A", RTHS_E_NONFINITE);
  if (!all_finite(nx * nu, c->B)) return bad(why, "B", RTHS_E_NONFINITE);
  if (!all_finite(ny * nx, c->C)) return bad(why, "C", RTHS_E_NONFINITE);
  if (!all_finite(ny * nu, c->D)) return bad(why, "D", RTHS_E_NONFINITE);
  if (c->saturate != 0 && c->saturate != 1) return bad(why, "saturate", RTHS_E_CTL_PARAM);
  if (c->saturate)
    for (uint32_t i = 0; i < ny; ++i)
      if (!(isfinite(c->y_min[i]) && isfinite(c->y_max[i]) && c->y_min[i] < c->y_max[i]))
        return bad(why, "y_min/y_max", RTHS_E_CTL_PARAM);
  if (!(isfinite(c->rho_max) && c->rho_max >= 0.0)) return bad(why, "rho_max", RTHS_E_CTL_PARAM);
  if (c->aw != RTHS_CTL_LTI_AW_NONE && c->aw != RTHS_CTL_LTI_AW_BACKCALC &&
      c->aw != RTHS_CTL_LTI_AW_HANUS)
    return bad(why, "aw", RTHS_E_CTL_PARAM);

  double rho = 0.0;
  rths_status st = rths_ctl_lti_spectral_radius(nx, c->A, &rho);
  if (st != RTHS_OK) return bad(why, "A", st);
  if (c->rho_max > 0.0 && rho > c->rho_max) return bad(why, "A (spectral radius)", RTHS_E_CTL_UNSTABLE);

  /* anti-windup gain */
  double L[NX * NIO];
  for (uint32_t k = 0; k < NX * NIO; ++k) L[k] = 0.0;
  if (c->aw == RTHS_CTL_LTI_AW_BACKCALC) {
    if (!all_finite(nx * ny, c->L)) return bad(why, "L", RTHS_E_NONFINITE);
    for (uint32_t k = 0; k < nx * ny; ++k) L[k] = c->L[k];
  } else if (c->aw == RTHS_CTL_LTI_AW_HANUS) {
    if (nu != ny) return bad(why, "aw (hanus needs nu = ny)", RTHS_E_CTL_PARAM);
    /* L = B D^-1  <=>  D^T L^T = B^T */
    double Dt[NIO * NIO], Bt[NIO * NX];
    for (uint32_t i = 0; i < ny; ++i)
      for (uint32_t j = 0; j < nu; ++j) Dt[j + i * nu] = c->D[i + j * ny];
    for (uint32_t i = 0; i < nx; ++i)
      for (uint32_t j = 0; j < nu; ++j) Bt[j + i * nu] = c->B[i + j * nx];
    if (nx > 0 && solve_small(nu, Dt, nx, Bt) != 0)
      return bad(why, "D (singular: hanus anti-windup)", RTHS_E_CTL_PARAM);
    for (uint32_t i = 0; i < nx; ++i)
      for (uint32_t j = 0; j < ny; ++j) L[i + j * nx] = Bt[j + i * ny];
  }
  double rho_aw = 0.0;
  if (c->aw != RTHS_CTL_LTI_AW_NONE && nx > 0) {
    double F[NX * NX];
    for (uint32_t i = 0; i < nx; ++i)
      for (uint32_t j = 0; j < nx; ++j) {
        double v = c->A[i + j * nx];
        for (uint32_t k = 0; k < ny; ++k) v -= L[i + k * nx] * c->C[k + j * ny];
        F[i + j * nx] = v;
      }
    st = rths_ctl_lti_spectral_radius(nx, F, &rho_aw);
    if (st != RTHS_OK) return bad(why, "L", st);
    if (!(rho_aw < 1.0)) return bad(why, "L (rho(A - L C) >= 1)", RTHS_E_CTL_LTI_AW);
  }

  s->cfg = *c;
  for (uint32_t k = 0; k < NX * NIO; ++k) s->L[k] = L[k];
  for (uint32_t i = 0; i < NIO; ++i) {
    const int on = c->saturate && i < ny;
    s->lo[i] = on ? c->y_min[i] : -HUGE_VAL;
    s->hi[i] = on ? c->y_max[i] : HUGE_VAL;
  }
  s->rho = rho;
  s->rho_aw = rho_aw;
  rths_ctl_lti_reset(s);
  return RTHS_OK;
}

void rths_ctl_lti_reset(rths_ctl_lti *s) {
  for (uint32_t i = 0; i < NX; ++i) s->x[i] = s->xn[i] = 0.0;
  for (uint32_t i = 0; i < NIO; ++i) s->y_last[i] = 0.0;
  s->n_sat = 0;
  s->n_nonfinite = 0;
}

rths_status rths_ctl_lti_reset_steady(rths_ctl_lti *s, const double *u) {
  if (!s || !u) return RTHS_E_NULL;
  const rths_ctl_lti_config *c = &s->cfg;
  const uint32_t nx = c->nx;
  double M[NX * NX], r[NX];
  for (uint32_t i = 0; i < nx; ++i) {
    for (uint32_t j = 0; j < nx; ++j) M[i + j * nx] = (i == j ? 1.0 : 0.0) - c->A[i + j * nx];
    double v = 0.0;
    for (uint32_t j = 0; j < c->nu; ++j) v += c->B[i + j * nx] * u[j];
    r[i] = v;
  }
  rths_ctl_lti_reset(s);
  if (nx > 0 && solve_small(nx, M, 1, r) != 0) return RTHS_E_LA_SINGULAR;
  for (uint32_t i = 0; i < nx; ++i) s->x[i] = r[i];
  for (uint32_t k = 0; k < c->ny; ++k) {
    double v = 0.0;
    for (uint32_t j = 0; j < nx; ++j) v += c->C[k + j * c->ny] * s->x[j];
    for (uint32_t j = 0; j < c->nu; ++j) v += c->D[k + j * c->ny] * u[j];
    s->y_last[k] = fmin(fmax(v, s->lo[k]), s->hi[k]);
  }
  return RTHS_OK;
}

int rths_ctl_lti_step(rths_ctl_lti *s, const double *u, double *y) {
  const rths_ctl_lti_config *c = &s->cfg;
  const uint32_t nx = c->nx, nu = c->nu, ny = c->ny;
  if (!all_finite(nu, u)) {
    ++s->n_nonfinite;
    for (uint32_t k = 0; k < ny; ++k) y[k] = s->y_last[k];
    return 0;
  }
  double e[NIO]; /* ys - y: nonzero only at a limit */
  int sat = 0;
  for (uint32_t k = 0; k < ny; ++k) {
    double v = 0.0;
    for (uint32_t j = 0; j < nx; ++j) v += c->C[k + j * ny] * s->x[j];
    for (uint32_t j = 0; j < nu; ++j) v += c->D[k + j * ny] * u[j];
    double ys = v;
    if (ys < s->lo[k]) ys = s->lo[k];
    if (ys > s->hi[k]) ys = s->hi[k];
    e[k] = ys - v;
    if (ys != v) sat = 1;
    y[k] = ys;
    s->y_last[k] = ys;
  }
  /* x+ = A x + B u + L e, column by column (contiguous) */
  for (uint32_t i = 0; i < nx; ++i) s->xn[i] = 0.0;
  for (uint32_t j = 0; j < nx; ++j) {
    const double xj = s->x[j];
    const double *a = &c->A[j * nx];
    for (uint32_t i = 0; i < nx; ++i) s->xn[i] += a[i] * xj;
  }
  for (uint32_t j = 0; j < nu; ++j) {
    const double uj = u[j];
    const double *b = &c->B[j * nx];
    for (uint32_t i = 0; i < nx; ++i) s->xn[i] += b[i] * uj;
  }
  if (sat)
    for (uint32_t k = 0; k < ny; ++k) {
      const double ek = e[k];
      const double *l = &s->L[k * nx];
      for (uint32_t i = 0; i < nx; ++i) s->xn[i] += l[i] * ek;
    }
  for (uint32_t i = 0; i < nx; ++i) s->x[i] = s->xn[i];
  if (sat) ++s->n_sat;
  return sat;
}

/* ---- converters and cascades ------------------------------------------------------ */

double rths_ctl_lti_conv_apply(const rths_ctl_lti_conv *c, double v) {
  if (!c->on) return v;
  if (v < c->lo) v = c->lo;
  if (v > c->hi) v = c->hi;
  return c->q > 0.0 ? c->q * round(v / c->q) : v;
}

static int conv_ok(const rths_ctl_lti_conv *c) {
  if (c->on != 0 && c->on != 1) return 0;
  if (!c->on) return 1;
  return isfinite(c->q) && c->q >= 0.0 && isfinite(c->lo) && isfinite(c->hi) && c->lo < c->hi;
}

/* Field names qualified by stage ("stage[1].A"): constant strings, built by macro. */
#define LTI_FIELDS(X, k)                                                                  \
  X(k, "nx") X(k, "nu") X(k, "ny") X(k, "A") X(k, "B") X(k, "C") X(k, "D")                \
  X(k, "saturate") X(k, "y_min/y_max") X(k, "rho_max") X(k, "aw") X(k, "L")               \
  X(k, "A (spectral radius)") X(k, "L (rho(A - L C) >= 1)") X(k, "aw (hanus needs nu = ny)") \
  X(k, "D (singular: hanus anti-windup)") X(k, "src") X(k, "adc") X(k, "dac")
#define LTI_QUAL(k, f) "stage[" #k "]." f,
#define LTI_BARE(k, f) f,
#define N_LTI_FIELDS 19
#define N_QUAL_STAGES 8
static const char *const bare_field[N_LTI_FIELDS] = {LTI_FIELDS(LTI_BARE, 0)};
static const char *const stage_field[N_QUAL_STAGES][N_LTI_FIELDS] = {
    {LTI_FIELDS(LTI_QUAL, 0)}, {LTI_FIELDS(LTI_QUAL, 1)}, {LTI_FIELDS(LTI_QUAL, 2)},
    {LTI_FIELDS(LTI_QUAL, 3)}, {LTI_FIELDS(LTI_QUAL, 4)}, {LTI_FIELDS(LTI_QUAL, 5)},
    {LTI_FIELDS(LTI_QUAL, 6)}, {LTI_FIELDS(LTI_QUAL, 7)}};

static const char *qualify(uint32_t stage, const char *field) {
  if (stage >= N_QUAL_STAGES) return "stage[>7]";
  for (uint32_t i = 0; i < N_LTI_FIELDS; ++i)
    if (field == bare_field[i] || (field && strcmp(field, bare_field[i]) == 0))
      return stage_field[stage][i];
  return "stage";
}

/* configuration-time scratch (not reentrant, like la.cpp: one configuration thread) */
static rths_ctl_lti g_blk[RTHS_LTI_MAX_STAGES];

rths_status rths_ctl_lti_casc_configure(rths_ctl_lti_casc *s, const rths_ctl_lti_casc_config *c,
                                        const char **why) {
  return rths_ctl_lti_casc_configure_r(s, c, g_blk, why);
}

rths_status rths_ctl_lti_casc_configure_r(rths_ctl_lti_casc *s, const rths_ctl_lti_casc_config *c,
                                          rths_ctl_lti *blk, const char **why) {
  if (!s || !c || !blk) return bad(why, "null", RTHS_E_NULL);
  if (c->n_ext == 0) return bad(why, "n_ext", RTHS_E_SIZE);
  if (c->n_ext > NIO) return bad(why, "n_ext", RTHS_E_CAPACITY);
  if (c->n_stages == 0) return bad(why, "n_stages", RTHS_E_SIZE);
  if (c->n_stages > RTHS_LTI_MAX_STAGES) return bad(why, "n_stages", RTHS_E_CAPACITY);
  uint32_t off[RTHS_LTI_MAX_STAGES];
  uint32_t avail = c->n_ext;
  for (uint32_t k = 0; k < c->n_stages; ++k) {
    const rths_ctl_lti_stage_config *g = &c->stage[k];
    const char *w = NULL;
    rths_status st = rths_ctl_lti_configure(&blk[k], &g->sys, &w);
    if (st != RTHS_OK) return bad(why, qualify(k, w), st);
    for (uint32_t j = 0; j < g->sys.nu; ++j)
      if (g->src[j] >= avail) return bad(why, qualify(k, "src"), RTHS_E_CTL_PARAM);
    if (!conv_ok(&g->adc)) return bad(why, qualify(k, "adc"), RTHS_E_CTL_PARAM);
    if (!conv_ok(&g->dac)) return bad(why, qualify(k, "dac"), RTHS_E_CTL_PARAM);
    off[k] = avail;
    avail += g->sys.ny;
  }
  /* accepted: commit */
  s->n_ext = c->n_ext;
  s->n_stages = c->n_stages;
  for (uint32_t k = 0; k < c->n_stages; ++k) {
    const rths_ctl_lti_stage_config *g = &c->stage[k];
    s->blk[k] = blk[k];
    s->adc[k] = g->adc;
    s->dac[k] = g->dac;
    for (uint32_t j = 0; j < NIO; ++j) s->src[k][j] = j < g->sys.nu ? g->src[j] : 0;
    s->off[k] = off[k];
    if (g->dac.on) /* the D/A saturation is the stage's output saturation (anti-windup) */
      for (uint32_t i = 0; i < g->sys.ny; ++i) {
        s->blk[k].lo[i] = fmax(s->blk[k].lo[i], g->dac.lo);
        s->blk[k].hi[i] = fmin(s->blk[k].hi[i], g->dac.hi);
      }
  }
  s->n_out = c->stage[c->n_stages - 1].sys.ny;
  rths_ctl_lti_casc_reset(s);
  return RTHS_OK;
}

void rths_ctl_lti_casc_reset(rths_ctl_lti_casc *s) {
  for (uint32_t k = 0; k < s->n_stages; ++k) rths_ctl_lti_reset(&s->blk[k]);
  for (uint32_t i = 0; i < RTHS_LTI_BUS; ++i) s->bus[i] = 0.0;
}

int rths_ctl_lti_casc_step(rths_ctl_lti_casc *s, const double *ext, double *y) {
  for (uint32_t i = 0; i < s->n_ext; ++i) s->bus[i] = ext[i];
  int n_sat = 0;
  double u[NIO], v[NIO];
  for (uint32_t k = 0; k < s->n_stages; ++k) {
    rths_ctl_lti *b = &s->blk[k];
    const uint32_t nu = b->cfg.nu, ny = b->cfg.ny;
    for (uint32_t j = 0; j < nu; ++j) u[j] = rths_ctl_lti_conv_apply(&s->adc[k], s->bus[s->src[k][j]]);
    n_sat += rths_ctl_lti_step(b, u, v);
    double *o = &s->bus[s->off[k]];
    for (uint32_t i = 0; i < ny; ++i) o[i] = rths_ctl_lti_conv_apply(&s->dac[k], v[i]);
  }
  const double *o = &s->bus[s->off[s->n_stages - 1]];
  for (uint32_t i = 0; i < s->n_out; ++i) y[i] = o[i];
  return n_sat;
}

/* ---- the benchmark's sample controller -------------------------------------------- */

void rths_ctl_lti_benchmark_sample(rths_ctl_lti_casc_config *cfg, double dt) {
  /* G_T(s) = (b1 s + b0)/(s + a0), Tustin s = K (z-1)/(z+1), K = 2/dt:
   *   G(z) = (n0 z + n1)/(z + d1), n0 = (b1 K + b0)/(K + a0), n1 = (b0 - b1 K)/(K + a0),
   *   d1 = (a0 - K)/(K + a0); realization A = -d1, B = 1, C = n1 - n0 d1, D = n0.
   * PI Kp + Ki/s -> Kp + Ki dt/2 (z+1)/(z-1) on e = r - x_m:
   *   A = 1, B = [Ki dt, -Ki dt], C = 1, D = [Kp + Ki dt/2, -(Kp + Ki dt/2)]. */
  const double b1 = 50.8316336, b0 = 8570.39734, a0 = 8570.39734, Kp = 2.0, Ki = 95.0;
  const double K = 2.0 / dt;
  const double n0 = (b1 * K + b0) / (K + a0), n1 = (b0 - b1 * K) / (K + a0), d1 = (a0 - K) / (K + a0);
  const rths_ctl_lti_conv conv = {1, ldexp(1.0, -18), -3.8, 3.8};
  rths_ctl_lti_casc_config z = {0};
  *cfg = z;
  cfg->n_ext = 2;
  cfg->n_stages = 2;
  rths_ctl_lti_stage_config *g = &cfg->stage[0];
  g->sys.nx = 1;
  g->sys.nu = 1;
  g->sys.ny = 1;
  g->sys.A[0] = -d1;
  g->sys.B[0] = 1.0;
  g->sys.C[0] = n1 - n0 * d1;
  g->sys.D[0] = n0;
  g->sys.rho_max = 1.0 - 1e-9;
  g->src[0] = 0; /* command */
  g->adc = conv;
  g->dac = conv;
  g = &cfg->stage[1];
  g->sys.nx = 1;
  g->sys.nu = 2;
  g->sys.ny = 1;
  g->sys.A[0] = 1.0;
  g->sys.B[0] = Ki * dt;
  g->sys.B[1] = -Ki * dt;
  g->sys.C[0] = 1.0;
  g->sys.D[0] = Kp + 0.5 * Ki * dt;
  g->sys.D[1] = -(Kp + 0.5 * Ki * dt);
  g->sys.rho_max = 1.0 + 1e-9; /* the PI integrator */
  g->src[0] = 2; /* G_T output (bus: ext[0..1], stage 0 output at 2) */
  g->src[1] = 1; /* measured */
  g->adc = conv;
  g->dac = conv;
}
