"""Which valve meters in and which meters out at this sample: :func:`metering_roles`.

With ``directions="extend"`` (the paper's picture) valve 1 always meters in and controls
the position, valve 2 holds p2; with ``directions="both"`` the roles follow the
demanded direction of motion, with hysteresis and a bumpless transfer of the meter-out
pressure reference. Part of the controllers' front end
(:mod:`smehs_sym.controllers.frontend`, which re-exports these names).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from smehs_sym.controllers.builder import LawContext
from smehs_sym.controllers.discretisation import Discretisation
from smehs_sym.controllers.measurements import FAULT_COUNT_CAP, Inputs
from smehs_sym.controllers.shared_docs import shared_docs


@dataclass
class MeteringRoles:
    """Which chamber meters in (its valve controls the position) and which meters out
    (its valve holds the pressure) at this sample.

    Attributes
    ----------
    extending : ca.SX
        1 while the roles are the extending ones (valve 1 meters into the cap side),
        0 while retracting (valve 2 meters into the rod side); a constant 1 for
        ``directions="extend"``.
    switches : ca.SX
        Number of role switches so far (0 without ``directions="both"``).
    transfer : ca.SX
        0 at a switch, rising linearly to 1 over ``role_transfer_time``: the meter-out
        pressure reference moves from the pressure the chamber had at the switch to its
        set-point over that time (bumpless transfer); 1 without switches.
    pressure_at_switch : ca.SX
        The new meter-out chamber's pressure at the last switch, Pa.
    """

    extending: ca.SX
    switches: ca.SX
    transfer: ca.SX
    pressure_at_switch: ca.SX

    def pick(self, extending: ca.SX, retracting: ca.SX) -> ca.SX:
        """``extending`` in the extending roles, ``retracting`` in the retracting ones.

        Parameters
        ----------
        extending, retracting : ca.SX
            The values for each role (same unit).

        Returns
        -------
        ca.SX
            One of them, by this sample's roles.
        """
        return ca.if_else(self.extending, extending, retracting)


@shared_docs
def metering_roles(ctx: LawContext, inputs: Inputs, fe: dict[str, ca.SX],
                   disc: Discretisation) -> MeteringRoles:
    """The roles of the valves, by the direction of the demanded motion, with hysteresis.

    ``directions="both"``: the roles switch to retracting when the demanded velocity —
    the slope of the x_d samples, (x_d,k − x_d,k−1)/Ts, not a filtered derivative whose
    overshoot at the end of a ramp would flip them at a standstill — falls below
    −``role_switch_velocity``, and back when it rises above +``role_switch_velocity``;
    in between (a standstill included) they are held, so a rod at rest never switches.
    States ``extending``, ``role_switches``, ``role_transfer``,
    ``role_switch_pressure``, ``role_previous_x_d``; the start is extending.

    Parameters
    ----------
    {{ctx}}
    {{inputs}}
    {{fe}}
    {{disc}}

    Returns
    -------
    MeteringRoles
        This sample's roles, switch count and transfer state.
    """
    one = ca.SX(1)
    if disc.directions == "extend":
        return MeteringRoles(one, ca.SX(0), one, inputs.p2)
    threshold = fe["role_switch_velocity"]
    previous = ctx.state("role_previous_x_d", "m", start=inputs.x_d)
    ctx.set_next("role_previous_x_d", inputs.x_d)
    demanded_velocity = (inputs.x_d - previous) / disc.sample_time
    extending = ctx.state("extending", "1", start=1.0)
    switches = ctx.state("role_switches", "1", start=0.0)
    transfer = ctx.state("role_transfer", "1", start=1.0)
    at_switch = ctx.state("role_switch_pressure", "Pa", start=inputs.p2)
    now = ca.if_else(extending, ca.if_else(demanded_velocity < -threshold, 0, 1),
                     ca.if_else(demanded_velocity > threshold, 1, 0))
    switched = now != extending
    step = disc.sample_time / ca.fmax(fe["role_transfer_time"], 1e-9)
    transfer_now = ca.if_else(switched, 0, ca.fmin(transfer + step, 1))
    pressure_now = ca.if_else(switched, ca.if_else(now, inputs.p2, inputs.p1), at_switch)
    ctx.set_next("extending", now)
    ctx.set_next("role_switches", ca.fmin(switches + switched, FAULT_COUNT_CAP))
    ctx.set_next("role_transfer", transfer_now)
    ctx.set_next("role_switch_pressure", pressure_now)
    return MeteringRoles(now, switches + switched, transfer_now, pressure_now)
