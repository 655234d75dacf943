"""The controller's model of the plant, and the guards every controller applies.

A controller only measures y = (x_L, p1, p2). What it needs besides — the nominal rates
of eqs. (23) and (25), the flow gains c3, d1 and the spool states — comes from its *own*
copy of the rig parameters (entries of ``pc``) through the plant's CasADi Function
``plant().ode`` and its building blocks, never from a second transcription:

* :func:`nominal_rates` — ẋ of the nominal plant (no load, no uncertainty) at the
  controller's estimate x̂ = (x_L, v̂, p1, p2, x̂_v1, v̂_v1, x̂_v2, v̂_v2). Row 1 is
  c1·x3 + c2·x2 + δ2 of eq. (23), row 2 is c3·x4 + c4·x2, row 3 is d1·x_o2 + δ_o1 of
  eq. (25) (plus the leakages the model knows; the pressure-limit paths and end stops
  left out, :data:`MODEL_WITHOUT_LIMITS`).
* :func:`spool_flow_split` — the pressure rate of a chamber as the spool-independent
  part plus the gains per unit opening towards supply and towards tank, i.e. c3 (or
  d1) for x_v ≥ 0 and for x_v < 0 (eq. 3's ΔP depends on the sign of the spool).
* :func:`invert_flow_split` — the spool opening that gives a wanted pressure rate.
* :func:`spool_model_step` — the servo valve eqs. (17)–(18) (the model's
  ``spool_acceleration``), integrated by RK4 over Ts from the controller's own
  previous command: the spools are not measured, so the controller carries a model.
* :func:`sanitise` — replaces a NaN, ±Inf or implausible sample by the last good one.
"""

from __future__ import annotations

import functools
import math

import casadi as ca

from smehs_sym.controllers.shared_docs import shared_docs
from smehs_sym.plant.model import INPUTS, STATES, SymbolicParameters, plant, spool_acceleration
from smehs_sym.plant.params import RigParameters

DBL_MAX = 1.7976931348623157e308

# Plausible measurement ranges, as fractions of the nominal rig (documented policy):
# a position more than 10 % of the stroke outside [0, L], or a pressure below −0.2 MPa
# gauge (beyond vacuum) or above 1.5× the relief pressure, is a faulty sample.
POSITION_MARGIN_FRACTION = 0.1
PRESSURE_FLOOR = -0.2e6  # Pa gauge
PRESSURE_CEILING_FACTOR = 1.5

# The "exact" controllers compensate the servo valves' lag and regulate through them; the
# sampled loop was verified stable on the paper rig for Ts = 0.05-2.0 ms (all controllers,
# grid of positions and loads, with and without ADS) and found unstable at 2.5 ms with
# ADS (the meter-out loop near 900 rad/s) and at 3 ms without: ω_v·Ts must stay below
# this for both valves (1.38 for valve 2 at 2 ms; 1.73 at 2.5 ms).
VALVE_SAMPLING_LIMIT = 1.4

# RK4 is stable for λh on the negative real axis down to −2.785 and on the imaginary
# axis up to ±2.828; the spool model's fastest eigenvalue must keep |λ|h below this.
RK4_STABLE_STEP = 2.5


def is_finite(value: ca.SX) -> ca.SX:
    """1 where ``value`` is finite, 0 for NaN and ±Inf (comparisons with NaN are false).

    Parameters
    ----------
    value : ca.SX
        Any expression (any unit).

    Returns
    -------
    ca.SX
        1 or 0, same shape.
    """
    return ca.fabs(value) <= DBL_MAX


def sanitise(value: ca.SX, held: ca.SX, lower: ca.SX, upper: ca.SX) -> tuple[ca.SX, ca.SX]:
    """``(value or held, ok)``: the sample if it is finite and within [lower, upper].

    NaN fails both comparisons, so it is caught without an isnan operation; ``if_else``
    selects without arithmetic on the rejected branch, so a NaN never leaks through.

    Parameters
    ----------
    value : ca.SX
        This sample's reading.
    held : ca.SX
        The last good reading, same unit.
    lower, upper : ca.SX
        The plausible range, same unit.

    Returns
    -------
    tuple[ca.SX, ca.SX]
        The value to use (same unit) and ``ok`` (1 if the sample was accepted, else 0).
    """
    ok = ca.logic_and(value >= lower, value <= upper)
    return ca.if_else(ok, value, held), ok


