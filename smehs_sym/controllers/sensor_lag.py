"""The pressure transducers' first-order lag, undone with the controller's own model.

A transducer of time constant τ (the data sheet's, configured as
``pressure_sensor_lag``) reads s with ṡ = (p − s)/τ. Over one sample on which the true
pressure p moves linearly with slope ṗ, the lag's exact solution is::

    s_k = a·s_{k−1} + (1 − a)·p_k − ṗ·(τ·(1 − a) − a·Ts),     a = e^{−Ts/τ}

so the pressure at the sample is recovered from two readings and the slope::

    p̂_k = (s_k − a·s_{k−1}) / (1 − a) + ṗ·(τ − a·Ts/(1 − a))                       (L)

The first term alone is the sample's mean pressure through the lag (a zero-order-hold
inverse, half a sample late); the second moves it to t_k. The slope is not
differentiated from the readings: it is the controller's own estimate of ṗ at the last
sample, the nominal rate of :func:`~smehs_sym.controllers.nominal.nominal_rates` at x̂
plus the chamber's NDO estimate (θ̂_i3 for p1, θ̂_o1 for p2) — the model the controller
already runs. Every downstream use of p1, p2 (the nominal rates, the NDOs, the
backstepping steps, the meter-out regulator) then reads p̂.

Noise: white reading noise of σ reaches p̂ with σ·√(1 + a²)/(1 − a) (2.3·σ at
τ = 1.5 ms, Ts = 1 ms; :func:`noise_gain`); :func:`validate_sensor_lag` refuses
τ > :data:`MAX_LAG_RATIO`·Ts.

τ = 0 builds nothing: the controller is the one without this option, bit for bit.
"""

from __future__ import annotations

import math

import casadi as ca

from smehs_sym.controllers.builder import LawContext

MAX_LAG_RATIO = 10.0
"""Largest τ/Ts accepted: there the inverse (L) amplifies white reading noise
``noise_gain(10·Ts, Ts)`` ≈ 14× (it passes 10× near τ = 7·Ts)."""


def lag_inverse(reading, previous_reading, slope, time_constant: float,
                sample_time: float):
    """p̂_k by (L) (module docstring) from s_k, s_{k−1} and the slope ṗ.

    Parameters
    ----------
    reading, previous_reading : float or ca.SX or numpy.ndarray
        s_k and s_{k−1}, the lagged readings, Pa.
    slope : float or ca.SX or numpy.ndarray
        ṗ over the sample, Pa/s.
    time_constant : float
        τ of the sensor, s (> 0).
    sample_time : float
        Ts, s.

    Returns
    -------
    float or ca.SX or numpy.ndarray
        The true pressure at t_k, Pa (exact for p linear over the sample).
    """
    a = math.exp(-sample_time / time_constant)
    lead = time_constant - a * sample_time / (1.0 - a)
    return (reading - a * previous_reading) / (1.0 - a) + lead * slope


def noise_gain(time_constant: float, sample_time: float) -> float:
    """Standard deviation of p̂ per unit of white reading noise, √(1 + a²)/(1 − a).

    Parameters
    ----------
    time_constant, sample_time : float
        τ and Ts, s (τ > 0).

    Returns
    -------
    float
        The gain, 1.
    """
    a = math.exp(-sample_time / time_constant)
    return math.sqrt(1.0 + a * a) / (1.0 - a)


def validate_sensor_lag(time_constant: float, sample_time: float) -> float:
    """τ checked: a finite number in [0, :data:`MAX_LAG_RATIO`·Ts].

    Parameters
    ----------
    time_constant : float
        The transducers' τ, s.
    sample_time : float
        Ts, s.

    Returns
    -------
    float
        τ, s.

    Raises
    ------
    ValueError
        Naming ``pressure_sensor_lag``, the value and the unit.
    """
    if isinstance(time_constant, bool) or not isinstance(time_constant, (int, float)):
        raise ValueError("'pressure_sensor_lag' must be a real number in s (the "
                         f"transducer's time constant), got {time_constant!r}")
    tau = float(time_constant)
    if not math.isfinite(tau) or tau < 0.0:
        raise ValueError(f"'pressure_sensor_lag' = {time_constant!r} s must be finite and "
                         ">= 0 (0: sensors taken as ideal)")
    if tau > MAX_LAG_RATIO * sample_time:
        raise ValueError(
            f"'pressure_sensor_lag' = {time_constant!r} s is more than {MAX_LAG_RATIO:g} "
            f"sample times (Ts = {sample_time!r} s): undoing it would amplify the "
            f"readings' noise {noise_gain(tau, sample_time):.3g}x; is it in ms instead "
            "of s?")
    return tau


PRESSURE_NAMES = ("p1", "p2")


def undo_pressure_lag(ctx: LawContext, readings: tuple[ca.SX, ...], time_constant: float,
                      sample_time: float) -> tuple[ca.SX, ...]:
    """(p̂1, p̂2) — or p̂1 alone if one reading is given — from this sample's (checked)
    readings by (L).

    States ``lag_<p>_reading`` (s_{k−1}) and ``lag_<p>_slope`` (the controller's ṗ
    estimate of the last sample, set by :func:`remember_pressure_slopes`); at start-up
    the previous reading is this one and the slope 0, so p̂ = s (a start at rest).

    Parameters
    ----------
    ctx : LawContext
        The step being built (declares the states).
    readings : tuple[ca.SX, ...]
        s_k of p1 (and p2), Pa.
    time_constant, sample_time : float
        τ and Ts, s.

    Returns
    -------
    tuple[ca.SX, ...]
        p̂ of each reading, Pa.
    """
    out = []
    for name, reading in zip(PRESSURE_NAMES, readings):
        previous = ctx.state(f"lag_{name}_reading", "Pa", start=reading)
        slope = ctx.state(f"lag_{name}_slope", "Pa/s", start=0.0)
        ctx.set_next(f"lag_{name}_reading", reading)
        out.append(lag_inverse(reading, previous, slope, time_constant, sample_time))
    return tuple(out)


def remember_pressure_slopes(ctx: LawContext, slopes: tuple[ca.SX, ...]) -> None:
    """Store this sample's ṗ1 (and ṗ2) estimates for the next sample's
    :func:`undo_pressure_lag`.

    Parameters
    ----------
    ctx : LawContext
        The step being built.
    slopes : tuple[ca.SX, ...]
        Nominal rate plus NDO estimate of each compensated chamber, Pa/s.
    """
    for name, slope in zip(PRESSURE_NAMES, slopes):
        ctx.set_next(f"lag_{name}_slope", slope)
