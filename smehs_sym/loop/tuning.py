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
  :func:`~smehs_sym.loop.metrics.loop_verdict` over the hold is unstable ("limit cycle":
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
from dataclasses import dataclass, replace

import numpy as np

from smehs_sym.controllers.base import DiscreteController
from smehs_sym.loop.loop_check import sampled_loop_eigenvalues
from smehs_sym.loop.metrics import loop_verdict, tail_oscillation, tracking_metrics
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
from smehs_sym.plant.operating_point import OperatingPoint, solve_operating_point
from smehs_sym.plant.params import PAPER_RIG, RigParameters

DEFAULT_BUDGET = 24
"""Objective evaluations per controller when nothing else is asked for."""
DEFAULT_INITIAL_FACTOR = 2.0
"""First multiplicative step s of the coordinate search."""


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
        """One sentence stating the objective and the rejections with their numbers."""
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
        """One sentence stating the criterion with its numbers."""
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
        :data:`REJECTION_KINDS`, and ``"rejected"``: the sets rejected at all."""
        kinds = REJECTION_KINDS if self.realistic is None else REALISTIC_REJECTION_KINDS
        counts = {kind: sum(kind in e.rejected_by for e in self.evaluations)
                  for kind in kinds}
        counts["rejected"] = sum(not e.admissible for e in self.evaluations)
        return counts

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
    at their values at the end of ``scenario`` (identical to it up to its duration)."""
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
    ``controller.reference_names`` order with x_d there, load force N)."""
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


def tracking_objective(controller: DiscreteController, scenario: Scenario,
                       rig: RigParameters, substeps: int, compiled: bool
                       ) -> tuple[float, str]:
    """Max tracking error of one fast run (m), or (+inf, reason) if the run fails."""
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
        point, reference, load = (mid_stroke_point(scenario, controller, rig)
                                  if linearisation is None else linearisation)
        try:
            modes = sampled_loop_eigenvalues(controller, point, rig, reference, load)
            # the loop's own modes: not the reference filter's, not a zero-gain integral's
            radius = float(np.abs(modes.loop_eigenvalues[0]))
        except (ValueError, np.linalg.LinAlgError):
            rejected.append("no fixed point")
            reasons.append(f"no fixed point of the sampled loop near x_L = "
                           f"{point.state[0] * 1e3:.4g} mm")
        else:
            if not radius < criterion.max_spectral_radius:
                rejected.append("locally unstable")
                reasons.append(f"|lambda| = {radius:.4f} >= "
                               f"{criterion.max_spectral_radius:g} at mid-stroke")
    objective = math.inf if rejected else error
    return TuningEvaluation(gains, objective, "; ".join(reasons), tracking_error=error,
                            spectral_radius=radius,
                            tail_pressure_swing=tail.pressure_swing,
                            tail_command_swing=tail.command_swing,
                            rejected_by=tuple(rejected))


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
