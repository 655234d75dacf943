"""The plant over one sample with the spools advanced exactly (solver ``"rk4_split"``).

The servo valves' spools (x_v1, ẋ_v1, x_v2, ẋ_v2) are driven by the held commands
alone: their rows of the plant's rates depend on no other state and not on time, and
within the rated travel they are linear (the soft travel stop's softplus is below
e^−50 there). So over a sample their path is known exactly: with ż = A z + c, A and c
taken from the Jacobian of the model's own spool rows at z = 0 (nothing of the spool
equation is re-typed; c holds the amplifier's saturation of the held command),
z(t + τ) = Φ(τ) z(t) + Γ(τ) with [Φ Γ; 0 1] = exp([A c; 0 0] τ) (the zero-order-hold
solution; Taylor series, τ = Ts/8). The rest of the state
(rod, chambers, sensor lags) is integrated by classical RK4 whose stages read the spools
at their own times from that exact path.

This is not a splitting: the coupling is one way (the spools drive the hydraulics, not
back), so there is no splitting error at all; the scheme is RK4 (order 4) for the rest
of the state on the non-autonomous system y' = f(t, y, z(t)) with z(t) exact, and exact
(to rounding, about 1e-11 scaled) for the spools. The error indicators of
:func:`~smehs_sym.loop.plant_step.rk4_adaptive_step_function` (stage indicator,
Simpson–Hermite defect, Richardson) are taken over the rest of the state only, with the
same levels (:data:`~smehs_sym.loop.plant_step.ADAPTIVE_LEVELS`) and tolerances, by the
same ladder (:func:`smehs_sym.loop.rk4_ladder.ladder`).

The travel stop is handled as the model does: where the exact linear path reaches
``spool_limit`` of the travel at any of its 9 points of the sample (Ts/8 apart,
:data:`PATH_POINTS`), the sample is
integrated on the whole model, stop included, by RK4 with the substeps of the finest
level of the adaptive step.
"""

from __future__ import annotations

import functools

import casadi as ca

from smehs_sym.docstrings import fill_from
from smehs_sym.loop.plant_step import (
    ADAPTIVE_LEVELS,
    ADAPTIVE_PRESSURE_MARGIN,
    ADAPTIVE_RICHARDSON_TOLERANCE,
    ADAPTIVE_SPOOL_LIMIT,
    ADAPTIVE_TOLERANCE,
    STEP_DOCS,
    _scale,
    ladder_plant_step,
    rk4_defect,
)
from smehs_sym.loop.rk4_ladder import Rung, ladder
from smehs_sym.plant.model import INPUTS, STATES, plant

SPLIT_LOCAL_TOLERANCE = 1e-5
"""Threshold of the single step's Simpson–Hermite defect over the rest of the state
(scaled), below :data:`~smehs_sym.loop.plant_step.ADAPTIVE_LOCAL_TOLERANCE`: there the
defect fell short of the single step's error (against CVODES) more than three times (the
§5.3 drop, t = 1.024 s: 1e-4 accepted at 3e-5; a noisy run through the drop: 6.5e-5).
At 1e-5 both are taken by the half steps; the noisy hold costs 5.2 RHS evaluations
per sample instead of 4.6."""

SPOOL_ROWS = (4, 5, 6, 7)
"""Indices of x_v1, ẋ_v1, x_v2, ẋ_v2 in :data:`~smehs_sym.plant.model.STATES`."""
SPOOL_POSITIONS = (4, 6)
PATH_POINTS = 8
"""Intervals of the spools' exact path per sample, h/2 of the four-substep level: every
RK4 stage of the levels 1, 2 and 4 reads a point of it, and it is where the stop is
watched (between two points a spool turning near its stop moves less than
3ω²(Ts/8)²/8 ≈ 4e-3 of its travel at ω_v = 830 rad/s, within the trigger's margin).
The finer levels read paths of their own, Ts/(2k) apart for k substeps."""


