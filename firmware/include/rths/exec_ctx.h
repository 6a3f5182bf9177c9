/*
 * rths/exec_ctx.h -- the firmware context (included by exec.h; do not include alone).
 * Everything the tick touches lives here, sized at compile time (limits.h).  Fields
 * are grouped by writer: configuration slots (the comm thread writes the standby slot
 * only), the mailbox (atomics), the RT state (tick only).
 */
#ifndef RTHS_EXEC_CTX_H
#define RTHS_EXEC_CTX_H

#include <stdatomic.h>

#include "rths/ats.h"
#include "rths/cfg_gen.h"
#include "rths/compensator.h"
#include "rths/exec_fe.h"
#include "rths/iff.h"
#include "rths/integrator.h"
#include "rths/limits.h"
#include "rths/lti.h"
#include "rths/model.h"
#include "rths/mr.h"
#include "rths/safe_ind.h"
#include "rths/safety.h"
#include "rths/setup.h"
#include "rths/shaping.h"
#include "rths/telemetry.h"

/* consecutive stale periods (no new sample from the backend) bridged before the safety
 * trips with SENSOR_LOST; configurable per test (SAFETY_GLOBAL), 1..1e6 */
#define RTHS_EXEC_STALE_TICKS_DEFAULT 64

/* Where a delay compensator takes its samples (docs/control.md). */
typedef enum {
  RTHS_EXEC_COMP_AT_STEP = 0, /* on the integration-step targets (dt_s = n_sub dt), or the
                                 integrator's states (STATE), before shaping */
  RTHS_EXEC_COMP_AT_TICK = 1  /* on the shaped tick-rate command (dt_s = dt) */
} rths_exec_comp_site;

/* Per-actuator composition. */
typedef struct {
  /* delay compensation: fixed (comp), adaptive (ats) or an LTI controller cascade (lti) */
  uint32_t comp_kind;            /* 0 none, 1 FF, 2 MFF, 3 states, 4 inverse, 5 ATS, 6 LTI */
  rths_exec_comp_site comp_site;
  rths_ctl_comp comp;
  rths_ctl_ats ats;
  rths_ctl_lti_casc lti;         /* comp_kind 6: bus [shaped target, measured] -> command, m */
  uint32_t lti_sat;              /* stages at a saturation limit this tick (telemetry) */
  int32_t setup_j;               /* coordinate of the experimental setup it drives, -1 none */
  rths_ctl_shape shape;
  rths_ctl_shape shape_raw;      /* shapes the uncompensated targets when a step-rate
                                    compensator feeds `shape` (telemetry: the desired) */
  uint32_t raw_shaping;          /* 1 when shape_raw is in use */
  /* MR damper (semi-active): bang-bang / clipped-optimal current */
  uint32_t has_mr;
  rths_ctl_mr mr;
  /* hybrid viscous damper: IFF actuator stroke q_d; numerical part c_n (eqs. 21-24) */
  uint32_t has_iff;
  rths_ctl_iff iff;
  uint32_t iff_numerical;        /* 1: the law is driven by the numerical force (gamma = 0) */
  double c_e, c_n;               /* N s/m: experimental / numerical viscous parameters */
  /* specimen <-> model scaling (seed 003 3.2): x_specimen = disp_scale * x_model;
   * the model force is force_scale * f_measured (model.act[].force_scale) */
  double disp_scale;
  uint32_t use_force;            /* 0: the measured force does not enter R */
  /* tick-rate signals */
  double target;                 /* shaped target of this tick, model units, m */
  double desired;                /* the same without compensation (telemetry), m */
  double target_v;               /* its velocity, m/s */
  double target_a;               /* its acceleration, m/s^2 (ATS a2 term) */
  double last_push;              /* last step target pushed (for n_sub == 1 velocities) */
  double qd, qd_dot;             /* IFF stroke, m, and velocity, m/s */
  double f_desired;              /* MR desired force, model units, N */
  double f_num;                  /* numerical hybrid-damper force at the last step, N */
  double tau_target;             /* compensator delay the tick slews towards (live gains), s */
} rths_exec_act;

