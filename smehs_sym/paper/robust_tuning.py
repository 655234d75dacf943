"""Where the paper's controllers are tuned: the perfect rig, or the realistic one (issue 12).

:data:`TUNE_ON` names the two choices of ``smehs-sym experiments --tune-on`` and
``smehs-sym montecarlo --tune-on``:

* ``perfect`` — the tuner of :func:`~smehs_sym.loop.tuning.tune_gains` as it always
  was: the plant equals the controller's model, no noise;
* ``realistic`` — :func:`realistic_rig`: the nominal rig and ``draws − 1`` rigs drawn
  from the Monte-Carlo ranges (:func:`~smehs_sym.loop.monte_carlo.draw_rigs` with
  :data:`TUNING_SEED`, not a study's seed, so the tuner does not see the study's rigs),
  each with :class:`~smehs_sym.loop.rig_effects.RigEffects` seeded per draw, the same
  draws for every candidate and every controller; the companion run is the §5.3
  regulate loop without ADS (the same gains drive it in the study). ADS's own loop is
  not a companion: its gain is not tuned, and on the cascade it limit-cycles on most
  rigs whatever the tuned gains (docs/rig_effects.md).
"""

from __future__ import annotations

from smehs_sym.controllers.base import DiscreteController
from smehs_sym.loop.monte_carlo import DEFAULT_RANGES, ParameterRange, draw_rigs
from smehs_sym.loop.rig_effects import RigEffects
from smehs_sym.loop.scenarios import Scenario
from smehs_sym.loop.tuning import DEFAULT_ACTIVITY_WEIGHT, RealisticRig, TuningDraw
from smehs_sym.plant.params import PAPER_RIG, RigParameters

TUNE_ON = ("perfect", "realistic")
"""Where the tuner evaluates its candidates."""
DEFAULT_TUNE_DRAWS = 3
"""Rigs of the realistic objective: the nominal one and two drawn ones."""
TUNING_SEED = 1_200_012
"""Seed of the tuning draws (``draw_rigs``), apart from the studies' small seeds."""
COMPANIONS = ("without_ads", "with_ads")
"""The §5.3 runs that may be judged beside the tuning run (the same gains drive them)."""
DEFAULT_COMPANIONS = ("without_ads",)
"""The regulate loop without ADS: ADS's own gain is not tuned."""
DEFAULT_CYCLE_PENALTY = 1.0
"""m added to the objective per draw that limit-cycles (more than any tracking error of
the 0.2 m stroke, so a set without a cycle always wins). A penalty rather than a
rejection because the coordinate search moves only on an improvement: from a start that
limit-cycles on one draw whatever the neighbouring gains (the default SMC on a drawn
rig), rejection leaves every candidate at +inf and the start gains untuned, while the
penalty lets the search walk to sets without a cycle."""


def realistic_rig(tracking: Scenario, sample_time: float, *,
                  nominal: RigParameters = PAPER_RIG, draws: int = DEFAULT_TUNE_DRAWS,
                  ranges: tuple[ParameterRange, ...] = DEFAULT_RANGES,
                  effects: RigEffects | None = None,
                  companions: tuple[tuple[DiscreteController, Scenario], ...] = (),
                  activity_weight: float = DEFAULT_ACTIVITY_WEIGHT,
                  cycle_penalty: float | None = DEFAULT_CYCLE_PENALTY) -> RealisticRig:
    """The realistic objective of the paper's tuner (see the module docstring).

    Parameters
    ----------
    tracking : Scenario
        The tuned scenario (its start is moved to a pressure each drawn rig can hold,
        as the Monte-Carlo study does).
    sample_time : float
        Controller sample time, s.
    nominal : RigParameters
        Draw 0, and the centre of the ranges.
    draws : int
        Number of rigs (≥ 1).
    ranges : tuple of ParameterRange
        Where the further rigs come from.
    effects : RigEffects, optional
        The rig effects (default ``RigEffects()``), reseeded per draw.
    companions : tuple of (DiscreteController, Scenario)
        Further runs judged by their verdict (e.g. the §5.3 regulate loop).
    activity_weight : float
        w of the objective, m·s.
    cycle_penalty : float or None
        m added per limit-cycling draw (default :data:`DEFAULT_CYCLE_PENALTY`); None: a
        limit cycle on any draw rejects the set.

    Returns
    -------
    RealisticRig
    """
    from smehs_sym.paper.monte_carlo import tracking_start  # (it imports experiments)

    if isinstance(draws, bool) or not isinstance(draws, int) or draws < 1:
        raise ValueError(f"tune draws = {draws!r} must be a positive integer")
    effects = RigEffects() if effects is None else effects
    drawn = draw_rigs(draws, TUNING_SEED, ranges, nominal)
    out = []
    for d in drawn:
        rig = nominal if d.index == 0 else d.rig
        start = tracking_start(tracking, rig, sample_time)
        out.append(TuningDraw(
            rig, effects.with_seed(d.effects_seed),
            None if start.initial_p2 == tracking.initial_p2 else start.initial_p2,
            "nominal" if d.index == 0 else f"drawn {d.index}"))
    return RealisticRig(
        tuple(out), companions, activity_weight, cycle_penalty=cycle_penalty,
        description=(f"the nominal rig and {draws - 1} drawn from the Monte-Carlo ranges, "
                     f"seed {TUNING_SEED}"))
