"""The paper's two experiments on N uncertain rigs with the rig effects on (issue 12).

:func:`run_monte_carlo` draws N rigs around the nominal one
(:func:`smehs_sym.loop.monte_carlo.draw_rigs`, :data:`~smehs_sym.loop.monte_carlo.DEFAULT_RANGES`),
and runs every controller, built (and optionally tuned) on the **nominal** rig and told
the pressure transducers' data-sheet lag if it takes it (BSTDNDO's
``pressure_sensor_lag``; ``MonteCarloSettings.tell_sensor_lag``), through
§5.2 tracking and §5.3 damping without and with ADS on each of them, with
:class:`~smehs_sym.loop.rig_effects.RigEffects` (sensor noise and lag, valve threshold
and hysteresis, load release) seeded per rig: on rig i every controller meets the same
plant and the same noise. Each run gets its verdict
(:func:`~smehs_sym.loop.oscillation.loop_verdict`): an unstable or failed run is counted and
named, never a number. Rigs are run in batches through joblib (local processes, or a
Dask cluster inside ``joblib.parallel_config(backend="dask")``); the workers rebuild the
controllers from names and parameter vectors, so what travels is data.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from smehs_sym.atomic import replacing_file
from smehs_sym.controllers.base import DiscreteController
from smehs_sym.controllers.sensor_lag import MAX_LAG_RATIO
from smehs_sym.docstrings import fill_from
from smehs_sym.loop.metrics import DEFAULT_SETTLING_BAND
from smehs_sym.loop.monte_carlo import (
    DEFAULT_RANGES,
    ParameterRange,
    RigDraw,
    Summary,
    batches,
    draw_rig,
    draw_rigs,
    run_batches,
    summarise,
)
from smehs_sym.loop.rig_effects import RigEffects
from smehs_sym.loop.scenarios import Scenario
from smehs_sym.paper.constants import default_ads_gain
from smehs_sym.paper.controllers import CONTROLLERS, controller_specs
from smehs_sym.paper.experiments import (
    DEFAULT_CONTROLLERS,
    PaperExperiments,
    load_step_outcome,
    tracking_outcome,
)
from smehs_sym.paper.scenarios import damping_scenario, tracking_scenario
from smehs_sym.plant.operating_point import OperatingPointError, solve_operating_point
from smehs_sym.plant.params import PAPER_RIG, RigParameters

VARIANTS = ("tracking", "without_ads", "with_ads")
"""The three runs per controller and rig: §5.2, §5.3 without ADS, §5.3 with ADS."""

METRICS: tuple[tuple[str, str, str, float], ...] = (
    ("tracking.max_error", "tracking max error", "mm", 1e3),
    ("tracking.rms_error", "tracking RMS error", "mm", 1e3),
    ("without_ads.overshoot", "overshoot without ADS", "mm", 1e3),
    ("without_ads.duration", "oscillation duration without ADS", "s", 1.0),
    ("without_ads.ratio", "overshoot / plant alone without ADS", "1", 1.0),
    ("without_ads.plant_alone", "plant-alone first swing", "mm", 1e3),
    ("without_ads.u1_excursion", "u1 beyond 0.5 after the drop", "ms", 1e3),
    ("with_ads.overshoot", "overshoot with ADS", "mm", 1e3),
    ("with_ads.duration", "oscillation duration with ADS", "s", 1.0),
    ("with_ads.ratio", "overshoot / plant alone with ADS", "1", 1.0),
    ("tracking.command_swing", "tail command swing, tracking (verdict; limit 0.2)", "1",
     1.0),
    ("without_ads.command_swing", "tail command swing without ADS (verdict; limit 0.2)",
     "1", 1.0),
    ("with_ads.command_swing", "tail command swing with ADS (verdict; limit 0.2)", "1",
     1.0),
)
"""Every metric of both experiments: (key, label, unit of the summary, scale from SI).
The last three are the verdict's high-passed command peak-to-peak over the run's last
second, of every run that ran to its end (stable or not): with sensor noise the commands
jitter, and this shows how close to the verdict's limit (0.2) that jitter is. A swing above
the limit fails the verdict only if it is periodic or growing; an aperiodic one is
noise-driven chattering, kept as a number and flagged in the ``<variant>.chattering``
column."""

DEFAULT_RUNS = 200
DEFAULT_BATCH = 5
"""Rigs per batch: a batch of 5 rigs x 3 controllers x 3 runs is about 5 s of compiled
RK4, long enough that joblib's per-task overhead does not matter."""


