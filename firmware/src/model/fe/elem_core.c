/* elem_core.c -- frame elements: preparation (validation with the field named, geometry,
 * constant matrices), pool binding, lifecycle and dispatch (see rths/fe_elem.h,
 * docs/fe.md "Elements").  No heap, no I/O; everything but prepare is reentrant. */
#include <float.h>
#include <math.h>
#include <string.h>
#include "elem_impl.h"

static int fin(double x) { return isfinite(x) != 0; }

#define FAIL(code, msg)  \
  do {                   \
    if (why) *why = msg; \
    return code;         \
  } while (0)

/* ---- integration points: the values OpenSees 3.7 (openseespy 3.7.1.2) uses for its
 * Legendre / Lobatto beamIntegration, on [0, 1] (eleResponse 'integrationPoints' /
 * 'integrationWeights', printed to 17 digits), so that positions and weights -- rounded
 * to 15 digits in OpenSees' tables, the weights do not sum exactly to 1 -- and hence the
 * element results are OpenSees' own.  Row n-1 holds the n-point rule. */
static const double leg_x[10][10] = {
    {0.5},
    {0.21132486540518702, 0.78867513459481298},
    {0.11270166537925852, 0.5, 0.88729833462074148},
    {0.069431844202973492, 0.33000947820757198, 0.66999052179242802, 0.93056815579702645},
    {0.046910077030668018, 0.2307653449471585, 0.5, 0.7692346550528415, 0.95308992296933193},
    {0.033765242898423975, 0.16939530676686748, 0.38069040695840151, 0.61930959304159849, 0.83060469323313257, 0.96623475710157603},
    {0.025446043828620479, 0.12923440720030299, 0.29707742431130146, 0.5, 0.70292257568869854, 0.87076559279969701, 0.97455395617137952},
    {0.019855071751232023, 0.10166676129318652, 0.2372337950418355, 0.408282678752175, 0.59171732124782506, 0.7627662049581645, 0.89833323870681348, 0.98014492824876798},
    {0.015919880246187013, 0.081984446336682004, 0.19331428364970499, 0.33787328829809549, 0.5, 0.66212671170190451, 0.80668571635029496, 0.918015553663318, 0.98408011975381293},
    {0.013046735741414017, 0.06746831665550751, 0.160295215850488, 0.2833023029353765, 0.42556283050918453, 0.57443716949081547, 0.7166976970646235, 0.839704784149512, 0.93253168334449255, 0.98695326425858598},
};

static const double leg_w[10][10] = {
    {1},
    {0.5, 0.5},
    {0.27777777777777801, 0.44444444444444448, 0.27777777777777801},
    {0.17392742256872701, 0.32607257743127299, 0.32607257743127299, 0.17392742256872701},
    {0.1184634425280945, 0.23931433524968301, 0.2844444444444445, 0.23931433524968301, 0.1184634425280945},
    {0.085662246189584998, 0.1803807865240695, 0.23395696728634549, 0.23395696728634549, 0.1803807865240695, 0.085662246189584998},
    {0.064742483084435004, 0.13985269574463849, 0.19091502525255949, 0.20897959183673451, 0.19091502525255949, 0.13985269574463849, 0.064742483084435004},
    {0.050614268145187997, 0.11119051722668701, 0.1568533229389435, 0.181341891689181, 0.181341891689181, 0.1568533229389435, 0.11119051722668701, 0.050614268145187997},
    {0.040637194180786998, 0.090324080347428504, 0.1303053482014675, 0.15617353852000149, 0.16511967750063, 0.15617353852000149, 0.1303053482014675, 0.090324080347428504, 0.040637194180786998},
    {0.033335672154344, 0.074725674575290502, 0.10954318125799101, 0.13463335965499801, 0.14776211235737649, 0.14776211235737649, 0.13463335965499801, 0.10954318125799101, 0.074725674575290502, 0.033335672154344},
};

