"""What the C generator produces, as data: its names and checks, the manifest of a
generated folder, and recorded input sequences for the C drivers.

Nothing here writes C; :mod:`smehs_sym.codegen.generate` does, and
:mod:`smehs_sym.codegen.toolchain` builds and measures it.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from string import Template

import casadi as ca
import numpy as np

from smehs_sym.controllers.base import DiscreteController
from smehs_sym.plant.model import OUTPUTS

PRECISIONS: tuple[str, ...] = ("double", "float")
"""Supported scalar types of the generated code."""

CONTROLLER_ONLY_DOC = """\
Parameters
----------
controller : DiscreteController
    The controller.

Returns
-------"""
"""The ``Parameters`` and ``Returns`` heads of the codegen functions of a controller alone
(each names its own return value after it; :mod:`smehs_sym.docstrings`)."""

SAFE_COMMAND: tuple[float, float] = (0.0, 0.0)
"""Valve commands the C wrapper applies when a step result is unusable (both closed)."""

FAULT_DIAGNOSTIC = "fault"
"""Name of the diagnostic that flags a faulty sample (``smehs_sym.controllers.base``); the
C wrapper sets it to 1 when it falls back to the safe command."""

_C_IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")

_C_KEYWORDS = frozenset(
    "auto break case char const continue default do double else enum extern float for "
    "goto if inline int long register restrict return short signed sizeof static struct "
    "switch typedef union unsigned void volatile while _Bool _Complex _Imaginary".split()
)

_MAX_PREFIX_LENGTH = 24


class CodegenError(ValueError):
    """Bad input to the C generator (the message names the offending item)."""


def validate_prefix(prefix: str) -> str:
    """Check that ``prefix`` is a usable C identifier prefix and return it.

    Parameters
    ----------
    prefix : str
        The prefix of every generated C name (``P`` in ``P_ctrl_step``).

    Returns
    -------
    str
        ``prefix`` unchanged.

    Raises
    ------
    CodegenError
        If it is not a C identifier, is a C keyword, starts with ``casadi``/``__`` or
        is longer than 24 characters.
    """
    if not isinstance(prefix, str) or not _C_IDENTIFIER.match(prefix):
        raise CodegenError(
            f"prefix {prefix!r} is not a C identifier (must match "
            f"^[A-Za-z_][A-Za-z0-9_]*$)"
        )
    if prefix in _C_KEYWORDS:
        raise CodegenError(f"prefix {prefix!r} is a C keyword")
    if prefix.lower().startswith("casadi") or prefix.startswith("__"):
        raise CodegenError(
            f"prefix {prefix!r} is reserved (names starting with 'casadi' or '__')"
        )
    if len(prefix) > _MAX_PREFIX_LENGTH:
        raise CodegenError(
            f"prefix {prefix!r} is longer than {_MAX_PREFIX_LENGTH} characters"
        )
    return prefix


def validate_precision(precision: str) -> str:
    """Check that ``precision`` is ``'double'`` or ``'float'`` and return it.

    Parameters
    ----------
    precision : str
        The scalar type of the generated code.

    Returns
    -------
    str
        ``precision`` unchanged.

    Raises
    ------
    CodegenError
        If it is not one of :data:`PRECISIONS`.
    """
    if precision not in PRECISIONS:
        raise CodegenError(
            f"precision {precision!r} is not supported; choose one of {PRECISIONS}"
        )
    return precision


def c_name(name: str) -> str:
    """A signal/parameter name as a C identifier (non-identifier characters → ``_``).

    Parameters
    ----------
    name : str
        The name.

    Returns
    -------
    str
        The name with every character outside ``[A-Za-z0-9_]`` replaced by ``_``, ``_``
        put before a leading digit (or an empty name), ``_`` appended to a C keyword.
    """
    out = re.sub(r"[^A-Za-z0-9_]", "_", name)
    if not out or out[0].isdigit():
        out = "_" + out
    if out in _C_KEYWORDS:
        out += "_"
    return out


def _c_names(names: Sequence[str], what: str) -> tuple[str, ...]:
    out = tuple(c_name(n) for n in names)
    seen: dict[str, str] = {}
    for original, name in zip(names, out):
        if name in seen:
            raise CodegenError(
                f"{what} names {seen[name]!r} and {original!r} both map to the C name "
                f"{name!r}"
            )
        seen[name] = original
    return out


@dataclass(frozen=True)
class WorkSizes:
    """Work-array lengths of a generated CasADi Function (entries, not bytes).

    Attributes
    ----------
    sz_arg : int
        Entries of the argument pointer array.
    sz_res : int
        Entries of the result pointer array.
    sz_iw : int
        Entries of the integer work array.
    sz_w : int
        Entries of the real work array.
    """

    sz_arg: int
    sz_res: int
    sz_iw: int
    sz_w: int

    @staticmethod
    def of(function: ca.Function) -> WorkSizes:
        """The work-array lengths CasADi reports for ``function``.

        Parameters
        ----------
        function : casadi.Function
            The Function.

        Returns
        -------
        WorkSizes
            Its ``sz_arg``, ``sz_res``, ``sz_iw`` and ``sz_w``.
        """
        return WorkSizes(int(function.sz_arg()), int(function.sz_res()),
                         int(function.sz_iw()), int(function.sz_w()))

    def merged(self, other: WorkSizes) -> WorkSizes:
        """Entry-wise maximum (one set of arrays serving both Functions).

        Parameters
        ----------
        other : WorkSizes
            The other Function's lengths.

        Returns
        -------
        WorkSizes
            The larger of each length.
        """
        return WorkSizes(max(self.sz_arg, other.sz_arg), max(self.sz_res, other.sz_res),
                         max(self.sz_iw, other.sz_iw), max(self.sz_w, other.sz_w))

    def bytes(self, real_size: int, int_size: int = 8, pointer_size: int = 8) -> int:
        """Bytes of the four arrays for the given scalar, integer and pointer sizes.

        Parameters
        ----------
        real_size : int
            sizeof(casadi_real), bytes (8 for double, 4 for float).
        int_size : int
            sizeof(casadi_int), bytes (default 8).
        pointer_size : int
            sizeof a pointer, bytes (default 8).

        Returns
        -------
        int
            (sz_arg + sz_res)·pointer_size + sz_iw·int_size + sz_w·real_size, bytes.
        """
        return ((self.sz_arg + self.sz_res) * pointer_size + self.sz_iw * int_size
                + self.sz_w * real_size)


@dataclass(frozen=True)
class GeneratedCode:
    """What :func:`generate_c` wrote.

    Attributes
    ----------
    directory : Path
        The output folder.
    prefix, precision : str
        C prefix and scalar type.
    controller_name : str
        ``DiscreteController.name``.
    sample_time : float
        Ts, s.
    controller_sources : tuple[str, ...]
        The firmware library's C files (API and CasADi controller), relative names.
    plant_sources : tuple[str, ...]
        The plant model's C files (software-in-the-loop).
    headers : tuple[str, ...]
        Header files.
    work : WorkSizes
        Work arrays serving both ``P_ctrl_step`` and ``P_ctrl_init``.
    n_parameters, n_states, n_references, n_diagnostics : int
        Lengths of ``pc``, ``xc``, ``r`` and ``diag``.
    parameter_fields, reference_fields, diagnostic_fields, state_fields : tuple[str, ...]
        C names of their entries.
    plant_substeps : int
        RK4 substeps of ``P_plant_step`` per call.
    """

    directory: Path
    prefix: str
    precision: str
    controller_name: str
    sample_time: float
    controller_sources: tuple[str, ...]
    plant_sources: tuple[str, ...]
    headers: tuple[str, ...]
    work: WorkSizes
    n_parameters: int
    n_states: int
    n_references: int
    n_diagnostics: int
    parameter_fields: tuple[str, ...]
    reference_fields: tuple[str, ...]
    diagnostic_fields: tuple[str, ...]
    state_fields: tuple[str, ...]
    plant_substeps: int

    @property
    def real_size(self) -> int:
        """sizeof(casadi_real) in bytes."""
        return 8 if self.precision == "double" else 4

    def path(self, name: str) -> Path:
        """Absolute path of a generated file.

        Parameters
        ----------
        name : str
            The file's name relative to the output folder.

        Returns
        -------
        pathlib.Path
            ``directory / name``.
        """
        return self.directory / name

    @staticmethod
    def load(directory: str | Path) -> GeneratedCode:
        """Read the manifest of a folder written by :func:`generate_c`.

        Parameters
        ----------
        directory : str or pathlib.Path
            The generated folder (it holds ``manifest.json``).

        Returns
        -------
        GeneratedCode
            The manifest's data, ``directory`` set to the folder given.

        Raises
        ------
        CodegenError
            If the manifest cannot be read or parsed.
        """
        directory = Path(directory)
        try:
            data = json.loads((directory / "manifest.json").read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise CodegenError(f"{directory} is not a generated C folder: {exc}") from exc
        for extra in ("parameter_names", "parameter_values", "plant_parameters",
                      "state_guard"):
            data.pop(extra, None)
        data["directory"] = directory
        data["work"] = WorkSizes(**data["work"])
        for key in ("controller_sources", "plant_sources", "headers", "parameter_fields",
                    "reference_fields", "diagnostic_fields", "state_fields"):
            data[key] = tuple(data[key])
        return GeneratedCode(**data)


def _check_controller(controller: DiscreteController) -> None:
    step, init = controller.step, controller.init
    n_y = len(OUTPUTS)
    want = {
        "step inputs": (step.n_in(), 4), "step outputs": (step.n_out(), 3),
        "init inputs": (init.n_in(), 3), "init outputs": (init.n_out(), 1),
    }
    for what, (got, expected) in want.items():
        if got != expected:
            raise CodegenError(f"{controller.name}: {what}: {got}, expected {expected}")
    sizes = {
        "xc": (step.numel_in(0), len(controller.state_names)),
        "y": (step.numel_in(1), n_y),
        "r": (step.numel_in(2), len(controller.reference_names)),
        "pc": (step.numel_in(3), len(controller.parameter_names)),
        "u": (step.numel_out(0), 2),
        "xc_next": (step.numel_out(1), len(controller.state_names)),
        "diag": (step.numel_out(2), len(controller.diagnostic_names)),
        "init y0": (init.numel_in(0), n_y),
        "init r0": (init.numel_in(1), len(controller.reference_names)),
        "init pc": (init.numel_in(2), len(controller.parameter_names)),
        "init xc0": (init.numel_out(0), len(controller.state_names)),
    }
    for what, (got, expected) in sizes.items():
        if got != expected:
            raise CodegenError(
                f"{controller.name}: {what} has {got} entries, its names say {expected}"
            )
    if controller.parameter_units and (len(controller.parameter_units)
                                       != len(controller.parameter_names)):
        raise CodegenError(f"{controller.name}: parameter units and names differ in length")
    if controller.parameters.size != len(controller.parameter_names):
        raise CodegenError(f"{controller.name}: parameter vector and names differ in length")
    if not np.all(np.isfinite(controller.parameters)):
        bad = [n for n, v in zip(controller.parameter_names, controller.parameters)
               if not math.isfinite(v)]
        raise CodegenError(f"{controller.name}: parameters {bad} are not finite")
    if not (controller.sample_time > 0 and math.isfinite(controller.sample_time)):
        raise CodegenError(
            f"{controller.name}: sample_time = {controller.sample_time!r} s must be positive"
        )


@dataclass(frozen=True)
class InputSequence:
    """Measurements and references of consecutive samples (a recording).

    Attributes
    ----------
    y : np.ndarray
        (N, 3) measurements (x_L, p1, p2), m, Pa, Pa.
    r : np.ndarray
        (N, n_r) references.
    """

    y: np.ndarray
    r: np.ndarray

    def __post_init__(self) -> None:
        y = np.atleast_2d(np.asarray(self.y, dtype=float))
        r = np.asarray(self.r, dtype=float)
        if r.ndim == 1:
            r = r.reshape(-1, 1) if r.size == y.shape[0] else r.reshape(1, -1)
        if y.shape[1] != len(OUTPUTS) or r.shape[0] != y.shape[0]:
            raise ValueError(
                f"input sequence: y must be (N, {len(OUTPUTS)}) and r (N, n_r); "
                f"got {y.shape} and {r.shape}"
            )
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "r", r)

    def __len__(self) -> int:
        return int(self.y.shape[0])

    def to_csv(self, path: str | Path, reference_names: Sequence[str]) -> None:
        """Write ``x_L,p1,p2,<references>`` rows, full precision (``%.17g``).

        Parameters
        ----------
        path : str or pathlib.Path
            The CSV file to write (a header line, then one row per sample).
        reference_names : sequence of str
            The header names of the reference columns.
        """
        header = ",".join(list(OUTPUTS.names) + list(reference_names))
        np.savetxt(path, np.hstack([self.y, self.r]), delimiter=",", header=header,
                   comments="", fmt="%.17g")


def render_template(name: str, /, *, package: str = "smehs_sym.codegen",
                    folder: str = "templates", **values: object) -> str:
    """The C template ``<folder>/<name>`` of ``package`` with its ``${...}`` filled in.

    The template is package data; the placeholders are filled from ``values``.

    Parameters
    ----------
    name : str
        The template's file name.
    package : str
        The package holding the templates (default ``smehs_sym.codegen``).
    folder : str
        Their folder inside the package (default ``templates``).
    **values : object
        The placeholders' values (each written with ``str``).

    Returns
    -------
    str
        The filled-in text.

    Raises
    ------
    KeyError
        Naming a placeholder that ``values`` does not give.
    """
    text = resources.files(package).joinpath(folder, name).read_text(encoding="utf-8")
    return Template(text).substitute({k: str(v) for k, v in values.items()})
