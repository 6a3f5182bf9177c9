/* support_blobgen.c -- see fuzz_blobgen.h. */
#include "fuzz_blobgen.h"

#include "rths/config_blob.h"
#include "blob_build.h"
#include "cfg_enc_gen.h"
#include "rths/element.h"
#include "rths/limits.h"

#define FZB_MAX_REC 48
#define FZB_MAX_VALS 2048

typedef struct {
  uint16_t tag;
  uint32_t off, n; /* doubles in vals[] */
} fzb_rec;

typedef struct {
  fzb_rec rec[FZB_MAX_REC];
  uint32_t nrec;
  double vals[FZB_MAX_VALS];
  uint32_t nvals;
} fzb_list;

double fzb_val(fz_reader *r, double good) {
  const uint8_t sel = fz_u8(r);
  if (sel < 208) return good;
  return fz_f64_any(r, 0.5 * good, 2.0 * good + 1.0);
}

static double *rec_begin(fzb_list *L, uint16_t tag) {
  if (L->nrec >= FZB_MAX_REC) return NULL;
  fzb_rec *q = &L->rec[L->nrec];
  q->tag = tag;
  q->off = L->nvals;
  q->n = 0;
  return &L->vals[L->nvals];
}

/* push a value into the record being built */
static void put(fzb_list *L, double v) {
  if (L->nvals >= FZB_MAX_VALS || L->nrec >= FZB_MAX_REC) return;
  L->vals[L->nvals++] = v;
  L->rec[L->nrec].n++;
}

static void rec_end(fzb_list *L) {
  if (L->nrec < FZB_MAX_REC) L->nrec++;
}

void fzb_elem_defaults(uint32_t type, double p[16], uint32_t *np) {
  for (int k = 0; k < 16; ++k) p[k] = 0.0;
  switch (type) {
    case RTHS_ELEM_LINEAR: p[0] = 1e5; p[1] = 100.0; *np = 2; break;
    case RTHS_ELEM_BILINEAR: p[0] = 1e6; p[1] = 1e4; p[2] = 0.05; *np = 3; break;
    case RTHS_ELEM_BOUCWEN:
      p[RTHS_BW_ALPHA] = 0.1; p[RTHS_BW_K0] = 1e5; p[RTHS_BW_N] = 1.0;
      p[RTHS_BW_GAMMA] = 50.0; p[RTHS_BW_BETA] = 50.0; p[RTHS_BW_A0] = 1.0;
      p[RTHS_BW_TOL] = 1e-12; p[RTHS_BW_MAXITER] = 50.0; *np = 11; break;
    case RTHS_ELEM_CUREE: /* seed 002 wall (test_elem_curee.c), SI */
      p[RTHS_CUREE_F0] = 22241.1; p[RTHS_CUREE_FI] = 2579.97; p[RTHS_CUREE_DU] = 0.096774;
      p[RTHS_CUREE_K0] = 1544600.0; p[RTHS_CUREE_R1] = 0.067; p[RTHS_CUREE_R2] = -0.132;
      p[RTHS_CUREE_R3] = 1.164; p[RTHS_CUREE_R4] = 0.012; p[RTHS_CUREE_ALPHA] = 0.75;
      p[RTHS_CUREE_BETA] = 1.10; *np = 10; break;
    case RTHS_ELEM_VISCOUS_TOGGLE: p[0] = 1e4; p[1] = 2.0; *np = 2; break;
    case RTHS_ELEM_MAXWELL: p[0] = 1e6; p[1] = 1e4; p[2] = 0.5; p[3] = 0.0; *np = 4; break;
    default: *np = 0; break;
  }
}

static void wr_u32(uint8_t *p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = (uint8_t)(v >> (8 * i));
}

static void wr_f64(uint8_t *p, double d) {
  uint64_t u;
  memcpy(&u, &d, sizeof u);
  for (int i = 0; i < 8; ++i) p[i] = (uint8_t)(u >> (8 * i));
}

