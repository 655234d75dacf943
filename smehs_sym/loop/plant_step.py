"""The plant over one sample with its inputs held, by fixed-step RK4 on ``plant().ode``.

The one fixed-step plant step of the toolkit: the simulator's ``"rk4"`` mode
(:func:`smehs_sym.loop.simulate.plant_step_function`), the sampled-loop analysis
(:mod:`smehs_sym.loop.loop_check`, which differentiates through it) and the C export of
the plant for software-in-the-loop (``P_plant_step``) all use :func:`rk4_step`; the plant
FMU uses the same formula (:func:`rk4_increment`) with the step length as an input.
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from smehs_sym.plant.model import INPUTS, STATES, plant

STATE_SCALE = np.array([0.1, 0.1, 1e7, 1e7, 1.0, 100.0, 1.0, 100.0])
"""Typical magnitude of each state (m, m/s, Pa, Pa, 1, 1/s, 1, 1/s); used to scale the
integrators' states and residuals, and to compare trajectories."""

DEFAULT_SUBSTEPS = 16
# 16 RK4 steps per 1 ms sample (h = 62.5 us): the air-release zone has modes near
# 1.2e4 1/s during fast transients, beyond RK4's stability at 8 substeps (2.2e4 1/s is
# the limit at h = 125 us, with little margin); 16 agree with CVODES to ~5e-4 (scaled).


def rk4_increment(x, u, p, h):
    """The plant state after one classical Runge–Kutta step of length ``h`` (s) with ``u``
    held: the one RK4 formula of the toolkit (``h`` a number or a CasADi symbol)."""
    ode = plant().ode
    k1 = ode(x, u, p)
    k2 = ode(x + h / 2 * k1, u, p)
    k3 = ode(x + h / 2 * k2, u, p)
    k4 = ode(x + h * k3, u, p)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def _symbols() -> tuple[ca.SX, ca.SX, ca.SX]:
    return (ca.SX.sym("x", len(STATES)), ca.SX.sym("u", len(INPUTS)),
            ca.SX.sym("p", len(plant().parameter_names)))


@functools.cache
def _rk4_substep(h: float) -> ca.Function:
    """``(x, u, p) -> x`` after one classical Runge–Kutta step of length ``h`` (s)."""
    x, u, p = _symbols()
    return ca.Function("plant_rk4_substep", [x, u, p], [rk4_increment(x, u, p, h)])


@functools.cache
def rk4_substep_function() -> ca.Function:
    """``plant_substep(x, u, p, h) -> x_next``: one RK4 step whose length ``h`` (s) is an
    input (the plant FMU's integrator, :mod:`smehs_sym.codegen.fmu`)."""
    x, u, p = _symbols()
    h = ca.SX.sym("h")
    return ca.Function("plant_substep", [x, u, p, h], [rk4_increment(x, u, p, h)],
                       ["x", "u", "p", "h"], ["x_next"])


def rk4_step(x, u, p, sample_time: float, substeps: int):
    """The plant state after one sample of ``substeps`` RK4 steps with ``u`` held.

    ``x``, ``u``, ``p`` may be numbers or CasADi symbols (SX: the steps are expanded
    into the expression, as for exact Jacobians; MX: ``substeps`` calls of one substep
    Function).

    Raises
    ------
    ValueError
        If ``substeps`` is not a positive integer.
    """
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ValueError(f"substeps = {substeps!r} must be a positive integer")
    step = _rk4_substep(float(sample_time) / substeps)
    for _ in range(substeps):
        x = step(x, u, p)
    return x


@functools.cache
def rk4_step_function(sample_time: float, substeps: int = DEFAULT_SUBSTEPS) -> ca.Function:
    """``plant_step(x, u, p) -> x_next``: :func:`rk4_step` as a Function (built once)."""
    x = ca.MX.sym("x", len(STATES))
    u = ca.MX.sym("u", len(INPUTS))
    p = ca.MX.sym("p", len(plant().parameter_names))
    return ca.Function("plant_step", [x, u, p], [rk4_step(x, u, p, sample_time, substeps)],
                       ["x", "u", "p"], ["x_next"])


# --- State-dependent substeps ------------------------------------------------------------

ADAPTIVE_LEVELS: tuple[int, int, int, int] = (1, 2, 4, 16)
"""RK4 substeps per sample of the adaptive step: a single step where the plant is smooth,
two where the stage indicator flags the sample, four where the Richardson estimate of
the two half steps is too large, sixteen where that of the four quarter steps still is
or a physical trigger fires."""

