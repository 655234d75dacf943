"""Why u1 dwells after the §5.3 load drop: an estimation bound and the measured figures.

The issue's criterion: after the 50 kN → 0 drop, u1 never stays beyond 0.5 in the
direction of the overshoot for more than 5 ms. Two parts:

* **The oracle bound** (:func:`oracle_load_drop`): the same BSTDNDO (default gains and
  structure) with its rod velocity v̂ and its unexplained acceleration θ̂_i2 replaced by
  the truth (:mod:`smehs_sym.controllers.injection`), on the perfect rig, at once or one
  sample late (the earliest an estimator fed by the samples could know). The true
  θ_i2 is the plant's acceleration minus the controller's nominal acceleration at the
  true state, both from :func:`smehs_sym.plant.model.plant` (on the perfect rig
  −F_L/m). Since v̂ enters the nominal pressure rates, the pressure NDOs are fed the
  truth too. What this controller does with perfect estimates bounds what any better
  estimator (a force balance on the measured pressures, a faster NDO) can give.
* **The figures** (:func:`dwell_figures`): first swing, the plant alone, the ±1 mm
  duration, the u1 dwell and the §5.2 tracking error of BSTDNDO, the cascade and the
  SMC on the perfect rig (with and without ADS), on the nominal realistic rig (every
  effect of :class:`~smehs_sym.loop.rig_effects.RigEffects`, seed 1; BSTDNDO told the
  sensors' lag, as in the Monte-Carlo study) and medians over drawn rigs.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from smehs_sym.controllers.bstdndo import OvershootGuard, bstdndo_controller
from smehs_sym.controllers.injection import INJECTED_STATES, injected_estimates
from smehs_sym.loop.metrics import (
    DEFAULT_SETTLING_BAND,
    command_excursion,
    load_step_metrics,
)
from smehs_sym.loop.monte_carlo import batches, draw_rigs, run_batches, summarise
from smehs_sym.loop.plant_alone import frozen_valve_response
from smehs_sym.loop.plant_step import DEFAULT_SUBSTEPS, rk4_step_function
from smehs_sym.loop.result import SimulationResult
from smehs_sym.loop.rig_effects import RigEffects
from smehs_sym.loop.simulate import initial_condition
from smehs_sym.paper.constants import default_ads_gain
from smehs_sym.paper.controllers import CONTROLLERS
from smehs_sym.paper.experiment_metrics import (
    OVERSHOOT_LEVEL,
    aeration_time,
    load_step_outcome,
    tracking_outcome,
)
from smehs_sym.paper.monte_carlo import tracking_start
from smehs_sym.paper.scenarios import damping_scenario, tracking_scenario
from smehs_sym.plant.model import STATES, plant
from smehs_sym.plant.params import PAPER_RIG, RigParameters

TRUTHS = ("none", "load", "velocity", "both")
"""What the oracle is given: nothing (its own estimates), the true θ_i2, the true v, both."""
ORACLE_DURATION = 1.5
"""Length of the oracle runs, s (the drop at 1 s; the ±1 mm duration needs 0.2 s inside
the band after it)."""
ORACLE_SUBSTEPS = DEFAULT_SUBSTEPS
"""RK4 substeps per sample of the oracle loop (the default of ``simulate(solver="rk4")``)."""
NOMINAL_SEED = 1
"""Rig-effects seed of the nominal realistic rig."""
COMPARED = ("bstdndo_unguarded", "bstdndo_guarded", "cascade", "smc")
"""The controllers of the figures: BSTDNDO without and with the overshoot guard (whatever
the default), the cascade, the SMC."""
GUARD = OvershootGuard()
"""The overshoot guard of the guarded rows (its default thresholds)."""
MISMATCHES = (("K_v −20 %", {"meter_in_rated_flow": 0.8, "meter_out_rated_flow": 0.8}),
              ("β −30 %", {"bulk_modulus": 0.7}), ("m +10 %", {"moving_mass": 1.1}))
"""Perfect rigs that differ from the controllers' model (the issue's mismatch rows): the
fields scaled by the factors; and 300 N of Coulomb friction (:data:`COULOMB`)."""
COULOMB = 300.0
"""Coulomb friction of the friction mismatch row, N (the model has none)."""
LABELS = {"bstdndo_unguarded": "BSTDNDO", "bstdndo_guarded": "BSTDNDO + overshoot guard",
          "cascade": "cascade", "smc": "SMC"}
"""How the tables name the controllers."""


@dataclass(frozen=True)
class DropFigures:
    """One controller's §5.3 drop (and §5.2 tracking) in one setting.

    Attributes
    ----------
    label : str
        Which controller (and oracle).
    setting : str
        Which rig and options.
    first_swing : float
        Max overshoot after the drop, m (NaN: no number).
    plant_alone : float
        The same drop with both valves frozen at the run's pre-drop commands, m.
    duration : float
        Oscillation duration (±1 mm), s.
    u1_dwell : float
        Longest time u1 stayed beyond 0.5 the way the rod overshoots, s.
    tracking_error : float
        §5.2 max tracking error, m (NaN where not run).
    failures : int
        Runs without a number (drawn rigs; 0 or 1 for one run).
    aeration_time : float
        Time after the drop a chamber spent below the air-release pressure, s
        (:func:`~smehs_sym.paper.experiment_metrics.aeration_time`; NaN: no trajectory).
    """

    label: str
    setting: str
    first_swing: float
    plant_alone: float
    duration: float
    u1_dwell: float
    tracking_error: float = math.nan
    failures: int = 0
    aeration_time: float = math.nan


def _true_acceleration_error(x: np.ndarray, u: np.ndarray, load: float, rig: RigParameters,
                             nominal: RigParameters) -> float:
    """θ_i2 = plant acceleration − the controller's nominal one (no load), m/s²."""
    f = plant()
    actual = float(f.ode(x, np.r_[u, load, 0.0, 0.0, 0.0], rig.to_vector())[1])
    modelled = float(f.ode(x, np.r_[u, 0.0, 0.0, 0.0, 0.0], nominal.to_vector())[1])
    return actual - modelled


