"""Monte-Carlo machinery: documented parameter ranges, seeded rig draws, batches run
through joblib (local processes, or a Dask cluster through joblib's backend), and the
summary statistics of a metric over the runs.

* :class:`ParameterRange` — one field of :class:`~smehs_sym.plant.params.RigParameters`
  varied around the nominal rig: ``"factor"`` (uniform factor on the nominal value),
  ``"log"`` (log-uniform factor: ×0.5–2 is symmetric) or ``"absolute"`` (uniform
  value). :data:`DEFAULT_RANGES` are the ranges of issue 12, each with its reason.
* :func:`draw_rigs` — N rigs from ``numpy.random.SeedSequence(seed)``: run i always gets
  the same rig and the same rig-effects seed, whatever N, the workers or the order
  (:func:`draw_rig`: run i alone).
* :func:`run_batches` — ``function(payload, batch)`` over batches with
  ``joblib.Parallel`` (``workers`` local processes by default; inside
  ``joblib.parallel_config(backend="dask")`` on the Dask client's cluster); results come
  back in batch order; ``progress(done, total)`` is called after each batch.
  CasADi Functions pickle, but compiled externals do not travel: the payload carries
  data only, and each worker rebuilds (and, for compiled runs, compiles or loads from
  the on-disk cache) what it needs.
* :func:`summarise` — median, 5th/95th percentile and worst of the good runs, and the
  failures counted.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from smehs_sym.docstrings import fill_from
from smehs_sym.plant.params import PAPER_RIG, RigParameters

RANGE_KINDS = ("factor", "log", "absolute")
_MAY_BE_NEGATIVE = ("cavitation_pressure", "tank_pressure")
"""Fields whose value may be below zero (gauge pressures)."""


@dataclass(frozen=True)
class ParameterRange:
    """How one rig parameter is drawn.

    Attributes
    ----------
    name : str
        A field of :class:`RigParameters`.
    low, high : float
        Bounds: factors on the nominal value (``factor``, ``log``) or values in the
        field's unit (``absolute``).
    kind : {"factor", "log", "absolute"}
    reason : str
        Where the range comes from.
    """

    name: str
    low: float
    high: float
    kind: str = "factor"
    reason: str = ""

    def __post_init__(self) -> None:
        if self.name not in RigParameters.field_names():
            raise ValueError(f"range {self.name!r}: unknown field of RigParameters")
        if self.kind not in RANGE_KINDS:
            raise ValueError(f"range {self.name!r}: kind {self.kind!r} is not one of "
                             f"{RANGE_KINDS}")
        for bound in ("low", "high"):
            v = getattr(self, bound)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"range {self.name!r}: {bound} = {v!r} is not a finite "
                                 "number")
            object.__setattr__(self, bound, float(v))
        if self.low > self.high:
            raise ValueError(f"range {self.name!r}: lower bound {self.low!r} is above the "
                             f"upper bound {self.high!r}")
        if self.kind in ("factor", "log") and self.low <= 0.0:
            raise ValueError(f"range {self.name!r}: factor {self.low!r} must be positive "
                             "(a factor <= 0 makes the parameter zero or negative)")
        if self.kind == "absolute" and self.low < 0.0 and self.name not in _MAY_BE_NEGATIVE:
            raise ValueError(f"range {self.name!r}: value {self.low!r} "
                             f"{RigParameters.unit(self.name)} must not be negative")

    def draw(self, nominal: float, u: float) -> float:
        """The value for a uniform draw ``u`` in [0, 1).

        Parameters
        ----------
        nominal : float
            The field's nominal value, in its unit (:meth:`RigParameters.unit`).
        u : float
            A uniform draw in [0, 1).

        Returns
        -------
        float
            The drawn value, in the field's unit: nominal × a uniform factor (``factor``),
            nominal × a log-uniform factor (``log``), or a uniform value (``absolute``).
        """
        if self.kind == "factor":
            return nominal * (self.low + (self.high - self.low) * u)
        if self.kind == "log":
            return nominal * math.exp(math.log(self.low)
                                      + (math.log(self.high) - math.log(self.low)) * u)
        return self.low + (self.high - self.low) * u

    def describe(self) -> str:
        """E.g. ``bulk_modulus x0.7-1.3`` or ``coulomb_friction 0-500 N``.

        Returns
        -------
        str
            The field, its bounds (with the unit for ``absolute``) and ``(log-uniform)`` for
            ``log``.
        """
        if self.kind == "absolute":
            return f"{self.name} {self.low:g}-{self.high:g} {RigParameters.unit(self.name)}"
        how = " (log-uniform)" if self.kind == "log" else ""
        return f"{self.name} x{self.low:g}-{self.high:g}{how}"


DEFAULT_RANGES: tuple[ParameterRange, ...] = (
    ParameterRange("bulk_modulus", 0.7, 1.3, "factor", "issue 12: beta_e +-30 % "
                   "(entrained air, temperature)"),
    ParameterRange("dead_volume_cap", 0.7, 1.3, "factor", "issue 12: dead volumes +-30 %"),
    ParameterRange("dead_volume_rod", 0.7, 1.3, "factor", "issue 12: dead volumes +-30 %"),
    ParameterRange("meter_in_rated_flow", 0.8, 1.2, "factor", "issue 12: K_v1 +-20 % "
                   "(K_v is proportional to the rated flow)"),
    ParameterRange("meter_out_rated_flow", 0.8, 1.2, "factor", "issue 12: K_v2 +-20 %"),
    ParameterRange("viscous_friction", 0.5, 2.0, "log", "issue 12: b x0.5-2 "
                   "(published 1000-6500 N s/m)"),
    ParameterRange("moving_mass", 0.9, 1.1, "factor", "issue 12: m +-10 %"),
    ParameterRange("coulomb_friction", 0.0, 500.0, "absolute", "issue 12: Coulomb "
                   "0-500 N (seal friction the model does not have)"),
    ParameterRange("valve_null_pressure_coefficient", 0.3, 3.0, "log", "issue 12: "
                   "K_c0 x0.3-3 (null leakage varies with wear and lap)"),
    ParameterRange("meter_in_valve_natural_frequency", 0.8, 1.2, "factor", "issue 12: "
                   "valve frequencies +-20 %"),
    ParameterRange("meter_out_valve_natural_frequency", 0.8, 1.2, "factor", "issue 12: "
                   "valve frequencies +-20 %"),
)
"""The uncertainty ranges of issue 12, every parameter drawn independently."""


def parse_range(text: str, defaults: Sequence[ParameterRange] = DEFAULT_RANGES
                ) -> ParameterRange:
    """``FIELD=LOW:HIGH[:KIND]`` as a :class:`ParameterRange`.

    KIND is factor, log or absolute; default: the kind of the field's default range, else
    factor.

    Parameters
    ----------
    text : str
        The range as given on the command line.
    defaults : sequence of ParameterRange
        The ranges whose kinds are the defaults (default :data:`DEFAULT_RANGES`).

    Returns
    -------
    ParameterRange
        The range, its reason ``"given on the command line"``.

    Raises
    ------
    ValueError
        Naming the field, for a malformed text, an unknown field, bounds that are not
        numbers, or a range :class:`ParameterRange` rejects.
    """
    name, sep, rest = text.partition("=")
    name = name.strip()
    parts = rest.split(":")
    if not sep or len(parts) not in (2, 3):
        raise ValueError(f"range {text!r}: expected FIELD=LOW:HIGH[:KIND]")
    if name not in RigParameters.field_names():
        raise ValueError(f"range {name!r}: unknown field of RigParameters")
    try:
        low, high = float(parts[0]), float(parts[1])
    except ValueError:
        raise ValueError(f"range {name!r}: bounds {parts[0]!r}, {parts[1]!r} are not "
                         "numbers") from None
    kind = parts[2].strip() if len(parts) == 3 else next(
        (r.kind for r in defaults if r.name == name), "factor")
    return ParameterRange(name, low, high, kind, "given on the command line")


def merge_ranges(base: Sequence[ParameterRange], changes: Sequence[ParameterRange]
                 ) -> tuple[ParameterRange, ...]:
    """``base`` with the ranges of the same fields replaced and new ones appended.

    Parameters
    ----------
    base : sequence of ParameterRange
        The ranges to start from.
    changes : sequence of ParameterRange
        Ranges that replace those of the same field in ``base``, or are added.

    Returns
    -------
    tuple of ParameterRange
        One range per field, in ``base``'s order, new fields last.
    """
    by_name = {r.name: r for r in base}
    for r in changes:
        by_name[r.name] = r
    return tuple(by_name.values())


@dataclass(frozen=True)
class RigDraw:
    """Run i of a study: its rig, the drawn values and its rig-effects seed.

    Attributes
    ----------
    index : int
        The run's index i, from 0.
    rig : RigParameters
        The nominal rig with the drawn values.
    values : dict[str, float]
        The drawn values by field name, each in the field's unit.
    effects_seed : int
        The seed of the run's rig effects (:mod:`smehs_sym.loop.rig_effects`), in
        [0, 2³¹ − 1).
    """

    index: int
    rig: RigParameters
    values: dict[str, float]
    effects_seed: int

_DOCS = {"ranges, nominal": """\
ranges : sequence of ParameterRange
    The varied fields, each at most once (default :data:`DEFAULT_RANGES`).
