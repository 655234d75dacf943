"""BSTDNDO: backstepping with a tracking differentiator and disturbance observers.

Meter-in position loop on valve 1, paper eqs. (30)–(44), on the subsystem eq. (23) with
the nominal terms taken from the controller's own plant model
(:mod:`smehs_sym.controllers.nominal`). Two structures (``structure=``):

**"exact"** (default). Steps 1–3 of the paper, with the derivatives of the virtual
controls taken exactly along the controller's model (:mod:`.derivatives`) instead of
from TDs, and the servo valve inverted to first order instead of by steps 4–5::

    e1 = x_L − x_d,            α1 = −k1·e1 + ẋ_d                               (30)–(31)
    e2 = v̂ − α1,   c1·α2 + f2 + θ̂_i2 = −k2·e2 − w12·e1 + α̇1                      (34)
    e3 = p1 − α2,  f3(α3) + θ̂_i3 = −k3·e3 − w23·c1·e2 + α̇2                       (37)
    u1 = min(max(α3 + λ_v·(2ξ_v1/ω_v1)·α̇3, −1 + w−), 1 − w+) / K_s1

f2 is the nominal acceleration without load (the load lands in θ_i2), f3(x_v) the
nominal ṗ1 at opening x_v, inverted exactly for the land α3 opens (eq. 3); ẋ_d and ẍ_d
come from the paper's TD on the x_d samples (§4.2), v̂ and the NDO estimates θ̂ from the
front end (:func:`~smehs_sym.controllers.frontend.rod_motion`). The valve's
second-order lag (eq. 17) is compensated by the lead term, λ_v = ``valve_lead`` ∈ [0, 1]
(1: the first-order part 2ξ/ω of the lag is cancelled). The bounds w± are the
overshoot guard (:class:`OvershootGuard`, default on; ``overshoot_guard=None`` drops
them, w± = 0): the valve may not open towards an overshoot the rod is still growing.
Why not steps 4–5: the spools are not measured, so e4 and e5 are errors of a model the
controller drives itself; with TD-filtered α̇3, α̇4 they act as a slow filter on the
command (k4 = k5 = 20 1/s gave the loop a mode decaying at 6–7 1/s), while this form
leaves the loop at its design speed (slowest mode 34–43 1/s on the paper rig; see
``docs/controllers.md``).

**"paper"**. The paper's five steps as printed, with α̇1…α̇4 from TDs at
``virtual_control_td_speed`` and steps 4–5 on the controller's spool model::

    e4 = x̂_v1 − α3,                α4 = −k4·e4 + α̇3 − w34·c3·e3                    (40)
    e5 = v̂_v1 − α4,  c5·u1 + (c6·x̂_v1 + c7·v̂_v1) = −k5·e5 − w45·e4 + α̇4           (44)

In both, w12, w23, w34, w45 are the ratios of consecutive Lyapunov weights (the paper's
V = ½Σe_i² implies w = 1 in mixed units; w34 = (k3/c3)² ≈ 4e-14 1/Pa² keeps −c3·e3 from
demanding ~1e12 1/s of spool speed per kPa), α2 is limited to [p_0, p_s] and α3 to
[−1, 1]: what chamber 1 and the spool can do.

Valve 2 either runs the meter-out pressure regulator of the same structure on
p_d = p2_set + K_a·â (ADS, :mod:`smehs_sym.controllers.meter_out`) or is held fully open
to tank, u2 = −1 (the paper's tracking experiment, §5.2).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import casadi as ca

from smehs_sym.controllers.base import DiscreteController
from smehs_sym.controllers.builder import (
    LawContext,
    check_finite_fields,
    gain_entries,
    gain_field,
    require_non_negative,
    require_positive,
)
from smehs_sym.controllers.channels import differentiate
from smehs_sym.controllers.discretisation import Discretisation
from smehs_sym.controllers.frontend import FrontEndGains
from smehs_sym.controllers.meter_out import MeterOutGains, validate_meter_out
from smehs_sym.controllers.nominal import (
    clip,
    invert_flow_split,
    spool_command_split,
    spool_flow_split,
    validate_spool_model,
    validate_valve_sampling,
)
from smehs_sym.controllers.position_loop import (
    REFERENCE_NAMES as REFERENCE_NAMES,  # re-exported: the references of this controller
)
from smehs_sym.controllers.position_loop import (
    FrontEndSignals,
    LoopSymbols,
    build_position_controller,
    finish_position_loop,
    read_front_end,
    validate_front_end,
)
from smehs_sym.controllers.shared_docs import shared_docs
from smehs_sym.controllers.td import validate_td, validate_td_exponent
from smehs_sym.plant.params import PAPER_RIG, RigParameters

P1_INDEX, X_V1_INDEX = 2, 4  # in the plant state x
P2_INDEX, X_V2_INDEX = 3, 6


@dataclass(frozen=True)
class BstdndoGains:
    """Gains of the BSTDNDO position loop (paper §5.2 where given).

    k1, k2, k3, r (``td_speed``, the TD of the reference x_d) and α (``td_exponent``)
    are the paper's; its observer gains η live in
    :class:`~smehs_sym.controllers.frontend.FrontEndGains`. ``valve_lead`` acts in the
    "exact" structure; k4, k5 (not given in the paper) and ``virtual_control_td_speed``
    only in the "paper" structure, where they were chosen with the sampled loop at its
    fixed point (``loop_check``).
    """

    k1: float = gain_field(55.0, "1/s", "position error gain, eq. (31), paper")
    k2: float = gain_field(35.0, "1/s", "velocity error gain, eq. (34), paper")
    k3: float = gain_field(230.0, "1/s", "pressure error gain, eq. (37), paper")
    k4: float = gain_field(
        20.0, "1/s", "spool position error gain, eq. (40), structure 'paper' only")
    k5: float = gain_field(
        20.0, "1/s", "spool velocity error gain, eq. (44), structure 'paper' only")
    td_speed: float = gain_field(40.0, "1/s", "TD speed r of the reference x_d, paper")
    virtual_control_td_speed: float = gain_field(
        70.0, "1/s", "TD speed of alpha1..4 (their derivatives), structure 'paper' only"
    )
    td_exponent: float = gain_field(0.8, "1", "TD power alpha of fal, eq. (29), paper")
    valve_lead: float = gain_field(
        1.0, "1",
        "share of valve 1's first-order lag 2*xi/omega compensated, structure 'exact'")
    coupling_12: float = gain_field(1.0, "1/s^2", "Lyapunov weight ratio w12 (paper: 1)")
    coupling_23: float = gain_field(
        1.0, "Pa^2*s^2/m^2", "Lyapunov weight ratio w23 (paper: 1)"
    )
    coupling_34: float = gain_field(
        4e-14, "1/Pa^2", "Lyapunov weight ratio w34, about (k3/c3)^2 (paper: 1)"
    )
    coupling_45: float = gain_field(1.0, "1/s^2", "Lyapunov weight ratio w45 (paper: 1)")

    def __post_init__(self) -> None:
        check_finite_fields(self)
        for name in ("k1", "k2", "k3", "k4", "k5", "td_speed", "virtual_control_td_speed"):
            require_positive(name, getattr(self, name), "1/s")
        validate_td_exponent(self.td_exponent)
        if not 0.0 <= self.valve_lead <= 1.0:
            raise ValueError(f"'valve_lead' = {self.valve_lead!r} (1) must lie in [0, 1]")
        for name, _v, unit in gain_entries(self):
            if name.startswith("coupling"):
                require_non_negative(name, getattr(self, name), unit)


@dataclass(frozen=True)
class OvershootGuard:
    """Keep the meter-in valve from feeding a rod that overshoots and still moves away.

    With e1 = x_L − x_d and ė1 = v̂ − ẋ_d, the weights
    w+ = clip(e1/position, 0, 1)·clip(ė1/velocity, 0, 1) and w− (the same with −e1, −ė1)
    bound the opening asked of the meter-in valve, α3 + λ_v·(2ξ/ω)·α̇3 (the lead
    included): at most 1 − w+ (extending; the supply side, which pushes the rod
    further) and at least −1 + w− (the tank side, which lets it fall further back);
    while retracting the roles of w+ and w− swap. Fully beyond the thresholds the valve
    may not open towards the overshoot at all; at rest and in tracking (errors well
    inside the thresholds) the bounds sit near ±1 and do not act, and at a fixed point
    (e1 = ė1 = 0) the loop's linearisation is that of the law without them. The
    thresholds are structural constants of the step (not entries of ``pc``).

    Attributes
    ----------
    position : float
        Position error at which the bound is fully on (with the velocity), m.
    velocity : float
        Rate of the position error at which it is fully on, m/s.
    """

    position: float = 1e-3
    velocity: float = 0.05

    def __post_init__(self) -> None:
        for name, unit in (("position", "m"), ("velocity", "m/s")):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"overshoot_guard.{name} = {value!r} {unit} must be a "
                                 "positive finite number")

    def __repr__(self) -> str:
        """``OvershootGuard(...)`` naming only the thresholds that differ from the
        defaults, so the builder's default reads as one word in ``help()``."""
        changed = [f"{f.name}={getattr(self, f.name)!r}" for f in dataclasses.fields(self)
                   if getattr(self, f.name) != f.default]
        return f"OvershootGuard({', '.join(changed)})"


