"""Cheaper forms of the model's smooth elements that give the same numbers."""

from __future__ import annotations

import casadi as ca
import numpy as np

from smehs_sym.plant import model


def test_one_softplus_spool_stop_is_the_two_softplus_form_bit_for_bit():
    """sign(x)·softplus((|x| − 1)/w) against the two-sided form it replaced, on random
    openings, both stops' neighbourhoods, zero and far beyond the travel."""
    x = ca.SX.sym("x")
    w = model.SPOOL_STOP_WIDTH
    two_sided = ca.Function("two", [x], [model.softplus((x - 1) / w)
                                         - model.softplus((-1 - x) / w)])
    one = ca.Function("one", [x], [model.spool_stop_penetration(x)])
    rng = np.random.default_rng(0)
    pts = np.concatenate([rng.uniform(-3.0, 3.0, 20000), 1 + rng.normal(0, 1e-3, 20000),
                          -1 + rng.normal(0, 1e-3, 20000),
                          [0.0, -0.0, 1.0, -1.0, 1e-300, 1 - 1e-16, 50.0]])
    a = np.array(two_sided.map(pts.size)(pts)).ravel()
    b = np.array(one.map(pts.size)(pts)).ravel()
    assert np.array_equal(a, b)
    # and their derivatives (CVODES and the sampled-loop analysis use them)
    da = np.array(ca.Function("da", [x], [ca.jacobian(two_sided(x), x)]).map(pts.size)(pts))
    db = np.array(ca.Function("db", [x], [ca.jacobian(one(x), x)]).map(pts.size)(pts))
    nonzero = pts != 0.0
    assert np.array_equal(da.ravel()[nonzero], db.ravel()[nonzero])
