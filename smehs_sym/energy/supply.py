"""Supply models: what the pump takes from its drive while the valves draw q_supply.

The closed loop is simulated with the supply at a fixed pressure p_s (the rig's
``supply_pressure``). A supply model is a post-processing of that run: it says at which
pressure and with which flow a pump delivers what the valves draw, and what its drive
pays for it. Two models, frozen dataclasses of documented parameters:

* :class:`ConstantPressureSupply` — a fixed-displacement pump delivering ``pump_flow``
  at p_s, the excess over the valves' draw going over its relief valve: the input power
  (p_s − p_0)·Q_pump/η is constant, whatever the valves do. Raising the meter-out
  pressure only moves loss between the metering edges (and the pump's relief).
* :class:`LoadSensingSupply` — a variable pump whose pressure follows the highest
  chamber pressure fed from it plus a margin: p_pump = min(p_s, max_i p_i + Δp_LS),
  the maximum over the chambers whose valve has its supply land open (x_v,i > 0), and
  p_0 + Δp_LS (stand-by) when none has; it delivers exactly the valves' draw q_supply.
  The input power (p_pump − p_0)·q_supply/η rises when a higher p2 raises the fed
  chamber's pressure: while extending by about q_out·Δp_out/η.

**What the fixed p_s of the run means under load sensing.** The accounting keeps the
run's flows and trajectory and changes only the pressure at which the pump delivers
them, as if a pressure compensator ahead of each supply land took the difference
p_s − p_pump: the land's loss falls by (p_s − p_pump)·q, the rest of the account is
unchanged. The valves' null-leakage paths from supply are kept at the run's flows
(computed at p_s) although a chamber whose supply land is closed may sit above
p_pump; the part of q_supply they carry is the error of that assumption.

Each model is also the symbolic integrand of the energy account
(:meth:`pump_power`): its numeric parameters are an input vector ``theta`` of the
integration Function, so one built (and compiled) Function serves every parameter set.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import casadi as ca

from smehs_sym.docstrings import fill_from
from smehs_sym.plant.model import STATES, SymbolicParameters
from smehs_sym.plant.params import RigParameters

DEFAULT_EFFICIENCY = 0.9
"""Overall pump efficiency η (hydraulic output / drive input), 1."""
DEFAULT_MARGIN = 2.0e6
"""Load-sensing margin Δp_LS, Pa (20 bar)."""


_DOCS = {"efficiency": """\
efficiency : float
    Overall pump efficiency η, 1.""",
         "Parameters: rig": """\
Parameters
----------
rig : RigParameters""",
         "P": """\
P : SymbolicParameters
    The rig's parameters (p_s and p_0, Pa).""",
         "returns power": """\
Returns
-------
power : ca.SX
    Hydraulic output of the pump, W."""}
"""Docstring pieces both supply models share (:func:`smehs_sym.docstrings.fill_from`)."""
_supply_docs = fill_from(_DOCS)


def _field(default: float | None, unit: str, source: str):
    return field(default=default, metadata={"unit": unit, "source": source})


def _efficiency_field():
    """The ``efficiency`` field of every supply (η, 1; a new Field per class)."""
    return _field(DEFAULT_EFFICIENCY, "1", "assumption: axial-piston pump near its rated "
                  "point (data sheets: 0.85-0.92)")


def _check_efficiency(owner: str, value: float) -> None:
    """Raise ValueError unless the pump efficiency ``value`` lies in (0, 1]."""
    _check(owner, "efficiency", value, "1", high=1.0, high_inclusive=True)


def _check(owner: str, name: str, value: float, unit: str, *, low: float = 0.0,
           high: float = math.inf, high_inclusive: bool = False) -> None:
    ok = (isinstance(value, (int, float)) and not isinstance(value, bool)
          and math.isfinite(value) and value > low
          and (value <= high if high_inclusive else value < high))
    if not ok:
        upper = f"{'<=' if high_inclusive else '<'} {high:g}" if math.isfinite(high) else ""
        raise ValueError(f"{owner}: {name} = {value!r} {unit} must be a finite number "
                         f"> {low:g}{' and ' + upper if upper else ''}")


