"""A realistic rig around the plant: sensors, servo-valve non-idealities, a load that
changes over a finite time, and the uncertainty inputs Δ1–Δ3 as signals.

Everything here acts on the **plant side** of the sampled loop; the controller still
reads only y = (x_L, p1, p2), now as a real controller would see it:

* **sensors** (:class:`PressureSensors`, :class:`PositionSensor`): the pressures pass a
  first-order lag (a continuous element integrated with the plant), then every channel
  gets an accuracy-class offset (drawn once per run) and white noise (drawn per
  sample), then the converter's resolution (``q·floor(y/q + 1/2)``);
* **servo valves** (:class:`ServoValves`): the held command u_k passes a null shift, a
  threshold (deadzone ``v − clip(v, −d, d)``) and a hysteresis (play operator of width
  2h, ``o_k = clip(o_(k−1), v_k − h, v_k + h)``) before it reaches the valve's
  second-order spool dynamics. All three act on the held command, so they are sampled
  exactly (the command is constant over the sample) and the plant between samples
  stays the smooth ODE it was, with finite Jacobians;
* **load release** (:class:`LoadRelease`): every step of the scenario's load becomes a
  ramp or a first-order release; inside each sample the plant sees the load linearly
  interpolated between its values at t_k and t_(k+1) (exact for a ramp whose ends lie
  on the grid; for a first-order release of time constant τ the chord is within
  Δf·(Ts/τ)²/8 of the curve);
* **uncertainty** (:class:`DeltaSignal`): Δ1, Δ2 (Pa/s) and Δ3 (N) of eqs. (19)–(21)
  as a constant, steps and coloured (first-order, exactly discretised) noise, held
  over each sample.

:class:`RigEffects` holds them, every default with its unit and source class as
dataclass metadata (``RigEffects.describe()``). Random sequences are drawn from
``numpy.random.SeedSequence(seed)`` with one child stream per kind (offsets, sensor
noise, Δ noise), so switching one effect on never changes another's sequence; they are
recorded in the result (:class:`RigRecord`). An element that is off is not built into
the sample Function at all, so :meth:`RigEffects.off` reproduces the plain simulation
bit for bit.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from smehs_sym.loop.plant_step import (
    ADAPTIVE_PRESSURE_MARGIN,
    ADAPTIVE_SPOOL_LIMIT,
    ADAPTIVE_TOLERANCE,
    STATE_SCALE,
    adaptive_rk4_function,
)
from smehs_sym.loop.scenarios import PiecewiseConstant
from smehs_sym.plant.model import INPUTS, plant

PRESSURE_FULL_SCALE = 25e6
"""Range of the pressure transducers, Pa (a 0–250 bar industrial class)."""


def _f(default, unit: str, source: str):
    return field(default=default, metadata={"unit": unit, "source": source})


def _check(owner: str, name: str, value: float, unit: str, *, positive: bool = False,
           non_negative: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
        raise ValueError(f"{owner}: {name} must be a real number in {unit}, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{owner}: {name} = {value!r} {unit} is not finite")
    if positive and value <= 0.0:
        raise ValueError(f"{owner}: {name} = {value!r} {unit} must be positive")
    if non_negative and value < 0.0:
        raise ValueError(f"{owner}: {name} = {value!r} {unit} must not be negative")
    return value


def _validate_fields(obj, positive: tuple[str, ...] = (),
                     non_negative: tuple[str, ...] = ()) -> None:
    owner = type(obj).__name__
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            object.__setattr__(obj, f.name, _check(
                owner, f.name, value, f.metadata.get("unit", ""),
                positive=f.name in positive, non_negative=f.name in non_negative))


def _set_pair(obj: object, name: str, meaning: str, unit: str) -> None:
    """Replace the pair field ``name`` of the frozen ``obj`` by a tuple of two checked
    finite numbers (ValueError naming the class, the field and ``meaning``)."""
    owner, values = type(obj).__name__, getattr(obj, name)
    if len(values) != 2:
        raise ValueError(f"{owner}: {name} must be {meaning}, got {values!r}")
    object.__setattr__(obj, name, tuple(
        _check(owner, f"{name}[{k}]", v, unit) for k, v in enumerate(values)))


@dataclass(frozen=True)
class PressureSensors:
    """The two pressure transducers (p1, p2): lag, offset, noise, resolution.

    Attributes
    ----------
    full_scale : float
        Measuring range, Pa; offset and noise are fractions of it (default 25e6 Pa).
    accuracy : float
        Offset bound, fraction of full scale: each sensor's offset is drawn once per run
        from U(−accuracy, accuracy)·FS unless ``offsets`` is given.
    noise : float
        Standard deviation of the white measurement noise, fraction of full scale.
    time_constant : float
        Time constant of the first-order lag, s (0: no lag).
    resolution : float
        Quantisation step of the converter, Pa (0: none).
    offsets : tuple of float or None
        Fixed offsets (p1, p2), Pa, instead of the drawn ones (None: drawn).
    """

    full_scale: float = _f(PRESSURE_FULL_SCALE, "Pa",
                           "0-250 bar industrial transducer class (notes: sensors)")
    """Measuring range, Pa; offset and noise are fractions of it."""
    accuracy: float = _f(0.0025, "1 (of FS)",
                         "data sheet class: accuracy +-0.25 % FS typical (+-0.5 % max)")
    """Offset bound as a fraction of full scale: each sensor's offset is drawn once per
    run from U(−accuracy, accuracy)·FS (unless ``offsets`` is given)."""
    noise: float = _f(0.001, "1 (of FS)",
                      "assumption: white noise 0.05-0.1 % FS (not a data-sheet figure); "
                      "the upper end")
    """Standard deviation of the white measurement noise, fraction of full scale."""
    time_constant: float = _f(1.5e-3, "s",
                              "issue 12: first-order lag 1.5 ms; data sheets give a "
                              "rise time <= 1.5 ms (tau <= 0.7 ms), so conservative")
    """Time constant of the sensor's first-order lag, s (0: no lag)."""
    resolution: float = _f(PRESSURE_FULL_SCALE / 2**16, "Pa",
                           "analogue output through a 16-bit converter (FS/65536)")
    """Quantisation step of the converter, Pa (0: none)."""
    offsets: tuple[float, float] | None = _f(None, "Pa",
                                             "drawn per run unless given")
    """Fixed offsets (p1, p2), Pa, instead of the drawn ones."""

    def __post_init__(self) -> None:
        _validate_fields(self, positive=("full_scale",),
                         non_negative=("accuracy", "noise", "time_constant", "resolution"))
        if self.offsets is not None:
            _set_pair(self, "offsets", "(p1, p2) in Pa", "Pa")


