"""The both-directions study (:mod:`smehs_sym.paper.directions_study`) as a table,
sentences generated from its numbers, text, CSV, JSON, Markdown and a figure."""

from __future__ import annotations

import math
from collections.abc import Sequence

from matplotlib.figure import Figure

from smehs_sym.paper.directions_study import DirectionsStudy
from smehs_sym.paper.experiments import LoadStepOutcome
from smehs_sym.presentation.output import Document
from smehs_sym.presentation.parameter_docs import shared_doc
from smehs_sym.presentation.table import Table

COLUMNS = ("controller", "cycle", "role switches", "switches at rest",
           "max |e| near a switch [mm]", "largest pressure step near a switch [MPa]",
           "meter-in cavitation [ms]", "plant alone first swing [mm]",
           "retracting drop overshoot without ADS [mm]", "x plant alone",
           "duration without ADS [s]", "overshoot with ADS on p1 [mm]",
           "x plant alone (ADS)", "duration with ADS [s]")


def _drop(o: LoadStepOutcome) -> list[object]:
    if o.metrics is None:
        return [o.run.status, "", ""]
    return [o.metrics.max_overshoot * 1e3, o.overshoot_ratio,
            o.metrics.oscillation_duration if o.metrics.settled
            else f">{o.metrics.oscillation_duration:.3g} (not settled)"]


@shared_doc
def rows(study: DirectionsStudy) -> list[list[object]]:
    """One row per controller, :data:`COLUMNS` order.

    {{directions_study}}

    Returns
    -------
    list of list
        One row per controller in :data:`COLUMNS` order: role switches, errors mm,
        pressure steps MPa, cavitation time ms, overshoots mm, ratios 1, durations s
        (or the run's status where it failed).
    """
    out = []
    for c in study.outcomes:
        m = c.switching
        alone = (c.without_ads.plant_alone.first_swing * 1e3
                 if c.without_ads.plant_alone is not None else "")
        cyc = ([len(m.switch_times), m.switches_at_standstill,
                m.largest_error_near_switch * 1e3, m.largest_pressure_step_near_switch / 1e6,
                m.meter_in_cavitation_time * 1e3] if m is not None else [""] * 5)
        out.append([c.label, c.cycle.status, *cyc, alone, *_drop(c.without_ads),
                    *_drop(c.with_ads)])
    return out


@shared_doc
def sentences(study: DirectionsStudy) -> tuple[str, ...]:
    """What the numbers say.

    {{directions_study}}

    Returns
    -------
    tuple of str
        A heading sentence with the settings, then per controller one sentence on the
        cycle's role switches and one on the load drop without and with ADS.
    """
    out = [f"Both directions ({study.cycle_description}; {study.drop_description}; "
           f"solver {study.solver}, K_a = {study.ads_gain:.4g} Pa*s^2/m on p1 while "
           "retracting):"]
    for c in study.outcomes:
        m = c.switching
        if m is None or c.cycle.status != "ok":
            out.append(f"{c.label}: the cycle is {c.cycle.status} ({c.cycle.reason}).")
            continue
        times = ", ".join(f"{t:.3g}" for t in m.switch_times)
        out.append(
            f"{c.label}: the roles switch at {times} s, {m.switches_at_standstill} times "
            f"at rest; within ±50 ms of a switch |x_L - x_d| stays below "
            f"{m.largest_error_near_switch * 1e3:.3g} mm and no pressure moves more than "
            f"{m.largest_pressure_step_near_switch / 1e6:.3g} MPa per sample; the meter-in "
            f"chamber spends {m.meter_in_cavitation_time * 1e3:.0f} ms at the cavitation "
            "floor.")
        drops = []
        for label, o in (("without ADS", c.without_ads), ("with ADS on p1", c.with_ads)):
            if o.metrics is None:
                drops.append(f"{label} {o.run.status}")
            else:
                drops.append(f"{label} {o.metrics.max_overshoot * 1e3:.3g} mm "
                             f"({o.overshoot_ratio:.2f} x the plant alone), ±1 mm after "
                             f"{o.metrics.oscillation_duration:.3g} s")
        out.append(f"{c.label}, load drop while retracting: " + "; ".join(drops) + ".")
    return tuple(out)


