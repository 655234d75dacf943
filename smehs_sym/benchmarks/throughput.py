"""Case "mc_throughput": Monte-Carlo runs of the §5.3 experiment per second.

Each run is the 3 s §5.3 load drop (BSTDNDO + ADS as the experiments build it) on a rig
drawn from the issue-12 ranges, with the rig effects on (sensors with noise and lag,
valve threshold and hysteresis, the ramped load release), the compiled adaptive RK4
closed loop, through the library's batch runner (:func:`smehs_sym.loop.monte_carlo.
run_batches`, joblib processes). Only summary numbers come back from a run (status,
overshoot, oscillation duration): results are streamed, no trajectory is kept. The
one-off cost (building the CasADi graph and gcc of the horizon, cached on disk for the
workers) is measured apart, before the timed runs; every worker process still builds
its graph once and loads the cached library (part of the timed wall).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
import time

import casadi as ca
import numpy as np

from smehs_sym.benchmarks.harness import (
    Figure,
    NotAvailableError,
    Report,
    Settings,
    ads_controller,
)
from smehs_sym.benchmarks.horizon_profile import (
    horizon_instructions,
    horizon_sentence,
    native_horizon_of,
)
from smehs_sym.loop.metrics import load_step_metrics
from smehs_sym.loop.monte_carlo import batches, draw_rig, run_batches, summarise
from smehs_sym.loop.rig_effects import RigEffects
from smehs_sym.loop.rig_step import RIG_ADAPTIVE_LEVELS, plain_rig_ladder
from smehs_sym.paper.experiments import run_outcome
from smehs_sym.paper.scenarios import damping_scenario

THROUGHPUT_TARGET_RUNS = 10_000
THROUGHPUT_TARGET_WALL = 60.0
"""Issue 13: 10 000 runs of the 3 s §5.3 experiment in at most 60 s on the 2 cores."""
LINEARITY_LIMIT = 1.25
"""Time per run at the largest N over the time per run at the smallest, at most."""
SOLVER = "rk4_adaptive"
PLANT_FORM = "polynomial"
"""The simulated plant's smooth limits in the timed study: the fast form
(:data:`smehs_sym.plant.blocks.SMOOTH_FORMS`), checked against CVODES on the model in
``tests/test_plant_fast_form.py``; what it changes in a study against a change of
integrator is measured by ``python analysis/solver_agreement.py --runs 20 --solvers
rk4_adaptive,rk4,rk4_adaptive:polynomial``. The library's study keeps the model
(``MonteCarloSettings.plant_form``)."""
FULL_SIZES: tuple[int, ...] = (100, 1000, THROUGHPUT_TARGET_RUNS)
"""N of the full run's timed studies on 2 workers (the first also on 1 worker)."""
QUICK_SIZES: tuple[int, ...] = (4, 8)
BATCH = 25
"""Runs per joblib task."""


@dataclasses.dataclass(frozen=True)
class StudySpec:
    """What a batch needs (data only; it travels to the workers).

    Attributes
    ----------
    runs : int
        N of the study (run i has rig i of ``draw_rigs(runs, seed)``).
    seed : int
        Seed of the draws.
    duration, step_time, hold : float
        The §5.3 scenario: length, time of the load drop, hold before the slope, s.
    solver : str
        Plant integrator.
    compiled : bool
        Compile the horizon to C.
    plant_form : str
        The simulated plant's smooth limits.
    """

    runs: int
    seed: int
    duration: float
    step_time: float
    hold: float
    solver: str = SOLVER
    compiled: bool = True
    plant_form: str = PLANT_FORM


def _draw(index: int, seed: int):
    # run i's rig alone: a worker draws only its batches' rigs (all 10 000 in each worker
    # cost seconds of the timed wall)
    return draw_rig(index, seed)


@functools.cache
def _controller():
    return ads_controller()


