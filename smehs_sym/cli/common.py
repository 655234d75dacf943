"""Shared helpers of the command-line tools: argument parsing and error reporting."""

from __future__ import annotations

import argparse
import contextvars
import math
import os
import re
import shutil
import sys
import tempfile
import warnings
from collections.abc import Callable
from pathlib import Path

from smehs_sym.paper.constants import PAPER_POINT
from smehs_sym.plant.operating_point import (
    OperatingPoint,
    OperatingPointError,
    solve_operating_point,
)
from smehs_sym.plant.params import (
    PAPER_RIG,
    RigParameters,
    UnusualParameterWarning,
    set_allow_unusual,
)
from smehs_sym.presentation.parameter_docs import shared_doc


def load_rig(path: str | None, allow_unusual: bool = False) -> RigParameters:
    """The paper rig, or the parameters of a TOML file (errors name the file and field).

    With ``allow_unusual`` (``--allow-unusual``), values outside their plausible range
    pass with one warning line each on stderr, and so do the rigs and gains the command
    derives later in its run (:func:`run_cli` gives every run a context of its own).

    Parameters
    ----------
    path : str or None
        The TOML file, or None for the paper rig.
    allow_unusual : bool
        Accept values outside the plausible ranges with a warning.

    Returns
    -------
    RigParameters
        The rig.
    """
    if allow_unusual:
        set_allow_unusual(True)
    if path is None:
        return PAPER_RIG
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UnusualParameterWarning)
        rig = RigParameters.load_toml(Path(path))
    for w in caught:
        print(f"warning: {path}: {w.message} (accepted: --allow-unusual)", file=sys.stderr)
    if caught:
        warnings.simplefilter("ignore", UnusualParameterWarning)  # said once is enough
    return rig


def check_values(option: str, values, unit: str, ok: Callable[[float], bool],
                 what: str) -> None:
    """Refuse the first of ``values`` that is not finite or fails ``ok``, in one line
    naming the option, the value and its unit.

    Parameters
    ----------
    option : str
        The option as the user typed it, e.g. ``"--added-mass"``.
    values : iterable of float
        Its values (one, or several for ``nargs="+"``).
    unit : str
        Their SI unit.
    ok : callable
        ``ok(value) -> bool``: the rule of the quantity.
    what : str
        The rule in words, e.g. ``"finite and >= 0"``.

    Raises
    ------
    ValueError
        ``"--added-mass = -5.0 kg must be finite and >= 0 (...)"``.
    """
    for v in values:
        if not (math.isfinite(v) and ok(v)):
            raise ValueError(f"{option} = {v!r} {unit} must be {what}")


ADDED_MASS_RULE = ("finite and >= 0 (the ADS adds the mass m_a to the rod's; 0: no ADS; "
                   "a negative value would remove mass and is no active damping)")
"""How ``--ka`` / ``--added-mass`` are checked, in words (every command the same)."""


def check_ads_options(args: argparse.Namespace, ka_unit: str = "Pa*s^2/m") -> None:
    """Refuse a negative or non-finite ``--ka`` or ``--added-mass`` (either may be
    absent from ``args``, one value or a list).

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments.
    ka_unit : str
        The unit of ``--ka`` for the message.

    Raises
    ------
    ValueError
        Naming the option, the value and its unit.
    """
    for option, unit in (("ka", ka_unit), ("added_mass", "kg")):
        value = getattr(args, option, None)
        if value is None:
            continue
        check_values(f"--{option.replace('_', '-')}",
                     value if isinstance(value, (list, tuple)) else [value], unit,
                     lambda v: v >= 0.0, ADDED_MASS_RULE)


POINT_OPTIONS: tuple[tuple[str, str, str, str], ...] = (
    ("--position", "position", "m", "rod position"),
    ("--velocity", "velocity", "m/s", "rod velocity"),
    ("--load", "load_force", "N", "load force opposing extension"),
    ("--p2", "p2", "Pa", "meter-out pressure"),
)
"""The operating-point options: option, field of ``PAPER_POINT``, unit, meaning."""


