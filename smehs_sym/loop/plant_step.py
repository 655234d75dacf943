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

from smehs_sym.docstrings import fill_from
from smehs_sym.loop.rk4_ladder import Rung, ladder
from smehs_sym.plant.model import INPUTS, STATES, plant

STATE_SCALE = np.array([0.1, 0.1, 1e7, 1e7, 1.0, 100.0, 1.0, 100.0])
"""Typical magnitude of each state (m, m/s, Pa, Pa, 1, 1/s, 1, 1/s); used to scale the
integrators' states and residuals, and to compare trajectories."""

DEFAULT_SUBSTEPS = 16
# 16 RK4 steps per 1 ms sample (h = 62.5 us): the air-release zone has modes near
# 1.2e4 1/s during fast transients, beyond RK4's stability at 8 substeps (2.2e4 1/s is
# the limit at h = 125 us, with little margin); 16 agree with CVODES to ~5e-4 (scaled).

STEP_DOCS: dict[str, str] = {
    "form": """form : {"exact", "polynomial"}
    The plant's smooth limits (:func:`smehs_sym.plant.model.plant`).""",
    "fixed_step": """sample_time : float
    Ts, s.
substeps : int
    RK4 steps per sample (≥ 1).
{{form}}""",
    "form_levels": """{{form}}
levels : tuple of int
    Substeps of the ladder's rungs, 1 first, the finest last.""",
    "ladder_returns": """Returns
-------
ca.Function
    ``plant_step(x, u, p) -> (x_next, substeps, evaluations)``.""",
    "plant_step_returns": """Returns
-------
casadi.Function
    ``plant_step`` with inputs x, u, p and output x_next.""",
    "substeps_raises": """Raises
------
ValueError
    If ``substeps`` is not a positive integer.""",
}
"""Numpydoc pieces the plant steps share (:func:`smehs_sym.docstrings.fill_from`): the
fixed-step and ladder arguments, the ``plant_step`` Functions returned, the ``substeps``
check."""
_step_docs = fill_from(STEP_DOCS)


def rk4_increment(x, u, p, h, form: str = "exact"):
    """The plant state after one classical Runge–Kutta step of length ``h`` (s) with ``u``
    held: the one RK4 formula of the toolkit (``h`` a number or a CasADi symbol).

    Parameters
    ----------
    x : array_like or casadi.SX or casadi.MX
        Plant state (``STATES`` order and units).
    u : array_like or casadi.SX or casadi.MX
        Valve commands, held (normalised).
    p : array_like or casadi.SX or casadi.MX
        Plant parameter vector (``plant().parameter_names`` order).
    h : float or casadi.SX or casadi.MX
        Step length, s.
    form : {"exact", "polynomial"}
        The plant's smooth limits (:func:`smehs_sym.plant.model.plant`).

    Returns
    -------
    casadi.DM or casadi.SX or casadi.MX
        The state after the step, same units.
    """
    ode = plant(form).ode
    k1 = ode(x, u, p)
    k2 = ode(x + h / 2 * k1, u, p)
    k3 = ode(x + h / 2 * k2, u, p)
    k4 = ode(x + h * k3, u, p)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def _symbols() -> tuple[ca.SX, ca.SX, ca.SX]:
    return (ca.SX.sym("x", len(STATES)), ca.SX.sym("u", len(INPUTS)),
            ca.SX.sym("p", len(plant().parameter_names)))


def _rig_values(p: ca.SX, rig: tuple[float, ...] | None) -> ca.SX | ca.DM:
    """``p``, or the rig vector ``rig`` as constants (folded: ``p`` is then unused)."""
    if rig is None:
        return p
    if len(rig) != p.numel():
        raise ValueError(f"rig = {len(rig)} numbers, the plant has {p.numel()} parameters")
    return ca.DM(list(rig))


