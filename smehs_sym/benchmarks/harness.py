"""The benchmark's harness: timing, figures, the same-answer checks, output formats.

Every figure is the median of repeated runs of the toolkit path and of a real
alternative (:mod:`smehs_sym.benchmarks.baseline_numpy` holds the plain numpy/scipy
transcriptions), their ratio and the target of issue 7. Before anything is timed, each
baseline is checked to compute the same answer as the toolkit path it is compared with
(:func:`check_close`); a mismatch aborts the run. A figure that cannot be measured (a
tool is missing) is reported as "not available: <reason>", never as a number.

Machines are noisy: only medians and ratios of runs made in the same process, one after
the other, are reported; the spread (min–max) is shown with each median.
"""

from __future__ import annotations

import dataclasses
import datetime
import json
import os
import platform
import resource
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from smehs_sym.docstrings import fill_from
from smehs_sym.paper.experiments import damping_controller
from smehs_sym.paper.scenarios import damping_scenario
from smehs_sym.plant.params import PAPER_RIG
from smehs_sym.presentation.output import Document
from smehs_sym.presentation.table import Table

MIB = 1024.0 * 1024.0


class NotAvailableError(Exception):
    """A figure cannot be measured (a toolkit part is missing); the message says why."""


class BaselineMismatchError(AssertionError):
    """A baseline does not compute the same answer as the toolkit path."""


@dataclass(frozen=True)
class Timing:
    """Wall times of repeated runs, s.

    Attributes
    ----------
    samples : tuple of float
        Wall time of each timed run, s.
    """

    samples: tuple[float, ...]

    @property
    def median(self) -> float:
        """Median of the samples, s."""
        return float(np.median(self.samples))

    @property
    def spread(self) -> tuple[float, float]:
        """``(fastest, slowest)`` of the samples, s."""
        return float(min(self.samples)), float(max(self.samples))


def time_repeated(fn: Callable[[], object], repeats: int, warmup: int = 1) -> Timing:
    """Run ``fn`` ``warmup`` times untimed, then ``repeats`` times timed (perf_counter).

    Parameters
    ----------
    fn : callable
        The work to time, called without arguments.
    repeats : int
        Timed calls (at least 1).
    warmup : int
        Untimed calls first (compilation, caches).

    Returns
    -------
    Timing
        One wall time per timed call, s.

    Raises
    ------
    ValueError
        If ``repeats`` < 1.
    """
    if repeats < 1:
        raise ValueError(f"repeats = {repeats!r} must be at least 1")
    for _ in range(warmup):
        fn()
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
    return Timing(tuple(samples))


@dataclass(frozen=True)
class Figure:
    """One reported figure.

    ``value`` is the toolkit's median (or a single measured quantity), ``baseline``
    the alternative's median in the same unit, ``ratio`` = baseline / value (a speed-up)
    where a baseline exists. ``met`` is None when there is no target or no number.

    Attributes
    ----------
    key : str
        Short identifier (first column of the outputs).
    title : str
        What is measured.
    unit : str
        Unit of ``value`` and ``baseline`` (``s``, ``instructions``, ``MiB``, ...).
    value : float or None
        The toolkit's median (or the measured quantity); None if not available.
    spread : tuple of float or None
        ``(min, max)`` of the toolkit's runs, ``unit``.
    baseline : float or None
        The alternative's median, ``unit``.
    baseline_spread : tuple of float or None
        ``(min, max)`` of the alternative's runs, ``unit``.
    baseline_name : str
        What the alternative is.
    ratio : float or None
        baseline / value (a speed-up for times).
    target : str
        The issue's target, e.g. ``>= 10x faster`` (empty: none).
    met : bool or None
        Whether the target is met; None without a target or a number.
    note : str
        How it was measured, or ``not available: <reason>``.
    """

    key: str
    title: str
    unit: str
    value: float | None = None
    spread: tuple[float, float] | None = None
    baseline: float | None = None
    baseline_spread: tuple[float, float] | None = None
    baseline_name: str = ""
    ratio: float | None = None
    target: str = ""
    met: bool | None = None
    note: str = ""

    @property
    def available(self) -> bool:
        """Whether the figure has a number (``value`` is not None)."""
        return self.value is not None


def not_available(key: str, title: str, unit: str, reason: str, target: str = "") -> Figure:
    """A figure that could not be measured, with the reason.

    Parameters
    ----------
    key : str
        Short identifier.
    title : str
        What would have been measured.
    unit : str
        Its unit.
    reason : str
        Why it could not be measured.
    target : str
        The issue's target, if any.

    Returns
    -------
    Figure
        Without a value; ``note`` is ``not available: <reason>``.
    """
    return Figure(key=key, title=title, unit=unit, target=target,
                  note=f"not available: {reason}")


