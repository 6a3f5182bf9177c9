/* sparse_factor.c -- symbolic analysis (ordering choice, elimination tree, postorder,
 * column counts, supernodes with relaxed amalgamation, row structures) and the
 * left-looking supernodal numeric Cholesky factorization (rths/sparse.h).
 *
 * Configuration time only: static scratch, not reentrant.
 *
 * Cost model used to choose the ordering (and reported): a solve reads every stored
 * block value twice (forward and backward, 8 B each), every row index twice (4 B), and
 * pays a fixed overhead per supernode (loop set-up, the gather/scatter start):
 *   cost = 16 n_val + 8 n_rows + SN_OVERHEAD_B ns     (bytes-equivalent)
 * with the rows below each block padded to a multiple of RTHS_SP_PAD.
 * SN_OVERHEAD_B was calibrated with tests/bench/bench_fe.c (docs/fe.md). */
#include <math.h>
#include <string.h>

#include "sparse_int.h"

#define SN_OVERHEAD_B 160.0
#define PIVOT_REL 1e-12 /* pivot <= this times the column's own diagonal: singular */

/* relaxed amalgamation (CHOLMOD's defaults): merge a child supernode into its parent
 * when the merged block has <= NRELAX0 columns, or <= NRELAX1 columns and a zero
 * fraction below ZRELAX1, or <= NRELAX2 and below ZRELAX2, or any size below ZRELAX3 */
#ifndef NRELAX0
#define NRELAX0 4u
#endif
#ifndef NRELAX1
#define NRELAX1 16u
#endif
#define NRELAX2 48u
#ifndef ZRELAX1
#define ZRELAX1 0.8
#endif
#ifndef ZRELAX2
#define ZRELAX2 0.1
#endif
#define ZRELAX3 0.05

/* ---- static scratch ------------------------------------------------------------------ */
static uint32_t s_perm[RTHS_SP_MAX_N], s_iperm[RTHS_SP_MAX_N];
static uint32_t s_best_perm[RTHS_SP_MAX_N];
static int32_t s_parent[RTHS_SP_MAX_N], s_anc[RTHS_SP_MAX_N];
static uint32_t s_post[RTHS_SP_MAX_N], s_ipost[RTHS_SP_MAX_N];
static int32_t s_head[RTHS_SP_MAX_N], s_next[RTHS_SP_MAX_N];
static uint32_t s_stack[RTHS_SP_MAX_N];
static uint32_t s_cc[RTHS_SP_MAX_N];     /* column counts (incl. diagonal) */
static int32_t s_mark[RTHS_SP_MAX_N];
static uint32_t s_snf[RTHS_SP_MAX_N + 1]; /* supernode first columns */
static uint32_t s_col2sn[RTHS_SP_MAX_N];
static int32_t s_snpar[RTHS_SP_MAX_N];
static uint32_t s_map[RTHS_SP_MAX_N];
static uint32_t s_mapsn[RTHS_SP_MAX_N];
static uint32_t s_pos[RTHS_SP_MAX_N];

/* ---- elimination tree / postorder / counts for s_perm -------------------------------- */

static void etree(const rths_la_csr *A, uint32_t n) {
  for (uint32_t k = 0; k < n; ++k) {
    s_parent[k] = -1;
    s_anc[k] = -1;
    const uint32_t r = s_perm[k];
    for (uint32_t p = A->ptr[r]; p < A->ptr[r + 1]; ++p) {
      int32_t i = (int32_t)s_iperm[A->ind[p]];
      while (i != -1 && i < (int32_t)k) {
        const int32_t inext = s_anc[i];
        s_anc[i] = (int32_t)k;
        if (inext == -1) s_parent[i] = (int32_t)k;
        i = inext;
      }
    }
  }
}

