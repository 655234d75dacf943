"""Confidence of a fit: the Gauss–Newton covariance and the weakly determined directions.

At the solution the continuity constraints hold, so the fitted trajectory of every
experiment is a function of its initial state x0 and of the log-parameters θ alone.
Its sensitivities follow from the per-sample Jacobians A_k = ∂s_k+1/∂s_k,
B_k = ∂s_k+1/∂θ (exact, CasADi):

    Z_0 = [0, I],   Z_k+1 = A_k·Z_k + [B_k, 0],

and the weighted residuals' Jacobian is J = −W·C·Z (the single-shooting Jacobian; it
spans the null space of the shooting constraints, so this is the reduced covariance
of the multiple-shooting problem). The initial states are nuisance parameters: they
are eliminated by projecting J_θ onto the orthogonal complement of J_x0, which gives
the information of θ, M = J_θ⊥ᵀ·J_θ⊥, and the covariance

    Cov(θ) = s²·M⁻¹,   s² = Σ r² / (n − n_θ − n_x0)

(the a-posteriori variance factor: 1 when the noise levels given are right).
θ = ln(p/p_start), so Cov(θ) is the covariance of the relative errors.

"Scaled JᵀJ" is M equilibrated to unit diagonal (Jacobi scaling, R = D⁻¹ᐟ²·M·D⁻¹ᐟ²): its
condition number and eigenvectors depend only on how the parameters' effects on the
signals correlate, not on their units or on how much data there is. An eigenvector
with a small eigenvalue is a combination of parameters the data cannot separate.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

EIGENVALUE_FLOOR = 1e-16
"""Eigenvalues of the scaled JᵀJ below this fraction of the largest are taken as this
fraction (exactly unidentifiable directions get a finite, enormous variance)."""

SEPARATION_LIMIT = 1e4
"""cond(scaled JᵀJ) contribution λ_max/λ_i above which the direction i is named as a
combination the data cannot separate."""

WEAK_HALF_WIDTH = math.log(1.5)
"""A direction whose 95 % interval (in ln units) is wider than ±ln 1.5 (a factor of 1.5
either way) is named as weakly determined, whatever its eigenvalue."""


def sensitivities(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(N+1, 8, n_θ + 8)``: ∂s_k/∂(θ, s_0) along the fitted trajectory.

    The recursion Z_0 = [0, I], Z_k+1 = A_k·Z_k + [B_k, 0] of the module docstring.

    Parameters
    ----------
    a : np.ndarray
        ``(N, 8, 8)`` A_k = ∂s_k+1/∂s_k of each sample, in scaled states
        (dimensionless).
    b : np.ndarray
        ``(N, 8, n_θ)`` B_k = ∂s_k+1/∂θ of each sample, scaled state per ln-unit of
        the parameter.

    Returns
    -------
    np.ndarray
        ``(N+1, 8, n_θ + 8)`` Z_k: sensitivities of the scaled state at every sample
        instant to θ (first n_θ columns) and to the scaled initial state s_0 (last 8).
    """
    n, nx, nt = b.shape
    z = np.zeros((n + 1, nx, nt + nx))
    z[0, :, nt:] = np.eye(nx)
    for k in range(n):
        z[k + 1] = a[k] @ z[k]
        z[k + 1, :, :nt] += b[k]
    return z


