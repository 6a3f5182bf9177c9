/* sparse_build.c -- CSR assembly, linear combinations, checks and the product y = A x
 * (rths/sparse.h).  Assembly is configuration-time code (static scratch, not
 * reentrant); rths_la_csr_gemv is a per-step kernel. */
#include <math.h>
#include <string.h>

#include "rths/sparse.h"

/* configuration-time scratch */
static uint32_t s_cnt[RTHS_SP_MAX_N + 1];
static uint32_t s_col[RTHS_SP_MAX_NNZ];
static double s_v[RTHS_SP_MAX_NNZ];
static int32_t s_mark[RTHS_SP_MAX_N];
static double s_acc[RTHS_SP_MAX_N];

/* sort the (col, val) pairs of one row by column (rows are short: insertion sort) */
static void sort_row(uint32_t *c, double *v, uint32_t m) {
  for (uint32_t a = 1; a < m; ++a) {
    const uint32_t cc = c[a];
    const double vv = v ? v[a] : 0.0;
    uint32_t b = a;
    while (b > 0 && c[b - 1] > cc) {
      c[b] = c[b - 1];
      if (v) v[b] = v[b - 1];
      --b;
    }
    c[b] = cc;
    if (v) v[b] = vv;
  }
}

rths_status rths_la_csr_from_triplets(rths_la_csr_buf *out, uint32_t n, uint32_t nt,
                                      const uint32_t *ti, const uint32_t *tj,
                                      const double *tv, int sym) {
  if (!out || !out->ptr || !out->ind || !out->val) return RTHS_E_NULL;
  if (nt > 0 && (!ti || !tj || !tv)) return RTHS_E_NULL;
  if (n == 0) return RTHS_E_SIZE;
  if (n > RTHS_SP_MAX_N || n > out->cap_n) return RTHS_E_CAPACITY;
  uint64_t total = 0;
  for (uint32_t k = 0; k < nt; ++k) {
    if (ti[k] >= n || tj[k] >= n) return RTHS_E_RANGE;
    if (!isfinite(tv[k])) return RTHS_E_NONFINITE;
    total += (sym && ti[k] != tj[k]) ? 2u : 1u;
  }
  if (total > RTHS_SP_MAX_NNZ) return RTHS_E_CAPACITY;
  memset(s_cnt, 0, sizeof(uint32_t) * (n + 1));
  for (uint32_t k = 0; k < nt; ++k) {
    s_cnt[ti[k] + 1]++;
    if (sym && ti[k] != tj[k]) s_cnt[tj[k] + 1]++;
  }
  for (uint32_t i = 0; i < n; ++i) s_cnt[i + 1] += s_cnt[i];
  /* s_cnt[i] = next free slot of row i (restored below from the prefix sums) */
  for (uint32_t k = 0; k < nt; ++k) {
    uint32_t p = s_cnt[ti[k]]++;
    s_col[p] = tj[k];
    s_v[p] = tv[k];
    if (sym && ti[k] != tj[k]) {
      p = s_cnt[tj[k]]++;
      s_col[p] = ti[k];
      s_v[p] = tv[k];
    }
  }
  /* now s_cnt[i] = end of row i; start of row i = end of row i-1 */
  uint32_t nnz = 0, start = 0;
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t end = s_cnt[i];
    sort_row(s_col + start, s_v + start, end - start);
    for (uint32_t p = start; p < end; ++p) {
      if (p > start && s_col[p] == s_col[p - 1]) {
        s_v[nnz - 1] += s_v[p];
        continue;
      }
      s_col[nnz] = s_col[p]; /* nnz <= p: compaction in place */
      s_v[nnz] = s_v[p];
      ++nnz;
    }
    s_cnt[i] = nnz; /* end of the compacted row i */
    start = end;
  }
  if (nnz > out->cap_nnz) return RTHS_E_CAPACITY;
  out->ptr[0] = 0;
  for (uint32_t i = 0; i < n; ++i) out->ptr[i + 1] = s_cnt[i];
  memcpy(out->ind, s_col, sizeof(uint32_t) * nnz);
  memcpy(out->val, s_v, sizeof(double) * nnz);
  out->n = n;
  out->nnz = nnz;
  return RTHS_OK;
}