@functools.lru_cache(maxsize=64)  # a folded rig is part of the key: bounded
def _rk4_substep(h: float, form: str = "exact",
                 rig: tuple[float, ...] | None = None) -> ca.Function:
    """``(x, u, p) -> x`` after one classical Runge–Kutta step of length ``h`` (s)
    (``rig`` given: its numbers folded in for ``p``, which is ignored)."""
    x, u, p = _symbols()
    return ca.Function("plant_rk4_substep", [x, u, p],
                       [rk4_increment(x, u, _rig_values(p, rig), h, form)])


@functools.cache
def rk4_substep_function() -> ca.Function:
    """``plant_substep(x, u, p, h) -> x_next``: one RK4 step whose length ``h`` (s) is an
    input (the plant FMU's integrator, :mod:`smehs_sym.codegen.fmu`).

    Returns
    -------
    casadi.Function
        ``plant_substep`` with inputs x, u, p, h (s) and output x_next (built once).
    """
    x, u, p = _symbols()
    h = ca.SX.sym("h")
    return ca.Function("plant_substep", [x, u, p, h], [rk4_increment(x, u, p, h)],
                       ["x", "u", "p", "h"], ["x_next"])


@_step_docs
def rk4_step(x, u, p, sample_time: float, substeps: int, form: str = "exact",
             rig: tuple[float, ...] | None = None):
    """The plant state after one sample of ``substeps`` RK4 steps with ``u`` held.

    ``x``, ``u``, ``p`` may be numbers or CasADi symbols (SX: the steps are expanded
    into the expression, as for exact Jacobians; MX: ``substeps`` calls of one substep
    Function).

    Parameters
    ----------
    x : array_like or casadi.SX or casadi.MX
        Plant state at the start of the sample (``STATES`` order and units).
    u : array_like or casadi.SX or casadi.MX
        Valve commands held over the sample (normalised).
    p : array_like or casadi.SX or casadi.MX
        Plant parameter vector (``plant().parameter_names`` order).
    {{fixed_step}}
    rig : tuple of float, optional
        The rig vector (``p``'s order and units) folded into the RHS as constants; ``p``
        is then ignored (:func:`rk4_adaptive_step_function`).

    Returns
    -------
    casadi.DM or casadi.SX or casadi.MX
        The state at the end of the sample.

    {{substeps_raises}}
    """
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ValueError(f"substeps = {substeps!r} must be a positive integer")
    step = _rk4_substep(float(sample_time) / substeps, form,
                        None if rig is None else tuple(map(float, rig)))
    for _ in range(substeps):
        x = step(x, u, p)
    return x


@functools.lru_cache(maxsize=64)  # a folded rig is part of the key: bounded
@_step_docs
def rk4_step_function(sample_time: float, substeps: int = DEFAULT_SUBSTEPS,
                      form: str = "exact", rig: tuple[float, ...] | None = None
                      ) -> ca.Function:
    """``plant_step(x, u, p) -> x_next``: :func:`rk4_step` as a Function (built once).

    Parameters
    ----------
    {{fixed_step}}
    rig : tuple of float, optional
        The rig vector folded in as constants (``p`` ignored; :func:`rk4_step`).

    {{plant_step_returns}}

    {{substeps_raises}}
    """
    x = ca.MX.sym("x", len(STATES))
    u = ca.MX.sym("u", len(INPUTS))
    p = ca.MX.sym("p", len(plant().parameter_names))
    return ca.Function("plant_step", [x, u, p],
                       [rk4_step(x, u, p, sample_time, substeps, form, rig)],
                       ["x", "u", "p"], ["x_next"])


# --- State-dependent substeps ------------------------------------------------------------

ADAPTIVE_LEVELS: tuple[int, ...] = (1, 2, 4, 16, 64)
"""RK4 substeps per sample of the adaptive step: a single step where the plant is smooth
or where the single step's estimated local error is within tolerance, two where it is
not, four where the Richardson estimate of the two half steps is too large, sixteen
where that of the four quarter steps still is, sixty-four where that of the sixteen
still is or a physical trigger fires (a chamber entering or leaving the air-release
zone, a spool reaching or leaving its stop within the sample). There RK4-16 is not yet
in its h⁴ regime: on the §5.3 drop (samples replayed from CVODES) its one-sample error
is up to 3.7e-4 scaled, RK4-32 1.0e-4, RK4-64 1.1e-5, RK4-128 4.1e-7, and the guarded
closed loop multiplies it about ten times (RK4-16 throughout: 4.7e-3; RK4-64: 7.4e-5).
``python analysis/drop_accuracy.py`` reproduces these figures."""