nominal : RigParameters
    The rig the ranges vary around (default the paper's rig)."""}
"""The draws' shared parameter entries (:func:`smehs_sym.docstrings.fill_from`)."""
_draw_docs = fill_from(_DOCS)


@_draw_docs
def draw_rigs(n: int, seed: int, ranges: Sequence[ParameterRange] = DEFAULT_RANGES,
              nominal: RigParameters = PAPER_RIG) -> tuple[RigDraw, ...]:
    """N rigs around ``nominal``; run i depends only on (seed, i, ranges).

    Parameters
    ----------
    n : int
        The number of runs (positive).
    seed : int
        The study's seed (non-negative), for ``numpy.random.SeedSequence``.
    {{ranges, nominal}}

    Returns
    -------
    tuple of RigDraw
        The n draws, in index order.

    Raises
    ------
    ValueError
        For a bad ``n`` or ``seed``, a field named twice, or a drawn rig that
        :class:`RigParameters` rejects (naming the field, e.g. a dead volume range that
        reaches zero).
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"runs = {n!r} must be a positive integer")
    return tuple(draw_rig(i, seed, ranges, nominal) for i in range(n))


@_draw_docs
def draw_rig(index: int, seed: int, ranges: Sequence[ParameterRange] = DEFAULT_RANGES,
             nominal: RigParameters = PAPER_RIG) -> RigDraw:
    """Run ``index`` of :func:`draw_rigs` alone (a worker draws only its own runs).

    Child i of ``SeedSequence(seed).spawn(n)`` is ``SeedSequence(seed, spawn_key=(i,))``
    whatever n, so the draw is the same as in any ``draw_rigs(n, seed)`` with n > i.

    Parameters
    ----------
    index : int
        The run's index i (non-negative).
    seed : int
        The study's seed (non-negative).
    {{ranges, nominal}}

    Returns
    -------
    RigDraw
        Run i's rig, drawn values and rig-effects seed.

    Raises
    ------
    ValueError
        As :func:`draw_rigs`, and for a bad ``index``.
    """
    if isinstance(index, bool) or not isinstance(index, int) or index < 0:
        raise ValueError(f"run index = {index!r} must be an integer >= 0")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed = {seed!r} must be an integer >= 0")
    names = [r.name for r in ranges]
    if len(set(names)) != len(names):
        raise ValueError(f"ranges name a field twice: {names}")
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))
    u = rng.random(len(ranges))
    effects_seed = int(rng.integers(0, 2**31 - 1))
    values = {r.name: r.draw(getattr(nominal, r.name), float(ui))
              for r, ui in zip(ranges, u)}
    return RigDraw(index, nominal.replace(**values), values, effects_seed)


def batches(n: int, size: int) -> list[list[int]]:
    """Run indices 0..n-1 in consecutive batches of ``size``.

    Parameters
    ----------
    n : int
        The number of runs.
    size : int
        The largest batch (positive); the last batch may be shorter.

    Returns
    -------
    list of list of int
        The batches, in order.

    Raises
    ------
    ValueError
        If ``size`` is below 1.
    """
    if size < 1:
        raise ValueError(f"batch size = {size!r} must be positive")
    return [list(range(k, min(k + size, n))) for k in range(0, n, size)]


def run_batches(function: Callable, payload: object, work: Sequence[Sequence[int]],
                workers: int = 1, progress: Callable[[int, int], None] | None = None
                ) -> list:
    """``[function(payload, batch) for batch in work]``, in parallel, in order.

    ``workers`` = 1 runs in this process; otherwise joblib's active backend (default
    loky: ``workers`` fresh processes; ``joblib.parallel_config(backend="dask")`` with a
    ``dask.distributed.Client``: the cluster, ``workers`` = -1 for all its workers).

    Parameters
    ----------
    function : callable
        ``function(payload, batch) -> result``, picklable for ``workers`` ≠ 1.
    payload : object
        Data the function needs (picklable; compiled externals do not travel).
    work : sequence of sequence of int
        The batches of run indices (:func:`batches`).
    workers : int
        Processes (or cluster workers) to use: positive, or -1 for all (default 1);
        never more than there are batches (a single batch runs in this process).
    progress : callable, optional
        ``progress(done, total)``, called after each batch with the number of batches.

    Returns
    -------
    list
        The results, one per batch, in ``work``'s order.

    Raises
    ------
    ValueError
        If ``workers`` is 0, below -1 or not an integer.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers == 0 \
            or workers < -1:
        raise ValueError(f"workers = {workers!r} must be a positive integer (or -1: all)")
    total = len(work)
    out = []
    if workers > total:
        workers = max(total, 1)  # more processes than batches only cost start-up and memory
    if workers == 1:
        for batch in work:
            out.append(function(payload, list(batch)))
            if progress is not None:
                progress(len(out), total)
        return out
    import joblib

    parallel = joblib.Parallel(n_jobs=workers, return_as="generator")
    for result in parallel(joblib.delayed(function)(payload, list(b)) for b in work):
        out.append(result)
        if progress is not None:
            progress(len(out), total)
    return out


