"""The elements of a realistic rig, each a small frozen dataclass with its units:
pressure and position sensors, servo-valve non-idealities, the load release and the
uncertainty inputs Δ1–Δ3 (:mod:`smehs_sym.loop.rig_effects` holds them together).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from smehs_sym.loop.scenarios import PiecewiseConstant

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
