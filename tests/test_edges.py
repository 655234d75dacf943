"""Diagnostics of silent physics at the rig's edges (issue 17, item 8).

The controller's fault flag watches its measurements, not the plant's limits: these runs
end with the flag off while the plant sits at a limit, and ``result.edge_warnings``
says so. The paper's damping run with the law without the overshoot guard stays inside
every limit (no false alarm); with the guard (the default) it reports the cap side's
cavitation after the drop, which is what happens (docs/controllers.md, u1 dwell).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from smehs_sym.loop.edges import longest_run
from smehs_sym.loop.scenarios import PiecewiseConstant
from smehs_sym.loop.simulate import simulate
from smehs_sym.paper.experiments import damping_controller
from smehs_sym.paper.scenarios import damping_scenario
from smehs_sym.plant.params import PAPER_RIG


@pytest.fixture(scope="module")
def controller():
    # the law without the guard: its paper run stays above the air-release pressure
    return damping_controller(PAPER_RIG, overshoot_guard=None)


@pytest.fixture(scope="module")
def paper_run(controller):
    return simulate(controller, damping_scenario(), PAPER_RIG, solver="rk4")


def _kinds(result) -> list[str]:
    return [w.kind for w in result.edge_warnings]


def test_the_paper_run_raises_no_edge_warning(paper_run) -> None:
    assert paper_run.edge_warnings == ()
    assert paper_run.signal("fault").max() == 0.0


def test_the_guarded_paper_run_reports_its_cavitation() -> None:
    run = simulate(damping_controller(PAPER_RIG), damping_scenario(), PAPER_RIG,
                   solver="rk4")
    assert _kinds(run) == ["cavitation"]
    warning = run.edge_warnings[0]
    assert warning.signal == "p1" and 1.0 < warning.time < 1.02
    assert warning.extreme < PAPER_RIG.air_release_pressure


def test_a_load_near_the_supply_limit_is_reported(controller) -> None:
    heavy = dataclasses.replace(damping_scenario(),
                                load_force=PiecewiseConstant((0.0, 1.0), (59e3, 0.0)))
    run = simulate(controller, heavy, PAPER_RIG, solver="rk4")
    assert run.signal("fault").max() == 0.0  # the controller sees nothing wrong
    (warning,) = [w for w in run.edge_warnings if w.kind == "supply_margin"]
    assert warning.signal == "p1" and warning.extreme > 0.95 * PAPER_RIG.supply_pressure
    assert "supply-limited" in warning.message


def test_a_reference_at_the_stroke_end_reports_the_cavitating_release(controller) -> None:
    low = damping_scenario(start=1e-4, slope=0.0)  # x_d = 0.1 mm
    run = simulate(controller, low, PAPER_RIG, solver="rk4")
    assert run.signal("fault").max() == 0.0
    assert "cavitation" in _kinds(run)


def test_end_stop_and_relief_are_found_in_the_states(paper_run) -> None:
    states = paper_run.states.copy()
    states[100:110, 0] = -6e-4  # 0.6 mm into the retracted end stop
    states[100:110, 2] = PAPER_RIG.relief_pressure  # p1 at relief
    edited = dataclasses.replace(paper_run, states=states)
    warnings = {w.kind: w for w in edited.edge_warnings}
    assert set(warnings) == {"end_stop", "relief"}
    assert warnings["end_stop"].extreme == pytest.approx(6e-4)
    assert warnings["end_stop"].time == pytest.approx(paper_run.time[100])
    assert "0.6 mm into the retracted end stop" in warnings["end_stop"].message


def test_a_command_held_at_its_limit_is_reported(paper_run) -> None:
    commands = paper_run.commands.copy()
    commands[200:260, 0] = 1.0
    (warning,) = dataclasses.replace(paper_run, commands=commands).edge_warnings
    assert warning.kind == "saturation" and warning.signal == "u1" and warning.extreme == 60


def test_the_first_command_continues_the_operating_point(paper_run) -> None:
    # The controller starts from the plant's steady spool, not from u1 = 0.
    x_v1 = paper_run.signal("x_v1")[0]
    assert x_v1 > 0.01
    assert paper_run.commands[0, 0] == pytest.approx(x_v1, rel=1e-6)
    assert np.all(np.abs(paper_run.commands[:5, 0] - x_v1) < 1e-6)


def test_a_run_outcome_keeps_the_warnings_without_the_trajectory(controller) -> None:
    from smehs_sym.paper.experiments import run_outcome

    heavy = dataclasses.replace(damping_scenario(),
                                load_force=PiecewiseConstant((0.0, 1.0), (59e3, 0.0)))
    run = run_outcome(controller, heavy, PAPER_RIG, "rk4", False, keep=False)
    assert run.result is None and [w.kind for w in run.edges] == ["supply_margin"]


def test_a_command_held_open_by_design_is_not_a_saturation(paper_run) -> None:
    commands = paper_run.commands.copy()
    commands[:, 1] = -1.0  # valve 2 fully open on every sample (the tracking experiment)
    assert dataclasses.replace(paper_run, commands=commands).edge_warnings == ()


def _longest_run_by_scan(held) -> tuple[int, int]:
    """The scan edge_warnings used before (an independent transcription)."""
    run, longest, start, best_start = 0, 0, 0, 0
    for k, h in enumerate(held):
        run = run + 1 if h else 0
        if run == 1:
            start = k
        if run > longest:
            longest, best_start = run, start
    return longest, best_start


def test_longest_run_is_the_scan_s() -> None:
    rng = np.random.default_rng(3)
    cases = [np.zeros(0, bool), np.zeros(5, bool), np.ones(7, bool),
             np.array([1, 1, 0, 1, 1, 0, 1], bool), np.array([0, 1, 1, 1, 0, 1, 1, 1], bool)]
    cases += [rng.random(int(rng.integers(1, 200))) < q for q in (0.3, 0.7, 0.95)
              for _ in range(30)]
    for held in cases:
        assert longest_run(held) == _longest_run_by_scan(held)
