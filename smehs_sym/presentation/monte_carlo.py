"""A Monte-Carlo study (:mod:`smehs_sym.paper.monte_carlo`) as tables, text, CSV, JSON
and Markdown, and its distributions next to the paper's numbers and the nominal ones."""

from __future__ import annotations

import math
from collections import Counter

from smehs_sym.paper.constants import PAPER_RESULTS
from smehs_sym.paper.controllers import CONTROLLERS
from smehs_sym.paper.monte_carlo import (
    METRICS,
    VARIANTS,
    MonteCarloStudy,
    row_columns,
    summary_dict,
)
from smehs_sym.plant.params import RigParameters
from smehs_sym.presentation.output import Document
from smehs_sym.presentation.parameter_docs import shared_doc
from smehs_sym.presentation.table import Column, Table

SUMMARY_COLUMNS = ("controller", "metric", "unit", "numbers", "no number", "median",
                   "p5", "p95", "worst")
CLAIM_COLUMNS = ("paper's claim", "paper", "ours nominal", "Monte-Carlo median [p5, p95]",
                 "rigs where the claim holds", "rigs compared")

# The paper's three rows: (metric, (controller, key) proposed, (controller, key) baseline).
_CLAIMS = (
    ("max tracking error", ("bstdndo", "tracking.max_error"), ("smc", "tracking.max_error"),
     1e3, "BSTDNDO < SMC"),
    ("oscillation duration", ("bstdndo", "with_ads.duration"),
     ("bstdndo", "without_ads.duration"), 1.0, "with ADS < without (BSTDNDO)"),
    ("max overshoot", ("bstdndo", "with_ads.overshoot"), ("bstdndo", "without_ads.overshoot"),
     1e3, "with ADS < without (BSTDNDO)"),
)


def _g(v: float, digits: int = 3) -> str:
    return "nan" if not math.isfinite(v) else f"{v:.{digits}g}"


@shared_doc
def summary_rows(study: MonteCarloStudy) -> list[list[object]]:
    """Every controller and metric, :data:`SUMMARY_COLUMNS` order (display units).

    {{monte_carlo_study}}

    Returns
    -------
    list of list
        Per controller and metric: label, metric, display unit, count of numbers,
        failures, median, 5th and 95th percentile and worst value (display units).
    """
    out = []
    for name in study.settings.controllers:
        for key, label, unit, scale in METRICS:
            s = study.summary(name, key)
            out.append([CONTROLLERS[name].label, label, unit, s.count, s.failures,
                        s.median * scale, s.p5 * scale, s.p95 * scale, s.worst * scale])
    return out


def _span(study: MonteCarloStudy, who: tuple[str, str], scale: float) -> str:
    s = study.summary(*who)
    if s.count == 0:
        return "no number"
    return f"{_g(s.median * scale)} [{_g(s.p5 * scale)}, {_g(s.p95 * scale)}]"


@shared_doc
def claim_rows(study: MonteCarloStudy, nominal: dict[str, tuple[float, float]] | None = None
               ) -> list[list[object]]:
    """The paper's three claims over the rigs, :data:`CLAIM_COLUMNS` order: the paper's
    numbers, ours on the nominal rig (``nominal``: metric -> (proposed, baseline) in
    display units, if known), the distributions of both sides, and on how many of the
    rigs (paired: the same rig and noise) the proposed side is the smaller.

    {{monte_carlo_study}}
    nominal : dict or None
        ``{metric: (proposed, baseline)}`` on the nominal rig, in the paper's display
        units (mm, s); None leaves that column empty.

    Returns
    -------
    list of list
        Per claim whose two controllers were run: the claim, the paper's numbers, ours
        on the nominal rig, both distributions (median [p5, p95]), the paired fraction
        in % and the number of paired rigs.
    """
    paper = {p.metric: p for p in PAPER_RESULTS}
    names = set(study.settings.controllers)
    out = []
    for metric, a, b, scale, claim in _CLAIMS:
        if a[0] not in names or b[0] not in names:
            continue
        p = paper[metric]
        frac, total = study.paired_fraction(a, b)
        nom = (nominal or {}).get(metric)
        out.append([f"{metric}: {claim}", f"{p.proposed:g} vs {p.baseline:g} {p.unit}",
                    "" if nom is None else f"{_g(nom[0])} vs {_g(nom[1])} {p.unit}",
                    f"{_span(study, a, scale)} vs {_span(study, b, scale)} {p.unit}",
                    "nan" if not math.isfinite(frac) else f"{frac:.0%}", total])
    return out



