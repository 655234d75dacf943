"""Tests of the tracking differentiator (smehs_sym/controllers/td.py)."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from smehs_sym.controllers.td import (
    fal,
    td_speed_limit,
    td_step,
    validate_td,
)

TS = 1e-3


def _td_function(speed: float, scaling: str, substeps: int = 4, zone: float = 1e-3):
    x1, x2, v = ca.SX.sym("x1"), ca.SX.sym("x2"), ca.SX.sym("v")
    n1, n2 = td_step(x1, x2, v, speed, 0.8, zone, TS, substeps, scaling)
    return ca.Function("td", [x1, x2, v], [n1, n2])


def _run(f: ca.Function, signal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    x1, x2 = float(signal[0]), 0.0
    out1, out2 = [], []
    for v in signal:
        r1, r2 = f(x1, x2, v)
        x1, x2 = float(r1), float(r2)
        out1.append(x1)
        out2.append(x2)
    return np.array(out1), np.array(out2)


def test_td_tracks_a_sinusoid_and_its_derivative() -> None:
    # 20 mm at 0.5 Hz (the amplitude scale of the tracking experiment), r = 40 1/s, r².
    t = np.arange(0, 4.0, TS)
    w = 2 * math.pi * 0.5
    signal = 0.02 * np.sin(w * t)
    x1, x2 = _run(_td_function(40.0, "r2"), signal)
    after = t > 1.0
    # A 40 rad/s second-order filter at 3.14 rad/s: |1 − H| ≈ ω·r/R ≈ 8 %, lag ~2 ms.
    assert np.max(np.abs(x1 - signal)[after]) < 0.1 * 0.02
    assert np.max(np.abs(x2 - 0.02 * w * np.cos(w * t))[after]) < 0.1 * 0.02 * w


def test_printed_r_scaling_is_far_too_slow_at_r_40() -> None:
    # s² + 40 s + 40: a pole at ≈ −1.03 1/s; after 0.5 s a unit step is still far away.
    t = np.arange(0, 0.5, TS)
    signal = np.ones_like(t) * 1e-3
    signal[0] = 0.0
    x1_r, _ = _run(_td_function(40.0, "r", zone=1e-2), signal)
    x1_r2, _ = _run(_td_function(40.0, "r2", zone=1e-2), signal)
    assert x1_r[-1] < 0.5e-3
    assert abs(x1_r2[-1] - 1e-3) < 1e-5


def test_fal_is_continuous_with_unit_slope_in_the_linear_zone() -> None:
    e = ca.SX.sym("e")
    f = ca.Function("f", [e], [fal(e, 0.8, 0.01)])
    assert float(f(0.005)) == pytest.approx(0.005)
    assert float(f(-0.005)) == pytest.approx(-0.005)
    assert float(f(0.01 + 1e-12)) == pytest.approx(0.01, rel=1e-9)
    assert float(f(1.0)) == pytest.approx(0.01 * 100**0.8)
    assert float(f(-1.0)) == pytest.approx(-0.01 * 100**0.8)


@pytest.mark.parametrize("scaling", ["r2", "r"])
def test_stability_limit_is_where_the_discrete_td_starts_to_diverge(scaling: str) -> None:
    limit = td_speed_limit(TS, 1, scaling)
    for factor, grows in ((0.97, False), (1.03, True)):
        f = _td_function(factor * limit, scaling, substeps=1, zone=1e9)  # linear zone
        x1, x2 = 1.0, 0.0
        for _ in range(3000):
            r1, r2 = f(x1, x2, 0.0)
            x1, x2 = float(r1), float(r2)
        assert (abs(x1) > 1.0) == grows


def test_validate_td_names_the_field_value_and_unit() -> None:
    validate_td("td_speed", 40.0, 0.8, TS, 4, "r2")
    with pytest.raises(ValueError, match=r"'td_speed' = 5000.0 1/s .*unstable"):
        validate_td("td_speed", 5000.0, 0.8, TS, 4, "r2")
    with pytest.raises(ValueError, match="td_exponent"):
        validate_td("td_speed", 40.0, 1.5, TS, 4, "r2")
    with pytest.raises(ValueError, match="td_scaling"):
        validate_td("td_speed", 40.0, 0.8, TS, 4, "r3")
