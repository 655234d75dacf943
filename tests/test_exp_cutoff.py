"""exp_of_negative: the plant's softplus and Stribeck Gaussian without libm's underflow
path give the numbers of the plain formulas (bit for bit outside a band of arguments where
those are below 1e-304)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from smehs_sym.plant import blocks


def _plain_softplus(z: ca.SX) -> ca.SX:  # independent transcription of the formula
    return ca.fmax(z, 0) + ca.log1p(ca.exp(-ca.fabs(z)))


def test_softplus_is_the_plain_formula_bit_for_bit():
    z = ca.SX.sym("z")
    new = ca.Function("new", [z], [blocks.softplus(z)])
    old = ca.Function("old", [z], [_plain_softplus(z)])
    grid = np.concatenate([np.linspace(-6000, 6000, 24001), np.linspace(-40, 40, 8001),
                           -np.logspace(-12, 4, 400), np.logspace(-12, 4, 400)])
    band = (np.abs(grid) >= blocks.EXP_CUTOFF) & (np.abs(grid) < 745.2)
    a = np.array(new(grid.reshape(1, -1))).ravel()
    b = np.array(old(grid.reshape(1, -1))).ravel()
    assert np.array_equal(a[~band], b[~band])
    assert np.all(np.abs(a[band] - b[band]) <= 1e-300)  # e^(-700) ~ 1e-304 at most
    assert np.all(a >= 0)


def test_exp_of_negative():
    a = ca.SX.sym("a")
    f = ca.Function("f", [a], [blocks.exp_of_negative(a)])
    x = np.array([0.0, 1e-9, 1.0, 50.0, 699.9, 700.0, 745.0, 800.0, 1e6])
    v = np.array(f(x.reshape(1, -1))).ravel()
    assert np.array_equal(v[:5], np.exp(-x[:5]))
    assert np.array_equal(v[5:], np.zeros(4))


def test_nan_stays_nan_and_infinity_gives_zero():
    a = ca.SX.sym("a")
    f = ca.Function("f", [a], [blocks.exp_of_negative(a)])
    v = np.array(f(np.array([[np.nan, np.inf, 3.0]]))).ravel()
    assert np.isnan(v[0]) and v[1] == 0.0 and v[2] == np.exp(-3.0)
    z = ca.SX.sym("z")
    sp = ca.Function("sp", [z], [blocks.softplus(z)])
    w = np.array(sp(np.array([[np.nan, np.inf, -np.inf]]))).ravel()
    assert np.isnan(w[0]) and w[1] == np.inf and w[2] == 0.0