@dataclass(frozen=True)
class MonteCarloSettings:
    """What a study runs (data only; it travels to the workers).

    Attributes
    ----------
    runs : int
        Number of rigs drawn.
    seed : int
        Seed of the draws (and of each rig's effects).
    controllers : tuple of str
        Names of :data:`smehs_sym.paper.controllers.CONTROLLERS`.
    ranges : tuple of ParameterRange
        The parameter ranges the rigs are drawn from.
    effects : RigEffects
        Sensor, valve and load-release effects (seeded per rig).
    nominal : RigParameters
        The rig the controllers are built (and tuned) on.
    solver : str
        Plant integrator.
    compiled : bool
        Compile the runs to C.
    plant_form : {"exact", "polynomial"}
        The simulated plant's smooth limits (:func:`smehs_sym.loop.simulate.simulate`).
    sample_time : float
        Controller sample time Ts, s.
    ads_gain : float or None
        K_a of the with-ADS runs, Pa·s²/m; None: the experiments' default.
    settling_band : float
        Band of the oscillation-duration metric, m.
    tracking : Scenario or None
        The tracking scenario; None: the paper's §5.2.
    damping : Scenario or None
        The damping scenario; None: the paper's §5.3.
    tell_sensor_lag : bool
        Tell the controllers that take it the rig's pressure-sensor lag
        (:meth:`sensor_lag`); False: they are built for τ = 0.
    """

    runs: int = DEFAULT_RUNS
    seed: int = 0
    controllers: tuple[str, ...] = DEFAULT_CONTROLLERS
    ranges: tuple[ParameterRange, ...] = DEFAULT_RANGES
    effects: RigEffects = field(default_factory=RigEffects)
    nominal: RigParameters = PAPER_RIG
    solver: str = "rk4_adaptive"
    """Plant integrator. ``rk4_adaptive`` (since issue 13) against ``rk4`` (16 substeps) on
    20 rigs (``python analysis/solver_agreement.py --runs 20``): where both give the same
    verdict the metrics' medians agree within 1 % (the jitter of the commands within
    8 %), and 4 of the 180 verdicts differ, borderline noise-driven runs on which CVODES
    sided with ``rk4_adaptive`` three times and with ``rk4`` once: such a verdict flips
    with any change of the integration, not a bias of either solver. Against CVODES
    (rtol 1e-10) on the same rigs (``--solvers cvodes,rk4_adaptive,rk4_split,rk4``):
    82, 83 and 75 of the summary's 195 printed cells differ from CVODES's under
    ``rk4_adaptive``, ``rk4_split`` and ``rk4``, and 4, 2 and 4 of the 180 verdicts. The
    BSTDNDO with-ADS oscillation duration, whose median moves 60 % under ``rk4_split``
    (0.274 s; CVODES and ``rk4_adaptive`` 0.111 s), is a band crossing that any change of
    the integration flips: 10, 12 and 11 of its 20 runs are more than 10 % from CVODES
    (or have a number under one solver only), so its median over 20 rigs measures no
    solver's accuracy: as trajectories (``--trajectories bstdndo``) that closed loop
    moves about 1 mm in x_L from CVODES's under every fast solver (median over the rigs
    1.006, 1.017 and 1.025 mm; the cascade's 0.040, 0.037 and 0.022 mm). ``rk4_split``
    (a third of the RHS evaluations per noisy sample) is as close as trajectories but
    not on every printed cell (farther on the cascade's with-ADS overshoot and ratio,
    per-run median 0.1 % and 0.2 % against 0.0 %), so it is not the default."""
    compiled: bool = True
    plant_form: str = "exact"
    sample_time: float = 1e-3
    ads_gain: float | None = None
    settling_band: float = DEFAULT_SETTLING_BAND
    tracking: Scenario | None = None
    damping: Scenario | None = None
    tell_sensor_lag: bool = True

    def sensor_lag(self) -> float:
        """τ the controllers that take it are told, s.

        Returns
        -------
        float
            The rig's pressure transducers' time constant, as an engineer configures
            it from their data sheet, capped at
            :data:`~smehs_sym.controllers.sensor_lag.MAX_LAG_RATIO`·Ts (the most the
            controller's lag inverse accepts: a default must not abort a run with a
            short Ts or a slow sensor, so a longer lag is compensated in part; the
            value told is recorded in the summary); 0 with ``tell_sensor_lag=False``
            or no pressure sensors in ``effects``.
        """
        p = self.effects.pressure
        if not self.tell_sensor_lag or p is None:
            return 0.0
        return min(p.time_constant, MAX_LAG_RATIO * self.sample_time)

    def scenarios(self) -> tuple[Scenario, Scenario]:
        """The tracking and damping scenarios (the paper's unless given).

        Returns
        -------
        tuple of Scenario
            ``(tracking, damping)``.
        """
        return (self.tracking or tracking_scenario(), self.damping or damping_scenario())

    def gain(self) -> float:
        """K_a of the with-ADS runs, Pa·s²/m.

        Returns
        -------
        float
            K_a, Pa·s²/m.
        """
        return default_ads_gain(self.nominal) if self.ads_gain is None else self.ads_gain


