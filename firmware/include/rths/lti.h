/*
 * rths/lti.h -- general discrete LTI controller block and cascades of blocks
 * (rths_ctl_lti_*), docs/control.md section "LTI controller block".
 *
 * One block is a discrete state-space system at the tick rate
 *     y_k     = C x_k + D u_k
 *     ys_k    = clamp(y_k, y_min, y_max)               (output saturation, optional)
 *     x_{k+1} = A x_k + B u_k + L (ys_k - y_k)         (anti-windup, L = 0: none)
 * with nx <= RTHS_LTI_MAX_STATES states (nx = 0: a static gain D), nu, ny <=
 * RTHS_LTI_MAX_IO inputs and outputs.  Matrices are COLUMN-MAJOR with leading dimension
 * the row count (A: nx x nx, B: nx x nu, C: ny x nx, D: ny x nu; entry (i, j) of B is
 * B[i + j * nx]).  Per tick O(nx^2 + nx nu + ny nx + ny nu) flops, no heap, no branches
 * on data except the clamp.
 *
 * Anti-windup (observer form / back-calculation, Astrom & Wittenmark; "self-conditioned"
 * Hanus form as the default choice for controllers with a direct term):
 *   NONE     L = 0: the state ignores the saturation (plain linear block).
 *   BACKCALC L given (nx x ny).  While an output is held at a limit the state evolves as
 *            x+ = (A - L C) x + (B - L D) u + L ys: bounded iff rho(A - L C) < 1, which
 *            configure checks.  Inside the limits ys = y and the block is exactly linear.
 *   HANUS    L = B D^-1 (nu = ny, D invertible): x+ = (A - B D^-1 C) x + B D^-1 ys, i.e.
 *            the state follows the input that WOULD have produced the saturated output
 *            (for a Tustin PI, x+ = x + (Ki dt/D)(ys - x): the integral state tends to
 *            the limit ys, no windup, and the output leaves the limit on the first
 *            tick the error reverses).  Requires
 *            rho(A - B D^-1 C) < 1 (a minimum-phase controller), checked.
 * Conditional integration (freezing states) is not offered: in a general state-space
 * block it would also freeze the non-integrating states (a lead's filter state).
 *
 * Configuration-time checks: dimensions against the capacities, every entry finite,
 * y_min < y_max, the spectral radius rho(A) computed (Hessenberg + shifted QR, reported
 * in rths_ctl_lti.rho) and refused when it exceeds rho_max (rho_max = 0: report only;
 * e.g. 1 + 1e-9 accepts integrators, 1 - 1e-9 demands strict stability).
 *
 * A CASCADE (rths_ctl_lti_casc_*) chains up to RTHS_LTI_MAX_STAGES blocks, each between
 * its own converters, as the RTHS benchmark's sample controller does (a lead G_T then a
 * PI, each between an A/D and a D/A):
 *     bus = [external inputs (n_ext) | outputs of stage 0 | outputs of stage 1 | ...]
 *     stage s: u_j = adc(bus[src_j])  ->  block  ->  D/A: clamp (lo, hi) then quantize
 * The D/A saturation is the stage's output saturation (the block's anti-windup acts on
 * it, intersected with the block's own y_min/y_max); its quantization error does not
 * enter the anti-windup.  A stage may read the external inputs and the outputs of
 * EARLIER stages only.  The cascade's output is the last stage's output.
 * Converter model (Simulink's Saturation + Quantizer blocks, as in the benchmark):
 *     conv(v) = q * round(clamp(v, lo, hi) / q)   (q = 0: no quantization; round half
 *     away from zero); `on` = 0 makes it the identity.
 *
 * Units: the block is unit-agnostic (inputs and outputs carry the units of the signals
 * wired to it: m for displacement commands); dt is implied by how A, B, C, D were
 * discretized (host side, e.g. Tustin at the tick period).
 */
#ifndef RTHS_LTI_H
#define RTHS_LTI_H

#include <stdint.h>
#include "rths/limits.h"
#include "rths/status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define RTHS_LTI_NX RTHS_LTI_MAX_STATES
#define RTHS_LTI_NIO RTHS_LTI_MAX_IO

typedef enum {
  RTHS_CTL_LTI_AW_NONE = 0,
  RTHS_CTL_LTI_AW_BACKCALC = 1, /* L given */
  RTHS_CTL_LTI_AW_HANUS = 2     /* L = B D^-1 */
} rths_ctl_lti_aw;

