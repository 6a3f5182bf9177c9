/* fuzz_exec.c -- target 2: rths_exec_stage_blob on arbitrary bytes and on
 * structure-aware blobs (fuzz_blobgen.h), then the run-state machine on what was
 * accepted.
 *
 * Byte 0 chooses the mode: 0 = the rest verbatim, 1 = verbatim with length and CRC fixed
 * up, 2/3 = built by fzb_build from the rest.
 * Invariants:
 *   - a rejected blob changes nothing: status snapshot (state, config_id, last_error)
 *     identical, and LOAD then reports RTHS_E_EXEC_NO_CONFIG;
 *   - an accepted blob passed rths_blob_check; LOAD makes it active (config_id = its CRC);
 *   - ARM / hold ramps: every command finite, |delta cmd| <= max(arm_velocity, v_hold) /
 *     rate per tick (ARM ramp, safety-filter hold ramp);
 *   - the status codes returned are known (rths_status_str is not "unknown status"). */
#include "cfg_build.h"
#include "fuzz_blobgen.h"
#include "fuzz_util.h"
#include "rths/config_blob.h"
#include "rths/exec.h"

static rths_exec X;
static uint8_t gen[65536];

/* the baseline configuration, loaded before each input: cfg_build's default (3-DOF
 * chain, MKR-alpha, MFF, safety limits), as the exec tests use it */
static uint32_t baseline(uint8_t *buf, uint32_t cap) {
  cfg_spec c;
  cfg_default(&c);
  return cfg_build(&c, buf, cap);
}

static rths_hal_in in;
static rths_hal_out out;

static rths_status command(rths_cmd c) {
  const uint32_t seq = rths_exec_post(&X, c);
  FZ_CHECK(seq != 0, "mailbox busy");
  rths_exec_tick(&X, &in, &out);
  rths_status r = RTHS_E_NULL;
  FZ_CHECK(rths_exec_result(&X, seq, &r), "command %d not processed", (int)c);
  return r;
}

static rths_cfg C;