static const double lob_x[10][10] = {
    {0.0},
    {0, 1},
    {0, 0.5, 1},
    {0, 0.27639320225002101, 0.72360679774997894, 1},
    {0, 0.17267316464601151, 0.5, 0.82732683535398843, 1},
    {0, 0.11747233803526752, 0.35738424175967753, 0.64261575824032247, 0.88252766196473242, 1},
    {0, 0.084888051860716518, 0.26557560326464302, 0.5, 0.73442439673535698, 0.91511194813928354, 1},
    {0, 0.064129925745196992, 0.20414990928342852, 0.39535039104876052, 0.60464960895123954, 0.79585009071657153, 0.93587007425480351, 1},
    {0, 0.050121002294269523, 0.16140686024463102, 0.31844126808691098, 0.5, 0.68155873191308902, 0.83859313975536898, 0.94987899770573048, 1},
    {0, 0.040233045916770516, 0.13061306744724749, 0.26103752509477751, 0.4173605211668065, 0.58263947883319345, 0.73896247490522249, 0.86938693255275257, 0.95976695408322943, 1},
};

static const double lob_w[10][10] = {
    {0.0},
    {0.5, 0.5},
    {0.16666666666666649, 0.66666666666666496, 0.16666666666666699},
    {0.083333333333333495, 0.41666666666666652, 0.41666666666666702, 0.083333333333332996},
    {0.050000000000000003, 0.27222222222222248, 0.35555555555555551, 0.27222222222222198, 0.050000000000000003},
    {0.033333333333333298, 0.189237478148924, 0.27742918851774301, 0.27742918851774351, 0.189237478148924, 0.033333333333333402},
    {0.023809523809523649, 0.13841302368078301, 0.2158726906049315, 0.243809523809524, 0.2158726906049315, 0.13841302368078351, 0.023809523809523999},
    {0.017857142857142801, 0.105352113571753, 0.17056134624175251, 0.206229397329352, 0.2062293973293515, 0.17056134624175251, 0.105352113571753, 0.017857142857143099},
    {0.0138888888888889, 0.082747680780402996, 0.13726935625008099, 0.173214255486523, 0.18575963718820851, 0.1732142554865235, 0.13726935625008049, 0.082747680780402996, 0.013888888888889049},
    {0.01111111111111125, 0.066652995425535003, 0.112444671031563, 0.146021341839842, 0.163769880591949, 0.1637698805919485, 0.1460213418398425, 0.112444671031563, 0.066652995425535003, 0.01111111111111125},
};

_Static_assert(RTHS_FE_MAX_IP <= 10, "OpenSees' integration tables stop at 10 points");

rths_status rths_fe_integration_points(uint32_t integ, uint32_t n, double *xi, double *wt) {
  if (!xi || !wt) return RTHS_E_NULL;
  const double(*X)[10];
  const double(*W)[10];
  if (integ == RTHS_FE_INTEG_LEGENDRE && n >= 1 && n <= RTHS_FE_MAX_IP) {
    X = leg_x;
    W = leg_w;
  } else if (integ == RTHS_FE_INTEG_LOBATTO && n >= 2 && n <= RTHS_FE_MAX_IP) {
    X = lob_x;
    W = lob_w;
  } else {
    return RTHS_E_FE_ELEM_PARAM;
  }
  for (uint32_t i = 0; i < n; ++i) {
    xi[i] = X[n - 1][i];
    wt[i] = W[n - 1][i];
  }
  return RTHS_OK;
}

/* ---- prepare ---------------------------------------------------------------------- */
static rths_status check_mat(const rths_fe_elem_desc *d, uint32_t k, const rths_mat_desc *mats,
                             uint32_t n_mats, const char **why) {
  if (!mats || d->mat[k] >= n_mats) FAIL(RTHS_E_FE_ELEM_MAT, "element: -mat index out of range");
  if (rths_mat_validate(&mats[d->mat[k]], why) != RTHS_OK) return RTHS_E_FE_ELEM_MAT;
  return RTHS_OK;
}

/* rows of the directions of a zeroLength / twoNodeLink: local axes x, y (from x and yp as
 * OpenSees ZeroLength::setUp: z = x cross yp, y = z cross x), then per direction the
 * ZeroLength setTran1d row (dir 1, 2: translation along local x, y; 3: rotation about z),
 * or the TwoNodeLink Tlb Tgl row (with the shear distance for dir 2). */
