"""One run of the paper's experiments (:mod:`smehs_sym.paper.experiments`) measured: its
verdict and metrics, the tracking and load-step outcomes, the load change a scenario
makes and what the BSTDNDO design promises for it.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from smehs_sym.controllers.base import DiscreteController
from smehs_sym.controllers.design_response import DesignResponse, design_load_response
from smehs_sym.docstrings import fill_from
from smehs_sym.loop.loop_check import sampled_loop_eigenvalues
from smehs_sym.loop.metrics import (
    command_excursion,
    load_step_metrics,
    loop_verdict,
    tracking_metrics,
)
from smehs_sym.loop.plant_alone import frozen_valve_response
from smehs_sym.loop.result import SimulationResult
from smehs_sym.loop.rig_effects import RigEffects
from smehs_sym.loop.scenarios import Scenario
from smehs_sym.loop.simulate import SimulationError, simulate
from smehs_sym.loop.tuning import mid_stroke_point
from smehs_sym.paper.experiment_records import LoadStepOutcome, RunOutcome, TrackingOutcome
from smehs_sym.plant.model import STATES
from smehs_sym.plant.params import RigParameters

OVERSHOOT_LEVEL = 0.5
"""Command level of the excursion metric: how long u1 stayed beyond ±0.5 in the
direction of the overshoot after the load step (normalised command)."""

_RUN_DOCS = {
    "run_setup": """\
controller : DiscreteController
    The controller closing the loop.
scenario : Scenario
    Reference, load and duration of the run.
rig : RigParameters
    The simulated plant.
solver : str
    Plant integrator (``cvodes``, ``idas``, ``rk4``, ``rk4_adaptive``).
compiled : bool
    Compile the run to C (see :func:`smehs_sym.loop.simulate.simulate`).""",
    "run_options": """\
keep : bool
    Keep the trajectory in the outcome (False saves memory in large studies).
effects : RigEffects or None
    Sensor, valve and load-release effects of the simulated rig; None: ideal.
plant_form : {"exact", "polynomial"}
    The simulated plant's smooth limits (:func:`smehs_sym.loop.simulate.simulate`).""",
    "run_parameters": "Parameters\n----------\n{{run_setup}}\n{{run_options}}",
}
"""The parameters the three run functions share, written once (``run_parameters``: the
whole section of :func:`run_outcome` and :func:`tracking_outcome`;
:mod:`smehs_sym.docstrings`)."""


@fill_from(_RUN_DOCS)
def run_outcome(controller: DiscreteController, scenario: Scenario, rig: RigParameters,
                solver: str, compiled: bool, keep: bool = True,
                effects: RigEffects | None = None, plant_form: str = "exact") -> RunOutcome:
    """Simulate and judge one run: a failed simulation or a loop still oscillating at
    the end is recorded with its reason (``keep=False`` drops the trajectory);
    ``effects`` are the rig effects of the simulated rig (None: the ideal rig).

    {{run_parameters}}

    Returns
    -------
    RunOutcome
        The result (unless ``keep`` is False), the loop verdict and the edge
        warnings; on a simulation error only the failure text with its time (s).
    """
    try:
        result = simulate(controller, scenario, rig, solver=solver, compiled=compiled,
                          effects=effects, plant_form=plant_form)
    except SimulationError as exc:
        return RunOutcome(None, None, f"the simulation failed at t = {exc.time:.4g} s "
                                      f"({exc.solver_message})")
    verdict = loop_verdict(result)
    return RunOutcome(result if keep else None, verdict, edges=result.edge_warnings)


@fill_from(_RUN_DOCS)
def tracking_outcome(controller: DiscreteController, scenario: Scenario, rig: RigParameters,
                     solver: str, compiled: bool, keep: bool = True,
                     effects: RigEffects | None = None, plant_form: str = "exact"
                     ) -> TrackingOutcome:
    """One tracking run and its metrics (metrics only for a good run).

    {{run_parameters}}

    Returns
    -------
    TrackingOutcome
        The run and its tracking metrics (None unless ``ok``).
    """
    run = run_outcome(controller, scenario, rig, solver, compiled, keep=True, effects=effects,
                      plant_form=plant_form)
    metrics = tracking_metrics(run.result) if run.status == "ok" else None
    if not keep:
        run = dataclasses.replace(run, result=None)
    return TrackingOutcome(run, metrics)


