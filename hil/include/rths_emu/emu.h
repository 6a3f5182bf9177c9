/*
 * rths_emu/emu.h -- the emulated laboratory: actuators, specimens, sensors.
 *
 * One rths_emu holds up to RTHS_EMU_MAX_ACT actuators.  Each actuator has an
 * actuator model, one specimen and a sensor chain.  rths_emu_step() advances the
 * physics by one controller tick (dt) with the command held constant during the tick
 * (zero-order hold, like a DAC) and returns the readings at the end of the tick.
 *
 * How an actuator drives its specimen:
 *  - RTHS_EMU_ACT_BENCHMARK (ALGORITHMS.md 8.1) and RTHS_EMU_ACT_SERVO (8.2):
 *    the specimen is inside the loop (control-structure interaction).  The
 *    actuator force F is a state; the moving mass (m_act + specimen mass) obeys
 *    M x'' = F - R(x, x', specimen states).  A linear loop (MSD or no specimen, no
 *    flow/relief limit) is advanced by its exact ZOH discretization; otherwise all
 *    states (actuator + specimen) are integrated together by CVODE (BDF, dense,
 *    analytic Jacobian), with the command-driven part of the valve in closed form.
 *  - RTHS_EMU_ACT_DELAY_LAG (8.3): displacement control.  The actuator position is
 *    computed by delay + lag and imposed on the specimen, which returns the
 *    load-cell force m_s x'' + R.  Within a tick the imposed motion is the cubic
 *    Hermite curve through the (x, x') values at the tick ends, so the velocity seen
 *    by a rate-dependent specimen is continuous; specimen states go through CVODE.
 * Timing: reading k (returned by the k-th call) is taken at t = (k+1) dt; with no
 * delay and no lag the displacement equals command k.
 *
 * Units: SI everywhere (m, s, kg, N, A, V, Pa).  A limit given as 0 means "no limit".
 * Errors: functions return rths_status (firmware/include/rths/status.h); the codes
 * used are RTHS_E_NULL, RTHS_E_RANGE (a parameter out of its documented range),
 * RTHS_E_SIZE (counts), RTHS_E_CAPACITY (delay FIFO), RTHS_E_MODEL_CUREE_PARAM,
 * RTHS_E_NONFINITE (a command is NaN/Inf) and RTHS_E_HAL (CVODE failed or could not
 * be created).  rths_emu_config_check() also names the offending field.
 *
 * Allocation: rths_emu_create() allocates (the context and CVODE); rths_emu_step()
 * never allocates (tested with the malloc counter over 1e5 ticks per model).
 */
#ifndef RTHS_EMU_EMU_H
#define RTHS_EMU_EMU_H

#include <stdint.h>

#include "rths/limits.h"
#include "rths/status.h"
#include "rths_emu/curee.h"
#include "rths_emu/coupled.h"

