"""Damping against energy: the Pareto study over the ADS gain K_a and the p2 set-point.

For every controller (a factory, so a new controller plugs in without code changes),
every scenario of the study, every p2 set-point and every K_a, one closed-loop run
gives

* the damping metrics of :func:`smehs_sym.loop.metrics.load_step_metrics`: oscillation
  duration and max overshoot after each load step (the worst over the steps of the
  scenario; a step of the duty cycle is judged within the hold that follows it);
* the energy account of :func:`smehs_sym.energy.account.energy_of_run`, per cycle: the
  hydraulic energy drawn at p_s and each supply model's input energy.

Scenarios: ``damping`` — the §5.3 experiment
(:func:`~smehs_sym.paper.scenarios.damping_scenario`, its one load step; its cycle is
the whole 3 s run) — and ``duty_cycle`` (:func:`~smehs_sym.energy.cycle.duty_cycle_scenario`,
energy per cycle = mean over its cycles).

A point is on the Pareto front of its (controller, scenario, supply) if no other point
of them has less or equal input energy per cycle and less or equal oscillation duration
(or, asked for, max overshoot), with one of the two strictly less.

Runs are serial: each takes 0.1–0.5 s in compiled RK4 and the machine this was built on
has two shared cores, where a process pool's start-up and per-task cost exceed what it
saves for a few dozen runs. (The CasADi Functions pickle, compiled ones do not travel:
a parallel backend would have to rebuild them per worker.)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from smehs_sym.controllers.base import DiscreteController
from smehs_sym.controllers.bstdndo import bstdndo_controller
from smehs_sym.controllers.smc import smc_controller
from smehs_sym.docstrings import fill_from
from smehs_sym.energy.account import EnergyAccount, Phase, PhaseEnergy, energy_of_run
from smehs_sym.energy.cycle import DutyCycle, duty_cycle_scenario
from smehs_sym.energy.supply import DEFAULT_SUPPLIES, Supply
from smehs_sym.loop.metrics import DEFAULT_SETTLING_BAND, load_step_metrics
from smehs_sym.loop.scenarios import Scenario
from smehs_sym.loop.simulate import SimulationError, simulate
from smehs_sym.paper.constants import PAPER_POINT
from smehs_sym.paper.scenarios import DAMPING_LOAD_STEP_TIME, damping_scenario
from smehs_sym.plant.params import PAPER_RIG, RigParameters

ControllerFactory = Callable[[RigParameters, float], DiscreteController]
"""``factory(nominal, ads_gain) -> controller`` with p2 regulated by valve 2."""


_DOC_FACTORY_ARGS = """\
Parameters
----------
nominal : RigParameters
    The controller's model of the rig.
ads_gain : float
    ADS gain K_a, Pa·s²/m (0: no active damping).