@dataclass(frozen=True)
class MonteCarloStudy:
    """The runs of a study and their summary.

    Attributes
    ----------
    settings : MonteCarloSettings
    draws : tuple[RigDraw, ...]
    rows : tuple[dict, ...]
        One per (rig, controller): the drawn values, each run's status and reason, and
        every metric in SI units (None where the run gave no number).
    wall_time : float
        Seconds for the whole study (workers included).
    workers : int
    parameters : dict[str, dict[str, tuple[float, ...]]] or None
        The controllers' parameter vectors if they were given (e.g. tuned).
    tuning : str
        How those parameters were found (e.g. the tuner's rig and budget), for reports.
    """

    settings: MonteCarloSettings
    draws: tuple[RigDraw, ...]
    rows: tuple[dict, ...]
    wall_time: float
    workers: int
    parameters: dict | None = None
    tuning: str = ""

    def summary(self, controller: str, metric: str) -> Summary:
        """``metric`` (:data:`METRICS` key) of ``controller`` over the rigs (SI).

        Parameters
        ----------
        controller : str
            A controller name of the study.
        metric : str
            A key of :data:`METRICS`, e.g. ``"with_ads.overshoot"``.

        Returns
        -------
        Summary
            Count of numbers, failures, median, 5th/95th percentile and worst, SI units.
        """
        return summarise([r[metric] for r in self.rows if r["controller"] == controller])

    def failures(self, controller: str | None = None) -> list[tuple[int, str, str, str]]:
        """``(rig, controller, run, 'status: reason')`` of every run without a number.

        Parameters
        ----------
        controller : str or None
            Only this controller's runs; None: all.

        Returns
        -------
        list of tuple
            ``(rig index, controller, variant, 'status: reason')``, in row order.
        """
        out = []
        for r in self.rows:
            if controller is not None and r["controller"] != controller:
                continue
            for v in VARIANTS:
                if r[f"{v}.status"] != "ok":
                    out.append((r["rig"], r["controller"], v,
                                f"{r[f'{v}.status']}: {r[f'{v}.reason']}"))
        return out

    def paired_fraction(self, metric_a: tuple[str, str], metric_b: tuple[str, str]
                        ) -> tuple[float, int]:
        """Fraction of rigs on which (controller, metric) ``a`` is smaller than ``b``,
        over the rigs where both gave a number; and that number of rigs.

        Parameters
        ----------
        metric_a : tuple of str
            ``(controller, metric key)`` of the side expected smaller.
        metric_b : tuple of str
            ``(controller, metric key)`` it is compared with on the same rig.

        Returns
        -------
        tuple
            ``(fraction in [0, 1] or nan without a pair, number of paired rigs)``.
        """
        by = {(r["rig"], r["controller"]): r for r in self.rows}
        wins = total = 0
        for d in self.draws:
            ra, rb = by.get((d.index, metric_a[0])), by.get((d.index, metric_b[0]))
            if ra is None or rb is None:
                continue
            a, b = ra[metric_a[1]], rb[metric_b[1]]
            if a is None or b is None:
                continue
            total += 1
            wins += a < b
        return (wins / total if total else math.nan), total