@shared_doc
def claim_cells(study: MonteCarloStudy, nominal: dict[str, tuple[float, float]] | None = None
                ) -> tuple[tuple[str, ...], list[list]]:
    """The claims table's columns and rows; without ``nominal`` numbers no empty
    "ours nominal" column.

    {{monte_carlo_study}}
    nominal : dict or None
        As for :func:`claim_rows`.

    Returns
    -------
    tuple
        The column names (a subset of :data:`CLAIM_COLUMNS`) and the rows.
    """
    rows = claim_rows(study, nominal)
    if nominal:
        return CLAIM_COLUMNS, rows
    drop = CLAIM_COLUMNS.index("ours nominal")
    return (CLAIM_COLUMNS[:drop] + CLAIM_COLUMNS[drop + 1:],
            [r[:drop] + r[drop + 1:] for r in rows])

@shared_doc
def failure_lines(study: MonteCarloStudy, limit: int = 12) -> list[str]:
    """Failures counted by controller, run and status, and the first few named.

    {{monte_carlo_study}}
    limit : int
        How many failed runs to name one by one.

    Returns
    -------
    list of str
        Counts of failed runs by controller, run and status (or that there were
        none), the chattering count, and the first ``limit`` failures with their
        reasons.
    """
    fails = study.failures()
    chatter = Counter((r["controller"], v) for r in study.rows for v in VARIANTS
                      if r.get(f"{v}.chattering"))
    chatter_line = ([f"chattering (swings above the verdict's limits at the end, "
                     f"aperiodic: sensor noise through the controller; the runs keep their "
                     f"numbers): {sum(chatter.values())} of {len(study.rows) * 3} runs ("
                     + "; ".join(f"{CONTROLLERS[c].label} {v}: {n}"
                                 for (c, v), n in sorted(chatter.items())) + ")"]
                    if chatter else [])
    if not fails:
        return [f"failures: none of the {len(study.rows) * 3} runs", *chatter_line]
    counts = Counter((c, v, why.split(":")[0]) for _, c, v, why in fails)
    lines = [f"failures: {len(fails)} of {len(study.rows) * 3} runs gave no number ("
             + "; ".join(f"{CONTROLLERS[c].label} {v} {status}: {n}"
                         for (c, v, status), n in sorted(counts.items())) + ")",
             *chatter_line]
    for i, c, v, why in fails[:limit]:
        lines.append(f"  rig {i}, {CONTROLLERS[c].label}, {v}: {why}")
    if len(fails) > limit:
        lines.append(f"  ... and {len(fails) - limit} more (all in the CSV)")
    return lines


@shared_doc
def setting_lines(study: MonteCarloStudy) -> list[str]:
    """How the study was run.

    {{monte_carlo_study}}

    Returns
    -------
    list of str
        Runs, seed, controllers, solver, sample time (s), workers, wall time (s);
        where the gains come from; the ranges; the rig effects; both scenarios.
    """
    s = study.settings
    tracking, damping = s.scenarios()
    e = s.effects
    return [
        f"{s.runs} rigs, seed {s.seed}, controllers {', '.join(s.controllers)}; solver "
        f"{s.solver}{' (compiled)' if s.compiled else ''}, Ts = {s.sample_time:g} s, "
        f"{study.workers} worker(s), wall time {study.wall_time:.1f} s",
        "gains: " + ("tuned on the nominal rig"
                     + (f" ({study.tuning})" if study.tuning else "") if study.parameters else
                     "the builders' defaults (untuned)"),
        "ranges: " + "; ".join(r.describe() for r in s.ranges),
        "rig effects: " + ("none" if e.structure() == type(e).off().structure()
                           and e.uncertainty is None else _effects_text(e)),
        tracking.description, damping.description,
    ]


def _effects_text(e) -> str:
    parts = []
    if e.pressure is not None:
        p = e.pressure
        parts.append(f"pressure sensors {p.full_scale / 1e6:g} MPa FS: offset +-"
                     f"{p.accuracy:.2%} FS, noise {p.noise:.2%} FS rms, lag "
                     f"{p.time_constant * 1e3:g} ms, resolution {p.resolution:.3g} Pa")
    if e.position is not None:
        parts.append(f"position sensor: resolution {e.position.resolution * 1e6:g} um, "
                     f"noise {e.position.noise * 1e6:g} um rms")
    if e.valves is not None:
        v = e.valves
        parts.append(f"valves: threshold {v.threshold:.2%}, hysteresis {v.hysteresis:.2%}"
                     f", null shift {v.null_shift}")
    if e.load_release is not None:
        lr = e.load_release
        parts.append(f"load release {lr.kind} {lr.duration * 1e3:g} ms")
    if e.uncertainty is not None:
        parts.append("Delta1-3 signals " + repr(e.uncertainty))
    return "; ".join(parts)


