"""What the paper's experiments (:mod:`smehs_sym.paper.experiments`) return: one run's
outcome, each controller's tracking, damping and mismatch outcomes, the paper's
comparison rows and the settings of a study, as frozen dataclasses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from smehs_sym.controllers.design_response import DesignResponse
from smehs_sym.loop.edges import EdgeWarning
from smehs_sym.loop.metrics import CommandExcursion, LoadStepMetrics, TrackingMetrics
from smehs_sym.loop.oscillation import LoopVerdict
from smehs_sym.loop.plant_alone import FrozenValveResponse
from smehs_sym.loop.simulate import SimulationResult
from smehs_sym.loop.tuning import AdmissibilityCriterion, TuningResult
from smehs_sym.paper.controllers import CONTROLLERS
from smehs_sym.paper.scenarios import DAMPING_LOAD_STEP_TIME
from smehs_sym.plant.params import RigParameters

DEFAULT_CONTROLLERS: tuple[str, ...] = tuple(CONTROLLERS)
"""The controllers compared by default: BSTDNDO, SMC, cascade."""


@dataclass(frozen=True)
class RunOutcome:
    """One simulated run and its verdict.

    Attributes
    ----------
    result : SimulationResult or None
        The trajectory (None if the run failed, or if it was not kept).
    verdict : LoopVerdict or None
        Whether the loop still oscillated at the end (None if the run failed).
    failure : str
        Why the run failed ('' if it ran to the end).
    edges : tuple of EdgeWarning
        The physical limits the run reached (``SimulationResult.edge_warnings``: end
        stop, relief, cavitation, supply margin, a saturated command), kept when the
        trajectory is not.
    """

    result: SimulationResult | None
    verdict: LoopVerdict | None
    failure: str = ""
    edges: tuple[EdgeWarning, ...] = ()

    @property
    def status(self) -> str:
        """``"ok"``, ``"unstable"`` (still oscillating at the end) or ``"failed"``."""
        if self.failure:
            return "failed"
        return "ok" if self.verdict is not None and self.verdict.stable else "unstable"

    @property
    def reason(self) -> str:
        """What went wrong, '' for a good run."""
        return self.failure or (self.verdict.reason if self.verdict else "")


@dataclass(frozen=True)
class TrackingOutcome:
    """The tracking experiment of one controller (metrics only for a good run).

    Attributes
    ----------
    run : RunOutcome
        The run and its verdict.
    metrics : TrackingMetrics or None
        Max and RMS tracking error (m) and when; None unless the run is ``ok``.
    """

    run: RunOutcome
    metrics: TrackingMetrics | None


@dataclass(frozen=True)
class LoadStepOutcome:
    """The damping experiment of one controller.

    Attributes
    ----------
    run : RunOutcome
    metrics : LoadStepMetrics or None
        Overshoot and oscillation duration (None unless the run is good).
    plant_alone : FrozenValveResponse or None
        The same drop with the valves frozen at this run's pre-drop commands.
    u1_excursion : CommandExcursion or None
        How long u1 stayed beyond :data:`OVERSHOOT_LEVEL` the way the rod overshoots.
    aeration_time : float or None
        How long after the step either chamber was below the rig's air-release pressure
        (cavitating), s, counted on the samples (None without a trajectory).
    """

    run: RunOutcome
    metrics: LoadStepMetrics | None
    plant_alone: FrozenValveResponse | None
    u1_excursion: CommandExcursion | None
    aeration_time: float | None = None

    @property
    def overshoot_ratio(self) -> float:
        """Max overshoot over the plant-alone first swing (NaN if either is missing)."""
        if self.metrics is None or self.plant_alone is None:
            return math.nan
        return self.metrics.max_overshoot / self.plant_alone.first_swing


@dataclass(frozen=True)
class ControllerOutcome:
    """Both experiments of one controller.

    Attributes
    ----------
    name, label : str
    tracking : TrackingOutcome
    without_ads, with_ads : LoadStepOutcome
    loop_decay_rate : float
        Slowest mode of the tracking loop at its mid-stroke fixed point, 1/s (NaN if no
        fixed point was found).
    tuning : TuningResult or None
    design : DesignResponse or None
        What the controller's gains promise for the scenario's load change (the
        design's linear error dynamics, :func:`design_outcome`); None for a controller
        without a backstepping design.
    """

    name: str
    label: str
    tracking: TrackingOutcome
    without_ads: LoadStepOutcome
    with_ads: LoadStepOutcome
    loop_decay_rate: float
    tuning: TuningResult | None
    design: DesignResponse | None = None


@dataclass(frozen=True)
class MismatchOutcome:
    """One controller on a rig that differs from its model (trajectories not kept).

    Attributes
    ----------
    case : str
        The mismatch case's label (:data:`MISMATCH_CASES`).
    description : str
        What differs from the model.
    controller : str
        The controller's name.
    label : str
        Its label in tables.
    tracking : TrackingOutcome
        The tracking experiment on the mismatched rig.
    with_ads : LoadStepOutcome
        The damping experiment with ADS on the mismatched rig.
    """

    case: str
    description: str
    controller: str
    label: str
    tracking: TrackingOutcome
    with_ads: LoadStepOutcome


@dataclass(frozen=True)
class ComparisonRow:
    """One metric, the paper's numbers and ours side by side (ours are computed).

    Attributes
    ----------
    metric : str
        The paper's metric (:data:`smehs_sym.paper.constants.PAPER_RESULTS`).
    unit : str
        Unit of the four values, as the paper prints it (mm or s).
    proposed_label, baseline_label : str
        What the two sides are (``BSTDNDO``/``SMC``, ``with ADS``/``without ADS``).
    paper_proposed, paper_baseline : float
        The paper's numbers, in ``unit``.
    paper_change_percent : float
        The change the paper prints, %.
    ours_proposed, ours_baseline : float
        Ours, computed, in ``unit``.
    ours_change_percent : float
        Our change of the proposed side against the baseline, % (inf for a zero
        baseline).
    note : str
        The settling band, or which run did not settle.
    """

    metric: str
    unit: str
    proposed_label: str
    baseline_label: str
    paper_proposed: float
    paper_baseline: float
    paper_change_percent: float
    ours_proposed: float
    ours_baseline: float
    ours_change_percent: float
    note: str = ""


@dataclass(frozen=True)
class ExperimentSettings:
    """How the experiments were run.

    Attributes
    ----------
    solver : str
        Plant integrator of the reported runs.
    sample_time : float
        Controller sample time Ts, s.
    ads_gain : float
        K_a of the runs with ADS, Pa·s²/m.
    settling_band : float
        Band of the oscillation-duration metric, m.
    tune_budget : int
        Tuner evaluations per controller (0: default gains).
    tune_criterion : AdmissibilityCriterion or None
        Which gain sets the tuner could pick.
    tracking_description, damping_description : str
        What the two scenarios do.
    rig : RigParameters
        The simulated plant.
    nominal : RigParameters
        The controllers' model.
    controllers : tuple of str
        Names of the controllers compared.
    step_time : float
        Time of the damping experiment's load step, s.
    tune_on : str
        Where the tuner evaluated: ``"perfect"`` (the rig as it is) or ``"realistic"``.
    """

    solver: str
    sample_time: float
    ads_gain: float
    settling_band: float
    tune_budget: int
    tune_criterion: AdmissibilityCriterion | None
    tracking_description: str
    damping_description: str
    rig: RigParameters
    nominal: RigParameters
    controllers: tuple[str, ...] = DEFAULT_CONTROLLERS
    step_time: float = DAMPING_LOAD_STEP_TIME
    tune_on: str = "perfect"


@dataclass(frozen=True)
class PaperExperiments:
    """Both experiments for every controller, the comparison with the paper, the
    mismatch rows and the tuning record.

    Attributes
    ----------
    controllers : tuple of ControllerOutcome
        Both experiments per controller.
    rows : tuple of ComparisonRow
        The paper's rows with ours (:func:`comparison_rows`).
    mismatch : tuple of MismatchOutcome
        The runs on mismatched rigs (empty unless asked for).
    settings : ExperimentSettings
        How the experiments were run.
    """

    controllers: tuple[ControllerOutcome, ...]
    rows: tuple[ComparisonRow, ...]
    mismatch: tuple[MismatchOutcome, ...]
    settings: ExperimentSettings

    def outcome(self, name: str) -> ControllerOutcome:
        """The outcome of controller ``name``.

        Parameters
        ----------
        name : str
            A controller name, e.g. ``"bstdndo"``.

        Returns
        -------
        ControllerOutcome
            Its outcome.

        Raises
        ------
        KeyError
            If the controller was not run.
        """
        for c in self.controllers:
            if c.name == name:
                return c
        raise KeyError(f"no controller {name!r} in this comparison; ran "
                       f"{[c.name for c in self.controllers]}")

    def edge_warnings(self) -> tuple[tuple[str, str, EdgeWarning], ...]:
        """Every physical limit a reported run reached.

        Returns
        -------
        tuple of (str, str, EdgeWarning)
            (controller label, experiment, warning) for every warning of the
            tracking, without-ADS and with-ADS runs of every controller.
        """
        return tuple((c.label, experiment, w) for c in self.controllers
                     for experiment, run in (("tracking", c.tracking.run),
                                             ("without ADS", c.without_ads.run),
                                             ("with ADS", c.with_ads.run))
                     for w in run.edges)

    @property
    def tuning(self) -> tuple[TuningResult, ...]:
        """The tuning records of the controllers that were tuned."""
        return tuple(c.tuning for c in self.controllers if c.tuning is not None)
