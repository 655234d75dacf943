"""The benchmark's cases, by name, and the run of a selection of them."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable, Sequence

from smehs_sym.benchmarks.controller_step import case_controller_step
from smehs_sym.benchmarks.damping import case_damping
from smehs_sym.benchmarks.harness import Report, Settings
from smehs_sym.benchmarks.identification import case_identification
from smehs_sym.benchmarks.memory import case_memory
from smehs_sym.benchmarks.monte_carlo import case_monte_carlo
from smehs_sym.benchmarks.simulation import case_simulation
from smehs_sym.benchmarks.throughput import case_throughput

CASES: dict[str, Callable[[Settings, Report], None]] = {
    "simulation": case_simulation, "damping": case_damping,
    "controller_step": case_controller_step, "memory": case_memory,
    "montecarlo": case_monte_carlo, "mc_throughput": case_throughput,
    "identification": case_identification,
}
"""The cases in the order they run (the simulation case measures numbers for the
controller step's notes)."""


def run_cases(settings: Settings, only: Sequence[str] | None = None) -> Report:
    """Run the cases (all, or those named in ``only``) and collect their figures.

    Parameters
    ----------
    settings : Settings
        How much work the case does (full or quick).
    only : sequence of str or None
        Names of :data:`CASES` to run; None or empty: all.

    Returns
    -------
    Report
        The figures and notes of the cases, in run order.
    """
    report = Report()
    # A fresh compile cache for the whole run (shared with the memory subprocesses), so
    # that the reported compile time is a real one and nothing stale is reused.
    cache = tempfile.mkdtemp(prefix="smehs_bench_cache_")
    previous = os.environ.get("SMEHS_SYM_CACHE")
    os.environ["SMEHS_SYM_CACHE"] = cache
    try:
        for name, case in CASES.items():
            if only and name not in only:
                continue
            case(settings, report)
    finally:
        shutil.rmtree(cache, ignore_errors=True)
        if previous is None:
            os.environ.pop("SMEHS_SYM_CACHE", None)
        else:
            os.environ["SMEHS_SYM_CACHE"] = previous
    return report
