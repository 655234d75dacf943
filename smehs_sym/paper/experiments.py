"""The paper's two experiments (§5.2 tracking, §5.3 active damping), run for every
controller and compared.

:func:`run_paper_experiments` simulates, for each controller of
:mod:`smehs_sym.paper.controllers` (BSTDNDO, SMC, cascade by default):

1. **Tracking** (§5.2, :func:`~smehs_sym.paper.scenarios.tracking_scenario`): constant
   50 kN, valve 2 fully open (u2 = −1); metric: max tracking error.
2. **Damping** (§5.3, :func:`~smehs_sym.paper.scenarios.damping_scenario`): slope
   reference, p2 regulated to 25 bar, load 50 kN → 0 at t = 1 s, without and with ADS;
   metrics: oscillation duration and max overshoot after the step
   (:func:`~smehs_sym.loop.metrics.load_step_metrics`), next to **what the plant alone
   does** (the same drop with both valves frozen at their pre-drop commands,
   :func:`~smehs_sym.loop.plant_alone.frozen_valve_response`), and how long u1 kept
   pushing the rod the way it overshoots; for BSTDNDO also **what its gains promise**
   for the same load change, the design's linear error dynamics
   (:func:`~smehs_sym.controllers.design_response.design_load_response`).
3. **Mismatch** (optional): the tuned controllers on rigs that differ from their model
   (:data:`MISMATCH_CASES`), both experiments.

Every run gets a verdict (:func:`~smehs_sym.loop.oscillation.loop_verdict`): a loop still
oscillating at the end, or a run that failed, is reported as such, never as a number.
Optionally every controller is first tuned by :func:`~smehs_sym.loop.tuning.tune_gains`
with the same budget over the gains its own design exposes and the same admissibility
criterion. The paper's numbers are kept apart in
:data:`~smehs_sym.paper.constants.PAPER_RESULTS` and only shown next to ours; the
sentences comparing them are :func:`smehs_sym.presentation.narrative.explain`'s.
:func:`damping_controller` is the controller that ships (``smehs-sym codegen``).
"""

from __future__ import annotations

import dataclasses
import math

from smehs_sym.controllers.base import DiscreteController
from smehs_sym.loop.metrics import DEFAULT_SETTLING_BAND, relative_change
from smehs_sym.loop.monte_carlo import DEFAULT_RANGES, ParameterRange
from smehs_sym.loop.rig_effects import RigEffects
from smehs_sym.loop.scenarios import Scenario
from smehs_sym.loop.tuning import DEFAULT_CRITERION, AdmissibilityCriterion, tune_gains
from smehs_sym.paper.constants import PAPER_RESULTS, default_ads_gain
from smehs_sym.paper.controllers import ControllerSpec, controller_specs
from smehs_sym.paper.experiment_metrics import (
    OVERSHOOT_LEVEL,
    _loop_decay_rate,
    design_outcome,
    load_step_outcome,
    run_outcome,
    scenario_load_change,
    tracking_outcome,
)
from smehs_sym.paper.experiment_records import (
    DEFAULT_CONTROLLERS,
    ComparisonRow,
    ControllerOutcome,
    ExperimentSettings,
    LoadStepOutcome,
    MismatchOutcome,
    PaperExperiments,
    RunOutcome,
    TrackingOutcome,
)
from smehs_sym.paper.robust_tuning import (
    COMPANIONS,
    DEFAULT_COMPANIONS,
    DEFAULT_CYCLE_PENALTY,
    DEFAULT_TUNE_DRAWS,
    TUNE_ON,
    realistic_rig,
)
from smehs_sym.paper.scenarios import DAMPING_LOAD_STEP_TIME, damping_scenario, tracking_scenario
from smehs_sym.plant.params import PAPER_RIG, RigParameters

__all__ = [
    "ComparisonRow",
    "ControllerOutcome",
    "DEFAULT_CONTROLLERS",
    "DEFAULT_TUNE_BUDGET",
    "ExperimentSettings",
    "LoadStepOutcome",
    "MISMATCH_CASES",
    "MismatchOutcome",
    "OVERSHOOT_LEVEL",
    "PaperExperiments",
    "RunOutcome",
    "TrackingOutcome",
    "comparison_rows",
    "damping_controller",
    "design_outcome",
    "load_step_outcome",
    "mismatched_rig",
    "run_outcome",
    "run_paper_experiments",
    "scenario_load_change",
    "tracking_outcome",
]


DEFAULT_TUNE_BUDGET = 24
"""Tuner evaluations per controller by default (about 0.5–1.5 s each in compiled RK4
with the admissibility checks): the same effort for every controller, enough for about
two sweeps over BSTDNDO's and SMC's six or seven freedoms."""


