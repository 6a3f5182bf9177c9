/* sparse_order.c -- fill-reducing orderings of a symmetric sparsity pattern:
 * natural, reverse Cuthill-McKee and nested dissection, both on the graph compressed by
 * indistinguishable vertices (equal closed neighbourhoods: the DOFs of one frame node).
 *
 * Nested dissection (George & Liu's automatic nested dissection, with the separator
 * level chosen for weight): a connected subgraph gets a level structure from a
 * pseudo-peripheral vertex; among the levels that leave at least a quarter of the
 * weight on each side the lightest one is taken, and of it only the vertices adjacent
 * to the next level form the separator.  The two sides are ordered first (recursively,
 * each connected component on its own), the separator last.  Subgraphs of at most
 * ND_LEAF_W equations are ordered by reverse Cuthill-McKee.  The two constants were
 * chosen by measurement (tests/bench/bench_fe.c, docs/fe.md): on the 40-story 60-bay
 * frame of ALGORITHMS.md 2.6 (7320 DOF) nnz(L) = 312,981, against 312,468 for
 * CHOLMOD's AMD, 330,459 for METIS and 715,191 for RCM.
 *
 * Configuration time only: static scratch, not reentrant (rths/sparse.h). */
#include <string.h>

#include "sparse_int.h"

#ifndef ND_LEAF_W
#define ND_LEAF_W 6u    /* equations in a leaf subgraph (ordered by RCM) */
#endif
#ifndef ND_MIN_SIDE
#define ND_MIN_SIDE 0.2 /* each side keeps at least this fraction of the weight */
#endif

/* ---- static scratch ------------------------------------------------------------------ */
static uint32_t s_xadj[RTHS_SP_MAX_N + 1], s_adj[RTHS_SP_MAX_NNZ];   /* full graph */
static uint32_t s_cxadj[RTHS_SP_MAX_N + 1], s_cadj[RTHS_SP_MAX_NNZ]; /* compressed */
static uint32_t s_sv[RTHS_SP_MAX_N];     /* vertex -> supervariable */
static uint32_t s_mptr[RTHS_SP_MAX_N + 1], s_memb[RTHS_SP_MAX_N]; /* members */
static uint32_t s_w[RTHS_SP_MAX_N];      /* supervariable weight (equations) */
static uint32_t s_hash[RTHS_SP_MAX_N], s_idx[RTHS_SP_MAX_N];
static int32_t s_mark[RTHS_SP_MAX_N];
static int32_t s_part[RTHS_SP_MAX_N];
static int32_t s_level[RTHS_SP_MAX_N];
static uint32_t s_queue[RTHS_SP_MAX_N], s_vlist[RTHS_SP_MAX_N], s_tmp[RTHS_SP_MAX_N];
static uint32_t s_lvl_ptr[RTHS_SP_MAX_N + 2];
static uint32_t s_stack_lo[RTHS_SP_MAX_N], s_stack_hi[RTHS_SP_MAX_N];
static int32_t s_stack_id[RTHS_SP_MAX_N];

/* ---- graph of the pattern (no self loops) ---------------------------------------------- */
static void build_graph(const rths_la_csr *A) {
  const uint32_t n = A->n;
  uint32_t m = 0;
  s_xadj[0] = 0;
  for (uint32_t i = 0; i < n; ++i) {
    for (uint32_t p = A->ptr[i]; p < A->ptr[i + 1]; ++p)
      if (A->ind[p] != i) s_adj[m++] = A->ind[p];
    s_xadj[i + 1] = m;
  }
}

