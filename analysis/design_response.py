"""What the BSTDNDO gains promise after a load drop, and what the rig does to it.

Usage: python analysis/design_response.py [--write docs/controllers.md]

Prints the tables of :func:`smehs_sym.paper.design_study.design_study` as Markdown
(about two minutes of simulation); with ``--write FILE`` replaces the generated block
of FILE (between the markers of :mod:`smehs_sym.presentation.design_table`) instead.
"""

import argparse
import sys
from pathlib import Path

from smehs_sym.generated_block import check_block, replace_block
from smehs_sym.presentation.design_table import BEGIN, END, design_markdown


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", type=Path, help="Markdown file with the markers")
    args = parser.parse_args()
    if args.write is not None:
        try:
            check_block(args.write, BEGIN, END)
        except ValueError as exc:
            print(f"error: --write {exc}", file=sys.stderr)
            return 2
    # Imported once the arguments are checked: a refusal does not load the simulator.
    from smehs_sym.paper.design_study import design_study

    block = design_markdown(design_study())
    if args.write is None:
        sys.stdout.write(block)
        return 0
    replace_block(args.write, BEGIN, END, block)
    return 0


if __name__ == "__main__":
    sys.exit(main())