@dataclass(frozen=True)
class PositionSensor:
    """The rod position sensor (magnetostrictive, SSI): resolution and noise.

    Attributes
    ----------
    resolution : float
        Quantisation step, m (0: none).
    noise : float
        Standard deviation of the white measurement noise, m.
    """

    resolution: float = _f(2e-6, "m", "magnetostrictive SSI sensor class: resolution "
                                      "down to 2 um")
    """Quantisation step, m (0: none)."""
    noise: float = _f(2.5e-6, "m", "magnetostrictive sensor class: repeatability about "
                                   "2.5 um, taken as the noise's standard deviation")
    """Standard deviation of the white measurement noise, m."""

    def __post_init__(self) -> None:
        _validate_fields(self, non_negative=("resolution", "noise"))


@dataclass(frozen=True)
class ServoValves:
    """Non-idealities of both servo valves on their held commands (normalised).

    Attributes
    ----------
    threshold : float
        Deadzone half-width d, fraction of the rated command: |u| ≤ d moves nothing,
        beyond it u − sign(u)·d.
    hysteresis : float
        Full width of the hysteresis loop, fraction of the rated command (play operator of
        half-width h = hysteresis/2).
    null_shift : tuple of float
        Offsets added to (u1, u2) before the other elements, fraction of the rated command.
    """

    threshold: float = _f(0.001, "1 (of rated command)",
                          "data sheet class: threshold < 0.1 % of rated command "
                          "(high-response servo valve)")
    """Deadzone half-width d: |u| ≤ d moves nothing, beyond it u − sign(u)·d."""
    hysteresis: float = _f(0.01, "1 (of rated command)",
                           "data sheet class: hysteresis < 0.5 % (servo) to < 2 % "
                           "(industrial proportional valve); 1 % mid-class")
    """Full width of the hysteresis loop (play operator of half-width h = hysteresis/2)."""
    null_shift: tuple[float, float] = _f((0.0, 0.0), "1 (of rated command)",
                                         "optional; data sheets allow < 2-3 % null bias")
    """Offset added to (u1, u2) before the other elements."""

    def __post_init__(self) -> None:
        _validate_fields(self, non_negative=("threshold", "hysteresis"))
        _set_pair(self, "null_shift", "(u1, u2)", "1")


LOAD_RELEASE_KINDS = ("ramp", "first_order")


@dataclass(frozen=True)
class LoadRelease:
    """How every step of the scenario's load force happens in time.

    Attributes
    ----------
    kind : {"ramp", "first_order"}
        ``"ramp"`` (linear over ``duration``) or ``"first_order"`` (time constant
        ``duration``).
    duration : float
        Ramp duration or time constant, s (0: the step of the scenario).
    """

    kind: str = _f("ramp", "", "ramp or first_order")
    """``"ramp"`` (linear over ``duration``) or ``"first_order"`` (time constant
    ``duration``)."""
    duration: float = _f(0.01, "s",
                         "data sheet class: size-6 solenoid directional valves switch "
                         "in 10-50 ms; 10 ms, the fast end (the largest plant-alone swing)")
    """Ramp duration or time constant, s (0: the step of the scenario)."""

    def __post_init__(self) -> None:
        if self.kind not in LOAD_RELEASE_KINDS:
            raise ValueError(f"LoadRelease: kind = {self.kind!r} is not one of "
                             f"{LOAD_RELEASE_KINDS}")
        _validate_fields(self, non_negative=("duration",))

    def profile(self, load: PiecewiseConstant, t: np.ndarray) -> np.ndarray:
        """The load at times ``t`` (s), N: each step of ``load`` released this way.

        Parameters
        ----------
        load : PiecewiseConstant
            The scenario's load force, N, with its steps.
        t : np.ndarray
            Times, s.

        Returns
        -------
        np.ndarray
            The released load at ``t`` (shape of ``t``), N.
        """
        t = np.asarray(t, float)
        out = np.full(t.shape, load.values[0])
        for t_step, before, after in zip(load.times[1:], load.values[:-1],
                                         load.values[1:]):
            tau = t - t_step
            if self.duration == 0.0:
                g = (tau >= 0.0).astype(float)
            elif self.kind == "ramp":
                g = np.clip(tau / self.duration, 0.0, 1.0)
            else:
                g = np.where(tau > 0.0, -np.expm1(-np.maximum(tau, 0.0) / self.duration),
                             0.0)
            out = out + (after - before) * g
        return out