def _validator(structure: str):
    def validate(gains: BstdndoGains, meter_out_gains: MeterOutGains,
                 front_end: FrontEndGains, nominal: RigParameters,
                 disc: Discretisation) -> None:
        """Raise ValueError (field, value, unit) for settings unstable or ill-posed at Ts."""
        ts = disc.sample_time
        if structure != "paper":
            # first: a Ts too long for the valves is the cause, the TD bound a consequence
            validate_valve_sampling(nominal, ts)
        validate_td("td_speed", gains.td_speed, gains.td_exponent, ts, disc.td_substeps,
                    disc.td_scaling)
        if structure == "paper":
            validate_td("virtual_control_td_speed", gains.virtual_control_td_speed,
                        gains.td_exponent, ts, disc.td_substeps, disc.td_scaling)
        validate_front_end(front_end, gains.td_exponent, disc)
        validate_meter_out(meter_out_gains, gains.td_exponent, disc, nominal.supply_pressure,
                           nominal.tank_pressure, structure)
        validate_spool_model(nominal, ts, disc.spool_model_substeps, disc.spool_model)
    return validate


_DEFAULT_GUARD = OvershootGuard()


@shared_docs
def bstdndo_controller(
    nominal: RigParameters = PAPER_RIG,
    gains: BstdndoGains = BstdndoGains(),  # noqa: B008 (frozen dataclass default)
    sample_time: float = 1e-3,
    meter_out: str = "regulate",
    ads_gain: float = 0.0,
    meter_out_gains: MeterOutGains = MeterOutGains(),  # noqa: B008
    front_end: FrontEndGains = FrontEndGains(),  # noqa: B008
    td_scaling: str = "r2",
    ndo_method: str = "exact",
    td_substeps: int = 1,
    spool_model_substeps: int = 4,
    td_acceleration: str = "step",
    velocity_estimator: str = "ndo",
    structure: str = "exact",
    directions: str = "extend",
    disturbance_rates: str = "held",
    spool_model: str = "exact",
    pressure_sensor_lag: float = 0.0,
    overshoot_guard: OvershootGuard | None = _DEFAULT_GUARD,
) -> DiscreteController:
    """The BSTDNDO controller as a :class:`DiscreteController`.

    Parameters
    ----------
    {{nominal}}
    gains : BstdndoGains
        Position-loop gains (paper defaults where the paper gives them).
    sample_time : float
        Ts, s. The "exact" structure needs ω_v·Ts ≤ 1.4 for both valves (2.0 ms on the
        paper rig); longer sample times are refused.
    meter_out : {"regulate", "full_open"}
        Valve 2: pressure regulator on p_d = p2_set + K_a·â, or u2 = −1 (fully open to
        tank, paper §5.2).
    ads_gain : float
        K_a, Pa·s²/m (0 disables ADS). The paper's mass-like K_a is m_a = K_a·A2.
    {{meter_out_gains, front_end}}
    td_scaling, ndo_method, td_substeps, spool_model_substeps, velocity_estimator
        Discretisation choices (see :class:`~smehs_sym.controllers.frontend.Discretisation`;
        the default of one TD substep is the lean export's, measured against 4 substeps by
        ``analysis/lean_step.py``).
    td_acceleration : {"step", "state"}
        ẍ_d from the reference TD's step (default) or at its new state (one more fal).
    structure : {"exact", "paper"}
        The default design, or the paper's literal five steps (module docstring).
    {{directions}}
        Only with the "exact" structure.
    disturbance_rates : {"held", "observed"}
        "exact" structure: the derivatives α̇ hold the NDO estimates constant (default,
        the paper's NDO) or feed forward their rate estimates θ̂'. "observed" cuts the
        design's peak error after a load step by more than half but doubles the command
        chatter under position noise (``docs/controllers.md``; the design's response:
        :func:`~smehs_sym.controllers.design_response.design_load_response`).
    spool_model : {"exact", "rk4"}
        The controller's spool models: one exact discrete step of their linear part
        (default) or RK4 substeps (see :class:`~smehs_sym.controllers.frontend.Discretisation`).
    pressure_sensor_lag : float
        Time constant τ of the pressure transducers' first-order lag, s, as the data
        sheet gives it (default 0: the readings are taken as the pressures, today's
        controller bit for bit). With τ > 0 the lag is undone with the controller's own
        model before p1, p2 reach the NDOs and the steps
        (:mod:`~smehs_sym.controllers.sensor_lag`); τ ≤ 10·Ts.
    overshoot_guard : OvershootGuard or None
        "exact" structure: bound the meter-in opening while the rod overshoots and still
        moves away (:class:`OvershootGuard`, default: on at its default thresholds;
        ``docs/controllers.md``, the u1 dwell after the load drop). None: the law
        without it, as before issue 10's dwell work, bit for bit. The default is not
        applied to ``structure="paper"`` (the paper's literal law).

    Returns
    -------
    DiscreteController
        ``step(xc, y, r, pc) -> (u, xc_next, diag)`` with y = (x_L, p1, p2),
        r = (x_d, p2_set) in (m, Pa); ``pc`` = BSTDNDO gains, meter-out gains (prefix
        ``mo_``), ``ads_gain``, front-end settings, then the nominal rig parameters in
        ``RigParameters.field_names()`` order.

    Raises
    ------
    ValueError
        Naming the field, value and unit, for gains that are not positive, or a Ts at
        which a TD, an observer, the spool model or the valve compensation would be
        unstable; an overshoot guard with the "paper" structure.
    """
    if overshoot_guard is not None and not isinstance(overshoot_guard, OvershootGuard):
        raise ValueError(f"'overshoot_guard' = {overshoot_guard!r} must be an "
                         "OvershootGuard or None")
    # the default guard is the exact structure's; asked for by name, "paper" refuses it
    if structure != "exact" and overshoot_guard is not None and \
            overshoot_guard is not _DEFAULT_GUARD:
        raise ValueError("'overshoot_guard' needs structure = 'exact' (the paper's literal "
                         "law takes its derivatives from TDs)")
    if structure == "exact":
        def law(ctx, sym, disc, meter_out, structure):
            return _exact_law(ctx, sym, disc, meter_out, structure, overshoot_guard)
    else:
        law = _paper_law
    return build_position_controller(
        "bstdndo", gains, _validator(structure), law, nominal, sample_time, meter_out,
        ads_gain, meter_out_gains, front_end, td_scaling, ndo_method, td_substeps,
        spool_model_substeps, velocity_estimator, structure, directions, disturbance_rates,
        spool_model, pressure_sensor_lag, td_acceleration)


