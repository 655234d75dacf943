"""The energy study (:mod:`smehs_sym.energy`) as tables and a figure.

:func:`pareto_table` (damping metrics and energy per cycle of every run, with the
Pareto-front flags), :func:`balance_table` (each run's energy balance), and
:func:`supply_table` (the supply models' parameters with units and sources);
:func:`pareto_figure` draws oscillation duration and overshoot against the input
energy per cycle. The sentences are
:func:`smehs_sym.presentation.energy_narrative.energy_conclusions`.
"""

from __future__ import annotations

from collections.abc import Sequence

from matplotlib.figure import Figure

from smehs_sym.energy.pareto import ParetoStudy
from smehs_sym.energy.supply import Supply, parameter_table
from smehs_sym.linear.ads_gain import KA_UNIT
from smehs_sym.plant.params import RigParameters
from smehs_sym.presentation.table import Column, Table


def pareto_table(study: ParetoStudy, supplies: Sequence[str] | None = None) -> Table:
    """One row per run: K_a, p2, damping metrics, energy per cycle per supply model.

    Parameters
    ----------
    study : ParetoStudy
        The study.
    supplies : sequence of str, optional
        Supply model names whose input energy and front flag get columns (default:
        every model of the study).

    Returns
    -------
    Table
        ``energy_pareto``: controller, scenario, p2 set-point (Pa), K_a (Pa·s²/m) and
        m_a (kg), oscillation duration (s), max overshoot (m), settled, energies per
        cycle (J), per supply the input energy and whether the run is on its front,
        the balance residual and the failure.
    """
    names = [n for n, _ in study.supplies] if supplies is None else list(supplies)
    cols = [Column("controller", "controller"), Column("scenario", "scenario"),
            Column("p2_set", "p2 set-point", "Pa"), Column("ka", "K_a", KA_UNIT),
            Column("added_mass", "m_a = K_a*A2", "kg"),
            Column("oscillation_duration", "oscillation duration", "s"),
            Column("max_overshoot", "max overshoot", "m"), Column("settled", "settled"),
            Column("supply_energy", "drawn at p_s per cycle", "J"),
            Column("throttling", "throttling per cycle", "J"),
            Column("meter_out_loss", "valve 2 edges per cycle", "J")]
    for n in names:
        key = n.replace("-", "_")
        cols += [Column(f"input_{key}", f"input {n} per cycle", "J"),
                 Column(f"front_{key}", f"on {n} front")]
    cols += [Column("relative_residual", "balance residual", "1"),
             Column("failure", "failure")]
    fronts = {(c, s, n): set(map(id, study.front(c, s, n)))
              for c in {p.controller for p in study.points}
              for s in {p.scenario for p in study.points} for n in names}
    rows = []
    for p in study.points:
        row: list[object] = [p.controller, p.scenario, p.p2_set, p.ads_gain, p.added_mass,
                             p.oscillation_duration, p.max_overshoot, p.settled,
                             p.supply_energy, p.throttling, p.meter_out_loss]
        for n in names:
            row += [p.inputs.get(n, float("nan")),
                    id(p) in fronts[(p.controller, p.scenario, n)]]
        row += [p.relative_residual, p.failure]
        rows.append(tuple(row))
    notes = (
        "per cycle: the whole run for the damping scenario (3 s), the mean over the "
        "cycles for the duty cycle",
        "oscillation duration and max overshoot: the worst over the scenario's load "
        f"steps, band +-{study.settling_band * 1e3:g} mm (smehs_sym/loop/metrics.py)",
        "front: not dominated in (input energy per cycle, oscillation duration) among "
        "the runs of its controller and scenario",
        *(f"{n}: {d}" for n, d in study.supplies if n in names),
        *(f"{k}: {d}" for k, d in study.scenarios.items()),
        f"solver {study.solver}",
    )
    return Table("energy_pareto", "Damping against energy per cycle, over K_a and the p2 "
                 "set-point", tuple(cols), tuple(rows), notes)


