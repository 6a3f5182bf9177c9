/* fe_model.c -- the FE frame substructure: validation with the field named, DOF map
 * with constraints eliminated, assembly of the sparse matrices, the fill-reducing
 * equation numbering, and the per-step internal force, loads, actuator map and
 * recorders (rths/fe_model.h, docs/fe.md "Model").
 *
 * prepare is configuration-time code: static scratch, not reentrant.  Everything else is
 * allocation-free, I/O-free and bounded. */
/* element-wise vector passes (no reassociation, no contraction under -std=c11):
 * vectorizing them changes no bit; -O2's very-cheap cost model would not */
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("tree-vectorize", "vect-cost-model=dynamic")
#endif
#include <math.h>
#include <string.h>

#include "rths/fe_model.h"
#include "rths/la.h"
#include "rths/units.h"
#include "../mat/mat_impl.h"

/* ---- configuration-time scratch ------------------------------------------------------- */
static rths_mat_desc s_mats[RTHS_FE_MAX_MATS];
static rths_sec_fiber s_fib[RTHS_FE_MAX_FIBERS];
static uint32_t s_fib_off[RTHS_FE_MAX_SECS], s_fib_n[RTHS_FE_MAX_SECS];
static rths_sec s_secs[RTHS_FE_MAX_SECS];
static rths_fe_elem s_el[RTHS_FE_MAX_ELEMS];
static uint8_t s_looped[RTHS_FE_MAX_ELEMS];
static int32_t s_parent[3 * RTHS_FE_MAX_NODES]; /* constraint parent DOF, -1 none */
static int32_t s_eq0[3 * RTHS_FE_MAX_NODES];    /* node DOF -> equation (initial numbering) */
static uint32_t s_perm_iperm[RTHS_SP_MAX_N];
static double s_m0[RTHS_SP_MAX_N];
static uint8_t s_comp0[RTHS_SP_MAX_N];
static uint32_t s_ti[RTHS_SP_MAX_NNZ], s_tj[RTHS_SP_MAX_NNZ];
static double s_tv[RTHS_SP_MAX_NNZ];
static rths_la_sp_sym s_sym;
/* CSR scratch: the pattern of P, then K_ip, C_ip, C for the integrator, and three
 * per-step matrices before they are copied into the model */
#define NBUF 7
enum { B_PAT = 0, B_KIP, B_CIP, B_C, B_KLR, B_KLN, B_KNR };
static uint32_t s_ptr[NBUF][RTHS_SP_MAX_N + 1], s_ind[NBUF][RTHS_SP_MAX_NNZ];
static double s_val[NBUF][RTHS_SP_MAX_NNZ];
static rths_la_csr_buf s_buf[NBUF];

static void bufs_init(void) {
  for (int k = 0; k < NBUF; ++k) {
    rths_la_csr_buf b = {0, 0, RTHS_SP_MAX_N, RTHS_SP_MAX_NNZ, s_ptr[k], s_ind[k], s_val[k]};
    s_buf[k] = b;
  }
}

void rths_fe_desc_init(rths_fe_desc *d) {
  if (!d) return;
  memset(d, 0, sizeof *d);
  for (uint32_t k = 0; k < RTHS_MAX_ACT; ++k) d->act[k].force_scale = 1.0;
  d->order = RTHS_LA_ORDER_AUTO;
}

#define FAIL(c, f, i)          \
  do {                         \
    if (err) {                 \
      err->code = (c);         \
      err->field = (f);        \
      err->index = (int32_t)(i); \
      err->why = why_msg;      \
    }                          \
    return (c);                \
  } while (0)

static int fin(double x) { return isfinite(x) != 0; }

/* material types whose force depends on the rate */
static int mat_rate(const rths_mat_desc *md) {
  return (md->type == RTHS_MAT_ELASTIC && md->p[RTHS_MAT_EL_ETA] != 0.0) ||
         md->type == RTHS_MAT_VISCOUS || md->type == RTHS_MAT_MAXWELL;
}

/* element force linear in u (assembled into K_lin) */
static int elem_linear(const rths_fe_elem_desc *e, const rths_mat_desc *mats) {
  switch (e->type) {
    case RTHS_FE_ELASTIC_BEAM:
      return e->transf == RTHS_FE_TRANSF_LINEAR;
    case RTHS_FE_TRUSS:
      if (e->flags & RTHS_FE_COROT_TRUSS) return 0;
      return mats[e->mat[0]].type == RTHS_MAT_ELASTIC && mats[e->mat[0]].p[RTHS_MAT_EL_ETA] == 0.0;
    case RTHS_FE_ZERO_LENGTH:
    case RTHS_FE_TWO_NODE_LINK:
      for (uint32_t k = 0; k < e->n_dir; ++k)
        if (mats[e->mat[k]].type != RTHS_MAT_ELASTIC || mats[e->mat[k]].p[RTHS_MAT_EL_ETA] != 0.0)
          return 0;
      return 1;
    default:
      return 0;
  }
}

static int elem_rate(const rths_fe_elem_desc *e, const rths_mat_desc *mats) {
  if (e->type == RTHS_FE_TRUSS) return mat_rate(&mats[e->mat[0]]);
  if (e->type == RTHS_FE_ZERO_LENGTH || e->type == RTHS_FE_TWO_NODE_LINK) {
    for (uint32_t k = 0; k < e->n_dir; ++k)
      if (mat_rate(&mats[e->mat[k]])) return 1;
  }
  return 0; /* fiber sections see strain rate 0 (OpenSees FiberSection2d) */
}

/* upper-triangle triplets of a 6x6 element matrix mapped by eq (-1 dropped) */
static rths_status add_elem_triplets(const double K[36], const int32_t eq[6], uint32_t *nt) {
  for (int a = 0; a < 6; ++a) {
    if (eq[a] < 0) continue;
    for (int b = 0; b < 6; ++b) {
      if (eq[b] < 0 || eq[a] > eq[b]) continue;
      const double v = K[a * 6 + b];
      if (v == 0.0) continue;
      if (*nt >= RTHS_SP_MAX_NNZ) return RTHS_E_CAPACITY;
      s_ti[*nt] = (uint32_t)eq[a];
      s_tj[*nt] = (uint32_t)eq[b];
      s_tv[*nt] = v;
      ++*nt;
    }
  }
  return RTHS_OK;
}

/* actuator w terms merged by equation (eq map given) */
static uint32_t act_terms(const rths_fe_act *a, const int32_t *eqmap, uint32_t *eq, double *w) {
  uint32_t n = 0;
  for (uint32_t k = 0; k < a->n_terms; ++k) {
    const int32_t e = eqmap[3 * a->node[k] + a->comp[k]];
    if (e < 0 || a->w[k] == 0.0) continue;
    uint32_t q = 0;
    while (q < n && eq[q] != (uint32_t)e) ++q;
    if (q == n) {
      eq[n] = (uint32_t)e;
      w[n++] = 0.0;
    }
    w[q] += a->w[k];
  }
  return n;
}

static rths_status add_ww(const uint32_t *eq, const double *w, uint32_t n, double c,
                          uint32_t *nt) {
  for (uint32_t a = 0; a < n; ++a)
    for (uint32_t b = 0; b < n; ++b) {
      if (eq[a] > eq[b]) continue;
      if (*nt >= RTHS_SP_MAX_NNZ) return RTHS_E_CAPACITY;
      s_ti[*nt] = eq[a];
      s_tj[*nt] = eq[b];
      s_tv[*nt] = c * w[a] * w[b];
      ++*nt;
    }
  return RTHS_OK;
}