def _estimates(front: FrontEndSignals) -> dict[str, ca.SX]:
    m = front.motion
    return {"v_hat": m.v_hat, "a_hat": m.a_hat, "v_d": front.v_d, "a_d": front.a_d,
            "theta_i2": m.theta_i2, "theta_i3": m.theta_i3, "theta_o1": m.theta_o1}


def _guard_bounds(guard: OvershootGuard, e1: ca.SX, e1_rate: ca.SX, extending: ca.SX
                  ) -> tuple[ca.SX, ca.SX]:
    """(lower, upper) bound of the meter-in opening α3 by :class:`OvershootGuard`."""
    # The weight of an overshoot ahead (e1 > 0 and growing) or behind (e1 < 0 and
    # falling): clip(e1/x, 0, 1)·clip(ė1/v, 0, 1), or the same of −e1, −ė1. One product
    # of the two-sided clips gives either (negation is exact, so bit for bit), and is
    # <= 0 when e1 and ė1 differ in sign (no overshoot growing).
    a = e1 / guard.position
    weight = ca.fmax(clip(a, -1, 1) * clip(e1_rate / guard.velocity, -1, 1), 0)
    # Extending, the meter-in valve's supply side pushes the rod forward; retracting
    # (valve 2 meters into the rod side) it pushes the rod back: the guard takes the
    # push away when the overshoot is in the direction the valve pushes.
    push_on = ca.if_else(extending == (a > 0), weight, 0)
    return -1 + (weight - push_on), 1 - push_on