@dataclass(frozen=True)
class Summary:
    """One metric over the runs of a study.

    Attributes
    ----------
    count : int
        Runs that gave a number.
    failures : int
        Runs that did not (unstable or failed), counted.
    median, p5, p95, worst, best : float
        Of the numbers (NaN if there are none); ``worst`` is the largest (every metric
        of the study is better small).
    """

    count: int
    failures: int
    median: float
    p5: float
    p95: float
    worst: float
    best: float


def summarise(values: Sequence[float | None]) -> Summary:
    """Summary of ``values``; None (or NaN) marks a run that gave no number.

    Parameters
    ----------
    values : sequence of float or None
        One metric per run, in the metric's unit.

    Returns
    -------
    Summary
        The count of numbers, the failures, and median, 5th/95th percentiles, worst
        (largest) and best of the numbers, in the metric's unit (NaN without numbers).
    """
    good = np.array([v for v in values if v is not None and math.isfinite(v)], float)
    failures = len(values) - good.size
    if good.size == 0:
        nan = math.nan
        return Summary(0, failures, nan, nan, nan, nan, nan)
    p5, median, p95 = np.percentile(good, [5.0, 50.0, 95.0])
    return Summary(int(good.size), failures, float(median), float(p5), float(p95),
                   float(good.max()), float(good.min()))
