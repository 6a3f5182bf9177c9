/* fuzz_fe_model.c -- target: the FE model description (rths_fe_prepare), the FE
 * integrator's preparation and steps (rths_exec_fe_*), and the FE records of the
 * configuration blob staged through the exec (exec_fe_hook.c).
 *
 * Byte layout: a base frame (stories 1-3, bays 1-2, hinge floors; tests/firmware/support/
 * fe_frame.c: elastic beams and columns, Steel01 zeroLength hinges tied by equalDOF,
 * Rayleigh, a Path ground motion, a roof recorder), then a mutation count and that many
 * mutations (op byte + operands: node coordinates / fixities / masses, constraints,
 * element nodes / types / parameters / flags, materials, a fiber section and a beam on it,
 * time series, excitation, load patterns, recorders, actuators, damping, a count over its
 * limits.h capacity, the ordering), then the integrator (kind, rate, rho, weighting, commit,
 * solver, start), then the forces of up to 48 steps.
 * Invariants:
 *   - rths_fe_prepare returns a documented code; a refusal names a field "fe*" (and
 *     err.code is the returned code);
 *   - rths_exec_fe_prepare returns a documented code;
 *   - accepted: every step returns RTHS_OK with a finite committed state and finite
 *     recorders, or a documented failure (a non-finite or unconverged state: stop);
 *   - the blob of the same description (one actuator at floor 1 in the base frame, as a
 *     run needs one): a refusal names a key; an accepted blob was
 *     accepted directly too (the schema's ranges may refuse more, never less) unless a
 *     mutation left what the records can express (series offsets, pattern load offsets,
 *     the total sample count: the blob carries values and loads in order). */
#include <string.h>

#include "fe_blob.h"
#include "fe_frame.h"
#include "fuzz_util.h"
#include "rths/exec.h"
#include "rths/exec_fe.h"
#include "rths/fe_model.h"

static rths_fe_desc D;
static rths_fe_model M;
static rths_int_sp SP;
static rths_integrator DN;
static rths_exec_fe X;
static rths_exec EX;
static uint8_t blob[1 << 20];
static int ex_ready;

static int prep_code_ok(rths_status s) {
  switch (s) {
    case RTHS_OK: case RTHS_E_NULL: case RTHS_E_CAPACITY: case RTHS_E_NONFINITE:
    case RTHS_E_RANGE: case RTHS_E_SIZE: case RTHS_E_LA_PATTERN:
    case RTHS_E_MAT_TYPE: case RTHS_E_MAT_PARAM: case RTHS_E_SEC_FIBERS: case RTHS_E_SEC_PARAM:
    case RTHS_E_SEC_MAT: case RTHS_E_FE_ELEM_TYPE: case RTHS_E_FE_ELEM_TRANSF:
    case RTHS_E_FE_ELEM_PARAM: case RTHS_E_FE_ELEM_GEOM: case RTHS_E_FE_ELEM_MAT:
    case RTHS_E_FE_ELEM_SOLVE: case RTHS_E_FE_NODE: case RTHS_E_FE_CONSTRAINT:
    case RTHS_E_FE_MASS: case RTHS_E_FE_DAMPING: case RTHS_E_FE_LOAD: case RTHS_E_FE_RECORDER:
    case RTHS_E_FE_ACTUATOR: case RTHS_E_FE_SECTION:
      return 1;
    default:
      return 0;
  }
}

static int int_code_ok(rths_status s) {
  switch (s) {
    case RTHS_OK: case RTHS_E_NULL: case RTHS_E_EXEC_NO_CONFIG: case RTHS_E_INT_KIND:
    case RTHS_E_RANGE: case RTHS_E_CAPACITY: case RTHS_E_FE_SINGULAR: case RTHS_E_INT_DT:
    case RTHS_E_INT_RHO: case RTHS_E_INT_PARAM: case RTHS_E_INT_SINGULAR: case RTHS_E_NONFINITE:
    case RTHS_E_LA_NOT_SPD: case RTHS_E_LA_SINGULAR: case RTHS_E_FE_ELEM_SOLVE:
    case RTHS_E_MAT_SOLVE: case RTHS_E_MODEL_ELEM_SOLVE: case RTHS_E_INT_DIVERGED:
      return 1;
    default:
      return 0;
  }
}

