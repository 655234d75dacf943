"""The coordinate-search tuner: exact budget, reproducibility, best = min of the table,
and the best gains reproduce their objective in a fresh run."""

from __future__ import annotations

import math

import pytest

from smehs_sym.metrics import tracking_metrics
from smehs_sym.scenarios import tracking_scenario
from smehs_sym.simulate import simulate
from smehs_sym.tuning import tune_gains, with_gains


@pytest.fixture(scope="module")
def short_tracking():
    return tracking_scenario(duration=1.0, frequency=1.0, amplitude=0.02)


def test_tuner_budget_best_and_reproducibility(pi_position_controller, short_tracking):
    # The search mechanics on the stand-in PI, on tracking error alone (criterion None):
    # the PI's loop is slow (|lambda| 0.996-0.999), so the admissibility criterion, which
    # is tested with the real controllers below, would reject most of its steps.
    c = pi_position_controller
    a = tune_gains(c, ("kp", "ki"), budget=7, scenario=short_tracking, criterion=None)
    b = tune_gains(c, ("kp", "ki"), budget=7, scenario=short_tracking, criterion=None)
    assert len(a.evaluations) == 7
    assert len({e.gains for e in a.evaluations}) == 7  # no point simulated twice
    assert a.evaluations == b.evaluations and a.best_gains == b.best_gains
    assert a.evaluations[0].gains == (20.0, 40.0)
    finite = [e.objective for e in a.evaluations if math.isfinite(e.objective)]
    assert a.best_objective == min(finite) <= a.initial_objective
    # The search order is documented: kp·2 first, then kp/2 if that did not help, ...
    assert a.evaluations[1].gains == (40.0, 40.0)
    # The tuned gains give the tabulated objective when simulated afresh (other solver).
    tuned = a.apply(c)
    fresh = tracking_metrics(simulate(tuned, short_tracking, solver="cvodes")).max_abs_error
    assert fresh == pytest.approx(a.best_objective, rel=1e-3)
    assert a.best_objective < 0.9 * a.initial_objective  # the PI has room to improve


def test_failed_runs_score_infinity(make_pi_position_controller, short_tracking):
    c = make_pi_position_controller(filter_gain=1500.0)  # λ·Ts = 1.5: stable at the start
    res = tune_gains(c, ("filter_gain",), budget=2, scenario=short_tracking)
    assert res.evaluations[1].gains == (3000.0,)  # λ·Ts = 3: observer update unstable
    assert res.evaluations[1].objective == math.inf
    assert "unstable" in res.evaluations[1].failure
    assert res.best_gains == (1500.0,)


def test_bad_tuner_input(pi_position_controller):
    c = pi_position_controller
    with pytest.raises(ValueError, match="has no parameter 'k9'"):
        tune_gains(c, ("k9",), budget=1)
    with pytest.raises(ValueError, match="budget = 0"):
        tune_gains(c, ("kp",), budget=0)
    with pytest.raises(ValueError, match="has no parameter"):
        with_gains(c, {"nope": 1.0})


def test_a_group_of_gains_moves_by_one_factor(pi_position_controller, short_tracking):
    res = tune_gains(pi_position_controller, (("kp", "ki"),), budget=3,
                     scenario=short_tracking, criterion=None)
    assert res.gain_names == ("kp", "ki")
    assert res.evaluations[1].gains == (40.0, 80.0)
    assert all(kp / ki == 0.5 for kp, ki in (e.gains for e in res.evaluations))
