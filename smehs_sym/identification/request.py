"""The checks of an identification request, and its defaults (with units).

Every bad value is a ValueError naming the field, the value and its unit.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from smehs_sym.identification.logs import MEASURED, MEASURED_UNITS
from smehs_sym.identification.shooting import IpoptSettings
from smehs_sym.loop.plant_step import DEFAULT_SUBSTEPS
from smehs_sym.plant.params import RigParameters

DEFAULT_NOISE: dict[str, float] = {"x_L": 3e-6, "p1": 25e3, "p2": 25e3}
"""Sensor noise levels (standard deviations) the weights default to: position 3 µm (m),
pressures 25 kPa (Pa) — a 16-bit encoder channel and a 0.1 %-class 25 MPa transducer."""

DEFAULT_STEP = 1e-3 / DEFAULT_SUBSTEPS
"""Longest RK4 step of the fit by default, s: the simulator's (16 steps per 1 ms)."""


def check_fit(fit: Sequence[str], start: RigParameters) -> tuple[str, ...]:
    """The parameters to fit, checked: known, named once, positive at the start guess.

    Parameters
    ----------
    fit : sequence of str or str
        Names of :class:`RigParameters` fields; a string is split at commas
        (``"bulk_modulus,viscous_friction"``, as the command line gives it).
    start : RigParameters
        The start guess; every fitted field must be > 0 there, because it is fitted
        as θ = ln(p/p_start).

    Returns
    -------
    tuple of str
        The names in the order given.

    Raises
    ------
    ValueError
        No name, an unknown or repeated name, or a start value <= 0 (naming it and
        its unit).
    """
    if isinstance(fit, str):
        fit = [f.strip() for f in fit.split(",") if f.strip()]
    fit = tuple(fit)
    if not fit:
        raise ValueError("fit: name at least one parameter to fit")
    known = RigParameters.field_names()
    for name in fit:
        if name not in known:
            raise ValueError(f"fit: {name!r} is not a parameter of RigParameters; known: "
                             f"{', '.join(known)}")
        if fit.count(name) > 1:
            raise ValueError(f"fit: {name!r} is named twice")
        value = getattr(start, name)
        if value <= 0.0:
            raise ValueError(f"fit: {name!r} starts at {value!r} {RigParameters.unit(name)};"
                             " a fitted parameter must start positive (it is fitted as "
                             "ln(p/p_start))")
    return fit


def check_noise(noise: Mapping[str, float] | None) -> dict[str, float]:
    """The sensor noise levels, checked and completed with :data:`DEFAULT_NOISE`.

    Parameters
    ----------
    noise : mapping of str to float, or None
        Standard deviations of the measurement noise by signal name: ``x_L`` in m,
        ``p1`` and ``p2`` in Pa. Missing entries (or None) keep the defaults.

    Returns
    -------
    dict of str to float
        One level for each of x_L (m), p1 (Pa), p2 (Pa); the fit weights are 1/level.

    Raises
    ------
    ValueError
        A name that is not a measured signal, or a level that is not positive and
        finite (naming the signal, value and unit).
    """
    sigma = dict(DEFAULT_NOISE)
    for name, value in (noise or {}).items():
        if name not in sigma:
            raise ValueError(f"noise: {name!r} is not a measured signal; give {MEASURED}")
        v = float(value)
        if not (math.isfinite(v) and v > 0.0):
            unit = MEASURED_UNITS[MEASURED.index(name)]
            raise ValueError(f"noise: {name} = {value!r} {unit} must be positive and finite")
        sigma[name] = v
    return sigma


def check_signals(signals: Sequence[str]) -> tuple[int, ...]:
    """The measured signals that enter the fit, as indices into (x_L, p1, p2).

    Parameters
    ----------
    signals : sequence of str or str
        Names from :data:`~smehs_sym.identification.logs.MEASURED`; a string is split
        at commas. Repeats are dropped.

    Returns
    -------
    tuple of int
        Sorted indices into (x_L, p1, p2) (0, 1, 2), at least one.

    Raises
    ------
    ValueError
        An unknown signal name, or none given.
    """
    if isinstance(signals, str):
        signals = [s.strip() for s in signals.split(",") if s.strip()]
    out = []
    for s in signals:
        if s not in MEASURED:
            raise ValueError(f"signals: {s!r} is not a measured signal; choose from "
                             f"{MEASURED}")
        if MEASURED.index(s) not in out:
            out.append(MEASURED.index(s))
    if not out:
        raise ValueError(f"signals: weight at least one of {MEASURED}")
    return tuple(sorted(out))


def check_settings(max_iter: int, max_wall_time: float | None, tol: float,
                   confidence: float) -> IpoptSettings:
    """The bounds and tolerances of the solve, checked.

    Parameters
    ----------
    max_iter : int
        Largest number of Ipopt iterations, >= 1.
    max_wall_time : float or None
        Wall-clock limit of the Ipopt solve, s (> 0, finite), or None for none (the
        iterations bound the solve).
    tol : float
        Ipopt's convergence tolerance ``tol`` (scaled NLP error, dimensionless), > 0.
    confidence : float
        Level of the confidence intervals, in (0, 1); checked here, not stored in the
        settings.

    Returns
    -------
    IpoptSettings
        ``max_iter``, ``max_wall_time`` and ``tol`` with the other fields at their
        defaults.

    Raises
    ------
    ValueError
        A value outside its range, naming it (and its unit).
    """
    if isinstance(max_iter, bool) or not isinstance(max_iter, int) or max_iter < 1:
        raise ValueError(f"max_iter = {max_iter!r} must be a positive integer")
    if max_wall_time is not None and not (
            isinstance(max_wall_time, (int, float)) and not isinstance(max_wall_time, bool)
            and math.isfinite(max_wall_time) and max_wall_time > 0):
        raise ValueError(f"max_wall_time = {max_wall_time!r} s must be positive and finite "
                         "(or None: no wall-clock limit)")
    if not (math.isfinite(tol) and tol > 0):
        raise ValueError(f"tol = {tol!r} must be positive")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence!r} must lie in (0, 1)")
    return IpoptSettings(max_iter, None if max_wall_time is None else float(max_wall_time),
                         float(tol))


def substeps_for(sample_time: float, substeps: int | None) -> int:
    """RK4 steps per sample: ``substeps``, or by default steps of at most
    :data:`DEFAULT_STEP`.

    Parameters
    ----------
    sample_time : float
        The log's sample interval Ts, s.
    substeps : int or None
        RK4 steps per sample asked for (>= 1); None picks the fewest steps of length
        at most :data:`DEFAULT_STEP` (16 per 1 ms sample).

    Returns
    -------
    int
        RK4 steps per sample, >= 1.

    Raises
    ------
    ValueError
        ``substeps`` given but not a positive integer.
    """
    if substeps is None:
        return max(1, math.ceil(sample_time / DEFAULT_STEP - 1e-9))
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ValueError(f"substeps = {substeps!r} must be a positive integer")
    return substeps