def damping_batch(spec: StudySpec, batch: list[int]) -> list[tuple[str, float, float]]:
    """Runs ``batch`` of the study: ``(status, max overshoot m, oscillation duration s)``
    each (NaN where the run gave no number).

    Parameters
    ----------
    spec : StudySpec
        The study.
    batch : list of int
        Run indices.

    Returns
    -------
    list of tuple
        One ``(status, overshoot, duration)`` per run.
    """
    scenario = damping_scenario(duration=spec.duration, hold=spec.hold,
                                step_time=spec.step_time)
    out = []
    for i in batch:
        d = _draw(i, spec.seed)
        try:
            run = run_outcome(_controller(), scenario, d.rig, spec.solver, spec.compiled,
                              keep=True, effects=RigEffects().with_seed(d.effects_seed),
                              plant_form=spec.plant_form)
        except Exception as exc:  # noqa: BLE001 - recorded, the study goes on
            out.append((f"failed: {type(exc).__name__}", math.nan, math.nan))
            continue
        if run.result is None:
            out.append((run.status, math.nan, math.nan))
            continue
        # the metrics of every run that ran to its end, "unstable" ones too (with sensor
        # noise the verdict's tail limit is what most runs miss, see docs/rig_effects.md)
        m = load_step_metrics(run.result, spec.step_time)
        out.append((run.status, float(m.max_overshoot), float(m.oscillation_duration)))
    return out


def noisy_levels(spec: StudySpec) -> str:
    """The adaptive step's levels on the samples of run 0 of a study (its plant states,
    valve inputs and the load at each sample's start replayed through
    :func:`~smehs_sym.loop.plant_step.rk4_adaptive_step_function`).

    Parameters
    ----------
    spec : StudySpec
        The study.

    Returns
    -------
    str
        A sentence with the counts per level and the RHS evaluations per sample.
    """
    scenario = damping_scenario(duration=spec.duration, hold=spec.hold,
                                step_time=spec.step_time)
    d = _draw(0, spec.seed)
    run = run_outcome(_controller(), scenario, d.rig, spec.solver, spec.compiled,
                      keep=True, effects=RigEffects().with_seed(d.effects_seed),
                      plant_form=spec.plant_form)
    res = run.result
    if res is None or res.rig_record is None:
        return "(run 0 gave no trajectory to profile)"
    n = res.commands.shape[0]
    rec = res.rig_record
    inputs = np.column_stack([rec.valve_inputs[:n], rec.load_start[:n], np.zeros((n, 3))])
    args = np.vstack([inputs.T, np.tile(d.rig.to_vector()[:, None], (1, n))])
    step = rig_ladder_step("rk4_adaptive", res.sample_time, spec.plant_form).map(n)
    _, levels, evaluations = step(res.states[:-1].T, args)
    levels = np.array(levels).ravel()
    counts = {v: int(np.sum(levels == v)) for v in RIG_ADAPTIVE_LEVELS}
    evals = float(np.mean(np.array(evaluations)))
    split = rig_ladder_step("rk4_split", res.sample_time, spec.plant_form).map(n)
    split_evals = float(np.mean(np.array(split(res.states[:-1].T, args)[2])))
    return (f"Where it goes: with sensor noise the commands jump every sample; replaying "
            f"run 0's samples through the rig path's adaptive plant step gives {counts} "
            f"samples at {'/'.join(map(str, RIG_ADAPTIVE_LEVELS))} substeps, {evals:.1f} "
            "RHS evaluations per sample (the noiseless "
            "§5.3 run: see the simulation profile; the exact-spool step, solver "
            f"rk4_split, takes {split_evals:.1f} on the same samples), plus the controller "
            "step (see step.instructions.double) and the rig effects per sample")


def rig_ladder_step(solver: str, sample_time: float, form: str) -> ca.Function:
    """The plant step with the rig path's ladder (the Monte-Carlo runs': rungs
    :data:`~smehs_sym.loop.rig_step.RIG_ADAPTIVE_LEVELS` and their tolerances,
    :func:`~smehs_sym.loop.rig_step.rig_ladder_options`, as
    :func:`~smehs_sym.loop.rig_step.augmented_plant_step` builds it), on the plant alone
    with the load held over the sample.

    Parameters
    ----------
    solver : {"rk4_adaptive", "rk4_split"}
        The ladder.
    sample_time : float
        Ts, s.
    form : {"exact", "polynomial"}
        The plant's smooth limits.

    Returns
    -------
    casadi.Function
        ``(x, a) -> (x_next, substeps, evaluations)``, ``a`` the six plant inputs then the
        rig vector.
    """
    return plain_rig_ladder(solver, sample_time, form)


