"""How fast smehs-sym is against what a user would otherwise write, side by side.

Usage: smehs-sym bench [--quick] [--format text|csv|json|markdown] [--only CASE ...]
       [--write docs/benchmarks.md]   (make bench)

Every figure is the median of repeated runs of the toolkit path and of a real
alternative (:mod:`smehs_sym.benchmarks`), their ratio and the target of issue 7; each
baseline is first checked to compute the same answer.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from smehs_sym.benchmarks.harness import (
    NotAvailableError,
    Settings,
    _peak_rss_mib_self,
    document,
    format_text,
    machine_description,
)
from smehs_sym.benchmarks.memory import MEMORY_CASES
from smehs_sym.benchmarks.results_doc import (
    BEGIN,
    END,
    git_commit,
    load_average,
    results_markdown,
)
from smehs_sym.benchmarks.suite import CASES, run_cases
from smehs_sym.cli.common import OneLineParser, add_allow_unusual_option
from smehs_sym.cli.output import add_output_options, check_output, emit, parameters_of
from smehs_sym.generated_block import check_block, replace_block


def main(argv: list[str] | None = None) -> int:
    """``smehs-sym bench``: run the benchmark cases and print the figures.

    With the hidden ``--memory-case NAME`` it runs one memory case in this process and
    prints its result and peak RSS (MiB) as one JSON line (the parent measures memory
    case by case that way).

    Parameters
    ----------
    argv : list of str or None
        ``--quick``, ``--only CASE``, ``--write FILE``; None: ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit status: 0, or 3 when the memory case's alternative is not installed.

    Raises
    ------
    ArgumentsError
        For bad options (exit 2).
    """
    parser = OneLineParser(prog="smehs-sym bench",
                           description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="shorter horizons and fewer points, for a smoke test")
    add_output_options(parser)
    parser.add_argument("--only", action="append", choices=sorted(CASES) or None,
                        help="run only this case (repeatable)")
    parser.add_argument("--memory-case", choices=sorted(MEMORY_CASES) or None,
                        help=argparse.SUPPRESS)
    parser.add_argument("--write", metavar="FILE", type=Path, default=None,
                        help="also write the dated results table (machine, commit, every "
                             "figure with target and met) into FILE between its generated "
                             "markers, e.g. docs/benchmarks.md")
    add_allow_unusual_option(parser)
    args = parser.parse_args(argv)
    check_output(args, 1)
    if args.write is not None:
        try:
            check_block(args.write, BEGIN, END)
        except ValueError as exc:
            parser.error(f"--write {exc}")
    settings = Settings.quick_settings() if args.quick else Settings.full()
    if args.memory_case:
        try:
            result = MEMORY_CASES[args.memory_case](settings)
        except NotAvailableError as exc:
            print(str(exc), file=sys.stderr)
            return 3
        result["peak_rss_mib"] = _peak_rss_mib_self()
        print(json.dumps(result))
        return 0
    commit, load_before, t0 = git_commit(), load_average(), time.perf_counter()
    report = run_cases(settings, args.only)
    machine = machine_description()
    if args.write is not None:
        command = "smehs-sym bench" + (" --quick" if args.quick else "") + "".join(
            f" --only {c}" for c in args.only or ()) + f" --write {args.write}"
        replace_block(args.write, BEGIN, END, results_markdown(
            report.figures, machine, settings, commit, time.perf_counter() - t0,
            load_before, load_average(), command))
    doc = document(report.figures, machine, settings, report.notes,
                   parameters_of(args, drop=("format", "out", "memory_case", "write")))
    return emit(args, doc, {"text": lambda: format_text(report.figures, machine, settings,
                                                        report.notes)})
