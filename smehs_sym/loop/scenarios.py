"""Scenario data of closed-loop simulations: reference signals and load steps.

A :class:`Scenario` says what happens during a run, as data: its duration, the
reference signals the controller receives (by reference name, e.g. ``x_d``, ``p2_set``),
the load force as a piecewise-constant function of time, and the pressure p2 the run
starts from. Nothing in here integrates anything; :mod:`smehs_sym.loop.simulate` samples a
scenario on its grid ``t_k = k·Ts`` and holds the load over each sample interval.

Validation (:meth:`Scenario.validate`) runs before every simulation and raises
:class:`ValueError` naming the field, the value and its unit: negative or
non-increasing times, a position reference outside the stroke, a pressure reference
outside [p_0, p_s), a load step or duration off the sample grid.

The two experiments of the paper (§5.2, §5.3) are
:func:`smehs_sym.paper.scenarios.tracking_scenario` and
:func:`~smehs_sym.paper.scenarios.damping_scenario`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from smehs_sym.plant.operating_point import meter_out_pressure_range
from smehs_sym.plant.params import RigParameters

# Relative tolerance with which event times must sit on the sample grid.
_GRID_TOLERANCE = 1e-9


def divides(duration: float, sample_time: float) -> bool:
    """Whether ``duration`` is a whole number (>= 1) of samples ``sample_time``.

    Parameters
    ----------
    duration, sample_time : float
        Seconds.

    Returns
    -------
    bool
        True if ``duration / sample_time`` is an integer to 1e-9 relative.
    """
    n = round(duration / sample_time)
    return n >= 1 and abs(n * sample_time - duration) <= _GRID_TOLERANCE * duration


def nearest_sample_times(durations: Sequence[float], sample_time: float
                         ) -> tuple[float | None, float | None]:
    """The sample times of three significant digits nearest to ``sample_time``, below
    and above, that divide every one of ``durations`` into whole samples.

    Parameters
    ----------
    durations : sequence of float
        Run lengths, s.
    sample_time : float
        The sample time asked for, s (positive).

    Returns
    -------
    tuple of (float or None, float or None)
        The nearest such sample time below and above ``sample_time`` (None if there is
        none within a factor of 10).
    """
    exponent = math.floor(math.log10(sample_time)) - 2
    candidates = sorted({float(f"{m * 10.0**e:.3g}")
                         for e in (exponent - 1, exponent, exponent + 1)
                         for m in range(100, 1000)})
    ok = [t for t in candidates if all(divides(d, t) for d in durations)]
    below = [t for t in ok if sample_time / 10 <= t < sample_time]
    above = [t for t in ok if sample_time < t <= sample_time * 10]
    return (max(below) if below else None, min(above) if above else None)


def _finite(owner: str, name: str, value: float, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
        raise ValueError(f"{owner}: {name} must be a real number in {unit}, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{owner}: {name} = {value!r} {unit} is not finite")
    return value


def _times(owner: str, times: tuple[float, ...]) -> tuple[float, ...]:
    out = tuple(_finite(owner, f"times[{k}]", t, "s") for k, t in enumerate(times))
    for k, t in enumerate(out):
        if t < 0.0:
            raise ValueError(f"{owner}: times[{k}] = {t!r} s is negative")
        if k and t <= out[k - 1]:
            raise ValueError(
                f"{owner}: times must increase strictly, but times[{k}] = {t!r} s follows "
                f"times[{k - 1}] = {out[k - 1]!r} s"
            )
    return out


def _breakpoints(owner: str, times: tuple[float, ...], values: tuple[float, ...]
                 ) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Checked ``(times, values)`` of a signal given at breakpoints: as many (≥ 1) values
    as strictly increasing, non-negative times."""
    times = _times(owner, tuple(times))
    values = tuple(_finite(owner, f"values[{k}]", v, "SI") for k, v in enumerate(values))
    if not times or len(times) != len(values):
        raise ValueError(
            f"{owner}: needs equally many (≥ 1) times and values, got "
            f"{len(times)} times and {len(values)} values"
        )
    return times, values


