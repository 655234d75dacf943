"""Case "damping": a damping map of many operating points, vectorised
(:func:`smehs_sym.linear.damping_map.damping_map`) against a per-point python-control
loop."""

from __future__ import annotations

import cProfile
import pstats
import time

import numpy as np

from smehs_sym.benchmarks.harness import (
    CASE_PARAMETERS_DOC,
    Figure,
    Report,
    Settings,
    Timing,
    check_close,
    speedup_figure,
    time_repeated,
)
from smehs_sym.docstrings import fill_from
from smehs_sym.linear import linearize, modes
from smehs_sym.linear.damping_map import damping_map
from smehs_sym.paper.constants import PAPER_POINT
from smehs_sym.plant.operating_point import solve_operating_point
from smehs_sym.plant.params import PAPER_RIG

DAMPING_OMEGA_RTOL = 1e-8
"""Largest allowed |ω_map − ω_loop| / ω_loop of the hydraulic mode."""

DAMPING_LINEARITY = 1.5
"""Time per point at the largest grid over the smallest, at most (linear cost)."""

DAMPING_ZETA_ATOL = 1e-8
"""Largest allowed |ζ_map − ζ_loop| (damping ratios are of order 0.01–1)."""


def damping_grid(points: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """K_a × position × load × velocity axes with ``points`` grid points in all
    (10 000: 10 K_a from 0 to an added mass of 400 kg, 25 positions 20–260 mm, 40 loads
    0–55 kN, standstill; the quick grid is 4 × 10 × 10 × 1; 100, 1 000 and 100 000
    points for the cost-versus-size figure).

    Parameters
    ----------
    points : int
        Grid points in all: 100, 400, 1 000, 10 000 or 100 000.

    Returns
    -------
    tuple of numpy.ndarray
        ``(K_a Pa·s²/m, positions m, loads N, velocities m/s)``.

    Raises
    ------
    ValueError
        For another number of points.
    """
    shapes = {100_000: (10, 50, 200), 10_000: (10, 25, 40), 1_000: (10, 10, 10),
              400: (4, 10, 10), 100: (4, 5, 5)}
    if points not in shapes:
        raise ValueError(f"damping_points = {points!r}: grids exist for {sorted(shapes)}")
    n_ka, n_x, n_f = shapes[points]
    ka = np.linspace(0.0, 400.0, n_ka) / PAPER_RIG.annulus_area
    return (ka, np.linspace(0.02, 0.26, n_x), np.linspace(0.0, 55e3, n_f),
            np.array([0.0]))


def damping_loop(ka: np.ndarray, positions: np.ndarray, loads: np.ndarray,
                 velocities: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The baseline: per grid point, the linear model (``linearize.ideal_ads_model``),
    its python-control StateSpace and ``control.damp`` (``modes.analyze_damping``), in a
    Python loop; each operating point solved once per (position, load, velocity) and
    reused over K_a (the toolkit's ``damping_map.damping_map_per_point`` is the same loop).

    Parameters
    ----------
    ka : numpy.ndarray
        ADS gains K_a, Pa·s²/m.
    positions : numpy.ndarray
        Rod positions, m.
    loads : numpy.ndarray
        Load forces, N.
    velocities : numpy.ndarray
        Rod velocities, m/s.

    Returns
    -------
    tuple of numpy.ndarray
        ``(omega rad/s, zeta 1)`` of the hydraulic mode, shape (K_a, position, load,
        velocity).
    """
    shape = (ka.size, positions.size, loads.size, velocities.size)
    omega, zeta = np.empty(shape), np.empty(shape)
    for i, x in enumerate(positions):
        for j, f in enumerate(loads):
            for k, v in enumerate(velocities):
                op = solve_operating_point(float(x), float(v), float(f), PAPER_POINT.p2, PAPER_RIG)
                for m, gain in enumerate(ka):
                    mode = modes.analyze_damping(linearize.ideal_ads_model(op, ka=float(gain)))
                    omega[m, i, j, k] = mode.hydraulic.natural_frequency
                    zeta[m, i, j, k] = mode.hydraulic.damping_ratio
    return omega, zeta


def memory_damping_map(settings: Settings) -> dict:
    """The vectorised damping map of ``settings.damping_points`` points.

    Parameters
    ----------
    settings : Settings
        Its ``damping_points`` sets the grid.

    Returns
    -------
    dict
        ``points``, ``wall_s`` (s) and ``min_zeta`` (1) of the map.
    """
    t0 = time.perf_counter()
    dm = damping_map(*damping_grid(settings.damping_points), PAPER_RIG, p2=PAPER_POINT.p2)
    return {"points": int(dm.omega.size), "wall_s": time.perf_counter() - t0,
            "min_zeta": float(np.min(dm.zeta))}


@fill_from({"case_parameters": CASE_PARAMETERS_DOC})
def case_damping(settings: Settings, report: Report) -> None:
    """Damping map of many operating points: CasADi map + batched eig vs a loop.

    {{case_parameters}}
    """
    title = (f"damping map of {settings.damping_points:,} operating points (K_a x position "
             "x load, ideal ADS), damping_map: batched operating points, CasADi "
             "map of the exact Jacobian, batched numpy eig")
    grid = damping_grid(settings.damping_points)
    dm = damping_map(*grid, PAPER_RIG, p2=PAPER_POINT.p2)
    t0 = time.perf_counter()
    omega, zeta = damping_loop(*grid)
    loop_first = time.perf_counter() - t0
    e_w = check_close("damping map omega vs per-point control.damp", dm.omega, omega,
                      np.abs(omega), DAMPING_OMEGA_RTOL)
    e_z = check_close("damping map zeta vs per-point control.damp", dm.zeta, zeta, 1.0,
                      DAMPING_ZETA_ATOL)
    report.notes.append(
        f"damping map: on all {omega.size:,} points the vectorised map and the per-point "
        f"loop agree: omega to {e_w:.2g} relative (tolerance {DAMPING_OMEGA_RTOL:g}), "
        f"zeta to {e_z:.2g} absolute (tolerance {DAMPING_ZETA_ATOL:g}); zeta spans "
        f"{np.min(zeta):.3g} .. {np.max(zeta):.3g}, omega {np.min(omega):.0f} .. "
        f"{np.max(omega):.0f} rad/s")
    toolkit = time_repeated(lambda: damping_map(*grid, PAPER_RIG, p2=PAPER_POINT.p2),
                            settings.damping_repeats, warmup=0)
    more = settings.damping_repeats - 1 if not settings.quick else 0
    loop = Timing((loop_first,) + (time_repeated(lambda: damping_loop(*grid), more,
                                                 warmup=0).samples if more > 0 else ()))
    report.figures.append(speedup_figure(
        "damping.map", title, toolkit, loop,
        "per point: linearize.ideal_ads_model + control.ss + control.damp "
        "(modes.analyze_damping) in a Python loop, each operating point solved by "
        "solve_operating_point once per (position, load) and reused over K_a", 50.0))
    # Cost versus grid size: the map must stay linear in the number of points.
    sizes = (100, 400) if settings.quick else (1_000, 10_000, 100_000)
    cost = {}
    for size in sizes:
        g = damping_grid(size)
        cost[size] = time_repeated(lambda g=g: damping_map(*g, PAPER_RIG, p2=PAPER_POINT.p2),
                                   1 if size >= 100_000 else 2, warmup=0).median
    per_point = {k: v / k for k, v in cost.items()}
    growth = per_point[sizes[-1]] / per_point[sizes[0]]
    per_point_loop = loop.median / omega.size
    report.figures.append(Figure(
        key="damping.scaling", title="damping map, time per point at the largest grid over "
        "the smallest (" + ", ".join(f"{k:,} points: {v:.3g} s" for k, v in cost.items())
        + f"); per point at {sizes[-1]:,}: {per_point[sizes[-1]] * 1e6:.3g} us against "
        f"{per_point_loop * 1e6:.3g} us of the per-point python-control loop "
        f"({per_point_loop / per_point[sizes[-1]]:.0f}x)", unit="x", value=growth,
        target=f"<= {DAMPING_LINEARITY:g} (linear)", met=bool(growth <= DAMPING_LINEARITY)))
    # Where the time goes, on both sides.

    def solve_ops() -> None:
        for x in grid[1]:
            for f in grid[2]:
                for v in grid[3]:
                    solve_operating_point(float(x), float(v), float(f), PAPER_POINT.p2, PAPER_RIG)

    ops = time_repeated(solve_ops, 1, warmup=0).median
    n_ops = grid[1].size * grid[2].size * grid[3].size
    report.notes.append(
        f"damping map, where the baseline's time goes: its {n_ops:,} per-point "
        f"operating-point solves take {ops:.3g} s of {loop.median:.3g} s; the rest is "
        f"{omega.size:,} x (linear model + StateSpace + damp), "
        f"{(loop.median - ops) / omega.size * 1e6:.0f} us per point")
    if settings.extras:

        prof = cProfile.Profile()
        prof.enable()
        damping_map(*grid, PAPER_RIG, p2=PAPER_POINT.p2)
        prof.disable()
        stats = pstats.Stats(prof)
        parts = {}
        for (_file, _line, func), (_cc, _nc, _tt, ct, _callers) in stats.stats.items():
            if func in ("solve_operating_points", "hydraulic_modes", "damping_map"):
                parts[func] = parts.get(func, 0.0) + ct
        total = parts.get("damping_map", 0.0)
        if total > 0:
            rest = total - parts.get("solve_operating_points", 0.0) - parts.get(
                "hydraulic_modes", 0.0)
            report.notes.append(
                f"damping map, where the vectorised map's time goes (cProfile, one call of "
                f"{total:.3g} s): batched operating points (solve_operating_points) "
                f"{parts.get('solve_operating_points', 0.0):.3g} s, batched eig and mode "
                f"identification (hydraulic_modes) {parts.get('hydraulic_modes', 0.0):.3g}"
                f" s, the mapped Jacobian call and the rest {rest:.3g} s")
