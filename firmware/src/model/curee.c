/* curee.c -- CUREE / modified Stewart (MSTEW) 10-parameter hysteresis for wood shear
 * walls (Folz & Filiatrault 2001), following the path rules 1-14 of ALGORITHMS.md 7.1
 * (the SAWS HYSTR subroutine as ported to OpenSees SAWSMaterial), written afresh for
 * the firmware.  Deviations from the port, all documented in docs/model.md:
 *  - delta_int2 is found once, at init, to machine precision (the port bisects at
 *    every call with an absolute force tolerance of 1e-6 in the user's units);
 *  - the signs of delta_int2 are explicit (+ on path 7, - on path 5; the port flips a
 *    shared variable and can carry a negative value into path 7 in the same call);
 *  - the tangent on path 2 is the envelope tangent at d (the port evaluates it with
 *    factors overwritten by the reloading-target computation);
 *  - the failed wall keeps F = 1e-8 K0 d (the port: 1e-8 d in its units);
 *  - a path search that does not settle returns RTHS_E_MODEL_ELEM_SOLVE (the port
 *    returns a stale force after 10 passes).
 * No heap, no I/O, reentrant. */
#include <math.h>
#include <stddef.h>
#include "rths/element.h"

/* magnitude of the exponential (Foschi) envelope at a = |d| >= 0, and its slope */
static double env_exp(const double *p, double a, double *k) {
  const double F0 = p[RTHS_CUREE_F0], K0 = p[RTHS_CUREE_K0], r1 = p[RTHS_CUREE_R1];
  const double ex = exp(-K0 * a / F0);
  const double fac1 = F0 + r1 * K0 * a, fac2 = 1.0 - ex;
  if (k) *k = fac1 * (K0 / F0) * ex + r1 * K0 * fac2;
  return fac1 * fac2;
}

static double peak_force(const double *p) { return env_exp(p, p[RTHS_CUREE_DU], 0); }

/* failure displacement delta_F = min(DF1, DF2), ALGORITHMS.md 7.1 */
static void fail_disp(const double *p, double fu, double *df1, double *df2) {
  const double K0 = p[RTHS_CUREE_K0], r2 = p[RTHS_CUREE_R2], r4 = p[RTHS_CUREE_R4];
  const double du = p[RTHS_CUREE_DU], FI = p[RTHS_CUREE_FI];
  *df1 = (fu + FI - r2 * K0 * du) / (K0 * (r4 - r2));
  *df2 = du - fu / (r2 * K0);
}