def run_costs(spec: StudySpec, runs: int) -> tuple[float, float]:
    """Wall seconds per run of the study's runs in this process, and of them the horizon
    call's (both wall time: on a shared machine both include the waits alike).

    Parameters
    ----------
    spec : StudySpec
        The study (its runs 0 .. ``runs`` - 1 are run; it draws at least ``runs``
        rigs, else the draws repeat).
    runs : int
        How many.

    Returns
    -------
    tuple of float
        ``(s per run, horizon call s per run)``; the difference is the Python around it
        (the scenario's checks, the operating point, the rig effects' draws, the result
        arrays, the loop verdict and the metrics).
    """
    scenario = damping_scenario(duration=spec.duration, hold=spec.hold,
                                step_time=spec.step_time)
    kernel = 0.0
    t0 = time.perf_counter()
    for i in range(runs):
        d = _draw(i % spec.runs, spec.seed)
        run = run_outcome(_controller(), scenario, d.rig, spec.solver, spec.compiled,
                          keep=True, effects=RigEffects().with_seed(d.effects_seed),
                          plant_form=spec.plant_form)
        if run.result is not None:
            kernel += run.result.timing.run
            load_step_metrics(run.result, spec.step_time)
    return (time.perf_counter() - t0) / runs, kernel / runs


def timed_batch(spec: StudySpec, batch: list[int]) -> tuple[float, list]:
    """:func:`damping_batch` and the CPU time it took in its process.

    Parameters
    ----------
    spec : StudySpec
        The study.
    batch : list of int
        Run indices.

    Returns
    -------
    tuple
        ``(CPU s, rows)``.
    """
    t0 = time.process_time()
    rows = damping_batch(spec, batch)
    return time.process_time() - t0, rows