def injected_loop(truth: str = "both", late: int = 0, ads: bool = False,
                  rig: RigParameters = PAPER_RIG, duration: float = ORACLE_DURATION,
                  **controller_options) -> SimulationResult:
    """The §5.3 drop closed sample by sample, BSTDNDO given ``truth`` (module docstring).

    Parameters
    ----------
    truth : {"none", "load", "velocity", "both"}
        What is written into the controller before each step ("none": nothing, the
        controller as built by default; the loop then reproduces ``simulate``).
    late : int
        Samples by which the truth lags (0: the value at t_k; 1: at t_{k−1}).
    ads : bool
        With ADS (K_a the default) or without.
    rig : RigParameters
        The simulated rig (also the controller's model).
    duration : float
        Length of the run, s.
    **controller_options
        Passed to :func:`~smehs_sym.controllers.bstdndo.bstdndo_controller`.

    Returns
    -------
    SimulationResult
        The run on the sample grid (RK4, :data:`ORACLE_SUBSTEPS` substeps).

    Raises
    ------
    ValueError
        For an unknown ``truth`` or a negative ``late``.
    """
    if truth not in TRUTHS:
        raise ValueError(f"'truth' = {truth!r} must be one of {TRUTHS}")
    if late < 0:
        raise ValueError(f"'late' = {late!r} samples must not be negative")
    ads_gain = default_ads_gain(rig) if ads else 0.0
    if truth == "none":
        controller = bstdndo_controller(rig, ads_gain=ads_gain, **controller_options)
    else:
        with injected_estimates(velocity=truth in ("velocity", "both"),
                                load=truth in ("load", "both")):
            controller = bstdndo_controller(rig, ads_gain=ads_gain, **controller_options)
    scenario = damping_scenario(duration=duration)
    ts = controller.sample_time
    time, refs, load = scenario.sample(ts, controller.reference_names)
    ic = initial_condition(controller, scenario, rig, refs[0], float(load[0]))
    index = {n: controller.state_names.index(n) for n in INJECTED_STATES
             if n in controller.state_names}
    step, measure, pv = rk4_step_function(ts, ORACLE_SUBSTEPS), plant().measure, rig.to_vector()
    x, xc = np.array(ic.state, float), np.array(ic.controller_state, float)
    n = time.size - 1
    states, xcs, cmds, diags = [x], [xc], [], []
    truths: list[tuple[float, float]] = []
    u_prev = np.zeros(2)
    for k in range(n):
        # The truth at t_k: v(t_k), and θ_i2 with the load acting from t_k and the
        # spools where they are (the commands do not enter the acceleration).
        truths.append((x[1], _true_acceleration_error(x, u_prev, float(load[k]), rig, rig)))
        v_true, theta_true = truths[max(k - late, 0)]
        if truth in ("velocity", "both"):
            xc[index["injected_v_hat"]] = v_true
        if truth in ("load", "both"):
            xc[index["injected_theta_i2"]] = theta_true
        u, xc_next, d = controller.step(xc, measure(x), refs[k], controller.parameters)
        u_prev = np.array(u).ravel()
        x = np.array(step(x, np.r_[u_prev, load[k], 0.0, 0.0, 0.0], pv)).ravel()
        xc = np.array(xc_next).ravel()
        states.append(x)
        xcs.append(xc)
        cmds.append(u_prev)
        diags.append(np.array(d).ravel())
    refs_all = np.vstack([refs, np.column_stack(
        [scenario.references[r].evaluate(time[-1:]) for r in controller.reference_names])])
    return SimulationResult(
        time=time, states=np.array(states), commands=np.array(cmds), references=refs_all,
        load_force=np.asarray(load, float), controller_states=np.array(xcs),
        diagnostics=np.array(diags), state_names=STATES.names,
        reference_names=controller.reference_names,
        controller_state_names=controller.state_names,
        diagnostic_names=controller.diagnostic_names, controller_name=controller.name,
        scenario_name=scenario.name, solver="rk4", sample_time=ts, rig=rig,
        controller_parameters=controller.parameters)


