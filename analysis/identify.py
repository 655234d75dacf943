"""Fit rig parameters to logs, with confidence; or suggest an identification experiment.

Usage: python analysis/identify.py --log run.csv --fit NAME[,NAME...] [options]  (the
same as ``smehs-sym identify``; see --help)

A thin wrapper: the tool is ``smehs_sym.cli.identify``.
"""

import sys

from smehs_sym.cli import run

if __name__ == "__main__":
    sys.exit(run("identify"))
