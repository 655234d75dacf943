/* Seeded random fuzz driver of the generated controller (run under ASan + UBSan and
 * valgrind).
 *
 *   fuzz N_CALLS SEED
 *
 * Every call feeds measurements drawn from: plausible values, NaN, +-Inf, huge
 * (+-1e30, +-FLT_MAX), tiny (denormals, +-0) and random bit patterns. References are
 * plausible in most calls and bad in a few. Checks after every call: commands finite
 * and within [COMMAND_MIN, COMMAND_MAX], controller state finite. With plausible
 * references the generated step itself must satisfy this (no wrapper fallback).
 * Also re-initialises from random (sometimes bad) start values now and then.
 * Prints one summary line; exits 1 on the first violation.
 */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ctrl_alias.h"

static unsigned long long rng_state;

static unsigned long long next_u64(void) { /* xorshift64* */
  rng_state ^= rng_state >> 12;
  rng_state ^= rng_state << 25;
  rng_state ^= rng_state >> 27;
  return rng_state * 2685821657736338717ULL;
}

static double uniform(void) { return (double)(next_u64() >> 11) * (1.0 / 9007199254740992.0); }

static const double plausible_lo[CTRL_N_Y] = {0.0, -0.1e6, -0.1e6};
static const double plausible_hi[CTRL_N_Y] = {0.28, 23e6, 23e6};

static ctrl_real_t weird(void) {
  double v;
  unsigned long long bits;
  switch (next_u64() % 12) {
    case 0: return (ctrl_real_t)NAN;
    case 1: return (ctrl_real_t)INFINITY;
    case 2: return (ctrl_real_t)-INFINITY;
    case 3: return (ctrl_real_t)1e30;
    case 4: return (ctrl_real_t)-1e30;
    case 5: return (ctrl_real_t)FLT_MAX;
    case 6: return (ctrl_real_t)-FLT_MAX;
    case 7: return (ctrl_real_t)(FLT_MIN / 8.0);
    case 8: return (ctrl_real_t)-0.0;
    case 9: return (ctrl_real_t)1e-300;
    case 10:
      bits = next_u64();
      memcpy(&v, &bits, sizeof v);
      return (ctrl_real_t)(isfinite(v) && fabs(v) < 1e30 ? v : 1e20);
    default: return (ctrl_real_t)((uniform() - 0.5) * 1e9);
  }
}

static void draw_measurements(ctrl_real_t* y, int bad) {
  int k;
  for (k = 0; k < CTRL_N_Y; ++k) {
    y[k] = (ctrl_real_t)(plausible_lo[k] + uniform() * (plausible_hi[k] - plausible_lo[k]));
    if (bad && next_u64() % 2 == 0) y[k] = weird();
  }
}

static void draw_references(ctrl_real_t* r, int bad) {
  int k;
  for (k = 0; k < CTRL_N_R; ++k) {
    /* plausible: positions within the stroke, pressures within supply */
    r[k] = (ctrl_real_t)(k == 0 ? 0.02 + 0.24 * uniform() : 1e6 + 4e6 * uniform());
    if (bad && next_u64() % 2 == 0) r[k] = weird();
  }
}

static int finite_all(const ctrl_real_t* v, int n) {
  int k;
  for (k = 0; k < n; ++k) {
    if (!isfinite(v[k])) return 0;
  }
  return 1;
}

int main(int argc, char** argv) {
  static ctrl_state_t s;
  ctrl_real_t y[CTRL_N_Y], r[CTRL_N_R + 1], u[CTRL_N_U], diag[CTRL_N_DIAG + 1];
  long n, i, fallback_good_r = 0, fallback_bad_r = 0, bad_y_calls = 0, inits = 0;
  long init_rejected = 0;
  double umax = 0.0;
  int status, bad_r;
  if (argc != 3) {
    fprintf(stderr, "usage: %s N_CALLS SEED\n", argv[0]);
    return 2;
  }
  n = atol(argv[1]);
  rng_state = strtoull(argv[2], 0, 10) * 0x9E3779B97F4A7C15ULL + 1;
  draw_measurements(y, 0);
  draw_references(r, 0);
  if (ctrl_init(&s, &ctrl_default_params, y, r) != CTRL_STATUS_OK) {
    fprintf(stderr, "fuzz: init from plausible values failed\n");
    return 1;
  }
  for (i = 0; i < n; ++i) {
    int bad_y = next_u64() % 4 == 0;
    if (next_u64() % 5000 == 0) { /* re-initialise now and then, sometimes badly */
      int bad0 = next_u64() % 2 == 0;
      ctrl_real_t y0[CTRL_N_Y], r0[CTRL_N_R + 1];
      draw_measurements(y0, bad0);
      draw_references(r0, 0);
      status = ctrl_reset(&s, y0, r0);
      ++inits;
      if (status != CTRL_STATUS_OK) {
        ++init_rejected;
        draw_measurements(y0, 0);
        if (ctrl_reset(&s, y0, r0) != CTRL_STATUS_OK) {
          fprintf(stderr, "fuzz: re-init from plausible values failed\n");
          return 1;
        }
      }
    }
    if (bad_y || next_u64() % 2 == 0) draw_measurements(y, bad_y);
    bad_r = next_u64() % 64 == 0;
    if (bad_r || next_u64() % 16 == 0) draw_references(r, bad_r);
    bad_y_calls += bad_y;
    status = ctrl_step(&s, y, r, u, diag);
    if (status != CTRL_STATUS_OK && status != CTRL_STATUS_FALLBACK) {
      fprintf(stderr, "fuzz: call %ld: status %d\n", i, status);
      return 1;
    }
    if (!finite_all(u, CTRL_N_U) || !finite_all(s.xc, CTRL_N_XC)
        || u[0] < CTRL_COMMAND_MIN || u[0] > CTRL_COMMAND_MAX
        || u[1] < CTRL_COMMAND_MIN || u[1] > CTRL_COMMAND_MAX) {
      fprintf(stderr, "fuzz: call %ld: u = (%g, %g) or the state is not finite/in range\n",
              i, (double)u[0], (double)u[1]);
      return 1;
    }
    if (status == CTRL_STATUS_FALLBACK) {
      if (bad_r) ++fallback_bad_r; else ++fallback_good_r;
    }
    if (fabs((double)u[0]) > umax) umax = fabs((double)u[0]);
    if (fabs((double)u[1]) > umax) umax = fabs((double)u[1]);
  }
  printf("calls=%ld bad_measurement_calls=%ld fallbacks_good_reference=%ld "
         "fallbacks_bad_reference=%ld reinits=%ld reinit_rejected=%ld max_abs_u=%.17g\n",
         n, bad_y_calls, fallback_good_r, fallback_bad_r, inits, init_rejected, umax);
  return fallback_good_r == 0 ? 0 : 1;
}
