"""Bode diagrams of the linearised rig and the margins of the BSTDNDO loop, as data.

At the paper's operating point (:data:`~smehs_sym.paper.constants.PAPER_POINT`):

* valve command u1 → rod position x_L of the full 8-state plant (valve 2 held);
* load force f_L → x_L, the dynamic compliance, of the full plant (both valves held);
* f_L → x_L with the ideal active damping (ADS, p2 = p2_set + K_a·ẍ_L) for several K_a;
* the paper-gain BSTDNDO controller's sampled loop with the plant, broken at the
  meter-in valve command u1 (margins, bandwidth of x_d → x_L).

Tables and figures of these data: :mod:`smehs_sym.presentation.bode`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from smehs_sym.controllers.bstdndo import bstdndo_controller
from smehs_sym.linear import linearize
from smehs_sym.linear.frequency import (
    FrequencyResponse,
    LoopMargins,
    frequency_response,
    loop_margins,
)
from smehs_sym.linear.modes import lightly_damped_pair
from smehs_sym.loop.linear_loop import linearized_loop
from smehs_sym.paper.constants import PAPER_POINT, default_ads_gain
from smehs_sym.paper.damping_study import DEFAULT_ADDED_MASSES as ADDED_MASSES_KG
from smehs_sym.plant.operating_point import OperatingPoint
from smehs_sym.plant.params import RigParameters


@dataclass(frozen=True)
class LoopAnalysis:
    """A linearised sampled closed loop and its margins.

    Attributes
    ----------
    name : str
        Which controller(s).
    loop : FrequencyResponse
        L(e^{jωTs}) broken at u1 (see :func:`smehs_sym.loop.linear_loop.sampled_loop`).
    tracking : FrequencyResponse
        Closed loop x_d → x_L.
    margins : LoopMargins
    note : str
        How it was obtained (gains, equilibrium residual).
    compliance : FrequencyResponse or None
        Closed loop f_L → x_L: the dynamic compliance of the controlled rod.
    """

    name: str
    loop: FrequencyResponse
    tracking: FrequencyResponse
    margins: LoopMargins
    note: str
    compliance: FrequencyResponse | None = None


@dataclass(frozen=True)
class BodeAnalysis:
    """Everything the Bode report shows, as data.

    Attributes
    ----------
    operating_point : OperatingPoint
        The paper's operating point solved on the rig.
    valve_to_position : FrequencyResponse
        u1 → x_L of the full plant, valve 2 held (m per unit command).
    compliance : FrequencyResponse
        f_L → x_L of the full plant, both valves held (m/N).
    compliance_ads : tuple of (float, FrequencyResponse)
        ``(K_a in Pa·s²/m, f_L → x_L with ideal ADS)`` per ADS gain (m/N).
    hydraulic_poles : numpy.ndarray
        The lightly damped pair of the full plant, rad/s (complex; empty if none).
    loops : tuple of LoopAnalysis
        The controller loops (empty when they could not be computed).
    loop_unavailable : str or None
        Why the loops could not be computed, or None.
    """

    operating_point: OperatingPoint
    valve_to_position: FrequencyResponse
    compliance: FrequencyResponse
    compliance_ads: tuple[tuple[float, FrequencyResponse], ...]
    hydraulic_poles: np.ndarray
    loops: tuple[LoopAnalysis, ...]
    loop_unavailable: str | None


def frequency_grid(fast: bool = False) -> np.ndarray:
    """Angular frequencies of the plant's Bode diagrams: 0.1 Hz … 1 kHz, rad/s.

    Parameters
    ----------
    fast : bool
        150 instead of 500 frequency points.

    Returns
    -------
    numpy.ndarray
        Log-spaced angular frequencies from 2π·0.1 to 2π·1000 rad/s.
    """
    return 2 * math.pi * np.logspace(-1, 3, 150 if fast else 500)


def ads_gains(rig: RigParameters,
              added_masses: Sequence[float] = ADDED_MASSES_KG) -> tuple[float, ...]:
    """SI ADS gains K_a (Pa·s²/m) for the added masses ``added_masses`` (kg).

    Parameters
    ----------
    rig : RigParameters
        The rig (its annulus area A2, m²).
    added_masses : sequence of float
        Masses m_a = K_a·A2 the ADS should add, kg.

    Returns
    -------
    tuple of float
        K_a = m_a / A2 per mass, Pa·s²/m.
    """
    return tuple(linearize.ka_from_added_mass(m, rig) for m in added_masses)


def bode_study(rig: RigParameters, *, fast: bool = False,
               loop_builder: Callable[[OperatingPoint, bool], Sequence[LoopAnalysis]] | None
               = None) -> BodeAnalysis:
    """Compute the Bode data and margins at the paper's operating point.

    Parameters
    ----------
    rig : RigParameters
        The rig; the paper's operating point is solved on it.
    fast : bool
        Fewer frequency points.
    loop_builder : callable, optional
        ``(op, fast) -> loops`` for the controller loops; default
        :func:`controller_loops`. It raises ``LookupError`` with the reason when a
        controller has no equilibrium to linearise at.

    Returns
    -------
    BodeAnalysis
        The frequency responses, the hydraulic poles and the loops (or why not).

    Raises
    ------
    OperatingPointError
        If the rig cannot hold the paper's operating point.
    """
    op = PAPER_POINT.solve(rig)
    w = frequency_grid(fast)
    full = linearize.linearize_plant(op)
    ss = full.state_space()
    valve = frequency_response(ss, w, "u1", "x_L", input_unit="1", output_unit="m",
                               name="u1 -> x_L (full plant, valve 2 held)")
    comp = frequency_response(ss, w, "f_L", "x_L", input_unit="N", output_unit="m",
                              name="f_L -> x_L (full plant, both valves held)")
    with_ads = []
    for ka in ads_gains(rig):
        m = linearize.ideal_ads_model(op, ka=ka)
        with_ads.append((ka, frequency_response(
            m.state_space(), w, "f_L", "x_L", input_unit="N", output_unit="m",
            name=f"f_L -> x_L, ideal ADS, m_a = {linearize.added_mass(ka, rig):.0f} kg")))
    builder = loop_builder or controller_loops
    try:
        loops, unavailable = tuple(builder(op, fast)), None
    except LookupError as exc:
        loops, unavailable = (), str(exc)
    return BodeAnalysis(op, valve, comp, tuple(with_ads),
                        lightly_damped_pair(full.poles()), loops, unavailable)


#: Sample time of the digital controllers analysed, s (the paper's rig runs at 1 kHz).
SAMPLE_TIME = 1e-3


def loop_frequency_grid(sample_time: float, fast: bool = False) -> np.ndarray:
    """Angular frequencies of a sampled loop: 0.1 Hz … 0.99 of the Nyquist frequency.

    Parameters
    ----------
    sample_time : float
        The loop's sample time Ts, s.
    fast : bool
        150 instead of 500 frequency points.

    Returns
    -------
    numpy.ndarray
        Log-spaced angular frequencies, rad/s, from 2π·0.1 to 0.99·π/Ts.
    """
    top = 0.99 * math.pi / sample_time
    return np.logspace(math.log10(2 * math.pi * 0.1), math.log10(top), 150 if fast else 500)


def paper_controllers(rig: RigParameters) -> list[tuple[str, object]]:
    """The paper-gain BSTDNDO controllers analysed: without and with ADS.

    The ADS gain is the experiments' (:func:`~smehs_sym.paper.experiments.default_ads_gain`).

    Parameters
    ----------
    rig : RigParameters
        The rig the controllers are designed on.

    Returns
    -------
    list of tuple
        ``(label, controller)``: paper-gain BSTDNDO at Ts = 1 ms regulating p2,
        without ADS and with the experiments' K_a.
    """
    ka = default_ads_gain(rig)
    mass = linearize.added_mass(ka, rig)
    return [
        ("BSTDNDO + p2 regulator", bstdndo_controller(
            rig, sample_time=SAMPLE_TIME, meter_out="regulate", ads_gain=0.0)),
        (f"BSTDNDO + p2 regulator + ADS (m_a = {mass:g} kg)", bstdndo_controller(
            rig, sample_time=SAMPLE_TIME, meter_out="regulate", ads_gain=ka)),
    ]


def controller_loops(op: OperatingPoint, fast: bool) -> list[LoopAnalysis]:
    """The BSTDNDO loops (meter-out pressure regulator, without and with ADS) at ``op``.

    Parameters
    ----------
    op : OperatingPoint
        The operating point to linearise plant and controllers at.
    fast : bool
        150 instead of 500 frequency points.

    Returns
    -------
    list of LoopAnalysis
        One per controller of :func:`paper_controllers`.

    Raises
    ------
    LookupError
        If the controllers have no equilibrium at ``op``.
    """
    out = []
    for name, ctrl in paper_controllers(op.rig):
        lin, sl = linearized_loop(op, ctrl)
        w = loop_frequency_grid(ctrl.sample_time, fast)
        loop = frequency_response(sl.loop, w, "u1_in", "minus_u1_out",
                                  name=f"L at u1, {name}")
        track = frequency_response(sl.closed_loop, w, "x_d", "x_L", input_unit="m",
                                   output_unit="m", name=f"x_d -> x_L, {name}")
        x_l, x_d = sl.closed_loop.output_labels.index("x_L"), \
            sl.closed_loop.input_labels.index("x_d")
        margins = loop_margins(sl.loop, sl.closed_loop[x_l, x_d], sl.closed_loop)
        note = (f"Ts = {ctrl.sample_time * 1e3:g} ms, {len(ctrl.state_names)} controller "
                f"states, equilibrium residuals {lin.fixed_point_residual:.1e} (fixed point)"
                f" and {lin.command_residual:.1e} (command = plant's steady u).")
        comp = frequency_response(sl.closed_loop, w, "f_L", "x_L", input_unit="N",
                                  output_unit="m", name=f"f_L -> x_L, {name}")
        out.append(LoopAnalysis(name, loop, track, margins, note, comp))
    return out
