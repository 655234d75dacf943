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
from dataclasses import dataclass

import numpy as np

from smehs_sym.loop.rig_elements import (
    LOAD_RELEASE_KINDS,
    PRESSURE_FULL_SCALE,
    DeltaSignal,
    LoadRelease,
    PositionSensor,
    PressureSensors,
    ServoValves,
    _f,
)
from smehs_sym.loop.rig_step import (
    ELEMENT_NAMES,
    EXOGENOUS_NAMES,
    Structure,
    augmented_plant_step,
    effects_sample_function,
    initial_extra_states,
    measurement_function,
)
from smehs_sym.loop.scenarios import PiecewiseConstant

__all__ = [
    "DeltaSignal",
    "ELEMENT_NAMES",
    "EXOGENOUS_NAMES",
    "Exogenous",
    "LOAD_RELEASE_KINDS",
    "LoadRelease",
    "PRESSURE_FULL_SCALE",
    "PositionSensor",
    "PressureSensors",
    "RigEffects",
    "RigRecord",
    "RigRun",
    "ServoValves",
    "Structure",
    "augmented_plant_step",
    "effects_sample_function",
    "exogenous_inputs",
    "initial_extra_states",
    "measurement_function",
]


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