static rths_status link_rows(rths_fe_elem *e, double x0, double x1, double yp0, double yp1,
                             const char **why) {
  const double z2 = x0 * yp1 - x1 * yp0;
  const double y0 = -z2 * x1, y1 = z2 * x0;
  const double xn = sqrt(x0 * x0 + x1 * x1), yn = sqrt(y0 * y0 + y1 * y1), zn = fabs(z2);
  if (!(xn > 0.0) || !(yn > 0.0) || !(zn > 0.0))
    FAIL(RTHS_E_FE_ELEM_PARAM, "element: -orient vectors are zero or parallel");
  const double T[3][3] = {{x0 / xn, x1 / xn, 0.0}, {y0 / yn, y1 / yn, 0.0}, {0.0, 0.0, z2 / zn}};
  e->c = T[0][0];
  e->s = T[0][1];
  for (uint32_t k = 0; k < e->d.n_dir; ++k) {
    const uint32_t dir = e->d.dir[k] - 1; /* 0 x, 1 y, 2 rz */
    double *r = e->tz[k];
    memset(r, 0, 6 * sizeof(double));
    if (dir < 2) {
      r[3] = T[dir][0];
      r[4] = T[dir][1];
    } else {
      r[5] = T[2][2];
    }
    for (int j = 0; j < 3; ++j) r[j] = -r[j + 3];
    if (e->d.type == RTHS_FE_TWO_NODE_LINK && dir == 1 && e->L > 0.0) {
      /* Tlb(i,2) = -sD L, Tlb(i,5) = -(1 - sD) L on the local rotations (= T[2][2] rz) */
      r[2] += -e->d.shear_dist * e->L * T[2][2];
      r[5] += -(1.0 - e->d.shear_dist) * e->L * T[2][2];
    }
  }
  return RTHS_OK;
}

