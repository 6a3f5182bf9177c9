/*
 * rths/sparse.h -- sparse symmetric linear algebra for large models (la module), no heap.
 *
 * Storage: compressed sparse rows (CSR) with 0-based uint32 indices and the column
 * indices of each row sorted ascending, no duplicates.  A symmetric matrix is always
 * stored FULL (both triangles): the same arrays are then also its CSC form.
 *
 * Two kinds of functions, as in la.h:
 *  - configuration time: assembly from triplets, linear combinations, the fill-reducing
 *    ordering, the symbolic analysis and the numeric Cholesky factor.  They use static
 *    work storage sized by limits.h (RTHS_SP_MAX_N, RTHS_SP_MAX_NNZ, RTHS_SP_MAX_FACTOR):
 *    NOT reentrant, call them from the configuration thread only, never from the tick.
 *  - per-step kernels (products, the triangular solves): reentrant, bounded time, no
 *    heap, no system call; safe in the tick.
 *
 * The factor is a supernodal Cholesky factor P = L L^T of the permuted matrix
 * A(perm, perm) (docs/fe.md "Sparse path"):
 *  - ordering: nested dissection on the graph compressed by indistinguishable vertices
 *    (a 2D frame node's 3 DOFs become one vertex), reverse Cuthill-McKee, or the natural
 *    order -- AUTO computes the symbolic factor of each and keeps the cheapest one
 *    (cost model in sparse_factor.c: bytes read by a solve + a per-supernode overhead);
 *  - elimination tree, postorder, column counts, fundamental supernodes and relaxed
 *    amalgamation (explicit zeros in exchange for larger dense blocks);
 *  - a left-looking supernodal numeric factorization;
 *  - solve: per supernode one dense column block in partitioned-inverse form
 *    [L_JJ^-1; L_RJ L_JJ^-1] (column-major), forward = column axpys, backward = column
 *    dot products, both over contiguous memory and without a triangular recurrence
 *    inside a block.
 */
#ifndef RTHS_SPARSE_H
#define RTHS_SPARSE_H

#include <stddef.h>
#include <stdint.h>

#include "rths/limits.h"
#include "rths/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A CSR matrix view (the arrays belong to the caller). */
typedef struct {
  uint32_t n;          /* rows = columns */
  uint32_t nnz;        /* stored entries = ptr[n] */
  const uint32_t *ptr; /* n + 1 row starts */
  const uint32_t *ind; /* nnz column indices, ascending within a row */
  const double *val;   /* nnz values (may be NULL for a pattern) */
} rths_la_csr;

/* Caller-owned storage for a CSR matrix of capacity cap_n rows and cap_nnz entries. */
typedef struct {
  uint32_t n, nnz;
  uint32_t cap_n, cap_nnz;
  uint32_t *ptr; /* cap_n + 1 */
  uint32_t *ind; /* cap_nnz */
  double *val;   /* cap_nnz */
} rths_la_csr_buf;

static inline rths_la_csr rths_la_csr_view(const rths_la_csr_buf *b) {
  rths_la_csr v = {b->n, b->nnz, b->ptr, b->ind, b->val};
  return v;
}

/* ---- configuration time ----------------------------------------------------------- */

/* out = CSR of the n x n matrix given as nt triplets (ti[k], tj[k], tv[k]); duplicate
 * positions are summed, explicit zeros kept (the pattern is what was given).  sym = 1:
 * every triplet is also entered at its mirrored position (give one triangle, or the
 * diagonal once).  Codes: RTHS_E_NULL, RTHS_E_SIZE (n = 0), RTHS_E_RANGE (an index
 * >= n), RTHS_E_NONFINITE, RTHS_E_CAPACITY (n > out->cap_n or the entries do not fit,
 * or n > RTHS_SP_MAX_N or the triplets (sym: doubled) exceed RTHS_SP_MAX_NNZ). */
RTHS_MUST_CHECK rths_status rths_la_csr_from_triplets(rths_la_csr_buf *out, uint32_t n,
                                                     uint32_t nt, const uint32_t *ti,
                                                     const uint32_t *tj, const double *tv,
                                                     int sym);

/* out = sum_k c[k] A_k over the union of the patterns (nA terms, 1..4, all n x n;
 * a NULL A_k or c[k] = 0 is skipped but its pattern still counts when A_k != NULL).
 * Codes: RTHS_E_NULL, RTHS_E_SIZE, RTHS_E_CAPACITY, RTHS_E_NONFINITE. */
RTHS_MUST_CHECK rths_status rths_la_csr_lincomb(rths_la_csr_buf *out, uint32_t nA,
                                               const double *c, const rths_la_csr *const *A);

/* Checks a CSR: indices in range and ascending per row, values finite, and (sym = 1)
 * structurally and numerically symmetric (|a_ij - a_ji| <= 1e-12 max|A|).
 * Codes: RTHS_E_NULL, RTHS_E_SIZE, RTHS_E_LA_PATTERN, RTHS_E_NONFINITE,
 * RTHS_E_LA_NOT_SYMMETRIC. */
RTHS_MUST_CHECK rths_status rths_la_csr_check(const rths_la_csr *A, int sym);

