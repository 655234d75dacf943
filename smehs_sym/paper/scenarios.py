"""The paper's two experiments as scenarios: §5.2 tracking and §5.3 active damping.

Data only (:class:`~smehs_sym.loop.scenarios.Scenario`); the paper gives neither
reference signal, so the ones chosen are documented at each builder.
"""

from __future__ import annotations

from smehs_sym.loop.scenarios import (
    Constant,
    CosineSweep,
    PiecewiseConstant,
    PiecewiseLinear,
    Scenario,
)
from smehs_sym.paper.constants import PAPER_POINT

TRACKING_LOAD = PAPER_POINT.load_force
"""Constant load of the tracking experiment (§5.2), N: the paper's 50 kN."""

TRACKING_INITIAL_P2 = 5e4
"""Rod-side pressure the tracking run starts from (meter-out valve open to tank), Pa."""

DAMPING_LOAD_STEP_TIME = 1.0
"""Time of the 50 kN → 0 load step of the damping experiment (§5.3), s."""

DAMPING_P2_SET = PAPER_POINT.p2
"""Meter-out pressure set-point of the damping experiment (§5.3: 25 bar), Pa."""


def tracking_scenario(duration: float = 4.0, centre: float = PAPER_POINT.position,
                      amplitude: float = 0.05, frequency: float = 0.25, hold: float = 0.0
                      ) -> Scenario:
    """§5.2 displacement tracking: constant 50 kN, meter-out valve fully open.

    The paper's reference (Fig. 9) is not given. Chosen here: a raised cosine
    ``x_d = centre − amplitude·cos(2π f t)`` — by default 90 → 190 → 90 mm in one 4 s
    period (0.25 Hz), peak speed 2π·f·a = 79 mm/s and peak acceleration 0.12 m/s²,
    inside the stroke (0–280 mm) and well inside the meter-in valve's capacity at
    50 kN (≈ 0.3 m/s). It starts at rest, so the run begins at a standstill operating
    point. With the meter-out valve open to tank the rod side sits at tank pressure;
    the standstill operating point is solved at p2 = 50 kPa (with the valve's null
    leakage from supply, p2 settles near 23 kPa once the spool is fully open; below
    about 30 kPa the standstill needs more than full opening, so no operating point
    exists there). The 27 kPa difference on A2 is a 57 N transient at the start.
    ``p2_set`` is given (25 bar) for controllers that read it. With ``hold`` > 0 the
    reference stops at ``duration`` and stays there for another ``hold`` seconds (a
    settling tail that shows whether the loop comes to rest).

    Parameters
    ----------
    duration : float
        Length of the cosine reference, s.
    centre, amplitude : float
        x_d = centre − amplitude·cos(2π f t), m.
    frequency : float
        f, Hz.
    hold : float
        Seconds the reference is held at its end value after ``duration``.

    Returns
    -------
    Scenario
        References x_d and p2_set, the constant 50 kN load, initial p2 = 50 kPa.
    """
    return Scenario(
        name="tracking",
        duration=duration + hold,
        references={
            "x_d": CosineSweep(centre, amplitude, frequency, stop=duration),
            "p2_set": Constant(DAMPING_P2_SET),
        },
        load_force=PiecewiseConstant((0.0,), (TRACKING_LOAD,)),
        initial_p2=TRACKING_INITIAL_P2,
        description=(f"tracking: x_d = {centre * 1e3:g} - {amplitude * 1e3:g} cos(2 pi "
                     f"{frequency:g} Hz t) mm for {duration:g} s"
                     + (f", then held for {hold:g} s" if hold else "")
                     + ", 50 kN, meter-out valve fully open"),
    )


def damping_scenario(duration: float = 3.0, start: float = 0.10, hold: float = 0.25,
                     slope: float = 0.02, step_time: float = DAMPING_LOAD_STEP_TIME,
                     p2_set: float = DAMPING_P2_SET) -> Scenario:
    """§5.3 active damping: slope reference, p2 regulated to 25 bar, 50 kN → 0 at 1 s.

    The paper's slope (Fig. 14) is not given. Chosen here: hold x_d = 100 mm for
    0.25 s, then a slope of 20 mm/s (to 155 mm at 3 s); the load steps from 50 kN to 0
    at t = 1 s. The 2 s after the step leave room for the oscillation-duration metric
    (with 1 s after the step the simulated loop had not settled to ±1 mm).

    Parameters
    ----------
    duration : float
        Length of the run, s.
    start : float
        x_d during the hold, m.
    hold : float
        Time before the slope starts, s.
    slope : float
        Speed of the reference after the hold, m/s.
    step_time : float
        Time of the 50 kN → 0 load step, s (on the sample grid).
    p2_set : float
        Meter-out pressure set-point and initial p2, Pa (the paper: 25 bar); e.g. for
        the energy study over the set-point.

    Returns
    -------
    Scenario
        References x_d and p2_set, the load step, initial p2 = p2_set.
    """
    end = start + slope * max(duration - hold, 0.0)
    return Scenario(
        name="damping",
        duration=duration,
        references={
            "x_d": PiecewiseLinear((0.0, hold, duration), (start, start, end)),
            "p2_set": Constant(p2_set),
        },
        load_force=PiecewiseConstant((0.0, step_time), (TRACKING_LOAD, 0.0)),
        initial_p2=p2_set,
        description=(f"damping: x_d = {start * 1e3:g} mm, slope {slope * 1e3:g} mm/s from "
                     f"{hold:g} s; p2 set {p2_set / 1e5:g} bar; load 50 kN -> 0 at "
                     f"{step_time:g} s"),
    )