# --- The work of one batch (runs in a worker) ------------------------------------------

_CONTROLLER_CACHE: dict[tuple, dict[str, DiscreteController]] = {}


def _controllers(name: str, nominal: RigParameters, ts: float, ads_gain: float,
                 parameters: tuple | None, sensor_lag: float = 0.0
                 ) -> dict[str, DiscreteController]:
    """The three variants of controller ``name``, built once per process."""
    key = (name, nominal, ts, ads_gain, parameters, sensor_lag)
    hit = _CONTROLLER_CACHE.get(key)
    if hit is None:
        spec = CONTROLLERS[name]
        hit = {"tracking": spec.build(nominal, ts, "full_open", 0.0, sensor_lag),
               "without_ads": spec.build(nominal, ts, "regulate", 0.0, sensor_lag),
               "with_ads": spec.build(nominal, ts, "regulate", ads_gain, sensor_lag)}
        if parameters is not None:
            hit = {v: c.with_parameters(np.array(p)) for (v, c), p in
                   zip(hit.items(), parameters)}
        _CONTROLLER_CACHE[key] = hit
    return hit


def _swings(variant: str, outcome) -> dict:
    v = outcome.run.verdict
    return {f"{variant}.command_swing": None if v is None else v.command_swing,
            f"{variant}.pressure_swing": None if v is None else v.pressure_swing,
            f"{variant}.chattering": None if v is None else v.chattering}


def _metric_values(variant: str, outcome) -> dict:
    if variant == "tracking":
        m = outcome.metrics
        return {"tracking.max_error": None if m is None else m.max_abs_error,
                "tracking.rms_error": None if m is None else m.rms_error,
                **_swings(variant, outcome)}
    m = outcome.metrics
    out = {f"{variant}.overshoot": None if m is None else m.max_overshoot,
           f"{variant}.duration": None if m is None else m.oscillation_duration,
           f"{variant}.settled": None if m is None else m.settled,
           f"{variant}.ratio": (None if not math.isfinite(outcome.overshoot_ratio)
                                else outcome.overshoot_ratio)}
    if variant == "without_ads":
        out["without_ads.plant_alone"] = (None if outcome.plant_alone is None
                                          else outcome.plant_alone.first_swing)
        out["without_ads.u1_excursion"] = (None if outcome.u1_excursion is None
                                           else outcome.u1_excursion.longest)
    return {**out, **_swings(variant, outcome)}


def _empty(variant: str) -> dict:
    keys = [k for k, *_ in METRICS if k.startswith(variant + ".")]
    keys += [f"{variant}.pressure_swing", f"{variant}.chattering"]
    if variant != "tracking":
        keys.append(f"{variant}.settled")
    return dict.fromkeys(keys)