Returns
-------
DiscreteController
"""
"""The arguments of every :data:`ControllerFactory` (:mod:`smehs_sym.docstrings`)."""


@fill_from({"factory_args": _DOC_FACTORY_ARGS})
def bstdndo_factory(nominal: RigParameters, ads_gain: float) -> DiscreteController:
    """BSTDNDO, p2 regulated, ADS gain ``ads_gain`` (Pa·s²/m), default gains.

    {{factory_args}}
        BSTDNDO with valve 2 regulating p2, at the default sample time and gains.
    """
    return bstdndo_controller(nominal, meter_out="regulate", ads_gain=ads_gain)


@fill_from({"factory_args": _DOC_FACTORY_ARGS})
def smc_factory(nominal: RigParameters, ads_gain: float) -> DiscreteController:
    """The SMC baseline, p2 regulated, ADS gain ``ads_gain`` (Pa·s²/m), default gains.

    {{factory_args}}
        The sliding-mode baseline with valve 2 regulating p2, default sample time and
        gains.
    """
    return smc_controller(nominal, meter_out="regulate", ads_gain=ads_gain)


DEFAULT_CONTROLLERS: dict[str, ControllerFactory] = {"BSTDNDO": bstdndo_factory,
                                                     "SMC": smc_factory}
DEFAULT_ADDED_MASSES: tuple[float, ...] = (0.0, 50.0, 100.0, 200.0)
"""Default K_a grid as added masses m_a = K_a·A2, kg (coarse: a report-sized study)."""
DEFAULT_P2_SETS: tuple[float, ...] = (PAPER_POINT.p2,)
"""Default p2 set-points, Pa (the paper's 25 bar)."""
SCENARIOS: tuple[str, ...] = ("damping", "duty_cycle")


@dataclass(frozen=True)
class StudyScenario:
    """A scenario of the study: the run, its load steps and its cycles.

    Attributes
    ----------
    name : str
        ``damping`` or ``duty_cycle``.
    scenario : Scenario
        What is simulated.
    steps : tuple of (float, float)
        Each load step's time and the end of the window in which it is judged, s.
    cycles : tuple of Phase
        The cycles over which energy is averaged.
    """

    name: str
    scenario: Scenario
    steps: tuple[tuple[float, float], ...]
    cycles: tuple[Phase, ...]


def study_scenario(name: str, p2_set: float, cycle: DutyCycle = DutyCycle()  # noqa: B008
                   ) -> StudyScenario:
    """The scenario ``name`` at set-point ``p2_set`` (Pa).

    Parameters
    ----------
    name : str
        ``damping`` (the §5.3 run, one cycle) or ``duty_cycle``.
    p2_set : float
        Meter-out pressure set-point, Pa.
    cycle : DutyCycle
        The duty cycle of ``duty_cycle`` (its own ``p2_set`` is replaced); unused for
        ``damping``.

    Returns
    -------
    StudyScenario
        The scenario, its load steps with their judging windows and its cycles.

    Raises
    ------
    ValueError
        An unknown ``name``.
    """
    if name == "damping":
        sc = damping_scenario(p2_set=p2_set)
        return StudyScenario(name, sc, ((DAMPING_LOAD_STEP_TIME, sc.duration),),
                             (Phase("run", 0.0, sc.duration),))
    if name == "duty_cycle":
        dc = DutyCycle(**{**cycle.__dict__, "p2_set": p2_set})
        return StudyScenario(name, duty_cycle_scenario(dc), dc.load_steps(), tuple(
            Phase(f"cycle {c + 1}", c * dc.period, (c + 1) * dc.period)
            for c in range(dc.cycles)))
    raise ValueError(f"unknown scenario {name!r}; choose one of {SCENARIOS}")


@dataclass(frozen=True)
class ParetoPoint:
    """One run of the study: damping metrics and energy per cycle.

    Attributes
    ----------
    controller, scenario : str
        Controller name (key of the factories) and scenario name.
    ads_gain : float
        K_a, Pa·s²/m.
    added_mass : float
        m_a = K_a·A2, kg.
    p2_set : float
        Meter-out pressure set-point, Pa.
    oscillation_duration, max_overshoot : float
        Worst over the scenario's load steps, s and m (nan if the run failed).
    settled : bool
        Every step settled within its window.
    supply_energy : float
        Hydraulic energy drawn by the valves at p_s per cycle, J.
    inputs : dict
        Supply model name -> drive input energy per cycle, J.
    throttling, meter_out_loss : float
        Throttling loss of the four metering edges, and of valve 2's two edges, per
        cycle, J.
    mean_pump_pressure : dict
        Supply model name -> mean pump pressure, Pa.
    flow_exceeded : dict
        Supply model name -> a fixed pump's flow was exceeded by the valves' draw.
    relative_residual : float
        Largest relative balance residual of the run's account.
    integration_error : float
        The account's quadrature error estimate.
    failure : str
        Why the run failed ("" if it did not).
    total : PhaseEnergy or None
        The account of the whole run (None if the run failed).
    """

    controller: str
    scenario: str
    ads_gain: float
    added_mass: float
    p2_set: float
    oscillation_duration: float
    max_overshoot: float
    settled: bool
    supply_energy: float
    inputs: dict[str, float]
    throttling: float
    meter_out_loss: float
    mean_pump_pressure: dict[str, float]
    flow_exceeded: dict[str, bool]
    relative_residual: float
    integration_error: float
    failure: str = ""
    total: PhaseEnergy | None = None


@dataclass(frozen=True)
class ParetoStudy:
    """Every point of the study and how it was run.

    Attributes
    ----------
    points : tuple of ParetoPoint
        In the order controller, scenario, p2 set-point, K_a.
    supplies : tuple of (name, description)
        The supply models of the energy columns.
    scenarios : dict
        Scenario name -> its description at the first p2 set-point.
    solver : str
        Plant integrator.
    settling_band : float
        Band of the oscillation duration, m.
    """

    points: tuple[ParetoPoint, ...]
    supplies: tuple[tuple[str, str], ...]
    scenarios: dict[str, str]
    solver: str
    settling_band: float

    def select(self, controller: str | None = None, scenario: str | None = None,
               p2_set: float | None = None) -> tuple[ParetoPoint, ...]:
        """The points matching every criterion given.

        Parameters
        ----------
        controller : str, optional
            Controller name (a key of the factories); None: any.
        scenario : str, optional
            Scenario name; None: any.
        p2_set : float, optional
            p2 set-point, Pa (compared exactly); None: any.

        Returns
        -------
        tuple of ParetoPoint
            In the study's order.
        """
        return tuple(p for p in self.points
                     if (controller is None or p.controller == controller)
                     and (scenario is None or p.scenario == scenario)
                     and (p2_set is None or p.p2_set == p2_set))

    def front(self, controller: str, scenario: str, supply: str,
              metric: str = "oscillation_duration") -> tuple[ParetoPoint, ...]:
        """The non-dominated points of (controller, scenario) in (input energy per cycle
        of ``supply``, ``metric``), ``metric`` one of ``oscillation_duration``,
        ``max_overshoot``; failed runs excluded; sorted by energy.

        Parameters
        ----------
        controller : str
            Controller name.
        scenario : str
            Scenario name.
        supply : str
            Supply model name whose drive input energy per cycle (J) is the cost.
        metric : str
            ``oscillation_duration`` (s) or ``max_overshoot`` (m).

        Returns
        -------
        tuple of ParetoPoint
            The non-dominated points over every p2 set-point and K_a, by increasing
            input energy.

        Raises
        ------
        ValueError
            An unknown ``metric``.
        """
        if metric not in ("oscillation_duration", "max_overshoot"):
            raise ValueError(f"metric {metric!r} must be 'oscillation_duration' or "
                             "'max_overshoot'")
        pts = [p for p in self.select(controller, scenario) if not p.failure]

        def key(p: ParetoPoint) -> tuple[float, float]:
            return (p.inputs[supply], getattr(p, metric))

        def dominates(a: ParetoPoint, b: ParetoPoint) -> bool:
            ka, kb = key(a), key(b)
            return all(x <= y for x, y in zip(ka, kb)) and ka != kb

        front = [p for p in pts if not any(dominates(q, p) for q in pts if q is not p)]
        return tuple(sorted(front, key=key))


def _point(name: str, scen: StudyScenario, account: EnergyAccount | None, metrics: list,
           ka: float, rig: RigParameters, p2: float, failure: str = "") -> ParetoPoint:
    nan = math.nan
    if account is None:
        return ParetoPoint(name, scen.name, ka, ka * rig.annulus_area, p2, nan, nan, False,
                           nan, {}, nan, nan, {}, {}, nan, nan, failure)
    cycles = [account.phase(c.name) for c in scen.cycles]
    k = len(cycles)
    supplies = [s.name for s in cycles[0].supplies]
    return ParetoPoint(
        controller=name, scenario=scen.name, ads_gain=ka, added_mass=ka * rig.annulus_area,
        p2_set=p2,
        oscillation_duration=max(m.oscillation_duration for m in metrics),
        max_overshoot=max(m.max_overshoot for m in metrics),
        settled=all(m.settled for m in metrics),
        supply_energy=sum(c.supply for c in cycles) / k,
        inputs={s: sum(c.supply_energy(s).input for c in cycles) / k for s in supplies},
        throttling=sum(c.throttling for c in cycles) / k,
        meter_out_loss=sum(c.terms["valve2_supply_land"] + c.terms["valve2_tank_land"]
                           for c in cycles) / k,
        mean_pump_pressure={s: sum(c.supply_energy(s).mean_pump_pressure for c in cycles) / k
                            for s in supplies},
        flow_exceeded={s: any(c.supply_energy(s).flow_exceeded for c in cycles)
                       for s in supplies},
        relative_residual=account.max_relative_residual,
        integration_error=account.integration_error, failure=failure,
        total=account.total)


def pareto_study(
    controllers: Mapping[str, ControllerFactory] = DEFAULT_CONTROLLERS,
    ads_gains: Sequence[float] | None = None,
    p2_sets: Sequence[float] = DEFAULT_P2_SETS,
    scenarios: Sequence[str] = SCENARIOS,
    *, rig: RigParameters = PAPER_RIG, nominal: RigParameters | None = None,
    supplies: Sequence[Supply] = DEFAULT_SUPPLIES, solver: str = "rk4",
    settling_band: float = DEFAULT_SETTLING_BAND, cycle: DutyCycle = DutyCycle(),  # noqa: B008
    error_estimate: bool = True,
) -> ParetoStudy:
    """Simulate every (controller, scenario, p2 set-point, K_a) and account its energy.

    Parameters
    ----------
    controllers : mapping
        Name -> :data:`ControllerFactory`.
    ads_gains : sequence of float, optional
        K_a values, Pa·s²/m (default: :data:`DEFAULT_ADDED_MASSES` / A2 of ``nominal``).
    p2_sets : sequence of float
        p2 set-points, Pa.
    scenarios : sequence of str
        Among :data:`SCENARIOS`.
    rig, nominal : RigParameters
        The simulated plant and the controllers' model of it (default: matched).
    supplies : sequence of supply models
        The energy columns.
    solver : {"rk4", "cvodes", "idas"}
        Plant integrator (RK4 is compiled with gcc).
    settling_band : float
        Band of the oscillation duration, m.
    cycle : DutyCycle
        The duty cycle (its p2_set is replaced by each set-point).
    error_estimate : bool
        Estimate each account's quadrature error (doubles the accounting cost).

    Returns
    -------
    ParetoStudy
        A run that fails (the integrator, or a controller rejecting its parameters) is a
        point with nan metrics and its ``failure``.
    """
    nominal = rig if nominal is None else nominal
    if ads_gains is None:
        ads_gains = [m / nominal.annulus_area for m in DEFAULT_ADDED_MASSES]
    for ka in ads_gains:
        if not (isinstance(ka, (int, float)) and math.isfinite(ka) and ka >= 0.0):
            raise ValueError(f"ads_gain = {ka!r} Pa*s^2/m must be finite and >= 0")
    for p2 in p2_sets:
        if not (isinstance(p2, (int, float)) and rig.tank_pressure <= p2
                < rig.supply_pressure):
            raise ValueError(f"p2 set-point = {p2!r} Pa must lie in [tank_pressure, "
                             f"supply_pressure) = [{rig.tank_pressure!r}, "
                             f"{rig.supply_pressure!r}) Pa")
    for s in supplies:
        s.validate(rig)
    points, descriptions = [], {}
    for name, factory in controllers.items():
        for sname in scenarios:
            for p2 in p2_sets:
                scen = study_scenario(sname, p2, cycle)
                descriptions.setdefault(sname, scen.scenario.description)
                for ka in ads_gains:
                    points.append(_run(name, factory, scen, float(ka), float(p2), rig,
                                       nominal, supplies, solver, settling_band,
                                       error_estimate))
    return ParetoStudy(points=tuple(points),
                       supplies=tuple((s.name, s.describe(rig)) for s in supplies),
                       scenarios=descriptions, solver=solver, settling_band=settling_band)


def _run(name: str, factory: ControllerFactory, scen: StudyScenario, ka: float, p2: float,
         rig: RigParameters, nominal: RigParameters, supplies: Sequence[Supply],
         solver: str, band: float, error_estimate: bool) -> ParetoPoint:
    try:
        controller = factory(nominal, ka)
        result = simulate(controller, scen.scenario, rig, solver=solver,
                          compiled=solver == "rk4")
    except (SimulationError, ValueError) as exc:
        return _point(name, scen, None, [], ka, rig, p2,
                      failure=" ".join(str(exc).split())[:300])
    metrics = [load_step_metrics(result, t, band, end=end) for t, end in scen.steps]
    account = energy_of_run(result, supplies=supplies, phases=scen.cycles,
                            error_estimate=error_estimate)
    return _point(name, scen, account, metrics, ka, rig, p2)
