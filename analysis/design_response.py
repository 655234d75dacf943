"""What the BSTDNDO gains promise after a load drop, and what the rig does to it.

Usage: python analysis/design_response.py [--write docs/controllers.md]

Prints the tables of :func:`smehs_sym.paper.design_study.design_study` as Markdown
(about two minutes of simulation); with ``--write FILE`` replaces the generated block
of FILE (between the markers of :mod:`smehs_sym.report.design_table`) instead.
"""

import argparse
import sys
from pathlib import Path

from smehs_sym.atomic import replacing_file
from smehs_sym.report.design_table import BEGIN, END, design_markdown


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", type=Path, help="Markdown file with the markers")
    args = parser.parse_args()
    if args.write is not None:
        if not args.write.is_file():
            print(f"error: --write {str(args.write)!r}: no such file (give the Markdown "
                  "file that holds the generated block, e.g. docs/controllers.md)",
                  file=sys.stderr)
            return 2
        text = args.write.read_text()
        if BEGIN not in text or END not in text.split(BEGIN, 1)[-1]:
            print(f"error: {args.write}: no '{BEGIN}' ... '{END}' block to replace",
                  file=sys.stderr)
            return 2
    # Imported once the arguments are checked: a refusal does not load the simulator.
    from smehs_sym.paper.design_study import design_study

    block = design_markdown(design_study())
    if args.write is None:
        sys.stdout.write(block)
        return 0
    head, rest = text.split(BEGIN, 1)
    tail = rest.split(END, 1)[1]
    with replacing_file(args.write) as tmp:
        Path(tmp).write_text(head + block.rstrip("\n") + tail)
    return 0


if __name__ == "__main__":
    sys.exit(main())
