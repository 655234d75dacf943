"""A suggested identification experiment: closed-loop multisine, checked and predicted.

:func:`suggest_experiment` designs a position reference whose velocity is a multisine
(``components`` sines, log-spaced from ``min_frequency`` to ``max_frequency``, random
phases from ``seed``, scaled to the peak velocity asked for; faded in over
:data:`FADE_IN` so the run starts at rest) around mid-stroke, with the rod-side
pressure held at ``p2_set`` by the meter-out valve. It is run through the simulator
(RK4) with the toolkit's BSTDNDO controller built on the start parameters, so the
commands it produces are the ones a rig under that controller would see; a closed loop
keeps the rod inside the stroke even where the start guess is wrong, which logged
open-loop commands would not.

The run is checked against the rig's limits (the rod inside [margin, L − margin], the
pressures above the air-release pressure and below relief; the valve commands are the
controller's, always within [−1, 1]) and a violation is a ValueError naming the signal,
the value and the limit. The predicted confidence of a fit of ``fit`` from this
experiment (the covariance for the given noise levels, s² = 1, initial states
estimated) says whether the chosen parameters are identifiable from it, before the rig
runs. ``SuggestedExperiment.simulation.to_csv`` writes it in the simulator's format:
the references x_d, p2_set the rig's controller follows, the commands and the predicted
response.

:func:`run_on` runs the same experiment on another rig and adds sensor noise: a
synthetic log for trying the identification out.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from smehs_sym.controllers.base import DiscreteController
from smehs_sym.controllers.bstdndo import bstdndo_controller
from smehs_sym.identification.covariance import Uncertainty, fit_uncertainty
from smehs_sym.identification.logs import MEASURED
from smehs_sym.identification.request import DEFAULT_NOISE, check_fit, check_noise, substeps_for
from smehs_sym.identification.sensitivity import Trajectory, jacobians, weight_rows
from smehs_sym.loop.scenarios import Constant, PiecewiseConstant, PiecewiseLinear, Scenario
from smehs_sym.loop.simulate import SimulationResult, simulate
from smehs_sym.plant.params import PAPER_RIG, RigParameters

FADE_IN = 0.2
"""Duration of the smooth fade-in of the reference, s."""


@dataclass(frozen=True)
class ExcitationDesign:
    """The knobs of the suggested experiment (SI units).

    Attributes
    ----------
    duration : float
        Length of the experiment, s.
    sample_time : float
        Ts of the controller and the log, s.
    velocity : float
        Peak rod velocity of the reference, m/s.
    min_frequency, max_frequency : float
        Frequency band of the multisine, Hz.
    components : int
        Number of sines.
    p2_set : float
        Rod-side pressure the meter-out valve holds, Pa.
    load : float
        Constant load force of the rig, N.
    centre : float or None
        Centre of the position reference, m (None: mid-stroke).
    margin : float
        Distance the rod must keep from both ends of the stroke, m.
    seed : int
        Seed of the random phases.
    """

    duration: float = 3.0
    sample_time: float = 1e-3
    velocity: float = 0.05
    min_frequency: float = 0.5
    max_frequency: float = 5.0
    components: int = 8
    p2_set: float = 3e6
    load: float = 0.0
    centre: float | None = None
    margin: float = 0.02
    seed: int = 0

    def __post_init__(self) -> None:
        for name, unit in (("duration", "s"), ("sample_time", "s"), ("velocity", "m/s"),
                           ("min_frequency", "Hz"), ("max_frequency", "Hz"),
                           ("p2_set", "Pa"), ("margin", "m")):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} = {v!r} {unit} must be positive and finite")
        if not math.isfinite(self.load):
            raise ValueError(f"load = {self.load!r} N must be finite")
        if self.max_frequency < self.min_frequency:
            raise ValueError(f"max_frequency = {self.max_frequency!r} Hz is below "
                             f"min_frequency = {self.min_frequency!r} Hz")
        if isinstance(self.components, bool) or not isinstance(self.components, int) \
                or self.components < 1:
            raise ValueError(f"components = {self.components!r} must be a positive integer")
        if self.duration <= FADE_IN:
            raise ValueError(f"duration = {self.duration!r} s must exceed the fade-in "
                             f"{FADE_IN:g} s")


@dataclass(frozen=True)
class SuggestedExperiment:
    """A checked identification experiment and what a fit from it would give.

    Attributes
    ----------
    design : ExcitationDesign
        The knobs the experiment was designed with.
    scenario : Scenario
        The references x_d, p2_set and the load, as the simulator runs them.
    controller : DiscreteController
        The controller that runs it (BSTDNDO on the start parameters, p2 regulated).
    simulation : SimulationResult
        The run on the start parameters (``to_csv`` exports it).
    fit : tuple of str
        The parameters the experiment is to identify.
    start : RigParameters
        The start guess: the controller's model and the simulated plant.
    noise : dict
        Noise levels of the prediction: x_L (m), p1 (Pa), p2 (Pa).
    predicted : Uncertainty
        Predicted confidence of a fit of ``fit`` (s² = 1).
    warnings : tuple of str
        One sentence each: pressures below the air-release pressure, combinations the
        experiment would not determine.
    """

    design: ExcitationDesign
    scenario: Scenario
    controller: DiscreteController
    simulation: SimulationResult
    fit: tuple[str, ...]
    start: RigParameters
    noise: dict
    predicted: Uncertainty
    warnings: tuple[str, ...]

    @property
    def predicted_relative_errors(self) -> np.ndarray:
        """Predicted standard errors of ln p (≈ relative standard errors)."""
        return self.predicted.log_standard_errors

    def signal_range(self, name: str) -> tuple[float, float]:
        """Smallest and largest value of a state or command of the run.

        Parameters
        ----------
        name : str
            A signal of the simulation (``SimulationResult.signal``), e.g. ``x_L``,
            ``p1``, ``u1``.

        Returns
        -------
        tuple of float
            (min, max) over the run, in the signal's SI unit.
        """
        v = self.simulation.signal(name)
        return float(np.min(v)), float(np.max(v))


def reference_scenario(design: ExcitationDesign, rig: RigParameters) -> Scenario:
    """The experiment's scenario: multisine-velocity position reference, p2_set, load.

    The position reference is centre + the integral of the multisine velocity, faded in
    over :data:`FADE_IN` and shrunk if needed to 80 % of the room between the centre and
    the nearer stroke end minus the margin.

    Parameters
    ----------
    design : ExcitationDesign
        The knobs (duration, sample time, band, peak velocity, p2_set, load, ...).
    rig : RigParameters
        The rig whose stroke (m) bounds the reference.

    Returns
    -------
    Scenario
        References ``x_d`` (piecewise linear on the sample grid, m) and ``p2_set``
        (constant, Pa), the constant load (N) and the initial p2 = p2_set.

    Raises
    ------
    ValueError
        A centre that leaves no room inside the stroke minus the margin.
    """
    ts = design.sample_time
    n = round(design.duration / ts)
    t = np.arange(n + 1) * ts
    rng = np.random.default_rng(design.seed)
    freqs = np.geomspace(design.min_frequency, design.max_frequency, design.components)
    phase = rng.uniform(0.0, 2 * np.pi, freqs.size)
    w = 2 * np.pi * freqs
    velocity = np.sum(np.cos(w[:, None] * t + phase[:, None]), axis=0)
    position = np.sum(np.sin(w[:, None] * t + phase[:, None]) / w[:, None], axis=0)
    scale = design.velocity / np.max(np.abs(velocity))
    r = np.clip(t / FADE_IN, 0.0, 1.0)
    fade = r * r * (3 - 2 * r)
    deviation = (position - position[0]) * scale * fade
    centre = rig.stroke / 2 if design.centre is None else float(design.centre)
    room = min(centre - design.margin, rig.stroke - design.margin - centre)
    if room <= 0:
        raise ValueError(f"centre = {centre!r} m leaves no room inside the stroke "
                         f"[{design.margin!r}, {rig.stroke - design.margin!r}] m")
    peak = np.max(np.abs(deviation))
    if peak > 0.8 * room:
        deviation *= 0.8 * room / peak  # keep 20 % of the room for the tracking error
    x_d = centre + deviation
    return Scenario(
        name="identification", duration=n * ts,
        references={"x_d": PiecewiseLinear(tuple(t), tuple(x_d)),
                    "p2_set": Constant(design.p2_set)},
        load_force=PiecewiseConstant((0.0,), (design.load,)), initial_p2=design.p2_set,
        description=(f"identification: x_d = {centre * 1e3:g} mm + multisine of "
                     f"{design.components} components {design.min_frequency:g}-"
                     f"{design.max_frequency:g} Hz, peak {design.velocity * 1e3:g} mm/s "
                     f"(seed {design.seed}); p2 held at {design.p2_set / 1e6:g} MPa; "
                     f"load {design.load:g} N"))


def suggest_experiment(fit: Sequence[str], rig: RigParameters = PAPER_RIG,
                       design: ExcitationDesign = ExcitationDesign(),  # noqa: B008
                       noise: Mapping[str, float] | None = None) -> SuggestedExperiment:
    """An experiment within the rig's limits that identifies ``fit`` (see the module).

    Parameters
    ----------
    fit : sequence of str
        The parameters to be identified.
    rig : RigParameters
        The start guess: the controller's model and the simulated plant.
    design : ExcitationDesign
        The knobs of the experiment (defaults: 3 s at 1 kHz, 0.5-5 Hz, 0.05 m/s).
    noise : mapping, optional
        Sensor noise levels of the prediction: x_L (m), p1, p2 (Pa) (default
        :data:`~smehs_sym.identification.request.DEFAULT_NOISE`).

    Returns
    -------
    SuggestedExperiment
        The scenario, the controller, its simulated run on ``rig``, the predicted
        confidence and the warnings.

    Raises
    ------
    ValueError
        A bad design, or a run that leaves the rig's limits (naming signal, value, limit).
    """
    fit = check_fit(fit, rig)
    sigma = check_noise(noise)
    scenario = reference_scenario(design, rig)
    controller = bstdndo_controller(rig, sample_time=design.sample_time,
                                    meter_out="regulate", ads_gain=0.0)
    run = simulate(controller, scenario, rig, solver="rk4")
    warnings = _check_limits(run, rig, design)
    predicted = predict(run, fit, rig, sigma)
    weak = predicted.weak_directions()
    if weak:
        warnings.append("this experiment would not determine " + "; ".join(
            d.describe() for d in weak) + f" (cond(J'J) = {predicted.condition:.3g}): add "
            "excitation (longer, faster, other p2_set or load) or fit fewer parameters")
    return SuggestedExperiment(design, scenario, controller, run, fit, rig, sigma,
                               predicted, tuple(warnings))


def predict(run: SimulationResult, fit: tuple[str, ...], rig: RigParameters,
            noise: dict[str, float], signals: Sequence[int] = (0, 1, 2)) -> Uncertainty:
    """Predicted confidence of a fit of ``fit`` from the logged part of ``run``.

    The Jacobian is taken along the run's own trajectory at θ = 0 (the run is on
    ``rig``), with the initial state estimated and s² = 1.

    Parameters
    ----------
    run : SimulationResult
        The simulated experiment (its states, commands and load force).
    fit : tuple of str
        The :class:`RigParameters` fields a fit would estimate.
    rig : RigParameters
        The parameters of the run (where the sensitivities are evaluated).
    noise : dict of str to float
        Noise levels of x_L (m), p1, p2 (Pa): the weights are 1/noise.
    signals : sequence of int
        Indices into (x_L, p1, p2) of the signals a fit would weight (default all).

    Returns
    -------
    Uncertainty
        The predicted covariance analysis of ln p.
    """
    held = np.column_stack([run.commands, run.load_force])
    m = substeps_for(run.sample_time, None)
    weights = 1.0 / np.array([noise[n] for n in MEASURED])
    j_theta, nuisance = jacobians([Trajectory(run.states, held, run.sample_time, m)], fit,
                                  np.zeros(len(fit)), rig.to_vector(),
                                  weight_rows(weights, signals))
    return fit_uncertainty(fit, j_theta, nuisance, None)


def _check_limits(run: SimulationResult, rig: RigParameters, design: ExcitationDesign
                  ) -> list[str]:
    x = run.signal("x_L")
    lo, hi = design.margin, rig.stroke - design.margin
    for value, bad in ((float(x.min()), x.min() < lo), (float(x.max()), x.max() > hi)):
        if bad:
            raise ValueError(f"the suggested experiment drives x_L to {value!r} m, outside "
                             f"[{lo!r}, {hi!r}] m (stroke minus margin): lower velocity "
                             "or move centre")
    warnings = []
    for name in ("p1", "p2"):
        p = run.signal(name)
        if p.max() >= rig.relief_pressure:
            raise ValueError(f"the suggested experiment drives {name} to {p.max()!r} Pa, "
                             f"at the relief pressure {rig.relief_pressure!r} Pa: lower the "
                             "load or p2_set")
        if p.min() < rig.air_release_pressure:
            warnings.append(f"{name} falls to {p.min():.4g} Pa, below the air-release "
                            f"pressure {rig.air_release_pressure:g} Pa, where the oil is soft "
                            "and the integrator stiff: raise p2_set or lower velocity")
    return warnings


def run_on(experiment: SuggestedExperiment, rig: RigParameters,
           noise: Mapping[str, float] | None = None, seed: int | None = None
           ) -> SimulationResult:
    """The experiment run on another rig (same controller, same references), with
    Gaussian sensor noise of ``noise`` levels (default :data:`DEFAULT_NOISE`) added to
    x_L, p1, p2 if ``seed`` is given: a synthetic log. The controller sees the
    noise-free signals; the other states stay noise-free (a fit does not read them).

    Parameters
    ----------
    experiment : SuggestedExperiment
        The experiment (its controller and scenario are reused).
    rig : RigParameters
        The plant it is run on (e.g. a "true" rig that differs from the start guess).
    noise : mapping, optional
        Noise standard deviations of x_L (m), p1, p2 (Pa) (default
        :data:`DEFAULT_NOISE`); used only with ``seed``.
    seed : int, optional
        Seed of the Gaussian sensor noise; None: no noise.

    Returns
    -------
    SimulationResult
        The run (RK4), with noisy x_L, p1, p2 if ``seed`` is given.
    """
    run = simulate(experiment.controller, experiment.scenario, rig, solver="rk4")
    if seed is None:
        return run
    sigma = check_noise(noise)
    rng = np.random.default_rng(seed)
    states = run.states.copy()
    for name in MEASURED:
        k = run.state_names.index(name)
        states[:, k] += rng.normal(0.0, sigma[name], states.shape[0])
    return dataclasses.replace(run, states=states)


__all__ = ["DEFAULT_NOISE", "ExcitationDesign", "SuggestedExperiment", "predict",
           "reference_scenario", "run_on", "suggest_experiment"]
