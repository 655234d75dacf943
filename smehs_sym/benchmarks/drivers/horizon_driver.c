/* smehs_sym/benchmarks: a compiled closed-loop horizon (smehs_sym.loop.native_loop) called
   on recorded inputs, for callgrind. argv: library, inputs file, samples, the six input
   sizes, the four output sizes, calls. */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>

typedef int (*horizon_fn)(const double*, const double*, const double*, const double*,
                          const double*, const double*, double*, double*, double*,
                          double*, long long);

int main(int argc, char** argv) {
  void* lib;
  horizon_fn f;
  FILE* fp;
  double* in[6];
  double* out[4];
  long size[10];
  long long n;
  int i, calls, status = 0;
  if (argc != 15) {
    fprintf(stderr, "usage: %s LIB INPUTS N S0..S5 O0..O3 CALLS\n", argv[0]);
    return 2;
  }
  lib = dlopen(argv[1], RTLD_NOW);
  if (!lib) {
    fprintf(stderr, "%s\n", dlerror());
    return 2;
  }
  *(void**)(&f) = dlsym(lib, "smehs_horizon"); /* POSIX: no object-to-function cast */
  if (!f) return 2;
  n = atoll(argv[3]);
  for (i = 0; i < 10; ++i) size[i] = atol(argv[4 + i]);
  fp = fopen(argv[2], "rb");
  if (!fp) return 2;
  for (i = 0; i < 6; ++i) {
    in[i] = malloc(sizeof(double) * (size_t)(size[i] > 0 ? size[i] : 1));
    if (!in[i] || fread(in[i], sizeof(double), (size_t)size[i], fp) != (size_t)size[i])
      return 2;
  }
  fclose(fp);
  for (i = 0; i < 4; ++i) {
    out[i] = malloc(sizeof(double) * (size_t)(size[6 + i] > 0 ? size[6 + i] : 1));
    if (!out[i]) return 2;
  }
  calls = atoi(argv[14]);
  for (i = 0; i < calls; ++i)
    status |= f(in[0], in[1], in[2], in[3], in[4], in[5], out[0], out[1], out[2], out[3], n);
  fprintf(stderr, "status %d\n", status);
  return status != 0;
}