class _Signal:
    """What every signal of time offers (the methods' shared documentation).

    A subclass overrides :meth:`evaluate` and :meth:`range` and, if it jumps,
    :meth:`event_times`; its methods inherit these docstrings (``inspect.getdoc``).
    """

    def evaluate(self, t: np.ndarray) -> np.ndarray:
        """Values at times ``t`` (s).

        Parameters
        ----------
        t : np.ndarray
            Times, s.

        Returns
        -------
        np.ndarray
            The signal at ``t`` (shape of ``t``), in its SI unit.
        """
        raise NotImplementedError

    def range(self, duration: float) -> tuple[float, float]:
        """Smallest and largest value on [0, duration].

        Parameters
        ----------
        duration : float
            The end of the interval, s.

        Returns
        -------
        (low, high) : tuple of float
            The extremes, in the signal's SI unit.
        """
        raise NotImplementedError

    def event_times(self) -> tuple[float, ...]:
        """Times at which the signal jumps (none, unless a subclass says otherwise).

        Returns
        -------
        tuple of float
            Empty.
        """
        return ()


@dataclass(frozen=True)
class _Breakpoints(_Signal):
    """A signal given at breakpoints: checked ``times`` (s) and ``values`` (SI)."""

    times: tuple[float, ...]
    values: tuple[float, ...]

    def __post_init__(self) -> None:
        times, values = _breakpoints(type(self).__name__, self.times, self.values)
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "values", values)


@dataclass(frozen=True)
class Constant(_Signal):
    """A constant signal.

    Attributes
    ----------
    value : float
        The value, in the signal's SI unit (m for ``x_d``, Pa for a pressure, N for a load).
    """

    value: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "value", _finite("Constant", "value", self.value, "SI"))

    def evaluate(self, t: np.ndarray) -> np.ndarray:
        return np.full(np.shape(t), self.value)

    def range(self, duration: float) -> tuple[float, float]:
        return self.value, self.value  # both ``value``


@dataclass(frozen=True)
class PiecewiseLinear(_Breakpoints):
    """Linear interpolation between breakpoints, constant before the first and after the last.

    A ramp/slope reference; continuous, so it has no event times.

    Attributes
    ----------
    times : tuple of float
        The breakpoints, s: non-negative, strictly increasing, at least one.
    values : tuple of float
        The signal at each breakpoint, in its SI unit (as many as ``times``).
    """

    def evaluate(self, t: np.ndarray) -> np.ndarray:
        return np.interp(t, self.times, self.values)

    def range(self, duration: float) -> tuple[float, float]:
        # The extremes are attained at breakpoints or the ends.
        pts = [t for t in self.times if t <= duration] + [0.0, duration]
        v = self.evaluate(np.array(pts))
        return float(v.min()), float(v.max())


@dataclass(frozen=True)
class CosineSweep(_Signal):
    """``offset − amplitude·cos(2π·frequency·(t − start))`` for start ≤ t ≤ stop.

    Held constant before ``start`` and after ``stop`` (default: never stops): starts at rest
    (zero slope), so a run can begin at a standstill operating point without a
    start-up transient; stopping after whole periods ends at rest, too. Its
    :meth:`range` is the extremes on a grid of 20001 instants, clipped to
    offset ± |amplitude|.

    Attributes
    ----------
    offset : float
        The mean value, in the signal's SI unit.
    amplitude : float
        The amplitude, in the signal's SI unit (the value at ``start`` is offset − amplitude).
    frequency : float
        The frequency, Hz (positive).
    start : float
        When the sweep begins, s (non-negative; default 0).
    stop : float
        When it ends and the value is held, s (not before ``start``; default infinity).
    """

    offset: float
    amplitude: float
    frequency: float
    start: float = 0.0
    stop: float = math.inf

    def __post_init__(self) -> None:
        for name, unit in (("offset", "SI"), ("amplitude", "SI"), ("frequency", "Hz"),
                           ("start", "s")):
            object.__setattr__(self, name, _finite("CosineSweep", name,
                                                   getattr(self, name), unit))
        if self.frequency <= 0.0:
            raise ValueError(f"CosineSweep: frequency = {self.frequency!r} Hz must be positive")
        if self.start < 0.0:
            raise ValueError(f"CosineSweep: start = {self.start!r} s is negative")
        stop = float(self.stop)
        if math.isnan(stop) or stop < self.start:
            raise ValueError(f"CosineSweep: stop = {self.stop!r} s must not precede start = "
                             f"{self.start!r} s")
        object.__setattr__(self, "stop", stop)

    def evaluate(self, t: np.ndarray) -> np.ndarray:
        tt = np.clip(np.asarray(t, float), self.start, self.stop)
        phase = 2 * np.pi * self.frequency * (tt - self.start)
        return self.offset - self.amplitude * np.cos(phase)

    def range(self, duration: float) -> tuple[float, float]:
        t = np.linspace(0.0, duration, 20001)
        v = self.evaluate(t)
        lo, hi = self.offset - abs(self.amplitude), self.offset + abs(self.amplitude)
        return float(max(lo, v.min())), float(min(hi, v.max()))


