"""The objective of the tuner (:mod:`smehs_sym.loop.tuning`): one gain set simulated on
the scenario plus its hold and judged, on the perfect rig (:func:`evaluate_gain_set`)
or on the drawn realistic rigs (:func:`evaluate_on_realistic_rig`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from smehs_sym.controllers.base import DiscreteController
from smehs_sym.docstrings import fill_from
from smehs_sym.loop.loop_check import sampled_loop_eigenvalues
from smehs_sym.loop.metrics import tail_oscillation, tracking_metrics
from smehs_sym.loop.oscillation import loop_verdict
from smehs_sym.loop.rig_effects import RigEffects
from smehs_sym.loop.scenarios import (
    Constant,
    CosineSweep,
    PiecewiseConstant,
    PiecewiseLinear,
    Scenario,
    Signal,
)
from smehs_sym.loop.simulate import DEFAULT_SUBSTEPS, SimulationError, SimulationResult, simulate
from smehs_sym.loop.tuning_criteria import (
    DEFAULT_CRITERION,
    AdmissibilityCriterion,
    RealisticRig,
    TuningEvaluation,
    command_activity,
    with_gains,
)
from smehs_sym.plant.operating_point import OperatingPoint, solve_operating_point
from smehs_sym.plant.params import RigParameters

_DOCS = {
    "controller, scenario, rig": """\
controller : DiscreteController
    The controller (with the gains to judge in its ``pc``).
scenario : Scenario
    The tuning scenario.
rig : RigParameters
    The simulated rig (perfect: no rig effects).""",
    "substeps, compiled": """\
substeps : int
    RK4 steps per sample of the plant.
