"""Print the SMEHS model summary and an operating point of the rig.

Usage: smehs-sym summary [--position M] [--velocity M/S] [--load N] [--p2 PA]
       [--params FILE.toml] [--format text|csv|json|markdown] [--out DIR]
"""

from __future__ import annotations

import argparse

from smehs_sym.cli.common import add_params_option, load_rig
from smehs_sym.cli.output import add_output_options, check_output, emit, parameters_of
from smehs_sym.paper.constants import PAPER_POINT
from smehs_sym.plant.operating_point import solve_operating_point
from smehs_sym.report import summary
from smehs_sym.report.output import Document


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="smehs-sym summary",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--position", type=float, default=PAPER_POINT.position,
                        help="rod position, m (default: the paper's)")
    parser.add_argument("--velocity", type=float, default=0.0, help="rod velocity, m/s")
    parser.add_argument("--load", type=float, default=PAPER_POINT.load_force,
                        help="load force, N")
    parser.add_argument("--p2", type=float, default=PAPER_POINT.p2,
                        help="meter-out pressure, Pa")
    add_output_options(parser)
    add_params_option(parser)
    args = parser.parse_args(argv)
    check_output(args, 3)
    rig = load_rig(args.params)
    op = solve_operating_point(args.position, args.velocity, args.load, args.p2, rig)
    doc = Document(parser.prog, parameters_of(args), (
        summary.signals_table(), summary.parameters_table(rig),
        summary.operating_point_table(op)))
    text = "\n\n".join((summary.format_signals(), summary.format_parameters(rig),
                         summary.format_operating_point(op))) + "\n"
    return emit(args, doc, {"text": lambda: text})
