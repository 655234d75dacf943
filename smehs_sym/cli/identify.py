"""Fit rig parameters to logs, with confidence; or suggest an identification experiment.

    smehs-sym identify --log run.csv [--log more.csv ...] --fit NAME[,NAME...]
        [--params start.toml] [--out fitted.toml] [--format text|json|markdown]
        (json: one smehs-sym/1 document, docs/outputs.md)
        [--plot fit.png] [--noise x_L=3e-6,p1=25e3,p2=25e3] [--signals x_L,p1,p2]
        [--substeps N] [--max-iter N] [--max-wall-time S]
    smehs-sym identify --suggest experiment.csv --fit NAME[,NAME...] [--params start.toml]
        [--duration S] [--ts S] [--velocity M/S] [--min-frequency HZ] [--max-frequency HZ]
        [--p2-set PA] [--load N] [--seed N] [--simulate-on rig.toml [--noise-seed N]]

Logs are CSV in the simulator's format (columns time [s], u1 [1], u2 [1], x_L [m],
p1 [Pa], p2 [Pa], optionally f_L [N]; other columns are ignored). The fit is multiple
shooting on the plant's RK4 step solved by Ipopt (docs/identification.md). The output
has the fitted values, standard errors, intervals, correlations, s², residual RMS per
signal and cond(J'J), and a warning naming the combinations the data cannot separate.
Warnings are part of the output in every format and are also printed to stderr for
json and markdown. --out (TOML, loadable with --params everywhere) and --plot are
written atomically when the fit converged, and also when it stopped at the wall or
iteration limit (said in the headline and a warning; the TOML then begins with a
"NOT CONVERGED" comment and holds the last iterate); a solve that failed otherwise
writes nothing (exit status 1). There is no wall-clock limit unless --max-wall-time
gives one: the iterations (--max-iter, 100) bound every fit.

--suggest writes a closed-loop identification experiment (references x_d, p2_set, the
commands and the predicted response, in the simulator's CSV format) and prints the
confidence a fit from it would have; with --simulate-on it is run on that rig instead
of the start one, with --noise-seed with sensor noise added: a synthetic log.
"""

from __future__ import annotations

import argparse
import sys

from smehs_sym.atomic import write_text
from smehs_sym.cli.common import OneLineParser, add_params_option, load_rig, output_file
from smehs_sym.cli.output import parameters_of
from smehs_sym.identification.excitation import ExcitationDesign, run_on, suggest_experiment
from smehs_sym.identification.fit import identify
from smehs_sym.identification.logs import MEASURED
from smehs_sym.identification.request import DEFAULT_NOISE
from smehs_sym.presentation.identification import (
    FORMATS,
    format_result,
    format_suggestion,
    result_document,
    suggestion_document,
)


def _noise(text: str) -> dict[str, float]:
    out = {}
    for item in (t.strip() for t in text.split(",") if t.strip()):
        name, sep, value = item.partition("=")
        if not sep:
            raise ValueError(f"--noise: {item!r} is not NAME=VALUE (e.g. x_L=3e-6)")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise ValueError(f"--noise: {name.strip()} = {value!r} is not a number") from None
    return out


_DESIGN_OPTIONS: tuple[tuple[str, str, str, str], ...] = (
    ("--duration", "duration", "S", "length, s"),
    ("--ts", "sample_time", "S", "sample time, s"),
    ("--velocity", "velocity", "M/S", "peak rod velocity of the reference, m/s"),
    ("--min-frequency", "min_frequency", "HZ", "lowest sine of the multisine, Hz"),
    ("--max-frequency", "max_frequency", "HZ", "highest sine, Hz"),
    ("--p2-set", "p2_set", "PA", "rod-side pressure held by valve 2, Pa"),
    ("--load", "load", "N", "load force, N"),
    ("--seed", "seed", "N", "seed of the phases"),
)
"""The options of the suggested experiment: option, field of :class:`ExcitationDesign`
(its default), metavar, meaning with unit."""


