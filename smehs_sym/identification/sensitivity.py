"""The weighted residuals' Jacobian along known trajectories (the fit's solution, or a
simulated experiment before it is run).

For each experiment the exact per-sample Jacobians of the plant's RK4 step are
evaluated along its trajectory (one mapped CasADi call) and propagated to the
sensitivities of the measured signals with respect to the log-parameters θ and the
initial state (:func:`~smehs_sym.identification.covariance.sensitivities`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from smehs_sym.identification.covariance import residual_jacobian, sensitivities
from smehs_sym.identification.shooting import (
    MEASURED_STATE_INDEX,
    N_STATES,
    sample_functions,
)
from smehs_sym.loop.plant_step import STATE_SCALE


@dataclass(frozen=True)
class Trajectory:
    """One experiment's trajectory: ``(N+1, 8)`` plant states (SI), ``(N, 3)`` held
    u1, u2, f_L, its sample time (s) and RK4 substeps.

    Attributes
    ----------
    states : np.ndarray
        ``(N+1, 8)`` plant states at the sample instants, SI units (x_L m, v_L m/s,
        p1, p2 Pa, x_v1 1, v_v1 1/s, x_v2 1, v_v2 1/s).
    held : np.ndarray
        ``(N, 3)`` inputs held over each sample interval: u1, u2 (normalised, 1) and
        f_L (N).
    sample_time : float
        Sample interval Ts, s.
    substeps : int
        RK4 steps per sample the Jacobians are taken of.
    """

    states: np.ndarray
    held: np.ndarray
    sample_time: float
    substeps: int


def weight_rows(weights: np.ndarray, signals: Sequence[int]) -> np.ndarray:
    """``(n_signals, 8)``: the rows of W·C·diag(scale) for the weighted signals
    (``weights`` = 1/noise of x_L, p1, p2; ``signals`` indices into them).

    Parameters
    ----------
    weights : np.ndarray
        ``(3,)`` 1/noise of x_L (1/m), p1 and p2 (1/Pa).
    signals : sequence of int
        Indices into (x_L, p1, p2) of the signals that enter the fit.

    Returns
    -------
    np.ndarray
        ``(len(signals), 8)``: in row i, weight × state scale (dimensionless) at the
        state signal i measures, zeros elsewhere; maps scaled states to weighted
        measurements.
    """
    rows = np.zeros((len(signals), N_STATES))
    for i, j in enumerate(signals):
        c = MEASURED_STATE_INDEX[j]
        rows[i, c] = weights[j] * STATE_SCALE[c]
    return rows


def jacobians(trajectories: Sequence[Trajectory], fit: tuple[str, ...], theta: np.ndarray,
              p_start: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(J_θ, J_x0)`` of the weighted residuals of all experiments (rows sample-major,
    experiment after experiment; J_x0 block-diagonal, 8 columns per experiment).

    Parameters
    ----------
    trajectories : sequence of Trajectory
        The experiments' trajectories the Jacobians are evaluated along.
    fit : tuple of str
        The fitted :class:`~smehs_sym.plant.params.RigParameters` fields.
    theta : np.ndarray
        ``(n_fit,)`` θ = ln(p/p_start) at which to evaluate (zeros: at the start).
    p_start : np.ndarray
        The full plant parameter vector p_start (``RigParameters.to_vector()``, SI).
    rows : np.ndarray
        ``(n_signals, 8)`` the weighted measurement rows (:func:`weight_rows`).

    Returns
    -------
    j_theta : np.ndarray
        ``(n_res, n_fit)`` ∂r/∂θ of the dimensionless weighted residuals.
    j_x0 : np.ndarray
        ``(n_res, 8·n_experiments)`` ∂r/∂s_0 with respect to each experiment's scaled
        initial state (block-diagonal).
    """
    j_theta, blocks = [], []
    for tr in trajectories:
        n = tr.held.shape[0]
        fns = sample_functions(tr.sample_time, tr.substeps, fit)
        scaled = tr.states / STATE_SCALE
        _, a_nz, b_nz = fns.step_jacobian.map(n)(scaled[:-1].T, tr.held.T, theta, p_start)
        a, b = fns.dense_blocks(np.array(a_nz), np.array(b_nz))
        jac = residual_jacobian(sensitivities(a, b), rows)
        j_theta.append(jac[:, :len(fit)])
        blocks.append(jac[:, len(fit):])
    nuisance = np.zeros((sum(b.shape[0] for b in blocks), N_STATES * len(blocks)))
    r0 = 0
    for e, b in enumerate(blocks):
        nuisance[r0:r0 + b.shape[0], N_STATES * e:N_STATES * (e + 1)] = b
        r0 += b.shape[0]
    return np.vstack(j_theta), nuisance