/* postorder of the forest s_parent into s_post (CSparse cs_post, iterative) */
static void postorder(uint32_t n) {
  for (uint32_t j = 0; j < n; ++j) s_head[j] = -1;
  for (uint32_t jj = n; jj-- > 0;) {
    if (s_parent[jj] == -1) continue;
    s_next[jj] = s_head[s_parent[jj]];
    s_head[s_parent[jj]] = (int32_t)jj;
  }
  uint32_t k = 0;
  for (uint32_t j = 0; j < n; ++j) {
    if (s_parent[j] != -1) continue;
    int32_t top = 0;
    s_stack[0] = j;
    while (top >= 0) {
      const uint32_t p = s_stack[top];
      const int32_t c = s_head[p];
      if (c == -1) {
        --top;
        s_post[k++] = p;
      } else {
        s_head[p] = s_next[c];
        s_stack[++top] = (uint32_t)c;
      }
    }
  }
}

/* column counts by row subtrees (each row's pattern is the etree reach of its entries) */
static uint64_t col_counts(const rths_la_csr *A, uint32_t n) {
  for (uint32_t j = 0; j < n; ++j) {
    s_cc[j] = 1;
    s_mark[j] = -1;
  }
  for (uint32_t k = 0; k < n; ++k) {
    s_mark[k] = (int32_t)k;
    const uint32_t r = s_perm[k];
    for (uint32_t p = A->ptr[r]; p < A->ptr[r + 1]; ++p) {
      int32_t i = (int32_t)s_iperm[A->ind[p]];
      if (i >= (int32_t)k) continue;
      for (; s_mark[i] != (int32_t)k; i = s_parent[i]) {
        s_mark[i] = (int32_t)k;
        s_cc[i]++;
      }
    }
  }
  uint64_t nnz = 0;
  for (uint32_t j = 0; j < n; ++j) nnz += s_cc[j];
  return nnz;
}

/* symbolic factor of s_perm up to the supernode partition: s_perm becomes postordered,
 * s_parent / s_cc follow it, s_snf[0..ns] the supernodes.  Returns ns. */
static uint32_t symbolic_partition(const rths_la_csr *A, uint32_t n, uint64_t *nnz_l,
                                   uint64_t *n_val, uint64_t *n_rows, uint64_t *n_alloc) {
  for (uint32_t k = 0; k < n; ++k) s_iperm[s_perm[k]] = k;
  etree(A, n);
  postorder(n);
  /* compose: renumbered index t <- earlier index s_post[t] */
  for (uint32_t t = 0; t < n; ++t) s_ipost[s_post[t]] = t;
  for (uint32_t t = 0; t < n; ++t) s_stack[t] = s_perm[s_post[t]];
  for (uint32_t t = 0; t < n; ++t) {
    const int32_t p = s_parent[s_post[t]];
    s_anc[t] = (p < 0) ? -1 : (int32_t)s_ipost[p];
  }
  for (uint32_t t = 0; t < n; ++t) {
    s_perm[t] = s_stack[t];
    s_parent[t] = s_anc[t];
    s_iperm[s_perm[t]] = t;
  }
  *nnz_l = col_counts(A, n);
  /* fundamental supernodes, merged on the fly with relaxed amalgamation:
   * the current supernode [f, l) absorbs the next column l when parent(l-1) == l and
   * either the structures nest exactly (cc[l-1] == cc[l] + 1) or the zero budget
   * allows it */
  uint32_t ns = 0;
  uint64_t true_nz = 0; /* true nonzeros of the current supernode */
  uint32_t f = 0;
  s_snf[0] = 0;
  true_nz = s_cc[0];
  for (uint32_t l = 1; l <= n; ++l) {
    int merge = 0;
    if (l < n && s_parent[l - 1] == (int32_t)l) {
      if (s_cc[l - 1] == s_cc[l] + 1) {
        merge = 1;
      } else {
        /* merged block: columns f..l (nc), rows below = cc[l] - 1 */
        const uint64_t nc = (uint64_t)(l - f + 1);
        const uint64_t nr = (uint64_t)s_cc[l] - 1u;
        const uint64_t stored = nc * (nc + 1) / 2 + nc * nr;
        const uint64_t tnz = true_nz + s_cc[l];
        const double z = (double)(stored - tnz) / (double)stored;
        if (nc <= NRELAX0 || (nc <= NRELAX1 && z < ZRELAX1) || (nc <= NRELAX2 && z < ZRELAX2) ||
            z < ZRELAX3)
          merge = 1;
      }
    }
    if (merge) {
      true_nz += s_cc[l];
      continue;
    }
    s_snf[++ns] = l;
    f = l;
    if (l < n) true_nz = s_cc[l];
  }
  uint64_t nv = 0, nrw = 0, na = 0;
  for (uint32_t J = 0; J < ns; ++J) {
    const uint64_t nc = s_snf[J + 1] - s_snf[J];
    const uint64_t nr0 = (uint64_t)s_cc[s_snf[J + 1] - 1] - 1u;
    const uint64_t nr = (nr0 + RTHS_SP_PAD - 1) / RTHS_SP_PAD * RTHS_SP_PAD;
    nv += nc * (nc + 1) / 2 + nc * nr;
    nrw += nr;
    na += (nc + nr) * nc;
  }
  *n_val = nv;
  *n_rows = nrw;
  *n_alloc = na;
  return ns;
}