@dataclass(frozen=True)
class DeltaSignal:
    """One uncertainty input Δ_i: constant + steps + coloured noise (held per sample).

    Attributes
    ----------
    constant : float
        Constant part, SI (Pa/s for Δ1, Δ2; N for Δ3).
    steps : PiecewiseConstant or None
        Piecewise-constant part (its value at t = 0 included), same unit; None: none.
    noise_std : float
        Stationary standard deviation of the coloured noise, same unit (0: none).
    noise_correlation_time : float
        Correlation time of the first-order (Ornstein-Uhlenbeck) noise, s (positive).
    """

    constant: float = _f(0.0, "SI (Pa/s for Delta1, Delta2; N for Delta3)", "off")
    """Constant part."""
    steps: PiecewiseConstant | None = _f(None, "SI", "off")
    """Piecewise-constant part (its value at t = 0 included)."""
    noise_std: float = _f(0.0, "SI", "off")
    """Stationary standard deviation of the coloured noise."""
    noise_correlation_time: float = _f(0.01, "s", "first-order (Ornstein-Uhlenbeck) "
                                                  "noise, 10 ms")
    """Correlation time of the coloured noise, s."""

    def __post_init__(self) -> None:
        _validate_fields(self, positive=("noise_correlation_time",),
                         non_negative=("noise_std",))
        if self.steps is not None and not isinstance(self.steps, PiecewiseConstant):
            raise ValueError(f"DeltaSignal: steps must be a PiecewiseConstant, got "
                             f"{type(self.steps).__name__}")

    def sample(self, t: np.ndarray, sample_time: float, normals: np.ndarray) -> np.ndarray:
        """Values held over [t_k, t_(k+1)) for the sample instants ``t``.

        Parameters
        ----------
        t : np.ndarray
            The sample instants t_k, s.
        sample_time : float
            The sample time Ts, s (the steps are read half a sample in; the noise is
            discretised exactly over Ts).
        normals : np.ndarray
            Standard normal draws, one per sample.

        Returns
        -------
        np.ndarray
            Δ_i held over each sample (shape of ``t``), in its SI unit.
        """
        value = np.full(t.shape, self.constant)
        if self.steps is not None:
            value = value + self.steps.evaluate(t + 0.5 * sample_time)
        if self.noise_std > 0.0:
            a = math.exp(-sample_time / self.noise_correlation_time)
            b = self.noise_std * math.sqrt(1.0 - a * a)
            noise = np.empty(t.shape)
            noise[0] = self.noise_std * normals[0]
            for k in range(1, t.size):
                noise[k] = a * noise[k - 1] + b * normals[k]
            value = value + noise
        return value


