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

from smehs_sym.cli.common import (
    ArgumentsError,
    OneLineParser,
    add_params_option,
    add_point_options,
    check_ads_options,
    load_rig,
    solve_point,
)
from smehs_sym.cli.output import add_output_options, check_output, emit, parameters_of
from smehs_sym.linear.damping_map import bandwidth_sweep, usable_bandwidths
from smehs_sym.linear.linearize import KA_UNIT, ka_from_added_mass
from smehs_sym.linear.retract import ka_from_added_mass_retract
from smehs_sym.paper.constants import PAPER_POINT
from smehs_sym.paper.damping_study import (
    DEFAULT_ADDED_MASSES,
    DEFAULT_PRESSURE_BANDWIDTH,
    damping_study,
    default_ka_values,
    stroke_study,
)
from smehs_sym.paper.retract_damping import RETRACT_POINT, retract_damping_study
from smehs_sym.presentation.damping_tables import (
    bandwidth_table,
    claims_table,
    damping_table,
    readable,
    retract_damping_table,
    retract_forms_table,
    stroke_table,
)
from smehs_sym.presentation.narrative import conclusions
from smehs_sym.presentation.output import Document
from smehs_sym.presentation.retract_narrative import retract_conclusions

DIRECTIONS = ("extend", "retract")
"""Values of ``--direction``."""

DEFAULT_BANDWIDTHS = tuple(2 * math.pi * f for f in (10, 20, 50, 100, 1000))
"""Default p2-loop bandwidths of the sweep table, rad/s (10 to 1000 Hz)."""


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
    parser = OneLineParser.command("damping", __doc__)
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
    add_point_options(parser)
    parser.add_argument("--p1", type=float, default=None,
                        help=f"meter-out pressure retracting, Pa (default "
                             f"{RETRACT_POINT.p1:g}; --direction retract only)")
    parser.add_argument("--pressure-bandwidth", type=float, default=None,
                        help="meter-out pressure loop bandwidth of the full-model column, "
                             f"rad/s (default {DEFAULT_PRESSURE_BANDWIDTH:.4g}; extending, "
                             "twice chamber 2's open-loop pole where that is higher)")
    parser.add_argument("--bandwidths", type=float, nargs="+", metavar="RAD/S",
                        default=None,
                        help="p2 loop bandwidths of the sweep table, rad/s (extend only; "
                             f"default {', '.join(f'{b:.4g}' for b in DEFAULT_BANDWIDTHS)}, "
                             "those above chamber 2's open-loop pole)")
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
    if args.velocity is not None and args.velocity < 0.0:
        raise ArgumentsError(f"--velocity = {args.velocity!r} m/s is retracting: "
                             "--direction extend needs a velocity >= 0 m/s (x_L rises); "
                             "give --direction retract")
    rig = load_rig(args.params, args.allow_unusual)
    ka = _ka_values(args, rig, ka_from_added_mass)
    op = solve_point(args, rig)
    bandwidth, bandwidths, notes = _default_bandwidths(args, op)
    study = damping_study(ka, op.position, op.load_force, op.velocity, rig,
                          p2=op.p2, pressure_bandwidth=bandwidth)
    stroke = stroke_study(None, op.load_force, op.velocity, rig, p2=op.p2)
    sweep = bandwidth_sweep(bandwidths, [k for k in ka if k != 0.0][-2:] or ka,
                            study.operating_point)
    tables = [damping_table(study), stroke_table(stroke), bandwidth_table(sweep),
              claims_table()]
    sentences = conclusions(study, stroke) + notes
    used = {"position": op.position, "velocity": op.velocity, "load_force": op.load_force,
            "p2": op.p2, "pressure_bandwidth": bandwidth, "bandwidths": list(bandwidths),
            "ka": list(ka)}
    return emit(args, Document(parser.prog, parameters_of(args, resolved=used), tables,
                               sentences),
                readable(tables, sentences))


def _ka_values(args, rig, from_added_mass) -> list[float]:
    """K_a (Pa*s^2/m) of ``--added-mass`` (converted by ``from_added_mass``, the
    direction's area), else ``--ka``, else the study's default masses over A2."""
    check_ads_options(args, KA_UNIT)
    if args.added_mass is not None:
        return [from_added_mass(m, rig) for m in args.added_mass]
    if args.ka is not None:
        return list(args.ka)
    return default_ka_values(rig)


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
    rig = load_rig(args.params, args.allow_unusual)
    ka = _ka_values(args, rig, ka_from_added_mass_retract)
    position = PAPER_POINT.position if args.position is None else args.position
    study = retract_damping_study(
        ka, position, RETRACT_POINT.load_force if args.load_force is None else args.load_force,
        velocity, rig, p1=RETRACT_POINT.p1 if args.p1 is None else args.p1,
        pressure_bandwidth=(DEFAULT_PRESSURE_BANDWIDTH if args.pressure_bandwidth is None
                            else args.pressure_bandwidth))
    tables = [retract_damping_table(study), retract_forms_table()]
    sentences = retract_conclusions(study)
    op = study.operating_point
    used = {"position": op.position, "velocity": op.velocity, "load_force": op.load_force,
            "p1": op.p1, "pressure_bandwidth": study.pressure_bandwidth, "ka": list(ka)}
    return emit(args, Document(prog, parameters_of(args, resolved=used), tables, sentences),
                readable(tables, sentences))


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
