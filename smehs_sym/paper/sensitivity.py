"""Which rig gives the paper's numbers: the §5.3 load drop versus β_e and dead volume.

On the documented rig the plant alone (both valves frozen at their commands before the
50 kN → 0 drop, :func:`~smehs_sym.loop.plant_alone.frozen_valve_response`) swings about
5.7 mm; the paper measured a 15.2 mm overshoot without ADS. Either its rig was softer
(lower effective bulk modulus, larger dead volumes: a lower, less damped hydraulic mode)
or its controller added motion. :func:`rig_sensitivity` computes, on a grid of β_e and
dead volume (both chambers), with BSTDNDO designed on that same rig (its model matches
the plant), the plant-alone first swing and the closed loop's overshoot and oscillation
duration without and with ADS; :func:`release_sensitivity` the plant-alone swing and
the overshoot versus the time the load takes to fall (``RigEffects.load_release``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from smehs_sym.controllers.bstdndo import bstdndo_controller
from smehs_sym.loop.metrics import DEFAULT_SETTLING_BAND
from smehs_sym.loop.rig_effects import LoadRelease, RigEffects
from smehs_sym.paper.constants import PAPER_RESULTS, default_ads_gain
from smehs_sym.paper.experiments import load_step_outcome
from smehs_sym.paper.scenarios import DAMPING_LOAD_STEP_TIME, damping_scenario
from smehs_sym.plant.params import PAPER_RIG, RigParameters

DEFAULT_BULK_MODULI = (0.35e9, 0.5e9, 0.7e9, 1.0e9, 1.4e9)
"""β_e of the grid, Pa (0.35–1.4 GPa: heavily aerated to stiff oil)."""
DEFAULT_DEAD_VOLUMES = (1e-4, 2e-4, 4e-4, 7e-4, 1e-3)
"""Dead volume of each chamber on the grid, m³ (0.1–1 L)."""
DEFAULT_RELEASE_TIMES = (0.0, 0.002, 0.005, 0.01, 0.02)
"""Load release ramps of :func:`release_sensitivity`, s."""
MATCH_TOLERANCE = 0.2
"""A computed number within ±20 % of the paper's counts as matching it."""


def paper_value(metric: str, which: str) -> float:
    """The paper's ``proposed`` or ``baseline`` value of ``metric`` (its units).

    Parameters
    ----------
    metric : str
        A metric of :data:`smehs_sym.paper.constants.PAPER_RESULTS`.
    which : str
        ``"proposed"``; anything else gives the baseline.

    Returns
    -------
    float
        The value in the paper's unit (mm or s).

    Raises
    ------
    StopIteration
        If the paper reports no such metric.
    """
    p = next(p for p in PAPER_RESULTS if p.metric == metric)
    return p.proposed if which == "proposed" else p.baseline


@dataclass(frozen=True)
class SensitivityPoint:
    """The §5.3 drop on one rig (SI units; NaN where a run gave no number).

    Attributes
    ----------
    bulk_modulus, dead_volume : float
        β_e (Pa) and each chamber's dead volume (m³).
    release_time : float
        Ramp of the load's fall, s (0: a step).
    natural_frequency : float
        Hydraulic natural frequency at the drop's position with both chambers closed,
        √(β_e(A1²/V1 + A2²/V2)/m), rad/s.
    plant_alone : float
        First swing of the plant with the valves frozen, m.
    overshoot_without, overshoot_with : float
        Max |x_L − x_d| after the drop, BSTDNDO without / with ADS, m.
    duration_without, duration_with : float
        Oscillation durations (±band), s.
    status : str
        ``ok`` or what went wrong.
    """

    bulk_modulus: float
    dead_volume: float
    release_time: float
    natural_frequency: float
    plant_alone: float
    overshoot_without: float
    overshoot_with: float
    duration_without: float
    duration_with: float
    status: str

    def matches(self) -> dict[str, bool]:
        """Which of the paper's §5.3 numbers this rig reproduces within ±20 %.

        Returns
        -------
        dict of str to bool
            Per criterion (plant alone at least 0.8 × 15.2 mm, overshoot and duration
            without and with ADS), whether it matches.
        """
        def near(value: float, target: float) -> bool:
            return math.isfinite(value) and abs(value - target) <= MATCH_TOLERANCE * target

        return {
            "plant alone >= 15.2 mm": (math.isfinite(self.plant_alone) and
                                       self.plant_alone * 1e3 >= (1 - MATCH_TOLERANCE)
                                       * paper_value("max overshoot", "baseline")),
            "overshoot without ADS": near(self.overshoot_without * 1e3,
                                          paper_value("max overshoot", "baseline")),
            "overshoot with ADS": near(self.overshoot_with * 1e3,
                                       paper_value("max overshoot", "proposed")),
            "duration without ADS": near(self.duration_without,
                                         paper_value("oscillation duration", "baseline")),
            "duration with ADS": near(self.duration_with,
                                      paper_value("oscillation duration", "proposed")),
        }


def _closed_chamber_frequency(rig: RigParameters, position: float) -> float:
    v1 = rig.dead_volume_cap + rig.piston_area * position
    v2 = rig.dead_volume_rod + rig.annulus_area * (rig.stroke - position)
    k = rig.bulk_modulus * (rig.piston_area**2 / v1 + rig.annulus_area**2 / v2)
    return math.sqrt(k / rig.moving_mass)


