/* test_ctl_lti.c -- discrete LTI controller block and cascades (rths/lti.h): the RTHS
 * benchmark's sample controller (Tustin lead G_T + Tustin PI) against its analytic
 * discrete transfer functions, the Tustin frequency map, anti-windup, the spectral
 * radius against matrices of known spectrum, validation, zero heap. */
#include <stdlib.h>
#include <string.h>
#include "alloc_hook.h"
#include "testutil.h"
#include "rths/lti.h"
#include "rths/units.h"

#define DT (1.0 / 4096)
#define TOL_EXACT 1e-13   /* same formula in double: rounding only */
#define TOL_RHO 1e-10     /* QR eigenvalues of well-conditioned matrices */
#define TOL_FREQ 1e-10    /* steady-state sine projection over whole periods */

/* benchmark numbers (data README) */
#define B1 50.8316336
#define B0 8570.39734
#define A0 8570.39734
#define KP 2.0
#define KI 95.0

/* Tustin of the lead, derived: G(z) = (n0 z + n1)/(z + d1) with K = 2/dt */
static void lead_coeffs(double *n0, double *n1, double *d1) {
  const double K = 2.0 / DT;
  *n0 = (B1 * K + B0) / (K + A0);
  *n1 = (B0 - B1 * K) / (K + A0);
  *d1 = (A0 - K) / (K + A0);
}

static rths_ctl_lti_config lead_cfg(void) {
  rths_ctl_lti_casc_config cc;
  rths_ctl_lti_benchmark_sample(&cc, DT);
  return cc.stage[0].sys;
}

static rths_ctl_lti_config pi_cfg(void) {
  rths_ctl_lti_casc_config cc;
  rths_ctl_lti_benchmark_sample(&cc, DT);
  return cc.stage[1].sys;
}

/* The lead's derived numbers at dt = 1/4096 (K = 8192): n0 = 24.8054..., n1 = -23.7828...,
 * d1 = 0.02258..., DC gain (n0 + n1)/(1 + d1) = 1 exactly (b0 = a0). */
static void test_lead_numbers(void **st) {
  double n0, n1, d1;
  lead_coeffs(&n0, &n1, &d1);
  print_message("lead Tustin dt=1/4096: n0=%.12g n1=%.12g d1=%.12g\n", n0, n1, d1);
  assert_close(n0, (50.8316336 * 8192 + 8570.39734) / (8192 + 8570.39734), 1e-12);
  assert_close((n0 + n1) / (1 + d1), 1.0, 1e-14);
  /* the high-frequency gain at Nyquist (z = -1): (n1 - n0)/(d1 - 1) = b1 */
  assert_close((n1 - n0) / (d1 - 1.0), B1, 1e-9);
}

/* impulse response of the lead block = h[0] = n0, h[k] = (n1 - n0 d1)(-d1)^(k-1);
 * step response = partial sums, -> DC gain 1 */
static void test_lead_impulse_step(void **st) {
  double n0, n1, d1;
  lead_coeffs(&n0, &n1, &d1);
  rths_ctl_lti s;
  rths_ctl_lti_config c = lead_cfg();
  assert_ok(rths_ctl_lti_configure(&s, &c, NULL));
  assert_close(s.rho, fabs(d1), 1e-15);
  double hsum = 0.0, pw = 1.0;
  for (int k = 0; k < 40; ++k) {
    const double u = k == 0 ? 1.0 : 0.0;
    double y;
    rths_ctl_lti_step(&s, &u, &y);
    const double h = k == 0 ? n0 : (n1 - n0 * d1) * pw;
    if (k > 0) pw *= -d1;
    assert_close(y, h, TOL_EXACT * 30);
  }
  rths_ctl_lti_reset(&s);
  pw = 1.0;
  for (int k = 0; k < 40; ++k) {
    const double u = 1.0;
    double y;
    rths_ctl_lti_step(&s, &u, &y);
    hsum += k == 0 ? n0 : (n1 - n0 * d1) * pw;
    if (k > 0) pw *= -d1;
    assert_close(y, hsum, TOL_EXACT * 30);
  }
  assert_close(hsum, 1.0, 1e-13); /* pole at -0.0226: settled in a few ticks */
}

