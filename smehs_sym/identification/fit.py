"""Fitting rig parameters to logs: :func:`identify`.

The method (multiple shooting on the plant's RK4 step, Ipopt with a Gauss–Newton
Hessian) is :mod:`~smehs_sym.identification.shooting`'s, the confidence analysis
:mod:`~smehs_sym.identification.covariance`'s. This module checks the request, starts
the shooting nodes from the measurements, solves, and collects the result: estimates,
confidence, residuals, the integrator check (:mod:`~smehs_sym.identification.trajectory`)
and the warnings.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from smehs_sym.identification.covariance import fit_uncertainty
from smehs_sym.identification.logs import MEASURED, MEASURED_UNITS, RigLog, read_log
from smehs_sym.identification.request import (
    check_fit,
    check_noise,
    check_settings,
    check_signals,
    substeps_for,
)
from smehs_sym.identification.result import (
    ExperimentFit,
    IdentificationResult,
    SignalResidual,
    SolverStats,
    estimates,
)
from smehs_sym.identification.sensitivity import Trajectory, jacobians, weight_rows
from smehs_sym.identification.shooting import (
    LOG_BOUND,
    MEASURED_STATE_INDEX,
    N_STATES,
    Layout,
    node_bounds,
    parameter_vector,
    shooting_solver,
)
from smehs_sym.identification.trajectory import held_inputs, initial_nodes, integration_error
from smehs_sym.loop.plant_step import STATE_SCALE
from smehs_sym.plant.params import PAPER_RIG, RigParameters

INTEGRATION_TOLERANCE = 0.1
"""Largest change of a fitted signal, in noise levels, when the substeps are doubled,
before the integrator is reported as too coarse."""

VARIANCE_FACTOR_RANGE = (0.25, 4.0)
"""s² outside this range means the noise levels given do not match the residuals."""


class IdentificationError(RuntimeError):
    """The solve ended at a point where the model cannot be evaluated (non-finite
    trajectory or sensitivities): there is no fit to report. The message names Ipopt's
    status and what to try."""


def identify(logs: Sequence[RigLog | str | Path], fit: Sequence[str],
             start: RigParameters = PAPER_RIG, *, noise: Mapping[str, float] | None = None,
             signals: Sequence[str] = MEASURED, substeps: int | None = None,
             max_iter: int = 100, max_wall_time: float | None = None, tol: float = 1e-8,
             confidence: float = 0.95) -> IdentificationResult:
    """Fit the parameters ``fit`` of the plant to the logs, with confidence intervals.

    Parameters
    ----------
    logs : sequence of RigLog or paths
        One or more experiments (CSV paths are read with
        :func:`~smehs_sym.identification.logs.read_log`), fitted jointly: the
        parameters are shared, each log has its own trajectory.
    fit : sequence of str
        Names of :class:`RigParameters` fields to fit; each must be positive in
        ``start`` (they are fitted as ln(p/p_start)).
    start : RigParameters
        The start guess; every parameter not fitted keeps its value.
    noise : mapping, optional
        Noise standard deviation of x_L (m), p1 (Pa), p2 (Pa); missing entries keep
        :data:`~smehs_sym.identification.request.DEFAULT_NOISE`. The weights are 1/noise.
    signals : sequence of str
        The measured signals that enter the fit (default all of x_L, p1, p2).
    substeps : int, optional
        RK4 steps per sample (default: steps of at most
        :data:`~smehs_sym.identification.request.DEFAULT_STEP`, the simulator's).
    max_iter, max_wall_time : int, float or None
        Bounds of the Ipopt solve (iterations; wall-clock seconds, None: none, the
        default, so that the result does not depend on the machine's load). A solve
        that stops at either bound is reported as such (``result.solver.limit``), with
        the last iterate's numbers, not raised.
    tol : float
        Ipopt's convergence tolerance.
    confidence : float
        Level of the intervals, in (0, 1).

    Returns
    -------
    IdentificationResult
        The estimates with standard errors and intervals, the covariance and
        correlation, s², the weak combinations, residuals, the fitted response of
        each log, the solver's statistics, warnings and notes.

    Raises
    ------
    ValueError
        A bad request (unknown or non-positive parameter, bad noise level, signal,
        substeps or bound), naming the field and value; a bad log (LogError).
    IdentificationError
        The solve ended where the trajectory or its sensitivities are not finite.
    """
    fit = check_fit(fit, start)
    sigma = check_noise(noise)
    weighted = check_signals(signals)
    settings = check_settings(max_iter, max_wall_time, tol, confidence)
    logs = tuple(lg if isinstance(lg, RigLog) else read_log(lg, start) for lg in logs)
    if not logs:
        raise ValueError("identify needs at least one log")
    steps = tuple(substeps_for(lg.sample_time, substeps) for lg in logs)
    layout = Layout(fit, tuple(lg.samples for lg in logs),
                    tuple(lg.sample_time for lg in logs), steps, weighted)
    t0 = time.perf_counter()
    built = shooting_solver(layout, settings)
    build_time = time.perf_counter() - t0
    weights = 1.0 / np.array([sigma[n] for n in MEASURED])
    data = [(held_inputs(lg), lg.measurements) for lg in logs]
    par = parameter_vector(layout, start, weights, data)
    p_start = start.to_vector()
    w0 = np.concatenate([np.zeros(len(fit))] + [
        initial_nodes(lg, m, fit, p_start).ravel() for lg, m in zip(logs, steps)])
    lo, hi = node_bounds(start)
    n_nodes = (layout.n_variables - len(fit)) // N_STATES
    lbx = np.concatenate([np.full(len(fit), -LOG_BOUND), np.tile(lo, n_nodes)])
    ubx = np.concatenate([np.full(len(fit), LOG_BOUND), np.tile(hi, n_nodes)])
    w0[len(fit):] = np.clip(w0[len(fit):], lbx[len(fit):], ubx[len(fit):])
    t0 = time.perf_counter()
    sol = built.solver(x0=w0, p=par, lbx=lbx, ubx=ubx, lbg=0.0, ubg=0.0)
    solve_time = time.perf_counter() - t0
    st = built.solver.stats()
    w = np.array(sol["x"]).ravel()
    theta = w[:len(fit)]
    stats = SolverStats(
        status=str(st.get("return_status", "unknown")), success=bool(st.get("success")),
        iterations=int(st.get("iter_count", -1)), solve_time=solve_time,
        build_time=build_time, objective=float(sol["f"]), variables=layout.n_variables,
        constraints=layout.n_constraints, max_iter=max_iter, max_wall_time=max_wall_time)
    nodes = w[len(fit):]
    span = ubx[len(fit):] - lbx[len(fit):]
    near = (nodes - lbx[len(fit):] < 1e-6 * span) | (ubx[len(fit):] - nodes < 1e-6 * span)
    return _collect(logs, layout, start, theta, w, weights, sigma, stats, confidence,
                    int(np.count_nonzero(near)))


def _collect(logs: tuple[RigLog, ...], layout: Layout, start: RigParameters,
             theta: np.ndarray, w: np.ndarray, weights: np.ndarray,
             sigma: dict[str, float], stats: SolverStats, confidence: float,
             nodes_at_bound: int) -> IdentificationResult:
    fit = layout.fit
    fitted = start.replace(**{n: getattr(start, n) * math.exp(t) for n, t in zip(fit, theta)})
    trajectories, resid, experiments = [], [], []
    sig = list(layout.signals)
    for e, lg in enumerate(logs):
        n = lg.samples
        off = layout.node_offset(e)
        states = w[off:off + N_STATES * (n + 1)].reshape(n + 1, N_STATES) * STATE_SCALE
        trajectories.append(Trajectory(states, held_inputs(lg), lg.sample_time, layout.substeps[e]))
        y_fit = states[:, list(MEASURED_STATE_INDEX)]
        resid.append(((lg.measurements - y_fit)[:, sig] * weights[sig]).ravel())
        err = integration_error(lg, states[0], fitted, layout.substeps[e]) / np.array(
            [sigma[m] for m in MEASURED])
        experiments.append(ExperimentFit(lg.name, lg.time, lg.measurements, y_fit,
                                         states[0], lg.sample_time, layout.substeps[e], err,
                                         lg.has_load))
    j_theta, nuisance = jacobians(trajectories, fit, theta, start.to_vector(),
                                  weight_rows(weights, layout.signals))
    if not (np.all(np.isfinite(w)) and np.all(np.isfinite(j_theta))
            and np.all(np.isfinite(nuisance))):
        raise IdentificationError(
            f"the fit failed: Ipopt stopped with {stats.status} after {stats.iterations} "
            "iterations at a point where the plant's trajectory or its sensitivities are "
            "not finite; try more substeps, a better start guess or fewer parameters")
    unc = fit_uncertainty(fit, j_theta, nuisance, np.concatenate(resid), confidence)
    at_bound = np.abs(theta) > LOG_BOUND - 1e-3
    params = estimates(fit, start, theta, unc, at_bound)
    residuals = tuple(
        SignalResidual(name, unit, sigma[name], float(np.sqrt(np.mean(np.concatenate(
            [x.residuals[:, j] for x in experiments]) ** 2))), j in layout.signals,
            sum(x.time.size for x in experiments))
        for j, (name, unit) in enumerate(zip(MEASURED, MEASURED_UNITS)))
    weak = unc.weak_directions()
    return IdentificationResult(
        parameters=params, fitted=fitted, start=start, log_covariance=unc.log_covariance,
        correlation=unc.correlation, variance_factor=unc.variance_factor,
        degrees_of_freedom=unc.degrees_of_freedom, condition=unc.condition,
        directions=unc.directions, weak=weak, residuals=residuals,
        experiments=tuple(experiments), solver=stats, confidence=confidence,
        warnings=_warnings(stats, params, unc, weak, experiments, confidence)
        + (() if not nodes_at_bound else (
            f"{nodes_at_bound} shooting-node states ended at their physical bounds "
            "(shooting.node_bounds): the data do not hold the trajectory there; the "
            "fit and its intervals are not valid",)),
        notes=_notes(experiments, sigma, layout, stats))


def _warnings(stats, params, unc, weak, experiments, confidence) -> tuple[str, ...]:
    out = []
    if stats.limit is not None:
        out.append(f"{stats.limit_text()}: the numbers are the last iterate, not a "
                   "converged fit (raise the limit, or start from the last iterate)")
    elif not stats.success:
        out.append(f"the fit did not converge: Ipopt stopped with {stats.status} after "
                   f"{stats.iterations} iterations; the numbers are not a fit")
    bound = [p.name for p in params if p.at_bound]
    if bound:
        out.append(f"{', '.join(bound)} reached the search bound (a factor "
                   f"{math.exp(LOG_BOUND):g} from the start value): the interval is not "
                   "valid there; check the start value and the log")
    if weak:
        described = "; ".join(f"{d.describe()} (±{_percent(d.half_width)} at "
                              f"{confidence:.0%})" for d in weak)
        out.append(f"cond(J'J) = {unc.condition:.3g}: the data cannot separate or "
                   f"determine {described}; fix one of these parameters or log a richer "
                   "experiment (smehs-sym identify --suggest)")
    for x in experiments:
        worst = int(np.argmax(x.integration_error))
        if x.integration_error[worst] > INTEGRATION_TOLERANCE:
            out.append(f"{x.name}: doubling the RK4 substeps changes the fitted "
                       f"{MEASURED[worst]} by {x.integration_error[worst]:.2g} noise levels: "
                       f"the integrator is too coarse for this log; use substeps >= "
                       f"{2 * x.substeps}")
    lo, hi = VARIANCE_FACTOR_RANGE
    if not lo <= unc.variance_factor <= hi:
        out.append(f"s² = {unc.variance_factor:.3g}: the weighted residuals are "
                   f"{math.sqrt(unc.variance_factor):.2g} times the noise levels given "
                   "(the model does not fit the log, or the noise levels are wrong); the "
                   "intervals are scaled by s")
    return tuple(out)


def _percent(half_width: float) -> str:
    if half_width > 50:
        return "huge"
    return f"{(math.exp(half_width) - 1) * 100:.3g} %"


def _notes(experiments, sigma, layout, stats) -> tuple[str, ...]:
    out = [] if stats.status != "Solved_To_Acceptable_Level" else [
        "Ipopt stopped at an acceptable point: the objective changed by less than 1e-6 "
        "(relative) in 3 iterations in a row with the continuity constraints met "
        "(a spool crossing null makes the orifice law kink, so the dual infeasibility "
        "cannot reach Ipopt's tol; see docs/identification.md)"]
    out += ["noise levels (weights 1/noise): " + ", ".join(
        f"{n} {sigma[n]:g} {u}" + ("" if j in layout.signals else " (not weighted)")
        for j, (n, u) in enumerate(zip(MEASURED, MEASURED_UNITS)))]
    for x in experiments:
        out.append(f"{x.name}: {x.time.size - 1} samples of {x.sample_time:g} s, RK4 with "
                   f"{x.substeps} substeps (h = {x.sample_time / x.substeps * 1e6:.3g} us)"
                   + ("" if x.has_load else "; no f_L column: load taken as 0 N"))
    return tuple(out)
