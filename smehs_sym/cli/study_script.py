"""The command line of the analysis scripts that regenerate a docs block from a study
over drawn rigs (``analysis/dwell.py``, ``analysis/sensor_lag.py``)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from smehs_sym.generated_block import check_block, replace_block


def drawn_rig_study_main(description: str, begin: str, end: str,
                         study: Callable[[int, int, int], str], min_runs: int = 0,
                         argv: Sequence[str] | None = None) -> int:
    """The command line of a study over drawn rigs that prints or writes one block.

    ``--runs N --seed S --workers K [--write FILE]``: bad values are one line on stderr
    and exit status 2 (a ``--write`` file without the markers too, checked before the
    study runs, so nothing is half-written).

    Parameters
    ----------
    description : str
        The script's one-line description (``--help``).
    begin, end : str
        The block's markers.
    study : callable
        ``study(runs, seed, workers) -> str``: the block's Markdown, markers included.
    min_runs : int
        The fewest drawn rigs the study accepts.
    argv : sequence of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0, or 2 for a bad argument.
    """
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--runs", type=int, default=20, help="drawn rigs (default 20)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the drawn rigs")
    parser.add_argument("--workers", type=int, default=1, help="joblib workers")
    parser.add_argument("--write", type=Path, help="Markdown file with the markers")
    args = parser.parse_args(argv)
    if args.runs < min_runs:
        print(f"error: --runs = {args.runs}: give at least {min_runs} drawn "
              f"rig{'s' if min_runs != 1 else ''}", file=sys.stderr)
        return 2
    if args.workers < 1:
        print(f"error: --workers = {args.workers}: give at least 1", file=sys.stderr)
        return 2
    if args.write is not None:
        try:
            check_block(args.write, begin, end)
        except ValueError as exc:
            print(f"error: --write {exc}", file=sys.stderr)
            return 2
    block = study(args.runs, args.seed, args.workers)
    if args.write is None:
        sys.stdout.write(block)
    else:
        replace_block(args.write, begin, end, block)
    return 0
