"""Pole loci of linearised systems as one parameter varies, as data.

Two independent routes to the same picture:

* :func:`parameter_locus` — build the linearisation at every value of a parameter
  (through a callable that returns a state matrix or an LTI system, e.g. the ideal-ADS
  linearisation at gain K_a) and take its eigenvalues;
* :func:`gain_locus` — python-control's root locus of a loop transfer G, the roots of
  1 + k·G(s) = 0, for the parameters that enter as a loop gain.

Both return a :class:`PoleLocus` whose branches are tracked continuously from value to
value (optimal assignment of nearest poles), so loci can be drawn as lines and compared
with :func:`locus_distance`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import control
import numpy as np
from scipy.optimize import linear_sum_assignment


@dataclass(frozen=True)
class PoleLocus:
    """Poles of a family of linear systems along one parameter.

    Attributes
    ----------
    parameter_name, parameter_unit : str
        The varied parameter.
    values : np.ndarray
        Its values, shape (n,).
    poles : np.ndarray
        Complex poles, shape (n, m); column j is one branch, tracked continuously.
    sample_time : float
        0 for s-plane poles, Ts for z-plane poles.
    """

    parameter_name: str
    parameter_unit: str
    values: np.ndarray
    poles: np.ndarray
    sample_time: float = 0.0

    def natural_frequency(self) -> np.ndarray:
        """ω_n = |s| of every pole, rad/s (z-plane poles mapped by s = ln z/Ts; nan at
        z = 0).

        Returns
        -------
        np.ndarray
            Shape (n, m) like :attr:`poles`, rad/s.
        """
        return np.abs(self._s_plane())

    def damping_ratio(self) -> np.ndarray:
        """ζ = −Re s/|s| of every pole (1 for a pole at s = 0, nan at z = 0).

        Returns
        -------
        np.ndarray
            Shape (n, m) like :attr:`poles`, dimensionless.
        """
        s = self._s_plane()
        mag = np.abs(s)
        with np.errstate(invalid="ignore", divide="ignore"):
            zeta = np.where(mag > 0, -s.real / np.where(mag > 0, mag, 1.0), 1.0)
        return np.where(np.isnan(mag), np.nan, zeta)

    def _s_plane(self) -> np.ndarray:
        """s-plane poles; for z-plane poles s = ln z / Ts, and nan for z = 0 (a pure
        one-sample delay has no s-plane equivalent)."""
        if self.sample_time:
            z = self.poles.astype(complex)
            s = np.full(z.shape, np.nan, dtype=complex)
            nz = np.abs(z) > 0
            s[nz] = np.log(z[nz]) / self.sample_time
            return s
        return self.poles


def track_branches(pole_sets: list[np.ndarray]) -> np.ndarray:
    """Order each set of poles so that column j follows one branch continuously.

    Each set is matched to the previous one by the assignment that minimises the total
    distance (Hungarian algorithm). All sets must have the same number of poles.

    Parameters
    ----------
    pole_sets : list of np.ndarray
        The poles at each parameter value, in any order within a set (rad/s in the
        s-plane, or z-plane poles).

    Returns
    -------
    np.ndarray
        Complex, shape (n_sets, m): the first set sorted, each later one permuted to
        follow it (distances relative to max(|p|, 1)).

    Raises
    ------
    ValueError
        No sets, or sets of different sizes.
    """
    if not pole_sets:
        raise ValueError("no pole sets to track")
    m = len(pole_sets[0])
    rows = [np.sort_complex(np.asarray(pole_sets[0], dtype=complex))]
    for k, p in enumerate(pole_sets[1:], start=1):
        p = np.asarray(p, dtype=complex)
        if len(p) != m:
            raise ValueError(
                f"pole set {k} has {len(p)} poles, the first has {m} (the system order "
                "changed along the locus)"
            )
        prev = rows[-1]
        scale = np.maximum(np.abs(prev)[:, None], 1.0)
        cost = np.abs(prev[:, None] - p[None, :]) / scale
        _, col = linear_sum_assignment(cost)
        rows.append(p[col])
    return np.array(rows)


def _check_values(values: np.ndarray, name: str, unit: str) -> np.ndarray:
    v = np.asarray(values, dtype=float).ravel()
    if v.size == 0 or not np.all(np.isfinite(v)):
        raise ValueError(f"values of {name} must be finite numbers in {unit}, got {values!r}")
    return v


def parameter_locus(
    system_at: Callable[[float], np.ndarray | control.LTI],
    values: np.ndarray,
    parameter_name: str,
    parameter_unit: str,
) -> PoleLocus:
    """Poles of ``system_at(v)`` for every ``v`` in ``values``.

    Parameters
    ----------
    system_at : callable
        ``v -> A`` (square state matrix) or ``v -> LTI system``; called once per value.
    values : array_like
        Parameter values.
    parameter_name, parameter_unit : str
        Name and unit of the parameter (for labels and error messages).

    Returns
    -------
    PoleLocus
        The tracked poles at every value (z-plane if ``system_at`` returns a sampled
        system; a bare matrix is taken as continuous time).

    Raises
    ------
    ValueError
        Non-finite values, a returned matrix that is not square, or non-finite poles.
    """
    v = _check_values(values, parameter_name, parameter_unit)
    sets = []
    dt = 0.0
    for value in v:
        sys = system_at(float(value))
        if isinstance(sys, control.LTI):
            dt = float(sys.dt) if control.isdtime(sys, strict=True) else 0.0
            poles = np.asarray(sys.poles(), dtype=complex)
        else:
            a = np.asarray(sys, dtype=float)
            if a.ndim != 2 or a.shape[0] != a.shape[1]:
                raise ValueError(f"system_at({value!r}) returned a {a.shape} array, "
                                 "not a square state matrix")
            poles = np.linalg.eigvals(a)
        if not np.all(np.isfinite(poles)):
            raise ValueError(
                f"poles at {parameter_name} = {value!r} {parameter_unit} are not finite"
            )
        sets.append(poles)
    return PoleLocus(parameter_name, parameter_unit, v, track_branches(sets), dt)


def gain_locus(
    loop: control.LTI, gains: np.ndarray, parameter_name: str = "k",
    parameter_unit: str = "1",
) -> PoleLocus:
    """Root locus of ``loop``: the roots of 1 + k·G = 0 for every gain k.

    Computed by python-control's :func:`control.root_locus_map`.

    Parameters
    ----------
    loop : control.LTI
        The SISO loop transfer G, continuous or sampled.
    gains : array_like
        The loop gains k, finite (in ``parameter_unit``).
    parameter_name : str
        Name of the gain, for labels and messages.
    parameter_unit : str
        Its unit (the reciprocal of G's).

    Returns
    -------
    PoleLocus
        The closed-loop poles at every gain, branches tracked.

    Raises
    ------
    ValueError
        Non-finite gains, or a loop that is not SISO.
    """
    k = _check_values(gains, parameter_name, parameter_unit)
    if loop.ninputs != 1 or loop.noutputs != 1:
        raise ValueError(f"the loop transfer must be SISO, got {loop.noutputs}x{loop.ninputs}")
    rl = control.root_locus_map(loop, gains=k)
    loci = np.asarray(rl.loci, dtype=complex)
    dt = float(loop.dt) if control.isdtime(loop, strict=True) else 0.0
    return PoleLocus(parameter_name, parameter_unit, k, track_branches(list(loci)), dt)


def locus_distance(a: PoleLocus, b: PoleLocus) -> float:
    """Largest relative distance between matching poles of two loci at equal values.

    At every value the poles are matched by optimal assignment; the distance of a pair
    is |p_a − p_b| / max(|p_a|, 1). Raises if the values or pole counts differ.

    Parameters
    ----------
    a, b : PoleLocus
        Two loci at the same parameter values (e.g. from :func:`parameter_locus` and
        :func:`gain_locus`).

    Returns
    -------
    float
        The largest relative distance, dimensionless (0: identical loci).

    Raises
    ------
    ValueError
        Different parameter values or pole counts.
    """
    if a.values.shape != b.values.shape or not np.allclose(a.values, b.values, rtol=1e-12):
        raise ValueError("the two loci are not computed at the same parameter values")
    if a.poles.shape != b.poles.shape:
        raise ValueError(f"the loci have different pole counts: {a.poles.shape} vs "
                         f"{b.poles.shape}")
    worst = 0.0
    for pa, pb in zip(a.poles, b.poles):
        cost = np.abs(pa[:, None] - pb[None, :]) / np.maximum(np.abs(pa)[:, None], 1.0)
        r, c = linear_sum_assignment(cost)
        worst = max(worst, float(cost[r, c].max()))
    return worst
