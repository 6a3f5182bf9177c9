/* integrator.c -- CR, KR-alpha, MKR-alpha, modified Newmark (seed 001) and explicit
 * Newmark on dense matrices (rths/integrator.h, docs/algorithms.md).
 *
 * Everything that does not depend on the measured force is precomputed at prepare, so
 * a step is a fixed set of matrix-vector products y = A x with the matrices packed at a
 * padded leading dimension np = RTHS_INT_PAD(n) in the context pool:
 *   CR            predict: y = alpha1 a; u1, v1; z = M^-1 C v1
 *                 correct: a1 = M^-1 (F1 - R1) - z                     (2 n^2, M^-1 diag)
 *   KR / MKR, lumped M (alpha3 = (am - af) alpha1 + af I exactly, same IP matrices):
 *                 predict: y = alpha1 a; u1, v1; z = C v_w + M ((am - af) y + af a)
 *                 correct: a1 = G1 (b - z), G1 = Mhat^-1 = (M (I - alpha3))^-1  (3 n^2)
 *   KR / MKR, general M:
 *                 predict: [y; q] = [alpha1; Q] a, z = q + G2 v
 *                 correct: a1 = G1 b - z, G2 = G1 C,
 *                 Q = G1 ((1 - af) dt C alpha1 + M alpha3)                  (4 n^2)
 *     with b = wf1 (F1 - R1) + wf0 (F0 - R0), v_w = (1 - af) v1 + af v (TP weighting).
 *   NEWMARK_EXPLICIT predict: z = G2 (v + (1-gamma) dt a); correct: a1 = G1 (F1 - R1) - z
 *     with G1 = (M + gamma dt C)^-1, G2 = G1 C.                              (2 n^2)
 *   NEWMARK_MOD   predict: du = [Kbar^-1 | Kbar^-1 Av | Kbar^-1 Aa] [dp; v; a] (n x 3n)
 *                 (first step: du = T du, T = Kfirst^-1 Kbar, Kfirst = Kbar + K_e0)
 *                 correct: a1 = [M^-1 | -M^-1 C] [F1 - R1; v1] (equilibrium, no drift)
 *                                                                            (5 n^2)
 * E = [M^-1 | -M^-1 C] gives the start's a0 (from equilibrium) for every kind; it is
 * stored only where no per-step matrix holds it (memory by need: see prepare's layout).
 */
#include <math.h>
#include <string.h>

#include "rths/integrator.h"
#include "rths/la.h"

#define RTHS_INT_MAGIC 0x52544931u /* "RTI1" */

/* CR / KR / MKR step layouts (it->mode) */
enum { MODE_OTHER = 0, MODE_CR = 1, MODE_KR_FULL = 2, MODE_KR_DIAGM = 3 };
#define NN ((size_t)RTHS_MAX_DOF * RTHS_MAX_DOF)

/* ---- per-step kernel: y = A x (+ y when acc), A rows x cols, lda = rows ---------- */

#if defined(__GNUC__) && !defined(RTHS_INT_SCALAR_KERNEL)
#if (RTHS_INT_LDPAD % 8) != 0
#error "RTHS_INT_LDPAD must be a multiple of 8"
#endif
#if defined(__AVX512F__)
#define VW 8
typedef double vd __attribute__((vector_size(64)));
#elif defined(__AVX__)
#define VW 4
typedef double vd __attribute__((vector_size(32)));
#else /* SSE2 / NEON width (also the -O1 sanitizer build without -march=native) */
#define VW 2
typedef double vd __attribute__((vector_size(16)));
#endif

static inline vd vld(const double *p) {
  vd r;
  memcpy(&r, p, sizeof r);
  return r;
}
static inline void vst(double *p, vd x) { memcpy(p, &x, sizeof x); }

/* y = A x, A packed with leading dimension ld = rows (a multiple of 8, zero pad rows).
 * A panel of up to PMAX vectors of y stays in registers while the panel's columns
 * stream through contiguously (n = 100: two panels of 7 and 6 AVX-512 vectors); this
 * measured ~1.6x faster than 4-vector row blocks at n = 50-100 (tests/bench). */
#define PMAX 12
static inline __attribute__((always_inline)) void k_panel(const double *A, size_t ld,
                                                          uint32_t cols, const double *x,
                                                          double *y, int acc, const int P) {
  vd s[PMAX];
#pragma GCC unroll 12
  for (int k = 0; k < P; ++k) s[k] = acc ? vld(y + k * VW) : (vd){0};
  for (uint32_t j = 0; j < cols; ++j, A += ld) {
    const double xj = x[j];
#pragma GCC unroll 12
    for (int k = 0; k < P; ++k) s[k] += vld(A + k * VW) * xj;
  }
#pragma GCC unroll 12
  for (int k = 0; k < P; ++k) vst(y + k * VW, s[k]);
}

static void k_gemv(uint32_t rows, uint32_t cols, const double *A, const double *x,
                   double *y, int acc) {
  uint32_t i = 0;
  while (i < rows) {
    uint32_t P = (rows - i) / VW;
    if (P > PMAX) P = (P > 2 * PMAX) ? PMAX : (P + 1) / 2;
    const double *Ap = A + i;
    double *yp = y + i;
    switch (P) {
#define KP(k) \
  case k:     \
    k_panel(Ap, rows, cols, x, yp, acc, k); \
    break;
      KP(1) KP(2) KP(3) KP(4) KP(5) KP(6) KP(7) KP(8) KP(9) KP(10) KP(11) KP(12)
#undef KP
      default:
        break;
    }
    i += P * VW;
  }
}

/* the kernel's partition of `rows` (a multiple of 8) into row panels of P vectors */
static uint32_t panel_rows(uint32_t left) {
  uint32_t P = left / VW;
  if (P > PMAX) P = (P > 2 * PMAX) ? PMAX : (P + 1) / 2;
  return P * VW;
}

/* y = A x with A in row-panel layout (FUSED kernel): each panel of panel_rows() rows is
 * stored contiguously, column-major inside the panel (ld = its rows), so a product reads
 * one sequential stream; only the panel's nonzero columns [lo, hi) (envelope, set at
 * prepare) are read.  The arithmetic, order included, is k_gemv's (a skipped term is an
 * exact zero: the sum is unchanged, up to the sign of a zero sum). */
static void k_gemv_pm(uint32_t rows, uint32_t cols, uint32_t ctot, const double *A,
                      const rths_int_env *e, const double *x, double *y, int acc) {
  for (uint32_t i = 0, p = 0; i < rows; ++p) {
    const uint32_t pr = panel_rows(rows - i);
    const uint32_t lo = e->lo[p], hi = e->hi[p] < cols ? e->hi[p] : cols;
    const uint32_t nc = hi > lo ? hi - lo : 0;
    const double *Ap = A + (size_t)lo * pr, *xp = x + lo;
    switch (pr / VW) {
#define KP(k) \
  case k:     \
    k_panel(Ap, pr, nc, xp, y + i, acc, k); \
    break;
      KP(1) KP(2) KP(3) KP(4) KP(5) KP(6) KP(7) KP(8) KP(9) KP(10) KP(11) KP(12)
#undef KP
      default:
        break;
    }
    A += (size_t)pr * ctot; /* ctot >= cols: the stored columns (a prefix is used) */
    i += pr;
  }
}
_Static_assert(2 * RTHS_INT_LDMAX / (PMAX * VW) + 2 <= RTHS_INT_ENV_MAX,
               "RTHS_INT_ENV_MAX: too few panel envelopes for RTHS_MAX_DOF");
#define RTHS_INT_VEC 1
/* below one vector of DOFs the fused passes degenerate to their scalar tails: such
 * models (one panel per matrix, so the same layout) take the baseline step code */
#define FUSED_MIN_N VW
_Static_assert(2 * RTHS_INT_LDPAD / VW <= PMAX, "a model below FUSED_MIN_N has one panel");
#else
static void k_gemv(uint32_t rows, uint32_t cols, const double *A, const double *x,
                   double *y, int acc) {
  rths_la_gemv(rows, cols, 1.0, A, rows, x, acc ? 1.0 : 0.0, y);
}
/* one panel of all rows: the row-panel layout is the column-major one */
static uint32_t panel_rows(uint32_t left) { return left; }
static void k_gemv_pm(uint32_t rows, uint32_t cols, uint32_t ctot, const double *A,
                      const rths_int_env *e, const double *x, double *y, int acc) {
  (void)ctot;
  (void)e;
  k_gemv(rows, cols, A, x, y, acc);
}
#define RTHS_INT_VEC 0
#define FUSED_MIN_N 0
#endif