/* Tustin maps s = j (2/dt) tan(w dt/2): the block's steady-state sine response equals
 * G_T(j w_a) exactly, w_a the prewarped frequency.  16 Hz = 256 ticks per period. */
static void test_lead_frequency_map(void **st) {
  const double f = 16.0, w = 2 * RTHS_PI * f;
  const int P = 256, N0 = 4 * P, N = 8 * P;
  rths_ctl_lti s;
  rths_ctl_lti_config c = lead_cfg();
  assert_ok(rths_ctl_lti_configure(&s, &c, NULL));
  double re = 0, im = 0;
  for (int k = 0; k < N0 + N; ++k) {
    const double u = sin(w * k * DT);
    double y;
    rths_ctl_lti_step(&s, &u, &y);
    if (k >= N0) {
      re += y * sin(w * k * DT);
      im += y * cos(w * k * DT);
    }
  }
  re *= 2.0 / N;
  im *= 2.0 / N; /* y = re sin + im cos = |G| sin(wt + phi) */
  const double wa = (2.0 / DT) * tan(w * DT / 2);
  /* G(j wa) = (b0 + j b1 wa)/(a0 + j wa) */
  const double nr = B0, ni = B1 * wa, dr = A0, di = wa, den = dr * dr + di * di;
  const double gr = (nr * dr + ni * di) / den, gi = (ni * dr - nr * di) / den;
  print_message("lead at 16 Hz: |G| = %.9f (block %.9f), phase %.6f deg (block %.6f)\n",
                hypot(gr, gi), hypot(re, im), atan2(gi, gr) * 180 / RTHS_PI,
                atan2(im, re) * 180 / RTHS_PI);
  assert_close(re, gr, TOL_FREQ);
  assert_close(im, gi, TOL_FREQ);
}

/* PI: h[0] = Kp + Ki dt/2, h[k>0] = Ki dt; step: Kp + Ki dt (k + 1/2) */
static void test_pi_impulse_step(void **st) {
  rths_ctl_lti s;
  rths_ctl_lti_config c = pi_cfg();
  assert_ok(rths_ctl_lti_configure(&s, &c, NULL));
  assert_close(s.rho, 1.0, 1e-15);
  for (int k = 0; k < 100; ++k) {
    const double u[2] = {k == 0 ? 1.0 : 0.0, 0.0};
    double y;
    rths_ctl_lti_step(&s, u, &y);
    assert_close(y, k == 0 ? KP + KI * DT / 2 : KI * DT, TOL_EXACT);
  }
  rths_ctl_lti_reset(&s);
  for (int k = 0; k < 4096; ++k) {
    const double u[2] = {0.3, 0.1}; /* error 0.2 */
    double y;
    rths_ctl_lti_step(&s, u, &y);
    assert_close(y, 0.2 * (KP + KI * DT * (k + 0.5)), 1e-12);
  }
}

/* The whole released sample controller against an independent implementation of its
 * difference equations with the 18-bit +-3.8 converters: identical on every tick. */
static double q18(double v) {
  const double q = 1.0 / 262144.0;
  if (v > 3.8) v = 3.8;
  if (v < -3.8) v = -3.8;
  return q * round(v / q);
}