/* heap sort of idx[0..m) by (hash, degree) */
static int key_less(uint32_t a, uint32_t b) {
  if (s_hash[a] != s_hash[b]) return s_hash[a] < s_hash[b];
  const uint32_t da = s_xadj[a + 1] - s_xadj[a], db = s_xadj[b + 1] - s_xadj[b];
  if (da != db) return da < db;
  return a < b;
}
static void sift(uint32_t *x, uint32_t start, uint32_t end) {
  uint32_t r = start;
  for (;;) {
    uint32_t c = 2 * r + 1;
    if (c >= end) return;
    if (c + 1 < end && key_less(x[c], x[c + 1])) ++c;
    if (!key_less(x[r], x[c])) return;
    const uint32_t t = x[r];
    x[r] = x[c];
    x[c] = t;
    r = c;
  }
}
static void heap_sort(uint32_t *x, uint32_t m) {
  if (m < 2) return;
  for (uint32_t s = m / 2; s-- > 0;) sift(x, s, m);
  for (uint32_t e = m - 1; e > 0; --e) {
    const uint32_t t = x[0];
    x[0] = x[e];
    x[e] = t;
    sift(x, 0, e);
  }
}

/* supervariables: vertices with equal closed neighbourhoods.  Returns their number. */
static uint32_t compress(uint32_t n) {
  for (uint32_t i = 0; i < n; ++i) {
    uint32_t h = i;
    for (uint32_t p = s_xadj[i]; p < s_xadj[i + 1]; ++p) h += s_adj[p];
    s_hash[i] = h;
    s_idx[i] = i;
    s_sv[i] = UINT32_MAX;
    s_mark[i] = -1;
  }
  heap_sort(s_idx, n);
  /* representative of each group: its smallest vertex (s_tmp[i] = representative) */
  for (uint32_t a = 0; a < n;) {
    uint32_t b = a + 1;
    while (b < n && s_hash[s_idx[b]] == s_hash[s_idx[a]] &&
           s_xadj[s_idx[b] + 1] - s_xadj[s_idx[b]] == s_xadj[s_idx[a] + 1] - s_xadj[s_idx[a]])
      ++b;
    for (uint32_t p = a; p < b; ++p) {
      const uint32_t i = s_idx[p];
      if (s_sv[i] != UINT32_MAX) continue;
      s_sv[i] = i; /* provisional: representative id = vertex */
      if (b - a == 1) break;
      s_mark[i] = (int32_t)i;
      for (uint32_t q = s_xadj[i]; q < s_xadj[i + 1]; ++q) s_mark[s_adj[q]] = (int32_t)i;
      for (uint32_t r = p + 1; r < b; ++r) {
        const uint32_t j = s_idx[r];
        if (s_sv[j] != UINT32_MAX || s_mark[j] != (int32_t)i) continue;
        int same = 1;
        for (uint32_t q = s_xadj[j]; q < s_xadj[j + 1] && same; ++q)
          if (s_mark[s_adj[q]] != (int32_t)i) same = 0;
        if (same) s_sv[j] = i;
      }
    }
    a = b;
  }
  /* number the groups by their smallest vertex (natural order preserved) */
  uint32_t ns = 0;
  for (uint32_t i = 0; i < n; ++i) s_tmp[i] = UINT32_MAX;
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t r = s_sv[i];
    if (s_tmp[r] == UINT32_MAX) s_tmp[r] = ns++;
  }
  for (uint32_t s = 0; s <= ns; ++s) s_mptr[s] = 0;
  for (uint32_t i = 0; i < n; ++i) {
    s_sv[i] = s_tmp[s_sv[i]];
    s_mptr[s_sv[i] + 1]++;
  }
  for (uint32_t s = 0; s < ns; ++s) s_mptr[s + 1] += s_mptr[s];
  for (uint32_t s = 0; s < ns; ++s) s_w[s] = s_mptr[s + 1] - s_mptr[s];
  for (uint32_t s = 0; s < ns; ++s) s_tmp[s] = s_mptr[s];
  for (uint32_t i = 0; i < n; ++i) s_memb[s_tmp[s_sv[i]]++] = i; /* ascending */
  /* compressed adjacency from each group's first member */
  for (uint32_t s = 0; s < ns; ++s) s_mark[s] = -1;
  uint32_t m = 0;
  s_cxadj[0] = 0;
  for (uint32_t s = 0; s < ns; ++s) {
    const uint32_t i = s_memb[s_mptr[s]];
    s_mark[s] = (int32_t)s;
    for (uint32_t q = s_xadj[i]; q < s_xadj[i + 1]; ++q) {
      const uint32_t t = s_sv[s_adj[q]];
      if (s_mark[t] == (int32_t)s) continue;
      s_mark[t] = (int32_t)s;
      s_cadj[m++] = t;
    }
    s_cxadj[s + 1] = m;
  }
  return ns;
}

