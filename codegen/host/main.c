/* Host example: replay a CSV of measurements through the generated controller.
 *
 *   replay input.csv > output.csv
 *
 * input.csv: a header line, then one row per sample: x_L [m], p1 [Pa], p2 [Pa], then the
 * CTRL_N_R references (the order of the controller's reference names). The controller
 * is initialised from the first row with the default parameters.
 * output.csv: k,status,u1,u2,<diagnostics...>, full precision (%.17g).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ctrl_alias.h"

#define MAX_LINE 8192

static int parse_row(char* line, ctrl_real_t* values, int n) {
  char* p = line;
  int k;
  for (k = 0; k < n; ++k) {
    char* end;
    double v = strtod(p, &end);
    if (end == p) return 0;
    values[k] = (ctrl_real_t)v;
    p = end;
    while (*p == ' ' || *p == '\t') ++p;
    if (k < n - 1) {
      if (*p != ',') return 0;
      ++p;
    }
  }
  return 1;
}

int main(int argc, char** argv) {
  static ctrl_state_t state; /* static: no heap, not on the stack */
  char line[MAX_LINE];
  ctrl_real_t row[CTRL_N_Y + CTRL_N_R + 1];
  ctrl_real_t u[CTRL_N_U], diag[CTRL_N_DIAG + 1];
  FILE* in;
  long k = 0;
  int status, d;
  if (argc != 2) {
    fprintf(stderr, "usage: %s input.csv > output.csv\n", argv[0]);
    return 2;
  }
  in = fopen(argv[1], "r");
  if (!in) {
    fprintf(stderr, "%s: cannot open %s\n", argv[0], argv[1]);
    return 2;
  }
  if (!fgets(line, MAX_LINE, in)) {
    fprintf(stderr, "%s: %s is empty\n", argv[0], argv[1]);
    fclose(in);
    return 2;
  }
  printf("k,status,u1,u2");
  for (d = 0; d < CTRL_N_DIAG; ++d) printf(",diag%d", d);
  printf("\n");
  while (fgets(line, MAX_LINE, in)) {
    if (line[0] == '\n' || line[0] == '\0') continue;
    if (!parse_row(line, row, CTRL_N_Y + CTRL_N_R)) {
      fprintf(stderr, "%s: %s: row %ld: expected %d numbers\n", argv[0], argv[1], k + 1,
              CTRL_N_Y + CTRL_N_R);
      fclose(in);
      return 2;
    }
    if (k == 0) {
      status = ctrl_init(&state, &ctrl_default_params, row, row + CTRL_N_Y);
      if (status != CTRL_STATUS_OK) {
        fprintf(stderr, "%s: init failed with status %d\n", argv[0], status);
        fclose(in);
        return 1;
      }
    }
    status = ctrl_step(&state, row, row + CTRL_N_Y, u, diag);
    printf("%ld,%d,%.17g,%.17g", k, status, (double)u[0], (double)u[1]);
    for (d = 0; d < CTRL_N_DIAG; ++d) printf(",%.17g", (double)diag[d]);
    printf("\n");
    ++k;
  }
  fclose(in);
  return 0;
}