@dataclass(frozen=True)
class RigEffects:
    """What a real rig adds to the simulated plant (defaults: data-sheet classes).

    ``RigEffects()`` is the documented realistic rig; :meth:`off` switches everything
    off (the plain simulation, bit for bit); an element set to ``None`` is absent.

    Attributes
    ----------
    pressure : PressureSensors or None
        The pressure transducers (None: ideal).
    position : PositionSensor or None
        The rod position sensor (None: ideal).
    valves : ServoValves or None
        The servo valves' non-idealities (None: ideal).
    load_release : LoadRelease or None
        How the load steps happen (None: the scenario's held load).
    uncertainty : tuple of three DeltaSignal or None
        Δ1, Δ2 (Pa/s) and Δ3 (N) (None, the default: zero).
    seed : int
        Seed of every random sequence of a run (non-negative).
    """

    pressure: PressureSensors | None = _f(PressureSensors(), "", "see PressureSensors")
    position: PositionSensor | None = _f(PositionSensor(), "", "see PositionSensor")
    valves: ServoValves | None = _f(ServoValves(), "", "see ServoValves")
    load_release: LoadRelease | None = _f(LoadRelease(), "", "see LoadRelease")
    uncertainty: tuple[DeltaSignal, DeltaSignal, DeltaSignal] | None = _f(
        None, "", "off by default (the plant/model mismatch comes from the parameters)")
    seed: int = _f(0, "", "seed of every random sequence of a run")

    def __post_init__(self) -> None:
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) \
                or self.seed < 0:
            raise ValueError(f"RigEffects: seed = {self.seed!r} must be an integer >= 0")
        object.__setattr__(self, "seed", int(self.seed))
        if self.uncertainty is not None:
            if len(self.uncertainty) != 3 or not all(isinstance(d, DeltaSignal)
                                                     for d in self.uncertainty):
                raise ValueError("RigEffects: uncertainty must be three DeltaSignal "
                                 "(Delta1, Delta2, Delta3)")
            object.__setattr__(self, "uncertainty", tuple(self.uncertainty))

    @classmethod
    def off(cls, seed: int = 0) -> RigEffects:
        """No effect at all: the plain simulation.

        Parameters
        ----------
        seed : int
            The seed kept (default 0; unused while everything is off).

        Returns
        -------
        RigEffects
            Every element None.
        """
        return cls(pressure=None, position=None, valves=None, load_release=None,
                   uncertainty=None, seed=seed)

    def with_seed(self, seed: int) -> RigEffects:
        """The same effects with another seed.

        Parameters
        ----------
        seed : int
            The new seed (non-negative).

        Returns
        -------
        RigEffects
            A copy with ``seed`` replaced.
        """
        return dataclasses.replace(self, seed=seed)

    def structure(self) -> Structure:
        """Which elements the sample Function needs (the numeric values are inputs).

        Returns
        -------
        Structure
            One flag per element; an element that is off or zero is not built in.
        """
        p, x, v, lr = self.pressure, self.position, self.valves, self.load_release
        return Structure(
            pressure_lag=p is not None and p.time_constant > 0.0,
            pressure_quantised=p is not None and p.resolution > 0.0,
            position_quantised=x is not None and x.resolution > 0.0,
            deadzone=v is not None and v.threshold > 0.0,
            play=v is not None and v.hysteresis > 0.0,
            null_shift=v is not None,
            load_interpolated=lr is not None and lr.duration > 0.0)

    def element_values(self) -> np.ndarray:
        """The numeric inputs of the sample Function (:data:`ELEMENT_NAMES` order).

        Returns
        -------
        np.ndarray
            The pressure lag's time constant (s), the position (m) and p1, p2 (Pa)
            resolutions, the two null shifts, the threshold and the play half-width (fractions
            of the rated command); 0 for an element that is off.
        """
        p, x, v = self.pressure, self.position, self.valves
        return np.array([
            p.time_constant if p is not None else 0.0,
            x.resolution if x is not None else 0.0,
            p.resolution if p is not None else 0.0,
            p.resolution if p is not None else 0.0,
            v.null_shift[0] if v is not None else 0.0,
            v.null_shift[1] if v is not None else 0.0,
            v.threshold if v is not None else 0.0,
            v.hysteresis / 2 if v is not None else 0.0,
        ])

    @staticmethod
    def describe() -> list[tuple[str, str, object, str, str]]:
        """``(element, field, default, unit, source)`` of every documented default.

        Returns
        -------
        list of tuple
            One row per field of :class:`PressureSensors`, :class:`PositionSensor`,
            :class:`ServoValves`, :class:`LoadRelease` and :class:`DeltaSignal`: class name,
            field name, default, unit (text) and its source.
        """
        rows = []
        for cls in (PressureSensors, PositionSensor, ServoValves, LoadRelease, DeltaSignal):
            for f in dataclasses.fields(cls):
                rows.append((cls.__name__, f.name, f.default, f.metadata["unit"],
                             f.metadata["source"]))
        return rows


ELEMENT_NAMES = ("pressure_time_constant", "position_resolution", "p1_resolution",
                 "p2_resolution", "null_shift_1", "null_shift_2", "threshold",
                 "play_half_width")
EXOGENOUS_NAMES = ("f_L_start", "f_L_end", "Delta1", "Delta2", "Delta3", "e_x_L", "e_p1",
                   "e_p2")
"""Rows of the per-sample input matrix of an effects run: the load at t_k and t_(k+1),
Δ1–Δ3 held, and the measurement error (offset + noise) of each channel."""


@dataclass(frozen=True)
class Structure:
    """The elements built into an effects sample Function (a cache key).

    Attributes
    ----------
    pressure_lag : bool
        The pressure sensors' first-order lags (two more states).
    pressure_quantised : bool
        The pressure converters' resolution.
    position_quantised : bool
        The position sensor's resolution.
    deadzone : bool
        The valves' threshold.
    play : bool
        The valves' hysteresis (two more states).
    null_shift : bool
        The valves' null shift.
    load_interpolated : bool
        The load linearly interpolated within each sample (a finite release).
    """

    pressure_lag: bool
    pressure_quantised: bool
    position_quantised: bool
    deadzone: bool
    play: bool
    null_shift: bool
    load_interpolated: bool

    @property
    def extra_states(self) -> tuple[str, ...]:
        """Names of the states the rig adds to the plant's eight."""
        return ((("p1_sensor", "p2_sensor") if self.pressure_lag else ())
                + (("play_u1", "play_u2") if self.play else ()))


@dataclass(frozen=True)
class RigRecord:
    """What the rig effects did in one run (SI units).

    Attributes
    ----------
    effects : RigEffects
    measurements : np.ndarray
        ``(N+1, 3)`` y = (x_L, p1, p2) as the controller read it at every sample (the
        last row: what it would read at the end).
    true_outputs : np.ndarray
        ``(N+1, 3)`` the plant's (x_L, p1, p2) at the samples.
    sensor_offsets : np.ndarray
        ``(3,)`` the offset of each channel (drawn or given), m, Pa, Pa.
    measurement_noise : np.ndarray
        ``(N+1, 3)`` the white-noise sequence added to each channel.
    valve_inputs : np.ndarray
        ``(N, 2)`` the commands after null shift, threshold and hysteresis.
    uncertainty : np.ndarray
        ``(N, 3)`` Δ1 (Pa/s), Δ2 (Pa/s), Δ3 (N) held over each sample.
    load_start, load_end : np.ndarray
        ``(N,)`` the load at t_k and t_(k+1); the plant sees the straight line between
        them (``result.load_force`` is their mean, the equivalent held load).
    extra_state_names : tuple[str, ...]
    extra_states : np.ndarray
        ``(N+1, n)`` the rig's own states (sensor lags, valve play).
    """

    effects: RigEffects
    measurements: np.ndarray
    true_outputs: np.ndarray
    sensor_offsets: np.ndarray
    measurement_noise: np.ndarray
    valve_inputs: np.ndarray
    uncertainty: np.ndarray
    load_start: np.ndarray
    load_end: np.ndarray
    extra_state_names: tuple[str, ...]
    extra_states: np.ndarray


