"""Nonlinear disturbance observer (NDO), paper eqs. (26)–(28), discretised for Ts.

For a channel ẋ = f(x, ...) + θ with a known nominal rate f and an unknown slowly
varying θ, the observer of Chen et al. (2000), as printed in eqs. (26)–(28), is::

    θ̂ = σ + η·x
    σ̇ = −η·σ − η·(f + η·x)

so that dθ̂/dt = η·(θ − θ̂): θ̂ is θ through a first-order lag of time constant 1/η.
Here ``x`` is a sampled signal (a measured pressure, or the TD's velocity estimate).

**Discretisation** (``method``), with x_k the signal and f_k the nominal rate at sample k:

* ``"exact"`` (default): the lag solved exactly over the sample, with the sample's mean
  rate of x, (x_k − x_{k−1})/Ts, and the trapezoidal mean of f::

      θ̂_k = e^{−ηTs}·θ̂_{k−1} + (1 − e^{−ηTs})·((x_k − x_{k−1})/Ts − (f_{k−1} + f_k)/2)

  The pole e^{−ηTs} lies in (0, 1) for every ηTs > 0: stable at any Ts. A constant θ
  is recovered without bias for f varying linearly over the sample.
* ``"euler"``: forward Euler of (26)–(28) as printed, with σ eliminated::

      θ̂_k = (1 − ηTs)·θ̂_{k−1} + ηTs·((x_k − x_{k−1})/Ts − f_{k−1})

  Stable iff ``η·Ts < 2``, free of sign-alternating ringing iff ``η·Ts < 1``.
  :func:`validate_ndo` rejects ``η·Ts ≥ 2``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

NDO_METHODS = ("exact", "euler")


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

    Parameters
    ----------
    previous_estimate : casadi.SX
        θ̂_{k−1}, in the unit of ẋ (m/s² for a velocity channel, Pa/s for a pressure).
    previous_measured : casadi.SX
        The signal x_{k−1} (m/s or Pa).
    previous_rate : casadi.SX
        The nominal rate f_{k−1}, in the unit of ẋ.
    measured : casadi.SX
        The signal x_k, in the unit of x.
    nominal_rate : casadi.SX
        The nominal rate f_k, in the unit of ẋ.
    gain : casadi.SX
        The observer gain η, 1/s.
    sample_time : float
        The sample time Ts, s.
    method : str
        ``"exact"`` (default) or ``"euler"``.

    Returns
    -------
    casadi.SX
        θ̂_k, in the unit of ẋ.

    Raises
    ------
    ValueError
        If ``method`` is not one of :data:`NDO_METHODS`.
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


def ndo_pole(gain: float, sample_time: float, method: str = "exact") -> float:
    """The observer's discrete pole for η = ``gain`` at Ts (|pole| < 1 ⇔ stable).

    Parameters
    ----------
    gain : float
        The observer gain η, 1/s.
    sample_time : float
        The sample time Ts, s.
    method : str
        ``"exact"`` (pole e^{−ηTs}) or ``"euler"`` (pole 1 − ηTs).

    Returns
    -------
    float
        The pole, dimensionless.

    Raises
    ------
    ValueError
        If ``method`` is not one of :data:`NDO_METHODS`.
    """
    if method == "exact":
        return float(np.exp(-gain * sample_time))
    if method == "euler":
        return 1.0 - gain * sample_time
    raise ValueError(f"'ndo_method' = {method!r} must be one of {NDO_METHODS}")


def validate_ndo(name: str, gain: float, sample_time: float, method: str) -> None:
    """Raise ValueError if observer gain ``name`` = η is not positive or unstable at Ts.

    Parameters
    ----------
    name : str
        The parameter name of the gain (it appears in the message).
    gain : float
        The observer gain η, 1/s.
    sample_time : float
        The sample time Ts, s.
    method : str
        ``"exact"`` or ``"euler"``.

    Raises
    ------
    ValueError
        If ``method`` is unknown, η is not positive, or (Euler) η·Ts ≥ 2.
    """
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
