"""Steady operating points of the SMEHS plant, solved on the symbolic model.

An operating point is given by rod position, rod velocity (zero, or a constant slope),
load force and meter-out pressure p2. The unknowns are the cap-side pressure p1 and the
two valve commands (spools at rest, x_v = K_s·u): they are found by a CasADi Newton
rootfinder on the plant's own ODE right-hand side (zero acceleration and zero pressure
rates), so the operating point is exactly an equilibrium of the model that is
linearised and simulated.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from smehs_sym.docstrings import fill_from
from smehs_sym.plant.model import INPUTS, STATES, SymbolicParameters, chamber_volumes, plant
from smehs_sym.plant.params import PAPER_RIG, RigParameters
from smehs_sym.plant.plausible import PRESSURE_SCALE_MARGIN, check_pressure_scale


class OperatingPointError(ValueError):
    """The requested operating point cannot exist on this rig."""


@dataclass(frozen=True)
class OperatingPoint:
    """A solved steady state of the plant (SI units, pressures gauge).

    Attributes
    ----------
    position, velocity, load_force : float
        Rod position x_L (m), rod velocity (m/s), load force f_L (N) as requested.
    p1, p2 : float
        Chamber pressures, Pa (p2 as requested, p1 solved).
    u1, u2 : float
        Steady valve commands (normalised); spools at x_v = K_s·u.
    q1, q2 : float
        Valve flows into chambers 1 and 2, m³/s.
    state, inputs : np.ndarray
        Full plant state (8) and input vector (6: u1, u2, f_L, Δ1, Δ2, Δ3 = 0).
    residual : float
        Largest scaled residual of the steady-state equations after the solve.
    rig : RigParameters
        The parameters it was solved for.
    """

    position: float
    velocity: float
    load_force: float
    p1: float
    p2: float
    u1: float
    u2: float
    q1: float
    q2: float
    state: np.ndarray
    inputs: np.ndarray
    residual: float
    rig: RigParameters

    @property
    def x_v1(self) -> float:
        """Meter-in spool position (normalised)."""
        return float(self.state[STATES.index("x_v1")])

    @property
    def x_v2(self) -> float:
        """Meter-out spool position (normalised)."""
        return float(self.state[STATES.index("x_v2")])


POINT_DOCS = {"rig -> OperatingPoint, raises": """\
rig : RigParameters
    Rig parameters.

Returns
-------
OperatingPoint

Raises
------
OperatingPointError""",
              "motion": """\
position : float
    Rod position x_L, m.
velocity : float
    Rod velocity v_L, m/s (positive extends).