static void test_benchmark_cascade_exact(void **st) {
  double n0, n1, d1;
  lead_coeffs(&n0, &n1, &d1);
  rths_ctl_lti_casc_config cc;
  rths_ctl_lti_benchmark_sample(&cc, DT);
  static rths_ctl_lti_casc s;
  assert_ok(rths_ctl_lti_casc_configure(&s, &cc, NULL));
  assert_int_equal(s.n_out, 1);
  double xl = 0, xp = 0, maxdiff = 0, maxy = 0;
  const double Dp = KP + 0.5 * KI * DT, Cl = n1 - n0 * d1;
  for (int k = 0; k < 3 * 4096; ++k) {
    const double t = k * DT;
    const double xn = 0.02 * sin(2 * RTHS_PI * 1.3 * t) + 0.004 * sin(2 * RTHS_PI * 7.1 * t);
    const double xm = 0.019 * sin(2 * RTHS_PI * 1.3 * (t - 0.02)) + 1e-5 * sin(997.0 * t);
    const double ext[2] = {xn, xm};
    double y;
    rths_ctl_lti_casc_step(&s, ext, &y);
    /* reference, same operation order as a generic block */
    const double ul = q18(xn);
    const double yl = q18(0.0 + Cl * xl + n0 * ul);
    xl = 0.0 + (-d1) * xl + 1.0 * ul;
    const double r = q18(yl), m = q18(xm);
    const double yp = q18(0.0 + 1.0 * xp + Dp * r + (-Dp) * m);
    xp = 0.0 + 1.0 * xp + (KI * DT) * r + (-KI * DT) * m;
    maxdiff = fmax(maxdiff, fabs(y - yp));
    maxy = fmax(maxy, fabs(y));
  }
  print_message("benchmark cascade: max |y| = %.6g m, max diff vs reference = %.3g\n", maxy, maxdiff);
  assert_true(maxdiff == 0.0);
  assert_true(maxy > 0.01);
}

/* the converters: 18-bit quantization step and the +-3.8 saturation */
static void test_converter(void **st) {
  const rths_ctl_lti_conv c = {1, ldexp(1.0, -18), -3.8, 3.8};
  assert_close(rths_ctl_lti_conv_apply(&c, 10.0), 3.8 - fmod(3.8, ldexp(1.0, -18)) +
                   (fmod(3.8, ldexp(1.0, -18)) >= ldexp(1.0, -19) ? ldexp(1.0, -18) : 0), 0);
  assert_close(rths_ctl_lti_conv_apply(&c, 1.4e-6), 0.0, 0);          /* < q/2 */
  assert_close(rths_ctl_lti_conv_apply(&c, 2.0e-6), ldexp(1.0, -18), 0); /* > q/2 */
  const rths_ctl_lti_conv off = {0, 0, 0, 0};
  assert_close(rths_ctl_lti_conv_apply(&off, 17.25), 17.25, 0);
}

/* Anti-windup.  PI with |y| <= 1, error +1 held for N ticks then -1.
 * Without anti-windup the integral state grows by Ki dt per tick: after N ticks
 * x = N Ki dt, and the output stays at the limit while x - D > -1... i.e. for about
 * (x_N - 1 + D)/(Ki dt) ticks after the reversal (derived).  With Hanus anti-windup the
 * state tends to ys - D u while saturated: x -> 1 - D (bounded, |x| <= |1 - D|), and the output leaves
 * the limit on the first tick after the reversal. */
