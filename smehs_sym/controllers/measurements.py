"""The checked measurements and references of one sample: :func:`read_inputs`.

Each sample of y = (x_L, p1, p2) and r = (x_d, p2_set[, p1_set]) is checked; a NaN,
±Inf or implausible value is replaced by the last good value held in the controller
state and raises the fault flag (so the controller state is never poisoned by a bad
sample), and consecutive faults are counted towards the safe fallback. Part of the
controllers' front end (:mod:`smehs_sym.controllers.frontend`, which re-exports these
names).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from smehs_sym.controllers.builder import LawContext
from smehs_sym.controllers.nominal import clip, is_finite, measurement_bounds, sanitise
from smehs_sym.controllers.shared_docs import shared_docs
from smehs_sym.plant.model import SymbolicParameters

FAULT_COUNT_CAP = 1e6  # the consecutive-fault counter saturates here (stays finite)


@dataclass
class Inputs:
    """Checked measurements and references of one sample, and the fault state.

    Attributes
    ----------
    x_l : ca.SX
        Rod position x_L, m (the last good value if this sample's is faulty).
    p1, p2 : ca.SX
        Cap- and rod-side pressures, Pa (held likewise).
    x_d : ca.SX
        Position reference, m, clipped to the stroke less the margin.
    p2_set : ca.SX
        Rod-side (meter-out, extending) pressure set-point, Pa.
    fault : ca.SX
        1 when any measurement or reference of this sample was not usable, else 0.
    fault_count : ca.SX
        Consecutive faulty samples up to this one (saturating at ``FAULT_COUNT_CAP``).
    fallback : ca.SX
        1 when the safe fallback command applies (``fault_count`` ≥ ``fault_limit``).
    p1_set : ca.SX or None
        Cap-side (meter-out, retracting) pressure set-point, Pa, for controllers whose
        reference has it; None otherwise.
    """

    x_l: ca.SX
    p1: ca.SX
    p2: ca.SX
    x_d: ca.SX
    p2_set: ca.SX
    fault: ca.SX
    fault_count: ca.SX
    fallback: ca.SX
    p1_set: ca.SX | None = None


@shared_docs
def read_inputs(
    ctx: LawContext, P: SymbolicParameters, fault_limit: ca.SX,
    set_point_bounds: tuple[ca.SX, ca.SX], stroke_margin: ca.SX | float = 0.0,
) -> Inputs:
    """Check y and r, hold the last good values, count consecutive faults.

    The position reference is clipped to [margin, L − margin] (``stroke_margin``: the end
    stops are contacts, not positions to hold; a reference there drives the rod into
    them with the cap side at relief), the pressure set-points
    (p2_set and, if the controller has it, p1_set: the meter-out set-points extending and
    retracting) to ``set_point_bounds``; a non-finite reference is a fault and is held.

    Parameters
    ----------
    {{ctx}}
    P : SymbolicParameters
        Symbolic plant parameters (stroke and the measurement bounds).
    fault_limit : ca.SX
        Consecutive faulty samples before the fallback, samples.
    set_point_bounds : tuple[ca.SX, ca.SX]
        Lower and upper bound of the pressure set-points, Pa.
    stroke_margin : ca.SX or float
        Distance the position reference is kept inside each stroke end, m.

    Returns
    -------
    Inputs
        The checked values of this sample and the fault state.
    """
    bounds = measurement_bounds(P)
    names = ("x_L", "p1", "p2")
    units = ("m", "Pa", "Pa")
    defaults = (P.stroke / 2, ca.SX(0), ca.SX(0))
    values, oks = [], []
    for k, (name, unit, (lo, hi)) in enumerate(zip(names, units, bounds)):
        start_ok = ca.logic_and(ctx.y[k] >= lo, ctx.y[k] <= hi)
        held = ctx.state(f"held_{name}", unit, start=ca.if_else(start_ok, ctx.y[k], defaults[k]))
        value, ok = sanitise(ctx.y[k], held, lo, hi)
        ctx.set_next(f"held_{name}", value)
        values.append(value)
        oks.append(ok)
    ref_bounds = ((ca.SX(0) + stroke_margin, P.stroke - stroke_margin), set_point_bounds,
                  set_point_bounds)
    ref_defaults = (values[0], set_point_bounds[0], set_point_bounds[0])
    refs = []
    ref_names = ("x_d", "p2_set", "p1_set")[:ctx.r.numel()]
    for k, (name, unit) in enumerate(zip(ref_names, ("m", "Pa", "Pa"))):
        lo, hi = ref_bounds[k]
        ok = is_finite(ctx.r[k])
        held = ctx.state(f"held_{name}", unit,
                         start=ca.if_else(ok, clip(ctx.r[k], lo, hi), ref_defaults[k]))
        value = ca.if_else(ok, clip(ctx.r[k], lo, hi), held)
        ctx.set_next(f"held_{name}", value)
        refs.append(value)
        oks.append(ok)
    all_ok = oks[0]
    for ok in oks[1:]:
        all_ok = ca.logic_and(all_ok, ok)
    fault = 1 - all_ok
    count = ctx.state("fault_count", "1", start=0.0)
    count_next = ca.if_else(fault, ca.fmin(count + 1, FAULT_COUNT_CAP), 0)
    ctx.set_next("fault_count", count_next)
    fallback = ca.logic_and(fault, count_next >= fault_limit)
    return Inputs(values[0], values[1], values[2], refs[0], refs[1], fault, count_next,
                  fallback, refs[2] if len(refs) > 2 else None)
