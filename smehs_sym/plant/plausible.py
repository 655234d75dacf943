"""Plausible ranges of the rig parameters and what to do outside them.

A value outside its range is most likely a unit mistake (bar for Pa, mm for m, Hz for
rad/s): it is refused with one line naming the field, value, unit, range and the likely
mistake, unless :func:`allow_unusual` (``--allow-unusual``) lets it pass with a warning.
:mod:`smehs_sym.plant.params` checks every :class:`~smehs_sym.plant.params.RigParameters`
against :data:`PLAUSIBLE_RANGES`; the controller builders use the same machinery for
their gains.
"""

from __future__ import annotations

import contextlib
import contextvars
import math
import re
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from smehs_sym.plant.params import RigParameters


def short_float(value: float) -> str:
    """The shortest text that reads back as ``value`` (1.2e9 rather than 1200000000.0).

    Parameters
    ----------
    value : float
        Any number.

    Returns
    -------
    str
        ``repr(value)``, or its shortest scientific form for very large or small values.
    """
    text = repr(value)
    if "e" not in text and (abs(value) >= 1e5 or 0 < abs(value) < 1e-3):
        text = np.format_float_scientific(value, unique=True, trim="-")
        text = re.sub(r"e\+?(-?)0*(\d)", r"e\1\2", text)
    return text


@dataclass(frozen=True)
class Plausible:
    """The plausible range of a parameter and the likely mistake outside it.

    Attributes
    ----------
    low, high : float
        The range, in the field's SI unit (inclusive).
    below, above : str
        The likely mistake behind a value below ``low`` (above ``high``), e.g.
        ``"did you give bar? (1 bar = 1e5 Pa)"``; empty when there is none.
    mistake : float
        The factor a typical unit mistake multiplies the value by (e.g. 1e-5 for a
        pressure given in bar, 1e3 for a length in mm); 0 when there is none. The
        tests check that the default times this factor is rejected.
    """

    low: float
    high: float
    below: str = ""
    above: str = ""
    mistake: float = 0.0


_BAR = "did you give bar or MPa? (1 bar = 1e5 Pa, 1 MPa = 1e6 Pa)"
_MM = "did you give mm? (1 mm = 1e-3 m)"
_MM_S = "did you give mm/s? (1 mm/s = 1e-3 m/s)"
_LPM = "did you give L/min? (1 L/min = 1.667e-5 m^3/s)"
_LITRE = "did you give L or cm^3? (1 L = 1e-3 m^3)"
_HZ = "did you give Hz? (rad/s = 2*pi*Hz)"
_CONDUCTANCE = "did you give L/(min*bar)? (1 L/(min*bar) = 1.667e-10 m^3/(s*Pa))"
_RATIO = "did you give a percentage? (a ratio, 1)"