@_supply_docs
@dataclass(frozen=True)
class ConstantPressureSupply:
    """Fixed-displacement pump at p_s with a relief valve (constant input power).

    Attributes
    ----------
    pump_flow : float or None
        Pump delivery Q_pump, m³/s; None: the rig's meter-in rated flow (63 L/min on the
        paper rig), i.e. a pump sized to the meter-in valve.
    {{efficiency}}
    """

    pump_flow: float | None = _field(
        None, "m^3/s", "assumption: sized to the meter-in valve's rated flow (paper Table 1)")
    efficiency: float = _efficiency_field()

    name = "constant"
    theta_names = ("pump_flow",)

    @_supply_docs
    def validate(self, rig: RigParameters) -> None:
        """Raise ValueError naming the field, value and unit of a bad parameter.

        {{Parameters: rig}}
            The rig the supply feeds (unused: the pump flow and efficiency are checked
            on their own).

        Raises
        ------
        ValueError
            ``pump_flow`` given and not a positive finite number (m³/s), or
            ``efficiency`` outside (0, 1].
        """
        if self.pump_flow is not None:
            _check("constant-pressure supply", "pump_flow", self.pump_flow, "m^3/s")
        _check_efficiency("constant-pressure supply", self.efficiency)

    def resolved_flow(self, rig: RigParameters) -> float:
        """Q_pump on ``rig``, m³/s.

        Parameters
        ----------
        rig : RigParameters
            The rig; its meter-in rated flow is the default pump flow.

        Returns
        -------
        float
            ``pump_flow``, or the rig's ``meter_in_rated_flow`` when it is None, m³/s.
        """
        return rig.meter_in_rated_flow if self.pump_flow is None else float(self.pump_flow)

    @_supply_docs
    def theta(self, rig: RigParameters) -> tuple[float, ...]:
        """The numeric parameters of :meth:`pump_power`.

        {{Parameters: rig}}
            The rig (resolves a default pump flow).

        Returns
        -------
        tuple of float
            ``(Q_pump,)``, m³/s (the order of :attr:`theta_names`).
        """
        return (self.resolved_flow(rig),)

    @staticmethod
    @_supply_docs
    def pump_power(x: ca.SX, q_supply: ca.SX, P: SymbolicParameters, theta: ca.SX
                   ) -> tuple[ca.SX, ca.SX]:
        """``(pump hydraulic output (p_s − p_0)·Q_pump in W, pump pressure in Pa)``.

        Parameters
        ----------
        x : ca.SX
            The plant state (unused: a fixed pump does not depend on it).
        q_supply : ca.SX
            Flow the valves draw from supply, m³/s (unused: the pump delivers Q_pump
            whatever they draw, the excess over relief).
        {{P}}
        theta : ca.SX
            ``(Q_pump,)``, m³/s (:meth:`theta`).

        {{returns power}}
        pressure : ca.SX
            Pump pressure p_s, Pa (gauge).
        """
        return (P.supply_pressure - P.tank_pressure) * theta[0], P.supply_pressure

    @_supply_docs
    def describe(self, rig: RigParameters) -> str:
        """One line: the model and its parameters.

        {{Parameters: rig}}
            The rig (its p_s and the default pump flow).

        Returns
        -------
        str
            E.g. ``constant pressure: fixed pump 63 L/min at p_s = ... bar with relief,
            efficiency 0.9``.
        """
        return (f"constant pressure: fixed pump {self.resolved_flow(rig) * 6e4:.4g} L/min at "
                f"p_s = {rig.supply_pressure / 1e5:.4g} bar with relief, efficiency "
                f"{self.efficiency:g}")


