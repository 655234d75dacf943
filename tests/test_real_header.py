"""The generated P_real.h: fmin/fmax as comparison macros give libm's results."""

from __future__ import annotations

import shutil
import subprocess

import pytest

from smehs_sym import codegen as cg
from smehs_sym.codegen.generate import real_header_text

needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")

_PROGRAM = r"""
#include "t_real.h"
#include <stdio.h>
#include <string.h>
/* libm's functions, called past the macros */
static T lib_max(T x, T y) { return (fmax)(x, y); }
static T lib_min(T x, T y) { return (fmin)(x, y); }
int main(void) {
  const T v[] = {0, -0.0, 1, -1, 2.5, 1e30, -1e30, INFINITY, -INFINITY, NAN, 1e-40};
  int n = (int)(sizeof v / sizeof v[0]), i, j, bad = 0;
  for (i = 0; i < n; ++i) for (j = 0; j < n; ++j) {
    T a = fmax(v[i], v[j]), b = lib_max(v[i], v[j]);
    T c = fmin(v[i], v[j]), d = lib_min(v[i], v[j]);
    if (!(a == b || (isnan(a) && isnan(b))) || !(c == d || (isnan(c) && isnan(d)))) {
      printf("%g %g: max %g/%g min %g/%g\n", (double)v[i], (double)v[j], (double)a,
             (double)b, (double)c, (double)d);
      bad++;
    }
  }
  return bad != 0;
}
"""


def test_header_defines_the_macros_in_both_precisions():
    for precision in cg.PRECISIONS:
        text = real_header_text("t", precision)
        assert "#define fmax(x, y)" in text and "#define fmin(x, y)" in text
        assert "fmaxf" not in text and "fminf" not in text


@needs_gcc
@pytest.mark.toolchain
@pytest.mark.parametrize("precision", cg.PRECISIONS)
def test_min_max_macros_equal_libm(tmp_path, precision):
    (tmp_path / "t_real.h").write_text(real_header_text("t", precision), encoding="utf-8")
    (tmp_path / "t.c").write_text(f"#define T {precision}\n" + _PROGRAM, encoding="utf-8")
    exe = tmp_path / "t"
    subprocess.run(["gcc", "-std=c99", "-O2", "-Wall", "-Werror", "-I", str(tmp_path),
                    str(tmp_path / "t.c"), "-o", str(exe), "-lm"], check=True, timeout=60)
    run = subprocess.run([str(exe)], capture_output=True, text=True, timeout=30)
    assert run.returncode == 0, run.stdout