def run_one(settings: MonteCarloSettings, draw: RigDraw, name: str,
            parameters: tuple | None = None) -> dict:
    """Controller ``name`` on rig ``draw``: the three runs, one row. A run that raises
    is recorded as failed with the error; it never stops the study.

    Parameters
    ----------
    settings : MonteCarloSettings
        The study's settings.
    draw : RigDraw
        The drawn rig, its index and effects seed.
    name : str
        The controller's name.
    parameters : tuple or None
        Parameter vectors of the three variants (:data:`VARIANTS` order); None:
        the builder's defaults.

    Returns
    -------
    dict
        The row: rig index, controller, effects seed, drawn values (``rig.<field>``),
        and per variant its status, reason and metrics in SI units (None where no
        number).
    """
    tracking, damping = settings.scenarios()
    events = damping.load_force.event_times()
    step_time = events[0] if events else 1.0
    effects = settings.effects.with_seed(draw.effects_seed)
    row: dict = {"rig": draw.index, "controller": name, "effects_seed": draw.effects_seed,
                 **{f"rig.{k}": v for k, v in draw.values.items()}}
    try:
        built = _controllers(name, settings.nominal, settings.sample_time, settings.gain(),
                             parameters, settings.sensor_lag())
    except Exception as exc:  # noqa: BLE001 - recorded, the batch goes on
        for v in VARIANTS:
            row.update({f"{v}.status": "failed", f"{v}.reason": _reason(exc), **_empty(v)})
        return row
    for v in VARIANTS:
        try:
            if v == "tracking":
                start = tracking_start(tracking, draw.rig, built[v].sample_time)
                row["tracking.initial_p2"] = start.initial_p2
                outcome = tracking_outcome(built[v], start, draw.rig, settings.solver,
                                    settings.compiled, keep=False, effects=effects,
                                    plant_form=settings.plant_form)
            else:
                outcome = load_step_outcome(built[v], damping, draw.rig, settings.solver,
                                     settings.compiled, step_time, settings.settling_band,
                                     keep=False, effects=effects,
                                     plant_form=settings.plant_form)
            row.update({f"{v}.status": outcome.run.status, f"{v}.reason": outcome.run.reason,
                        **_metric_values(v, outcome)})
        except Exception as exc:  # noqa: BLE001 - recorded, the batch goes on
            row.update({f"{v}.status": "failed", f"{v}.reason": _reason(exc), **_empty(v)})
    return row


START_P2_TRIES = 4


def tracking_start(scenario: Scenario, rig: RigParameters, sample_time: float) -> Scenario:
    """The tracking scenario with the lowest initial p2 of ``initial_p2``·2^k (k < 4)
    at which the open meter-out valve holds a standstill on ``rig``.

    With the valve fully open the rod side sits where the valve's drain balances its
    null leakage from supply; on a leakier valve (K_c0 ×3) that is above the default
    50 kPa, and no standstill exists there: a property of the start, not of the
    controller. Raises the last OperatingPointError if none of the tries works.

    Parameters
    ----------
    scenario : Scenario
        The tracking scenario (its ``initial_p2``, Pa, is the first try).
    rig : RigParameters
        The drawn rig.
    sample_time : float
        Controller sample time, s (unused by the search).

    Returns
    -------
    Scenario
        ``scenario`` itself, or a copy with the higher initial p2 that works.

    Raises
    ------
    OperatingPointError
        The last try's error, if no initial p2 holds a standstill.
    """
    x_d0 = float(scenario.references["x_d"].evaluate(np.array(0.0)))
    load0 = float(scenario.load_force.values[0])
    error: OperatingPointError | None = None
    for k in range(START_P2_TRIES):
        p2 = scenario.initial_p2 * 2**k
        try:
            solve_operating_point(x_d0, 0.0, load0, p2, rig)
        except OperatingPointError as exc:
            error = exc
            continue
        return scenario if k == 0 else dataclasses.replace(scenario, initial_p2=p2)
    raise error