# --- Random sequences and the per-sample inputs ----------------------------------------


@dataclass(frozen=True)
class Exogenous:
    """The per-sample inputs of an effects run, drawn before it starts.

    Attributes
    ----------
    matrix : np.ndarray
        ``(8, N)``, rows :data:`EXOGENOUS_NAMES`: the load at t_k and t_(k+1) (N), Δ1, Δ2
        (Pa/s), Δ3 (N), and the measurement errors of x_L (m), p1, p2 (Pa).
    offsets : np.ndarray
        ``(3,)`` the sensor offsets of x_L (m), p1, p2 (Pa).
    noise : np.ndarray
        ``(N+1, 3)`` the white measurement noise of each channel (m, Pa, Pa).
    final_error : np.ndarray
        ``(3,)`` the measurement error (offset + noise) at t_N (m, Pa, Pa).
    """

    matrix: np.ndarray  # (8, N): EXOGENOUS_NAMES rows
    offsets: np.ndarray  # (3,)
    noise: np.ndarray  # (N+1, 3)
    final_error: np.ndarray  # (3,) measurement error at t_N


def exogenous_inputs(effects: RigEffects, scenario_load: PiecewiseConstant,
                     time: np.ndarray, held_load: np.ndarray,
                     sample_time: float) -> Exogenous:
    """Draw the sequences of one run and lay out the per-sample input matrix.

    Parameters
    ----------
    effects : RigEffects
        The rig effects (its ``seed`` seeds the offsets, the sensor noise and the Δ noise,
        one child stream each).
    scenario_load : PiecewiseConstant
        The scenario's load force, N.
    time : np.ndarray
        ``(N+1,)`` sample instants, s.
    held_load : np.ndarray
        ``(N,)`` the plain simulation's load per sample, N (used when there is no release).
    sample_time : float
        The sample time Ts, s.

    Returns
    -------
    Exogenous
        The per-sample input matrix and the drawn offsets and noise.
    """
    n = time.size - 1
    offsets_rng, noise_rng, delta_rng = (
        np.random.default_rng(s) for s in np.random.SeedSequence(effects.seed).spawn(3))
    unit_offsets = offsets_rng.uniform(-1.0, 1.0, size=3)
    normals = noise_rng.standard_normal((n + 1, 3))
    offsets = np.zeros(3)
    sigma = np.zeros(3)
    if effects.position is not None:
        sigma[0] = effects.position.noise
    p = effects.pressure
    if p is not None:
        sigma[1:] = p.noise * p.full_scale
        offsets[1:] = (np.asarray(p.offsets) if p.offsets is not None
                       else unit_offsets[1:] * p.accuracy * p.full_scale)
    noise = normals * sigma
    lr = effects.load_release
    if lr is not None and lr.duration > 0.0:
        start, end = lr.profile(scenario_load, time[:-1]), lr.profile(scenario_load, time[1:])
    elif lr is not None:
        start = end = lr.profile(scenario_load, time[:-1] + 0.5 * sample_time)
    else:
        start = end = np.asarray(held_load, float)
    delta = np.zeros((3, n))
    if effects.uncertainty is not None:
        delta_normals = delta_rng.standard_normal((3, n))
        for i, d in enumerate(effects.uncertainty):
            delta[i] = d.sample(time[:-1], sample_time, delta_normals[i])
    error = offsets + noise
    matrix = np.vstack([start, end, delta, error[:-1].T])
    return Exogenous(matrix, offsets, noise, error[-1])


# --- The sample Function -----------------------------------------------------------


def _measure(x_aug: ca.MX, error: ca.MX, elements: ca.MX, s: Structure) -> ca.MX:
    """y as the controller reads it, from the augmented state and the error."""
    pressures = x_aug[8:10] if s.pressure_lag else x_aug[2:4]
    y = ca.vertcat(x_aug[0], pressures) + error
    parts = [y[0], y[1], y[2]]
    if s.position_quantised:
        q = elements[1]
        parts[0] = q * ca.floor(y[0] / q + 0.5)
    if s.pressure_quantised:
        for i in (1, 2):
            q = elements[1 + i]
            parts[i] = q * ca.floor(y[i] / q + 0.5)
    return ca.vertcat(*parts)


def measurement_function(s: Structure) -> ca.Function:
    """``measure(x_aug, error, elements) -> y`` (also used for the controller's init).

    Parameters
    ----------
    s : Structure
        The elements built in.

    Returns
    -------
    casadi.Function
        ``(x_aug, error, elements) -> y``: the augmented state (plant states, then
        :attr:`Structure.extra_states`), the measurement errors (m, Pa, Pa), the
        :data:`ELEMENT_NAMES` values; y = (x_L m, p1 Pa, p2 Pa) as the controller reads it.
    """
    n = 8 + len(s.extra_states)
    x = ca.MX.sym("x", n)
    e = ca.MX.sym("e", 3)
    el = ca.MX.sym("el", len(ELEMENT_NAMES))
    return ca.Function("rig_measure", [x, e, el], [_measure(x, e, el, s)])


