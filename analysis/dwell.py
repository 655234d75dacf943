"""Why u1 dwells after the §5.3 drop: the oracle bound and the controllers' figures.

Usage: python analysis/dwell.py [--runs N] [--workers K] [--write docs/controllers.md]

Prints :func:`smehs_sym.paper.dwell_study.dwell_study` as Markdown (about 5 minutes with
20 rigs on two workers); with ``--write FILE`` replaces the generated block of FILE
(between the markers of :mod:`smehs_sym.presentation.dwell_table`).
"""

import argparse
import sys
from pathlib import Path

from smehs_sym.generated_block import check_block, replace_block
from smehs_sym.paper.dwell_study import dwell_study
from smehs_sym.presentation.dwell_table import BEGIN, END, dwell_markdown


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=20, help="drawn rigs (default 20)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the drawn rigs")
    parser.add_argument("--workers", type=int, default=1, help="joblib workers")
    parser.add_argument("--write", type=Path, help="Markdown file with the markers")
    args = parser.parse_args()
    if args.runs < 0:
        print(f"error: --runs = {args.runs}: give 0 or more drawn rigs", file=sys.stderr)
        return 2
    if args.workers < 1:
        print(f"error: --workers = {args.workers}: give at least 1", file=sys.stderr)
        return 2
    if args.write is not None:
        try:
            check_block(args.write, BEGIN, END)
        except ValueError as exc:
            print(f"error: --write {exc}", file=sys.stderr)
            return 2
    block = dwell_markdown(dwell_study(args.runs, args.seed, args.workers))
    if args.write is None:
        sys.stdout.write(block)
    else:
        replace_block(args.write, BEGIN, END, block)
    return 0


if __name__ == "__main__":
    sys.exit(main())
