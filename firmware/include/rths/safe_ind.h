/*
 * rths/safe_ind.h -- online energy-based stability indicator (rths_safe_ind_*),
 * docs/control.md "Online stability indicator".
 *
 * Idea after Galmez & Fermandois (2020), "Online stability analysis for RTHS testing"
 * (Front. Built Environ. 6:134): compare the energy the actuator loop injects with the
 * energy the numerical substructure expects to dissipate, in the tick, and stop before
 * the displacements grow.  Only the paper's abstract could be read: the indicator below
 * is OUR DERIVATION from first principles [D], not the paper's formula.
 *
 * Derivation [D].  Let x_n be the interface displacement the numerical substructure
 * computes (the uncompensated target), x_m the measured one and f_m the measured force.
 * The numerical substructure gives up the power f_m x_n' to the interface; the specimen
 * receives f_m x_m'.  Summing the energy balances of both substructures,
 *     d(E_num + E_spec)/dt = P_ext - D_num - D_spec + f_m (x_m' - x_n'),
 * so the transfer system (actuator + compensation) injects P_inj = f_m (x_m' - x_n'):
 * zero under perfect tracking, > 0 under lag (a delay tau on a spring k_e injects
 * pi k_e A^2 sin(w tau) per cycle), < 0 under over-compensation.  The coupled response
 * grows when the injected energy exceeds the dissipated one.  For the SDOF loop
 * m x'' + c x' + k_n x + k_e x(t - tau) = 0 the imaginary part of the characteristic
 * equation at s = i w is exactly c w = k_e sin(w tau): at the critical delay the
 * injected energy per cycle EQUALS the numerical damping's dissipation, below it it is
 * smaller, above it larger (host/rths/stability.py continuous_critical_delay).  Hence
 *     rho = E_inj(W) / (E_diss(W) + e_floor)
 * over a sliding window W, with
 *     E_inj  = sum_k sum_i (f_i,k + f_i,k-1)/2 ((x_m,i,k - x_m,i,k-1) - (x_n,i,k - x_n,i,k-1))
 *     E_diss = sum_k [ p_diss,k dt + sum_i c_exp,i (x_m,i,k - x_m,i,k-1)^2 / dt ]
 * (p_diss = the numerical substructure's dissipated power, e.g. v^T C v, supplied by the
 * caller; c_exp = the specimen's viscous damping if known, 0 otherwise: leaving it out
 * makes the indicator conservative).  rho > 1 persistently means the loop creates more
 * energy than the structure can dissipate: a growing oscillation.  The indicator trips
 * when the window is full, E_inj > e_min (noise floor, J) and rho > threshold for
 * hold_ticks consecutive ticks; the default threshold 1 is the derived stability
 * boundary.  It detects the growth while the amplitude is still small (the ratio does
 * not depend on the amplitude), i.e. long before a displacement limit.
 *
 * Cost O(n_act) per tick; window sums are running sums with an exact re-synchronization
 * every `window` ticks (the additions-only sums of the last window replace them), so
 * rounding cannot accumulate.  No heap.
 */
#ifndef RTHS_SAFE_IND_H
#define RTHS_SAFE_IND_H

#include <stdint.h>
#include "rths/limits.h"
#include "rths/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  uint32_t n_act;          /* interface channels (actuators), 1..RTHS_MAX_ACT */
  double dt;               /* tick, s: finite, 1e-6 <= dt <= 0.1 */
  uint32_t window;         /* ticks in the sliding window, 16..RTHS_SAFE_IND_WINDOW */
  double threshold;        /* -, finite, > 0 (1 = the derived stability boundary) */
  double e_min;            /* J, finite, >= 0: minimum injected energy in the window to trip */
  double e_floor;          /* J, finite, > 0: added to E_diss (no division by ~0 at rest) */
  uint32_t hold_ticks;     /* consecutive ticks above the threshold to trip, 1..window */
  double c_exp[RTHS_MAX_ACT]; /* N s/m, finite, >= 0: known specimen damping (0: not counted) */
} rths_safe_ind_config;

typedef struct {
  rths_safe_ind_config cfg;
  double ring_inj[RTHS_SAFE_IND_WINDOW], ring_dis[RTHS_SAFE_IND_WINDOW];
  uint32_t pos, filled;        /* ring position, entries in the window */
  double s_inj, s_dis;         /* running window sums, J */
  double r_inj, r_dis;         /* additions-only sums since the last re-synchronization */
  uint32_t r_n;
  double xn_prev[RTHS_MAX_ACT], xm_prev[RTHS_MAX_ACT], f_prev[RTHS_MAX_ACT];
  int started;
  uint32_t above;              /* consecutive ticks above the threshold */
  double rho, e_inj, e_diss;   /* last values (telemetry) */
  double rho_max;              /* largest rho seen with a full window (and e_inj > e_min) */
  int tripped;
  uint64_t tick, trip_tick;
  uint32_t n_nonfinite;
} rths_safe_ind;

/* Codes: RTHS_E_NULL, RTHS_E_SAFE_IND_PARAM (*why names the field).  A rejected
 * configuration changes nothing.  Resets. */
RTHS_MUST_CHECK rths_status rths_safe_ind_configure(rths_safe_ind *s, const rths_safe_ind_config *cfg,
                                                   const char **why);
/* Validation only (what configure checks), touching no state: RTHS_OK, RTHS_E_NULL or
 * RTHS_E_SAFE_IND_PARAM (*why names the field). */
RTHS_MUST_CHECK rths_status rths_safe_ind_check(const rths_safe_ind_config *cfg, const char **why);
void rths_safe_ind_reset(rths_safe_ind *s);

/* One tick: x_n[n_act] numerical (uncompensated) interface displacements (m), x_m[n_act]
 * measured displacements (m), f_m[n_act] measured forces (N), p_diss (W, >= 0) the
 * numerical substructure's dissipated power at this tick.  Returns 1 once tripped
 * (latched until reset).  A non-finite input is skipped (counted; the previous sample
 * stays the reference). */
int rths_safe_ind_update(rths_safe_ind *s, const double *x_n, const double *x_m, const double *f_m,
                         double p_diss);

#ifdef __cplusplus
}
#endif
#endif /* RTHS_SAFE_IND_H */