CYCLE_LOAD = 15e3
"""Load of the extend–retract cycle, N: +15 kN (pushing in) in its first half, −15 kN
(pulling out) in its second; within what the rig can hold both ways at its set-points."""
CYCLE_P1_SET = 6e6
"""Meter-out set-point while retracting, Pa: 6 MPa holds the +15 kN that overruns the
retraction (it needs at least 4.9 MPa) and leaves the rod side below supply against the
−15 kN that resists it (at most 9.3 MPa)."""
CYCLE_P2_SET = (2.5e6, 9e6)
"""Meter-out set-points while extending, Pa: 25 bar against the resisting +15 kN (the
paper's low back-pressure), 9 MPa to hold the −15 kN that overruns the extension (it
needs at least 7.3 MPa)."""


def cycle_scenario(load: float = CYCLE_LOAD) -> Scenario:
    """An extend–retract cycle with load reversals, for controllers whose roles follow
    the motion (references x_d, p2_set, p1_set).

    0.5–2.5 s: extend 140 → 200 mm against +``load`` (resistive, 30 mm/s); 3–5 s: retract
    to 80 mm with it (overrunning, 60 mm/s); at 6 s the load reverses to −``load`` at a
    standstill; 6.5–8.5 s: extend to 200 mm with it (overrunning, 60 mm/s); 9–11 s:
    retract to 140 mm against it (resistive, 30 mm/s); held until 12 s. The meter-out
    set-points (:data:`CYCLE_P1_SET`, :data:`CYCLE_P2_SET`) hold each phase's load; p2_set
    steps at 6.2 s, while the roles are the retracting ones and it is not in use.

    Parameters
    ----------
    load : float
        Magnitude of the load force, N (positive; reversed at 6 s).

    Returns
    -------
    Scenario
        The 12 s ``cycle`` scenario.
    """
    x = PiecewiseLinear((0.0, 0.5, 2.5, 3.0, 5.0, 6.5, 8.5, 9.0, 11.0, 12.0),
                        (0.14, 0.14, 0.20, 0.20, 0.08, 0.08, 0.20, 0.20, 0.14, 0.14))
    return Scenario(
        name="cycle",
        duration=12.0,
        references={"x_d": x,
                    "p2_set": PiecewiseConstant((0.0, 6.2), CYCLE_P2_SET),
                    "p1_set": Constant(CYCLE_P1_SET)},
        load_force=PiecewiseConstant((0.0, 6.0), (load, -load)),
        initial_p2=CYCLE_P2_SET[0],
        description=(f"cycle: 140 -> 200 -> 80 -> 200 -> 140 mm in 12 s, load "
                     f"{load / 1e3:g} kN reversed at 6 s (resistive out, overrunning back, "
                     f"then the reverse); p2 set {CYCLE_P2_SET[0] / 1e6:g} then "
                     f"{CYCLE_P2_SET[1] / 1e6:g} MPa, p1 set {CYCLE_P1_SET / 1e6:g} MPa"),
    )


RETRACTING_DROP_LOAD = -30e3
"""Load of the retracting load drop, N: 30 kN pulling out (resisting the retraction):
the rod side's smaller area holds about 30 kN below supply pressure (50 kN would need
24 MPa)."""


def retracting_damping_scenario(duration: float = 3.0, start: float = 0.18,
                                hold: float = 0.25, slope: float = 0.02,
                                step_time: float = DAMPING_LOAD_STEP_TIME) -> Scenario:
    """§5.3 mirrored: the load drop while retracting, p1 the meter-out pressure.

    Hold x_d = 180 mm for 0.25 s (the run starts in the extending roles, holding the
    −30 kN with p2 at 15 MPa), then retract at 20 mm/s; the 30 kN that resists the
    retraction drops to 0 at t = 1 s. p1 set 25 bar (the meter-out pressure ADS raises
    while retracting).

    Parameters
    ----------
    duration : float
        Length of the run, s.
    start : float
        Held position x_d before the retraction, m.
    hold : float
        How long x_d is held at ``start``, s.
    slope : float
        Retraction speed, m/s (positive; x_d falls).
    step_time : float
        When the −30 kN load drops to 0, s.

    Returns
    -------
    Scenario
        The ``retracting_damping`` scenario (p2 set 15 MPa, p1 set 25 bar).
    """
    end = start - slope * max(duration - hold, 0.0)
    return Scenario(
        name="retracting_damping",
        duration=duration,
        references={"x_d": PiecewiseLinear((0.0, hold, duration), (start, start, end)),
                    "p2_set": Constant(15e6), "p1_set": Constant(DAMPING_P2_SET)},
        load_force=PiecewiseConstant((0.0, step_time), (RETRACTING_DROP_LOAD, 0.0)),
        initial_p2=15e6,
        description=(f"retracting damping: x_d = {start * 1e3:g} mm, slope "
                     f"-{slope * 1e3:g} mm/s from {hold:g} s; p1 set 25 bar; load "
                     f"{RETRACTING_DROP_LOAD / 1e3:g} kN -> 0 at {step_time:g} s"),
    )