/* offset of element (i, j) of a packed rows x cols pool matrix: column-major (ld =
 * rows) for the BASELINE kernel, row panels for the FUSED one */
static size_t pk_off(int pm, uint32_t rows, uint32_t cols, uint32_t i, uint32_t j) {
  if (!pm) return i + (size_t)j * rows;
  uint32_t i0 = 0, pr = panel_rows(rows);
  while (i >= i0 + pr) {
    i0 += pr;
    pr = panel_rows(rows - i0);
  }
  return (size_t)i0 * cols + (size_t)j * pr + (i - i0);
}

/* column envelope of each row panel of a packed rows x cols matrix (FUSED layout) */
static void env_scan(uint32_t rows, uint32_t cols, const double *A, rths_int_env *e) {
  for (uint32_t i = 0, p = 0; i < rows; ++p) {
    const uint32_t pr = panel_rows(rows - i);
    uint32_t lo = cols, hi = 0;
    for (uint32_t j = 0; j < cols; ++j)
      for (uint32_t r = 0; r < pr; ++r)
        if (A[(size_t)j * pr + r] != 0.0) {
          if (j < lo) lo = j;
          hi = j + 1;
          break;
        }
    e->lo[p] = (uint16_t)(lo < hi ? lo : 0);
    e->hi[p] = (uint16_t)hi;
    A += (size_t)pr * cols;
    i += pr;
  }
}

/* doubles read by a product with the first `cols` columns of an enveloped matrix */
static size_t env_doubles(uint32_t rows, uint32_t cols, const rths_int_env *e) {
  size_t d = 0;
  for (uint32_t i = 0, p = 0; i < rows; ++p) {
    const uint32_t pr = panel_rows(rows - i), hi = e->hi[p] < cols ? e->hi[p] : cols;
    if (hi > e->lo[p]) d += (size_t)(hi - e->lo[p]) * pr;
    i += pr;
  }
  return d;
}

static void env_full(uint32_t rows, uint32_t cols, rths_int_env *e) {
  for (uint32_t i = 0, p = 0; i < rows; ++p) {
    i += panel_rows(rows - i);
    e->lo[p] = 0;
    e->hi[p] = (uint16_t)cols;
  }
}

/* y = A x (+ y when acc) with the pool matrix at `off` (rows x cols), envelope e */
static inline void it_prod(const rths_integrator *it, uint32_t rows, uint32_t cols, size_t off,
                           int e, const double *x, double *y, int acc) {
  if (it->pm)
    k_gemv_pm(rows, cols, cols, it->pool + off, &it->env[e], x, y, acc);
  else
    k_gemv(rows, cols, it->pool + off, x, y, acc);
}

/* NEWMARK_MOD tangent region of the pool (n <= RTHS_INT_TANGENT_MAX_DOF): tM, tC, tK, tI
 * (n x n each), tP, tP0 (packed Pn, 3 ld n each) */
static inline double *tan_base(rths_integrator *it) { return it->pool + it->o_tan; }
static inline double *tan_P0(rths_integrator *it) {
  const size_t nn = (size_t)it->n * it->n;
  return tan_base(it) + 4 * nn + 3 * (size_t)it->ld * it->n;
}

static int vec_finite(uint32_t n, const double *x) { return rths_la_all_finite(n, x); }

/* ---- configuration-time scratch (file static: prepare is not reentrant) ----------- */

enum { NS = 10 };
static double s_w[NS][NN];
static double s_pool[RTHS_INT_POOL_DOUBLES]; /* the pool being built (copied on success) */

size_t rths_int_scratch_bytes(void) { return sizeof s_w + sizeof s_pool; }

static void mat_copy_or_zero(uint32_t n, const double *A, double *B) {
  if (A)
    memcpy(B, A, sizeof(double) * n * n);
  else
    memset(B, 0, sizeof(double) * n * n);
}

/* B = a*X + b*Y + c*Z (any of X, Y, Z may be NULL = 0) */
static void mat_comb(uint32_t n, double a, const double *X, double b, const double *Y,
                     double c, const double *Z, double *B) {
  for (size_t k = 0; k < (size_t)n * n; ++k) {
    double s = 0.0;
    if (X) s += a * X[k];
    if (Y) s += b * Y[k];
    if (Z) s += c * Z[k];
    B[k] = s;
  }
}

static int mat_is_zero(uint32_t n, const double *A) {
  if (!A) return 1;
  for (size_t k = 0; k < (size_t)n * n; ++k)
    if (A[k] != 0.0) return 0;
  return 1;
}

static int mat_is_diag(uint32_t n, const double *A) {
  for (uint32_t j = 0; j < n; ++j)
    for (uint32_t i = 0; i < n; ++i)
      if (i != j && A[i + (size_t)j * n] != 0.0) return 0;
  return 1;
}

static int mat_finite(uint32_t n, const double *A) {
  return !A || rths_la_all_finite(n * n, A);
}

/* Entries below RTHS_INT_FLUSH_REL * max|X| are set to zero when a matrix is packed.
 * Inverses of chain-like models decay geometrically away from the diagonal and reach
 * subnormal values from n ~ 100 on; every FMA with a subnormal operand takes a
 * micro-code assist (measured: 4x slower steps at n = 128).  The dropped terms are
 * < 1e-150 of the largest entry, far below rounding. */
#define RTHS_INT_FLUSH_REL 1e-150

/* place n x n block X (times sgn) at row r0, column c0 of a packed matrix with leading
 * dimension ld, flushing negligible entries */
static void pack_block(int pm, uint32_t n, uint32_t ld, uint32_t cols, uint32_t r0,
                       uint32_t c0, double sgn, const double *X, double *P) {
  double amax = 0.0;
  for (size_t k = 0; k < (size_t)n * n; ++k) amax = fmax(amax, fabs(X[k]));
  const double tiny = RTHS_INT_FLUSH_REL * amax;
  for (uint32_t j = 0; j < n; ++j)
    for (uint32_t i = 0; i < n; ++i) {
      const double x = X[i + (size_t)j * n];
      P[pk_off(pm, ld, cols, r0 + i, c0 + j)] = (fabs(x) < tiny) ? 0.0 : sgn * x;
    }
}

static rths_status inv(uint32_t n, const double *A, double *Ai) {
  const rths_status s = rths_la_inverse(n, A, Ai);
  if (s == RTHS_OK) return rths_la_all_finite(n * n, Ai) ? RTHS_OK : RTHS_E_INT_SINGULAR;
  return (s == RTHS_E_LA_SINGULAR) ? RTHS_E_INT_SINGULAR : s;
}