def guard_finite(value: ca.SX, fallback: ca.SX) -> ca.SX:
    """``value`` if it is finite, else ``fallback``.

    Parameters
    ----------
    value : ca.SX
        The expression to guard.
    fallback : ca.SX
        Its replacement where it is NaN or ±Inf, same unit.

    Returns
    -------
    ca.SX
        ``value`` or ``fallback``.
    """
    return ca.if_else(is_finite(value), value, fallback)


def finite_state_guard(next_state: ca.SX, state: ca.SX) -> ca.SX:
    """The controllers' last-resort state guard: every entry of ``next_state`` that is
    not finite is replaced by the entry of ``state``, or by 0 if that is not finite
    either, so the result is finite for any input.

    The exported C applies the same rule in ``P_step`` (with one test of a sum on the
    fast path and this per-entry detail only when the sum is not finite, see
    ``smehs_sym.codegen.generate``), since an SX expression evaluates both branches.

    Parameters
    ----------
    next_state : casadi.SX
        Column of the states' updates (their units).
    state : casadi.SX
        Column of the states given to the step, same size and units.

    Returns
    -------
    casadi.SX
        Column, the guarded next state.
    """
    return ca.vertcat(*[
        ca.if_else(is_finite(next_state[k]), next_state[k],
                   ca.if_else(is_finite(state[k]), state[k], 0))
        for k in range(next_state.numel())])


def measurement_bounds(P: SymbolicParameters) -> tuple[tuple[ca.SX, ca.SX], ...]:
    """Plausible ranges of (x_L, p1, p2) in (m, Pa, Pa), from the nominal rig.

    Parameters
    ----------
    P : SymbolicParameters
        Symbolic rig parameters (stroke, m; relief pressure, Pa).

    Returns
    -------
    tuple[tuple[ca.SX, ca.SX], ...]
        (lower, upper) of x_L (m), p1 and p2 (Pa gauge).
    """
    margin = POSITION_MARGIN_FRACTION * P.stroke
    pressure = (ca.SX(PRESSURE_FLOOR), PRESSURE_CEILING_FACTOR * P.relief_pressure)
    return (-margin, P.stroke + margin), pressure, pressure


def clip(value: ca.SX, lower: ca.SX | float, upper: ca.SX | float) -> ca.SX:
    """``value`` limited to [lower, upper].

    Parameters
    ----------
    value : ca.SX
        The expression to limit.
    lower, upper : ca.SX or float
        The bounds, same unit.

    Returns
    -------
    ca.SX
        The clipped value.
    """
    return ca.fmin(ca.fmax(value, lower), upper)


MODEL_WITHOUT_LIMITS: dict[str, float] = {"pressure_limit_conductance": 0.0,
                                          "end_stop_stiffness": 0.0, "end_stop_damping": 0.0}
"""Rig entries the controllers' model of the plant takes at 0, whatever the rig says: the
pressure-limit paths (anti-cavitation, relief) and the end-stop contacts are left out of
:func:`nominal_rates` and :func:`nominal_rate_jacobian`. Within the rated pressures and the
stroke their softplus terms are exactly 0 anyway (exp underflows); where they are not
(p1 cavitating after the §5.3 drop) the controller does not need them, and without them its
step has 6 exp, 6 log1p and 2 tanh fewer. The simulated plant keeps them (it is the model);
the simulated and the exported controller are the same (the export folds these entries out
as unused)."""


