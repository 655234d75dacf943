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

    Attributes
    ----------
    name : str
        The :class:`RigParameters` field.
    unit : str
        Its SI unit (``RigParameters.unit(name)``); ``start``, ``value``,
        ``standard_error``, ``lower`` and ``upper`` are in it.
    start : float
        The value at the start guess, p_start.
    value : float
        The fitted value p = p_start·e^θ.
    standard_error : float
        p·σ with σ the standard error of θ = ln(p/p_start) (delta method), scaled by
        the a-posteriori variance factor s.
    lower, upper : float
        The bounds of the confidence interval p·e^(∓t·σ) (0 and inf where the
        exponent under- or overflows).
    at_bound : bool
        Whether θ ended at the search bound ±ln 1000
        (:data:`~smehs_sym.identification.shooting.LOG_BOUND`): the interval is then
        not valid.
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
        """Whether ``value`` lies in the interval.

        Parameters
        ----------
        value : float
            A value of the parameter in :attr:`unit` (e.g. the true one of a
            synthetic log).

        Returns
        -------
        bool
            ``lower <= value <= upper``.
        """
        return self.lower <= value <= self.upper


@dataclass(frozen=True)
class SignalResidual:
    """Residuals of one measured signal over all logs.

    ``weighted`` says whether the signal entered the fit (with weight 1/noise); the RMS
    of a signal that did not is a prediction check.

    Attributes
    ----------
    name : str
        The signal: ``x_L``, ``p1`` or ``p2``.
    unit : str
        Its SI unit (m, Pa, Pa); ``noise`` and ``rms`` are in it.
    noise : float
        The noise level (standard deviation) assumed for the signal; its weight in the
        fit was 1/noise.
    rms : float
        Root mean square of measured − fitted over every sample instant of every log.
    weighted : bool
        Whether the signal entered the objective.
    samples : int
        Number of sample instants the RMS is over (Σ (N+1) over the logs).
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
        The log's name (its file path for a log read from CSV).
    time : np.ndarray
        ``(N+1,)`` sample instants, s.
    measured, fitted : np.ndarray
        ``(N+1, 3)`` x_L (m), p1 (Pa), p2 (Pa): logged and fitted (the shooting nodes
        at the solution, which satisfy the plant's step between samples).
    initial_state : np.ndarray
        The fitted plant state at the first sample (8 states, SI).
    sample_time : float
        The log's sample interval Ts, s.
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


LIMIT_STATUSES = {"Maximum_WallTime_Exceeded": "wall", "Maximum_CpuTime_Exceeded": "wall",
                  "Maximum_Iterations_Exceeded": "iteration"}
"""Ipopt's statuses of a solve stopped by a bound -> which bound."""


