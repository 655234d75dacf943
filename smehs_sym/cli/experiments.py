"""Run the paper's two experiments for every controller, next to the paper's numbers.

    smehs-sym experiments [--controllers bstdndo,smc,cascade] [--solver cvodes|idas|rk4]
        [--compiled] [--ts 1e-3] [--ka K_A] [--params rig.toml] [--plant-params FILE.toml]
        [--tune-budget N] [--band 1e-3] [--no-mismatch]
        [--format text|csv|json|markdown] [--out DIR] [--plot DIR]
        [--mc-runs N [--workers K]]

§5.2 tracking (max tracking error) and §5.3 damping (50 kN → 0 at t = 1 s, with and
without ADS: oscillation duration, max overshoot, next to the plant alone with its
valves frozen), for each controller, then the tuned controllers on rigs that differ
from their model (K_v −20 %, β_e −30 %, 300 N Coulomb friction, m +10 %). Every number
under "ours" is computed (``smehs_sym.paper.experiments``); a loop that is unstable or a
run that fails is reported as such. ``--params`` is the rig the controllers are built
on (and simulated on, unless ``--plant-params`` gives another simulated rig). With a
tune budget every controller gets the same number of evaluations over the gains its
design exposes and the same admissibility criterion (stated in the output). With
``--mc-runs N`` the same controllers also run on N uncertain rigs with sensor noise and
valve non-idealities (``smehs-sym montecarlo``), and the paper's claims are shown as
distributions beside the nominal numbers and the paper's.
"""

from __future__ import annotations

import dataclasses
import math
import sys

from smehs_sym.cli.common import (
    OneLineParser,
    add_params_option,
    controller_names,
    load_rig,
    output_folder,
)
from smehs_sym.cli.output import add_output_options, check_output, emit, parameters_of
from smehs_sym.loop.scenarios import divides, nearest_sample_times
from smehs_sym.loop.simulate import SOLVERS
from smehs_sym.paper.controllers import CONTROLLERS
from smehs_sym.paper.experiments import DEFAULT_TUNE_BUDGET, run_paper_experiments
from smehs_sym.paper.scenarios import TRACKING_LOAD, damping_scenario, tracking_scenario
from smehs_sym.plant.operating_point import OperatingPointError
from smehs_sym.presentation.experiments import FORMATTERS, document, write_plots


def check_sample_time(ts: float) -> None:
    """Raise ValueError naming ``--ts`` and the nearest valid values unless ``ts`` divides
    the durations of both experiments into whole samples.

    Parameters
    ----------
    ts : float
        The controller sample time asked for, s.

    Raises
    ------
    ValueError
        Naming ``--ts`` and the nearest sample times that work.
    """
    durations = [tracking_scenario().duration, damping_scenario().duration]
    if not (math.isfinite(ts) and ts > 0.0):
        raise ValueError(f"--ts = {ts!r} s must be a positive sample time")
    if ts > 0.1 or ts < 1e-6:
        raise ValueError(f"--ts = {ts!r} s is outside 1e-6 to 0.1 s: did you give ms? "
                         "(1 ms = 1e-3 s)")
    if all(divides(d, ts) for d in durations):
        return
    below, above = nearest_sample_times(durations, ts)
    nearest = " or ".join(f"--ts {t:g}" for t in (below, above) if t is not None)
    raise ValueError(
        f"--ts = {ts!r} s does not divide the experiments' durations "
        f"({', '.join(f'{d:g} s' for d in durations)}) into whole samples; the nearest "
        f"sample times that do: {nearest}")


