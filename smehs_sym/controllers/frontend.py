"""What every controller of the toolkit does before and after its control law.

* **Discretisation settings** (:class:`Discretisation`): Ts and the structural choices
  (TD scaling and substeps, NDO method, spool-model substeps), validated at
  construction.
* **Measurements and references** (:func:`read_inputs`): each sample of y = (x_L, p1,
  p2) and r = (x_d, p2_set) is checked; a NaN, ±Inf or implausible value is replaced by
  the last good value held in the controller state and raises the fault flag. The
  controller state is therefore never poisoned by a bad sample.
* **Rod motion and disturbances** (:func:`rod_motion`): velocity v̂ and acceleration â
  of the rod and the disturbance estimates of the paper's three NDOs, eqs. (26)–(28),
  from the measured position and pressures only (nothing a rig cannot measure is
  read). By default (``velocity_estimator="ndo"``) v̂ comes from an observer of
  (x_L, ẋ_L) driven by the nominal acceleration plus the NDO's θ̂_i2, so the load enters
  the velocity estimate through one estimator only, at its own speed η_i2.
* **Spool models**: x_v1, ẋ_v1, x_v2, ẋ_v2 are not measured; :func:`spool_models`
  carries the controller's own model of both servo valves, eqs. (17)–(18), driven by
  the controller's own (clipped) previous commands.
* **Commands** (:func:`finish_commands`): non-finite values are replaced by the safe
  command, everything is clipped to [−1, 1]; after ``fault_limit`` consecutive faulty
  samples the controller falls back to u1 = 0 (meter-in valve closed: the rod is held
  hydraulically) and u2 held at its last value, until a good sample arrives.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from smehs_sym.controllers.builder import (
    LawContext,
    check_finite_fields,
    gain_entries,
    gain_field,
    require_positive,
    validate_sample_time,
)
from smehs_sym.controllers.injection import injected, injecting
from smehs_sym.controllers.ndo import NDO_METHODS, ndo_update
from smehs_sym.controllers.nominal import (
    SPOOL_MODELS,
    clip,
    guard_finite,
    invert_flow_split,
    is_finite,
    measurement_bounds,
    nominal_rates,
    sanitise,
    spool_flow_split,
    spool_model_exact_step,
    spool_model_step,
)
from smehs_sym.controllers.sensor_lag import validate_sensor_lag
from smehs_sym.controllers.td import TD_SCALINGS, td_acceleration, td_step
from smehs_sym.plant.model import SymbolicParameters

VELOCITY_ESTIMATORS = ("ndo", "eso", "td")
DIRECTIONS = ("extend", "both")
DISTURBANCE_RATES = ("held", "observed")
TD_ACCELERATIONS = ("state", "step")
FAULT_COUNT_CAP = 1e6  # the consecutive-fault counter saturates here (stays finite)


@dataclass(frozen=True)
class Discretisation:
    """Structural (not tunable at run time) choices of a discrete controller.

    Attributes
    ----------
    sample_time : float
        Ts, s (default 1 ms).
    td_scaling : str
        ``"r2"`` (default, ẋ2 = −r²·fal − r·x2) or ``"r"`` (as printed in eq. 29).
    td_substeps : int
        Semi-implicit Euler substeps per sample of every TD (default 1).
    ndo_method : str
        ``"exact"`` (default) or ``"euler"`` discretisation of the observers.
    spool_model_substeps : int
        RK4 substeps per sample of the controller's spool models.
    velocity_estimator : str
        ``"ndo"`` (default): v̂ from an observer of (x_L, ẋ_L) driven by the nominal
        acceleration plus the velocity-channel NDO's θ̂_i2 (:func:`rod_motion_ndo`);
        ``"eso"``: an extended-state observer of (x_L, ẋ_L, d) on the measured position
        and pressures, with the NDO run on its v̂ (the previous default,
        :func:`rod_motion_observer`); ``"td"``: tracking differentiators on x_L and v̂
        (the first design). The last two are kept for comparison and for the paper's
        literal structure.
    directions : str
        ``"extend"`` (default, the paper's picture: valve 1 meters in and controls the
        position, valve 2 holds p2) or ``"both"``: the roles follow the demanded
        direction of motion (retracting, valve 2 meters into the rod side and controls
        the position, valve 1 holds p1), see :func:`metering_roles`.
    disturbance_rates : str
        How the exact derivatives of the virtual controls treat the NDO estimates:
        ``"held"`` (default, the paper's NDO: θ̂' = 0 between samples) or ``"observed"``
        (each observer's own rate estimate θ̂' of :func:`estimate_rate` is fed forward;
        see :mod:`smehs_sym.controllers.design_response` for what that changes).
    spool_model : str
        ``"rk4"``: the spool models integrated by ``spool_model_substeps`` RK4
        substeps; ``"exact"`` (default): one exact discrete-time step of their linear part,
        the travel stop a hard limit (:func:`~smehs_sym.controllers.nominal.spool_model_exact_step`;
        ``spool_model_substeps`` is then not used).
    td_acceleration : str
        ẍ_d of the reference TD: ``"step"`` (default) is the TD's own acceleration over
        the sample, (x2_next − x2)/Ts: no second fal (with one substep, the acceleration
        at the start of the sample); ``"state"`` is ẋ2 of the continuous TD at the state
        after the sample, −R·fal(x1 − v) − r·x2: one more fal, its power.
    pressure_sensor_lag : float
        τ of the pressure transducers' first-order lag, s, from their data sheet (default
        0: the readings are taken as the pressures, the controller as before, bit for
        bit). With τ > 0 the position controllers undo the lag with their own model
        (:mod:`smehs_sym.controllers.sensor_lag`) before anything reads p1, p2.
    """

    sample_time: float = 1e-3
    td_scaling: str = "r2"
    td_substeps: int = 1
    ndo_method: str = "exact"
    spool_model_substeps: int = 4
    velocity_estimator: str = "ndo"
    directions: str = "extend"
    disturbance_rates: str = "held"
    spool_model: str = "exact"
    pressure_sensor_lag: float = 0.0
    td_acceleration: str = "step"

    def __post_init__(self) -> None:
        object.__setattr__(self, "sample_time", validate_sample_time(self.sample_time))
        object.__setattr__(self, "pressure_sensor_lag", validate_sensor_lag(
            self.pressure_sensor_lag, self.sample_time))
        if self.td_scaling not in TD_SCALINGS:
            raise ValueError(f"'td_scaling' = {self.td_scaling!r} must be one of {TD_SCALINGS}")
        if self.ndo_method not in NDO_METHODS:
            raise ValueError(f"'ndo_method' = {self.ndo_method!r} must be one of {NDO_METHODS}")
        if self.directions not in DIRECTIONS:
            raise ValueError(f"'directions' = {self.directions!r} must be one of {DIRECTIONS}")
        if self.disturbance_rates not in DISTURBANCE_RATES:
            raise ValueError(f"'disturbance_rates' = {self.disturbance_rates!r} must be one "
                             f"of {DISTURBANCE_RATES} (held: the paper's NDO, θ̂' = 0)")
        if self.spool_model not in SPOOL_MODELS:
            raise ValueError(f"'spool_model' = {self.spool_model!r} must be one of "
                             f"{SPOOL_MODELS}")
        if self.td_acceleration not in TD_ACCELERATIONS:
            raise ValueError(f"'td_acceleration' = {self.td_acceleration!r} must be one of "
                             f"{TD_ACCELERATIONS}")
        if self.velocity_estimator not in VELOCITY_ESTIMATORS:
            raise ValueError(f"'velocity_estimator' = {self.velocity_estimator!r} must be "
                             f"one of {VELOCITY_ESTIMATORS}")
        for name in ("td_substeps", "spool_model_substeps"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name!r} = {value!r} must be a positive integer")


def differentiate(
    ctx: LawContext, name: str, unit: str, signal: ca.SX, speed: ca.SX, exponent: ca.SX,
    linear_zone: ca.SX, disc: Discretisation,
) -> tuple[ca.SX, ca.SX]:
    """Run a TD (two states ``td_<name>``, ``td_<name>_rate``) on ``signal``.

    It starts at the signal, at rest.

    Parameters
    ----------
    ctx : LawContext
        The control law's context (y, r, pc and its states).
    name : str
        Suffix of the two state names.
    unit : str
        SI unit of ``signal``.
    signal : ca.SX
        The signal to track, in ``unit``.
    speed : ca.SX
        TD speed r, 1/s.
    exponent : ca.SX
        Exponent α of the TD's fal, 1.
    linear_zone : ca.SX
        Linear zone δ of the fal, in ``unit``.
    disc : Discretisation
        Gives Ts, s, and the structural choices used here.

    Returns
    -------
    tuple[ca.SX, ca.SX]
        The TD's (x1, x2) after this sample: the tracked signal (``unit``) and its rate
        (``unit``/s).
    """
    x1 = ctx.state(f"td_{name}", unit, start=signal)
    x2 = ctx.state(f"td_{name}_rate", f"{unit}/s", start=0.0)
    n1, n2 = td_step(x1, x2, signal, speed, exponent, linear_zone, disc.sample_time,
                     disc.td_substeps, disc.td_scaling)
    ctx.set_next(f"td_{name}", n1)
    ctx.set_next(f"td_{name}_rate", n2)
    return n1, n2


def differentiate_twice(
    ctx: LawContext, name: str, unit: str, signal: ca.SX, speed: ca.SX, exponent: ca.SX,
    linear_zone: ca.SX, disc: Discretisation,
) -> tuple[ca.SX, ca.SX, ca.SX]:
    """:func:`differentiate`, and the signal's second derivative as ``disc.td_acceleration``
    says.

    Parameters
    ----------
    ctx : LawContext
        The control law's context (y, r, pc and its states).
    name : str
        Suffix of the TD's two state names.
    unit : str
        SI unit of ``signal``.
    signal : ca.SX
        The signal to track, in ``unit``.
    speed : ca.SX
        TD speed r, 1/s.
    exponent : ca.SX
        Exponent α of the TD's fal, 1.
    linear_zone : ca.SX
        Linear zone δ of the fal, in ``unit``.
    disc : Discretisation
        Gives Ts, s, and the structural choices used here.

    Returns
    -------
    tuple[ca.SX, ca.SX, ca.SX]
        The TD's (x1, x2) after this sample (``unit``, ``unit``/s) and the acceleration
        (``unit``/s²): ẋ2 of the continuous TD at (x1, x2) (``"state"``) or
        (x2 − x2_before)/Ts (``"step"``).
    """
    x1 = ctx.state(f"td_{name}", unit, start=signal)
    x2 = ctx.state(f"td_{name}_rate", f"{unit}/s", start=0.0)
    n1, n2 = td_step(x1, x2, signal, speed, exponent, linear_zone, disc.sample_time,
                     disc.td_substeps, disc.td_scaling)
    ctx.set_next(f"td_{name}", n1)
    ctx.set_next(f"td_{name}_rate", n2)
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
    ctx : LawContext
        The control law's context (y, r, pc and its states).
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
    disc : Discretisation
        Gives Ts, s, and the structural choices used here.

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
    ctx : LawContext
        The control law's context (y, r, pc and its states).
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


def observer_gains(bandwidth: ca.SX, sample_time: float) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Gains (L1, L2, L3) placing the rod-motion observer's three poles at e^{−ω_o·Ts}.

    The observer's error dynamics are ε_k = (I − L·C)·A·ε_{k−1}, A the prediction over
    one sample of (x, v, d) with d constant (A = [[1, T, T²/2], [0, 1, T], [0, 0, 1]])
    and C = [1, 0, 0]. Equating det(zI − (I − LC)A) to (z − z0)³ gives (sympy)::

        L1 = 1 − z0³,   L2 = 3·(1 − z0)²·(1 + z0)/(2T),   L3 = (1 − z0)³/T²

    Parameters
    ----------
    bandwidth : ca.SX
        ω_o, the observer's triple pole, 1/s.
    sample_time : float
        Ts, s.

    Returns
    -------
    tuple[ca.SX, ca.SX, ca.SX]
        L1 (1), L2 (1/s), L3 (1/s²).
    """
    z0 = ca.exp(-bandwidth * sample_time)
    t = sample_time
    return 1 - z0**3, 3 * (1 - z0) ** 2 * (1 + z0) / (2 * t), (1 - z0) ** 3 / t**2