@fill_from(_RUN_DOCS)
def load_step_outcome(controller: DiscreteController, scenario: Scenario, rig: RigParameters,
                      solver: str, compiled: bool, step_time: float, band: float,
                      keep: bool = True, effects: RigEffects | None = None,
                      plant_form: str = "exact") -> LoadStepOutcome:
    """One load-step run: metrics, the plant alone beside it, and how long u1 pushed
    the way the rod overshoots.

    Parameters
    ----------
    {{run_setup}}
    step_time : float
        Time of the load step, s.
    band : float
        Band of the oscillation-duration metric, m.
    {{run_options}}

    Returns
    -------
    LoadStepOutcome
        The run; overshoot and oscillation duration and the u1 excursion (only for
        an ``ok`` run); the plant-alone response (whenever the run produced a trajectory).
    """
    run = run_outcome(controller, scenario, rig, solver, compiled, keep=True, effects=effects,
                      plant_form=plant_form)
    if run.result is None:
        return LoadStepOutcome(run, None, None, None)
    alone = frozen_valve_response(run.result, step_time)
    metrics = excursion = None
    if run.status == "ok":
        metrics = load_step_metrics(run.result, step_time, band)
        k = int(np.argmin(np.abs(run.result.time - metrics.time_of_max_overshoot)))
        direction = 1.0 if run.result.position_error[k] >= 0 else -1.0
        excursion = command_excursion(run.result, step_time, "u1", OVERSHOOT_LEVEL,
                                      direction)
    aeration = aeration_time(run.result, step_time)
    if not keep:
        run = dataclasses.replace(run, result=None)
    return LoadStepOutcome(run, metrics, alone, excursion, aeration)


def aeration_time(result: SimulationResult, step_time: float) -> float:
    """How long after ``step_time`` either chamber was below the air-release pressure.

    Below it air comes out of solution and the oil cavitates (the model's effective bulk
    modulus falls a thousandfold): what a hydraulic engineer checks after a load loss.

    Parameters
    ----------
    result : SimulationResult
        The run (its rig gives the air-release pressure).
    step_time : float
        Start of the count, s.

    Returns
    -------
    float
        Samples after ``step_time`` with p1 or p2 below the air-release pressure, times
        Ts, s.
    """
    after = result.time >= step_time
    p = result.states[:, [STATES.index("p1"), STATES.index("p2")]]
    low = np.any(p < result.rig.air_release_pressure, axis=1) & after
    return float(np.count_nonzero(low) * result.sample_time)


def scenario_load_change(scenario: Scenario, step_time: float) -> float:
    """The change of the scenario's load force at ``step_time``.

    Parameters
    ----------
    scenario : Scenario
        Its ``load_force`` is read.
    step_time : float
        Time of the step, s.

    Returns
    -------
    float
        After − before, N (0 if the load does not step then).
    """
    load = scenario.load_force
    for k, t in enumerate(load.times[1:], start=1):
        if t == step_time:
            return float(load.values[k] - load.values[k - 1])
    return 0.0


def design_outcome(spec_name: str, controller: DiscreteController, scenario: Scenario,
                   step_time: float) -> DesignResponse | None:
    """What ``controller``'s gains promise for the load change of ``scenario`` at
    ``step_time`` (BSTDNDO of the "exact" structure, built with the default
    ``disturbance_rates="held"``); None for other controllers.

    Parameters
    ----------
    spec_name : str
        The controller's name in :data:`~smehs_sym.paper.controllers.CONTROLLERS`.
    controller : DiscreteController
        The controller of the run (its gains and nominal rig).
    scenario : Scenario
        The load-step scenario.
    step_time : float
        When the load changes, s.

    Returns
    -------
    DesignResponse or None
        The design's position error after the change.
    """
    if spec_name != "bstdndo":
        return None
    change = scenario_load_change(scenario, step_time)
    if change == 0.0:
        return None
    try:
        return design_load_response(controller, change)
    except ValueError:
        return None


def _loop_decay_rate(controller: DiscreteController, scenario: Scenario,
                     rig: RigParameters) -> float:
    point, reference, load = mid_stroke_point(scenario, controller, rig)
    try:
        return sampled_loop_eigenvalues(controller, point, rig, reference,
                                        load).slowest_decay_rate
    except (ValueError, np.linalg.LinAlgError):
        return math.nan