@_supply_docs
@dataclass(frozen=True)
class LoadSensingSupply:
    """Load-sensing pump: highest fed chamber pressure + margin, flow on demand.

    Attributes
    ----------
    margin : float
        Load-sensing margin Δp_LS, Pa; also the stand-by pressure above p_0.
    {{efficiency}}
    """

    margin: float = _field(
        DEFAULT_MARGIN, "Pa", "assumption: typical LS pump setting 14-25 bar; 20 bar used")
    efficiency: float = _efficiency_field()

    name = "load-sensing"
    theta_names = ("margin",)

    @_supply_docs
    def validate(self, rig: RigParameters) -> None:
        """Raise ValueError naming the field, value and unit of a bad parameter.

        {{Parameters: rig}}
            The rig the supply feeds: the margin must lie below its p_s − p_0.

        Raises
        ------
        ValueError
            ``margin`` not in (0, p_s − p_0) Pa, or ``efficiency`` outside (0, 1].
        """
        span = rig.supply_pressure - rig.tank_pressure
        _check("load-sensing supply", "margin", self.margin, "Pa", high=span)
        _check_efficiency("load-sensing supply", self.efficiency)

    @_supply_docs
    def theta(self, rig: RigParameters) -> tuple[float, ...]:
        """The numeric parameters of :meth:`pump_power`.

        {{Parameters: rig}}
            The rig (unused: the margin does not depend on it).

        Returns
        -------
        tuple of float
            ``(Δp_LS,)``, Pa (the order of :attr:`theta_names`).
        """
        return (float(self.margin),)

    @staticmethod
    @_supply_docs
    def pump_power(x: ca.SX, q_supply: ca.SX, P: SymbolicParameters, theta: ca.SX
                   ) -> tuple[ca.SX, ca.SX]:
        """``(pump hydraulic output (p_pump − p_0)·q_supply in W, p_pump in Pa)``.

        Parameters
        ----------
        x : ca.SX
            The plant state (8): the spool positions say which chambers are fed, their
            pressures p1, p2 (Pa) what the pump senses.
        q_supply : ca.SX
            Flow the valves draw from supply, m³/s (the pump delivers exactly this).
        {{P}}
        theta : ca.SX
            ``(Δp_LS,)``, Pa (:meth:`theta`).

        {{returns power}}
        pressure : ca.SX
            Pump pressure min(p_s, highest fed chamber pressure + Δp_LS), Pa (gauge).
        """
        p0 = P.tank_pressure
        fed = [ca.if_else(x[STATES.index(f"x_v{i}")] > 0, x[STATES.index(f"p{i}")], p0)
               for i in (1, 2)]
        sensed = ca.fmax(ca.fmax(fed[0], fed[1]), p0)
        p_pump = ca.fmin(P.supply_pressure, sensed + theta[0])
        return (p_pump - p0) * q_supply, p_pump

    @_supply_docs
    def describe(self, rig: RigParameters) -> str:
        """One line: the model and its parameters.

        {{Parameters: rig}}
            The rig (unused: the description holds only the model's own parameters).

        Returns
        -------
        str
            E.g. ``load sensing: p_pump = min(p_s, highest fed chamber + 20 bar), flow
            on demand, efficiency 0.9``.
        """
        return (f"load sensing: p_pump = min(p_s, highest fed chamber + "
                f"{self.margin / 1e5:.4g} bar), flow on demand, efficiency "
                f"{self.efficiency:g}")


Supply = ConstantPressureSupply | LoadSensingSupply

SUPPLY_TYPES: dict[str, type] = {"constant": ConstantPressureSupply,
                                 "load-sensing": LoadSensingSupply}
"""Supply models by name (the ``--supply`` choices)."""

DEFAULT_SUPPLIES: tuple[Supply, ...] = (ConstantPressureSupply(), LoadSensingSupply())
"""The supplies every account is computed for by default."""


def parameter_table(supply: Supply, rig: RigParameters) -> tuple[tuple[str, object, str,
                                                                      str], ...]:
    """``(field, value, unit, source)`` of a supply's parameters (None resolved).

    Parameters
    ----------
    supply : ConstantPressureSupply or LoadSensingSupply
        The supply model.
    rig : RigParameters
        The rig that resolves a default (None) pump flow.

    Returns
    -------
    tuple of (str, object, str, str)
        Per dataclass field: its name, value (in the unit), SI unit and where the value
        comes from.
    """
    rows = []
    for f in fields(supply):
        value = getattr(supply, f.name)
        if f.name == "pump_flow" and value is None:
            value = supply.resolved_flow(rig)
        rows.append((f.name, value, f.metadata["unit"], f.metadata["source"]))
    return tuple(rows)
