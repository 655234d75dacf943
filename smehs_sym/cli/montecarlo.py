"""The paper's experiments on N uncertain rigs with sensor noise and valve non-idealities.

    smehs-sym montecarlo [--runs 200] [--seed 0] [--workers 2] [--controllers a,b,c]
        [--range FIELD=LOW:HIGH[:factor|log|absolute]]... [--no-effects] [--tune-budget N]
        [--tune-on perfect|realistic] [--tune-draws 3] [--tune-cycle-penalty M]
        [--tune-companions without_ads[,with_ads]]
        [--solver rk4_adaptive] [--plant-form exact|polynomial] [--no-compile]
        [--batch-size 5] [--scheduler ADDRESS]
        [--out DIR] [--format text|csv|json|markdown] [--no-progress]

Every controller is built on the nominal rig (``--params``) and run on each drawn rig
(``smehs_sym.paper.monte_carlo``): §5.2 tracking, §5.3 without and with ADS. The
default ranges are issue 12's (β_e ±30 %, dead volumes ±30 %, K_v1, K_v2 ±20 %, b ×0.5–2,
m ±10 %, Coulomb 0–500 N, K_c0 ×0.3–3, valve frequencies ±20 %); ``--range`` replaces
or adds one (a factor on the nominal value unless ``:absolute``). ``--out DIR`` writes
``results.csv`` (one row per rig and controller) and ``summary.json``, atomically, and
with ``--format csv`` every table as ``DIR/<table>.csv``; ``--format json`` prints one
document of the ``smehs-sym/1`` schema (docs/outputs.md).
With ``--tune-budget N`` every controller is first tuned (the same budget for each) on
the nominal rig: ``--tune-on realistic`` (default) with the study's rig effects on the
nominal and ``--tune-draws − 1`` drawn rigs (``smehs_sym.paper.robust_tuning``; the same
draws for every controller, not the study's rigs), ``--tune-on perfect`` on the perfect
rig as ``smehs-sym experiments`` tunes.
``--plant-form polynomial`` simulates the drawn rigs with the plant's transcendental-free
smooth limits (``smehs_sym.plant.blocks.SMOOTH_FORMS``; about 2.6x faster runs, within
5e-7 scaled of the model under CVODES: docs/model.md); the default is the model itself.
``--scheduler tcp://HOST:8786`` runs the batches on an existing Dask cluster (joblib's
Dask backend); otherwise ``--workers`` local processes. A progress bar goes to stderr.
"""

from __future__ import annotations

import argparse
import contextlib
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
from smehs_sym.loop.monte_carlo import DEFAULT_RANGES, merge_ranges, parse_range
from smehs_sym.loop.rig_effects import RigEffects
from smehs_sym.loop.simulate import SOLVERS
from smehs_sym.paper.controllers import CONTROLLERS
from smehs_sym.paper.monte_carlo import (
    DEFAULT_BATCH,
    DEFAULT_RUNS,
    MonteCarloSettings,
    run_monte_carlo,
    write_results,
)
from smehs_sym.paper.robust_tuning import (
    COMPANIONS,
    DEFAULT_COMPANIONS,
    DEFAULT_CYCLE_PENALTY,
    DEFAULT_TUNE_DRAWS,
    TUNE_ON,
)
from smehs_sym.paper.tuned_gains import tuned_parameters
from smehs_sym.plant.blocks import SMOOTH_FORMS
from smehs_sym.presentation.monte_carlo import FORMATTERS, document

DEFAULT_TUNE_ON = "realistic"
"""Where ``--tune-budget`` tunes unless told: the study runs on realistic rigs, and the
perfect-rig tuner's gains limit-cycle there (docs/rig_effects.md)."""