/* which element matrices go into a triplet list */
enum { T_K0_LIN_R = 1, T_K0_LIN_N = 2, T_K0_NL_R = 4, T_K0_NL_ALL = 8, T_C0 = 16, T_K0_ALL = 32 };

static int32_t s_bad_elem; /* the element whose initial matrix is not finite, or -1 */

static int all_finite(const double *x, uint32_t n) {
  for (uint32_t i = 0; i < n; ++i)
    if (!isfinite(x[i])) return 0;
  return 1;
}

static rths_status elem_triplets(const rths_fe_desc *d, const int32_t *eqmap, uint32_t which,
                                 uint32_t *nt) {
  double K[36];
  for (uint32_t e = 0; e < d->n_elems; ++e) {
    const rths_fe_elem *el = &s_el[e];
    const int lin = !s_looped[e], ray = rths_fe_elem_rayleigh(el);
    int take = 0;
    if ((which & T_K0_ALL) || ((which & T_K0_LIN_R) && lin && ray) ||
        ((which & T_K0_LIN_N) && lin && !ray) || ((which & T_K0_NL_R) && !lin && ray) ||
        ((which & T_K0_NL_ALL) && !lin))
      take = 1;
    int32_t eq[6];
    for (int k = 0; k < 3; ++k) {
      eq[k] = eqmap[3 * d->elems[e].node_i + (uint32_t)k];
      eq[3 + k] = eqmap[3 * d->elems[e].node_j + (uint32_t)k];
    }
    rths_status s;
    if (take) {
      rths_fe_elem_initial_stiffness(el, K);
      if (!all_finite(K, 36)) {
        s_bad_elem = (int32_t)e;
        return RTHS_E_NONFINITE;
      }
      if ((s = add_elem_triplets(K, eq, nt)) != RTHS_OK) return s;
    }
    if (which & T_C0) {
      rths_fe_elem_initial_damping(el, K);
      if (!all_finite(K, 36)) {
        s_bad_elem = (int32_t)e;
        return RTHS_E_NONFINITE;
      }
      if ((s = add_elem_triplets(K, eq, nt)) != RTHS_OK) return s;
    }
  }
  return RTHS_OK;
}

static rths_status assemble(rths_la_csr_buf *b, uint32_t n, uint32_t nt) {
  /* a diagonal entry for every equation keeps every pattern a superset of the diagonal */
  for (uint32_t i = 0; i < n; ++i) {
    if (nt >= RTHS_SP_MAX_NNZ) return RTHS_E_CAPACITY;
    s_ti[nt] = s_tj[nt] = i;
    s_tv[nt++] = 0.0;
  }
  return rths_la_csr_from_triplets(b, n, nt, s_ti, s_tj, s_tv, 1);
}

/* ---- validation helpers ----------------------------------------------------------------- */

static rths_status check_series(const rths_fe_series *s, uint32_t n_samples) {
  if (!fin(s->factor) || !fin(s->t_start) || !fin(s->dt) || !fin(s->period) ||
      !fin(s->t_end) || !fin(s->shift))
    return RTHS_E_NONFINITE;
  if (s->t_start < 0.0) return RTHS_E_FE_LOAD;
  switch (s->kind) {
    case RTHS_FE_TS_CONSTANT:
    case RTHS_FE_TS_LINEAR:
      return RTHS_OK;
    case RTHS_FE_TS_PATH:
      if (!(s->dt > 0.0) || s->count < 2) return RTHS_E_FE_LOAD;
      if ((uint64_t)s->offset + s->count > n_samples) return RTHS_E_FE_LOAD;
      return RTHS_OK;
    case RTHS_FE_TS_TRIG:
      return (s->period > 0.0 && s->t_end > s->t_start) ? RTHS_OK : RTHS_E_FE_LOAD;
    default:
      return RTHS_E_FE_LOAD;
  }
}

static const char *why_msg; /* element / section / material message of the last failure */

