"""Performance metrics of closed-loop runs, defined precisely.

All metrics are computed on the sample grid t_k = k·Ts of a
:class:`~smehs_sym.loop.simulate.SimulationResult`, from the position error
``e_k = x_L(t_k) − x_d(t_k)`` (m).

* **Max tracking error** (§5.2): ``max_k |e_k|`` over ``start ≤ t_k ≤ end``
  (default: the whole run; the runs start at a standstill operating point on the
  reference, so there is no start-up transient to exclude).
* **Max overshoot after a load step** (§5.3): ``max |e_k|`` over ``t_k ≥ t_step``: the
  largest excursion of the rod from the reference caused by the step.
* **Oscillation duration after a load step** (§5.3): ``t_settle − t_step``, where
  ``t_settle`` is the first sample time after which ``|e_k|`` stays within the band
  (default 1 mm) up to the end of the run: the time from the step until the rod is
  back and stays within ±1 mm of the reference. It is 0 if the error never leaves the
  band. The run counts as settled only if the error is inside the band for at least
  ``minimum_hold`` (default 0.2 s) before the run ends; otherwise ``settled`` is False
  and the duration is only a lower bound.
* **Tail oscillation** (the tuner's admissibility, not a paper metric): the
  peak-to-peak of p1, p2 (Pa), of u1, u2 and of ``e_k`` over the last ``window``
  seconds of a run whose reference is held there: a settled loop leaves almost
  nothing, a limit cycle its full swing.
* **Relative change** (the paper's percentages): ``(ours − baseline)/baseline·100 %``.
* **Loop verdict** (whether the run still oscillates at its end: a limit cycle, a
  growing mode or chattering): :func:`~smehs_sym.loop.oscillation.loop_verdict` in
  :mod:`smehs_sym.loop.oscillation`, re-exported here with its thresholds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from smehs_sym.loop.oscillation import (  # noqa: F401  (re-exported: moved there)
    GROWTH_FACTOR,
    LINE_GAP,
    LINE_MIN_FREQUENCY,
    LINE_RATIO,
    LINE_SIDE,
    OSCILLATION_HIGH_PASS,
    PERIODIC_CORRELATION,
    SUSTAINED_COMMAND_SWING,
    SUSTAINED_PRESSURE_SWING,
    LoopVerdict,
    SpectralLine,
    loop_verdict,
    periodicity,
    spectral_line,
    welch_density,
)
from smehs_sym.loop.simulate import SimulationResult

DEFAULT_SETTLING_BAND = 1e-3
"""Half-width of the band around the reference within which the rod counts as settled, m."""
DEFAULT_MINIMUM_HOLD = 0.2
"""How long the error must stay in the band before the run ends to count as settled, s."""


@dataclass(frozen=True)
class TrackingMetrics:
    """Tracking accuracy over a window of a run.

    Attributes
    ----------
    max_abs_error : float
        max |x_L − x_d|, m.
    time_of_max : float
        Sample time at which it occurs, s.
    rms_error : float
        Root mean square of x_L − x_d over the window, m.
    start, end : float
        The window, s.
    """

    max_abs_error: float
    time_of_max: float
    rms_error: float
    start: float
    end: float


@dataclass(frozen=True)
class LoadStepMetrics:
    """Response to a load step (paper §5.3).

    Attributes
    ----------
    step_time : float
        Time of the load step, s.
    max_overshoot : float
        max |x_L − x_d| for t ≥ step_time, m.
    time_of_max_overshoot : float
        When it occurs, s.
    oscillation_duration : float
        Time from the step until |x_L − x_d| stays within ``band`` to the end, s.
    settled : bool
        Whether it stayed within the band for at least ``minimum_hold`` before the end.
    band : float
        Settling band half-width, m.
    minimum_hold : float
        Required time inside the band before the end of the run, s.
    """

    step_time: float
    max_overshoot: float
    time_of_max_overshoot: float
    oscillation_duration: float
    settled: bool
    band: float
    minimum_hold: float


def _finite_result(result: SimulationResult) -> tuple[np.ndarray, np.ndarray]:
    e = result.position_error
    if not np.all(np.isfinite(e)):
        raise ValueError(f"{result.controller_name} on {result.scenario_name}: the position "
                         "error has non-finite samples; no metric can be computed")
    return result.time, e


def tracking_metrics(result: SimulationResult, start: float = 0.0,
                     end: float | None = None) -> TrackingMetrics:
    """Max and RMS tracking error over ``start ≤ t ≤ end`` (default: whole run).

    Parameters
    ----------
    result : SimulationResult
        A closed-loop run.
    start : float
        Start of the window, s.
    end : float or None
        End of the window, s (None: the end of the run).

    Returns
    -------
    TrackingMetrics
        max |x_L − x_d| (m) and its time (s), the RMS error (m) and the window.

    Raises
    ------
    ValueError
        If the position error has non-finite samples, or the window is empty, not finite
        or holds no sample.
    """
    t, e = _finite_result(result)
    end = float(t[-1]) if end is None else float(end)
    if not (math.isfinite(start) and math.isfinite(end)) or start > end:
        raise ValueError(f"tracking window [{start!r}, {end!r}] s is empty or not finite")
    mask = (t >= start - 1e-12) & (t <= end + 1e-12)
    if not mask.any():
        raise ValueError(f"tracking window [{start!r}, {end!r}] s contains no sample of the "
                         f"run (0 … {t[-1]!r} s)")
    ew, tw = e[mask], t[mask]
    k = int(np.argmax(np.abs(ew)))
    return TrackingMetrics(max_abs_error=float(abs(ew[k])), time_of_max=float(tw[k]),
                           rms_error=float(np.sqrt(np.mean(ew**2))), start=float(start),
                           end=end)


def load_step_metrics(result: SimulationResult, step_time: float,
                      band: float = DEFAULT_SETTLING_BAND,
                      minimum_hold: float = DEFAULT_MINIMUM_HOLD,
                      end: float | None = None) -> LoadStepMetrics:
    """Max overshoot and oscillation duration after a load step at ``step_time``.

    The step is judged up to ``end`` (default: the end of the run), e.g. the end of
    the hold in which a duty cycle changes its load: "settled" then means inside the
    band for ``minimum_hold`` before ``end``.

    Parameters
    ----------
    result : SimulationResult
        A closed-loop run.
    step_time : float
        Time of the load step, s (inside the run).
    band : float
        Settling band of |x_L − x_d|, m (> 0).
    minimum_hold : float
        Time inside the band before ``end`` needed to count as settled, s (≥ 0).
    end : float or None
        End of the judged interval, s (None: the end of the run).

    Returns
    -------
    LoadStepMetrics
        Max overshoot (m) and its time (s), oscillation duration (s), whether settled.

    Raises
    ------
    ValueError
        For non-finite position errors, a non-positive band, a negative hold, or a
        ``step_time``/``end`` outside the run.
    """
    t, e = _finite_result(result)
    if not band > 0.0:
        raise ValueError(f"settling band = {band!r} m must be positive")
    if not minimum_hold >= 0.0:
        raise ValueError(f"minimum_hold = {minimum_hold!r} s must not be negative")
    if not 0.0 <= step_time < t[-1]:
        raise ValueError(f"step_time = {step_time!r} s is not inside the run (0 … "
                         f"{t[-1]!r} s)")
    if end is not None:
        if not step_time < end <= t[-1] + 1e-12:
            raise ValueError(f"end = {end!r} s must lie after step_time = {step_time!r} s "
                             f"and inside the run (… {t[-1]!r} s)")
        keep = t <= end + 1e-12
        t, e = t[keep], e[keep]
    after = t >= step_time - 1e-12
    ta, ea = t[after], np.abs(e[after])
    k = int(np.argmax(ea))
    outside = np.flatnonzero(ea > band)
    if outside.size == 0:
        settle_time = float(ta[0])
    elif outside[-1] + 1 < ta.size:
        settle_time = float(ta[outside[-1] + 1])
    else:
        settle_time = float(ta[-1])
    settled = bool(ea[-1] <= band and float(t[-1]) - settle_time >= minimum_hold)
    return LoadStepMetrics(
        step_time=float(step_time), max_overshoot=float(ea[k]),
        time_of_max_overshoot=float(ta[k]),
        oscillation_duration=settle_time - float(ta[0]), settled=settled, band=float(band),
        minimum_hold=float(minimum_hold))


def relative_change(value: float, baseline: float) -> float:
    """``(value − baseline)/baseline·100``, percent (the paper's −35 %, −41 %, −10.5 %).

    Parameters
    ----------
    value, baseline : float
        The two figures, same unit.

    Returns
    -------
    float
        The change, %.

    Raises
    ------
    ValueError
        If ``baseline`` is 0 or either figure is not finite.
    """
    if baseline == 0.0 or not (math.isfinite(value) and math.isfinite(baseline)):
        raise ValueError(f"relative change of {value!r} against baseline {baseline!r} is "
                         "undefined")
    return (value - baseline) / baseline * 100.0


@dataclass(frozen=True)
class TailOscillation:
    """Peak-to-peak swings over the last ``window`` seconds of a run (a sustained
    oscillation, e.g. a limit cycle, keeps them large; a settled loop does not).

    Attributes
    ----------
    start, end : float
        The window, s.
    pressure_swing : float
        Largest peak-to-peak of p1 and p2 over the window, Pa.
    command_swing : float
        Largest peak-to-peak of the commands u1 and u2 over the window (normalised).
    position_swing : float
        Peak-to-peak of x_L − x_d over the window, m.
    """

    start: float
    end: float
    pressure_swing: float
    command_swing: float
    position_swing: float


def tail_oscillation(result: SimulationResult, window: float) -> TailOscillation:
    """Peak-to-peak of p1, p2, u1, u2 and of x_L − x_d over ``end − window ≤ t ≤ end``.

    The commands are held from t_k to t_{k+1}, so the ones of the samples t_k in the
    window are used.

    Parameters
    ----------
    result : SimulationResult
        A closed-loop run.
    window : float
        Length of the tail window, s (positive, shorter than the run).

    Returns
    -------
    TailOscillation
        The peak-to-peak swings (Pa, normalised command, m) and the window.

    Raises
    ------
    ValueError
        If the window is not in (0, run length), or the position error, pressures or
        commands are not finite in it.
    """
    t, e = _finite_result(result)
    end = float(t[-1])
    if not (math.isfinite(window) and 0.0 < window < end):
        raise ValueError(f"tail window = {window!r} s must be positive and shorter than the "
                         f"run ({end!r} s)")
    start = end - window
    states = (t >= start - 1e-12)
    commands = (t[:-1] >= start - 1e-12)
    pressures = np.stack([result.signal("p1")[states], result.signal("p2")[states]])
    inputs = np.stack([result.signal("u1")[commands], result.signal("u2")[commands]])
    if not (np.all(np.isfinite(pressures)) and np.all(np.isfinite(inputs))):
        raise ValueError(f"{result.controller_name} on {result.scenario_name}: pressures or "
                         "commands are not finite in the tail window")
    return TailOscillation(
        start=start, end=end, pressure_swing=float(np.ptp(pressures, axis=1).max()),
        command_swing=float(np.ptp(inputs, axis=1).max()),
        position_swing=float(np.ptp(e[states])))


@dataclass(frozen=True)
class CommandExcursion:
    """How long a command stayed beyond a level after an event.

    Attributes
    ----------
    command : str
        ``u1`` or ``u2``.
    level : float
        The level, normalised command; ``direction`` · u > level counts.
    direction : float
        +1 or −1: which side of the level counts.
    longest : float
        Longest uninterrupted time beyond the level after ``start``, s.
    start : float
        The event, s.
    """

    command: str
    level: float
    direction: float
    longest: float
    start: float


def command_excursion(result: SimulationResult, start: float, command: str = "u1",
                      level: float = 0.5, direction: float = 1.0) -> CommandExcursion:
    """Longest run of samples t_k ≥ ``start`` with ``direction``·u_k > ``level``, as time.

    Each command is held over one sample, so a run of n samples lasts n·Ts. With
    ``direction`` the sign of the overshoot after a load step this measures how long a
    controller kept pushing the rod the way it was already overshooting.

    Parameters
    ----------
    result : SimulationResult
        A closed-loop run.
    start : float
        The event (e.g. a load step), s.
    command : str
        ``"u1"`` or ``"u2"``.
    level : float
        The level, normalised command.
    direction : float
        +1 or −1: which side of the level counts.

    Returns
    -------
    CommandExcursion
        The longest time beyond the level, s, with the settings.

    Raises
    ------
    ValueError
        If ``direction`` is not ±1.
    """
    if direction not in (1.0, -1.0):
        raise ValueError(f"direction = {direction!r} must be +1 or -1")
    u = result.signal(command)
    t = result.time[:-1]
    beyond = (t >= start - 1e-12) & (direction * u > level)
    longest = run = 0
    for flag in beyond:
        run = run + 1 if flag else 0
        longest = max(longest, run)
    return CommandExcursion(command, float(level), float(direction),
                            longest * result.sample_time, float(start))


@dataclass(frozen=True)
class RoleSwitchMetrics:
    """How a run whose metering roles follow the motion switched them.

    Attributes
    ----------
    switch_times : tuple[float, ...]
        Samples at which the roles switched, s.
    switches_at_standstill : int
        Switches at a sample where the reference was not moving (|ẋ_d| below
        ``standstill_speed``): chattering between roles at rest.
    largest_error_near_switch : float
        max |x_L − x_d| within ``window`` of a switch, m (0 without switches).
    largest_pressure_step_near_switch : float
        Largest change of p1 or p2 from one sample to the next within ``window`` of a
        switch, Pa.
    meter_in_cavitation_time : float
        Longest uninterrupted time the chamber that meters in was at or below the
        cavitation pressure (+ ``margin``), s.
    """

    switch_times: tuple[float, ...]
    switches_at_standstill: int
    largest_error_near_switch: float
    largest_pressure_step_near_switch: float
    meter_in_cavitation_time: float


def role_switch_metrics(result: SimulationResult, window: float = 0.05,
                        standstill_speed: float = 1e-4, margin: float = 1e4
                        ) -> RoleSwitchMetrics:
    """Switches, continuity across them and meter-in cavitation of a two-way run (one
    whose controller reports the diagnostic ``extending``).

    Parameters
    ----------
    result : SimulationResult
        A closed-loop run.
    window : float
        Half-width of the interval around each switch that is examined, s.
    standstill_speed : float
        |ẋ_d| below which a switch counts as at standstill, m/s.
    margin : float
        Added to the cavitation pressure for the meter-in cavitation time, Pa.

    Returns
    -------
    RoleSwitchMetrics
        Switch times, standstill switches and the continuity and cavitation figures.

    Raises
    ------
    ValueError
        If the run has no ``extending`` diagnostic or its position error is not finite.
    """
    if "extending" not in result.diagnostic_names:
        raise ValueError(f"{result.controller_name}: the run has no 'extending' diagnostic "
                         "(its roles do not follow the motion)")
    t, e = _finite_result(result)
    extending = result.signal("extending") > 0.5
    switched = np.flatnonzero(np.diff(extending.astype(int)) != 0) + 1
    x_d = result.signal("x_d")
    slope = np.gradient(x_d, t)
    standstill = sum(1 for k in switched if abs(slope[k]) < standstill_speed)
    ts = result.sample_time
    half = int(round(window / ts))
    p = np.column_stack([result.signal("p1"), result.signal("p2")])
    err, step = 0.0, 0.0
    for k in switched:
        lo, hi = max(0, k - half), min(len(t) - 1, k + half)
        err = max(err, float(np.max(np.abs(e[lo:hi + 1]))))
        step = max(step, float(np.max(np.abs(np.diff(p[lo:hi + 1], axis=0)))))
    meter_in = np.where(extending, p[:-1, 0], p[:-1, 1])
    floor = result.rig.cavitation_pressure + margin
    run = longest = 0
    for low in meter_in <= floor:
        run = run + 1 if low else 0
        longest = max(longest, run)
    return RoleSwitchMetrics(tuple(float(t[k]) for k in switched), standstill, err, step,
                             longest * ts)