/* I/O calibration of one actuator (record act_cal; exec_io.c): readings SI = gain x lab +
 * offset, commands lab = gain x SI + offset; channels disp, force, current / cmd, i_cmd. */
typedef struct {
  double in_gain[3], in_offset[3];   /* disp m, force N, current A per lab unit; SI offsets */
  double out_gain[2], out_offset[2]; /* lab units per m / per A; lab offsets */
  uint32_t zero_force;               /* measure the force offset at ARM (tare) */
} rths_exec_cal;

/* Staging scratch (comm thread only): what a configuration is built from and never read
 * by the tick.  One per context, shared by both slots (only the standby is staged).
 * Only what preparing needs and no slot keeps: the mass, iota, loads, elements.  The
 * description's K_lin, C and load samples are decoded straight into the standby slot's
 * model (rths_model_desc_bind), and the configuration-time matrices are views on the
 * standby slot's storage: C = its model's C, K_init / K_IP / C_IP (3 n^2) in its
 * integrator's pool, which rths_int_prepare reads before it lays out its own matrices
 * there (exec_stage.c). */
typedef struct {
  rths_model_desc desc; /* the numerical substructure from the decoded records */
  rths_model_mats mats; /* views: its configuration-time matrices (C_IP: + the hybrid-damper
                           parts; NEWMARK_MOD: K_IP becomes the experimental tangent K_e0) */
} rths_exec_stage_scratch;

/* One prepared configuration. */
typedef struct {
  uint32_t valid;
  uint32_t crc;                    /* CRC-32 of the blob it came from */
  double rate_hz;                  /* tick rate, Hz [256, 20000] */
  double dt;                       /* tick period, s */
  uint32_t n_sub;                  /* integrator runs every n_sub ticks [1, 64] */
  double dt_int;                   /* integration step n_sub dt, s */
  double duration_s;               /* RUNNING ends (DONE) after this time, s (> 0) */
  double arm_velocity;             /* ramp velocity for ARM and STOP, m/s (> 0) */
  uint32_t n_act;                  /* actuators [1, RTHS_MAX_ACT] */
  double init_cmd[RTHS_MAX_ACT];   /* command at start of run, m */
  uint32_t n_monitor;
  int32_t monitor[RTHS_MAX_MONITOR];
  uint32_t has_model;              /* 0: actuators only (no integrator; holds init_cmd) */
  uint32_t has_fe;                 /* the numerical substructure is an FE frame (exec_fe_hook.c;
                                      has_model is 1 too) */
  rths_exec_fe fe_step;            /* its integration step (model and sparse integrator: exec_fe_hook.c) */
  rths_model model;
  rths_int_config int_cfg;
  rths_integrator integ;
  uint32_t shape_order, shape_mode;
  rths_exec_act act[RTHS_MAX_ACT];
  rths_safe_config safe_cfg;
  uint32_t stale_max;              /* sensor timeout, ticks */
  /* experimental setup (rths/setup.h): coordinate j = model DOF of actuator setup_act[j] */
  uint32_t has_setup, n_setup;
  uint32_t setup_act[RTHS_SETUP_MAX_DOF];
  rths_ctl_setup setup;            /* its forward kinematics' warm start is RT state */
  double setup_q[RTHS_SETUP_MAX_DOF];   /* pose from the measured strokes this tick, m / rad */
  double setup_Q[RTHS_MAX_ACT];    /* J^T f: the force on actuator k's model DOF, N / N m */
  /* online energy stability indicator (rths/safe_ind.h; its state is x->ind) */
  uint32_t has_ind;
  rths_safe_ind_config ind_cfg;
  double p_diss;                   /* v^T C v of the last integration step, W */
  uint32_t has_cal;                /* 1: act_cal records: readings / commands are in lab units */
  rths_exec_cal cal[RTHS_MAX_ACT];
  uint32_t zero_ticks;             /* ticks the zeroing step averages (0: no zeroing) */
  /* the telemetry channels it publishes (rths/telem_select.h), computed at staging: the
   * ring stores only these per sample; telem_id names the list (unique per staging) */
  uint32_t telem_n, telem_id;
  uint16_t telem_idx[RTHS_TELEM_CHANNELS];
  /* scratch of the step (RT thread only); K_T: the NEWMARK_MOD tangent, refactored only
   * for n <= RTHS_INT_TANGENT_MAX_DOF (rths_int_set_tangent), so held at that size */
  double u1[RTHS_MAX_DOF], v1[RTHS_MAX_DOF], Rnum[RTHS_MAX_DOF], R[RTHS_MAX_DOF],
      Rexp[RTHS_MAX_DOF], F[RTHS_MAX_DOF], d_act[RTHS_MAX_ACT],
      K_T[RTHS_INT_TANGENT_MAX_DOF * RTHS_INT_TANGENT_MAX_DOF];
} rths_exec_slot;