/* the whole description, without writing the model; fills the scratch */
static rths_status validate(const rths_fe_desc *d, rths_fe_error *err, uint32_t *n_eq_out,
                            uint32_t *n_slots_out) {
  why_msg = NULL;
  /* counts */
  if (d->n_nodes == 0) FAIL(RTHS_E_FE_NODE, "fe.nodes", -1);
  if (d->n_nodes > RTHS_FE_MAX_NODES) FAIL(RTHS_E_CAPACITY, "fe.nodes", d->n_nodes);
  if (d->n_mpc > RTHS_FE_MAX_MPC) FAIL(RTHS_E_CAPACITY, "fe.constraints", d->n_mpc);
  if (d->n_mats > RTHS_FE_MAX_MATS) FAIL(RTHS_E_CAPACITY, "fe.materials", d->n_mats);
  if (d->n_secs > RTHS_FE_MAX_SECS) FAIL(RTHS_E_CAPACITY, "fe.sections", d->n_secs);
  if (d->n_parts > RTHS_FE_MAX_SEC_PARTS) FAIL(RTHS_E_CAPACITY, "fe.sections.parts", d->n_parts);
  if (d->n_elems > RTHS_FE_MAX_ELEMS) FAIL(RTHS_E_CAPACITY, "fe.elements", d->n_elems);
  if (d->n_series > RTHS_FE_MAX_SERIES) FAIL(RTHS_E_CAPACITY, "fe.time_series", d->n_series);
  if (d->n_samples > RTHS_FE_MAX_SAMPLES) FAIL(RTHS_E_CAPACITY, "fe.time_series.values", d->n_samples);
  if (d->n_excite > RTHS_FE_MAX_EXCITE) FAIL(RTHS_E_CAPACITY, "fe.excitation", d->n_excite);
  if (d->n_patterns > RTHS_FE_MAX_PATTERNS) FAIL(RTHS_E_CAPACITY, "fe.patterns", d->n_patterns);
  if (d->n_loads > RTHS_FE_MAX_NODAL_LOADS) FAIL(RTHS_E_CAPACITY, "fe.patterns.loads", d->n_loads);
  if (d->n_rec > RTHS_FE_MAX_RECORDERS) FAIL(RTHS_E_CAPACITY, "fe.recorders", d->n_rec);
  if (d->n_act > RTHS_MAX_ACT) FAIL(RTHS_E_CAPACITY, "fe.actuators", d->n_act);
  if (d->order > RTHS_LA_ORDER_ND) FAIL(RTHS_E_RANGE, "fe.solver.ordering", -1);
  const uint32_t nn = d->n_nodes;
  /* nodes */
  for (uint32_t i = 0; i < nn; ++i) {
    if (!fin(d->xy[2 * i]) || !fin(d->xy[2 * i + 1])) FAIL(RTHS_E_NONFINITE, "fe.nodes.coords", i);
    if (d->fix[i] > 7u) FAIL(RTHS_E_FE_NODE, "fe.nodes.fix", i);
    for (uint32_t c = 0; c < 3; ++c) {
      const double mm = d->mass[3 * i + c];
      if (!fin(mm)) FAIL(RTHS_E_NONFINITE, "fe.nodes.mass", i);
      if (mm < 0.0) FAIL(RTHS_E_FE_MASS, "fe.nodes.mass", i);
    }
  }
  /* constraints -> parent DOFs */
  for (uint32_t q = 0; q < 3 * nn; ++q) s_parent[q] = -1;
  for (uint32_t k = 0; k < d->n_mpc; ++k) {
    const rths_fe_mpc *c = &d->mpc[k];
    if (c->retained >= nn) FAIL(RTHS_E_FE_NODE, "fe.constraints.retained", k);
    if (c->constrained >= nn) FAIL(RTHS_E_FE_NODE, "fe.constraints.constrained", k);
    if (c->retained == c->constrained) FAIL(RTHS_E_FE_CONSTRAINT, "fe.constraints.constrained", k);
    uint32_t dofs;
    if (c->kind == RTHS_FE_MPC_EQUAL_DOF) {
      if (c->dofs == 0 || c->dofs > 7u) FAIL(RTHS_E_FE_CONSTRAINT, "fe.constraints.dofs", k);
      dofs = c->dofs;
    } else if (c->kind == RTHS_FE_MPC_RIGID_DIAPHRAGM) {
      const double yr = d->xy[2 * c->retained + 1], yc = d->xy[2 * c->constrained + 1];
      if (fabs(yr - yc) > 1e-9 * fmax(1.0, fmax(fabs(yr), fabs(yc))))
        FAIL(RTHS_E_FE_CONSTRAINT, "fe.constraints.constrained", k); /* not at the floor's height */
      dofs = 1u;
    } else {
      FAIL(RTHS_E_FE_CONSTRAINT, "fe.constraints.kind", k);
    }
    for (uint32_t comp = 0; comp < 3; ++comp) {
      if (!(dofs & (1u << comp))) continue;
      const uint32_t cd = 3 * c->constrained + comp;
      if (d->fix[c->constrained] & (1u << comp)) FAIL(RTHS_E_FE_CONSTRAINT, "fe.constraints.dofs", k);
      if (s_parent[cd] >= 0) FAIL(RTHS_E_FE_CONSTRAINT, "fe.constraints.constrained", k); /* twice */
      s_parent[cd] = (int32_t)(3 * c->retained + comp);
    }
  }
  /* resolve chains (cycles refused), number the free root DOFs node by node */
  uint32_t n_eq = 0;
  for (uint32_t q = 0; q < 3 * nn; ++q) s_eq0[q] = -2; /* -2: not yet resolved */
  for (uint32_t q = 0; q < 3 * nn; ++q) {
    if (s_parent[q] >= 0) continue;
    s_eq0[q] = (d->fix[q / 3] & (1u << (q % 3))) ? -1 : (int32_t)n_eq++;
    if (s_eq0[q] >= 0 && n_eq > RTHS_SP_MAX_N) FAIL(RTHS_E_CAPACITY, "fe.nodes", q / 3);
  }
  for (uint32_t q = 0; q < 3 * nn; ++q) {
    if (s_eq0[q] != -2) continue;
    int32_t r = (int32_t)q;
    uint32_t steps = 0;
    while (s_parent[r] >= 0) {
      r = s_parent[r];
      if (++steps > 3 * nn) break;
    }
    if (s_parent[r] >= 0) {
      /* find the constraint that closes the cycle, for the message */
      for (uint32_t k = 0; k < d->n_mpc; ++k)
        if (d->mpc[k].constrained == q / 3) FAIL(RTHS_E_FE_CONSTRAINT, "fe.constraints.retained", k);
      FAIL(RTHS_E_FE_CONSTRAINT, "fe.constraints", -1);
    }
    s_eq0[q] = s_eq0[r];
  }
  if (n_eq == 0) FAIL(RTHS_E_SIZE, "fe.nodes.fix", -1);
  for (uint32_t e = 0; e < n_eq; ++e) s_m0[e] = 0.0;
  for (uint32_t q = 0; q < 3 * nn; ++q)
    if (s_eq0[q] >= 0) {
      s_m0[s_eq0[q]] += d->mass[q];
      s_comp0[s_eq0[q]] = (uint8_t)(q % 3);
    }
  /* materials */
  for (uint32_t k = 0; k < d->n_mats; ++k) {
    const rths_status s = rths_mat_validate(&d->mats[k], &why_msg);
    if (s != RTHS_OK) FAIL(s, "fe.materials", k);
    s_mats[k] = d->mats[k];
  }
  /* sections: fibers from the parts */
  uint32_t nf = 0;
  for (uint32_t k = 0; k < d->n_secs; ++k) {
    const rths_fe_sec_desc *sd = &d->secs[k];
    if ((uint64_t)sd->first_part + sd->n_parts > d->n_parts)
      FAIL(RTHS_E_FE_SECTION, "fe.sections.parts", k);
    s_fib_off[k] = nf;
    for (uint32_t p = sd->first_part; p < sd->first_part + sd->n_parts; ++p) {
      const rths_fe_sec_part *pt = &d->parts[p];
      if (pt->mat >= d->n_mats) FAIL(RTHS_E_SEC_MAT, "fe.sections.parts.material", p);
      rths_status s;
      switch (pt->kind) {
        case RTHS_FE_PART_RECT:
          s = rths_sec_patch_rect(pt->mat, pt->n1, pt->n2, pt->v[0], pt->v[1], pt->v[2], pt->v[3],
                                  s_fib, RTHS_FE_MAX_FIBERS, &nf, &why_msg);
          break;
        case RTHS_FE_PART_QUAD:
          s = rths_sec_patch_quad(pt->mat, pt->n1, pt->n2, pt->v, s_fib, RTHS_FE_MAX_FIBERS, &nf,
                                  &why_msg);
          break;
        case RTHS_FE_PART_STRAIGHT:
          s = rths_sec_layer_straight(pt->mat, pt->n1, pt->area, pt->v[0], pt->v[1], pt->v[2],
                                      pt->v[3], s_fib, RTHS_FE_MAX_FIBERS, &nf, &why_msg);
          break;
        case RTHS_FE_PART_FIBER:
          if (!fin(pt->v[0]) || !fin(pt->area)) FAIL(RTHS_E_NONFINITE, "fe.sections.parts", p);
          if (!(pt->area > 0.0)) FAIL(RTHS_E_SEC_PARAM, "fe.sections.parts.area", p);
          if (nf >= RTHS_FE_MAX_FIBERS) FAIL(RTHS_E_CAPACITY, "fe.sections.parts", p);
          s_fib[nf].y = pt->v[0];
          s_fib[nf].area = pt->area;
          s_fib[nf].mat = pt->mat;
          s_fib[nf].reserved = 0;
          ++nf;
          s = RTHS_OK;
          break;
        default:
          FAIL(RTHS_E_FE_SECTION, "fe.sections.parts.kind", p);
      }
      if (s == RTHS_E_CAPACITY) FAIL(s, "fe.sections.parts (RTHS_FE_MAX_FIBERS)", p);
      if (s != RTHS_OK) FAIL(s, "fe.sections.parts", p);
    }
    s_fib_n[k] = nf - s_fib_off[k];
    const rths_status s = rths_sec_prepare(s_fib + s_fib_off[k], s_fib_n[k], s_mats, d->n_mats,
                                           sd->flags, &s_secs[k], &why_msg);
    if (s != RTHS_OK) FAIL(s, "fe.sections.parts", k);
  }
  /* recorders mark the elements they read as looped */
  for (uint32_t e = 0; e < d->n_elems; ++e) s_looped[e] = 0;
  for (uint32_t k = 0; k < d->n_rec; ++k) {
    const rths_fe_recorder *r = &d->rec[k];
    if (r->kind >= RTHS_FE_REC_ELEM_FORCE && r->kind <= RTHS_FE_REC_SECTION_DEF) {
      if (r->index >= d->n_elems) FAIL(RTHS_E_FE_RECORDER, "fe.recorders.element", k);
      s_looped[r->index] = 1;
    } else if (r->kind == RTHS_FE_REC_REACTION) {
      if (r->index >= nn) FAIL(RTHS_E_FE_RECORDER, "fe.recorders.node", k);
      for (uint32_t e = 0; e < d->n_elems; ++e)
        if (d->elems[e].node_i == r->index || d->elems[e].node_j == r->index) s_looped[e] = 1;
    }
  }
  /* elements */
  uint32_t slots = 0;
  for (uint32_t e = 0; e < d->n_elems; ++e) {
    const rths_fe_elem_rec *er = &d->elems[e];
    if (er->node_i >= nn) FAIL(RTHS_E_FE_NODE, "fe.elements.node_i", e);
    if (er->node_j >= nn) FAIL(RTHS_E_FE_NODE, "fe.elements.node_j", e);
    const double xy[4] = {d->xy[2 * er->node_i], d->xy[2 * er->node_i + 1], d->xy[2 * er->node_j],
                          d->xy[2 * er->node_j + 1]};
    const rths_status s = rths_fe_elem_prepare(&er->d, xy, s_mats, d->n_mats, s_secs, d->n_secs,
                                               &s_el[e], &why_msg);
    if (s != RTHS_OK) FAIL(s, "fe.elements", e);
    if (!elem_linear(&er->d, s_mats)) s_looped[e] = 1;
    if (s_looped[e]) {
      slots += rths_fe_elem_n_slots(&s_el[e]);
      if (slots > RTHS_FE_MAX_SLOTS) FAIL(RTHS_E_CAPACITY, "fe.elements (RTHS_FE_MAX_SLOTS)", e);
    }
  }
  /* damping */
  if (!fin(d->alpha_m) || !fin(d->beta_k_init)) FAIL(RTHS_E_NONFINITE, "fe.damping", -1);
  if (d->alpha_m < 0.0) FAIL(RTHS_E_FE_DAMPING, "fe.damping.alpha_m", -1);
  if (d->beta_k_init < 0.0) FAIL(RTHS_E_FE_DAMPING, "fe.damping.beta_k_init", -1);
  /* loads */
  for (uint32_t k = 0; k < d->n_samples; ++k)
    if (!fin(d->samples[k])) FAIL(RTHS_E_NONFINITE, "fe.time_series.values", k);
  for (uint32_t k = 0; k < d->n_series; ++k) {
    const rths_status s = check_series(&d->series[k], d->n_samples);
    if (s != RTHS_OK) FAIL(s, "fe.time_series", k);
  }
  for (uint32_t k = 0; k < d->n_excite; ++k) {
    const rths_fe_excite *x = &d->excite[k];
    if (x->dir < 1 || x->dir > 3) FAIL(RTHS_E_FE_LOAD, "fe.excitation.direction", k);
    if (x->series >= d->n_series) FAIL(RTHS_E_FE_LOAD, "fe.excitation.series", k);
    if (!fin(x->factor)) FAIL(RTHS_E_NONFINITE, "fe.excitation.factor", k);
  }
  for (uint32_t k = 0; k < d->n_patterns; ++k) {
    const rths_fe_pattern *p = &d->patterns[k];
    if (p->series >= d->n_series) FAIL(RTHS_E_FE_LOAD, "fe.patterns.series", k);
    if ((uint64_t)p->first_load + p->n_loads > d->n_loads) FAIL(RTHS_E_FE_LOAD, "fe.patterns.loads", k);
  }
  for (uint32_t k = 0; k < d->n_loads; ++k) {
    if (d->loads[k].node >= nn) FAIL(RTHS_E_FE_NODE, "fe.patterns.loads.node", k);
    for (int c = 0; c < 3; ++c)
      if (!fin(d->loads[k].f[c])) FAIL(RTHS_E_NONFINITE, "fe.patterns.loads.values", k);
  }
  /* recorders */
  for (uint32_t k = 0; k < d->n_rec; ++k) {
    const rths_fe_recorder *r = &d->rec[k];
    switch (r->kind) {
      case RTHS_FE_REC_NODE_DISP:
      case RTHS_FE_REC_NODE_VEL:
      case RTHS_FE_REC_NODE_ACCEL:
      case RTHS_FE_REC_REACTION:
        if (r->index >= nn) FAIL(RTHS_E_FE_RECORDER, "fe.recorders.node", k);
        if (r->comp > 2) FAIL(RTHS_E_FE_RECORDER, "fe.recorders.dof", k);
        break;
      case RTHS_FE_REC_ELEM_FORCE:
        if (r->comp > 5) FAIL(RTHS_E_FE_RECORDER, "fe.recorders.component", k);
        break;
      case RTHS_FE_REC_ELEM_DEF:
      case RTHS_FE_REC_ELEM_BASIC:
        if (r->comp > 2) FAIL(RTHS_E_FE_RECORDER, "fe.recorders.component", k);
        break;
      case RTHS_FE_REC_SECTION_FORCE:
      case RTHS_FE_REC_SECTION_DEF: {
        const uint32_t t = d->elems[r->index].d.type;
        if (t != RTHS_FE_DISP_BEAM && t != RTHS_FE_FORCE_BEAM)
          FAIL(RTHS_E_FE_RECORDER, "fe.recorders.element", k);
        if (r->ip >= d->elems[r->index].d.n_ip) FAIL(RTHS_E_FE_RECORDER, "fe.recorders.section", k);
        if (r->comp > 1) FAIL(RTHS_E_FE_RECORDER, "fe.recorders.component", k);
        break;
      }
      default:
        FAIL(RTHS_E_FE_RECORDER, "fe.recorders.kind", k);
    }
  }
  /* actuators */
  for (uint32_t k = 0; k < d->n_act; ++k) {
    const rths_fe_act *a = &d->act[k];
    if (a->n_terms < 1 || a->n_terms > RTHS_FE_MAX_ACT_TERMS)
      FAIL(RTHS_E_FE_ACTUATOR, "fe.actuators.dofs", k);
    for (uint32_t t = 0; t < a->n_terms; ++t) {
      if (a->node[t] >= nn) FAIL(RTHS_E_FE_NODE, "fe.actuators.node", k);
      if (a->comp[t] > 2) FAIL(RTHS_E_FE_ACTUATOR, "fe.actuators.dof", k);
      if (!fin(a->w[t])) FAIL(RTHS_E_NONFINITE, "fe.actuators.weights", k);
    }
    if (!fin(a->k_est) || !fin(a->c_est) || !fin(a->force_scale))
      FAIL(RTHS_E_NONFINITE, "fe.actuators", k);
    if (a->k_est < 0.0) FAIL(RTHS_E_FE_ACTUATOR, "fe.actuators.k_est", k);
    if (a->c_est < 0.0) FAIL(RTHS_E_FE_ACTUATOR, "fe.actuators.c_est", k);
    if (a->force_scale == 0.0) FAIL(RTHS_E_FE_ACTUATOR, "fe.actuators.force_scale", k);
    uint32_t eq[RTHS_FE_MAX_ACT_TERMS];
    double w[RTHS_FE_MAX_ACT_TERMS];
    uint32_t nt = act_terms(a, s_eq0, eq, w);
    int nz = 0;
    for (uint32_t t = 0; t < nt; ++t) nz |= (w[t] != 0.0);
    if (!nz) FAIL(RTHS_E_FE_ACTUATOR, "fe.actuators.dofs", k); /* only fixed DOFs, or w = 0 */
  }
  *n_eq_out = n_eq;
  *n_slots_out = slots;
  return RTHS_OK;
}