rths_status rths_int_prepare(rths_integrator *it, const rths_int_config *cfg, uint32_t n,
                             const double *M, const double *C, const double *K_ip,
                             const double *C_ip) {
  if (!it || !cfg || !M) return RTHS_E_NULL;
  rths_int_params p;
  rths_status s = rths_int_params_of(cfg, &p);
  if (s != RTHS_OK) return s;
  const double dt = cfg->dt;
  if (!(dt > 0.0) || !isfinite(dt)) return RTHS_E_INT_DT;
  if (cfg->kernel != RTHS_INT_KERNEL_FUSED && cfg->kernel != RTHS_INT_KERNEL_BASELINE)
    return RTHS_E_INT_PARAM;
  const int pm = cfg->kernel == RTHS_INT_KERNEL_FUSED;
  if (n == 0) return RTHS_E_SIZE;
  if (n > RTHS_MAX_DOF) return RTHS_E_CAPACITY;
  const rths_int_kind kind = cfg->kind;
  const double *Ke0 = (kind == RTHS_INT_NEWMARK_MOD) ? cfg->K_e0 : NULL;
  if (!mat_finite(n, M) || !mat_finite(n, C) || !mat_finite(n, K_ip) ||
      !mat_finite(n, C_ip) || !mat_finite(n, Ke0))
    return RTHS_E_NONFINITE;

  const size_t nn = (size_t)n * n;
  const uint32_t np = RTHS_INT_PAD(n);
  const size_t nq = (size_t)np * n; /* one packed n-column matrix, ld = np */
  double *W0 = s_w[0], *W1 = s_w[1], *W2 = s_w[2], *W3 = s_w[3], *W4 = s_w[4],
         *W5 = s_w[5], *W6 = s_w[6], *W7 = s_w[7], *W8 = s_w[8], *W9 = s_w[9];
  const int c_zero = mat_is_zero(n, C);
  double c_u2 = 0.0, wf1 = 1.0, wf0 = 0.0;
  int has_T = 0, mode = MODE_OTHER;
  static double mdiag[RTHS_MAX_DOF], minv[RTHS_MAX_DOF];

  /* E = [M^-1 | -M^-1 C] (every kind: the start's a0; NEWMARK_MOD: every correct):
   * W9 = M^-1, W8 = M^-1 C */
  s = inv(n, M, W9);
  if (s != RTHS_OK) return s;
  mat_copy_or_zero(n, C, W7);
  rths_la_gemm(n, W9, W7, W8);

  /* ---- the kind's matrices (W0..W9; packed below, once the layout is known) -------- */
  if (kind == RTHS_INT_CR || kind == RTHS_INT_KR_ALPHA || kind == RTHS_INT_MKR_ALPHA) {
    const double g = p.gamma, b = p.beta, af = p.alpha_f, am = p.alpha_m;
    mat_comb(n, 1.0, M, g * dt, C_ip, b * dt * dt, K_ip, W0); /* D */
    s = inv(n, W0, W1);                                       /* D^-1 */
    if (s != RTHS_OK) return s;
    rths_la_gemm(n, W1, M, W2); /* alpha1 */
    if (kind == RTHS_INT_CR) {
      /* a1 = M^-1 (F1 - R1) - M^-1 C v1, v1 known at predict */
      mode = MODE_CR;
      memcpy(W6, W9, sizeof(double) * nn); /* G1 = M^-1 */
      memcpy(W7, W8, sizeof(double) * nn); /* G2 = M^-1 C */
      c_u2 = 1.0;
      wf1 = 1.0;
      wf0 = 0.0;
    } else {
      c_u2 = 0.5 + g;
      wf1 = 1.0 - af;
      wf0 = af;
      mat_comb(n, am, M, af * g * dt, C_ip, af * b * dt * dt, K_ip, W3);
      rths_la_gemm(n, W1, W3, W4); /* alpha3 */
      rths_la_gemm(n, M, W4, W5);  /* M alpha3 */
      mat_comb(n, 1.0, M, -1.0, W5, 0.0, NULL, W3); /* Mhat */
      s = inv(n, W3, W6);                           /* G1 */
      if (s != RTHS_OK) return s;
      if (mat_is_diag(n, M)) {
        /* alpha3 = D^-1 [(am - af) M + af D] = (am - af) alpha1 + af I (same M, C_ip,
         * K_ip in D and alpha3): M alpha3 a = (am - af) M y + af M a is O(n), and
         * a1 = G1 (b - C v_w - M alpha3 a) needs only alpha1, C and G1. */
        mode = MODE_KR_DIAGM;
        mat_copy_or_zero(n, C, W7); /* "G2" slot holds C */
        for (uint32_t i = 0; i < n; ++i) mdiag[i] = M[i + (size_t)i * n];
      } else {
        mode = MODE_KR_FULL;
        mat_copy_or_zero(n, C, W0);
        rths_la_gemm(n, W6, W0, W7); /* G2 = G1 C */
        rths_la_gemm(n, W0, W2, W3); /* C alpha1 */
        mat_comb(n, (1.0 - af) * dt, W3, 1.0, W5, 0.0, NULL, W0);
        rths_la_gemm(n, W6, W0, W4); /* Q = G1 ((1 - af) dt C alpha1 + M alpha3) */
      }
    }
  } else if (kind == RTHS_INT_NEWMARK_EXPLICIT) {
    mat_comb(n, 1.0, M, p.gamma * dt, C, 0.0, NULL, W0);
    s = inv(n, W0, W6); /* G1 */
    if (s != RTHS_OK) return s;
    mat_copy_or_zero(n, C, W0);
    rths_la_gemm(n, W6, W0, W7); /* G2 */
  } else { /* NEWMARK_MOD, seed 001 eqs. 6-11 */
    const double g = p.gamma, b = p.beta;
    mat_comb(n, 1.0, K_ip, g / (b * dt), C, 1.0 / (b * dt * dt), M, W0); /* Kbar (eq. 7) */
    s = inv(n, W0, W1);
    if (s != RTHS_OK) return s;
    mat_comb(n, 1.0 / (b * dt), M, g / b, C, 0.0, NULL, W2);                  /* Av */
    mat_comb(n, 1.0 / (2.0 * b), M, dt * (g / (2.0 * b) - 1.0), C, 0.0, NULL, W3); /* Aa */
    rths_la_gemm(n, W1, W2, W4);
    rths_la_gemm(n, W1, W3, W5);
    if (!mat_is_zero(n, Ke0)) {
      mat_comb(n, 1.0, W0, 1.0, Ke0, 0.0, NULL, W2); /* Kfirst */
      s = inv(n, W2, W3);
      if (s != RTHS_OK) return s;
      rths_la_gemm(n, W3, W0, W6); /* T = Kfirst^-1 Kbar */
      has_T = 1;
    }
  }

  /* ---- the pool layout: what this kind, size and structure need -------------------
   * G1 = W6 (not stored when diagonal: g1d), G2 = W7 (not stored when C = 0).  The
   * start's E1 = M^-1 is a vector when diagonal (as packed: flushed like pack_block),
   * else CR's G1 or a block of its own; E2 = -M^-1 C (C != 0) is CR's G2 (subtracted),
   * KR's diagonal-mass form minv (x) G2, else a block of its own. */
  const int kr = kind == RTHS_INT_CR || kind == RTHS_INT_KR_ALPHA || kind == RTHS_INT_MKR_ALPHA;
  const int g1_diag = (kind != RTHS_INT_NEWMARK_MOD) && mat_is_diag(n, W6);
  int e1_diag = 1;
  {
    double amax = 0.0;
    for (size_t k = 0; k < nn; ++k) amax = fmax(amax, fabs(W9[k]));
    const double tiny = RTHS_INT_FLUSH_REL * amax;
    for (uint32_t j = 0; j < n && e1_diag; ++j)
      for (uint32_t i = 0; i < n; ++i)
        if (i != j && !(fabs(W9[i + (size_t)j * n]) < tiny)) {
          e1_diag = 0;
          break;
        }
    for (uint32_t i = 0; i < n; ++i) {
      const double x = W9[i + (size_t)i * n];
      minv[i] = (fabs(x) < tiny) ? 0.0 : x;
    }
  }
  const size_t NONE = (size_t)-1;
  size_t o_S = NONE, o_G2 = NONE, o_G1 = NONE, o_Pn = NONE, o_T = NONE, o_E1 = NONE,
         o_E2 = NONE, o_tan = NONE, need = 0, bytes = 0;
  int e1_src = RTHS_INT_E_DIAG, e2_src = RTHS_INT_E_NONE;
  if (kr) {
    o_S = need;
    need += (mode == MODE_KR_FULL ? 2 : 1) * nq;
  }
  if (kind == RTHS_INT_NEWMARK_MOD) {
    o_Pn = need;
    need += 3 * nq;
    if (has_T) {
      o_T = need;
      need += nq;
    }
  } else {
    if (!c_zero) {
      o_G2 = need;
      need += nq;
    }
    if (!g1_diag) {
      o_G1 = need;
      need += nq;
    }
  }
  if (!e1_diag) {
    if (mode == MODE_CR && o_G1 != NONE) {
      e1_src = RTHS_INT_E_G1;
    } else {
      e1_src = RTHS_INT_E_OWN;
      o_E1 = need;
      need += nq;
    }
  }
  if (!c_zero) {
    if (mode == MODE_CR) {
      e2_src = RTHS_INT_E_G2;
    } else if (mode == MODE_KR_DIAGM && e1_diag) {
      e2_src = RTHS_INT_E_MINV_C;
    } else {
      e2_src = RTHS_INT_E_OWN;
      o_E2 = need;
      need += nq;
    }
  }
  const int tangent = kind == RTHS_INT_NEWMARK_MOD && n <= RTHS_INT_TANGENT_MAX_DOF;
  if (tangent) { /* copies of M, C; set_tangent's Kbar, its inverse, the next Pn; the prepare-time Pn */
    o_tan = need;
    need += 4 * nn + 6 * nq;
  }
  if (need > RTHS_INT_POOL_DOUBLES) return RTHS_E_CAPACITY;

  /* ---- pack (pad rows stay zero) ---------------------------------------------------- */
  double *P = s_pool;
  memset(P, 0, sizeof(double) * need);
  if (kr) {
    if (mode == MODE_KR_FULL) { /* S = [alpha1; Q] (2n x n) */
      pack_block(pm, n, 2 * np, n, 0, 0, 1.0, W2, P + o_S);
      pack_block(pm, n, 2 * np, n, np, 0, 1.0, W4, P + o_S);
    } else {
      pack_block(pm, n, np, n, 0, 0, 1.0, W2, P + o_S);
    }
  }
  if (o_G2 != NONE) pack_block(pm, n, np, n, 0, 0, 1.0, W7, P + o_G2);
  if (o_G1 != NONE) pack_block(pm, n, np, n, 0, 0, 1.0, W6, P + o_G1);
  if (o_Pn != NONE) {
    pack_block(pm, n, np, 3 * n, 0, 0, 1.0, W1, P + o_Pn);
    pack_block(pm, n, np, 3 * n, 0, n, 1.0, W4, P + o_Pn);
    pack_block(pm, n, np, 3 * n, 0, 2 * n, 1.0, W5, P + o_Pn);
  }
  if (o_T != NONE) pack_block(pm, n, np, n, 0, 0, 1.0, W6, P + o_T);
  if (o_E1 != NONE) pack_block(pm, n, np, n, 0, 0, 1.0, W9, P + o_E1);
  if (o_E2 != NONE) pack_block(pm, n, np, n, 0, 0, -1.0, W8, P + o_E2);
  /* matrix doubles a step reads (BASELINE: whole packed matrices) */
  if (kind == RTHS_INT_NEWMARK_MOD) {
    bytes = 3 * nq + (e1_diag ? n : nq) + (c_zero ? 0 : nq);
  } else {
    bytes = (kr ? (mode == MODE_KR_FULL ? 2 : 1) * nq : 0) + (c_zero ? 0 : nq) + (g1_diag ? n : nq);
  }

  /* ---- accepted: commit into *it --------------------------------------------------
   * M, K_ip, C_ip and Ke0 are not read once it->pool is written: they may lie in it
   * (rths/integrator.h; exec staging keeps the model's M / K_init / K_IP / C_IP there) */
  memset(it, 0, offsetof(rths_integrator, pool));
  it->cfg = *cfg;
  it->cfg.K_e0 = NULL;
  it->par = p;
  it->n = n;
  it->ld = np;
  it->c_u2 = c_u2;
  it->wf1 = wf1;
  it->wf0 = wf0;
  it->g1_diag = g1_diag;
  it->mode = mode;
  it->pm = pm;
  memcpy(it->mdiag, mdiag, sizeof(double) * n);
  memcpy(it->minv, minv, sizeof(double) * n);
  it->c_zero = c_zero;
  it->e1_src = e1_src;
  it->e2_src = e2_src;
  it->o_S = o_S;
  it->o_G2 = o_G2;
  it->o_G1 = o_G1;
  it->o_Pn = o_Pn;
  it->o_T = o_T;
  it->o_E1 = o_E1;
  it->o_E2 = o_E2;
  it->o_tan = o_tan;
  it->pool_used = need;
  it->step_bytes = bytes * sizeof(double);
  it->nm_cdu = p.gamma / (p.beta * dt);
  it->nm_cv = (p.beta > 0.0) ? -p.gamma / p.beta : 0.0;
  it->nm_ca = (p.beta > 0.0) ? dt * (1.0 - p.gamma / (2.0 * p.beta)) : 0.0;
  if (kind != RTHS_INT_NEWMARK_MOD) it->nm_cdu = 0.0;
  if (tangent) { /* in the pool being built: M may lie in it->pool (rths/integrator.h) */
    double *t = P + o_tan;
    memcpy(t, M, sizeof(double) * nn);            /* tM */
    mat_copy_or_zero(n, C, t + nn);               /* tC */
    memcpy(t + 4 * nn + 3 * nq, P + o_Pn, sizeof(double) * 3 * nq); /* tP0 */
  }
  memcpy(it->pool, P, sizeof(double) * need);
  if (pm) { /* column envelopes of the panels (Pn: full, set_tangent rewrites it) */
    rths_int_env *ev = it->env;
    if (kr) env_scan(mode == MODE_KR_FULL ? 2 * np : np, n, P + o_S, &ev[RTHS_INT_M_S]);
    if (o_G2 != NONE) env_scan(np, n, P + o_G2, &ev[RTHS_INT_M_G2]);
    if (o_G1 != NONE) env_scan(np, n, P + o_G1, &ev[RTHS_INT_M_G1]);
    if (o_Pn != NONE) env_full(np, 3 * n, &ev[RTHS_INT_M_PN]);
    if (o_T != NONE) env_scan(np, n, P + o_T, &ev[RTHS_INT_M_T]);
    if (o_E1 != NONE) env_scan(np, n, P + o_E1, &ev[RTHS_INT_M_E]);
    if (o_E2 != NONE) env_scan(np, n, P + o_E2, &ev[RTHS_INT_M_E2]);
    /* matrix bytes a step reads: the envelopes */
    size_t d = 0;
    if (kind == RTHS_INT_NEWMARK_MOD) {
      d = env_doubles(np, 3 * n, ev + RTHS_INT_M_PN) +
          (e1_diag ? n : env_doubles(np, n, ev + RTHS_INT_M_E)) +
          (c_zero ? 0 : env_doubles(np, n, ev + RTHS_INT_M_E2));
    } else {
      if (kr) d += env_doubles(mode == MODE_KR_FULL ? 2 * np : np, n, ev + RTHS_INT_M_S);
      if (!c_zero) d += env_doubles(np, n, ev + RTHS_INT_M_G2);
      d += g1_diag ? n : env_doubles(np, n, ev + RTHS_INT_M_G1);
    }
    if (n >= FUSED_MIN_N) it->step_bytes = d * sizeof(double);
  }
  if (g1_diag)
    for (uint32_t i = 0; i < n; ++i) it->g1d[i] = W6[i + (size_t)i * n];
  it->phase = RTHS_INT_PH_PREPARED;
  it->magic = RTHS_INT_MAGIC;
  return RTHS_OK;
}