def balance_table(study: ParetoStudy) -> Table:
    """Each run's energy balance over the whole run (J).

    Parameters
    ----------
    study : ParetoStudy
        The study (failed runs, which have no account, are left out).

    Returns
    -------
    Table
        ``energy_balance``: supply, losses by kind, work, stored energy changes and
        the residual (J), the residual relative to the supply and the quadrature error
        estimate (1).
    """
    cols = (Column("controller", "controller"), Column("scenario", "scenario"),
            Column("p2_set", "p2 set-point", "Pa"), Column("added_mass", "m_a", "kg"),
            Column("supply", "supply (drawn at p_s)", "J"),
            Column("throttling", "throttling", "J"), Column("leakage", "leakage", "J"),
            Column("other_losses", "relief, anti-cav., friction, stops", "J"),
            Column("work", "work on the load", "J"),
            Column("kinetic", "kinetic change", "J"),
            Column("compression", "compression change", "J"),
            Column("residual", "residual", "J"),
            Column("relative_residual", "residual / supply", "1"),
            Column("integration_error", "quadrature error estimate", "1"))
    rows = []
    for p in study.points:
        t = p.total
        if t is None:
            continue
        rows.append((p.controller, p.scenario, p.p2_set, p.added_mass, t.supply,
                     t.throttling, t.leakage, t.losses - t.throttling - t.leakage, t.work,
                     t.kinetic_change, sum(t.compression_change), t.residual,
                     t.relative_residual, p.integration_error))
    notes = ("supply = losses + work + change of stored energy + residual; the stored "
             "energies from the recorded states (kinetic 1/2 m v^2; compression "
             "integral of (p - p0)*C*dp by composite Simpson between the samples), every "
             "other term the RK4 quadrature of the model's power terms",
             "quadrature error: largest change of a term relative to the supply energy "
             "with twice the RK4 substeps")
    return Table("energy_balance", "Energy balance of every run (whole run)", cols,
                 tuple(rows), notes)


def supply_table(supplies: Sequence[Supply], rig: RigParameters) -> Table:
    """The supply models' parameters with units and sources.

    Parameters
    ----------
    supplies : sequence of supply models
        The models to list.
    rig : RigParameters
        The rig (its p_s, and the default pump flow of a constant-pressure supply).

    Returns
    -------
    Table
        ``energy_supplies``: one row per model and parameter, with value, SI unit and
        source.
    """
    rows = [(s.name, name, value, unit, source) for s in supplies
            for name, value, unit, source in parameter_table(s, rig)]
    return Table("energy_supplies", "Supply models of the energy account",
                 (Column("supply", "supply"), Column("parameter", "parameter"),
                  Column("value", "value"), Column("unit", "unit"),
                  Column("source", "source")), tuple(rows),
                 (f"the runs are simulated with the supply at p_s = "
                  f"{rig.supply_pressure:g} Pa; a supply model re-prices what the valves "
                  "drew (docs/energy.md)",))


def pareto_figure(study: ParetoStudy) -> Figure:
    """Oscillation duration and overshoot against input energy per cycle.

    Rows: scenarios. Columns: duration vs load-sensing input, overshoot vs load-sensing
    input, duration vs constant-pressure input. One line per controller and p2
    set-point through the K_a grid, labelled by m_a (kg) at each point.

    Parameters
    ----------
    study : ParetoStudy
        The study (failed runs left out; a run that does not settle is marked x).

    Returns
    -------
    Figure
        One row of three panels per scenario; energies in kJ per cycle, durations in s,
        overshoots in mm.
    """
    scenarios = list(dict.fromkeys(p.scenario for p in study.points))
    supplies = [n for n, _ in study.supplies]
    ls = "load-sensing" if "load-sensing" in supplies else supplies[0]
    cp = "constant" if "constant" in supplies else supplies[-1]
    panels = [(ls, "oscillation_duration", 1.0, "oscillation duration [s]"),
              (ls, "max_overshoot", 1e3, "max overshoot [mm]"),
              (cp, "oscillation_duration", 1.0, "oscillation duration [s]")]
    fig = Figure(figsize=(11, 3.6 * len(scenarios)), layout="constrained")
    axes = fig.subplots(len(scenarios), len(panels), squeeze=False)
    for row, scenario in zip(axes, scenarios):
        for ax, (supply, metric, scale, label) in zip(row, panels):
            groups = dict.fromkeys((p.controller, p.p2_set)
                                   for p in study.select(scenario=scenario))
            for controller, p2 in groups:
                pts = [p for p in study.select(controller, scenario, p2) if not p.failure]
                if not pts:
                    continue
                x = [p.inputs[supply] / 1e3 for p in pts]
                y = [getattr(p, metric) * scale for p in pts]
                line, = ax.plot(x, y, "o-", ms=4, label=f"{controller}, p2 {p2 / 1e5:g} bar")
                for p, xi, yi in zip(pts, x, y):
                    ax.annotate(f"{p.added_mass:g}", (xi, yi), fontsize=6,
                                xytext=(3, 3), textcoords="offset points",
                                color=line.get_color())
                    if not p.settled and metric == "oscillation_duration":
                        ax.plot(xi, yi, "x", color="k", ms=6)
            ax.set_xlabel(f"{supply} input per cycle [kJ]")
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
            ax.set_title(f"{scenario}", fontsize=9)
            ax.legend(fontsize=6, loc="best")
    return fig