static void test_antiwindup_pi(void **st) {
  const int N = 4096;
  rths_ctl_lti_config c = pi_cfg();
  c.nu = 1; /* on the error alone (Hanus needs nu = ny) */
  c.saturate = 1;
  c.y_min[0] = -1.0;
  c.y_max[0] = 1.0;
  const double D = c.D[0], g = KI * DT;
  for (int aw = 0; aw <= 1; ++aw) {
    c.aw = aw ? RTHS_CTL_LTI_AW_HANUS : RTHS_CTL_LTI_AW_NONE;
    rths_ctl_lti s;
    assert_ok(rths_ctl_lti_configure(&s, &c, NULL));
    if (aw) assert_close(s.rho_aw, fabs(1.0 - g / D), 1e-15);
    double y;
    double umax = 0;
    for (int k = 0; k < N; ++k) {
      const double u[2] = {1.0, 0.0};
      assert_int_equal(rths_ctl_lti_step(&s, u, &y), 1);
      assert_close(y, 1.0, 0);
      umax = fmax(umax, fabs(s.x[0]));
    }
    if (!aw) {
      assert_close(s.x[0], N * g, 1e-9); /* wound up: 95 */
    } else {
      assert_true(umax <= 1.0 + 1e-12); /* bounded: monotone towards ys */
      assert_close(s.x[0], 1.0, 1e-9);
    }
    /* reversal: count ticks still at the upper limit */
    int stuck = 0;
    for (int k = 0; k < 2 * N; ++k) {
      const double u[2] = {-1.0, 0.0};
      rths_ctl_lti_step(&s, u, &y);
      if (y >= 1.0) ++stuck; else break;
    }
    if (!aw) {
      /* y_k = x - D with x = N g - k g: at the limit while N g - k g - D >= 1 */
      const int expect = (int)floor((N * g - D - 1.0) / g) + 1;
      print_message("anti-windup off: %d ticks stuck at the limit after the reversal (derived %d)\n",
                    stuck, expect);
      assert_true(abs(stuck - expect) <= 1);
    } else {
      const double y1 = fmax(-1.0, 1.0 - D);
      print_message("anti-windup hanus: %d ticks stuck, first output %.6f (derived max(-1, 1 - D) = %.6f)\n",
                    stuck, y, y1);
      assert_int_equal(stuck, 0);
      assert_close(y, y1, 1e-9);
    }
  }
}

/* back-calculation with a gain that does not stabilize A - L C is refused; a good one
 * is exactly linear inside the limits */
static void test_antiwindup_backcalc(void **st) {
  rths_ctl_lti_config c = pi_cfg();
  c.saturate = 1;
  c.y_min[0] = -1.0;
  c.y_max[0] = 1.0;
  c.aw = RTHS_CTL_LTI_AW_BACKCALC;
  c.L[0] = 2.5; /* A - L C = -1.5 */
  rths_ctl_lti s;
  const char *why = NULL;
  assert_int_equal(rths_ctl_lti_configure(&s, &c, &why), RTHS_E_CTL_LTI_AW);
  assert_string_equal(why, "L (rho(A - L C) >= 1)");
  c.L[0] = 0.5;
  assert_ok(rths_ctl_lti_configure(&s, &c, NULL));
  assert_close(s.rho_aw, 0.5, 1e-15);
  for (int k = 0; k < 100; ++k) { /* inside the limits: the plain PI */
    const double u[2] = {1e-3, 0.0};
    double y;
    assert_int_equal(rths_ctl_lti_step(&s, u, &y), 0);
    assert_close(y, 1e-3 * (KP + KI * DT * (k + 0.5)), 1e-15);
  }
}

/* ---- spectral radius ---------------------------------------------------------------- */

/* A = T L T^-1 with T = I + a b^T (Sherman-Morrison inverse), L block diagonal of
 * r (cos t, -sin t; sin t, cos t) blocks and real entries: rho known. */
static void similar(uint32_t n, const double *Lm, double *A) {
  double a[16], b[16], Tm[256], Ti[256], W[256];
  for (uint32_t i = 0; i < n; ++i) {
    a[i] = 0.3 + 0.1 * sin(1.7 * i);
    b[i] = 0.2 * cos(0.9 * i) - 0.05;
  }
  double bta = 0;
  for (uint32_t i = 0; i < n; ++i) bta += b[i] * a[i];
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t j = 0; j < n; ++j) {
      Tm[i + j * n] = (i == j) + a[i] * b[j];
      Ti[i + j * n] = (i == j) - a[i] * b[j] / (1 + bta);
    }
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t j = 0; j < n; ++j) {
      double v = 0;
      for (uint32_t k = 0; k < n; ++k) v += Tm[i + k * n] * Lm[k + j * n];
      W[i + j * n] = v;
    }
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t j = 0; j < n; ++j) {
      double v = 0;
      for (uint32_t k = 0; k < n; ++k) v += W[i + k * n] * Ti[k + j * n];
      A[i + j * n] = v;
    }
}

