"""Tracking differentiator (TD), paper eq. (29), discretised for a sample time Ts.

Continuous form, with e = x1 − v (v the input signal)::

    ẋ1 = x2
    ẋ2 = −R·fal(e) − r·x2,   R = r² ("r2" scaling, default) or R = r ("r", as printed)

The paper prints the second line without the derivative on x2 (a typesetting slip) and
with the first term scaled by r; the literature uses both r and r². In the linear zone
the TD is the filter R/(s² + r·s + R). With the paper's r = 40 1/s:

* ``"r"``  (printed): s² + 40 s + 40 has poles at −1.03 and −38.97 1/s. The slow pole
  makes x1 lag the signal by about one second, so x2 is not the derivative of anything
  the loop (k1 = 55 1/s) cares about.
* ``"r2"`` (default): s² + 40 s + 1600, ω = 40 rad/s, ζ = 0.5: a 40 rad/s differentiator,
  dimensionally consistent (r is a frequency in both terms).

``fal`` is the power law with a linear zone near zero error, normalised to unit slope
there so that r alone sets the small-signal dynamics::

    fal(e) = e                              for |e| ≤ δ
    fal(e) = sign(e)·δ·(|e|/δ)^α            for |e| > δ     (continuous at |e| = δ)

δ is in the unit of the signal; this removes the unit dependence of |e|^α (the same α
acts on metres and on pascals) and the unbounded slope of |e|^α at e = 0 for α < 1.

**Discretisation.** The input is held over the sample (zero-order hold) and the TD is
integrated with N substeps of semi-implicit Euler (x2 first, then x1 with the new x2).
For the linear zone the step matrix has det = 1 − h·r and trace = 2 − h²R − h·r
(h = Ts/N); by the Jury test it is stable iff ``h·r < 2`` and ``h²·R + 2·h·r < 4``, i.e.
``h·r < √5 − 1 ≈ 1.236`` for the r² scaling. Outside the linear zone fal has slope below
one, so the linear zone is the binding case. :func:`validate_td` checks this bound.
"""

from __future__ import annotations

import math

import casadi as ca

from smehs_sym.controllers.shared_docs import shared_docs

TD_SCALINGS = ("r2", "r")


def fal(error: ca.SX, exponent: ca.SX, linear_zone: ca.SX) -> ca.SX:
    """Power law sign(e)·δ·(|e|/δ)^α with a unit-slope linear zone |e| ≤ δ.

    Parameters
    ----------
    error : casadi.SX
        The tracking error e = x1 − v, in the unit of the signal (m or Pa).
    exponent : casadi.SX
        The power α, dimensionless, in (0, 1].
    linear_zone : casadi.SX
        The half-width δ of the linear zone, in the unit of the signal.

    Returns
    -------
    casadi.SX
        fal(e), in the unit of the signal: e inside the zone, the power law outside.
    """
    zone = ca.fmax(linear_zone, 1e-30)  # δ > 0 (validated); guarded for any pc
    ratio = ca.fmax(ca.fabs(error), zone) / zone  # ≥ 1, no 0^α; 1 inside the zone
    # sign(e)·δ·ratio^α = e·ratio^(α−1) outside the zone, and 1^(α−1) = 1 exactly inside
    # it: one branch-free expression (no sign, no select) for both cases
    return error * ratio**(exponent - 1.0)


def td_stiffness(speed: ca.SX | float, scaling: str) -> ca.SX | float:
    """R in ẋ2 = −R·fal(e) − r·x2: r² for ``"r2"``, r for ``"r"``.

    Parameters
    ----------
    speed : casadi.SX or float
        The TD speed r, 1/s.
    scaling : str
        ``"r2"`` (R = r², default of the controllers) or ``"r"`` (R = r, as printed).

    Returns
    -------
    casadi.SX or float
        R, 1/s² for ``"r2"`` (1/s for ``"r"``).

    Raises
    ------
    ValueError
        If ``scaling`` is not one of :data:`TD_SCALINGS`.
    """
    if scaling == "r2":
        return speed**2
    if scaling == "r":
        return speed
    raise ValueError(f"'td_scaling' = {scaling!r} must be one of {TD_SCALINGS}")


@shared_docs
def td_step(
    position: ca.SX,
    rate: ca.SX,
    signal: ca.SX,
    speed: ca.SX,
    exponent: ca.SX,
    linear_zone: ca.SX,
    sample_time: float,
    substeps: int,
    scaling: str = "r2",
) -> tuple[ca.SX, ca.SX]:
    """Advance the TD state (x1, x2) over one sample with the input held at ``signal``.

    Parameters
    ----------
    {{td state}}
    sample_time : float
        The controller sample time Ts, s.
    substeps : int
        The number N of semi-implicit Euler substeps per sample (h = Ts/N).
    scaling : str
        ``"r2"`` or ``"r"``, see :func:`td_stiffness`.

    Returns
    -------
    (x1, x2) : tuple of casadi.SX
        The state at the next sample; x1 tracks the signal (its unit), x2 its derivative
        (the signal's unit per second).
    """
    h = sample_time / substeps
    stiffness = td_stiffness(speed, scaling)
    x1, x2 = position, rate
    for _ in range(substeps):
        x2 = x2 + h * (-stiffness * fal(x1 - signal, exponent, linear_zone) - speed * x2)
        x1 = x1 + h * x2
    return x1, x2


