"""What every valve-1 position controller (BSTDNDO, SMC) composes around its law.

The position controllers differ only in how they compute the raw meter-in command u1.
Everything around that is the same and lives here once:

* **Construction** (:func:`build_position_controller`): the checks of ``meter_out`` and
  K_a, the :class:`~smehs_sym.controllers.frontend.Discretisation`, the entries of
  ``pc`` in the order controller gains, meter-out gains (prefix ``mo_``), ``ads_gain``,
  front-end settings, nominal rig, and a validator that re-runs the controller's own
  validation on a new ``pc``.
* **Front end of one sample** (:func:`read_front_end`): checked inputs, spool models,
  rod velocity and acceleration and the three NDO estimates
  (:func:`~smehs_sym.controllers.frontend.rod_motion`), ẋ_d and ẍ_d from a TD on x_d,
  the estimate x̂, the nominal rates and their Jacobian at x̂, and the signals with
  their rates along the model for exact derivatives
  (:mod:`~smehs_sym.controllers.derivatives`).
* **Valve 2 and safe commands** (:func:`finish_position_loop`): the ADS reference
  p_d = p2_set + K_a·â (eq. 11), the meter-out regulator of the chosen structure or
  u2 = −1 (paper §5.2), then :func:`~smehs_sym.controllers.frontend.finish_commands`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, fields

import casadi as ca
import numpy as np

from smehs_sym.controllers.base import DiscreteController
from smehs_sym.controllers.builder import ControllerBuilder, LawContext, require_non_negative
from smehs_sym.controllers.channels import differentiate_twice, zones
from smehs_sym.controllers.commands import SpoolModels, finish_commands, spool_models
from smehs_sym.controllers.derivatives import ModelSignals, model_signals
from smehs_sym.controllers.discretisation import Discretisation
from smehs_sym.controllers.frontend import FrontEndGains
from smehs_sym.controllers.measurements import Inputs, read_inputs
from smehs_sym.controllers.meter_out import (
    METER_OUT_MODES,
    STRUCTURES,
    MeterOutGains,
    ads_reference,
    exact_pressure_regulator,
    pressure_regulator,
    set_point_bounds,
    validate_meter_out,
)
from smehs_sym.controllers.ndo import validate_ndo
from smehs_sym.controllers.nominal import (
    nominal_rate_jacobian,
    validate_spool_model,
    validate_valve_sampling,
)
from smehs_sym.controllers.rod_motion import RodMotion, rod_motion
from smehs_sym.controllers.roles import MeteringRoles, metering_roles
from smehs_sym.controllers.sensor_lag import remember_pressure_slopes, undo_pressure_lag
from smehs_sym.controllers.shared_docs import shared_docs
from smehs_sym.plant.model import SymbolicParameters
from smehs_sym.plant.params import RigParameters

REFERENCE_NAMES = ("x_d", "p2_set")
"""References of a controller for one direction (extending): position and p2 set-point."""
REFERENCE_NAMES_BOTH_DIRECTIONS = ("x_d", "p2_set", "p1_set")
"""References of a controller whose roles follow the motion: the meter-out set-point is
p2_set while extending and p1_set while retracting."""

Validation = Callable[[object, MeterOutGains | None, FrontEndGains, RigParameters,
                       Discretisation],
                      None]


@dataclass(frozen=True)
class LoopSymbols:
    """The ``pc`` symbols a position law reads, by group.

    Attributes
    ----------
    gains, meter_out, front_end : dict[str, ca.SX]
        Controller gains, meter-out gains (by field name, without the ``mo_`` prefix;
        empty for a controller with its own pressure loop), front-end settings.
    ads_gain : ca.SX
        K_a, Pa·s²/m.
    rig : ca.SX
        The nominal rig parameters in ``RigParameters.field_names()`` order.
    """

    gains: dict[str, ca.SX]
    meter_out: dict[str, ca.SX]
    ads_gain: ca.SX
    front_end: dict[str, ca.SX]
    rig: ca.SX


def _gains_from_vector(values: np.ndarray, names: tuple[str, ...], cls: type,
                       prefix: str = "") -> object:
    index = {n: k for k, n in enumerate(names)}
    return cls(**{f.name: float(values[index[prefix + f.name]]) for f in fields(cls)})


def build_position_controller(
    name: str,
    gains: object,
    validate: Validation,
    law: Callable[[LawContext, LoopSymbols, Discretisation, str, str],
                  tuple[ca.SX, dict[str, ca.SX]]],
    nominal: RigParameters,
    sample_time: float,
    meter_out: str,
    ads_gain: float,
    meter_out_gains: MeterOutGains | None,
    front_end: FrontEndGains,
    td_scaling: str,
    ndo_method: str,
    td_substeps: int,
    spool_model_substeps: int,
    velocity_estimator: str,
    structure: str = "exact",
    directions: str = "extend",
    disturbance_rates: str = "held",
    spool_model: str = "rk4",
    pressure_sensor_lag: float = 0.0,
    td_acceleration: str = "state",
) -> DiscreteController:
    """Check the settings, declare ``pc`` and build the controller around ``law``.

    Parameters
    ----------
    name : str
        Controller name (a C identifier).
    gains : object
        The controller's gains dataclass (its fields become the head of ``pc``).
    validate : callable
        ``validate(gains, meter_out_gains, front_end, nominal, disc)`` raising
        ValueError for settings that cannot run; called now and by the validator on
        every new ``pc`` (with the gains rebuilt from it).
    law : callable
        ``law(ctx, symbols, disc, meter_out, structure) -> (commands, diagnostics)``.
    nominal, sample_time, meter_out, ads_gain, meter_out_gains, front_end
        As in :func:`~smehs_sym.controllers.bstdndo.bstdndo_controller`.
    td_scaling, ndo_method, td_substeps, spool_model_substeps, velocity_estimator
        See :class:`~smehs_sym.controllers.frontend.Discretisation`.
    structure : {"exact", "paper"}
        Which meter-out regulator (and, for BSTDNDO, which position law) is built.
    directions : {"extend", "both"}
        The paper's extending roles only, or roles that follow the demanded motion
        (:func:`~smehs_sym.controllers.frontend.metering_roles`; needs ``"exact"``).
    disturbance_rates : {"held", "observed"}
        The exact derivatives hold the NDO estimates constant (default, the paper) or
        use their rate estimates (see :class:`~smehs_sym.controllers.frontend.Discretisation`).
    spool_model : {"rk4", "exact"}
        Discretisation of the controller's spool models (same class).
    pressure_sensor_lag : float
        τ of the pressure transducers, s (0: readings taken as pressures; see
        :mod:`~smehs_sym.controllers.sensor_lag`).
    td_acceleration : {"state", "step"}
        How ẍ_d is taken from the reference TD (same class).

    Returns
    -------
    DiscreteController
        With ``pc`` = gains, meter-out gains (prefix ``mo_``), ``ads_gain``, front-end
        settings, nominal rig parameters.

    Raises
    ------
    ValueError
        Naming the field, value and unit: an unknown ``meter_out``, a K_a that is not
        finite or negative, or whatever ``validate`` rejects.
    """
    if meter_out not in METER_OUT_MODES:
        raise ValueError(f"'meter_out' = {meter_out!r} must be one of {METER_OUT_MODES}")
    if structure not in STRUCTURES:
        raise ValueError(f"'structure' = {structure!r} must be one of {STRUCTURES}")
    if not np.isfinite(ads_gain):
        raise ValueError(f"'ads_gain' = {ads_gain!r} Pa*s^2/m is not finite")
    require_non_negative("ads_gain", ads_gain, "Pa*s^2/m")
    disc = Discretisation(sample_time, td_scaling, td_substeps, ndo_method,
                          spool_model_substeps, velocity_estimator, directions,
                          disturbance_rates, spool_model, pressure_sensor_lag,
                          td_acceleration)
    if directions == "both" and structure != "exact":
        raise ValueError("'directions' = 'both' needs structure = 'exact' (the paper's "
                         "literal law is written for extension only)")
    if disturbance_rates == "observed" and structure != "exact":
        raise ValueError("'disturbance_rates' = 'observed' needs structure = 'exact' (the "
                         "paper's literal law takes its derivatives from TDs)")
    validate(gains, meter_out_gains, front_end, nominal, disc)

    b = ControllerBuilder(name, REFERENCE_NAMES if directions == "extend"
                          else REFERENCE_NAMES_BOTH_DIRECTIONS)
    g = b.gains(gains)
    # A controller with a meter-out regulator of its own (the cascade) has no mo_ block.
    mo = {} if meter_out_gains is None else b.gains(meter_out_gains, prefix="mo_")
    k_a = b.parameter("ads_gain", ads_gain, "Pa*s^2/m",
                      "ADS gain K_a: p2 set-point raised by K_a times the rod acceleration")
    fe = b.gains(front_end)
    p_nom = b.rig(nominal)
    symbols = LoopSymbols(g, mo, k_a, fe, p_nom)
    gains_class = type(gains)

    def step_law(ctx: LawContext) -> tuple[ca.SX, dict[str, ca.SX]]:
        return law(ctx, symbols, disc, meter_out, structure)

    names_cache: list[tuple[str, ...]] = []

    def validator(pc: np.ndarray) -> None:
        names = names_cache[0]
        index = {n: k for k, n in enumerate(names)}
        rig = RigParameters(**{n: float(pc[index[n]]) for n in RigParameters.field_names()})
        controller_gains = _gains_from_vector(pc, names, gains_class)
        mg = (None if meter_out_gains is None
              else _gains_from_vector(pc, names, MeterOutGains, prefix="mo_"))
        fg = _gains_from_vector(pc, names, FrontEndGains)
        require_non_negative("ads_gain", float(pc[index["ads_gain"]]), "Pa*s^2/m")
        validate(controller_gains, mg, fg, rig, disc)

    controller = b.build(step_law, disc.sample_time, validator)
    names_cache.append(controller.parameter_names)
    return controller


@dataclass
class FrontEndSignals:
    """What a position law starts from at one sample.

    Attributes
    ----------
    P : SymbolicParameters
        Attribute access to the nominal rig symbols.
    zones : dict[str, ca.SX]
        TD linear zones by quantity.
    set_point_bounds : tuple[ca.SX, ca.SX]
        Range of p2 valve 2 can hold, Pa.
    inputs : Inputs
        Checked measurements and references, fault state.
    spools : SpoolModels
        The controller's spool models.
    motion : RodMotion
        v̂, â, the NDO estimates, x̂ and the nominal rates at x̂.
    v_d, a_d : ca.SX
        ẋ_d (the TD's rate output, m/s) and ẍ_d (its rate of change, m/s²).
    jacobian : ca.SX
        Jacobian in x of the nominal rates at x̂.
    signals : ModelSignals
        The signals with their rates along the model, for exact derivatives.
    roles : MeteringRoles
        Which valve meters in and which out at this sample.
    """

    P: SymbolicParameters
    zones: dict[str, ca.SX]
    set_point_bounds: tuple[ca.SX, ca.SX]
    inputs: Inputs
    spools: SpoolModels
    motion: RodMotion
    v_d: ca.SX
    a_d: ca.SX
    jacobian: ca.SX
    signals: ModelSignals
    roles: MeteringRoles

    @property
    def v_hat(self) -> ca.SX:
        """Rod velocity estimate, m/s."""
        return self.motion.v_hat

    @property
    def a_hat(self) -> ca.SX:
        """Rod acceleration estimate, m/s²."""
        return self.motion.a_hat

    @property
    def x_hat(self) -> ca.SX:
        """The controller's state estimate (x_L, v̂, p1, p2, spool models)."""
        return self.motion.x_hat

    @property
    def rates(self) -> ca.SX:
        """Nominal plant rates at x̂ (no load)."""
        return self.motion.rates


def read_front_end(ctx: LawContext, sym: LoopSymbols, disc: Discretisation,
                   meter_out: str = "regulate") -> FrontEndSignals:
    """Inputs, spool models, rod motion, ẋ_d, ẍ_d (TD ``x_d``) and the model at x̂.

    Uses the controller gains ``td_exponent`` (α of every TD) and ``td_speed`` (the TD
    on x_d). With ``disc.pressure_sensor_lag`` > 0 the readings' lag is undone first
    (:mod:`~smehs_sym.controllers.sensor_lag`), for p2 only while valve 2 regulates
    (``meter_out="regulate"``): held fully open to tank, p2 sits at tank pressure, its
    lag costs nothing and undoing it only multiplies the reading noise
    (:func:`~smehs_sym.controllers.sensor_lag.noise_gain`, 2.3× at 1.5 ms and
    Ts = 1 ms), which the tracking run would pay for.

    Parameters
    ----------
    ctx : LawContext
        The step being built.
    sym : LoopSymbols
        The ``pc`` symbols.
    disc : Discretisation
        Structural choices (Ts, estimators, the sensors' lag).
    meter_out : {"regulate", "full_open"}
        What valve 2 does.

    Returns
    -------
    FrontEndSignals
    """
    P = SymbolicParameters(sym.rig)
    z = zones(sym.front_end)
    alpha = sym.gains["td_exponent"]
    bounds = set_point_bounds(sym.meter_out or sym.gains, P)
    inp = read_inputs(ctx, P, sym.front_end["fault_limit"], bounds,
                      sym.front_end["stroke_margin"])
    tau = disc.pressure_sensor_lag
    if tau > 0.0:  # the transducers' lag undone before anything reads p1, p2
        both = meter_out == "regulate"
        p_hat = undo_pressure_lag(ctx, (inp.p1, inp.p2) if both else (inp.p1,), tau,
                                  disc.sample_time)
        inp = dataclasses.replace(inp, p1=p_hat[0], p2=p_hat[1] if both else inp.p2)
    spools = spool_models(ctx, inp, sym.rig, P)
    motion = rod_motion(ctx, inp, spools, sym.rig, sym.front_end, alpha, disc)
    if tau > 0.0:
        remember_pressure_slopes(ctx, (motion.rates[2] + motion.theta_i3,
                                       motion.rates[3] + motion.theta_o1)[:len(p_hat)])
    r = sym.gains["td_speed"]
    xd_f, v_d, a_d = differentiate_twice(ctx, "x_d", "m", inp.x_d, r, alpha, z["position"],
                                         disc)
    jac = nominal_rate_jacobian(motion.x_hat, sym.rig)
    values = dict(zip(("x_L", "v_L", "p1", "p2", "x_v1", "v_v1", "x_v2", "v_v2"),
                      ca.vertsplit(motion.x_hat)))
    values.update(x_d=inp.x_d, v_d=v_d, a_d=a_d, theta_i2=motion.theta_i2,
                  theta_i3=motion.theta_i3, theta_o1=motion.theta_o1)
    signals = model_signals(
        sym.rig, r, values,
        None if disc.disturbance_rates == "held" else tuple(
            zip(motion.theta_rates, (sym.front_end[n] for n in ("eta_i2", "eta_i3",
                                                                  "eta_o1")))))
    roles = metering_roles(ctx, inp, sym.front_end, disc)
    return FrontEndSignals(P, z, bounds, inp, spools, motion, v_d, a_d, jac, signals,
                           roles)


def meter_out_reference(front: FrontEndSignals) -> ca.SX:
    """The meter-out set-point of the current roles (p2_set extending, p1_set
    retracting), moved over the transfer time from the chamber's pressure at the last
    role switch (bumpless).

    Parameters
    ----------
    front : FrontEndSignals
        This sample's front-end signals (inputs and metering roles).

    Returns
    -------
    ca.SX
        The meter-out pressure reference before ADS, Pa.
    """
    inp, roles = front.inputs, front.roles
    target = (inp.p2_set if inp.p1_set is None
              else roles.pick(inp.p2_set, inp.p1_set))
    return roles.transfer * target + (1 - roles.transfer) * roles.pressure_at_switch


def assign_commands(roles: MeteringRoles, meter_in: ca.SX, meter_out: ca.SX
                    ) -> tuple[ca.SX, ca.SX]:
    """(u1, u2) from the meter-in and meter-out commands of the current roles.

    Parameters
    ----------
    roles : MeteringRoles
        This sample's metering roles.
    meter_in, meter_out : ca.SX
        The commands of the meter-in and the meter-out valve, 1.

    Returns
    -------
    tuple[ca.SX, ca.SX]
        The commands of valve 1 and valve 2, 1.
    """
    return roles.pick(meter_in, meter_out), roles.pick(meter_out, meter_in)


def validate_front_end(front_end: FrontEndGains, td_exponent: float, disc: Discretisation
                       ) -> None:
    """Raise ValueError for front-end settings that cannot run at Ts (NDOs, TDs).

    Parameters
    ----------
    front_end : FrontEndGains
        NDO gains (1/s) and the measurement TD speed (1/s).
    td_exponent : float
        Exponent α of the TDs' fal, 1.
    disc : Discretisation
        Ts, s, and the NDO/TD discretisation choices.

    Raises
    ------
    ValueError
        Naming the field, its value and unit, for a gain the discretisation cannot run.
    """
    from smehs_sym.controllers.td import validate_td

    ts = disc.sample_time
    for name in ("eta_i2", "eta_i3", "eta_o1"):
        validate_ndo(name, getattr(front_end, name), ts, disc.ndo_method)
    if disc.velocity_estimator == "td":
        validate_td("measurement_td_speed", front_end.measurement_td_speed, td_exponent, ts,
                    disc.td_substeps, disc.td_scaling)


@shared_docs
def validate_position_loop(gains: object, meter_out_gains: MeterOutGains | None,
                           front_end: FrontEndGains, nominal: RigParameters,
                           disc: Discretisation) -> None:
    """The checks every position controller with one reference TD runs, in this order.

    The reference TD (``gains.td_speed``, ``gains.td_exponent``), the front end, the
    valves' sampling, the meter-out regulator (unless ``meter_out_gains`` is None: a
    controller with its own pressure loop) and the spool models.

    Parameters
    ----------
    gains : object
        The controller's gains (with ``td_speed``, 1/s, and ``td_exponent``, 1).
    meter_out_gains : MeterOutGains or None
        The meter-out regulator's gains, or None.
    {{validator}}
    """
    from smehs_sym.controllers.td import validate_td

    ts = disc.sample_time
    validate_td("td_speed", gains.td_speed, gains.td_exponent, ts, disc.td_substeps,
                disc.td_scaling)
    validate_front_end(front_end, gains.td_exponent, disc)
    validate_valve_sampling(nominal, ts)
    if meter_out_gains is not None:
        validate_meter_out(meter_out_gains, gains.td_exponent, disc,
                           nominal.supply_pressure, nominal.tank_pressure)
    validate_spool_model(nominal, ts, disc.spool_model_substeps, disc.spool_model)


@shared_docs
def finish_position_loop(
    ctx: LawContext, sym: LoopSymbols, front: FrontEndSignals, raw_u1: ca.SX,
    disc: Discretisation, meter_out: str, structure: str = "exact",
    raw_u2: ca.SX | None = None, p_d: ca.SX | None = None,
) -> tuple[ca.SX, ca.SX, dict[str, ca.SX]]:
    """The meter-out valve and the safe commands: ``(commands, p_d, diagnostics)``.

    ``raw_u1`` is the law's command of the *meter-in* valve (valve 1 while extending,
    valve 2 while retracting). The meter-out valve gets u = −1 (fully open to tank,
    ``meter_out="full_open"``) or the regulator of ``structure`` on p_d = set-point
    ± K_a·â (eq. 11; + on p2 extending, − on p1 retracting) — unless the law brings its
    own meter-out command ``raw_u2`` and ``p_d`` (the cascade's pressure loop). Then both
    commands are made safe and the spool models advanced. ``diagnostics`` are the
    spool-model openings, the regulator's diagnostics, the role state, the fault state
    and ``saturated``, in that order.

    Parameters
    ----------
    {{ctx}}
    sym : LoopSymbols
        The ``pc`` symbols of the law (meter-out gains, K_a, rig).
    front : FrontEndSignals
        This sample's front-end signals (:func:`read_front_end`).
    raw_u1 : ca.SX
        The law's meter-in command, 1 (unclipped).
    disc : Discretisation
        Ts, s, and the structural choices.
    meter_out : str
        ``"regulate"`` (a pressure regulator on p_d) or ``"full_open"`` (u = −1).
    structure : {"exact", "paper"}
        ``"exact"``: the exact-derivative regulator; ``"paper"``: the TD-based
        :func:`pressure_regulator` on the ADS reference.
    raw_u2 : ca.SX or None
        The law's own meter-out command, 1, or None to use the regulator.
    p_d : ca.SX or None
        The law's own meter-out pressure reference, Pa (with ``raw_u2``), or None.

    Returns
    -------
    tuple[ca.SX, ca.SX, dict[str, ca.SX]]
        The commands (u1, u2) as a 2-vector (1, in [−1, 1]), p_d (Pa) and the
        diagnostics by name.
    """
    inp, spools, roles = front.inputs, front.spools, front.roles
    if raw_u2 is not None:
        out_raw, mo_diag = raw_u2, {}
    elif meter_out == "regulate" and structure == "exact":
        out_raw, p_d, mo_diag = exact_pressure_regulator(
            sym.meter_out, front.signals, meter_out_reference(front), sym.ads_gain,
            front.set_point_bounds, front.P, sym.rig, roles)
    else:
        p_d = ads_reference(inp.p2_set, front.a_hat, sym.ads_gain, front.set_point_bounds)
        if meter_out == "regulate":
            out_raw, mo_diag = pressure_regulator(
                ctx, sym.meter_out, sym.gains["td_exponent"], front.zones, inp, spools,
                front.x_hat, front.motion.theta_o1, p_d, front.P, sym.rig, disc)
        else:
            out_raw, mo_diag = ca.SX(-1.0), {}
    if p_d is None:
        p_d = meter_out_reference(front)
    u1_raw, u2_raw = assign_commands(roles, raw_u1, out_raw)
    u1, u2, saturated = finish_commands(ctx, u1_raw, u2_raw, inp, spools, front.P, disc)
    role_diag = ({"extending": roles.extending, "role_switches": roles.switches}
                 if disc.directions == "both" else {})
    diag = {
        "model_x_v1": spools.x_v1, "model_x_v2": spools.x_v2,
        **mo_diag, **role_diag,
        "fault": inp.fault, "fault_count": inp.fault_count, "fallback": inp.fallback,
        "saturated": saturated,
    }
    return ca.vertcat(u1, u2), p_d, diag
