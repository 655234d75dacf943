"""Modes of linearised SMEHS models: ω, ζ and decay rate, and the hydraulic mode.

The poles of every linear model of :mod:`smehs_sym.linear.linearize` are turned into
natural frequency, damping ratio and decay rate per mode (python-control ``damp``), and
the *hydraulic mode* is identified among them by eigenvector participation: it is the
mode in which the cap-side pressure p1 and the rod velocity v_L participate most (the
participation factor p_ki = |v_ki·w_ik| of state k in mode i, with right eigenvectors
v and left eigenvectors w = V⁻¹; it does not depend on the scaling of the states).
It is the complex pair with the largest participation of p1 + v_L (ω = |λ|,
ζ = −Re λ/|λ|); only if no complex pair reaches
:data:`COMPLEX_PAIR_MIN_PARTICIPATION` (an overdamped hydraulic mode) do the two most
participating real poles form the quadratic factor (s − λ1)(s − λ2) = s² + 2ζω·s + ω².
(Near the rod end, p1 participates more in a slow real mode than in the oscillation,
so the largest participation alone is not the criterion.)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import control
import numpy as np

from smehs_sym.linear.linearize import LinearModel

HYDRAULIC_STATES = ("p1", "v_L")
"""States whose participation identifies the hydraulic mode."""

COMPLEX_PAIR_MIN_PARTICIPATION = 0.25
"""A complex pair is the hydraulic mode if p1 + v_L participate in it by at least this."""


@dataclass(frozen=True)
class ModeArrays:
    """Hydraulic mode of a batch of linear models (arrays of equal shape).

    Attributes
    ----------
    omega : np.ndarray
        Natural frequency ω, rad/s.
    zeta : np.ndarray
        Damping ratio ζ, 1.
    decay_rate : np.ndarray
        σ = ζ·ω, 1/s (the envelope decays as e^(−σt)).
    pole : np.ndarray
        The pole (upper one of a complex pair; the slower of a real pair), rad/s.
    oscillatory : np.ndarray
        True where the hydraulic mode is a complex pair.
    participation : np.ndarray
        Summed participation of :data:`HYDRAULIC_STATES` in the chosen mode (0…2).
    stable : np.ndarray
        True where every pole has Re λ ≤ 1e-9·max|λ| (the position integrator's pole
        at 0 counts as stable).
    """

    omega: np.ndarray
    zeta: np.ndarray
    decay_rate: np.ndarray
    pole: np.ndarray
    oscillatory: np.ndarray
    participation: np.ndarray
    stable: np.ndarray


def participation_factors(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and participation factors of a batch of matrices.

    Parameters
    ----------
    a : np.ndarray
        Shape (N, n, n).

    Returns
    -------
    eigenvalues : np.ndarray
        Shape (N, n).
    participation : np.ndarray
        Shape (N, n_states, n_modes): |v_ki·w_ik|.
    """
    lam, v = np.linalg.eig(a)
    w = np.linalg.inv(v)
    part = np.abs(v * np.swapaxes(w, 1, 2))
    return lam, part


