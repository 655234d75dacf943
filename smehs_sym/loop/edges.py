"""Diagnostics of a closed-loop run at the physical edges of the rig.

A run can look normal to the controller (its fault flag off, commands finite) while the
plant is at one of its limits: the rod pressed into an end stop, a chamber at the relief
or the cavitation pressure, the meter-in chamber so close to the supply that the valve
has almost no pressure drop left (tracking errors then grow sharply, e.g. near the
largest load the supply can hold), a valve command held at its limit. :func:`edge_warnings`
finds these in a :class:`~smehs_sym.loop.simulate.SimulationResult` (its
``edge_warnings`` property), each with when it started and how far it went.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from smehs_sym.loop.simulate import SimulationResult

SUPPLY_MARGIN = 0.05
"""A chamber pressure above (1 − this)·supply_pressure counts as supply-limited, 1."""
LIMIT_WIDTHS = 5.0
"""Within this many ``pressure_limit_width`` of the relief (cavitation) pressure a
chamber counts as at that limit, 1."""
SATURATION_SAMPLES = 20
"""A command held at ±1 for at least this many consecutive samples is reported."""


@dataclass(frozen=True)
class EdgeWarning:
    """One physical limit a run reached.

    Attributes
    ----------
    kind : str
        ``"end_stop"``, ``"relief"``, ``"cavitation"``, ``"supply_margin"`` or
        ``"saturation"``.
    signal : str
        The signal concerned (``x_L``, ``p1``, ``p2``, ``u1``, ``u2``).
    time : float
        When it first happened, s.
    extreme : float
        The furthest value reached (SI units of ``signal``; samples held for
        ``saturation``).
    message : str
        One line saying what happened and what it means.
    """

    kind: str
    signal: str
    time: float
    extreme: float
    message: str


def edge_warnings(result: SimulationResult) -> tuple[EdgeWarning, ...]:
    """The physical limits ``result`` reached, in the order of the checks.

    Parameters
    ----------
    result : SimulationResult
        A closed-loop run.

    Returns
    -------
    tuple of EdgeWarning
        Empty for a run that stayed inside every limit.
    """
    rig, t = result.rig, result.time
    out: list[EdgeWarning] = []
    x = result.signal("x_L")
    for side, mask, depth in (("retracted", x < 0.0, -x),
                              ("extended", x > rig.stroke, x - rig.stroke)):
        if mask.any():
            k = int(np.argmax(mask))
            worst = float(depth.max())
            out.append(EdgeWarning(
                "end_stop", "x_L", float(t[k]), worst,
                f"the rod runs {worst * 1e3:.3g} mm into the {side} end stop (from t = "
                f"{t[k]:.4g} s): the reference or the controller drives it past the stroke"))
    for name in ("p1", "p2"):
        p = result.signal(name)
        for kind, limit, mask, what in (
                ("relief", rig.relief_pressure,
                 p >= rig.relief_pressure - LIMIT_WIDTHS * rig.pressure_limit_width,
                 "the relief valve opens, the force the rod sees is the relief's"),
                ("cavitation", rig.cavitation_pressure,
                 p <= rig.cavitation_pressure + LIMIT_WIDTHS * rig.pressure_limit_width,
                 "the chamber cavitates, the rod is not held")):
            if mask.any():
                k = int(np.argmax(mask))
                extreme = float(p.max() if kind == "relief" else p.min())
                out.append(EdgeWarning(
                    kind, name, float(t[k]), extreme,
                    f"{name} reaches the {kind} pressure ({limit / 1e6:.4g} MPa, to within "
                    f"the limit's smoothing of "
                    f"{LIMIT_WIDTHS * rig.pressure_limit_width / 1e6:.2g} MPa) from t = "
                    f"{t[k]:.4g} s (extreme {extreme / 1e6:.4g} MPa): {what}"))
        near = p > (1.0 - SUPPLY_MARGIN) * rig.supply_pressure
        if near.any() and not (p >= rig.relief_pressure
                               - LIMIT_WIDTHS * rig.pressure_limit_width).any():
            k = int(np.argmax(near))
            peak = float(p.max())
            margin = (rig.supply_pressure - peak) / rig.supply_pressure
            out.append(EdgeWarning(
                "supply_margin", name, float(t[k]), peak,
                f"{name} reaches {peak / 1e6:.4g} MPa, within {margin * 100:.2g} % of "
                f"supply_pressure ({rig.supply_pressure / 1e6:.4g} MPa), from t = "
                f"{t[k]:.4g} s: the valve feeding it has almost no pressure drop left, "
                "so tracking is supply-limited (reduce the load or the meter-out "
                "pressure, or raise the supply)"))
    for j, name in enumerate(("u1", "u2")):
        held = np.abs(result.commands[:, j]) >= 1.0 - 1e-9
        longest, best_start = longest_run(held)
        if SATURATION_SAMPLES <= longest < len(held):  # held on every sample: by design
            # (e.g. valve 2 fully open in the tracking experiment), not a saturation
            out.append(EdgeWarning(
                "saturation", name, float(t[best_start]), float(longest),
                f"{name} is held at its limit for {longest} samples "
                f"({longest * result.sample_time * 1e3:.4g} ms from t = "
                f"{t[best_start]:.4g} s): the valve cannot do more, the loop is open"))
    return tuple(out)


def longest_run(held: np.ndarray) -> tuple[int, int]:
    """The longest stretch of consecutive True samples (the first of the longest).

    Parameters
    ----------
    held : numpy.ndarray
        ``(N,)`` booleans, one per sample.

    Returns
    -------
    tuple of int
        ``(length, index of its first sample)``; ``(0, 0)`` without a True sample.
    """
    edges = np.diff(np.concatenate(([0], held.astype(np.int8), [0])))
    starts = np.flatnonzero(edges == 1)
    if starts.size == 0:
        return 0, 0
    lengths = np.flatnonzero(edges == -1) - starts
    k = int(np.argmax(lengths))  # the first of the longest, as a scan keeps it
    return int(lengths[k]), int(starts[k])