/* equation maps (initial numbering -> final) */
static int32_t s_eq[3 * RTHS_FE_MAX_NODES];

/* build all matrices in numbering eqmap into the scratch buffers */
static rths_status build_matrices(const rths_fe_desc *d, const int32_t *eqmap, uint32_t n,
                                  const double *mass) {
  uint32_t nt = 0;
  rths_status s;
  /* K_ip = K0 of every element + k_est w w^T; its pattern + C_ip's is P's */
  if ((s = elem_triplets(d, eqmap, T_K0_ALL, &nt)) != RTHS_OK) return s;
  for (uint32_t k = 0; k < d->n_act; ++k) {
    uint32_t eq[RTHS_FE_MAX_ACT_TERMS];
    double w[RTHS_FE_MAX_ACT_TERMS];
    const uint32_t na = act_terms(&d->act[k], eqmap, eq, w);
    if ((s = add_ww(eq, w, na, d->act[k].k_est, &nt)) != RTHS_OK) return s;
  }
  if ((s = assemble(&s_buf[B_KIP], n, nt)) != RTHS_OK) return s;
  /* per-step: K0 of the linear elements with / without Rayleigh, of the nonlinear with */
  nt = 0;
  if ((s = elem_triplets(d, eqmap, T_K0_LIN_R, &nt)) != RTHS_OK) return s;
  if ((s = assemble(&s_buf[B_KLR], n, nt)) != RTHS_OK) return s;
  nt = 0;
  if ((s = elem_triplets(d, eqmap, T_K0_LIN_N, &nt)) != RTHS_OK) return s;
  if ((s = assemble(&s_buf[B_KLN], n, nt)) != RTHS_OK) return s;
  nt = 0;
  if ((s = elem_triplets(d, eqmap, T_K0_NL_R, &nt)) != RTHS_OK) return s;
  if ((s = assemble(&s_buf[B_KNR], n, nt)) != RTHS_OK) return s;
  /* C = alphaM M + betaK (K_lin_r + K_nl_r) on the pattern of the Rayleigh elements */
  static uint32_t mp[RTHS_SP_MAX_N + 1], mi[RTHS_SP_MAX_N];
  static double mv[RTHS_SP_MAX_N];
  for (uint32_t i = 0; i <= n; ++i) mp[i] = i;
  for (uint32_t i = 0; i < n; ++i) {
    mi[i] = i;
    mv[i] = mass[i];
  }
  const rths_la_csr M = {n, n, mp, mi, mv};
  const rths_la_csr Klr = rths_la_csr_view(&s_buf[B_KLR]), Knr = rths_la_csr_view(&s_buf[B_KNR]);
  {
    const rths_la_csr *t[3] = {&M, &Klr, &Knr};
    const double c[3] = {d->alpha_m, d->beta_k_init, d->beta_k_init};
    if ((s = rths_la_csr_lincomb(&s_buf[B_C], 3, c, t)) != RTHS_OK) return s;
  }
  /* C_ip = C + element initial damping + c_est w w^T */
  nt = 0;
  const rths_la_csr C = rths_la_csr_view(&s_buf[B_C]);
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t p = C.ptr[i]; p < C.ptr[i + 1]; ++p) {
      if (C.ind[p] < i) continue;
      if (nt >= RTHS_SP_MAX_NNZ) return RTHS_E_CAPACITY;
      s_ti[nt] = i;
      s_tj[nt] = C.ind[p];
      s_tv[nt++] = C.val[p];
    }
  if ((s = elem_triplets(d, eqmap, T_C0, &nt)) != RTHS_OK) return s;
  for (uint32_t k = 0; k < d->n_act; ++k) {
    uint32_t eq[RTHS_FE_MAX_ACT_TERMS];
    double w[RTHS_FE_MAX_ACT_TERMS];
    const uint32_t na = act_terms(&d->act[k], eqmap, eq, w);
    if ((s = add_ww(eq, w, na, d->act[k].c_est, &nt)) != RTHS_OK) return s;
  }
  if ((s = assemble(&s_buf[B_CIP], n, nt)) != RTHS_OK) return s;
  /* pattern of P = M + C_ip + K_ip */
  const rths_la_csr Kip = rths_la_csr_view(&s_buf[B_KIP]), Cip = rths_la_csr_view(&s_buf[B_CIP]);
  const rths_la_csr *t[3] = {&M, &Cip, &Kip};
  const double c[3] = {1.0, 1.0, 1.0};
  return rths_la_csr_lincomb(&s_buf[B_PAT], 3, c, t);
}