rths_status rths_fe_elem_prepare(const rths_fe_elem_desc *desc, const double xy[4],
                                 const rths_mat_desc *mats, uint32_t n_mats, const rths_sec *secs,
                                 uint32_t n_secs, rths_fe_elem *e, const char **why) {
  if (!desc || !xy || !e) FAIL(RTHS_E_NULL, "element: NULL argument");
  for (int k = 0; k < 4; ++k)
    if (!fin(xy[k])) FAIL(RTHS_E_NONFINITE, "element: node coordinate is NaN or Inf");
  rths_fe_elem p;
  memset(&p, 0, sizeof p);
  p.d = *desc;
  p.mats = mats;
  const rths_fe_elem_desc *d = &p.d;
  const double dx = xy[2] - xy[0], dy = xy[3] - xy[1];
  const double L = sqrt(dx * dx + dy * dy);
  const double vm = fmax(fmax(hypot(xy[0], xy[1]), hypot(xy[2], xy[3])), 1.0);
  const int beam = d->type == RTHS_FE_ELASTIC_BEAM || d->type == RTHS_FE_DISP_BEAM ||
                   d->type == RTHS_FE_FORCE_BEAM;
  rths_status s;
  switch (d->type) {
    case RTHS_FE_ELASTIC_BEAM:
    case RTHS_FE_DISP_BEAM:
    case RTHS_FE_FORCE_BEAM:
    case RTHS_FE_TRUSS:
      if (!(L > 1e-12 * vm)) FAIL(RTHS_E_FE_ELEM_GEOM, "element: length is zero (nodes I and J coincide)");
      p.L = L;
      p.c = dx / L;
      p.s = dy / L;
      break;
    case RTHS_FE_ZERO_LENGTH:
      if (L > 1e-6 * vm)
        FAIL(RTHS_E_FE_ELEM_GEOM, "zeroLength: nodes I and J must coincide (|J - I| > 1e-6 of the coordinates)");
      break;
    case RTHS_FE_TWO_NODE_LINK:
      p.L = L;
      break;
    default:
      FAIL(RTHS_E_FE_ELEM_TYPE, "element: type unknown");
  }
  if (beam) {
    if (d->transf != RTHS_FE_TRANSF_LINEAR && d->transf != RTHS_FE_TRANSF_PDELTA &&
        d->transf != RTHS_FE_TRANSF_COROT)
      FAIL(RTHS_E_FE_ELEM_TRANSF, "element: geomTransf must be Linear, PDelta or Corotational");
  }
  if (d->type == RTHS_FE_ELASTIC_BEAM) {
    if (!fin(d->A) || !fin(d->E) || !fin(d->I)) FAIL(RTHS_E_NONFINITE, "elasticBeamColumn: A, E or Iz is NaN or Inf");
    if (!(d->A > 0.0)) FAIL(RTHS_E_FE_ELEM_PARAM, "elasticBeamColumn: A must be > 0");
    if (!(d->E > 0.0)) FAIL(RTHS_E_FE_ELEM_PARAM, "elasticBeamColumn: E must be > 0");
    if (!(d->I > 0.0)) FAIL(RTHS_E_FE_ELEM_PARAM, "elasticBeamColumn: Iz must be > 0");
    const double EoverL = d->E / L, EIoverL2 = 2.0 * d->I * EoverL, EIoverL4 = 2.0 * EIoverL2;
    p.kb[0] = d->A * EoverL;
    p.kb[4] = p.kb[8] = EIoverL4;
    p.kb[5] = p.kb[7] = EIoverL2;
  } else if (d->type == RTHS_FE_DISP_BEAM || d->type == RTHS_FE_FORCE_BEAM) {
    if (d->integ != RTHS_FE_INTEG_LEGENDRE && d->integ != RTHS_FE_INTEG_LOBATTO)
      FAIL(RTHS_E_FE_ELEM_TRANSF, "element: beamIntegration must be Legendre or Lobatto");
    if (rths_fe_integration_points(d->integ, d->n_ip, p.xi, p.wt) != RTHS_OK)
      FAIL(RTHS_E_FE_ELEM_PARAM, d->integ == RTHS_FE_INTEG_LOBATTO
                                     ? "element: Lobatto N must be in [2, RTHS_FE_MAX_IP]"
                                     : "element: Legendre N must be in [1, RTHS_FE_MAX_IP]");
    if (!secs || d->sec >= n_secs) FAIL(RTHS_E_FE_ELEM_MAT, "element: section index out of range");
    p.sec = &secs[d->sec];
    if (p.sec->n_fib == 0 || p.sec->n_fib > RTHS_SEC_MAX_FIBERS || !p.sec->fib || !p.sec->mats)
      FAIL(RTHS_E_FE_ELEM_MAT, "element: section is not prepared (no fibers)");
    if (d->type == RTHS_FE_FORCE_BEAM) {
      if (d->max_iter < 1 || d->max_iter > RTHS_FE_FB_MAX_ITER)
        FAIL(RTHS_E_FE_ELEM_PARAM, "forceBeamColumn: maxIters must be in [1, RTHS_FE_FB_MAX_ITER]");
      if (!fin(d->tol) || d->tol < 0.0) FAIL(RTHS_E_FE_ELEM_PARAM, "forceBeamColumn: tol must be >= 0");
      double ks[4], fs[4];
      rths_sec_initial_tangent(p.sec, ks);
      if (!rths_fe_inv2(ks, fs))
        FAIL(RTHS_E_FE_ELEM_SOLVE, "forceBeamColumn: section initial tangent is singular");
    }
    p.n_slots = d->n_ip * (p.sec->n_fib + (d->type == RTHS_FE_FORCE_BEAM ? 1u : 0u));
  } else if (d->type == RTHS_FE_TRUSS) {
    if (!fin(d->A)) FAIL(RTHS_E_NONFINITE, "truss: A is NaN or Inf");
    if (!(d->A > 0.0)) FAIL(RTHS_E_FE_ELEM_PARAM, "truss: A must be > 0");
    if (d->flags & ~(RTHS_FE_DO_RAYLEIGH | RTHS_FE_COROT_TRUSS))
      FAIL(RTHS_E_FE_ELEM_PARAM, "truss: unknown flag");
    if ((s = check_mat(d, 0, mats, n_mats, why)) != RTHS_OK) return s;
    const double r[6] = {-p.c, -p.s, 0.0, p.c, p.s, 0.0};
    memcpy(p.tz[0], r, sizeof r);
    p.n_slots = 1;
  } else { /* zeroLength, twoNodeLink */
    if (d->n_dir < 1 || d->n_dir > 3) FAIL(RTHS_E_FE_ELEM_PARAM, "element: number of -dir must be 1..3");
    if (d->flags & ~(RTHS_FE_DO_RAYLEIGH | RTHS_FE_ORIENT)) FAIL(RTHS_E_FE_ELEM_PARAM, "element: unknown flag");
    for (uint32_t k = 0; k < d->n_dir; ++k) {
      if (d->dir[k] < 1 || d->dir[k] > 3)
        FAIL(RTHS_E_FE_ELEM_PARAM, "element: -dir must be 1 (x), 2 (y) or 3 (rz) in 2D");
      for (uint32_t j = 0; j < k; ++j)
        if (d->dir[j] == d->dir[k]) FAIL(RTHS_E_FE_ELEM_PARAM, "element: -dir repeated");
      if ((s = check_mat(d, k, mats, n_mats, why)) != RTHS_OK) return s;
    }
    double x0 = 1.0, x1 = 0.0, yp0 = 0.0, yp1 = 1.0;
    if (d->flags & RTHS_FE_ORIENT) {
      for (int k = 0; k < 4; ++k)
        if (!fin(d->orient[k])) FAIL(RTHS_E_NONFINITE, "element: -orient is NaN or Inf");
      x0 = d->orient[0];
      x1 = d->orient[1];
      yp0 = d->orient[2];
      yp1 = d->orient[3];
    } else if (d->type == RTHS_FE_TWO_NODE_LINK && L > DBL_EPSILON) {
      x0 = dx / L; /* TwoNodeLink: local x from I to J, y = z cross x */
      x1 = dy / L;
      yp0 = -x1;
      yp1 = x0;
    }
    if (d->type == RTHS_FE_TWO_NODE_LINK) {
      if (!fin(d->shear_dist)) FAIL(RTHS_E_NONFINITE, "twoNodeLink: -shearDist is NaN or Inf");
      if (!(d->shear_dist >= 0.0 && d->shear_dist <= 1.0))
        FAIL(RTHS_E_FE_ELEM_PARAM, "twoNodeLink: -shearDist must be in [0, 1]");
    }
    if ((s = link_rows(&p, x0, x1, yp0, yp1, why)) != RTHS_OK) return s;
    p.n_slots = d->n_dir;
  }
  *e = p;
  return RTHS_OK;
}