@dataclass(frozen=True)
class PiecewiseConstant(_Breakpoints):
    """``values[i]`` on ``[times[i], times[i+1])``; ``times[0]`` must be 0 (load steps).

    Right-continuous at the steps; its :meth:`range` is the extremes of the values that
    start by the end of the interval.

    Attributes
    ----------
    times : tuple of float
        The step instants, s: strictly increasing, the first 0.
    values : tuple of float
        The value from each instant on, in the signal's SI unit (N for a load).
    """

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.times[0] != 0.0:
            raise ValueError(
                f"PiecewiseConstant: times[0] = {self.times[0]!r} s must be 0 (the value at "
                "the start of the run)"
            )

    def evaluate(self, t: np.ndarray) -> np.ndarray:
        idx = np.searchsorted(self.times, np.asarray(t, float), side="right") - 1
        return np.asarray(self.values)[np.clip(idx, 0, None)]

    def range(self, duration: float) -> tuple[float, float]:
        v = [val for t, val in zip(self.times, self.values) if t <= duration]
        return min(v), max(v)

    def event_times(self) -> tuple[float, ...]:
        """Times of the steps.

        Returns
        -------
        tuple of float
            ``times[1:]``, s.
        """
        return self.times[1:]


Signal = Constant | PiecewiseLinear | CosineSweep | PiecewiseConstant

# Units and physical limits of the reference names the controllers use.
REFERENCE_UNITS: dict[str, str] = {"x_d": "m", "p2_set": "Pa", "p1_set": "Pa"}