def speedup_figure(key: str, title: str, toolkit: Timing, baseline: Timing,
                   baseline_name: str, min_ratio: float | None, note: str = "") -> Figure:
    """A timed toolkit path against a timed baseline; target is a minimum speed-up.

    Parameters
    ----------
    key : str
        Short identifier.
    title : str
        What is measured.
    toolkit : Timing
        Wall times of the toolkit path, s.
    baseline : Timing
        Wall times of the alternative, s.
    baseline_name : str
        What the alternative is.
    min_ratio : float or None
        The target speed-up (None: no target).
    note : str
        How it was measured.

    Returns
    -------
    Figure
        Medians in s, their spreads, ratio = baseline / toolkit and whether it meets
        ``min_ratio``.
    """
    ratio = baseline.median / toolkit.median
    return Figure(
        key=key, title=title, unit="s", value=toolkit.median, spread=toolkit.spread,
        baseline=baseline.median, baseline_spread=baseline.spread,
        baseline_name=baseline_name, ratio=ratio,
        target="" if min_ratio is None else f">= {min_ratio:g}x faster",
        met=None if min_ratio is None else bool(ratio >= min_ratio), note=note,
    )


def check_close(what: str, got: np.ndarray, want: np.ndarray, scale: np.ndarray | float,
                rtol: float) -> float:
    """Raise :class:`BaselineMismatchError` unless |got − want| / scale ≤ rtol everywhere.

    Returns the largest scaled difference.

    Parameters
    ----------
    what : str
        What is compared (for the message).
    got : numpy.ndarray
        The baseline's answer.
    want : numpy.ndarray
        The toolkit's answer, same shape.
    scale : numpy.ndarray or float
        Typical magnitude per entry (e.g. 1e7 for pressures in Pa, 0.1 for
        positions in m), broadcast against the difference.
    rtol : float
        Largest allowed scaled difference.

    Returns
    -------
    float
        The largest scaled difference |got − want| / scale (0 for empty arrays).

    Raises
    ------
    BaselineMismatchError
        If the shapes differ, a value is not finite, or the difference exceeds ``rtol``.
    """
    got, want = np.asarray(got, float), np.asarray(want, float)
    if got.shape != want.shape:
        raise BaselineMismatchError(f"{what}: shapes differ, {got.shape} vs {want.shape}")
    if not (np.all(np.isfinite(got)) and np.all(np.isfinite(want))):
        raise BaselineMismatchError(f"{what}: non-finite values")
    err = float(np.max(np.abs(got - want) / scale)) if got.size else 0.0
    if err > rtol:
        raise BaselineMismatchError(
            f"{what}: baseline and toolkit differ by {err:.3g} (scaled), tolerance {rtol:g}"
        )
    return err


@dataclass(frozen=True)
class Settings:
    """How much work each case does (full run or ``--quick``).

    Attributes
    ----------
    quick : bool
        The ``--quick`` settings (not the issue's figures).
    sim_horizon : float
        Simulated time of the simulation cases, both sides, s.
    sim_repeats : int
        Timed runs of the toolkit's simulation.
    baseline_sim_repeats : int
        Timed runs of the baseline simulation.
    damping_points : int
        Operating points of the damping map.
    damping_repeats : int
        Timed runs of the damping map.
    baseline_damping_points : int
        Points of the baseline's per-point loop (timed, scaled per point).
    step_samples : int
        Controller steps per timing run.
    step_repeats : int
        Timed runs of the controller step.
    montecarlo_runs : int
        Rigs of the Monte-Carlo throughput case.
    montecarlo_horizon : float
        Simulated time of each Monte-Carlo run, s.
    extras : bool
        Also profiles, the float build, second routes and the idle reference.
    ident_duration : float
        Seconds of 1 kHz data of the identification case.
    """

    quick: bool
    sim_horizon: float          # s simulated, both sides
    sim_repeats: int
    baseline_sim_repeats: int
    damping_points: int         # operating points in the damping map
    damping_repeats: int
    baseline_damping_points: int  # points of the per-point loop (timed; scaled per point)
    step_samples: int           # controller steps per timing run
    step_repeats: int
    montecarlo_runs: int
    montecarlo_horizon: float
    extras: bool                # profiles, float build, second routes, idle reference
    ident_duration: float = 3.0  # s of 1 kHz data of the identification case

    @staticmethod
    def full() -> Settings:
        """The full run's settings (``smehs-sym bench``).

        Few repeats (medians of 2-3), so that the full run stays within about 20 minutes
        on 2 shared cores; the 10 000-run Monte-Carlo case is most of it.

        Returns
        -------
        Settings
            The issue's settings (3 s horizons, 10 000 damping points, 1000 rigs).
        """
        return Settings(quick=False, sim_horizon=3.0, sim_repeats=2, baseline_sim_repeats=1,
                        damping_points=10_000, damping_repeats=2,
                        baseline_damping_points=10_000, step_samples=3000, step_repeats=3,
                        montecarlo_runs=1000, montecarlo_horizon=3.0, extras=True,
                        ident_duration=3.0)

    @staticmethod
    def quick_settings() -> Settings:
        """The ``--quick`` settings: shorter horizons and fewer points.

        Returns
        -------
        Settings
            The smoke-test settings (0.15 s horizons, 400 points, 3 rigs, no extras).
        """
        return Settings(quick=True, sim_horizon=0.15, sim_repeats=2, baseline_sim_repeats=1,
                        damping_points=400, damping_repeats=2, baseline_damping_points=400,
                        step_samples=300, step_repeats=2, montecarlo_runs=3,
                        montecarlo_horizon=0.15, extras=False, ident_duration=0.3)