typedef struct {
  uint32_t nx; /* states, 0..RTHS_LTI_MAX_STATES */
  uint32_t nu; /* inputs, 1..RTHS_LTI_MAX_IO */
  uint32_t ny; /* outputs, 1..RTHS_LTI_MAX_IO */
  double A[RTHS_LTI_NX * RTHS_LTI_NX];  /* nx x nx, column-major, finite */
  double B[RTHS_LTI_NX * RTHS_LTI_NIO]; /* nx x nu, finite */
  double C[RTHS_LTI_NIO * RTHS_LTI_NX]; /* ny x nx, finite */
  double D[RTHS_LTI_NIO * RTHS_LTI_NIO];/* ny x nu, finite */
  int saturate;                         /* 0: no output limits, 1: y_min/y_max apply */
  double y_min[RTHS_LTI_NIO];           /* output units, finite, y_min < y_max (saturate) */
  double y_max[RTHS_LTI_NIO];
  rths_ctl_lti_aw aw;                   /* anti-windup scheme (only with saturation) */
  double L[RTHS_LTI_NX * RTHS_LTI_NIO]; /* nx x ny, finite (BACKCALC) */
  double rho_max;                       /* -, >= 0: refuse rho(A) > rho_max; 0 = report only */
} rths_ctl_lti_config;

typedef struct {
  rths_ctl_lti_config cfg;
  double L[RTHS_LTI_NX * RTHS_LTI_NIO]; /* anti-windup gain in use (0 for NONE) */
  double lo[RTHS_LTI_NIO], hi[RTHS_LTI_NIO]; /* effective output limits (+-HUGE_VAL: none) */
  double rho;                 /* spectral radius of A (configuration time) */
  double rho_aw;              /* spectral radius of A - L C (0 when no anti-windup) */
  double x[RTHS_LTI_NX];      /* state */
  double xn[RTHS_LTI_NX];     /* work: next state */
  uint32_t n_sat;             /* ticks with at least one output at a limit */
  uint32_t n_nonfinite;       /* ticks with a non-finite input (previous output held) */
  double y_last[RTHS_LTI_NIO];/* last (saturated) output */
} rths_ctl_lti;

/* Validate and configure; resets the state to 0.  Codes: RTHS_E_NULL, RTHS_E_CAPACITY
 * (a dimension above limits.h), RTHS_E_SIZE (nu or ny = 0), RTHS_E_NONFINITE (a matrix
 * entry), RTHS_E_CTL_PARAM (limits, aw kind, Hanus with nu != ny or singular D),
 * RTHS_E_CTL_UNSTABLE (rho(A) > rho_max), RTHS_E_CTL_LTI_AW (rho(A - L C) >= 1),
 * RTHS_E_LA_NO_CONVERGENCE (eigenvalue iteration failed).  *why names the field.  A
 * rejected configuration changes nothing. */
RTHS_MUST_CHECK rths_status rths_ctl_lti_configure(rths_ctl_lti *s, const rths_ctl_lti_config *cfg,
                                                  const char **why);
/* State to 0 (counters too). */
void rths_ctl_lti_reset(rths_ctl_lti *s);
/* Set the state so that a constant input u (nu entries) is in steady state:
 * x = (I - A)^-1 B u.  RTHS_E_LA_SINGULAR when I - A is singular (an integrator: the
 * state is then left at 0), RTHS_E_NULL.  Configuration time (not O(nx^2)). */
RTHS_MUST_CHECK rths_status rths_ctl_lti_reset_steady(rths_ctl_lti *s, const double *u);
/* One tick: u[nu] -> y[ny] (saturated outputs).  A non-finite input leaves the state
 * unchanged, returns the previous output and counts n_nonfinite.  Returns 1 when an
 * output was at a limit this tick, else 0. */
int rths_ctl_lti_step(rths_ctl_lti *s, const double *u, double *y);

/* Spectral radius of an n x n column-major matrix (n <= RTHS_LTI_MAX_STATES), by
 * Hessenberg reduction and Francis double-shift QR.  Configuration time.  Codes:
 * RTHS_E_NULL, RTHS_E_CAPACITY, RTHS_E_NONFINITE, RTHS_E_LA_NO_CONVERGENCE. */