def rod_motion_observer(
    ctx: LawContext, inputs: Inputs, spools: SpoolModels, p_nominal: ca.SX,
    bandwidth: ca.SX, disc: Discretisation,
) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Rod velocity and acceleration from the measured position AND pressures.

    An extended-state observer of (x_L, ẋ_L, d) whose acceleration is the controller's
    nominal plant, ``plant().ode`` row v̇ at (x_L, v̂, p1, p2) with no load, plus an
    estimated disturbance d (load, friction and mass errors, m/s², constant between
    samples)::

        predict   v⁻ = v̂ + Ts·(½(a_{k−1} + a_k) + d̂),  x⁻ = x̂ + Ts·½(v̂ + v⁻)
        correct   ε = x_L − x⁻;  x̂ = x⁻ + L1·ε,  v̂ = v⁻ + L2·ε,  d̂ = d̂ + L3·ε

    with a_k the nominal acceleration at this sample's pressures and the previous v̂
    (trapezoidal mean over the sample, as in the NDO) and L from :func:`observer_gains`.
    The measured pressures carry the hydraulic mode into â and v̂ without the lag of a
    differentiator of x_L; the observer bandwidth only has to follow the disturbance.
    States ``obs_x_L``, ``obs_v_L``, ``obs_disturbance``, ``obs_acceleration``; it starts
    at rest at the measured position with d̂ = −(nominal acceleration), i.e. whatever
    holds the rod still is disturbance (the same policy as the NDOs).

    Parameters
    ----------
    ctx : LawContext
        The control law's context (y, r, pc and its states).
    inputs : Inputs
        This sample's checked measurements and references (:func:`read_inputs`).
    spools : SpoolModels
        The controller's spool models at this sample (:func:`spool_models`).
    p_nominal : ca.SX
        The controller's nominal plant parameter vector (no load).
    bandwidth : ca.SX
        ω_o, the observer's triple pole, 1/s (:func:`observer_gains`).
    disc : Discretisation
        Gives Ts, s, and the structural choices used here.

    Returns
    -------
    (v̂, â, d̂) : m/s, m/s², m/s².
    """
    def nominal_acceleration(velocity: ca.SX) -> ca.SX:
        x_hat = ca.vertcat(inputs.x_l, velocity, inputs.p1, inputs.p2, spools.x_v1,
                           spools.v_v1, spools.x_v2, spools.v_v2)
        return nominal_rates(x_hat, p_nominal)[1]

    at_rest = nominal_acceleration(ca.SX(0))
    x_prev = ctx.state("obs_x_L", "m", start=inputs.x_l)
    v_prev = ctx.state("obs_v_L", "m/s", start=0.0)
    d_prev = ctx.state("obs_disturbance", "m/s^2", start=-at_rest)
    a_prev = ctx.state("obs_acceleration", "m/s^2", start=at_rest)
    ts = disc.sample_time
    l1, l2, l3 = observer_gains(bandwidth, ts)
    a_now = nominal_acceleration(v_prev)
    v_pred = v_prev + ts * ((a_prev + a_now) / 2 + d_prev)
    x_pred = x_prev + ts * (v_prev + v_pred) / 2
    error = inputs.x_l - x_pred
    x_new = x_pred + l1 * error
    v_new = v_pred + l2 * error
    d_new = d_prev + l3 * error
    a_new = nominal_acceleration(v_new)
    ctx.set_next("obs_x_L", x_new)
    ctx.set_next("obs_v_L", v_new)
    ctx.set_next("obs_disturbance", d_new)
    ctx.set_next("obs_acceleration", a_new)
    return v_new, a_new + d_new, d_new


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


def resting_openings(inputs: Inputs, p_nominal: ca.SX) -> tuple[ca.SX, ca.SX]:
    """The spool openings that hold both chambers' pressures still with the rod at rest,
    in the controller's model (each valve makes up its null leakage): where the plant's
    spools sit at a standstill operating point, so a controller started there commands
    them, not null.

    Parameters
    ----------
    inputs : Inputs
        This sample's checked measurements (x_L, m; p1, p2, Pa).
    p_nominal : ca.SX
        The controller's nominal plant parameter vector (no load).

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