/* records of other kinds with junk payloads (and an unknown tag) */
static const uint16_t k_other_tags[] = {
    RTHS_TAG_MONITOR, RTHS_TAG_INTEGRATOR, RTHS_TAG_COMP, RTHS_TAG_ATS, RTHS_TAG_SHAPING,
    RTHS_TAG_MR,      RTHS_TAG_IFF,        RTHS_TAG_SAFETY, 0x8001, 0x8002, 0x8005, 0x0003};

/* Build a good configuration of the shape the fuzz bytes choose from the schema's own
 * record structs (rths/cfg_gen.h, encoders cfg_enc_gen.h); the values are then
 * perturbed record by record, double by double (fzb_val), so nasty values reach every
 * field without this file knowing any record layout. */
static uint32_t build_good(fz_reader *r, uint8_t *buf, uint32_t cap, uint8_t flags) {
  static double mvals[64], kvals[64], cvals[64], iota[8], acc[32], tvals[16], init[2], mon[6];
  blob_builder b;
  bb_init(&b, buf, cap);
  const uint32_t n = 1u + fz_u8(r) % 6u;
  const uint32_t nact = 1u + fz_u8(r) % 2u;
  const uint32_t damping = fz_u8(r) % 3u;
  if (!(flags & 1u)) {
    static const double rates[] = {256, 512, 1000, 1024, 2048, 4096, 20000};
    rths_cfg_run run;
    rths_cfg_run_default(&run);
    run.rate_hz = rates[fz_u8(r) % 7u];
    run.n_sub = 1u + fz_u8(r) % 8u;
    run.duration_s = 0.5;
    run.arm_velocity = 0.01;
    run.n_act = nact;
    for (uint32_t k = 0; k < nact; ++k) init[k] = fz_f64_in(r, -0.01, 0.01);
    run.init_cmd = (rths_cfg_arr){NULL, init, nact};
    cfge_run(&b, &run);
  }
  if (!(flags & 2u)) {
    rths_cfg_model model;
    rths_cfg_model_default(&model);
    model.n = n;
    model.damping = (rths_cfg_enum_damping)damping;
    model.zeta = 0.05;
    model.mode_a = 1;
    model.mode_b = n > 1 ? 2 : 1;
    if (damping == 1u && n == 1u) model.damping = RTHS_CFG_DAMPING_NONE;
    cfge_model(&b, &model);
    /* MASS: diagonal + symmetric coupling (diagonally dominant -> SPD) */
    double m[8];
    for (uint32_t i = 0; i < n; ++i) m[i] = fz_f64_log(r, 1.0, 1e5);
    const double cpl = (flags & 4u) ? 0.1 : 0.0;
    for (uint32_t j = 0; j < n; ++j)
      for (uint32_t i = 0; i < n; ++i)
        mvals[i + j * n] = i == j ? m[i] : (i + 1 == j || j + 1 == i) ? cpl * (m[i] < m[j] ? m[i] : m[j]) : 0.0;
    cfge_mass(&b, &(rths_cfg_mass){{NULL, mvals, n * n}});
    /* K_LIN: shear building, story stiffness k_i between i-1 and i */
    double ks[8];
    for (uint32_t i = 0; i < n; ++i) ks[i] = fz_f64_log(r, 1e3, 1e8);
    for (uint32_t j = 0; j < n; ++j)
      for (uint32_t i = 0; i < n; ++i) {
        double g = 0.0;
        if (i == j) g = ks[i] + (i + 1 < n ? ks[i + 1] : 0.0);
        else if (i + 1 == j) g = -ks[j];
        else if (j + 1 == i) g = -ks[i];
        kvals[i + j * n] = g;
      }
    cfge_k_lin(&b, &(rths_cfg_k_lin){{NULL, kvals, n * n}});
    if (damping == 2u) {
      for (uint32_t j = 0; j < n; ++j)
        for (uint32_t i = 0; i < n; ++i) cvals[i + j * n] = i == j ? 0.01 * m[i] : 0.0;
      cfge_c_given(&b, &(rths_cfg_c_given){{NULL, cvals, n * n}});
    }
    for (uint32_t i = 0; i < n; ++i) iota[i] = 1.0;
    cfge_iota(&b, &(rths_cfg_iota){{NULL, iota, n}});
    rths_cfg_monitor mo;
    mo.count = n < 6u ? n : 6u;
    for (uint32_t i = 0; i < mo.count; ++i) mon[i] = i;
    mo.dof = (rths_cfg_arr){NULL, mon, mo.count};
    cfge_monitor(&b, &mo);
  }
  if (flags & 8u) {
    const uint32_t cnt = 2u + fz_u8(r) % 30u;
    for (uint32_t k = 0; k < cnt; ++k) acc[k] = fz_f64_in(r, -10.0, 10.0);
    rths_cfg_ground g = {0.005, 1.0, cnt, {NULL, acc, cnt}};
    cfge_ground(&b, &g);
  }
  const uint32_t nloads = fz_u8(r) % 3u;
  for (uint32_t l = 0; l < nloads; ++l) {
    rths_cfg_load L;
    rths_cfg_load_default(&L);
    L.kind = (rths_cfg_enum_load_kind)(1u + fz_u8(r) % 3u);
    L.dof = fz_u8(r) % n;
    L.amplitude = fz_f64_in(r, -1e4, 1e4);
    L.t0 = fz_f64_in(r, 0.0, 1.0);
    if (L.kind == RTHS_CFG_LOAD_KIND_RAMP) {
      L.v.ramp.t_ramp = 0.2;
    } else if (L.kind == RTHS_CFG_LOAD_KIND_SINE_TRAIN) {
      L.v.sine_train.period = 0.2;
      L.v.sine_train.cycles = 3.0;
    } else {
      const uint32_t cnt = 2u + fz_u8(r) % 8u;
      for (uint32_t k = 0; k < cnt; ++k) tvals[k] = fz_f64_in(r, -1.0, 1.0);
      L.v.table.dt = 0.01;
      L.v.table.count = cnt;
      L.v.table.values = (rths_cfg_arr){NULL, tvals, cnt};
    }
    cfge_load(&b, &L);
  }
  const uint32_t nel = fz_u8(r) % 4u;
  for (uint32_t e = 0; e < nel; ++e) {
    const uint32_t type = 1u + fz_u8(r) % 6u;
    const uint32_t j = fz_u8(r) % n;
    rths_cfg_element E;
    rths_cfg_element_default(&E);
    E.type = (rths_cfg_enum_element_type)type;
    E.dof_i = (int32_t)j - 1;
    E.dof_j = (int32_t)j;
    double p[16];
    uint32_t np;
    fzb_elem_defaults(type, p, &np);
    (void)rths_cfg_element_set_params(&E, p, np);
    cfge_element(&b, &E);
  }
  if (!(flags & 16u)) { /* exec needs one per actuator when there is a model */
    for (uint32_t a = 0; a < nact; ++a) {
      const uint32_t j = fz_u8(r) % n;
      rths_cfg_exp_act x = {(int32_t)j - 1, (int32_t)j, fz_f64_log(r, 1.0, 1e7), fz_f64_in(r, 0.0, 1e3), 1.0};
      cfge_exp_act(&b, a, &x);
    }
  }
  rths_cfg_integrator in;
  rths_cfg_integrator_default(&in);
  in.kind = (rths_cfg_enum_integrator)(1u + fz_u8(r) % 5u);
  in.rho_inf = fz_f64_in(r, 0.0, 1.0);
  cfge_integrator(&b, &in);
  for (uint32_t a = 0; a < nact; ++a) {
    rths_cfg_safety sf;
    rths_cfg_safety_default(&sf);
    sf.x_min = -0.2;
    sf.x_max = 0.2;
    sf.v_max = 2.0;
    sf.stuck_move = 1e-3;
    sf.i_max = 2.0;
    cfge_safety(&b, a, &sf);
    if (fz_u8(r) & 1u) {
      rths_cfg_comp c;
      rths_cfg_comp_default(&c);
      c.kind = (rths_cfg_enum_compensator)(fz_u8(r) % 5u);
      c.tau = fz_f64_in(r, 0.0, 0.03);
      c.alpha = 2.0;
      cfge_comp(&b, a, &c);
    }
  }
  if (fz_u8(r) & 1u) {
    rths_cfg_safety_global sg;
    rths_cfg_safety_global_default(&sg);
    sg.v_hold = fz_f64_in(r, 0.001, 0.1);
    sg.overrun_budget = 1000000000u;
    cfge_safety_global(&b, &sg);
  }
  if (fz_u8(r) & 1u) {
    rths_cfg_shaping sh;
    rths_cfg_shaping_default(&sh);
    sh.order = fz_u8(r) % 4u;
    sh.mode = (rths_cfg_enum_shaping_mode)(fz_u8(r) % 2u);
    cfge_shaping(&b, &sh);
  }
  return bb_finish(&b);
}