@shared_docs
def td_acceleration(
    position: ca.SX, rate: ca.SX, signal: ca.SX, speed: ca.SX, exponent: ca.SX,
    linear_zone: ca.SX, scaling: str = "r2",
) -> ca.SX:
    """ẋ2 of the continuous TD at (x1, x2) for the input ``signal``.

    Its estimate of the signal's second derivative, −R·fal(x1 − v) − r·x2.

    Parameters
    ----------
    {{td state}}
    scaling : str
        ``"r2"`` or ``"r"``, see :func:`td_stiffness`.

    Returns
    -------
    casadi.SX
        ẋ2, the signal's unit per second squared.
    """
    stiffness = td_stiffness(speed, scaling)
    return -stiffness * fal(position - signal, exponent, linear_zone) - speed * rate


@shared_docs
def td_stability_margin(speed: float, sample_time: float, substeps: int, scaling: str) -> float:
    """``4 − (h²R + 2hr)`` with h = Ts/N; the discrete TD is stable iff this is > 0 and h·r < 2.

    Parameters
    ----------
    speed : float
        The TD speed r, 1/s.
    {{td grid}}

    Returns
    -------
    float
        The margin, dimensionless (positive: inside the Jury bound).
    """
    h = sample_time / substeps
    stiffness = float(td_stiffness(speed, scaling))
    return 4.0 - (h * h * stiffness + 2.0 * h * speed)


@shared_docs
def td_speed_limit(sample_time: float, substeps: int, scaling: str) -> float:
    """Largest stable r (1/s) of the discretised TD for Ts and N substeps.

    Parameters
    ----------
    {{td grid}}

    Returns
    -------
    float
        The supremum of the stable speeds r, 1/s (stable for r strictly below it).

    Raises
    ------
    ValueError
        If ``scaling`` is not one of :data:`TD_SCALINGS`.
    """
    h = sample_time / substeps
    if scaling == "r2":
        return (math.sqrt(5.0) - 1.0) / h  # (hr)² + 2hr < 4
    if scaling == "r":
        # h²r + 2hr < 4 and hr < 2
        return min(4.0 / (h * h + 2.0 * h), 2.0 / h)
    raise ValueError(f"'td_scaling' = {scaling!r} must be one of {TD_SCALINGS}")


def validate_td_exponent(exponent: float) -> None:
    """Raise ValueError unless the TD power α of fal lies in (0, 1].

    Parameters
    ----------
    exponent : float
        α, 1 (the ``td_exponent`` of a gains dataclass).

    Raises
    ------
    ValueError
        Naming ``td_exponent`` and its value, if α is outside (0, 1].
    """
    if not 0.0 < exponent <= 1.0:
        raise ValueError(f"'td_exponent' = {exponent!r} (1) must lie in (0, 1]")


def validate_td(
    name: str, speed: float, exponent: float, sample_time: float, substeps: int,
    scaling: str,
) -> None:
    """Raise ValueError if the TD ``name`` is ill-posed or unstable at Ts.

    Parameters
    ----------
    name : str
        The parameter name of the TD speed (it appears in the message).
    speed : float
        The TD speed r, 1/s.
    exponent : float
        The power α of :func:`fal`, dimensionless.
    sample_time : float
        The controller sample time Ts, s.
    substeps : int
        The number N of substeps per sample.
    scaling : str
        ``"r2"`` or ``"r"``, see :func:`td_stiffness`.

    Raises
    ------
    ValueError
        If ``scaling`` is unknown, ``substeps`` is not a positive integer, r is not
        positive, α lies outside (0, 1], or r is not below :func:`td_speed_limit`.
    """
    if scaling not in TD_SCALINGS:
        raise ValueError(f"'td_scaling' = {scaling!r} must be one of {TD_SCALINGS}")
    if not (isinstance(substeps, int) and substeps >= 1):
        raise ValueError(f"'td_substeps' = {substeps!r} must be a positive integer")
    if not speed > 0.0:
        raise ValueError(f"{name!r} = {speed!r} 1/s must be positive")
    validate_td_exponent(exponent)
    limit = td_speed_limit(sample_time, substeps, scaling)
    if not speed < limit:
        raise ValueError(
            f"{name!r} = {speed!r} 1/s makes the tracking differentiator unstable at "
            f"sample_time = {sample_time!r} s with {substeps} substeps ({scaling} "
            f"scaling): the semi-implicit Euler TD needs r < {limit:.6g} 1/s"
        )