rths_status rths_elem_curee_check(const double *p, const char **why) {
  static const char *const nf[10] = {
      "SAWS: F0 is NaN or Inf", "SAWS: FI is NaN or Inf", "SAWS: DU is NaN or Inf",
      "SAWS: S0 is NaN or Inf", "SAWS: R1 is NaN or Inf", "SAWS: R2 is NaN or Inf",
      "SAWS: R3 is NaN or Inf", "SAWS: R4 is NaN or Inf", "SAWS: alpha is NaN or Inf",
      "SAWS: beta is NaN or Inf"};
  if (!p) return RTHS_E_NULL;
  for (int i = 0; i < 10; ++i)
    if (!isfinite(p[i])) {
      if (why) *why = nf[i];
      return RTHS_E_NONFINITE;
    }
#define CU_BAD(msg)          \
  do {                       \
    if (why) *why = "SAWS: " msg; \
    return RTHS_E_MAT_PARAM; \
  } while (0)
  const double F0 = p[RTHS_CUREE_F0], FI = p[RTHS_CUREE_FI], du = p[RTHS_CUREE_DU];
  const double K0 = p[RTHS_CUREE_K0], r1 = p[RTHS_CUREE_R1], r2 = p[RTHS_CUREE_R2];
  const double r3 = p[RTHS_CUREE_R3], r4 = p[RTHS_CUREE_R4];
  const double al = p[RTHS_CUREE_ALPHA], be = p[RTHS_CUREE_BETA];
  /* K0, F0 > 0: delta_y = F0/K0 and the envelope exponent K0 d / F0 */
  if (!(K0 > 0.0)) CU_BAD("S0 must be > 0");
  if (!(F0 > 0.0)) CU_BAD("F0 must be > 0");
  /* du > 0: the peak lies on the loading side */
  if (!(du > 0.0)) CU_BAD("DU must be > 0");
  /* FI >= 0: the upper pinching line carries positive force at d = 0 */
  if (!(FI >= 0.0)) CU_BAD("FI must be >= 0");
  /* 0 <= r1 < 1: the asymptote is softer than the initial stiffness (a peak exists) */
  if (!(r1 >= 0.0 && r1 < 1.0)) CU_BAD("R1 must be in [0, 1)");
  /* r2 < 0: post-peak softening, gives a finite failure displacement du - Fu/(r2 K0) */
  if (!(r2 < 0.0)) CU_BAD("R2 must be < 0");
  /* 0 < r4 < 1: pinching lines rise, softer than K0 */
  if (!(r4 > 0.0 && r4 < 1.0)) CU_BAD("R4 must be in (0, 1)");
  /* r3 > r4: the unloading line r3 K0 (> 0) crosses the pinching lines (K0 (r4 - r3) != 0) */
  if (!(r3 > r4)) CU_BAD("R3 must be > R4");
  /* 0 <= alpha <= 1: K_p = K0 (dy/dmax)^alpha degrades, never below (dy/dmax) K0 */
  if (!(al >= 0.0 && al <= 1.0)) CU_BAD("alpha must be in [0, 1]");
  /* beta >= 1: the reloading target is at or beyond the last unloading point */
  if (!(be >= 1.0)) CU_BAD("beta must be >= 1");
  /* the envelope must cross the upper pinching line inside [0, 2 du] (delta_int2) */
  if (!(env_exp(p, 2.0 * du, 0) > FI + r4 * K0 * 2.0 * du))
    CU_BAD("the envelope must cross the pinching line FI + R4 S0 d within 2 DU (FI too large)");
  const double fu = peak_force(p);
  double df1, df2;
  fail_disp(p, fu, &df1, &df2);
  /* failure must come after the peak (on the post-peak line) */
  if (!(df1 > du)) CU_BAD("failure displacement must exceed DU (R2, R4, FI)");
  /* reloading lines must stay steeper than the pinching lines up to failure, else the
   * intersection delta_int3 = (...)/(K_p - r4 K0) is singular */
  const double dmax = be * (df1 < df2 ? df1 : df2), dy = F0 / K0;
  if (!(pow(dy / dmax, al) > r4)) CU_BAD("(F0/S0 / (beta dF))^alpha must be > R4 (alpha, beta)");
#undef CU_BAD
  return RTHS_OK;
}

rths_status rths_elem_curee_validate(const double *p) {
  const rths_status s = rths_elem_curee_check(p, NULL);
  return s == RTHS_E_MAT_PARAM ? RTHS_E_MODEL_CUREE_PARAM : s;
}

void rths_elem_curee_init(const double *p, rths_curee_state *st) {
  const double FI = p[RTHS_CUREE_FI], r4K = p[RTHS_CUREE_R4] * p[RTHS_CUREE_K0];
  rths_curee_state z = {0};
  z.path = 1;
  z.pprev = 1;
  z.fu = peak_force(p);
  z.dy = p[RTHS_CUREE_F0] / p[RTHS_CUREE_K0];
  double df1, df2;
  fail_disp(p, z.fu, &df1, &df2);
  z.dfail = df1 < df2 ? df1 : df2;
  /* delta_int2: F_env(d) = FI + r4 K0 d by bisection on [0, 2 du]; g(0) = -FI <= 0 and
   * g(2 du) > 0 (validated).  Runs to the double resolution of the bracket. */
  double a = 0.0, b = 2.0 * p[RTHS_CUREE_DU];
  for (int it = 0; it < 200; ++it) {
    const double m = 0.5 * (a + b);
    if (!(m > a && m < b)) break; /* bracket at double resolution */
    const double g = env_exp(p, m, 0) - (FI + r4K * m);
    if (g >= 0.0) b = m; else a = m;
  }
  z.dint2 = 0.5 * (a + b);
  z.sp = p[RTHS_CUREE_K0];
  *st = z;
}