def drop_figures(result: SimulationResult, label: str, setting: str) -> DropFigures:
    """First swing, plant alone, ±1 mm duration and u1 dwell of a §5.3 drop run.

    Parameters
    ----------
    result : SimulationResult
        A run of the damping scenario (the drop at its first load event).
    label, setting : str
        Names for the table.

    Returns
    -------
    DropFigures
        Without tracking error.
    """
    step_time = damping_scenario().load_force.event_times()[0]
    m = load_step_metrics(result, step_time, DEFAULT_SETTLING_BAND)
    k = int(np.argmin(np.abs(result.time - m.time_of_max_overshoot)))
    direction = 1.0 if result.position_error[k] >= 0 else -1.0
    dwell = command_excursion(result, step_time, "u1", OVERSHOOT_LEVEL, direction)
    alone = frozen_valve_response(result, step_time, solver="rk4")
    return DropFigures(label, setting, m.max_overshoot, alone.first_swing,
                       m.oscillation_duration, dwell.longest,
                       aeration_time=aeration_time(result, step_time))


ORACLE_CASES = (("none", 0, None), ("load", 0, None), ("velocity", 0, None),
                ("both", 0, None), ("both", 1, None), ("none", 0, GUARD), ("both", 0, GUARD))
"""(truth, late, overshoot guard) of the oracle rows."""


def oracle_bound(ads_cases: tuple[bool, ...] = (False, True)) -> tuple[DropFigures, ...]:
    """The oracle rows on the perfect rig (:data:`ORACLE_CASES`, without and with ADS).

    Parameters
    ----------
    ads_cases : tuple of bool
        Without and/or with ADS.

    Returns
    -------
    tuple[DropFigures, ...]
    """
    labels = {"none": "its own estimates", "load": "given the true θ_i2",
              "velocity": "given the true v", "both": "given the true v and θ_i2"}
    out = []
    for ads in ads_cases:
        for truth, late, guard in ORACLE_CASES:
            label = ("BSTDNDO + overshoot guard, " if guard is not None else "BSTDNDO, ") + \
                labels[truth] + (f", {late} sample late" if late else "")
            run = injected_loop(truth, late, ads, overshoot_guard=guard)
            out.append(drop_figures(run, label, "perfect rig, ADS" if ads else "perfect rig"))
    return tuple(out)


def _build(name: str, meter_out: str, realistic: bool, ads: bool):
    lag = RigEffects().pressure.time_constant if realistic else 0.0
    ads_gain = default_ads_gain(PAPER_RIG) if ads else 0.0
    if name.startswith("bstdndo_"):
        return bstdndo_controller(PAPER_RIG, meter_out=meter_out, ads_gain=ads_gain,
                                  pressure_sensor_lag=lag,
                                  overshoot_guard=GUARD if name == "bstdndo_guarded" else None)
    return CONTROLLERS[name].build(PAPER_RIG, 1e-3, meter_out, ads_gain,
                                   pressure_sensor_lag=lag)


def _nan(value) -> float:
    return math.nan if value is None else float(value)