static double cost_of(uint64_t n_val, uint64_t n_rows, uint32_t ns) {
  return 16.0 * (double)n_val + 8.0 * (double)n_rows + SN_OVERHEAD_B * (double)ns;
}

/* heap sort of a short uint32 list */
static void sift_u(uint32_t *x, uint32_t s, uint32_t e) {
  uint32_t r = s;
  for (;;) {
    uint32_t c = 2 * r + 1;
    if (c >= e) return;
    if (c + 1 < e && x[c] < x[c + 1]) ++c;
    if (x[r] >= x[c]) return;
    const uint32_t t = x[r];
    x[r] = x[c];
    x[c] = t;
    r = c;
  }
}
static void sort_u(uint32_t *x, uint32_t m) {
  if (m < 2) return;
  for (uint32_t s = m / 2; s-- > 0;) sift_u(x, s, m);
  for (uint32_t e = m - 1; e > 0; --e) {
    const uint32_t t = x[0];
    x[0] = x[e];
    x[e] = t;
    sift_u(x, 0, e);
  }
}

rths_status rths_la_sp_analyze(rths_la_sp_sym *sym, const rths_la_csr *A, uint32_t order,
                               rths_la_sp_report *rep) {
  if (!sym || !A || !A->ptr || !A->ind) return RTHS_E_NULL;
  const uint32_t n = A->n;
  if (n == 0) return RTHS_E_SIZE;
  if (n > RTHS_SP_MAX_N || A->nnz > RTHS_SP_MAX_NNZ) return RTHS_E_CAPACITY;
  if (order > RTHS_LA_ORDER_ND) return RTHS_E_RANGE;
  {
    const rths_la_csr pat = {A->n, A->nnz, A->ptr, A->ind, NULL};
    const rths_status s = rths_la_csr_check(&pat, 1);
    if (s != RTHS_OK) return RTHS_E_LA_PATTERN;
  }
  /* every diagonal entry present */
  for (uint32_t i = 0; i < n; ++i) {
    int d = 0;
    for (uint32_t p = A->ptr[i]; p < A->ptr[i + 1]; ++p)
      if (A->ind[p] == i) d = 1;
    if (!d) return RTHS_E_LA_PATTERN;
  }
  rths_la_sp_report r;
  memset(&r, 0, sizeof r);
  uint32_t best = 0;
  double best_cost = -1.0;
  for (uint32_t o = RTHS_LA_ORDER_NATURAL; o <= RTHS_LA_ORDER_ND; ++o) {
    if (order != RTHS_LA_ORDER_AUTO && o != order) continue;
    uint32_t nsup = 0;
    rths_status s = rths_la_sp_order(A, o, s_perm, &nsup);
    if (s != RTHS_OK) return s;
    if (o != RTHS_LA_ORDER_NATURAL) r.n_super = nsup;
    uint64_t nnz = 0, nv = 0, nrw = 0, na = 0;
    const uint32_t ns = symbolic_partition(A, n, &nnz, &nv, &nrw, &na);
    r.nnz_l[o] = nnz;
    r.ns[o] = ns;
    r.cost[o] = cost_of(nv, nrw, ns);
    if (best_cost < 0.0 || r.cost[o] < best_cost) {
      best_cost = r.cost[o];
      best = o;
      memcpy(s_best_perm, s_perm, sizeof(uint32_t) * n);
    }
  }
  /* the chosen ordering (already postordered: symbolic_partition is idempotent) */
  memcpy(s_perm, s_best_perm, sizeof(uint32_t) * n);
  uint64_t nnz = 0, nv = 0, nrw = 0, na = 0;
  const uint32_t ns = symbolic_partition(A, n, &nnz, &nv, &nrw, &na);
  if (na > RTHS_SP_MAX_FACTOR || nrw > RTHS_SP_MAX_FACTOR) {
    if (rep) *rep = r;
    return RTHS_E_CAPACITY;
  }
  /* supernode of each column, parent supernodes */
  for (uint32_t J = 0; J < ns; ++J)
    for (uint32_t j = s_snf[J]; j < s_snf[J + 1]; ++j) s_col2sn[j] = J;
  for (uint32_t J = 0; J < ns; ++J) {
    const int32_t p = s_parent[s_snf[J + 1] - 1];
    s_snpar[J] = (p < 0) ? -1 : (int32_t)s_col2sn[p];
  }
  /* children lists of supernodes */
  for (uint32_t J = 0; J < ns; ++J) s_head[J] = -1;
  for (uint32_t J = ns; J-- > 0;) {
    if (s_snpar[J] < 0) continue;
    s_next[J] = s_head[s_snpar[J]];
    s_head[s_snpar[J]] = (int32_t)J;
  }
  /* row structures, bottom-up: A's rows below the block + the children's rows */
  for (uint32_t i = 0; i < n; ++i) s_mark[i] = -1;
  uint32_t *rows = sym->rows;
  uint32_t off = 0, max_nt = 0;
  uint64_t voff = 0;
  /* write into sym only now: everything below cannot fail */
  for (uint32_t J = 0; J < ns; ++J) {
    const uint32_t f = s_snf[J], l = s_snf[J + 1];
    const uint32_t r0 = off;
    for (uint32_t j = f; j < l; ++j) {
      const uint32_t c = s_perm[j];
      for (uint32_t p = A->ptr[c]; p < A->ptr[c + 1]; ++p) {
        const uint32_t i = s_iperm[A->ind[p]];
        if (i >= l && s_mark[i] != (int32_t)J) {
          s_mark[i] = (int32_t)J;
          rows[off++] = i;
        }
      }
    }
    for (int32_t C = s_head[J]; C != -1; C = s_next[C]) {
      for (uint32_t p = sym->sn_row[C]; p < sym->sn_row[C] + sym->sn_nr[C]; ++p) {
        const uint32_t i = rows[p];
        if (i >= l && s_mark[i] != (int32_t)J) {
          s_mark[i] = (int32_t)J;
          rows[off++] = i;
        }
      }
    }
    sort_u(rows + r0, off - r0);
    sym->sn_nr[J] = off - r0;
    while ((off - r0) % RTHS_SP_PAD) rows[off++] = n; /* dummy row: zero values */
    sym->sn_first[J] = f;
    sym->sn_row[J] = r0;
    sym->sn_row[J + 1] = off;
    sym->sn_val[J] = (uint32_t)voff;
    const uint32_t nc = l - f, nt = nc + (off - r0);
    voff += (uint64_t)nt * nc;
    if (nt > max_nt) max_nt = nt;
  }
  sym->sn_first[ns] = n;
  sym->sn_val[ns] = (uint32_t)voff;
  sym->n = n;
  sym->ns = ns;
  sym->order = best;
  sym->max_nt = max_nt;
  sym->n_rows = off;
  sym->nnz_l = nnz;
  sym->n_val = nv;
  sym->n_alloc = voff;
  sym->cost = cost_of(nv, off, ns);
  sym->identity = 1;
  for (uint32_t k = 0; k < n; ++k) {
    sym->perm[k] = s_perm[k];
    sym->iperm[k] = s_iperm[k];
    if (s_perm[k] != k) sym->identity = 0;
  }
  if (rep) *rep = r;
  return RTHS_OK;
}