RTHS_MUST_CHECK rths_status rths_ctl_lti_spectral_radius(uint32_t n, const double *A, double *rho);

/* ---- converters and cascades ---------------------------------------------------- */

typedef struct {
  int on;      /* 0: identity, 1: saturate + quantize */
  double q;    /* quantization step, signal units, finite >= 0 (0: none); 18-bit: 2^-18 */
  double lo;   /* saturation, finite, lo < hi; benchmark: -3.8 */
  double hi;   /*                              benchmark: +3.8 */
} rths_ctl_lti_conv;

typedef struct {
  rths_ctl_lti_config sys;
  uint32_t src[RTHS_LTI_NIO]; /* bus index of each input: < n_ext + outputs of earlier stages */
  rths_ctl_lti_conv adc;      /* applied to every input of the stage */
  rths_ctl_lti_conv dac;      /* applied to every output; its lo/hi is the stage's saturation */
} rths_ctl_lti_stage_config;

typedef struct {
  uint32_t n_ext;    /* external inputs, 1..RTHS_LTI_MAX_IO */
  uint32_t n_stages; /* 1..RTHS_LTI_MAX_STAGES */
  rths_ctl_lti_stage_config stage[RTHS_LTI_MAX_STAGES];
} rths_ctl_lti_casc_config;

#define RTHS_LTI_BUS (RTHS_LTI_NIO * (RTHS_LTI_MAX_STAGES + 1))

typedef struct {
  uint32_t n_ext, n_stages;
  rths_ctl_lti blk[RTHS_LTI_MAX_STAGES];
  rths_ctl_lti_conv adc[RTHS_LTI_MAX_STAGES], dac[RTHS_LTI_MAX_STAGES];
  uint32_t src[RTHS_LTI_MAX_STAGES][RTHS_LTI_NIO];
  uint32_t off[RTHS_LTI_MAX_STAGES]; /* bus offset of each stage's outputs */
  double bus[RTHS_LTI_BUS];
  uint32_t n_out;                    /* outputs of the last stage */
} rths_ctl_lti_casc;

/* conv(v) as documented above (pure). */
double rths_ctl_lti_conv_apply(const rths_ctl_lti_conv *c, double v);

/* Validate and configure the whole cascade (each block as rths_ctl_lti_configure, the
 * wiring, the converters); *why names the field ("stage[1].src", "stage[0].A", ...).
 * Codes as rths_ctl_lti_configure plus RTHS_E_CTL_PARAM for wiring/converters.  A
 * rejected configuration changes nothing.  Uses static scratch storage: NOT reentrant
 * (configuration thread only, like la.cpp). */
RTHS_MUST_CHECK rths_status rths_ctl_lti_casc_configure(rths_ctl_lti_casc *s,
                                                       const rths_ctl_lti_casc_config *cfg,
                                                       const char **why);
/* The same, reentrant: `scratch` (RTHS_LTI_MAX_STAGES blocks, the caller's) holds the
 * stages until the whole cascade is accepted (the exec stages with its own). */
RTHS_MUST_CHECK rths_status rths_ctl_lti_casc_configure_r(rths_ctl_lti_casc *s,
                                                         const rths_ctl_lti_casc_config *cfg,
                                                         rths_ctl_lti *scratch, const char **why);
void rths_ctl_lti_casc_reset(rths_ctl_lti_casc *s);
/* One tick: ext[n_ext] -> y[n_out].  Returns the number of stages with an output at a
 * saturation limit this tick. */
int rths_ctl_lti_casc_step(rths_ctl_lti_casc *s, const double *ext, double *y);

/* The RTHS benchmark's sample controller as released (Silva et al. 2020; data README):
 * stage 0 the feedforward lead G_T(s) = (b1 s + b0)/(s + a0), stage 1 the PI
 * Kp + Ki/s on (G_T output - measured), both Tustin at dt, each between an A/D and a
 * D/A (q = 2^-18, +-3.8).  External inputs: [command, measured] (m).  Fills cfg.
 * A convenience for tests and the host's reference; the block itself is general. */
void rths_ctl_lti_benchmark_sample(rths_ctl_lti_casc_config *cfg, double dt);

#ifdef __cplusplus
}
#endif
#endif /* RTHS_LTI_H */
