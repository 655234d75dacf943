"""Estimates written into the controller from outside: the oracle of a bound study.

A controller built inside :func:`injected_estimates` carries extra states,
``injected_v_hat`` (m/s) and/or ``injected_theta_i2`` (m/s²), that its step holds
unchanged and that replace the front end's v̂ and/or θ̂_i2 (``velocity_estimator="ndo"``)
wherever they are read: in x̂, the nominal rates (so also in the pressure NDOs θ̂_i3, θ̂_o1), â
and the control law. A simulation loop that writes the true rod velocity and the true
unexplained acceleration into those states before each step runs the same control law
with perfect estimates: a bound on what better estimation can give
(:mod:`smehs_sym.paper.dwell_study`). Nothing a rig measures can fill them; outside the
context (the default) nothing is built and every controller is what it was, bit for bit.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import casadi as ca

from smehs_sym.controllers.builder import LawContext

INJECTED_STATES = ("injected_v_hat", "injected_theta_i2")
"""The names of the injected states: rod velocity (m/s), unexplained acceleration (m/s²)."""

_ACTIVE: list[tuple[bool, bool]] = []


@contextmanager
def injected_estimates(velocity: bool = True, load: bool = True) -> Iterator[None]:
    """Build controllers with the injected-estimate states while the context is open.

    Parameters
    ----------
    velocity : bool
        Replace v̂ by the state ``injected_v_hat``.
    load : bool
        Replace θ̂_i2 by the state ``injected_theta_i2``.

    Yields
    ------
    None
    """
    _ACTIVE.append((bool(velocity), bool(load)))
    try:
        yield
    finally:
        _ACTIVE.pop()


def injecting() -> bool:
    """Whether a controller built now gets injected-estimate states.

    Returns
    -------
    bool
        True inside :func:`injected_estimates` with at least one estimate replaced.
    """
    return bool(_ACTIVE) and any(_ACTIVE[-1])


def injected(ctx: LawContext, v_hat: ca.SX, theta_i2: ca.SX) -> tuple[ca.SX, ca.SX]:
    """The held states that stand for v̂ and θ̂_i2 (they start at the estimates given).

    Parameters
    ----------
    ctx : LawContext
        The control law's context.
    v_hat : ca.SX
        The front end's own rod velocity estimate, m/s (the start value).
    theta_i2 : ca.SX
        Its own unexplained acceleration θ̂_i2, m/s² (the start value).

    Returns
    -------
    tuple[ca.SX, ca.SX]
        v̂ (m/s) and θ̂_i2 (m/s²): the injected states where the context replaces them,
        else the estimates given.
    """
    which = _ACTIVE[-1] if _ACTIVE else (False, False)
    out = []
    for name, unit, own, replace in zip(INJECTED_STATES, ("m/s", "m/s^2"),
                                        (v_hat, theta_i2), which):
        if replace:
            value = ctx.state(name, unit, start=own)
            ctx.set_next(name, value)
            own = value
        out.append(own)
    return out[0], out[1]
