/* telem_select.c -- the telemetry channels a configuration uses (rths/telem_select.h):
 * the rule, applied at staging (the slot keeps the list; the ring stores just these). */
#include "rths/telem_select.h"

#include "rths/config_blob.h"
#include "exec_internal.h"

static uint32_t put(uint16_t *idx, uint32_t cap, uint32_t n, uint32_t ch) {
  if (n < cap) idx[n] = (uint16_t)ch;
  return n + 1u;
}

uint32_t rths_exec_telem_select(const rths_exec *x, uint16_t *idx, uint32_t cap) {
  const uint32_t a = atomic_load_explicit(&((rths_exec *)x)->active, memory_order_acquire);
  const rths_exec_slot *s = &x->slot[a & 1u];
  uint32_t n = 0;
  if (!s->valid) {
    for (uint32_t k = 0; k < RTHS_TELEM_CHANNELS; ++k) n = put(idx, cap, n, k);
    return n;
  }
  /* the list staging computed with the same rule (rths_exec_telem_rule): what the ring
   * stores for this configuration */
  for (uint32_t k = 0; k < s->telem_n; ++k) n = put(idx, cap, n, s->telem_idx[k]);
  return n;
}

uint32_t rths_exec_telem_rule(const rths_exec_slot *s, uint16_t *idx, uint32_t cap) {
  uint32_t n = 0;
  n = put(idx, cap, n, RTHS_TC_T);
  n = put(idx, cap, n, RTHS_TC_TICK);
  n = put(idx, cap, n, RTHS_TC_STATE);
  n = put(idx, cap, n, RTHS_TC_FAULT);
  for (uint32_t k = 0; k < s->n_act && k < RTHS_MAX_ACT; ++k) {
    const uint32_t b = RTHS_TC_ACT0_TARGET + k * RTHS_TC_ACT_STRIDE; /* act{k}.target */
    n = put(idx, cap, n, b);
    n = put(idx, cap, n, b + (RTHS_TC_ACT0_CMD - RTHS_TC_ACT0_TARGET));
    n = put(idx, cap, n, b + (RTHS_TC_ACT0_DISP - RTHS_TC_ACT0_TARGET));
    n = put(idx, cap, n, b + (RTHS_TC_ACT0_FORCE - RTHS_TC_ACT0_TARGET));
    if (s->act[k].has_mr) {
      n = put(idx, cap, n, b + (RTHS_TC_ACT0_I_CMD - RTHS_TC_ACT0_TARGET));
      n = put(idx, cap, n, b + (RTHS_TC_ACT0_I_MEAS - RTHS_TC_ACT0_TARGET));
    }
    if (s->has_cal || s->zero_ticks > 0) /* act{k}.force_zero: the zeroing step's offset */
      n = put(idx, cap, n, b + (RTHS_TC_ACT0_FORCE_ZERO - RTHS_TC_ACT0_TARGET));
  }
  if (s->n_act > 0 && s->act[0].comp_kind == RTHS_CFG_COMPENSATOR_ATS) {
    for (uint32_t k = RTHS_TC_ATS_A0; k <= RTHS_TC_ATS_DELAY; ++k) n = put(idx, cap, n, k);
  }
  /* monitored DOFs; an FE frame's recorders take the same channels (exec_fe_hook.c) */
  uint32_t n_mon = s->n_monitor;
  if (s->has_fe && s->fe_step.fe) n_mon = s->fe_step.fe->n_rec;
  for (uint32_t i = 0; i < n_mon && i < RTHS_MAX_MONITOR; ++i) n = put(idx, cap, n, RTHS_TC_MON0 + i);
  if (s->n_act > 0 && s->act[0].has_iff) n = put(idx, cap, n, RTHS_TC_IFF_QD);
  if (s->n_act > 0 && s->act[0].has_mr) n = put(idx, cap, n, RTHS_TC_MR_F_DESIRED);
  if (s->has_model || (s->has_fe && s->fe_step.fe && s->fe_step.fe->n_excite > 0)) n = put(idx, cap, n, RTHS_TC_AG);
  n = put(idx, cap, n, RTHS_TC_TICK_NS);
  if (s->has_ind) {
    n = put(idx, cap, n, RTHS_TC_IND_RATIO);
    n = put(idx, cap, n, RTHS_TC_IND_E_INJ);
    n = put(idx, cap, n, RTHS_TC_IND_E_DISS);
  }
  if (s->has_setup) /* the pose coordinates the setup drives (UX, UY, RZ consecutive) */
    for (uint32_t j = 0; j < s->n_setup && j < RTHS_SETUP_MAX_DOF; ++j)
      n = put(idx, cap, n, RTHS_TC_SETUP_UX + (uint32_t)s->setup.cfg.dof[j]);
  if (s->n_act > 0 && s->act[0].comp_kind == RTHS_CFG_COMPENSATOR_LTI) n = put(idx, cap, n, RTHS_TC_LTI_SAT);
  return n;
}

uint32_t rths_exec_telem_table_id(const uint16_t *idx, uint32_t n) {
  uint8_t b[2u * RTHS_TELEM_CHANNELS];
  uint32_t m = 0;
  for (uint32_t k = 0; k < n && k < RTHS_TELEM_CHANNELS; ++k) {
    b[m++] = (uint8_t)(idx[k] & 0xFFu);
    b[m++] = (uint8_t)(idx[k] >> 8);
  }
  return rths_crc32(b, m);
}