static int prepared(const rths_integrator *it) { return it && it->magic == RTHS_INT_MAGIC; }

/* ---- start ------------------------------------------------------------------------- */

/* y -= A x over the first `cols` columns of a packed np x cols pool matrix (either
 * layout), each y[i] accumulated in column order: the sums of the kernel's product with
 * the negated matrix (configuration-time speed: the start only) */
static void sub_gemv(const rths_integrator *it, size_t off, uint32_t cols, const double *x,
                     double *y) {
  const uint32_t n = it->n, np = it->ld;
  const double *A = it->pool + off;
  for (uint32_t j = 0; j < cols; ++j) {
    const double xj = x[j];
    for (uint32_t i = 0; i < n; ++i) y[i] -= A[pk_off(it->pm, np, cols, i, j)] * xj;
  }
}

/* y = E1 x + E2 v (v may be NULL: zero), E = [M^-1 | -M^-1 C] as prepare laid it out;
 * the arithmetic of one product with the packed [E1 | E2] (exact, up to the sign of a
 * zero sum).  y: ld entries (scratch beyond n). */
static void e_apply(const rths_integrator *it, const double *x, const double *v, double *y) {
  const uint32_t n = it->n, np = it->ld;
  switch (it->e1_src) {
    case RTHS_INT_E_DIAG:
      for (uint32_t i = 0; i < n; ++i) y[i] = it->minv[i] * x[i] + 0.0; /* +0: as the kernel's sum */
      break;
    case RTHS_INT_E_G1:
      it_prod(it, np, n, it->o_G1, RTHS_INT_M_G1, x, y, 0);
      break;
    default:
      it_prod(it, np, n, it->o_E1, RTHS_INT_M_E, x, y, 0);
      break;
  }
  if (!v || it->c_zero) return;
  switch (it->e2_src) {
    case RTHS_INT_E_G2: /* CR: G2 = M^-1 C */
      sub_gemv(it, it->o_G2, n, v, y);
      break;
    case RTHS_INT_E_MINV_C: { /* diagonal M, G2 = C: (M^-1 C)_ij = minv_i C_ij (as the gemm) */
      const double *A = it->pool + it->o_G2;
      for (uint32_t j = 0; j < n; ++j) {
        const double vj = v[j];
        for (uint32_t i = 0; i < n; ++i)
          y[i] -= (it->minv[i] * A[pk_off(it->pm, np, n, i, j)]) * vj;
      }
      break;
    }
    default:
      it_prod(it, np, n, it->o_E2, RTHS_INT_M_E2, v, y, 1);
      break;
  }
}