uint32_t rths_fe_elem_n_slots(const rths_fe_elem *e) { return e ? e->n_slots : 0u; }

rths_status rths_fe_elem_bind(const rths_fe_elem *e, rths_fe_elem_state *st, rths_mat_state *slots,
                              uint32_t n) {
  if (!e || !st || (!slots && e->n_slots > 0)) return RTHS_E_NULL;
  if (n < e->n_slots) return RTHS_E_CAPACITY;
  memset(st, 0, sizeof *st);
  st->slot = slots;
  st->n_slots = e->n_slots;
  return RTHS_OK;
}

static int is_beam(const rths_fe_elem *e) {
  return e->d.type == RTHS_FE_ELASTIC_BEAM || e->d.type == RTHS_FE_DISP_BEAM ||
         e->d.type == RTHS_FE_FORCE_BEAM;
}

void rths_fe_elem_init(const rths_fe_elem *e, rths_fe_elem_state *st) {
  if (!e || !st) return;
  rths_mat_state *slot = st->slot;
  const uint32_t n = st->n_slots;
  memset(st, 0, sizeof *st);
  st->slot = slot;
  st->n_slots = n;
  if (is_beam(e)) {
    rths_fe_beam_init(e, st);
  } else {
    const uint32_t nd = e->d.type == RTHS_FE_TRUSS ? 1u : e->d.n_dir;
    for (uint32_t k = 0; k < nd; ++k)
      if (rths_mat_init(&e->mats[e->d.mat[k]], &slot[k]) != RTHS_OK) return; /* validated */
  }
}

/* header copy that keeps dst's slice; with slots: the slots too */
static void copy_state(const rths_fe_elem *e, rths_fe_elem_state *dst,
                       const rths_fe_elem_state *src, int slots) {
  rths_mat_state *slot = dst->slot;
  const uint32_t n = dst->n_slots;
  *dst = *src;
  dst->slot = slot;
  dst->n_slots = n;
  if (slots && slot != src->slot)
    for (uint32_t i = 0; i < e->n_slots; ++i) slot[i] = src->slot[i];
}