def _cell(value: object) -> str:
    """A cell of the printed study: floats to 3 significant digits (``nan`` where no
    number), anything else as ``str``."""
    return _g(value) if isinstance(value, float) else str(value)


@shared_doc
def format_text(study: MonteCarloStudy) -> str:
    """Settings, the paper's claims over the rigs, every metric's summary, failures.

    {{monte_carlo_study}}

    Returns
    -------
    str
        The settings and the three parts as aligned text, newline-terminated.
    """
    lines = ["Monte-Carlo study of the paper's experiments (issue 12)",
             *setting_lines(study), "", "The paper's claims over the rigs:"]
    claims, summary = tables(study)
    lines += claims.text_grid(_cell).splitlines()
    lines += ["", "Every metric (numbers: runs that gave one; no number: unstable or "
              "failed):"]
    lines += summary.text_grid(_cell).splitlines()
    lines += ["", *failure_lines(study)]
    return "\n".join(lines) + "\n"


@shared_doc
def format_markdown(study: MonteCarloStudy) -> str:
    """The same as :func:`format_text`, as Markdown.

    {{monte_carlo_study}}

    Returns
    -------
    str
        Headings, the settings as a list, the claims and metrics tables, the
        failures as a list.
    """
    claims, summary = tables(study)
    lines = ["# Monte-Carlo study of the paper's experiments", "",
             *(f"- {line}" for line in setting_lines(study)), "",
             "## The paper's claims over the rigs", "",
             *claims.markdown_grid(_cell).splitlines(), "",
             "## Every metric", "", *summary.markdown_grid(_cell).splitlines(),
             "", "## Failures", "", *(f"- {x.strip()}" for x in failure_lines(study))]
    return "\n".join(lines) + "\n"


FORMATTERS = {"text": format_text, "markdown": format_markdown}
"""The readable formats; JSON and CSV: :func:`document`."""

_SI = {"mm": "m", "ms": "s"}


def _run_unit(key: str) -> str:
    """SI unit of a column of the per-run rows (:func:`row_columns`)."""
    if key.startswith("rig."):
        try:
            return RigParameters.unit(key[4:])
        except (KeyError, ValueError):
            return ""
    metric = {k: u for k, _label, u, _scale in METRICS}.get(key)
    if metric is not None:
        return _SI.get(metric, metric)
    return "Pa" if key.endswith("_p2") else ""


@shared_doc
def runs_table(study: MonteCarloStudy) -> Table:
    """The per-run rows (one per rig and controller, SI units, empty where no number).

    {{monte_carlo_study}}

    Returns
    -------
    Table
        ``montecarlo_runs``; column names are the row keys with ``.`` as ``_``.
    """
    keys = row_columns(study)
    cols = tuple(Column(k.replace(".", "_"), k, _run_unit(k)) for k in keys)
    return Table("montecarlo_runs", "Every run of the study (one row per rig and "
                 "controller, SI units)", cols,
                 tuple(tuple(r.get(k) for k in keys) for r in study.rows))


@shared_doc
def document(study: MonteCarloStudy, parameters: dict, command: str = "smehs-sym montecarlo",
             nominal: dict | None = None) -> Document:
    """The study as an output document: claims, summary and per-run tables, the
    settings and failures as notes, :func:`summary_dict` as data.

    {{monte_carlo_study}}
    parameters : dict
        The command's options.
    command : str
        The command that ran it.
    nominal : dict, optional
        The nominal numbers of the claims (metric to proposed, baseline).

    Returns
    -------
    Document
        The output document.
    """
    return Document(command, parameters, (*tables(study, nominal), runs_table(study)),
                    (*setting_lines(study), *(x.strip() for x in failure_lines(study))),
                    summary_dict(study))


@shared_doc
def tables(study: MonteCarloStudy, nominal: dict | None = None) -> list[Table]:
    """The report's tables of a study.

    {{monte_carlo_study}}
    nominal : dict or None
        ``{metric: (proposed, baseline)}`` on the nominal rig, in the paper's display
        units (mm, s); None: no such column.

    Returns
    -------
    list of Table
        ``montecarlo_claims`` and ``montecarlo_summary``.
    """
    columns, rows = claim_cells(study, nominal)
    return [
        Table("montecarlo_claims", "The paper's claims over the Monte-Carlo rigs (paired: "
              "every controller on the same rig and noise)", columns,
              tuple(tuple(r) for r in rows)),
        Table("montecarlo_summary", "Every metric of both experiments over the rigs",
              SUMMARY_COLUMNS, tuple(tuple(r) for r in summary_rows(study))),
    ]
