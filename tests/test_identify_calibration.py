"""Calibration of the identification's intervals: coverage over seeded noise
realisations, and intervals that shrink as the data grow (the two slowest fits of the
identification tests; in a file of their own so that ``--dist loadfile`` can run them on
another worker than test_identify.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from identify_cases import FIT4, TRUE

from smehs_sym.identification.coverage import coverage_study
from smehs_sym.identification.excitation import ExcitationDesign, run_on, suggest_experiment
from smehs_sym.identification.fit import identify
from smehs_sym.identification.logs import log_from_simulation
from smehs_sym.plant.params import PAPER_RIG


def _z_scores(result, rig) -> np.ndarray:
    """(ln p̂ − ln p_true) / sd(ln p̂) of every fitted parameter."""
    return np.array([math.log(p.value / getattr(rig, p.name)) / p.relative_standard_error
                     for p in result.parameters])


@pytest.mark.slow
def test_the_intervals_cover_the_truth_at_their_nominal_rate_over_20_repeats() -> None:
    # 20 seeded noise realisations of one 0.3 s experiment, 4 parameters each. A
    # calibrated 95 % interval covers in 95 % of the 80 cases (76 expected; fewer than
    # 70 has probability 0.3 % if independent); the z-scores must have unit spread and
    # no bias. (All four covered at once is expected in 0.95^4 = 81 % of the repeats, so
    # "every parameter in >= 19 of 20 repeats" is not what 95 % intervals promise.)
    exp = suggest_experiment(FIT4, PAPER_RIG, ExcitationDesign(duration=0.3))
    study = coverage_study(exp, TRUE, PAPER_RIG, FIT4, 20)
    assert all(s in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
               for s in study.statuses), study.statuses
    z, covered = study.z_scores, study.covered_total
    # the reported intervals (Student-t) and |z| <= 1.96 agree at these sample sizes
    assert np.array_equal(study.covered, np.abs(z) <= 1.96)
    print(f"\ncoverage of the 95 % intervals over 20 repeats: {covered} of 80; per "
          f"parameter {dict(zip(FIT4, study.covered_per_parameter))} of 20; all four at "
          f"once in {study.all_covered} of 20; z mean "
          f"{np.round(z.mean(axis=0), 2).tolist()}, sd {np.round(z.std(axis=0), 2).tolist()}")
    assert covered >= 70, covered
    assert 0.75 < np.std(z) < 1.3, np.std(z, axis=0)
    assert np.all(np.abs(np.mean(z, axis=0)) < 0.7), np.mean(z, axis=0)


@pytest.mark.slow
def test_the_intervals_shrink_as_the_data_grow() -> None:
    widths = {}
    for duration in (1.0, 3.0):
        exp = suggest_experiment(FIT4, PAPER_RIG, ExcitationDesign(duration=duration))
        log = log_from_simulation(run_on(exp, TRUE, seed=5))
        result = identify([log], FIT4, PAPER_RIG)
        assert result.solver.success
        assert np.all(np.abs(_z_scores(result, TRUE)) < 3.5)
        widths[duration] = np.array([p.upper - p.lower for p in result.parameters])
    shrink = widths[1.0] / widths[3.0]
    print(f"\ninterval width 1 s / 3 s: {dict(zip(FIT4, np.round(shrink, 2).tolist()))}")
    assert np.all(shrink > 1.3), shrink  # sqrt(3) = 1.73 for stationary excitation
