"""``--format`` and ``--out`` of every command, and printing a result in the format asked.

``--format json`` prints one document of the ``smehs-sym/1`` schema
(:mod:`smehs_sym.presentation.output`, docs/outputs.md); ``--format csv`` prints the one table,
or with ``--out DIR`` writes one file per table (``DIR/<table>.csv``); ``text`` and
``markdown`` are for reading.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Mapping

from smehs_sym.cli.common import add_params_option, load_rig, output_folder
from smehs_sym.plant.params import RigParameters
from smehs_sym.presentation.output import Document, csv_needs_folder, render
from smehs_sym.presentation.table import FORMATS


def add_output_options(parser: argparse.ArgumentParser, *, out: bool = True) -> None:
    """Add ``--format text|csv|json|markdown`` and (``out``) ``--out DIR``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    out : bool
        Add ``--out DIR`` (False for a command with its own ``--out``).
    """
    parser.add_argument("--format", choices=FORMATS, default="text",
                        help="text or markdown to read; json: one document of the "
                             "smehs-sym/1 schema (docs/outputs.md); csv: one table, or "
                             "with --out DIR one file per table")
    if out:
        parser.add_argument("--out", metavar="DIR", type=output_folder, default=None,
                            help="with --format csv: write DIR/<table>.csv, one file per "
                                 "table")


def check_output(args: argparse.Namespace, tables: int) -> None:
    """Refuse ``--format csv`` of several tables without ``--out`` before computing.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (``format``, ``out``).
    tables : int
        How many tables the command writes (at least).
    """
    out = getattr(args, "out", None)
    if args.format == "csv" and tables > 1 and out is None:
        raise ValueError(csv_needs_folder(tables))
    if out is not None and args.format != "csv":
        raise ValueError(f"--out {str(out)!r} is for --format csv (one file per table); "
                         f"--format {args.format} prints to stdout")


def parse_rig_command(parser: argparse.ArgumentParser, argv: list[str] | None,
                      tables: int) -> tuple[argparse.Namespace, RigParameters]:
    """Finish a command that computes on one rig: add the output options and
    ``--params``/``--allow-unusual`` last, parse, check the output choice
    (:func:`check_output`), then load the rig.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser, its own options added.
    argv : list of str or None
        The arguments; None: ``sys.argv[1:]``.
    tables : int
        How many tables the command writes (at least).

    Returns
    -------
    args : argparse.Namespace
        The parsed options.
    rig : RigParameters
        The paper's rig, or the one of ``--params``.
    """
    add_output_options(parser)
    add_params_option(parser)
    args = parser.parse_args(argv)
    check_output(args, tables)
    return args, load_rig(args.params, args.allow_unusual)


def parameters_of(args: argparse.Namespace, drop: tuple[str, ...] = ("format", "out"),
                  resolved: Mapping[str, object] | None = None) -> dict[str, object]:
    """The parsed options as the ``parameters`` of a document (output options dropped),
    with the defaults the command filled in (an option left unset is None in ``args``).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    drop : tuple of str
        Options that only choose the output.
    resolved : mapping, optional
        The values the command used for options left unset (or derived from them).

    Returns
    -------
    dict
        Option name (``_`` for ``-``) to value.
    """
    out = {k: v for k, v in vars(args).items() if k not in drop}
    out.update(resolved or {})
    return out


def emit(args: argparse.Namespace, doc: Document,
         readable: Mapping[str, Callable[[], str]] | None = None) -> int:
    """Print ``doc`` in ``args.format`` (CSV files into ``args.out``); return 0.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (``format``, optional ``out``).
    doc : Document
        The result.
    readable : mapping, optional
        A command's own text or markdown, by format, instead of the tables one after
        the other.

    Returns
    -------
    int
        The exit status, 0.
    """
    if readable and args.format in readable:
        text, paths = readable[args.format](), []
    else:
        text, paths = render(doc, args.format, getattr(args, "out", None))
    sys.stdout.write(text)
    for path in paths:
        print(f"wrote {path}", file=sys.stderr)
    return 0
