"""The paper's experiments (:mod:`smehs_sym.paper.experiments`) as tables, text, CSV,
JSON, Markdown and time-history figures."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from smehs_sym.atomic import replacing_file
from smehs_sym.loop.simulate import SimulationResult
from smehs_sym.paper.experiments import (
    ComparisonRow,
    LoadStepOutcome,
    PaperExperiments,
    TrackingOutcome,
)
from smehs_sym.presentation.experiment_narrative import explain
from smehs_sym.presentation.output import Document
from smehs_sym.presentation.parameter_docs import shared_doc
from smehs_sym.presentation.table import Table

COLUMNS = ("metric", "unit", "paper proposed", "paper baseline", "paper change %",
           "ours proposed", "ours baseline", "ours change %", "proposed", "baseline", "note")
CONTROLLER_COLUMNS = (
    "controller", "tracking max error [mm]", "slowest loop mode [1/s]",
    "plant alone first swing [mm]", "as designed (linear error dynamics) [mm]",
    "overshoot without ADS [mm]", "x plant alone", "duration without ADS [s]",
    "overshoot with ADS [mm]", "x plant alone (ADS)", "duration with ADS [s]",
    "u1 beyond 0.5 after the drop [ms]")
MISMATCH_COLUMNS = ("case", "controller", "tracking max error [mm]",
                    "overshoot with ADS [mm]", "duration with ADS [s]", "status")


def row_values(r: ComparisonRow) -> list[object]:
    """One row of the paper-comparison table, :data:`COLUMNS` order.

    Parameters
    ----------
    r : ComparisonRow
        One row of the comparison with the paper.

    Returns
    -------
    list
        Metric, unit, the paper's and our values (in the row's unit) and changes (%),
        the controllers' labels and the note.
    """
    return [r.metric, r.unit, r.paper_proposed, r.paper_baseline, r.paper_change_percent,
            r.ours_proposed, r.ours_baseline, r.ours_change_percent, r.proposed_label,
            r.baseline_label, r.note]


def _tracking_value(t: TrackingOutcome) -> object:
    return t.metrics.max_abs_error * 1e3 if t.metrics is not None else t.run.status


def _overshoot(o: LoadStepOutcome) -> tuple[object, object, object]:
    if o.metrics is None:
        return o.run.status, "", ""
    return (o.metrics.max_overshoot * 1e3, o.overshoot_ratio,
            o.metrics.oscillation_duration if o.metrics.settled
            else f">{o.metrics.oscillation_duration:.3g} (not settled)")


@shared_doc
def controller_rows(data: PaperExperiments) -> list[list[object]]:
    """Every controller side by side, :data:`CONTROLLER_COLUMNS` order; a run that is not
    a number says why in place of its value.

    {{paper_experiments}}

    Returns
    -------
    list of list
        One row per controller: errors and overshoots mm, decay rate 1/s, ratios 1,
        durations s, u1 dwell ms (a status or reason string where a run failed).
    """
    out = []
    for c in data.controllers:
        alone = next((o.plant_alone.first_swing * 1e3 for o in (c.without_ads, c.with_ads)
                      if o.plant_alone is not None), "")
        dwell = (c.without_ads.u1_excursion.longest * 1e3
                 if c.without_ads.u1_excursion is not None else "")
        designed = c.design.peak * 1e3 if c.design is not None else ""
        out.append([c.label, _tracking_value(c.tracking), c.loop_decay_rate, alone, designed,
                    *_overshoot(c.without_ads), *_overshoot(c.with_ads), dwell])
    return out


@shared_doc
def mismatch_rows(data: PaperExperiments) -> list[list[object]]:
    """The mismatch cases, :data:`MISMATCH_COLUMNS` order.

    {{paper_experiments}}

    Returns
    -------
    list of list
        One row per mismatch case and controller: tracking error and overshoot mm,
        duration s, and ``ok`` or the failures' reasons.
    """
    out = []
    for m in data.mismatch:
        over, _ratio, duration = _overshoot(m.with_ads)
        status = ("ok" if m.tracking.run.status == m.with_ads.run.status == "ok" else
                  "; ".join(f"{what}: {o.run.reason}" for what, o in
                            (("tracking", m.tracking), ("damping", m.with_ads))
                            if o.run.status != "ok"))
        out.append([m.case, m.label, _tracking_value(m.tracking), over, duration, status])
    return out


def _cell(v: object, digits: int = 3) -> str:
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if math.isinf(v) else f"{v:.{digits}g}")
    return str(v)


def _settings_lines(data: PaperExperiments) -> list[str]:
    s = data.settings
    return [
        f"solver {s.solver}, Ts = {s.sample_time:g} s, K_a = {s.ads_gain:.4g} Pa*s^2/m "
        f"(m_a = K_a*A2 = {s.ads_gain * s.nominal.annulus_area:.4g} kg), settling "
        f"band ±{s.settling_band * 1e3:g} mm, tuner budget {s.tune_budget} per controller",
        s.tracking_description,
        s.damping_description,
        "tuner criterion: " + ("none (untuned)" if not data.tuning else
                               "tracking error alone" if s.tune_criterion is None else
                               s.tune_criterion.describe())
        + ("; " + data.tuning[0].realistic.describe()
           if data.tuning and data.tuning[0].realistic is not None else ""),
    ]


def _paper_table(data: PaperExperiments) -> Table:
    head = ["metric", "unit", "paper (prop / base / change)", "ours (prop / base / change)",
            "proposed vs baseline"]
    body = [[r.metric, r.unit,
             f"{r.paper_proposed:g} / {r.paper_baseline:g} / {r.paper_change_percent:+.1f} %",
             f"{_cell(r.ours_proposed)} / {_cell(r.ours_baseline)} / "
             f"{r.ours_change_percent:+.1f} %", f"{r.proposed_label} vs {r.baseline_label}"]
            for r in data.rows]
    return Table("paper_comparison", "The paper's results and ours", head,
                 tuple(tuple(r) for r in body))


def _tuning_lines(data: PaperExperiments) -> list[str]:
    lines = []
    for t in data.tuning:
        counts = t.rejection_counts()
        objective = ("max tracking error mm" if t.realistic is None else
                     "max over the draws of tracking error + w x command activity, mm")
        lines.append(f"tuner evaluations of {t.controller_name} (gains {t.gain_names}, "
                     f"objective = {objective}, inf if rejected; "
                     f"{counts['rejected']} of {len(t.evaluations)} rejected):")
        for e in t.evaluations:
            g = ", ".join(f"{v:.4g}" for v in e.gains)
            measured = []
            if not e.admissible and math.isfinite(e.tracking_error):
                measured.append(f"error {_cell(e.tracking_error * 1e3, 4)} mm")
            if math.isfinite(e.spectral_radius):
                measured.append(f"|lambda| {e.spectral_radius:.4f}")
            lines.append(f"  ({g}) -> {_cell(e.objective * 1e3, 4)}"
                         + (f"  ({', '.join(measured)})" if measured else "")
                         + (f"  [{e.failure}]" if e.failure else ""))
    return lines


@shared_doc
def format_text(data: PaperExperiments) -> str:
    """The tables, settings and the generated explanation, as plain text.

    {{paper_experiments}}

    Returns
    -------
    str
        Settings, the three tables, the explanation and the tuning lines,
        newline-terminated.
    """
    lines = ["Paper experiments (Lin et al. 2020, §5.2 and §5.3) — simulated",
             *_settings_lines(data), "", "The paper's results and ours:"]
    _, side_by_side, *mismatch = tables(data)
    lines += _paper_table(data).text_grid(_cell).splitlines()
    lines += [f"note ({r.metric}): {r.note}" for r in data.rows if r.note]
    lines += ["", "The controllers side by side (same rig, same scenarios):"]
    lines += side_by_side.text_grid(_cell).splitlines()
    for t in mismatch:
        lines += ["", "Plant/model mismatch (the tuned controllers on a rig that differs "
                      "from their model):"]
        lines += t.text_grid(_cell).splitlines()
    lines += ["", *explain(data)]
    if data.tuning:
        lines += ["", *_tuning_lines(data)]
    return "\n".join(lines) + "\n"


@shared_doc
def format_markdown(data: PaperExperiments) -> str:
    """The same content as :func:`format_text`, as Markdown.

    {{paper_experiments}}

    Returns
    -------
    str
        Headings, the settings as a list, the tables and the explanation as a list.
    """
    lines = ["# Paper experiments (Lin et al. 2020, §5.2 and §5.3), simulated", "",
             *(f"- {line}" for line in _settings_lines(data)), "",
             "## The paper's results and ours", "",
             *_paper_table(data).markdown_grid(_cell).splitlines(),
             "", "## The controllers side by side", "",
             *tables(data)[1].markdown_grid(_cell).splitlines()]
    for t in tables(data)[2:]:
        lines += ["", "## Plant/model mismatch", "", *t.markdown_grid(_cell).splitlines()]
    lines += ["", "## What the numbers say", "", *(f"- {s}" for s in explain(data))]
    return "\n".join(lines) + "\n"


@shared_doc
def tables(data: PaperExperiments) -> list[Table]:
    """The paper comparison, the controllers side by side and (if run) the mismatch
    cases, as tables (numbers unrounded; a run that is not a number says why).

    {{paper_experiments}}

    Returns
    -------
    list of Table
        ``paper_comparison``, ``controllers`` and, with mismatch runs, ``mismatch``.
    """
    out = [Table("paper_comparison", "The paper's results and ours (units per row)", COLUMNS,
                 tuple(tuple(row_values(r)) for r in data.rows)),
           Table("controllers", "The controllers side by side (same rig, same scenarios)",
                 CONTROLLER_COLUMNS, tuple(tuple(r) for r in controller_rows(data)))]
    if data.mismatch:
        out.append(Table("mismatch", "Plant/model mismatch: the tuned controllers on a rig "
                         "that differs from their model", MISMATCH_COLUMNS,
                         tuple(tuple(r) for r in mismatch_rows(data))))
    return out


@shared_doc
def format_csv(data: PaperExperiments) -> str:
    """The controllers side by side as CSV (one row per controller, full precision).

    {{paper_experiments}}

    Returns
    -------
    str
        The ``controllers`` table as CSV.
    """
    return tables(data)[1].format("csv")


@shared_doc
def document(data: PaperExperiments, parameters: dict) -> Document:
    """The experiments as the output document of ``smehs-sym experiments``.

    {{paper_experiments}}
    parameters : dict
        The command's options.

    Returns
    -------
    Document
        The :func:`tables`, the generated explanation as notes and :func:`to_dict`'s
        settings, controllers, mismatch and tuning as data (SI units).
    """
    detail = to_dict(data)
    notes = tuple(detail.pop("explanation"))
    detail.pop("rows")
    return Document("smehs-sym experiments", parameters, tables(data), notes, detail)


def _jsonable(v: object) -> object:
    if isinstance(v, float) and not math.isfinite(v):
        return None if math.isnan(v) else ("inf" if v > 0 else "-inf")
    return v


def _load_step_dict(o: LoadStepOutcome) -> dict:
    m = o.metrics
    return {
        "status": o.run.status, "reason": o.run.reason,
        "max_overshoot_m": None if m is None else m.max_overshoot,
        "time_of_max_overshoot_s": None if m is None else m.time_of_max_overshoot,
        "oscillation_duration_s": None if m is None else m.oscillation_duration,
        "settled": None if m is None else m.settled,
        "plant_alone_first_swing_m": (None if o.plant_alone is None
                                      else o.plant_alone.first_swing),
        "overshoot_over_plant_alone": _jsonable(o.overshoot_ratio),
        "u1_beyond_level_s": (None if o.u1_excursion is None
                              else o.u1_excursion.longest),
    }


def _design_dict(c) -> dict | None:
    d = c.design
    if d is None:
        return None
    return {"peak_m": d.peak, "time_of_peak_s": d.time_of_peak,
            "settling_time_s": _jsonable(d.settling_time), "load_change_N": d.load_change,
            "disturbance_rates": d.disturbance_rates, "gains": dict(d.gains)}


def _tracking_dict(t: TrackingOutcome) -> dict:
    m = t.metrics
    return {"status": t.run.status, "reason": t.run.reason,
            "max_abs_error_m": None if m is None else m.max_abs_error,
            "rms_error_m": None if m is None else m.rms_error}


@shared_doc
def to_dict(data: PaperExperiments) -> dict:
    """Everything but the trajectories, as JSON-ready data.

    {{paper_experiments}}

    Returns
    -------
    dict
        ``settings``, ``rows``, ``controllers``, ``mismatch``, ``tuning`` and
        ``explanation``; SI units, named in the keys (``_s``, ``_m``, ``_Pa``); nan as
        None, an infinity as the string ``"inf"`` or ``"-inf"``.
    """
    s = data.settings
    criterion = s.tune_criterion
    return {
        "settings": {
            "solver": s.solver, "sample_time_s": s.sample_time,
            "ads_gain_Pa_s2_per_m": s.ads_gain, "settling_band_m": s.settling_band,
            "tune_budget": s.tune_budget, "controllers": list(s.controllers),
            "tune_criterion": (None if criterion is None else
                               {"description": criterion.describe(),
                                "max_spectral_radius": criterion.max_spectral_radius,
                                "hold_s": criterion.hold, "tail_s": criterion.tail,
                                "max_pressure_swing_Pa": criterion.max_pressure_swing,
                                "max_command_swing": criterion.max_command_swing}),
            "tracking": s.tracking_description, "damping": s.damping_description,
        },
        "rows": [dict(zip(COLUMNS, (_jsonable(v) for v in row_values(r))))
                 for r in data.rows],
        "controllers": [
            {"name": c.name, "label": c.label, "tracking": _tracking_dict(c.tracking),
             "loop_decay_rate_per_s": _jsonable(c.loop_decay_rate),
             "without_ads": _load_step_dict(c.without_ads),
             "with_ads": _load_step_dict(c.with_ads),
             "design": _design_dict(c)} for c in data.controllers],
        "mismatch": [
            {"case": m.case, "description": m.description, "controller": m.controller,
             "tracking": _tracking_dict(m.tracking), "with_ads": _load_step_dict(m.with_ads)}
            for m in data.mismatch],
        "tuning": [
            {"controller": t.controller_name, "gains": list(t.gain_names),
             "freedoms": [list(f) for f in t.freedoms],
             "initial": list(t.initial_gains), "best": list(t.best_gains),
             "initial_objective_m": _jsonable(t.initial_objective),
             "best_objective_m": _jsonable(t.best_objective),
             "found_admissible": t.found_admissible, "rejections": t.rejection_counts(),
             "evaluations": [{"gains": list(e.gains), "objective_m": _jsonable(e.objective),
                              "failure": e.failure,
                              "tracking_error_m": _jsonable(e.tracking_error),
                              "spectral_radius": _jsonable(e.spectral_radius),
                              "tail_pressure_swing_Pa": _jsonable(e.tail_pressure_swing),
                              "tail_command_swing": _jsonable(e.tail_command_swing),
                              "rejected_by": list(e.rejected_by)}
                             for e in t.evaluations]}
            for t in data.tuning],
        "explanation": list(explain(data)),
    }


FORMATTERS = {"text": format_text, "markdown": format_markdown}
"""The readable formats; JSON and CSV: :func:`document`."""


def time_history_figure(title: str, runs: Sequence[tuple[str, SimulationResult]],
                        step_time: float | None, *, estimates: bool = False,
                        alone: Sequence[tuple[str, object]] = (),
                        window: tuple[float, float] | None = None) -> Figure:
    """Position, error, pressures and commands of runs (from their data); with
    ``estimates``, also the disturbance observer's estimates (normalised); ``alone``
    adds plant-alone responses (:class:`~smehs_sym.loop.plant_alone.FrozenValveResponse`)
    to the error panel.

    Parameters
    ----------
    title : str
        Title of the top panel.
    runs : sequence of tuple
        ``(label, SimulationResult)`` pairs; the first one's reference x_d is drawn.
    step_time : float or None
        Time of the load step, s, marked on every panel; None for none.
    estimates : bool
        Add a panel of the observer estimates ``theta_i2``, ``theta_i3``, each
        scaled by its largest magnitude.
    alone : sequence of tuple
        ``(label, FrozenValveResponse)`` pairs drawn as errors against x_d.
    window : tuple of float, optional
        (start, end) of the time axis, s (default: the whole run); the vertical axes
        are scaled to what the window shows.

    Returns
    -------
    Figure
        Panels over time (s): position mm, error mm, pressures MPa, commands 1 (and
        the normalised estimates).
    """
    fig = Figure(figsize=(8, 11.5 if estimates else 9), layout="constrained")
    axes = fig.subplots(5 if estimates else 4, 1, sharex=True)
    first = runs[0][1]
    axes[0].plot(first.time, first.signal("x_d") * 1e3, "k--", lw=1, label="x_d")
    for label, r in runs:
        t, tk = r.time, r.time[:-1]
        axes[0].plot(t, r.signal("x_L") * 1e3, label=f"x_L, {label}")
        axes[1].plot(t, r.position_error * 1e3, label=label)
        line, = axes[2].plot(t, r.signal("p1") / 1e6, label=f"p1, {label}")
        axes[2].plot(t, r.signal("p2") / 1e6, "--", color=line.get_color(),
                     label=f"p2, {label}")
        line, = axes[3].step(tk, r.signal("u1"), where="post", label=f"u1, {label}")
        axes[3].step(tk, r.signal("u2"), where="post", ls="--", color=line.get_color(),
                     label=f"u2, {label}")
        for name in ("theta_i2", "theta_i3") if estimates else ():
            if name in r.diagnostic_names:
                est = r.signal(name)
                scale = max(float(abs(est).max()), 1e-30)
                axes[4].plot(tk, est / scale, label=f"{name}, {label} (/{scale:.3g})")
    for label, response in alone:
        k = int(round(response.step_time / first.sample_time))
        x_d = first.signal("x_d")[k:k + response.position.size]
        axes[1].plot(response.time + response.step_time, (response.position - x_d) * 1e3,
                     "k:", lw=1.2, label=label)
    labels = ("position [mm]", "x_L - x_d [mm]", "pressure [MPa]", "valve command [1]",
              "NDO estimate (normalised) [1]")
    for ax, lab in zip(axes, labels):
        ax.set_ylabel(lab)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
        if step_time is not None:
            ax.axvline(step_time, color="0.5", lw=0.8)
    if window is not None:
        axes[0].set_xlim(*window)
        for ax in axes:
            _fit_vertical(ax, window)
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(title, fontsize=9)
    return fig


def _fit_vertical(ax, window: tuple[float, float]) -> None:
    """Scale ``ax``'s vertical axis to its lines' values inside ``window`` (s)."""
    values = []
    for line in ax.get_lines():
        x, y = (np.asarray(v, dtype=float) for v in line.get_data())
        if line.get_transform() != ax.transData:
            continue  # the step marker (axvline) spans the axes, not data
        inside = (x >= window[0]) & (x <= window[1]) & np.isfinite(y)
        if x.size > 1 and inside.any():
            values.append(y[inside])
    if values:
        lo, hi = float(min(v.min() for v in values)), float(max(v.max() for v in values))
        pad = 0.05 * (hi - lo) if hi > lo else max(abs(hi), 1.0) * 0.05
        ax.set_ylim(lo - pad, hi + pad)


DROP_WINDOW = (-0.02, 0.15)
"""Time window of the zoomed load-drop figure, s relative to the step."""


@shared_doc
def experiment_figures(data: PaperExperiments) -> dict[str, tuple]:
    """``name -> (title, runs, step time, plant-alone responses, window)`` of the time
    histories: tracking of every controller, BSTDNDO's drop without and with ADS, and
    every controller's drop with ADS.

    {{paper_experiments}}

    Returns
    -------
    dict
        ``{name: (title, runs, step time s or None, plant-alone responses, time window
        s or None)}``; a figure without any finished run is left out. The load drop is
        also shown zoomed (``experiment_damping_drop``: :data:`DROP_WINDOW` around the
        step), where every swing, saturation and switching of the commands is visible.
    """
    def runs(outcomes, pick):
        return tuple((label, pick(c).run.result) for label, c in outcomes
                     if pick(c).run.result is not None)

    named = tuple((c.label, c) for c in data.controllers)
    step = data.settings.step_time
    figures = {"experiment_tracking": (
        "Tracking (§5.2), 50 kN, meter-out valve fully open",
        runs(named, lambda c: c.tracking), None, (), None)}
    b = next((c for c in data.controllers if c.name == "bstdndo"), None)
    if b is not None:
        alone = (("plant alone (valves frozen)", b.without_ads.plant_alone),) \
            if b.without_ads.plant_alone is not None else ()
        drop = runs((("without ADS", b), ), lambda c: c.without_ads) \
            + runs((("with ADS", b), ), lambda c: c.with_ads)
        figures["experiment_damping"] = (
            "BSTDNDO, damping (§5.3): 50 kN -> 0 at t = 1 s, p2 set 25 bar", drop, step,
            alone, None)
        figures["experiment_damping_drop"] = (
            "BSTDNDO, the §5.3 load drop zoomed", drop, step, alone,
            (step + DROP_WINDOW[0], step + DROP_WINDOW[1]))
    figures["experiment_damping_controllers"] = (
        "Every controller with ADS, 50 kN -> 0 at t = 1 s",
        runs(named, lambda c: c.with_ads), step, (), None)
    return {k: v for k, v in figures.items() if v[1]}


@shared_doc
def write_plots(data: PaperExperiments, directory: str | Path) -> list[Path]:
    """Time-history PNGs of the experiments (with the observers' estimates) into
    ``directory``; returns the paths.

    {{paper_experiments}}
    directory : str or Path
        Folder for the PNGs (created if missing; each file replaced atomically).

    Returns
    -------
    list of Path
        ``<name>.png`` per figure of :func:`experiment_figures`.
    """
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, (title, runs, step_time, alone, window) in experiment_figures(data).items():
        path = d / f"{name}.png"
        with replacing_file(path) as tmp:
            time_history_figure(title, runs, step_time, estimates=True,
                                alone=alone, window=window).savefig(tmp, dpi=110)
        paths.append(path)
    return paths
