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
:func:`smehs_sym.loop.metrics.tracking_metrics` on the given scenario (e.g. the
paper's tracking experiment, :func:`smehs_sym.paper.scenarios.tracking_scenario`),
simulated in the fast fixed-step mode (RK4 substeps, compiled with gcc once; only the
numeric parameter vector changes between evaluations). The max is taken over the
scenario as given (the run is extended by the hold below, which is not part of the
objective). A gain set for which the run fails
(integrator diverges, or the controller's own update is unstable at that Ts) scores
+inf and is recorded as such.

**Admissibility** (:class:`AdmissibilityCriterion`, on by default, the same for every
controller): a gain set that tracks well by limit-cycling would not be accepted on a
rig, so it scores +inf, and is recorded with the reason, unless both

1. *no sustained oscillation*: the run is continued with every reference held at its
   final value for ``hold`` seconds (:func:`scenario_with_hold`), and over the last
   ``tail`` seconds the peak-to-peak of p1 and p2 stays below ``max_pressure_swing``
   and that of u1 and u2 below ``max_command_swing``
   (:func:`smehs_sym.loop.metrics.tail_oscillation`); and
2. *local stability*: the sampled closed loop (plant over Ts ∘ controller step) at its
   fixed point near the scenario's mid-stroke standstill (x_L at the middle of the x_d
   range, the scenario's load and initial p2, references held) has spectral radius
   below ``max_spectral_radius``
   (:func:`smehs_sym.loop.loop_check.sampled_loop_eigenvalues`, a Jacobian of one
   sample at the fixed point; about 0.2-1.5 s per gain set), counting the modes that
   couple to the plant (not the reference TD's, not an integral whose gain is 0). No
   fixed point found also rejects the set.

The two checks are independent routes to the same question (the first on the nonlinear
time response at the end of the stroke's motion, the second on the linearisation at
mid-stroke); both are evaluated for every successful run, and a set is admissible only
if it passes both.

**On the realistic rig** (``realistic=RealisticRig(...)``, issue 12): the perfect rig
above (plant = the controller's model, exact measurements) rewards high gains that
limit-cycle as soon as the sensors lag and are noisy. With a :class:`RealisticRig` every
gain set is instead run on each of its draws (a rig and seeded
:class:`~smehs_sym.loop.rig_effects.RigEffects`; the same draws, hence the same noise
sequences, for every candidate and every controller: common random numbers), as the
scenario with its hold, and

* the objective is ``max_i (e_i + w·a_i)``: e_i the max tracking error up to the
  scenario's end on draw i, m; a_i the command activity, the total variation of u1 and u2
  per second (1/s, :func:`command_activity`), the largest of the draw's runs (the tuned
  scenario up to its end, each companion over its whole run); w the
  :attr:`RealisticRig.activity_weight` (m·s): noise-driven chattering is penalised
  through it and counted (:attr:`TuningEvaluation.chattering`);
* a set is rejected if on any draw the run fails or its
  :func:`~smehs_sym.loop.oscillation.loop_verdict` over the hold is unstable ("limit cycle":
  periodic, growing, or a spectral line), and likewise for each companion run
  (:attr:`RealisticRig.companions`: the same gains in another controller variant and
  scenario, e.g. the §5.3 regulate loop, judged by its verdict and activity only); with
  :attr:`RealisticRig.reject_chattering` a chattering verdict rejects too ("chattering";
  off by default: the default gains of BSTDNDO's regulate loop already chatter on the
  nominal realistic rig, so every set would be rejected); with
  :attr:`RealisticRig.cycle_penalty` a limit-cycling draw adds that penalty to the
  objective instead of rejecting the set;
* the criterion's time-domain swing limits (set for a noiseless rig: sensor noise alone
  exceeds them) are not applied; its eigenvalue check on the nominal model is.

Draws are evaluated in order and a set's evaluation stops at its first rejection, so the
cost of one evaluation is at most ``len(draws)·(1 + len(companions))`` simulations.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from smehs_sym.controllers.base import DiscreteController
from smehs_sym.loop.scenarios import Scenario
from smehs_sym.loop.simulate import DEFAULT_SUBSTEPS
from smehs_sym.loop.tuning_criteria import (
    DEFAULT_ACTIVITY_WEIGHT,
    DEFAULT_CRITERION,
    DEFAULT_HOLD,
    DEFAULT_MAX_COMMAND_SWING,
    DEFAULT_MAX_PRESSURE_SWING,
    DEFAULT_MAX_SPECTRAL_RADIUS,
    DEFAULT_TAIL,
    REALISTIC_REJECTION_KINDS,
    REJECTION_KINDS,
    AdmissibilityCriterion,
    RealisticRig,
    TuningDraw,
    TuningEvaluation,
    TuningResult,
    command_activity,
    with_gains,
)
from smehs_sym.loop.tuning_objective import (
    evaluate_gain_set,
    evaluate_on_realistic_rig,
    mid_stroke_point,
    scenario_with_hold,
    tracking_objective,
)
from smehs_sym.plant.params import PAPER_RIG, RigParameters

__all__ = [
    "AdmissibilityCriterion",
    "DEFAULT_ACTIVITY_WEIGHT",
    "DEFAULT_BUDGET",
    "DEFAULT_CRITERION",
    "DEFAULT_HOLD",
    "DEFAULT_INITIAL_FACTOR",
    "DEFAULT_MAX_COMMAND_SWING",
    "DEFAULT_MAX_PRESSURE_SWING",
    "DEFAULT_MAX_SPECTRAL_RADIUS",
    "DEFAULT_TAIL",
    "REALISTIC_REJECTION_KINDS",
    "REJECTION_KINDS",
    "RealisticRig",
    "TuningDraw",
    "TuningEvaluation",
    "TuningResult",
    "command_activity",
    "evaluate_gain_set",
    "evaluate_on_realistic_rig",
    "mid_stroke_point",
    "scenario_with_hold",
    "tracking_objective",
    "tune_gains",
    "with_gains",
]


DEFAULT_BUDGET = 24
"""Objective evaluations per controller when nothing else is asked for."""
DEFAULT_INITIAL_FACTOR = 2.0
"""First multiplicative step s of the coordinate search."""


def tune_gains(controller: DiscreteController,
               gain_names: Sequence[str | tuple[str, ...]], *,
               scenario: Scenario, budget: int = DEFAULT_BUDGET,
               rig: RigParameters = PAPER_RIG,
               initial_factor: float = DEFAULT_INITIAL_FACTOR,
               substeps: int = DEFAULT_SUBSTEPS,
               compiled: bool = True,
               criterion: AdmissibilityCriterion | None = DEFAULT_CRITERION,
               realistic: RealisticRig | None = None,
               ) -> TuningResult:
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
    scenario : Scenario
        The run whose tracking error is the objective (it needs a reference ``x_d``).
    rig : RigParameters
        The simulated plant.
    initial_factor : float
        First multiplicative step (> 1).
    substeps : int
        RK4 substeps per sample of the fast mode.
    compiled : bool
        Compile the fast mode to C (once; cached).
    criterion : AdmissibilityCriterion or None
        Which gain sets count (default: both checks at their defaults); None scores the
        tracking error alone, as before the criterion existed.
    realistic : RealisticRig or None
        Tune on the realistic rig (:func:`evaluate_on_realistic_rig`); None (default):
        on the perfect rig ``rig``, exactly as before this option existed.

    Returns
    -------
    TuningResult
        The best gains and every evaluation.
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

    linearisation = (mid_stroke_point(scenario, controller, rig)
                     if criterion is not None and criterion.max_spectral_radius is not None
                     else None)
    evaluations: list[TuningEvaluation] = []
    known: dict[tuple[float, ...], float] = {}

    def evaluate(gains: tuple[float, ...]) -> float:
        key = tuple(float(f"{g:.10g}") for g in gains)  # equal up to round-off
        if key in known:  # a point met again costs no evaluation
            return known[key]
        trial = with_gains(controller, dict(zip(names, gains)))
        if realistic is None:
            record = evaluate_gain_set(trial, scenario, rig, criterion, substeps,
                                       compiled, gains, linearisation)
        else:
            record = evaluate_on_realistic_rig(trial, scenario, rig, criterion, realistic,
                                               names, substeps, compiled, gains,
                                               linearisation)
        evaluations.append(record)
        known[key] = record.objective
        return record.objective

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
        initial_factor=initial_factor, substeps=substeps, freedoms=groups,
        criterion=criterion, realistic=realistic)