def spool_linear_part(rhs, n_x: int, n_args: int) -> ca.Function:
    """``(a) -> (A, c)``: the spool rows of ``rhs`` as ż = A z + c (z the spool states),
    from their Jacobian at z = 0.

    Parameters
    ----------
    rhs : callable
        ``rhs(t, x, a)`` on SX symbols, the state derivative (the plant's states first).
    n_x, n_args : int
        Sizes of ``x`` and of the argument vector ``a``.

    Returns
    -------
    ca.Function
        ``(a) -> (A (4×4, 1/s and 1/s²), c (4, the rates at z = 0))``.

    Raises
    ------
    ValueError
        If the spool rows depend on time or on another state (the exact step would not
        be exact).
    """
    t, x, a = ca.SX.sym("t"), ca.SX.sym("x", n_x), ca.SX.sym("a", n_args)
    rows = list(SPOOL_ROWS)
    others = [i for i in range(n_x) if i not in rows]
    f = rhs(t, x, a)[rows]
    z = x[rows]
    if ca.depends_on(f, t) or (others and ca.depends_on(f, x[others])):
        raise ValueError("the spool rows of the plant depend on time or on another "
                         "state: their exact step does not apply")
    jac = ca.jacobian(f, z)
    at_rest = ca.vertcat(z, t, x[others]) if others else ca.vertcat(z, t)
    zero = ca.SX.zeros(at_rest.numel())
    return ca.Function("spool_linear_part", [a],
                       [ca.substitute(jac, at_rest, zero), ca.substitute(f, at_rest, zero)])


def _expm_series(m: ca.SX, order: int) -> ca.SX:
    """exp(m) by its Taylor polynomial of ``order``, without squaring: for τ = Ts/8 the
    spool modes give |λ|τ = ω_v·τ ≤ 0.11 (ω_v ≤ 880 rad/s, 140 Hz), so at order 7 the
    truncation, about (ω_v τ)⁸/8!, is below 1e-12 relative per point of the path."""
    term = ca.SX.eye(m.size1())
    total = term
    for k in range(1, order + 1):
        term = ca.mtimes(term, m) / k
        total = total + term
    return total


def spool_path(linear: ca.Function, z0: ca.SX, a: ca.SX, sample_time: float,
               points: int = PATH_POINTS) -> ca.SX:
    """The spools' exact path over one sample: ``(4, points + 1)``, column j at
    t = j·Ts/points (column 0 is ``z0``).

    Parameters
    ----------
    linear : ca.Function
        :func:`spool_linear_part`.
    z0 : ca.SX
        Spool states at the start of the sample (1, 1/s).
    a : ca.SX
        The argument vector of the right-hand side.
    sample_time : float
        Ts, s.
    points : int
        Intervals of the path (at least 8: the Taylor series is cut for τ ≤ Ts/8).

    Returns
    -------
    ca.SX
        The spool states at the path's points.
    """
    a_mat, c = linear(a)
    tau = float(sample_time) / points
    phi = _expm_series(ca.vertcat(ca.horzcat(a_mat, c), ca.SX.zeros(1, 5)) * tau, 7)
    trans, shift = phi[:4, :4], phi[:4, 4]
    cols = [z0]
    for _ in range(points):
        cols.append(ca.mtimes(trans, cols[-1]) + shift)
    return ca.horzcat(*cols)