rths_status rths_int_start_exp(rths_integrator *it, const double *u0, const double *v0,
                               const double *R0, const double *F0, const double *Rexp0) {
  if (!it) return RTHS_E_NULL;
  if (!prepared(it)) return RTHS_E_INT_NOT_PREPARED;
  const uint32_t n = it->n;
  if ((u0 && !vec_finite(n, u0)) || (v0 && !vec_finite(n, v0)) ||
      (R0 && !vec_finite(n, R0)) || (F0 && !vec_finite(n, F0)) ||
      (Rexp0 && !vec_finite(n, Rexp0)))
    return RTHS_E_NONFINITE;
  double *w = it->w, *a0 = it->a1; /* a1 as scratch: not live in these phases */
  for (uint32_t i = 0; i < n; ++i) w[i] = (F0 ? F0[i] : 0.0) - (R0 ? R0[i] : 0.0);
  e_apply(it, w, v0, a0); /* a0 = M^-1 (F0 - R0 - C v0) */
  if (!vec_finite(n, a0)) return RTHS_E_INT_DIVERGED;
  for (uint32_t i = 0; i < n; ++i) {
    it->u[i] = u0 ? u0[i] : 0.0;
    it->v[i] = v0 ? v0[i] : 0.0;
    it->a[i] = a0[i];
    it->R0[i] = R0 ? R0[i] : 0.0;
    it->F0[i] = F0 ? F0[i] : 0.0;
    it->Rexp0[i] = Rexp0 ? Rexp0[i] : 0.0;
    it->dfe[i] = 0.0;
  }
  if (it->tangent_set) /* back to the prepare-time tangent (n <= TANGENT_MAX_DOF) */
    memcpy(it->pool + it->o_Pn, tan_P0(it), sizeof(double) * 3 * it->ld * n);
  it->step = 0;
  it->tangent_set = 0;
  it->phase = RTHS_INT_PH_READY;
  return RTHS_OK;
}

rths_status rths_int_start(rths_integrator *it, const double *u0, const double *v0,
                           const double *R0, const double *F0) {
  return rths_int_start_exp(it, u0, v0, R0, F0, NULL);
}

/* ---- predict ----------------------------------------------------------------------- */

/* BASELINE kernel (round 1), unchanged: one pass per vector operation */
static rths_status predict_base(rths_integrator *it, const double *F_next, double *u_next) {
  if (!it || !u_next) return RTHS_E_NULL;
  if (!prepared(it)) return RTHS_E_INT_NOT_PREPARED;
  if (it->phase != RTHS_INT_PH_READY) return RTHS_E_INT_SEQUENCE;
  const uint32_t n = it->n, np = it->ld;
  const double dt = it->cfg.dt;
  const double *u = it->u, *v = it->v, *a = it->a;
  double *u1 = it->u1, *v1 = it->v1, *z = it->z, *y = it->y, *w = it->w;
  switch (it->cfg.kind) {
    case RTHS_INT_CR:
    case RTHS_INT_KR_ALPHA:
    case RTHS_INT_MKR_ALPHA: {
      const double *S = it->pool + it->o_S, *G2 = it->pool + it->o_G2;
      const double c2 = dt * dt * it->c_u2;
      if (it->mode == MODE_KR_FULL) {
        k_gemv(2 * np, n, S, a, y, 0); /* y = alpha1 a, y+np = Q a */
        for (uint32_t i = 0; i < n; ++i) {
          u1[i] = u[i] + dt * v[i] + c2 * y[i];
          v1[i] = v[i] + dt * y[i];
          z[i] = y[np + i];
        }
        if (!it->c_zero) k_gemv(np, n, G2, v, z, 1); /* z = Q a + G1 C v */
      } else {
        k_gemv(np, n, S, a, y, 0); /* y = alpha1 a */
        for (uint32_t i = 0; i < n; ++i) {
          u1[i] = u[i] + dt * v[i] + c2 * y[i];
          v1[i] = v[i] + dt * y[i];
        }
        if (it->mode == MODE_CR) {
          if (!it->c_zero)
            k_gemv(np, n, G2, v1, z, 0); /* z = M^-1 C v1 */
          else
            memset(z, 0, sizeof(double) * n);
        } else { /* MODE_KR_DIAGM: z = C v_w + M alpha3 a, G1 applied at correct */
          const double af = it->par.alpha_f, cw = (1.0 - af) * dt,
                       d = it->par.alpha_m - af;
          for (uint32_t i = 0; i < n; ++i) {
            w[i] = v[i] + cw * y[i];
            z[i] = it->mdiag[i] * (d * y[i] + af * a[i]);
          }
          if (!it->c_zero) k_gemv(np, n, G2, w, z, 1);
        }
      }
      break;
    }
    case RTHS_INT_NEWMARK_EXPLICIT: {
      const double c1 = (1.0 - it->par.gamma) * dt;
      for (uint32_t i = 0; i < n; ++i) {
        u1[i] = u[i] + dt * v[i] + 0.5 * dt * dt * a[i];
        w[i] = v[i] + c1 * a[i];
      }
      if (!it->c_zero)
        k_gemv(np, n, it->pool + it->o_G2, w, z, 0);
      else
        memset(z, 0, sizeof(double) * n);
      break;
    }
    default: { /* NEWMARK_MOD: eqs. 6-9 (eq. 13 right-hand side after the first step) */
      if (!F_next) return RTHS_E_NULL;
      if (!vec_finite(n, F_next)) return RTHS_E_NONFINITE;
      for (uint32_t i = 0; i < n; ++i) {
        w[i] = (F_next[i] - it->F0[i]) - it->dfe[i];
        w[n + i] = v[i];
        w[2 * n + i] = a[i];
      }
      double *du = it->du;
      if (it->step == 0 && it->o_T != (size_t)-1) {
        k_gemv(np, 3 * n, it->pool + it->o_Pn, w, y, 0);
        k_gemv(np, n, it->pool + it->o_T, y, du, 0);
      } else {
        k_gemv(np, 3 * n, it->pool + it->o_Pn, w, du, 0);
      }
      for (uint32_t i = 0; i < n; ++i) u1[i] = u[i] + du[i];
      break;
    }
  }
  if (!vec_finite(n, u1)) return RTHS_E_INT_DIVERGED;
  memcpy(u_next, u1, sizeof(double) * n);
  it->phase = RTHS_INT_PH_PREDICTED;
  return RTHS_OK;
}



/* ---- correct ----------------------------------------------------------------------- */