@functools.cache
def _rate_functions() -> tuple[ca.Function, ca.Function]:
    full = plant().ode
    x = ca.SX.sym("x", len(STATES))
    u = ca.SX.sym("u", len(INPUTS))
    p = ca.SX.sym("p", full.size1_in(2))
    names = RigParameters.field_names()
    p_model = ca.vertcat(*[ca.SX(0.0) if names[k] in MODEL_WITHOUT_LIMITS else p[k]
                           for k in range(p.numel())])
    xdot = full(x, u, p_model)
    ode = ca.Function("nominal_rates", [x, u, p], [xdot])
    jac = ca.Function("nominal_rate_jacobian", [x, u, p], [ca.jacobian(xdot, x)])
    return ode, jac


@shared_docs
def nominal_rates(x_hat: ca.SX, p_nominal: ca.SX) -> ca.SX:
    """ẋ of the nominal plant at the estimate x̂, with no load and no uncertainty.

    The valve commands are set to zero: they only enter the spool accelerations, which
    the controllers take from :func:`spool_model_step` instead.

    Parameters
    ----------
    {{x_hat, p_nominal}}

    Returns
    -------
    ca.SX
        ẋ (8-vector, the states' units per second).
    """
    ode, _ = _rate_functions()
    return ode(x_hat, ca.SX.zeros(len(INPUTS)), p_nominal)


@shared_docs
def nominal_rate_jacobian(x_hat: ca.SX, p_nominal: ca.SX) -> ca.SX:
    """∂ẋ/∂x of the nominal plant at x̂ (8×8), e.g. c1 = ∂v̇/∂p1 = A1/m.

    Parameters
    ----------
    {{x_hat, p_nominal}}

    Returns
    -------
    ca.SX
        The 8×8 Jacobian, entry (i, j) in unit(ẋ_i)/unit(x_j).
    """
    _, jac = _rate_functions()
    return jac(x_hat, ca.SX.zeros(len(INPUTS)), p_nominal)