def _exact_law(
    ctx: LawContext, sym: LoopSymbols, disc: Discretisation, meter_out: str,
    structure: str, guard: OvershootGuard | None = None,
) -> tuple[ca.SX, dict[str, ca.SX]]:
    g, p_nom = sym.gains, sym.rig
    front = read_front_end(ctx, sym, disc, meter_out)
    P, s, roles = front.P, front.signals, front.roles
    pick = roles.pick
    x = s.plant_state()
    f2 = s.rates[1] - s["theta_i2"]  # nominal acceleration at s, no load
    # The meter-in chamber of the current roles: its pressure, its gain on the
    # acceleration (c1 = A1/m extending; −A2/m retracting), its valve.
    p_in = pick(s["p1"], s["p2"])
    c1 = pick(ca.fmax(ca.jacobian(f2, s["p1"]), 1e-12),
              ca.fmin(ca.jacobian(f2, s["p2"]), -1e-12))
    # Step 1, eqs. (30)–(31).
    e1 = s["x_L"] - s["x_d"]
    alpha1 = -g["k1"] * e1 + s["v_d"]
    # Step 2, eq. (34): desired pressure of the meter-in chamber.
    e2 = s["v_L"] - alpha1
    alpha2 = p_in + (-g["k2"] * e2 - g["coupling_12"] * e1 + s.ddt(alpha1)
                     - s["theta_i2"] - f2) / c1
    alpha2 = clip(alpha2, P.tank_pressure, P.supply_pressure)
    # Step 3, eq. (37): desired opening of the meter-in valve.
    e3 = p_in - alpha2
    splits = [spool_flow_split(x, p_nom, idx, spool)
              for idx, spool in ((P1_INDEX, X_V1_INDEX), (P2_INDEX, X_V2_INDEX))]
    base, gain_supply, gain_tank = (pick(a, b) for a, b in zip(*splits))
    floor = 1e-3 * ca.fmax(gain_supply, gain_tank) + 1.0
    wanted = (-g["k3"] * e3 - g["coupling_23"] * c1 * e2 + s.ddt(alpha2)
              - pick(s["theta_i3"], s["theta_o1"]))
    alpha3_raw, c3 = invert_flow_split(wanted, base, gain_supply, gain_tank, floor)
    alpha3 = clip(alpha3_raw, -1, 1)
    values = s.evaluate(e1, e2, e3, alpha1, alpha2, alpha3, s.ddt(alpha1),
                        s.ddt(alpha2), s.ddt(alpha3), c3)
    e1v, e2v, e3v, a1v, a2v, a3v, a1r, a2r, a3r, c3v = values
    # The servo valve, eqs. (17)–(18), inverted to first order: its lag 2ξ_v/ω_v (the
    # share valve_lead of it) is cancelled by a lead on α3 whose derivative is exact.
    lag = g["valve_lead"] * pick(
        2 * P.meter_in_valve_damping / P.meter_in_valve_natural_frequency,
        2 * P.meter_out_valve_damping / P.meter_out_valve_natural_frequency)
    command = a3v + lag * a3r
    if guard is not None:  # the opening asked of the valve, lead included, bounded
        lower, upper = _guard_bounds(guard, e1v, front.v_hat - front.v_d, roles.extending)
        command = ca.fmax(ca.fmin(command, upper), lower)
    u_in_raw = command / ca.fmax(pick(P.meter_in_valve_gain, P.meter_out_valve_gain), 1e-9)
    commands, p_d, loop_diag = finish_position_loop(ctx, sym, front, u_in_raw, disc,
                                                    meter_out, structure)
    diag = {
        "e1": e1v, "e2": e2v, "e3": e3v,
        "alpha1": a1v, "alpha2": a2v, "alpha3": a3v,
        "alpha1_rate": a1r, "alpha2_rate": a2r, "alpha3_rate": a3r,
        **_estimates(front), "p_d": p_d, "c3": c3v,
        **loop_diag,
    }
    return commands, diag


