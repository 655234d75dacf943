"""What the pressure sensors' lag costs BSTDNDO, and what telling it the lag recovers.

Usage: python analysis/sensor_lag.py [--runs N] [--workers K] [--write docs/controllers.md]

Prints the tables of :func:`smehs_sym.paper.sensor_lag_study.sensor_lag_study` as
Markdown (a few minutes with 20 rigs on two workers); with ``--write FILE`` replaces the
generated block of FILE (between the markers of :mod:`smehs_sym.presentation.sensor_lag_table`).
"""

import sys

from smehs_sym.cli.study_script import drawn_rig_study_main
from smehs_sym.paper.sensor_lag_study import sensor_lag_study
from smehs_sym.presentation.sensor_lag_table import BEGIN, END, sensor_lag_markdown


def main() -> int:
    return drawn_rig_study_main(
        __doc__.splitlines()[0], BEGIN, END,
        lambda runs, seed, workers: sensor_lag_markdown(
            sensor_lag_study(runs, seed, workers)), min_runs=1)


if __name__ == "__main__":
    sys.exit(main())