PLAUSIBLE_RANGES: dict[str, Plausible] = {
    "piston_diameter": Plausible(5e-3, 1.0, "", _MM, 1e3),
    "rod_diameter": Plausible(5e-3, 1.0, "", _MM, 1e3),
    "stroke": Plausible(5e-3, 10.0, "", _MM, 1e3),
    "moving_mass": Plausible(0.1, 5e4, "", "did you give g or the weight in N? (kg)", 1e3),
    "viscous_friction": Plausible(0.0, 1e6, "", "did you give N*s/m times 1000?"),
    "coulomb_friction": Plausible(0.0, 1e6, "", "did you give mN?"),
    "stribeck_excess": Plausible(0.0, 1e6, "", "did you give mN?"),
    "stribeck_velocity": Plausible(1e-5, 1.0, "", _MM_S, 1e3),
    "friction_smoothing_velocity": Plausible(1e-6, 0.1, "", _MM_S, 1e3),
    "bulk_modulus": Plausible(1e8, 3e9, _BAR, "did you give kPa? (1 GPa = 1e9 Pa)", 1e-5),
    "dead_volume_cap": Plausible(1e-7, 0.1, "", _LITRE, 1e6),
    "dead_volume_rod": Plausible(1e-7, 0.1, "", _LITRE, 1e6),
    "supply_pressure": Plausible(1e5, 1e8, _BAR, "did you give kPa? (Pa)", 1e-5),
    "tank_pressure": Plausible(-1e5, 1e7, _BAR, "a gauge pressure, Pa"),
    "meter_in_rated_flow": Plausible(1e-6, 0.1, "", _LPM, 6e4),
    "meter_out_rated_flow": Plausible(1e-6, 0.1, "", _LPM, 6e4),
    "rated_land_pressure_drop": Plausible(1e5, 1e8, _BAR, "did you give kPa? (Pa)", 1e-5),
    "meter_in_valve_gain": Plausible(1e-3, 1e3, "", "the gain of a normalised command"),
    "meter_out_valve_gain": Plausible(1e-3, 1e3, "", "the gain of a normalised command"),
    "meter_in_valve_natural_frequency": Plausible(2 * math.pi * 20, 2 * math.pi * 2000,
                                                  _HZ, "", 1 / (2 * math.pi)),
    "meter_out_valve_natural_frequency": Plausible(2 * math.pi * 20, 2 * math.pi * 2000,
                                                   _HZ, "", 1 / (2 * math.pi)),
    "meter_in_valve_damping": Plausible(0.05, 5.0, "", _RATIO, 100.0),
    "meter_out_valve_damping": Plausible(0.05, 5.0, "", _RATIO, 100.0),
    "valve_null_pressure_coefficient": Plausible(0.0, 1e-9, "", _CONDUCTANCE, 6e9),
    "cross_port_leakage": Plausible(0.0, 1e-9, "", _CONDUCTANCE),
    "orifice_transition_pressure": Plausible(1e2, 1e7, _BAR, "", 1e-5),
    "cavitation_pressure": Plausible(-1.01325e5, -1e3, "below absolute vacuum "
                                     "(-101325 Pa gauge)", _BAR, 1e-5),
    "air_release_pressure": Plausible(-1e5, 1e7, "below absolute vacuum", ""),
    "cavitated_bulk_modulus_ratio": Plausible(1e-6, 1.0, "", _RATIO),
    "relief_pressure": Plausible(1e5, 1.2e8, _BAR, "did you give kPa? (Pa)", 1e-5),
    "pressure_limit_conductance": Plausible(1e-12, 1e-6, "", _CONDUCTANCE),
    "pressure_limit_width": Plausible(10.0, 1e6, _BAR, "", 1e-5),
    "end_stop_stiffness": Plausible(1e6, 1e11, "did you give N/mm? (1 N/mm = 1e3 N/m)",
                                    "", 1e-3),
    "end_stop_damping": Plausible(0.0, 1e8, "", "did you give N*s/mm times 1e6?"),
    "end_stop_width": Plausible(1e-7, 1e-2, "", _MM, 1e3),
    "spool_stop_frequency_ratio": Plausible(1.0, 1e3, "", ""),
}
"""Plausible range of every :class:`RigParameters` field, SI units, and the likely
mistake outside it. A value outside is rejected (:class:`ValueError`, one line with
field, value, unit, range and mistake) unless :func:`allow_unusual` is active, in which
case it passes with an :class:`UnusualParameterWarning`."""


class UnusualParameterWarning(UserWarning):
    """A parameter outside its plausible range, accepted under :func:`allow_unusual`."""


_ALLOW_UNUSUAL: contextvars.ContextVar[bool] = contextvars.ContextVar(
    "smehs_sym_allow_unusual", default=False)


@contextlib.contextmanager
def allow_unusual(enabled: bool = True) -> Iterator[None]:
    """Accept parameters outside their plausible range (with a warning) inside the block.

    Parameters
    ----------
    enabled : bool
        True to accept them (the command-line option ``--allow-unusual``).

    Yields
    ------
    None
        Within the block, :class:`RigParameters` and the controller gains warn
        (:class:`UnusualParameterWarning`) instead of raising for such values.
    """
    token = _ALLOW_UNUSUAL.set(enabled)
    try:
        yield
    finally:
        _ALLOW_UNUSUAL.reset(token)


def unusual_allowed() -> bool:
    """Whether :func:`allow_unusual` is active.

    Returns
    -------
    bool
        True inside an ``allow_unusual()`` block (or after ``--allow-unusual``).
    """
    return _ALLOW_UNUSUAL.get()


