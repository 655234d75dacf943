"""The variables of an FMU as one table, and everything written from it.

:class:`FmuModel` holds the variables of one FMU (names, value references, causality,
variability, start values, units, descriptions, admissible ranges). From that one table
come the ``modelDescription.xml`` (:func:`model_description_xml`), the C table the FMI
wrapper is compiled with (:func:`c_table_header`: defaults, ranges, names and the value
reference of every block), the table the FMU fuzz driver reads
(:func:`fuzz_table_text`) and the documentation's variable table
(:func:`variable_table_markdown`), so that none of them can disagree with another.

Units are SI strings as the toolkit writes them (``"Pa*s^2/m"``); :func:`si_exponents`
turns one into the exponents of the SI base units that the XML's ``UnitDefinitions``
give for it.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

from smehs_sym.codegen.spec import CodegenError
from smehs_sym.docstrings import fill_from

CAUSALITIES: tuple[str, ...] = ("parameter", "input", "output")
"""Causalities the FMUs use (FMI 2.0 names)."""
VARIABILITIES: tuple[str, ...] = ("fixed", "tunable", "discrete", "continuous")
"""Variabilities the FMUs use (FMI 2.0 names)."""

BASE_UNITS: tuple[str, ...] = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
"""The base units of FMI 2.0's ``BaseUnit`` element, in its attribute order."""

_ATOMS: dict[str, dict[str, int]] = {
    "1": {}, "samples": {}, "kg": {"kg": 1}, "m": {"m": 1}, "s": {"s": 1}, "rad": {"rad": 1},
    "N": {"kg": 1, "m": 1, "s": -2}, "Pa": {"kg": 1, "m": -1, "s": -2},
}
"""Unit symbols the toolkit uses, as SI base-unit exponents ("samples": a count)."""

LOG_CATEGORIES: tuple[tuple[str, str], ...] = (
    ("logStatusWarning", "fmi2Warning: a result to look at (e.g. the controller fell back "
                         "to the safe command)"),
    ("logStatusDiscard", "fmi2Discard: a status that is not available"),
    ("logStatusError", "fmi2Error: a call was refused (out of order, bad value, wrong "
                       "step size); the message names the reason"),
    ("logCalls", "every FMI call (only with debug logging on)"),
)
"""The FMUs' log categories; warnings and errors are always logged."""


def si_exponents(unit: str) -> dict[str, int]:
    """SI base-unit exponents of a unit string such as ``"m^3/(s*Pa)"``.

    Grammar: factors joined by ``*`` and ``/`` (left to right), a factor being a symbol
    of ``N Pa kg m s rad 1 samples`` or a parenthesised expression, optionally raised to
    an integer power ``^n``.

    Parameters
    ----------
    unit : str
        The unit string, as the toolkit writes it.

    Returns
    -------
    dict[str, int]
        Exponent by base unit (:data:`BASE_UNITS` order), the zero ones left out
        (``{}`` for a dimensionless unit).

    Raises
    ------
    CodegenError
        For a unit string outside that grammar.
    """
    tokens = re.findall(r"\d+|[A-Za-z]+|[()*/^-]|\S", unit)
    pos = 0

    def peek() -> str | None:
        return tokens[pos] if pos < len(tokens) else None

    def take() -> str:
        nonlocal pos
        if pos >= len(tokens):
            raise CodegenError(f"unit {unit!r}: unexpected end")
        pos += 1
        return tokens[pos - 1]

    def factor() -> dict[str, int]:
        tok = take()
        if tok == "(":
            out = term()
            if take() != ")":
                raise CodegenError(f"unit {unit!r}: ')' expected")
        elif tok in _ATOMS:
            out = dict(_ATOMS[tok])
        else:
            raise CodegenError(f"unit {unit!r}: unknown symbol {tok!r}")
        if peek() == "^":
            take()
            sign = -1 if peek() == "-" and take() else 1
            power = take()
            if not power.isdigit():
                raise CodegenError(f"unit {unit!r}: integer power expected")
            out = {k: v * sign * int(power) for k, v in out.items()}
        return out

    def term() -> dict[str, int]:
        out = factor()
        while peek() in ("*", "/"):
            sign = 1 if take() == "*" else -1
            for k, v in factor().items():
                out[k] = out.get(k, 0) + sign * v
        return out

    result = term()
    if pos != len(tokens):
        raise CodegenError(f"unit {unit!r}: unexpected {tokens[pos]!r}")
    return {k: result[k] for k in BASE_UNITS if result.get(k, 0)}


