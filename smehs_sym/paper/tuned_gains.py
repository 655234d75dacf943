"""Gains for a Monte-Carlo study: every controller tuned on the nominal rig, on the
perfect rig (as ``smehs-sym experiments`` tunes) or on the realistic one (the study's
rig effects on drawn rigs; :mod:`smehs_sym.paper.robust_tuning`)."""

from __future__ import annotations

from smehs_sym.paper.experiments import run_paper_experiments
from smehs_sym.paper.monte_carlo import MonteCarloSettings, parameters_from_experiments
from smehs_sym.paper.robust_tuning import (
    DEFAULT_COMPANIONS,
    DEFAULT_CYCLE_PENALTY,
    DEFAULT_TUNE_DRAWS,
)


def tuned_parameters(settings: MonteCarloSettings, budget: int, tune_on: str = "perfect",
                     draws: int = DEFAULT_TUNE_DRAWS,
                     cycle_penalty: float | None = DEFAULT_CYCLE_PENALTY,
                     companions: tuple[str, ...] = DEFAULT_COMPANIONS) -> dict:
    """Every controller tuned on the nominal rig, on the perfect rig as ``smehs-sym
    experiments`` does or on the realistic one (``settings.effects`` on ``draws`` rigs
    from ``settings.ranges``); its parameter vectors for the study.

    Parameters
    ----------
    settings : MonteCarloSettings
        The study (nominal rig, controllers, sample time, effects, ranges).
    budget : int
        Tuner evaluations per controller.
    tune_on : {"perfect", "realistic"}
        Where the tuner evaluates.
    draws : int
        Rigs of the realistic objective.
    cycle_penalty : float or None
        Realistic objective: m per limit-cycling draw (None: such a set is rejected).
    companions : tuple of str
        Realistic objective: the §5.3 variants judged beside the tracking run.

    Returns
    -------
    dict
        ``{controller: {variant: pc}}``.
    """
    data = run_paper_experiments(settings.nominal, controllers=settings.controllers,
                                 solver="rk4", compiled=True, tune_budget=budget,
                                 mismatch=False, sample_time=settings.sample_time,
                                 tune_on=tune_on, tune_draws=draws,
                                 tune_effects=settings.effects,
                                 tune_ranges=settings.ranges,
                                 tune_cycle_penalty=cycle_penalty,
                                 tune_companions=companions)
    return parameters_from_experiments(data)