uint32_t fzb_build(fz_reader *r, uint8_t *buf, uint32_t cap) {
  static uint8_t good[65536];
  const uint8_t flags = fz_u8(r);
  const uint32_t glen = build_good(r, good, sizeof good, flags);
  if (glen == 0 || glen > cap) return 0;
  /* re-serialize record by record: every double may be replaced (fzb_val), records may
   * be swapped, junk records added */
  static fzb_list L;
  L.nrec = 0;
  L.nvals = 0;
  uint32_t off = 0, plen = 0;
  uint16_t tag = 0;
  const uint8_t *p = NULL;
  while (rths_blob_next(good, glen, &off, &tag, &p, &plen)) {
    if (!rec_begin(&L, tag)) break;
    for (uint32_t k = 0; k < plen / 8u; ++k) {
      double v;
      memcpy(&v, p + 8u * k, sizeof v);
      put(&L, fzb_val(r, v));
    }
    rec_end(&L);
  }
  const uint32_t nother = (flags & 32u) ? 1u + fz_u8(r) % 4u : 0u;
  for (uint32_t o = 0; o < nother; ++o) {
    const uint16_t t = k_other_tags[fz_u8(r) % (sizeof k_other_tags / sizeof k_other_tags[0])];
    const uint32_t k = fz_u8(r) % 24u;
    if (!rec_begin(&L, t)) break;
    for (uint32_t i = 0; i < k; ++i) put(&L, fz_f64_any(r, 0.0, 10.0));
    rec_end(&L);
  }
  if ((flags & 64u) && L.nrec >= 2) { /* swap two records (order must not matter) */
    const uint32_t a = fz_u8(r) % L.nrec, b2 = fz_u8(r) % L.nrec;
    const fzb_rec t = L.rec[a];
    L.rec[a] = L.rec[b2];
    L.rec[b2] = t;
  }
  uint32_t len = RTHS_BLOB_HEADER;
  for (uint32_t q = 0; q < L.nrec; ++q) {
    const uint32_t pl = 8u * L.rec[q].n;
    if (len + 8u + pl > cap) return 0;
    uint8_t *h = buf + len;
    h[0] = (uint8_t)L.rec[q].tag;
    h[1] = (uint8_t)(L.rec[q].tag >> 8);
    h[2] = h[3] = 0;
    wr_u32(h + 4, pl);
    for (uint32_t k = 0; k < L.rec[q].n; ++k) wr_f64(h + 8 + 8u * k, L.vals[L.rec[q].off + k]);
    len += 8u + pl;
  }
  uint32_t nrec = L.nrec;
  if ((flags & 128u) && len > RTHS_BLOB_HEADER) { /* damage the body behind a good CRC */
    const uint32_t at = RTHS_BLOB_HEADER + fz_u16(r) % (len - RTHS_BLOB_HEADER);
    const uint8_t how = fz_u8(r);
    if (how & 1u) buf[at] ^= (uint8_t)(1u << ((how >> 1) & 7u));
    else if (how & 2u) nrec += 1u;
    else if (len > RTHS_BLOB_HEADER + 8u) len -= 8u; /* drop the last 8 bytes */
  }
  memcpy(buf, RTHS_BLOB_MAGIC, 8);
  wr_u32(buf + 8, RTHS_BLOB_VERSION);
  wr_u32(buf + 12, len);
  wr_u32(buf + 16, rths_crc32(buf + RTHS_BLOB_HEADER, len - RTHS_BLOB_HEADER));
  wr_u32(buf + 20, nrec);
  return len;
}