ADAPTIVE_TOLERANCE = 1e-3
"""Threshold of the stage indicator (scaled, see :func:`rk4_adaptive_step_function`):
below it the single step is taken without further test."""

ADAPTIVE_LOCAL_TOLERANCE = 3e-5
"""Threshold of the single step's estimated local error (scaled), the Simpson–Hermite
defect of :func:`rk4_defect` (two more RHS evaluations), tested where the stage
indicator exceeds :data:`ADAPTIVE_TOLERANCE` and no physical trigger fires. (1e-4 kept
the 3 s §5.3 closed loop within 5.6e-4 of CVODES but let a 0.15 s run through the drop
reach 2.2e-3 in a spool rate; 3e-5 keeps both at the 5.8e-4 of the indicator alone.)"""

ADAPTIVE_RICHARDSON_TOLERANCE = 1e-5
"""Threshold of the Richardson estimate of a rung's error against the next coarser one,
e.g. max_i |x(Ts) − x(Ts/2, Ts/2)|_i / STATE_SCALE_i / 15 (scaled). (1e-4 let samples
with one-sample errors of up to 1e-4 through at two and four substeps after the §5.3
drop, and the guarded default controller's loop made 1.7e-3 of them; 1e-4 on the spool
states alone still made 1.3e-3. The cost is under sensor noise, whose command jumps
make the spools' half steps disagree: ``python analysis/spool_split.py`` prints the RHS
evaluations per sample of a noisy Monte-Carlo run.)"""

ADAPTIVE_PRESSURE_MARGIN = 1e6
"""Physical trigger: a chamber pressure below the air-release pressure plus this, Pa
(the air-release/cavitation zone, where the pressure's eigenvalue is large or positive)."""

ADAPTIVE_SPOOL_LIMIT = 0.99
"""Physical trigger: a spool beyond this fraction of its travel (the soft travel stop)."""

_AIR_RELEASE = "air_release_pressure"

INLINED_SUBSTEPS = 4
"""Rungs of at most this many substeps are expanded into one expression; finer ones call
one substep Function in a loop (the generated C stays small)."""


def _scale(n_x: int) -> np.ndarray:
    """STATE_SCALE, then 1e7 (Pa) for extra states (the pressure sensors' lags)."""
    return np.concatenate([STATE_SCALE, np.full(n_x - len(STATES), 1e7)])


def _rk4_with_indicator(rhs, t, x, h, k1=None):
    """One RK4 step, its stage indicator and its first stage (``k1`` given: reused)."""
    k1 = rhs(t, x) if k1 is None else k1
    k2 = rhs(t + h / 2, x + h / 2 * k1)
    k3 = rhs(t + h / 2, x + h / 2 * k2)
    k4 = rhs(t + h, x + h * k3)
    d = h * (k1 - k2 - k3 + k4) / ca.DM(_scale(x.numel()))
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), ca.mmax(ca.fabs(d)), k1


def rk4_defect(rhs, t, x, x_next, k1, h):
    """Estimated local error of one step from ``x`` to ``x_next`` (both at t, t + h):
    the Simpson–Hermite defect ``x + h/6 (f(x) + 4 f(x_m) + f(x_next)) − x_next`` with
    ``x_m = (x + x_next)/2 + h/8 (f(x) − f(x_next))`` the cubic Hermite midpoint.

    Simpson's rule and the Hermite midpoint are both exact to O(h⁵), the order of the
    classical RK4 step's local error, so the defect measures that error (on the §5.3
    runs its median ratio to the error against RK4 with 64 substeps is about 1.3; the
    stage indicator h (k1 − k2 − k3 + k4), of order h³, overstates it about 60 times
    where noisy commands make the spools accelerate hard every sample). Two RHS
    evaluations (``f(x_next)``, ``f(x_m)``).

    Parameters
    ----------
    rhs : callable
        ``rhs(t, x)`` on SX or MX symbols, the state derivative.
    t : float or ca.SX
        Start of the step, s.
    x, x_next : ca.SX or ca.MX
        States at t and t + h.
    k1 : ca.SX or ca.MX
        ``rhs(t, x)``, already evaluated by the step.
    h : float
        Step length, s.

    Returns
    -------
    ca.SX or ca.MX
        The defect, per state (unscaled).
    """
    k5 = rhs(t + h, x_next)
    x_mid = (x + x_next) / 2 + h / 8 * (k1 - k5)
    return x + h / 6 * (k1 + 4 * rhs(t + h / 2, x_mid) + k5) - x_next


