"""The paper's experiments on N uncertain rigs with sensor noise and valve non-idealities.

    smehs-sym montecarlo [--runs 200] [--seed 0] [--workers 2] [--controllers a,b,c]
        [--range FIELD=LOW:HIGH[:factor|log|absolute]]... [--no-effects] [--tune-budget N]
        [--solver rk4_adaptive] [--no-compile] [--batch-size 5] [--scheduler ADDRESS]
        [--out DIR] [--format text|csv|json|markdown] [--no-progress]

Every controller is built on the nominal rig (``--params``) and run on each drawn rig
(``smehs_sym.paper.monte_carlo``): §5.2 tracking, §5.3 without and with ADS. The
default ranges are issue 12's (β_e ±30 %, dead volumes ±30 %, K_v1, K_v2 ±20 %, b ×0.5–2,
m ±10 %, Coulomb 0–500 N, K_c0 ×0.3–3, valve frequencies ±20 %); ``--range`` replaces
or adds one (a factor on the nominal value unless ``:absolute``). ``--out DIR`` writes
``results.csv`` (one row per rig and controller) and ``summary.json``, atomically, and
with ``--format csv`` every table as ``DIR/<table>.csv``; ``--format json`` prints one
document of the ``smehs-sym/1`` schema (docs/outputs.md).
``--scheduler tcp://HOST:8786`` runs the batches on an existing Dask cluster (joblib's
Dask backend); otherwise ``--workers`` local processes. A progress bar goes to stderr.
"""

from __future__ import annotations

import argparse
import contextlib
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
from smehs_sym.report.monte_carlo import FORMATTERS, document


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
        if self._bar is not None:
            self._bar.close()


def build_parser() -> OneLineParser:
    """The argument parser (also used by the docs)."""
    ap = OneLineParser(prog="smehs-sym montecarlo", description=__doc__.splitlines()[0])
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
    ap.add_argument("--solver", choices=SOLVERS, default=MonteCarloSettings.solver,
                    help=f"plant integrator (default {MonteCarloSettings.solver})")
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
    """Command-line entry point."""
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
        solver=args.solver, compiled=not args.no_compile)
    parameters = tuned_parameters(settings, args.tune_budget) if args.tune_budget else None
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
                                    parameters=parameters, progress=bar)
        finally:
            bar.close()
    if args.out is not None:
        for path in write_results(study, args.out):
            print(f"wrote {path}", file=sys.stderr)
    return emit(args, document(study, parameters_of(args, drop=("format",))),
                {f: (lambda f=f: FORMATTERS[f](study)) for f in FORMATTERS})


def tuned_parameters(settings: MonteCarloSettings, budget: int) -> dict:
    """Every controller tuned on the nominal rig as ``smehs-sym experiments`` does; its
    parameter vectors for the study."""
    from smehs_sym.paper.experiments import run_paper_experiments
    from smehs_sym.paper.monte_carlo import parameters_from_experiments

    data = run_paper_experiments(settings.nominal, controllers=settings.controllers,
                                 solver="rk4", compiled=True, tune_budget=budget,
                                 mismatch=False, sample_time=settings.sample_time)
    return parameters_from_experiments(data)