def _range(text: str):
    try:
        return parse_range(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None


def _positive(text: str) -> int:
    value = _integer(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} must be at least 1")
    return value


def _companions(text: str) -> tuple[str, ...]:
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    bad = [n for n in names if n not in COMPANIONS]
    if bad or not names:
        raise argparse.ArgumentTypeError(f"{text!r}: choose from {', '.join(COMPANIONS)}")
    return names


def _positive_length(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} m is not a number") from None
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f"{value!r} m must be positive (inf: reject)")
    return value


def _non_negative(text: str) -> int:
    value = _integer(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"{value} must not be negative")
    return value


class ProgressBar:
    """A tqdm bar on stderr over the batches (shown only after 2 s)."""

    def __init__(self, enabled: bool) -> None:
        self._bar = None
        self._enabled = enabled

    def __call__(self, done: int, total: int) -> None:
        if not self._enabled:
            return
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(total=total, unit="batch", file=sys.stderr, delay=2.0,
                             desc="montecarlo")
        self._bar.update(done - self._bar.n)

    def close(self) -> None:
        """Close the bar (if it was ever shown)."""
        if self._bar is not None:
            self._bar.close()


def build_parser() -> OneLineParser:
    """The argument parser (also used by the docs).

    Returns
    -------
    OneLineParser
        The parser of ``smehs-sym montecarlo`` with all its options.
    """
    ap = OneLineParser.command("montecarlo", __doc__)
    ap.add_argument("--runs", type=_positive, default=DEFAULT_RUNS,
                    help=f"number of rigs (default {DEFAULT_RUNS})")
    ap.add_argument("--seed", type=_non_negative, default=0, help="seed (default 0)")
    ap.add_argument("--workers", type=int, default=1,
                    help="local worker processes (default 1: in this process; -1 with "
                         "--scheduler: all the cluster's workers)")
    ap.add_argument("--controllers", type=controller_names, default=tuple(CONTROLLERS),
                    help=f"comma-separated (default {','.join(CONTROLLERS)})")
    ap.add_argument("--range", dest="ranges", type=_range, action="append", default=[],
                    metavar="FIELD=LOW:HIGH[:KIND]",
                    help="replace or add a parameter range (KIND factor|log|absolute)")
    ap.add_argument("--no-effects", action="store_true",
                    help="no sensor noise, valve non-idealities or load release")
    ap.add_argument("--tune-budget", type=_non_negative, default=0,
                    help="tune every controller on the nominal rig first, with this many "
                         "evaluations (default 0: the builders' default gains)")
    ap.add_argument("--tune-on", choices=TUNE_ON, default=DEFAULT_TUNE_ON,
                    help="where the tuner evaluates: the realistic rig (the study's rig "
                         "effects, nominal and drawn rigs) or the perfect one (default "
                         f"{DEFAULT_TUNE_ON})")
    ap.add_argument("--tune-draws", type=_positive, default=DEFAULT_TUNE_DRAWS,
                    help="rigs of the realistic tuning objective (default "
                         f"{DEFAULT_TUNE_DRAWS}: the nominal and {DEFAULT_TUNE_DRAWS - 1} "
                         "drawn)")
    ap.add_argument("--tune-cycle-penalty", type=_positive_length,
                    default=DEFAULT_CYCLE_PENALTY, metavar="M",
                    help="realistic tuning: add M metres to the objective per draw that "
                    "limit-cycles (default %(default)g; inf: reject such a gain set)")
    ap.add_argument("--tune-companions", type=_companions, default=DEFAULT_COMPANIONS,
                    help="realistic tuning: the 5.3 runs judged beside the tracking run, "
                         f"comma-separated of {','.join(COMPANIONS)} (default "
                         f"{','.join(DEFAULT_COMPANIONS)})")
    ap.add_argument("--solver", choices=SOLVERS, default=MonteCarloSettings.solver,
                    help=f"plant integrator (default {MonteCarloSettings.solver})")
    ap.add_argument("--plant-form", choices=SMOOTH_FORMS, default=MonteCarloSettings.plant_form,
                    help="smooth limits of the simulated plant: the model (exact, default) "
                         "or its faster polynomial form")
    ap.add_argument("--no-compile", action="store_true",
                    help="do not compile the runs to C (slower; no gcc needed)")
    ap.add_argument("--batch-size", type=_positive, default=DEFAULT_BATCH,
                    help=f"rigs per task (default {DEFAULT_BATCH})")
    ap.add_argument("--scheduler", metavar="ADDRESS", default=None,
                    help="run on the Dask cluster of this scheduler (tcp://HOST:PORT)")
    ap.add_argument("--out", metavar="DIR", type=output_folder, default=None,
                    help="write DIR/results.csv and DIR/summary.json (and with "
                         "--format csv every table as DIR/<table>.csv)")
    add_output_options(ap, out=False)
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_params_option(ap)
    return ap