def adaptive_split_function(name: str, rhs, n_x: int, n_args: int, air_release_index: int,
                            sample_time: float, tolerance: float = ADAPTIVE_TOLERANCE,
                            pressure_margin: float = ADAPTIVE_PRESSURE_MARGIN,
                            spool_limit: float = ADAPTIVE_SPOOL_LIMIT,
                            richardson_tolerance: float = ADAPTIVE_RICHARDSON_TOLERANCE,
                            local_tolerance: float = SPLIT_LOCAL_TOLERANCE,
                            levels: tuple[int, ...] = ADAPTIVE_LEVELS) -> ca.Function:
    """``name(x, a) -> (x_next, substeps, evaluations)`` over one sample for ``x' =
    rhs(t, x, a)``: the spools exact, the rest by RK4 with the substeps of ``levels`` chosen
    as :func:`~smehs_sym.loop.plant_step.adaptive_rk4_function` chooses them (see the
    module docstring).

    Parameters
    ----------
    name : str
        Name of the Function.
    rhs : callable
        ``rhs(t, x, a)`` on SX symbols, the state derivative (the plant's states first,
        extra states after them, scaled by 1e7 in the indicators).
    n_x, n_args : int
        Sizes of ``x`` and of the argument vector ``a``.
    air_release_index : int
        Where ``a`` holds the air-release pressure (Pa).
    sample_time : float
        Ts, s.
    tolerance, pressure_margin, spool_limit : float
        Stage-indicator threshold (scaled), pressure trigger margin (Pa), spool trigger
        (fraction of the travel; beyond it the whole model is integrated).
    richardson_tolerance, local_tolerance : float
        Thresholds of the Richardson estimate and of the single step's defect (scaled).
    levels : tuple of int
        Substeps of the ladder's rungs, 1 first, the finest last (rungs up to
        ``PATH_POINTS / 2`` read the sample's path, finer ones a path of their own).

    Returns
    -------
    ca.Function
        ``name(x, a) -> (x_next, substeps, evaluations)``; ``evaluations`` counts the
        right-hand-side evaluations (of the rest of the state; of the whole model where
        a spool nears its stop).
    """
    ts = float(sample_time)
    rows = list(SPOOL_ROWS)
    rest = [i for i in range(n_x) if i not in rows]
    n_r = len(rest)
    x, a, t = ca.SX.sym("x", n_x), ca.SX.sym("a", n_args), ca.SX.sym("t")
    full = ca.Function("rhs", [t, x, a], [rhs(t, x, a)])
    f_rest = ca.Function("rhs_rest", [t, x, a], [rhs(t, x, a)[rest]])
    linear = spool_linear_part(rhs, n_x, n_args)
    scale = ca.DM(_scale(n_x)[rest])
    p_ar = a[air_release_index]

    def assemble(y, z):
        parts = [y[:4], z] + ([y[4:]] if n_r > 4 else [])
        return ca.vertcat(*parts)

    def pressure_trigger(y):
        return ca.logic_or(y[2] < p_ar + pressure_margin, y[3] < p_ar + pressure_margin)

    zpath = ca.SX.sym("zpath", 4, PATH_POINTS + 1)

    def r_at(path):
        dt = ts / (path.size2() - 1)

        def r(tt, yy):
            return f_rest(tt, assemble(yy, path[:, int(round(tt / dt))]), a)
        return r

    def steps(y0, k, path, k1=None):
        """k RK4 steps of Ts/k on the rest, the spools read from ``path``; the stage
        indicator of the last step and the first stage."""
        r = r_at(path)
        h = ts / k
        y, first, ind = y0, None, None
        for j in range(k):
            t0 = j * h
            s1 = r(t0, y) if (j or k1 is None) else k1
            first = s1 if j == 0 else first
            s2 = r(t0 + h / 2, y + h / 2 * s1)
            s3 = r(t0 + h / 2, y + h / 2 * s2)
            s4 = r(t0 + h, y + h * s3)
            ind = ca.mmax(ca.fabs(h * (s1 - s2 - s3 + s4)) / scale)
            y = y + h / 6 * (s1 + 2 * s2 + 2 * s3 + s4)
        return y, ind, first

    y = x[rest]
    z_path = spool_path(linear, x[rows], a, ts)
    near_stop = ca.mmax(ca.fabs(z_path[[0, 2], :])) > spool_limit
    path_fn = ca.Function(f"{name}_spool_path", [x, a],
                          [z_path, near_stop, pressure_trigger(y)])

    y1, e1, k1 = steps(y, 1, zpath)
    trig1 = pressure_trigger(y1)
    one = ca.Function(f"{name}_single", [x, a, zpath],
                      [y1, ca.logic_or(e1 > tolerance, trig1), trig1, k1])
    y1s, k1s = ca.SX.sym("y1", n_r), ca.SX.sym("k1", n_r)
    defect = ca.mmax(ca.fabs(rk4_defect(r_at(zpath), 0.0, y, y1s, k1s, ts)) / scale)
    check = ca.Function(f"{name}_defect", [x, a, zpath, y1s, k1s],
                        [defect > local_tolerance])
    y_coarse = ca.SX.sym("y_coarse", n_r)

    def level(k: int) -> ca.Function:
        yk, _, _ = steps(y, k, zpath, k1s)
        richardson = ca.mmax(ca.fabs(yk - y_coarse) / scale) / 15.0
        flag = ca.logic_or(richardson > richardson_tolerance, pressure_trigger(yk))
        return ca.Function(f"{name}_{k}", [x, a, zpath, y_coarse, k1s], [yk, flag])

    n_fine = levels[-1]
    t0 = ca.SX.sym("t0")
    z3, y_in = ca.SX.sym("z3", 4, 3), ca.SX.sym("y", n_r)

    def r3(tq, yy, col):
        return f_rest(tq, assemble(yy, z3[:, col]), a)

    @functools.cache
    def split_steps(k: int) -> ca.Function:
        """``(x, a) -> y``: k split substeps of Ts/k, one substep Function called in a
        loop (not inlined: the generated C stays small), the spools read from a path
        of their own, Ts/(2k) apart."""
        h = ts / k
        s1 = r3(t0, y_in, 0)
        s2 = r3(t0 + h / 2, y_in + h / 2 * s1, 1)
        s3 = r3(t0 + h / 2, y_in + h / 2 * s2, 1)
        s4 = r3(t0 + h, y_in + h * s3, 2)
        suffix = str(k)
        split_sub = ca.Function(f"{name}_split_substep{suffix}", [t0, y_in, z3, a],
                                [y_in + h / 6 * (s1 + 2 * s2 + 2 * s3 + s4)])
        fine_path = ca.Function(f"{name}_fine_path{suffix}", [x, a],
                                [spool_path(linear, x[rows], a, ts, 2 * k)])
        xx, aa = ca.MX.sym("x", n_x), ca.MX.sym("a", n_args)
        path = fine_path(xx, aa)
        yy = xx[rest]
        for j in range(k):
            yy = split_sub(j * h, yy, path[:, 2 * j:2 * j + 3], aa)
        return ca.Function(f"{name}_split{k}", [xx, aa], [yy])

    def split_level(k: int) -> ca.Function:
        """As :func:`level`, the k steps by :func:`split_steps`."""
        xx, aa = ca.MX.sym("x", n_x), ca.MX.sym("a", n_args)
        zz = ca.MX.sym("zpath", 4, PATH_POINTS + 1)
        ycc, kk = ca.MX.sym("yc", n_r), ca.MX.sym("k1", n_r)
        yk = split_steps(k)(xx, aa)
        flags = ca.Function(f"{name}_{k}_flag", [x, a, y_coarse, y1s], [
            ca.logic_or(ca.mmax(ca.fabs(y1s - y_coarse) / scale) / 15.0
                        > richardson_tolerance, pressure_trigger(y1s))])
        return ca.Function(f"{name}_{k}", [xx, aa, zz, ycc, kk],
                           [yk, flags(xx, aa, ycc, yk)])

    # the whole model, stop included: RK4 with the finest level's substeps
    h = ts / n_fine
    c1 = full(t0, x, a)
    c2 = full(t0 + h / 2, x + h / 2 * c1, a)
    c3 = full(t0 + h / 2, x + h / 2 * c2, a)
    c4 = full(t0 + h, x + h * c3, a)
    sub = ca.Function(f"{name}_model_substep", [t0, x, a],
                      [x + h / 6 * (c1 + 2 * c2 + 2 * c3 + c4)])

    xm, am = ca.MX.sym("x", n_x), ca.MX.sym("a", n_args)
    zm = ca.MX.sym("zpath", 4, PATH_POINTS + 1)
    km = ca.MX.sym("k1", n_r)
    xf = xm
    for j in range(n_fine):
        xf = sub(j * h, xf, am)
    whole = ca.vertcat(xf, float(n_fine), float(4 * n_fine))

    def result(yy, substeps, evaluations):
        return ca.vertcat(assemble(yy, zm[:, -1]), float(substeps),
                          float(evaluations))

    rungs = [Rung(k, level(k), 4 * k - 1) if 2 * k <= PATH_POINTS
             else Rung(k, split_level(k), 4 * k) for k in levels[1:-1]]
    finest = ca.Function(f"{name}_finest", [xm, am, zm, km], [split_steps(n_fine)(xm, am)])
    stepped = ladder(name, [xm, am, zm], one, check, rungs, finest, n_fine, 4 * n_fine,
                     result)
    # at the start: a spool near its stop -> the whole model; a chamber near air release
    # -> straight to the finest split substeps (every coarser level would be flagged)
    from_start = ca.Function(f"{name}_from_start", [xm, am, zm],
                             [result(split_steps(n_fine)(xm, am), n_fine, 4 * n_fine)])
    model_fine = ca.Function(f"{name}_model_fine", [xm, am], [whole])
    zp, stop_now, start_trig = path_fn(xm, am)
    inner = ca.if_else(start_trig, from_start(xm, am, zp),
                       stepped(xm, am, zp), True)
    out = ca.if_else(stop_now, model_fine(xm, am), inner, True)
    return ca.Function(name, [xm, am], [out[:n_x], out[n_x], out[n_x + 1]], ["x", "a"],
                       ["x_next", "substeps", "evaluations"])


@functools.cache
@fill_from(STEP_DOCS)
def rk4_split_step_function(sample_time: float, form: str = "exact",
                            levels: tuple[int, ...] = ADAPTIVE_LEVELS) -> ca.Function:
    """``plant_step(x, u, p) -> (x_next, substeps, evaluations)``: the spools advanced
    exactly, the rest by RK4 with substeps chosen by the state (module docstring).

    Parameters
    ----------
    sample_time : float
        Ts, s.
    {{form_levels}}

    {{ladder_returns}}
    """
    ode = plant(form).ode
    nu = len(INPUTS)
    names = plant().parameter_names
    npar = len(names)
    step = adaptive_split_function(
        "plant_rk4_split", lambda t, x, a: ode(x, a[:nu], a[nu:]), len(STATES), nu + npar,
        nu + names.index("air_release_pressure"), sample_time, levels=levels)
    return ladder_plant_step(step)