def _physical_trigger(x, air_release, margin: float, spool_limit: float):
    """1 where a chamber is near air release or a spool near its stop, else 0 (SX)."""
    return ca.logic_or(
        ca.logic_or(x[2] < air_release + margin, x[3] < air_release + margin),
        ca.logic_or(ca.fabs(x[4]) > spool_limit, ca.fabs(x[6]) > spool_limit))


def adaptive_rk4_function(name: str, rhs, n_x: int, n_args: int, air_release_index: int,
                          sample_time: float, tolerance: float, pressure_margin: float,
                          spool_limit: float,
                          richardson_tolerance: float = ADAPTIVE_RICHARDSON_TOLERANCE,
                          local_tolerance: float = ADAPTIVE_LOCAL_TOLERANCE,
                          levels: tuple[int, ...] = ADAPTIVE_LEVELS) -> ca.Function:
    """``name(x, a) -> (x_next, substeps, evaluations)`` over one sample for ``x' =
    rhs(t, x, a)`` (t from the sample's start, s), RK4 with the substeps of ``levels``
    chosen by the state (see :func:`rk4_adaptive_step_function`); the plant's states
    come first in ``x``, extra states are scaled by 1e7 (pressures) in the indicators.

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
    sample_time, tolerance, pressure_margin, spool_limit : float
        As :func:`rk4_adaptive_step_function`.
    richardson_tolerance, local_tolerance : float
        As :func:`rk4_adaptive_step_function`.
    levels : tuple of int
        Substeps of the ladder's rungs, 1 first, the finest last
        (:data:`ADAPTIVE_LEVELS`).

    Returns
    -------
    ca.Function
        ``name(x, a) -> (x_next, substeps, evaluations)``; ``evaluations`` counts the
        RHS evaluations the sample took (indicators and rejected levels included).
    """
    ts = float(sample_time)
    x, a = ca.SX.sym("x", n_x), ca.SX.sym("a", n_args)
    t = ca.SX.sym("t")
    f = ca.Function("rhs", [t, x, a], [rhs(t, x, a)])
    scale = ca.DM(_scale(n_x))

    def r(tt, xx):
        return f(tt, xx, a)

    p_ar = a[air_release_index]

    def trig(xx):
        return _physical_trigger(xx, p_ar, pressure_margin, spool_limit)

    x1, e1, k1 = _rk4_with_indicator(r, 0.0, x, ts)
    triggered = ca.logic_or(trig(x), trig(x1))
    one = ca.Function(f"{name}_single", [x, a],
                      [x1, ca.logic_or(e1 > tolerance, triggered), triggered, k1])
    x1s, k1s = ca.SX.sym("x1", n_x), ca.SX.sym("k1", n_x)
    defect = ca.mmax(ca.fabs(rk4_defect(r, 0.0, x, x1s, k1s, ts)) / scale)
    check = ca.Function(f"{name}_defect", [x, a, x1s, k1s], [defect > local_tolerance])
    x_coarse = ca.SX.sym("x_coarse", n_x)

    def level(k: int):
        """k steps of Ts/k from x (the first stage f(0, x) = k1 of the single step,
        reused); flagged if the Richardson estimate against the result with k/2 steps
        (x_coarse), |x_k/2 − x_k| / 15, or a trigger says so."""
        xk = x
        for j in range(k):
            xk, _, _ = _rk4_with_indicator(r, j * ts / k, xk, ts / k,
                                           k1s if j == 0 else None)
        richardson = ca.mmax(ca.fabs(xk - x_coarse) / scale) / 15.0
        flag = ca.logic_or(richardson > richardson_tolerance,
                           ca.logic_or(trig(x), trig(xk)))
        return ca.Function(f"{name}_{k}", [x, a, x_coarse, k1s], [xk, flag])

    n_fine = levels[-1]
    t0 = ca.SX.sym("t0")

    def looped(k: int) -> ca.Function:
        """k steps of Ts/k from x, one substep Function called in a loop (not inlined:
        the generated C stays small), its first stage k1 (reused)."""
        h = ts / k
        x_sub, _, _ = _rk4_with_indicator(r, t0, x, h)
        sub = ca.Function(f"{name}_substep{k}", [t0, x, a], [x_sub])
        x_first, _, _ = _rk4_with_indicator(r, 0.0, x, h, k1s)
        first = ca.Function(f"{name}_first_substep{k}", [x, a, k1s], [x_first])
        xm, am, km = ca.MX.sym("x", n_x), ca.MX.sym("a", n_args), ca.MX.sym("k1", n_x)
        xf = first(xm, am, km)
        for j in range(1, k):
            xf = sub(j * h, xf, am)
        return ca.Function(f"{name}_fine{k}" if k != n_fine else f"{name}_fine",
                           [xm, am, km], [xf])

    def looped_level(k: int) -> ca.Function:
        """As :func:`level`, the k steps by :func:`looped`."""
        xm, am = ca.MX.sym("x", n_x), ca.MX.sym("a", n_args)
        xcm, km = ca.MX.sym("xc", n_x), ca.MX.sym("k1", n_x)
        xk = looped(k)(xm, am, km)
        flags = ca.Function(f"{name}_{k}_flag", [x, a, x_coarse, x1s], [
            ca.logic_or(ca.mmax(ca.fabs(x1s - x_coarse) / scale) / 15.0
                        > richardson_tolerance, ca.logic_or(trig(x), trig(x1s)))])
        return ca.Function(f"{name}_{k}", [xm, am, xcm, km], [xk, flags(xm, am, xcm, xk)])

    rungs = [Rung(k, level(k) if k <= INLINED_SUBSTEPS else looped_level(k), 4 * k - 1)
             for k in levels[1:-1]]
    fine = looped(n_fine)
    xm, am = ca.MX.sym("x", n_x), ca.MX.sym("a", n_args)

    def result(xx, substeps, evaluations):
        return ca.vertcat(xx, float(substeps), float(evaluations))

    stepped = ladder(name, [xm, am], one, check, rungs, fine, n_fine, 4 * n_fine - 1,
                     result)
    # a trigger at the start flags every coarser level (their flags include it): go to
    # the finest at once (the same result, without the coarser levels' evaluations)
    fine_k1 = f(0.0, xm, am)
    from_start = ca.Function(f"{name}_from_start", [xm, am],
                             [result(fine(xm, am, fine_k1), n_fine, 4 * n_fine)])
    start_trig = ca.Function(f"{name}_start_trigger", [x, a], [trig(x)])
    out = ca.if_else(start_trig(xm, am), from_start(xm, am), stepped(xm, am), True)
    return ca.Function(name, [xm, am], [out[:n_x], out[n_x], out[n_x + 1]], ["x", "a"],
                       ["x_next", "substeps", "evaluations"])