@shared_docs
def spool_flow_split(
    x_hat: ca.SX, p_nominal: ca.SX, pressure_index: int, spool_index: int
) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Pressure rate = base + x⁺·gain_supply + x⁻·gain_tank for the spool at ``spool_index``.

    Obtained by evaluating the nominal plant with that spool at 0, +1 and −1 (the
    orifice law is linear in the opening on either side of null, eq. 3):
    gain_supply = β/V·K_v·√(p_s − p) and gain_tank = β/V·K_v·√(p − p_0) per unit
    opening, i.e. the paper's c3 (chamber 1) or d1 (chamber 2) for each spool sign.

    Parameters
    ----------
    {{x_hat, p_nominal}}
    pressure_index : int
        Index in x̂ of the chamber pressure (2: p1, 3: p2).
    spool_index : int
        Index in x̂ of the spool opening (4: x_v1, 6: x_v2).

    Returns
    -------
    tuple[ca.SX, ca.SX, ca.SX]
        base, gain_supply, gain_tank: Pa/s, and Pa/s per unit opening.
    """
    def rate_at(opening: float) -> ca.SX:
        x = ca.vertcat(*[x_hat[k] if k != spool_index else ca.SX(opening)
                         for k in range(x_hat.numel())])
        return nominal_rates(x, p_nominal)[pressure_index]

    base = rate_at(0.0)
    return base, rate_at(1.0) - base, base - rate_at(-1.0)


def invert_flow_split(
    wanted_rate: ca.SX, base: ca.SX, gain_supply: ca.SX, gain_tank: ca.SX,
    gain_floor: ca.SX,
) -> tuple[ca.SX, ca.SX]:
    """Spool opening giving ``wanted_rate`` (unclipped) and the gain used (c3 or d1).

    A rate above the base needs the supply land (x_v > 0), below it the tank land.
    Gains are floored at ``gain_floor`` (> 0) so that a vanishing pressure drop gives
    a large but finite opening instead of a division by zero.

    Parameters
    ----------
    wanted_rate : ca.SX
        The pressure rate to obtain, Pa/s.
    base : ca.SX
        The rate at null opening, Pa/s (:func:`spool_flow_split`).
    gain_supply, gain_tank : ca.SX
        Rate per unit opening towards supply and towards tank, Pa/s.
    gain_floor : ca.SX
        Lower bound of the gain used, Pa/s (> 0).

    Returns
    -------
    tuple[ca.SX, ca.SX]
        The opening (1, unclipped) and the gain used, Pa/s per unit opening.
    """
    excess = wanted_rate - base
    gain = ca.if_else(excess >= 0, ca.fmax(gain_supply, gain_floor),
                      ca.fmax(gain_tank, gain_floor))
    return excess / gain, gain


@shared_docs
def spool_model_step(
    spool: ca.SX, spool_rate: ca.SX, command: ca.SX, valve: int, P: SymbolicParameters,
    sample_time: float, substeps: int,
) -> tuple[ca.SX, ca.SX]:
    """The controller's spool model advanced over Ts with the command held (RK4).

    ``valve`` is 1 (meter-in, eq. 17) or 2 (meter-out, eq. 18).

    Parameters
    ----------
    {{spool, spool_rate}}
    command : ca.SX
        u held over the sample, 1.
    {{valve (eqs)}}
    {{P}}
    sample_time : float
        Ts, s.
    substeps : int
        RK4 substeps per sample.

    Returns
    -------
    tuple[ca.SX, ca.SX]
        x_v and ẋ_v at the next sample.

    Raises
    ------
    {{valve error}}
    """
    gain, omega, zeta = valve_constants(valve, P)

    def rhs(x: ca.SX, v: ca.SX) -> tuple[ca.SX, ca.SX]:
        return v, spool_acceleration(x, v, command, gain, omega, zeta, P)

    h = sample_time / substeps
    x, v = spool, spool_rate
    for _ in range(substeps):
        k1 = rhs(x, v)
        k2 = rhs(x + h / 2 * k1[0], v + h / 2 * k1[1])
        k3 = rhs(x + h / 2 * k2[0], v + h / 2 * k2[1])
        k4 = rhs(x + h * k3[0], v + h * k3[1])
        x = x + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v = v + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    return x, v


SPOOL_MODELS = ("rk4", "exact")
"""Discretisations of the controller's spool models: RK4 substeps of the full model, or
the exact discrete-time step of its linear part with the travel stop as a hard limit."""

_EXPM_SQUARINGS = 4
_EXPM_ORDER = 10


def _expm_taylor(m: ca.SX) -> ca.SX:
    """exp(m) by a Taylor polynomial of (m / 2^s) and s squarings (s = 4, order 10).

    With ‖m‖ ≤ 3.4 (ω_v·Ts ≤ 1.4, ξ_v ≤ 1, validated) the scaled norm is below 0.22 and
    the truncation error below 1e-15 relative, before the squarings double it s times.
    """
    scaled = m / 2**_EXPM_SQUARINGS
    n = m.size1()
    term = ca.SX.eye(n)
    total = ca.SX.eye(n)
    for k in range(1, _EXPM_ORDER + 1):
        term = ca.mtimes(term, scaled) / k
        total = total + term
    for _ in range(_EXPM_SQUARINGS):
        total = ca.mtimes(total, total)
    return total


@shared_docs
def spool_model_exact_step(
    spool: ca.SX, spool_rate: ca.SX, command: ca.SX, valve: int, P: SymbolicParameters,
    sample_time: float,
) -> tuple[ca.SX, ca.SX]:
    """The controller's spool model over Ts, command held: the exact discrete-time step
    of its linear part, the travel stop as a hard limit.

    The matrices are the Jacobians of the plant's own spool equation
    (:func:`~smehs_sym.plant.model.spool_acceleration`) at rest at null, where the stop
    adds nothing (its softplus is e^−5000 = 0 there): ż = A·z + B·u with z = (x_v, ẋ_v),
    discretised with a zero-order hold, [A_d B_d; 0 1] = exp([A B; 0 0]·Ts) (Taylor
    series with scaling and squaring, :func:`_expm_taylor`). The command is already
    clipped to [−1, 1] (the amplifier's saturation is the identity there). Beyond the
    rated travel the spool is set back to ±1 and its outward velocity to 0 (an
    inelastic stop, where the full model's stiff softplus stop lets it penetrate by
    about the stop width, 2e-4). With the rig folded into constants
    (:func:`smehs_sym.codegen.fold.fold_rig`) A_d and B_d are numbers and the step is six
    multiply-adds and the limit, instead of the RK4 stages with their exp and log1p.

    Parameters
    ----------
    {{spool, spool_rate}}
    command : ca.SX
        u held over the sample, in [−1, 1].
    {{valve (eqs)}}
    {{P}}
    sample_time : float
        Ts, s.

    Returns
    -------
    (ca.SX, ca.SX)
        x_v and ẋ_v at the next sample.
    """
    gain, omega, zeta = valve_constants(valve, P)
    z = ca.SX.sym("z", 2)
    u = ca.SX.sym("u")
    rate = ca.vertcat(z[1], spool_acceleration(z[0], z[1], u, gain, omega, zeta, P))
    rest = [z, u]
    a = ca.substitute(ca.jacobian(rate, z), ca.vertcat(*rest), ca.SX.zeros(3))
    b = ca.substitute(ca.jacobian(rate, u), ca.vertcat(*rest), ca.SX.zeros(3))
    augmented = ca.vertcat(ca.horzcat(a, b), ca.SX.zeros(1, 3)) * sample_time
    phi = _expm_taylor(augmented)
    x = phi[0, 0] * spool + phi[0, 1] * spool_rate + phi[0, 2] * command
    v = phi[1, 0] * spool + phi[1, 1] * spool_rate + phi[1, 2] * command
    beyond = ca.fabs(x) > 1
    outward = x * v > 0
    # at the stop: sign(x) beyond it, x within it, i.e. x clamped to [−1, 1] (two
    # comparisons and selects instead of fabs, sign and two selects)
    return (ca.fmin(ca.fmax(x, -1.0), 1.0),
            ca.if_else(ca.logic_and(beyond, outward), 0, v))


@shared_docs
def valve_constants(valve: int, P: SymbolicParameters) -> tuple[ca.SX, ca.SX, ca.SX]:
    """(K_s, ω_v, ξ_v) of valve 1 or 2.

    Parameters
    ----------
    {{valve}}
    {{P}}

    Returns
    -------
    tuple[ca.SX, ca.SX, ca.SX]
        Valve gain K_s (1), natural frequency ω_v (rad/s) and damping ξ_v (1).

    Raises
    ------
    {{valve error}}
    """
    if valve == 1:
        return (P.meter_in_valve_gain, P.meter_in_valve_natural_frequency,
                P.meter_in_valve_damping)
    if valve == 2:
        return (P.meter_out_valve_gain, P.meter_out_valve_natural_frequency,
                P.meter_out_valve_damping)
    raise ValueError(f"valve must be 1 or 2, got {valve!r}")


@shared_docs
def spool_command_split(
    spool: ca.SX, spool_rate: ca.SX, valve: int, P: SymbolicParameters
) -> tuple[ca.SX, ca.SX]:
    """Spool acceleration = free + gain·u (eqs. 17–18): ``(free, gain)``.

    ``free`` is the acceleration at u = 0 (c6·x4 + c7·x5 of eq. 43, with the travel
    stop); ``gain`` = ∂ẍ_v/∂u = K_s·ω_v² (c5, d2), by ``casadi.jacobian``.

    Parameters
    ----------
    spool, spool_rate : ca.SX
        x_v (units of rated travel) and ẋ_v (1/s).
    {{valve}}
    {{P}}

    Returns
    -------
    tuple[ca.SX, ca.SX]
        ``free`` (1/s²) and ``gain`` (1/s² per unit command).

    Raises
    ------
    {{valve error}}
    """
    gain, omega, zeta = valve_constants(valve, P)
    u = ca.SX.sym("u_probe")
    acc = spool_acceleration(spool, spool_rate, u, gain, omega, zeta, P)
    free = ca.substitute(acc, u, ca.SX(0))
    command_gain = ca.substitute(ca.jacobian(acc, u), u, ca.SX(0))
    return free, command_gain


def validate_valve_sampling(nominal: RigParameters, sample_time: float) -> None:
    """Raise ValueError if Ts is too long to sample the servo valves' dynamics.

    Both valves must satisfy ω_v·Ts ≤ :data:`VALVE_SAMPLING_LIMIT` (the measured limit of
    the controllers that compensate and close loops through the valves).

    Parameters
    ----------
    nominal : RigParameters
        The controller's model of the rig (valve natural frequencies, rad/s).
    sample_time : float
        Ts, s.

    Raises
    ------
    ValueError
        If ω_v·Ts exceeds the limit for either valve (the message gives the longest Ts).
    """
    for name in ("meter_in_valve_natural_frequency", "meter_out_valve_natural_frequency"):
        omega = getattr(nominal, name)
        if not omega * sample_time <= VALVE_SAMPLING_LIMIT:
            longest = VALVE_SAMPLING_LIMIT / max(nominal.meter_in_valve_natural_frequency,
                                                 nominal.meter_out_valve_natural_frequency)
            raise ValueError(
                f"'sample_time' = {sample_time!r} s is too long for this controller: the "
                f"valve with {name} = {omega:.4g} rad/s needs ω·Ts ≤ {VALVE_SAMPLING_LIMIT:g} "
                f"(Ts ≤ {longest * 1e3:.3g} ms on this rig); the sampled loop is unstable "
                "beyond (docs/controllers.md, sample time)")


def validate_spool_model(nominal: RigParameters, sample_time: float, substeps: int,
                         method: str = "rk4") -> None:
    """Raise ValueError if RK4 with ``substeps`` cannot integrate the spool model at Ts.

    The bound uses the stiffest spool eigenvalue, ω_v·√(1 + stop ratio) (the travel
    stop adds ``spool_stop_frequency_ratio``·ω_v² of stiffness). The ``"exact"`` step
    (:func:`spool_model_exact_step`) is stable for any Ts; it needs ξ_v ≤ 1 for the
    accuracy of its matrix exponential (ω_v·Ts is bounded by
    :func:`validate_valve_sampling`).

    Parameters
    ----------
    nominal : RigParameters
        The controller's model of the rig.
    sample_time : float
        Ts, s.
    substeps : int
        RK4 substeps per sample (``"rk4"``).
    method : {"rk4", "exact"}
        The spool models' discretisation.
    """
    if not (isinstance(substeps, int) and substeps >= 1):
        raise ValueError(f"'spool_model_substeps' = {substeps!r} must be a positive integer")
    if method not in SPOOL_MODELS:
        raise ValueError(f"'spool_model' = {method!r} must be one of {SPOOL_MODELS}")
    if method == "exact":
        validate_valve_sampling(nominal, sample_time)
        for name in ("meter_in_valve_damping", "meter_out_valve_damping"):
            zeta = getattr(nominal, name)
            if not 0.0 <= zeta <= 1.0:
                raise ValueError(f"{name!r} = {zeta!r} (1) must lie in [0, 1] for "
                                 "spool_model = 'exact' (use 'rk4' for an overdamped valve)")
        return
    h = sample_time / substeps
    stiff = math.sqrt(1.0 + nominal.spool_stop_frequency_ratio)
    for name in ("meter_in_valve_natural_frequency", "meter_out_valve_natural_frequency"):
        omega = getattr(nominal, name)
        if not omega * stiff * h < RK4_STABLE_STEP:
            raise ValueError(
                f"{name!r} = {omega!r} rad/s is too fast for the controller's spool model "
                f"at sample_time = {sample_time!r} s with {substeps} RK4 substeps: "
                f"ω·√(1+{nominal.spool_stop_frequency_ratio:g})·Ts/N = "
                f"{omega * stiff * h:.4g} must be below {RK4_STABLE_STEP}"
            )