static rths_status correct_base(rths_integrator *it, const double *R_next,
                                const double *F_next, const double *Rexp_next) {
  if (!it || !R_next || !F_next) return RTHS_E_NULL;
  if (!prepared(it)) return RTHS_E_INT_NOT_PREPARED;
  if (it->phase != RTHS_INT_PH_PREDICTED) return RTHS_E_INT_SEQUENCE;
  const uint32_t n = it->n;
  if (!vec_finite(n, R_next) || !vec_finite(n, F_next) ||
      (Rexp_next && !vec_finite(n, Rexp_next)))
    return RTHS_E_NONFINITE;
  const double dt = it->cfg.dt;
  const uint32_t np = it->ld;
  double *a1 = it->a1, *v1 = it->v1, *w = it->w, *z = it->z;
  const double *v = it->v, *a = it->a;
  switch (it->cfg.kind) {
    case RTHS_INT_NEWMARK_MOD: {
      const double *du = it->du;
      for (uint32_t i = 0; i < n; ++i) {
        v1[i] = v[i] + it->nm_cdu * du[i] + it->nm_cv * v[i] + it->nm_ca * a[i]; /* eq. 10 */
        w[i] = F_next[i] - R_next[i];
        w[n + i] = v1[i];
      }
      e_apply(it, w, w + n, a1); /* a1 = E1 (F1 - R1) + E2 v1 */
      break;
    }
    default: {
      const double wf1 = it->wf1, wf0 = it->wf0;
      for (uint32_t i = 0; i < n; ++i)
        w[i] = wf1 * (F_next[i] - R_next[i]) + wf0 * (it->F0[i] - it->R0[i]);
      if (it->mode == MODE_KR_DIAGM) {
        /* a1 = G1 (b - C v_w - M alpha3 a) */
        for (uint32_t i = 0; i < n; ++i) w[i] -= z[i];
        if (it->g1_diag)
          for (uint32_t i = 0; i < n; ++i) a1[i] = it->g1d[i] * w[i];
        else
          k_gemv(np, n, it->pool + it->o_G1, w, a1, 0);
      } else if (it->g1_diag) {
        for (uint32_t i = 0; i < n; ++i) a1[i] = it->g1d[i] * w[i] - z[i];
      } else {
        k_gemv(np, n, it->pool + it->o_G1, w, a1, 0);
        for (uint32_t i = 0; i < n; ++i) a1[i] -= z[i];
      }
      if (it->cfg.kind == RTHS_INT_NEWMARK_EXPLICIT) {
        const double g = it->par.gamma;
        for (uint32_t i = 0; i < n; ++i) v1[i] = v[i] + dt * ((1.0 - g) * a[i] + g * a1[i]);
      }
      break;
    }
  }
  if (!vec_finite(n, a1) || !vec_finite(n, v1)) return RTHS_E_INT_DIVERGED;
  for (uint32_t i = 0; i < n; ++i) {
    it->R1[i] = R_next[i];
    it->F1[i] = F_next[i];
    it->dfe1[i] = (Rexp_next ? Rexp_next[i] : 0.0) - it->Rexp0[i];
  }
  it->phase = RTHS_INT_PH_CORRECTED;
  return RTHS_OK;
}



/* ---- commit ------------------------------------------------------------------------ */

static rths_status commit_base(rths_integrator *it) {
  if (!it) return RTHS_E_NULL;
  if (!prepared(it)) return RTHS_E_INT_NOT_PREPARED;
  if (it->phase != RTHS_INT_PH_CORRECTED) return RTHS_E_INT_SEQUENCE;
  const size_t b = sizeof(double) * it->n;
  memcpy(it->u, it->u1, b);
  memcpy(it->v, it->v1, b);
  memcpy(it->a, it->a1, b);
  memcpy(it->R0, it->R1, b);
  memcpy(it->F0, it->F1, b);
  for (uint32_t i = 0; i < it->n; ++i) it->Rexp0[i] += it->dfe1[i];
  memcpy(it->dfe, it->dfe1, b); /* seed 001 eq. 12: used on the next right-hand side */
  it->step++;
  it->phase = RTHS_INT_PH_READY;
  return RTHS_OK;
}

/* ---- FUSED kernel (default) ------------------------------------------------------
 * The baseline's arithmetic, operation for operation (bit-identical results), with the
 * matrices in row-panel layout (each product reads one sequential stream) and the
 * vector work of a phase in one pass that also gathers the finiteness of the values it
 * reads or writes (exponent bits, branch-free, vectorised like the arithmetic). */

#define NF_EXP 0x7ff0000000000000ull
#define NF_ONE 0x0010000000000000ull
/* bit 63 of the result is set iff x is Inf or NaN (exponent all ones + 1 carries) */
static inline uint64_t nf_s(double x) {
  uint64_t b;
  memcpy(&b, &x, sizeof b);
  return (b & NF_EXP) + NF_ONE;
}
#define NF_BAD(bits) (((bits) >> 63) != 0)
static const double ZERO_N[RTHS_MAX_DOF]; /* a NULL optional force, read as zeros */

#define LD_S(p) ((p)[i])
#define ST_S(p, x) ((p)[i] = (x))
#if RTHS_INT_VEC
typedef uint64_t vu __attribute__((vector_size(sizeof(vd))));
static inline vu nf_v(vd x) {
  vu b;
  memcpy(&b, &x, sizeof b);
  return (b & NF_EXP) + NF_ONE;
}
static inline uint64_t vu_or(vu x) {
  uint64_t r = 0;
  for (int k = 0; k < VW; ++k) r |= x[k];
  return r;
}
#define LD_V(p) vld((p) + i)
#define ST_V(p, x) vst((p) + i, (x))
/* for i in [0, n): BODY(type, load, store, finite-bits, accumulator), vectors then a
 * scalar tail; the finite bits are OR-ed into `bad` */
#define VLOOP(n, BODY)                                     \
  do {                                                     \
    vu bv_ = {0};                                          \
    uint32_t i = 0;                                        \
    for (; i + VW <= (n); i += VW) BODY(vd, LD_V, ST_V, nf_v, bv_) \
    uint64_t bs_ = vu_or(bv_);                             \
    for (; i < (n); ++i) BODY(double, LD_S, ST_S, nf_s, bs_) \
    bad |= bs_;                                            \
  } while (0)
#else
#define VLOOP(n, BODY)                                     \
  do {                                                     \
    uint64_t bs_ = 0;                                      \
    for (uint32_t i = 0; i < (n); ++i) BODY(double, LD_S, ST_S, nf_s, bs_) \
    bad |= bs_;                                            \
  } while (0)
#endif