@shared_doc
def add_point_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--position --velocity --load --p2`` (default: the paper's point).

    {{parser}}
    """
    for option, name, unit, meaning in POINT_OPTIONS:
        parser.add_argument(option, type=float, default=None, dest=name,
                            help=f"{meaning}, {unit} (default: the paper's, "
                                 f"{getattr(PAPER_POINT, name):g} {unit})")


def solve_point(args: argparse.Namespace, rig: RigParameters) -> OperatingPoint:
    """The operating point of the ``add_point_options`` options on ``rig``.

    A point that cannot exist is an error naming the defaults the user did not set
    (the paper's 50 kN need more than a weaker rig's supply), so that the message says
    which option to give.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments of a parser with :func:`add_point_options`.
    rig : RigParameters
        The rig.

    Returns
    -------
    OperatingPoint
        The steady state.

    Raises
    ------
    OperatingPointError
        If it cannot exist.
    """
    values = {name: (getattr(PAPER_POINT, name) if getattr(args, name) is None
                     else getattr(args, name)) for _, name, _, _ in POINT_OPTIONS}
    try:
        return solve_operating_point(values["position"], values["velocity"],
                                     values["load_force"], values["p2"], rig)
    except OperatingPointError as exc:
        defaults = [f"{option} {values[name]:g} {unit}"
                    for option, name, unit, _ in POINT_OPTIONS if getattr(args, name) is None]
        if not defaults:
            raise
        raise OperatingPointError(
            f"{exc} (at the paper's defaults {', '.join(defaults)}: give the options "
            "for this rig)") from None


@shared_doc
def add_params_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--params FILE.toml`` and ``--allow-unusual``.

    {{parser}}
    """
    parser.add_argument(
        "--params", metavar="FILE.toml", default=None,
        help="rig parameter file (TOML, [rig] table; default: the paper's rig)",
    )
    add_allow_unusual_option(parser)


@shared_doc
def add_allow_unusual_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--allow-unusual`` (values outside the plausible ranges pass with a warning).

    {{parser}}
    """
    parser.add_argument(
        "--allow-unusual", action="store_true",
        help="accept parameters outside their plausible ranges (e.g. a 2 GPa "
             "supply) with a warning instead of refusing them as a likely unit mistake",
    )


def controller_names(text: str) -> tuple[str, ...]:
    """An argparse ``type`` for ``--controllers``: comma-separated controller names,
    checked against :func:`smehs_sym.paper.controllers.controller_specs`.

    Parameters
    ----------
    text : str
        The option's value, e.g. ``"bstdndo,smc"`` (blanks and empty items ignored).

    Returns
    -------
    tuple of str
        The controllers' names, in the order given.

    Raises
    ------
    argparse.ArgumentTypeError
        Naming an unknown controller (argparse names the option in the message).
    """
    from smehs_sym.paper.controllers import controller_specs  # heavy: only when parsed

    names = tuple(n.strip() for n in text.split(",") if n.strip())
    try:
        return tuple(s.name for s in controller_specs(names))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


@shared_doc
def output_folder(text: str) -> Path:
    """An argparse ``type`` for an output folder (``--out``, ``--plot``), checked before
    anything is computed (argparse names the option in the message).

    The folder must be a folder or creatable, and writable: a probe folder is made and
    removed in it (or in its nearest existing parent), so that ``/proc/nope`` or a
    read-only place fails at once.

    {{option_text}}

    Returns
    -------
    Path
        The folder (not created).

    Raises
    ------
    argparse.ArgumentTypeError
        If it is not a folder or cannot be written.
    """
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty path (give a folder)")
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} exists and is not a folder")
    probe_in = path
    while not probe_in.exists():
        probe_in = probe_in.parent
    if not probe_in.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r}: {str(probe_in)!r} is not a folder")
    try:
        shutil.rmtree(tempfile.mkdtemp(prefix=".smehs_probe_", dir=probe_in))
    except OSError as exc:
        raise argparse.ArgumentTypeError(
            f"{text!r}: cannot write in {str(probe_in)!r} ({exc.strerror or exc})") from None
    return path


@shared_doc
def output_file(text: str) -> Path:
    """An argparse ``type`` for an output file (``--out FILE.toml``, ``--plot FILE.png``),
    checked before anything is computed: not a folder, and its folder existing and
    writable (:func:`output_folder`).

    {{option_text}}

    Returns
    -------
    Path
        The file (not created).

    Raises
    ------
    argparse.ArgumentTypeError
        If it is a folder or its folder does not exist or cannot be written.
    """
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty path (give a file)")
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a folder (give a file)")
    if not path.parent.is_dir():  # the writers (smehs_sym.atomic) create no folders
        raise argparse.ArgumentTypeError(
            f"{text!r}: its folder {str(path.parent)!r} does not exist (create it first)")
    output_folder(str(path.parent))
    return path


class ArgumentsError(ValueError):
    """Bad command-line arguments (exit status 2, one line)."""


NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$|^-(inf|nan)$")
"""What argparse takes for a negative number rather than an option: also scientific
notation (``--load -50e3``, ``--ka -1e6``), which argparse's own pattern misses."""


class OneLineParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are one line (raised as :class:`ArgumentsError`,
    which :func:`run_cli` prints with exit status 2) instead of usage text and exit, and
    that reads negative numbers in scientific notation as values (``--load -50e3``)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBER

    @classmethod
    def command(cls, name: str, doc: str) -> OneLineParser:
        """The parser of ``smehs-sym name``, described by the first line of ``doc``.

        Parameters
        ----------
        name : str
            The subcommand (``damping``, ``energy``, ...).
        doc : str
            The command module's docstring.

        Returns
        -------
        OneLineParser
            An empty parser with ``prog`` and ``description`` set.
        """
        return cls(prog=f"smehs-sym {name}", description=doc.splitlines()[0])

    def error(self, message: str):  # noqa: D102 - argparse's hook
        """argparse's error hook: raise instead of printing usage and exiting.

        Parameters
        ----------
        message : str
            argparse's message.

        Raises
        ------
        ArgumentsError
            Always, with ``"<prog>: <message>"``.
        """
        raise ArgumentsError(f"{self.prog}: {message}")


TRACEBACK_VARIABLE = "SMEHS_SYM_TRACEBACK"
"""Set to 1 to see the traceback of a failure instead of its one-line summary."""


def _one_line_warning(show: Callable) -> Callable:
    """``warnings.showwarning`` that prints a value accepted under ``--allow-unusual`` as
    one ``warning:`` line (Python's format adds the file, line and source line) and
    leaves every other warning to ``show``."""
    def showwarning(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, UnusualParameterWarning):
            print(f"warning: {message} (accepted: --allow-unusual)", file=sys.stderr)
        else:
            show(message, category, filename, lineno, file, line)
    return showwarning


def run_cli(main: Callable[[list[str] | None], int], argv: list[str] | None = None) -> int:
    """Run ``main``; turn an error into one clear message on stderr and a non-zero exit.

    Bad input (ValueError, OSError: a parameter out of range, a file that cannot be
    read or written) exits with 2; any other failure (a simulation or build error, a
    missing compiler) with 1, its type and message on one line and a hint how to see
    the traceback (``SMEHS_SYM_TRACEBACK=1``).

    Parameters
    ----------
    main : callable
        A subcommand's ``main(argv) -> int``.
    argv : list of str or None
        Its arguments; None lets it read ``sys.argv``.

    Returns
    -------
    int
        ``main``'s exit status, or 2 (bad input) or 1 (other failure).

    Raises
    ------
    Exception
        The original error, when ``SMEHS_SYM_TRACEBACK=1`` and it is not bad input.
    """
    try:
        # A context of its own: --allow-unusual holds for this run only.
        with warnings.catch_warnings():
            warnings.showwarning = _one_line_warning(warnings.showwarning)
            return contextvars.copy_context().run(main, argv)
    except (ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # noqa: BLE001 - summarised for the user, traceback on request
        if os.environ.get(TRACEBACK_VARIABLE) == "1":
            raise
        message = " ".join(str(exc).split()) or "(no message)"
        print(f"error: {type(exc).__name__}: {message} (set {TRACEBACK_VARIABLE}=1 for the "
              "traceback)", file=sys.stderr)
        return 1