@dataclass(frozen=True)
class FmuVariable:
    """One scalar Real variable of an FMU.

    Attributes
    ----------
    name : str
        FMI name (a C identifier, legal in the "structured" naming convention).
    causality : {"parameter", "input", "output"}
    variability : {"fixed", "tunable", "discrete", "continuous"}
    start : float or None
        Start value (parameters and inputs); None for outputs (``initial="calculated"``).
    unit : str
        SI unit string (``""``: none given).
    description : str
    block : str
        The C array the variable belongs to in the wrapper (``y``, ``r``, ``pc``, ``u``,
        ``diag``, ``x0``, ``p``, ``in``, ``x``); a block's variables are consecutive.
    minimum, maximum : float or None
        Admissible range (inclusive), checked by the C wrapper on every set.
    strict_minimum : bool
        The value must exceed ``minimum`` (a "positive" rule) rather than reach it.
    """

    name: str
    causality: str
    variability: str
    start: float | None
    unit: str
    description: str
    block: str
    minimum: float | None = None
    maximum: float | None = None
    strict_minimum: bool = False

    @property
    def initial(self) -> str:
        """FMI ``initial``: ``exact`` for parameters and inputs, else ``calculated``."""
        return "calculated" if self.causality == "output" else "exact"

    def rule(self) -> str:
        """The range as text, e.g. ``"> 0"``, ``"[-1, 1]"`` (empty: any finite value).

        Returns
        -------
        str
            ``"[lo, hi]"``, ``"> lo"``/``">= lo"`` or ``"<= hi"``, in the variable's unit.
        """
        lo, hi = self.minimum, self.maximum
        if lo is not None and hi is not None:
            return f"[{lo:g}, {hi:g}]"
        if lo is not None:
            return f"{'>' if self.strict_minimum else '>='} {lo:g}"
        return f"<= {hi:g}" if hi is not None else ""


@dataclass(frozen=True)
class FmuModel:
    """The variable table and the Co-Simulation properties of one FMU.

    Attributes
    ----------
    kind : {"controller", "plant"}
    model_identifier : str
        C identifier: the binary's name and the prefix of the generated C.
    description : str
    step_size : float
        Communication step, s: the controller's Ts (the only step it accepts), or the
        plant's default step.
    variables : tuple[FmuVariable, ...]
        In value-reference order (value reference = position).
    variable_step : bool
        ``canHandleVariableCommunicationStepSize``.
    max_substep : float or None
        The plant's longest RK4 substep, s.
    """

    kind: str
    model_identifier: str
    description: str
    step_size: float
    variables: tuple[FmuVariable, ...]
    variable_step: bool
    max_substep: float | None = None

    def __post_init__(self) -> None:
        names = [v.name for v in self.variables]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise CodegenError(f"{self.model_identifier}: variable names {dup} are not unique")
        for v in self.variables:
            if v.causality not in CAUSALITIES or v.variability not in VARIABILITIES:
                raise CodegenError(f"{v.name}: causality {v.causality!r} / variability "
                                   f"{v.variability!r} not supported")
            if (v.start is None) != (v.causality == "output"):
                raise CodegenError(f"{v.name}: a start value is required exactly for "
                                   "parameters and inputs")
            if v.start is not None and not math.isfinite(v.start):
                raise CodegenError(f"{v.name}: start value {v.start!r} is not finite")
            if v.start is not None and not _within(v, v.start):
                raise CodegenError(f"{v.name}: start value {v.start!r} is outside "
                                   f"{v.rule()}")
            if v.unit:
                si_exponents(v.unit)
        self.blocks()

    def blocks(self) -> dict[str, tuple[int, int]]:
        """``{block: (first value reference, count)}``; raises if a block is split.

        Returns
        -------
        dict[str, tuple[int, int]]
            Per block, in order of first use, its first value reference and its number of
            variables.

        Raises
        ------
        CodegenError
            If a block's variables are not consecutive.
        """
        out: dict[str, tuple[int, int]] = {}
        for k, v in enumerate(self.variables):
            if v.block in out:
                first, n = out[v.block]
                if first + n != k:
                    raise CodegenError(f"block {v.block!r} is not contiguous at {v.name}")
                out[v.block] = (first, n + 1)
            else:
                out[v.block] = (k, 1)
        return out

    def units(self) -> tuple[str, ...]:
        """The distinct units, in order of first use.

        Returns
        -------
        tuple of str
            The non-empty unit strings.
        """
        return tuple(dict.fromkeys(v.unit for v in self.variables if v.unit))

    def index(self, name: str) -> int:
        """Value reference of variable ``name``.

        Parameters
        ----------
        name : str
            The variable's FMI name.

        Returns
        -------
        int
            Its value reference (its position in :attr:`variables`).

        Raises
        ------
        KeyError
            If no variable has that name.
        """
        for k, v in enumerate(self.variables):
            if v.name == name:
                return k
        raise KeyError(name)