def _cell(v: object) -> str:
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.3g}"
    return str(v)


@shared_doc
def format_text(study: DirectionsStudy) -> str:
    """Table and sentences as plain text.

    {{directions_study}}

    Returns
    -------
    str
        The aligned table and the sentences, newline-terminated.
    """
    return table(study).text_grid(_cell) + "\n" + "".join(f"{x}\n" for x in sentences(study))


@shared_doc
def format_markdown(study: DirectionsStudy) -> str:
    """Table and sentences as Markdown.

    {{directions_study}}

    Returns
    -------
    str
        A heading, the Markdown table and the sentences as a list.
    """
    return ("# Both directions of motion\n\n" + table(study).markdown_grid(_cell) + "\n"
            + "".join(f"- {x}\n" for x in sentences(study)))


@shared_doc
def table(study: DirectionsStudy) -> Table:
    """The table of :func:`rows` (labels ``header [unit]``; SI where no unit is given).

    {{directions_study}}

    Returns
    -------
    Table
        ``directions``, one row per controller.
    """
    return Table("directions", "Both directions: the extend-retract cycle and the load drop "
                 "while retracting", COLUMNS, tuple(tuple(r) for r in rows(study)))


@shared_doc
def document(study: DirectionsStudy, parameters: dict) -> Document:
    """The study as the output document of ``smehs-sym directions`` (JSON, CSV).

    {{directions_study}}
    parameters : dict
        The command's options.

    Returns
    -------
    Document
        One table (``directions``), the sentences as notes, the settings as data.
    """
    return Document("smehs-sym directions", parameters, (table(study),), sentences(study),
                    {"settings": {"solver": study.solver, "ads_gain": study.ads_gain,
                                  "ads_gain_unit": "Pa*s^2/m",
                                  "cycle": study.cycle_description,
                                  "drop": study.drop_description}})


FORMATTERS = {"text": format_text, "markdown": format_markdown}
"""The readable formats; JSON and CSV: :func:`document`."""


@shared_doc
def cycle_figure(study: DirectionsStudy) -> Figure:
    """Position, error, pressures and the roles of every controller over the cycle.

    {{directions_study}}

    Returns
    -------
    Figure
        Four panels over time (s): position mm and load kN, error mm, pressures MPa,
        the extending flag.
    """
    runs: Sequence = [(c.label, c.cycle.result) for c in study.outcomes
                      if c.cycle.result is not None]
    fig = Figure(figsize=(8, 9), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True)
    if runs:
        first = runs[0][1]
        axes[0].plot(first.time, first.signal("x_d") * 1e3, "k--", lw=1, label="x_d")
        axes[0].plot(first.time[:-1], first.load_force / 1e3, "0.6", lw=1,
                     label="f_L [kN]")
    for label, r in runs:
        axes[0].plot(r.time, r.signal("x_L") * 1e3, label=f"x_L, {label}")
        axes[1].plot(r.time, r.position_error * 1e3, label=label)
        line, = axes[2].plot(r.time, r.signal("p1") / 1e6, label=f"p1, {label}")
        axes[2].plot(r.time, r.signal("p2") / 1e6, "--", color=line.get_color(),
                     label=f"p2, {label}")
        axes[3].step(r.time[:-1], r.signal("extending"), where="post", label=label)
    labels = ("position [mm], load [kN]", "x_L - x_d [mm]", "pressure [MPa]",
              "extending roles [1]")
    for ax, lab in zip(axes, labels):
        ax.set_ylabel(lab)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title("Extend-retract cycle with load reversals, roles that follow the "
                      "motion", fontsize=9)
    return fig
