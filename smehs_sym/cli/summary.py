"""Print the SMEHS model summary and an operating point of the rig.

Usage: smehs-sym summary [--position M] [--velocity M/S] [--load N] [--p2 PA]
       [--params FILE.toml]
"""

from __future__ import annotations

from smehs_sym.cli.common import OneLineParser, add_params_option, load_rig
from smehs_sym.paper.constants import PAPER_POINT
from smehs_sym.plant.operating_point import solve_operating_point
from smehs_sym.report.summary import format_operating_point, format_parameters, format_signals


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(prog="smehs-sym summary",
                           description=__doc__.splitlines()[0])
    parser.add_argument("--position", type=float, default=PAPER_POINT.position,
                        help="rod position, m (default: the paper's)")
    parser.add_argument("--velocity", type=float, default=0.0, help="rod velocity, m/s")
    parser.add_argument("--load", type=float, default=PAPER_POINT.load_force,
                        help="load force, N")
    parser.add_argument("--p2", type=float, default=PAPER_POINT.p2,
                        help="meter-out pressure, Pa")
    add_params_option(parser)
    args = parser.parse_args(argv)
    rig = load_rig(args.params, args.allow_unusual)
    op = solve_operating_point(args.position, args.velocity, args.load, args.p2, rig)
    print(format_signals())
    print()
    print(format_parameters(rig))
    print()
    print(format_operating_point(op))
    return 0