static void copy_csr(rths_fe_model *m, rths_fe_csr *dst, const rths_la_csr_buf *src) {
  dst->nnz = src->nnz;
  dst->off = m->pool_used;
  memcpy(dst->ptr, src->ptr, sizeof(uint32_t) * (src->n + 1));
  memcpy(m->ind + dst->off, src->ind, sizeof(uint32_t) * src->nnz);
  memcpy(m->val + dst->off, src->val, sizeof(double) * src->nnz);
  m->pool_used += src->nnz;
}

rths_status rths_fe_prepare(rths_fe_model *m, const rths_fe_desc *d, rths_fe_error *err) {
  if (err) {
    err->code = RTHS_OK;
    err->field = NULL;
    err->index = -1;
    err->why = NULL;
  }
  why_msg = NULL;
  if (!m || !d) FAIL(RTHS_E_NULL, "fe", -1);
  bufs_init();
  uint32_t n = 0, n_slots = 0;
  rths_status s = validate(d, err, &n, &n_slots);
  if (s != RTHS_OK) return s;
  /* ordering on the pattern of P in the initial numbering */
  s_bad_elem = -1;
  s = build_matrices(d, s_eq0, n, s_m0);
  if (s == RTHS_E_CAPACITY) FAIL(s, "fe (RTHS_SP_MAX_NNZ)", -1);
  if (s == RTHS_E_NONFINITE && s_bad_elem >= 0) {
    why_msg = "element: initial stiffness or damping not finite (parameters too large)";
    FAIL(s, "fe.elements", s_bad_elem);
  }
  if (s == RTHS_E_NONFINITE) {
    why_msg = "an assembled matrix entry is not finite (element, mass, damping or k_est / c_est too large)";
    FAIL(s, "fe", -1);
  }
  if (s != RTHS_OK) FAIL(s, "fe", -1);
  const rths_la_csr pat = rths_la_csr_view(&s_buf[B_PAT]);
  s = rths_la_sp_analyze(&s_sym, &pat, d->order, NULL);
  if (s == RTHS_E_CAPACITY) FAIL(s, "fe (RTHS_SP_MAX_FACTOR)", -1);
  if (s != RTHS_OK) FAIL(s, "fe", -1);
  /* renumber: final equation = iperm[initial] */
  for (uint32_t i = 0; i < n; ++i) s_perm_iperm[i] = s_sym.iperm[i];
  for (uint32_t q = 0; q < 3 * d->n_nodes; ++q)
    s_eq[q] = (s_eq0[q] >= 0) ? (int32_t)s_perm_iperm[s_eq0[q]] : -1;
  static double mass[RTHS_SP_MAX_N];
  static uint8_t comp[RTHS_SP_MAX_N];
  for (uint32_t i = 0; i < n; ++i) {
    mass[s_perm_iperm[i]] = s_m0[i];
    comp[s_perm_iperm[i]] = s_comp0[i];
  }
  s = build_matrices(d, s_eq, n, mass);
  if (s != RTHS_OK) FAIL(s, "fe", -1);
  const uint32_t pool = s_buf[B_KLR].nnz + s_buf[B_KLN].nnz + s_buf[B_KNR].nnz;
  if (pool > 2u * RTHS_SP_MAX_NNZ) FAIL(RTHS_E_CAPACITY, "fe (RTHS_SP_MAX_NNZ)", -1);
  uint32_t n_terms = 0;
  for (uint32_t k = 0; k < d->n_rec; ++k)
    if (d->rec[k].kind == RTHS_FE_REC_REACTION)
      for (uint32_t e = 0; e < d->n_elems; ++e)
        if (d->elems[e].node_i == d->rec[k].index || d->elems[e].node_j == d->rec[k].index)
          ++n_terms;
  if (n_terms > RTHS_FE_MAX_REACTION_TERMS)
    FAIL(RTHS_E_CAPACITY, "fe.recorders (RTHS_FE_MAX_REACTION_TERMS)", -1);

  /* ---- everything valid: write the model ---- */
  memset(m, 0, sizeof *m);
  m->n_nodes = d->n_nodes;
  m->n_eq = n;
  m->n_elems = d->n_elems;
  m->alpha_m = d->alpha_m;
  m->beta_k = d->beta_k_init;
  memcpy(m->eq, s_eq, sizeof(int32_t) * 3 * d->n_nodes);
  memcpy(m->m, mass, sizeof(double) * n);
  memcpy(m->comp, comp, n);
  copy_csr(m, &m->K_lin_r, &s_buf[B_KLR]);
  copy_csr(m, &m->K_lin_n, &s_buf[B_KLN]);
  copy_csr(m, &m->K_nl_r, &s_buf[B_KNR]);
  /* tables the elements point to */
  m->n_mats = d->n_mats;
  memcpy(m->mats, s_mats, sizeof(rths_mat_desc) * d->n_mats);
  m->n_secs = d->n_secs;
  uint32_t nf = 0;
  for (uint32_t k = 0; k < d->n_secs; ++k) nf += s_fib_n[k];
  m->n_fib = nf;
  memcpy(m->fib, s_fib, sizeof(rths_sec_fiber) * nf);
  for (uint32_t k = 0; k < d->n_secs; ++k) {
    const char *w = NULL;
    s = rths_sec_prepare(m->fib + s_fib_off[k], s_fib_n[k], m->mats, m->n_mats, d->secs[k].flags,
                         &m->secs[k], &w);
    if (s != RTHS_OK) goto internal;
  }
  /* elements, states */
  uint32_t off = 0;
  for (uint32_t e = 0; e < d->n_elems; ++e) {
    const rths_fe_elem_rec *er = &d->elems[e];
    const double xy[4] = {d->xy[2 * er->node_i], d->xy[2 * er->node_i + 1], d->xy[2 * er->node_j],
                          d->xy[2 * er->node_j + 1]};
    const char *w = NULL;
    s = rths_fe_elem_prepare(&er->d, xy, m->mats, m->n_mats, m->secs, m->n_secs, &m->el[e], &w);
    if (s != RTHS_OK) goto internal;
    for (int k = 0; k < 3; ++k) {
      m->el_eq[e][k] = m->eq[3 * er->node_i + (uint32_t)k];
      m->el_eq[e][3 + k] = m->eq[3 * er->node_j + (uint32_t)k];
    }
    m->el_linear[e] = (uint8_t)!s_looped[e];
    m->nl_pos[e] = UINT32_MAX;
    if (!s_looped[e]) {
      if (!rths_fe_elem_rayleigh(&m->el[e])) m->has_lin_n = 1;
      continue;
    }
    const uint32_t pos = m->n_nl++;
    m->nl[pos] = e;
    m->nl_pos[e] = pos;
    const uint32_t ns = rths_fe_elem_n_slots(&m->el[e]);
    for (int b = 0; b < 2; ++b) {
      s = rths_fe_elem_bind(&m->el[e], &m->st[b][pos], m->slots[b] + off, ns);
      if (s != RTHS_OK) goto internal;
      rths_fe_elem_init(&m->el[e], &m->st[b][pos]);
    }
    off += ns;
    if (er->d.type == RTHS_FE_ZERO_LENGTH && er->d.n_dir == 1 && ns == 1 &&
        m->mats[er->d.mat[0]].type == RTHS_MAT_STEEL01) {
      rths_fe_hinge *h = &m->hinge[pos];
      memcpy(h->r, m->el[e].tz[0], sizeof h->r);
      memcpy(h->eq, m->el_eq[e], sizeof h->eq);
      h->mat = er->d.mat[0];
      h->fast = 1;
      m->n_fast++;
    }
    if (rths_fe_elem_rayleigh(&m->el[e])) m->n_rayleigh_nl++;
    if (elem_rate(&er->d, m->mats)) m->has_rate = 1;
  }
  m->n_slots = off;
  /* loads */
  m->n_series = d->n_series;
  memcpy(m->series, d->series, sizeof(rths_fe_series) * d->n_series);
  m->n_samples = d->n_samples;
  memcpy(m->samples, d->samples, sizeof(double) * d->n_samples);
  m->n_excite = d->n_excite;
  for (uint32_t k = 0; k < d->n_excite; ++k) {
    m->excite[k] = d->excite[k];
    for (uint32_t i = 0; i < n; ++i)
      m->miota[k][i] = (m->comp[i] == d->excite[k].dir - 1u) ? m->m[i] : 0.0;
  }
  m->n_patterns = d->n_patterns;
  uint32_t npl = 0;
  for (uint32_t k = 0; k < d->n_patterns; ++k) {
    m->patterns[k].series = d->patterns[k].series;
    m->patterns[k].first_load = npl;
    for (uint32_t l = d->patterns[k].first_load;
         l < d->patterns[k].first_load + d->patterns[k].n_loads; ++l)
      for (uint32_t c = 0; c < 3; ++c) {
        const int32_t e = m->eq[3 * d->loads[l].node + c];
        if (e < 0 || d->loads[l].f[c] == 0.0) continue; /* fixed: into the reaction */
        m->pl_eq[npl] = (uint32_t)e;
        m->pl_f[npl++] = d->loads[l].f[c];
      }
    m->patterns[k].n_loads = npl - m->patterns[k].first_load;
  }
  m->n_pl = npl;
  /* recorders */
  m->n_rec = d->n_rec;
  for (uint32_t k = 0; k < d->n_rec; ++k) {
    const rths_fe_recorder *r = &d->rec[k];
    rths_fe_rec_prep *p = &m->rec[k];
    p->kind = r->kind;
    p->index = r->index;
    p->comp = r->comp;
    p->ip = r->ip;
    p->eq = -1;
    if (r->kind <= RTHS_FE_REC_NODE_ACCEL) p->eq = m->eq[3 * r->index + r->comp];
    if (r->kind == RTHS_FE_REC_REACTION) {
      p->first_term = m->n_terms;
      for (uint32_t e = 0; e < d->n_elems; ++e) {
        if (d->elems[e].node_i == r->index) {
          m->term_el[m->n_terms] = e;
          m->term_k[m->n_terms++] = r->comp;
        } else if (d->elems[e].node_j == r->index) {
          m->term_el[m->n_terms] = e;
          m->term_k[m->n_terms++] = 3 + r->comp;
        }
      }
      p->n_terms = m->n_terms - p->first_term;
    }
  }
  /* actuators */
  m->n_act = d->n_act;
  for (uint32_t k = 0; k < d->n_act; ++k) {
    m->act[k].n_terms = act_terms(&d->act[k], m->eq, m->act[k].eq, m->act[k].w);
    m->act[k].scale = d->act[k].force_scale;
  }
  m->cur = 0;
  m->prepared = 1;
  return RTHS_OK;
internal:
  /* cannot happen: everything above was validated with the same inputs */
  memset(m, 0, sizeof *m);
  FAIL(s, "fe (internal)", -1);
}

