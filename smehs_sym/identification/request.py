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


def check_settings(max_iter: int, max_wall_time: float, tol: float, confidence: float
                    ) -> IpoptSettings:
    if isinstance(max_iter, bool) or not isinstance(max_iter, int) or max_iter < 1:
        raise ValueError(f"max_iter = {max_iter!r} must be a positive integer")
    if not (math.isfinite(max_wall_time) and max_wall_time > 0):
        raise ValueError(f"max_wall_time = {max_wall_time!r} s must be positive and finite")
    if not (math.isfinite(tol) and tol > 0):
        raise ValueError(f"tol = {tol!r} must be positive")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence!r} must lie in (0, 1)")
    return IpoptSettings(max_iter, float(max_wall_time), float(tol))


def substeps_for(sample_time: float, substeps: int | None) -> int:
    """RK4 steps per sample: ``substeps``, or by default steps of at most
    :data:`DEFAULT_STEP`."""
    if substeps is None:
        return max(1, math.ceil(sample_time / DEFAULT_STEP - 1e-9))
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ValueError(f"substeps = {substeps!r} must be a positive integer")
    return substeps