compiled : bool
    Run the compiled (gcc) horizon.""",
}
"""Parameter entries the objectives share (:func:`smehs_sym.docstrings.fill_from`)."""
_shared_docs = fill_from(_DOCS)


def _held_signal(signal: Signal, until: float) -> Signal:
    """``signal`` on [0, until] and its value at ``until`` afterwards."""
    if isinstance(signal, Constant):
        return signal
    if isinstance(signal, CosineSweep):
        return replace(signal, stop=min(signal.stop, max(until, signal.start)))
    if isinstance(signal, PiecewiseLinear):
        kept = [(t, v) for t, v in zip(signal.times, signal.values) if t < until]
        end = float(signal.evaluate(np.array(until)))
        points = kept + [(until, end)]
        return PiecewiseLinear(tuple(t for t, _ in points), tuple(v for _, v in points))
    if isinstance(signal, PiecewiseConstant):
        kept = [(t, v) for t, v in zip(signal.times, signal.values) if t <= until]
        return PiecewiseConstant(tuple(t for t, _ in kept), tuple(v for _, v in kept))
    raise ValueError(f"cannot hold a signal of type {type(signal).__name__}")


def scenario_with_hold(scenario: Scenario, hold: float) -> Scenario:
    """``scenario`` followed by ``hold`` seconds with every reference and the load held
    at their values at the end of ``scenario`` (identical to it up to its duration).

    Parameters
    ----------
    scenario : Scenario
        The scenario to extend.
    hold : float
        Length of the hold, s (positive, finite).

    Returns
    -------
    Scenario
        The extended scenario.

    Raises
    ------
    ValueError
        If ``hold`` is not positive and finite.
    """
    if not (math.isfinite(hold) and hold > 0.0):
        raise ValueError(f"hold = {hold!r} s must be positive and finite")
    until = scenario.duration
    return replace(
        scenario, duration=until + hold,
        references={k: _held_signal(v, until) for k, v in scenario.references.items()},
        load_force=_held_signal(scenario.load_force, until),
        description=f"{scenario.description}, then held for {hold:g} s")


def mid_stroke_point(scenario: Scenario, controller: DiscreteController,
                     rig: RigParameters
                     ) -> tuple[OperatingPoint, tuple[float, ...], float]:
    """Where the loop is linearised: standstill at the middle of the scenario's x_d
    range, its load and initial p2 at t = 0; returns (point, reference in
    ``controller.reference_names`` order with x_d there, load force N).

    Parameters
    ----------
    scenario : Scenario
        The tuning scenario (its x_d range, m; load at t = 0, N; initial p2, Pa).
    controller : DiscreteController
        The controller (its reference names).
    rig : RigParameters
        The simulated rig.

    Returns
    -------
    tuple[OperatingPoint, tuple[float, ...], float]
        The operating point, the reference (m, Pa) and the load force, N.

    Raises
    ------
    ValueError
        If no operating point exists there
        (:class:`~smehs_sym.plant.operating_point.OperatingPointError`).
    """
    lo, hi = scenario.references["x_d"].range(scenario.duration)
    position = 0.5 * (lo + hi)
    load = float(scenario.load_force.evaluate(np.array(0.0)))
    point = solve_operating_point(position, 0.0, load, scenario.initial_p2, rig)
    reference = tuple(
        position if name == "x_d" else float(scenario.references[name].evaluate(
            np.array(0.0))) for name in controller.reference_names)
    return point, reference, load


def _tracking_run(controller: DiscreteController, scenario: Scenario,
                  rig: RigParameters, substeps: int, compiled: bool,
                  effects: RigEffects | None = None
                  ) -> tuple[SimulationResult | None, str]:
    try:
        if effects is None:  # the call of the perfect rig, as it always was
            return simulate(controller, scenario, rig, solver="rk4",
                            substeps=substeps, compiled=compiled), ""
        return simulate(controller, scenario, rig, solver="rk4", substeps=substeps,
                        compiled=compiled, effects=effects), ""
    except SimulationError as exc:
        return None, f"simulation failed at t = {exc.time:.4g} s"
    except ValueError as exc:
        return None, str(exc).split(";")[0]


@_shared_docs
def tracking_objective(controller: DiscreteController, scenario: Scenario,
                       rig: RigParameters, substeps: int, compiled: bool
                       ) -> tuple[float, str]:
    """Max tracking error of one fast run (m), or (+inf, reason) if the run fails.

    Parameters
    ----------
    {{controller, scenario, rig}}
    {{substeps, compiled}}

    Returns
    -------
    tuple[float, str]
        max |x_L − x_d|, m, and "" (or +inf and why the run failed).
    """
    result, why = _tracking_run(controller, scenario, rig, substeps, compiled)
    if result is None:
        return math.inf, why
    value = tracking_metrics(result).max_abs_error
    if not math.isfinite(value):
        return math.inf, "non-finite error"
    return value, ""


def _radius_check(controller: DiscreteController, scenario: Scenario, rig: RigParameters,
                  criterion: AdmissibilityCriterion,
                  linearisation: tuple[OperatingPoint, tuple[float, ...], float] | None
                  ) -> tuple[float, str, str]:
    """(|λ|, rejection kind or '', reason or '') of the eigenvalue check."""
    point, reference, load = (mid_stroke_point(scenario, controller, rig)
                              if linearisation is None else linearisation)
    try:
        modes = sampled_loop_eigenvalues(controller, point, rig, reference, load)
        # the loop's own modes: not the reference filter's, not a zero-gain integral's
        radius = float(np.abs(modes.loop_eigenvalues[0]))
    except (ValueError, np.linalg.LinAlgError):
        return (math.nan, "no fixed point", f"no fixed point of the sampled loop near "
                f"x_L = {point.state[0] * 1e3:.4g} mm")
    if not radius < criterion.max_spectral_radius:
        return (radius, "locally unstable", f"|lambda| = {radius:.4f} >= "
                f"{criterion.max_spectral_radius:g} at mid-stroke")
    return radius, "", ""


def _judge(result: SimulationResult, realistic: RealisticRig, what: str
           ) -> tuple[str, str, bool]:
    """(rejection kind or '', reason or '', chattering) of one realistic run's verdict."""
    verdict = loop_verdict(result)
    if not verdict.stable:
        return "limit cycle", f"{what}: {verdict.reason}", False
    if verdict.chattering and realistic.reject_chattering:
        return "chattering", f"{what}: {verdict.note}", True
    return "", "", verdict.chattering


