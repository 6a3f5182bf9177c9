/* fuzz_model.c -- target 3: the generated decoder (rths_cfg_decode) + the model
 * description (rths_exec_model_desc) + rths_model_prepare.
 *
 * Byte 0: even = a blob built by fzb_build (valid-ish model, see fuzz_blobgen.h);
 * odd = a raw record sequence: (tag selector u8, payload length u16, payload bytes)*,
 * framed into a blob.  Decoded records build one description, which is prepared.
 * Invariants:
 *   - decode returns one of its documented codes and names a field when it fails;
 *     prepare one of its documented codes;
 *   - a rejected prepare leaves the model byte for byte unchanged;
 *   - an accepted model is consistent: prepared = 1, n as decoded, omega finite, >= 0
 *     and ascending, K_IP / C_IP finite and symmetric-sized, a0/a1 finite;
 *   - the restoring force at a small finite (u, v) is finite (or a documented element
 *     code), and the load vector is finite when every input magnitude is moderate. */
#include "fuzz_blobgen.h"
#include "fuzz_util.h"
#include "rths/config_blob.h"
#include "blob_build.h"
#include "rths/exec.h"
#include "rths/model.h"

static rths_model_desc D;
static rths_model_desc_store DS; /* its K_lin, C, samples (rths_model_desc_bind) */
static rths_model M, SNAP; /* SNAP == M between inputs */
static rths_model_mats_store MXS;
static rths_model_mats MX; /* configuration-time matrices (scratch) */
static uint8_t gen[65536];

static int decode_code_ok(rths_status s) {
  switch (s) {
    case RTHS_OK: case RTHS_E_LINK_DECODE: case RTHS_E_LINK_CHECKSUM: case RTHS_E_CAPACITY:
    case RTHS_E_SIZE: case RTHS_E_RANGE: case RTHS_E_NONFINITE: case RTHS_E_EXEC_CONFIG:
    case RTHS_E_MODEL_DAMPING: case RTHS_E_MODEL_LOAD: case RTHS_E_MODEL_ELEM_TYPE:
    case RTHS_E_MODEL_ELEM_DOF: case RTHS_E_MODEL_ELEM_PARAM: case RTHS_E_MODEL_EXP_DOF:
    case RTHS_E_INT_KIND: case RTHS_E_INT_RHO: case RTHS_E_INT_PARAM: case RTHS_E_CTL_PARAM:
    case RTHS_E_CTL_KIND: case RTHS_E_SAFE_PARAM:
      return 1;
    default:
      return 0;
  }
}

static int prepare_code_ok(rths_status s) {
  switch (s) {
    case RTHS_OK: case RTHS_E_SIZE: case RTHS_E_CAPACITY: case RTHS_E_NONFINITE:
    case RTHS_E_MODEL_MASS: case RTHS_E_MODEL_STIFFNESS: case RTHS_E_MODEL_DAMPING:
    case RTHS_E_MODEL_ELEM_TYPE: case RTHS_E_MODEL_ELEM_DOF: case RTHS_E_MODEL_ELEM_PARAM:
    case RTHS_E_MODEL_CUREE_PARAM: case RTHS_E_MODEL_EXP_DOF: case RTHS_E_RANGE:
    case RTHS_E_MODEL_LOAD: case RTHS_E_LA_NO_CONVERGENCE:
      return 1;
    default:
      return 0;
  }
}

static double max_abs(const double *x, size_t n) {
  double m = 0;
  for (size_t i = 0; i < n; ++i) m = fabs(x[i]) > m ? fabs(x[i]) : m;
  return m;
}

static rths_cfg C;

