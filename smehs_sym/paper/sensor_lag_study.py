"""What the pressure transducers' lag costs BSTDNDO, and what undoing it recovers.

:func:`sensor_lag_study` runs, for each sensor time constant of :data:`LAGS`, the §5.3
drop without ADS and the §5.2 tracking experiment on the rig with every effect of
:class:`~smehs_sym.loop.rig_effects.RigEffects` (its pressure sensors' lag set to that
τ): on the nominal rig (one seed) and on a small Monte-Carlo of drawn rigs
(:func:`~smehs_sym.loop.monte_carlo.draw_rigs`, the default ranges). Controllers: the
cascade, BSTDNDO as built by default (``pressure_sensor_lag=0``, readings taken as
pressures) and BSTDNDO told the sensors' τ (``pressure_sensor_lag=τ``,
:mod:`~smehs_sym.controllers.sensor_lag`); beside them the plant alone (valves frozen at
the default BSTDNDO's pre-drop commands). It adds the perfect-rig check of the paper's
§5.3 claim for the default controller and for one configured for the 1.5 ms sensors that
are in fact ideal (a data sheet that overstates the lag).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from smehs_sym.controllers.bstdndo import BstdndoGains, bstdndo_controller
from smehs_sym.controllers.cascade import cascade_controller
from smehs_sym.controllers.frontend import FrontEndGains
from smehs_sym.loop.metrics import DEFAULT_SETTLING_BAND
from smehs_sym.loop.monte_carlo import batches, draw_rigs, run_batches, summarise
from smehs_sym.loop.rig_effects import RigEffects
from smehs_sym.paper.constants import default_ads_gain
from smehs_sym.paper.experiments import load_step_outcome, tracking_outcome
from smehs_sym.paper.monte_carlo import tracking_start
from smehs_sym.paper.scenarios import damping_scenario, tracking_scenario
from smehs_sym.plant.params import PAPER_RIG, RigParameters

LAGS = (0.0, 0.5e-3, 1.0e-3, 1.5e-3)
"""Sensor time constants of the study, s (1.5 ms: the RigEffects default)."""
CONTROLLERS = ("cascade", "bstdndo", "bstdndo_lag_aware")
"""The controllers of the study: the cascade, BSTDNDO as default, BSTDNDO told τ."""
SLOW_PRESSURE_LOOP = {"k3": 100.0, "eta_i3": 100.0, "eta_o1": 100.0}
"""The alternative to telling the lag: a pressure loop slowed for it (k3 from 230, the
pressure-channel NDOs from 300 1/s; η_o1 = 100 1/s is the paper's), controller
``bstdndo_slow_pressure``, on the nominal rig only."""
NOMINAL_SEED = 1
"""Rig-effects seed of the nominal-rig runs."""
PERFECT_RIG_LAG = 1.5e-3
"""τ configured in the perfect-rig check of the lag-aware controller, s."""


@dataclass(frozen=True)
class LagCell:
    """One controller at one sensor lag, on the nominal rig or over the drawn rigs.

    Attributes
    ----------
    lag : float
        Sensor time constant τ of the rig, s.
    controller : str
        One of :data:`CONTROLLERS`.
    first_swing, tracking_error, u1_dwell : float
        §5.3 first swing (max overshoot, m), §5.2 max tracking error (m) and the longest
        time u1 stayed beyond 0.5 the way the rod overshoots (s); over drawn rigs the
        median of the runs that gave a number (NaN if none did).
    plant_alone : float
        The same drop with the valves frozen at this run's pre-drop commands, m.
    failures : int
        Runs without a number (unstable or failed).
    """

    lag: float
    controller: str
    first_swing: float
    tracking_error: float
    u1_dwell: float
    plant_alone: float
    failures: int


@dataclass(frozen=True)
class PerfectRigCheck:
    """The §5.3 claim on the perfect rig (no rig effects) for one controller setting.

    Attributes
    ----------
    label : str
        Which controller.
    ads : bool
        With ADS (K_a the default) or without.
    ratio : float
        First swing / plant-alone first swing, 1.
    duration : float
        Oscillation duration (±1 mm), s.
    u1_dwell : float
        Longest time u1 stayed beyond 0.5 the way the rod overshoots, s.
    """

    label: str
    ads: bool
    ratio: float
    duration: float
    u1_dwell: float


@dataclass(frozen=True)
class SensorLagStudy:
    """The cells on the nominal rig and over the drawn rigs, and the perfect-rig check.

    Attributes
    ----------
    nominal : tuple[LagCell, ...]
    drawn : tuple[LagCell, ...]
    runs, seed : int
        Drawn rigs and their seed.
    perfect : tuple[PerfectRigCheck, ...]
    slow_pressure : tuple[LagCell, ...]
        ``bstdndo_slow_pressure`` on the nominal rig at each lag.
    without_release : LagCell
        The lag-aware BSTDNDO on the nominal rig at the largest lag with every effect
        but the finite load release (the load steps): what the release alone costs.
    """

    nominal: tuple[LagCell, ...]
    drawn: tuple[LagCell, ...]
    runs: int
    seed: int
    perfect: tuple[PerfectRigCheck, ...]
    slow_pressure: tuple[LagCell, ...]
    without_release: LagCell


def build(name: str, lag: float, meter_out: str, nominal: RigParameters = PAPER_RIG,
          ads_gain: float = 0.0):
    """Controller ``name`` of :data:`CONTROLLERS` for a rig whose sensors lag by ``lag`` s.

    Parameters
    ----------
    name : str
        One of :data:`CONTROLLERS` or ``"bstdndo_slow_pressure"``
        (:data:`SLOW_PRESSURE_LOOP`).
    lag : float
        The sensors' τ, s (only the lag-aware BSTDNDO is told it).
    meter_out : str
        ``"regulate"`` or ``"full_open"``.
    nominal : RigParameters
        The controller's model.
    ads_gain : float
        K_a, Pa·s²/m.

    Returns
    -------
    DiscreteController
    """
    if name == "cascade":
        return cascade_controller(nominal, meter_out=meter_out, ads_gain=ads_gain)
    if name == "bstdndo_slow_pressure":
        g = SLOW_PRESSURE_LOOP
        return bstdndo_controller(
            nominal, meter_out=meter_out, ads_gain=ads_gain,
            gains=BstdndoGains(k3=g["k3"]),
            front_end=FrontEndGains(eta_i3=g["eta_i3"], eta_o1=g["eta_o1"]))
    told = lag if name == "bstdndo_lag_aware" else 0.0
    return bstdndo_controller(nominal, meter_out=meter_out, ads_gain=ads_gain,
                              pressure_sensor_lag=told)


def _effects(lag: float, seed: int, release: bool = True) -> RigEffects:
    e = RigEffects(seed=seed)
    e = dataclasses.replace(e, pressure=dataclasses.replace(e.pressure, time_constant=lag))
    return e if release else dataclasses.replace(e, load_release=None)


def _number(value) -> float:
    return math.nan if value is None else float(value)


def one_rig(rig: RigParameters, effects_seed: int, lag: float,
            controllers: tuple[str, ...] = CONTROLLERS, release: bool = True
            ) -> dict[str, dict]:
    """Every controller on one rig at one sensor lag: {controller: metrics in SI}.

    Parameters
    ----------
    rig : RigParameters
        The simulated rig (the controllers model the nominal one).
    effects_seed : int
        Seed of the rig effects.
    lag : float
        The sensors' τ, s.
    controllers : tuple[str, ...]
        Which of :data:`CONTROLLERS`.
    release : bool
        With the rig's finite load release (default) or a load that steps.

    Returns
    -------
    dict
        Per controller: ``first_swing``, ``tracking_error``, ``u1_dwell``,
        ``plant_alone`` (NaN where a run gave no number).
    """
    damping, tracking = damping_scenario(), tracking_scenario()
    step_time = damping.load_force.event_times()[0]
    effects = _effects(lag, effects_seed, release)
    out = {}
    start = tracking_start(tracking, rig, 1e-3)  # the rig's, not the controller's
    for name in controllers:
        drop = load_step_outcome(build(name, lag, "regulate"), damping, rig, "rk4", True,
                                 step_time, DEFAULT_SETTLING_BAND, keep=False,
                                 effects=effects)
        track = tracking_outcome(build(name, lag, "full_open"), start, rig, "rk4", True,
                                 keep=False, effects=effects)
        m, t = drop.metrics, track.metrics
        out[name] = {
            "first_swing": math.nan if m is None else m.max_overshoot,
            "tracking_error": math.nan if t is None else t.max_abs_error,
            "u1_dwell": (math.nan if drop.u1_excursion is None
                         else drop.u1_excursion.longest),
            "plant_alone": (math.nan if drop.plant_alone is None
                            else drop.plant_alone.first_swing)}
    return out


def _rig_batch(payload: tuple, batch: list[int]) -> list[dict]:
    draws, lags = payload
    return [one_rig(draws[i].rig, draws[i].effects_seed, lag) for i in batch
            for lag in lags]


def _cells(results: list[dict[str, dict]], lag: float,
           controllers: tuple[str, ...] = CONTROLLERS) -> tuple[LagCell, ...]:
    cells = []
    for name in controllers:
        values = {k: summarise([r[name][k] for r in results])
                  for k in ("first_swing", "tracking_error", "u1_dwell")}
        alone = summarise([r["bstdndo" if "bstdndo" in r else name]["plant_alone"]
                           for r in results])
        failures = max(values["first_swing"].failures, values["tracking_error"].failures)
        cells.append(LagCell(lag, name, values["first_swing"].median,
                             values["tracking_error"].median, values["u1_dwell"].median,
                             alone.median, failures))
    return tuple(cells)


def perfect_rig_check() -> tuple[PerfectRigCheck, ...]:
    """The §5.3 drop on the perfect rig, without and with ADS, for the default BSTDNDO
    and for one told τ = :data:`PERFECT_RIG_LAG` whose sensors are in fact ideal.

    Returns
    -------
    tuple[PerfectRigCheck, ...]
    """
    damping = damping_scenario()
    step_time = damping.load_force.event_times()[0]
    out = []
    for label, told in (("bstdndo", 0.0), ("bstdndo_lag_aware (1.5 ms told)",
                                           PERFECT_RIG_LAG)):
        for ads in (False, True):
            ctl = bstdndo_controller(PAPER_RIG, ads_gain=default_ads_gain(PAPER_RIG)
                                     if ads else 0.0, pressure_sensor_lag=told)
            o = load_step_outcome(ctl, damping, PAPER_RIG, "rk4", True, step_time,
                                  DEFAULT_SETTLING_BAND, keep=False)
            m = o.metrics
            out.append(PerfectRigCheck(
                label, ads, _number(o.overshoot_ratio),
                math.nan if m is None else m.oscillation_duration,
                math.nan if o.u1_excursion is None else o.u1_excursion.longest))
    return tuple(out)


def sensor_lag_study(runs: int = 20, seed: int = 0, workers: int = 1,
                     lags: tuple[float, ...] = LAGS) -> SensorLagStudy:
    """Run the study (module docstring).

    Parameters
    ----------
    runs : int
        Drawn rigs of the Monte-Carlo part.
    seed : int
        Their seed (:func:`~smehs_sym.loop.monte_carlo.draw_rigs`).
    workers : int
        joblib workers (1: in this process).
    lags : tuple[float, ...]
        Sensor time constants, s.

    Returns
    -------
    SensorLagStudy
    """
    nominal = tuple(c for lag in lags
                    for c in _cells([one_rig(PAPER_RIG, NOMINAL_SEED, lag)], lag))
    draws = draw_rigs(runs, seed)
    flat = [r for part in run_batches(_rig_batch, (draws, lags), batches(runs, 2), workers)
            for r in part]
    drawn = tuple(c for k, lag in enumerate(lags)
                  for c in _cells(flat[k::len(lags)], lag))
    aware = ("bstdndo_lag_aware",)
    stepped = _cells([one_rig(PAPER_RIG, NOMINAL_SEED, max(lags), aware, release=False)],
                     max(lags), aware)[0]
    slow = ("bstdndo_slow_pressure",)
    slow_cells = tuple(_cells([one_rig(PAPER_RIG, NOMINAL_SEED, lag, slow)], lag, slow)[0]
                       for lag in lags)
    return SensorLagStudy(nominal, drawn, runs, seed, perfect_rig_check(), slow_cells,
                          stepped)