rths_status rths_fe_elem_trial(const rths_fe_elem *e, const rths_fe_elem_state *c,
                               rths_fe_elem_state *t, const double ue[6], const double ve[6],
                               double dt, double fe[6], double ke[36]) {
  if (!e || !c || !t || !ue || !ve || !fe) return RTHS_E_NULL;
  if (e->n_slots > 0 && (!c->slot || !t->slot || c->slot == t->slot)) return RTHS_E_NULL;
  for (int i = 0; i < 6; ++i)
    if (!fin(ue[i]) || !fin(ve[i])) return RTHS_E_NONFINITE;
  if (!fin(dt) || dt < 0.0) return RTHS_E_NONFINITE;
  copy_state(e, t, c, 0); /* every family writes all of its trial slots */
  rths_status s = is_beam(e) ? rths_fe_beam_trial(e, c, t, ue, ve, dt, fe, ke)
                             : rths_fe_link_trial(e, c, t, ue, ve, dt, fe, ke);
  if (s == RTHS_OK)
    for (int i = 0; i < 6; ++i)
      if (!fin(fe[i])) s = RTHS_E_NONFINITE;
  if (s != RTHS_OK) {
    copy_state(e, t, c, 1);
    memset(fe, 0, 6 * sizeof(double));
    if (ke) memset(ke, 0, 36 * sizeof(double));
    return s;
  }
  memcpy(t->ue, ue, sizeof t->ue);
  return RTHS_OK;
}

void rths_fe_elem_commit(const rths_fe_elem *e, rths_fe_elem_state *committed,
                         const rths_fe_elem_state *trial) {
  if (!e || !committed || !trial || committed == trial) return;
  copy_state(e, committed, trial, 1);
}

void rths_fe_elem_initial_stiffness(const rths_fe_elem *e, double ke[36]) {
  if (!e || !ke) return;
  if (is_beam(e)) {
    double kb[9];
    rths_fe_beam_initial_basic(e, kb);
    rths_fe_transf_initial_stiff(e, kb, ke);
  } else {
    rths_fe_link_initial(e, 0, ke);
  }
}

void rths_fe_elem_initial_damping(const rths_fe_elem *e, double ce[36]) {
  if (!e || !ce) return;
  if (is_beam(e)) {
    memset(ce, 0, 36 * sizeof(double));
    return;
  }
  rths_fe_link_initial(e, 1, ce);
}

int rths_fe_elem_rayleigh(const rths_fe_elem *e) {
  if (!e) return 0;
  return is_beam(e) ? 1 : (e->d.flags & RTHS_FE_DO_RAYLEIGH) != 0;
}

rths_status rths_fe_elem_section(const rths_fe_elem *e, const rths_fe_elem_state *st, uint32_t ip,
                                 double def[2], double force[2]) {
  if (!e || !st || !def || !force) return RTHS_E_NULL;
  if ((e->d.type != RTHS_FE_DISP_BEAM && e->d.type != RTHS_FE_FORCE_BEAM) || ip >= e->d.n_ip)
    return RTHS_E_RANGE;
  const rths_sec *sec = e->sec;
  const rths_mat_state *f = &st->slot[ip * sec->n_fib];
  double N = 0.0, M = 0.0;
  for (uint32_t i = 0; i < sec->n_fib; ++i) {
    const double fs0 = f[i].stress * sec->fib[i].area;
    N += fs0;
    M += fs0 * -(sec->fib[i].y - sec->y_bar);
  }
  force[0] = N;
  force[1] = M;
  if (e->d.type == RTHS_FE_FORCE_BEAM) {
    const rths_mat_state *x = &st->slot[e->d.n_ip * sec->n_fib + ip];
    def[0] = x->h.w[0];
    def[1] = x->h.w[1];
  } else {
    const double oneOverL = 1.0 / e->L, xi6 = 6.0 * e->xi[ip];
    def[0] = oneOverL * st->v[0];
    def[1] = oneOverL * ((xi6 - 4.0) * st->v[1] + (xi6 - 2.0) * st->v[2]);
  }
  return RTHS_OK;
}