def _paper_law(
    ctx: LawContext, sym: LoopSymbols, disc: Discretisation, meter_out: str,
    structure: str,
) -> tuple[ca.SX, dict[str, ca.SX]]:
    g, p_nom = sym.gains, sym.rig
    # Inputs, spool models, rod velocity and acceleration, NDOs, ẋ_d, the model at x̂.
    front = read_front_end(ctx, sym, disc, meter_out)
    P, z, inp, spools = front.P, front.zones, front.inputs, front.spools
    m = front.motion
    v_hat, x_hat, rates, jac = m.v_hat, m.x_hat, m.rates, front.jacobian
    alpha = g["td_exponent"]

    # Step 1, eqs. (30)–(31).
    r_alpha = g["virtual_control_td_speed"]
    e1 = inp.x_l - inp.x_d
    alpha1 = -g["k1"] * e1 + front.v_d
    _a1, alpha1_rate = differentiate(ctx, "alpha1", "m/s", alpha1, r_alpha, alpha,
                                     z["velocity"], disc)
    # Step 2, eq. (34): desired p1.
    e2 = v_hat - alpha1
    c1 = ca.fmax(jac[1, P1_INDEX], 1e-12)  # A1/m
    alpha2 = inp.p1 + (-g["k2"] * e2 - g["coupling_12"] * e1 + alpha1_rate - m.theta_i2
                       - rates[1]) / c1
    alpha2 = clip(alpha2, P.tank_pressure, P.supply_pressure)
    _a2, alpha2_rate = differentiate(ctx, "alpha2", "Pa", alpha2, r_alpha, alpha,
                                     z["pressure"], disc)
    # Step 3, eq. (37): desired spool opening.
    e3 = inp.p1 - alpha2
    base, gain_supply, gain_tank = spool_flow_split(x_hat, p_nom, P1_INDEX, X_V1_INDEX)
    floor = 1e-3 * ca.fmax(gain_supply, gain_tank) + 1.0
    wanted = -g["k3"] * e3 - g["coupling_23"] * c1 * e2 + alpha2_rate - m.theta_i3
    alpha3_raw, c3 = invert_flow_split(wanted, base, gain_supply, gain_tank, floor)
    alpha3 = clip(alpha3_raw, -1, 1)
    _a3, alpha3_rate = differentiate(ctx, "alpha3", "1", alpha3, r_alpha, alpha,
                                     z["spool"], disc)
    # Step 4, eq. (40): desired spool velocity.
    e4 = spools.x_v1 - alpha3
    alpha4 = -g["k4"] * e4 + alpha3_rate - g["coupling_34"] * c3 * e3
    _a4, alpha4_rate = differentiate(ctx, "alpha4", "1/s", alpha4, r_alpha, alpha,
                                     z["spool_rate"], disc)
    # Step 5, eq. (44): the command.
    e5 = spools.v_v1 - alpha4
    free, c5 = spool_command_split(spools.x_v1, spools.v_v1, 1, P)
    u1_raw = (-g["k5"] * e5 - g["coupling_45"] * e4 + alpha4_rate - free) / ca.fmax(c5, 1e-9)

    commands, p_d, loop_diag = finish_position_loop(ctx, sym, front, u1_raw, disc,
                                                    meter_out, structure)
    diag = {
        "e1": e1, "e2": e2, "e3": e3, "e4": e4, "e5": e5,
        "alpha1": alpha1, "alpha2": alpha2, "alpha3": alpha3, "alpha4": alpha4,
        "alpha1_rate": alpha1_rate, "alpha2_rate": alpha2_rate,
        "alpha3_rate": alpha3_rate, "alpha4_rate": alpha4_rate,
        **_estimates(front), "p_d": p_d, "c3": c3,
        **loop_diag,
    }
    return commands, diag