def _rig_case(rig: RigParameters, **factors: float) -> RigParameters:
    return dataclasses.replace(rig, **{k: getattr(rig, k) * v for k, v in factors.items()})


MISMATCH_CASES: tuple[tuple[str, str], ...] = (
    ("K_v -20 %", "both valves pass 20 % less than the controllers' model"),
    ("beta_e -30 %", "oil 30 % softer than the model (more entrained air)"),
    ("Coulomb 300 N", "300 N of seal friction the model does not have"),
    ("m +10 %", "10 % more moving mass"),
)
"""Plant/model mismatch cases of the comparison: (label, what differs)."""


def mismatched_rig(case: str, rig: RigParameters) -> RigParameters:
    """The simulated rig of mismatch ``case`` (:data:`MISMATCH_CASES`) around ``rig``.

    Parameters
    ----------
    case : str
        A label of :data:`MISMATCH_CASES`.
    rig : RigParameters
        The controllers' model the case departs from.

    Returns
    -------
    RigParameters
        ``rig`` with the case's change (rated flows ×0.8, bulk modulus ×0.7, 300 N
        Coulomb friction or mass ×1.1).

    Raises
    ------
    ValueError
        For an unknown case.
    """
    if case == "K_v -20 %":
        return _rig_case(rig, meter_in_rated_flow=0.8, meter_out_rated_flow=0.8)
    if case == "beta_e -30 %":
        return _rig_case(rig, bulk_modulus=0.7)
    if case == "Coulomb 300 N":
        return dataclasses.replace(rig, coulomb_friction=300.0)
    if case == "m +10 %":
        return _rig_case(rig, moving_mass=1.1)
    raise ValueError(f"unknown mismatch case {case!r}; known: "
                     f"{', '.join(c for c, _ in MISMATCH_CASES)}")