def _peak_rss_mib_self() -> float:
    """VmHWM of this process, MiB (Linux); ru_maxrss elsewhere."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return float(line.split()[1]) * 1024.0 / MIB
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024.0 / MIB


def measure_peak_rss(case: str, settings: Settings) -> dict:
    """Run memory case ``case`` in a fresh interpreter (``smehs-sym bench --memory-case``);
    its peak RSS and what it did.

    Parameters
    ----------
    case : str
        A key of :data:`smehs_sym.benchmarks.memory.MEMORY_CASES`.
    settings : Settings
        Only ``quick`` is passed on.

    Returns
    -------
    dict
        The case's JSON line: what it did and ``peak_rss_mib`` (VmHWM of the child, MiB).

    Raises
    ------
    NotAvailableError
        If the child exits 3 (a tool is missing).
    RuntimeError
        If the child fails otherwise.
    subprocess.TimeoutExpired
        If it runs longer than 30 minutes.
    """
    cmd = [sys.executable, "-m", "smehs_sym.cli", "bench", "--memory-case", case]
    if settings.quick:
        cmd.append("--quick")
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=1800)
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["(no output)"]
        if proc.returncode == 3:
            raise NotAvailableError(tail[0])
        raise RuntimeError(f"memory case {case!r} failed ({proc.returncode}): {tail[0]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def machine_description() -> dict:
    """CPU model, logical CPUs, memory, Python and key package versions.

    Returns
    -------
    dict
        ``date_utc``, ``cpu``, ``nproc``, ``memory_gib`` (None if unknown), ``python``,
        ``numpy``, ``scipy``, ``casadi``, ``control`` versions and ``platform``.
    """
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = None
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                mem = float(line.split()[1]) / 1024.0 / 1024.0
    except OSError:
        pass
    import casadi
    import control
    import scipy

    return {
        "date_utc": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "cpu": cpu, "nproc": os.cpu_count(),
        "memory_gib": None if mem is None else round(mem, 1),
        "python": platform.python_version(), "numpy": np.__version__,
        "scipy": scipy.__version__, "casadi": casadi.__version__,
        "control": control.__version__, "platform": platform.platform(),
    }


def _fmt_value(value: float | None, unit: str) -> str:
    if value is None:
        return "-"
    if unit == "s":
        for scale, name in ((1.0, "s"), (1e-3, "ms"), (1e-6, "us"), (1e-9, "ns")):
            if abs(value) >= scale or scale == 1e-9:
                return f"{value / scale:.3g} {name}"
    if unit in ("instructions", "x real time"):
        return f"{value:,.0f}" if abs(value) >= 100 else f"{value:.3g}"
    return f"{value:.4g} {unit}"


_DOC_RESULTS_ARGS = """\
figures : sequence of Figure
    The measured figures.
machine : dict
    :func:`machine_description`.
settings : Settings
    The run's settings (quick or full).
notes : sequence of str
    Checks and notes collected while the cases ran.
