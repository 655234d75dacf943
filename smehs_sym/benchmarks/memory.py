"""Case "memory": peak resident memory of the damping map and of the streamed
Monte-Carlo study (at N and N/10: streamed results do not grow with N), each in a fresh
interpreter."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

from smehs_sym.benchmarks.damping import memory_damping_map
from smehs_sym.benchmarks.harness import (
    CASE_PARAMETERS_DOC,
    Figure,
    NotAvailableError,
    Report,
    Settings,
    measure_peak_rss,
    not_available,
)
from smehs_sym.benchmarks.throughput import _spec, run_study
from smehs_sym.docstrings import fill_from

MEMORY_LIMIT_MIB = 1024.0


def memory_idle(settings: Settings) -> dict:
    """The interpreter with smehs_sym, casadi, scipy and control imported (reference).

    Parameters
    ----------
    settings : Settings
        Unused (the same signature as every memory case).

    Returns
    -------
    dict
        ``{"what": "imports only"}``.
    """
    import casadi  # noqa: F401
    import control  # noqa: F401
    import scipy.integrate  # noqa: F401

    import smehs_sym.loop.simulate  # noqa: F401

    return {"what": "imports only"}


def memory_montecarlo(settings: Settings) -> dict:
    """The streamed Monte-Carlo study of case mc_throughput (§5.3 runs with rig effects,
    compiled adaptive RK4) with ``settings.montecarlo_runs`` runs in this process: only
    summary numbers are kept per run.

    Parameters
    ----------
    settings : Settings
        The run's settings.

    Returns
    -------
    dict
        Runs, wall time (s) and runs that gave a number.
    """
    wall, rows = run_study(_spec(settings, settings.montecarlo_runs), 1)
    return {"runs": len(rows), "wall_s": wall,
            "ok": sum(r[0] == "ok" for r in rows)}


def memory_montecarlo_tenth(settings: Settings) -> dict:
    """:func:`memory_montecarlo` with a tenth of the runs (peak RSS must not grow with N
    when results are streamed).

    Parameters
    ----------
    settings : Settings
        The run's settings (``montecarlo_runs`` is divided by ten).

    Returns
    -------
    dict
        Runs, wall time (s) and runs that gave a number.
    """
    return memory_montecarlo(dataclasses.replace(
        settings, montecarlo_runs=max(1, settings.montecarlo_runs // 10)))


MEMORY_CASES: dict[str, Callable[[Settings], dict]] = {
    "damping_map": memory_damping_map, "idle": memory_idle, "montecarlo": memory_montecarlo,
    "montecarlo_tenth": memory_montecarlo_tenth,
}
"""What a fresh interpreter runs for a peak-RSS figure (``--memory-case NAME``)."""


@fill_from({"case_parameters": CASE_PARAMETERS_DOC})
def case_memory(settings: Settings, report: Report) -> None:
    """Peak RSS of the damping map and of the Monte-Carlo batch, fresh interpreters.

    {{case_parameters}}
    """
    idle = None
    if settings.extras:
        try:
            idle = measure_peak_rss("idle", settings)["peak_rss_mib"]
        except (NotAvailableError, RuntimeError) as exc:
            report.notes.append(f"memory: reference interpreter failed: {exc}")
    cases = (
        ("mem.damping_map", "damping_map",
         f"peak RSS, damping map of {settings.damping_points:,} operating points"),
        ("mem.montecarlo_tenth", "montecarlo_tenth",
         f"peak RSS, {max(1, settings.montecarlo_runs // 10)}-run streamed Monte-Carlo "
         "study (mc_throughput's runs, 1 process)"),
        ("mem.montecarlo", "montecarlo",
         f"peak RSS, {settings.montecarlo_runs}-run streamed Monte-Carlo study "
         "(mc_throughput's runs: §5.3 with rig effects, adaptive RK4, summary numbers "
         "kept; 1 process)"),
    )
    for key, case, title in cases:
        if idle is not None:
            title += f"; the bare interpreter with the imports: {idle:.0f} MiB"
        target = f"< {MEMORY_LIMIT_MIB:g} MiB"
        if case not in MEMORY_CASES:
            report.figures.append(not_available(key, title, "MiB",
                                                f"no {case} memory case", target))
            continue
        try:
            out = measure_peak_rss(case, settings)
        except NotAvailableError as exc:
            report.figures.append(not_available(key, title, "MiB", str(exc), target))
            continue
        rss = out.pop("peak_rss_mib")
        report.figures.append(Figure(key=key, title=title, unit="MiB", value=rss,
                                     target=target, met=bool(rss < MEMORY_LIMIT_MIB),
                                     note=", ".join(f"{k} = {v:.4g}" if isinstance(v, float)
                                                    else f"{k} = {v}"
                                                    for k, v in out.items())))