rths_status rths_la_csr_lincomb(rths_la_csr_buf *out, uint32_t nA, const double *c,
                                const rths_la_csr *const *A) {
  if (!out || !out->ptr || !out->ind || !out->val || !c || !A) return RTHS_E_NULL;
  if (nA == 0 || nA > 4) return RTHS_E_SIZE;
  uint32_t n = 0;
  for (uint32_t k = 0; k < nA; ++k) {
    if (!A[k]) continue;
    if (!A[k]->ptr || !A[k]->ind || !A[k]->val) return RTHS_E_NULL;
    if (n == 0) n = A[k]->n;
    if (A[k]->n != n) return RTHS_E_SIZE;
    if (!isfinite(c[k])) return RTHS_E_NONFINITE;
  }
  if (n == 0) return RTHS_E_SIZE;
  if (n > out->cap_n || n > RTHS_SP_MAX_N) return RTHS_E_CAPACITY;
  for (uint32_t i = 0; i < n; ++i) s_mark[i] = -1;
  uint32_t nnz = 0;
  out->ptr[0] = 0;
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t row0 = nnz;
    for (uint32_t k = 0; k < nA; ++k) {
      const rths_la_csr *M = A[k];
      if (!M) continue;
      for (uint32_t p = M->ptr[i]; p < M->ptr[i + 1]; ++p) {
        const uint32_t j = M->ind[p];
        if (s_mark[j] != (int32_t)i) {
          if (nnz >= out->cap_nnz) return RTHS_E_CAPACITY;
          s_mark[j] = (int32_t)i;
          s_acc[j] = 0.0;
          out->ind[nnz++] = j;
        }
        s_acc[j] += c[k] * M->val[p];
      }
    }
    sort_row(out->ind + row0, NULL, nnz - row0);
    for (uint32_t p = row0; p < nnz; ++p) {
      out->val[p] = s_acc[out->ind[p]];
      if (!isfinite(out->val[p])) return RTHS_E_NONFINITE;
    }
    out->ptr[i + 1] = nnz;
  }
  out->n = n;
  out->nnz = nnz;
  return RTHS_OK;
}

/* position of column j in row i, or UINT32_MAX (binary search, sorted rows) */
static uint32_t find(const rths_la_csr *A, uint32_t i, uint32_t j) {
  uint32_t lo = A->ptr[i], hi = A->ptr[i + 1];
  while (lo < hi) {
    const uint32_t mid = lo + (hi - lo) / 2;
    if (A->ind[mid] < j)
      lo = mid + 1;
    else
      hi = mid;
  }
  return (lo < A->ptr[i + 1] && A->ind[lo] == j) ? lo : UINT32_MAX;
}

rths_status rths_la_csr_check(const rths_la_csr *A, int sym) {
  if (!A || !A->ptr || !A->ind) return RTHS_E_NULL;
  if (A->n == 0) return RTHS_E_SIZE;
  const uint32_t n = A->n;
  if (A->ptr[0] != 0 || A->ptr[n] != A->nnz) return RTHS_E_LA_PATTERN;
  double amax = 0.0;
  for (uint32_t i = 0; i < n; ++i) {
    if (A->ptr[i + 1] < A->ptr[i]) return RTHS_E_LA_PATTERN;
    for (uint32_t p = A->ptr[i]; p < A->ptr[i + 1]; ++p) {
      if (A->ind[p] >= n) return RTHS_E_LA_PATTERN;
      if (p > A->ptr[i] && A->ind[p] <= A->ind[p - 1]) return RTHS_E_LA_PATTERN;
      if (A->val) {
        if (!isfinite(A->val[p])) return RTHS_E_NONFINITE;
        amax = fmax(amax, fabs(A->val[p]));
      }
    }
  }
  if (!sym) return RTHS_OK;
  const double tol = 1e-12 * amax;
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t p = A->ptr[i]; p < A->ptr[i + 1]; ++p) {
      const uint32_t j = A->ind[p];
      if (j <= i) continue;
      const uint32_t q = find(A, j, i);
      if (q == UINT32_MAX) return RTHS_E_LA_PATTERN;
      if (A->val && fabs(A->val[p] - A->val[q]) > tol) return RTHS_E_LA_NOT_SYMMETRIC;
    }
  return RTHS_OK;
}

/* ---- per-step product ---------------------------------------------------------------- */

#if defined(__FMA__)
#define FMA(a, b, c) __builtin_fma((a), (b), (c)) /* one vfmadd instruction */
#else
#define FMA(a, b, c) ((a) * (b) + (c))
#endif

void rths_la_csr_gemv(const rths_la_csr *A, const double *restrict x, double *restrict y,
                      int acc) {
  const uint32_t n = A->n;
  const uint32_t *restrict ptr = A->ptr, *restrict ind = A->ind;
  const double *restrict val = A->val;
  for (uint32_t i = 0; i < n; ++i) {
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    uint32_t p = ptr[i];
    const uint32_t e = ptr[i + 1];
    for (; p + 4 <= e; p += 4) {
      s0 = FMA(val[p], x[ind[p]], s0);
      s1 = FMA(val[p + 1], x[ind[p + 1]], s1);
      s2 = FMA(val[p + 2], x[ind[p + 2]], s2);
      s3 = FMA(val[p + 3], x[ind[p + 3]], s3);
    }
    for (; p < e; ++p) s0 = FMA(val[p], x[ind[p]], s0);
    y[i] = (acc ? y[i] : 0.0) + ((s0 + s1) + (s2 + s3));
  }
}