static void test_spectral_radius(void **st) {
  for (uint32_t n = 1; n <= 16; ++n) {
    double Lm[256] = {0}, A[256];
    double rho = 0;
    uint32_t i = 0;
    for (; i + 1 < n; i += 2) { /* complex pairs */
      const double r = 0.2 + 0.05 * i, t = 0.3 + 0.4 * i;
      Lm[i + i * n] = r * cos(t);
      Lm[i + (i + 1) * n] = -r * sin(t);
      Lm[i + 1 + i * n] = r * sin(t);
      Lm[i + 1 + (i + 1) * n] = r * cos(t);
      rho = fmax(rho, r);
    }
    if (i < n) {
      Lm[i + i * n] = -0.97;
      rho = fmax(rho, 0.97);
    }
    similar(n, Lm, A);
    double got;
    assert_ok(rths_ctl_lti_spectral_radius(n, A, &got));
    assert_close(got, rho, TOL_RHO);
  }
  /* companion matrix of (z - 0.5)(z + 0.9)(z^2 - 1.2 z + 0.85): rho = 0.9220 (sqrt .85) */
  /* (z^2 + 0.4 z - 0.45)(z^2 - 1.2 z + 0.85) = z^4 + c3 z^3 + c2 z^2 + c1 z + c0 */
  const double c3 = 0.4 - 1.2, c2 = 0.85 - 0.48 - 0.45, c1 = 0.4 * 0.85 + 0.45 * 1.2,
               c0 = -0.45 * 0.85;
  const double Ac[16] = {0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, -c0, -c1, -c2, -c3};
  double got;
  assert_ok(rths_ctl_lti_spectral_radius(4, Ac, &got));
  assert_close(got, sqrt(0.85), TOL_RHO);
  /* a 6x6 Jordan block at 0.8 (defective): rho = 0.8 to about eps^(1/6) */
  double J[36] = {0};
  for (int k = 0; k < 6; ++k) {
    J[k + k * 6] = 0.8;
    if (k < 5) J[k + (k + 1) * 6] = 1.0;
  }
  assert_ok(rths_ctl_lti_spectral_radius(6, J, &got));
  assert_close(got, 0.8, 1e-2);
  /* the zero matrix and 0 x 0 */
  double Z[4] = {0};
  assert_ok(rths_ctl_lti_spectral_radius(2, Z, &got));
  assert_close(got, 0.0, 0);
  assert_ok(rths_ctl_lti_spectral_radius(0, Z, &got));
  assert_int_equal(rths_ctl_lti_spectral_radius(17, Z, &got), RTHS_E_CAPACITY);
}

/* ---- MIMO at capacity: impulse response h[k] = C A^(k-1) B --------------------------- */

static void mimo16(rths_ctl_lti_config *c) {
  memset(c, 0, sizeof *c);
  c->nx = 16;
  c->nu = 4;
  c->ny = 4;
  double Lm[256] = {0};
  for (uint32_t i = 0; i < 16; i += 2) {
    const double r = 0.5 + 0.03 * i, t = 0.1 + 0.2 * i;
    Lm[i + i * 16] = r * cos(t);
    Lm[i + (i + 1) * 16] = -r * sin(t);
    Lm[i + 1 + i * 16] = r * sin(t);
    Lm[i + 1 + (i + 1) * 16] = r * cos(t);
  }
  similar(16, Lm, c->A);
  for (uint32_t k = 0; k < 64; ++k) {
    c->B[k] = sin(0.37 * k + 0.1);
    c->C[k] = cos(0.23 * k + 0.4);
  }
  for (uint32_t k = 0; k < 16; ++k) c->D[k] = 0.1 * (k % 5) - 0.2;
  c->rho_max = 1.0 - 1e-9;
}