def spool_models(ctx: LawContext, inputs: Inputs, p_nominal: ca.SX,
                 P: SymbolicParameters) -> SpoolModels:
    """States of the two spool models; they start at rest at :func:`resting_openings`
    (the previous command of valve 2 there too).

    Parameters
    ----------
    ctx : LawContext
        The control law's context (y, r, pc and its states).
    inputs : Inputs
        This sample's checked measurements and references (:func:`read_inputs`).
    p_nominal : ca.SX
        The controller's nominal plant parameter vector (no load).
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


def finish_commands(
    ctx: LawContext, raw_u1: ca.SX, raw_u2: ca.SX, inputs: Inputs, spools: SpoolModels,
    P: SymbolicParameters, disc: Discretisation,
) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Safe, clipped commands ``(u1, u2, saturated)``; advance the spool models.

    ``saturated`` is 1 when a raw command was outside [−1, 1] or not finite.

    Parameters
    ----------
    ctx : LawContext
        The control law's context (y, r, pc and its states).
    raw_u1, raw_u2 : ca.SX
        The control law's commands of valves 1 and 2, 1 (any value, NaN included).
    inputs : Inputs
        This sample's checked measurements and references (:func:`read_inputs`).
    spools : SpoolModels
        The controller's spool models at this sample (:func:`spool_models`).
    P : SymbolicParameters
        Symbolic plant parameters (the servo-valve dynamics of the spool models).
    disc : Discretisation
        Gives Ts, s, and the structural choices used here.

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


@dataclass(frozen=True)
class FrontEndGains:
    """Settings of the measurement side shared by all controllers.

    The observer speeds are those of the paper's three NDOs (eqs. 26–28; the paper's
    values are η_i2 = 200, η_i3 = η_o1 = 100 1/s) and of the velocity observer. The
    defaults are faster: with the paper's η_i2 the estimate of a 50 kN load drop takes
    3/η_i2 = 15 ms, during which the position loop keeps feeding the cap side (see the
    ``docs/deviations.md`` and ``docs/controllers.md``). The linear zones δ of the TDs' fal
    (see ``td.py``) are per physical quantity, in its unit.
    """

    eta_i2: float = gain_field(
        500.0, "1/s", "NDO gain, velocity channel, eq. (26) (paper: 200)")
    eta_i3: float = gain_field(300.0, "1/s", "NDO gain, p1 channel, eq. (27) (paper: 100)")
    eta_o1: float = gain_field(300.0, "1/s", "NDO gain, p2 channel, eq. (28) (paper: 100)")
    measurement_td_speed: float = gain_field(
        300.0, "1/s",
        "TD speed r of the rod velocity/acceleration from x_L (velocity_estimator='td')",
    )
    eso_bandwidth: float = gain_field(
        100.0, "1/s",
        "triple pole of the extended-state observer (velocity_estimator='eso')",
    )
    role_switch_velocity: float = gain_field(
        5e-3, "m/s",
        "demanded speed at which the metering roles switch (directions='both'), hysteresis",
    )
    role_transfer_time: float = gain_field(
        0.05, "s",
        "the meter-out reference moves to the new set-point over this time after a switch",
    )
    zone_position: float = gain_field(1e-3, "m", "TD linear zone for positions")
    zone_velocity: float = gain_field(1e-2, "m/s", "TD linear zone for velocities")
    zone_pressure: float = gain_field(1e5, "Pa", "TD linear zone for pressures")
    zone_spool: float = gain_field(1e-2, "1", "TD linear zone for spool openings")
    zone_spool_rate: float = gain_field(1.0, "1/s", "TD linear zone for spool velocities")
    fault_limit: float = gain_field(
        10.0, "samples", "consecutive faulty samples before the safe fallback command"
    )
    stroke_margin: float = gain_field(
        1e-3, "m", "x_d is kept this far inside the stroke ends (the end stops)")

    def __post_init__(self) -> None:
        check_finite_fields(self)
        for name, _value, unit in gain_entries(self):
            require_positive(name, getattr(self, name), unit)


@dataclass
class RodMotion:
    """What the front end estimates of the rod and the disturbances at this sample.

    Attributes
    ----------
    v_hat, a_hat : ca.SX
        Rod velocity and acceleration, m/s and m/s².
    theta_i2, theta_i3, theta_o1 : ca.SX
        The paper's NDO estimates, eqs. (26)–(28): of the acceleration (m/s²), of ṗ1 and
        of ṗ2 (Pa/s) not explained by the nominal model.
    theta_rates : tuple[ca.SX, ca.SX, ca.SX]
        Their rates over the last sample (:func:`estimate_rate`), m/s³, Pa/s².
    rates : ca.SX
        The nominal plant rates at the estimate x̂ (no load, no disturbance).
    x_hat : ca.SX
        The estimate x̂ = (x_L, v̂, p1, p2, spool models) the rates are evaluated at.
    """

    v_hat: ca.SX
    a_hat: ca.SX
    theta_i2: ca.SX
    theta_i3: ca.SX
    theta_o1: ca.SX
    rates: ca.SX
    x_hat: ca.SX
    theta_rates: tuple[ca.SX, ca.SX, ca.SX] = (ca.SX(0), ca.SX(0), ca.SX(0))


def estimate_vector(inputs: Inputs, spools: SpoolModels, velocity: ca.SX) -> ca.SX:
    """x̂ = (x_L, v̂, p1, p2, x̂_v1, v̂_v1, x̂_v2, v̂_v2): measured, estimated and modelled.

    Parameters
    ----------
    inputs : Inputs
        The checked measurements (x_L, m; p1, p2, Pa).
    spools : SpoolModels
        The modelled spool openings (1) and velocities (1/s).
    velocity : ca.SX
        The estimated rod velocity v̂, m/s.

    Returns
    -------
    ca.SX
        The 8-vector x̂ in the plant's state order.
    """
    return ca.vertcat(inputs.x_l, velocity, inputs.p1, inputs.p2, spools.x_v1, spools.v_v1,
                      spools.x_v2, spools.v_v2)


def rod_motion_ndo(
    ctx: LawContext, inputs: Inputs, spools: SpoolModels, p_nominal: ca.SX, eta: ca.SX,
    disc: Discretisation,
) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Rod velocity v̂ and the velocity-channel NDO θ̂_i2 (eq. 26), decoupled.

    The NDO's input is the acceleration of the measured position, the second difference
    a_m = (v_m,k − v_m,k−1)/Ts of the mean velocities v_m,k = (x_k − x_{k−1})/Ts (the
    acceleration at t_{k−1}), minus the nominal acceleration f_{k−1} there::

        θ̂_k = e^{−η·Ts}·θ̂_{k−1} + (1 − e^{−η·Ts})·(a_m − f_{k−1})

    so θ̂_i2 follows a load step at its own η_i2, one sample late, without overshoot
    (no other estimator sits in its loop). The velocity is the last interval's mean
    extrapolated by half a sample with the modelled acceleration,
    v̂_k = v_m,k + (Ts/2)·(f_k + θ̂_k). States ``obs_x_L``, ``obs_mean_velocity``,
    ``obs_acceleration`` (f_{k−1}) and ``ndo_theta_i2``; at start-up the rod is at
    rest and θ̂_i2 = −(nominal acceleration), as for every NDO.

    Parameters
    ----------
    ctx : LawContext
        The control law's context (y, r, pc and its states).
    inputs : Inputs
        This sample's checked measurements and references (:func:`read_inputs`).
    spools : SpoolModels
        The controller's spool models at this sample (:func:`spool_models`).
    p_nominal : ca.SX
        The controller's nominal plant parameter vector (no load).
    eta : ca.SX
        η_i2, the NDO gain of the velocity channel, 1/s.
    disc : Discretisation
        Gives Ts, s, and the structural choices used here.

    Returns
    -------
    (v̂, θ̂_i2, θ̂_i2') : m/s, m/s², m/s³ (the last by :func:`estimate_rate`).
    """
    def nominal_acceleration(velocity: ca.SX) -> ca.SX:
        return nominal_rates(estimate_vector(inputs, spools, velocity), p_nominal)[1]

    at_rest = nominal_acceleration(ca.SX(0))
    x_prev = ctx.state("obs_x_L", "m", start=inputs.x_l)
    v_mean_prev = ctx.state("obs_mean_velocity", "m/s", start=0.0)
    f_prev = ctx.state("obs_acceleration", "m/s^2", start=at_rest)
    theta_prev = ctx.state("ndo_theta_i2", "m/s^2", start=-at_rest)
    ts = disc.sample_time
    v_mean = (inputs.x_l - x_prev) / ts
    measured = (v_mean - v_mean_prev) / ts
    if disc.ndo_method == "exact":
        decay = ca.exp(-eta * ts)
    else:
        decay = 1 - eta * ts
    theta = decay * theta_prev + (1 - decay) * (measured - f_prev)
    v_hat = v_mean + ts / 2 * (nominal_acceleration(v_mean) + theta)
    ctx.set_next("obs_x_L", inputs.x_l)
    ctx.set_next("obs_mean_velocity", v_mean)
    ctx.set_next("obs_acceleration", nominal_acceleration(v_hat))
    ctx.set_next("ndo_theta_i2", theta)
    return v_hat, theta, estimate_rate(theta, theta_prev, disc)