static rths_status predict_fused(rths_integrator *it, const double *F_next, double *u_next) {
  if (!it || !u_next) return RTHS_E_NULL;
  if (!prepared(it)) return RTHS_E_INT_NOT_PREPARED;
  if (it->phase != RTHS_INT_PH_READY) return RTHS_E_INT_SEQUENCE;
  const uint32_t n = it->n, np = it->ld;
  const double dt = it->cfg.dt;
  const double *u = it->u, *v = it->v, *a = it->a;
  double *u1 = it->u1, *v1 = it->v1, *z = it->z, *y = it->y, *w = it->w;
  const rths_int_env *ev = it->env;
  uint64_t bad = 0;
  switch (it->cfg.kind) {
    case RTHS_INT_CR:
    case RTHS_INT_KR_ALPHA:
    case RTHS_INT_MKR_ALPHA: {
      const double *S = it->pool + it->o_S, *G2 = it->pool + it->o_G2;
      const double c2 = dt * dt * it->c_u2;
      if (it->mode == MODE_KR_DIAGM) { /* z = C v_w + M alpha3 a, G1 applied at correct */
        k_gemv_pm(np, n, n, S, ev + RTHS_INT_M_S, a, y, 0); /* y = alpha1 a */
        const double af = it->par.alpha_f, cw = (1.0 - af) * dt, d = it->par.alpha_m - af;
        const double *md = it->mdiag;
#define BODY(T, L, S_, NF, B)                          \
  {                                                    \
    const T yi = L(y), vi = L(v);                      \
    const T ui = L(u) + dt * vi + c2 * yi;             \
    S_(u1, ui);                                        \
    S_(v1, vi + dt * yi);                              \
    S_(w, vi + cw * yi);                               \
    S_(z, L(md) * (d * yi + af * L(a)));               \
    B |= NF(ui);                                       \
  }
        VLOOP(n, BODY);
#undef BODY
        if (!it->c_zero) k_gemv_pm(np, n, n, G2, ev + RTHS_INT_M_G2, w, z, 1);
      } else if (it->mode == MODE_KR_FULL) {
        k_gemv_pm(2 * np, n, n, S, ev + RTHS_INT_M_S, a, y, 0); /* y = alpha1 a, y+np = Q a */
        const double *q = y + np;
#define BODY(T, L, S_, NF, B)                          \
  {                                                    \
    const T yi = L(y), vi = L(v);                      \
    const T ui = L(u) + dt * vi + c2 * yi;             \
    S_(u1, ui);                                        \
    S_(v1, vi + dt * yi);                              \
    S_(z, L(q));                                       \
    B |= NF(ui);                                       \
  }
        VLOOP(n, BODY);
#undef BODY
        if (!it->c_zero) k_gemv_pm(np, n, n, G2, ev + RTHS_INT_M_G2, v, z, 1); /* z = Q a + G1 C v */
      } else { /* MODE_CR: z = M^-1 C v1 */
        k_gemv_pm(np, n, n, S, ev + RTHS_INT_M_S, a, y, 0);
#define BODY(T, L, S_, NF, B)                          \
  {                                                    \
    const T yi = L(y), vi = L(v);                      \
    const T ui = L(u) + dt * vi + c2 * yi;             \
    S_(u1, ui);                                        \
    S_(v1, vi + dt * yi);                              \
    B |= NF(ui);                                       \
  }
        VLOOP(n, BODY);
#undef BODY
        if (!it->c_zero)
          k_gemv_pm(np, n, n, G2, ev + RTHS_INT_M_G2, v1, z, 0);
        else
          memset(z, 0, sizeof(double) * n);
      }
      break;
    }
    case RTHS_INT_NEWMARK_EXPLICIT: {
      const double c1 = (1.0 - it->par.gamma) * dt;
#define BODY(T, L, S_, NF, B)                          \
  {                                                    \
    const T ui = L(u) + dt * L(v) + 0.5 * dt * dt * L(a); \
    S_(u1, ui);                                        \
    S_(w, L(v) + c1 * L(a));                           \
    B |= NF(ui);                                       \
  }
      VLOOP(n, BODY);
#undef BODY
      if (!it->c_zero)
        k_gemv_pm(np, n, n, it->pool + it->o_G2, ev + RTHS_INT_M_G2, w, z, 0);
      else
        memset(z, 0, sizeof(double) * n);
      break;
    }
    default: { /* NEWMARK_MOD: eqs. 6-9 (eq. 13 right-hand side after the first step) */
      if (!F_next) return RTHS_E_NULL;
      const double *F0 = it->F0, *dfe = it->dfe;
      double *w1 = w + n, *w2 = w + 2 * n;
#define BODY(T, L, S_, NF, B)                          \
  {                                                    \
    const T fi = L(F_next);                            \
    S_(w, (fi - L(F0)) - L(dfe));                      \
    S_(w1, L(v));                                      \
    S_(w2, L(a));                                      \
    B |= NF(fi);                                       \
  }
      VLOOP(n, BODY);
#undef BODY
      if (NF_BAD(bad)) return RTHS_E_NONFINITE;
      double *du = it->du;
      if (it->step == 0 && it->o_T != (size_t)-1) {
        k_gemv_pm(np, 3 * n, 3 * n, it->pool + it->o_Pn, ev + RTHS_INT_M_PN, w, y, 0);
        k_gemv_pm(np, n, n, it->pool + it->o_T, ev + RTHS_INT_M_T, y, du, 0);
      } else {
        k_gemv_pm(np, 3 * n, 3 * n, it->pool + it->o_Pn, ev + RTHS_INT_M_PN, w, du, 0);
      }
#define BODY(T, L, S_, NF, B)                          \
  {                                                    \
    const T ui = L(u) + L(du);                         \
    S_(u1, ui);                                        \
    B |= NF(ui);                                       \
  }
      VLOOP(n, BODY);
#undef BODY
      break;
    }
  }
  if (NF_BAD(bad)) return RTHS_E_INT_DIVERGED;
  memcpy(u_next, u1, sizeof(double) * n);
  it->phase = RTHS_INT_PH_PREDICTED;
  return RTHS_OK;
}

static rths_status correct_fused(rths_integrator *it, const double *R_next,
                                 const double *F_next, const double *Rexp_next) {
  if (!it || !R_next || !F_next) return RTHS_E_NULL;
  if (!prepared(it)) return RTHS_E_INT_NOT_PREPARED;
  if (it->phase != RTHS_INT_PH_PREDICTED) return RTHS_E_INT_SEQUENCE;
  const uint32_t n = it->n, np = it->ld;
  const double dt = it->cfg.dt;
  double *a1 = it->a1, *v1 = it->v1, *w = it->w, *z = it->z;
  double *R1 = it->R1, *F1 = it->F1, *dfe1 = it->dfe1;
  const double *v = it->v, *a = it->a, *F0 = it->F0, *R0 = it->R0, *Rexp0 = it->Rexp0;
  const double *Rx = Rexp_next ? Rexp_next : ZERO_N;
  uint64_t bad = 0;
  /* the inputs are kept for commit (R1, F1, dfe1: scratch until then) */
  if (it->cfg.kind == RTHS_INT_NEWMARK_MOD) {
    const double *du = it->du;
    const double cdu = it->nm_cdu, cv = it->nm_cv, ca = it->nm_ca;
    double *wv = w + n;
#define BODY(T, L, S_, NF, B)                                    \
  {                                                              \
    const T ri = L(R_next), fi = L(F_next), xi = L(Rx), vi = L(v); \
    const T v1i = vi + cdu * L(du) + cv * vi + ca * L(a);        \
    S_(v1, v1i);                                                 \
    S_(w, fi - ri);                                              \
    S_(wv, v1i);                                                 \
    S_(R1, ri);                                                  \
    S_(F1, fi);                                                  \
    S_(dfe1, xi - L(Rexp0));                                     \
    B |= NF(ri) | NF(fi) | NF(xi);                               \
  }
    VLOOP(n, BODY);
#undef BODY
    if (NF_BAD(bad)) return RTHS_E_NONFINITE;
    if (it->e1_src == RTHS_INT_E_DIAG) { /* a1 = E1 (F1 - R1) + E2 v1 */
      const double *mi = it->minv;
#define BODY(T, L, S_, NF, B) { S_(a1, L(mi) * L(w) + 0.0); }
      VLOOP(n, BODY);
#undef BODY
    } else {
      k_gemv_pm(np, n, n, it->pool + it->o_E1, it->env + RTHS_INT_M_E, w, a1, 0);
    }
    if (!it->c_zero) k_gemv_pm(np, n, n, it->pool + it->o_E2, it->env + RTHS_INT_M_E2, wv, a1, 1);
  } else {
    const double wf1 = it->wf1, wf0 = it->wf0;
    const int diagm = it->mode == MODE_KR_DIAGM;
    if (diagm) { /* a1 = G1 (b - C v_w - M alpha3 a) */
#define BODY(T, L, S_, NF, B)                                    \
  {                                                              \
    const T ri = L(R_next), fi = L(F_next), xi = L(Rx);          \
    S_(w, (wf1 * (fi - ri) + wf0 * (L(F0) - L(R0))) - L(z));     \
    S_(R1, ri);                                                  \
    S_(F1, fi);                                                  \
    S_(dfe1, xi - L(Rexp0));                                     \
    B |= NF(ri) | NF(fi) | NF(xi);                               \
  }
      VLOOP(n, BODY);
#undef BODY
    } else {
#define BODY(T, L, S_, NF, B)                                    \
  {                                                              \
    const T ri = L(R_next), fi = L(F_next), xi = L(Rx);          \
    S_(w, wf1 * (fi - ri) + wf0 * (L(F0) - L(R0)));              \
    S_(R1, ri);                                                  \
    S_(F1, fi);                                                  \
    S_(dfe1, xi - L(Rexp0));                                     \
    B |= NF(ri) | NF(fi) | NF(xi);                               \
  }
      VLOOP(n, BODY);
#undef BODY
    }
    if (NF_BAD(bad)) return RTHS_E_NONFINITE;
    const double *g1d = it->g1d;
    if (it->g1_diag) {
      if (diagm) {
#define BODY(T, L, S_, NF, B) { S_(a1, L(g1d) * L(w)); }
        VLOOP(n, BODY);
#undef BODY
      } else {
#define BODY(T, L, S_, NF, B) { S_(a1, L(g1d) * L(w) - L(z)); }
        VLOOP(n, BODY);
#undef BODY
      }
    } else {
      k_gemv_pm(np, n, n, it->pool + it->o_G1, it->env + RTHS_INT_M_G1, w, a1, 0);
      if (!diagm) {
#define BODY(T, L, S_, NF, B) { S_(a1, L(a1) - L(z)); }
        VLOOP(n, BODY);
#undef BODY
      }
    }
    if (it->cfg.kind == RTHS_INT_NEWMARK_EXPLICIT) {
      const double g = it->par.gamma;
#define BODY(T, L, S_, NF, B) { S_(v1, L(v) + dt * ((1.0 - g) * L(a) + g * L(a1))); }
      VLOOP(n, BODY);
#undef BODY
    }
  }
  bad = 0;
#define BODY(T, L, S_, NF, B) { B |= NF(L(a1)) | NF(L(v1)); }
  VLOOP(n, BODY);
#undef BODY
  if (NF_BAD(bad)) return RTHS_E_INT_DIVERGED;
  it->phase = RTHS_INT_PH_CORRECTED;
  return RTHS_OK;
}

