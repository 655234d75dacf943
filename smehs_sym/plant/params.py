"""Physical parameters of a separating-metering electro-hydraulic system (SMEHS).

One frozen dataclass, :class:`RigParameters`, holds every physical parameter of the
plant in SI units. Its defaults describe the test rig of Lin, An, Huang and Guo (2020),
Table 1, completed by documented defaults for what the paper does not give (see
``docs/model.md``).

Pressures are gauge pressures in Pa. Valve spool positions are normalised: ``x_v = ±1``
is the rated (fully open) spool travel, so valve coefficients have the unit
m³/(s·√Pa) per unit opening.

The field order defines the symbolic parameter vector ``p`` of the CasADi model
(:func:`RigParameters.to_vector`, :func:`RigParameters.field_names`).
"""

from __future__ import annotations

import ast
import dataclasses
import difflib
import functools
import inspect
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from smehs_sym.atomic import write_text
from smehs_sym.docstrings import fill_from
from smehs_sym.plant.plausible import PLAUSIBLE_RANGES as PLAUSIBLE_RANGES
from smehs_sym.plant.plausible import Plausible as Plausible
from smehs_sym.plant.plausible import UnusualParameterWarning as UnusualParameterWarning
from smehs_sym.plant.plausible import allow_unusual as allow_unusual
from smehs_sym.plant.plausible import check_plausible as check_plausible
from smehs_sym.plant.plausible import plausibility_message as plausibility_message
from smehs_sym.plant.plausible import report_implausible as report_implausible
from smehs_sym.plant.plausible import set_allow_unusual as set_allow_unusual
from smehs_sym.plant.plausible import short_float as _short_float
from smehs_sym.plant.plausible import unusual_allowed as unusual_allowed

LITRE_PER_MINUTE = 1e-3 / 60.0  # m³/s


def _f(default: float, unit: str, source: str) -> float:
    """Declare a parameter field with its unit and source as metadata."""
    return field(default=default, metadata={"unit": unit, "source": source})


_FIELD_TABLES: dict[type, dict[str, dataclasses.Field]] = {}
"""The fields of each parameter class by name (:meth:`RigParameters._field`)."""

_DOCS = {"name -> str": """\
Parameters
----------
name : str
    A field name.

Returns
-------
str"""}
"""The field accessors' shared docstring sections (:func:`smehs_sym.docstrings.fill_from`)."""
_shared_docs = fill_from(_DOCS)