def one_rig(rig: RigParameters, effects: RigEffects | None, ads: bool = False,
            controllers: tuple[str, ...] = COMPARED) -> dict[str, dict[str, float]]:
    """Every controller's drop and tracking figures on one rig, in SI.

    Parameters
    ----------
    rig : RigParameters
        The simulated rig (the controllers model the paper rig).
    effects : RigEffects or None
        The rig effects (None: the perfect rig).
    ads : bool
        The drop with ADS (the tracking run never has it: valve 2 open).
    controllers : tuple[str, ...]
        Names of :data:`COMPARED`.

    Returns
    -------
    dict
        Per controller: ``first_swing``, ``plant_alone``, ``duration``, ``u1_dwell``,
        ``tracking_error``, ``aeration_time`` (NaN where a run gave no number).
    """
    damping, tracking = damping_scenario(), tracking_scenario()
    step_time = damping.load_force.event_times()[0]
    realistic = effects is not None
    out = {}
    start = tracking_start(tracking, rig, 1e-3)  # the rig's, not the controller's
    for name in controllers:
        drop = load_step_outcome(_build(name, "regulate", realistic, ads), damping, rig,
                                 "rk4", True, step_time, DEFAULT_SETTLING_BAND, keep=False,
                                 effects=effects)
        track = tracking_outcome(_build(name, "full_open", realistic, False), start, rig,
                                 "rk4", True, keep=False, effects=effects)
        m, t = drop.metrics, track.metrics
        out[name] = {
            "first_swing": math.nan if m is None else m.max_overshoot,
            "plant_alone": math.nan if drop.plant_alone is None
            else drop.plant_alone.first_swing,
            "duration": math.nan if m is None else m.oscillation_duration,
            "u1_dwell": _nan(None if drop.u1_excursion is None
                             else drop.u1_excursion.longest),
            "tracking_error": math.nan if t is None else t.max_abs_error,
            "aeration_time": _nan(drop.aeration_time)}
    return out


_KEYS = ("first_swing", "plant_alone", "duration", "u1_dwell", "tracking_error",
         "aeration_time")


def _rows(results: list[dict[str, dict[str, float]]], setting: str,
          controllers: tuple[str, ...] = COMPARED) -> tuple[DropFigures, ...]:
    rows = []
    for name in controllers:
        s = {k: summarise([r[name][k] for r in results]) for k in _KEYS}
        rows.append(DropFigures(LABELS[name], setting,
                                *(s[k].median for k in _KEYS[:4]),
                                s["tracking_error"].median,
                                max(s["first_swing"].failures,
                                    s["tracking_error"].failures),
                                s["aeration_time"].median))
    return tuple(rows)


def _rig_batch(draws, batch: list[int]) -> list[dict]:
    return [one_rig(draws[i].rig, RigEffects(seed=draws[i].effects_seed)) for i in batch]


@dataclass(frozen=True)
class DwellStudy:
    """The oracle rows and the controllers' figures.

    Attributes
    ----------
    oracle : tuple[DropFigures, ...]
        :func:`oracle_bound`.
    figures : tuple[DropFigures, ...]
        :func:`dwell_figures`.
    runs, seed : int
        Drawn rigs and their seed.
    """

    oracle: tuple[DropFigures, ...]
    figures: tuple[DropFigures, ...]
    runs: int
    seed: int


def dwell_figures(runs: int = 20, seed: int = 0, workers: int = 1
                  ) -> tuple[DropFigures, ...]:
    """The controllers' figures: perfect rig without and with ADS, perfect rigs that
    differ from the model (:data:`MISMATCHES`, :data:`COULOMB`), the nominal realistic
    rig (seed :data:`NOMINAL_SEED`), and medians over ``runs`` drawn rigs.

    Parameters
    ----------
    runs : int
        Drawn rigs (0: none).
    seed : int
        Their seed (:func:`~smehs_sym.loop.monte_carlo.draw_rigs`).
    workers : int
        joblib workers.

    Returns
    -------
    tuple[DropFigures, ...]
    """
    rows = list(_rows([one_rig(PAPER_RIG, None)], "perfect rig"))
    rows += _rows([one_rig(PAPER_RIG, None, ads=True)], "perfect rig, ADS")
    for name, factors in MISMATCHES:
        rig = dataclasses.replace(PAPER_RIG, **{f: k * getattr(PAPER_RIG, f)
                                                for f, k in factors.items()})
        rows += _rows([one_rig(rig, None)], f"perfect rig, {name}")
    rows += _rows([one_rig(dataclasses.replace(PAPER_RIG, coulomb_friction=COULOMB), None)],
                  f"perfect rig, Coulomb {COULOMB:g} N")
    rows += _rows([one_rig(PAPER_RIG, RigEffects(seed=NOMINAL_SEED))],
                  f"realistic rig, seed {NOMINAL_SEED}")
    if runs > 0:
        draws = draw_rigs(runs, seed)
        flat = [r for part in run_batches(_rig_batch, draws, batches(runs, 2), workers)
                for r in part]
        rows += _rows(flat, f"{runs} drawn rigs (median)")
    return tuple(rows)


def dwell_study(runs: int = 20, seed: int = 0, workers: int = 1) -> DwellStudy:
    """Run the study (module docstring).

    Parameters
    ----------
    runs : int
        Drawn rigs of the Monte-Carlo part.
    seed : int
        Their seed.
    workers : int
        joblib workers.

    Returns
    -------
    DwellStudy
    """
    return DwellStudy(oracle_bound(), dwell_figures(runs, seed, workers), runs, seed)
