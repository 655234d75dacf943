"""What an identification returns: frozen dataclasses, numbers only (no printing)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from smehs_sym.identification.covariance import Direction, Uncertainty
from smehs_sym.plant.params import RigParameters


@dataclass(frozen=True)
class ParameterEstimate:
    """One fitted parameter (SI units).

    The interval is the Gauss–Newton interval of ln p mapped back,
    [p·e^(−t·σ), p·e^(t·σ)] with σ the standard error of ln p and t the Student-t
    quantile: always positive, and for σ ≪ 1 the familiar p ± t·SE with
    SE = p·σ (delta method).
    """

    name: str
    unit: str
    start: float
    value: float
    standard_error: float
    lower: float
    upper: float
    at_bound: bool = False

    @property
    def relative_standard_error(self) -> float:
        """SE / value (= standard error of ln p), 1."""
        return self.standard_error / self.value

    def contains(self, value: float) -> bool:
        """Whether ``value`` lies in the interval."""
        return self.lower <= value <= self.upper


@dataclass(frozen=True)
class SignalResidual:
    """Residuals of one measured signal over all logs.

    ``weighted`` says whether the signal entered the fit (with weight 1/noise); the RMS
    of a signal that did not is a prediction check.
    """

    name: str
    unit: str
    noise: float
    rms: float
    weighted: bool
    samples: int


@dataclass(frozen=True)
class ExperimentFit:
    """One log and the fitted model's response to its commands.

    Attributes
    ----------
    name : str
    time : np.ndarray
        ``(N+1,)``, s.
    measured, fitted : np.ndarray
        ``(N+1, 3)`` x_L (m), p1 (Pa), p2 (Pa): logged and fitted (the shooting nodes
        at the solution, which satisfy the plant's step between samples).
    initial_state : np.ndarray
        The fitted plant state at the first sample (8 states, SI).
    substeps : int
        RK4 steps per sample of the fit.
    integration_error : np.ndarray
        ``(3,)`` largest change of the fitted x_L, p1, p2 over the log when the
        substeps are doubled, divided by the noise level (≪ 1: the integrator is fine).
    has_load : bool
        Whether the log had f_L (else it was taken as 0 N).
    """

    name: str
    time: np.ndarray
    measured: np.ndarray
    fitted: np.ndarray
    initial_state: np.ndarray
    sample_time: float
    substeps: int
    integration_error: np.ndarray
    has_load: bool

    @property
    def residuals(self) -> np.ndarray:
        """measured − fitted, ``(N+1, 3)``."""
        return self.measured - self.fitted


@dataclass(frozen=True)
class SolverStats:
    """How the NLP solve went (Ipopt's own words in ``status``)."""

    status: str
    success: bool
    iterations: int
    solve_time: float
    build_time: float
    objective: float
    variables: int
    constraints: int
    max_iter: int
    max_wall_time: float


@dataclass(frozen=True)
class IdentificationResult:
    """A fit of rig parameters to logs, with its confidence.

    Attributes
    ----------
    parameters : tuple of ParameterEstimate
        The fitted parameters, in the order asked for.
    fitted : RigParameters
        The start parameters with the fitted values in (``save_toml`` gives the file).
    start : RigParameters
    log_covariance : np.ndarray
        Covariance of ln p of the fitted parameters, s²·(JᵀJ)⁻¹.
    correlation : np.ndarray
    variance_factor : float
        A-posteriori variance factor s² (1 if the noise levels are right).
    degrees_of_freedom : int
    condition : float
        cond of the scaled JᵀJ (see :mod:`~smehs_sym.identification.covariance`).
    directions : tuple of Direction
        Eigen-directions of the scaled JᵀJ, least determined first.
    weak : tuple of Direction
        Those the data cannot separate or determine.
    residuals : tuple of SignalResidual
    experiments : tuple of ExperimentFit
    solver : SolverStats
    confidence : float
    warnings : tuple of str
        One sentence each: not converged, parameters at a bound, weak combinations,
        a too coarse integrator, noise levels that do not match the residuals.
    notes : tuple of str
        What the reader should know (loads taken as 0, substeps chosen).
    """

    parameters: tuple[ParameterEstimate, ...]
    fitted: RigParameters
    start: RigParameters
    log_covariance: np.ndarray
    correlation: np.ndarray
    variance_factor: float
    degrees_of_freedom: int
    condition: float
    directions: tuple[Direction, ...]
    weak: tuple[Direction, ...]
    residuals: tuple[SignalResidual, ...]
    experiments: tuple[ExperimentFit, ...]
    solver: SolverStats
    confidence: float
    warnings: tuple[str, ...]
    notes: tuple[str, ...]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    @property
    def values(self) -> np.ndarray:
        return np.array([p.value for p in self.parameters])

    @property
    def standard_errors(self) -> np.ndarray:
        return np.array([p.standard_error for p in self.parameters])

    @property
    def covariance(self) -> np.ndarray:
        """Covariance of the parameters in SI units (delta method: p_i·p_j·Cov(ln p))."""
        v = self.values
        return self.log_covariance * np.outer(v, v)

    def estimate(self, name: str) -> ParameterEstimate:
        """The estimate of parameter ``name``."""
        for p in self.parameters:
            if p.name == name:
                return p
        raise ValueError(f"{name!r} was not fitted; fitted: {self.names}")


def estimates(names: tuple[str, ...], start: RigParameters, theta: np.ndarray,
              unc: Uncertainty, at_bound: np.ndarray) -> tuple[ParameterEstimate, ...]:
    """The :class:`ParameterEstimate` of each fitted parameter."""
    out = []
    sd = unc.log_standard_errors
    for j, name in enumerate(names):
        p0 = getattr(start, name)
        value = p0 * math.exp(theta[j])
        half = unc.quantile * float(sd[j])
        log_value = math.log(value)
        lower = math.exp(log_value - half) if log_value - half > -700 else 0.0
        upper = math.exp(log_value + half) if log_value + half < 700 else math.inf
        out.append(ParameterEstimate(name, RigParameters.unit(name), p0, value,
                                     value * float(sd[j]), lower, upper, bool(at_bound[j])))
    return tuple(out)
