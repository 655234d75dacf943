"""Do the identification's intervals cover the truth at their nominal rate?

Usage: python analysis/identify_coverage.py [--repeats N] [--write docs/identification.md]

Fits N seeded noisy logs of the suggested 0.3 s experiment (4 parameters: bulk_modulus,
viscous_friction, both rated flows; the "true" rig differs from the start guess by
+29 %, +50 %, −10 %, +10 %) and prints the coverage table of
:func:`smehs_sym.identification.coverage.coverage_study` as Markdown (about 5 s per
repeat); with ``--write FILE`` replaces the generated block of FILE instead.
"""

import argparse
import sys
from pathlib import Path

from smehs_sym.generated_block import check_block, replace_block
from smehs_sym.identification.coverage import coverage_study
from smehs_sym.identification.excitation import ExcitationDesign, suggest_experiment
from smehs_sym.plant.params import PAPER_RIG
from smehs_sym.presentation.coverage_table import BEGIN, END, coverage_markdown

FIT = ("bulk_modulus", "viscous_friction", "meter_in_rated_flow", "meter_out_rated_flow")
TRUTH = PAPER_RIG.replace(bulk_modulus=900e6, viscous_friction=3000.0,
                          meter_in_rated_flow=0.9 * PAPER_RIG.meter_in_rated_flow,
                          meter_out_rated_flow=1.1 * PAPER_RIG.meter_out_rated_flow)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=100, help="seeded repeats (100)")
    parser.add_argument("--write", type=Path, help="Markdown file with the markers")
    args = parser.parse_args()
    if args.repeats < 1:
        print(f"error: --repeats {args.repeats}: must be at least 1", file=sys.stderr)
        return 2
    if args.write is not None:
        try:
            check_block(args.write, BEGIN, END)
        except ValueError as exc:
            print(f"error: --write {exc}", file=sys.stderr)
            return 2
    experiment = suggest_experiment(FIT, PAPER_RIG, ExcitationDesign(duration=0.3))
    study = coverage_study(experiment, TRUTH, PAPER_RIG, FIT, args.repeats)
    block = coverage_markdown(study, "python analysis/identify_coverage.py --repeats "
                              f"{args.repeats} --write docs/identification.md")
    if args.write is None:
        sys.stdout.write(block)
    else:
        replace_block(args.write, BEGIN, END, block)
    return 0


if __name__ == "__main__":
    sys.exit(main())
