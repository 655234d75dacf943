"""Print the SMEHS model summary and an operating point of the rig.

Usage: smehs-sym summary [--position M] [--velocity M/S] [--load N] [--p2 PA]
       [--params FILE.toml]
"""

from __future__ import annotations

from smehs_sym.cli.common import (
    OneLineParser,
    add_params_option,
    add_point_options,
    load_rig,
    solve_point,
)
from smehs_sym.report.summary import format_operating_point, format_parameters, format_signals


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(prog="smehs-sym summary",
                           description=__doc__.splitlines()[0])
    add_point_options(parser)
    add_params_option(parser)
    args = parser.parse_args(argv)
    rig = load_rig(args.params, args.allow_unusual)
    op = solve_point(args, rig)
    print(format_signals())
    print()
    print(format_parameters(rig))
    print()
    print(format_operating_point(op))
    return 0
