"""Damping and natural frequency of the SMEHS hydraulic mode versus the ADS gain K_a.

Usage: smehs-sym damping [--direction extend|retract] [--ka KA ...| --added-mass KG ...]
       [--position M] [--load N] [--velocity M/S] [--p2 PA | --p1 PA]
       [--pressure-bandwidth RAD/S] [--bandwidths RAD/S ...] [--params FILE.toml]
       [--format text|csv|json|markdown] [--out DIR]

Prints (1) the comparison of the paper's printed formulas, the sympy closed form, the
python-control reduced model, the ideal-ADS DAE and the full model with a realised p2
loop, per K_a, with a flag wherever a route differs from the ideal-ADS DAE by more than
1 %; (2) ω_h, ζ_h over the stroke (single chamber, p2 held, and two chambers);
(3) ADS realised through p2 loops of several bandwidths; (4) the paper's equations as
printed versus the derivation; (5) conclusions computed from the numbers.

``--direction retract``: the roles swapped (the rod side meters in, valve 1 holds the
meter-out pressure ``--p1``, ADS on p1 adds K_a·A1): (1) the same routes at a retracting
point (velocity ≤ 0) beside the extending closed form at the same K_a; (2) the
retracting forms beside the paper's equations; (3) conclusions comparing the directions.
"""

from __future__ import annotations

import math

from smehs_sym.cli.common import ArgumentsError, OneLineParser, add_params_option, load_rig
from smehs_sym.cli.output import add_output_options, check_output, emit, parameters_of
from smehs_sym.linear.damping_map import bandwidth_sweep
from smehs_sym.linear.linearize import KA_UNIT, ka_from_added_mass
from smehs_sym.linear.retract import ka_from_added_mass_retract
from smehs_sym.paper.constants import PAPER_POINT
from smehs_sym.paper.damping_study import (
    DEFAULT_ADDED_MASSES,
    DEFAULT_PRESSURE_BANDWIDTH,
    damping_study,
    stroke_study,
)
from smehs_sym.paper.retract_damping import RETRACT_POINT, retract_damping_study
from smehs_sym.report.damping_tables import (
    bandwidth_table,
    claims_table,
    damping_table,
    readable,
    retract_damping_table,
    retract_forms_table,
    stroke_table,
)
from smehs_sym.report.narrative import conclusions
from smehs_sym.report.output import Document
from smehs_sym.report.retract_narrative import retract_conclusions

DIRECTIONS = ("extend", "retract")
"""Values of ``--direction``."""

