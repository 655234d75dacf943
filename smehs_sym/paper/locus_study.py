"""Pole loci of the linearised rig at the paper's operating point, as data.

* K_a: the poles of the ideal-ADS linearisation (p2 = p2_set + K_a·ẍ_L, a DAE with p2
  eliminated) at every K_a — a parameter locus — and python-control's root locus of
  G(s) = −s²·X_L(s)/P2(s) of the reduced meter-in model, whose closed-loop poles are the
  roots of 1 + K_a·G(s) = 0. The two routes must coincide (their distance is kept).
* Rod position and load force: poles of the full 8-state plant (valves held).
* Backstepping gains k1, k2, k3 (each scaled about the paper's value, the others at
  the paper's values): poles of the linearised sampled closed loop.

Tables and figures of these data: :mod:`smehs_sym.presentation.locus`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import control
import numpy as np

from smehs_sym.docstrings import fill_from
from smehs_sym.linear import linearize
from smehs_sym.linear.locus import (
    PoleLocus,
    gain_locus,
    locus_distance,
    parameter_locus,
    track_branches,
)
from smehs_sym.loop.linear_loop import linearized_loop
from smehs_sym.paper.bode_study import paper_controllers
from smehs_sym.paper.constants import PAPER_POINT
from smehs_sym.paper.damping_study import OP_DOCS
from smehs_sym.plant.operating_point import OperatingPoint, solve_operating_point
from smehs_sym.plant.params import RigParameters

#: Largest ADS gain of the locus, as added mass K_a·A2 (kg).
MAX_ADDED_MASS_KG = 1000.0


@dataclass(frozen=True)
class GainSweep:
    """Closed-loop poles as one controller gain varies (the others fixed).

    ``left_out`` are the values at which the loop had no equilibrium (or the gain was
    refused by the controller's validation), with the reason.

    Attributes
    ----------
    gain_name : str
        The swept controller parameter (``k1``, ``k2`` or ``k3``).
    paper_value : float
        Its paper value, 1/s.
    locus : PoleLocus
        Closed-loop z-plane poles at the values that worked (unit 1/s, sampled).
    left_out : tuple of (float, str)
        ``(value in 1/s, reason)`` of the values left out.
    """

    gain_name: str
    paper_value: float
    locus: PoleLocus
    left_out: tuple[tuple[float, str], ...] = ()


@dataclass(frozen=True)
class LocusAnalysis:
    """Everything the root-locus report shows, as data.

    Attributes
    ----------
    operating_point : OperatingPoint
        The paper's operating point.
    ka_parameter : PoleLocus
        Poles of the ideal-ADS linearisation at every K_a (Pa·s²/m).
    ka_root_locus : PoleLocus
        python-control's root locus of G = −s²·X_L/P2 at the same gains.
    ka_distance : float
        :func:`smehs_sym.linear.locus.locus_distance` of the two (relative).
    position, load : PoleLocus
        Poles of the full plant along the stroke and along the load.
    gain_sweeps : tuple of GainSweep
        Closed-loop poles as the backstepping gains vary (empty if unavailable).
    gain_unavailable : str or None
        Why there are no gain sweeps.
    """

    operating_point: OperatingPoint
    ka_parameter: PoleLocus
    ka_root_locus: PoleLocus
    ka_distance: float
    position: PoleLocus
    load: PoleLocus
    gain_sweeps: tuple[GainSweep, ...]
    gain_unavailable: str | None


def ka_values(rig: RigParameters, fast: bool = False) -> np.ndarray:
    """K_a (Pa·s²/m) from 0 to an added mass of MAX_ADDED_MASS_KG, denser near 0.

    Parameters
    ----------
    rig : RigParameters
        The rig.
    fast : bool
        25 instead of 120 values.

    Returns
    -------
    numpy.ndarray
        K_a, Pa·s²/m, for added masses 1000·t² kg, t uniform in [0, 1].
    """
    n = 25 if fast else 120
    masses = MAX_ADDED_MASS_KG * np.linspace(0.0, 1.0, n) ** 2
    return np.array([linearize.ka_from_added_mass(m, rig) for m in masses])


@fill_from(OP_DOCS)
def ads_loop_gain_system(op: OperatingPoint) -> control.StateSpace:
    """G(s) = −A_L(s)/P2(s) = −s²·X_L(s)/P2(s) of the reduced meter-in model.

    With p2 = p2_set + K_a·a_L fed back (ideal ADS, eq. 11), the closed loop's poles are
    the roots of 1 − K_a·A_L/P2 = 1 + K_a·G = 0: K_a enters as a loop gain.

    {{op}}

    Returns
    -------
    control.StateSpace
        The SISO system p2 (Pa) → −a_L (m/s²).
    """
    red = linearize.reduced_meter_in_model(op).state_space()
    return -red[red.output_labels.index("a_L"), red.input_labels.index("p2")]


@fill_from(OP_DOCS)
def ka_loci(op: OperatingPoint, values: np.ndarray) -> tuple[PoleLocus, PoleLocus, float]:
    """The K_a locus by both routes and their distance.

    {{op}}
    values : numpy.ndarray
        K_a values, Pa·s²/m.

    Returns
    -------
    tuple
        ``(parameter locus, root locus, relative distance)`` (two PoleLocus and a
        float).
    """
    par = parameter_locus(lambda ka: linearize.ideal_ads_model(op, ka=ka).A, values,
                          "K_a", linearize.KA_UNIT)
    rl = gain_locus(ads_loop_gain_system(op), values, "K_a", linearize.KA_UNIT)
    return par, rl, locus_distance(par, rl)


def position_values(rig: RigParameters, fast: bool = False) -> np.ndarray:
    """Rod positions 5 % … 95 % of the stroke, m (including the paper's 140 mm).

    Parameters
    ----------
    rig : RigParameters
        The rig.
    fast : bool
        12 instead of 40 positions (plus the paper's).

    Returns
    -------
    numpy.ndarray
        Sorted unique positions, m.
    """
    n = 12 if fast else 40
    v = np.linspace(0.05, 0.95, n) * rig.stroke
    return np.unique(np.append(v, PAPER_POINT.position))


def load_values(rig: RigParameters, fast: bool = False) -> np.ndarray:
    """Load forces from 0 to 95 % of what the supply can hold at p2 = 25 bar, N.

    Parameters
    ----------
    rig : RigParameters
        The rig.
    fast : bool
        12 instead of 40 loads (plus the paper's, if holdable).

    Returns
    -------
    numpy.ndarray
        Sorted load forces, N; f_max = p_s·A1 − 25 bar·A2.
    """
    f_max = (rig.supply_pressure * rig.piston_area
             - PAPER_POINT.p2 * rig.annulus_area)
    n = 12 if fast else 40
    v = np.linspace(0.0, 0.95 * f_max, n)
    load = PAPER_POINT.load_force
    return np.unique(np.append(v, load)) if load < f_max else v


def plant_locus(rig: RigParameters, values: np.ndarray, name: str, unit: str,
                op_at: Callable[[float], OperatingPoint]) -> PoleLocus:
    """Poles of the full plant linearised at ``op_at(v)`` for every value.

    Parameters
    ----------
    rig : RigParameters
        The rig.
    values : numpy.ndarray
        The parameter's values, in ``unit``.
    name : str
        The parameter's name (e.g. ``"x_L"``).
    unit : str
        Its SI unit (e.g. ``"m"``).
    op_at : callable
        ``value -> OperatingPoint`` to linearise at.

    Returns
    -------
    PoleLocus
        Continuous-time poles (1/s) per value, branches tracked.

    Raises
    ------
    OperatingPointError
        If ``op_at`` cannot solve a value.
    """
    return parameter_locus(lambda v: linearize.linearize_plant(op_at(v)).A, values, name, unit)


def locus_study(rig: RigParameters, *, fast: bool = False,
                gain_builder: Callable[[OperatingPoint, bool], Sequence[GainSweep]] | None
                = None) -> LocusAnalysis:
    """Compute every locus at the paper's operating point.

    ``gain_builder(op, fast)`` gives the backstepping-gain sweeps (default
    :func:`gain_sweeps`); it raises ``LookupError`` with the reason if the controller is
    not available.

    Parameters
    ----------
    rig : RigParameters
        The rig; the paper's operating point is solved on it.
    fast : bool
        Fewer points on every locus.
    gain_builder : callable, optional
        ``(op, fast) -> sweeps``; default :func:`gain_sweeps`.

    Returns
    -------
    LocusAnalysis
        The K_a loci by both routes and their distance, the position and load loci, the
        gain sweeps (or why not).

    Raises
    ------
    OperatingPointError
        If the rig cannot hold the paper's operating point (or a point of the loci).
    """
    op = PAPER_POINT.solve(rig)
    par, rl, dist = ka_loci(op, ka_values(rig, fast))
    pos = plant_locus(rig, position_values(rig, fast), "x_L", "m",
                      lambda x: solve_operating_point(x, 0.0, PAPER_POINT.load_force,
                                                     PAPER_POINT.p2, rig))
    load = plant_locus(rig, load_values(rig, fast), "f_L", "N",
                       lambda f: solve_operating_point(PAPER_POINT.position, 0.0, f,
                                                       PAPER_POINT.p2, rig))
    builder = gain_builder or gain_sweeps
    try:
        sweeps, why = tuple(builder(op, fast)), None
    except LookupError as exc:
        sweeps, why = (), str(exc)
    return LocusAnalysis(op, par, rl, dist, pos, load, sweeps, why)


#: Backstepping gains swept, each scaled by 2^(-2 … 2) about the paper's value.
SWEPT_GAINS: tuple[str, ...] = ("k1", "k2", "k3")


def gain_factors(fast: bool = False) -> np.ndarray:
    """Scale factors of a swept gain: 1/4 … 4, log-spaced, including 1.

    Parameters
    ----------
    fast : bool
        5 instead of 17 factors.

    Returns
    -------
    numpy.ndarray
        2^t for t evenly spaced in [−2, 2], dimensionless.
    """
    return 2.0 ** np.linspace(-2.0, 2.0, 5 if fast else 17)


@fill_from(OP_DOCS)
def gain_sweeps(op: OperatingPoint, fast: bool) -> list[GainSweep]:
    """Closed-loop poles of the linearised BSTDNDO loop as k1, k2, k3 vary.

    The loop is the paper-gain BSTDNDO with the meter-out pressure regulator (no ADS)
    of :func:`~smehs_sym.paper.bode_study.paper_controllers`, linearised as in the Bode
    study; each
    gain is scaled with the others at the paper's values. The equilibrium found at the
    paper's gains is the starting point at the others.

    {{op}}
    fast : bool
        5 instead of 17 factors per gain.

    Returns
    -------
    list of GainSweep
        One per gain of :data:`SWEPT_GAINS` that gave at least one value.

    Raises
    ------
    LookupError
        If the controller has no equilibrium at ``op``.
    """
    name, ctrl = paper_controllers(op.rig)[0]
    lin0, _ = linearized_loop(op, ctrl)
    out = []
    for gain in SWEPT_GAINS:
        k = ctrl.parameter_names.index(gain)
        paper = float(ctrl.parameters[k])
        values, sets, left_out = [], [], []
        for factor in gain_factors(fast):
            pc = ctrl.parameters.copy()
            pc[k] = paper * factor
            try:
                _, sl = linearized_loop(op, ctrl.with_parameters(pc), initial_state=lin0.state)
            except (LookupError, ValueError) as exc:
                left_out.append((paper * factor, str(exc)))
                continue
            values.append(paper * factor)
            sets.append(np.asarray(sl.closed_loop.poles(), dtype=complex))
        if values:
            loc = PoleLocus(gain, "1/s", np.array(values), track_branches(sets),
                            ctrl.sample_time)
            out.append(GainSweep(gain, paper, loc, tuple(left_out)))
    return out