def _valves(u: ca.MX, play_state: ca.MX | None, elements: ca.MX, s: Structure
            ) -> tuple[ca.MX, ca.MX | None]:
    v = u
    if s.null_shift:
        v = v + elements[4:6]
    if s.deadzone:
        d = elements[6]
        v = v - ca.fmin(ca.fmax(v, -d), d)
    if s.play:
        h = elements[7]
        v = ca.fmin(ca.fmax(play_state, v - h), v + h)
        return v, v
    return v, None


def _augmented_ode(s: Structure) -> ca.Function:
    """``f(t, x_aug, u, slope, p, tau) -> x_aug_dot``: the plant (``plant().ode``) with
    the load ``u[2] + slope·t`` and, with a lag, the two pressure sensors."""
    f = plant()
    n_lag = 2 if s.pressure_lag else 0
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", 8 + n_lag)
    u = ca.SX.sym("u", len(INPUTS))
    slope = ca.SX.sym("slope")
    p = ca.SX.sym("p", len(f.parameter_names))
    tau = ca.SX.sym("tau")
    load = u[2] + slope * t if s.load_interpolated else u[2]
    xdot = f.ode(x[:8], ca.vertcat(u[0], u[1], load, u[3], u[4], u[5]), p)
    if n_lag:
        xdot = ca.vertcat(xdot, (x[2:4] - x[8:10]) / tau)
    return ca.Function("rig_ode", [t, x, u, slope, p, tau], [xdot])