def evaluate_on_realistic_rig(controller: DiscreteController, scenario: Scenario,
                              rig: RigParameters, criterion: AdmissibilityCriterion | None,
                              realistic: RealisticRig, gain_names: Sequence[str] = (),
                              substeps: int = DEFAULT_SUBSTEPS, compiled: bool = True,
                              gains: tuple[float, ...] = (),
                              linearisation: tuple[OperatingPoint, tuple[float, ...],
                                                   float] | None = None
                              ) -> TuningEvaluation:
    """Objective and admissibility of ``controller`` on the draws of ``realistic``.

    Parameters
    ----------
    controller : DiscreteController
        The candidate, its gains already set.
    scenario : Scenario
        The tuned scenario (run with ``criterion.hold``, default 1 s, of hold).
    rig : RigParameters
        The nominal rig, where the eigenvalue check linearises.
    criterion : AdmissibilityCriterion or None
        Its ``hold`` and ``max_spectral_radius`` are used (None: the default hold, no
        eigenvalue check).
    realistic : RealisticRig
        Draws, companions, weight.
    gain_names : sequence of str
        The tuned entries, copied by name from ``controller`` into each companion.
    substeps : int
        RK4 substeps per sample.
    compiled : bool
        Compile the runs to C.
    gains : tuple of float
        Labels the record.
    linearisation : tuple, optional
        The eigenvalue check's point (default :func:`mid_stroke_point`).

    Returns
    -------
    TuningEvaluation
        ``objective`` max over the draws of e_i + w·a_i, m (+inf if rejected);
        ``tracking_error`` the largest e_i of the draws run, m.
    """
    hold = (criterion or DEFAULT_CRITERION).hold
    held = scenario_with_hold(scenario, hold)
    values = {n: float(controller.parameters[controller.parameter_names.index(n)])
              for n in gain_names}
    companions = [(with_gains(c, {n: v for n, v in values.items()
                                  if n in c.parameter_names}),
                   scenario_with_hold(sc, hold)) for c, sc in realistic.companions]
    worst = error_max = activity_max = 0.0
    done = chatter = cycles = 0
    penalised: list[str] = []
    for k, draw in enumerate(realistic.draws):
        what = f"draw {draw.label or k}"
        run_scenario = (held if draw.initial_p2 is None
                        else replace(held, initial_p2=draw.initial_p2))
        result, why = _tracking_run(controller, run_scenario, draw.rig, substeps,
                                    compiled, draw.effects)
        done = k + 1
        if result is None:
            return TuningEvaluation(gains, math.inf, f"{what}: {why}",
                                    tracking_error=math.inf, rejected_by=("run failed",),
                                    draws_evaluated=done, chattering=chatter)
        error = tracking_metrics(result, end=scenario.duration).max_abs_error
        activity = command_activity(result, end=scenario.duration)
        kind, reason, chattered = _judge(result, realistic, what)
        chatter += chattered
        for companion, companion_scenario in companions:
            if kind:
                break
            other, why = _tracking_run(companion, companion_scenario, draw.rig, substeps,
                                       compiled, draw.effects)
            label = f"{what}, {companion.name} on {companion_scenario.name}"
            if other is None:
                kind, reason = "run failed", f"{label}: {why}"
            else:
                kind, reason, chattered = _judge(other, realistic, label)
                chatter += chattered
                activity = max(activity, command_activity(other))
        error_max, activity_max = max(error_max, error), max(activity_max, activity)
        worst = max(worst, error + realistic.activity_weight * activity)
        if kind == "limit cycle" and realistic.cycle_penalty is not None:
            cycles += 1  # penalised, not rejected: the next draw is still run
            penalised.append(reason)
        elif kind:
            return TuningEvaluation(gains, math.inf, reason, tracking_error=error_max,
                                    rejected_by=(kind,), command_activity=activity_max,
                                    draws_evaluated=done, chattering=chatter)
    if cycles:
        worst += realistic.cycle_penalty * cycles
    radius = math.nan
    if criterion is not None and criterion.max_spectral_radius is not None:
        radius, kind, reason = _radius_check(controller, scenario, rig, criterion,
                                             linearisation)
        if kind:
            return TuningEvaluation(gains, math.inf, reason, tracking_error=error_max,
                                    spectral_radius=radius, rejected_by=(kind,),
                                    command_activity=activity_max, draws_evaluated=done,
                                    chattering=chatter)
    note = "" if not cycles else (f"penalised {cycles} x {realistic.cycle_penalty:g} m: "
                                  + "; ".join(penalised))
    return TuningEvaluation(gains, worst, note, tracking_error=error_max,
                            spectral_radius=radius, command_activity=activity_max,
                            draws_evaluated=done, chattering=chatter, limit_cycles=cycles)