load_force : float
    Load force f_L opposing extension, N."""}
"""Docstring pieces of the operating point (:func:`smehs_sym.docstrings.fill_from`): the
solvers' shared tail (the rig entry, Returns and the Raises heading; each adds when it
raises) and the (position, velocity, load_force) entries of a steady motion."""
_shared_docs = fill_from(POINT_DOCS)


def _check_finite(name: str, value: float, unit: str) -> float:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(
        value
    ):
        raise OperatingPointError(f"{name} = {value!r} {unit} is not a finite number")
    return float(value)


def _checked_motion(position: float, velocity: float, load_force: float
                    ) -> tuple[float, float, float]:
    """``(position m, velocity m/s, load_force N)`` as floats, each checked finite."""
    return (_check_finite("position", position, "m"),
            _check_finite("velocity", velocity, "m/s"),
            _check_finite("load_force", load_force, "N"))


def _residual_function() -> ca.Function:
    """Scaled steady-state residual r(w; position, velocity, load, p2, p) = 0.

    w = (p1 / p_s, u1, u2). Rows: acceleration·m/(A1·p_s) and the two pressure rates
    scaled by the rate that the rated valve flow would give.
    """
    f = plant()
    w = ca.SX.sym("w", 3)
    cond = ca.SX.sym("cond", 4)  # position, velocity, load, p2
    p = ca.SX.sym("p", len(RigParameters.field_names()))
    P = SymbolicParameters(p)
    ps = P.supply_pressure
    x = ca.vertcat(cond[0], cond[1], w[0] * ps, cond[3], P.meter_in_valve_gain * w[1], 0,
                   P.meter_out_valve_gain * w[2], 0)
    u = ca.vertcat(w[1], w[2], cond[2], 0, 0, 0)
    xdot = f.ode(x, u, p)
    # Scales: force A1·p_s; pressure rate of the rated meter-out flow into the largest
    # chamber volume.
    v_ref = chamber_volumes(P.stroke, P)[0]
    rate_ref = P.bulk_modulus * P.meter_out_rated_flow / v_ref
    r = ca.vertcat(xdot[1] * P.moving_mass / (P.piston_area * ps), xdot[2] / rate_ref,
                   xdot[3] / rate_ref)
    return ca.Function("op_residual", [w, cond, p], [r], ["w", "cond", "p"], ["r"])


_SOLVER: dict[str, ca.Function] = {}


NEWTON_ITERATIONS = 100
"""Most Newton iterations of the operating-point solve (each route)."""
STEP_HALVINGS = 30
"""Most step halvings per iteration of the damped Newton fallback."""
SOLVE_TIME_LIMIT = 1.0
"""Wall-clock guard of the damped Newton fallback, s: it stops and reports after this."""


def _solver() -> tuple[ca.Function, ca.Function]:
    if not _SOLVER:
        res = _residual_function()
        _SOLVER["res"] = res
        # Plain Newton with a bounded iteration count. CasADi's line search halves the
        # step without a bound: just below the supply limit (no steady state exists,
        # the residual cannot fall) it looped for ever. Points it does not solve go to
        # the bounded damped Newton of _damped_newton.
        _SOLVER["solve"] = ca.rootfinder(
            "op_newton", "newton", res,
            {"abstol": 1e-13, "max_iter": NEWTON_ITERATIONS, "error_on_fail": False,
             "line_search": False},
        )
        w = ca.SX.sym("w", 3)
        cond = ca.SX.sym("cond", 4)
        p = ca.SX.sym("p", len(RigParameters.field_names()))
        r = res(w, cond, p)
        _SOLVER["jac"] = ca.Function("op_residual_jacobian", [w, cond, p],
                                     [r, ca.jacobian(r, w)])
    return _SOLVER["solve"], _SOLVER["res"]


P2_PLAUSIBLE_MARGIN = PRESSURE_SCALE_MARGIN
"""A meter-out pressure p2 (p1 retracting) less than this above tank pressure (but not at
it) is taken for a unit mistake (2.5 for 2.5 MPa), Pa: refused unless ``allow_unusual``
(:func:`~smehs_sym.plant.plausible.check_pressure_scale`)."""


@_shared_docs
def solve_operating_point(
    position: float,
    velocity: float,
    load_force: float,
    p2: float,
    rig: RigParameters = PAPER_RIG,
) -> OperatingPoint:
    """Solve the steady state of the plant at the given conditions.

    Parameters
    ----------
    position : float
        Rod position x_L, m; strictly inside the stroke (0, L).
    velocity : float
        Rod velocity, m/s (0 for a standstill, a constant slope otherwise).
    load_force : float
        Load force f_L opposing extension, N.
    p2 : float
        Meter-out (rod-side) pressure held by valve 2, Pa (gauge).
    {{rig -> OperatingPoint, raises}}
        If the point cannot exist: position outside the stroke, p2 outside the pressure
        range, a load the supply cannot hold, or a velocity beyond valve capacity.
    """
    position, velocity, load_force = _checked_motion(position, velocity, load_force)
    p2 = _check_finite("p2", p2, "Pa")
    if not 0.0 < position < rig.stroke:
        raise OperatingPointError(
            f"position = {position!r} m is outside the stroke (0, {rig.stroke!r}) m"
            + (": did you give mm? (1 mm = 1e-3 m)" if position > 1.0 else "")
        )
    check_pressure_scale("p2", p2, rig.tank_pressure)
    if not rig.tank_pressure <= p2 < rig.supply_pressure:
        raise OperatingPointError(
            f"p2 = {p2!r} Pa is outside [tank_pressure, supply_pressure) = "
            f"[{rig.tank_pressure!r}, {rig.supply_pressure!r}) Pa"
        )
    # Static force balance, eq. (21) at zero acceleration, from the model itself: the
    # acceleration is affine in p1 (first guess and feasibility check).
    p1_static = _static_cap_pressure(position, velocity, load_force, p2, rig)
    if p1_static >= rig.supply_pressure:
        raise OperatingPointError(
            f"load_force = {load_force!r} N is beyond what the supply can hold: it needs "
            f"p1 = {p1_static / 1e6:.3f} MPa at p2 = {p2 / 1e6:.3f} MPa, but "
            f"supply_pressure = {rig.supply_pressure / 1e6:.3f} MPa"
        )
    if p1_static <= rig.tank_pressure:
        raise OperatingPointError(
            f"load_force = {load_force!r} N pulls the rod out: it needs p1 = "
            f"{p1_static / 1e6:.3f} MPa, below tank_pressure = "
            f"{rig.tank_pressure / 1e6:.3f} MPa (raise p2 or reduce the pulling load)"
        )
    _check_capacity(position, velocity, p1_static, p2, rig)

    solve, res = _solver()
    pv = rig.to_vector()
    cond = np.array([position, velocity, load_force, p2])
    guess = _first_guess(position, velocity, p1_static, p2, rig)
    w = np.array(solve(guess, cond, pv)).ravel()
    r = np.array(res(w, cond, pv)).ravel()
    residual = float(np.max(np.abs(r))) if np.all(np.isfinite(r)) else math.inf
    if not np.all(np.isfinite(w)) or residual > 1e-9:
        w, residual = _damped_newton(guess, cond, pv)
    if not np.all(np.isfinite(w)) or residual > 1e-9:
        raise OperatingPointError(
            f"no steady state found at position={position} m, velocity={velocity} m/s, "
            f"load_force={load_force} N, p2={p2} Pa (scaled residual {residual:.3g})"
        )
    p1 = float(w[0] * rig.supply_pressure)
    u1, u2 = float(w[1]), float(w[2])
    for name, spool in (("meter-in valve 1", u1 * rig.meter_in_valve_gain),
                        ("meter-out valve 2", u2 * rig.meter_out_valve_gain)):
        if abs(spool) > 1.0:
            raise OperatingPointError(
                f"velocity = {velocity!r} m/s is beyond the capacity of the {name}: "
                f"it would need a spool opening of {spool:.3f} (rated travel is 1)"
            )
    state = np.array([position, velocity, p1, p2, u1 * rig.meter_in_valve_gain, 0.0,
                      u2 * rig.meter_out_valve_gain, 0.0])
    inputs = np.array([u1, u2, load_force, 0.0, 0.0, 0.0])
    q1, q2 = (float(q) for q in plant().valve_flows(state, inputs, pv))
    return OperatingPoint(
        position=position, velocity=velocity, load_force=load_force, p1=p1, p2=p2,
        u1=u1, u2=u2, q1=q1, q2=q2, state=state, inputs=inputs, residual=residual,
        rig=rig,
    )


def _damped_newton(guess: np.ndarray, cond: np.ndarray, pv: np.ndarray
                   ) -> tuple[np.ndarray, float]:
    """Newton with step halving, bounded in iterations, halvings and wall-clock time.

    The fallback for points plain Newton does not solve (a first guess far from the
    solution). Returns the best point found and its largest scaled residual.
    """
    jac_fun = _SOLVER["jac"]
    deadline = time.monotonic() + SOLVE_TIME_LIMIT

    def evaluate(w: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        r, j = jac_fun(w, cond, pv)
        r = np.array(r).ravel()
        merit = float(np.linalg.norm(r)) if np.all(np.isfinite(r)) else math.inf
        return r, np.array(j), merit

    w = np.array(guess, dtype=float)
    r, jac, merit = evaluate(w)
    for _ in range(NEWTON_ITERATIONS):
        if merit <= 1e-13 or time.monotonic() > deadline:
            break
        try:
            step = np.linalg.solve(jac, -r)
        except np.linalg.LinAlgError:
            step = np.linalg.lstsq(jac, -r, rcond=None)[0]
        if not np.all(np.isfinite(step)):
            break
        t = 1.0
        for _ in range(STEP_HALVINGS):
            trial = w + t * step
            r_t, jac_t, merit_t = evaluate(trial)
            if merit_t < merit:
                w, r, jac, merit = trial, r_t, jac_t, merit_t
                break
            t /= 2
        else:
            break  # no decrease along the Newton direction: stalled
    residual = float(np.max(np.abs(r))) if np.all(np.isfinite(r)) else math.inf
    return w, residual


def _full_open_flow(spool: float, position: float, p1: float, p2: float,
                    rig: RigParameters) -> tuple[float, float]:
    """Valve flows (q1, q2) with both spools at ``spool`` (±1), from the model."""
    x = np.array([position, 0.0, p1, p2, spool, 0.0, -spool, 0.0])
    u = np.zeros(len(INPUTS))
    q1, q2 = plant().valve_flows(x, u, rig.to_vector())
    return float(q1), float(q2)


def _check_capacity(position: float, velocity: float, p1: float, p2: float,
                    rig: RigParameters) -> None:
    """Raise if the valves cannot pass the flows that ``velocity`` needs.

    A steady state needs ṗ1 = ṗ2 = 0 for some spool openings within the rated travel.
    The orifice law is monotonic in the opening, so it exists only if the model's
    pressure rates at the fully open spools (−1 and +1) bracket zero: checked
    after the flows a moving rod needs (the clearer message). The bracket is what fails
    just below the supply limit, where the meter-in valve, fully open across a
    pressure drop of a few kPa, cannot make up its own null leakage.
    """
    if velocity != 0.0:
        _check_flow_capacity(position, velocity, p1, p2, rig)
    f, pv = plant(), rig.to_vector()
    u = np.zeros(len(INPUTS))
    rates = {}
    for spool in (-1.0, 1.0):
        x = np.array([position, velocity, p1, p2, spool, 0.0, spool, 0.0])
        xdot = np.array(f.ode(x, u, pv)).ravel()
        rates[spool] = (xdot[STATES.index("p1")], xdot[STATES.index("p2")])
    for k, (name, p, unit_p) in enumerate((("meter-in valve 1", p1, "p1"),
                                           ("meter-out valve 2", p2, "p2"))):
        low, high = sorted((rates[-1.0][k], rates[1.0][k]))
        if low <= 0.0 <= high:
            continue
        side = ("supply" if high < 0.0 else "tank")
        margin = (rig.supply_pressure - p) if side == "supply" else (p - rig.tank_pressure)
        raise OperatingPointError(
            f"no steady state at position = {position!r} m, velocity = {velocity!r} m/s, "
            f"{unit_p} = {p / 1e6:.4f} MPa: fully open, {name} cannot hold {unit_p} only "
            f"{margin / 1e6:.4f} MPa from {side} pressure against the flows the chamber "
            f"needs (rod motion, null leakage)"
            + (" (reduce the load or raise supply_pressure)" if unit_p == "p1" and
               side == "supply" else "")
        )


def _check_flow_capacity(position: float, velocity: float, p1: float, p2: float,
                         rig: RigParameters) -> None:
    """Raise if a fully open valve passes less than the flow ``velocity`` needs."""
    direction = 1.0 if velocity > 0 else -1.0
    q1_max, q2_max = _full_open_flow(direction, position, p1, p2, rig)
    need1 = rig.piston_area * velocity
    need2 = -rig.annulus_area * velocity
    if abs(need1) >= abs(q1_max):
        raise OperatingPointError(
            f"velocity = {velocity!r} m/s is beyond the capacity of meter-in valve 1: "
            f"it needs {abs(need1) * 6e4:.1f} L/min, fully open it passes "
            f"{abs(q1_max) * 6e4:.1f} L/min at p1 = {p1 / 1e6:.2f} MPa"
        )
    if abs(need2) >= abs(q2_max):
        raise OperatingPointError(
            f"velocity = {velocity!r} m/s is beyond the capacity of meter-out valve 2: "
            f"it needs {abs(need2) * 6e4:.1f} L/min, fully open it passes "
            f"{abs(q2_max) * 6e4:.1f} L/min at p2 = {p2 / 1e6:.2f} MPa"
        )


@dataclass(frozen=True)
class MeterOutPressureRange:
    """The meter-out pressures with which the rod can move steadily as asked.

    Attributes
    ----------
    extending : bool
        The roles: True for extension (cap side meters in, the rod side's p2 is the
        meter-out pressure), False for retraction (rod side meters in, p1 meters out).
    minimum, maximum : float
        Meter-out pressures, Pa: below ``minimum`` the force balance needs a meter-in
        pressure below ``floor`` (the meter-in chamber cavitates and the rod runs away
        under an overrunning load); above ``maximum`` it needs more than the supply.
    floor : float
        The lowest meter-in pressure allowed, Pa (the air-release pressure: below it the
        oil starts to soften towards cavitation).
    """

    extending: bool
    minimum: float
    maximum: float
    floor: float


@_shared_docs
def meter_out_pressure_range(position: float, velocity: float, load_force: float,
                             extending: bool, rig: RigParameters,
                             floor: float | None = None) -> MeterOutPressureRange:
    """The steady meter-out pressures that hold ``load_force`` at ``velocity``.

    The model's acceleration is affine in p1 and p2 (eq. 21 at the given position and
    velocity, taken from ``plant().ode``); at zero acceleration the meter-in pressure is
    a linear function of the meter-out one, and it must lie in [floor, p_s]. For an
    overrunning load (one that pulls the way the rod moves) this gives the lowest
    meter-out set-point that keeps the rod under control.

    Parameters
    ----------
    {{motion}}
    extending : bool
        The roles: True makes p2 (rod side) the meter-out pressure, False makes p1
        (cap side) the meter-out pressure.
    rig : RigParameters
        Rig parameters (its supply pressure is the upper bound of the meter-in pressure).
    floor : float or None
        Lowest meter-in pressure allowed, Pa gauge; None takes the rig's air-release
        pressure.

    Returns
    -------
    MeterOutPressureRange
        The meter-out pressures, Pa, for which the meter-in pressure lies in
        [floor, p_s].
    """
    f, pv = plant(), rig.to_vector()
    floor = rig.air_release_pressure if floor is None else float(floor)
    u = np.array([0.0, 0.0, load_force, 0.0, 0.0, 0.0])

    def acceleration(p1: float, p2: float) -> float:
        x = np.array([position, velocity, p1, p2, 0.0, 0.0, 0.0, 0.0])
        return float(f.ode(x, u, pv)[STATES.index("v_L")])

    a0 = acceleration(0.0, 0.0)
    a1 = acceleration(1e6, 0.0) - a0  # per MPa of p1 (> 0)
    a2 = acceleration(0.0, 1e6) - a0  # per MPa of p2 (< 0)

    def meter_out_for(meter_in: float) -> float:
        if extending:  # a0 + a1·p1 + a2·p2 = 0 for p2
            return -(a0 + a1 * meter_in / 1e6) / a2 * 1e6
        return -(a0 + a2 * meter_in / 1e6) / a1 * 1e6

    return MeterOutPressureRange(extending, meter_out_for(floor),
                                 meter_out_for(rig.supply_pressure), floor)


@_shared_docs
def solve_retracting_operating_point(position: float, velocity: float, load_force: float,
                                     p1: float, rig: RigParameters = PAPER_RIG
                                     ) -> OperatingPoint:
    """A steady state in the retracting roles: p1 (cap side) is the meter-out pressure.

    The model's acceleration is affine in p2, so the p2 that balances the load with the
    given p1 follows from it; :func:`solve_operating_point` then solves the state at that
    p2 (its p1 equals the given one to the solver's tolerance).

    Parameters
    ----------
    position : float
        Rod position x_L, m; inside the stroke (0, L).
    velocity : float
        Rod velocity, m/s; ≤ 0 (retracting, or holding in the retracting roles).
    load_force : float
        Load force f_L opposing extension, N (negative resists the retraction).
    p1 : float
        Meter-out (cap-side) pressure held by valve 1, Pa (gauge).
    {{rig -> OperatingPoint, raises}}
        If velocity > 0, p1 is outside [p_0, p_s), or the load needs a rod-side pressure
        outside [p_0, p_s) at this p1 (naming the p1 range that would hold it).
    """
    position, velocity, load_force = _checked_motion(position, velocity, load_force)
    p1 = _check_finite("p1", p1, "Pa")
    if velocity > 0.0:
        raise OperatingPointError(
            f"velocity = {velocity!r} m/s is extending: a retracting operating point needs "
            "velocity <= 0 (use solve_operating_point for extension)")
    check_pressure_scale("p1", p1, rig.tank_pressure)
    if not rig.tank_pressure <= p1 < rig.supply_pressure:
        raise OperatingPointError(
            f"p1 = {p1!r} Pa is outside [tank_pressure, supply_pressure) = "
            f"[{rig.tank_pressure!r}, {rig.supply_pressure!r}) Pa")
    if not 0.0 < position < rig.stroke:
        raise OperatingPointError(
            f"position = {position!r} m is outside the stroke (0, {rig.stroke!r}) m")
    f, pv = plant(), rig.to_vector()
    u = np.array([0.0, 0.0, load_force, 0.0, 0.0, 0.0])
    acc = []
    for p2 in (rig.tank_pressure, rig.supply_pressure):
        x = np.array([position, velocity, p1, p2, 0.0, 0.0, 0.0, 0.0])
        acc.append(float(f.ode(x, u, pv)[STATES.index("v_L")]))
    span = rig.supply_pressure - rig.tank_pressure
    p2 = rig.tank_pressure - acc[0] / (acc[1] - acc[0]) * span
    if not rig.tank_pressure <= p2 < rig.supply_pressure:
        hold = meter_out_pressure_range(position, velocity, load_force, False, rig,
                                        floor=rig.tank_pressure)
        lo = max(hold.minimum, rig.tank_pressure)
        hi = min(hold.maximum, rig.supply_pressure)
        fix = (f"p1 between {lo / 1e6:.4g} and {hi / 1e6:.4g} MPa would hold it" if lo < hi
               else "no p1 within [tank, supply) holds it in the retracting roles")
        raise OperatingPointError(
            f"load_force = {load_force!r} N at p1 = {p1 / 1e6:.4g} MPa needs a rod-side "
            f"pressure p2 = {p2 / 1e6:.4g} MPa outside [tank, supply) = "
            f"[{rig.tank_pressure / 1e6:.4g}, {rig.supply_pressure / 1e6:.4g}) MPa; {fix}")
    op = solve_operating_point(position, velocity, load_force, p2, rig)
    if abs(op.p1 - p1) > 1e-6 * span:
        raise OperatingPointError(
            f"retracting operating point: solved p1 = {op.p1!r} Pa differs from the "
            f"requested {p1!r} Pa")
    return op


def _static_cap_pressure(position: float, velocity: float, load_force: float, p2: float,
                         rig: RigParameters) -> float:
    """p1 at which the model's acceleration vanishes (it is affine in p1)."""
    f, pv = plant(), rig.to_vector()
    u = np.array([0.0, 0.0, load_force, 0.0, 0.0, 0.0])
    acc = []
    for p1 in (0.0, rig.supply_pressure):
        x = np.array([position, velocity, p1, p2, 0.0, 0.0, 0.0, 0.0])
        acc.append(float(f.ode(x, u, pv)[STATES.index("v_L")]))
    return -acc[0] / (acc[1] - acc[0]) * rig.supply_pressure


def _first_guess(position: float, velocity: float, p1: float, p2: float,
                 rig: RigParameters) -> np.ndarray:
    """Spool guesses: needed flow over the model's fully open flow (turbulent branch)."""
    # At (near) standstill the spools only make up the null leakage: a small opening of
    # the sign that feeds the leakage (a guess at the x_v = 0 kink can stall Newton).
    mid = (rig.supply_pressure + rig.tank_pressure) / 2
    x1_null = 0.01 if p1 > mid else -0.01
    x2_null = 0.01 if p2 > mid else -0.01
    x1, x2 = x1_null, x2_null
    if velocity != 0.0:
        direction = 1.0 if velocity > 0 else -1.0
        q1_max, q2_max = _full_open_flow(direction, position, p1, p2, rig)
        x1 = direction * rig.piston_area * velocity / q1_max
        x2 = direction * rig.annulus_area * velocity / q2_max
        x1 = x1 if abs(x1) >= 0.01 else x1_null
        x2 = x2 if abs(x2) >= 0.01 else x2_null
    return np.array([p1 / rig.supply_pressure, x1 / rig.meter_in_valve_gain,
                     x2 / rig.meter_out_valve_gain])


# --- Many operating points at once (additive, issue 3: fast damping maps) ------------

_BATCH: dict[tuple[str, int], ca.Function] = {}


def _batch_function(name: str, n: int) -> ca.Function:
    key = (name, n)
    if key not in _BATCH:
        solve, res = _solver()
        f = plant()
        base = {"solve": solve, "res": res, "ode": f.ode, "flows": f.valve_flows}[name]
        # p (input 2 of each) is the same for every point: passed once, not n times.
        _BATCH[key] = base.map(f"{base.name()}_batch", "serial", n, [2], [])
    return _BATCH[key]


def solve_operating_points(
    positions: np.ndarray, velocities: np.ndarray, load_forces: np.ndarray,
    p2: np.ndarray | float, rig: RigParameters = PAPER_RIG,
) -> list[OperatingPoint]:
    """:func:`solve_operating_point` for many points at once (CasADi ``map``).

    The arguments broadcast against each other (1-D results). The static force balance,
    the first guesses, the Newton solves and the residuals are each one mapped CasADi
    call. Any point that does not pass the checks of :func:`solve_operating_point`
    (range, feasibility, convergence, spool travel) is handed to it, so it raises the
    same :class:`OperatingPointError`, prefixed by the index of the point.

    Parameters
    ----------
    positions : numpy.ndarray
        Rod positions x_L, m; inside the stroke (0, L).
    velocities : numpy.ndarray
        Rod velocities v_L, m/s (positive extends).
    load_forces : numpy.ndarray
        Load forces f_L opposing extension, N.
    p2 : numpy.ndarray or float
        Rod-side (meter-out) pressures held by valve 2, Pa gauge; in [p_0, p_s).
    rig : RigParameters
        Rig parameters, shared by every point.

    Returns
    -------
    list of OperatingPoint
        One steady state per broadcast point, in order (empty for empty inputs).

    Raises
    ------
    OperatingPointError
        For the first point that :func:`solve_operating_point` rejects, its message
        prefixed by ``point k:``.
    """
    x, v, f, p2v = (np.atleast_1d(np.asarray(a, dtype=float)).ravel() for a in
                    np.broadcast_arrays(positions, velocities, load_forces, p2))
    n = x.size
    if n == 0:
        return []
    pv = rig.to_vector()

    def scalar(k: int) -> OperatingPoint:
        try:
            return solve_operating_point(float(x[k]), float(v[k]), float(f[k]),
                                         float(p2v[k]), rig)
        except OperatingPointError as exc:
            raise OperatingPointError(f"point {k}: {exc}") from exc

    finite = np.isfinite(x) & np.isfinite(v) & np.isfinite(f) & np.isfinite(p2v)
    inside = finite & (x > 0.0) & (x < rig.stroke) & (p2v >= rig.tank_pressure) & (
        p2v < rig.supply_pressure)
    for k in np.flatnonzero(~inside):
        scalar(int(k))  # raises
    # Static p1 (acceleration affine in p1), as in _static_cap_pressure, for all points.
    zeros = np.zeros(n)
    u_static = np.vstack([zeros, zeros, f, zeros, zeros, zeros])
    acc = []
    for p1 in (0.0, rig.supply_pressure):
        xs = np.vstack([x, v, np.full(n, p1), p2v, zeros, zeros, zeros, zeros])
        acc.append(np.array(_batch_function("ode", n)(xs, u_static, pv))[1])
    p1_static = -acc[0] / (acc[1] - acc[0]) * rig.supply_pressure
    ok = (p1_static < rig.supply_pressure) & (p1_static > rig.tank_pressure)
    # First guesses (turbulent branch of the fully open valves, or a small opening).
    direction = np.where(v > 0, 1.0, -1.0)
    xo = np.vstack([x, zeros, p1_static, p2v, direction, zeros, -direction, zeros])
    q1_max, q2_max = (np.array(q).ravel() for q in _batch_function("flows", n)(
        xo, np.zeros((6, n)), pv))
    mid = (rig.supply_pressure + rig.tank_pressure) / 2
    with np.errstate(divide="ignore", invalid="ignore"):
        x1 = np.where(v == 0.0, np.where(p1_static > mid, 0.01, -0.01),
                      direction * rig.piston_area * v / q1_max)
        x2 = np.where(v == 0.0, np.where(p2v > mid, 0.01, -0.01),
                      direction * rig.annulus_area * v / q2_max)
        moving = v != 0.0
        ok &= ~moving | ((np.abs(rig.piston_area * v) < np.abs(q1_max))
                         & (np.abs(rig.annulus_area * v) < np.abs(q2_max)))
    guess = np.vstack([p1_static / rig.supply_pressure, x1 / rig.meter_in_valve_gain,
                       x2 / rig.meter_out_valve_gain])
    # Points failing a pre-check never reach the batch Newton: the scalar solver raises
    # its error for them (or solves them, if the pre-check was too strict).
    done = {int(k): scalar(int(k)) for k in np.flatnonzero(~ok)}
    sel = np.flatnonzero(ok)
    m = sel.size
    if m:
        cond = np.vstack([x, v, f, p2v])[:, sel]
        w = np.array(_batch_function("solve", m)(guess[:, sel], cond, pv))
        r = np.array(_batch_function("res", m)(w, cond, pv))
        residual = np.max(np.abs(r), axis=0)
        spool1 = w[1] * rig.meter_in_valve_gain
        spool2 = w[2] * rig.meter_out_valve_gain
        good = np.all(np.isfinite(w), axis=0) & (residual <= 1e-9)
        good &= (np.abs(spool1) <= 1.0) & (np.abs(spool2) <= 1.0)
        zs = np.zeros(m)
        states = np.vstack([x[sel], v[sel], w[0] * rig.supply_pressure, p2v[sel], spool1, zs,
                            spool2, zs])
        inputs = np.vstack([w[1], w[2], f[sel], zs, zs, zs])
        q1, q2 = (np.array(q).ravel()
                  for q in _batch_function("flows", m)(states, inputs, pv))
    for j, k in enumerate(sel):
        if not good[j]:
            done[int(k)] = scalar(int(k))  # raises, or solves what the batch could not
            continue
        done[int(k)] = OperatingPoint(
            position=float(x[k]), velocity=float(v[k]), load_force=float(f[k]),
            p1=float(states[2, j]), p2=float(p2v[k]), u1=float(w[1, j]),
            u2=float(w[2, j]), q1=float(q1[j]), q2=float(q2[j]),
            state=states[:, j].copy(), inputs=inputs[:, j].copy(),
            residual=float(residual[j]), rig=rig,
        )
    return [done[k] for k in range(n)]
