"""simulate()'s remembered configurations: a changed scenario is not served a stale run,
and rig effects take the rig path's ladder whatever elements they hold."""

from __future__ import annotations

import dataclasses
from collections import OrderedDict

import numpy as np

from smehs_sym.loop import rig_effects as rfx
from smehs_sym.loop import rig_step
from smehs_sym.loop import simulate as sim
from smehs_sym.loop.plant_step import rk4_adaptive_step_function
from smehs_sym.loop.scenarios import Constant
from smehs_sym.paper.experiments import damping_controller
from smehs_sym.paper.scenarios import damping_scenario
from smehs_sym.plant.params import PAPER_RIG

TS = 1e-3


def test_a_reference_changed_in_place_is_not_served_from_the_cache():
    # Scenario is frozen, but its references mapping is a dict: a caller may replace a
    # signal in place between two runs of the same objects.
    controller = damping_controller(PAPER_RIG)
    scenario = damping_scenario(duration=0.05, hold=0.01, step_time=0.03)
    first = sim.simulate(controller, scenario, PAPER_RIG, solver="rk4", substeps=4)
    scenario.references["x_d"] = Constant(0.11)
    second = sim.simulate(controller, scenario, PAPER_RIG, solver="rk4", substeps=4)
    assert first.references[0, 0] != 0.11
    assert np.all(second.references[:, 0] == 0.11)
    # the same objects unchanged: the remembered set-up, the same run
    third = sim.simulate(controller, scenario, PAPER_RIG, solver="rk4", substeps=4)
    assert np.array_equal(second.states, third.states)


def test_rig_effects_without_lag_or_ramp_take_the_rig_ladder(monkeypatch):
    built = []
    real = sim.plain_rig_plant_step

    def spy(*args, **kwargs):
        built.append(args)
        return real(*args, **kwargs)

    monkeypatch.setattr(sim, "plain_rig_plant_step", spy)
    monkeypatch.setattr(sim, "_HORIZON_CACHE", OrderedDict())
    effects = dataclasses.replace(rfx.RigEffects(), pressure=None,
                                  load_release=None).with_seed(5)
    assert not effects.structure().pressure_lag
    assert not effects.structure().load_interpolated
    controller = damping_controller(PAPER_RIG)
    scenario = damping_scenario(duration=0.03, hold=0.01, step_time=0.02)
    sim.simulate(controller, scenario, PAPER_RIG, solver="rk4_adaptive", effects=effects)
    assert built == [("rk4_adaptive", TS, "exact")]
    # and that step is the adaptive step with the rig path's settings
    step = real("rk4_adaptive", TS)
    reference = rk4_adaptive_step_function(
        TS, richardson_tolerance=rig_step.RIG_RICHARDSON_TOLERANCE,
        levels=rig_step.RIG_ADAPTIVE_LEVELS)
    rng = np.random.default_rng(0)
    x = np.array([0.1, 0.01, 2e6, 1.5e6, 0.2, 0.0, -0.1, 0.0])
    p = PAPER_RIG.to_vector()
    for _ in range(5):
        u = rng.uniform(-1, 1, 6) * np.array([1, 1, 0, 0, 0, 0]) + np.array(
            [0, 0, 25e3, 0, 0, 0])
        assert np.array_equal(np.array(step(x, u, p)).ravel(),
                              np.array(reference(x, u, p)[0]).ravel())