rths_la_csr rths_fe_K_ip(const rths_fe_model *m) {
  (void)m;
  return rths_la_csr_view(&s_buf[B_KIP]);
}
rths_la_csr rths_fe_C_ip(const rths_fe_model *m) {
  (void)m;
  return rths_la_csr_view(&s_buf[B_CIP]);
}
rths_la_csr rths_fe_C(const rths_fe_model *m) {
  (void)m;
  return rths_la_csr_view(&s_buf[B_C]);
}

static rths_la_csr view(const rths_fe_model *m, const rths_fe_csr *c) {
  rths_la_csr v = {m->n_eq, c->nnz, c->ptr, m->ind + c->off, m->val + c->off};
  return v;
}

rths_la_csr rths_fe_K_lin(const rths_fe_model *m, int rayleigh) {
  return view(m, rayleigh ? &m->K_lin_r : &m->K_lin_n);
}

/* ---- per step ---------------------------------------------------------------------------- */

/* The trial of a looped zeroLength element with one Steel01 direction, the same
 * operations as rths_fe_elem_trial -> rths_fe_link_trial -> rths_mat_trial in the same
 * order (bit-identical results), without their copies of the whole element and material
 * states: of the trial state only what these write differs from the committed one (the
 * rest was set equal in both banks at init and nothing else writes it).  Returns 0 when
 * a value is not finite: the caller then runs the general path, which reports it. */