def set_allow_unusual(enabled: bool) -> None:
    """Accept unusual parameters for the rest of the current context (the CLI's
    ``--allow-unusual``; :func:`smehs_sym.cli.common.run_cli` runs each command in a
    context of its own).

    Parameters
    ----------
    enabled : bool
        True to accept them with a warning.
    """
    _ALLOW_UNUSUAL.set(enabled)


def plausibility_message(kind: str, name: str, value: float, unit: str,
                         rule: Plausible) -> str | None:
    """The one-line complaint about ``value`` outside ``rule``, or None if inside.

    Parameters
    ----------
    kind : str
        "parameter" or "gain", the first word of the message.
    name : str
        The field name.
    value : float
        Its value, in ``unit``.
    unit : str
        The SI unit.
    rule : Plausible
        The plausible range.

    Returns
    -------
    str or None
        E.g. ``"parameter 'bulk_modulus' = 12000.0 Pa is outside its plausible range
        1e8 to 3e9 Pa: did you give bar or MPa? ..."``.
    """
    if rule.low <= value <= rule.high:
        return None
    hint = rule.below if value < rule.low else rule.above
    return (f"{kind} {name!r} = {value!r} {unit} is outside its plausible range "
            f"{short_float(rule.low)} to {short_float(rule.high)} {unit}"
            + (f": {hint}" if hint else ""))


def report_implausible(message: str) -> None:
    """Raise ``message`` as ValueError, or warn with it under :func:`allow_unusual`.

    Parameters
    ----------
    message : str
        From :func:`plausibility_message`.

    Raises
    ------
    ValueError
        Unless unusual values are allowed; the message then tells how to allow them.
    """
    if unusual_allowed():
        warnings.warn(message, UnusualParameterWarning, stacklevel=3)
        return
    raise ValueError(message + " (if the value is meant: --allow-unusual, in Python "
                     "`with smehs_sym.allow_unusual():`)")


def check_plausible(rig: RigParameters) -> None:
    """Check every field of ``rig`` against :data:`PLAUSIBLE_RANGES`.

    Parameters
    ----------
    rig : RigParameters
        The parameters.

    Raises
    ------
    ValueError
        For the first field outside its range, unless :func:`allow_unusual` is active
        (then an :class:`UnusualParameterWarning` per such field).
    """
    for name in rig.field_names():
        message = plausibility_message("parameter", name, getattr(rig, name),
                                       rig.unit(name), PLAUSIBLE_RANGES[name])
        if message is not None:
            report_implausible(message)


PRESSURE_SCALE_MARGIN = 1e4
"""A set-point pressure less than this above its floor (but not at it), Pa, is taken for
a unit mistake (2.5 for 2.5 MPa, 25 for 25 bar): refused unless :func:`allow_unusual`."""


def check_pressure_scale(name: str, value: float, floor: float = 0.0,
                         floor_name: str = "tank pressure") -> None:
    """Refuse a pressure that is most likely given in bar or MPa instead of Pa.

    A value within :data:`PRESSURE_SCALE_MARGIN` above ``floor`` (and not at it) is
    reported by :func:`report_implausible`: an error naming the value, its unit and the
    likely mistake, or a warning under :func:`allow_unusual`.

    Parameters
    ----------
    name : str
        What the value is called where the user gave it (``"p2"``, ``"--margin"``).
    value : float
        The pressure (or pressure difference), Pa.
    floor : float
        The lowest sensible value, Pa (the tank pressure for a gauge pressure, 0 for a
        pressure difference); the value itself is allowed.
    floor_name : str
        What ``floor`` is, for the message.

    Raises
    ------
    ValueError
        For a value in (floor, floor + 1e4) Pa, unless unusual values are allowed.
    """
    if 0.0 < value - floor < PRESSURE_SCALE_MARGIN:
        report_implausible(
            f"{name} = {value!r} Pa is within {PRESSURE_SCALE_MARGIN:g} Pa of {floor_name} "
            f"({floor!r} Pa): did you give MPa or bar? (1 MPa = 1e6 Pa, 1 bar = 1e5 Pa)")
