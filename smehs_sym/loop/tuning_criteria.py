"""What the tuner (:mod:`smehs_sym.loop.tuning`) judges a gain set by and what it records:
the admissibility criterion and the realistic rig with their documented defaults, the
command-activity measure, and the evaluation and result records.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from smehs_sym.controllers.base import DiscreteController
from smehs_sym.loop.rig_effects import RigEffects
from smehs_sym.loop.scenarios import Scenario
from smehs_sym.loop.simulate import SimulationResult
from smehs_sym.plant.params import RigParameters

DEFAULT_MAX_SPECTRAL_RADIUS = 0.998
"""Largest admissible |λ| of the sampled loop at Ts = 1 ms: the worst mode's envelope
decays at least at −ln(0.998)/Ts = 2 1/s (the untuned defaults: 0.993)."""
DEFAULT_HOLD = 1.0
"""Seconds the references are held after the scenario before the tail is judged, s."""
DEFAULT_TAIL = 0.5
"""The last part of the hold over which the swings are measured, s."""
DEFAULT_MAX_PRESSURE_SWING = 0.02e6
"""Largest admissible peak-to-peak of p1, p2 in the tail, Pa (the admissible sets of the
default comparison: ≤ 7 kPa; the limit-cycling SMC at λ = 170 1/s: 0.11 MPa)."""
DEFAULT_MAX_COMMAND_SWING = 0.01
"""Largest admissible peak-to-peak of u1, u2 in the tail (the admissible sets of the
default comparison: ≤ 0.006; the limit-cycling SMC: 0.03)."""

REJECTION_KINDS = ("run failed", "sustained oscillation", "locally unstable",
                   "no fixed point")
"""Why a gain set can score +inf on the perfect rig, in the order the checks run."""
REALISTIC_REJECTION_KINDS = ("run failed", "limit cycle", "chattering", "locally unstable",
                             "no fixed point")
"""Why a gain set can score +inf on the realistic rig (:class:`RealisticRig`)."""
DEFAULT_ACTIVITY_WEIGHT = 1e-5
"""w of the realistic objective, m·s: 0.01 mm of tracking error per 1/s of command
activity (an exchange rate, not a measurement: on the nominal realistic rig the default
BSTDNDO's tracking commands vary by a few tens of 1/s, a limit-cycling one by hundreds,
so the term matters between sets of similar error and never hides a large one)."""


def command_activity(result: SimulationResult, end: float | None = None) -> float:
    """Total variation of the commands per second: ``Σ_k (|Δu1_k| + |Δu2_k|) / T`` over
    the samples up to ``end`` (default: the whole run), 1/s.

    Parameters
    ----------
    result : SimulationResult
        The run.
    end : float, optional
        Last sample time counted, s.

    Returns
    -------
    float
        1/s (normalised command per second); a valve that is held still scores 0.
    """
    t = result.time[:-1]
    end = float(t[-1]) if end is None else float(end)
    keep = t <= end + 1e-12
    u = np.stack([result.signal("u1")[keep], result.signal("u2")[keep]])
    if u.shape[1] < 2:
        return 0.0
    span = float(t[keep][-1] - t[keep][0])
    return float(np.abs(np.diff(u, axis=1)).sum() / span) if span > 0.0 else 0.0


@dataclass(frozen=True)
class TuningDraw:
    """One rig of the realistic objective.

    Attributes
    ----------
    rig : RigParameters
        The simulated plant of this draw.
    effects : RigEffects
        Its sensor, valve and load effects, seeded (the same for every candidate).
    initial_p2 : float or None
        Start pressure of the tuned scenario on this rig, Pa (None: the scenario's), e.g.
        where a leakier valve cannot hold the scenario's standstill.
    label : str
        How reports name the draw.
    """

    rig: RigParameters
    effects: RigEffects
    initial_p2: float | None = None
    label: str = ""


@dataclass(frozen=True)
class RealisticRig:
    """The realistic objective of :func:`tune_gains` (see the module docstring).

    Attributes
    ----------
    draws : tuple[TuningDraw, ...]
        The rigs and their seeded effects, at least one.
    companions : tuple[tuple[DiscreteController, Scenario], ...]
        Further runs judged by their verdict only: each controller gets the candidate's
        gains (by name) and runs its scenario on every draw.
    activity_weight : float
        w, m·s (≥ 0).
    reject_chattering : bool
        Whether a chattering verdict rejects a set (default False: only limit cycles do;
        chattering is penalised through the activity and counted).
    cycle_penalty : float or None
        None (default): a limit cycle on any draw rejects the set. A length, m: each
        draw that limit-cycles adds it to the objective instead (so a controller that
        limit-cycles on some draw whatever its gains is still tuned on the others; 1 m
        outweighs any tracking error of the 0.2 m stroke).
    description : str
        One phrase saying where the draws come from, for reports.
    """

    draws: tuple[TuningDraw, ...]
    companions: tuple[tuple[DiscreteController, Scenario], ...] = ()
    activity_weight: float = DEFAULT_ACTIVITY_WEIGHT
    reject_chattering: bool = False
    description: str = ""
    cycle_penalty: float | None = None

    def __post_init__(self) -> None:
        if not self.draws:
            raise ValueError("RealisticRig.draws is empty: give at least one rig")
        w = self.activity_weight
        if not (isinstance(w, (int, float)) and math.isfinite(w) and w >= 0.0):
            raise ValueError(f"activity_weight = {w!r} m*s must be finite and >= 0")
        c = self.cycle_penalty
        if c is not None and not (isinstance(c, (int, float)) and math.isfinite(c)
                                  and c > 0.0):
            raise ValueError(f"cycle_penalty = {c!r} m must be positive and finite (or "
                             "None: reject)")

    def describe(self) -> str:
        """One sentence stating the objective and the rejections with their numbers.

        Returns
        -------
        str
            The sentence (weights in m·s, penalties in m).
        """
        where = f" ({self.description})" if self.description else ""
        extra = "".join(f"; {c.name} on {sc.name}" for c, sc in self.companions)
        reject = "a limit cycle or chattering" if self.reject_chattering else "a limit cycle"
        verb = ("rejected on" if self.cycle_penalty is None else
                f"{self.cycle_penalty:g} m added per draw with")
        return (f"on the realistic rig: {len(self.draws)} draw(s){where} with their rig "
                f"effects, the same for every candidate; objective max over the draws of "
                f"the max tracking error + {self.activity_weight:g} m*s x command activity "
                f"(1/s, largest of the draw's runs); {verb} {reject} by the loop "
                f"verdict on any draw (runs: the tuned scenario with its hold{extra})")


@dataclass(frozen=True)
class AdmissibilityCriterion:
    """When a gain set counts as one an engineer would accept (see the module docstring).

    Attributes
    ----------
    max_spectral_radius : float or None
        Largest admissible |λ| of the sampled loop at its mid-stroke fixed point; None
        skips the eigenvalue check (time-domain criterion only).
    hold : float
        References held for this long after the scenario, s.
    tail : float
        Swings are measured over the last ``tail`` seconds of the hold, s.
    max_pressure_swing : float
        Largest admissible peak-to-peak of p1 and p2 in the tail, Pa.
    max_command_swing : float
        Largest admissible peak-to-peak of u1 and u2 in the tail.
    """

    max_spectral_radius: float | None = DEFAULT_MAX_SPECTRAL_RADIUS
    hold: float = DEFAULT_HOLD
    tail: float = DEFAULT_TAIL
    max_pressure_swing: float = DEFAULT_MAX_PRESSURE_SWING
    max_command_swing: float = DEFAULT_MAX_COMMAND_SWING

    def __post_init__(self) -> None:
        rho = self.max_spectral_radius
        if rho is not None and not (math.isfinite(rho) and 0.0 < rho <= 1.0):
            raise ValueError(f"max_spectral_radius = {rho!r} must be in (0, 1] (or None)")
        for name, unit in (("hold", "s"), ("tail", "s"), ("max_pressure_swing", "Pa"),
                           ("max_command_swing", "(normalised command)")):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r} {unit} must be positive and finite")
        if self.tail > self.hold:
            raise ValueError(f"tail = {self.tail!r} s must not exceed hold = {self.hold!r} s")

    def describe(self) -> str:
        """One sentence stating the criterion with its numbers.

        Returns
        -------
        str
            The sentence (hold and tail in s, pressure swing in MPa).
        """
        time_domain = (
            f"after the scenario the references are held for {self.hold:g} s and over the "
            f"last {self.tail:g} s the peak-to-peak of p1, p2 must stay below "
            f"{self.max_pressure_swing / 1e6:g} MPa and of u1, u2 below "
            f"{self.max_command_swing:g}")
        if self.max_spectral_radius is None:
            return f"admissible if {time_domain} (time-domain check only)"
        return (f"admissible if {time_domain}, and the sampled loop at its mid-stroke "
                f"fixed point has |lambda| < {self.max_spectral_radius:g}")


DEFAULT_CRITERION = AdmissibilityCriterion()
"""The criterion with its documented defaults (used when none is given)."""


@dataclass(frozen=True)
class TuningEvaluation:
    """One evaluated gain set.

    Attributes
    ----------
    gains : tuple[float, ...]
        In ``TuningResult.gain_names`` order.
    objective : float
        The max tracking error, m; +inf if the run failed or the set is inadmissible.
    failure : str
        Why it scores +inf ('' if it does not).
    tracking_error : float
        Max tracking error of the run, m, also for an inadmissible set (+inf if the run
        failed).
    spectral_radius : float
        |λ| of the sampled loop at its fixed point (NaN if not evaluated or no fixed
        point was found).
    tail_pressure_swing, tail_command_swing : float
        Peak-to-peak in the tail (Pa; normalised), NaN if not evaluated.
    rejected_by : tuple[str, ...]
        The checks it failed, from :data:`REJECTION_KINDS` (empty: admissible).
    command_activity : float
        On the realistic rig: the largest command activity over the draws evaluated, 1/s
        (NaN on the perfect rig).
    draws_evaluated : int
        On the realistic rig: how many draws were run before a rejection stopped the
        evaluation (0 on the perfect rig).
    chattering : int
        On the realistic rig: how many of its runs the verdict called chattering.
    limit_cycles : int
        On the realistic rig with :attr:`RealisticRig.cycle_penalty`: how many draws
        limit-cycled (penalised in ``objective``; ``failure`` gives their reasons).
    """

    gains: tuple[float, ...]
    objective: float
    failure: str = ""
    tracking_error: float = math.nan
    spectral_radius: float = math.nan
    tail_pressure_swing: float = math.nan
    tail_command_swing: float = math.nan
    rejected_by: tuple[str, ...] = ()
    command_activity: float = math.nan
    draws_evaluated: int = 0
    chattering: int = 0
    limit_cycles: int = 0

    @property
    def admissible(self) -> bool:
        """Whether the set scored a finite objective."""
        return math.isfinite(self.objective)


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
    criterion : AdmissibilityCriterion or None
        The admissibility criterion applied (None: tracking error only).
    realistic : RealisticRig or None
        The realistic objective, if the set was tuned on it (None: the perfect rig).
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
    criterion: AdmissibilityCriterion | None = None
    realistic: RealisticRig | None = None

    @property
    def found_admissible(self) -> bool:
        """Whether any evaluated set was admissible (else the start gains are kept)."""
        return math.isfinite(self.best_objective)

    def rejection_counts(self) -> dict[str, int]:
        """How many evaluated sets each check rejected (a set may fail several), by
        :data:`REJECTION_KINDS`, and ``"rejected"``: the sets rejected at all.

        Returns
        -------
        dict[str, int]
            Number of gain sets by rejection kind, and ``"rejected"``.
        """
        kinds = REJECTION_KINDS if self.realistic is None else REALISTIC_REJECTION_KINDS
        counts = {kind: sum(kind in e.rejected_by for e in self.evaluations)
                  for kind in kinds}
        counts["rejected"] = sum(not e.admissible for e in self.evaluations)
        return counts

    def best_gain_dict(self) -> dict[str, float]:
        """Best gains by name.

        Returns
        -------
        dict[str, float]
            Each tuned gain (in its own unit) by its ``pc`` name.
        """
        return dict(zip(self.gain_names, self.best_gains))

    def apply(self, controller: DiscreteController) -> DiscreteController:
        """``controller`` with the best gains put into its parameter vector.

        Parameters
        ----------
        controller : DiscreteController
            The controller that was tuned (it has the gains' names in ``pc``).

        Returns
        -------
        DiscreteController
            The same Functions with the best gains.

        Raises
        ------
        ValueError
            If the controller has no parameter of one of the gains' names.
        """
        return with_gains(controller, self.best_gain_dict())


def with_gains(controller: DiscreteController, gains: dict[str, float]) -> DiscreteController:
    """The same controller Functions with some entries of ``pc`` replaced by name.

    Parameters
    ----------
    controller : DiscreteController
        The controller.
    gains : dict[str, float]
        New values by ``pc`` name, each in that parameter's unit.

    Returns
    -------
    DiscreteController
        The controller with the new parameter vector.

    Raises
    ------
    ValueError
        If a name is not one of the controller's parameters.
    """
    pc = np.array(controller.parameters, dtype=float)
    for name, value in gains.items():
        if name not in controller.parameter_names:
            raise ValueError(f"{controller.name} has no parameter {name!r}; parameters: "
                             f"{controller.parameter_names}")
        pc[controller.parameter_names.index(name)] = float(value)
    return controller.with_parameters(pc)
