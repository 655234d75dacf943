"""The ADS gain K_a and the pressure-loop bandwidth: units, conversions, checks.

K_a (Pa·s²/m) is the paper's active-damping gain: extending, p2 = p2_set − K_a·a_L adds
the mass m_a = K_a·A2 to the rod; :func:`added_mass` and :func:`ka_from_added_mass`
convert, :func:`check_ka` refuses a gain that makes the effective mass m + m_a
non-positive, :func:`resolve_ka` picks the default. Retracting forms:
:mod:`smehs_sym.linear.retract`.
"""

from __future__ import annotations

import math

import numpy as np

from smehs_sym.docstrings import fill_from
from smehs_sym.plant.params import RigParameters

KA_UNIT = "Pa*s^2/m"
"""SI unit of the ADS gain K_a (pressure per acceleration; equal to kg/m²)."""


def conversion_docs(area: str, check: str) -> dict[str, str]:
    """The numpydoc bodies of the K_a ↔ added-mass conversions and the K_a check for one
    direction.

    Parameters
    ----------
    area : str
        The area ADS acts on, as the docstrings name it (e.g. ``"annulus area A2"``).
    check : str
        The name of the direction's K_a check, for a cross-reference.

    Returns
    -------
    dict of str to str
        ``{"added_mass": ..., "ka_from_added_mass": ..., "check_ka": ...}``: Parameters,
        Returns (and Raises) of each (:func:`smehs_sym.docstrings.fill_from`).
    """
    symbol = area.split()[-1]
    return {"added_mass": f"""\
Parameters
----------
ka : float
    ADS gain K_a, Pa·s²/m.
rig : RigParameters
    Gives the {area}, m².

Returns
-------
float
    The added mass m_a = K_a·{symbol}, kg.""",
            "ka_from_added_mass": f"""\
Parameters
----------
mass : float
    The added mass m_a, kg.
rig : RigParameters
    Gives the {area}, m².

Returns
-------
float
    K_a = m_a / {symbol}, Pa·s²/m (not validated: see :func:`{check}`).""",
            "check_ka": f"""\
Parameters
----------
ka : float
    ADS gain K_a, Pa·s²/m (negative values are allowed while m + K_a·{symbol} > 0).
rig : RigParameters
    Gives the moving mass m (kg) and the {area} (m²).

Returns
-------
float
    ``ka`` as a float.

Raises
------
ValueError
    Naming ``ka``, its value and unit, and the effective mass it would give."""}


_conversion_docs = fill_from(conversion_docs("annulus area A2", "check_ka"))


def _finite_ka(ka: float) -> float:
    """``ka`` (Pa·s²/m) as a float; ValueError naming it unless a finite real number."""
    if isinstance(ka, bool) or not isinstance(ka, (int, float, np.floating, np.integer)):
        raise ValueError(f"ka = {ka!r} must be a real number in {KA_UNIT}")
    ka = float(ka)
    if not math.isfinite(ka):
        raise ValueError(f"ka = {ka!r} {KA_UNIT} is not finite")
    return ka


@_conversion_docs
def added_mass(ka: float, rig: RigParameters) -> float:
    """Paper's K_a (a mass added to m, eqs. 13–16) for an SI gain ``ka``: m_a = K_a·A2, kg.

    {{added_mass}}
    """
    return float(ka) * rig.annulus_area


@_conversion_docs
def ka_from_added_mass(mass: float, rig: RigParameters) -> float:
    """SI gain K_a = m_a / A2 (Pa·s²/m) for the paper's K_a given as a mass ``mass`` (kg).

    {{ka_from_added_mass}}
    """
    return float(mass) / rig.annulus_area


@_conversion_docs
def check_ka(ka: float, rig: RigParameters) -> float:
    """Validate an ADS gain: finite, and the effective mass m + K_a·A2 positive.

    {{check_ka}}
    """
    return _checked_ka(ka, rig, rig.annulus_area, "A2", "effective mass")


def _checked_ka(ka: float, rig: RigParameters, area: float, area_name: str, what: str
                ) -> float:
    """``ka`` as a float, or ValueError unless finite and m + K_a·area > 0 (``area`` m²,
    the area the ADS pressure acts on: A2 extending, A1 retracting)."""
    ka = _finite_ka(ka)
    m_eff = rig.moving_mass + ka * area
    ka_min = -rig.moving_mass / area
    if m_eff <= 0.0:
        raise ValueError(
            f"ka = {ka!r} {KA_UNIT} makes the {what} m + K_a*{area_name} = {m_eff:.6g} kg "
            f"non-positive (moving_mass = {rig.moving_mass!r} kg, {area_name} = "
            f"{area:.6g} m^2); need ka > {ka_min:.6g} {KA_UNIT}"
        )
    return ka


def resolve_ka(rig: RigParameters, ka: float | None = None,
               added_mass: float | None = None) -> float:
    """The SI ADS gain from exactly one of ``ka`` (Pa·s²/m) or ``added_mass`` (kg).

    Parameters
    ----------
    rig : RigParameters
        Gives the annulus area A2 of m_a = K_a·A2 and the moving mass of the check.
    ka : float, optional
        ADS gain K_a, Pa·s²/m.
    added_mass : float, optional
        The paper's K_a: the mass m_a = K_a·A2 the ideal ADS adds to m, kg.

    Returns
    -------
    float
        K_a in Pa·s²/m, validated by :func:`check_ka`.

    Raises
    ------
    ValueError
        If neither or both are given, or the value fails :func:`check_ka`.
    """
    if (ka is None) == (added_mass is None):
        raise ValueError(
            "give the ADS gain as exactly one of ka= (Pa*s^2/m) or added_mass= (kg): "
            f"got ka={ka!r}, added_mass={added_mass!r}")
    if added_mass is not None:
        if isinstance(added_mass, bool) or not isinstance(
                added_mass, (int, float, np.floating, np.integer)):
            raise ValueError(f"added_mass = {added_mass!r} must be a real number in kg")
        ka = ka_from_added_mass(added_mass, rig)
    return check_ka(ka, rig)


def check_bandwidth(bandwidth: float) -> float:
    """Validate a pressure-loop bandwidth ω_p (rad/s): positive and finite.

    Parameters
    ----------
    bandwidth : float
        Closed-loop bandwidth ω_p of the p2 regulator, rad/s.

    Returns
    -------
    float
        ``bandwidth`` as a float.

    Raises
    ------
    ValueError
        Not a real number, or not positive and finite (naming ``pressure_bandwidth``).
    """
    if isinstance(bandwidth, bool) or not isinstance(
        bandwidth, (int, float, np.floating, np.integer)
    ):
        raise ValueError(f"pressure_bandwidth = {bandwidth!r} must be a real number in rad/s")
    bandwidth = float(bandwidth)
    if not (math.isfinite(bandwidth) and bandwidth > 0.0):
        raise ValueError(f"pressure_bandwidth = {bandwidth!r} rad/s must be positive and finite")
    return bandwidth


# --- Symbolic Jacobian Functions (built once per process) ----------------------------