def run_paper_experiments(
    rig: RigParameters = PAPER_RIG, *, nominal: RigParameters | None = None,
    controllers: tuple[str, ...] | list[str] = DEFAULT_CONTROLLERS,
    solver: str = "cvodes", compiled: bool = False, sample_time: float = 1e-3,
    ads_gain: float | None = None, tune_budget: int = DEFAULT_TUNE_BUDGET,
    settling_band: float = DEFAULT_SETTLING_BAND, tracking: Scenario | None = None,
    damping: Scenario | None = None,
    tune_criterion: AdmissibilityCriterion | None = DEFAULT_CRITERION,
    mismatch: bool = True, tune_on: str = "perfect", tune_draws: int | None = None,
    tune_effects: RigEffects | None = None,
    tune_ranges: tuple[ParameterRange, ...] | None = None,
    tune_cycle_penalty: float | None = DEFAULT_CYCLE_PENALTY,
    tune_companions: tuple[str, ...] = DEFAULT_COMPANIONS,
) -> PaperExperiments:
    """Run both experiments of the paper for every controller and compare.

    Parameters
    ----------
    rig : RigParameters
        The simulated plant.
    nominal : RigParameters, optional
        The controllers' model of the plant (default: ``rig``, i.e. matched).
    controllers : sequence of str
        Names of :data:`~smehs_sym.paper.controllers.CONTROLLERS` (default: all three).
    solver : {"cvodes", "idas", "rk4", "rk4_adaptive", "rk4_split"}
        Plant integrator of the reported runs (tuning always uses compiled RK4).
    compiled : bool
        Compile the runs (see :func:`~smehs_sym.loop.simulate.simulate`).
    sample_time : float
        Controller sample time Ts, s.
    ads_gain : float, optional
        K_a, Pa·s²/m (default :func:`~smehs_sym.paper.constants.default_ads_gain`).
    tune_budget : int
        Tuner evaluations per controller; 0 keeps the default gains.
    settling_band : float
        Band of the oscillation-duration metric, m.
    tracking, damping : Scenario, optional
        Override the default scenarios.
    tune_criterion : AdmissibilityCriterion or None
        Which gain sets the tuner may pick, the same for every controller.
    mismatch : bool
        Also run the tuned controllers on the :data:`MISMATCH_CASES` rigs.
    tune_on : {"perfect", "realistic"}
        Where the tuner evaluates (:mod:`smehs_sym.paper.robust_tuning`): ``rig`` as it
        is (default, as before the option), or the nominal and drawn rigs with their rig
        effects, the §5.3 regulate loop as a companion, the same draws for every
        controller.
    tune_draws : int, optional
        Rigs of the realistic objective (default
        :data:`~smehs_sym.paper.robust_tuning.DEFAULT_TUNE_DRAWS`).
    tune_effects : RigEffects, optional
        Rig effects of the realistic objective (default ``RigEffects()``).
    tune_ranges : tuple of ParameterRange, optional
        Where its drawn rigs come from (default the Monte-Carlo ranges).
    tune_cycle_penalty : float or None
        Of the realistic objective: m added per limit-cycling draw (default
        :data:`~smehs_sym.paper.robust_tuning.DEFAULT_CYCLE_PENALTY`); None rejects a
        set that limit-cycles on any draw.
    tune_companions : tuple of str
        Of the realistic objective: the §5.3 variants (of
        :data:`~smehs_sym.paper.robust_tuning.COMPANIONS`) whose runs are judged beside
        the tuning run (default the loop without ADS).

    Returns
    -------
    PaperExperiments
        Both experiments for every controller, the comparison with the paper, the
        mismatch rows and the tuning record.

    Raises
    ------
    ValueError
        For an unknown controller, a negative K_a or budget, or a sample time a
        controller cannot hold (each controller's own validator, before any run).
    """
    nominal = rig if nominal is None else nominal
    specs = controller_specs(controllers)
    ads_gain = default_ads_gain(nominal) if ads_gain is None else float(ads_gain)
    if not (math.isfinite(ads_gain) and ads_gain >= 0.0):
        raise ValueError(f"ads_gain = {ads_gain!r} Pa*s^2/m must be finite and >= 0")
    if isinstance(tune_budget, bool) or not isinstance(tune_budget, int) or tune_budget < 0:
        raise ValueError(f"tune_budget = {tune_budget!r} evaluations must be an integer >= 0")
    if tune_on not in TUNE_ON:
        raise ValueError(f"tune_on = {tune_on!r} must be one of {', '.join(TUNE_ON)}")
    unknown = [v for v in tune_companions if v not in COMPANIONS]
    if unknown:
        raise ValueError(f"tune companions {unknown} unknown; choose from "
                         f"{', '.join(COMPANIONS)}")
    tracking = tracking_scenario() if tracking is None else tracking
    damping = damping_scenario() if damping is None else damping
    events = damping.load_force.event_times()
    step_time = events[0] if events else DAMPING_LOAD_STEP_TIME
    built = {s.name: _build(s, nominal, sample_time, ads_gain) for s in specs}

    outcomes = []
    for spec in specs:
        c = built[spec.name]
        tuned = None
        if tune_budget > 0:
            realistic = None
            if tune_on == "realistic":
                realistic = realistic_rig(
                    tracking, sample_time, nominal=rig,
                    draws=DEFAULT_TUNE_DRAWS if tune_draws is None else tune_draws,
                    ranges=DEFAULT_RANGES if tune_ranges is None else tune_ranges,
                    effects=tune_effects,
                    companions=tuple((c[v], damping) for v in tune_companions),
                    cycle_penalty=tune_cycle_penalty)
            tuned = tune_gains(c["tracking"], spec.free_gains, budget=tune_budget,
                               scenario=tracking, rig=rig, criterion=tune_criterion,
                               realistic=realistic)
            c = {k: tuned.apply(v) for k, v in c.items()}
            built[spec.name] = c
        outcomes.append(ControllerOutcome(
            name=spec.name, label=spec.label,
            tracking=tracking_outcome(c["tracking"], tracking, rig, solver, compiled),
            without_ads=load_step_outcome(c["without_ads"], damping, rig, solver, compiled,
                                   step_time, settling_band),
            with_ads=load_step_outcome(c["with_ads"], damping, rig, solver, compiled, step_time,
                                settling_band),
            loop_decay_rate=_loop_decay_rate(c["tracking"], tracking, rig),
            tuning=tuned,
            design=design_outcome(spec.name, c["without_ads"], damping, step_time)))

    rows_mismatch = []
    if mismatch:
        for case, description in MISMATCH_CASES:
            other = mismatched_rig(case, rig)
            for spec in specs:
                c = built[spec.name]
                rows_mismatch.append(MismatchOutcome(
                    case, description, spec.name, spec.label,
                    tracking_outcome(c["tracking"], tracking, other, solver, compiled, keep=False),
                    load_step_outcome(c["with_ads"], damping, other, solver, compiled, step_time,
                               settling_band, keep=False)))

    settings = ExperimentSettings(
        solver=solver, sample_time=sample_time, ads_gain=ads_gain,
        settling_band=settling_band, tune_budget=tune_budget,
        tune_criterion=tune_criterion if tune_budget > 0 else None,
        tracking_description=tracking.description, damping_description=damping.description,
        rig=rig, nominal=nominal, controllers=tuple(s.name for s in specs),
        step_time=step_time, tune_on=tune_on if tune_budget > 0 else "perfect")
    return PaperExperiments(tuple(outcomes), comparison_rows(tuple(outcomes)),
                            tuple(rows_mismatch), settings)


