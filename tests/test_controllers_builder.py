"""Tests of the controller assembly (smehs_sym/controllers/builder.py)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from smehs_sym.controllers.builder import ControllerBuilder


def _law_counter(ctx):
    n = ctx.state("count", "1", start=ctx.y[0])
    ctx.set_next("count", n + 1 / n)  # 1/0 for count = 0: must be caught
    return ca.vertcat(0, 0), {"count": n}


def test_builder_makes_step_and_init_and_guards_non_finite_updates() -> None:
    b = ControllerBuilder("probe", ("x_d", "p2_set"))
    gain = b.parameter("g", 2.0, "1")
    assert gain.is_symbolic()
    c = b.build(_law_counter, 1e-3)
    assert c.state_names == ("count",) and c.parameter_names == ("g",)
    xc0 = c.init([3.0, 0, 0], [0, 0], c.parameters)
    assert float(xc0) == 3.0
    _u, xn, _d = c.step(0.0, [0, 0, 0], [0, 0], c.parameters)
    assert np.isfinite(float(xn)) and float(xn) == 0.0  # held, not inf
    _u, xn, _d = c.step(float("nan"), [0, 0, 0], [0, 0], c.parameters)
    assert float(xn) == 0.0


def test_duplicate_names_are_rejected() -> None:
    b = ControllerBuilder("probe", ("x_d",))
    b.parameter("g", 1.0, "1")
    with pytest.raises(ValueError, match="duplicate parameter"):
        b.parameter("g", 1.0, "1")