/* ---- numeric factorization ------------------------------------------------------------- */

/* Partitioned-inverse form of one factored block [L_JJ; L_RJ] (column-major, height nt):
 * L_JJ is replaced by its inverse X = L_JJ^-1 (lower triangular) and L_RJ by
 * W = L_RJ X.  The solves then need no triangular recurrence inside a block (no chain of
 * dependent divisions): forward y_J = X b_J, b_R -= W b_J; backward
 * x_J = X^T y_J - W^T x_R (sparse_solve.c).  The strictly upper part stays zero. */
static double s_tmp[RTHS_SP_MAX_N];
static void inverse_form(double *B, uint32_t nc, uint32_t nt) {
  /* X column by column: column j of X needs columns >= j of L only */
  for (uint32_t j = 0; j < nc; ++j) {
    s_tmp[j] = 1.0 / B[j + (size_t)j * nt];
    for (uint32_t i = j + 1; i < nc; ++i) {
      double s = 0.0;
      for (uint32_t k = j; k < i; ++k) s += B[i + (size_t)k * nt] * s_tmp[k];
      s_tmp[i] = -s / B[i + (size_t)i * nt];
    }
    for (uint32_t i = j; i < nc; ++i) B[i + (size_t)j * nt] = s_tmp[i];
  }
  /* W = L_RJ X, row by row: w_r[j] = sum_{k >= j} l_r[k] X[k][j] */
  for (uint32_t r = nc; r < nt; ++r) {
    for (uint32_t j = 0; j < nc; ++j) {
      double s = 0.0;
      for (uint32_t k = j; k < nc; ++k) s += B[r + (size_t)k * nt] * B[k + (size_t)j * nt];
      s_tmp[j] = s;
    }
    for (uint32_t j = 0; j < nc; ++j) B[r + (size_t)j * nt] = s_tmp[j];
  }
}

