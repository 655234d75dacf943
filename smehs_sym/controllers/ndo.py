"""Nonlinear disturbance observer (NDO), paper eqs. (26)–(28), discretised for Ts.

For a channel ẋ = f(x, ...) + θ with a known nominal rate f and an unknown slowly
varying θ, the observer of Chen et al. (2000), as printed in eqs. (26)–(28), is::

    θ̂ = σ + η·x
    σ̇ = −η·σ − η·(f + η·x)

so that dθ̂/dt = η·(θ − θ̂): θ̂ is θ through a first-order lag of time constant 1/η.
Here ``x`` is a sampled signal (a measured pressure, or the TD's velocity estimate).

**Discretisation** (``method``):

* ``"exact"`` (default): the lag is discretised exactly for θ constant over the sample,
  using the increment of x over the sample as its mean rate::

      θ̂_{k+1} = e^{−ηTs}·θ̂_k + (1 − e^{−ηTs})·((x_{k+1} − x_k)/Ts − f_k)

  which in the σ form of (26)–(28) reads, with g = (1 − e^{−ηTs})/Ts::

      θ̂_k = σ_k + g·x_k,   σ_{k+1} = e^{−ηTs}·σ_k − (1 − e^{−ηTs})·(f_k + g·x_k).

  The pole e^{−ηTs} lies in (0, 1) for every ηTs > 0: stable at any Ts. A constant θ
  on a ramp of x is recovered without bias (g → η as Ts → 0, i.e. it is (26)).
* ``"euler"``: forward Euler of (26)–(28) as printed (g = η, pole 1 − ηTs). Stable iff
  ``η·Ts < 2`` and free of sign-alternating ringing iff ``η·Ts < 1``; biased by
  ηTs/2 on a ramp. :func:`validate_ndo` rejects ``η·Ts ≥ 2``.
"""

from __future__ import annotations

import casadi as ca

NDO_METHODS = ("exact", "euler")


def _decay_and_gain(gain: ca.SX, sample_time: float, method: str) -> tuple[ca.SX, ca.SX]:
    if method == "exact":
        decay = ca.exp(-gain * sample_time)
        return decay, (1 - decay) / sample_time
    if method == "euler":
        return 1 - gain * sample_time, gain
    raise ValueError(f"'ndo_method' = {method!r} must be one of {NDO_METHODS}")


def ndo_update(
    previous_estimate: ca.SX, previous_measured: ca.SX, previous_rate: ca.SX,
    measured: ca.SX, nominal_rate: ca.SX, gain: ca.SX, sample_time: float,
    method: str = "exact",
) -> ca.SX:
    """θ̂_k from θ̂_{k−1}, the signal x_{k−1}, x_k and the nominal rates f_{k−1}, f_k.

    ``"exact"``: θ̂_k = e^{−ηTs}·θ̂_{k−1} + (1 − e^{−ηTs})·((x_k − x_{k−1})/Ts − (f_{k−1} + f_k)/2),
    the lag solved exactly with the sample's mean rate (trapezoidal mean of f).
    ``"euler"``: θ̂_k = (1 − ηTs)·θ̂_{k−1} + ηTs·((x_k − x_{k−1})/Ts − f_{k−1}), which is
    forward Euler of eqs. (26)–(28) with σ eliminated (θ̂ = σ + η·x).
    """
    increment = (measured - previous_measured) / sample_time
    if method == "exact":
        decay = ca.exp(-gain * sample_time)
        mean_rate = (previous_rate + nominal_rate) / 2
    elif method == "euler":
        decay = 1 - gain * sample_time
        mean_rate = previous_rate
    else:
        raise ValueError(f"'ndo_method' = {method!r} must be one of {NDO_METHODS}")
    return decay * previous_estimate + (1 - decay) * (increment - mean_rate)


def ndo_step(
    sigma: ca.SX, measured: ca.SX, nominal_rate: ca.SX, gain: ca.SX,
    sample_time: float, method: str = "exact",
) -> tuple[ca.SX, ca.SX]:
    """Estimate θ̂_k and the next internal state σ_{k+1} of one observer channel.

    Parameters
    ----------
    sigma : internal state σ_k.
    measured : the observed signal x_k.
    nominal_rate : f_k, the nominal model's dx/dt at sample k (without θ).
    gain : η, 1/s.
    sample_time : Ts, s.
    method : ``"exact"`` or ``"euler"``.

    Returns
    -------
    (estimate, sigma_next)
    """
    decay, g = _decay_and_gain(gain, sample_time, method)
    estimate = sigma + g * measured
    sigma_next = decay * sigma - (1 - decay) * (nominal_rate + g * measured)
    return estimate, sigma_next


def ndo_sigma_for(
    estimate: ca.SX, measured: ca.SX, gain: ca.SX, sample_time: float, method: str = "exact"
) -> ca.SX:
    """σ that makes the observer output ``estimate`` for the signal value ``measured``."""
    _decay, g = _decay_and_gain(gain, sample_time, method)
    return estimate - g * measured


def ndo_pole(gain: float, sample_time: float, method: str = "exact") -> float:
    """The observer's discrete pole for η = ``gain`` at Ts (|pole| < 1 ⇔ stable)."""
    decay, _g = _decay_and_gain(ca.DM(gain), sample_time, method)
    return float(decay)


def validate_ndo(name: str, gain: float, sample_time: float, method: str) -> None:
    """Raise ValueError if observer gain ``name`` = η is not positive or unstable at Ts."""
    if method not in NDO_METHODS:
        raise ValueError(f"'ndo_method' = {method!r} must be one of {NDO_METHODS}")
    if not gain > 0.0:
        raise ValueError(f"{name!r} = {gain!r} 1/s must be positive")
    if method == "euler" and not gain * sample_time < 2.0:
        raise ValueError(
            f"{name!r} = {gain!r} 1/s makes the Euler-discretised disturbance observer "
            f"unstable at sample_time = {sample_time!r} s: {name}·Ts = "
            f"{gain * sample_time:.6g} must be below 2 (pole 1 − η·Ts = "
            f"{1 - gain * sample_time:.6g}); use ndo_method='exact' or a shorter Ts"
        )