/* the blob in an exact-size block (ASan sees any read past it), decoded */
static rths_status decode(const uint8_t *blob, uint32_t len) {
  uint8_t *q = malloc(len ? len : 1);
  memcpy(q, blob, len);
  const rths_status s = rths_cfg_decode(&C, q, len, RTHS_CFG_FIRMWARE);
  FZ_CHECK(decode_code_ok(s), "decode: code %d", (int)s);
  FZ_CHECK(s == RTHS_OK || (C.err.def && C.err.def->key && C.err.def->msg), "rejected without a field");
  if (s != RTHS_OK) {
    free(q);
    return s;
  }
  const char *why = NULL;
  const rths_status m = C.have_model ? rths_exec_model_desc(&C, &D, &why) : RTHS_E_EXEC_CONFIG;
  free(q); /* the description holds copies, not views */
  FZ_CHECK(m == RTHS_OK || m == RTHS_E_CAPACITY || m == RTHS_E_EXEC_CONFIG, "model desc code %d", (int)m);
  FZ_CHECK(D.n <= RTHS_MAX_DOF && D.n_elem <= RTHS_MAX_ELEM && D.n_loads <= RTHS_MAX_LOADS &&
               D.n_act <= RTHS_MAX_ACT && D.n_samples <= RTHS_MAX_LOAD_SAMPLES,
           "description over capacity");
  return m;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size < 1) return 0;
  rths_model_desc_bind_store(&D, &DS);
  MX = rths_model_mats_of(&MXS);
  rths_model_desc_init(&D);
  fz_reader r;
  fz_init(&r, data + 1, size - 1);
  uint32_t len = 0;
  if (!(data[0] & 1u)) {
    len = fzb_build(&r, gen, sizeof gen);
    if (len == 0 || rths_blob_check(gen, len) != RTHS_OK) return 0;
  } else {
    static const uint16_t tags[] = {RTHS_TAG_RUN, RTHS_TAG_MODEL, RTHS_TAG_MASS, RTHS_TAG_K_LIN,
                                    RTHS_TAG_C_GIVEN, RTHS_TAG_IOTA, RTHS_TAG_GROUND,
                                    RTHS_TAG_LOAD, RTHS_TAG_ELEMENT, RTHS_TAG_EXP_ACT};
    blob_builder bb;
    bb_init(&bb, gen, sizeof gen);
    static double vals[4096];
    while (fz_left(&r) >= 3) {
      const uint16_t tag = tags[fz_u8(&r) % 10u];
      uint32_t plen = fz_u16(&r);
      if (plen > fz_left(&r)) plen = (uint32_t)fz_left(&r);
      plen &= ~7u;
      if (plen / 8u > 4096u) plen = 4096u * 8u;
      memcpy(vals, r.p + r.off, plen);
      bb_add_f64(&bb, tag, vals, plen / 8u);
      r.off += plen;
    }
    len = bb_finish(&bb);
    if (len == 0) return 0;
  }
  if (decode(gen, len) != RTHS_OK) return 0;

  const rths_status s = rths_model_prepare(&M, &D, &MX);
  FZ_CHECK(prepare_code_ok(s), "prepare code %d", (int)s);
  if (s != RTHS_OK) {
    FZ_CHECK(memcmp(&M, &SNAP, sizeof M) == 0, "rejected prepare (code %d) changed the model",
             (int)s);
    return 0;
  }
  const uint32_t n = D.n;
  FZ_CHECK(M.prepared == 1 && M.n == n, "prepared %d n %u", M.prepared, M.n);
  /* K1: a subnormal mass passes the SPD check and gives omega = Inf; huge finite
   * entries can overflow K_IP / C_IP.  prepare should reject both. */
  const int fin = fz_finite_all(M.omega, n) && fz_finite_all(MX.K_IP, (size_t)n * n) &&
                  fz_finite_all(MX.C_IP, (size_t)n * n) && isfinite(M.a0) && isfinite(M.a1);
  FZ_KNOWN("K1", fin, "accepted model with non-finite omega/K_IP/C_IP (n %u, M00 %g)", n, D.M[0]);
  if (!fin) {
    rths_model_reset(&M);
    memcpy(&SNAP, &M, sizeof M);
    return 0;
  }
  for (uint32_t i = 0; i < n; ++i) FZ_CHECK(M.omega[i] >= 0.0, "omega < 0");
  for (uint32_t i = 1; i < n; ++i) FZ_CHECK(M.omega[i] >= M.omega[i - 1], "omega not ascending");

  /* a few restoring-force evaluations at small, finite states */
  double u[RTHS_MAX_DOF], v[RTHS_MAX_DOF], R[RTHS_MAX_DOF], F[RTHS_MAX_DOF];
  for (int step = 0; step < 4; ++step) {
    for (uint32_t i = 0; i < n; ++i) {
      u[i] = fz_f64_in(&r, -0.05, 0.05);
      v[i] = fz_f64_in(&r, -0.5, 0.5);
    }
    const rths_status rs = rths_model_restoring(&M, u, v, 1e-3, R);
    FZ_CHECK(rs == RTHS_OK || rs == RTHS_E_MODEL_ELEM_SOLVE || rs == RTHS_E_NONFINITE,
             "restoring code %d", (int)rs);
    if (rs == RTHS_OK) {
      FZ_CHECK(fz_finite_all(R, n), "restoring force not finite");
      rths_model_commit(&M);
    }
  }
  /* loads: finite when nothing is huge (a product of two 1e200 inputs may overflow) */
  double big = max_abs(D.M, (size_t)n * n);
  const double bi = max_abs(D.iota, n), bs = max_abs(D.samples, D.n_samples) * fabs(D.ag_scale);
  big = big > bi ? big : bi;
  double bl = 0;
  for (uint32_t l = 0; l < D.n_loads; ++l) bl = fabs(D.loads[l].amplitude) > bl ? fabs(D.loads[l].amplitude) : bl;
  if (big < 1e100 && bs < 1e100 && bl < 1e100 && max_abs(D.samples, D.n_samples) < 1e100) {
    for (int k = 0; k < 4; ++k) {
      rths_model_load(&M, 0.01 * k, F);
      FZ_CHECK(fz_finite_all(F, n), "load vector not finite at t = %g", 0.01 * k);
    }
  }
  rths_model_reset(&M);
  memcpy(&SNAP, &M, sizeof M);
  return 0;
}
