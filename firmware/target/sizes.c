/* sizes.c -- prints the compile-time capacities and the static size of the firmware
 * context by part (make sizes; make test prints it too): what a configuration slot holds
 * for the tick, the telemetry ring (by need: its capacity in samples per width), the
 * staging scratch, and -- outside the context, once per process -- the configuration-time
 * scratch of the integrator's preparation and the FE path's statics. */
#include <stddef.h>
#include <stdio.h>

#include "rths/exec.h"

#define MEMBER(T, f) sizeof(((T *)0)->f)

static void row(int indent, const char *what, size_t bytes) {
  printf("  %*s%-*s %12zu B %9.3f MiB\n", indent, "", 58 - indent, what, bytes,
         (double)bytes / (1024.0 * 1024.0));
}

int main(void) {
  printf("firmware limits: MAX_DOF=%d MAX_ACT=%d MAX_ELEM=%d MAX_LOAD_SAMPLES=%d "
         "MAX_ATS_WINDOW=%d TELEM_ARENA=%d B (table of %d channels) INT_POOL_MATS=%d "
         "INT_TANGENT_MAX_DOF=%d\n",
         RTHS_MAX_DOF, RTHS_MAX_ACT, RTHS_MAX_ELEM, RTHS_MAX_LOAD_SAMPLES, RTHS_MAX_ATS_WINDOW,
         RTHS_TELEM_ARENA, RTHS_TELEM_CHANNELS, RTHS_INT_POOL_MATS, RTHS_INT_TANGENT_MAX_DOF);
  printf("firmware context: sizeof(rths_exec) = %zu bytes (%.2f MiB), of which telemetry ring "
         "%zu bytes, one configuration slot %zu bytes\n",
         sizeof(rths_exec), (double)sizeof(rths_exec) / (1024.0 * 1024.0), sizeof(rths_telem_ring),
         sizeof(rths_exec_slot));
  const size_t slot = sizeof(rths_exec_slot), model = MEMBER(rths_exec_slot, model),
               integ = MEMBER(rths_exec_slot, integ), act = MEMBER(rths_exec_slot, act);
  const size_t m_klin = MEMBER(rths_model, K_lin), m_samp = MEMBER(rths_model, samples),
               m_elem = MEMBER(rths_model, elem) + MEMBER(rths_model, committed) +
                        MEMBER(rths_model, trial);
  const size_t pool = MEMBER(rths_integrator, pool);
  const size_t nn = sizeof(double) * RTHS_MAX_DOF * RTHS_MAX_DOF;
  printf("by part (the run state: what the tick reads; dense path):\n");
  row(0, "sizeof(rths_exec)", sizeof(rths_exec));
  row(2, "telemetry ring (RTHS_TELEM_ARENA, samples by need)", sizeof(rths_telem_ring));
  printf("      holds: the whole table %llu samples (%.2f s at 4096 Hz), 24 channels %llu (%.2f s), "
         "12 channels %llu (%.2f s)\n",
         (unsigned long long)rths_telem_capacity(RTHS_TELEM_CHANNELS),
         (double)rths_telem_capacity(RTHS_TELEM_CHANNELS) / 4096.0,
         (unsigned long long)rths_telem_capacity(24), (double)rths_telem_capacity(24) / 4096.0,
         (unsigned long long)rths_telem_capacity(12), (double)rths_telem_capacity(12) / 4096.0);
  row(2, "configuration slots (2, active + standby)", 2 * slot);
  row(4, "dense model run state (per slot)", model);
  row(6, "K_lin (n x n at RTHS_MAX_DOF; decoded here)", m_klin);
  row(6, "load samples (RTHS_MAX_LOAD_SAMPLES; decoded here)", m_samp);
  row(6, "elements, committed + trial states", m_elem);
  row(6, "C (n x n: the indicator's v^T C v; built here)", MEMBER(rths_model, C));
  row(6, "loads, omega, M iota, the rest",
      model - m_klin - m_samp - m_elem - MEMBER(rths_model, C));
  row(4, "dense integrator (per slot)", integ);
  row(6, "matrix pool (RTHS_INT_POOL_MATS padded matrices)", pool);
  printf("        while the slot is staged the pool first holds M, K_IP, C_IP (3 n x n; NEWMARK_MOD\n"
         "        also K_init: 4 n x n)\n");
  row(6, "state vectors, envelopes", integ - pool);
  row(4, "actuators (ATS windows, compensators, controllers)", act);
  row(4, "FE step (rths_exec_fe; see FE parts)", MEMBER(rths_exec_slot, fe_step));
  row(4, "the rest (K_T at RTHS_INT_TANGENT_MAX_DOF, step vectors)",
      slot - model - integ - act - MEMBER(rths_exec_slot, fe_step));
  row(2, "staging scratch (one, shared by both slots)", MEMBER(rths_exec, scratch));
  row(4, "model description (iota, loads, elements)", MEMBER(rths_exec_stage_scratch, desc));
  printf("      its M, K_lin, C, samples: bound to the standby slot (M: its pool)\n");
  row(4, "configuration-time matrices (views into the standby)", MEMBER(rths_exec_stage_scratch, mats));
  row(2, "decoded records (rths_cfg, views into the blob)", MEMBER(rths_exec, stage));
  row(2, "online stability indicator window", MEMBER(rths_exec, ind));
  row(2, "mailbox, status, safety state, LTI staging, the rest",
      sizeof(rths_exec) - sizeof(rths_telem_ring) - 2 * slot - MEMBER(rths_exec, stage) -
          MEMBER(rths_exec, scratch) - MEMBER(rths_exec, ind));
  printf("FE parts (the FE frame path, exec_fe_hook.c):\n");
  row(2, "in each slot: rths_exec_fe (step vectors at RTHS_SP_MAX_N)", MEMBER(rths_exec_slot, fe_step));
  row(2, "outside the context (file static in exec_fe_hook.c):", 2 * sizeof(rths_fe_model) +
                                                               2 * sizeof(rths_int_sp) + sizeof(rths_fe_desc));
  row(4, "FE models (2, one per slot)", 2 * sizeof(rths_fe_model));
  row(4, "sparse integrators (2, one per slot)", 2 * sizeof(rths_int_sp));
  row(4, "FE description (staging)", sizeof(rths_fe_desc));
  printf("outside the context (library configuration-time scratch, static, one per process):\n");
  row(2, "integrator preparation (work matrices + pool being built)", rths_int_scratch_bytes());
  printf("  nothing moved out of the context (issue 17 item 4): the staging scratch's M, K_lin,\n"
         "  C, samples and the configuration-time matrices C, K_init, K_IP, C_IP (%zu B at the\n"
         "  capacity) now live in the standby slot (K_lin, C, samples: its model's own arrays;\n"
         "  M, K_IP, C_IP, K_init: its integrator pool); the integrator's scratch shrank with\n"
         "  RTHS_INT_POOL_MATS (the pool it builds)\n",
         7 * nn + sizeof(double) * RTHS_MAX_LOAD_SAMPLES);
#if RTHS_MAX_DOF == 256 && RTHS_MAX_ACT == 8 && RTHS_TELEM_ARENA == 1048576 && \
    RTHS_MAX_LOAD_SAMPLES == 131072 && RTHS_MAX_ELEM == 512
  printf("before issue 17 item 4 (main 771738f): sizeof(rths_exec) = 28310144 bytes (27.00 "
         "MiB), 9484672 per slot; session 3 start (main 4a23b02): 24497344 bytes (23.36 MiB)\n");
  printf("now: %.1f %% of 771738f (goal <= 50 %%: 13.50 MiB)\n",
         100.0 * (double)sizeof(rths_exec) / 28310144.0);
#endif
  return 0;
}
