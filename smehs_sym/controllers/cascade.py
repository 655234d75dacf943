"""Cascade baseline: the industrial design a practitioner would try first.

Valve 1, position loop: a P (optionally PI) position controller with velocity
feed-forward gives a rod velocity command, turned into a spool opening by the valve's
flow gain at the measured pressure drop ("flow linearisation", eq. 3 inverted)::

    v_cmd = k_ff·ẋ_d + K_x·(x_d − x_L) + K_ix·∫(x_d − x_L) dt
    q1    = A1·v_cmd  →  u1 = q1 / (K_v1·√Δp1) / K_s1  (Δp1 = p_s − p1 or p1 − p_0)

Valve 2, pressure loop: PI on the meter-out pressure with the same flow feed-forward
(the opening that passes A2·v_cmd), written as a wanted pressure rate so that its gains
are bandwidths::

    ṗ2* = −k_p·(p2 − p_d) − k_i·∫(p2 − p_d) dt,   valve 2 opening from the nominal
    ṗ2(x_v2, v_cmd) = ṗ2*,   p_d = p2_set + K_a·â (the same ADS option as the others)

The valves' null leakage is not compensated (the pressure loop's integral takes it up).
Anti-windup: an integral stops while its command is saturated in the direction that
would grow it (conditional integration). ẋ_d comes from the paper's TD on x_d; â (for
ADS only) from the same front end as the other controllers. No disturbance observer
enters the law: the load is rejected by the position error alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from smehs_sym.controllers.base import DiscreteController
from smehs_sym.controllers.builder import (
    LawContext,
    check_finite_fields,
    gain_field,
    require_non_negative,
    require_positive,
)
from smehs_sym.controllers.discretisation import Discretisation
from smehs_sym.controllers.frontend import FrontEndGains
from smehs_sym.controllers.meter_out import ads_reference
from smehs_sym.controllers.nominal import (
    nominal_rates,
    spool_flow_split,
)
from smehs_sym.controllers.position_loop import (
    LoopSymbols,
    build_position_controller,
    finish_position_loop,
    meter_out_reference,
    read_front_end,
    validate_position_loop,
)
from smehs_sym.controllers.rod_motion import estimate_vector
from smehs_sym.controllers.shared_docs import shared_docs
from smehs_sym.controllers.td import validate_td_exponent
from smehs_sym.plant.params import PAPER_RIG, RigParameters

P1_INDEX, P2_INDEX, X_V1_INDEX, X_V2_INDEX = 2, 3, 4, 6


@dataclass(frozen=True)
class CascadeGains:
    """Gains of the cascade baseline (P position loop, PI pressure loop)."""

    position_gain: float = gain_field(40.0, "1/s", "K_x: velocity command per position error")
    position_integral_gain: float = gain_field(
        0.0, "1/s^2", "K_ix: integral of the position error (0: P loop)")
    velocity_feedforward: float = gain_field(1.0, "1", "k_ff on the reference velocity")
    pressure_gain: float = gain_field(
        100.0, "1/s", "k_p: p2 loop bandwidth of the proportional part")
    pressure_integral_gain: float = gain_field(
        2500.0, "1/s^2", "k_i: integral of the p2 error, as a rate")
    pressure_margin: float = gain_field(
        1e6, "Pa", "p_d is kept within [p_0 + margin, p_s - margin]")
    td_speed: float = gain_field(40.0, "1/s", "TD speed r of the reference x_d, paper")
    td_exponent: float = gain_field(0.8, "1", "TD power alpha of fal, eq. (29), paper")

    def __post_init__(self) -> None:
        check_finite_fields(self)
        for name in ("position_gain", "pressure_gain", "td_speed"):
            require_positive(name, getattr(self, name), "1/s")
        require_non_negative("position_integral_gain", self.position_integral_gain, "1/s^2")
        require_non_negative("pressure_integral_gain", self.pressure_integral_gain, "1/s^2")
        require_non_negative("velocity_feedforward", self.velocity_feedforward, "1")
        require_non_negative("pressure_margin", self.pressure_margin, "Pa")
        validate_td_exponent(self.td_exponent)


@shared_docs
def validate_cascade(gains: CascadeGains, _meter_out: None, front_end: FrontEndGains,
                     nominal: RigParameters, disc: Discretisation) -> None:
    """Raise ValueError (field, value, unit) for settings unstable or ill-posed at Ts.

    Parameters
    ----------
    gains : CascadeGains
        The controller's gains.
    _meter_out : None
        Unused: the cascade has its own pressure loop (the common validator signature).
    {{validator}}
    """
    validate_position_loop(gains, None, front_end, nominal, disc)
    if not (nominal.tank_pressure + gains.pressure_margin
            < nominal.supply_pressure - gains.pressure_margin):
        raise ValueError(
            f"'pressure_margin' = {gains.pressure_margin!r} Pa leaves no pressure range "
            f"between tank ({nominal.tank_pressure!r} Pa) and supply "
            f"({nominal.supply_pressure!r} Pa)")


@shared_docs
def cascade_controller(
    nominal: RigParameters = PAPER_RIG,
    gains: CascadeGains = CascadeGains(),  # noqa: B008 (frozen dataclass default)
    sample_time: float = 1e-3,
    meter_out: str = "regulate",
    ads_gain: float = 0.0,
    front_end: FrontEndGains = FrontEndGains(),  # noqa: B008
    td_scaling: str = "r2",
    ndo_method: str = "exact",
    td_substeps: int = 4,
    spool_model_substeps: int = 4,
    velocity_estimator: str = "ndo",
    directions: str = "extend",
    spool_model: str = "rk4",
) -> DiscreteController:
    """The cascade baseline as a :class:`DiscreteController`.

    Same interface, references and valve-2 options as
    :func:`~smehs_sym.controllers.bstdndo.bstdndo_controller`; ``pc`` = cascade gains,
    ``ads_gain``, front-end settings, nominal rig (no ``mo_`` block: the pressure loop's
    gains are the cascade's own).

    Parameters
    ----------
    {{nominal}}
    gains : CascadeGains
        Position, velocity feed-forward and pressure-loop gains.
    {{sample_time}}
    meter_out : {"regulate", "full_open"}
        Valve 2: PI pressure loop on p_d = p2_set + K_a·â, or u2 = −1.
    {{ads_gain}}
    front_end : FrontEndGains
        Measurement-side settings (observer speeds).
    {{discretisation}}
    {{directions}}
    {{spool_model}}

    {{returns}}
    """
    return build_position_controller(
        "cascade", gains, validate_cascade, _cascade_law, nominal, sample_time, meter_out,
        ads_gain, None, front_end, td_scaling, ndo_method, td_substeps,
        spool_model_substeps, velocity_estimator, "exact", directions,
        spool_model=spool_model)


def _opening_for_rate(wanted: ca.SX, gain_supply: ca.SX, gain_tank: ca.SX) -> ca.SX:
    """Spool opening (unclipped) that adds ``wanted`` to a chamber's pressure rate: the
    land's flow gain K_v·√Δp (as a pressure rate per unit opening) inverted."""
    floor = 1e-3 * ca.fmax(gain_supply, gain_tank) + 1.0
    gain = ca.if_else(wanted >= 0, ca.fmax(gain_supply, floor), ca.fmax(gain_tank, floor))
    return wanted / gain


def _integrate(ctx: LawContext, name: str, term: ca.SX, gain: ca.SX, error: ca.SX,
               raw_command: ca.SX, growing_sign: ca.SX | float, ts: float,
               restart: ca.SX | bool = False) -> None:
    """Next value of the integral term ``term`` = gain·∫error: held while the command
    saturates in the direction the error pushes it (``growing_sign`` = +1 if a positive
    error raises the command, −1 if it lowers it), integrated otherwise, and back to 0
    where ``restart`` (a role switch: the valve it acted through changes)."""
    pushing_out = ca.logic_or(
        ca.logic_and(raw_command > 1, growing_sign * error > 0),
        ca.logic_and(raw_command < -1, growing_sign * error < 0))
    following = ca.if_else(pushing_out, term, term + ts * gain * error)
    ctx.set_next(name, ca.if_else(restart, 0, following) if restart is not False
                 else following)


def _cascade_law(
    ctx: LawContext, sym: LoopSymbols, disc: Discretisation, meter_out: str,
    structure: str,
) -> tuple[ca.SX, dict[str, ca.SX]]:
    g, p_nom = sym.gains, sym.rig
    front = read_front_end(ctx, sym, disc)
    P, inp, spools = front.P, front.inputs, front.spools
    ts = disc.sample_time
    # Pressure rates at the measured state with the rod at rest and at unit velocity:
    # their difference is the chamber's pressure rate per m/s of rod velocity.
    at_rest = estimate_vector(inp, spools, ca.SX(0))
    moving = estimate_vector(inp, spools, ca.SX(1))
    rest_rates, unit_rates = nominal_rates(at_rest, p_nom), nominal_rates(moving, p_nom)

    roles = front.roles
    pick = roles.pick
    just_switched = roles.transfer <= 0  # the integral terms restart at a role switch

    # Position loop on the meter-in valve (valve 1 extending, valve 2 retracting).
    error = inp.x_d - inp.x_l
    integral_x = ctx.state("position_integral", "m/s", start=0.0)
    v_cmd = g["velocity_feedforward"] * front.v_d + g["position_gain"] * error + integral_x
    per_velocity = [unit_rates[k] - rest_rates[k] for k in (P1_INDEX, P2_INDEX)]  # −βA1/V1, +βA2/V2
    splits = [spool_flow_split(at_rest, p_nom, idx, spool)
              for idx, spool in ((P1_INDEX, X_V1_INDEX), (P2_INDEX, X_V2_INDEX))]
    _base_in, supply_in, tank_in = (pick(a, b) for a, b in zip(*splits))
    gain_in = pick(P.meter_in_valve_gain, P.meter_out_valve_gain)
    u_in_raw = _opening_for_rate(-pick(*per_velocity) * v_cmd, supply_in, tank_in) / ca.fmax(
        gain_in, 1e-9)
    _integrate(ctx, "position_integral", integral_x, g["position_integral_gain"], error,
               u_in_raw, pick(ca.SX(1), ca.SX(-1)), ts, just_switched)

    # Pressure loop on the meter-out valve.
    p_d = ads_reference(meter_out_reference(front),
                        pick(ca.SX(1), ca.SX(-1)) * front.a_hat, sym.ads_gain,
                        front.set_point_bounds)
    if meter_out == "regulate":
        pressure_error = pick(inp.p2, inp.p1) - p_d
        integral_p = ctx.state("pressure_integral", "Pa/s", start=0.0)
        _base_out, supply_out, tank_out = (pick(b, a) for a, b in zip(*splits))
        wanted = (-pick(per_velocity[1], per_velocity[0]) * v_cmd
                  - g["pressure_gain"] * pressure_error - integral_p)
        gain_out = pick(P.meter_out_valve_gain, P.meter_in_valve_gain)
        u_out_raw = _opening_for_rate(wanted, supply_out, tank_out) / ca.fmax(gain_out, 1e-9)
        # A positive pressure error lowers the command (opens the valve towards tank).
        _integrate(ctx, "pressure_integral", integral_p, g["pressure_integral_gain"],
                   pressure_error, u_out_raw, -1.0, ts, just_switched)
    else:
        u_out_raw = ca.SX(-1.0)
    commands, p_d, loop_diag = finish_position_loop(ctx, sym, front, u_in_raw, disc,
                                                    meter_out, structure, u_out_raw, p_d)
    diag = {
        "e1": -error, "v_cmd": v_cmd, "v_hat": front.v_hat, "a_hat": front.a_hat,
        "v_d": front.v_d, "p_d": p_d,
        **loop_diag,
    }
    return commands, diag