/* ---- BFS on the compressed graph restricted to part id ----------------------------------- */

static uint32_t cdeg(uint32_t v, int32_t id) {
  uint32_t d = 0;
  for (uint32_t q = s_cxadj[v]; q < s_cxadj[v + 1]; ++q)
    if (s_part[s_cadj[q]] == id) ++d;
  return d;
}

/* s_mark stamps: each BFS needs a fresh stamp; stamps count down from -2 so they never
 * equal a part id (>= 0) */
static int32_t s_stamp;
static int32_t fresh(void) { return --s_stamp; }

/* BFS with a fresh stamp; the part filter uses s_part == id */
static uint32_t bfs_part(uint32_t root, int32_t id, uint32_t *cnt) {
  const int32_t st = fresh();
  uint32_t head = 0, tail = 0, nl = 0;
  s_queue[tail++] = root;
  s_level[root] = 0;
  s_mark[root] = st;
  uint32_t cur_level_end = 1;
  s_lvl_ptr[nl++] = 0;
  while (head < tail) {
    if (head == cur_level_end) {
      s_lvl_ptr[nl++] = head;
      cur_level_end = tail;
    }
    const uint32_t v = s_queue[head++];
    for (uint32_t q = s_cxadj[v]; q < s_cxadj[v + 1]; ++q) {
      const uint32_t w = s_cadj[q];
      if (s_part[w] != id || s_mark[w] == st) continue;
      s_mark[w] = st;
      s_level[w] = s_level[v] + 1;
      s_queue[tail++] = w;
    }
  }
  s_lvl_ptr[nl] = tail;
  *cnt = tail;
  return nl;
}

/* pseudo-peripheral vertex of the component of start (George & Liu) */
static uint32_t peripheral(uint32_t start, int32_t id, uint32_t *nlev) {
  uint32_t root = start, cnt = 0;
  uint32_t nl = bfs_part(root, id, &cnt);
  for (int it = 0; it < 8; ++it) {
    /* min-degree vertex of the last level */
    uint32_t best = s_queue[s_lvl_ptr[nl - 1]], bd = UINT32_MAX;
    for (uint32_t p = s_lvl_ptr[nl - 1]; p < s_lvl_ptr[nl]; ++p) {
      const uint32_t d = cdeg(s_queue[p], id);
      if (d < bd) {
        bd = d;
        best = s_queue[p];
      }
    }
    const uint32_t nl2 = bfs_part(best, id, &cnt);
    if (nl2 <= nl) {
      nl = bfs_part(root, id, &cnt); /* restore root's level structure */
      break;
    }
    root = best;
    nl = nl2;
  }
  *nlev = nl;
  return root;
}

/* RCM order of the vertices with part == id, reachable from start; written to out in
 * reverse Cuthill-McKee order; returns the count.  Neighbours in increasing degree. */
static uint32_t rcm_component(uint32_t start, int32_t id, uint32_t *out) {
  uint32_t nl = 0;
  const uint32_t root = peripheral(start, id, &nl);
  const int32_t st = fresh();
  uint32_t head = 0, tail = 0;
  out[tail++] = root;
  s_mark[root] = st;
  while (head < tail) {
    const uint32_t v = out[head++];
    const uint32_t t0 = tail;
    for (uint32_t q = s_cxadj[v]; q < s_cxadj[v + 1]; ++q) {
      const uint32_t w = s_cadj[q];
      if (s_part[w] != id || s_mark[w] == st) continue;
      s_mark[w] = st;
      out[tail++] = w;
    }
    /* sort the added ones by degree (insertion; short) */
    for (uint32_t a = t0 + 1; a < tail; ++a) {
      const uint32_t x = out[a], dx = cdeg(x, id);
      uint32_t b = a;
      while (b > t0 && cdeg(out[b - 1], id) > dx) {
        out[b] = out[b - 1];
        --b;
      }
      out[b] = x;
    }
  }
  for (uint32_t a = 0, b = tail - 1; a < b; ++a, --b) {
    const uint32_t t = out[a];
    out[a] = out[b];
    out[b] = t;
  }
  return tail;
}