#ifdef __cplusplus
extern "C" {
#endif

/* RTHS_EMU_MAX_ACT, RTHS_EMU_MAX_DELAY, RTHS_EMU_MAX_FAULTS: rths/limits.h */

/* ---------------------------------------------------------------- actuator models */
typedef enum {
  RTHS_EMU_ACT_BENCHMARK = 1, /* Silva et al. 2020 RTHS benchmark plant, ALGORITHMS.md 8.1 */
  RTHS_EMU_ACT_SERVO = 2,     /* servo-valve / actuator chain (Carrion & Spencer), 8.2 */
  RTHS_EMU_ACT_DELAY_LAG = 3  /* pure delay + lag + amplitude error, 8.3 */
} rths_emu_act_kind;

/* 8.1: drive w = a1b0/(s^2 + beta1 s + beta2) * (gain x_c - x)  [N/s]
 *      F' = w - a3 F - a2 x'                                     [N/s]
 * Closed loop with the MSD specimen (m_e, c_e, k_e):
 *   x/x_c = gain a1b0 / {(s^2+beta1 s+beta2)[(s+a3)(m s^2+c s+k) + a2 s] + a1b0}.
 * Nominal values [V: BM] from rths_emu_bench_nominal(). */
typedef struct {
  double gain;   /* command calibration gain, -, (0, 10] ; nominal 1.0261 */
  double a1b0;   /* servo-loop gain a1*beta0, N/(m s^3), > 0 ; nominal 2.1283e13 */
  double a2;     /* control-structure interaction (4 beta_e A^2/V_t), N s/m, >= 0 ; 4.2297e6 */
  double beta1;  /* servo-valve pole coefficient, 1/s, > 0 ; 425 */
  double beta2;  /* servo-valve pole coefficient, 1/s^2, > 0 ; 9.9976e4 */
  double a3;     /* leakage pole 4 beta_e (K_c + C_l)/V_t, 1/s, >= 0 ; 3.3 */
  /* Seeded perturbation (BM "perturbed" runs): when perturb != 0 the values used
   * are drawn once at creation, p = nominal + sigma N(0,1), redrawn while <= 0.
   * sigma_ke perturbs k of an attached MSD specimen. */
  int perturb;
  double sigma_beta1; /* 1/s ; BM 3.3 */
  double sigma_beta2; /* 1/s^2 ; BM 3.3e3 */
  double sigma_a3;    /* 1/s ; BM 1.3 */
  double sigma_ke;    /* N/m ; BM 5e4 */
} rths_emu_bench_param;

/* 8.2 in SI [V3: ATS-par values, converted from in-lbf; structure D/M]:
 *   x_v' = (k_v K_p (x_c - x) - x_v)/tau_v  (spool, expressed in A of valve current)
 *   Q = K_q x_v - (K_c + C_l) p_L ; (V_t/(4 beta_e)) p_L' = Q - A x'
 * written with the actuator force F = A p_L: F' = b x_v - a3 F - a2 x' with
 * b = 4 beta_e A K_q / V_t, a3 = 4 beta_e (K_c + C_l)/V_t, a2 = 4 beta_e A^2 / V_t. */
typedef struct {
  double K_p;    /* proportional gain, A/m, > 0 ; 3.0 mA/in = 0.11811 A/m */
  double tau_v;  /* servo-valve time constant, s, > 0 ; 0.00332 */
  double k_v;    /* valve gain, -, > 0 ; 1 */
  double K_q;    /* flow gain, m^3/(s A), > 0 ; 23.01 in^3/s/mA = 0.37707 */
  double K_c;    /* flow-pressure coefficient, m^3/(s Pa), >= 0 ; 3.2324e-14 */
  double A;      /* piston area, m^2, > 0 ; 0.751 in^2 = 4.8452e-4 */
  double C_l;    /* leakage coefficient, m^3/(s Pa), >= 0 ; 1.3999e-14 */
  double V_t;    /* total chamber volume, m^3, > 0 ; 48.66 in^3 = 7.9740e-4 */
  double beta_e; /* effective bulk modulus, Pa, > 0 ; 95958 psi = 6.6161e8 */
} rths_emu_servo_param;

/* 8.3: x = gain * lag(delay(x_c)).  delay tau = (n + frac) dt: integer FIFO + linear
 * interpolation.  lag: order 0 none, 1: 1/(1+Ts), 2: wn^2/(s^2+2 zeta wn s+wn^2),
 * both discretized exactly for a zero-order-hold input. */
typedef struct {
  double tau;    /* pure delay, s, [0, (RTHS_EMU_MAX_DELAY-2) dt] */
  int order;     /* 0, 1 or 2 */
  double T;      /* first-order time constant, s, > 0 when order == 1 */
  double wn;     /* second-order natural frequency, rad/s, > 0 when order == 2 */
  double zeta;   /* second-order damping ratio, -, > 0 when order == 2 */
  double gain;   /* amplitude factor (1 + amplitude error), -, (0, 10] */
} rths_emu_delay_lag_param;

/* ---------------------------------------------------------------- specimens */
typedef enum {
  RTHS_EMU_SPEC_NONE = 0,    /* free actuator: R = 0 (in-loop models need m_act > 0) */
  RTHS_EMU_SPEC_MSD = 1,     /* mass-spring-dashpot: f = m x'' + c x' + k x */
  RTHS_EMU_SPEC_MAXWELL = 2, /* nonlinear Maxwell fluid damper (ALGORITHMS.md 6) */
  RTHS_EMU_SPEC_MR = 3,      /* Spencer modified Bouc-Wen MR damper (5.1) */
  RTHS_EMU_SPEC_CUREE = 4    /* wood shear wall, CUREE / MSTEW hysteresis (7.1) */
} rths_emu_spec_kind;

typedef struct {
  double m; /* kg, >= 0 */
  double c; /* N s/m, >= 0 */
  double k; /* N/m, >= 0 */
} rths_emu_msd_param;

/* f' = K_D (x' - sgn(f) |f/C_D|^(1/alpha)) [V: OS-VD; seed 000]; f is the force. */
typedef struct {
  double C_D;   /* N (s/m)^alpha, > 0 ; seed 000 Taylor 600 kN damper: 773e3 */
  double alpha; /* velocity exponent, -, [0.1, 2] ; seed 000: 0.4 */
  double K_D;   /* series (oil + frame) stiffness, N/m, > 0 ; [NF] for the Lehigh damper:
                 * default 1e8 (a choice, see docs/hil.md) */
} rths_emu_maxwell_param;

/* Spencer et al. 1997 [M: equations and values from memory, UNCONFIRMED], in SI:
 *   F  = c1 y' + k1 (x - x0)
 *   z' = -gamma |x'-y'| z |z|^(n-1) - beta (x'-y') |z|^n + A (x'-y')
 *   y' = (alpha z + c0 x' + k0 (x - y)) / (c0 + c1)
 *   alpha = alpha_a + alpha_b u, c1 = c1a + c1b u, c0 = c0a + c0b u
 *   u' = -eta (u - v),  v = command (V for this parameter set), clamped to [0, v_max].
 * Defaults (rths_emu_mr_spencer1997) converted from the cm table: N s/cm -> *100
 * N s/m, N/cm -> *100 N/m, cm^-n -> *100^n m^-n, cm -> /100 m. */
typedef struct {
  double c0a, c0b;       /* N s/m, N s/(m V) ; 2100, 350 */
  double k0;             /* N/m ; 4690 */
  double c1a, c1b;       /* N s/m, N s/(m V) ; 28300, 295 */
  double k1;             /* N/m ; 500 */
  double x0;             /* accumulator initial displacement, m ; 0.143 */
  double alpha_a, alpha_b; /* N/m, N/(m V) ; 14000, 69500 */
  double gamma, beta;    /* m^-n ; 3.63e6, 3.63e6 */
  double A;              /* -, 301 */
  double n;              /* -, [1, 4] ; 2 */
  double eta;            /* command filter rate, 1/s, > 0 ; 190 */
  double v_max;          /* command clamp, V (or A), > 0 ; 2.25 */
} rths_emu_mr_param;

typedef struct {
  rths_emu_spec_kind kind;
  rths_emu_msd_param msd;
  rths_emu_maxwell_param maxwell;
  rths_emu_mr_param mr;
  rths_emu_curee_param curee;
  /* Optional parallel toggle-braced linear viscous damper (seed 001 eq. 18):
   * F_t = C0 f^2 x'.  Seed 001: C0 = 45.55e3 N s/m, f = 1.58.  C0 = 0: none. */
  double toggle_C0; /* N s/m, >= 0 */
  double toggle_f;  /* displacement amplification, -, > 0 when toggle_C0 > 0 */
} rths_emu_spec_config;

/* ---------------------------------------------------------------- sensors */
typedef enum { RTHS_EMU_CH_DISP = 0, RTHS_EMU_CH_FORCE = 1, RTHS_EMU_CH_CURRENT = 2 } rths_emu_channel;
#define RTHS_EMU_N_CH 3

/* reading = fault(adc(true + noise)).  Noise: white Gaussian, given rms.
 * ADC: bits in {0 (off), 8..24}; full scale fs: readings clamped to [-fs, fs - q],
 * quantized to q = 2 fs / 2^bits (round to nearest). */
typedef struct {
  double noise_rms[RTHS_EMU_N_CH]; /* m, N, A ; benchmark 1.6e-5 m, 2.18 N [D from BM] */
  int adc_bits[RTHS_EMU_N_CH];     /* 0 = no quantization; 16 or 18 typical */
  double full_scale[RTHS_EMU_N_CH];/* m, N, A ; > 0 when adc_bits > 0 */
} rths_emu_sensor_config;

typedef enum {
  RTHS_EMU_FAULT_DROPOUT = 1,      /* no new sample: reading held at the last delivered
                                    * value, and flagged in rths_emu_meas.dropped */
  RTHS_EMU_FAULT_DROPOUT_ZERO = 2, /* no new sample: reading 0, flagged in .dropped */
  RTHS_EMU_FAULT_NAN = 3,          /* reading is NaN */
  RTHS_EMU_FAULT_STUCK = 4,        /* reading frozen at the value of the tick before the
                                    * fault, NOT flagged (a silent failure) */
  RTHS_EMU_FAULT_SPIKE = 5,        /* reading + value for one sample (duration ignored) */
  /* I/O faults: not the sensors' but the laboratory I/O's; the emulator's readings are
   * untouched, the I/O backend (hil/include/rths_lab.h) applies them to the exchange of
   * the affected ticks (act, channel and value are ignored) */
  RTHS_EMU_FAULT_IO_ERROR = 6,     /* the read of these readings fails (RTHS_E_HAL) */
  RTHS_EMU_FAULT_INTERLOCK = 7     /* the hardware E-stop / interlock input is tripped */
} rths_emu_fault_kind;

typedef struct {
  rths_emu_fault_kind kind;
  uint64_t tick;     /* first tick affected (tick 0 = first rths_emu_step call) */
  uint32_t duration; /* ticks affected, >= 1 (spike: always 1) */
  int act;           /* actuator index */
  rths_emu_channel channel;
  double value;      /* spike offset, channel unit */
} rths_emu_fault;

/* ---------------------------------------------------------------- configuration */
typedef struct {
  rths_emu_act_kind kind;
  rths_emu_bench_param bench;         /* used when kind == BENCHMARK */
  rths_emu_servo_param servo;         /* used when kind == SERVO */
  rths_emu_delay_lag_param delay_lag; /* used when kind == DELAY_LAG */
  double m_act;  /* kg, >= 0: moving mass on the actuator side of the load cell
                  * (in-loop models; m_act + specimen mass must be > 0) */
  double stroke; /* m, >= 0 (0 = none): |x| <= stroke (end stop, inelastic) */
  double v_max;  /* m/s, >= 0 (0 = none): in-loop: valve flow limit |w| <= a2 v_max
                  * (no-load velocity); delay-lag: |x'| <= v_max */
  double f_max;  /* N, >= 0 (0 = none): in-loop: relief valve |F| <= f_max;
                  * delay-lag: actuator stalls (step shortened) when |f| > f_max */
  rths_emu_spec_config spec;
  rths_emu_sensor_config sensor;
} rths_emu_act_config;

typedef struct {
  double dt;       /* tick, s, (0, 0.1] ; 1/4096 */
  int n_act;       /* 1..RTHS_EMU_MAX_ACT */
  uint64_t seed;   /* PRNG seed (noise, perturbation draws) */
  double cv_rtol;  /* CVODE relative tolerance, (0, 1e-2] ; default 1e-6 (tests of
                    * model accuracy use 1e-8) */
  int cv_reinit;   /* 0 (default): CVODE keeps its history across ticks and is restarted
                    * only when an MR command changes or a state is changed from outside
                    * (end stop, relief clamp, stall retry); the held command enters the
                    * in-loop models through a closed-form valve term, never as a jump.
                    * 1: CVodeReInit at every tick (about 10x the CVODE steps). */
  int force_cvode; /* 0 (default): a linear in-loop model (benchmark / servo with an MSD or
                    * no specimen, no flow or relief limit) is advanced by its exact ZOH
                    * discretization, and a Maxwell (alpha <= 1) or MR specimen under
                    * displacement control (delay-lag) by the emulator's own Radau IIA
                    * integrator (MR current driver in closed form; docs/hil.md);
                    * 1: all of them by CVODE like the other nonlinear ones (cross-check) */
  rths_emu_act_config act[RTHS_EMU_MAX_ACT];
  int n_faults;    /* 0..RTHS_EMU_MAX_FAULTS */
  rths_emu_fault faults[RTHS_EMU_MAX_FAULTS];
  rths_emu_coupled_config coupled; /* on = 1: the actuators drive one frame node through a
                                    * rigid coupler (rths_emu/coupled.h); default off */
} rths_emu_config;

/* Per-tick readings (end of the tick).  Arrays indexed by actuator. */
typedef struct {
  uint64_t tick;                       /* ticks completed */
  double t;                            /* time at the end of the tick, s */
  double disp[RTHS_EMU_MAX_ACT];       /* measured displacement, m */
  double force[RTHS_EMU_MAX_ACT];      /* measured force (load cell), N */
  double current[RTHS_EMU_MAX_ACT];    /* measured MR command state u, A or V (0 if none) */
  double true_disp[RTHS_EMU_MAX_ACT];  /* noise-free values */
  double true_force[RTHS_EMU_MAX_ACT];
  double true_current[RTHS_EMU_MAX_ACT];
  double true_vel[RTHS_EMU_MAX_ACT];   /* actuator velocity, m/s */
  double true_acc[RTHS_EMU_MAX_ACT];   /* actuator acceleration, m/s^2 */
  double act_force[RTHS_EMU_MAX_ACT];  /* in-loop: actuator force state F, N; else = true_force */
  uint32_t dropped;                    /* bit (RTHS_EMU_N_CH*act + channel): dropout this tick */
  uint32_t saturated;                  /* bit (4*act + k): k=0 stroke, 1 velocity, 2 force hit */
} rths_emu_meas;

typedef struct rths_emu rths_emu;

/* Defaults: a valid 1-actuator configuration (delay-lag, 12 ms + first-order 5 ms,
 * MSD specimen), benchmark sensor noise, no ADC, no faults, dt = 1/4096. */
void rths_emu_config_default(rths_emu_config *cfg);
/* Parameter sets. */
void rths_emu_bench_nominal(rths_emu_bench_param *p);       /* 8.1 nominal [V: BM] */
void rths_emu_bench_specimen(rths_emu_msd_param *m);        /* m_e, c_e, k_e of 8.1 */
void rths_emu_servo_carrion_spencer(rths_emu_servo_param *p);/* 8.2 [V3], SI */
void rths_emu_mr_spencer1997(rths_emu_mr_param *p);         /* 5.1 [M] UNCONFIRMED, SI */
void rths_emu_maxwell_taylor600(rths_emu_maxwell_param *p); /* seed 000, K_D = 1e8 chosen */

/* Validate; on failure *what (may be NULL) names the field.  Changes nothing. */
rths_status rths_emu_config_check(const rths_emu_config *cfg, const char **what) RTHS_MUST_CHECK;

/* Create (allocates) / destroy.  *out is NULL on failure. */
rths_status rths_emu_create(rths_emu **out, const rths_emu_config *cfg) RTHS_MUST_CHECK;
void rths_emu_destroy(rths_emu *emu);

/* One tick.  cmd_disp[n_act] in m (required); cmd_current[n_act] in A/V, entry i
 * drives actuator i's MR specimen and is ignored otherwise; NULL = all 0.
 * out is filled completely.  No heap use. */
rths_status rths_emu_step(rths_emu *emu, const double *cmd_disp, const double *cmd_current,
                          rths_emu_meas *out) RTHS_MUST_CHECK;

/* The parameters in use for actuator i (after perturbation draws). */
rths_status rths_emu_bench_params(const rths_emu *emu, int act, rths_emu_bench_param *p,
                                  rths_emu_msd_param *spec) RTHS_MUST_CHECK;
/* Coupled plant (cfg.coupled.on): the node's pose q = (ux, uy, rz) and rate at the end
 * of the last tick.  RTHS_E_RANGE when the emulator has no coupled plant. */
rths_status rths_emu_coupled_node(const rths_emu *emu, double q[3], double qd[3]) RTHS_MUST_CHECK;
/* CVODE internal steps taken by actuator i since creation (0 if it has no CVODE). */
long rths_emu_cvode_steps(const rths_emu *emu, int act);
/* Work of the emulator's own integrator (Maxwell / MR under displacement control,
 * docs/hil.md "Integration") for actuator i since creation; all 0 for other models. */
typedef struct {
  long ticks;          /* ticks integrated */
  long steps;          /* Radau steps attempted (accepted + rejected) */
  long accepted;
  long rejected;       /* by the error estimate or a Newton failure */
  long newton;         /* simplified-Newton iterations (one real + one complex solve each) */
  long fevals;         /* right-hand-side evaluations */
  long jacobians;      /* Jacobian evaluations */
  long decompositions; /* factorizations of the two iteration matrices */
  long events;         /* branch events located (MR: r = 0, z = 0) */
} rths_emu_solver_stats;
rths_status rths_emu_get_solver_stats(const rths_emu *emu, int act, rths_emu_solver_stats *st) RTHS_MUST_CHECK;
/* First CVODE error code of actuator i (CV_* < 0), 0 if none.  CVODE never prints:
 * a failed tick returns RTHS_E_HAL; destroy the emulator after that. */
int rths_emu_cvode_error(const rths_emu *emu, int act);

/* Closed-form frequency responses (analysis helpers, no emulator needed):
 * x/x_c at frequency f_hz for the 8.1 plant with an MSD specimen (total mass m incl.
 * m_act), and for the 8.2 chain.  mag = |G|, phase in rad (negative = lag). */
void rths_emu_bench_freq_response(const rths_emu_bench_param *p, double m, double c, double k,
                                  double f_hz, double *mag, double *phase);
void rths_emu_servo_freq_response(const rths_emu_servo_param *p, double m, double c, double k,
                                  double f_hz, double *mag, double *phase);
/* 8.2 derived coefficients: a2 (N s/m), a3 (1/s), b (N/(s A)) */
void rths_emu_servo_coeffs(const rths_emu_servo_param *p, double *a2, double *a3, double *b);

#ifdef __cplusplus
}
#endif
#endif /* RTHS_EMU_EMU_H */