static int hinge_trial(rths_fe_model *m, uint32_t p, uint32_t c, uint32_t t,
                       const double *u, const double *v, double *Q) {
  const rths_fe_hinge *h = &m->hinge[p];
  const double *r = h->r;
  double ue[6], ve[6];
  for (int k = 0; k < 6; ++k) {
    const int32_t q = h->eq[k];
    ue[k] = (q >= 0) ? u[q] : 0.0;
    ve[k] = (q >= 0) ? v[q] : 0.0;
  }
  const double strain = r[0] * ue[0] + r[1] * ue[1] + r[2] * ue[2] + r[3] * ue[3] +
                        r[4] * ue[4] + r[5] * ue[5];
  const double rate = r[0] * ve[0] + r[1] * ve[1] + r[2] * ve[2] + r[3] * ve[3] +
                      r[4] * ve[4] + r[5] * ve[5];
  if (!isfinite(strain) || !isfinite(rate)) return 0;
  const rths_fe_elem_state *sc = &m->st[c][p];
  rths_fe_elem_state *st = &m->st[t][p];
  const rths_mat_state *mc = sc->slot;
  rths_mat_state *mt = st->slot;
  const double *pp = m->mats[h->mat].p;
  const rths_mat_committed cc = {mc->strain, mc->strain_rate, mc->stress, mc->tangent, &mc->h};
  double eps_t, sig, tan;
  rths_mat_hist ht;
  ht.s01 = mc->h.s01;
  rths_mat_steel01_step(pp[RTHS_MAT_S01_FY], pp[RTHS_MAT_S01_E0], pp[RTHS_MAT_S01_B],
                        pp[RTHS_MAT_S01_A1], pp[RTHS_MAT_S01_A2], pp[RTHS_MAT_S01_A3],
                        pp[RTHS_MAT_S01_A4], &cc, &ht, strain, &eps_t, &sig, &tan);
  if (!isfinite(sig) || !isfinite(tan)) return 0;
  double fe[6];
  for (int k = 0; k < 6; ++k) {
    fe[k] = 0.0 + r[k] * sig;
    if (!isfinite(fe[k])) return 0;
  }
  mt->strain = eps_t;
  mt->stress = sig;
  mt->tangent = tan;
  mt->strain_rate = rate;
  mt->h.s01 = ht.s01;
  st->v[0] = strain;
  st->q[0] = sig;
  memcpy(st->ue, ue, sizeof st->ue);
  memcpy(m->fe[t][p], fe, sizeof fe);
  for (int k = 0; k < 6; ++k)
    if (h->eq[k] >= 0) Q[h->eq[k]] += fe[k];
  return 1;
}

rths_status rths_fe_internal_force(rths_fe_model *m, const double *u, const double *v,
                                   double dt, int rayleigh, double *Q) {
  if (!m || !u || !v || !Q) return RTHS_E_NULL;
  if (!m->prepared) return RTHS_E_EXEC_NO_CONFIG;
  if (!isfinite(dt) || dt < 0.0) return RTHS_E_NONFINITE;
  const uint32_t n = m->n_eq;
  const rths_la_csr Klr = view(m, &m->K_lin_r);
  const double bk = m->beta_k, am = m->alpha_m;
  if (rayleigh && bk != 0.0) {
    /* K_lin_r (u + betaK v): restoring and stiffness-proportional damping in one product */
    double *restrict w = m->work; /* never one of u, v, Q (the model's own scratch) */
    const double *restrict uu = u, *restrict vv = v;
    for (uint32_t i = 0; i < n; ++i) w[i] = uu[i] + bk * vv[i];
    rths_la_csr_gemv(&Klr, w, Q, 0);
  } else {
    rths_la_csr_gemv(&Klr, u, Q, 0);
  }
  if (m->has_lin_n) {
    const rths_la_csr Kln = view(m, &m->K_lin_n);
    rths_la_csr_gemv(&Kln, u, Q, 1);
  }
  if (rayleigh) {
    if (bk != 0.0 && m->n_rayleigh_nl > 0) {
      const rths_la_csr Knr = view(m, &m->K_nl_r);
      double *restrict w2 = m->work;
      const double *restrict vv = v;
      for (uint32_t i = 0; i < n; ++i) w2[i] = bk * vv[i];
      rths_la_csr_gemv(&Knr, w2, Q, 1);
    }
    if (am != 0.0) {
      double *restrict QQ = Q;
      const double *restrict mm = m->m, *restrict vv = v;
      for (uint32_t i = 0; i < n; ++i) QQ[i] += am * mm[i] * vv[i];
    }
  }
  const uint32_t c = m->cur, t = 1u - c;
  for (uint32_t p = 0; p < m->n_nl; ++p) {
    if (m->hinge[p].fast && hinge_trial(m, p, c, t, u, v, Q)) continue;
    const uint32_t e = m->nl[p];
    const int32_t *eq = m->el_eq[e];
    double ue[6], ve[6], *fe = m->fe[t][p];
    for (int k = 0; k < 6; ++k) {
      const int32_t q = eq[k];
      ue[k] = (q >= 0) ? u[q] : 0.0;
      ve[k] = (q >= 0) ? v[q] : 0.0;
    }
    const rths_status s =
        rths_fe_elem_trial(&m->el[e], &m->st[c][p], &m->st[t][p], ue, ve, dt, fe, NULL);
    if (s != RTHS_OK) return s;
    for (int k = 0; k < 6; ++k)
      if (eq[k] >= 0) Q[eq[k]] += fe[k];
  }
  return RTHS_OK; /* (finiteness of Q: checked by the integrator's correct) */
}

/* x^T A x for a full (both triangles stored) CSR matrix: four independent sums per row
 * (as rths_la_csr_gemv), nothing written */
static double csr_quad(const rths_la_csr *A, const double *restrict x) {
  const uint32_t *restrict ptr = A->ptr, *restrict ind = A->ind;
  const double *restrict val = A->val;
  double p0 = 0.0, p1 = 0.0;
  uint32_t i = 0;
  for (; i < A->n; ++i) {
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    uint32_t q = ptr[i];
    const uint32_t e = ptr[i + 1];
    for (; q + 4 <= e; q += 4) {
      s0 += val[q] * x[ind[q]];
      s1 += val[q + 1] * x[ind[q + 1]];
      s2 += val[q + 2] * x[ind[q + 2]];
      s3 += val[q + 3] * x[ind[q + 3]];
    }
    for (; q < e; ++q) s0 += val[q] * x[ind[q]];
    const double r = ((s0 + s1) + (s2 + s3)) * x[i];
    if (i & 1u) p1 += r; else p0 += r;
  }
  return p0 + p1;
}