ADAPTIVE_TOLERANCE = 1e-3
"""Threshold of the stage indicator (scaled, see :func:`rk4_adaptive_step_function`)."""

ADAPTIVE_RICHARDSON_TOLERANCE = 1e-4
"""Threshold of the Richardson estimate of the two half steps' error, max_i |x(Ts) −
x(Ts/2, Ts/2)|_i / STATE_SCALE_i / 15 (scaled)."""

ADAPTIVE_PRESSURE_MARGIN = 1e6
"""Physical trigger: a chamber pressure below the air-release pressure plus this, Pa
(the air-release/cavitation zone, where the pressure's eigenvalue is large or positive)."""

ADAPTIVE_SPOOL_LIMIT = 0.99
"""Physical trigger: a spool beyond this fraction of its travel (the soft travel stop)."""

_AIR_RELEASE = "air_release_pressure"


def _scale(n_x: int) -> np.ndarray:
    """STATE_SCALE, then 1e7 (Pa) for extra states (the pressure sensors' lags)."""
    return np.concatenate([STATE_SCALE, np.full(n_x - len(STATES), 1e7)])


def _rk4_with_indicator(rhs, t, x, h):
    k1 = rhs(t, x)
    k2 = rhs(t + h / 2, x + h / 2 * k1)
    k3 = rhs(t + h / 2, x + h / 2 * k2)
    k4 = rhs(t + h, x + h * k3)
    d = h * (k1 - k2 - k3 + k4) / ca.DM(_scale(x.numel()))
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), ca.mmax(ca.fabs(d))


def _physical_trigger(x, air_release, margin: float, spool_limit: float):
    """1 where a chamber is near air release or a spool near its stop, else 0 (SX)."""
    return ca.logic_or(
        ca.logic_or(x[2] < air_release + margin, x[3] < air_release + margin),
        ca.logic_or(ca.fabs(x[4]) > spool_limit, ca.fabs(x[6]) > spool_limit))


def adaptive_rk4_function(name: str, rhs, n_x: int, n_args: int, air_release_index: int,
                          sample_time: float, tolerance: float, pressure_margin: float,
                          spool_limit: float,
                          richardson_tolerance: float = ADAPTIVE_RICHARDSON_TOLERANCE
                          ) -> ca.Function:
    """``name(x, a) -> (x_next, substeps)`` over one sample for ``x' = rhs(t, x, a)``
    (t from the sample's start, s), RK4 with 1, 2, 4 or 16 substeps chosen by the state
    (see :func:`rk4_adaptive_step_function`); the plant's states come first in ``x``,
    extra states are scaled by 1e7 (pressures) in the indicator.

    Parameters
    ----------
    name : str
        Name of the Function.
    rhs : callable
        ``rhs(t, x, a)`` on SX symbols, the state derivative.
    n_x, n_args : int
        Sizes of ``x`` and of the argument vector ``a``.
    air_release_index : int
        Where ``a`` holds the air-release pressure (Pa).
    sample_time, tolerance, pressure_margin, spool_limit, richardson_tolerance : float
        As :func:`rk4_adaptive_step_function`.

    Returns
    -------
    ca.Function
        ``name(x, a) -> (x_next, substeps)``.
    """
    ts = float(sample_time)
    x, a = ca.SX.sym("x", n_x), ca.SX.sym("a", n_args)
    t = ca.SX.sym("t")
    f = ca.Function("rhs", [t, x, a], [rhs(t, x, a)])

    def r(tt, xx):
        return f(tt, xx, a)

    p_ar = a[air_release_index]

    def trig(xx):
        return _physical_trigger(xx, p_ar, pressure_margin, spool_limit)

    x1, e1 = _rk4_with_indicator(r, 0.0, x, ts)
    flag1 = ca.logic_or(e1 > tolerance, ca.logic_or(trig(x), trig(x1)))
    one = ca.Function(f"{name}_single", [x, a], [x1, flag1])
    scale = ca.DM(_scale(n_x))
    x_coarse = ca.SX.sym("x_coarse", n_x)

    def level(k: int):
        """k steps of Ts/k from x; flagged if the Richardson estimate against the result
        with k/2 steps (x_coarse), |x_k/2 − x_k| / 15, or a trigger says so."""
        xk = x
        for j in range(k):
            xk, _ = _rk4_with_indicator(r, j * ts / k, xk, ts / k)
        richardson = ca.mmax(ca.fabs(xk - x_coarse) / scale) / 15.0
        flag = ca.logic_or(richardson > richardson_tolerance,
                           ca.logic_or(trig(x), trig(xk)))
        return ca.Function(f"{name}_{k}", [x, a, x_coarse], [xk, flag])

    two, four = level(ADAPTIVE_LEVELS[1]), level(ADAPTIVE_LEVELS[2])
    n_fine = ADAPTIVE_LEVELS[3]
    h = ts / n_fine
    t0 = ca.SX.sym("t0")
    x_sub, _ = _rk4_with_indicator(lambda tt, xx: f(tt, xx, a), t0, x, h)
    sub = ca.Function(f"{name}_substep", [t0, x, a], [x_sub])
    xm, am, xcm = ca.MX.sym("x", n_x), ca.MX.sym("a", n_args), ca.MX.sym("xc", n_x)
    xf = xm
    for j in range(n_fine):
        xf = sub(j * h, xf, am)
    fine = ca.Function(f"{name}_fine", [xm, am], [xf])
    x4, f4 = four(xm, am, xcm)
    escalated4 = ca.Function(
        f"{name}_escalated4", [xm, am, xcm],
        [ca.if_else(f4, ca.vertcat(fine(xm, am), float(n_fine)),
                    ca.vertcat(x4, float(ADAPTIVE_LEVELS[2])), True)])
    x2, f2 = two(xm, am, xcm)
    escalated2 = ca.Function(
        f"{name}_escalated2", [xm, am, xcm],
        [ca.if_else(f2, escalated4(xm, am, x2),
                    ca.vertcat(x2, float(ADAPTIVE_LEVELS[1])), True)])
    x1m, f1 = one(xm, am)
    out = ca.if_else(f1, escalated2(xm, am, x1m),
                     ca.vertcat(x1m, float(ADAPTIVE_LEVELS[0])), True)
    return ca.Function(name, [xm, am], [out[:n_x], out[n_x]], ["x", "a"],
                       ["x_next", "substeps"])


