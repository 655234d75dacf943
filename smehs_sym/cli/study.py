"""``smehs-sym bode`` and ``smehs-sym locus``: a study of the paper's operating point, its
tables printed and, with ``--plot DIR``, its figures written (PNG and SVG).

    smehs-sym bode|locus [--format text|csv|json|markdown] [--out DIR] [--plot DIR]
                         [--fast] [--params FILE.toml]

``bode``: valve command u1 → rod position x_L of the full plant; the dynamic compliance
f_L → x_L without and with the ideal ADS; the paper-gain BSTDNDO loop broken at u1
(margins, bandwidth of x_d → x_L). ``locus``: the K_a locus by two routes (parameter
locus of the ideal-ADS linearisation and python-control's root locus of 1 + K_a·G(s)),
the poles of the full plant along the stroke and the load, and of the linearised
sampled loop as k1, k2, k3 vary; the paper's operating point and gains are marked.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from matplotlib.figure import Figure

from smehs_sym.cli.common import OneLineParser, add_params_option, load_rig, output_folder
from smehs_sym.cli.output import add_output_options, check_output, emit, parameters_of
from smehs_sym.paper.bode_study import bode_study
from smehs_sym.paper.constants import PAPER_POINT
from smehs_sym.paper.locus_study import locus_study
from smehs_sym.plant.operating_point import OperatingPointError, solve_operating_point
from smehs_sym.presentation import bode as bode_report
from smehs_sym.presentation import locus as locus_report
from smehs_sym.presentation.document import save_figures
from smehs_sym.presentation.output import Document
from smehs_sym.presentation.table import Table


@dataclass(frozen=True)
class Study:
    """A study tool: what it computes, shows and says is missing.

    Attributes
    ----------
    description : str
        The command's description in ``--help``.
    fast_help : str
        Help text of its ``--fast`` option (what it makes smaller).
    compute : callable
        ``compute(rig, fast=...)`` -> the study's result.
    tables : callable
        Result -> the tables to print.
    figures : callable
        Result -> ``(name, caption, Figure)`` triples for ``--plot``.
    missing : str
        Attribute of the result that says why a part could not be computed (or None).
    sentences : callable or None
        Result -> the sentences printed under the tables (generated from the numbers).
    """

    description: str
    fast_help: str
    compute: Callable[..., object]
    tables: Callable[[object], Sequence[Table]]
    figures: Callable[[object], list[tuple[str, str, Figure]]]
    missing: str
    """Attribute of the result that says why a part could not be computed (or None)."""
    sentences: Callable[[object], Sequence[str]] | None = None
    """Result -> the sentences printed under the tables (generated from the numbers)."""


STUDIES: dict[str, Study] = {
    "bode": Study("Bode diagrams of the linearised rig and the margins of the BSTDNDO loop.",
                  "fewer frequency points", bode_study, bode_report.tables,
                  bode_report.figures, "loop_unavailable", bode_report.crossing_sentences),
    "locus": Study("Pole loci of the linearised rig: ADS gain K_a, rod position, load, "
                   "backstepping gains.", "fewer points on every locus", locus_study,
                   locus_report.tables, locus_report.figures, "gain_unavailable"),
}


def run_study(name: str, argv: list[str] | None = None) -> int:
    """Parse the study options, compute the study, print its tables, say on stderr what
    could not be computed, and write the figures if asked.

    Parameters
    ----------
    name : str
        ``"bode"`` or ``"locus"`` (a key of :data:`STUDIES`).
    argv : list of str or None
        The options of that study (``--plot DIR``, ``--fast``, the operating
        point, the output format); None: ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit status, 0.

    Raises
    ------
    OperatingPointError
        If the rig cannot hold the paper's operating point (the message says so).
    ArgumentsError
        For bad options.
    """
    study = STUDIES[name]
    parser = OneLineParser(prog=f"smehs-sym {name}", description=study.description)
    add_output_options(parser)
    parser.add_argument("--plot", metavar="DIR", default=None, type=output_folder,
                        help="also write the figures (PNG and SVG) into DIR")
    parser.add_argument("--fast", action="store_true", help=study.fast_help)
    add_params_option(parser)
    args = parser.parse_args(argv)
    check_output(args, 2)
    rig = load_rig(args.params, args.allow_unusual)
    try:  # the paper's point first: a rig that cannot hold it fails at once
        solve_operating_point(PAPER_POINT.position, PAPER_POINT.velocity,
                              PAPER_POINT.load_force, PAPER_POINT.p2, rig)
        analysis = study.compute(rig, fast=args.fast)
    except OperatingPointError as exc:
        raise OperatingPointError(
            f"{exc} (the {name} study runs at the paper's operating point, "
            f"{PAPER_POINT.load_force:g} N at x_L = {PAPER_POINT.position:g} m with p2 = "
            f"{PAPER_POINT.p2:g} Pa, which this rig cannot hold)") from None
    why = getattr(analysis, study.missing)
    said = tuple(study.sentences(analysis)) if study.sentences else ()
    notes = said + ((f"not available: {why}",) if why else ())
    emit(args, Document(parser.prog, parameters_of(args), study.tables(analysis), notes))
    if why:
        print(f"(not available: {why})", file=sys.stderr)
    if args.plot:
        for path in save_figures(study.figures(analysis), Path(args.plot)):
            print(f"wrote {path}", file=sys.stderr)
    return 0


def bode(argv: list[str] | None = None) -> int:
    """``smehs-sym bode``.

    Parameters
    ----------
    argv : list of str or None
        Options of ``smehs-sym bode``, as for :func:`run_study`.

    Returns
    -------
    int
        As :func:`run_study`: 0 once the Bode study is printed.

    Raises
    ------
    ArgumentsError
        For bad options (exit 2).
    """
    return run_study("bode", argv)


def locus(argv: list[str] | None = None) -> int:
    """``smehs-sym locus``.

    Parameters
    ----------
    argv : list of str or None
        Those of ``smehs-sym locus`` (:func:`run_study`).

    Returns
    -------
    int
        0, the loci printed (and drawn with ``--plot``).

    Raises
    ------
    ArgumentsError
        For bad options (exit 2).
    """
    return run_study("locus", argv)