"""
"""Numpydoc entries shared by format_text and document (:mod:`smehs_sym.docstrings`)."""


@fill_from({"results_args": _DOC_RESULTS_ARGS})
def format_text(figures: Sequence[Figure], machine: dict, settings: Settings,
                notes: Sequence[str]) -> str:
    """The results as an aligned plain-text table, followed by the notes.

    Parameters
    ----------
    {{results_args}}

    Returns
    -------
    str
        A header with the machine, the table (times in s/ms/us/ns), what each figure
        is with its spreads, and the notes.
    """
    mode = "QUICK (shorter horizons/fewer points; not the issue's figures)" if \
        settings.quick else "full"
    head = [
        f"smehs-sym benchmark, {mode} run, {machine['date_utc']}",
        f"machine: {machine['cpu']}, {machine['nproc']} logical CPUs, "
        f"{machine['memory_gib']} GiB; Python {machine['python']}, numpy "
        f"{machine['numpy']}, scipy {machine['scipy']}, casadi {machine['casadi']}, "
        f"control {machine['control']}",
        "",
    ]
    rows = [("figure", "toolkit (median)", "baseline (median)", "ratio", "target", "met")]
    for f in figures:
        if not f.available:
            rows.append((f.key, f.note, "", "", f.target, "n/a"))
            continue
        unit_suffix = "" if f.unit in ("s",) else ""
        rows.append((
            f.key,
            _fmt_value(f.value, f.unit) + unit_suffix,
            "" if f.baseline is None else _fmt_value(f.baseline, f.unit),
            "" if f.ratio is None else f"{f.ratio:,.1f}x",
            f.target,
            "" if f.met is None else ("yes" if f.met else "NO"),
        ))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    body = ["", "what each figure is:"]
    for f in figures:
        desc = f"  {f.key}: {f.title}"
        if f.baseline_name:
            desc += f"; baseline: {f.baseline_name}"
        if f.spread is not None:
            desc += f"; toolkit spread {_fmt_value(f.spread[0], f.unit)} .. " \
                    f"{_fmt_value(f.spread[1], f.unit)}"
        if f.baseline_spread is not None:
            desc += f"; baseline spread {_fmt_value(f.baseline_spread[0], f.unit)} .. " \
                    f"{_fmt_value(f.baseline_spread[1], f.unit)}"
        if f.note and f.available:
            desc += f" ({f.note})"
        body.append(desc)
    if notes:
        body += ["", "checks and notes:"] + [f"  - {n}" for n in notes]
    return "\n".join(head + lines + body) + "\n"


def figures_table(figures: Sequence[Figure]) -> Table:
    """The figures as a table (one row each; ``unit`` is the unit of value and
    baseline).

    Parameters
    ----------
    figures : sequence of Figure
        The measured figures.

    Returns
    -------
    Table
        ``benchmark``.
    """
    cols = ("key", "title", "unit", "value", "spread low", "spread high", "baseline",
            "baseline low", "baseline high", "baseline name", "ratio", "target", "met",
            "note")

    def span(s: tuple[float, float] | None) -> tuple[object, object]:
        return (None, None) if s is None else (s[0], s[1])

    rows = tuple((f.key, f.title, f.unit, f.value, *span(f.spread), f.baseline,
                  *span(f.baseline_spread), f.baseline_name, f.ratio, f.target, f.met,
                  f.note) for f in figures)
    return Table("benchmark", "Toolkit against the alternative (medians; ratio = "
                 "baseline / toolkit)", cols, rows)


@fill_from({"results_args": _DOC_RESULTS_ARGS})
def document(figures: Sequence[Figure], machine: dict, settings: Settings,
             notes: Sequence[str], parameters: dict) -> Document:
    """The results as the output document of ``smehs-sym bench``.

    Parameters
    ----------
    {{results_args}}
    parameters : dict
        The command's options.

    Returns
    -------
    Document
        The :func:`figures_table`, the notes, and as data the machine, the settings
        and every figure's fields (``available`` added).
    """
    def fig(f: Figure) -> dict:
        d = dataclasses.asdict(f)
        d["available"] = f.available
        return d

    return Document("smehs-sym bench", parameters, (figures_table(figures),), tuple(notes),
                    {"machine": machine, "settings": dataclasses.asdict(settings),
                     "figures": [fig(f) for f in figures]})


@dataclass
class Report:
    """Figures and notes collected while the cases run.

    Attributes
    ----------
    figures : list of Figure
        The figures, in the order measured.
    notes : list of str
        The same-answer checks and other notes.
    """

    figures: list[Figure] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


CASE_PARAMETERS_DOC = """\
Parameters
----------
settings : Settings
    How much work the case does (full or quick).
report : Report
    Receives the figures and notes.
"""
"""The parameters of every benchmark case ``case_*(settings, report)``, for its docstring
(:mod:`smehs_sym.docstrings`)."""


def ads_controller():
    """The controller of the paper's ADS experiment exactly as the toolkit builds it and
    exports it: :func:`smehs_sym.paper.experiments.damping_controller` (BSTDNDO on valve 1,
    the meter-out pressure regulator with ADS on valve 2, K_a = ``default_ads_gain()``,
    Ts = 1 ms)."""
    return damping_controller(PAPER_RIG)


def ads_scenario(settings: Settings):
    """§5.3: 3 s (full) or a compressed 0.2 s run with the load step at 0.1 s (quick).

    Parameters
    ----------
    settings : Settings
        ``quick`` and ``sim_horizon`` (s) are used.

    Returns
    -------
    Scenario
        The damping scenario.
    """
    if settings.quick:
        return damping_scenario(duration=settings.sim_horizon, hold=0.02,
                                step_time=round(settings.sim_horizon / 2, 3))
    return damping_scenario(duration=settings.sim_horizon)


_PROFILE: dict[str, float] = {}
"""Numbers one case measures for another's profile note (RHS instructions, kernel time)."""