def residual_jacobian(z: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """``(n_res, n_θ + 8)``: ∂r/∂(θ, s_0) of the weighted residuals r = w·(y − x_c·scale).

    ``rows`` is ``(n_signals, 8)``: for each weighted signal, weight × scale at the state
    it measures (the rows of W·C·diag(scale)). Residual order: sample-major.

    Parameters
    ----------
    z : np.ndarray
        ``(N+1, 8, n_θ + 8)`` sensitivities of the scaled states
        (:func:`sensitivities`).
    rows : np.ndarray
        ``(n_signals, 8)`` weight (1/unit) × state scale (unit) of each weighted
        signal at the state it measures, zero elsewhere
        (:func:`~smehs_sym.identification.sensitivity.weight_rows`).

    Returns
    -------
    np.ndarray
        ``((N+1)·n_signals, n_θ + 8)`` Jacobian of the dimensionless weighted
        residuals; rows ordered sample by sample, signals within a sample.
    """
    j = -np.einsum("ij,kjc->kic", rows, z)
    return j.reshape(-1, z.shape[2])


@dataclass(frozen=True)
class Direction:
    """An eigenvector of the scaled JᵀJ, as a direction of the ln-parameters.

    Attributes
    ----------
    weights : tuple of (name, float)
        The change of ln p of each parameter along the direction, normalised so that
        the largest magnitude is 1 (and positive): +1 % of the first parameter goes with
        weight × 1 % of each other one.
    eigenvalue : float
        Its eigenvalue of the scaled JᵀJ (largest eigenvalue: ``eigenvalue_max``).
    eigenvalue_max : float
        The largest eigenvalue of the same scaled JᵀJ (of the same fit).
    half_width : float
        95 % half-width of a move along the direction, in ln units of its leading
        parameter (the others move with it by their weights). It is the *conditional*
        width t·√(s²/uᵀ(JᵀJ)u), the others held on the line: the marginal width of the
        same combination, t·√(s²·uᵀ(JᵀJ)⁻¹u) scaled alike, can be larger (up to 1.8× in
        the review's check) where the direction is not a principal axis of the
        unscaled JᵀJ; the per-parameter intervals are marginal.
    """

    weights: tuple[tuple[str, float], ...]
    eigenvalue: float
    eigenvalue_max: float
    half_width: float

    @property
    def separation(self) -> float:
        """λ_max / λ (≥ 1): how much worse this direction is determined than the best."""
        return self.eigenvalue_max / self.eigenvalue

    def describe(self, threshold: float = 0.05) -> str:
        """E.g. ``dead_volume_cap +1 % with bulk_modulus +0.98 %``: largest weight first,
        weights below ``threshold`` left out.

        Parameters
        ----------
        threshold : float
            Smallest |weight| shown (weights are relative to the leading one, 1).

        Returns
        -------
        str
            The combination in words: the leading parameter's +1 % and the
            accompanying changes of the others, in %.
        """
        ranked = sorted(self.weights, key=lambda nw: -abs(nw[1]))
        parts = [f"{name} {w:+.2g} %" for name, w in ranked if abs(w) >= threshold]
        return parts[0] + (" with " + ", ".join(parts[1:]) if parts[1:] else "")


@dataclass(frozen=True)
class Uncertainty:
    """The covariance analysis of one fit (ln-parameter units).

    Attributes
    ----------
    names : tuple of str
        The fitted parameters.
    variance_factor : float
        s² = Σ r² / dof.
    degrees_of_freedom : int
        Weighted residuals minus estimated quantities (n_θ and 8 initial states per log).
    quantile : float
        Student-t quantile of the confidence level at ``degrees_of_freedom``.
    information : np.ndarray
        M, the information of θ with the initial states eliminated (JᵀJ, weights 1/σ).
    log_covariance : np.ndarray
        s²·M⁻¹, covariance of ln p.
    correlation : np.ndarray
        Correlation matrix of the estimates.
    condition : float
        cond of the scaled JᵀJ (unit diagonal).
    directions : tuple of Direction
        All eigen-directions, least determined first.
    """

    names: tuple[str, ...]
    variance_factor: float
    degrees_of_freedom: int
    quantile: float
    information: np.ndarray
    log_covariance: np.ndarray
    correlation: np.ndarray
    condition: float
    directions: tuple[Direction, ...]

    @property
    def log_standard_errors(self) -> np.ndarray:
        """Standard errors of ln p (≈ relative standard errors of p)."""
        return np.sqrt(np.diag(self.log_covariance))

    def weak_directions(self) -> tuple[Direction, ...]:
        """The directions the data cannot separate or determine (see the module).

        Returns
        -------
        tuple of Direction
            The directions with λ_max/λ above :data:`SEPARATION_LIMIT` or a half-width
            above :data:`WEAK_HALF_WIDTH` (ln units), least determined first; empty if
            every combination is determined.
        """
        return tuple(d for d in self.directions
                     if d.separation > SEPARATION_LIMIT or d.half_width > WEAK_HALF_WIDTH)


def fit_uncertainty(names: Sequence[str], j_theta: np.ndarray, j_nuisance: np.ndarray,
                    residuals: np.ndarray | None, confidence: float = 0.95) -> Uncertainty:
    """The :class:`Uncertainty` of a fit from its residual Jacobian at the solution.

    Parameters
    ----------
    names : sequence of str
        The fitted parameters (columns of ``j_theta``).
    j_theta : np.ndarray
        ``(n_res, n_θ)`` ∂r/∂θ of the weighted residuals.
    j_nuisance : np.ndarray
        ``(n_res, n_x0)`` ∂r/∂(initial states), eliminated.
    residuals : np.ndarray or None
        ``(n_res,)`` weighted residuals at the solution; None for a prediction before
        any data (s² = 1: the noise levels are taken as right).
    confidence : float
        Level of the intervals (the Student-t quantile).

    Returns
    -------
    Uncertainty
        s², degrees of freedom, quantile, information, covariance and correlation of
        ln p, condition number and eigen-directions of the scaled information.

    Raises
    ------
    ValueError
        Fewer weighted residuals than estimated quantities plus one (no degree of
        freedom left).
    """
    names = tuple(names)
    n_res, n_theta = j_theta.shape
    dof = n_res - n_theta - j_nuisance.shape[1]
    if dof < 1:
        raise ValueError(f"{n_res} weighted residuals do not determine {n_theta} parameters "
                         f"and {j_nuisance.shape[1]} initial states: give longer logs")
    s2 = 1.0 if residuals is None else float(np.dot(residuals, residuals) / dof)
    j_perp = _project_out(j_theta, j_nuisance)
    info = j_perp.T @ j_perp
    d = np.sqrt(np.clip(np.diag(info), 0.0, None))
    d = np.where(d > 0.0, d, 1e-300)
    scaled = info / np.outer(d, d)
    lam, vec = np.linalg.eigh((scaled + scaled.T) / 2)
    lam_max = max(float(lam[-1]), 1e-300)
    lam_reg = np.maximum(lam, EIGENVALUE_FLOOR * lam_max)
    inv_scaled = (vec / lam_reg) @ vec.T
    cov = s2 * inv_scaled / np.outer(d, d)
    sd = np.sqrt(np.diag(cov))
    corr = cov / np.outer(sd, sd)
    np.fill_diagonal(corr, 1.0)
    quantile = float(stats.t.ppf(0.5 + confidence / 2, dof))
    directions = []
    for i in range(n_theta):
        u = vec[:, i] / d
        u = u / u[np.argmax(np.abs(u))]
        along = float(u @ info @ u)
        half = quantile * math.sqrt(s2 / along) if along > 0 else math.inf
        directions.append(Direction(tuple(zip(names, (float(x) for x in u))),
                                    float(lam_reg[i]), lam_max, half))
    condition = lam_max / float(lam_reg[0])
    return Uncertainty(names, s2, dof, quantile, info, cov, corr, condition,
                       tuple(directions))


def _project_out(j: np.ndarray, basis: np.ndarray) -> np.ndarray:
    """The columns of ``j`` minus their projection on the column space of ``basis``
    (rank-revealing: directions of ``basis`` with singular values below 1e-10 of the
    largest are not removed)."""
    if basis.shape[1] == 0:
        return j
    u, sv, _ = np.linalg.svd(basis, full_matrices=False)
    keep = sv > 1e-10 * sv[0] if sv.size and sv[0] > 0 else np.zeros(sv.size, bool)
    u = u[:, keep]
    return j - u @ (u.T @ j)