def _reason(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {' '.join(str(exc).split())[:300]}"


@dataclass(frozen=True)
class _Payload:
    """What every task receives. Not the draws: each task draws its own rigs
    (:func:`~smehs_sym.loop.monte_carlo.draw_rig`, the same as the study's), since all N
    draws pickled into each of the N / batch tasks made the traffic grow as N²."""

    settings: MonteCarloSettings
    parameters: dict | None


def run_batch(payload: _Payload, batch: Sequence[int]) -> list[dict]:
    """Every controller on the rigs ``batch`` (a worker's task; data in, data out).

    Parameters
    ----------
    payload : _Payload
        Settings and frozen parameter vectors (the rigs are drawn here).
    batch : sequence of int
        Indices of the rigs of this task.

    Returns
    -------
    list of dict
        The rows of :func:`run_one`, per rig then per controller.
    """
    s = payload.settings
    rows = []
    for i in batch:
        draw = draw_rig(i, s.seed, s.ranges, s.nominal)
        for name in s.controllers:
            params = None if payload.parameters is None else payload.parameters.get(name)
            rows.append(run_one(s, draw, name, params))
    return rows


def run_monte_carlo(settings: MonteCarloSettings = MonteCarloSettings(), *,
                    workers: int = 1, batch_size: int = DEFAULT_BATCH,
                    parameters: dict[str, dict[str, np.ndarray]] | None = None,
                    progress: Callable[[int, int], None] | None = None,
                    tuning: str = "") -> MonteCarloStudy:
    """Run the study (see the module docstring).

    Parameters
    ----------
    settings : MonteCarloSettings
        What to run (rigs, seed, controllers, ranges, effects, solver).
    workers : int
        1: in this process; K > 1: K joblib workers (local processes by default, or the
        active ``joblib.parallel_config`` backend, e.g. Dask; -1: all its workers).
    batch_size : int
        Rigs per task.
    parameters : dict, optional
        ``{controller: {variant: pc}}`` parameter vectors (e.g. tuned gains) to use
        instead of the builders' defaults; variants :data:`VARIANTS`.
    progress : callable, optional
        ``progress(batches_done, batches_total)``.
    tuning : str, optional
        How ``parameters`` were found, recorded in the study for reports.

    Returns
    -------
    MonteCarloStudy
        One row per rig and controller (failed or unstable runs recorded with their
        reason, never raised), the draws and the wall time, s.

    Raises
    ------
    ValueError
        Unknown controller, bad runs/seed/workers, or a drawn rig out of range (naming
        the field), before anything runs.
    """
    specs = controller_specs(settings.controllers)
    draws = draw_rigs(settings.runs, settings.seed, settings.ranges, settings.nominal)
    frozen = None
    if parameters is not None:
        frozen = {n: tuple(tuple(float(x) for x in np.asarray(parameters[n][v]).ravel())
                           for v in VARIANTS) for n in parameters}
    t0 = time.perf_counter()
    out = run_batches(run_batch, _Payload(settings, frozen),
                      batches(settings.runs, batch_size), workers, progress)
    rows = tuple(r for batch in out for r in batch)
    assert len(rows) == settings.runs * len(specs)
    return MonteCarloStudy(settings, draws, rows, time.perf_counter() - t0, workers, frozen,
                           tuning)


def parameters_from_experiments(data: PaperExperiments) -> dict:
    """``{name: {variant: pc}}`` of the controllers of a :func:`run_paper_experiments`
    run (with its tuned gains, if it tuned): the same controllers on uncertain rigs.

    Parameters
    ----------
    data : PaperExperiments
        A run of :func:`smehs_sym.paper.experiments.run_paper_experiments`.

    Returns
    -------
    dict
        ``{controller name: {variant: parameter vector}}``, variants :data:`VARIANTS`.
    """
    s = data.settings
    tuned = {t.controller_name: t for t in data.tuning}
    out = {}
    for name in s.controllers:
        built = _controllers(name, s.nominal, s.sample_time, s.ads_gain, None)
        out[name] = {v: (tuned[c.name].apply(c) if c.name in tuned else c).parameters
                     for v, c in built.items()}
    return out


# --- Files ---------------------------------------------------------------------------


_DOC_STUDY_ONLY = """\
study : MonteCarloStudy
    A run of :func:`run_monte_carlo`."""
"""The ``study`` entry of the functions of a study alone (:mod:`smehs_sym.docstrings`;
their section headings are in their docstrings)."""


@fill_from({"study_only": _DOC_STUDY_ONLY})
def row_columns(study: MonteCarloStudy) -> list[str]:
    """Column order of the per-run table.

    Parameters
    ----------
    {{study_only}}

    Returns
    -------
    list of str
        Every key of the rows, in first-seen order.
    """
    cols: list[str] = []
    for r in study.rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    return cols


@fill_from({"study_only": _DOC_STUDY_ONLY})
def rows_csv(study: MonteCarloStudy) -> str:
    """The per-run table as CSV (SI units, full precision, empty where no number).

    Parameters
    ----------
    {{study_only}}

    Returns
    -------
    str
        A header of :func:`row_columns` and one line per row; floats as ``repr``.
    """
    buf = io.StringIO()
    cols = row_columns(study)
    w = csv.writer(buf)
    w.writerow(cols)
    for r in study.rows:
        w.writerow(["" if r.get(c) is None else repr(r[c]) if isinstance(r[c], float)
                    else r[c] for c in cols])
    return buf.getvalue()


@fill_from({"study_only": _DOC_STUDY_ONLY})
def summary_dict(study: MonteCarloStudy) -> dict:
    """The summary (SI units) as JSON-ready data.

    Parameters
    ----------
    {{study_only}}

    Returns
    -------
    dict
        Settings (units in the keys), ranges, effects, every metric's summary per
        controller (SI; non-finite as None) and the failures.
    """
    s = study.settings
    tracking, damping = s.scenarios()

    def num(v: float) -> float | None:
        return v if math.isfinite(v) else None

    return {
        "runs": s.runs, "seed": s.seed, "controllers": list(s.controllers),
        "solver": s.solver, "compiled": s.compiled,
        "plant_form": s.plant_form, "sample_time_s": s.sample_time,
        "ads_gain_Pa_s2_per_m": s.gain(), "settling_band_m": s.settling_band,
        "workers": study.workers, "wall_time_s": study.wall_time,
        "ranges": [{"name": r.name, "low": r.low, "high": r.high, "kind": r.kind,
                    "reason": r.reason} for r in s.ranges],
        "effects": repr(s.effects), "controllers_told_sensor_lag_s": s.sensor_lag(),
        "tracking": tracking.description,
        "damping": damping.description,
        "tuned_parameters": study.parameters is not None,
        "metrics": {
            name: {key: {"label": label, "unit": "SI", **{
                k: (num(v) if isinstance(v, float) else v)
                for k, v in study.summary(name, key).__dict__.items()}}
                for key, label, _unit, _scale in METRICS}
            for name in s.controllers},
        "failures": [{"rig": i, "controller": c, "run": v, "reason": why}
                     for i, c, v, why in study.failures()],
    }


def write_results(study: MonteCarloStudy, folder: str | Path) -> tuple[Path, Path]:
    """``results.csv`` (per run) and ``summary.json`` into ``folder``, each written
    atomically; returns their paths.

    Parameters
    ----------
    study : MonteCarloStudy
        A run of :func:`run_monte_carlo`.
    folder : str or Path
        Output folder (created if missing).

    Returns
    -------
    tuple of Path
        ``(results.csv, summary.json)``.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = (folder / "results.csv", folder / "summary.json")
    with replacing_file(paths[0]) as tmp:
        tmp.write_text(rows_csv(study), encoding="utf-8")
    with replacing_file(paths[1]) as tmp:
        tmp.write_text(json.dumps(summary_dict(study), indent=2) + "\n", encoding="utf-8")
    return paths