@dataclass(frozen=True)
class RigParameters:
    """Physical parameters of the SMEHS plant, SI units (pressures gauge, Pa).

    Every field carries its unit and source as dataclass metadata
    (``RigParameters.unit(name)``, ``RigParameters.source(name)``).
    Construction validates all values and raises :class:`ValueError` naming the field,
    the value and the unit of the first offending entry.
    """

    # --- Cylinder and load (paper Table 1) ---------------------------------------
    piston_diameter: float = _f(0.063, "m", "paper Table 1 (63 mm)")
    """Piston diameter D, m. Paper Table 1."""
    rod_diameter: float = _f(0.036, "m", "paper Table 1 (36 mm)")
    """Rod diameter d, m. Paper Table 1."""
    stroke: float = _f(0.280, "m", "paper Table 1 (280 mm)")
    """Cylinder stroke L, m; x_L runs from 0 (retracted) to L. Paper Table 1."""
    moving_mass: float = _f(100.0, "kg", "paper Table 1 (weight of moving part)")
    """Total moving mass m (piston, rod, mass block), kg. Paper Table 1."""

    # --- Friction (not in the paper; eq. 21 has viscous friction only) -----------
    viscous_friction: float = _f(
        2000.0, "N*s/m", "default: published values for 63 mm cylinders (1000-6500)"
    )
    """Viscous friction coefficient b, N·s/m. Default, range 1000–6500 in literature."""
    coulomb_friction: float = _f(
        0.0, "N", "optional term, off by default as in the paper's eq. (21); typ. 300 N"
    )
    """Coulomb friction F_c, N (0 = off, as in eq. 21; typical value 300 N)."""
    stribeck_excess: float = _f(
        0.0, "N", "optional: static minus Coulomb friction F_s - F_c; typ. 0.3*F_c"
    )
    """Stribeck excess F_s − F_c, N (0 = off)."""
    stribeck_velocity: float = _f(0.007, "m/s", "typical value, 7 mm/s")
    """Stribeck velocity v_s, m/s."""
    friction_smoothing_velocity: float = _f(
        1e-3, "m/s", "regularisation of sign(v) by tanh(v/v_t); numerical choice"
    )
    """Velocity scale v_t of the tanh that replaces sign(v) in Coulomb friction, m/s."""

    # --- Oil and volumes ---------------------------------------------------------
    bulk_modulus: float = _f(
        700e6, "Pa", "default: mineral oil with entrained air (0.7-1.4 GPa)"
    )
    """Effective bulk modulus β_e, Pa. Default 700 MPa (range 0.7–1.4 GPa)."""
    dead_volume_cap: float = _f(
        2e-4, "m^3", "estimate: lines and manifold on the cap side (0.05-0.5 L)"
    )
    """Dead volume V01 of chamber 1 at x_L = 0 (lines, manifold), m³. Estimate."""
    dead_volume_rod: float = _f(
        2e-4, "m^3", "estimate: lines and manifold on the rod side (0.05-0.5 L)"
    )
    """Dead volume V02 of chamber 2 at x_L = L (lines, manifold), m³. Estimate."""

    # --- Supply and tank ---------------------------------------------------------
    supply_pressure: float = _f(
        21e6, "Pa", "default: 50 kN at p2 = 2.5 MPa needs p1 = 17.7 MPa, +3.3 MPa margin"
    )
    """Supply pressure p_s, Pa (gauge). Default 21 MPa."""
    tank_pressure: float = _f(0.0, "Pa", "assumption: tank at atmosphere (gauge 0)")
    """Tank pressure p_0, Pa (gauge)."""

    # --- Servo valves (rated flows: paper Table 1) -------------------------------
    meter_in_rated_flow: float = _f(
        63 * LITRE_PER_MINUTE, "m^3/s", "paper Table 1 (63 L/min)"
    )
    """Rated flow of servo valve 1 (meter-in) at the rated land pressure drop, m³/s."""
    meter_out_rated_flow: float = _f(
        38 * LITRE_PER_MINUTE, "m^3/s", "paper Table 1 (38 L/min)"
    )
    """Rated flow of servo valve 2 (meter-out) at the rated land pressure drop, m³/s."""
    rated_land_pressure_drop: float = _f(
        3.5e6, "Pa", "vendor convention: rated at 70 bar total, i.e. 35 bar per land"
    )
    """Pressure drop per metering land at which the rated flow is given, Pa."""
    meter_in_valve_gain: float = _f(1.0, "1", "convention: normalised command")
    """Servo valve 1 gain K_s1 (spool opening per unit command), eq. (17)."""
    meter_out_valve_gain: float = _f(1.0, "1", "convention: normalised command")
    """Servo valve 2 gain K_s2, eq. (18)."""
    meter_in_valve_natural_frequency: float = _f(
        2 * math.pi * 80, "rad/s", "default: 4-10 ms step response of a 63 L/min valve"
    )
    """Servo valve 1 natural frequency ω_v1, rad/s, eq. (17)."""
    meter_out_valve_natural_frequency: float = _f(
        2 * math.pi * 110, "rad/s", "default: step response of a 38 L/min valve"
    )
    """Servo valve 2 natural frequency ω_v2, rad/s, eq. (18)."""
    meter_in_valve_damping: float = _f(0.7, "1", "default, typical servo valve")
    """Servo valve 1 damping ratio ξ_v1, eq. (17)."""
    meter_out_valve_damping: float = _f(0.7, "1", "default, typical servo valve")
    """Servo valve 2 damping ratio ξ_v2, eq. (18)."""
    valve_null_pressure_coefficient: float = _f(
        3e-12, "m^3/(s*Pa)", "typical servo valve null flow-pressure coefficient K_c0"
    )
    """Laminar null leakage of each valve, K_c0 = −∂q/∂p_port at null, m³/(s·Pa).

    Modelled as q_leak = K_c0·((p_s − p) − (p − p_0))/2 into the port."""
    cross_port_leakage: float = _f(
        0.0, "m^3/(s*Pa)", "assumption: piston seal leakage neglected (0-1e-13)"
    )
    """Internal cylinder leakage C_i from chamber 1 to chamber 2, m³/(s·Pa)."""

    # --- Regularisations and limits (numerical / physical modelling choices) -----
    orifice_transition_pressure: float = _f(
        1e5, "Pa", "numerical: laminar/turbulent blend of sqrt(dp) below ~1 bar"
    )
    """Pressure drop Δp_t below which the orifice law blends to laminar, Pa."""
    cavitation_pressure: float = _f(
        -0.09e6, "Pa", "air release near 0.01 MPa absolute (gauge -0.09 MPa)"
    )
    """Pressure floor: anti-cavitation inflow starts below this gauge pressure, Pa."""
    air_release_pressure: float = _f(
        0.1e6, "Pa", "assumption: entrained air softens the oil below ~1 bar gauge"
    )
    """Below this gauge pressure the effective bulk modulus falls smoothly towards its
    cavitated value, reached at the cavitation pressure (air release / vaporous
    cavitation), Pa."""
    cavitated_bulk_modulus_ratio: float = _f(
        1e-3, "1", "assumption: a cavitated chamber (vapour/air void) is ~1000x softer"
    )
    """Effective bulk modulus at and below the cavitation pressure, as a fraction of
    bulk_modulus: the compliance of the vapour/air void that forms there, 1."""
    relief_pressure: float = _f(
        23e6, "Pa", "assumption: port relief about 10 % above supply"
    )
    """Port relief pressure: chambers vent to tank above this pressure, Pa."""
    pressure_limit_conductance: float = _f(
        5e-9, "m^3/(s*Pa)", "numerical: stiff enough to hold the limits within ~0.1 MPa"
    )
    """Conductance of the anti-cavitation and relief paths beyond their pressure, m³/(s·Pa)."""
    pressure_limit_width: float = _f(1e4, "Pa", "numerical: smoothing of the limits")
    """Width of the smooth (softplus) onset of the pressure limits, Pa."""
    end_stop_stiffness: float = _f(
        1e8, "N/m", "assumption: steel end stop with seal compliance"
    )
    """Contact stiffness of the stroke end stops at 0 and L, N/m."""
    end_stop_damping: float = _f(
        2e5, "N*s/m", "assumption: about 0.3 of critical damping for 100 kg on 1e8 N/m"
    )
    """Contact damping of the stroke end stops, N·s/m."""
    end_stop_width: float = _f(1e-4, "m", "numerical: smooth (softplus) contact onset")
    """Length scale of the smooth contact onset at the end stops, m."""
    spool_stop_frequency_ratio: float = _f(
        10.0, "1", "numerical: spool end stop 10x stiffer than the valve spring"
    )
    """Spool travel limit at |x_v| = 1: stop stiffness as a multiple of ω_v², 1."""

    # ------------------------------------------------------------------------------
    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(
                    f"parameter {f.name!r} must be a real number in {f.metadata['unit']},"
                    f" got {value!r}"
                )
            if not math.isfinite(value):
                raise ValueError(
                    f"parameter {f.name!r} = {value!r} {f.metadata['unit']} is not finite"
                )
            object.__setattr__(self, f.name, float(value))
        self._validate()
        check_plausible(self)

    def _bad(self, name: str, why: str, unit_hint: bool = True) -> ValueError:
        value = getattr(self, name)
        rule = PLAUSIBLE_RANGES[name]
        hint = "" if not unit_hint else (
            rule.below if value < rule.low else rule.above if value > rule.high else "")
        return ValueError(
            f"parameter {name!r} = {value!r} {self.unit(name)} {why}"
            + (f" ({hint})" if hint else "")
        )

    def _validate(self) -> None:
        positive = (
            "piston_diameter", "rod_diameter", "stroke", "moving_mass", "bulk_modulus",
            "dead_volume_cap", "dead_volume_rod", "supply_pressure",
            "meter_in_rated_flow", "meter_out_rated_flow", "rated_land_pressure_drop",
            "meter_in_valve_gain", "meter_out_valve_gain",
            "meter_in_valve_natural_frequency", "meter_out_valve_natural_frequency",
            "meter_in_valve_damping", "meter_out_valve_damping",
            "stribeck_velocity", "friction_smoothing_velocity",
            "orifice_transition_pressure", "pressure_limit_conductance",
            "pressure_limit_width", "end_stop_stiffness", "end_stop_width",
            "spool_stop_frequency_ratio", "cavitated_bulk_modulus_ratio",
        )
        for name in positive:
            if getattr(self, name) <= 0.0:
                raise self._bad(name, "must be positive", unit_hint=False)
        non_negative = (
            "viscous_friction", "coulomb_friction", "stribeck_excess",
            "valve_null_pressure_coefficient", "cross_port_leakage", "end_stop_damping",
        )
        for name in non_negative:
            if getattr(self, name) < 0.0:
                raise self._bad(name, "must not be negative", unit_hint=False)
        if self.rod_diameter >= self.piston_diameter:
            raise self._bad(
                "rod_diameter",
                f"must be smaller than piston_diameter = {self.piston_diameter!r} m",
            )
        if self.tank_pressure >= self.supply_pressure:
            raise self._bad(
                "tank_pressure",
                f"must be below supply_pressure = {self.supply_pressure!r} Pa",
            )
        if self.cavitation_pressure >= self.tank_pressure:
            raise self._bad(
                "cavitation_pressure",
                f"must be below tank_pressure = {self.tank_pressure!r} Pa",
            )
        if self.air_release_pressure <= self.cavitation_pressure:
            raise self._bad(
                "air_release_pressure",
                f"must be above cavitation_pressure = {self.cavitation_pressure!r} Pa",
            )
        if self.cavitated_bulk_modulus_ratio > 1.0:
            raise self._bad("cavitated_bulk_modulus_ratio", "must not exceed 1")
        if self.relief_pressure <= self.supply_pressure:
            raise self._bad(
                "relief_pressure",
                f"must be above supply_pressure = {self.supply_pressure!r} Pa",
            )

    def __repr__(self) -> str:
        """``RigParameters(name=value, ...)`` naming only the fields that differ from the
        paper rig's defaults (``RigParameters()`` for the paper rig itself), so that a
        ``params=PAPER_RIG`` default reads as one word in ``help()``."""
        changed = [f"{f.name}={_short_float(getattr(self, f.name))}"
                   for f in dataclasses.fields(self) if getattr(self, f.name) != f.default]
        return f"{type(self).__name__}({', '.join(changed)})"

    # --- Derived geometry (numeric; the symbolic model derives the same) ---------
    @property
    def piston_area(self) -> float:
        """Piston (cap-side) area A1 = π/4·D², m²."""
        return math.pi / 4.0 * self.piston_diameter**2

    @property
    def annulus_area(self) -> float:
        """Rod-side annulus area A2 = π/4·(D² − d²), m²."""
        return math.pi / 4.0 * (self.piston_diameter**2 - self.rod_diameter**2)

    # --- Metadata ------------------------------------------------------------------
    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of the parameters, in the order of the symbolic vector ``p``.

        Returns
        -------
        tuple of str
            The field names.
        """
        return tuple(cls._fields())

    @classmethod
    @_shared_docs
    def unit(cls, name: str) -> str:
        """SI unit of parameter ``name``.

        {{name -> str}}
            The unit, e.g. ``"Pa"``.
        """
        return cls._field(name).metadata["unit"]

    @classmethod
    @_shared_docs
    def source(cls, name: str) -> str:
        """Where the default value of ``name`` comes from.

        {{name -> str}}
            The source (paper table, documented default, numerical choice).
        """
        return cls._field(name).metadata["source"]

    @classmethod
    @_shared_docs
    def meaning(cls, name: str) -> str:
        """What parameter ``name`` is: the first sentence of its attribute docstring.

        {{name -> str}}
            E.g. ``"Effective bulk modulus β_e, Pa"`` (the field name if the source is
            not available).
        """
        cls._field(name)
        return _attribute_docs().get(name, name)

    @classmethod
    def _field(cls, name: str) -> dataclasses.Field:
        # a table per class, built once: the plausibility check asks for every field's
        # unit on each rig (a scan of dataclasses.fields each time was 0.5 ms of the
        # 0.7 ms a drawn rig took)
        try:
            return cls._fields()[name]
        except KeyError:
            raise ValueError(f"unknown parameter {name!r}") from None

    @classmethod
    def _fields(cls) -> dict[str, dataclasses.Field]:
        """The fields by name, in declaration order (built once per class)."""
        table = _FIELD_TABLES.get(cls)
        if table is None:
            table = _FIELD_TABLES[cls] = {f.name: f for f in dataclasses.fields(cls)}
        return table

    # --- Vector form -----------------------------------------------------------------
    def to_vector(self) -> np.ndarray:
        """Numeric parameter vector for the symbolic input ``p`` of the model.

        Returns
        -------
        np.ndarray
            The values in :meth:`field_names` order, SI units.
        """
        return np.array([getattr(self, n) for n in self.field_names()], dtype=float)

    @classmethod
    def from_vector(cls, values: np.ndarray | list[float]) -> RigParameters:
        """Inverse of :meth:`to_vector` (validates).

        Parameters
        ----------
        values : array_like
            One value per field, in :meth:`field_names` order, SI units.

        Returns
        -------
        RigParameters
            The parameter set.
        """
        values = np.asarray(values, dtype=float).ravel()
        names = cls.field_names()
        if values.size != len(names):
            raise ValueError(
                f"parameter vector has {values.size} entries, expected {len(names)}"
            )
        return cls(**{n: float(v) for n, v in zip(names, values)})

    def replace(self, **changes: float) -> RigParameters:
        """Copy with some fields changed (validates; unknown names are an error).

        Parameters
        ----------
        **changes : float
            New values by field name, SI units.

        Returns
        -------
        RigParameters
            The changed copy.
        """
        for name in changes:
            self._field(name)
        return dataclasses.replace(self, **changes)

    # --- TOML --------------------------------------------------------------------
    def to_toml(self) -> str:
        """TOML text of all parameters, one ``name = value`` per line with its unit.

        Returns
        -------
        str
            A ``[rig]`` table that :meth:`from_toml` reads back.
        """
        lines = ["# smehs-sym rig parameters, SI units, pressures gauge", "[rig]"]
        for n in self.field_names():
            lines.append(f"# {self.unit(n)}: {self.source(n)}")
            lines.append(f"{n} = {getattr(self, n)!r}")
        return "\n".join(lines) + "\n"

    def save_toml(self, path: str | Path) -> None:
        """Write the parameters to ``path`` as TOML (atomic: temp file, then rename).

        Parameters
        ----------
        path : str or Path
            The file to write.
        """
        write_text(path, self.to_toml())

    @classmethod
    def from_toml(cls, text: str, *, base: RigParameters | None = None) -> RigParameters:
        """Parameters from TOML text: a ``[rig]`` table of fields.

        Fields not given keep the value of ``base`` (default: the paper rig); an empty
        ``[rig]`` table is ``base`` itself. Text without a ``[rig]`` table (empty, fields
        at the top level, a misspelt table such as ``[Rig]`` or ``[rigs]``), keys outside
        it and unknown fields are errors that say what is missing or unknown and the
        likely mistake.

        Parameters
        ----------
        text : str
            TOML text.
        base : RigParameters, optional
            Values of the fields the text does not give (default: the paper rig).

        Returns
        -------
        RigParameters
            The parameter set.

        Raises
        ------
        ValueError
            For invalid TOML, no ``[rig]`` table, a key outside it, an unknown key (with
            a "did you mean" hint) or a value that fails validation.
        """
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"parameter file is not valid TOML: {exc}") from exc
        data = cls._rig_table(data)
        known = set(cls.field_names())
        unknown = sorted(k for k in data if k not in known)
        if unknown:
            given = ", ".join(f"{k} = {data[k]!r}" for k in unknown)
            close = {k: difflib.get_close_matches(k, known, n=3, cutoff=0.6) for k in unknown}
            hints = "; ".join(f"did you mean {' or '.join(map(repr, c))} for {k!r}?"
                              for k, c in close.items() if c)
            raise ValueError(
                f"unknown parameter(s) {given}: not a field of RigParameters"
                + (f"; {hints}" if hints else
                   "; the fields are listed by `smehs-sym summary` and in docs/model.md")
            )
        base = base or cls()
        return dataclasses.replace(base, **dict(data.items()))

    @classmethod
    def _rig_table(cls, data: dict) -> dict:
        """The ``[rig]`` table of parsed TOML ``data``; ValueError saying what is missing
        or misplaced and the likely mistake."""
        example = "e.g. '[rig]' then 'bulk_modulus = 1.2e9'"
        rig = data.get("rig")
        if rig is None:
            known = set(cls.field_names())
            fields = [k for k in data if k in known]
            tables = [k for k, v in data.items() if isinstance(v, dict)]
            near = [t for t in tables if t.lower() in ("rig", "rigs", "rig_parameters")
                    or difflib.get_close_matches(t.lower(), ["rig"], n=1, cutoff=0.5)]
            if fields:
                listed = ", ".join(fields[:3]) + (", ..." if len(fields) > 3 else "")
                raise ValueError(
                    f"no [rig] table: {len(fields)} parameter(s) ({listed}) stand at the "
                    "top level; put a '[rig]' line above them (a missing [rig] header)")
            if near:
                raise ValueError(f"no [rig] table, but a table [{near[0]}]: did you mean "
                                 "[rig]? (the table name is lower-case 'rig')")
            if not data:
                raise ValueError("no [rig] table: the file is empty or holds only "
                                 f"comments; a rig file is a [rig] table of parameters ({example})")
            raise ValueError(
                f"no [rig] table (found {', '.join(repr(k) for k in data)}): not a rig "
                f"parameter file? A rig file is a [rig] table of parameters ({example})")
        if not isinstance(rig, dict):
            raise ValueError(f"'rig' = {rig!r} is a value, not a table: write '[rig]' on a "
                             "line of its own, the parameters below it")
        extra = [k for k in data if k != "rig"]
        above = [k for k in extra if k in set(cls.field_names())]
        if above:
            raise ValueError(
                f"parameter(s) {', '.join(repr(k) for k in above)} stand above the [rig] "
                "line, outside the table: move them below '[rig]'")
        if extra:
            raise ValueError(
                f"unknown key(s) outside [rig]: {', '.join(repr(k) for k in extra)} (only "
                "the [rig] table is read: move parameters into it, drop other tables)")
        return rig

    @classmethod
    def load_toml(cls, path: str | Path) -> RigParameters:
        """Read parameters from a TOML file (see :meth:`from_toml`).

        Parameters
        ----------
        path : str or Path
            The rig file.

        Returns
        -------
        RigParameters
            The parameter set; fields the file does not give are the paper rig's.

        Raises
        ------
        ValueError
            Naming the file, for a file that cannot be read or holds an error.
        """
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise ValueError(f"cannot read parameter file {str(path)!r}: {exc}") from exc
        try:
            return cls.from_toml(text)
        except ValueError as exc:
            raise ValueError(f"{path}: {exc}") from exc


@functools.cache
def _attribute_docs() -> dict[str, str]:
    """Field name -> first sentence of its attribute docstring in :class:`RigParameters`."""
    try:
        tree = ast.parse(inspect.getsource(RigParameters))
    except (OSError, TypeError):
        return {}
    body = tree.body[0].body
    docs = {}
    for node, after in zip(body, body[1:]):
        if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                and isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant)
                and isinstance(after.value.value, str)):
            text = " ".join(after.value.value.split())
            docs[node.target.id] = re.split(r"\.\s+(?=[A-Z])", text)[0].rstrip(".")
    return docs


def _attributes_section() -> str:
    """The numpydoc ``Attributes`` section of :class:`RigParameters`, from its fields."""
    lines = ["", "    Attributes", "    ----------"]
    for f in dataclasses.fields(RigParameters):
        lines.append(f"    {f.name} : float")
        lines.append(f"        {f.metadata['unit']}; default {_short_float(f.default)} "
                     f"({f.metadata['source']}).")
    return "\n".join(lines) + "\n"


RigParameters.__doc__ = (RigParameters.__doc__ or "").rstrip() + "\n" + _attributes_section()

PAPER_RIG = RigParameters()
"""The paper's test rig (Table 1) with the documented defaults."""