rths_status rths_elem_curee_trial(const double *p, const rths_curee_state *c,
                                  rths_curee_state *t, double d, double *f, double *k) {
  const double FI = p[RTHS_CUREE_FI], du = p[RTHS_CUREE_DU], K0 = p[RTHS_CUREE_K0];
  const double r2K = p[RTHS_CUREE_R2] * K0, r3K = p[RTHS_CUREE_R3] * K0;
  const double r4K = p[RTHS_CUREE_R4] * K0, r43 = K0 * (p[RTHS_CUREE_R4] - p[RTHS_CUREE_R3]);
  const double r42 = K0 * (p[RTHS_CUREE_R4] - p[RTHS_CUREE_R2]);
  const double al = p[RTHS_CUREE_ALPHA], be = p[RTHS_CUREE_BETA];
  *t = *c;
  const double fu = t->fu, di2 = t->dint2, dy = t->dy;
  const double df2 = du - fu / r2K; /* force of the post-peak line reaches 0 */

  /* failure: no capacity left, permanently (path 0) */
  if (t->path == 0 || fabs(d) >= t->dfail) {
    t->path = 0;
    *f = RTHS_CUREE_K_FAIL_REL * K0 * d;
    *k = RTHS_CUREE_K_FAIL_REL * K0;
    return RTHS_OK;
  }

  double F = 0.0, K = 0.0;
  for (int pass = 0; pass < RTHS_CUREE_MAX_TRANSITIONS; ++pass) {
    switch (t->path) {
      case 1: /* virgin: on the envelope both ways while |d| <= 1.05 delta_int2 */
        if (fabs(d) <= 1.05 * di2) {
          F = (d >= 0.0 ? 1.0 : -1.0) * env_exp(p, fabs(d), &K);
          t->dold = d;
          goto found;
        }
        t->path = 2;
        t->pprev = 1;
        break;

      case 2: /* exponential envelope, loading; unloading -> 4, past du -> 3 */
        if (fabs(d) > du) { t->path = 3; break; }
        if (fabs(d) < fabs(t->dold)) { t->path = 4; break; }
        F = env_exp(p, fabs(d), &K);
        if (d >= 0.0) {
          t->yplus = 1;
          t->dunp = d;
          t->funp = F;
          t->dmaxp = be * d;
          t->fmaxp = env_exp(p, t->dmaxp, 0);
          if (t->fmaxp > fu) t->fmaxp = fu;
        } else {
          F = -F;
          t->yminus = 1;
          t->dunm = d;
          t->funm = F;
          t->dmaxm = be * d;
          t->fmaxm = -env_exp(p, fabs(t->dmaxm), 0);
          if (t->fmaxm < -fu) t->fmaxm = -fu;
        }
        t->dold = d;
        t->pprev = 2;
        goto found;

      case 3: /* post-peak linear envelope, loading; unloading -> 4 */
        if (fabs(d) < fabs(t->dold)) {
          t->pprev = 3;
          t->path = 4;
          break;
        }
        if (d >= 0.0) {
          if (d >= df2) { /* no force left on the post-peak line */
            t->pprev = 3;
            F = RTHS_CUREE_K_FAIL_REL * K0 * d;
            K = RTHS_CUREE_K_FAIL_REL * K0;
            goto found;
          }
          t->yplus = 1;
          F = fu + r2K * (d - du);
          t->dunp = d;
          t->funp = F;
          t->dmaxp = be * d;
          t->fmaxp = fu + r2K * (t->dmaxp - du);
        } else {
          if (d <= -df2) {
            t->pprev = 3;
            F = RTHS_CUREE_K_FAIL_REL * K0 * d;
            K = RTHS_CUREE_K_FAIL_REL * K0;
            goto found;
          }
          t->yminus = 1;
          F = -fu + r2K * (d + du);
          t->dunm = d;
          t->funm = F;
          t->dmaxm = be * d;
          t->fmaxm = -fu + r2K * (t->dmaxm + du);
        }
        K = r2K;
        t->dold = d;
        t->pprev = 3;
        goto found;

      case 4: { /* unloading off the envelope along r3 K0 through (d_un, F_un) */
        if (t->dold < 0.0 && d >= 0.0) { t->pprev = 4; t->path = 13; break; }
        if (t->dold > 0.0 && d <= 0.0) { t->pprev = 4; t->path = 14; break; }
        if (d >= 0.0) {
          const double d0 = t->dunp - t->funp / r3K;
          const double dint1 = (FI - r3K * d0) / r43; /* meets the lower pinching line */
          if (d < dint1) { t->path = 5; break; }
          F = r3K * (d - d0);
          if (F > t->funp) { t->pprev = 4; t->path = 2; break; } /* back on the envelope */
        } else {
          const double d0 = t->dunm - t->funm / r3K;
          const double dint1 = (-FI - r3K * d0) / r43; /* meets the upper pinching line */
          if (d > dint1) { t->path = 7; break; }
          F = r3K * (d - d0);
          if (F < t->funm) { t->pprev = 4; t->path = 2; break; }
        }
        K = r3K;
        t->dold = d;
        goto found;
      }

      case 5: { /* lower pinching line F = -FI + r4 K0 d (negative forces) */
        const double dint4 = (-fu - FI + r2K * du) / r42;
        if (d <= dint4) { t->path = 3; t->pprev = 5; break; }
        if (t->pprev == 5 && d > t->dold) { t->path = 9; break; }
        if (t->yminus) {
          if (t->dmaxm != 0.0) t->sp = K0 * pow(dy / fabs(t->dmaxm), al);
        } else {
          t->sp = K0;
        }
        const double dint3 = (-FI - t->fmaxm + t->sp * t->dmaxm) / (t->sp - r4K);
        if (d >= -di2 || (t->yminus && d >= dint3)) {
          F = -FI + r4K * d;
          K = r4K;
          t->dold = d;
          t->pprev = 5;
          goto found;
        }
        if (!t->yminus) { t->pprev = 5; t->path = 1; break; }
        t->path = 6;
        break;
      }

      case 6: /* reloading line to (dmax-, Fmax-) with slope K_p */
        if (t->pprev == 6 && d > t->dold) { t->path = 11; break; }
        if (d < t->dmaxm) { t->path = 2; break; }
        F = t->fmaxm + t->sp * (d - t->dmaxm);
        K = t->sp;
        t->dold = d;
        t->pprev = 6;
        goto found;

      case 7: { /* upper pinching line F = FI + r4 K0 d (positive forces) */
        const double dint4 = (fu + FI - r2K * du) / r42;
        if (d >= dint4) { t->pprev = 7; t->path = 3; break; }
        if (t->pprev == 7 && d < t->dold) { t->path = 10; break; }
        if (t->yplus) {
          if (t->dmaxp != 0.0) t->sp = K0 * pow(dy / t->dmaxp, al);
        } else {
          t->sp = K0;
        }
        const double dint3 = (FI - t->fmaxp + t->sp * t->dmaxp) / (t->sp - r4K);
        if (d <= di2 || (t->yplus && d <= dint3)) {
          F = FI + r4K * d;
          K = r4K;
          t->dold = d;
          t->pprev = 7;
          goto found;
        }
        t->pprev = 7;
        t->path = t->yplus ? 8 : 1;
        break;
      }

      case 8: /* reloading line to (dmax+, Fmax+) with slope K_p */
        if (t->pprev == 8 && d < t->dold) { t->path = 12; break; }
        if (d > t->dmaxp) { t->path = 2; break; }
        F = t->fmaxp + t->sp * (d - t->dmaxp);
        K = t->sp;
        t->dold = d;
        t->pprev = 8;
        goto found;

      case 9: { /* reversal on the lower pinching line: r3 K0 towards the upper one */
        const double fold = -FI + r4K * t->dold, dlow = t->dold;
        const double dup = (fold - FI - r3K * t->dold) / r43;
        if (d <= dlow) { t->path = 5; t->pprev = 9; break; }
        if (d >= dup) { t->path = 7; t->pprev = 9; break; }
        F = fold + r3K * (d - dlow); /* the anchor dold is kept while on this path */
        K = r3K;
        goto found;
      }

      case 10: { /* reversal on the upper pinching line: r3 K0 towards the lower one */
        const double fold = FI + r4K * t->dold, dup = t->dold;
        const double dlow = (fold + FI - r3K * t->dold) / r43;
        if (d <= dlow) { t->path = 5; t->pprev = 10; break; }
        if (d >= dup) { t->path = 7; t->pprev = 10; break; }
        F = fold + r3K * (d - dup);
        K = r3K;
        goto found;
      }

      case 11: { /* unloading off reloading line 6 */
        if (t->dmaxm != 0.0) t->sp = K0 * pow(dy / fabs(t->dmaxm), al);
        const double dint3 = (-FI - t->fmaxm + t->sp * t->dmaxm) / (t->sp - r4K);
        if (t->pprev == 4 && d <= dint3) { t->path = 6; t->pprev = 11; break; }
        const double fold = t->fmaxm + t->sp * (t->dold - t->dmaxm), dlow = t->dold;
        const double dup = (fold - FI - r3K * dlow) / r43;
        if (d <= dlow) {
          t->path = (d <= t->dmaxm) ? 2 : 6;
          t->pprev = 11;
          break;
        }
        if (d >= dup) { t->path = 7; t->pprev = 11; break; }
        F = fold + r3K * (d - dlow);
        K = r3K;
        goto found;
      }

      case 12: { /* unloading off reloading line 8 */
        if (t->dmaxp != 0.0) t->sp = K0 * pow(dy / t->dmaxp, al);
        const double dint3 = (FI - t->fmaxp + t->sp * t->dmaxp) / (t->sp - r4K);
        if (t->pprev == 7 && d >= dint3) { t->path = 8; t->pprev = 12; break; }
        const double fold = t->fmaxp + t->sp * (t->dold - t->dmaxp), dup = t->dold;
        const double dlow = (fold + FI - r3K * dup) / r43;
        if (d <= dlow) { t->path = 5; t->pprev = 12; break; }
        if (d >= dup) { t->path = 8; t->pprev = 12; break; }
        F = fold + r3K * (d - dup);
        K = r3K;
        goto found;
      }

      case 13: { /* zero crossing while unloading from the negative envelope */
        const double d0 = t->dunm - t->funm / r3K;
        const double dint5 = (-FI - r3K * d0) / r43;
        t->pprev = 13;
        if (d >= dint5) { t->path = 7; break; }
        F = r3K * (d - d0);
        if (F < t->fmaxm) { t->path = 1; break; }
        K = r3K;
        t->dold = d;
        goto found;
      }

      case 14: { /* zero crossing while unloading from the positive envelope */
        const double d0 = t->dunp - t->funp / r3K;
        const double dint5 = (FI - r3K * d0) / r43;
        t->pprev = 14;
        if (d <= dint5) { t->path = 5; break; }
        F = r3K * (d - d0);
        if (F > t->fmaxp) { t->path = 1; break; }
        K = r3K;
        t->dold = d;
        goto found;
      }

      default:
        *t = *c;
        return RTHS_E_MODEL_ELEM_SOLVE;
    }
  }
  *t = *c; /* path search did not settle */
  return RTHS_E_MODEL_ELEM_SOLVE;

found:
  *f = F;
  *k = K;
  return RTHS_OK;
}
