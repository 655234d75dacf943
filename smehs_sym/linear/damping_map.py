"""Damping maps: the hydraulic mode over grids of operating points and ADS gains.

Sweeps over many operating points (:func:`damping_map`) evaluate the exact Jacobian
Functions of :mod:`smehs_sym.linear.linearize` through CasADi ``map`` and take batched
numpy eigenvalues; no Python loop over python-control objects.
:func:`damping_map_per_point` is the same map point by point with python-control, the
reference it is tested and timed against; :func:`bandwidth_sweep` compares the routes of
a realised ADS over the pressure-loop bandwidth at one operating point.
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from smehs_sym.linear import linearize
from smehs_sym.linear.linearize import KA_UNIT
from smehs_sym.linear.modes import analyze_damping, hydraulic_modes
from smehs_sym.plant.operating_point import (
    OperatingPoint,
    solve_operating_point,
    solve_operating_points,
)
from smehs_sym.plant.params import PAPER_RIG, RigParameters

ROUTES = ("ideal", "pressure_loop", "full")

_ROUTE_STATES = {
    "ideal": ("x_L", "v_L", "p1"),
    "pressure_loop": ("x_L", "v_L", "p1", "p2"),
    "full": ("x_L", "v_L", "p1", "p2", "x_v1", "v_v1", "x_v2", "v_v2"),
}

KA_PER_CALL = 16
"""Most K_a values one mapped Jacobian call takes (longer axes are split)."""


@functools.lru_cache(maxsize=16)
def _mapped_jacobian(route: str, n_op: int, n_ka: int) -> ca.Function:
    """``(x_op, u_op, ka, bw, p) -> A`` of ``route``: ``n_op`` points × ``n_ka`` gains.

    The per-point Function is SX and takes all ``n_ka`` values of K_a at once, so what
    does not depend on K_a (the plant's Jacobians at the operating point) is evaluated
    once per point (``ca.cse``); its output is the ``n_ka`` dense matrices A side by
    side. It is mapped over the operating points; ``bw`` and ``p`` are the same for
    every point and enter the map once (``reduce_in``) instead of ``n_op`` times.
    """
    x_op, u_op, bw = (ca.SX.sym(k, *s) for k, s in
                      (("x_op", (8, 1)), ("u_op", (6, 1)), ("bw", (1, 1))))
    ka = ca.SX.sym("ka", 1, n_ka)
    p = ca.SX.sym("p", len(RigParameters.field_names()))
    if route == "ideal":
        f = linearize.ideal_ads_jacobian_function()
        blocks = [f(x_op, u_op, ka[k], p)[0] for k in range(n_ka)]
    else:
        full = (linearize.pressure_loop_jacobian_function() if route == "pressure_loop"
                else linearize.full_ads_jacobian_function())
        blocks = [full(x_op, u_op, ka[k], bw, p)[0] for k in range(n_ka)]
    a = ca.cse(ca.densify(ca.horzcat(*blocks)))
    g = ca.Function(f"{route}_a_{n_ka}", [x_op, u_op, ka, bw, p], [a])
    return g.map(f"{route}_a_map", "serial", n_op, [2, 3, 4], [])


@dataclass(frozen=True)
class DampingMap:
    """Hydraulic mode over a grid K_a × position × load × velocity.

    Arrays have shape (len(ka), len(positions), len(loads), len(velocities)).

    Attributes
    ----------
    ka, positions, loads, velocities : np.ndarray
        Grid axes: Pa·s²/m, m, N, m/s.
    omega, zeta, decay_rate : np.ndarray
        Hydraulic mode: rad/s, 1, 1/s.
    oscillatory, stable : np.ndarray
        See :class:`ModeArrays`.
    route : str
        "ideal" (ADS a), "pressure_loop" (b) or "full" (c).
    pressure_bandwidth : float or None
        ω_p of routes b and c, rad/s.
    p2 : float
        Meter-out pressure set-point of the operating points, Pa.
    """

    ka: np.ndarray
    positions: np.ndarray
    loads: np.ndarray
    velocities: np.ndarray
    omega: np.ndarray
    zeta: np.ndarray
    decay_rate: np.ndarray
    oscillatory: np.ndarray
    stable: np.ndarray
    route: str
    pressure_bandwidth: float | None
    p2: float


def as_axis(name: str, values, unit: str) -> np.ndarray:
    """A grid axis as a 1-D float array; raise unless non-empty and finite.

    Parameters
    ----------
    name : str
        The argument's name, for the message (e.g. ``positions``).
    values : float or sequence of float
        The values (a scalar is an axis of one).
    unit : str
        Their unit, for the message.

    Returns
    -------
    np.ndarray
        The values, 1-D float.

    Raises
    ------
    ValueError
        Empty or more than 1-D, or a value that is not finite (naming it and its unit).
    """
    arr = np.atleast_1d(np.asarray(values, dtype=float))
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D sequence of numbers in {unit}")
    bad = ~np.isfinite(arr)
    if bad.any():
        raise ValueError(f"{name} contains {arr[bad][0]!r} {unit}, not a finite number")
    return arr


def _grid(route: str, ka_values, positions, loads, velocities) -> tuple[np.ndarray, ...]:
    """The checked route and grid axes (K_a, position, load, velocity) of a damping map."""
    if route not in ROUTES:
        raise ValueError(f"route = {route!r} is not one of {ROUTES}")
    return (as_axis("ka_values", ka_values, KA_UNIT), as_axis("positions", positions, "m"),
            as_axis("loads", loads, "N"), as_axis("velocities", velocities, "m/s"))


def damping_map(
    ka_values: Sequence[float], positions: Sequence[float], loads: Sequence[float],
    velocities: Sequence[float], rig: RigParameters = PAPER_RIG, *,
    p2: float, route: str = "ideal", pressure_bandwidth: float | None = None,
) -> DampingMap:
    """ω, ζ, σ of the hydraulic mode over a grid, vectorised (meter-out pressure ``p2``, Pa).

    The operating points (one per position × load × velocity; K_a does not change
    them) are solved by one batched call, :func:`solve_operating_points`; the
    closed-loop Jacobians of all grid points are one call of a CasADi ``map`` of the
    exact Jacobian Function, and the eigen-decompositions one batched numpy call.

    Parameters
    ----------
    ka_values : sequence of float
        ADS gains K_a, Pa·s²/m (each with positive effective mass m + K_a·A2).
    positions : sequence of float
        Rod positions x_L of the operating points, m.
    loads : sequence of float
        Load forces f_L, N.
    velocities : sequence of float
        Rod velocities v_L, m/s.
    rig : RigParameters
        The plant.
    p2 : float
        Meter-out pressure of every operating point (the set-point), Pa.
    route : str
        One of :data:`ROUTES`: ``ideal`` (ADS a), ``pressure_loop`` (b), ``full`` (c).
    pressure_bandwidth : float, optional
        ω_p of the p2 regulator, rad/s: required for routes b and c, refused for a.

    Returns
    -------
    DampingMap
        ω (rad/s), ζ, σ (1/s), oscillatory and stable flags of the hydraulic mode,
        arrays of shape (len(ka_values), len(positions), len(loads), len(velocities)).

    Raises
    ------
    ValueError
        For a K_a with non-positive effective mass, a bad bandwidth, a route that does
        not exist, or an operating point that cannot exist (``OperatingPointError``,
        naming the point).
    """
    ka, pos, load, vel = _grid(route, ka_values, positions, loads, velocities)
    for k in ka:
        linearize.check_ka(float(k), rig)
    if route == "ideal":
        bw = 0.0
        if pressure_bandwidth is not None:
            raise ValueError("pressure_bandwidth applies to routes 'pressure_loop', 'full'")
    else:
        if pressure_bandwidth is None:
            raise ValueError(f"route {route!r} needs pressure_bandwidth (rad/s)")
        bw = linearize.check_bandwidth(pressure_bandwidth)
    grid_x, grid_f, grid_v = np.meshgrid(pos, load, vel, indexing="ij")
    ops = solve_operating_points(grid_x.ravel(), grid_v.ravel(), grid_f.ravel(), p2, rig)
    if route != "ideal":
        for op in ops:
            linearize.pressure_loop_gain(op, bw)
    x_op = np.column_stack([op.state for op in ops])
    u_op = np.column_stack([op.inputs for op in ops])
    n_op, n_ka = len(ops), ka.size
    n = n_op * n_ka
    ns = len(_ROUTE_STATES[route])
    chunks = []
    for start in range(0, n_ka, KA_PER_CALL):  # bounded Function size for long K_a axes
        ka_part = ka[start:start + KA_PER_CALL]
        a_flat = np.array(_mapped_jacobian(route, n_op, ka_part.size)(
            x_op, u_op, ka_part[None, :], bw, rig.to_vector()))
        # Columns: operating point, then K_a, then the column of A.
        chunks.append(a_flat.reshape(ns, n_op, ka_part.size, ns).transpose(2, 1, 0, 3))
    a = np.concatenate(chunks).reshape(n, ns, ns)  # points in K_a-major order
    modes = hydraulic_modes(a, _ROUTE_STATES[route])
    shape = (n_ka, pos.size, load.size, vel.size)
    return DampingMap(
        ka=ka, positions=pos, loads=load, velocities=vel,
        omega=modes.omega.reshape(shape), zeta=modes.zeta.reshape(shape),
        decay_rate=modes.decay_rate.reshape(shape),
        oscillatory=modes.oscillatory.reshape(shape), stable=modes.stable.reshape(shape),
        route=route, pressure_bandwidth=None if route == "ideal" else bw, p2=float(p2),
    )


# Its Parameters and Returns are damping_map's, added by _with_grid_sections below.
def damping_map_per_point(
    ka_values: Sequence[float], positions: Sequence[float], loads: Sequence[float],
    velocities: Sequence[float], rig: RigParameters = PAPER_RIG, *,
    p2: float, route: str = "ideal", pressure_bandwidth: float | None = None,
) -> DampingMap:
    """:func:`damping_map` computed point by point with python-control (reference).

    One :class:`LinearModel`, one python-control ``StateSpace`` and one ``damp`` per grid
    point: the slow route the vectorised map is checked and timed against.

    Raises
    ------
    ValueError
        As :func:`damping_map`.
    """
    ka, pos, load, vel = _grid(route, ka_values, positions, loads, velocities)
    shape = (ka.size, pos.size, load.size, vel.size)
    out = {k: np.zeros(shape) for k in ("omega", "zeta", "decay_rate")}
    osc = np.zeros(shape, dtype=bool)
    stable = np.zeros(shape, dtype=bool)
    for j, x in enumerate(pos):
        for f_i, f in enumerate(load):
            for v_i, v in enumerate(vel):
                op = solve_operating_point(float(x), float(v), float(f), p2, rig)
                for i, k in enumerate(ka):
                    if route == "ideal":
                        model = linearize.ideal_ads_model(op, ka=float(k))
                    elif route == "pressure_loop":
                        model = linearize.pressure_loop_model(
                            op, ka=float(k), bandwidth=pressure_bandwidth)
                    else:
                        model = linearize.full_ads_model(
                            op, ka=float(k), bandwidth=pressure_bandwidth)
                    an = analyze_damping(model)
                    idx = (i, j, f_i, v_i)
                    out["omega"][idx] = an.hydraulic.natural_frequency
                    out["zeta"][idx] = an.hydraulic.damping_ratio
                    out["decay_rate"][idx] = an.hydraulic.decay_rate
                    osc[idx] = an.hydraulic.oscillatory
                    stable[idx] = an.stable
    return DampingMap(
        ka=ka, positions=pos, loads=load, velocities=vel, omega=out["omega"],
        zeta=out["zeta"], decay_rate=out["decay_rate"], oscillatory=osc, stable=stable,
        route=route,
        pressure_bandwidth=None if route == "ideal" else float(pressure_bandwidth),
        p2=float(p2),
    )


def _with_grid_sections(doc: str) -> str:
    """``doc`` with :func:`damping_map`'s Parameters and Returns sections put before its
    Raises section (the two functions take and return the same)."""
    shared = inspect.cleandoc(damping_map.__doc__ or "")
    sections = shared[shared.index("Parameters\n---"):shared.index("Raises\n---")]
    return inspect.cleandoc(doc).replace("Raises\n---", sections + "Raises\n---", 1)


damping_map_per_point.__doc__ = _with_grid_sections(damping_map_per_point.__doc__ or "")


@dataclass(frozen=True)
class BandwidthRow:
    """ADS realised by a p2 loop of bandwidth ω_p, at one (ω_p, K_a).

    Attributes
    ----------
    bandwidth, ka, added_mass : float
        Pressure-loop bandwidth ω_p (rad/s), ADS gain K_a (Pa·s²/m) and its added mass
        m_a = K_a·A2 (kg).
    omega_loop, zeta_loop, decay_loop : float
        Route (b): p2 loop without valve dynamics; hydraulic mode ω (rad/s), ζ (1),
        σ (1/s).
    omega_full, zeta_full, decay_full : float
        Route (c): full model with valve dynamics; ω (rad/s), ζ (1), σ (1/s).
    full_stable : bool
        Whether route (c) is stable (no pole in the right half plane).
    omega_ideal, zeta_ideal : float
        Route (a), the limit ω_p → ∞ of (b): ω (rad/s), ζ (1).
    """

    bandwidth: float
    ka: float
    added_mass: float
    omega_loop: float
    zeta_loop: float
    decay_loop: float
    omega_full: float
    zeta_full: float
    decay_full: float
    full_stable: bool
    omega_ideal: float
    zeta_ideal: float


@dataclass(frozen=True)
class UsableBandwidths:
    """Pressure-loop bandwidths split at chamber 2's open-loop pole.

    Attributes
    ----------
    kept, skipped : tuple of float
        The bandwidths above the pole (a p2 loop can have them) and those at or below
        it, rad/s.
    pole : float
        The open-loop pole of chamber 2 at the operating point, rad/s.
    """

    kept: tuple[float, ...]
    skipped: tuple[float, ...]
    pole: float


def usable_bandwidths(bandwidths: Sequence[float], op: OperatingPoint) -> UsableBandwidths:
    """Split ``bandwidths`` into those a p2 loop can have at ``op`` and the rest.

    Parameters
    ----------
    bandwidths : sequence of float
        Candidate ω_p, rad/s.
    op : OperatingPoint
        The operating point.

    Returns
    -------
    UsableBandwidths
        ``kept`` above chamber 2's open-loop pole, ``skipped`` the others.
    """
    pole = linearize.chamber2_pole(op)
    kept = tuple(float(b) for b in bandwidths if b > pole)
    skipped = tuple(float(b) for b in bandwidths if not b > pole)
    return UsableBandwidths(kept, skipped, pole)


def bandwidth_sweep(
    bandwidths: Sequence[float], ka_values: Sequence[float], op: OperatingPoint,
) -> tuple[BandwidthRow, ...]:
    """Routes (b) and (c) against (a) over the pressure-loop bandwidth ω_p.

    Parameters
    ----------
    bandwidths : sequence of float
        Pressure-loop bandwidths ω_p, rad/s (each above chamber 2's open-loop pole).
    ka_values : sequence of float
        ADS gains K_a, Pa·s²/m.
    op : OperatingPoint
        The operating point all models are linearised at.

    Returns
    -------
    tuple of BandwidthRow
        One per (K_a, ω_p), K_a-major.

    Raises
    ------
    ValueError
        A bad axis, gain or bandwidth.
    """
    rows = []
    for ka in as_axis("ka_values", ka_values, KA_UNIT):
        ideal = analyze_damping(linearize.ideal_ads_model(op, ka=float(ka))).hydraulic
        for bw in as_axis("bandwidths", bandwidths, "rad/s"):
            loop = analyze_damping(
                linearize.pressure_loop_model(op, ka=float(ka), bandwidth=float(bw)))
            full = analyze_damping(
                linearize.full_ads_model(op, ka=float(ka), bandwidth=float(bw)))
            rows.append(BandwidthRow(
                float(bw), float(ka), linearize.added_mass(float(ka), op.rig),
                loop.hydraulic.natural_frequency, loop.hydraulic.damping_ratio,
                loop.hydraulic.decay_rate, full.hydraulic.natural_frequency,
                full.hydraulic.damping_ratio, full.hydraulic.decay_rate, full.stable,
                ideal.natural_frequency, ideal.damping_ratio))
    return tuple(rows)