def main(argv: list[str] | None = None) -> int:
    """``smehs-sym experiments``: the paper's two experiments, simulated and printed.

    Parameters
    ----------
    argv : list of str or None
        Controllers, solver, sample time, K_a, tuning budget, rig files, figures and
        Monte-Carlo runs of the experiments; None: ``sys.argv[1:]``.

    Returns
    -------
    int
        0 once both experiments are compared.

    Raises
    ------
    ValueError
        If ``--mc-runs`` is negative, ``--workers`` below 1, the sample time bad or the
        settling band ``--band`` not within (0, stroke) m.
    ArgumentsError
        For bad options (exit 2).
    """
    ap = OneLineParser.command("experiments", __doc__)
    ap.add_argument("--controllers", type=controller_names, default=tuple(CONTROLLERS),
                    help="comma-separated controllers to compare "
                         f"(default {','.join(CONTROLLERS)})")
    ap.add_argument("--solver", choices=SOLVERS, default="cvodes",
                    help="plant integrator of the reported runs (default cvodes)")
    ap.add_argument("--compiled", action="store_true",
                    help="compile the runs (gcc; same trajectories, faster)")
    ap.add_argument("--ts", type=float, default=1e-3, help="controller sample time, s")
    ap.add_argument("--ka", type=float, default=None,
                    help="ADS gain K_a, Pa*s^2/m (default: m_a = K_a*A2 = 100 kg)")
    ap.add_argument("--tune-budget", type=int, default=DEFAULT_TUNE_BUDGET,
                    help="tuner evaluations per controller, the same for every controller "
                         f"(default {DEFAULT_TUNE_BUDGET}; 0: untuned default gains)")
    ap.add_argument("--band", type=float, default=1e-3,
                    help="settling band of the oscillation duration, m (default 1e-3)")
    ap.add_argument("--plant-params", metavar="FILE.toml", default=None,
                    help="the simulated rig, if it differs from the controllers' model "
                         "(--params)")
    ap.add_argument("--no-mismatch", action="store_true",
                    help="skip the plant/model mismatch rows")
    add_output_options(ap)
    ap.add_argument("--plot", metavar="DIR", type=output_folder, default=None,
                    help="write time-history PNGs into DIR")
    ap.add_argument("--mc-runs", type=int, default=0,
                    help="also run the controllers on N uncertain rigs with the rig "
                         "effects on (default 0: no Monte-Carlo)")
    ap.add_argument("--workers", type=int, default=1,
                    help="worker processes of the Monte-Carlo runs (default 1)")
    add_params_option(ap)
    args = ap.parse_args(argv)
    check_output(args, 2)
    if args.mc_runs < 0:
        raise ValueError(f"--mc-runs = {args.mc_runs} rigs must be >= 0")
    if args.workers < 1:
        raise ValueError(f"--workers = {args.workers} processes must be >= 1")
    check_sample_time(args.ts)
    nominal = load_rig(args.params, args.allow_unusual)
    _check_band(args.band, nominal.stroke)
    rig = load_rig(args.plant_params, args.allow_unusual) if args.plant_params else nominal
    try:
        data = run_paper_experiments(rig, nominal=nominal, controllers=args.controllers,
                                     solver=args.solver, compiled=args.compiled,
                                     sample_time=args.ts, ads_gain=args.ka,
                                     tune_budget=args.tune_budget, settling_band=args.band,
                                     mismatch=not args.no_mismatch)
    except OperatingPointError as exc:
        raise OperatingPointError(
            f"{exc} (the experiments hold the paper's load of {TRACKING_LOAD / 1e3:g} kN, "
            "§5.2/§5.3: this rig needs a larger bore or supply_pressure to run them)"
        ) from None
    doc = document(data, parameters_of(args))
    readable = {f: (lambda f=f: FORMATTERS[f](data)) for f in FORMATTERS}
    if args.mc_runs:
        doc, readable = _with_monte_carlo(doc, readable, data, args)
    emit(args, doc, readable)
    for label, experiment, warning in data.edge_warnings():
        print(f"warning: {label}, {experiment}: {warning.message}", file=sys.stderr)
    if args.plot:
        for p in write_plots(data, args.plot):
            print(f"wrote {p}", file=sys.stderr)
    return 0


def _with_monte_carlo(doc, readable, data, args):
    """The document and readable texts with the Monte-Carlo distributions of the same
    controllers added."""
    from smehs_sym.paper import monte_carlo as mc
    from smehs_sym.presentation import monte_carlo as mc_report

    settings = mc.MonteCarloSettings(
        runs=args.mc_runs, nominal=data.settings.nominal,
        controllers=data.settings.controllers, ads_gain=data.settings.ads_gain,
        sample_time=data.settings.sample_time, settling_band=data.settings.settling_band)
    study = mc.run_monte_carlo(settings, workers=args.workers,
                               parameters=mc.parameters_from_experiments(data))
    nominal = {r.metric: (r.ours_proposed, r.ours_baseline) for r in data.rows}
    doc = dataclasses.replace(
        doc, tables=(*doc.tables, *mc_report.tables(study, nominal)),
        data={**doc.data, "monte_carlo": mc.summary_dict(study)})
    claims = mc_report.claim_rows(study, nominal)
    md = ["", "## Over uncertain rigs (Monte-Carlo)", "",
          *(f"- {x}" for x in mc_report.setting_lines(study)), "",
          *mc_report._markdown_table(mc_report.CLAIM_COLUMNS, claims)]
    txt = ["", "Over uncertain rigs (Monte-Carlo):", *mc_report.setting_lines(study),
           *mc_report._text_table(mc_report.CLAIM_COLUMNS, claims)]
    extra = {"markdown": md, "text": txt}.get(args.format)
    if extra is None:  # json, csv: the document alone
        return doc, readable
    text = readable[args.format]() + "\n".join(extra + mc_report.failure_lines(study)) + "\n"
    return doc, {args.format: lambda: text}


def _check_band(band: float, stroke: float) -> None:
    """Raise ValueError unless the settling band ``band`` (m) is within (0, stroke)."""
    if not 0.0 < band < stroke:
        hint = ": did you give mm? (1 mm = 1e-3 m)" if band >= stroke else ""
        raise ValueError(f"--band = {band:g} m must be positive and below the stroke "
                         f"{stroke:g} m{hint}")