static void test_mimo_impulse(void **st) {
  rths_ctl_lti_config c;
  mimo16(&c);
  static rths_ctl_lti s;
  assert_ok(rths_ctl_lti_configure(&s, &c, NULL));
  assert_close(s.rho, 0.5 + 0.03 * 14, TOL_RHO);
  for (uint32_t j = 0; j < 4; ++j) { /* input channel j */
    rths_ctl_lti_reset(&s);
    double v[16]; /* A^(k-1) B e_j */
    for (uint32_t i = 0; i < 16; ++i) v[i] = c.B[i + j * 16];
    for (int k = 0; k < 60; ++k) {
      double u[4] = {0, 0, 0, 0}, y[4];
      if (k == 0) u[j] = 1.0;
      rths_ctl_lti_step(&s, u, y);
      for (uint32_t o = 0; o < 4; ++o) {
        double h;
        if (k == 0) {
          h = c.D[o + j * 4];
        } else {
          h = 0;
          for (uint32_t i = 0; i < 16; ++i) h += c.C[o + i * 4] * v[i];
        }
        assert_close(y[o], h, 1e-12);
      }
      if (k > 0) {
        double w[16];
        for (uint32_t i = 0; i < 16; ++i) {
          w[i] = 0;
          for (uint32_t m = 0; m < 16; ++m) w[i] += c.A[i + m * 16] * v[m];
        }
        memcpy(v, w, sizeof v);
      }
    }
  }
}

/* ---- validation ----------------------------------------------------------------------- */

static void test_validation(void **st) {
  rths_ctl_lti s;
  rths_ctl_lti_config good = lead_cfg();
  assert_ok(rths_ctl_lti_configure(&s, &good, NULL));
  const double u = 0.5;
  double y;
  rths_ctl_lti_step(&s, &u, &y);
  rths_ctl_lti before;
  memcpy(&before, &s, sizeof s);
  const char *why;
  rths_ctl_lti_config c;
  c = good; c.nx = 17;
  assert_int_equal(rths_ctl_lti_configure(&s, &c, &why), RTHS_E_CAPACITY);
  assert_string_equal(why, "nx");
  c = good; c.nu = 0;
  assert_int_equal(rths_ctl_lti_configure(&s, &c, &why), RTHS_E_SIZE);
  assert_string_equal(why, "nu");
  c = good; c.B[0] = NAN;
  assert_int_equal(rths_ctl_lti_configure(&s, &c, &why), RTHS_E_NONFINITE);
  assert_string_equal(why, "B");
  c = good; c.saturate = 1; c.y_min[0] = 1; c.y_max[0] = 1;
  assert_int_equal(rths_ctl_lti_configure(&s, &c, &why), RTHS_E_CTL_PARAM);
  assert_string_equal(why, "y_min/y_max");
  c = good; c.A[0] = 1.5; /* unstable lead pole */
  assert_int_equal(rths_ctl_lti_configure(&s, &c, &why), RTHS_E_CTL_UNSTABLE);
  assert_string_equal(why, "A (spectral radius)");
  c.rho_max = 0.0; /* report only */
  assert_ok(rths_ctl_lti_configure(&before.cfg.nx ? &s : &s, &c, NULL));
  assert_close(s.rho, 1.5, 0);
  memcpy(&s, &before, sizeof s);
  c = good; c.aw = (rths_ctl_lti_aw)7;
  assert_int_equal(rths_ctl_lti_configure(&s, &c, &why), RTHS_E_CTL_PARAM);
  assert_string_equal(why, "aw");
  c = pi_cfg(); c.aw = RTHS_CTL_LTI_AW_HANUS; /* nu = 2, ny = 1 */
  assert_int_equal(rths_ctl_lti_configure(&s, &c, &why), RTHS_E_CTL_PARAM);
  assert_string_equal(why, "aw (hanus needs nu = ny)");
  assert_memory_equal(&s, &before, sizeof s); /* nothing changed by the rejections */
  /* a non-finite input holds the previous output and leaves the state */
  const double nan = NAN;
  rths_ctl_lti_step(&s, &nan, &y);
  assert_close(y, before.y_last[0], 0);
  assert_int_equal(s.n_nonfinite, 1);
  assert_close(s.x[0], before.x[0], 0);
  /* steady start: the lead with a constant input outputs it (DC gain 1) from tick 0 */
  const double u0 = 0.0123;
  assert_ok(rths_ctl_lti_reset_steady(&s, &u0));
  rths_ctl_lti_step(&s, &u0, &y);
  assert_close(y, u0, 1e-15);
}