static void check_known(rths_status s) {
  FZ_CHECK(strcmp(rths_status_str(s), "unknown status") != 0, "unknown status %d", (int)s);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size < 1) return 0;
  const uint8_t mode = data[0] & 3u;
  uint8_t *blob;
  uint32_t len;
  if (mode >= 2) {
    fz_reader r;
    fz_init(&r, data + 1, size - 1);
    len = fzb_build(&r, gen, sizeof gen);
    if (len == 0) return 0;
    blob = malloc(len);
    memcpy(blob, gen, len);
  } else {
    if (size - 1 > RTHS_BLOB_MAX) return 0;
    len = (uint32_t)(size - 1);
    blob = malloc(len ? len : 1);
    memcpy(blob, data + 1, len);
    if (mode == 1 && len >= RTHS_BLOB_HEADER) {
      const uint32_t hdr[3] = {RTHS_BLOB_VERSION, len, rths_crc32(blob + 24, len - 24)};
      memcpy(blob, RTHS_BLOB_MAGIC, 8);
      memcpy(blob + 8, hdr, sizeof hdr);
    }
  }

  /* baseline: CONFIGURED with a known configuration */
  static uint8_t base[16384];
  const uint32_t blen = baseline(base, sizeof base);
  /* the 24 MB context is initialized once; every input starts from CONFIGURED with the
   * baseline loaded (ABORT / RESET bring it back from wherever the last input left it) */
  static int inited;
  if (!inited) {
    FZ_CHECK(rths_exec_init(&X) == RTHS_OK, "init");
    inited = 1;
  }
  memset(&in, 0, sizeof in);
  {
    rths_exec_status s0;
    rths_exec_get_status(&X, &s0);
    if (s0.state == RTHS_RUN_ARMED || s0.state == RTHS_RUN_RUNNING) (void)command(RTHS_CMD_ABORT);
    rths_exec_get_status(&X, &s0);
    if (s0.state == RTHS_RUN_DONE || s0.state == RTHS_RUN_HOLD || s0.state == RTHS_RUN_ABORTED)
      (void)command(RTHS_CMD_RESET);
  }
  FZ_CHECK(rths_exec_stage_blob(&X, base, blen) == RTHS_OK, "baseline rejected");
  FZ_CHECK(command(RTHS_CMD_LOAD) == RTHS_OK, "baseline LOAD");
  rths_exec_status st0, st1;
  rths_exec_get_status(&X, &st0);

  const rths_status s = rths_exec_stage_blob(&X, blob, len);
  check_known(s);
  rths_exec_get_status(&X, &st1);
  FZ_CHECK(st1.state == st0.state && st1.config_id == st0.config_id &&
               st1.last_error == st0.last_error,
           "stage_blob changed the active status (code %d)", (int)s);
  if (s != RTHS_OK) {
    FZ_CHECK(command(RTHS_CMD_LOAD) == RTHS_E_EXEC_NO_CONFIG, "rejected blob could be loaded");
    rths_exec_get_status(&X, &st1);
    FZ_CHECK(st1.config_id == st0.config_id, "config id changed by a rejected blob");
    free(blob);
    return 0;
  }
  FZ_CHECK(rths_blob_check(blob, len) == RTHS_OK, "accepted a blob that fails blob_check");
  FZ_CHECK(command(RTHS_CMD_LOAD) == RTHS_OK, "LOAD of an accepted blob");
  rths_exec_get_status(&X, &st1);
  FZ_CHECK(st1.config_id == rths_crc32(blob + 24, len - 24), "config id != CRC");
  FZ_CHECK(st1.state == RTHS_RUN_CONFIGURED, "state %u after LOAD", st1.state);

  /* the RUN record (the decoder accepted it: there is one) */
  FZ_CHECK(rths_cfg_decode(&C, blob, len, RTHS_CFG_FIRMWARE) == RTHS_OK, "staged blob does not decode");
  const double rate = C.run.rate_hz, varm = C.run.arm_velocity, nact = C.run.n_act;
  double vhold = C.have_safety_global ? C.safety_global.v_hold : -1.0;
  FZ_CHECK(rate > 0 && varm > 0 && nact >= 1 && nact <= RTHS_MAX_ACT, "RUN fields");
  if (!(vhold > 0)) vhold = varm; /* the safety filter's hold velocity (exec.c) */
  /* ARM ramps at arm_velocity; a safety trip ramps at v_hold: the larger bounds a step */
  const double step = fmax(varm, vhold) / rate * (1.0 + 1e-9) + 1e-300;
  const uint32_t na = (uint32_t)nact;

  /* ARM from a measured position, ramp, START if the ramp is done, ABORT, ramp to hold */
  for (uint32_t k = 0; k < RTHS_MAX_ACT; ++k) in.disp[k] = 0.001 * (double)k - 0.002;
  double prev[RTHS_MAX_ACT];
  for (uint32_t k = 0; k < na; ++k) prev[k] = in.disp[k];
  FZ_CHECK(command(RTHS_CMD_ARM) == RTHS_OK, "ARM");
  for (int t = 0; t < 40; ++t) {
    for (uint32_t k = 0; k < na; ++k) {
      FZ_CHECK(isfinite(out.cmd_disp[k]), "command not finite");
      FZ_CHECK(fabs(out.cmd_disp[k] - prev[k]) <= step, "ARM ramp step %g > %g",
               fabs(out.cmd_disp[k] - prev[k]), step);
      prev[k] = out.cmd_disp[k];
    }
    rths_exec_tick(&X, &in, &out);
  }
  const rths_status rs = command(RTHS_CMD_START);
  check_known(rs);
  if (rs == RTHS_OK) {
    for (int t = 0; t < 20; ++t) {
      rths_exec_tick(&X, &in, &out);
      for (uint32_t k = 0; k < na; ++k) FZ_CHECK(isfinite(out.cmd_disp[k]), "RUNNING command");
    }
    for (uint32_t k = 0; k < na; ++k) prev[k] = out.cmd_disp[k];
    rths_exec_get_status(&X, &st1);
    if (st1.state == RTHS_RUN_RUNNING) {
      FZ_CHECK(command(RTHS_CMD_ABORT) == RTHS_OK, "ABORT while running");
      for (int t = 0; t < 20; ++t) {
        for (uint32_t k = 0; k < na; ++k) {
          FZ_CHECK(isfinite(out.cmd_disp[k]), "hold command not finite");
          FZ_CHECK(fabs(out.cmd_disp[k] - prev[k]) <= step, "hold ramp step");
          prev[k] = out.cmd_disp[k];
        }
        rths_exec_tick(&X, &in, &out);
      }
    }
  }
  free(blob);
  return 0;
}