def run_study_timed(spec: StudySpec, workers: int) -> tuple[float, list, float]:
    """Wall time of the study on ``workers`` processes, its rows and the CPU time its
    batches took (summed over the workers).

    Parameters
    ----------
    spec : StudySpec
        The study.
    workers : int
        1: in this process; more: joblib processes.

    Returns
    -------
    tuple
        ``(wall s, rows, CPU s)``; CPU / wall is how many cores the study had (on a
        shared machine fewer than ``workers``).
    """
    size = max(1, min(BATCH, spec.runs // (4 * workers)))
    t0 = time.perf_counter()
    parts = run_batches(timed_batch, spec, batches(spec.runs, size), workers=workers)
    wall = time.perf_counter() - t0
    return wall, [r for _, part in parts for r in part], sum(cpu for cpu, _ in parts)


def run_study(spec: StudySpec, workers: int) -> tuple[float, list]:
    """Wall time of the study on ``workers`` processes and its rows.

    Parameters
    ----------
    spec : StudySpec
        The study.
    workers : int
        1: in this process; more: joblib processes.

    Returns
    -------
    tuple
        ``(wall s, rows)``.
    """
    wall, rows, _ = run_study_timed(spec, workers)
    return wall, rows


def _spec(settings: Settings, runs: int) -> StudySpec:
    if settings.quick:
        return StudySpec(runs=runs, seed=0, duration=0.15, step_time=0.075, hold=0.02,
                         compiled=False)
    return StudySpec(runs=runs, seed=0, duration=3.0, step_time=1.0, hold=0.25)


def case_throughput(settings: Settings, report: Report) -> None:
    """Runs/s on 1 and 2 workers, the growth with N, the one-off compile apart.

    Parameters
    ----------
    settings : Settings
        Full or quick run.
    report : Report
        Receives the figures and notes.
    """
    sizes = QUICK_SIZES if settings.quick else FULL_SIZES
    t0 = time.perf_counter()
    damping_batch(_spec(settings, 1), [0])  # builds and compiles (cached on disk)
    compile_s = time.perf_counter() - t0
    serial_n = sizes[0]
    serial_wall, _ = run_study(_spec(settings, serial_n), 1)
    # joblib keeps its worker processes: start them (each builds its graph and loads the
    # cached library once) before the timed studies, and report that apart
    startup, _ = run_study(_spec(settings, 4), 2)
    walls = {}
    rows_at = {}
    cpu_at = {}
    load_before = os.getloadavg()[0]
    for n in sizes:
        walls[n], rows_at[n], cpu_at[n] = run_study_timed(_spec(settings, n), 2)
    load_after = os.getloadavg()[0]
    what = ("QUICK: 0.15 s runs, not compiled" if settings.quick else
            "3 s §5.3 runs, compiled") + (f", rig effects on, {SOLVER} on the plant's "
                                         f"{PLANT_FORM} form, BSTDNDO + ADS")
    report.figures.append(Figure(
        key="mc.compile", title="Monte-Carlo one-off cost: graph build and gcc of the "
        "horizon (first run, cached on disk afterwards)", unit="s", value=compile_s,
        note=what))
    report.figures.append(Figure(
        key="mc.runs_per_s.1", title=f"Monte-Carlo runs per second, 1 worker ({serial_n} "
        "runs)", unit="runs/s", value=serial_n / serial_wall, note=what))
    big = sizes[-1]
    rate2 = big / walls[big]
    need = THROUGHPUT_TARGET_RUNS / THROUGHPUT_TARGET_WALL
    report.figures.append(Figure(
        key="mc.runs_per_s.2", title=f"Monte-Carlo runs per second, 2 workers ({big} runs)",
        unit="runs/s", value=rate2,
        target=f">= {need:.0f} runs/s (10 000 runs in 60 s)",
        met=bool(rate2 >= need), note=what))
    per_run = {n: walls[n] / n for n in sizes}
    growth = per_run[big] / per_run[sizes[0]]
    report.figures.append(Figure(
        key="mc.linearity", title="Monte-Carlo time per run at the largest N over the "
        "smallest, 2 workers (" + ", ".join(f"N = {n}: {walls[n]:.3g} s" for n in sizes)
        + ")", unit="x", value=growth, target=f"<= {LINEARITY_LIMIT:g}",
        met=bool(growth <= LINEARITY_LIMIT)))
    rows = rows_at[big]
    over = summarise([None if math.isnan(r[1]) else r[1] for r in rows])
    statuses = sorted({r[0] for r in rows})
    counts = ", ".join(f"{sum(r[0] == st for r in rows)} {st}" for st in statuses)
    report.notes.append(
        f"montecarlo throughput: {big} runs on 2 workers (verdicts: {counts}); overshoot median "
        f"{over.median * 1e3:.3g} mm "
        f"(5-95 % {over.p5 * 1e3:.3g} .. {over.p95 * 1e3:.3g} mm); speed-up of 2 workers "
        f"over 1: {(serial_wall / serial_n) / per_run[big]:.2f}x; the 2 workers' runs "
        f"took {cpu_at[big] / big * 1e3:.3g} ms of CPU each and had "
        f"{cpu_at[big] / walls[big]:.2f} cores of the machine's {os.cpu_count()} "
        f"(1-minute load average {load_before:.2f} before the timed studies, "
        f"{load_after:.2f} after: other processes take the rest)")
    if rate2 < need:
        spec = _spec(settings, 1)
        levels = noisy_levels(spec)
        instructions = {}
        if spec.compiled and settings.extras:
            try:  # the horizon of run 0, which noisy_levels has just run (its plant form)
                instructions[spec.plant_form] = horizon_instructions(
                    native_horizon_of(spec.solver, spec.plant_form))
            except NotAvailableError as exc:
                report.notes.append(f"montecarlo throughput: instructions per sample not "
                                    f"available: {exc}")
        costs = 3 if settings.quick else 10
        per_run, kernel = run_costs(_spec(settings, costs), costs)
        report.notes.append(
            f"montecarlo throughput, why the target is missed: a run costs "
            f"{2 * walls[big] / big * 1e3:.3g} ms of a core; {need:.0f} runs/s on 2 cores "
            f"needs {2e3 / need:.3g} ms per run. In one process a run took "
            f"{per_run * 1e3:.3g} ms, of which the horizon call {kernel * 1e3:.3g} ms and "
            f"the Python around it (checks, operating point, the rig effects' draws, "
            f"result arrays, verdict, metrics) {(per_run - kernel) * 1e3:.3g} ms; "
            f"the 4-run study that starts the 2 worker processes (each builds its graph and "
            f"loads the cached library) took {startup:.3g} s, apart from the timed "
            "studies. "
            + levels + horizon_sentence(instructions))
