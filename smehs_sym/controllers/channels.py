"""The front end's state-carrying filters: tracking differentiators and NDO channels.

:func:`differentiate` and :func:`differentiate_twice` run a TD (eq. 29) on a signal,
:func:`observe` one channel of the paper's NDOs (eqs. 26–28), :func:`estimate_rate` is
an estimate's rate over the last sample, :func:`zones` the TD linear zones by quantity.
Each keeps its states in the control law's context. Part of the controllers' front end
(:mod:`smehs_sym.controllers.frontend`, which re-exports these names).
"""

from __future__ import annotations

import casadi as ca

from smehs_sym.controllers.builder import LawContext
from smehs_sym.controllers.discretisation import Discretisation
from smehs_sym.controllers.ndo import ndo_update
from smehs_sym.controllers.shared_docs import shared_docs
from smehs_sym.controllers.td import td_acceleration, td_step


def _td_states(
    ctx: LawContext, name: str, unit: str, signal: ca.SX, speed: ca.SX, exponent: ca.SX,
    linear_zone: ca.SX, disc: Discretisation,
) -> tuple[ca.SX, ca.SX, ca.SX]:
    """The TD's states ``td_<name>``, ``td_<name>_rate`` advanced by one sample:
    ``(x2 before, x1 after, x2 after)``."""
    x1 = ctx.state(f"td_{name}", unit, start=signal)
    x2 = ctx.state(f"td_{name}_rate", f"{unit}/s", start=0.0)
    n1, n2 = td_step(x1, x2, signal, speed, exponent, linear_zone, disc.sample_time,
                     disc.td_substeps, disc.td_scaling)
    ctx.set_next(f"td_{name}", n1)
    ctx.set_next(f"td_{name}_rate", n2)
    return x2, n1, n2


@shared_docs
def differentiate(
    ctx: LawContext, name: str, unit: str, signal: ca.SX, speed: ca.SX, exponent: ca.SX,
    linear_zone: ca.SX, disc: Discretisation,
) -> tuple[ca.SX, ca.SX]:
    """Run a TD (two states ``td_<name>``, ``td_<name>_rate``) on ``signal``.

    It starts at the signal, at rest.

    Parameters
    ----------
    {{td signal}}

    Returns
    -------
    tuple[ca.SX, ca.SX]
        The TD's (x1, x2) after this sample: the tracked signal (``unit``) and its rate
        (``unit``/s).
    """
    _rate_before, n1, n2 = _td_states(ctx, name, unit, signal, speed, exponent,
                                      linear_zone, disc)
    return n1, n2


@shared_docs
def differentiate_twice(
    ctx: LawContext, name: str, unit: str, signal: ca.SX, speed: ca.SX, exponent: ca.SX,
    linear_zone: ca.SX, disc: Discretisation,
) -> tuple[ca.SX, ca.SX, ca.SX]:
    """:func:`differentiate`, and the signal's second derivative as ``disc.td_acceleration``
    says.

    Parameters
    ----------
    {{td signal}}

    Returns
    -------
    tuple[ca.SX, ca.SX, ca.SX]
        The TD's (x1, x2) after this sample (``unit``, ``unit``/s) and the acceleration
        (``unit``/s²): ẋ2 of the continuous TD at (x1, x2) (``"state"``) or
        (x2 − x2_before)/Ts (``"step"``).
    """
    x2, n1, n2 = _td_states(ctx, name, unit, signal, speed, exponent, linear_zone, disc)
    if disc.td_acceleration == "step":
        return n1, n2, (n2 - x2) / disc.sample_time
    return n1, n2, td_acceleration(n1, n2, signal, speed, exponent, linear_zone,
                                   disc.td_scaling)


def estimate_rate(new: ca.SX, previous: ca.SX, disc: Discretisation) -> ca.SX:
    """The rate θ̂' of an observer's estimate over the last sample, (θ̂_k − θ̂_{k−1})/Ts.

    For the NDO of eqs. (26)–(28) this is η·(θ − θ̂) averaged over the sample: what
    the estimate itself does, available without knowing θ.

    Parameters
    ----------
    new, previous : ca.SX
        θ̂_k and θ̂_{k−1}, in the channel's unit.
    disc : Discretisation
        Gives Ts, s.

    Returns
    -------
    ca.SX
        θ̂', the channel's unit per second.
    """
    return (new - previous) / disc.sample_time


@shared_docs
def observe(
    ctx: LawContext, name: str, unit: str, measured: ca.SX, nominal_rate: ca.SX,
    gain: ca.SX, disc: Discretisation,
) -> tuple[ca.SX, ca.SX]:
    """Run an NDO channel and return its estimate θ̂ and its rate θ̂' at this sample.

    States ``ndo_<name>`` (θ̂), ``ndo_<name>_signal`` and ``ndo_<name>_rate`` (the
    signal and the nominal rate of the previous sample). At start-up the plant is taken
    to be at rest, so θ̂ starts at −(nominal rate): whatever holds the measured state
    still is, to the observer, disturbance.

    Parameters
    ----------
    {{ctx}}
    name : str
        Suffix of the three state names.
    unit : str
        SI unit of ``measured``.
    measured : ca.SX
        The measured signal of the channel, in ``unit``.
    nominal_rate : ca.SX
        The nominal model's rate of that signal, ``unit``/s.
    gain : ca.SX
        Observer gain η, 1/s.
    {{disc}}

    Returns
    -------
    tuple[ca.SX, ca.SX]
        θ̂ (``unit``/s) and its rate θ̂' over the last sample (``unit``/s²).
    """
    estimate = ctx.state(f"ndo_{name}", f"{unit}/s", start=-nominal_rate)
    x_prev = ctx.state(f"ndo_{name}_signal", unit, start=measured)
    f_prev = ctx.state(f"ndo_{name}_rate", f"{unit}/s", start=nominal_rate)
    new = ndo_update(estimate, x_prev, f_prev, measured, nominal_rate, gain,
                     disc.sample_time, disc.ndo_method)
    ctx.set_next(f"ndo_{name}", new)
    ctx.set_next(f"ndo_{name}_signal", measured)
    ctx.set_next(f"ndo_{name}_rate", nominal_rate)
    return new, estimate_rate(new, estimate, disc)


@shared_docs
def zones(fe: dict[str, ca.SX]) -> dict[str, ca.SX]:
    """The TD linear zones by quantity name, from the front-end parameter symbols.

    Parameters
    ----------
    {{fe}}

    Returns
    -------
    dict[str, ca.SX]
        δ for ``position`` (m), ``velocity`` (m/s), ``pressure`` (Pa), ``spool`` (1) and
        ``spool_rate`` (1/s).
    """
    return {"position": fe["zone_position"], "velocity": fe["zone_velocity"],
            "pressure": fe["zone_pressure"], "spool": fe["zone_spool"],
            "spool_rate": fe["zone_spool_rate"]}
