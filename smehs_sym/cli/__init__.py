"""The ``smehs-sym`` command: one subcommand per task, each a module of this package.

    smehs-sym summary | damping | bode | locus | experiments | montecarlo | directions |
              energy | identify | report | codegen | bench
              [options; see smehs-sym SUBCOMMAND --help]

Every subcommand's ``main(argv)`` parses its arguments, calls the library and prints;
bad input is one line on stderr and exit status 2, any other failure exit status 1
(:func:`smehs_sym.cli.common.run_cli`). The scripts in ``analysis/`` and
``codegen/generate.py`` are thin wrappers around the same functions.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence

from smehs_sym.cli.common import run_cli

SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "summary": ("smehs_sym.cli.summary:main",
                "the model's signals, parameters and an operating point"),
    "damping": ("smehs_sym.cli.damping:main", "damping tables of the hydraulic mode versus K_a"),
    "bode": ("smehs_sym.cli.study:bode", "Bode diagrams and loop margins"),
    "locus": ("smehs_sym.cli.study:locus", "pole loci along K_a, position, load and gains"),
    "experiments": ("smehs_sym.cli.experiments:main", "the paper's two experiments, simulated"),
    "directions": ("smehs_sym.cli.directions:main",
                   "both directions: the extend-retract cycle, the load drop retracting"),
    "energy": ("smehs_sym.cli.energy:main",
               "energy cost of active damping: balances, supplies, Pareto over K_a"),
    "montecarlo": ("smehs_sym.cli.montecarlo:main",
                   "the experiments on N uncertain rigs with sensor noise (issue 12)"),
    "identify": ("smehs_sym.cli.identify:main",
                 "fit rig parameters to logs, with confidence; suggest an experiment"),
    "report": ("smehs_sym.cli.report:main", "the whole analysis report (make report)"),
    "codegen": ("smehs_sym.cli.codegen:main", "firmware C code of a controller"),
    "bench": ("smehs_sym.cli.bench:main", "the benchmark against plain numpy/scipy (make bench)"),
}
"""Subcommand -> (``module:function(argv)``, one-line description). The modules are
imported on demand, so that a quick subcommand does not load the plotting stack."""


def run(name: str, argv: Sequence[str] | None = None) -> int:
    """Run subcommand ``name`` with ``argv`` (default: the process's arguments).

    The subcommand's module is imported only now (:data:`SUBCOMMANDS`), and its
    ``main`` runs under :func:`smehs_sym.cli.common.run_cli`.

    Parameters
    ----------
    name : str
        A key of :data:`SUBCOMMANDS`, e.g. ``"damping"``.
    argv : sequence of str or None
        The arguments after the subcommand; None lets the subcommand read ``sys.argv``.

    Returns
    -------
    int
        The exit status: 0 on success, 2 for bad input, 1 for any other failure.

    Raises
    ------
    KeyError
        If ``name`` is not a subcommand (:func:`main` checks it first).
    """
    module, function = SUBCOMMANDS[name][0].split(":")
    main_of = getattr(importlib.import_module(module), function)
    return run_cli(main_of, None if argv is None else list(argv))


def _usage() -> str:
    width = max(map(len, SUBCOMMANDS))
    lines = ["usage: smehs-sym SUBCOMMAND [options]  (smehs-sym SUBCOMMAND --help)", "",
             "subcommands:"]
    lines += [f"  {name:<{width}}  {text}" for name, (_, text) in SUBCOMMANDS.items()]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``smehs-sym`` console script.

    Without arguments prints the list of subcommands (exit 2); ``-h``/``--help`` prints it
    with exit 0; an unknown subcommand is one line on stderr (exit 2).

    Parameters
    ----------
    argv : sequence of str or None
        The subcommand and its arguments; None reads ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit status: 0 on success, 2 for bad input, 1 for any other failure.
    """
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ("-h", "--help"):
        print(_usage())
        return 0 if args else 2
    if args[0] not in SUBCOMMANDS:
        print(f"error: unknown subcommand {args[0]!r}; choose one of "
              f"{', '.join(SUBCOMMANDS)}", file=sys.stderr)
        return 2
    return run(args[0], args[1:])
