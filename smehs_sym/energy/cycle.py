"""A duty cycle for the energy study: repeated extend/retract with load changes.

Each cycle of ``period`` = 2·(move + hold) seconds (default 4 s):

1. extend from ``bottom`` to ``top`` by a raised cosine in ``move`` seconds (default
   100 → 180 mm in 1 s, peak speed π·(top − bottom)/(2·move) = 126 mm/s) under the high load;
2. hold at the top for ``hold`` seconds (default 1 s: BSTDNDO settles within about
   0.8 s); the load drops from ``high_load`` to ``low_load`` at the start of the hold
   (50 → 10 kN: the §5.3 event, smaller);
3. retract to the bottom in ``move`` seconds under the low load;
4. hold at the bottom; the load rises back to ``high_load`` at the start of the hold.

The load steps fall where the reference is at rest, so each is judged in its hold (an
oscillation-duration metric needs a resting reference). The reference is the raised
cosine sampled at ``breakpoint_step`` (10 ms) and interpolated linearly (a
:class:`~smehs_sym.loop.scenarios.PiecewiseLinear`); p2 is regulated to ``p2_set`` in
both directions — today's controllers meter with valve 1 and hold p2 with valve 2, so
valve 2 meters out while extending and feeds the rod side from supply while retracting.

:func:`cycle_capacity` checks that the cycle stays inside the valves' capacity: the
model's steady operating points at the peak speed of each stroke give the valve
openings it needs (an :class:`~smehs_sym.plant.operating_point.OperatingPointError`
says a valve cannot deliver it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from smehs_sym.loop.scenarios import Constant, PiecewiseConstant, PiecewiseLinear, Scenario
from smehs_sym.plant.operating_point import solve_operating_point
from smehs_sym.plant.params import PAPER_RIG, RigParameters


@dataclass(frozen=True)
class DutyCycle:
    """The parameters of :func:`duty_cycle_scenario` (SI units).

    Attributes
    ----------
    cycles : int
        Number of cycles.
    bottom, top : float
        Rod positions of the two holds, m.
    move, hold : float
        Duration of each stroke and of each hold, s.
    high_load, low_load : float
        Load while extending (and holding at the bottom) and while retracting, N.
    p2_set : float
        Meter-out pressure set-point, Pa.
    breakpoint_step : float
        Spacing of the reference's breakpoints, s.
    """

    cycles: int = 2
    bottom: float = 0.10
    top: float = 0.18
    move: float = 1.0
    hold: float = 1.0
    high_load: float = 50e3
    low_load: float = 10e3
    p2_set: float = 2.5e6
    breakpoint_step: float = 0.01

    @property
    def period(self) -> float:
        """Length of one cycle, s."""
        return 2 * (self.move + self.hold)

    @property
    def peak_speed(self) -> float:
        """Peak rod speed of a stroke, π·(top − bottom)/(2·move), m/s."""
        return math.pi * (self.top - self.bottom) / (2 * self.move)

    def load_steps(self) -> tuple[tuple[float, float], ...]:
        """``(time of the step, end of its hold)`` of every load step, s.

        Returns
        -------
        tuple of (float, float)
            Two per cycle, in time order: the drop to ``low_load`` at the top and the
            rise to ``high_load`` at the bottom, each with the end of its hold, s.
        """
        out = []
        for c in range(self.cycles):
            t0 = c * self.period
            out.append((t0 + self.move, t0 + self.move + self.hold))
            out.append((t0 + 2 * self.move + self.hold, t0 + self.period))
        return tuple(out)


def _check(cycle: DutyCycle) -> None:
    if isinstance(cycle.cycles, bool) or not isinstance(cycle.cycles, int) or cycle.cycles < 1:
        raise ValueError(f"duty cycle: cycles = {cycle.cycles!r} must be a positive integer")
    for name, unit in (("move", "s"), ("hold", "s"), ("breakpoint_step", "s")):
        v = getattr(cycle, name)
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"duty cycle: {name} = {v!r} {unit} must be positive")
    if not cycle.bottom < cycle.top:
        raise ValueError(f"duty cycle: bottom = {cycle.bottom!r} m must lie below top = "
                         f"{cycle.top!r} m")


def duty_cycle_scenario(cycle: DutyCycle = DutyCycle()) -> Scenario:  # noqa: B008
    """The duty cycle as a :class:`~smehs_sym.loop.scenarios.Scenario` (see the module).

    Parameters
    ----------
    cycle : DutyCycle
        The cycle's parameters.

    Returns
    -------
    Scenario
        ``x_d`` piecewise linear through the raised-cosine strokes (m), ``p2_set``
        constant (Pa), the stepped load (N), ``cycles·period`` seconds long.

    Raises
    ------
    ValueError
        A non-positive cycle count or duration, or ``bottom`` not below ``top``.
    """
    _check(cycle)
    n = max(2, round(cycle.move / cycle.breakpoint_step))
    s = np.linspace(0.0, 1.0, n + 1)
    rise = cycle.bottom + (cycle.top - cycle.bottom) * (1 - np.cos(np.pi * s)) / 2
    times, values = [0.0], [cycle.bottom]
    for c in range(cycle.cycles):
        t0 = c * cycle.period
        times += list(t0 + s[1:] * cycle.move)
        values += list(rise[1:])
        t1 = t0 + cycle.move + cycle.hold
        times += list(t1 + s * cycle.move)
        values += list(rise[::-1])
    times.append(cycle.cycles * cycle.period)
    values.append(cycle.bottom)
    steps = cycle.load_steps()
    load_times = (0.0, *(t for t, _ in steps))
    load_values = tuple(cycle.high_load if k % 2 == 0 else cycle.low_load
                        for k in range(len(load_times)))
    return Scenario(
        name="duty_cycle",
        duration=cycle.cycles * cycle.period,
        references={"x_d": PiecewiseLinear(tuple(times), tuple(values)),
                    "p2_set": Constant(cycle.p2_set)},
        load_force=PiecewiseConstant(load_times, load_values),
        initial_p2=cycle.p2_set,
        description=(f"duty cycle: {cycle.cycles} x ({cycle.bottom * 1e3:g} -> "
                     f"{cycle.top * 1e3:g} mm in {cycle.move:g} s at {cycle.high_load / 1e3:g}"
                     f" kN, hold {cycle.hold:g} s with the load at {cycle.low_load / 1e3:g} "
                     f"kN, back in {cycle.move:g} s, hold {cycle.hold:g} s at "
                     f"{cycle.high_load / 1e3:g} kN); p2 set {cycle.p2_set / 1e5:g} bar"),
    )


@dataclass(frozen=True)
class StrokeCapacity:
    """The valve openings a stroke needs at its peak speed (steady operating point).

    Attributes
    ----------
    stroke : str
        ``extend`` or ``retract``.
    velocity, load_force, p2 : float
        The operating point's rod velocity (m/s), load (N) and p2 (Pa).
    p1 : float
        Solved cap-side pressure, Pa.
    u1, u2 : float
        Steady valve commands (fractions of full opening; |u| ≤ 1 is inside capacity).
    """

    stroke: str
    velocity: float
    load_force: float
    p2: float
    p1: float
    u1: float
    u2: float

    @property
    def utilisation(self) -> float:
        """The larger of |u1|, |u2|: 1 is a valve fully open."""
        return max(abs(self.u1), abs(self.u2))


def cycle_capacity(cycle: DutyCycle = DutyCycle(),  # noqa: B008
                   rig: RigParameters = PAPER_RIG) -> tuple[StrokeCapacity, ...]:
    """Both strokes' steady operating points at peak speed, mid-way between the holds.

    Parameters
    ----------
    cycle : DutyCycle
        The cycle (positions, peak speed, loads, p2_set).
    rig : RigParameters
        The rig whose valves must deliver it.

    Returns
    -------
    tuple of StrokeCapacity
        The extend stroke (at ``high_load``) and the retract stroke (at ``low_load``).

    Raises
    ------
    ValueError
        A bad cycle (as :func:`duty_cycle_scenario`).
    ------
    OperatingPointError
        If a valve cannot deliver the stroke (the cycle exceeds its capacity).
    """
    _check(cycle)
    mid = (cycle.bottom + cycle.top) / 2
    out = []
    for stroke, v, load in (("extend", cycle.peak_speed, cycle.high_load),
                            ("retract", -cycle.peak_speed, cycle.low_load)):
        op = solve_operating_point(mid, v, load, cycle.p2_set, rig)
        out.append(StrokeCapacity(stroke, v, load, cycle.p2_set, op.p1, op.u1, op.u2))
    return tuple(out)