@functools.cache
def rk4_adaptive_step_function(sample_time: float, tolerance: float = ADAPTIVE_TOLERANCE,
                               pressure_margin: float = ADAPTIVE_PRESSURE_MARGIN,
                               spool_limit: float = ADAPTIVE_SPOOL_LIMIT,
                               richardson_tolerance: float = ADAPTIVE_RICHARDSON_TOLERANCE
                               ) -> ca.Function:
    """``plant_step(x, u, p) -> (x_next, substeps)``: RK4 with substeps chosen by the state.

    One RK4 step of length Ts first; if its stage indicator max_i |h (k1 − k2 − k3 +
    k4)_i| / STATE_SCALE_i (for x' = λx it is |x| z³ (1 + z) / 4 with z = hλ: large near
    RK4's stability limit or where the solution bends sharply within the step) exceeds
    ``tolerance`` or a physical trigger fires at its start or end (a chamber pressure
    below the air-release pressure plus ``pressure_margin``, a spool beyond
    ``spool_limit``), the sample is redone with two steps of Ts/2; if their Richardson
    estimate |x(Ts) − x(Ts/2, Ts/2)| / 15 (scaled, max over states) exceeds
    ``richardson_tolerance`` or a trigger fires, with four steps of Ts/4 (the same test
    against the two half steps), and then with sixteen of Ts/16 (:data:`ADAPTIVE_LEVELS`).
    The branches are CasADi conditionals (``if_else(..., short_circuit=True)``), so
    generated C evaluates only the branch taken. ``substeps`` says which one ran.

    Parameters
    ----------
    sample_time : float
        Ts, s.
    tolerance : float
        Threshold of the stage indicator (scaled states).
    pressure_margin : float
        Trigger margin above the air-release pressure, Pa.
    spool_limit : float
        Trigger on |x_v| (fraction of the travel).
    richardson_tolerance : float
        Threshold of the two half steps' error estimate (scaled states).

    Returns
    -------
    ca.Function
        ``plant_step(x, u, p) -> (x_next, substeps)``.
    """
    ode = plant().ode
    nu = len(INPUTS)
    npar = len(plant().parameter_names)
    step = adaptive_rk4_function(
        "plant_rk4_adaptive", lambda t, x, a: ode(x, a[:nu], a[nu:]), len(STATES),
        nu + npar, nu + plant().parameter_names.index(_AIR_RELEASE), sample_time,
        tolerance, pressure_margin, spool_limit, richardson_tolerance)
    x, u, p = (ca.MX.sym("x", len(STATES)), ca.MX.sym("u", nu), ca.MX.sym("p", npar))
    x_next, n = step(x, ca.vertcat(u, p))
    return ca.Function("plant_step", [x, u, p], [x_next, n], ["x", "u", "p"],
                       ["x_next", "substeps"])