/* ---- public step API: the kernel the integrator was prepared with ---------------- */

rths_status rths_int_predict_load(rths_integrator *it, const double *F_next, double *u_next) {
  if (it && prepared(it) && it->pm && it->n >= FUSED_MIN_N) return predict_fused(it, F_next, u_next);
  return predict_base(it, F_next, u_next);
}

rths_status rths_int_predict(rths_integrator *it, double *u_next) {
  return rths_int_predict_load(it, NULL, u_next);
}

rths_status rths_int_correct_exp(rths_integrator *it, const double *R_next,
                                 const double *F_next, const double *Rexp_next) {
  if (it && prepared(it) && it->pm && it->n >= FUSED_MIN_N)
    return correct_fused(it, R_next, F_next, Rexp_next);
  return correct_base(it, R_next, F_next, Rexp_next);
}

rths_status rths_int_correct(rths_integrator *it, const double *R_next, const double *F_next) {
  return rths_int_correct_exp(it, R_next, F_next, NULL);
}

rths_status rths_int_commit(rths_integrator *it) { return commit_base(it); }

/* ---- tangent update (NEWMARK_MOD, n <= RTHS_INT_TANGENT_MAX_DOF) ------------------- */

/* Gauss-Jordan inverse with partial pivoting, in place on a copy; n <= 32. */
static rths_status gj_inverse(uint32_t n, double *A, double *Ai) {
  double amax = 0.0;
  for (size_t k = 0; k < (size_t)n * n; ++k) amax = fmax(amax, fabs(A[k]));
  if (!(amax > 0.0)) return RTHS_E_INT_SINGULAR;
  for (uint32_t j = 0; j < n; ++j)
    for (uint32_t i = 0; i < n; ++i) Ai[i + j * n] = (i == j) ? 1.0 : 0.0;
  for (uint32_t k = 0; k < n; ++k) {
    uint32_t pr = k;
    double pv = fabs(A[k + k * n]);
    for (uint32_t i = k + 1; i < n; ++i)
      if (fabs(A[i + k * n]) > pv) {
        pv = fabs(A[i + k * n]);
        pr = i;
      }
    if (pv <= 1e-14 * amax) return RTHS_E_INT_SINGULAR;
    if (pr != k)
      for (uint32_t j = 0; j < n; ++j) {
        double t = A[k + j * n];
        A[k + j * n] = A[pr + j * n];
        A[pr + j * n] = t;
        t = Ai[k + j * n];
        Ai[k + j * n] = Ai[pr + j * n];
        Ai[pr + j * n] = t;
      }
    const double d = 1.0 / A[k + k * n];
    for (uint32_t j = 0; j < n; ++j) {
      A[k + j * n] *= d;
      Ai[k + j * n] *= d;
    }
    for (uint32_t i = 0; i < n; ++i) {
      if (i == k) continue;
      const double f = A[i + k * n];
      if (f == 0.0) continue;
      for (uint32_t j = 0; j < n; ++j) {
        A[i + j * n] -= f * A[k + j * n];
        Ai[i + j * n] -= f * Ai[k + j * n];
      }
    }
  }
  return RTHS_OK;
}

rths_status rths_int_set_tangent(rths_integrator *it, const double *K_T) {
  if (!it || !K_T) return RTHS_E_NULL;
  if (!prepared(it)) return RTHS_E_INT_NOT_PREPARED;
  if (it->cfg.kind != RTHS_INT_NEWMARK_MOD) return RTHS_E_INT_KIND;
  const uint32_t n = it->n, np = it->ld;
  if (n > RTHS_INT_TANGENT_MAX_DOF) return RTHS_E_CAPACITY;
  if (it->phase != RTHS_INT_PH_READY || it->step == 0) return RTHS_E_INT_SEQUENCE;
  if (!vec_finite(n * n, K_T)) return RTHS_E_NONFINITE;
  const double g = it->par.gamma, b = it->par.beta, dt = it->cfg.dt;
  const double cc = g / (b * dt), cm = 1.0 / (b * dt * dt);
  const double cvm = 1.0 / (b * dt), cvc = g / b, cam = 1.0 / (2.0 * b),
               cac = dt * (g / (2.0 * b) - 1.0);
  const size_t nn = (size_t)n * n;
  double *t = tan_base(it);
  double *Kb = t + 2 * nn, *Ki = t + 3 * nn, *Pn = t + 4 * nn;
  memset(Pn, 0, sizeof(double) * 3 * np * n);
  const double *M = t, *C = t + nn;
  for (size_t k = 0; k < (size_t)n * n; ++k) Kb[k] = K_T[k] + cc * C[k] + cm * M[k];
  const rths_status s = gj_inverse(n, Kb, Ki);
  if (s != RTHS_OK) return s;
  /* Pn = [Ki | Ki Av | Ki Aa], Av = M/(b dt) + g/b C, Aa = M/(2b) + dt(g/(2b) - 1) C;
   * element (i, c) of the packed Pn sits at ro[i] + c * rs[i] (either layout) */
  size_t ro[RTHS_INT_TANGENT_MAX_DOF], rs[RTHS_INT_TANGENT_MAX_DOF];
  for (uint32_t i0 = 0; i0 < n;) { /* one walk over the row panels */
    const uint32_t pr = it->pm ? panel_rows(np - i0) : np;
    for (uint32_t i = i0; i < n && i < i0 + pr; ++i) {
      ro[i] = it->pm ? (size_t)i0 * 3 * n + (i - i0) : i;
      rs[i] = pr;
    }
    i0 += it->pm ? pr : n;
  }
  for (uint32_t j = 0; j < n; ++j) {
    for (uint32_t i = 0; i < n; ++i) {
      double sv = 0.0, sa = 0.0;
      for (uint32_t k = 0; k < n; ++k) {
        const double kik = Ki[i + k * n];
        sv += kik * (cvm * M[k + j * n] + cvc * C[k + j * n]);
        sa += kik * (cam * M[k + j * n] + cac * C[k + j * n]);
      }
      Pn[ro[i] + j * rs[i]] = Ki[i + j * n];
      Pn[ro[i] + (n + j) * rs[i]] = sv;
      Pn[ro[i] + (2 * n + j) * rs[i]] = sa;
    }
  }
  if (!vec_finite(3 * np * n, Pn)) return RTHS_E_INT_SINGULAR;
  memcpy(it->pool + it->o_Pn, Pn, sizeof(double) * 3 * np * n);
  it->tangent_set = 1;
  return RTHS_OK;
}

/* ---- accessors --------------------------------------------------------------------- */

const double *rths_int_u(const rths_integrator *it) { return prepared(it) ? it->u : NULL; }
const double *rths_int_v(const rths_integrator *it) { return prepared(it) ? it->v : NULL; }
const double *rths_int_a(const rths_integrator *it) { return prepared(it) ? it->a : NULL; }
uint64_t rths_int_step(const rths_integrator *it) { return prepared(it) ? it->step : 0; }
const double *rths_int_v_next(const rths_integrator *it) {
  if (!prepared(it)) return NULL;
  if (it->phase == RTHS_INT_PH_CORRECTED) return it->v1;
  const rths_int_kind k = it->cfg.kind;
  if (it->phase == RTHS_INT_PH_PREDICTED &&
      (k == RTHS_INT_CR || k == RTHS_INT_KR_ALPHA || k == RTHS_INT_MKR_ALPHA))
    return it->v1;
  return NULL;
}
double rths_int_time(const rths_integrator *it) {
  return prepared(it) ? (double)it->step * it->cfg.dt : 0.0;
}
uint32_t rths_int_n(const rths_integrator *it) { return prepared(it) ? it->n : 0; }
size_t rths_int_step_bytes(const rths_integrator *it) {
  return prepared(it) ? it->step_bytes : 0;
}
size_t rths_int_pool_used(const rths_integrator *it) { return prepared(it) ? it->pool_used : 0; }