def drop_point(rig: RigParameters, *, release_time: float = 0.0, solver: str = "rk4",
               compiled: bool = True, duration: float = 3.0,
               band: float = DEFAULT_SETTLING_BAND) -> SensitivityPoint:
    """The §5.3 drop on ``rig`` with BSTDNDO designed on ``rig`` (default gains).

    Parameters
    ----------
    rig : RigParameters
        The rig, both plant and the controller's model.
    release_time : float
        Ramp of the load's fall, s (0: a step, no rig effects).
    solver : str
        Plant integrator.
    compiled : bool
        Compile the runs to C.
    duration : float
        Length of the damping run, s.
    band : float
        Band of the oscillation-duration metric, m.

    Returns
    -------
    SensitivityPoint
        Plant-alone swing, overshoots (m) and durations (s) without and with ADS;
        NaN and a status where a run gave no number.
    """
    scenario = damping_scenario(duration=duration)
    step_time = DAMPING_LOAD_STEP_TIME
    effects = (None if release_time == 0.0 else RigEffects(
        pressure=None, position=None, valves=None,
        load_release=LoadRelease("ramp", release_time)))
    position = float(scenario.references["x_d"].evaluate(np.array(step_time)))
    outcomes = {}
    for label, gain in (("without", 0.0), ("with", default_ads_gain(rig))):
        c = bstdndo_controller(rig, sample_time=1e-3, meter_out="regulate", ads_gain=gain)
        outcomes[label] = load_step_outcome(c, scenario, rig, solver, compiled, step_time, band,
                                     keep=False, effects=effects)

    def get(o, attr):
        return math.nan if o.metrics is None else float(getattr(o.metrics, attr))

    w, a = outcomes["without"], outcomes["with"]
    status = "; ".join(f"{k} ADS: {o.run.status} ({o.run.reason})"
                       for k, o in outcomes.items() if o.run.status != "ok") or "ok"
    return SensitivityPoint(
        bulk_modulus=rig.bulk_modulus, dead_volume=rig.dead_volume_cap,
        release_time=release_time,
        natural_frequency=_closed_chamber_frequency(rig, position),
        plant_alone=(math.nan if w.plant_alone is None else w.plant_alone.first_swing),
        overshoot_without=get(w, "max_overshoot"), overshoot_with=get(a, "max_overshoot"),
        duration_without=get(w, "oscillation_duration"),
        duration_with=get(a, "oscillation_duration"), status=status)


@dataclass(frozen=True)
class RigSensitivity:
    """The grid (row-major: bulk moduli outer, dead volumes inner) and the release
    sweep on the base rig.

    Attributes
    ----------
    bulk_moduli : tuple of float
        β_e of the grid, Pa.
    dead_volumes : tuple of float
        Dead volume of each chamber on the grid, m³.
    grid : tuple of SensitivityPoint
        One point per (β_e, V0), bulk moduli outer.
    release : tuple of SensitivityPoint
        One point per release time on the base rig.
    base : RigParameters
        The rig the grid varies.
    """

    bulk_moduli: tuple[float, ...]
    dead_volumes: tuple[float, ...]
    grid: tuple[SensitivityPoint, ...]
    release: tuple[SensitivityPoint, ...]
    base: RigParameters

    def at(self, bulk_modulus: float, dead_volume: float) -> SensitivityPoint:
        """The grid point of (β_e, V0).

        Parameters
        ----------
        bulk_modulus : float
            β_e, Pa (exactly a grid value).
        dead_volume : float
            V0, m³ (exactly a grid value).

        Returns
        -------
        SensitivityPoint
            That grid point.

        Raises
        ------
        KeyError
            If the pair is not on the grid.
        """
        for p in self.grid:
            if p.bulk_modulus == bulk_modulus and p.dead_volume == dead_volume:
                return p
        raise KeyError((bulk_modulus, dead_volume))

    def matching(self, criterion: str) -> list[SensitivityPoint]:
        """The grid points that match the paper by ``criterion``
        (a key of :meth:`SensitivityPoint.matches`).

        Parameters
        ----------
        criterion : str
            A key of :meth:`SensitivityPoint.matches`.

        Returns
        -------
        list of SensitivityPoint
            The matching grid points, in grid order.

        Raises
        ------
        KeyError
            For an unknown criterion.
        """
        return [p for p in self.grid if p.matches()[criterion]]


def rig_sensitivity(base: RigParameters = PAPER_RIG,
                    bulk_moduli: Sequence[float] = DEFAULT_BULK_MODULI,
                    dead_volumes: Sequence[float] = DEFAULT_DEAD_VOLUMES,
                    release_times: Sequence[float] = DEFAULT_RELEASE_TIMES,
                    **kw) -> RigSensitivity:
    """:func:`drop_point` on the β_e × V0 grid (both dead volumes V0) and along the
    release times on ``base``.

    Parameters
    ----------
    base : RigParameters
        The rig the grid varies.
    bulk_moduli : sequence of float
        β_e values, Pa.
    dead_volumes : sequence of float
        Dead volumes of each chamber, m³.
    release_times : sequence of float
        Load release ramps on ``base``, s.
    **kw
        Passed on to :func:`drop_point` (``solver``, ``compiled``, ``duration``, ``band``).

    Returns
    -------
    RigSensitivity
        The grid and the release sweep.
    """
    grid = tuple(drop_point(dataclasses.replace(base, bulk_modulus=float(b),
                                                dead_volume_cap=float(v),
                                                dead_volume_rod=float(v)), **kw)
                 for b in bulk_moduli for v in dead_volumes)
    release = tuple(drop_point(base, release_time=float(t), **kw) for t in release_times)
    return RigSensitivity(tuple(map(float, bulk_moduli)), tuple(map(float, dead_volumes)),
                          grid, release, base)
