"""Tests of the nonlinear disturbance observer (smehs_sym/controllers/ndo.py)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from smehs_sym.controllers.ndo import ndo_pole, ndo_update, validate_ndo

TS = 1e-3


def _observer(eta: float, method: str) -> ca.Function:
    th, xp, fp, x, f = (ca.SX.sym(n) for n in ("th", "xp", "fp", "x", "f"))
    return ca.Function("ndo", [th, xp, fp, x, f],
                       [ndo_update(th, xp, fp, x, f, eta, TS, method)])


@pytest.mark.parametrize("method", ["exact", "euler"])
@pytest.mark.parametrize("eta", [100.0, 200.0])
def test_ndo_recovers_an_injected_constant_disturbance(method: str, eta: float) -> None:
    # Synthetic channel ẋ = f(x) + θ with f = −3x + sin(5t) (a known nominal model) and
    # θ = 40 injected; x integrated finely between samples.
    theta = 40.0
    obs = _observer(eta, method)

    def f_nom(x: float, t: float) -> float:
        return -3.0 * x + np.sin(5.0 * t)

    x, t = 0.5, 0.0
    est, x_prev, f_prev = 0.0, x, f_nom(x, t)
    history = []
    for k in range(1, 1001):
        for _ in range(50):  # RK2 substeps within the sample
            h = TS / 50
            k1 = f_nom(x, t) + theta
            k2 = f_nom(x + h * k1, t + h) + theta
            x, t = x + h / 2 * (k1 + k2), t + h
        f_now = f_nom(x, t)
        est = float(obs(est, x_prev, f_prev, x, f_now))
        x_prev, f_prev = x, f_now
        history.append((k * TS, est))
    hist = np.array(history)
    # Within 5 time constants the estimate is within 1 % (first-order lag: e^-5 < 0.7 %).
    after = hist[:, 0] >= 5.0 / eta
    tol = 0.01 if method == "exact" else 0.02 + eta * TS  # Euler is biased by ~ηTs/2
    assert np.max(np.abs(hist[after, 1] - theta)) < tol * theta
    # and not before one time constant (it is a lag, not an oracle)
    assert abs(hist[int(0.5 / eta / TS), 1] - theta) > 0.2 * theta


def test_exact_discretisation_is_stable_at_any_sample_time() -> None:
    for eta_ts in (0.1, 1.0, 5.0, 50.0):
        assert 0.0 < ndo_pole(eta_ts / TS, TS, "exact") < 1.0
    assert ndo_pole(1900.0, TS, "euler") == pytest.approx(1 - 1.9)
    assert abs(ndo_pole(2100.0, TS, "euler")) > 1.0


def test_unstable_euler_observer_is_rejected_with_field_value_and_unit() -> None:
    validate_ndo("eta_i2", 200.0, TS, "euler")
    with pytest.raises(ValueError, match=r"'eta_i2' = 200.0 1/s .*unstable.*0.011 s"):
        validate_ndo("eta_i2", 200.0, 0.011, "euler")
    with pytest.raises(ValueError, match="must be positive"):
        validate_ndo("eta_i3", 0.0, TS, "exact")
    with pytest.raises(ValueError, match="ndo_method"):
        validate_ndo("eta_i3", 100.0, TS, "rk4")
