"""The energy cost of active damping: energy accounts and the Pareto study over K_a.

Usage: smehs-sym energy [--supply constant|load-sensing ...] [--ka KA ... | --added-mass KG ...]
       [--p2 PA ...] [--controller BSTDNDO SMC] [--scenario damping duty_cycle]
       [--solver rk4|cvodes|idas] [--margin PA] [--efficiency 1] [--pump-flow M^3/S]
       [--no-error-estimate] [--params FILE.toml] [--format text|csv|json|markdown]
       [--out DIR]

Simulates every (controller, scenario, p2 set-point, K_a), integrates the model's power
terms over each run (smehs_sym.energy) and prints (1) damping metrics against the input
energy per cycle of each supply model, with the Pareto-front flags, (2) every run's
energy balance, (3) the supply models' parameters, (4) conclusions computed from the
numbers. Definitions: docs/energy.md. Bad values: one line on stderr, exit status 2.
"""

from __future__ import annotations

from smehs_sym.cli.common import (
    OneLineParser,
    check_ads_options,
    check_values,
)
from smehs_sym.cli.output import (
    emit,
    parameters_of,
    parse_rig_command,
)
from smehs_sym.energy.pareto import (
    DEFAULT_ADDED_MASSES,
    DEFAULT_CONTROLLERS,
    SCENARIOS,
    pareto_study,
)
from smehs_sym.energy.supply import (
    DEFAULT_EFFICIENCY,
    DEFAULT_MARGIN,
    ConstantPressureSupply,
    LoadSensingSupply,
)
from smehs_sym.linear.ads_gain import KA_UNIT
from smehs_sym.loop.simulate import SOLVERS
from smehs_sym.paper.constants import PAPER_POINT
from smehs_sym.plant.plausible import (
    PLAUSIBLE_RANGES,
    check_pressure_scale,
    plausibility_message,
    report_implausible,
)
from smehs_sym.presentation.energy import balance_table, pareto_table, supply_table
from smehs_sym.presentation.energy_narrative import energy_conclusions
from smehs_sym.presentation.output import Document
from smehs_sym.presentation.parameter_docs import shared_doc


@shared_doc
def main(argv: list[str] | None = None) -> int:
    """``smehs-sym energy``: the energy study of active damping, printed.

    Parameters
    ----------
    argv : list of str or None
        Supplies, K_a or added masses, controller, scenario and solver of the
        study (``smehs-sym energy --help``); None reads ``sys.argv[1:]``.

    Returns
    -------
    int
        0 after the balances and the Pareto front.

    {{bad_options}}
    """
    ap = OneLineParser.command("energy", __doc__)
    ap.add_argument("--supply", nargs="+", choices=("constant", "load-sensing"),
                    default=["constant", "load-sensing"],
                    help="supply models of the energy columns (default both)")
    group = ap.add_mutually_exclusive_group()
    group.add_argument("--ka", type=float, nargs="+", metavar="KA",
                       help=f"ADS gains K_a, {KA_UNIT} (default: m_a = "
                            f"{', '.join(f'{m:g}' for m in DEFAULT_ADDED_MASSES)} kg)")
    group.add_argument("--added-mass", type=float, nargs="+", metavar="KG",
                       help="ADS gains as added masses m_a = K_a*A2, kg")
    ap.add_argument("--p2", type=float, nargs="+", metavar="PA", default=[PAPER_POINT.p2],
                    help="meter-out pressure set-points, Pa (default 2.5e6)")
    ap.add_argument("--controller", nargs="+", choices=tuple(DEFAULT_CONTROLLERS),
                    default=list(DEFAULT_CONTROLLERS), help="controllers (default all)")
    ap.add_argument("--scenario", nargs="+", choices=SCENARIOS, default=list(SCENARIOS),
                    help="scenarios (default both)")
    ap.add_argument("--solver", choices=SOLVERS, default="rk4",
                    help="plant integrator (default rk4, compiled)")
    ap.add_argument("--margin", type=float, default=DEFAULT_MARGIN,
                    help="load-sensing margin, Pa (default 2e6)")
    ap.add_argument("--efficiency", type=float, default=DEFAULT_EFFICIENCY,
                    help="pump efficiency of both supply models, 1 (default 0.9)")
    ap.add_argument("--pump-flow", type=float, default=None,
                    help="fixed pump flow of the constant-pressure supply, m^3/s "
                         "(default: the meter-in valve's rated flow)")
    ap.add_argument("--no-error-estimate", action="store_true",
                    help="skip the quadrature error estimate (halves the accounting time)")
    args, rig = parse_rig_command(ap, argv, 3)
    check_ads_options(args, KA_UNIT)
    if args.added_mass is not None:
        ka = [m / rig.annulus_area for m in args.added_mass]
    elif args.ka is not None:
        ka = list(args.ka)
    else:
        ka = [m / rig.annulus_area for m in DEFAULT_ADDED_MASSES]
    check_values("--p2", args.p2, "Pa",
                 lambda v: rig.tank_pressure <= v < rig.supply_pressure,
                 f"in [tank_pressure, supply_pressure) = [{rig.tank_pressure:g}, "
                 f"{rig.supply_pressure:g}) Pa")
    for p2 in args.p2:
        check_pressure_scale("--p2", p2, rig.tank_pressure)
    check_pressure_scale("--margin", args.margin, 0.0, "zero")
    if args.pump_flow is not None:
        message = plausibility_message("option", "--pump-flow", args.pump_flow, "m^3/s",
                                       PLAUSIBLE_RANGES["meter_in_rated_flow"])
        if message is not None and args.pump_flow > 0.0:  # <= 0: the supply refuses it
            report_implausible(message)
    models = {"constant": ConstantPressureSupply(pump_flow=args.pump_flow,
                                                 efficiency=args.efficiency),
              "load-sensing": LoadSensingSupply(margin=args.margin,
                                                efficiency=args.efficiency)}
    supplies = [models[name] for name in dict.fromkeys(args.supply)]
    for s in supplies:
        s.validate(rig)
    study = pareto_study({c: DEFAULT_CONTROLLERS[c] for c in dict.fromkeys(args.controller)},
                         ka, args.p2, list(dict.fromkeys(args.scenario)), rig=rig,
                         supplies=supplies, solver=args.solver,
                         error_estimate=not args.no_error_estimate)
    # Imported here: damping_tables pulls in sympy, python-control and the damping
    # studies, ~1 s of start-up an option error or --help does not need.
    from smehs_sym.presentation.damping_tables import readable

    tables = [pareto_table(study), balance_table(study), supply_table(supplies, rig)]
    sentences = energy_conclusions(study)
    return emit(args, Document(ap.prog, parameters_of(args), tables, sentences),
                readable(tables, sentences))