static void test_cascade_validation(void **st) {
  rths_ctl_lti_casc_config cc;
  rths_ctl_lti_benchmark_sample(&cc, DT);
  static rths_ctl_lti_casc s, before;
  assert_ok(rths_ctl_lti_casc_configure(&s, &cc, NULL));
  memcpy(&before, &s, sizeof s);
  const char *why;
  rths_ctl_lti_casc_config c = cc;
  c.stage[1].src[0] = 3; /* beyond stage 0's single output */
  assert_int_equal(rths_ctl_lti_casc_configure(&s, &c, &why), RTHS_E_CTL_PARAM);
  assert_string_equal(why, "stage[1].src");
  c = cc;
  c.stage[0].src[0] = 2; /* stage 0 reading its own output */
  assert_int_equal(rths_ctl_lti_casc_configure(&s, &c, &why), RTHS_E_CTL_PARAM);
  assert_string_equal(why, "stage[0].src");
  c = cc;
  c.stage[1].dac.lo = 5.0;
  assert_int_equal(rths_ctl_lti_casc_configure(&s, &c, &why), RTHS_E_CTL_PARAM);
  assert_string_equal(why, "stage[1].dac");
  c = cc;
  c.stage[1].sys.D[1] = INFINITY;
  assert_int_equal(rths_ctl_lti_casc_configure(&s, &c, &why), RTHS_E_NONFINITE);
  assert_string_equal(why, "stage[1].D");
  c = cc;
  c.n_stages = RTHS_LTI_MAX_STAGES + 1;
  assert_int_equal(rths_ctl_lti_casc_configure(&s, &c, &why), RTHS_E_CAPACITY);
  assert_memory_equal(&s, &before, sizeof s);
  /* the D/A saturation became the stage's output limit */
  assert_close(s.blk[1].hi[0], 3.8, 0);
  assert_close(s.blk[1].lo[0], -3.8, 0);
}

/* no heap in the tick: 1e5 cascade ticks and 1e5 ticks of a 16-state MIMO block */
static void test_no_heap(void **st) {
  rths_ctl_lti_casc_config cc;
  rths_ctl_lti_benchmark_sample(&cc, DT);
  static rths_ctl_lti_casc s;
  static rths_ctl_lti b;
  rths_ctl_lti_config c;
  mimo16(&c);
  assert_ok(rths_ctl_lti_casc_configure(&s, &cc, NULL));
  assert_ok(rths_ctl_lti_configure(&b, &c, NULL));
  alloc_hook_start();
  double acc = 0;
  for (int k = 0; k < 100000; ++k) {
    const double ext[2] = {0.01 * sin(k * 0.003), 0.0099 * sin(k * 0.003 - 0.05)};
    double y, u4[4] = {sin(k * 0.01), 0, cos(k * 0.02), 0.1}, y4[4];
    rths_ctl_lti_casc_step(&s, ext, &y);
    rths_ctl_lti_step(&b, u4, y4);
    acc += y + y4[0];
  }
  const size_t calls = alloc_hook_stop();
  if (alloc_hook_available()) assert_int_equal(calls, 0); /* not under ASan */
  assert_true(isfinite(acc));
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_lead_numbers),       cmocka_unit_test(test_lead_impulse_step),
      cmocka_unit_test(test_lead_frequency_map), cmocka_unit_test(test_pi_impulse_step),
      cmocka_unit_test(test_benchmark_cascade_exact), cmocka_unit_test(test_converter),
      cmocka_unit_test(test_antiwindup_pi),      cmocka_unit_test(test_antiwindup_backcalc),
      cmocka_unit_test(test_spectral_radius),    cmocka_unit_test(test_mimo_impulse),
      cmocka_unit_test(test_validation),         cmocka_unit_test(test_cascade_validation),
      cmocka_unit_test(test_no_heap),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
