"""Both directions of motion: the extend–retract cycle and the load drop while retracting.

    smehs-sym directions [--controllers bstdndo,smc,cascade] [--params rig.toml]
        [--ka K_A] [--solver rk4|cvodes|idas] [--format text|csv|json|markdown] [--out DIR]

Each controller with roles that follow the motion (``directions="both"``): where the
roles switch in the cycle, continuity across the switches, meter-in cavitation, and the
retracting load drop without and with ADS on p1, next to the plant alone
(``smehs_sym.paper.directions_study``).
"""

from __future__ import annotations

from smehs_sym.cli.common import OneLineParser, controller_names
from smehs_sym.cli.output import (
    emit,
    parameters_of,
    parse_rig_command,
)
from smehs_sym.loop.simulate import SOLVERS
from smehs_sym.paper.controllers import CONTROLLERS
from smehs_sym.paper.directions_study import run_directions_study
from smehs_sym.presentation.directions import FORMATTERS, document
from smehs_sym.presentation.parameter_docs import shared_doc


@shared_doc
def main(argv: list[str] | None = None) -> int:
    """``smehs-sym directions``: run the both-directions study and print it.

    Parameters
    ----------
    argv : list of str or None
        The controllers, K_a and the solver of the study, the output format;
        None: ``sys.argv[1:]``.

    Returns
    -------
    int
        0 once the table and its sentences are printed.

    {{bad_options}}
    """
    ap = OneLineParser.command("directions", __doc__)
    ap.add_argument("--controllers", type=controller_names, default=tuple(CONTROLLERS),
                    help=f"comma-separated controllers (default {','.join(CONTROLLERS)})")
    ap.add_argument("--ka", type=float, default=None,
                    help="ADS gain K_a, Pa*s^2/m (default: m_a = 100 kg)")
    ap.add_argument("--solver", choices=SOLVERS, default="rk4",
                    help="plant integrator (default rk4, compiled)")
    args, rig = parse_rig_command(ap, argv, 1)
    study = run_directions_study(rig, controllers=args.controllers, solver=args.solver,
                                 compiled=True, ads_gain=args.ka)
    return emit(args, document(study, parameters_of(args)),
                {f: (lambda f=f: FORMATTERS[f](study)) for f in FORMATTERS})
