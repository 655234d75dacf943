"""Write the analysis report of the rig (``make report``).

Usage: smehs-sym report --out DIR [--params FILE.toml] [--fast] [--mc-runs 200] [--workers 2]

Writes DIR/index.html (self-contained, figures embedded as PNG data URIs), DIR/index.md,
every figure as PNG and SVG under DIR/figures/ and every table as CSV under DIR/tables/.
The report is assembled in a temporary folder next to DIR and renamed into place only
when complete: a failure leaves the previous report (or nothing), never a half-written
one. Progress of the slow parts goes to stderr.
"""

from __future__ import annotations

import sys
import time
import traceback
from pathlib import Path

from smehs_sym.cli.common import OneLineParser, add_params_option, load_rig, output_folder
from smehs_sym.presentation.report_settings import DEFAULT_MC_RUNS, ReportSettings


class Progress:
    """Progress lines on stderr, with the elapsed time."""

    def __init__(self, stream=sys.stderr) -> None:
        self._t0 = time.perf_counter()
        self._stream = stream

    def __call__(self, message: str) -> None:
        print(f"[{time.perf_counter() - self._t0:6.1f} s] {message}", file=self._stream,
              flush=True)


def main(argv: list[str] | None = None) -> int:
    """``smehs-sym report``: build the analysis report into ``--out``.

    Parameters
    ----------
    argv : list of str or None
        ``--out DIR``, ``--fast``, ``--mc-runs``, ``--workers``, ``--params``;
        None reads the process's own.

    Returns
    -------
    int
        The exit status, 0 (errors are raised and turned into the status by
        :func:`smehs_sym.cli.common.run_cli`).

    Raises
    ------
    ValueError
        If ``--mc-runs`` is negative or ``--workers`` below 1, or the rig file is bad.
    ArgumentsError
        For bad options.
    """
    parser = OneLineParser.command("report", __doc__)
    parser.add_argument("--out", default="report", type=output_folder,
                        help="output folder (default: report)")
    parser.add_argument("--fast", action="store_true",
                        help="fewer sweep points and shorter simulations (for tests)")
    parser.add_argument("--traceback", action="store_true",
                        help="on an error, print the full traceback")
    parser.add_argument("--mc-runs", type=int, default=DEFAULT_MC_RUNS,
                        help=f"rigs of the Monte-Carlo section (default {DEFAULT_MC_RUNS}; "
                             "0: none)")
    parser.add_argument("--workers", type=int, default=2,
                        help="worker processes of the Monte-Carlo section (default 2)")
    add_params_option(parser)
    args = parser.parse_args(argv)
    if args.mc_runs < 0 or args.workers < 1:
        raise ValueError(f"--mc-runs {args.mc_runs} must be >= 0 and --workers "
                         f"{args.workers} >= 1")
    rig = load_rig(args.params, args.allow_unusual)
    source = (f"from {args.params}" if args.params else
              "the paper's rig (Table 1 with the documented defaults)")
    settings = ReportSettings(rig=rig, rig_source=source, fast=args.fast,
                              mc_runs=args.mc_runs, workers=args.workers)
    # Imported once the options and the rig are checked: the report's studies pull in
    # python-control, SciPy's signal/stats and pyplot (~1.5 s of start-up a bad option
    # does not need).
    from smehs_sym.presentation.build import build_report

    progress = Progress()
    out = Path(args.out)
    try:
        build_report(out, settings, progress)
    except Exception:
        if args.traceback:
            traceback.print_exc()
        raise
    progress(f"report written to {out / 'index.html'} and {out / 'index.md'}")
    return 0