_DEFAULT_BANDWIDTHS = [2 * math.pi * f for f in (10, 20, 50, 100, 1000)]


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point (module docstring).

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        0 on success (bad input raises, reported by :func:`~smehs_sym.cli.common.run_cli`
        as one line with exit status 2).
    """
    parser = OneLineParser(prog="smehs-sym damping", description=__doc__.splitlines()[0])
    parser.add_argument("--direction", choices=DIRECTIONS, default="extend",
                        help="extend (default: the paper's picture, p2 meters out) or "
                             "retract (roles swapped: p1 meters out, ADS on p1)")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--ka", type=float, nargs="+", metavar="KA",
                       help=f"ADS gains K_a in {KA_UNIT} (default: added masses "
                            f"{', '.join(f'{m:g}' for m in DEFAULT_ADDED_MASSES)} kg "
                            "over A2, in both directions)")
    group.add_argument("--added-mass", type=float, nargs="+", metavar="KG",
                       help="ADS gains as the paper's K_a, an added mass m_a in kg "
                            "(K_a*A2 extending, K_a*A1 retracting)")
    parser.add_argument("--position", type=float, default=PAPER_POINT.position,
                        help="rod position, m (default: the paper's)")
    parser.add_argument("--load", type=float, default=None,
                        help=f"load force opposing extension, N (default "
                             f"{PAPER_POINT.load_force:g} extending, "
                             f"{RETRACT_POINT.load_force:g} retracting)")
    parser.add_argument("--velocity", type=float, default=None,
                        help=f"rod velocity, m/s (default 0 extending, "
                             f"{RETRACT_POINT.velocity:g} retracting; <= 0 retracting)")
    pressure = parser.add_mutually_exclusive_group()
    pressure.add_argument("--p2", type=float, default=None,
                          help=f"meter-out pressure extending, Pa (default "
                               f"{PAPER_POINT.p2:g})")
    pressure.add_argument("--p1", type=float, default=None,
                          help=f"meter-out pressure retracting, Pa (default "
                               f"{RETRACT_POINT.p1:g})")
    parser.add_argument("--pressure-bandwidth", type=float,
                        default=DEFAULT_PRESSURE_BANDWIDTH,
                        help="meter-out pressure loop bandwidth of the full-model column, "
                             "rad/s")
    parser.add_argument("--bandwidths", type=float, nargs="+", metavar="RAD/S",
                        default=None,
                        help="p2 loop bandwidths of the sweep table, rad/s (extend only)")
    add_output_options(parser)
    add_params_option(parser)
    args = parser.parse_args(argv)
    if args.direction == "retract":
        check_output(args, 2)
        return _retract(args, parser.prog)
    check_output(args, 4)
    if args.p1 is not None:
        raise ArgumentsError("--p1: the meter-out pressure extending is p2; give --p2, or "
                             "--direction retract")
    rig = load_rig(args.params)
    if args.added_mass is not None:
        ka = [ka_from_added_mass(m, rig) for m in args.added_mass]
    elif args.ka is not None:
        ka = list(args.ka)
    else:
        ka = [ka_from_added_mass(m, rig) for m in DEFAULT_ADDED_MASSES]
    load = PAPER_POINT.load_force if args.load is None else args.load
    velocity = 0.0 if args.velocity is None else args.velocity
    p2 = PAPER_POINT.p2 if args.p2 is None else args.p2
    bandwidths = _DEFAULT_BANDWIDTHS if args.bandwidths is None else args.bandwidths
    study = damping_study(ka, args.position, load, velocity, rig,
                          p2=p2, pressure_bandwidth=args.pressure_bandwidth)
    stroke = stroke_study(None, load, velocity, rig, p2=p2)
    sweep = bandwidth_sweep(bandwidths, [k for k in ka if k != 0.0][-2:] or ka,
                            study.operating_point)
    tables = [damping_table(study), stroke_table(stroke), bandwidth_table(sweep),
              claims_table()]
    sentences = conclusions(study, stroke)
    return emit(args, Document(parser.prog, parameters_of(args), tables, sentences),
                readable(tables, sentences))


def _retract(args, prog: str) -> int:
    """``--direction retract``: the retracting table, the forms, the comparison."""
    if args.p2 is not None:
        raise ArgumentsError("--p2: retracting, the meter-out pressure is p1; give --p1 "
                             "(or --direction extend)")
    if args.bandwidths is not None:
        raise ArgumentsError("--bandwidths: the p2-loop bandwidth sweep is for "
                             "--direction extend only")
    velocity = RETRACT_POINT.velocity if args.velocity is None else args.velocity
    if velocity > 0.0:
        raise ArgumentsError(f"--velocity = {velocity!r} m/s is extending: --direction "
                             "retract needs a velocity <= 0 m/s (x_L falls)")
    rig = load_rig(args.params)
    if args.added_mass is not None:
        ka = [ka_from_added_mass_retract(m, rig) for m in args.added_mass]
    elif args.ka is not None:
        ka = list(args.ka)
    else:
        ka = [ka_from_added_mass(m, rig) for m in DEFAULT_ADDED_MASSES]
    study = retract_damping_study(
        ka, args.position, RETRACT_POINT.load_force if args.load is None else args.load,
        velocity, rig, p1=RETRACT_POINT.p1 if args.p1 is None else args.p1,
        pressure_bandwidth=args.pressure_bandwidth)
    tables = [retract_damping_table(study), retract_forms_table()]
    sentences = retract_conclusions(study)
    return emit(args, Document(prog, parameters_of(args), tables, sentences),
                readable(tables, sentences))