double rths_fe_damping_power(const rths_fe_model *m, const double *v) {
  if (!m || !v || !m->prepared) return 0.0;
  double p = 0.0;
  if (m->beta_k != 0.0) {
    const rths_la_csr Klr = view(m, &m->K_lin_r);
    double k = csr_quad(&Klr, v);
    if (m->n_rayleigh_nl > 0) {
      const rths_la_csr Knr = view(m, &m->K_nl_r);
      k += csr_quad(&Knr, v);
    }
    p += m->beta_k * k;
  }
  if (m->alpha_m != 0.0) {
    double e = 0.0;
    for (uint32_t i = 0; i < m->n_eq; ++i) e += m->m[i] * v[i] * v[i];
    p += m->alpha_m * e;
  }
  return p;
}

void rths_fe_commit(rths_fe_model *m) {
  if (!m || !m->prepared) return;
  m->cur = 1u - m->cur;
}

void rths_fe_reset(rths_fe_model *m) {
  if (!m || !m->prepared) return;
  for (uint32_t p = 0; p < m->n_nl; ++p)
    for (int b = 0; b < 2; ++b) {
      rths_fe_elem_init(&m->el[m->nl[p]], &m->st[b][p]);
      memset(m->fe[b][p], 0, sizeof m->fe[b][p]);
    }
  m->cur = 0;
}

double rths_fe_series_value(const rths_fe_model *m, uint32_t k, double t) {
  if (!m || k >= m->n_series) return 0.0;
  const rths_fe_series *s = &m->series[k];
  const double tau = t - s->t_start;
  if (tau < 0.0) return 0.0;
  switch (s->kind) {
    case RTHS_FE_TS_CONSTANT:
      return s->factor;
    case RTHS_FE_TS_LINEAR:
      return s->factor * tau;
    case RTHS_FE_TS_PATH: { /* OpenSees PathSeries::getFactor (no -useLast) */
      const double x = tau / s->dt;
      const double x1 = floor(x);
      if (x1 + 1.0 >= (double)s->count) return 0.0;
      const uint32_t k1 = (uint32_t)x1;
      const double v1 = m->samples[s->offset + k1], v2 = m->samples[s->offset + k1 + 1];
      return s->factor * (v1 + (v2 - v1) * (x - x1));
    }
    case RTHS_FE_TS_TRIG:
      if (t > s->t_end) return 0.0;
      return s->factor * sin(2.0 * RTHS_PI * tau / s->period + s->shift);
    default:
      return 0.0;
  }
}

void rths_fe_load(const rths_fe_model *m, double t, double *F) {
  if (!m || !F) return;
  const uint32_t n = m->n_eq;
  int zero = 1; /* F still all zeros: the first excitation writes 0 - M iota ag directly */
  for (uint32_t k = 0; k < m->n_excite; ++k) {
    const double ag = m->excite[k].factor * rths_fe_series_value(m, m->excite[k].series, t);
    if (ag == 0.0) continue;
    const double *restrict mi = m->miota[k];
    double *restrict FF = F;
    if (zero)
      for (uint32_t i = 0; i < n; ++i) FF[i] = 0.0 - mi[i] * ag;
    else
      for (uint32_t i = 0; i < n; ++i) FF[i] -= mi[i] * ag;
    zero = 0;
  }
  if (zero)
    for (uint32_t i = 0; i < n; ++i) F[i] = 0.0;
  for (uint32_t k = 0; k < m->n_patterns; ++k) {
    const double g = rths_fe_series_value(m, m->patterns[k].series, t);
    if (g == 0.0) continue;
    const rths_fe_pattern *p = &m->patterns[k];
    for (uint32_t l = p->first_load; l < p->first_load + p->n_loads; ++l)
      F[m->pl_eq[l]] += g * m->pl_f[l];
  }
}

void rths_fe_act_disp(const rths_fe_model *m, const double *u, double *d) {
  if (!m || !u || !d) return;
  for (uint32_t k = 0; k < m->n_act; ++k) {
    double s = 0.0;
    for (uint32_t t = 0; t < m->act[k].n_terms; ++t) s += m->act[k].w[t] * u[m->act[k].eq[t]];
    d[k] = s;
  }
}

void rths_fe_act_force(const rths_fe_model *m, const double *f, double *Q) {
  if (!m || !f || !Q) return;
  for (uint32_t k = 0; k < m->n_act; ++k) {
    const double g = m->act[k].scale * f[k];
    for (uint32_t t = 0; t < m->act[k].n_terms; ++t) Q[m->act[k].eq[t]] += g * m->act[k].w[t];
  }
}

double rths_fe_node_value(const rths_fe_model *m, const double *x, uint32_t node,
                          uint32_t comp) {
  if (!m || !x || node >= m->n_nodes || comp > 2) return 0.0;
  const int32_t e = m->eq[3 * node + comp];
  return (e >= 0) ? x[e] : 0.0;
}

/* the recorded global force of element e, component k: elasticBeamColumn (stateless) at
 * the committed displacement u, as OpenSees reports it; the others as committed */
static double elem_force(const rths_fe_model *m, uint32_t e, const double *u, uint32_t k) {
  const uint32_t p = m->nl_pos[e];
  if (m->el[e].d.type == RTHS_FE_ELASTIC_BEAM && u) {
    double ue[6], ve[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0}, fe[6];
    for (int q = 0; q < 6; ++q) ue[q] = (m->el_eq[e][q] >= 0) ? u[m->el_eq[e][q]] : 0.0;
    rths_fe_elem_state tmp;
    memset(&tmp, 0, sizeof tmp);
    if (rths_fe_elem_bind(&m->el[e], &tmp, NULL, 0) == RTHS_OK &&
        rths_fe_elem_trial(&m->el[e], &m->st[m->cur][p], &tmp, ue, ve, 0.0, fe, NULL) == RTHS_OK)
      return fe[k];
  }
  return m->fe[m->cur][p][k];
}

void rths_fe_record(const rths_fe_model *m, const double *u, const double *v, const double *a,
                    double *out) {
  if (!m || !out) return;
  const uint32_t c = m->cur;
  for (uint32_t k = 0; k < m->n_rec; ++k) {
    const rths_fe_rec_prep *r = &m->rec[k];
    double val = 0.0;
    switch (r->kind) {
      case RTHS_FE_REC_NODE_DISP:
        val = (r->eq >= 0 && u) ? u[r->eq] : 0.0;
        break;
      case RTHS_FE_REC_NODE_VEL:
        val = (r->eq >= 0 && v) ? v[r->eq] : 0.0;
        break;
      case RTHS_FE_REC_NODE_ACCEL:
        val = (r->eq >= 0 && a) ? a[r->eq] : 0.0;
        break;
      case RTHS_FE_REC_ELEM_FORCE:
        val = elem_force(m, r->index, u, r->comp);
        break;
      case RTHS_FE_REC_ELEM_DEF:
        val = m->st[c][m->nl_pos[r->index]].v[r->comp];
        break;
      case RTHS_FE_REC_ELEM_BASIC:
        val = m->st[c][m->nl_pos[r->index]].q[r->comp];
        break;
      case RTHS_FE_REC_SECTION_FORCE:
      case RTHS_FE_REC_SECTION_DEF: {
        double def[2] = {0.0, 0.0}, force[2] = {0.0, 0.0};
        const uint32_t p = m->nl_pos[r->index];
        if (rths_fe_elem_section(&m->el[r->index], &m->st[c][p], r->ip, def, force) == RTHS_OK)
          val = (r->kind == RTHS_FE_REC_SECTION_FORCE) ? force[r->comp] : def[r->comp];
        break;
      }
      case RTHS_FE_REC_REACTION:
        for (uint32_t t = r->first_term; t < r->first_term + r->n_terms; ++t)
          val += elem_force(m, m->term_el[t], u, m->term_k[t]);
        break;
      default:
        break;
    }
    out[k] = val;
  }
}
