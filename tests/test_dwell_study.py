"""The u1-dwell oracle: the injection hook off is the controller bit for bit, the study's
loop is simulate() bit for bit, the injected estimates are the truth (checked against
−F_L/m from the scenario, an independent route), and the bound it measures; the
generated block."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from smehs_sym.controllers.bstdndo import bstdndo_controller
from smehs_sym.controllers.injection import INJECTED_STATES, injected_estimates
from smehs_sym.loop.simulate import simulate
from smehs_sym.paper.dwell_study import DropFigures, DwellStudy, drop_figures, injected_loop
from smehs_sym.paper.scenarios import damping_scenario
from smehs_sym.plant.params import PAPER_RIG
from smehs_sym.presentation.dwell_table import BEGIN, END, dwell_markdown

ROOT = Path(__file__).resolve().parents[1]


def test_nothing_injected_builds_no_injected_state():
    """Outside the hook, or inside it with nothing to inject, a controller carries none of
    the held states (it is then the default controller, whose 200-step digest
    tests/test_overshoot_guard.py pins); an oracle that injects nothing must say so."""
    from smehs_sym.controllers.injection import injecting

    assert not injecting()
    with injected_estimates(velocity=False, load=False):
        assert not injecting()
        b = bstdndo_controller()
    with injected_estimates(velocity=True, load=False):
        assert injecting()
    assert not set(INJECTED_STATES) & set(b.state_names)
    assert b.state_names == bstdndo_controller().state_names


def test_injected_controller_adds_only_the_held_states():
    with injected_estimates():
        c = bstdndo_controller()
    with injected_estimates(velocity=False):
        only_load = bstdndo_controller()
    default = bstdndo_controller()
    assert set(c.state_names) - set(default.state_names) == set(INJECTED_STATES)
    assert set(only_load.state_names) - set(default.state_names) == {"injected_theta_i2"}


def test_the_study_loop_is_simulate_bit_for_bit():
    ours = injected_loop("none", duration=1.05)
    ref = simulate(bstdndo_controller(), damping_scenario(duration=1.05), solver="rk4")
    assert np.array_equal(ours.states, ref.states)
    assert np.array_equal(ours.commands, ref.commands)


def test_the_oracle_bound_of_the_default_law():
    """Given the true v and θ_i2 the controller reads exactly them (θ_i2 against −F_L/m
    of the scenario, by hand), and still u1 dwells beyond the 5 ms target: estimation
    alone cannot meet it. The truth shortens the first swing."""
    own = drop_figures(injected_loop("none", overshoot_guard=None), "own", "perfect")
    run = injected_loop("both", overshoot_guard=None)
    d = dict(zip(run.diagnostic_names, run.diagnostics.T))
    theta_by_hand = -run.load_force / PAPER_RIG.moving_mass
    assert np.max(np.abs(d["theta_i2"] - theta_by_hand)) < 1e-6 * 500.0
    assert np.array_equal(d["v_hat"], run.states[:-1, 1])
    oracle = drop_figures(run, "truth", "perfect")
    late = drop_figures(injected_loop("both", late=1, overshoot_guard=None), "late",
                        "perfect")
    for r in (oracle, late):
        assert r.u1_dwell >= 6e-3 - 1e-9  # the target is 5 ms; margin: a whole sample
        assert r.first_swing < own.first_swing - 0.5e-3


def test_bad_oracle_settings_are_refused_naming_the_field():
    with pytest.raises(ValueError, match="'truth'"):
        injected_loop("exact")
    with pytest.raises(ValueError, match="'late'"):
        injected_loop("both", late=-1)


def _row(label, setting, dwell, swing=8e-3):
    return DropFigures(label, setting, swing, 5.7e-3, 0.1, dwell, 2e-4, 0)


def test_the_block_says_what_the_oracle_rows_reach():
    oracle = (_row("BSTDNDO, its own estimates", "perfect rig", 8e-3),
              _row("BSTDNDO, given the true v and θ_i2", "perfect rig", 7e-3, 7e-3),
              _row("BSTDNDO + overshoot guard, its own estimates", "perfect rig", 3e-3))
    figures = (_row("BSTDNDO", "perfect rig", 8e-3), _row("cascade", "perfect rig", 0.0))
    text = dwell_markdown(DwellStudy(oracle, figures, 0, 0))
    assert text.startswith(BEGIN) and text.rstrip().endswith(END)
    assert "none of these rows reaches the 5 ms target" in text
    assert "guard and its own estimates the law dwells 3 ms" in text and "meets" in text
    assert "perfect rig: BSTDNDO dwells 8 ms" in text and "cascade 0 ms" in text
    reached = (oracle[0], _row("BSTDNDO, given the true v and θ_i2", "perfect rig", 4e-3))
    assert "1 of 2 of these rows reach" in dwell_markdown(DwellStudy(reached, figures, 0, 0))


def test_the_script_refuses_a_file_without_the_markers_before_computing(tmp_path):
    target = tmp_path / "x.md"
    target.write_text("no markers\n")
    run = subprocess.run([sys.executable, str(ROOT / "analysis" / "dwell.py"), "--write",
                          str(target)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and run.stderr.count("\n") == 1
    assert "--write" in run.stderr and target.read_text() == "no markers\n"


def test_aeration_time_counts_the_samples_below_the_air_release_pressure():
    """By hand on a recorded run: 7 samples of p2 pushed below the air-release pressure
    after the step count 7·Ts, one before it does not; and the guard's drop, which sends
    the cap side to the anti-cavitation floor, cavitates where the law without it does not
    (measured 6 ms against 0 on the perfect rig)."""
    import dataclasses

    from smehs_sym.controllers.bstdndo import OvershootGuard
    from smehs_sym.paper.experiment_metrics import aeration_time

    step = damping_scenario().load_force.event_times()[0]
    unguarded = simulate(bstdndo_controller(overshoot_guard=None), damping_scenario(),
                         solver="rk4", compiled=True)
    guarded = simulate(bstdndo_controller(overshoot_guard=OvershootGuard()),
                       damping_scenario(), solver="rk4", compiled=True)
    assert aeration_time(unguarded, step) == 0.0
    assert aeration_time(guarded, step) >= 2 * guarded.sample_time
    states = unguarded.states.copy()
    k = int(np.searchsorted(unguarded.time, step))
    states[k - 1, 3] = states[k + 10:k + 17, 3] = 0.5 * PAPER_RIG.air_release_pressure
    fake = dataclasses.replace(unguarded, states=states)
    assert aeration_time(fake, step) == pytest.approx(7 * unguarded.sample_time)


def test_an_oracle_on_another_velocity_estimator_is_refused():
    with injected_estimates(), pytest.raises(ValueError, match="velocity_estimator"):
        bstdndo_controller(velocity_estimator="eso")