def hydraulic_modes(a: np.ndarray, states: Sequence[str],
                    hydraulic_states: Sequence[str] = HYDRAULIC_STATES) -> ModeArrays:
    """Identify the hydraulic mode of each matrix of a batch (see the module text).

    Parameters
    ----------
    a : np.ndarray
        Shape (N, n, n) (or (n, n) for one model).
    states : sequence of str
        Names of the n states; must contain ``hydraulic_states``.
    hydraulic_states : sequence of str
        The states whose participation identifies the mode: the meter-in chamber's
        pressure and v_L (default :data:`HYDRAULIC_STATES`, extending; ("p2", "v_L")
        retracting, where the rod side meters in).

    Returns
    -------
    ModeArrays
        Shape (N,) arrays: ω (rad/s), ζ, decay rate (1/s), pole, whether oscillatory,
        participation and stability of each matrix's hydraulic mode.

    Raises
    ------
    ValueError
        The states lack ``hydraulic_states``, or a matrix has non-finite entries.
    """
    a = np.asarray(a, dtype=float)
    if a.ndim == 2:
        a = a[None]
    missing = [s for s in hydraulic_states if s not in states]
    if missing:
        raise ValueError(f"states {tuple(states)} lack {missing} for the hydraulic mode")
    if not np.all(np.isfinite(a)):
        raise ValueError("state matrix contains non-finite entries")
    lam, part = participation_factors(a)
    idx = [list(states).index(s) for s in hydraulic_states]
    score = part[:, idx, :].sum(axis=1)  # (N, n_modes)
    n_batch = a.shape[0]
    rows = np.arange(n_batch)
    scale = np.max(np.abs(lam), axis=1, keepdims=True)
    is_complex = np.abs(lam.imag) > 1e-9 * scale
    # Prefer the most participating complex pair; fall back to a real pair only when
    # no complex mode carries a fair share (overdamped hydraulic mode).
    complex_score = np.where(is_complex, score, -np.inf)
    best = np.argmax(complex_score, axis=1)
    lam_best = lam[rows, best]
    oscillatory = complex_score[rows, best] >= COMPLEX_PAIR_MIN_PARTICIPATION
    # Complex pair.
    pole_c = lam_best.real + 1j * np.abs(lam_best.imag)
    omega_c = np.abs(pole_c)
    sigma_c = -pole_c.real
    # Real pair: the two most participating real poles.
    real_score = np.where(is_complex, -np.inf, score)
    order = np.argsort(-real_score, axis=1)
    l1 = lam[rows, order[:, 0]].real
    l2 = lam[rows, order[:, 1]].real if lam.shape[1] > 1 else l1
    omega_r = np.sqrt(np.abs(l1 * l2))
    sigma_r = -(l1 + l2) / 2
    pole_r = np.maximum(l1, l2) + 0j
    omega = np.where(oscillatory, omega_c, omega_r)
    sigma = np.where(oscillatory, sigma_c, sigma_r)
    with np.errstate(divide="ignore", invalid="ignore"):
        zeta = np.where(omega > 0, sigma / np.where(omega > 0, omega, 1.0), np.inf)
    stable = np.all(lam.real <= 1e-9 * scale, axis=1)
    participation = np.where(oscillatory, score[rows, best],
                             score[rows, order[:, 0]])
    return ModeArrays(omega, zeta, sigma, np.where(oscillatory, pole_c, pole_r),
                      oscillatory, participation, stable)


@dataclass(frozen=True)
class Mode:
    """One mode: pole, natural frequency (rad/s), damping ratio, decay rate (1/s).

    Attributes
    ----------
    pole : complex
        The pole, rad/s (upper one of a complex pair; the slower of a real pair).
    natural_frequency : float
        ω = |λ| of a complex pair (√(λ1·λ2) of a real pair), rad/s.
    damping_ratio : float
        ζ = −Re λ/|λ| (of the quadratic factor for a real pair), 1.
    decay_rate : float
        σ = ζ·ω, 1/s: the envelope decays as e^(−σt).
    oscillatory : bool
        Whether the mode is a complex pair.
    """

    pole: complex
    natural_frequency: float
    damping_ratio: float
    decay_rate: float
    oscillatory: bool


@dataclass(frozen=True)
class DampingAnalysis:
    """python-control ``damp`` of one linear model, with its hydraulic mode.

    Attributes
    ----------
    description : str
        The model's description.
    poles, natural_frequencies, damping_ratios : np.ndarray
        ``control.damp`` of the model's StateSpace, per pole.
    participation : np.ndarray
        (n_states, n_poles) participation factors, poles in the order of ``poles``.
    states : tuple of str
        The model's state names (rows of ``participation``).
    hydraulic : Mode
        The hydraulic mode (ω, ζ from ``damp`` for a complex pair).
    stable : bool
        No pole in the right half plane (the integrator at 0 counts as stable).
    """

    description: str
    poles: np.ndarray
    natural_frequencies: np.ndarray
    damping_ratios: np.ndarray
    participation: np.ndarray
    states: tuple[str, ...]
    hydraulic: Mode
    stable: bool


def _state_matrix_and_names(model: LinearModel | control.StateSpace
                            ) -> tuple[np.ndarray, tuple[str, ...], str]:
    """A, the state names and a description of a LinearModel or a StateSpace."""
    if isinstance(model, LinearModel):
        return np.asarray(model.A), tuple(model.states), model.description
    if isinstance(model, control.StateSpace):
        if not model.isctime():
            raise ValueError("the damping analysis needs a continuous-time system "
                             f"(dt = 0), got dt = {model.dt!r}")
        return (np.asarray(model.A), tuple(model.state_labels),
                getattr(model, "name", "") or "StateSpace")
    raise TypeError(f"expected a LinearModel or a control.StateSpace, got "
                    f"{type(model).__name__}")