@dataclass(frozen=True)
class Scenario:
    """What happens during one closed-loop run (data only).

    Attributes
    ----------
    name : str
        Identifier (used in file names and tables).
    duration : float
        Length of the run, s; a whole number of samples.
    references : Mapping[str, Signal]
        Reference signals by reference name (``x_d`` in m, ``p2_set`` in Pa, ...).
    load_force : PiecewiseConstant
        Load force f_L opposing extension, N, held over each sample interval.
    initial_p2 : float
        Rod-side pressure of the standstill operating point the run starts from, Pa.
    description : str
        One sentence for tables and plots.
    """

    name: str
    duration: float
    references: Mapping[str, Signal]
    load_force: PiecewiseConstant
    initial_p2: float
    description: str = ""

    def __post_init__(self) -> None:
        owner = f"scenario {self.name!r}"
        duration = _finite(owner, "duration", self.duration, "s")
        if duration <= 0.0:
            raise ValueError(f"{owner}: duration = {duration!r} s must be positive")
        object.__setattr__(self, "duration", duration)
        object.__setattr__(self, "initial_p2",
                           _finite(owner, "initial_p2", self.initial_p2, "Pa"))
        if not isinstance(self.load_force, PiecewiseConstant):
            raise ValueError(f"{owner}: load_force must be a PiecewiseConstant, got "
                             f"{type(self.load_force).__name__}")
        refs = dict(self.references)
        for key, sig in refs.items():
            if not isinstance(sig, (Constant, PiecewiseLinear, CosineSweep,
                                    PiecewiseConstant)):
                raise ValueError(f"{owner}: reference {key!r} is not a signal: {sig!r}")
        object.__setattr__(self, "references", refs)

    # ------------------------------------------------------------------------------
    def sample_count(self, sample_time: float) -> int:
        """Number of samples N = duration / Ts (must be whole).

        Parameters
        ----------
        sample_time : float
            Ts, s.

        Returns
        -------
        int
            N.

        Raises
        ------
        ValueError
            If the duration is not a whole number of samples.
        """
        n = round(self.duration / sample_time)
        if n < 1 or abs(n * sample_time - self.duration) > _GRID_TOLERANCE * self.duration:
            below, above = nearest_sample_times([self.duration], sample_time)
            nearest = " and ".join(f"{t:g} s" for t in (below, above) if t is not None)
            raise ValueError(
                f"scenario {self.name!r}: duration = {self.duration!r} s is not a whole "
                f"number of samples of Ts = {sample_time!r} s "
                f"({self.duration / sample_time:.6g} samples); the nearest sample times "
                f"that divide it are {nearest}"
            )
        return n

    def validate(self, rig: RigParameters, sample_time: float,
                 reference_names: tuple[str, ...]) -> None:
        """Raise ValueError unless this scenario can be run on ``rig`` at ``sample_time``.

        Checks the sample time, that every reference the controller needs is given and
        within its physical range (x_d strictly inside the stroke (0, L); p2_set in
        [p_0, p_s)), that the initial p2 is in [p_0, p_s), that the duration and every
        load step lie on the sample grid.

        Parameters
        ----------
        rig : RigParameters
            The simulated rig (stroke, supply and tank pressure).
        sample_time : float
            The controller's Ts, s.
        reference_names : tuple of str
            The references the controller reads (``DiscreteController.reference_names``).

        Raises
        ------
        ValueError
            Naming the field, value and unit of the first problem.
        """
        owner = f"scenario {self.name!r}"
        ts = _finite(owner, "sample_time", sample_time, "s")
        if ts <= 0.0:
            raise ValueError(f"{owner}: sample_time = {ts!r} s must be positive")
        if ts > self.duration:
            raise ValueError(f"{owner}: sample_time = {ts!r} s is longer than the duration "
                             f"{self.duration!r} s")
        self.sample_count(ts)
        for t in self.load_force.event_times():
            k = round(t / ts)
            if abs(k * ts - t) > _GRID_TOLERANCE * max(t, ts):
                raise ValueError(
                    f"{owner}: load step at {t!r} s is not on the sample grid of "
                    f"Ts = {ts!r} s (a zero-order hold can only change at samples)"
                )
        missing = [n for n in reference_names if n not in self.references]
        if missing:
            raise ValueError(f"{owner}: the controller needs references {missing} "
                             f"(given: {sorted(self.references)})")
        for name in reference_names:
            lo, hi = self.references[name].range(self.duration)
            unit = REFERENCE_UNITS.get(name, "SI")
            if name == "x_d" and not (0.0 < lo and hi < rig.stroke):
                bad = lo if lo <= 0.0 else hi
                raise ValueError(
                    f"{owner}: reference x_d reaches {bad!r} m, outside the stroke "
                    f"(0, {rig.stroke!r}) m"
                )
            if name in ("p2_set", "p1_set") and not (rig.tank_pressure <= lo
                                                     and hi < rig.supply_pressure):
                bad = lo if lo < rig.tank_pressure else hi
                raise ValueError(
                    f"{owner}: reference {name} reaches {bad!r} {unit}, outside "
                    f"[tank_pressure, supply_pressure) = [{rig.tank_pressure!r}, "
                    f"{rig.supply_pressure!r}) Pa"
                )
        if not rig.tank_pressure <= self.initial_p2 < rig.supply_pressure:
            raise ValueError(
                f"{owner}: initial_p2 = {self.initial_p2!r} Pa is outside [tank_pressure, "
                f"supply_pressure) = [{rig.tank_pressure!r}, {rig.supply_pressure!r}) Pa"
            )

    def sample(self, sample_time: float, reference_names: tuple[str, ...]
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The scenario on the sample grid.

        Parameters
        ----------
        sample_time : float
            Ts, s.
        reference_names : tuple of str
            The references to sample, in the controller's order.

        Returns
        -------
        time : np.ndarray
            ``(N+1,)`` sample instants t_k = k·Ts, s.
        references : np.ndarray
            ``(N, n_r)`` reference vector at t_k, columns in ``reference_names`` order.
        load_force : np.ndarray
            ``(N,)`` load held over [t_k, t_{k+1}), N.
        """
        n = self.sample_count(sample_time)
        time = np.arange(n + 1) * sample_time
        tk = time[:-1]
        refs = np.column_stack(
            [self.references[name].evaluate(tk) for name in reference_names]
        ) if reference_names else np.zeros((n, 0))
        # The load is sampled half a step in: exact on the grid, immune to round-off
        # of k·Ts against a step time that lies on the grid.
        load = self.load_force.evaluate(tk + 0.5 * sample_time)
        return time, refs, load


def check_meter_out_set_points(scenario: Scenario, rig: RigParameters, sample_time: float,
                               switch_velocity: float) -> None:
    """Refuse set-points that cannot hold the load, for a controller whose roles follow the motion.

    The controller's references are x_d, p2_set, p1_set.
    Sample by sample, the roles are those the controller takes (extending while x_d
    rises faster than ``switch_velocity``, retracting while it falls faster, held in
    between), and the meter-out set-point of those roles (p2_set extending, p1_set
    retracting) must lie in the range
    :func:`~smehs_sym.plant.operating_point.meter_out_pressure_range` gives for that
    position, velocity and load: below it an overrunning load pulls the meter-in chamber
    below the air-release pressure and the rod runs away; above it the meter-in chamber
    would need more than the supply.

    Parameters
    ----------
    scenario : Scenario
        The run (its references x_d, m, p2_set and p1_set, Pa, and its load, N).
    rig : RigParameters
        The simulated rig.
    sample_time : float
        The controller sample time Ts, s.
    switch_velocity : float
        The demanded velocity beyond which the roles switch, m/s (positive).

    Raises
    ------
    ValueError
        Naming the time, the roles, the set-point and the pressure it needs, at the first
        sample whose set-point lies outside the range.
    """
    owner = f"scenario {scenario.name!r}"
    time, refs, load = scenario.sample(sample_time, ("x_d", "p2_set", "p1_set"))
    x_d = scenario.references["x_d"].evaluate(time)
    extending = True
    checked: set[tuple] = set()
    for k in range(time.size - 1):
        velocity = (x_d[k + 1] - x_d[k]) / sample_time
        if extending and velocity < -switch_velocity:
            extending = False
        elif not extending and velocity > switch_velocity:
            extending = True
        name = "p2_set" if extending else "p1_set"
        set_point = float(refs[k, 1] if extending else refs[k, 2])
        key = (extending, round(float(x_d[k]), 4), round(velocity, 4),
               round(float(load[k]), 1), round(set_point, 0))
        if key in checked:
            continue
        checked.add(key)
        limits = meter_out_pressure_range(float(x_d[k]), velocity, float(load[k]), extending,
                                          rig)
        roles = (f"{'extending' if extending else 'retracting'} at {velocity:.4g} m/s "
                 f"against a load of {load[k]:.6g} N")
        if set_point < limits.minimum:
            raise ValueError(
                f"{owner}: at t = {time[k]:.6g} s ({roles}) the meter-out set-point {name} "
                f"= {set_point:.6g} Pa cannot hold the load: it needs at least "
                f"{limits.minimum:.6g} Pa, or the meter-in chamber falls below "
                f"{limits.floor:.6g} Pa and the rod runs away; raise {name}")
        if set_point > limits.maximum:
            raise ValueError(
                f"{owner}: at t = {time[k]:.6g} s ({roles}) the meter-out set-point {name} "
                f"= {set_point:.6g} Pa is above the {limits.maximum:.6g} Pa at which the "
                f"meter-in chamber would need more than the supply pressure; lower {name}")