/* Fill-reducing orderings (the value travels in the report). */
typedef enum {
  RTHS_LA_ORDER_AUTO = 0,    /* the cheapest of the three below (cost model) */
  RTHS_LA_ORDER_NATURAL = 1, /* identity */
  RTHS_LA_ORDER_RCM = 2,     /* reverse Cuthill-McKee on the compressed graph */
  RTHS_LA_ORDER_ND = 3       /* nested dissection (BFS level separators) */
} rths_la_order;

/* Symbolic factor (ordering, supernodes, row structure).  Large: declare it static. */
typedef struct {
  uint32_t n;           /* equations */
  uint32_t ns;          /* supernodes */
  uint32_t order;       /* rths_la_order used */
  uint32_t identity;    /* 1 when perm is the identity (solve skips the permutation) */
  uint32_t max_nt;      /* largest supernode block height (nc + padded nr) */
  uint32_t n_rows;      /* entries of rows[] in use (padded) */
  uint64_t nnz_l;       /* true nonzeros of L (incl. diagonal) */
  uint64_t n_val;       /* stored block entries (lower trapezoids incl. amalgamation zeros) */
  uint64_t n_alloc;     /* value-array entries in use (square diagonal blocks) */
  double cost;          /* modelled solve cost (bytes-equivalent, sparse_factor.c) */
  uint32_t perm[RTHS_SP_MAX_N];   /* new index -> original index */
  uint32_t iperm[RTHS_SP_MAX_N];  /* original index -> new index */
  uint32_t sn_first[RTHS_SP_MAX_N + 1]; /* first column of each supernode (ns + 1) */
  uint32_t sn_row[RTHS_SP_MAX_N + 1];   /* rows[] offset of the rows below the block; the
                                           count is padded to a multiple of RTHS_SP_PAD with
                                           the dummy row n (zero values) */
  uint32_t sn_nr[RTHS_SP_MAX_N];        /* real rows below the block */
  uint32_t sn_val[RTHS_SP_MAX_N + 1];   /* value offset of the block */
  uint32_t rows[RTHS_SP_MAX_FACTOR];    /* row indices below each diagonal block, sorted */
} rths_la_sp_sym;

/* What the analysis found for each candidate ordering (filled by analyze). */
typedef struct {
  uint64_t nnz_l[4];   /* index rths_la_order; 0 when not computed */
  double cost[4];
  uint32_t ns[4];
  uint32_t n_super;    /* vertices of the compressed graph */
} rths_la_sp_report;

/* Ordering + symbolic analysis of the symmetric pattern of A (full storage, the
 * diagonal entries must be present).  order: RTHS_LA_ORDER_*.  rep may be NULL.
 * Codes: RTHS_E_NULL, RTHS_E_SIZE, RTHS_E_LA_PATTERN (not square/sorted/in range,
 * structurally unsymmetric or a missing diagonal entry), RTHS_E_CAPACITY (n over
 * RTHS_SP_MAX_N, nnz over RTHS_SP_MAX_NNZ, or the factor over RTHS_SP_MAX_FACTOR),
 * RTHS_E_RANGE (unknown order).  On failure *sym is unchanged. */
RTHS_MUST_CHECK rths_status rths_la_sp_analyze(rths_la_sp_sym *sym, const rths_la_csr *A,
                                              uint32_t order, rths_la_sp_report *rep);

/* Numeric Cholesky factor of A (same pattern as analyzed, or a subset of it) into
 * val[0 .. sym->n_alloc) (cap: entries available in val).  A pivot <= 1e-13 times the
 * largest diagonal entry of A, or not finite: RTHS_E_LA_NOT_SPD, *bad_col (may be
 * NULL) = the ORIGINAL index of the failing equation.  RTHS_E_LA_PATTERN if A has an
 * entry outside the analyzed pattern; RTHS_E_CAPACITY if cap < n_alloc. */
RTHS_MUST_CHECK rths_status rths_la_sp_factor(const rths_la_sp_sym *sym, const rths_la_csr *A,
                                             double *val, uint64_t cap, uint32_t *bad_col);

/* Rows below each diagonal block are padded to a multiple of RTHS_SP_PAD, so the
 * rectangular part of every block is processed by whole SIMD vectors. */
#define RTHS_SP_PAD 4u

/* ---- per-step kernels --------------------------------------------------------------- */

/* x = A^-1 b with the factor (sym, val).  work: rths_la_sp_work(sym) doubles (not
 * aliasing b or x), at most 2 n + 8.  x may alias b. */
void rths_la_sp_solve(const rths_la_sp_sym *sym, const double *val, const double *b,
                      double *x, double *work);

/* Doubles of solve work for sym. */
static inline size_t rths_la_sp_work(const rths_la_sp_sym *sym) {
  return (size_t)sym->n + 1u + sym->max_nt;
}

/* Bytes of factor data a solve reads (values + row indices). */
size_t rths_la_sp_solve_bytes(const rths_la_sp_sym *sym);

/* y = A x (beta = 0) or y = A x + y (acc = 1).  x, y must not alias. */
void rths_la_csr_gemv(const rths_la_csr *A, const double *x, double *y, int acc);

#ifdef __cplusplus
}
#endif
#endif /* RTHS_SPARSE_H */
