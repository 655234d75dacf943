"""Damping and natural frequency of the SMEHS hydraulic mode versus the ADS gain K_a.

Usage: smehs-sym damping [--ka KA ...| --added-mass KG ...]
       [--position M] [--load N] [--velocity M/S] [--p2 PA]
       [--pressure-bandwidth RAD/S] [--bandwidths RAD/S ...] [--params FILE.toml]
       [--format text|csv|json|markdown] [--out DIR]

Prints (1) the comparison of the paper's printed formulas, the sympy closed form, the
python-control reduced model, the ideal-ADS DAE and the full model with a realised p2
loop, per K_a, with a flag wherever a route differs from the ideal-ADS DAE by more than
1 %; (2) ω_h, ζ_h over the stroke (single chamber, p2 held, and two chambers);
(3) ADS realised through p2 loops of several bandwidths; (4) the paper's equations as
printed versus the derivation; (5) conclusions computed from the numbers.
"""

from __future__ import annotations

import argparse
import math

from smehs_sym.cli.common import add_params_option, load_rig
from smehs_sym.cli.output import add_output_options, check_output, emit, parameters_of
from smehs_sym.linear.damping_map import bandwidth_sweep
from smehs_sym.linear.linearize import KA_UNIT, ka_from_added_mass
from smehs_sym.paper.constants import PAPER_POINT
from smehs_sym.paper.damping_study import (
    DEFAULT_ADDED_MASSES,
    DEFAULT_PRESSURE_BANDWIDTH,
    damping_study,
    stroke_study,
)
from smehs_sym.report.damping_tables import (
    bandwidth_table,
    claims_table,
    damping_table,
    readable,
    stroke_table,
)
from smehs_sym.report.narrative import conclusions
from smehs_sym.report.output import Document


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="smehs-sym damping",
                                     description=__doc__.splitlines()[0])
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--ka", type=float, nargs="+", metavar="KA",
                       help=f"ADS gains K_a in {KA_UNIT} (default: added masses "
                            f"{', '.join(f'{m:g}' for m in DEFAULT_ADDED_MASSES)} kg)")
    group.add_argument("--added-mass", type=float, nargs="+", metavar="KG",
                       help="ADS gains as the paper's K_a, an added mass m_a in kg")
    parser.add_argument("--position", type=float, default=PAPER_POINT.position,
                        help="rod position, m (default: the paper's)")
    parser.add_argument("--load", type=float, default=PAPER_POINT.load_force,
                        help="load force, N")
    parser.add_argument("--velocity", type=float, default=0.0, help="rod velocity, m/s")
    parser.add_argument("--p2", type=float, default=PAPER_POINT.p2,
                        help="meter-out pressure, Pa")
    parser.add_argument("--pressure-bandwidth", type=float,
                        default=DEFAULT_PRESSURE_BANDWIDTH,
                        help="p2 loop bandwidth of the full-model column, rad/s")
    parser.add_argument("--bandwidths", type=float, nargs="+", metavar="RAD/S",
                        default=[2 * math.pi * f for f in (10, 20, 50, 100, 1000)],
                        help="p2 loop bandwidths of the sweep table, rad/s")
    add_output_options(parser)
    add_params_option(parser)
    args = parser.parse_args(argv)
    check_output(args, 4)
    rig = load_rig(args.params)
    if args.added_mass is not None:
        ka = [ka_from_added_mass(m, rig) for m in args.added_mass]
    elif args.ka is not None:
        ka = list(args.ka)
    else:
        ka = [ka_from_added_mass(m, rig) for m in DEFAULT_ADDED_MASSES]
    study = damping_study(ka, args.position, args.load, args.velocity, rig,
                          p2=args.p2, pressure_bandwidth=args.pressure_bandwidth)
    stroke = stroke_study(None, args.load, args.velocity, rig, p2=args.p2)
    sweep = bandwidth_sweep(args.bandwidths, [k for k in ka if k != 0.0][-2:] or ka,
                            study.operating_point)
    tables = [damping_table(study), stroke_table(stroke), bandwidth_table(sweep),
              claims_table()]
    sentences = conclusions(study, stroke)
    return emit(args, Document(parser.prog, parameters_of(args), tables, sentences),
                readable(tables, sentences))
