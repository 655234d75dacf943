"""Case "montecarlo": wall time of the issue-12 Monte-Carlo study (both experiments,
every controller, rig effects on, compiled RK4) on 1 and 2 local worker processes."""

from __future__ import annotations

import time

from smehs_sym.benchmarks.harness import CASE_PARAMETERS_DOC, Figure, Report, Settings
from smehs_sym.docstrings import fill_from
from smehs_sym.paper import monte_carlo as mc
from smehs_sym.paper.scenarios import damping_scenario, tracking_scenario

FULL_RUNS = 40
"""Rigs of the full run on 2 workers (the report's study has 200; 40 keep the whole
benchmark within 20 minutes, the cost per rig is what the figure shows)."""
SERIAL_RUNS = 10
"""Rigs of the full run on 1 worker (the cost per rig)."""


def _settings(settings: Settings, runs: int) -> mc.MonteCarloSettings:
    if settings.quick:
        return mc.MonteCarloSettings(
            runs=runs, controllers=("cascade",), compiled=False,
            tracking=tracking_scenario(duration=0.15),
            damping=damping_scenario(duration=0.3, step_time=0.1, hold=0.05))
    return mc.MonteCarloSettings(runs=runs)


@fill_from({"case_parameters": CASE_PARAMETERS_DOC})
def case_monte_carlo(settings: Settings, report: Report) -> None:
    """The study on 1 worker (``SERIAL_RUNS`` rigs) and on 2 (``FULL_RUNS``), after one
    warm-up rig that compiles the horizons (their compile time is reported apart).

    {{case_parameters}}
    """
    serial_runs, full_runs = (2, 2) if settings.quick else (SERIAL_RUNS, FULL_RUNS)
    t0 = time.perf_counter()
    mc.run_monte_carlo(_settings(settings, 1))  # compiles (cached on disk for workers)
    warm = time.perf_counter() - t0
    serial = mc.run_monte_carlo(_settings(settings, serial_runs), workers=1)
    parallel = mc.run_monte_carlo(_settings(settings, full_runs), workers=2)
    runs_per_rig = 3 * len(serial.settings.controllers)
    what = ("quick: cascade, 0.15/0.3 s runs, not compiled" if settings.quick else
            "3 controllers x (tracking 4 s, damping 3 s without and with ADS), compiled "
            "RK4, rig effects on, default gains")
    fails = len(parallel.failures())
    speedup = (serial.wall_time / serial_runs) / (parallel.wall_time / full_runs)
    report.figures += [
        Figure(key="mc.warmup", title="first rig, compiling the horizons", unit="s",
               value=warm, note=what),
        Figure(key="mc.serial", title=f"{serial_runs}-rig study on 1 worker", unit="s",
               value=serial.wall_time,
               note=f"{serial.wall_time / serial_runs:.3g} s per rig "
                    f"({runs_per_rig} simulations)"),
        Figure(key="mc.parallel", title=f"{full_runs}-rig study on 2 workers", unit="s",
               value=parallel.wall_time,
               note=f"{parallel.wall_time / full_runs:.3g} s per rig; speed-up over 1 "
                    f"worker per rig {speedup:.2f}x; "
                    f"{fails} of {3 * len(parallel.rows)} runs gave no number"),
    ]