typedef struct rths_exec {
  rths_exec_slot slot[2];
  _Atomic uint32_t active;         /* index of the active slot (tick writes) */
  _Atomic uint32_t standby_ready;  /* comm thread sets after staging, tick clears on swap */

  /* command mailbox: comm writes cmd then cmd_seq; tick answers done_code then done_seq */
  _Atomic uint32_t cmd;
  _Atomic uint32_t cmd_seq;
  _Atomic uint32_t done_seq;
  _Atomic uint32_t done_code;
  uint32_t post_seq;               /* comm thread only */

  /* live gains: comm writes the fields then gains_seq; the tick applies on a change */
  _Atomic uint32_t gains_seq;
  _Atomic uint32_t gains_done;
  uint32_t gains_kind, gains_act;
  double gains_value;

  /* configuration staging (comm thread only): its scratch lives here, so staging is
   * reentrant per context; the configuration-time matrices are not part of a slot */
  rths_cfg stage;                  /* the decoded records (views into the staged blob) */
  rths_exec_stage_scratch scratch; /* the model description and its configuration-time
                                     matrices: one, shared by both slots */
  rths_ctl_lti_casc_config lti_cfg;            /* an actuator's LTI cascade being staged */
  rths_ctl_lti lti_scratch[RTHS_LTI_MAX_STAGES]; /* its blocks until accepted */
  uint32_t telem_gen;              /* last telem_id given to a staged slot */
  const char *stage_why;           /* constant text naming the rejected field, or NULL */
  const char *stage_key;           /* the TOML key it names, or NULL */
  int32_t stage_index;             /* actuator / list index of the record, -1 none */

  /* RT state (tick only) */
  rths_run_state state;
  uint64_t tick;
  uint64_t run_tick;
  uint32_t started;                /* integrator started in this run */
  double cmd_out[RTHS_MAX_ACT];    /* last displacement command requested, m */
  double hold_target[RTHS_MAX_ACT];
  uint32_t ramp_done;
  rths_safe_state safe;
  rths_safe_ind ind;               /* online stability indicator (configured at ARM) */
  uint64_t worst_tick_ns, last_tick_ns, overruns;
  uint64_t overruns_seen;          /* overruns already passed to the safety filter */
  uint32_t stale_run;              /* consecutive stale periods */
  uint32_t zero_left;              /* ticks of the zeroing step still to average (ARMED) */
  double zero_sum[RTHS_MAX_ACT];   /* their sum of the calibrated force, N */
  double force_zero[RTHS_MAX_ACT]; /* load-cell offset subtracted from the force, N */
  uint32_t fault;                  /* rths_safe_reason of the trip, 0 = none */
  uint64_t fault_tick;
  uint32_t last_error;             /* first step error of the run (rths_status) */
  uint64_t telem_seq;
  uint32_t telem_layout;           /* telem_id of the ring's producer layout, 0 = whole table */

  /* status snapshot for the comm thread: seqlock (odd = being written) */
  _Atomic uint32_t st_seq;
  rths_exec_status st;

  rths_telem_ring ring;
} rths_exec;

#endif /* RTHS_EXEC_CTX_H */