/* ---- nested dissection ---------------------------------------------------------------- */

static void nd(uint32_t ns) {
  for (uint32_t s = 0; s < ns; ++s) {
    s_part[s] = 0;
    s_vlist[s] = s;
  }
  int32_t next_id = 1;
  uint32_t top = 0;
  s_stack_lo[top] = 0;
  s_stack_hi[top] = ns;
  s_stack_id[top] = 0;
  ++top;
  while (top > 0) {
    --top;
    const uint32_t lo = s_stack_lo[top], hi = s_stack_hi[top];
    const int32_t id = s_stack_id[top];
    uint32_t W = 0;
    for (uint32_t p = lo; p < hi; ++p) W += s_w[s_vlist[p]];
    /* connected components: split and push each */
    uint32_t cnt = 0;
    (void)bfs_part(s_vlist[lo], id, &cnt);
    if (cnt < hi - lo) {
      /* group the vertices by component into s_tmp, then copy back */
      uint32_t k = 0;
      const int32_t st = fresh();
      for (uint32_t p = lo; p < hi; ++p) {
        const uint32_t v = s_vlist[p];
        if (s_mark[v] == st) continue;
        const uint32_t c0 = k;
        /* BFS collecting the component of v */
        s_tmp[k++] = v;
        s_mark[v] = st;
        for (uint32_t h = c0; h < k; ++h) {
          const uint32_t x = s_tmp[h];
          for (uint32_t q = s_cxadj[x]; q < s_cxadj[x + 1]; ++q) {
            const uint32_t w = s_cadj[q];
            if (s_part[w] != id || s_mark[w] == st) continue;
            s_mark[w] = st;
            s_tmp[k++] = w;
          }
        }
        const int32_t cid = next_id++;
        for (uint32_t h = c0; h < k; ++h) s_part[s_tmp[h]] = cid;
        s_stack_lo[top] = lo + c0;
        s_stack_hi[top] = lo + k;
        s_stack_id[top] = cid;
        ++top;
      }
      memcpy(s_vlist + lo, s_tmp, sizeof(uint32_t) * (hi - lo));
      continue;
    }
    uint32_t nl = 0;
    if (W > ND_LEAF_W) (void)peripheral(s_vlist[lo], id, &nl);
    if (W <= ND_LEAF_W || nl < 3) {
      const uint32_t m = rcm_component(s_vlist[lo], id, s_tmp);
      memcpy(s_vlist + lo, s_tmp, sizeof(uint32_t) * m);
      for (uint32_t p = lo; p < hi; ++p) s_part[s_vlist[p]] = -1; /* ordered */
      continue;
    }
    /* s_queue / s_lvl_ptr / s_level hold the peripheral root's level structure */
    /* level weights */
    uint32_t best = 0;
    double best_w = -1.0;
    uint32_t cum = 0;
    uint32_t mid = 1;
    for (uint32_t l = 0; l < nl; ++l) {
      uint32_t wl = 0;
      for (uint32_t p = s_lvl_ptr[l]; p < s_lvl_ptr[l + 1]; ++p) wl += s_w[s_queue[p]];
      if (l >= 1 && l + 1 < nl) {
        const double below = cum, above = (double)W - cum - wl;
        if (below >= ND_MIN_SIDE * W && above >= ND_MIN_SIDE * W &&
            (best_w < 0.0 || wl < best_w)) {
          best_w = wl;
          best = l;
        }
        if (cum < 0.5 * W) mid = l;
      }
      cum += wl;
    }
    const uint32_t m = (best_w >= 0.0) ? best : mid;
    /* separator: level m vertices adjacent to level m+1 */
    uint32_t na = 0, nb = 0, nsep = 0;
    /* classify: 1 = A, 2 = B, 3 = separator (into s_tmp in three passes) */
    for (uint32_t p = 0; p < s_lvl_ptr[nl]; ++p) {
      const uint32_t v = s_queue[p];
      const int32_t lv = s_level[v];
      int cls;
      if (lv < (int32_t)m)
        cls = 1;
      else if (lv > (int32_t)m)
        cls = 2;
      else {
        cls = 1;
        for (uint32_t q = s_cxadj[v]; q < s_cxadj[v + 1]; ++q) {
          const uint32_t w = s_cadj[q];
          if (s_part[w] == id && s_level[w] == (int32_t)m + 1) {
            cls = 3;
            break;
          }
        }
      }
      s_level[v] = -cls; /* reuse: class tag */
      if (cls == 1) ++na;
      else if (cls == 2) ++nb;
      else ++nsep;
    }
    uint32_t pa = 0, pb = na, psep = na + nb;
    for (uint32_t p = 0; p < s_lvl_ptr[nl]; ++p) {
      const uint32_t v = s_queue[p];
      const int32_t cls = -s_level[v];
      if (cls == 1) s_tmp[pa++] = v;
      else if (cls == 2) s_tmp[pb++] = v;
      else s_tmp[psep++] = v;
    }
    memcpy(s_vlist + lo, s_tmp, sizeof(uint32_t) * (hi - lo));
    for (uint32_t p = lo + na + nb; p < hi; ++p) s_part[s_vlist[p]] = -1; /* separator */
    if (na > 0) {
      const int32_t ida = next_id++;
      for (uint32_t p = lo; p < lo + na; ++p) s_part[s_vlist[p]] = ida;
      s_stack_lo[top] = lo;
      s_stack_hi[top] = lo + na;
      s_stack_id[top] = ida;
      ++top;
    }
    if (nb > 0) {
      const int32_t idb = next_id++;
      for (uint32_t p = lo + na; p < lo + na + nb; ++p) s_part[s_vlist[p]] = idb;
      s_stack_lo[top] = lo + na;
      s_stack_hi[top] = lo + na + nb;
      s_stack_id[top] = idb;
      ++top;
    }
  }
}