def _parser() -> argparse.ArgumentParser:
    ap = OneLineParser(
        prog="smehs-sym identify", description=__doc__.splitlines()[0],
        epilog="Logs: CSV in the simulator's format (time [s], u1 [1], u2 [1], x_L [m], "
               "p1 [Pa], p2 [Pa], optionally f_L [N]). Method, options, defaults and an "
               "example: docs/identification.md.")
    ap.add_argument("--log", action="append", metavar="FILE.csv", default=[],
                    help="a rig log (repeatable: several experiments fitted jointly)")
    ap.add_argument("--fit", required=True, metavar="NAME[,NAME...]",
                    help="RigParameters fields to fit, e.g. bulk_modulus,viscous_friction")
    add_params_option(ap)
    ap.add_argument("--out", metavar="FILE.toml", type=output_file,
                    help="write the fitted parameters (TOML)")
    ap.add_argument("--format", choices=FORMATS, default="text")
    ap.add_argument("--plot", metavar="FILE.png", type=output_file,
                    help="measured vs fitted and residuals")
    defaults = ",".join(f"{k}={v:g}" for k, v in DEFAULT_NOISE.items())
    ap.add_argument("--noise", type=_noise, default={}, metavar="NAME=SD,...",
                    help=f"sensor noise standard deviations, SI (default {defaults}); "
                         "the weights are 1/noise")
    ap.add_argument("--signals", default=",".join(MEASURED), metavar="x_L,p1,p2",
                    help="the measured signals that enter the fit (default all)")
    ap.add_argument("--substeps", type=int, default=None, metavar="N",
                    help="RK4 steps per sample (default: steps <= 62.5 us, the simulator's)")
    ap.add_argument("--max-iter", type=int, default=100, metavar="N",
                    help="Ipopt iterations (100)")
    ap.add_argument("--max-wall-time", type=float, default=None, metavar="S",
                    help="Ipopt wall-clock limit, s (default none: --max-iter bounds the "
                         "fit, so that its result does not depend on the machine's load)")
    ex = ap.add_argument_group("suggested experiment (--suggest)")
    ex.add_argument("--suggest", metavar="FILE.csv", type=output_file,
                    help="write an identification experiment for --fit instead of fitting")
    d = ExcitationDesign()
    for option, field, metavar, meaning in _DESIGN_OPTIONS:
        default = getattr(d, field)
        kind, shown = (int, f"{default}") if field == "seed" else (float, f"{default:g}")
        ex.add_argument(option, type=kind, default=default, metavar=metavar,
                        help=f"{meaning} ({shown})")
    ex.add_argument("--simulate-on", metavar="FILE.toml",
                    help="run the experiment on this rig instead (a synthetic log)")
    ex.add_argument("--noise-seed", type=int, default=None, metavar="N",
                    help="with --simulate-on: add sensor noise (--noise levels), this seed")
    return ap


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point.

    Parameters
    ----------
    argv : list of str, optional
        The arguments after ``smehs-sym identify`` (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status: 0 for a fit, also one stopped at the wall or iteration limit
        (reported as such, the last iterate written and marked); 1 when the solve failed
        otherwise (nothing written).

    Raises
    ------
    ValueError
        A bad option or log; ``smehs-sym`` prints it as one line and exits with 2.
    """
    args = _parser().parse_args(argv)
    start = load_rig(args.params, args.allow_unusual)
    if args.suggest:
        return _suggest(args, start)
    if not args.log:
        raise ValueError("give at least one --log FILE.csv (or --suggest FILE.csv)")
    for name in ("simulate_on", "noise_seed"):
        if getattr(args, name) is not None:
            raise ValueError(f"--{name.replace('_', '-')} is an option of --suggest")
    result = identify(args.log, args.fit, start, noise=args.noise, signals=args.signals,
                      substeps=args.substeps, max_iter=args.max_iter,
                      max_wall_time=args.max_wall_time)
    sys.stdout.write(result_document(result, parameters_of(args, ("format",))).to_json()
                     if args.format == "json" else format_result(result, args.format))
    if args.format != "text":
        for w in result.warnings:
            print(f"warning: {w}", file=sys.stderr)
    stop = result.solver.limit_text()  # a bound ended the solve: said in the warnings
    if not result.solver.success and not stop:
        print(f"error: the fit did not converge ({result.solver.status}); nothing written",
              file=sys.stderr)
        return 1
    if args.out:
        header = "" if not stop else (
            f"# NOT CONVERGED: the identification {stop}; these are the last iterate's "
            "values (start a new fit from them with --params)\n")
        write_text(args.out, header + result.fitted.to_toml())
        print(f"wrote {args.out}" + (" (the last iterate)" if stop else ""), file=sys.stderr)
    if args.plot:
        from smehs_sym.presentation.identification import write_fit_plot

        print(f"wrote {write_fit_plot(result, args.plot)}", file=sys.stderr)
    return 0


def _suggest(args: argparse.Namespace, start) -> int:
    if args.log or args.out or args.plot:
        raise ValueError("--suggest designs an experiment: --log, --out and --plot are "
                         "options of a fit")
    if args.noise_seed is not None and args.simulate_on is None:
        raise ValueError("--noise-seed needs --simulate-on FILE.toml")
    design = ExcitationDesign(
        duration=args.duration, sample_time=args.ts, velocity=args.velocity,
        min_frequency=args.min_frequency, max_frequency=args.max_frequency,
        p2_set=args.p2_set, load=args.load, seed=args.seed)
    truth = load_rig(args.simulate_on, args.allow_unusual) if args.simulate_on else None
    exp = suggest_experiment(args.fit, start, design, noise=args.noise)
    run = exp.simulation
    if truth is not None:
        run = run_on(exp, truth, noise=args.noise, seed=args.noise_seed)
    sys.stdout.write(suggestion_document(exp, parameters_of(args, ("format",))).to_json()
                     if args.format == "json" else format_suggestion(exp, args.format))
    if args.format != "text":
        for w in exp.warnings:
            print(f"warning: {w}", file=sys.stderr)
    csv_path, side = run.to_csv(args.suggest)
    how = "" if args.simulate_on is None else f" (run on {args.simulate_on}" + (
        "" if args.noise_seed is None else f", sensor noise seed {args.noise_seed}") + ")"
    print(f"wrote {csv_path}{how} and its units and metadata {side}", file=sys.stderr)
    return 0
