"""Why u1 dwells after the §5.3 drop: the oracle bound and the controllers' figures.

Usage: python analysis/dwell.py [--runs N] [--workers K] [--write docs/controllers.md]

Prints :func:`smehs_sym.paper.dwell_study.dwell_study` as Markdown (a few minutes with
20 rigs on two workers); with ``--write FILE`` replaces the generated block of FILE
(between the markers of :mod:`smehs_sym.presentation.dwell_table`).
"""

import sys

from smehs_sym.cli.study_script import drawn_rig_study_main
from smehs_sym.paper.dwell_study import dwell_study
from smehs_sym.presentation.dwell_table import BEGIN, END, dwell_markdown


def main() -> int:
    return drawn_rig_study_main(
        __doc__.splitlines()[0], BEGIN, END,
        lambda runs, seed, workers: dwell_markdown(dwell_study(runs, seed, workers)), min_runs=0)


if __name__ == "__main__":
    sys.exit(main())
