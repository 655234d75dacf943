"""Both directions of motion, simulated for every controller (issue 18).

The paper's picture is extension (Fig. 2); its rig reverses the load (valve 9 of
Fig. 7), and retraction swaps the roles (Fig. 3): the rod side meters in, the cap side
meters out and its pressure force p1·A1 damps. :func:`run_directions_study` runs each
controller with ``directions="both"`` through

* the extend–retract cycle with load reversals
  (:func:`~smehs_sym.paper.scenarios.cycle_scenario`): where the roles switch, whether
  position and pressures stay continuous across a switch, whether the meter-in chamber
  cavitates (:func:`~smehs_sym.loop.metrics.role_switch_metrics`);
* the §5.3 load drop while retracting
  (:func:`~smehs_sym.paper.scenarios.retracting_damping_scenario`), without and with
  ADS on p1, next to the plant alone (valves frozen).
"""

from __future__ import annotations

from dataclasses import dataclass

from smehs_sym.loop.metrics import DEFAULT_SETTLING_BAND, RoleSwitchMetrics, role_switch_metrics
from smehs_sym.paper.constants import default_ads_gain
from smehs_sym.paper.controllers import CONTROLLERS, controller_specs
from smehs_sym.paper.experiments import (
    LoadStepOutcome,
    RunOutcome,
    load_step_outcome,
    run_outcome,
)
from smehs_sym.paper.scenarios import (
    DAMPING_LOAD_STEP_TIME,
    cycle_scenario,
    retracting_damping_scenario,
)
from smehs_sym.plant.params import PAPER_RIG, RigParameters


@dataclass(frozen=True)
class DirectionsOutcome:
    """One controller in both directions.

    Attributes
    ----------
    name, label : str
    cycle : RunOutcome
        The extend–retract cycle (trajectory kept).
    switching : RoleSwitchMetrics or None
        Its role switches (None if the run failed).
    without_ads, with_ads : LoadStepOutcome
        The load drop while retracting.
    """

    name: str
    label: str
    cycle: RunOutcome
    switching: RoleSwitchMetrics | None
    without_ads: LoadStepOutcome
    with_ads: LoadStepOutcome


@dataclass(frozen=True)
class DirectionsStudy:
    """Every controller in both directions, and how it was run.

    Attributes
    ----------
    outcomes : tuple of DirectionsOutcome
        Per controller: the cycle run, its role-switch metrics and the retracting
        load drop without and with ADS.
    ads_gain : float
        K_a of the runs with ADS, Pa·s²/m (acting on p1 while retracting).
    solver : str
        Plant integrator (``rk4``, ``cvodes`` or ``idas``).
    cycle_description : str
        What the extend–retract cycle does (from its scenario).
    drop_description : str
        What the retracting load drop does (from its scenario).
    """

    outcomes: tuple[DirectionsOutcome, ...]
    ads_gain: float
    solver: str
    cycle_description: str
    drop_description: str


def run_directions_study(rig: RigParameters = PAPER_RIG, *,
                         controllers: tuple[str, ...] | list[str] = tuple(CONTROLLERS),
                         solver: str = "rk4", compiled: bool = True,
                         ads_gain: float | None = None,
                         settling_band: float = DEFAULT_SETTLING_BAND) -> DirectionsStudy:
    """Run the cycle and the retracting load drop for each controller (module docstring).

    The controllers are built on ``rig`` (their model is the plant) with their default
    gains and ``directions="both"``; ``ads_gain`` defaults to the experiments' K_a.

    Parameters
    ----------
    rig : RigParameters
        The rig, both the plant and the controllers' model.
    controllers : tuple or list of str
        Names of :data:`smehs_sym.paper.controllers.CONTROLLERS`.
    solver : str
        Plant integrator: ``rk4``, ``cvodes`` or ``idas``.
    compiled : bool
        Compile the runs to C (faster; needs a C compiler).
    ads_gain : float or None
        K_a, Pa·s²/m; None: :func:`smehs_sym.paper.constants.default_ads_gain`.
    settling_band : float
        Half-width of the band the oscillation duration is measured to, m.

    Returns
    -------
    DirectionsStudy
        The outcomes and the settings.

    Raises
    ------
    ValueError
        For an unknown controller name.
    """
    gain = default_ads_gain(rig) if ads_gain is None else float(ads_gain)
    cycle, drop = cycle_scenario(), retracting_damping_scenario()
    outcomes = []
    for spec in controller_specs(controllers):
        def build(ka: float, spec=spec):
            return spec.builder(rig, meter_out="regulate", ads_gain=ka, directions="both")

        run = run_outcome(build(0.0), cycle, rig, solver, compiled)
        switching = role_switch_metrics(run.result) if run.result is not None else None
        outcomes.append(DirectionsOutcome(
            spec.name, spec.label, run, switching,
            load_step_outcome(build(0.0), drop, rig, solver, compiled, DAMPING_LOAD_STEP_TIME,
                       settling_band),
            load_step_outcome(build(gain), drop, rig, solver, compiled, DAMPING_LOAD_STEP_TIME,
                       settling_band)))
    return DirectionsStudy(tuple(outcomes), gain, solver, cycle.description,
                           drop.description)