static void rcm_all(uint32_t ns) {
  for (uint32_t s = 0; s < ns; ++s) s_part[s] = 0;
  uint32_t k = 0;
  for (uint32_t s = 0; s < ns; ++s) {
    if (s_part[s] != 0) continue;
    const uint32_t m = rcm_component(s, 0, s_vlist + k);
    for (uint32_t p = k; p < k + m; ++p) s_part[s_vlist[p]] = -1;
    k += m;
  }
}

rths_status rths_la_sp_order(const rths_la_csr *A, uint32_t order, uint32_t *perm,
                             uint32_t *n_super) {
  const uint32_t n = A->n;
  if (order == RTHS_LA_ORDER_NATURAL) {
    for (uint32_t i = 0; i < n; ++i) perm[i] = i;
    if (n_super) *n_super = n;
    return RTHS_OK;
  }
  if (order != RTHS_LA_ORDER_RCM && order != RTHS_LA_ORDER_ND) return RTHS_E_RANGE;
  build_graph(A);
  const uint32_t ns = compress(n);
  if (n_super) *n_super = ns;
  for (uint32_t s = 0; s < ns; ++s) s_mark[s] = -1;
  s_stamp = -1;
  if (order == RTHS_LA_ORDER_RCM)
    rcm_all(ns);
  else
    nd(ns);
  uint32_t k = 0;
  for (uint32_t p = 0; p < ns; ++p) {
    const uint32_t s = s_vlist[p];
    for (uint32_t q = s_mptr[s]; q < s_mptr[s + 1]; ++q) perm[k++] = s_memb[q];
  }
  return (k == n) ? RTHS_OK : RTHS_E_LA_PATTERN;
}
