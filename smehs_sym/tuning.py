"""A documented, reproducible tuner for the free gains of a discrete controller.

The paper tried "a large number of parameter sets" to give its SMC baseline its best
performance (§5.2) but does not say how. To make the BSTDNDO-vs-SMC comparison fair
and repeatable, both controllers get exactly the same tuning effort from this module:

**Method: deterministic coordinate search on a log scale.** Start from the
controller's current gains ``g``. Evaluate the objective J(g). Then sweep over the
free gains in the given order; for each gain ``g_i`` try ``g_i·s`` and ``g_i/s`` (in
that order) and keep a trial if it lowers J (the sweep goes on from the improved
point); a group of gains moves by one common factor. After a sweep without
improvement the factor is refined, ``s ← √s``. A point met again is not simulated
again. The search stops after exactly ``budget`` objective
evaluations of distinct points (the initial point included), so two controllers tuned
with the same budget get the same number of simulations. There is no randomness
(nothing to seed); the same inputs give the same table on every machine up to
floating-point round-off of the simulation.

**Objective:** the max tracking error ``max_k |x_L − x_d|`` of
:func:`smehs_sym.metrics.tracking_metrics` on the given scenario (default: the
paper's tracking experiment), simulated in the fast fixed-step mode (RK4 substeps,
compiled with gcc once; only the numeric parameter vector changes between
evaluations). A gain set for which the run fails (integrator diverges, or the
controller's own update is unstable at that Ts) scores +inf and is recorded as such.

Only gains that may be scaled by positive factors should be tuned (k1…k5, η, SMC gains);
shape parameters with bounds (e.g. the TD exponent α ∈ (0, 1)) are not.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from smehs_sym.controllers.base import DiscreteController
from smehs_sym.metrics import tracking_metrics
from smehs_sym.params import PAPER_RIG, RigParameters
from smehs_sym.scenarios import Scenario, tracking_scenario
from smehs_sym.simulate import DEFAULT_SUBSTEPS, SimulationError, simulate

DEFAULT_BUDGET = 24
"""Objective evaluations per controller when nothing else is asked for."""
DEFAULT_INITIAL_FACTOR = 2.0
"""First multiplicative step s of the coordinate search."""


@dataclass(frozen=True)
class TuningEvaluation:
    """One evaluated gain set: the gains (in ``TuningResult.gain_names`` order), the
    objective (m, +inf if the run failed) and why it failed ('' if it did not)."""

    gains: tuple[float, ...]
    objective: float
    failure: str = ""


@dataclass(frozen=True)
class TuningResult:
    """What the tuner found, and everything it tried.

    Attributes
    ----------
    controller_name, scenario_name : str
    gain_names : tuple[str, ...]
        The free gains, in search order.
    initial_gains, best_gains : tuple[float, ...]
    initial_objective, best_objective : float
        Max tracking error at the start and at the best point, m.
    evaluations : tuple[TuningEvaluation, ...]
        Every evaluation in order (``len == budget``).
    budget : int
    initial_factor : float
    substeps : int
        RK4 substeps of the fast mode used for the objective.
    freedoms : tuple[tuple[str, ...], ...]
        The search directions: each a gain, or a group of gains scaled together.
    """

    controller_name: str
    scenario_name: str
    gain_names: tuple[str, ...]
    initial_gains: tuple[float, ...]
    best_gains: tuple[float, ...]
    initial_objective: float
    best_objective: float
    evaluations: tuple[TuningEvaluation, ...]
    budget: int
    initial_factor: float
    substeps: int
    freedoms: tuple[tuple[str, ...], ...] = ()

    def best_gain_dict(self) -> dict[str, float]:
        """Best gains by name."""
        return dict(zip(self.gain_names, self.best_gains))

    def apply(self, controller: DiscreteController) -> DiscreteController:
        """``controller`` with the best gains put into its parameter vector."""
        return with_gains(controller, self.best_gain_dict())


def with_gains(controller: DiscreteController, gains: dict[str, float]) -> DiscreteController:
    """The same controller Functions with some entries of ``pc`` replaced by name."""
    pc = np.array(controller.parameters, dtype=float)
    for name, value in gains.items():
        if name not in controller.parameter_names:
            raise ValueError(f"{controller.name} has no parameter {name!r}; parameters: "
                             f"{controller.parameter_names}")
        pc[controller.parameter_names.index(name)] = float(value)
    return controller.with_parameters(pc)


def tracking_objective(controller: DiscreteController, scenario: Scenario,
                       plant_params: RigParameters, substeps: int, compiled: bool
                       ) -> tuple[float, str]:
    """Max tracking error of one fast run (m), or (+inf, reason) if the run fails."""
    try:
        result = simulate(controller, scenario, plant_params, solver="rk4",
                          substeps=substeps, compiled=compiled)
    except SimulationError as exc:
        return math.inf, f"simulation failed at t = {exc.time:.4g} s"
    except ValueError as exc:
        return math.inf, str(exc).split(";")[0]
    value = tracking_metrics(result).max_abs_error
    if not math.isfinite(value):
        return math.inf, "non-finite error"
    return value, ""


def tune_gains(controller: DiscreteController,
               gain_names: Sequence[str | tuple[str, ...]], *,
               budget: int = DEFAULT_BUDGET, scenario: Scenario | None = None,
               plant_params: RigParameters = PAPER_RIG,
               initial_factor: float = DEFAULT_INITIAL_FACTOR,
               substeps: int = DEFAULT_SUBSTEPS,
               compiled: bool = True) -> TuningResult:
    """Tune ``gain_names`` of ``controller`` by the coordinate search described above.

    Parameters
    ----------
    controller : DiscreteController
        Its current parameter vector is the starting point.
    gain_names : sequence of str or tuple of str
        The search's freedoms: a name of ``controller.parameter_names`` (a positive
        gain), or a tuple of names scaled together by one factor (e.g. the paper's given
        gains ``("k1", "k2", "k3")`` as one overall scale). ``TuningResult.gain_names``
        lists every tuned entry, in this order.
    budget : int
        Exact number of objective evaluations (≥ 1).
    scenario : Scenario, optional
        Default :func:`~smehs_sym.scenarios.tracking_scenario`.
    plant_params : RigParameters
        The simulated plant.
    initial_factor : float
        First multiplicative step (> 1).
    substeps : int
        RK4 substeps per sample of the fast mode.
    compiled : bool
        Compile the fast mode to C (once; cached).
    """
    groups = tuple((g,) if isinstance(g, str) else tuple(g) for g in gain_names)
    names = tuple(n for g in groups for n in g)
    if not isinstance(budget, int) or budget < 1:
        raise ValueError(f"budget = {budget!r} evaluations must be a positive integer")
    if not initial_factor > 1.0:
        raise ValueError(f"initial_factor = {initial_factor!r} must be above 1")
    if not names or any(not g for g in groups) or len(set(names)) != len(names):
        raise ValueError(f"gain_names = {tuple(gain_names)!r} must be distinct and not empty")
    members = [[names.index(n) for n in g] for g in groups]
    scenario = tracking_scenario() if scenario is None else scenario
    start = []
    for name in names:
        if name not in controller.parameter_names:
            raise ValueError(f"{controller.name} has no parameter {name!r}; parameters: "
                             f"{controller.parameter_names}")
        value = float(controller.parameters[controller.parameter_names.index(name)])
        if not value > 0.0:
            raise ValueError(f"gain {name!r} = {value!r} must be positive to be tuned on a "
                             "log scale")
        start.append(value)

    evaluations: list[TuningEvaluation] = []
    known: dict[tuple[float, ...], float] = {}

    def evaluate(gains: tuple[float, ...]) -> float:
        key = tuple(float(f"{g:.10g}") for g in gains)  # equal up to round-off
        if key in known:  # a point met again costs no evaluation
            return known[key]
        trial = with_gains(controller, dict(zip(names, gains)))
        value, why = tracking_objective(trial, scenario, plant_params, substeps, compiled)
        evaluations.append(TuningEvaluation(gains, value, why))
        known[key] = value
        return value

    best = tuple(start)
    best_value = initial_value = evaluate(best)
    factor = initial_factor
    while len(evaluations) < budget:
        improved = False
        for member in members:
            for trial_factor in (factor, 1.0 / factor):
                if len(evaluations) >= budget:
                    break
                trial = tuple(g * trial_factor if j in member else g
                              for j, g in enumerate(best))
                value = evaluate(trial)
                if value < best_value:
                    best, best_value, improved = trial, value, True
                    break
        if not improved:
            factor = math.sqrt(factor)
            if factor - 1.0 < 1e-12:  # no distinct points left to try
                break
    return TuningResult(
        controller_name=controller.name, scenario_name=scenario.name, gain_names=names,
        initial_gains=tuple(start), best_gains=best, initial_objective=initial_value,
        best_objective=best_value, evaluations=tuple(evaluations), budget=budget,
        initial_factor=initial_factor, substeps=substeps, freedoms=groups)
