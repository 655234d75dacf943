"""The valve side of every controller: its spool models and the finished commands.

x_v1, ẋ_v1, x_v2, ẋ_v2 are not measured; :func:`spool_models` carries the controller's
own model of both servo valves, eqs. (17)–(18), started at :func:`resting_openings` and
driven by the controller's own (clipped) previous commands. :func:`finish_commands`
replaces non-finite commands by the safe command, clips everything to [−1, 1], applies
the fallback after ``fault_limit`` consecutive faulty samples (u1 = 0, u2 held) and
advances the spool models. Part of the controllers' front end
(:mod:`smehs_sym.controllers.frontend`, which re-exports these names).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from smehs_sym.controllers.builder import LawContext
from smehs_sym.controllers.discretisation import Discretisation
from smehs_sym.controllers.measurements import Inputs
from smehs_sym.controllers.nominal import (
    clip,
    guard_finite,
    invert_flow_split,
    spool_flow_split,
    spool_model_exact_step,
    spool_model_step,
)
from smehs_sym.controllers.shared_docs import shared_docs
from smehs_sym.plant.model import SymbolicParameters


@dataclass
class SpoolModels:
    """The controller's estimates of both spools at this sample (not measured).

    Attributes
    ----------
    x_v1, x_v2 : ca.SX
        Modelled spool openings of valves 1 and 2, 1 (normalised to ±1).
    v_v1, v_v2 : ca.SX
        Their velocities, 1/s.
    previous_u2 : ca.SX
        The command of valve 2 at the previous sample, 1 (the hold value of the
        fallback).
    """

    x_v1: ca.SX
    v_v1: ca.SX
    x_v2: ca.SX
    v_v2: ca.SX
    previous_u2: ca.SX


@shared_docs
def resting_openings(inputs: Inputs, p_nominal: ca.SX) -> tuple[ca.SX, ca.SX]:
    """The spool openings that hold both chambers' pressures still with the rod at rest,
    in the controller's model (each valve makes up its null leakage): where the plant's
    spools sit at a standstill operating point, so a controller started there commands
    them, not null.

    Parameters
    ----------
    inputs : Inputs
        This sample's checked measurements (x_L, m; p1, p2, Pa).
    {{p_nominal}}

    Returns
    -------
    tuple[ca.SX, ca.SX]
        The resting openings of valves 1 and 2, 1, clipped to [−1, 1].
    """
    x = ca.vertcat(inputs.x_l, 0, inputs.p1, inputs.p2, 0, 0, 0, 0)
    openings = []
    for pressure, spool in ((2, 4), (3, 6)):
        base, gain_supply, gain_tank = spool_flow_split(x, p_nominal, pressure, spool)
        floor = 1e-3 * ca.fmax(gain_supply, gain_tank) + 1.0
        opening, _gain = invert_flow_split(ca.SX(0), base, gain_supply, gain_tank, floor)
        openings.append(clip(opening, -1, 1))
    return openings[0], openings[1]


@shared_docs
def spool_models(ctx: LawContext, inputs: Inputs, p_nominal: ca.SX,
                 P: SymbolicParameters) -> SpoolModels:
    """States of the two spool models; they start at rest at :func:`resting_openings`
    (the previous command of valve 2 there too).

    Parameters
    ----------
    {{ctx}}
    {{inputs}}
    {{p_nominal}}
    P : SymbolicParameters
        Symbolic plant parameters (the meter-out valve gain, 1).

    Returns
    -------
    SpoolModels
        The spool-model states of this sample.
    """
    x1_0, x2_0 = resting_openings(inputs, p_nominal)
    x_v1 = ctx.state("model_x_v1", "1", start=x1_0)
    v_v1 = ctx.state("model_v_v1", "1/s", start=0.0)
    x_v2 = ctx.state("model_x_v2", "1", start=x2_0)
    v_v2 = ctx.state("model_v_v2", "1/s", start=0.0)
    u2_prev = ctx.state("previous_u2", "1",
                        start=x2_0 / ca.fmax(P.meter_out_valve_gain, 1e-9))
    return SpoolModels(x_v1, v_v1, x_v2, v_v2, u2_prev)


@shared_docs
def finish_commands(
    ctx: LawContext, raw_u1: ca.SX, raw_u2: ca.SX, inputs: Inputs, spools: SpoolModels,
    P: SymbolicParameters, disc: Discretisation,
) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Safe, clipped commands ``(u1, u2, saturated)``; advance the spool models.

    ``saturated`` is 1 when a raw command was outside [−1, 1] or not finite.

    Parameters
    ----------
    {{ctx}}
    raw_u1, raw_u2 : ca.SX
        The control law's commands of valves 1 and 2, 1 (any value, NaN included).
    {{inputs}}
    {{spools}}
    P : SymbolicParameters
        Symbolic plant parameters (the servo-valve dynamics of the spool models).
    {{disc}}

    Returns
    -------
    tuple[ca.SX, ca.SX, ca.SX]
        u1, u2 (1, in [−1, 1]) and ``saturated`` (1 or 0).
    """
    safe_u1 = ca.SX(0)
    safe_u2 = spools.previous_u2
    u1 = ca.if_else(inputs.fallback, safe_u1, guard_finite(raw_u1, safe_u1))
    u2 = ca.if_else(inputs.fallback, safe_u2, guard_finite(raw_u2, safe_u2))
    saturated = ca.logic_or(ca.logic_not(ca.logic_and(raw_u1 >= -1, raw_u1 <= 1)),
                            ca.logic_not(ca.logic_and(raw_u2 >= -1, raw_u2 <= 1)))
    u1 = clip(u1, -1, 1)
    u2 = clip(u2, -1, 1)
    ts, n = disc.sample_time, disc.spool_model_substeps
    if disc.spool_model == "exact":
        x1, v1 = spool_model_exact_step(spools.x_v1, spools.v_v1, u1, 1, P, ts)
        x2, v2 = spool_model_exact_step(spools.x_v2, spools.v_v2, u2, 2, P, ts)
    else:
        x1, v1 = spool_model_step(spools.x_v1, spools.v_v1, u1, 1, P, ts, n)
        x2, v2 = spool_model_step(spools.x_v2, spools.v_v2, u2, 2, P, ts, n)
    ctx.set_next("model_x_v1", x1)
    ctx.set_next("model_v_v1", v1)
    ctx.set_next("model_x_v2", x2)
    ctx.set_next("model_v_v2", v2)
    ctx.set_next("previous_u2", u2)
    return u1, u2, saturated