rths_status rths_la_sp_factor(const rths_la_sp_sym *sym, const rths_la_csr *A, double *val,
                              uint64_t cap, uint32_t *bad_col) {
  if (!sym || !A || !A->ptr || !A->ind || !A->val || !val) return RTHS_E_NULL;
  const uint32_t n = sym->n, ns = sym->ns;
  if (A->n != n || n == 0) return RTHS_E_SIZE;
  if (cap < sym->n_alloc) return RTHS_E_CAPACITY;
  for (uint32_t p = 0; p < A->nnz; ++p)
    if (!isfinite(A->val[p])) return RTHS_E_NONFINITE;
  for (uint32_t J = 0; J < ns; ++J)
    for (uint32_t j = sym->sn_first[J]; j < sym->sn_first[J + 1]; ++j) s_col2sn[j] = J;
  for (uint32_t J = 0; J < ns; ++J) s_head[J] = -1;
  for (uint32_t i = 0; i < n; ++i) s_mapsn[i] = UINT32_MAX;
  for (uint32_t J = 0; J < ns; ++J) {
    const uint32_t f = sym->sn_first[J], l = sym->sn_first[J + 1], nc = l - f;
    const uint32_t *rw = sym->rows + sym->sn_row[J];
    const uint32_t nr = sym->sn_nr[J], nt = nc + (sym->sn_row[J + 1] - sym->sn_row[J]);
    double *B = val + sym->sn_val[J];
    memset(B, 0, sizeof(double) * (size_t)nt * nc);
    for (uint32_t i = 0; i < nc; ++i) {
      s_map[f + i] = i;
      s_mapsn[f + i] = J;
    }
    for (uint32_t k = 0; k < nr; ++k) {
      s_map[rw[k]] = nc + k;
      s_mapsn[rw[k]] = J;
    }
    /* A's lower entries of these columns */
    for (uint32_t j = f; j < l; ++j) {
      const uint32_t c = sym->perm[j];
      for (uint32_t p = A->ptr[c]; p < A->ptr[c + 1]; ++p) {
        const uint32_t i = sym->iperm[A->ind[p]];
        if (i < j) continue;
        if (s_mapsn[i] != J) return RTHS_E_LA_PATTERN;
        B[s_map[i] + (size_t)(j - f) * nt] += A->val[p];
      }
    }
    /* updates from the descendants whose next rows fall in [f, l) */
    int32_t K = s_head[J];
    while (K != -1) {
      const int32_t Knext = s_next[K];
      const uint32_t fK = sym->sn_first[K], ncK = sym->sn_first[K + 1] - fK;
      const uint32_t *rwK = sym->rows + sym->sn_row[K];
      const uint32_t nrK = sym->sn_nr[K], ntK = ncK + (sym->sn_row[K + 1] - sym->sn_row[K]);
      const double *BK = val + sym->sn_val[K];
      const uint32_t p0 = s_pos[K];
      uint32_t p1 = p0;
      while (p1 < nrK && rwK[p1] < l) ++p1;
      for (uint32_t b = p0; b < p1; ++b) {
        const size_t cj = (size_t)(rwK[b] - f) * nt;
        for (uint32_t a = b; a < nrK; ++a) {
          double s = 0.0;
          for (uint32_t k = 0; k < ncK; ++k)
            s += BK[ncK + a + (size_t)k * ntK] * BK[ncK + b + (size_t)k * ntK];
          B[s_map[rwK[a]] + cj] -= s;
        }
      }
      s_pos[K] = p1;
      if (p1 < nrK) {
        const uint32_t J2 = s_col2sn[rwK[p1]];
        s_next[K] = s_head[J2];
        s_head[J2] = K;
      }
      K = Knext;
    }
    /* dense Cholesky of the block [B_JJ; B_RJ] */
    for (uint32_t j = 0; j < nc; ++j) {
      /* the column's original diagonal, for the relative pivot test */
      const uint32_t c = sym->perm[f + j];
      double ajj = 0.0;
      for (uint32_t p = A->ptr[c]; p < A->ptr[c + 1]; ++p)
        if (A->ind[p] == c) ajj = A->val[p];
      const double d = B[j + (size_t)j * nt];
      if (!(d > PIVOT_REL * fabs(ajj)) || !isfinite(d) || !(ajj > 0.0)) {
        if (bad_col) *bad_col = c;
        return RTHS_E_LA_NOT_SPD;
      }
      const double ljj = sqrt(d), inv = 1.0 / ljj;
      B[j + (size_t)j * nt] = ljj;
      double *cj = B + (size_t)j * nt;
      for (uint32_t i = j + 1; i < nt; ++i) cj[i] *= inv;
      for (uint32_t k = j + 1; k < nc; ++k) {
        const double s = cj[k];
        if (s == 0.0) continue;
        double *ck = B + (size_t)k * nt;
        for (uint32_t i = k; i < nt; ++i) ck[i] -= cj[i] * s;
      }
    }
    if (nr > 0) {
      s_pos[J] = 0;
      const uint32_t J2 = s_col2sn[rw[0]];
      s_next[J] = s_head[J2];
      s_head[J2] = (int32_t)J;
    }
  }
  /* every block to its partitioned-inverse form (the descendants' L_RK were needed by
   * the updates above, so only now) */
  for (uint32_t J = 0; J < ns; ++J) {
    const uint32_t nc = sym->sn_first[J + 1] - sym->sn_first[J];
    const uint32_t nt = nc + (sym->sn_row[J + 1] - sym->sn_row[J]);
    inverse_form(val + sym->sn_val[J], nc, nt);
  }
  return RTHS_OK;
}