@functools.cache
def augmented_plant_step(s: Structure, solver: str, sample_time: float, rtol: float,
                         atol: float, substeps: int, max_num_steps: int,
                         compiled: bool) -> ca.Function:
    """``step(x_aug, u, slope, p, tau) -> x_aug_next`` over one sample.

    The plant with an interpolated load and/or the pressure sensors' lags (built once per
    setting).

    Parameters
    ----------
    s : Structure
        The elements built in (a sensor lag adds two states).
    solver : {"cvodes", "idas", "rk4", "rk4_adaptive"}
        The integrator over the sample.
    sample_time : float
        The sample time Ts, s.
    rtol : float
        Relative tolerance of CVODES/IDAS.
    atol : float
        Absolute tolerance of CVODES/IDAS on the scaled states, dimensionless.
    substeps : int
        Fixed RK4 substeps per sample (``"rk4"`` only).
    max_num_steps : int
        Largest number of CVODES/IDAS internal steps per sample.
    compiled : bool
        Compile the CVODES/IDAS right-hand side with gcc.

    Returns
    -------
    casadi.Function
        ``(x_aug, u, slope, p, tau) -> x_aug_next``: the plant states (SI units) and the
        sensor states (Pa), the six plant inputs (the load at t_k), the load's slope over
        the sample (N/s), the rig parameters and the sensors' time constant (s).
    """
    from smehs_sym.loop import simulate as sim

    ts = float(sample_time)
    n_aug = 8 + (2 if s.pressure_lag else 0)
    rhs = _augmented_ode(s)
    npar = len(plant().parameter_names)
    x = ca.MX.sym("x", n_aug)
    u = ca.MX.sym("u", len(INPUTS))
    slope = ca.MX.sym("slope")
    p = ca.MX.sym("p", npar)
    tau = ca.MX.sym("tau")
    scale = np.concatenate([STATE_SCALE, np.full(n_aug - 8, 1e7)])
    if solver == "rk4":
        h = ts / substeps
        ts_ = ca.SX.sym("t")
        xs = ca.SX.sym("x", n_aug)
        us, ss, ps, taus = (ca.SX.sym("u", len(INPUTS)), ca.SX.sym("s"),
                            ca.SX.sym("p", npar), ca.SX.sym("tau"))
        k1 = rhs(ts_, xs, us, ss, ps, taus)
        k2 = rhs(ts_ + h / 2, xs + h / 2 * k1, us, ss, ps, taus)
        k3 = rhs(ts_ + h / 2, xs + h / 2 * k2, us, ss, ps, taus)
        k4 = rhs(ts_ + h, xs + h * k3, us, ss, ps, taus)
        sub = ca.Function("rig_rk4_substep", [ts_, xs, us, ss, ps, taus],
                          [xs + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
        xk = x
        for j in range(substeps):
            xk = sub(j * h, xk, u, slope, p, tau)
        return ca.Function("rig_plant_step", [x, u, slope, p, tau], [xk])
    if solver == "rk4_adaptive":
        nu = len(INPUTS)
        air = nu + 1 + plant().parameter_names.index("air_release_pressure")
        adaptive = adaptive_rk4_function(
            "rig_rk4_adaptive",
            lambda t_, x_, a_: rhs(t_, x_, a_[:nu], a_[nu], a_[nu + 1:nu + 1 + npar],
                                   a_[nu + 1 + npar]),
            n_aug, nu + 2 + npar, air, ts, ADAPTIVE_TOLERANCE, ADAPTIVE_PRESSURE_MARGIN,
            ADAPTIVE_SPOOL_LIMIT)
        return ca.Function("rig_plant_step", [x, u, slope, p, tau],
                           [adaptive(x, ca.vertcat(u, slope, p, tau))[0]])
    opts = {"reltol": rtol, "abstol": atol, "max_num_steps": max_num_steps,
            "disable_internal_warnings": True}
    if compiled:
        opts.update(jit=True, compiler="shell", jit_cleanup=False,
                    jit_options={"compiler": sim._c_compiler(), "flags": ["-O2"],
                                 "verbose": False, "cleanup": False})
    t_s = ca.SX.sym("t")
    xs = ca.SX.sym("xs", n_aug)
    us, ss, ps, taus = (ca.SX.sym("u", len(INPUTS)), ca.SX.sym("s"),
                        ca.SX.sym("p", npar), ca.SX.sym("tau"))
    theta = ca.vertcat(us, ss, ps, taus)
    xdot = rhs(t_s, xs * scale, us, ss, ps, taus) / scale
    if solver == "cvodes":
        dae = {"t": t_s, "x": xs, "p": theta, "ode": xdot}
        integ = sim._integrator("rig_cvodes", "cvodes", dae, ts, opts, compiled)
        xf = integ(x0=x / scale, p=ca.vertcat(u, slope, p, tau))["xf"]
    else:
        f = plant()
        zs = ca.SX.sym("zs", len(f.algebraic))
        load = us[2] + ss * t_s if s.load_interpolated else us[2]
        u_t = ca.vertcat(us[0], us[1], load, us[3], us[4], us[5])
        ode, alg = f.dae(xs[:8] * scale[:8], zs * sim.FLOW_SCALE, u_t, ps)
        scaled = ode / ca.DM(scale[:8])
        dae = {"t": t_s, "x": xs, "z": zs, "p": theta,
               "ode": ca.vertcat(scaled, xdot[8:]) if n_aug > 8 else scaled,
               "alg": alg / sim.FLOW_SCALE}
        integ = sim._integrator("rig_idas", "idas", dae, ts, opts, compiled)
        q1, q2 = f.valve_flows(x[:8], u, p)
        xf = integ(x0=x / scale, z0=ca.vertcat(q1, q2) / sim.FLOW_SCALE,
                   p=ca.vertcat(u, slope, p, tau))["xf"]
    return ca.Function("rig_plant_step", [x, u, slope, p, tau], [xf * scale])


def effects_sample_function(step: ca.Function, plain_plant_step: ca.Function,
                            s: Structure, aug_step: ca.Function | None,
                            sample_time: float) -> ca.Function:
    """``sample(x, xc, r, w, pc, p) -> (x_next, xc_next, u, diag)`` with the rig effects.

    ``x`` = plant states and :attr:`Structure.extra_states`; ``w`` the per-sample inputs
    (:data:`EXOGENOUS_NAMES`); ``p`` = rig parameters followed by the element values
    (:data:`ELEMENT_NAMES`); ``diag`` = the controller's diagnostics followed by the
    measurement y (3) and the valve inputs (2).

    Parameters
    ----------
    step : casadi.Function
        The controller's ``step(xc, y, r, pc) -> (u, xc_next, diag)``.
    plain_plant_step : casadi.Function
        ``(x, u, p) -> x_next``, the plant over one sample, used when ``aug_step`` is None.
    s : Structure
        The elements built in.
    aug_step : casadi.Function or None
        :func:`augmented_plant_step`, used when the rig has a sensor lag or an
        interpolated load.
    sample_time : float
        The sample time Ts, s (for the load's slope).

    Returns
    -------
    casadi.Function
        The composed MX Function ``rig_closed_loop_sample``.
    """
    nxc, nr, npc = (step.size1_in(k) for k in range(4) if k != 1)
    npar = len(plant().parameter_names)
    n_lag = 2 if s.pressure_lag else 0
    n_aug = 8 + n_lag + (2 if s.play else 0)
    x = ca.MX.sym("x", n_aug)
    xc = ca.MX.sym("xc", nxc)
    r = ca.MX.sym("r", nr)
    w = ca.MX.sym("w", len(EXOGENOUS_NAMES))
    pc = ca.MX.sym("pc", npc)
    p_all = ca.MX.sym("p", npar + len(ELEMENT_NAMES))
    p, el = p_all[:npar], p_all[npar:]
    y = _measure(x, w[5:8], el, s)
    u, xc_next, diag = step(xc, y, r, pc)
    play = x[8 + n_lag:] if s.play else None
    v, play_next = _valves(u, play, el, s)
    inputs = ca.vertcat(v, w[0], w[2:5])
    if aug_step is not None:
        slope = (w[1] - w[0]) / sample_time
        x_plant = aug_step(x[:8 + n_lag], inputs, slope, p, el[0])
    else:
        x_plant = plain_plant_step(x[:8], inputs, p)
    x_next = ca.vertcat(x_plant, play_next) if s.play else x_plant
    return ca.Function("rig_closed_loop_sample", [x, xc, r, w, pc, p_all],
                       [x_next, xc_next, u, ca.vertcat(diag, y, v)],
                       ["x", "xc", "r", "f_L", "pc", "p"],
                       ["x_next", "xc_next", "u", "diag"])


def initial_extra_states(s: Structure, state: np.ndarray, commands: np.ndarray
                         ) -> np.ndarray:
    """Rig states at the start: sensors at the true pressures, the play at the spool commands.

    The play starts at the operating point's spool commands (a start at rest).

    Parameters
    ----------
    s : Structure
        The elements built in.
    state : np.ndarray
        The plant state at the start, ``model.STATES`` order (SI units).
    commands : np.ndarray
        ``(2,)`` the commands (u1, u2) that hold the spools where they are, normalised.

    Returns
    -------
    np.ndarray
        The extra states, :attr:`Structure.extra_states` order (Pa for the sensors,
        normalised commands for the play); empty without either.
    """
    parts = []
    if s.pressure_lag:
        parts.append(state[2:4])
    if s.play:
        parts.append(commands)
    return np.concatenate(parts) if parts else np.zeros(0)


@dataclass(frozen=True)
class RigRun:
    """The inputs of one simulated run with rig effects, and the split of its outputs.

    Drawn and laid out before the run starts; the outputs are split into the plant's and
    the rig's.

    Attributes
    ----------
    effects : RigEffects
        The run's rig effects.
    structure : Structure
        The elements built in.
    exo : Exogenous
        The per-sample inputs.
    x0 : np.ndarray
        The augmented start state: plant states then the extra states (SI units).
    xc0 : np.ndarray
        The controller's start state, from ``init`` at the measurement the rig gives.
    p_in : np.ndarray
        The rig parameters followed by the element values (:data:`ELEMENT_NAMES`).
    held_load : np.ndarray
        ``(N,)`` the load's mean over each sample, N (the equivalent held load).
    n_diag : int
        The number of the controller's own diagnostics.
    """

    effects: RigEffects
    structure: Structure
    exo: Exogenous
    x0: np.ndarray
    xc0: np.ndarray
    p_in: np.ndarray
    held_load: np.ndarray
    n_diag: int

    @classmethod
    def prepare(cls, effects, structure, controller, scenario, rig, time, load, ic,
                reference0) -> RigRun:
        """Draw and lay out the inputs of one run and its start state.

        Parameters
        ----------
        effects : RigEffects
            The rig effects.
        structure : Structure
            ``effects.structure()``.
        controller : DiscreteController
            The controller (its ``init``, sample time and diagnostics).
        scenario : Scenario
            The run (its load force, N).
        rig : RigParameters
            The simulated rig (its valve gains turn the spool positions into commands).
        time : np.ndarray
            ``(N+1,)`` sample instants, s.
        load : np.ndarray
            ``(N,)`` the plain simulation's held load, N.
        ic : InitialCondition
            The plain run's start (plant state, SI units).
        reference0 : np.ndarray
            The references at t = 0, ``controller.reference_names`` order.

        Returns
        -------
        RigRun
            The run's inputs, with the controller started at the measurement the rig gives.
        """
        exo = exogenous_inputs(effects, scenario.load_force, time, load,
                                   controller.sample_time)
        elements = effects.element_values()
        spools = ic.state[[4, 6]] / np.array([rig.meter_in_valve_gain,
                                              rig.meter_out_valve_gain])
        x0 = np.concatenate([ic.state, initial_extra_states(structure, ic.state,
                                                                spools)])
        y0 = np.array(measurement_function(structure)(
            x0, exo.matrix[5:8, 0], elements)).ravel()
        xc0 = np.array(controller.init(y0, reference0, controller.parameters)).ravel()
        return cls(effects, structure, exo, x0, xc0,
                   np.concatenate([rig.to_vector(), elements]),
                   0.5 * (exo.matrix[0] + exo.matrix[1]), len(controller.diagnostic_names))

    def split(self, states: np.ndarray, diags: np.ndarray, n: int
              ) -> tuple[np.ndarray, np.ndarray, RigRecord]:
        """Plant states, controller diagnostics and the rig's record of n samples.

        Parameters
        ----------
        states : np.ndarray
            ``(n+1, 8 + extra)`` the augmented states of the run.
        diags : np.ndarray
            ``(n, n_diag + 5)`` the sample Function's diagnostics: the controller's, then y
            (3) and the valve inputs (2).
        n : int
            The number of samples run (fewer than N for a failed run).

        Returns
        -------
        (states, diagnostics, record) : tuple
            ``(n+1, 8)`` the plant states, ``(n, n_diag)`` the controller's diagnostics, and
            the :class:`RigRecord`.
        """
        measure = measurement_function(self.structure)
        last = np.array(measure(states[-1], self.exo.final_error if n == self.exo.matrix
                                .shape[1] else self.exo.matrix[5:8, n],
                                self.effects.element_values())).ravel()
        nd = self.n_diag
        record = RigRecord(
            effects=self.effects,
            measurements=np.vstack([diags[:, nd:nd + 3], last[None, :]]),
            true_outputs=states[:, [0, 2, 3]], sensor_offsets=self.exo.offsets,
            measurement_noise=self.exo.noise[: n + 1], valve_inputs=diags[:, nd + 3:],
            uncertainty=self.exo.matrix[2:5, :n].T, load_start=self.exo.matrix[0, :n],
            load_end=self.exo.matrix[1, :n],
            extra_state_names=self.structure.extra_states, extra_states=states[:, 8:])
        return states[:, :8], diags[:, :nd], record