static int step_code_ok(rths_status s) {
  return s == RTHS_OK || s == RTHS_E_NONFINITE || s == RTHS_E_INT_DIVERGED ||
         s == RTHS_E_FE_ELEM_SOLVE || s == RTHS_E_MAT_SOLVE || s == RTHS_E_MODEL_ELEM_SOLVE ||
         s == RTHS_E_FE_ELEM_GEOM;
}

/* 0 once a mutation leaves what the records can say: the blob stores each series' values
 * and each pattern's loads in order (no offsets, no separate sample count) */
static int g_canon;

static uint32_t pick(fz_reader *r, uint32_t n) { return n ? fz_u16(r) % n : 0; }

/* an index usually valid, sometimes one or two past the end */
static uint32_t ref(fz_reader *r, uint32_t n) { return fz_u16(r) % (n + 2u); }

static void mutate(fz_reader *r, rths_fe_desc *d) {
  const uint32_t nn = d->n_nodes, ne = d->n_elems;
  switch (fz_u8(r) % 21u) {
    case 0: d->xy[2 * pick(r, nn) + (fz_u8(r) & 1u)] = fz_f64_any(r, 0.0, 50.0); break;
    case 1: d->fix[pick(r, nn)] = fz_u8(r); break;
    case 2: d->mass[3 * pick(r, nn) + fz_u8(r) % 3u] = fz_f64_any(r, 0.0, 1e5); break;
    case 3:
      if (d->n_mpc < RTHS_FE_MAX_MPC) {
        rths_fe_mpc *c = &d->mpc[d->n_mpc++];
        c->kind = fz_u8(r) % 4u;
        c->retained = ref(r, nn);
        c->constrained = ref(r, nn);
        c->dofs = fz_u8(r) % 9u;
      }
      break;
    case 4: {
      rths_fe_elem_rec *e = &d->elems[pick(r, ne)];
      if (fz_u8(r) & 1u) e->node_i = ref(r, nn); else e->node_j = ref(r, nn);
    } break;
    case 5: d->elems[pick(r, ne)].d.type = fz_u8(r) % 8u; break;
    case 6: {
      rths_fe_elem_desc *e = &d->elems[pick(r, ne)].d;
      switch (fz_u8(r) % 4u) {
        case 0: e->A = fz_f64_any(r, 0.0, 1.0); break;
        case 1: e->E = fz_f64_any(r, 0.0, 1e12); break;
        case 2: e->I = fz_f64_any(r, 0.0, 1e-2); break;
        default: e->shear_dist = fz_f64_any(r, 0.0, 1.0); break;
      }
    } break;
    case 7: {
      rths_mat_desc *m = &d->mats[pick(r, d->n_mats)];
      m->p[fz_u8(r) % RTHS_MAT_MAX_PARAMS] = fz_f64_any(r, 0.0, 1e9);
    } break;
    case 8: d->mats[pick(r, d->n_mats)].type = fz_u8(r) % 13u; break;
    case 9: {
      rths_fe_series *s = &d->series[pick(r, d->n_series)];
      switch (fz_u8(r) % 6u) {
        case 0: s->dt = fz_f64_any(r, 0.0, 0.1); break;
        case 1: s->factor = fz_f64_any(r, 0.0, 10.0); break;
        case 2: s->count = fz_u32(r) % (d->n_samples + 3u); break;
        case 3: s->offset = fz_u32(r) % (d->n_samples + 3u); g_canon = 0; break;
        case 4: s->kind = fz_u8(r) % 6u; s->period = fz_f64_any(r, 0.0, 2.0); s->t_end = fz_f64_any(r, 0.0, 30.0); break;
        default: s->t_start = fz_f64_any(r, 0.0, 5.0); break;
      }
    } break;
    case 10:
      if (d->n_excite < RTHS_FE_MAX_EXCITE && (fz_u8(r) & 1u)) ++d->n_excite;
      d->excite[pick(r, d->n_excite)] = (rths_fe_excite){fz_u8(r) % 5u, ref(r, d->n_series),
                                                          fz_f64_any(r, 0.0, 5.0)};
      break;
    case 11:
      if (d->n_rec < RTHS_FE_MAX_RECORDERS) {
        rths_fe_recorder *q = &d->rec[d->n_rec++];
        q->kind = fz_u8(r) % 11u;
        q->index = (q->kind >= 4u && q->kind <= 8u) ? ref(r, ne) : ref(r, nn);
        q->comp = fz_u8(r) % 8u;
        q->ip = fz_u8(r) % 12u;
      }
      break;
    case 12:
      if (d->n_act < RTHS_MAX_ACT) {
        rths_fe_act *a = &d->act[d->n_act++];
        a->n_terms = fz_u8(r) % (RTHS_FE_MAX_ACT_TERMS + 2u);
        for (uint32_t t = 0; t < RTHS_FE_MAX_ACT_TERMS; ++t) {
          a->node[t] = ref(r, nn);
          a->comp[t] = fz_u8(r) % 4u;
          a->w[t] = fz_f64_any(r, -2.0, 2.0);
          if (t + 1 >= a->n_terms) break;
        }
        a->k_est = fz_f64_any(r, 0.0, 1e7);
        a->c_est = fz_f64_any(r, 0.0, 1e6);
        a->force_scale = (fz_u8(r) & 3u) ? 1.0 : fz_f64_any(r, -2.0, 2.0);
      }
      break;
    case 13:
      if (fz_u8(r) & 1u) d->alpha_m = fz_f64_any(r, 0.0, 2.0); else d->beta_k_init = fz_f64_any(r, 0.0, 0.01);
      break;
    case 14: /* a count one past its capacity (the arrays are never read past it) */
      switch (fz_u8(r) % 13u) {
        case 0: d->n_nodes = RTHS_FE_MAX_NODES + 1u; break;
        case 1: d->n_elems = RTHS_FE_MAX_ELEMS + 1u; break;
        case 2: d->n_mats = RTHS_FE_MAX_MATS + 1u; break;
        case 3: d->n_rec = RTHS_FE_MAX_RECORDERS + 1u; break;
        case 4: d->n_series = RTHS_FE_MAX_SERIES + 1u; break;
        case 5: d->n_act = RTHS_MAX_ACT + 1u; break;
        case 6: d->n_samples = RTHS_FE_MAX_SAMPLES + 1u; g_canon = 0; break;
        case 7: d->n_mpc = RTHS_FE_MAX_MPC + 1u; break;
        case 8: d->n_loads = RTHS_FE_MAX_NODAL_LOADS + 1u; break;
        case 9: d->n_patterns = RTHS_FE_MAX_PATTERNS + 1u; break;
        case 10: d->n_excite = RTHS_FE_MAX_EXCITE + 1u; break;
        case 11: d->n_secs = RTHS_FE_MAX_SECS + 1u; break;
        default: d->n_parts = RTHS_FE_MAX_SEC_PARTS + 1u; break;
      }
      break;
    case 15: /* a fiber section (0 to 3 parts, sane or not) and a beam on it */
      if (d->n_secs < RTHS_FE_MAX_SECS && d->n_parts + 3u <= RTHS_FE_MAX_SEC_PARTS) {
        rths_fe_sec_desc *s = &d->secs[d->n_secs++];
        s->first_part = d->n_parts;
        s->n_parts = fz_u8(r) % 4u;
        s->flags = 0;
        for (uint32_t p = 0; p < s->n_parts; ++p) {
          rths_fe_sec_part *pt = &d->parts[d->n_parts++];
          memset(pt, 0, sizeof *pt);
          pt->kind = fz_u8(r) % 6u;
          pt->mat = ref(r, d->n_mats);
          pt->n1 = fz_u8(r) % 12u;
          pt->n2 = fz_u8(r) % 4u;
          pt->area = fz_f64_any(r, 1e-4, 1e-2);
          const int sane = (fz_u8(r) & 3u) != 0;
          for (int k = 0; k < 8; ++k)
            pt->v[k] = sane ? (k & 1 ? 0.15 : 0.2) * ((k / 2) % 3 == 0 ? -1.0 : 1.0)
                            : fz_f64_any(r, -0.5, 0.5);
        }
        rths_fe_elem_desc *e = &d->elems[pick(r, ne)].d;
        e->type = (fz_u8(r) & 1u) ? RTHS_FE_DISP_BEAM : RTHS_FE_FORCE_BEAM;
        e->sec = ref(r, d->n_secs);
        e->n_ip = fz_u8(r) % 12u;
        e->integ = fz_u8(r) % 4u;
        e->max_iter = fz_u8(r) % 60u;
        e->transf = 1u + fz_u8(r) % 3u;
      }
      break;
    case 16:
      if (d->n_patterns < RTHS_FE_MAX_PATTERNS && d->n_loads + 4u <= RTHS_FE_MAX_NODAL_LOADS) {
        rths_fe_pattern *p = &d->patterns[d->n_patterns++];
        p->series = ref(r, d->n_series);
        p->first_load = d->n_loads;
        p->n_loads = fz_u8(r) % 4u;
        for (uint32_t k = 0; k < p->n_loads; ++k) {
          rths_fe_nodal_load *l = &d->loads[d->n_loads++];
          l->node = ref(r, nn);
          for (int c = 0; c < 3; ++c) l->f[c] = fz_f64_any(r, -1e5, 1e5);
        }
        if (fz_u8(r) & 1u) {
          p->first_load = fz_u32(r);
          g_canon = 0;
        }
      }
      break;
    case 17: {
      rths_fe_elem_desc *e = &d->elems[pick(r, ne)].d;
      e->flags = fz_u8(r);
      e->transf = fz_u8(r) % 5u;
      for (int k = 0; k < 4; ++k) e->orient[k] = fz_f64_any(r, -1.0, 1.0);
      e->n_dir = fz_u8(r) % 5u;
      for (int k = 0; k < 3; ++k) {
        e->dir[k] = fz_u8(r) % 7u;
        e->mat[k] = ref(r, d->n_mats);
      }
    } break;
    case 18: { /* a node onto another: zero-length beams, coincident zeroLength ends */
      const uint32_t a = pick(r, nn), b = pick(r, nn);
      d->xy[2 * a] = d->xy[2 * b];
      d->xy[2 * a + 1] = d->xy[2 * b + 1];
    } break;
    case 19: d->order = fz_u8(r) % 6u; break;
    default: /* a sample of the record */
      if (d->n_samples) d->samples[pick(r, d->n_samples)] = fz_f64_any(r, -20.0, 20.0);
      break;
  }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  fz_reader r;
  fz_init(&r, data, size);
  const uint32_t stories = 1u + fz_u8(&r) % 3u, bays = 1u + fz_u8(&r) % 2u;
  const uint32_t hinge_floors = fz_u8(&r) % (stories + 1u);
  (void)fe_frame_build(&D, stories, bays, hinge_floors);
  D.n_samples = 400; /* 2 s of the record */
  D.series[0].count = D.n_samples;
  /* one actuator at floor 1 (ux of its first node): the run needs one */
  D.n_act = 1;
  D.act[0].n_terms = 1;
  D.act[0].node[0] = bays + 1u;
  D.act[0].comp[0] = RTHS_FE_UX;
  D.act[0].w[0] = 1.0;
  D.act[0].k_est = 1e6;
  D.act[0].force_scale = 1.0;
  g_canon = 1;
  const uint32_t n_mut = fz_u8(&r) % 9u;
  for (uint32_t k = 0; k < n_mut; ++k) mutate(&r, &D);

  /* integrator */
  const uint8_t kb = fz_u8(&r);
  rths_exec_fe_config cfg;
  memset(&cfg, 0, sizeof cfg);
  static const rths_int_kind kinds[6] = {RTHS_INT_CR, RTHS_INT_KR_ALPHA, RTHS_INT_MKR_ALPHA,
                                         RTHS_INT_NEWMARK_EXPLICIT, RTHS_INT_NEWMARK_MOD,
                                         (rths_int_kind)9};
  cfg.kind = kinds[kb % 6u];
  const double rate = 256.0 * (double)(1u + fz_u8(&r) % 16u);
  cfg.dt = 1.0 / rate;
  cfg.rho_inf = (kb & 0x40u) ? fz_f64_any(&r, 0.0, 1.0) : fz_f64_in(&r, 0.0, 1.0);
  cfg.gamma = 0.5;
  const int kr = cfg.kind == RTHS_INT_KR_ALPHA || cfg.kind == RTHS_INT_MKR_ALPHA;
  const uint8_t ob = fz_u8(&r);
  const uint32_t weighting = ob % 3u, commit = (ob / 3u) % 3u, solver = (ob / 9u) % 4u,
                 start = (ob / 36u) % 3u;
  cfg.weighting = kr ? weighting : RTHS_INT_SP_FORCE;
  cfg.commit = commit;
  cfg.solver = solver;
  cfg.start = start;

  /* direct */
  rths_fe_error err;
  memset(&err, 0, sizeof err);
  rths_status s = rths_fe_prepare(&M, &D, &err);
  FZ_CHECK(prep_code_ok(s), "rths_fe_prepare: undocumented code %d", (int)s);
  int direct_ok = 0;
  rths_status s_int = RTHS_E_NULL;
  uint32_t done = 0;
  if (s != RTHS_OK) {
    FZ_CHECK(err.field && strncmp(err.field, "fe", 2) == 0, "refusal %d without an fe* field",
             (int)s);
    FZ_CHECK(err.code == s, "refusal %d, err.code %d", (int)s, (int)err.code);
  } else {
    uint32_t bad = UINT32_MAX;
    s = s_int = rths_exec_fe_prepare(&X, &M, &SP, &DN, &cfg, &bad);
    FZ_CHECK(int_code_ok(s), "rths_exec_fe_prepare: undocumented code %d", (int)s);
    if (s == RTHS_OK) {
      direct_ok = 1;
      double f[RTHS_MAX_ACT] = {0};
      for (uint32_t k = 0; k < M.n_act; ++k) f[k] = fz_f64_in(&r, -1e4, 1e4);
      s = rths_exec_fe_start(&X, f);
      FZ_CHECK(step_code_ok(s), "start: undocumented code %d", (int)s);
      const uint32_t steps = s == RTHS_OK ? fz_u8(&r) % 49u : 0u;
      static double rec[RTHS_FE_MAX_RECORDERS];
      for (uint32_t i = 0; i < steps; ++i) {
        double dact[RTHS_MAX_ACT];
        s = rths_exec_fe_predict(&X, dact);
        FZ_CHECK(step_code_ok(s), "predict: undocumented code %d", (int)s);
        if (s != RTHS_OK) break;
        for (uint32_t k = 0; k < M.n_act; ++k) f[k] = fz_f64_in(&r, -1e5, 1e5);
        s = rths_exec_fe_correct(&X, f);
        FZ_CHECK(step_code_ok(s), "correct: undocumented code %d", (int)s);
        if (s != RTHS_OK) break;
        FZ_CHECK(fz_finite_all(rths_exec_fe_u(&X), X.n), "step %u: non-finite u accepted", i);
        rths_exec_fe_record(&X, rec);
        FZ_CHECK(fz_finite_all(rec, M.n_rec), "step %u: non-finite recorder", i);
        done = i + 1;
      }
    }
  }

  /* the same description as configuration records, staged by the exec */
  if (!ex_ready) {
    FZ_CHECK(rths_exec_init(&EX) == RTHS_OK, "rths_exec_init");
    ex_ready = 1;
  }
  fe_blob_opts o;
  fe_blob_opts_default(&o);
  o.rate_hz = rate;
  o.n_sub = 1;
  o.integrator = (uint32_t)cfg.kind;
  o.rho_inf = cfg.rho_inf;
  o.weighting = weighting;
  o.commit = commit;
  o.solver = solver;
  o.start = start;
  const uint32_t len = fe_blob_build(&D, &o, blob, sizeof blob);
  if (len == 0) return 0;
  s = rths_exec_stage_blob(&EX, blob, len);
#ifdef FE_TRACE /* a driver's summary line per input (not in the fuzz build) */
  fprintf(stderr, "prepare %s (%s) | integrator %s | %u steps | staged %s\n",
          rths_status_str(err.code ? err.code : RTHS_OK), err.field ? err.field : "-",
          rths_status_str(s_int), done, rths_status_str(s));
#else
  (void)done;
  (void)s_int;
#endif
  if (s != RTHS_OK) {
    int32_t idx = -1;
    FZ_CHECK(rths_exec_stage_key(&EX, &idx) != NULL, "staging refusal %d names no key", (int)s);
  } else {
    FZ_CHECK(direct_ok || !g_canon, "the staged blob was accepted, the direct description refused");
  }
  return 0;
}