def _build(spec: ControllerSpec, nominal: RigParameters, sample_time: float,
           ads_gain: float) -> dict[str, DiscreteController]:
    return {
        "tracking": spec.build(nominal, sample_time, "full_open"),
        "without_ads": spec.build(nominal, sample_time, "regulate", 0.0),
        "with_ads": spec.build(nominal, sample_time, "regulate", ads_gain),
    }


def comparison_rows(outcomes: tuple[ControllerOutcome, ...]) -> tuple[ComparisonRow, ...]:
    """The paper's three rows, ours computed, where the controllers they compare ran and
    their loops held (tracking: BSTDNDO vs SMC; damping: BSTDNDO with vs without ADS).

    Parameters
    ----------
    outcomes : tuple of ControllerOutcome
        The controllers' outcomes.

    Returns
    -------
    tuple of ComparisonRow
        Up to three rows: max tracking error (mm), oscillation duration (s) and max
        overshoot (mm); a row is left out when its runs gave no number.
    """
    paper = {p.metric: p for p in PAPER_RESULTS}
    by_name = {c.name: c for c in outcomes}

    def row(metric: str, labels: tuple[str, str], ours: tuple[float, float], scale: float,
            note: str = "") -> ComparisonRow:
        p = paper[metric]
        a, b = ours[0] * scale, ours[1] * scale
        change = relative_change(a, b) if b != 0.0 else math.inf
        return ComparisonRow(metric, p.unit, labels[0], labels[1], p.proposed, p.baseline,
                             p.change_percent, a, b, change, note)

    rows = []
    b, s = by_name.get("bstdndo"), by_name.get("smc")
    if b and s and b.tracking.metrics and s.tracking.metrics:
        rows.append(row("max tracking error", ("BSTDNDO", "SMC"),
                        (b.tracking.metrics.max_abs_error,
                         s.tracking.metrics.max_abs_error), 1e3))
    if b and b.with_ads.metrics and b.without_ads.metrics:
        on, off = b.with_ads.metrics, b.without_ads.metrics
        not_settled = [name for name, m in (("with ADS", on), ("without ADS", off))
                       if not m.settled]
        note = (f"not settled within the run: {', '.join(not_settled)} (duration is a "
                "lower bound)" if not_settled else f"band ±{on.band * 1e3:g} mm")
        rows.append(row("oscillation duration", ("with ADS", "without ADS"),
                        (on.oscillation_duration, off.oscillation_duration), 1.0, note))
        rows.append(row("max overshoot", ("with ADS", "without ADS"),
                        (on.max_overshoot, off.max_overshoot), 1e3))
    return tuple(rows)


def damping_controller(nominal: RigParameters = PAPER_RIG, ads_gain: float | None = None,
                       sample_time: float = 1e-3, **discretisation: int | str
                       ) -> DiscreteController:
    """The paper's damping-experiment controller (§5.3): BSTDNDO, p2 regulated, ADS on.

    The controller that ships (``smehs-sym codegen`` exports it), with K_a =
    :func:`~smehs_sym.paper.constants.default_ads_gain` unless ``ads_gain`` is given;
    ``discretisation`` (``td_substeps``, ``spool_model_substeps``) overrides the
    controller's defaults, e.g. for a cheaper step on a small target.

    Parameters
    ----------
    nominal : RigParameters
        The rig the controller is designed on.
    ads_gain : float or None
        K_a, Pa·s²/m; None: :func:`smehs_sym.paper.constants.default_ads_gain`.
    sample_time : float
        Controller sample time Ts, s.
    **discretisation
        Discretisation options of the controller (``td_substeps``,
        ``spool_model_substeps``: substeps per sample), overriding its defaults.

    Returns
    -------
    DiscreteController
        The BSTDNDO controller with valve 2 regulating p2.

    Raises
    ------
    ValueError
        If the controller's validator refuses a value (e.g. a sample time too long).
    """
    from smehs_sym.controllers.bstdndo import bstdndo_controller

    gain = default_ads_gain(nominal) if ads_gain is None else float(ads_gain)
    return bstdndo_controller(nominal, sample_time=sample_time, meter_out="regulate",
                              ads_gain=gain, **discretisation)