def analyze_damping(model: LinearModel | control.StateSpace, *,
                    hydraulic_states: Sequence[str] = HYDRAULIC_STATES) -> DampingAnalysis:
    """Poles → ω, ζ per mode (python-control ``damp``) and the hydraulic mode.

    Parameters
    ----------
    model : LinearModel or control.StateSpace
        A model of :mod:`smehs_sym.linear.linearize`, or a continuous-time
        python-control ``StateSpace`` (e.g. ``model.state_space(scaled=True)``) whose
        state labels include ``p1`` and ``v_L`` (:data:`HYDRAULIC_STATES`). Scaling the
        states changes neither the poles nor the participation factors.
    hydraulic_states : sequence of str
        States that identify the hydraulic mode (:func:`hydraulic_modes`); ("p2",
        "v_L") for the retracting models of :mod:`smehs_sym.linear.retract`.

    Returns
    -------
    DampingAnalysis
        ``damp``'s ω (rad/s), ζ and poles per mode, the participation factors and the
        hydraulic mode.

    Raises
    ------
    ValueError
        If the states lack ``p1`` or ``v_L``, A is not finite, or the system is
        discrete-time.
    TypeError
        If ``model`` is neither a LinearModel nor a StateSpace.
    """
    a, states, description = _state_matrix_and_names(model)
    sys = model.state_space() if isinstance(model, LinearModel) else model
    with np.errstate(invalid="ignore", divide="ignore"):
        # damp's ζ of a pole exactly at the origin (position integrator) is 0/0 = NaN:
        # undefined, and left so in ``damping_ratios``.
        wn, zeta, poles = control.damp(sys, doprint=False)
    modes = hydraulic_modes(a, states, hydraulic_states)
    lam, part = participation_factors(a[None])
    # Order the participation like damp's poles.
    order = [int(np.argmin(np.abs(lam[0] - p))) for p in poles]
    part = part[0][:, order]
    pole = complex(modes.pole[0])
    if bool(modes.oscillatory[0]):
        k = int(np.argmin(np.abs(poles - pole)))
        hyd = Mode(complex(poles[k]), float(wn[k]), float(zeta[k]),
                   float(-poles[k].real), True)
    else:
        hyd = Mode(pole, float(modes.omega[0]), float(modes.zeta[0]),
                   float(modes.decay_rate[0]), False)
    return DampingAnalysis(description, np.asarray(poles), np.asarray(wn),
                           np.asarray(zeta), part, states, hyd, bool(modes.stable[0]))


def least_damped_pair(analysis: DampingAnalysis) -> tuple[float, float]:
    """(ω, ζ) of the complex pole with the smallest damping ratio (any mode).

    Parameters
    ----------
    analysis : DampingAnalysis
        The damping analysis of a model.

    Returns
    -------
    omega : float
        Natural frequency of that pole, rad/s.
    zeta : float
        Its damping ratio, 1.

    Raises
    ------
    ValueError
        The model has no complex pole.
    """
    poles = analysis.poles
    scale = np.max(np.abs(poles))
    pair = np.abs(poles.imag) > 1e-9 * scale
    if not pair.any():
        raise ValueError(f"{analysis.description}: no complex pole")
    k = np.flatnonzero(pair)[np.argmin(analysis.damping_ratios[pair])]
    return float(analysis.natural_frequencies[k]), float(analysis.damping_ratios[k])


def lightly_damped_pair(poles: np.ndarray) -> np.ndarray:
    """The complex pole pair of smallest damping ratio (the hydraulic mode).

    Parameters
    ----------
    poles : np.ndarray
        Continuous-time poles, rad/s.

    Returns
    -------
    np.ndarray
        ``[p, conj(p)]`` with Im p > 0, or an empty array if no pole is complex.
    """
    poles = np.asarray(poles, dtype=complex)
    cplx = poles[poles.imag > 1e-9]
    if cplx.size == 0:
        return np.array([], dtype=complex)
    zeta = -cplx.real / np.abs(cplx)
    p = cplx[int(np.argmin(zeta))]
    return np.array([p, np.conj(p)])
