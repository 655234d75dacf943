"""Assembly of a :class:`DiscreteController` from named symbolic pieces.

A controller is written as plain CasADi SX algebra on named symbols: parameters
(entries of ``pc``), controller states (entries of ``xc``), measurements ``y`` and
references ``r``. :class:`ControllerBuilder` hands out those symbols, collects for every
state its next value and its value at start-up, and turns the lot into the ``step``
and ``init`` Functions of the :mod:`smehs_sym.controllers.base` contract.

Only SX operations are used, so the Functions are C-exportable as they stand.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields

import casadi as ca
import numpy as np

from smehs_sym.controllers.base import DiscreteController
from smehs_sym.controllers.nominal import finite_state_guard
from smehs_sym.controllers.shared_docs import shared_docs
from smehs_sym.plant.model import OUTPUTS
from smehs_sym.plant.params import (
    Plausible,
    RigParameters,
    plausibility_message,
    report_implausible,
)

_MM = "did you give mm? (1 mm = 1e-3 m)"
GAIN_RANGES: dict[str, Plausible] = {
    "1/s": Plausible(0.0, 1e5, "", "did you give it per ms or in rad/ms?"),
    "1/s^2": Plausible(0.0, 1e8, "", ""),
    "1": Plausible(0.0, 100.0, "", "did you give a percentage? (a ratio, 1)"),
    "Pa^2*s^2/m^2": Plausible(0.0, 1e6, "", ""),
    "1/Pa^2": Plausible(0.0, 1e3, "", ""),
    "m/s": Plausible(0.0, 1.0, "", "did you give mm/s? (1 mm/s = 1e-3 m/s)"),
    "m/s^2": Plausible(0.0, 1e4, "", ""),
    "m/s^3": Plausible(0.0, 1e7, "", ""),
    "s": Plausible(0.0, 10.0, "", "did you give ms? (1 ms = 1e-3 s)"),
    "m": Plausible(0.0, 0.1, "", _MM),
    "Pa": Plausible(1e3, 5e7, "did you give bar or MPa? (1 bar = 1e5 Pa, 1 MPa = 1e6 Pa)",
                    "did you give kPa? (Pa)"),
    "samples": Plausible(1.0, 1e6, "", ""),
}
"""Plausible range of a controller gain by its unit (a field may give its own with
``gain_field(..., plausible=...)``); outside it a gain is rejected naming field, value,
unit and likely mistake, unless :func:`smehs_sym.plant.params.allow_unusual` is active."""


def gain_field(default: float, unit: str, doc: str,
               plausible: Plausible | None = None) -> float:
    """Declare a gain of a frozen gains dataclass with its unit, meaning and plausible
    range.

    Parameters
    ----------
    default : float
        The default value, in ``unit``.
    unit : str
        The SI unit (a key of :data:`GAIN_RANGES` unless ``plausible`` is given).
    doc : str
        What the gain does.
    plausible : Plausible, optional
        Its plausible range (default: :data:`GAIN_RANGES` of its unit).

    Returns
    -------
    float
        A dataclass ``field`` carrying the metadata (typed as the value it defaults to).
    """
    rule = plausible if plausible is not None else GAIN_RANGES[unit]
    return field(default=default, metadata={"unit": unit, "doc": doc, "plausible": rule})


def _rig_doc(name: str) -> str:
    """What rig parameter ``name`` is, for the controller's model, from its metadata;
    numerical regularisations are marked as such (not a rig property to tune)."""
    source = RigParameters.source(name)
    meaning = RigParameters.meaning(name)
    if source.startswith("numerical"):
        return f"model numerics (keep the default): {meaning}"
    return f"controller's rig model: {meaning}"


def short_repr(gains: object) -> str:
    """``Name(field=value, ...)`` of a gains dataclass, naming only the fields that
    differ from their defaults (``BstdndoGains()`` for the defaults).

    Parameters
    ----------
    gains : object
        An instance of a dataclass whose fields have defaults.

    Returns
    -------
    str
        Text that evaluates back to an equal instance.
    """
    changed = [f"{f.name}={getattr(gains, f.name)!r}" for f in fields(gains)
               if getattr(gains, f.name) != f.default]
    return f"{type(gains).__name__}({', '.join(changed)})"


def with_attributes_section(cls: type) -> type:
    """Append a numpydoc ``Attributes`` section, made from the ``gain_field`` metadata
    (unit, meaning, default) of every field, to a gains dataclass's docstring.

    Parameters
    ----------
    cls : type
        A dataclass whose fields were declared with :func:`gain_field`.

    Returns
    -------
    type
        ``cls`` itself, its ``__doc__`` extended.
    """
    lines = ["", "Attributes", "----------"]
    for f in fields(cls):
        lines.append(f"{f.name} : float")
        lines.append(f"    {f.metadata.get('doc', '')}, {f.metadata.get('unit', '1')}; "
                     f"default {f.default!r}.")
    cls.__doc__ = inspect.cleandoc(cls.__doc__ or cls.__name__) + "\n" + "\n".join(lines)
    return cls


def gain_entries(gains: object) -> list[tuple[str, float, str]]:
    """``(name, value, unit)`` for every field of a gains dataclass, in field order.

    Parameters
    ----------
    gains : object
        A gains dataclass declared with :func:`gain_field`.

    Returns
    -------
    list of (str, float, str)
        Field name, its value (in its unit) and its unit (``"1"`` when the field gives none).
    """
    return [(f.name, float(getattr(gains, f.name)), f.metadata.get("unit", "1"))
            for f in fields(gains)]


@shared_docs
def check_finite_fields(gains: object) -> None:
    """Raise ValueError for a gain that is not a finite real number.

    Then checks every gain against its plausible range (:func:`check_plausible_gains`).

    {{Parameters: gains -> raises}}
        For the first gain that is not a real number (a bool counts as none) or not
        finite, naming field, value and unit; or one outside its plausible range.
    """
    for name, _value, unit in gain_entries(gains):
        value = getattr(gains, name)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"gain {name!r} must be a real number in {unit}, got {value!r}")
        if not math.isfinite(value):
            raise ValueError(f"gain {name!r} = {value!r} {unit} is not finite")
    check_plausible_gains(gains)


@shared_docs
def check_plausible_gains(gains: object) -> None:
    """Check every gain against its plausible range (``gain_field`` metadata).

    {{Parameters: gains -> raises}}
        For the first gain outside its range, naming field, value, unit and the likely
        mistake (a warning instead under ``allow_unusual``).
    """
    for f in fields(gains):
        rule = f.metadata.get("plausible")
        if rule is None:
            continue
        value = float(getattr(gains, f.name))
        if value <= 0.0:
            continue  # signs: left to the gains' own checks ("must be positive")
        message = plausibility_message("gain", f.name, value, f.metadata["unit"], rule)
        if message is not None:
            report_implausible(message)


@shared_docs
def require_positive(name: str, value: float, unit: str) -> None:
    """Raise ValueError naming field, value and unit unless ``value > 0``.

    {{Parameters: name, value, unit -> raises}}
        If ``value`` is not greater than zero (nan included).
    """
    if not value > 0.0:
        raise ValueError(f"{name!r} = {value!r} {unit} must be positive")


@shared_docs
def require_non_negative(name: str, value: float, unit: str) -> None:
    """Raise ValueError naming field, value and unit unless ``value >= 0``.

    {{Parameters: name, value, unit -> raises}}
        If ``value`` is negative (or nan).
    """
    if not value >= 0.0:
        raise ValueError(f"{name!r} = {value!r} {unit} must not be negative")


def validate_sample_time(sample_time: float) -> float:
    """Return Ts as float; raise ValueError if it is not a positive finite number.

    Parameters
    ----------
    sample_time : float
        The controller sample time Ts, s.

    Returns
    -------
    float
        Ts, s.

    Raises
    ------
    ValueError
        If Ts is not a real number (a bool counts as none), not finite or not positive.
    """
    if isinstance(sample_time, bool) or not isinstance(sample_time, (int, float)):
        raise ValueError(f"'sample_time' must be a real number in s, got {sample_time!r}")
    if not (math.isfinite(sample_time) and sample_time > 0.0):
        raise ValueError(f"'sample_time' = {sample_time!r} s must be positive and finite")
    return float(sample_time)


@dataclass
class _State:
    name: str
    unit: str
    symbol: ca.SX
    next: ca.SX | None = None
    start: ca.SX | None = None


class LawContext:
    """What a control law sees: symbols of y, r, pc and its own states.

    The same law is run twice: in ``"step"`` mode states are symbols and the law sets
    their next values; in ``"start"`` mode reading a state gives its start-up value
    (an expression of y0, r0, pc) and next values are ignored. This way the start-up
    state (TD states at the signals they track, observers at the rest estimate) comes
    from the very same algebra as the step, not from a second transcription.
    """

    def __init__(self, builder: ControllerBuilder, mode: str) -> None:
        if mode not in ("step", "start"):
            raise ValueError(f"unknown mode {mode!r}")
        self._b = builder
        self.mode = mode
        self.y = builder.y
        self.r = builder.r

    def state(self, name: str, unit: str, start: ca.SX | float) -> ca.SX:
        """A scalar controller state: its symbol (step) or its start value (start).

        Parameters
        ----------
        name : str
            The state's name (unique within the controller).
        unit : str
            Its SI unit.
        start : ca.SX or float
            Its value at start-up, an expression of y0, r0 and pc (in ``unit``).

        Returns
        -------
        ca.SX
            A new symbol in step mode; ``start`` as SX in start mode.

        Raises
        ------
        ValueError
            In step mode for a duplicate name; in start mode for a state the step did not
            declare.
        """
        if self.mode == "step":
            if any(s.name == name for s in self._b._states):
                raise ValueError(f"duplicate controller state {name!r}")
            sym = ca.SX.sym(name)
            self._b._states.append(_State(name, unit, sym))
            return sym
        entry = self._b._find(name)
        entry.start = ca.SX(start)
        return entry.start

    def set_next(self, name: str, value: ca.SX) -> None:
        """The value of state ``name`` at the next sample (step mode only).

        Parameters
        ----------
        name : str
            A state declared with :meth:`state`.
        value : ca.SX
            Its next value, in the state's unit.

        Raises
        ------
        ValueError
            In step mode, for a state that was not declared.
        """
        if self.mode == "step":
            self._b._find(name).next = value


class ControllerBuilder:
    """Collects named symbols and expressions and builds the controller Functions.

    Parameters
    ----------
    name : str
        Controller name (a C identifier).
    reference_names : tuple[str, ...]
        Names of the reference entries ``r``.
    """

    def __init__(self, name: str, reference_names: tuple[str, ...]) -> None:
        self.name = name
        self.reference_names = tuple(reference_names)
        self.y = ca.SX.sym("y", len(OUTPUTS))
        self.r = ca.SX.sym("r", len(self.reference_names))
        self._params: list[tuple[str, float, str, ca.SX, str]] = []
        self._states: list[_State] = []

    def _find(self, name: str) -> _State:
        for s in self._states:
            if s.name == name:
                return s
        raise ValueError(f"unknown controller state {name!r}")

    # --- parameters -----------------------------------------------------------------
    def parameter(self, name: str, value: float, unit: str, doc: str = "") -> ca.SX:
        """A new scalar entry of ``pc`` with its numeric default, unit and meaning.

        Parameters
        ----------
        name : str
            The entry's name (unique within the controller).
        value : float
            Its default, in ``unit``.
        unit : str
            Its SI unit.
        doc : str
            What it is (default empty).

        Returns
        -------
        ca.SX
            The entry's symbol.

        Raises
        ------
        ValueError
            For a duplicate name.
        """
        if any(p[0] == name for p in self._params):
            raise ValueError(f"duplicate parameter {name!r}")
        sym = ca.SX.sym(name)
        self._params.append((name, float(value), unit, sym, doc))
        return sym

    def gains(self, gains: object, prefix: str = "") -> dict[str, ca.SX]:
        """Entries of ``pc`` for every field of a gains dataclass, by field name.

        Parameters
        ----------
        gains : object
            A gains dataclass declared with :func:`gain_field` (its values become the defaults).
        prefix : str
            Put before each field name to make the ``pc`` entry's name (default none).

        Returns
        -------
        dict[str, ca.SX]
            Field name (without the prefix) -> the entry's symbol.
        """
        kind = type(gains).__name__
        return {f.name: self.parameter(prefix + f.name, float(getattr(gains, f.name)),
                                       f.metadata.get("unit", "1"),
                                       f"{kind}: {f.metadata.get('doc', f.name)}")
                for f in fields(gains)}

    def rig(self, nominal: RigParameters) -> ca.SX:
        """The controller's own copy of the rig parameters, in ``field_names()`` order.

        Parameters
        ----------
        nominal : RigParameters
            The rig the controller's model assumes (its values become the defaults, SI units).

        Returns
        -------
        ca.SX
            A column of the entries' symbols, ``RigParameters.field_names()`` order.
        """
        values = nominal.to_vector()
        syms = [self.parameter(n, v, RigParameters.unit(n), _rig_doc(n))
                for n, v in zip(RigParameters.field_names(), values)]
        return ca.vertcat(*syms)

    # --- assembly ---------------------------------------------------------------------
    def build(
        self,
        law: Callable[[LawContext], tuple[ca.SX, dict[str, ca.SX]]],
        sample_time: float,
        validator: Callable[[np.ndarray], None] | None = None,
    ) -> DiscreteController:
        """Run ``law`` in step and start mode and make the controller Functions.

        Parameters
        ----------
        law : callable
            ``law(ctx) -> (commands, diagnostics)`` with ``ctx`` a :class:`LawContext`,
            commands = (u1, u2) the valve commands (SX column) and diagnostics a dict
            name -> scalar expression.
        sample_time : float
            The sample time Ts, s.
        validator : callable, optional
            Called with a ``pc`` vector to reject bad parameters (raises ValueError).

        Returns
        -------
        DiscreteController
            Its ``step`` (xc, y, r, pc) -> (u, xc_next, diag) and ``init`` (y0, r0, pc) -> xc0,
            with the names, units and defaults collected.

        Raises
        ------
        ValueError
            If a state has no next value or no start value.
        """
        commands, diagnostics = law(LawContext(self, "step"))
        law(LawContext(self, "start"))
        missing = [s.name for s in self._states if s.next is None or s.start is None]
        if missing:
            raise ValueError(f"controller states without update or start value: {missing}")
        xc = ca.vertcat(*[s.symbol for s in self._states])
        pc = ca.vertcat(*[p[3] for p in self._params])
        # Last-resort guard: a state whose update is not finite keeps its value (or 0 if
        # the state given was not finite either), so xc_next is finite for any input.
        raw_next = ca.vertcat(*[s.next for s in self._states])
        xc_next = finite_state_guard(raw_next, xc)
        diag = ca.vertcat(*diagnostics.values())
        # The same step without the guard, for the C export (P_step applies the guard
        # with a fast path, smehs_sym.codegen.generate).
        raw = ca.cse([commands, raw_next, diag])
        unguarded = ca.Function(
            f"{self.name}_step", [xc, self.y, self.r, pc], raw,
            ["xc", "y", "r", "pc"], ["u", "xc_next", "diag"],
        )
        # Common subexpressions shared once (the nominal model is evaluated at several
        # spool openings, the spool models re-use the same terms): the same arithmetic,
        # node for node, in fewer operations, which the generated C inherits.
        commands, xc_next, diag = ca.cse([commands, xc_next, diag])
        step = ca.Function(
            f"{self.name}_step", [xc, self.y, self.r, pc], [commands, xc_next, diag],
            ["xc", "y", "r", "pc"], ["u", "xc_next", "diag"],
        )
        start = ca.vertcat(*[s.start for s in self._states])
        init = ca.Function(
            f"{self.name}_init", [self.y, self.r, pc], [start], ["y0", "r0", "pc"], ["xc0"]
        )
        return DiscreteController(
            name=self.name,
            step=step,
            init=init,
            sample_time=sample_time,
            parameters=np.array([p[1] for p in self._params]),
            parameter_names=tuple(p[0] for p in self._params),
            state_names=tuple(s.name for s in self._states),
            reference_names=self.reference_names,
            diagnostic_names=tuple(diagnostics),
            validator=validator,
            state_units=tuple(s.unit for s in self._states),
            parameter_units=self.parameter_units(),
            parameter_docs=tuple(p[4] for p in self._params),
            unguarded_step=unguarded,
        )

    def parameter_units(self) -> tuple[str, ...]:
        """Units of the entries of ``pc``.

        Returns
        -------
        tuple of str
            One SI unit per entry, ``pc`` order.
        """
        return tuple(p[2] for p in self._params)
