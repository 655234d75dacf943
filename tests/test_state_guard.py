"""The controllers' last-resort state guard: the step Function and the C export's P_step
(which runs the step without the guard and applies it with a fast path) agree, on the
fault path too (non-finite states given to the step)."""

from __future__ import annotations

import ctypes
import shutil

import numpy as np
import pytest

from smehs_sym import codegen as cg
from smehs_sym.codegen.lean import LEAN_VARIANTS

needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")

RTOL = 1e-12
"""C (double) vs the CasADi step, relative to the entry's scale."""


@pytest.fixture(scope="module")
def leanest():
    return LEAN_VARIANTS[-1].controller()


def _start(c):
    y0 = np.array([0.15, 8e6, 2.5e6])
    r0 = np.array([0.15, 2.5e6])
    xc0 = np.array(c.init(y0, r0, c.parameters)).ravel()
    return y0, r0, xc0


def _guard(raw: np.ndarray, xc: np.ndarray) -> np.ndarray:
    """The guard's rule, transcribed independently: non-finite -> xc, else 0."""
    fallback = np.where(np.isfinite(xc), xc, 0.0)
    return np.where(np.isfinite(raw), raw, fallback)


def _bad_states(xc0: np.ndarray) -> list[np.ndarray]:
    """Start states with one or several entries NaN/±Inf/huge (the sum overflows)."""
    cases = []
    for k, bad in ((0, np.nan), (5, np.inf), (11, -np.inf), (21, np.nan)):
        xc = xc0.copy()
        xc[k] = bad
        cases.append(xc)
    xc = xc0.copy()
    xc[[1, 2, 14]] = (np.inf, np.nan, -np.inf)
    cases.append(xc)
    xc = xc0.copy()
    xc[[1, 2]] = 1.7e308  # finite, but the sum overflows: the per-entry path, no change
    cases.append(xc)
    return cases


def test_step_is_the_guarded_unguarded_step(leanest):
    c = leanest
    y0, r0, xc0 = _start(c)
    for xc in [xc0, *_bad_states(xc0)]:
        u, nxt, d = (np.array(v).ravel() for v in c.step(xc, y0, r0, c.parameters))
        ug, raw, dg = (np.array(v).ravel() for v in c.unguarded_step(xc, y0, r0,
                                                                         c.parameters))
        assert np.all(np.isfinite(nxt))
        np.testing.assert_array_equal(nxt, _guard(raw, xc))
        np.testing.assert_array_equal(u, ug)
        np.testing.assert_array_equal(d, dg)
    # the fault path is exercised: some raw update is not finite in these cases
    assert any(not np.all(np.isfinite(np.array(c.unguarded_step(
        xc, y0, r0, c.parameters)[1]))) for xc in _bad_states(xc0))


@needs_gcc
@pytest.mark.toolchain
def test_c_step_applies_the_same_guard(leanest, tmp_path):
    c = leanest
    gen = cg.generate_c(c, tmp_path / "gen", prefix="sg")
    lib = ctypes.CDLL(str(cg.build_shared_library(gen, tmp_path / "libsg.so",
                                                  sources=gen.controller_sources)))
    sizes = (ctypes.c_long * 7)()
    lib.sg_work_sizes(sizes)
    state = ctypes.create_string_buffer(int(sizes[5]))
    params = ctypes.c_char.in_dll(lib, "sg_default_params")
    dbl = ctypes.c_double
    y0, r0, xc0 = _start(c)
    n = len(c.state_names)
    guarded = 0
    for xc in [xc0, *_bad_states(xc0)]:
        assert lib.sg_init(state, ctypes.byref(params), (dbl * 3)(*y0), (dbl * 2)(*r0)) == 0
        (dbl * n).from_buffer(state)[:] = list(xc)  # xc is the struct's first member
        u = (dbl * 2)()
        d = (dbl * len(c.diagnostic_names))()
        status = lib.sg_step(state, (dbl * 3)(*y0), (dbl * 2)(*r0), u, d)
        ref_u, ref_x, ref_d = (np.array(v).ravel() for v in c.step(xc, y0, r0, c.parameters))
        got_x = np.array((dbl * n).from_buffer(state)[:])
        if np.all(np.isfinite(ref_u)) and np.all(np.abs(ref_u) <= 1.0):
            assert status == 0
            guarded += not np.all(np.isfinite(xc))
            scale = np.maximum(np.abs(ref_x), 1.0)
            assert np.all(np.abs(got_x - ref_x) <= RTOL * scale)
            assert np.all(np.abs(np.array(u[:]) - ref_u) <= RTOL)
            fin = np.isfinite(ref_d)
            np.testing.assert_array_equal(np.isfinite(np.array(d[:])), fin)
            assert np.all(np.abs(np.array(d[:])[fin] - ref_d[fin])
                          <= RTOL * np.maximum(np.abs(ref_d[fin]), 1.0))
        else:  # the wrapper's second line: previous state kept, safe command
            assert status == 1
            np.testing.assert_array_equal(got_x, xc)
            np.testing.assert_array_equal(np.array(u[:]), [0.0, 0.0])
    assert guarded >= 3  # non-finite states through P_step's guard, not its fallback
    # diag may be NULL (the generated step then writes no diagnostics): same u and state
    runs = []
    for diag in ((dbl * len(c.diagnostic_names))(), None):
        assert lib.sg_init(state, ctypes.byref(params), (dbl * 3)(*y0), (dbl * 2)(*r0)) == 0
        u = (dbl * 2)()
        assert lib.sg_step(state, (dbl * 3)(*y0), (dbl * 2)(*r0), u, diag) == 0
        runs.append((list(u), list((dbl * n).from_buffer(state))))
    assert runs[0] == runs[1]
