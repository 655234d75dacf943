"""Damping and natural frequency of the SMEHS hydraulic mode versus the ADS gain K_a.

Usage: smehs-sym damping [--ka KA ...| --added-mass KG ...]
       [--position M] [--load N] [--velocity M/S] [--p2 PA]
       [--pressure-bandwidth RAD/S] [--bandwidths RAD/S ...] [--params FILE.toml]
       [--format text|csv|json|markdown]

Prints (1) the comparison of the paper's printed formulas, the sympy closed form, the
python-control reduced model, the ideal-ADS DAE and the full model with a realised p2
loop, per K_a, with a flag wherever a route differs from the ideal-ADS DAE by more than
1 %; (2) ω_h, ζ_h over the stroke (single chamber, p2 held, and two chambers);
(3) ADS realised through p2 loops of several bandwidths; (4) the paper's equations as
printed versus the derivation; (5) conclusions computed from the numbers.
"""

from __future__ import annotations

import math

from smehs_sym.cli.common import (
    OneLineParser,
    add_params_option,
    add_point_options,
    load_rig,
    solve_point,
)
from smehs_sym.linear.damping_map import bandwidth_sweep, usable_bandwidths
from smehs_sym.linear.linearize import KA_UNIT, ka_from_added_mass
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
    format_all,
    stroke_table,
)
from smehs_sym.report.narrative import conclusions
from smehs_sym.report.table import FORMATS


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(prog="smehs-sym damping",
                           description=__doc__.splitlines()[0])
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--ka", type=float, nargs="+", metavar="KA",
                       help=f"ADS gains K_a in {KA_UNIT} (default: added masses "
                            f"{', '.join(f'{m:g}' for m in DEFAULT_ADDED_MASSES)} kg)")
    group.add_argument("--added-mass", type=float, nargs="+", metavar="KG",
                       help="ADS gains as the paper's K_a, an added mass m_a in kg")
    add_point_options(parser)
    parser.add_argument("--pressure-bandwidth", type=float, default=None,
                        help="p2 loop bandwidth of the full-model column, rad/s (default "
                             f"{DEFAULT_PRESSURE_BANDWIDTH:.4g}, or twice chamber 2's "
                             "open-loop pole where that is higher)")
    parser.add_argument("--bandwidths", type=float, nargs="+", metavar="RAD/S",
                        default=None,
                        help="p2 loop bandwidths of the sweep table, rad/s (default "
                             f"{', '.join(f'{b:.4g}' for b in DEFAULT_BANDWIDTHS)}, those "
                             "above chamber 2's open-loop pole)")
    parser.add_argument("--format", choices=FORMATS, default="text")
    add_params_option(parser)
    args = parser.parse_args(argv)
    rig = load_rig(args.params, args.allow_unusual)
    if args.added_mass is not None:
        ka = [ka_from_added_mass(m, rig) for m in args.added_mass]
    elif args.ka is not None:
        ka = list(args.ka)
    else:
        ka = [ka_from_added_mass(m, rig) for m in DEFAULT_ADDED_MASSES]
    op = solve_point(args, rig)
    bandwidth, bandwidths, notes = _default_bandwidths(args, op)
    study = damping_study(ka, op.position, op.load_force, op.velocity, rig,
                          p2=op.p2, pressure_bandwidth=bandwidth)
    stroke = stroke_study(None, op.load_force, op.velocity, rig, p2=op.p2)
    sweep = bandwidth_sweep(bandwidths, [k for k in ka if k != 0.0][-2:] or ka,
                            study.operating_point)
    tables = [damping_table(study), stroke_table(stroke), bandwidth_table(sweep),
              claims_table()]
    print(format_all(tables, conclusions(study, stroke) + notes, args.format))
    return 0


DEFAULT_BANDWIDTHS = tuple(2 * math.pi * f for f in (10, 20, 50, 100, 1000))
"""Default p2-loop bandwidths of the sweep table, rad/s (10 to 1000 Hz)."""


def _default_bandwidths(args, op) -> tuple[float, list[float], tuple[str, ...]]:
    """The p2-loop bandwidths to use: the user's as given (a bad one is an error), the
    defaults only where a p2 loop can have them (above chamber 2's open-loop pole),
    with a note for each default changed or skipped, so that a default never aborts."""
    notes = []
    bandwidth = args.pressure_bandwidth
    for option, given in (("--pressure-bandwidth", [bandwidth] if bandwidth is not None else None),
                          ("--bandwidths", args.bandwidths)):
        low = usable_bandwidths(given or [], op)
        if low.skipped:
            raise ValueError(
                f"{option} {low.skipped[0]!r} rad/s is not above chamber 2's open-loop "
                f"pole ({low.pole:.4g} rad/s) at this operating point: a p2 loop cannot "
                f"have it (give more than {low.pole:.4g} rad/s)")
    if bandwidth is None:
        usable = usable_bandwidths([DEFAULT_PRESSURE_BANDWIDTH], op)
        bandwidth = DEFAULT_PRESSURE_BANDWIDTH if usable.kept else 2.0 * usable.pole
        if not usable.kept:
            notes.append(
                f"Note: the default p2-loop bandwidth {DEFAULT_PRESSURE_BANDWIDTH:.4g} rad/s "
                f"is not above chamber 2's open-loop pole ({usable.pole:.4g} rad/s) at this "
                f"operating point; the full-model column uses {bandwidth:.4g} rad/s "
                "(twice the pole) instead (--pressure-bandwidth to choose).")
    if args.bandwidths is not None:
        return bandwidth, list(args.bandwidths), tuple(notes)
    usable = usable_bandwidths(DEFAULT_BANDWIDTHS, op)
    bandwidths = list(usable.kept) or [2.0 * usable.pole]
    if usable.skipped:
        notes.append(
            "Note: the bandwidth sweep skips the default entries "
            f"{', '.join(f'{b:.4g}' for b in usable.skipped)} rad/s, not above chamber 2's "
            f"open-loop pole ({usable.pole:.4g} rad/s) at this operating point"
            + ("" if usable.kept else f"; it uses {bandwidths[0]:.4g} rad/s (twice the pole)")
            + " (--bandwidths to choose).")
    return bandwidth, bandwidths, tuple(notes)
