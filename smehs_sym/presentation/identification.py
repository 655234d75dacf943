"""An identification (:mod:`smehs_sym.identification`) as tables, text, JSON, Markdown
and a figure of measured versus fitted signals with their residuals."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from smehs_sym.atomic import replacing_file
from smehs_sym.identification.covariance import (
    SEPARATION_LIMIT,
    WEAK_HALF_WIDTH,
    Direction,
)
from smehs_sym.identification.excitation import SuggestedExperiment
from smehs_sym.identification.result import IdentificationResult
from smehs_sym.plant.model import INPUTS, STATES
from smehs_sym.presentation.output import Document
from smehs_sym.presentation.parameter_docs import shared_doc
from smehs_sym.presentation.table import Column, Table, text_cell

FORMATS = ("text", "json", "markdown")


@shared_doc
def parameter_table(result: IdentificationResult) -> Table:
    """Fitted values, standard errors and intervals.

    {{identification_result}}

    Returns
    -------
    Table
        ``identified_parameters``: one row per fitted parameter with its unit, start,
        fitted value, standard error and interval bounds (in the parameter's SI unit),
        relative SE (%) and whether it is at the search bound.
    """
    pct = f"{result.confidence:.0%}"
    rows = tuple((p.name, p.unit, p.start, p.value, p.standard_error, p.lower, p.upper,
                  100 * p.relative_standard_error, p.at_bound) for p in result.parameters)
    return Table(
        "identified_parameters", "Identified parameters",
        (Column("name", "parameter"), Column("unit", "unit"), Column("start", "start"),
         Column("value", "fitted"), Column("standard_error", "standard error"),
         Column("lower", f"{pct} lower"), Column("upper", f"{pct} upper"),
         Column("relative_standard_error", "relative SE", "%"),
         Column("at_bound", "at bound")),
        rows,
        notes=(f"standard error = p*sd(ln p) from s^2 (J'J)^-1, s^2 = "
               f"{result.variance_factor:.4g}, {result.degrees_of_freedom} degrees of "
               f"freedom; interval p*exp(-/+ t*sd(ln p)) with the Student-t quantile",))


@shared_doc
def correlation_table(result: IdentificationResult) -> Table:
    """The correlation matrix of the estimates.

    {{identification_result}}

    Returns
    -------
    Table
        ``identified_correlation``: one row and one column per fitted parameter
        (dimensionless, unit diagonal).
    """
    names = result.names
    return Table("identified_correlation", "Correlation of the estimates",
                 (Column("name", "parameter"),) + tuple(Column(n, n) for n in names),
                 tuple((n,) + tuple(float(v) for v in row)
                       for n, row in zip(names, result.correlation)))


@shared_doc
def residual_table(result: IdentificationResult) -> Table:
    """Residual RMS per signal against its noise level.

    {{identification_result}}

    Returns
    -------
    Table
        ``identified_residuals``: x_L, p1, p2 with unit, noise level and residual RMS
        (in the signal's unit), their ratio and whether the signal was weighted.
    """
    return Table(
        "identified_residuals", "Residuals (measured - fitted) over all logs",
        (Column("signal", "signal"), Column("unit", "unit"), Column("noise", "noise level"),
         Column("rms", "residual RMS"), Column("ratio", "RMS / noise"),
         Column("weighted", "weighted")),
        tuple((r.name, r.unit, r.noise, r.rms, r.rms / r.noise, r.weighted)
              for r in result.residuals),
        notes=("a signal that is not weighted did not enter the fit: its RMS is a "
               "prediction check",))


def direction_table(directions: Sequence[Direction], confidence: float) -> Table:
    """The eigen-directions of the scaled J'J, least determined first.

    Parameters
    ----------
    directions : sequence of Direction
        The directions to list (all of a fit, or only its weak ones).
    confidence : float
        Level of the intervals, in (0, 1); names the half-width column.

    Returns
    -------
    Table
        ``identified_directions``: λ_max/λ, the half-width of the leading parameter
        as a percentage change, and the combination in words.
    """
    return Table(
        "identified_directions",
        "Parameter combinations, least determined first (eigenvectors of the scaled J'J)",
        (Column("separation", "lambda_max / lambda"),
         Column("half_width", f"{confidence:.0%} half-width", "%"),
         Column("combination", "combination (changes of ln p)")),
        tuple((d.separation, _half_width_percent(d.half_width), d.describe())
              for d in directions),
        notes=("moving the parameters together as the combination says changes the fit "
               "least; the half-width is that of the leading parameter",))


def _half_width_percent(h: float) -> float:
    return math.inf if h > 700 else 100 * (math.exp(h) - 1)


def _header(result: IdentificationResult) -> list[str]:
    s = result.solver
    n_samples = sum(x.time.size - 1 for x in result.experiments)
    return [
        f"Identification of {len(result.parameters)} parameter(s) from "
        f"{len(result.experiments)} log(s), {n_samples} samples",
        f"Ipopt: {s.status}"
        + (f": {s.limit_text()}, " if s.limit else f" after {s.iterations} iterations, ")
        + f"{s.solve_time:.3g} s "
        f"(build {s.build_time:.3g} s); {s.variables} variables, {s.constraints} "
        "constraints",
        f"a-posteriori variance factor s^2 = {result.variance_factor:.4g} "
        f"({result.degrees_of_freedom} degrees of freedom); cond(J'J) = "
        f"{result.condition:.3g} (ln parameters, initial states eliminated, unit "
        "diagonal)",
    ]


def _weak_lines(weak: Sequence[Direction]) -> list[str]:
    if weak:
        return []
    return [f"no weak combinations: every eigen-direction of the scaled J'J has "
            f"lambda_max/lambda <= {SEPARATION_LIMIT:g} and a 95 % half-width within "
            f"+/-{100 * (math.exp(WEAK_HALF_WIDTH) - 1):.0f} %"]


@shared_doc
def format_result(result: IdentificationResult, fmt: str = "text") -> str:
    """The result as ``text``, ``json`` or ``markdown`` (the text and Markdown show the
    weak combinations; JSON has every direction).

    {{identification_result}}
    fmt : str
        One of :data:`FORMATS`.

    Returns
    -------
    str
        The header (solver, s², cond), warnings, the tables and the notes; for
        ``json`` the document of :func:`result_document`. Ends with a newline.

    Raises
    ------
    ValueError
        An unknown ``fmt``.
    """
    tables = [parameter_table(result), correlation_table(result), residual_table(result)]
    if fmt == "json":
        return result_document(result, {}).to_json()
    if result.weak:
        tables.append(direction_table(result.weak, result.confidence))
    if fmt not in FORMATS:
        raise ValueError(f"unknown format {fmt!r}; choose one of {FORMATS}")
    head = _header(result) + _weak_lines(result.weak)
    warn = [f"warning: {w}" for w in result.warnings]
    notes = [f"note: {n}" for n in result.notes]
    if fmt == "markdown":
        out = ["## " + head[0], ""] + [f"- {h}" for h in head[1:]] + [""]
        out += [f"> **{w}**\n" for w in warn]
        out += [t.format("markdown") for t in tables]
        out += [f"- {n}" for n in notes]
        return "\n".join(out) + "\n"
    out = head + [""] + warn + ([""] if warn else [])
    out += [t.format("text") for t in tables] + notes
    return "\n".join(out) + "\n"


@shared_doc
def result_document(result: IdentificationResult, parameters: dict) -> Document:
    """The fit as the output document of ``smehs-sym identify`` (docs/outputs.md).

    {{identification_result}}
    parameters : dict
        The command's options.

    Returns
    -------
    Document
        The parameter, correlation, residual and (every) direction tables, the
        warnings and notes, and :func:`to_dict` (without its tables) as data.
    """
    tables = [parameter_table(result), correlation_table(result), residual_table(result),
              direction_table(result.directions, result.confidence)]
    detail = to_dict(result, ())
    detail.pop("tables")
    notes = (*(f"warning: {w}" for w in result.warnings),
             *(f"note: {n}" for n in result.notes))
    return Document("smehs-sym identify", parameters, tables, notes, detail)


@shared_doc
def to_dict(result: IdentificationResult, tables: Sequence[Table]) -> dict:
    """JSON-ready data of the result.

    {{identification_result}}
    tables : sequence of Table
        The tables to include (``as_json``) under ``"tables"``.

    Returns
    -------
    dict
        Estimates, confidence, s², degrees of freedom, condition, correlation and ln-p
        covariance, directions, residuals, experiments, solver statistics (times in
        s), warnings, notes and tables; non-finite numbers as text.
    """
    s = result.solver
    return {
        "parameters": [{"name": p.name, "unit": p.unit, "start": p.start, "value": p.value,
                        "standard_error": p.standard_error, "lower": _num(p.lower),
                        "upper": _num(p.upper), "at_bound": p.at_bound}
                       for p in result.parameters],
        "confidence": result.confidence,
        "variance_factor": result.variance_factor,
        "degrees_of_freedom": result.degrees_of_freedom,
        "condition": _num(result.condition),
        "correlation": result.correlation.tolist(),
        "log_covariance": result.log_covariance.tolist(),
        "weak_combinations": [_direction(d) for d in result.weak],
        "directions": [_direction(d) for d in result.directions],
        "residuals": [{"signal": r.name, "unit": r.unit, "noise": r.noise, "rms": r.rms,
                       "weighted": r.weighted} for r in result.residuals],
        "experiments": [{"name": x.name, "samples": int(x.time.size - 1),
                         "sample_time": x.sample_time, "substeps": x.substeps,
                         "integration_error_noise_levels": x.integration_error.tolist(),
                         "has_load": x.has_load} for x in result.experiments],
        "solver": {"status": s.status, "success": s.success, "iterations": s.iterations,
                   "solve_time_s": s.solve_time, "build_time_s": s.build_time,
                   "objective": s.objective, "variables": s.variables,
                   "constraints": s.constraints, "max_iter": s.max_iter,
                   "max_wall_time_s": s.max_wall_time},
        "warnings": list(result.warnings), "notes": list(result.notes),
        "tables": [t.as_json() for t in tables],
    }


def _direction(d: Direction) -> dict:
    return {"weights": dict(d.weights), "separation": _num(d.separation),
            "half_width_ln": _num(d.half_width), "description": d.describe()}


def _num(v: float) -> float | str:
    return v if math.isfinite(v) else text_cell(v)


# --- The suggested experiment -------------------------------------------------------


def format_suggestion(exp: SuggestedExperiment, fmt: str = "text") -> str:
    """A suggested experiment and its predicted confidence.

    Parameters
    ----------
    exp : SuggestedExperiment
        The experiment (:func:`~smehs_sym.identification.excitation.suggest_experiment`).
    fmt : str
        One of :data:`FORMATS`.

    Returns
    -------
    str
        The scenario, the controller, warnings, the predicted relative standard errors
        and 95 % half-widths (%), the signal ranges of the run (SI units) and any weak
        combinations. Ends with a newline.

    Raises
    ------
    ValueError
        An unknown ``fmt``.
    """
    tables = _suggestion_tables(exp)
    if fmt == "json":
        return suggestion_document(exp, {}).to_json()
    if fmt not in FORMATS:
        raise ValueError(f"unknown format {fmt!r}; choose one of {FORMATS}")
    weak = exp.predicted.weak_directions()
    head = [f"Suggested identification experiment for {', '.join(exp.fit)}",
            exp.scenario.description,
            f"run in closed loop by {exp.controller.name} (built on the start parameters), "
            f"{exp.simulation.time.size - 1} samples of {exp.simulation.sample_time:g} s"
            ] + _weak_lines(weak)
    warn = [f"warning: {w}" for w in exp.warnings]
    if fmt == "markdown":
        return "\n".join(["## " + head[0], ""] + [f"- {h}" for h in head[1:]] + [""]
                         + [f"> **{w}**\n" for w in warn]
                         + [t.format("markdown") for t in tables]) + "\n"
    return "\n".join(head + [""] + warn + ([""] if warn else [])
                     + [t.format("text") for t in tables]) + "\n"


def suggestion_document(exp: SuggestedExperiment, parameters: dict) -> Document:
    """The suggested experiment as the output document of ``smehs-sym identify
    --suggest`` (docs/outputs.md).

    Parameters
    ----------
    exp : SuggestedExperiment
        The suggestion.
    parameters : dict
        The command's options.

    Returns
    -------
    Document
        The predicted confidence, the signal ranges and any weak directions as tables,
        the warnings as notes, the scenario, controller, noise and cond(J'J) as data.
    """
    return Document("smehs-sym identify", parameters, _suggestion_tables(exp),
                    tuple(f"warning: {w}" for w in exp.warnings),
                    {"scenario": exp.scenario.description, "controller": exp.controller.name,
                     "noise": exp.noise, "condition": _num(exp.predicted.condition)})


def _suggestion_tables(exp: SuggestedExperiment) -> list[Table]:
    unc = exp.predicted
    rows = tuple((n, 100 * float(se), _half_width_percent(unc.quantile * float(se)))
                 for n, se in zip(exp.fit, unc.log_standard_errors))
    pred = Table("predicted_confidence",
                 "Predicted confidence of a fit from this experiment (noise levels as given)",
                 (Column("name", "parameter"), Column("rse", "relative SE", "%"),
                  Column("half_width", "95 % half-width", "%")), rows,
                 notes=(f"cond(J'J) = {unc.condition:.3g}",))
    units = dict(zip(STATES.names + INPUTS.names, STATES.units + INPUTS.units))
    ranges = Table("experiment_ranges", "Signals of the suggested run (start parameters)",
                   (Column("signal", "signal"), Column("unit", "unit"), Column("min", "min"),
                    Column("max", "max")),
                   tuple((n, units[n], *exp.signal_range(n))
                         for n in ("x_L", "p1", "p2", "u1", "u2")))
    weak = unc.weak_directions()
    return [pred, ranges] + ([direction_table(weak, 0.95)] if weak else [])


# --- Figure ---------------------------------------------------------------------------

_SIGNALS = (("x_L", 1e3, "mm", 1e6, "um"), ("p1", 1e-6, "MPa", 1e-3, "kPa"),
            ("p2", 1e-6, "MPa", 1e-3, "kPa"))


@shared_doc
def fit_figure(result: IdentificationResult, max_logs: int = 4) -> Figure:
    """Measured and fitted x_L, p1, p2 and their residuals, one column per log (the
    first ``max_logs``).

    {{identification_result}}
    max_logs : int
        Most logs shown (one column each).

    Returns
    -------
    Figure
        Six rows per column: x_L (mm), p1, p2 (MPa), each above its residual (µm, kPa)
        with a ±2 noise-level band.
    """
    shown = result.experiments[:max_logs]
    fig = Figure(figsize=(5.5 * len(shown) + 1, 11), layout="constrained")
    axes = np.asarray(fig.subplots(6, len(shown), sharex="col", squeeze=False))
    for c, x in enumerate(shown):
        for i, (name, scale, unit, rscale, runit) in enumerate(_SIGNALS):
            ax, rax = axes[2 * i, c], axes[2 * i + 1, c]
            ax.plot(x.time, x.measured[:, i] * scale, ".", ms=1.5, color="0.6",
                    label="measured")
            ax.plot(x.time, x.fitted[:, i] * scale, lw=1, label="fitted")
            rax.plot(x.time, x.residuals[:, i] * rscale, lw=0.5)
            noise = next(r.noise for r in result.residuals if r.name == name)
            for sgn in (-2, 2):
                rax.axhline(sgn * noise * rscale, color="0.5", lw=0.8, ls="--")
            ax.set_ylabel(f"{name} [{unit}]")
            rax.set_ylabel(f"residual [{runit}]")
            for a in (ax, rax):
                a.grid(True, alpha=0.3)
            if i == 0:
                ax.set_title(Path(x.name).name, fontsize=9)
                ax.legend(fontsize=7, loc="best")
        axes[-1, c].set_xlabel("time [s]")
    fig.suptitle("Identification: measured vs fitted (residual band: +/-2 noise levels)",
                 fontsize=10)
    return fig


@shared_doc
def write_fit_plot(result: IdentificationResult, path: str | Path) -> Path:
    """:func:`fit_figure` as a PNG at ``path``, written atomically.

    {{identification_result}}
    path : str or Path
        The PNG file (replaced whole, or left as it was if writing fails).

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    with replacing_file(path) as tmp:
        fit_figure(result).savefig(tmp, dpi=100)
    return path