@functools.lru_cache(maxsize=64)  # a folded rig is part of the key: bounded
@_step_docs
def rk4_adaptive_step_function(sample_time: float, tolerance: float = ADAPTIVE_TOLERANCE,
                               pressure_margin: float = ADAPTIVE_PRESSURE_MARGIN,
                               spool_limit: float = ADAPTIVE_SPOOL_LIMIT,
                               richardson_tolerance: float = ADAPTIVE_RICHARDSON_TOLERANCE,
                               local_tolerance: float = ADAPTIVE_LOCAL_TOLERANCE,
                               form: str = "exact",
                               levels: tuple[int, ...] = ADAPTIVE_LEVELS,
                               rig: tuple[float, ...] | None = None) -> ca.Function:
    """``plant_step(x, u, p) -> (x_next, substeps, evaluations)``: RK4 with substeps
    chosen by the state.

    One RK4 step of length Ts first. A physical trigger at its start or end (a chamber
    pressure below the air-release pressure plus ``pressure_margin``, a spool beyond
    ``spool_limit``) sends the sample to two steps of Ts/2. Otherwise, if its stage
    indicator max_i |h (k1 − k2 − k3 + k4)_i| / STATE_SCALE_i (for x' = λx it is
    |x| z³ (1 + z) / 4 with z = hλ, while RK4's local error is about |x| z⁵ / 120: a
    cheap bound that is free, from the stages) is within ``tolerance`` the step is
    taken; if not, its local error is estimated by the Simpson–Hermite defect
    (:func:`rk4_defect`, two RHS evaluations, scaled, max over states) and the step is
    taken if that is within ``local_tolerance``, else redone with two steps of Ts/2.
    (Without the defect, sensor noise that makes the held commands jump every sample
    sent nearly every sample to the half steps: the spools' response to a command jump
    bends sharply within the sample, but smoothly, and RK4 integrates it well.) If the
    half steps' Richardson estimate |x(Ts) − x(Ts/2, Ts/2)| / 15 (scaled, max over
    states) exceeds ``richardson_tolerance`` or a trigger fires, the sample is redone
    with four steps of Ts/4 (the same test against the two half steps), then with
    sixteen of Ts/16 (the same test against the four), and then with sixty-four of
    Ts/64 (:data:`ADAPTIVE_LEVELS`); a trigger at the start sends the sample to the
    sixty-four at once (every coarser rung would be flagged). The branches are CasADi conditionals
    (``if_else(..., short_circuit=True)``), so generated C evaluates only the branch
    taken. ``substeps`` says which one ran, ``evaluations`` how many RHS evaluations
    the sample cost.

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
    local_tolerance : float
        Threshold of the single step's defect (scaled states).
    {{form_levels}}
    rig : tuple of float, optional
        The rig vector (``p``'s order and units) folded into the RHS as constants, so
        CasADi evaluates every operation on parameters alone once, when the Function is
        built (for a compiled run on one rig); the RHS then ignores ``p`` (the physical
        trigger still reads its air-release pressure, pass the same rig).

    {{ladder_returns}}
    """
    ode = plant(form).ode
    nu = len(INPUTS)
    npar = len(plant().parameter_names)
    folded = None if rig is None else _rig_values(ca.SX.sym("p", npar), rig)

    def rhs(t, x, a):
        return ode(x, a[:nu], a[nu:] if folded is None else folded)

    step = adaptive_rk4_function(
        "plant_rk4_adaptive", rhs, len(STATES),
        nu + npar, nu + plant().parameter_names.index(_AIR_RELEASE), sample_time,
        tolerance, pressure_margin, spool_limit, richardson_tolerance, local_tolerance,
        levels)
    return ladder_plant_step(step)


@_step_docs
def ladder_plant_step(step: ca.Function) -> ca.Function:
    """A ladder step ``(x, a) -> (x_next, substeps, evaluations)`` on ``a = (u, p)`` as
    the loop's ``plant_step(x, u, p)``.

    Parameters
    ----------
    step : casadi.Function
        The sample step over the plant state ``x`` and ``a``, the valve commands
        (``INPUTS``) stacked on the parameter vector (as :func:`adaptive_rk4_function`
        builds it).

    {{ladder_returns}}
    """
    nu, npar = len(INPUTS), len(plant().parameter_names)
    x, u, p = (ca.MX.sym("x", len(STATES)), ca.MX.sym("u", nu), ca.MX.sym("p", npar))
    x_next, n, evals = step(x, ca.vertcat(u, p))
    return ca.Function("plant_step", [x, u, p], [x_next, n, evals], ["x", "u", "p"],
                       ["x_next", "substeps", "evaluations"])
