"""Meter-out side: the pressure regulator on valve 2, and the ADS reference.

The paper omits this regulator ("designed similarly"). Two designs, matching the two
structures of the position loop:

**"exact"** (default, :func:`exact_pressure_regulator`): the first backstepping step on
eq. (25) with valve 2 treated as a static gain (its 110 Hz dynamics optionally
compensated to first order, ``valve_lead``)::

    ṗ2 = β/V2·(q2(x_v2, p2) + A2·ẋ_L) + θ_o1   (nominal rate at x̂, θ_o1 by the NDO)
    x_v2 : nominal ṗ2(x_v2) + θ̂_o1 = −k_o1·(p2 − p_d) + ṗ_d
    u2 = (x_v2 + λ_v·(2ξ_v2/ω_v2)·ẋ_v2) / K_s2

the opening found by inverting the nominal orifice law (eq. 3) and ṗ_d, ẋ_v2 taken
exactly along the controller's model (:mod:`smehs_sym.controllers.derivatives`).

**"paper"** (:func:`pressure_regulator`): the three steps on the full eq. (25) with the
spool model as the last two states and TD-filtered derivatives, as the paper's position
loop does::

    ṗ2   = d1·x_v2 + δ_o1 + θ_o1        (d1 = β/V2·K_v2·√ΔP2, δ_o1 = β/V2·A2·ẋ_L)
    ẋ_v2 = ẍ... eqs. (18):  ẍ_v2 = d2·u2 + d3·ẋ_v2 + d4·x_v2

with the nominal terms from the controller's own plant model (``nominal.py``) and θ_o1
from the observer eq. (28). Three steps, errors e_o1 = p2 − p_d, e_o2 = x_v2 − α_o1,
e_o3 = ẋ_v2 − α_o2::

    α_o1 : d1·α_o1 + δ_o1 + θ̂_o1 = −k_o1·e_o1 + ṗ_d        (spool opening, clipped to ±1)
    α_o2 = −k_o2·e_o2 + α̇_o1 − w_o12·d1·e_o1
    u2   = (−k_o3·e_o3 − w_o23·e_o2 + α̇_o2 − (d3·ẋ_v2 + d4·x_v2)) / d2

ṗ_d, α̇_o1 and α̇_o2 come from tracking differentiators, as in the position loop.
With V = ½e_o1² + ½e_o2²/w_o12 + ½e_o3²/(w_o12·w_o23) the step gives
V̇ = −k_o1·e_o1² − k_o2·e_o2²/w_o12 − k_o3·e_o3²/(w_o12·w_o23) + (TD and NDO errors).
The coupling weights w make the cross terms dimensionally consistent; see
``docs/deviations.md``.

**ADS** (active damping, eq. 11): p_d = p2_set + K_a·â, â the TD estimate of the rod
acceleration, limited to [p_0 + margin, p_s − margin] (valve 2 can only raise p2 towards
supply and lower it towards tank). K_a is in Pa·s²/m (SI); the paper's "mass" is
m_a = K_a·A2 in kg. K_a = 0 disables ADS.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from smehs_sym.controllers.builder import (
    LawContext,
    check_finite_fields,
    gain_field,
    require_non_negative,
    require_positive,
)
from smehs_sym.controllers.channels import differentiate
from smehs_sym.controllers.commands import SpoolModels
from smehs_sym.controllers.derivatives import ModelSignals
from smehs_sym.controllers.discretisation import Discretisation
from smehs_sym.controllers.measurements import Inputs
from smehs_sym.controllers.nominal import (
    clip,
    invert_flow_split,
    nominal_rates,
    spool_command_split,
    spool_flow_split,
)
from smehs_sym.controllers.roles import MeteringRoles
from smehs_sym.controllers.shared_docs import shared_docs
from smehs_sym.controllers.td import validate_td
from smehs_sym.plant.model import SymbolicParameters

METER_OUT_MODES = ("regulate", "full_open")
STRUCTURES = ("exact", "paper")

P1_INDEX, X_V1_INDEX = 2, 4  # in the plant state x
P2_INDEX, X_V2_INDEX = 3, 6


@dataclass(frozen=True)
class MeterOutGains:
    """Gains of the meter-out pressure regulator and the ADS limits.

    The paper gives only η_o1 = 100 1/s. k_o1 = 100 1/s aims at a pressure loop well
    below the valve's ω_v2 = 691 rad/s; k_o2 = k_o3 = 30 1/s for the spool model. With
    these, the regulated BSTDNDO loop is stable at its fixed point, with and without the
    experiments' ADS gain (``loop.loop_check.sampled_loop_eigenvalues``; the tests check
    the margin). In the "paper" structure faster spool-model gains (100 1/s) destabilise
    the hydraulic mode once ADS is on.
    """

    k_o1: float = gain_field(100.0, "1/s", "pressure error gain (e_o1 = p2 - p_d)")
    k_o2: float = gain_field(
        30.0, "1/s", "spool position error gain (e_o2), structure 'paper' only")
    k_o3: float = gain_field(
        30.0, "1/s", "spool velocity error gain (e_o3), structure 'paper' only")
    coupling_o12: float = gain_field(
        1e-14, "1/Pa^2",
        "weight ratio w_o12 of the e_o1*e_o2 cross term; about (k_o1/d1)^2 at 25 bar",
    )
    coupling_o23: float = gain_field(
        1.0, "1/s^2", "weight ratio w_o23 of the e_o2*e_o3 cross term"
    )
    td_speed: float = gain_field(
        200.0, "1/s", "TD speed r for p_d, alpha_o1, alpha_o2, structure 'paper' only")
    pressure_margin: float = gain_field(
        1e6, "Pa", "p_d is kept within [p_0 + margin, p_s - margin]"
    )
    valve_lead: float = gain_field(
        0.0, "1", "share of valve 2's first-order lag compensated (0 off, 1 full), 'exact'")

    def __post_init__(self) -> None:
        check_finite_fields(self)
        for name in ("k_o1", "k_o2", "k_o3", "td_speed"):
            require_positive(name, getattr(self, name), "1/s")
        if not 0.0 <= self.valve_lead <= 1.0:
            raise ValueError(f"'valve_lead' = {self.valve_lead!r} (1) must lie in [0, 1]")
        require_non_negative("coupling_o12", self.coupling_o12, "1/Pa^2")
        require_non_negative("coupling_o23", self.coupling_o23, "1/s^2")
        require_non_negative("pressure_margin", self.pressure_margin, "Pa")


def validate_meter_out(gains: MeterOutGains, td_exponent: float, disc: Discretisation,
                       supply: float, tank: float, structure: str = "exact") -> None:
    """Raise ValueError for meter-out settings that cannot run at Ts.

    Parameters
    ----------
    gains : MeterOutGains
        The regulator's gains and the ADS pressure margin.
    td_exponent : float
        The power α of the TDs' fal, dimensionless (checked for ``"paper"`` only).
    disc : Discretisation
        The sample time Ts (s), the TD substeps and the TD scaling.
    supply : float
        The supply pressure p_s, Pa.
    tank : float
        The tank pressure p_0, Pa.
    structure : str
        ``"exact"`` (default) or ``"paper"``; only ``"paper"`` runs a TD to check.

    Raises
    ------
    ValueError
        If the ``"paper"`` structure's TD is ill-posed or unstable at Ts
        (:func:`~smehs_sym.controllers.td.validate_td`), or the pressure margin leaves no
        range between tank and supply.
    """
    if structure == "paper":
        validate_td("td_speed_o", gains.td_speed, td_exponent, disc.sample_time,
                    disc.td_substeps, disc.td_scaling)
    if not tank + gains.pressure_margin < supply - gains.pressure_margin:
        raise ValueError(
            f"'pressure_margin' = {gains.pressure_margin!r} Pa leaves no pressure range "
            f"between tank ({tank!r} Pa) and supply ({supply!r} Pa)"
        )


def set_point_bounds(g: dict[str, ca.SX], P: SymbolicParameters) -> tuple[ca.SX, ca.SX]:
    """[p_0 + margin, p_s − margin], Pa: the range of p2 valve 2 can hold.

    Parameters
    ----------
    g : dict[str, ca.SX]
        The meter-out gain symbols by field name (``pressure_margin`` is used, Pa).
    P : SymbolicParameters
        The controller's rig parameters (supply and tank pressures, Pa).

    Returns
    -------
    (low, high) : tuple of ca.SX
        The lower and upper bound, Pa.
    """
    return (P.tank_pressure + g["pressure_margin"], P.supply_pressure - g["pressure_margin"])


def ads_reference(
    p2_set: ca.SX, acceleration: ca.SX, ads_gain: ca.SX, bounds: tuple[ca.SX, ca.SX]
) -> ca.SX:
    """p_d = p2_set + K_a·â, limited to ``bounds`` (eq. 11 with H_af = K_a·s²).

    Parameters
    ----------
    p2_set : ca.SX
        The meter-out pressure set-point, Pa.
    acceleration : ca.SX
        The estimate â of the rod acceleration, m/s².
    ads_gain : ca.SX
        The ADS gain K_a, Pa·s²/m (0 disables ADS).
    bounds : tuple of ca.SX
        ``(low, high)``, Pa (:func:`set_point_bounds`).

    Returns
    -------
    ca.SX
        The pressure reference p_d, Pa.
    """
    return clip(p2_set + ads_gain * acceleration, bounds[0], bounds[1])


@shared_docs
def pressure_regulator(
    ctx: LawContext, g: dict[str, ca.SX], td_exponent: ca.SX, zones: dict[str, ca.SX],
    inputs: Inputs, spools: SpoolModels, x_hat: ca.SX, theta_o1: ca.SX, p_d: ca.SX,
    P: SymbolicParameters, p_nominal: ca.SX, disc: Discretisation,
) -> tuple[ca.SX, dict[str, ca.SX]]:
    """Raw command u2 of the meter-out pressure regulator and its diagnostics.

    The ``"paper"`` structure (module docstring): three backstepping steps on p2, the
    spool position and its velocity, with TD-filtered derivatives.

    Parameters
    ----------
    ctx : LawContext
        The law's context (the TDs' states are declared on it).
    g : dict[str, ca.SX]
        The meter-out gain symbols by field name (:class:`MeterOutGains`).
    td_exponent : ca.SX
        The power α of the TDs' fal, dimensionless.
    zones : dict[str, ca.SX]
        The TD linear zones by quantity (``"pressure"`` Pa, ``"spool"`` 1,
        ``"spool_rate"`` 1/s).
    inputs : Inputs
        This sample's checked measurements and references (p2, Pa).
    spools : SpoolModels
        The controller's spool estimates (x_v2 normalised, 1; v_v2, 1/s).
    x_hat : ca.SX
        The controller's estimate of the plant state, ``model.STATES`` order (SI units).
    theta_o1 : ca.SX
        The NDO's estimate of the lumped disturbance on ṗ2, Pa/s.
    p_d : ca.SX
        The pressure reference, Pa.
    {{P, p_nominal (by name)}}
    disc : Discretisation
        The sample time and the TD settings.

    Returns
    -------
    (u2, diagnostics) : tuple
        The raw meter-out valve command (normalised, 1; not yet limited) and a dict of
        ``e_o1`` (Pa), ``alpha_o1`` (1), ``alpha_o2`` (1/s) and ``d1`` (Pa/s per unit
        opening).
    """
    _p_d_f, p_d_rate = differentiate(ctx, "p_d", "Pa", p_d, g["td_speed"], td_exponent,
                                     zones["pressure"], disc)
    e_o1 = inputs.p2 - p_d
    base, gain_supply, gain_tank = spool_flow_split(x_hat, p_nominal, P2_INDEX, X_V2_INDEX)
    floor = 1e-3 * gain_tank + 1.0  # Pa/s per unit opening; keeps the inverse finite
    wanted = -g["k_o1"] * e_o1 + p_d_rate - theta_o1
    alpha_o1_raw, d1 = invert_flow_split(wanted, base, gain_supply, gain_tank, floor)
    alpha_o1 = clip(alpha_o1_raw, -1, 1)
    _a, alpha_o1_rate = differentiate(ctx, "alpha_o1", "1", alpha_o1, g["td_speed"],
                                      td_exponent, zones["spool"], disc)
    e_o2 = spools.x_v2 - alpha_o1
    alpha_o2 = -g["k_o2"] * e_o2 + alpha_o1_rate - g["coupling_o12"] * d1 * e_o1
    _b, alpha_o2_rate = differentiate(ctx, "alpha_o2", "1/s", alpha_o2, g["td_speed"],
                                      td_exponent, zones["spool_rate"], disc)
    e_o3 = spools.v_v2 - alpha_o2
    free, d2 = spool_command_split(spools.x_v2, spools.v_v2, 2, P)
    u2 = ((-g["k_o3"] * e_o3 - g["coupling_o23"] * e_o2 + alpha_o2_rate - free)
          / ca.fmax(d2, 1e-9))  # d2 = K_s2·ω_v2² > 0; guarded for any pc
    diag = {"e_o1": e_o1, "alpha_o1": alpha_o1, "alpha_o2": alpha_o2, "d1": d1}
    return u2, diag


@shared_docs
def exact_pressure_regulator(
    g: dict[str, ca.SX], signals: ModelSignals, set_point: ca.SX, ads_gain: ca.SX,
    bounds: tuple[ca.SX, ca.SX], P: SymbolicParameters, p_nominal: ca.SX,
    roles: MeteringRoles,
) -> tuple[ca.SX, ca.SX, dict[str, ca.SX]]:
    """Raw meter-out command, p_d and diagnostics of the "exact" regulator.

    The regulator of the module docstring, on the chamber that meters out in ``roles``.
    p_d = set-point + s·K_a·â with â = f2(s) + θ_i2 the controller's acceleration estimate
    and s = +1 on p2 (extending) or −1 on p1 (retracting: the cap side's pressure force
    is the damping force then, the added mass K_a·A1), written on the symbols of
    ``signals`` so that ṗ_d is its exact derivative.

    Parameters
    ----------
    g : dict[str, ca.SX]
        The meter-out gain symbols by field name (:class:`MeterOutGains`).
    signals : ModelSignals
        The signal symbols, their rates along the nominal model and this sample's values.
    set_point : ca.SX
        The meter-out chamber's pressure set-point, Pa.
    ads_gain : ca.SX
        The ADS gain K_a, Pa·s²/m.
    bounds : tuple of ca.SX
        ``(low, high)`` limits of p_d, Pa.
    {{P, p_nominal (by name)}}
    roles : MeteringRoles
        Which chamber meters out at this sample.

    Returns
    -------
    (command, p_d, diagnostics) : tuple
        The raw meter-out valve command (normalised, 1; not yet limited), the pressure
        reference p_d (Pa) and a dict of ``e_o1`` (Pa), ``alpha_o1`` (the wanted opening,
        1) and ``d1`` (Pa/s per unit opening), all at this sample's values.
    """
    s = signals
    x = s.plant_state()
    acceleration = nominal_rates(x, p_nominal)[1] + s["theta_i2"]
    sign = roles.pick(ca.SX(1), ca.SX(-1))
    p_d = ads_reference(set_point, sign * acceleration, ads_gain, bounds)
    e_o1 = roles.pick(s["p2"], s["p1"]) - p_d
    splits = {idx: spool_flow_split(x, p_nominal, idx, spool)
              for idx, spool in ((P2_INDEX, X_V2_INDEX), (P1_INDEX, X_V1_INDEX))}
    base, gain_supply, gain_tank = (roles.pick(a, b) for a, b in
                                    zip(splits[P2_INDEX], splits[P1_INDEX]))
    floor = 1e-3 * gain_tank + 1.0  # Pa/s per unit opening; keeps the inverse finite
    theta = roles.pick(s["theta_o1"], s["theta_i3"])
    wanted = -g["k_o1"] * e_o1 + s.ddt(p_d) - theta
    opening_raw, d1 = invert_flow_split(wanted, base, gain_supply, gain_tank, floor)
    opening = clip(opening_raw, -1, 1)
    lag = roles.pick(2 * P.meter_out_valve_damping / P.meter_out_valve_natural_frequency,
                     2 * P.meter_in_valve_damping / P.meter_in_valve_natural_frequency)
    valve_gain = roles.pick(P.meter_out_valve_gain, P.meter_in_valve_gain)
    command = (opening + g["valve_lead"] * lag * s.ddt(opening)) / ca.fmax(valve_gain, 1e-9)
    u_out, p_d_value, e_value, opening_value, d1_value = s.evaluate(
        command, p_d, e_o1, opening, d1)
    diag = {"e_o1": e_value, "alpha_o1": opening_value, "d1": d1_value}
    return u_out, p_d_value, diag
