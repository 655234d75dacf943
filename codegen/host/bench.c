/* Timing driver of the generated controller's step (host, e.g. -O2).
 *
 *   bench N_STEPS
 *
 * Runs N_STEPS calls on slowly varying plausible measurements and prints
 * "steps=N ns_per_step=T checksum=C". Also the program that
 * smehs_sym.codegen.count_instructions_per_step runs under callgrind.
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "ctrl_alias.h"

int main(int argc, char** argv) {
  static ctrl_state_t s;
  ctrl_real_t y[CTRL_N_Y] = {(ctrl_real_t)0.14, (ctrl_real_t)17.7e6, (ctrl_real_t)2.5e6};
  ctrl_real_t r[CTRL_N_R + 1];
  ctrl_real_t u[CTRL_N_U], diag[CTRL_N_DIAG + 1];
  struct timespec t0, t1;
  double checksum = 0.0, ns;
  long n, i;
  int k;
  if (argc != 2) {
    fprintf(stderr, "usage: %s N_STEPS\n", argv[0]);
    return 2;
  }
  n = atol(argv[1]);
  for (k = 0; k < CTRL_N_R; ++k) r[k] = (ctrl_real_t)(k == 0 ? 0.14 : 2.5e6);
  if (ctrl_init(&s, &ctrl_default_params, y, r) != CTRL_STATUS_OK) return 1;
  clock_gettime(CLOCK_MONOTONIC, &t0);
  for (i = 0; i < n; ++i) {
    y[0] = (ctrl_real_t)(0.14 + 1e-4 * (double)(i % 100));
    if (ctrl_step(&s, y, r, u, diag) != CTRL_STATUS_OK) return 1;
    checksum += (double)u[0] + (double)u[1];
  }
  clock_gettime(CLOCK_MONOTONIC, &t1);
  ns = ((double)(t1.tv_sec - t0.tv_sec) * 1e9 + (double)(t1.tv_nsec - t0.tv_nsec))
       / (double)(n > 0 ? n : 1);
  printf("steps=%ld ns_per_step=%.1f checksum=%.17g\n", n, ns, checksum);
  return 0;
}