def _within(v: FmuVariable, value: float) -> bool:
    if v.minimum is not None and (value < v.minimum or (v.strict_minimum
                                                        and value <= v.minimum)):
        return False
    return v.maximum is None or value <= v.maximum


def _num(value: float) -> str:
    """Shortest text that reads back as exactly ``value``, a floating literal in XML and C
    alike (``repr``: always with ``.`` or an exponent)."""
    return repr(float(value))


def _attrs(**values: object) -> str:
    return " ".join(f"{k}={quoteattr(str(v))}" for k, v in values.items() if v is not None)


_DOC_MODEL_GUID = """\
model : FmuModel
    The FMU's variable table.
guid : str
    The FMU's GUID.
"""
"""Numpydoc entries shared by model_description_xml and fuzz_table_text
(:mod:`smehs_sym.docstrings`)."""


@fill_from({"model_guid": _DOC_MODEL_GUID})
def model_description_xml(model: FmuModel, *, guid: str, source_files: Sequence[str],
                          generation_tool: str) -> str:
    """``modelDescription.xml`` (FMI 2.0 Co-Simulation) of ``model``.

    Outputs of the controller depend directly on its inputs (the command of a sample is
    computed from that sample's measurements, as in the simulator); outputs of the
    plant on none (they are its states).

    Parameters
    ----------
    {{model_guid}}
    source_files : sequence of str
        The C files of ``sources/`` to list for source-code FMUs.
    generation_tool : str
        The ``generationTool`` attribute.

    Returns
    -------
    str
        The XML text, ending in a newline.
    """
    m = model
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             "<fmiModelDescription " + _attrs(
                 fmiVersion="2.0", modelName=m.model_identifier, guid=guid,
                 description=m.description, generationTool=generation_tool,
                 variableNamingConvention="structured", numberOfEventIndicators=0) + ">",
             "  <CoSimulation " + _attrs(
                 modelIdentifier=m.model_identifier, needsExecutionTool="false",
                 canHandleVariableCommunicationStepSize=str(m.variable_step).lower(),
                 canInterpolateInputs="false", maxOutputDerivativeOrder=0,
                 canRunAsynchronuously="false", canBeInstantiatedOnlyOncePerProcess="false",
                 canNotUseMemoryManagementFunctions="false", canGetAndSetFMUstate="false",
                 canSerializeFMUstate="false", providesDirectionalDerivative="false") + ">",
             "    <SourceFiles>"]
    lines += [f"      <File {_attrs(name=f)}/>" for f in source_files]
    lines += ["    </SourceFiles>", "  </CoSimulation>", "  <UnitDefinitions>"]
    for unit in m.units():
        base = _attrs(**{k: v for k, v in si_exponents(unit).items()})
        lines.append(f"    <Unit {_attrs(name=unit)}><BaseUnit{' ' + base if base else ''}/>"
                     "</Unit>")
    lines += ["  </UnitDefinitions>", "  <LogCategories>"]
    lines += [f"    <Category {_attrs(name=n, description=d)}/>" for n, d in LOG_CATEGORIES]
    lines += ["  </LogCategories>",
              f"  <DefaultExperiment {_attrs(startTime=0, stepSize=_num(m.step_size))}/>",
              "  <ModelVariables>"]
    for vr, v in enumerate(m.variables):
        real = _attrs(start=None if v.start is None else _num(v.start), unit=v.unit or None,
                      min=None if v.minimum is None else _num(v.minimum),
                      max=None if v.maximum is None else _num(v.maximum))
        lines += [f"    <!-- index {vr + 1} -->",
                  "    <ScalarVariable " + _attrs(
                      name=v.name, valueReference=vr, description=v.description,
                      causality=v.causality, variability=v.variability,
                      initial=v.initial if v.causality == "output" else None) + ">",
                  f"      <Real{' ' + real if real else ''}/>",
                  "    </ScalarVariable>"]
    lines += ["  </ModelVariables>", "  <ModelStructure>", "    <Outputs>"]
    inputs = [k + 1 for k, v in enumerate(m.variables) if v.causality == "input"]
    outputs = [k + 1 for k, v in enumerate(m.variables) if v.causality == "output"]
    for index in outputs:
        if m.kind == "controller":
            deps = _attrs(dependencies=" ".join(map(str, inputs)),
                          dependenciesKind=" ".join(["dependent"] * len(inputs)))
        else:
            deps = _attrs(dependencies="")
        lines.append(f'      <Unknown index="{index}" {deps}/>')
    lines += ["    </Outputs>", "    <InitialUnknowns>"]
    lines += [f'      <Unknown index="{index}"/>' for index in outputs]
    lines += ["    </InitialUnknowns>", "  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(lines)


def _c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def c_table_header(model: FmuModel, guid: str) -> str:
    """``<id>_table.h``: the variable table as C data for the FMI wrapper.

    Defines ``FMU_N_VARS``, ``FMU_VR_<BLOCK>``/``FMU_N_<BLOCK>`` of every block,
    ``FMU_GUID``, ``FMU_STEP_SIZE`` and the static arrays ``fmu_start`` (0 for
    outputs), ``fmu_name``, ``fmu_causality``, ``fmu_variability``, ``fmu_min``,
    ``fmu_max`` and ``fmu_range`` (bit 1: minimum, 2: strict minimum, 4: maximum).

    Parameters
    ----------
    model : FmuModel
        The FMU's variable table.
    guid : str
        The FMU's GUID (the same as in its ``modelDescription.xml``).

    Returns
    -------
    str
        The header's C text.
    """
    m = model
    n = len(m.variables)
    guard = f"{m.model_identifier.upper()}_TABLE_H"
    lines = [f"/* {m.model_identifier}_table.h: the FMU's variables, generated by smehs-sym",
             " * from the same table as modelDescription.xml (smehs_sym/codegen/fmu_table.py).",
             " * Value reference = index. Include once, in the FMI wrapper. */",
             f"#ifndef {guard}", f"#define {guard}", "",
             f"#define FMU_N_VARS {n}", f"#define FMU_GUID {_c_string(guid)}",
             f"#define FMU_MODEL_IDENTIFIER {_c_string(m.model_identifier)}",
             f"#define FMU_STEP_SIZE {_num(m.step_size)} /* s */",
             f"#define FMU_FIXED_STEP {0 if m.variable_step else 1}"]
    if m.max_substep is not None:
        lines.append(f"#define FMU_MAX_SUBSTEP {_num(m.max_substep)} /* s */")
    for block, (first, count) in m.blocks().items():
        lines += [f"#define FMU_VR_{block.upper()} {first}", f"#define FMU_N_{block.upper()} "
                  f"{count}"]
    codes = {c: k for k, c in enumerate(CAUSALITIES)}
    var_codes = {c: k for k, c in enumerate(VARIABILITIES)}
    lines += ["", "enum { FMU_PARAMETER = 0, FMU_INPUT = 1, FMU_OUTPUT = 2 };",
              "enum { FMU_FIXED = 0, FMU_TUNABLE = 1, FMU_DISCRETE = 2, FMU_CONTINUOUS = 3 };",
              "", "static const fmi2Real fmu_start[FMU_N_VARS] = {"]
    lines += [f"  {_num(0.0 if v.start is None else v.start)}, /* {vr} {v.name} */"
              for vr, v in enumerate(m.variables)]
    lines += ["};", "static const char* const fmu_name[FMU_N_VARS] = {"]
    lines += [f"  {_c_string(v.name)}," for v in m.variables]
    lines += ["};", "static const unsigned char fmu_causality[FMU_N_VARS] = {"]
    lines += ["  " + ", ".join(str(codes[v.causality]) for v in m.variables), "};",
              "static const unsigned char fmu_variability[FMU_N_VARS] = {",
              "  " + ", ".join(str(var_codes[v.variability]) for v in m.variables), "};",
              "static const unsigned char fmu_range[FMU_N_VARS] = {",
              "  " + ", ".join(str((v.minimum is not None) * 1 + v.strict_minimum * 2
                                   + (v.maximum is not None) * 4) for v in m.variables), "};",
              "static const fmi2Real fmu_min[FMU_N_VARS] = {",
              "  " + ", ".join(_num(v.minimum or 0.0) for v in m.variables), "};",
              "static const fmi2Real fmu_max[FMU_N_VARS] = {",
              "  " + ", ".join(_num(v.maximum or 0.0) for v in m.variables), "};",
              "", f"#endif /* {guard} */", ""]
    return "\n".join(lines)


@fill_from({"model_guid": _DOC_MODEL_GUID})
def fuzz_table_text(model: FmuModel, guid: str) -> str:
    """The table as plain text for ``codegen/host/fmu_fuzz.c``.

    Line 1: ``kind n_vars step_size max_substep guid``; then per variable
    ``causality variability range_bits minimum maximum start block`` (codes as in
    :func:`c_table_header`).

    Parameters
    ----------
    {{model_guid}}

    Returns
    -------
    str
        The text, one line per variable after the first, ending in a newline.
    """
    m = model
    lines = [f"{m.kind} {len(m.variables)} {m.step_size!r} {m.max_substep or 0.0!r} {guid}"]
    for v in m.variables:
        bits = (v.minimum is not None) * 1 + v.strict_minimum * 2 + (v.maximum is not None) * 4
        lines.append(f"{CAUSALITIES.index(v.causality)} {VARIABILITIES.index(v.variability)} "
                     f"{bits} {v.minimum or 0.0!r} {v.maximum or 0.0!r} "
                     f"{0.0 if v.start is None else v.start!r} {v.block}")
    return "\n".join(lines) + "\n"


def variable_table_markdown(model: FmuModel) -> str:
    """The variables as a Markdown table (for ``docs/fmu.md`` and next to the FMU).

    Parameters
    ----------
    model : FmuModel
        The FMU's variable table.

    Returns
    -------
    str
        A header and one row per variable (value reference, name, causality,
        variability, start, unit, range, description), ending in a newline.
    """
    rows = ["| VR | name | causality | variability | start | unit | range | description |",
            "|---:|---|---|---|---:|---|---|---|"]
    for vr, v in enumerate(model.variables):
        start = "" if v.start is None else f"{v.start:.6g}"
        desc = v.description.replace("|", "\\|")
        rows.append(f"| {vr} | `{v.name}` | {v.causality} | {v.variability} | {start} | "
                    f"{v.unit} | {v.rule()} | {desc} |")
    return "\n".join(rows) + "\n"
