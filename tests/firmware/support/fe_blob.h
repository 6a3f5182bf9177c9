/* fe_blob.h -- a configuration blob (run, integrator, safety, fe_* records) from an
 * rths_fe_desc, through the generated record encoders (cfg_enc_gen.h): the firmware-side
 * twin of host/rths/fe_desc.py, for tests, benchmarks and the FE fuzz target. */
#ifndef FE_BLOB_H
#define FE_BLOB_H
#include <stdint.h>
#include "rths/fe_model.h"

typedef struct {
  double rate_hz, duration_s;
  uint32_t n_sub;
  uint32_t integrator; /* rths_cfg_enum_integrator */
  double rho_inf;
  uint32_t weighting, commit, solver, start; /* fe_model enums */
  double stroke, v_max;
} fe_blob_opts;

void fe_blob_opts_default(fe_blob_opts *o);
/* returns the blob length (0: does not fit in cap) */
uint32_t fe_blob_build(const rths_fe_desc *d, const fe_blob_opts *o, uint8_t *buf, uint32_t cap);
#endif
