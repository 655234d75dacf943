"""simulate(fold=True): the controller's and the rig's numbers folded into the compiled
horizon as constants give the same numbers as the Functions with parameter inputs."""

from __future__ import annotations

import numpy as np
import pytest

from smehs_sym.loop.folded import folded_step
from smehs_sym.loop.plant_step import (
    STATE_SCALE,
    rk4_adaptive_step_function,
    rk4_step_function,
)
from smehs_sym.loop.simulate import simulate
from smehs_sym.paper.experiments import damping_controller
from smehs_sym.paper.scenarios import damping_scenario
from smehs_sym.plant.operating_point import solve_operating_point
from smehs_sym.plant.params import PAPER_RIG


@pytest.fixture(scope="module")
def controller():
    return damping_controller(PAPER_RIG)


def test_folded_step_equals_the_step(controller):
    """Route 1 against route 2: the step with pc as an input and with pc folded in, at
    states around the start and perturbed (to rounding)."""
    step, pc = controller.step, controller.parameters
    folded = folded_step(step, pc)
    assert folded.n_instructions() < step.n_instructions()
    rng = np.random.default_rng(3)
    op = solve_operating_point(0.1, 0.0, 5e4, 1.0e6, PAPER_RIG)
    y0 = np.array([op.state[0], op.state[2], op.state[3]])
    r0 = np.array([0.1, 1.0e6])
    xc0 = np.array(controller.init(y0, r0, pc)).ravel()
    for _ in range(5):
        xc = xc0 * (1 + 0.05 * rng.standard_normal(xc0.size))
        y = y0 * (1 + 0.05 * rng.standard_normal(3))
        a = [np.array(v).ravel() for v in step(xc, y, r0, pc)]
        b = [np.array(v).ravel() for v in folded(xc, y, r0, np.zeros(pc.size))]
        for u, v in zip(a, b):
            assert np.allclose(u, v, rtol=1e-12, atol=1e-12 * max(np.max(np.abs(u)), 1.0))
    with pytest.raises(ValueError, match="parameter values"):
        folded_step(step, pc[:-1])


@pytest.mark.parametrize("form", ["exact", "polynomial"])
def test_folded_adaptive_plant_step_equals_the_plant_step(form):
    """The adaptive RK4 step with the rig folded in: the same x_next, substeps and RHS
    evaluations as with p as an input, at rest and through a drop-like transient."""
    pv = PAPER_RIG.to_vector()
    plain = rk4_adaptive_step_function(1e-3, form=form)
    folded = rk4_adaptive_step_function(1e-3, form=form, rig=tuple(map(float, pv)))
    op = solve_operating_point(0.1, 0.0, 5e4, 1.0e6, PAPER_RIG)
    for u in ([0.1, -0.1, 5e4, 0, 0, 0], [1.0, -1.0, 0.0, 0, 0, 0]):
        a = [np.array(v).ravel() for v in plain(op.state, u, pv)]
        b = [np.array(v).ravel() for v in folded(op.state, u, pv)]
        assert np.max(np.abs(a[0] - b[0]) / STATE_SCALE) < 1e-12
        for x, y in zip(a[1:], b[1:]):
            assert np.array_equal(x, y)


def test_folded_fixed_step_rk4_equals_the_plant_step():
    pv = PAPER_RIG.to_vector()
    plain = rk4_step_function(1e-3, 4)
    folded = rk4_step_function(1e-3, 4, rig=tuple(map(float, pv)))
    op = solve_operating_point(0.1, 0.0, 5e4, 1.0e6, PAPER_RIG)
    u = [0.3, -0.2, 5e4, 0, 0, 0]
    a, b = (np.array(f(op.state, u, pv)).ravel() for f in (plain, folded))
    assert np.max(np.abs(a - b) / STATE_SCALE) < 1e-12
    with pytest.raises(ValueError, match="rig = 3 numbers"):
        rk4_step_function(1e-3, 4, rig=(1.0, 2.0, 3.0))


def test_fold_is_refused_off_the_compiled_fixed_step_loop(controller):
    short = damping_scenario(duration=0.01, hold=0.005, step_time=0.005)
    with pytest.raises(ValueError, match="fold = True needs compiled = True"):
        simulate(controller, short, PAPER_RIG, solver="rk4_adaptive", fold=True)
    with pytest.raises(ValueError, match="fold = True needs compiled = True"):
        simulate(controller, short, PAPER_RIG, solver="cvodes", compiled=True, fold=True)


@pytest.mark.slow  # two compiles of the adaptive horizon (~10-30 s on a shared machine)
def test_folded_run_is_the_unfolded_run_through_the_drop(controller):
    """The compiled §5.3 loop through the load drop with fold=True and without: the same
    trajectory to ~1e-12 scaled (the same operations on the states, constants computed
    once)."""
    short = damping_scenario(duration=0.05, hold=0.01, step_time=0.025)
    runs = [simulate(controller, short, PAPER_RIG, solver="rk4_adaptive", compiled=True,
                     fold=f) for f in (False, True)]
    assert np.max(np.abs(runs[0].states - runs[1].states) / STATE_SCALE) < 1e-12
    assert np.max(np.abs(runs[0].commands - runs[1].commands)) < 1e-12


@pytest.mark.slow  # two more compiles (~5-15 s)
def test_a_folded_run_on_another_rig_folds_that_rig(controller):
    """The folded horizon is built per rig: on a rig with 1.5x the moving mass the folded
    run equals that rig's unfolded run (not the paper rig's folded one, remembered)."""
    short = damping_scenario(duration=0.05, hold=0.01, step_time=0.025)
    heavy = PAPER_RIG.replace(moving_mass=1.5 * PAPER_RIG.moving_mass)
    paper = simulate(controller, short, PAPER_RIG, solver="rk4_adaptive", compiled=True,
                     fold=True)
    runs = [simulate(controller, short, heavy, solver="rk4_adaptive", compiled=True,
                     fold=f) for f in (False, True)]
    assert np.max(np.abs(runs[0].states - runs[1].states) / STATE_SCALE) < 1e-12
    assert np.max(np.abs(paper.states - runs[1].states) / STATE_SCALE) > 1e-6