@_shared_docs
def evaluate_gain_set(controller: DiscreteController, scenario: Scenario,
                      rig: RigParameters, criterion: AdmissibilityCriterion | None,
                      substeps: int = DEFAULT_SUBSTEPS, compiled: bool = True,
                      gains: tuple[float, ...] = (),
                      linearisation: tuple[OperatingPoint, tuple[float, ...], float]
                      | None = None) -> TuningEvaluation:
    """Objective and admissibility of ``controller`` as it is (``gains`` only labels it),
    on the perfect rig (:func:`evaluate_on_realistic_rig` for the realistic one).

    With ``criterion`` None this is :func:`tracking_objective`. Otherwise the run is
    ``scenario_with_hold(scenario, criterion.hold)``, the objective the max tracking
    error up to ``scenario.duration`` (the same as a run of ``scenario`` alone), and the
    set is rejected (objective +inf) if the tail swings or the loop's |λ| exceed the
    criterion. ``linearisation`` (default :func:`mid_stroke_point`) may be passed in to
    solve the operating point once for many gain sets.

    Parameters
    ----------
    {{controller, scenario, rig}}
    criterion : AdmissibilityCriterion or None
        The admissibility checks, or None for the objective alone.
    {{substeps, compiled}}
    gains : tuple[float, ...]
        The gain values, as a label of the evaluation (their own units).
    linearisation : tuple[OperatingPoint, tuple[float, ...], float] or None
        A precomputed :func:`mid_stroke_point`, or None to solve it here.

    Returns
    -------
    TuningEvaluation
        Objective (m, +inf if rejected), the reasons, the tracking error (m), |λ| and
        the tail swings (Pa, normalised command).
    """
    if criterion is None:
        value, why = tracking_objective(controller, scenario, rig, substeps,
                                        compiled)
        return TuningEvaluation(gains, value, why, tracking_error=value,
                                rejected_by=("run failed",) if why else ())
    result, why = _tracking_run(controller, scenario_with_hold(scenario, criterion.hold),
                                rig, substeps, compiled)
    if result is None:
        return TuningEvaluation(gains, math.inf, why, tracking_error=math.inf,
                                rejected_by=("run failed",))
    error = tracking_metrics(result, end=scenario.duration).max_abs_error
    tail = tail_oscillation(result, criterion.tail)
    reasons, rejected = [], []
    if (tail.pressure_swing >= criterion.max_pressure_swing
            or tail.command_swing >= criterion.max_command_swing):
        rejected.append("sustained oscillation")
        reasons.append(
            f"sustained oscillation: peak-to-peak {tail.pressure_swing / 1e6:.3g} MPa, "
            f"command {tail.command_swing:.3g} over the last {criterion.tail:g} s of the "
            "hold")
    radius = math.nan
    if criterion.max_spectral_radius is not None:
        radius, kind, reason = _radius_check(controller, scenario, rig, criterion,
                                             linearisation)
        if kind:
            rejected.append(kind)
            reasons.append(reason)
    objective = math.inf if rejected else error
    return TuningEvaluation(gains, objective, "; ".join(reasons), tracking_error=error,
                            spectral_radius=radius,
                            tail_pressure_swing=tail.pressure_swing,
                            tail_command_swing=tail.command_swing,
                            rejected_by=tuple(rejected))
