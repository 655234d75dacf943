"""What the BSTDNDO gains promise after a load drop, and what the rig does to it.

:func:`design_study` measures, for a small (linear) and the paper's 50 kN drop and for
both ``disturbance_rates`` options, the design's peak error
(:func:`~smehs_sym.controllers.design_response.design_load_response`) beside the
sampled loop on the paper rig (Ts = 1 ms) and on a rig whose valves are 10× faster at
Ts = 0.1 ms (where the design's static-valve, continuous-time assumptions nearly hold).
It adds what decides the default: the command chatter of each option under the
position sensor's noise, whether each holds the tracking experiment on the rig with
all its effects (:class:`~smehs_sym.loop.rig_effects.RigEffects`), and the overshoot of
the §5.3 drop at the paper's and the default observer speeds.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from smehs_sym.controllers.bstdndo import bstdndo_controller
from smehs_sym.controllers.design_response import DISTURBANCE_RATES, design_load_response
from smehs_sym.controllers.presets import PAPER_FRONT_END
from smehs_sym.loop.metrics import load_step_metrics, tracking_metrics
from smehs_sym.loop.oscillation import loop_verdict
from smehs_sym.loop.rig_effects import PositionSensor, RigEffects
from smehs_sym.loop.scenarios import Constant, PiecewiseConstant, Scenario
from smehs_sym.loop.simulate import SimulationError, simulate
from smehs_sym.paper.constants import PAPER_POINT
from smehs_sym.paper.scenarios import (
    DAMPING_LOAD_STEP_TIME,
    TRACKING_LOAD,
    damping_scenario,
    tracking_scenario,
)
from smehs_sym.plant.params import PAPER_RIG, RigParameters

DROPS = (2e3, PAPER_POINT.load_force)
"""Load drops of the study, N: 2 kN (linear regime) and the paper's 50 kN."""
FAST_VALVE_FACTOR = 10.0
"""How much faster both valves are on the 'fast valve' rig."""
FAST_SAMPLE_TIME = 1e-4
"""Ts of the 'fast valve' runs, s."""
HOLD_P2 = PAPER_POINT.p2
"""p2 set-point of the drop and noise runs, Pa (the paper's 25 bar)."""


@dataclass(frozen=True)
class DesignRow:
    """One load drop and option: the promise and the rig.

    Attributes
    ----------
    drop : float
        Load drop, N.
    disturbance_rates : str
        ``"held"`` or ``"observed"``.
    promise : float
        The design's peak |e1|, m.
    sampled : float
        Peak |e1| of the sampled loop on the rig, Ts = 1 ms, m.
    fast_valve : float
        Peak |e1| with valves :data:`FAST_VALVE_FACTOR` faster and Ts =
        :data:`FAST_SAMPLE_TIME`, m.
    """

    drop: float
    disturbance_rates: str
    promise: float
    sampled: float
    fast_valve: float


@dataclass(frozen=True)
class OptionCost:
    """What an option costs on a real rig.

    Attributes
    ----------
    disturbance_rates : str
    chatter_clean, chatter_rig : float
        Standard deviation of the sample-to-sample change of u1 over the tracking
        experiment (§5.2) on the ideal rig and on the rig with every effect
        (:class:`~smehs_sym.loop.rig_effects.RigEffects`: sensors, valve threshold and
        hysteresis, Δ signals), normalised command.
    tracking_status : str
        ``"ok"``, ``"unstable"`` or ``"failed"``: the verdict of the run with every
        rig effect.
    tracking_error : float
        Its max tracking error, m (NaN if it failed).
    hold_chatter, hold_error : float
        Holding 100 mm against 50 kN with the position sensor's noise and quantisation
        only: the standard deviation of u1's change per sample (normalised) and of the
        position error (m), over the last 0.5 s of 1 s.
    """

    disturbance_rates: str
    chatter_clean: float
    chatter_rig: float
    tracking_status: str
    tracking_error: float
    hold_chatter: float
    hold_error: float


@dataclass(frozen=True)
class DesignStudy:
    """The study's rows, the option costs and the §5.3 overshoots by observer speed.

    Attributes
    ----------
    rows : tuple[DesignRow, ...]
    costs : tuple[OptionCost, ...]
    overshoot_paper_eta, overshoot_default_eta : float
        §5.3 drop without ADS, default BSTDNDO with the paper's observer gains
        (η_i2 = 200, η_i3 = η_o1 = 100 1/s) and with the defaults, m.
    eta_paper, eta_default : float
        The two η_i2, 1/s.
    """

    rows: tuple[DesignRow, ...]
    costs: tuple[OptionCost, ...]
    overshoot_paper_eta: float
    overshoot_default_eta: float
    eta_paper: float
    eta_default: float