def main(argv: list[str] | None = None) -> int:
    """``smehs-sym montecarlo``: run the study, write ``--out`` and print the tables.

    Parameters
    ----------
    argv : list of str or None
        Runs, seed, workers, ranges, tuning and solver of the study and the
        ``--out`` folder; None means ``sys.argv[1:]``.

    Returns
    -------
    int
        0 with the results written and printed.

    Raises
    ------
    ValueError
        If ``--workers`` is 0 or below −1, or −1 without ``--scheduler``.
    ArgumentsError
        For bad options (exit 2).
    """
    args = build_parser().parse_args(argv)
    if args.format == "csv" and args.out is None:
        check_output(args, 3)
    if args.workers == 0 or args.workers < -1:
        raise ValueError(f"--workers {args.workers}: must be a positive integer or -1")
    if args.workers == -1 and args.scheduler is None:
        raise ValueError("--workers -1 means all workers of a Dask cluster; give "
                         "--scheduler or a positive number")
    nominal = load_rig(args.params, args.allow_unusual)
    settings = MonteCarloSettings(
        runs=args.runs, seed=args.seed, controllers=args.controllers,
        ranges=merge_ranges(DEFAULT_RANGES, args.ranges),
        effects=RigEffects.off() if args.no_effects else RigEffects(), nominal=nominal,
        solver=args.solver, compiled=not args.no_compile, plant_form=args.plant_form)
    penalty = None if math.isinf(args.tune_cycle_penalty) else args.tune_cycle_penalty
    parameters = (tuned_parameters(settings, args.tune_budget, args.tune_on,
                                   args.tune_draws, penalty, args.tune_companions)
                  if args.tune_budget else None)
    bar = ProgressBar(not args.no_progress)
    with contextlib.ExitStack() as stack:
        workers = args.workers
        if args.scheduler is not None:
            import joblib
            from dask.distributed import Client

            stack.enter_context(Client(args.scheduler))
            stack.enter_context(joblib.parallel_config(backend="dask"))
            workers = -1 if workers == 1 else workers
        try:
            study = run_monte_carlo(settings, workers=workers, batch_size=args.batch_size,
                                    parameters=parameters, progress=bar,
                                    tuning=_tuning_label(args) if parameters else "")
        finally:
            bar.close()
    if args.out is not None:
        for path in write_results(study, args.out):
            print(f"wrote {path}", file=sys.stderr)
    return emit(args, document(study, parameters_of(args, drop=("format",))),
                {f: (lambda f=f: FORMATTERS[f](study)) for f in FORMATTERS})


def _tuning_label(args: argparse.Namespace) -> str:
    where = (f"on the realistic rig: the nominal and {args.tune_draws - 1} drawn rig(s) "
             "with the rig effects" if args.tune_on == "realistic" else
             "on the perfect rig")
    if args.tune_on == "realistic":
        where += (", a limit-cycling set rejected" if math.isinf(args.tune_cycle_penalty)
                  else f", {args.tune_cycle_penalty:g} m per limit-cycling draw")
        where += f", companions {'+'.join(args.tune_companions)}"
    return f"--tune-on {args.tune_on}: {where}, {args.tune_budget} evaluations each"