@dataclass(frozen=True)
class SolverStats:
    """How the NLP solve went (Ipopt's own words in ``status``).

    Attributes
    ----------
    status : str
        Ipopt's return status, e.g. ``Solve_Succeeded``, ``Solved_To_Acceptable_Level``
        or ``Maximum_Iterations_Exceeded`` (``unknown`` if CasADi reports none).
    success : bool
        CasADi's ``success`` flag of the solve (True for a solved or acceptable point).
    iterations : int
        Ipopt iterations taken (−1 if not reported).
    solve_time : float
        Wall-clock time of the Ipopt call, s.
    build_time : float
        Wall-clock time to build the NLP and its solver, s (near 0 when a solver of
        the same layout was cached).
    objective : float
        ½·Σ r² of the weighted residuals r = (y − C·x)/noise at the solution,
        dimensionless.
    variables : int
        Decision variables of the NLP: the fitted θ and 8 node states per sample
        instant of every log.
    constraints : int
        Continuity constraints: 8 per sample interval of every log.
    max_iter : int
        The iteration bound the solve ran under.
    max_wall_time : float or None
        The wall-clock bound the solve ran under, s (None: none).
    """

    status: str
    success: bool
    iterations: int
    solve_time: float
    build_time: float
    objective: float
    variables: int
    constraints: int
    max_iter: int
    max_wall_time: float | None

    @property
    def limit(self) -> str | None:
        """Which bound stopped the solve: ``"wall"``, ``"iteration"`` or None.

        Returns
        -------
        str or None
            ``"wall"`` (``Maximum_WallTime_Exceeded``, also CPU time), ``"iteration"``
            (``Maximum_Iterations_Exceeded``), None when the solve ended otherwise.
        """
        return LIMIT_STATUSES.get(self.status)

    def limit_text(self) -> str:
        """``"stopped at the wall limit (300 s) after 44 iterations"`` (or ``"at the
        iteration limit after 100 iterations"``), or ``""``.

        Returns
        -------
        str
            The stop in words, with the bound and the iterations taken.
        """
        if self.limit == "wall":
            return (f"stopped at the wall limit ({self.max_wall_time:g} s) after "
                    f"{self.iterations} iterations")
        if self.limit == "iteration":
            return f"stopped at the iteration limit after {self.iterations} iterations"
        return ""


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
        The start guess the fit began from (and the reference p_start of θ).
    log_covariance : np.ndarray
        ``(n_fit, n_fit)`` covariance of ln p of the fitted parameters, s²·(JᵀJ)⁻¹
        (dimensionless: relative errors squared).
    correlation : np.ndarray
        ``(n_fit, n_fit)`` correlation matrix of the estimates (unit diagonal).
    variance_factor : float
        A-posteriori variance factor s² (1 if the noise levels are right).
    degrees_of_freedom : int
        Weighted residuals minus estimated quantities (n_fit and 8 initial states per
        log); the Student-t quantile of the intervals uses it.
    condition : float
        cond of the scaled JᵀJ (see :mod:`~smehs_sym.identification.covariance`).
    directions : tuple of Direction
        Eigen-directions of the scaled JᵀJ, least determined first.
    weak : tuple of Direction
        Those the data cannot separate or determine.
    residuals : tuple of SignalResidual
        RMS of measured − fitted of x_L, p1, p2 over all logs, with their noise levels.
    experiments : tuple of ExperimentFit
        Each log with the fitted response, in the order of the logs given.
    solver : SolverStats
        How the Ipopt solve went.
    confidence : float
        Level of the intervals, in (0, 1) (e.g. 0.95).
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
        """The fitted parameters' names, in the order asked for."""
        return tuple(p.name for p in self.parameters)

    @property
    def values(self) -> np.ndarray:
        """``(n_fit,)`` fitted values, each in its parameter's SI unit."""
        return np.array([p.value for p in self.parameters])

    @property
    def standard_errors(self) -> np.ndarray:
        """``(n_fit,)`` standard errors, each in its parameter's SI unit."""
        return np.array([p.standard_error for p in self.parameters])

    @property
    def covariance(self) -> np.ndarray:
        """Covariance of the parameters in SI units (delta method: p_i·p_j·Cov(ln p))."""
        v = self.values
        return self.log_covariance * np.outer(v, v)

    def estimate(self, name: str) -> ParameterEstimate:
        """The estimate of parameter ``name``.

        Parameters
        ----------
        name : str
            A fitted :class:`RigParameters` field.

        Returns
        -------
        ParameterEstimate
            Its estimate.

        Raises
        ------
        ValueError
            ``name`` was not fitted.
        """
        for p in self.parameters:
            if p.name == name:
                return p
        raise ValueError(f"{name!r} was not fitted; fitted: {self.names}")


def estimates(names: tuple[str, ...], start: RigParameters, theta: np.ndarray,
              unc: Uncertainty, at_bound: np.ndarray) -> tuple[ParameterEstimate, ...]:
    """The :class:`ParameterEstimate` of each fitted parameter.

    Parameters
    ----------
    names : tuple of str
        The fitted :class:`RigParameters` fields, in the order of ``theta``.
    start : RigParameters
        The start guess p_start.
    theta : np.ndarray
        ``(n_fit,)`` the solution θ = ln(p/p_start), dimensionless.
    unc : Uncertainty
        The covariance analysis at the solution (standard errors of θ and the
        Student-t quantile of the intervals).
    at_bound : np.ndarray
        ``(n_fit,)`` bool: which θ ended at the search bound.

    Returns
    -------
    tuple of ParameterEstimate
        One per name, in SI units.
    """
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