def _fast_rig(rig: RigParameters) -> RigParameters:
    f = FAST_VALVE_FACTOR
    return dataclasses.replace(
        rig, meter_in_valve_natural_frequency=f * rig.meter_in_valve_natural_frequency,
        meter_out_valve_natural_frequency=f * rig.meter_out_valve_natural_frequency)


def _drop_scenario(drop: float, step: float = 0.1, duration: float = 0.4) -> Scenario:
    return Scenario("design_drop", duration, {"x_d": Constant(0.1),
                                              "p2_set": Constant(HOLD_P2)},
                    PiecewiseConstant((0.0, step), (TRACKING_LOAD, TRACKING_LOAD - drop)),
                    HOLD_P2, description=f"hold 100 mm, {drop / 1e3:g} kN drop at {step} s")


def sampled_peak(rig: RigParameters, sample_time: float, drop: float, mode: str,
                 step: float = 0.1) -> tuple[float, float]:
    """(sampled-loop peak, design peak) of |e1| after ``drop`` N at ``step`` s, m.

    Parameters
    ----------
    rig : RigParameters
        Plant and controller model.
    sample_time : float
        Ts, s.
    drop : float
        Load drop, N.
    mode : {"held", "observed"}
        ``disturbance_rates`` of the controller and the design.
    step : float
        When the load drops, s.

    Returns
    -------
    tuple of float
        The peak of the error change after the drop in the simulated loop, and the
        design's peak, m.
    """
    c = bstdndo_controller(rig, sample_time=sample_time, meter_out="regulate",
                           disturbance_rates=mode)
    result = simulate(c, _drop_scenario(drop, step), rig, solver="rk4")
    e = result.position_error
    before = e[np.searchsorted(result.time, step) - 1]
    peak = float(np.max(np.abs(e[result.time >= step] - before)))
    return peak, design_load_response(c, -drop, disturbance_rates=mode).peak


def _hold_noise(mode: str, rig: RigParameters) -> tuple[float, float]:
    c = bstdndo_controller(rig, meter_out="regulate", disturbance_rates=mode)
    hold = Scenario("hold", 1.0, {"x_d": Constant(0.1), "p2_set": Constant(HOLD_P2)},
                    PiecewiseConstant((0.0,), (TRACKING_LOAD,)), HOLD_P2)
    noisy = dataclasses.replace(RigEffects.off(), position=PositionSensor())
    r = simulate(c, hold, rig, solver="rk4", effects=noisy)
    late = r.time[:-1] >= 0.5
    return (float(np.std(np.diff(r.signal("u1")[late]))),
            float(np.std(r.position_error[:-1][late])))


def _tracking(mode: str, rig: RigParameters, effects: RigEffects
              ) -> tuple[str, float, float]:
    """(verdict, max error m, u1 change std) of the tracking experiment."""
    c = bstdndo_controller(rig, meter_out="full_open", disturbance_rates=mode)
    try:
        r = simulate(c, tracking_scenario(), rig, solver="rk4", effects=effects)
    except SimulationError:
        return "failed", float("nan"), float("nan")
    status = "ok" if loop_verdict(r).stable else "unstable"
    return (status, tracking_metrics(r).max_abs_error,
            float(np.std(np.diff(r.signal("u1")))))


def _damping_overshoot(rig: RigParameters, **kwargs) -> float:
    c = bstdndo_controller(rig, meter_out="regulate", **kwargs)
    r = simulate(c, damping_scenario(), rig, solver="rk4")
    return load_step_metrics(r, DAMPING_LOAD_STEP_TIME).max_overshoot


def design_study(rig: RigParameters = PAPER_RIG, drops: tuple[float, ...] = DROPS
                 ) -> DesignStudy:
    """Run the study (about two minutes of fixed-step simulation).

    Parameters
    ----------
    rig : RigParameters
        The plant, also the controllers' model.
    drops : tuple of float
        Load drops, N.

    Returns
    -------
    DesignStudy
    """
    rows = []
    for drop in drops:
        for mode in DISTURBANCE_RATES:
            sampled, promise = sampled_peak(rig, 1e-3, drop, mode)
            fast, _ = sampled_peak(_fast_rig(rig), FAST_SAMPLE_TIME, drop, mode)
            rows.append(DesignRow(drop, mode, promise, sampled, fast))
    costs = []
    for mode in DISTURBANCE_RATES:
        _s, _e, clean = _tracking(mode, rig, RigEffects.off())
        status, error, chatter = _tracking(mode, rig, RigEffects())
        costs.append(OptionCost(mode, clean, chatter, status, error,
                                *_hold_noise(mode, rig)))
    default_eta = bstdndo_controller(rig).parameters[
        bstdndo_controller(rig).parameter_names.index("eta_i2")]
    return DesignStudy(tuple(rows), tuple(costs),
                       _damping_overshoot(rig, front_end=PAPER_FRONT_END),
                       _damping_overshoot(rig), PAPER_FRONT_END.eta_i2, float(default_eta))