def rod_motion(
    ctx: LawContext, inputs: Inputs, spools: SpoolModels, p_nominal: ca.SX,
    fe: dict[str, ca.SX], td_exponent: ca.SX, disc: Discretisation,
) -> RodMotion:
    """v̂, â and the three NDO estimates by the estimator ``disc.velocity_estimator``.

    ``"ndo"``: :func:`rod_motion_ndo`, â = nominal acceleration at x̂ + θ̂_i2.
    ``"eso"``: :func:`rod_motion_observer` (â its own), θ̂_i2 an NDO on its v̂.
    ``"td"``: TDs on x_L and v̂, θ̂_i2 an NDO on v̂. θ̂_i3 and θ̂_o1 are NDOs on the
    measured p1 and p2 with the nominal rates at x̂ (eqs. 27–28) in every case.

    Parameters
    ----------
    ctx : LawContext
        The control law's context (y, r, pc and its states).
    inputs : Inputs
        This sample's checked measurements and references (:func:`read_inputs`).
    spools : SpoolModels
        The controller's spool models at this sample (:func:`spool_models`).
    p_nominal : ca.SX
        The controller's nominal plant parameter vector (no load).
    fe : dict[str, ca.SX]
        Front-end parameter symbols by :class:`FrontEndGains` field name.
    td_exponent : ca.SX
        Exponent α of the TDs' fal, 1 (used by ``"td"`` only).
    disc : Discretisation
        Gives Ts, s, and the structural choices used here.

    Returns
    -------
    RodMotion
        v̂, â, the NDO estimates and their rates, the nominal rates and x̂.
    """
    if disc.velocity_estimator == "ndo":
        v_hat, theta_i2, rate_i2 = rod_motion_ndo(ctx, inputs, spools, p_nominal,
                                                  fe["eta_i2"], disc)
        if injecting():  # an oracle study writes the true v, θ_i2 (never on a rig)
            v_hat, theta_i2 = injected(ctx, v_hat, theta_i2)
        x_hat = estimate_vector(inputs, spools, v_hat)
        rates = nominal_rates(x_hat, p_nominal)
        a_hat = rates[1] + theta_i2
    else:
        if disc.velocity_estimator == "eso":
            v_hat, a_hat, _d = rod_motion_observer(ctx, inputs, spools, p_nominal,
                                                   fe["eso_bandwidth"], disc)
        else:
            z = zones(fe)
            _x_f, v_hat = differentiate(ctx, "x_L", "m", inputs.x_l,
                                        fe["measurement_td_speed"], td_exponent,
                                        z["position"], disc)
            _v_f, a_hat = differentiate(ctx, "v_hat", "m/s", v_hat,
                                        fe["measurement_td_speed"], td_exponent,
                                        z["velocity"], disc)
        x_hat = estimate_vector(inputs, spools, v_hat)
        rates = nominal_rates(x_hat, p_nominal)
        theta_i2, rate_i2 = observe(ctx, "theta_i2", "m/s", v_hat, rates[1], fe["eta_i2"],
                                    disc)
    theta_i3, rate_i3 = observe(ctx, "theta_i3", "Pa", inputs.p1, rates[2], fe["eta_i3"],
                                disc)
    theta_o1, rate_o1 = observe(ctx, "theta_o1", "Pa", inputs.p2, rates[3], fe["eta_o1"],
                                disc)
    return RodMotion(v_hat, a_hat, theta_i2, theta_i3, theta_o1, rates, x_hat,
                     (rate_i2, rate_i3, rate_o1))


def zones(fe: dict[str, ca.SX]) -> dict[str, ca.SX]:
    """The TD linear zones by quantity name, from the front-end parameter symbols.

    Parameters
    ----------
    fe : dict[str, ca.SX]
        Front-end parameter symbols by :class:`FrontEndGains` field name.

    Returns
    -------
    dict[str, ca.SX]
        δ for ``position`` (m), ``velocity`` (m/s), ``pressure`` (Pa), ``spool`` (1) and
        ``spool_rate`` (1/s).
    """
    return {"position": fe["zone_position"], "velocity": fe["zone_velocity"],
            "pressure": fe["zone_pressure"], "spool": fe["zone_spool"],
            "spool_rate": fe["zone_spool_rate"]}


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
    ctx : LawContext
        The control law's context (y, r, pc and its states).
    inputs : Inputs
        This sample's checked measurements and references (:func:`read_inputs`).
    fe : dict[str, ca.SX]
        Front-end parameter symbols by :class:`FrontEndGains` field name.
    disc : Discretisation
        Gives Ts, s, and the structural choices used here.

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
