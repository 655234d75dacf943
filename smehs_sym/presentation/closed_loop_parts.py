"""The report's closed-loop parts: the paper's experiments (with their Monte-Carlo), both
directions of motion, the energy cost of damping, and which rig gives the paper's
numbers. Each ``part_*`` computes its blocks from the studies of :mod:`smehs_sym.paper`
and :mod:`smehs_sym.energy`."""

from __future__ import annotations

from smehs_sym.energy.pareto import DEFAULT_CONTROLLERS, pareto_study
from smehs_sym.energy.supply import DEFAULT_SUPPLIES
from smehs_sym.paper import monte_carlo as mc
from smehs_sym.paper import sensitivity as sens
from smehs_sym.paper.controllers import CONTROLLERS
from smehs_sym.paper.directions_study import run_directions_study
from smehs_sym.paper.experiments import run_paper_experiments
from smehs_sym.paper.robust_tuning import DEFAULT_TUNE_DRAWS
from smehs_sym.paper.scenarios import tracking_scenario
from smehs_sym.paper.tuned_gains import tuned_parameters
from smehs_sym.plant.operating_point import OperatingPoint
from smehs_sym.presentation import (
    directions,
    energy_narrative,
    experiment_narrative,
    experiments,
    findings,
)
from smehs_sym.presentation import energy as energy_report
from smehs_sym.presentation import monte_carlo as mc_report
from smehs_sym.presentation import sensitivity as sens_report
from smehs_sym.presentation.document import (
    Block,
    FigureBlock,
    Finding,
    Text,
)
from smehs_sym.presentation.parameter_docs import shared_doc
from smehs_sym.presentation.report_settings import (
    FAST_DIRECTIONS,
    FAST_ENERGY_MASSES,
    FAST_MC_RUNS,
    FAST_SENSITIVITY,
    FAST_TRACKING,
    Progress,
    ReportSettings,
)
from smehs_sym.presentation.table import Table


@shared_doc
def part_experiments(settings: ReportSettings, op: OperatingPoint,
                     progress: Progress) -> list[Block]:
    """The paper's two experiments for every controller against its numbers
    (smehs_sym.paper.experiments).

    ``settings.mc_runs`` adds the Monte-Carlo study.

    Parameters
    ----------
    {{report_settings}}
    op : OperatingPoint
        Not used (the experiments are run from ``settings.rig``).
    progress : callable
        Told the tuning, the experiments and the Monte-Carlo study (one line each).

    Returns
    -------
    list of Block
        Text, the comparison, controllers (and mismatch) tables, findings, the generated
        explanations, the time-history figures and the Monte-Carlo blocks (if
        ``settings.mc_runs`` > 0).
    """
    if settings.fast:
        data = run_paper_experiments(settings.rig, solver="rk4", compiled=True,
                                     tune_budget=0, mismatch=False,
                                     tracking=tracking_scenario(duration=FAST_TRACKING))
    else:
        progress("experiments: tuning every controller, then both experiments and the "
                 "mismatch rows")
        data = run_paper_experiments(settings.rig, solver="cvodes", compiled=True)
    s = data.settings
    figures = experiments.experiment_figures(data)
    captions = {
        "experiment_tracking": "Section 5.2 tracking experiment: every controller, 50 kN, "
                               "meter-out valve fully open.",
        "experiment_damping": "Section 5.3 damping experiment, BSTDNDO: load 50 kN -> 0 "
                              "at t = 1 s, p2 set to 25 bar, without and with ADS; dotted: "
                              "the plant alone with both valves frozen at the drop.",
        "experiment_damping_drop": "The same drop zoomed (20 ms before to 150 ms after the "
                                   "step): first swing, pressures and the valve commands "
                                   "sample by sample; dotted: the plant alone.",
        "experiment_damping_controllers": "Section 5.3 with ADS: every controller.",
    }
    blocks: list[Block] = [
        Text(f"Simulated on the model (solver {s.solver}, Ts = {s.sample_time:g} s, "
             f"K_a = {s.ads_gain:.4g} Pa*s^2/m, i.e. m_a = "
             f"{s.ads_gain * s.nominal.annulus_area:.4g} kg; tuner budget "
             f"{s.tune_budget} evaluations per controller). {s.tracking_description}. "
             f"{s.damping_description}. Every 'ours' number is computed; the paper's are "
             "shown for comparison only."),
        Table("paper_comparison", "The paper's results and ours", tuple(experiments.COLUMNS),
              tuple(tuple(experiments.row_values(r)) for r in data.rows)),
        Table("controllers", "The controllers side by side (same rig, same scenarios)",
              experiments.CONTROLLER_COLUMNS,
              tuple(tuple(r) for r in experiments.controller_rows(data))),
    ]
    if data.mismatch:
        blocks.append(Table("mismatch", "Plant/model mismatch: the tuned controllers on a "
                            "rig that differs from their model", experiments.MISMATCH_COLUMNS,
                            tuple(tuple(r) for r in experiments.mismatch_rows(data))))
    for topic, sentence, fig in (
            ("load drop", findings.load_drop_finding(data), "experiment_damping"),
            ("tracking", findings.tracking_finding(data), "experiment_tracking")):
        if sentence:
            blocks.append(Finding(topic, sentence, fig))
    blocks += [Text(e) for e in experiment_narrative.explain(data)]
    for name, (title, runs, step_time, alone, window) in figures.items():
        blocks.append(FigureBlock(name, captions[name], experiments.time_history_figure(
            title, runs, step_time, alone=alone, window=window)))
    if settings.mc_runs > 0:
        blocks += _monte_carlo_blocks(settings, data, progress)
    return blocks


@shared_doc
def part_directions(settings: ReportSettings, op: OperatingPoint,
                    progress: Progress) -> list[Block]:
    """Both directions of motion (smehs_sym.paper.directions_study).

    Parameters
    ----------
    {{report_settings}}
    op : OperatingPoint
        Not used (the study has its own operating points).
    progress : callable
        Not used.

    Returns
    -------
    list of Block
        Text, the directions table, its sentences and the cycle figure.
    """
    names = FAST_DIRECTIONS if settings.fast else tuple(CONTROLLERS)
    study = run_directions_study(settings.rig, controllers=names)
    return [
        Text("Retracting, the roles swap (the paper's Fig. 3): the rod side meters in, the "
             "cap side meters out and its pressure force damps. Every controller with "
             "directions='both' (the roles follow the demanded motion, with hysteresis) "
             "through an extend-retract cycle with load reversals and through the "
             "section 5.3 load drop while retracting (smehs-sym directions)."),
        Table("directions", "Both directions: role switches in the cycle, and the load "
              "drop while retracting next to the plant alone", directions.COLUMNS,
              tuple(tuple(r) for r in directions.rows(study))),
        *(Text(s) for s in directions.sentences(study)),
        FigureBlock("directions_cycle", "The extend-retract cycle with load reversals: "
                    "position, error, pressures and the roles of every controller.",
                    directions.cycle_figure(study)),
    ]


ENERGY_ADDED_MASSES = (0.0, 50.0, 100.0, 200.0)
"""K_a grid of the report's energy study, as added masses m_a = K_a*A2, kg (coarse)."""
ENERGY_P2_SETS = (2.5e6, 4.0e6)
"""p2 set-points of the report's energy study, Pa (the paper's 25 bar, and 40 bar)."""


@shared_doc
def part_energy(settings: ReportSettings, op: OperatingPoint,
                progress: Progress) -> list[Block]:
    """The energy cost of ADS: balances, supply models, Pareto over K_a and p2
    (smehs_sym.energy).

    The energy study starts from ``op``.

    {{report_part}}

    Returns
    -------
    list of Block
        The headline finding, text, the Pareto table and figure, the conclusions, the
        balance and supply tables.
    """
    rig = settings.rig
    if settings.fast:
        study = pareto_study({"BSTDNDO": DEFAULT_CONTROLLERS["BSTDNDO"]},
                             [m / rig.annulus_area for m in FAST_ENERGY_MASSES], (op.p2,),
                             ("damping",), rig=rig, error_estimate=False)
    else:
        progress(f"energy: {len(DEFAULT_CONTROLLERS) * 2 * len(ENERGY_P2_SETS)} x "
                 f"{len(ENERGY_ADDED_MASSES)} runs (compiled RK4) and their accounts")
        study = pareto_study(DEFAULT_CONTROLLERS,
                             [m / rig.annulus_area for m in ENERGY_ADDED_MASSES],
                             ENERGY_P2_SETS, rig=rig)
    headline = findings.energy_finding(study)
    return [
        *([Finding("energy", headline, "energy_pareto")] if headline else []),
        Text("Every run's power terms come from the model's own flows and pressures "
             "(plant().power: q*dp of each metering edge, leakage, relief, rod power, "
             "compression-energy rate) and are integrated along the simulator's RK4 "
             "between the samples (smehs_sym.energy.account; docs/energy.md). The supply "
             "models re-price what the valves drew at p_s: a fixed pump with relief "
             "(constant input) and a load-sensing pump (highest fed chamber + margin). "
             "Controllers with their default gains (untuned), p2 regulated by valve 2, "
             f"solver {study.solver}."),
        energy_report.pareto_table(study),
        FigureBlock("energy_pareto", "Oscillation duration and max overshoot against the "
                    "input energy per cycle, over K_a (labels: m_a in kg) and p2; x marks a "
                    "run that does not settle within its window (a lower bound).",
                    energy_report.pareto_figure(study)),
        Text("Conclusion (generated from the numbers above):"),
        *(Text("- " + c) for c in energy_narrative.energy_conclusions(study)),
        energy_report.balance_table(study),
        energy_report.supply_table(DEFAULT_SUPPLIES, rig),
    ]


def _monte_carlo_blocks(settings: ReportSettings, data, progress: Progress) -> list[Block]:
    """The same controllers (same gains) on uncertain rigs with the rig effects on."""
    runs = min(settings.mc_runs, FAST_MC_RUNS) if settings.fast else settings.mc_runs
    mc_settings = mc.MonteCarloSettings(
        runs=runs, nominal=settings.rig, controllers=data.settings.controllers,
        ads_gain=data.settings.ads_gain, compiled=not settings.fast,
        tracking=tracking_scenario(duration=FAST_TRACKING) if settings.fast else None)
    workers = 1 if settings.fast else settings.workers
    progress(f"experiments: Monte-Carlo, {runs} rigs x {len(mc_settings.controllers)} "
             f"controllers x 3 runs on {workers} worker(s)")
    budget = data.settings.tune_budget
    realistic = budget > 0 and not settings.fast
    if realistic:
        progress(f"experiments: tuning every controller on the realistic rig for the "
                 f"Monte-Carlo ({budget} evaluations each)")
        parameters = tuned_parameters(mc_settings, budget, "realistic")
    else:
        parameters = mc.parameters_from_experiments(data)
    study = mc.run_monte_carlo(
        mc_settings, workers=workers, parameters=parameters,
        tuning=(f"--tune-on realistic: the nominal and {DEFAULT_TUNE_DRAWS - 1} drawn "
                f"rig(s) with the rig effects, {budget} evaluations each"
                if realistic else ""))
    nominal = {r.metric: (r.ours_proposed, r.ours_baseline) for r in data.rows}
    headline = findings.monte_carlo_finding(study, nominal)
    return [
        *([Finding("Monte-Carlo", headline)] if headline else []),
        Text("Monte-Carlo (smehs_sym.paper.monte_carlo): the controllers above on "
             f"{runs} rigs drawn from the documented ranges, with sensor noise and lag, "
             "valve threshold and hysteresis and a 10 ms load release "
             "(smehs_sym.loop.rig_effects); reproduce with smehs-sym report --mc-runs N, "
             "or smehs-sym montecarlo --runs N --workers 2"
             + (f" --tune-budget {budget} --tune-on realistic. Their gains are tuned "
                "again for this study, on the realistic rig (the nominal rig and "
                f"{DEFAULT_TUNE_DRAWS - 1} drawn rigs with these effects), not the "
                "perfect-rig gains of the experiments above: docs/rig_effects.md "
                "compares both on the same rigs."
                if realistic else
                (f" --tune-budget {budget} --tune-on {data.settings.tune_on}"
                 if budget else "") + ", with the experiments' gains. Gains tuned on "
                "the perfect rig need not survive the realistic one: the tail command "
                "swing rows show how far each loop is from the verdict's limit.")),
        *(Text(line) for line in mc_report.setting_lines(study)),
        *mc_report.tables(study, nominal),
        *(Text(line) for line in mc_report.failure_lines(study)),
    ]


@shared_doc
def part_sensitivity(settings: ReportSettings, op: OperatingPoint,
                     progress: Progress) -> list[Block]:
    """Which rig gives the paper's numbers: the drop versus beta_e and dead volume.

    Parameters
    ----------
    {{report_settings}}
    op : OperatingPoint
        Not used: only the rig and ``fast`` matter here.
    progress : callable
        Not used.

    Returns
    -------
    list of Block
        Text, the sensitivity tables, the grid figure and its sentences.
    """
    if settings.fast:
        s = sens.rig_sensitivity(settings.rig, **FAST_SENSITIVITY, compiled=False)
    else:
        s = sens.rig_sensitivity(settings.rig)
    return [
        Text("The 50 kN -> 0 drop of section 5.3 on rigs with other bulk modulus and dead "
             "volumes (both chambers), BSTDNDO designed on each rig (its model matches "
             "the plant, default gains), load step unless a ramp is given; 'plant alone' "
             "is the same drop with both valves frozen at their commands before it "
             "(smehs_sym.paper.sensitivity). A number within +-20 % of the paper's "
             "counts as matching."),
        *sens_report.tables(s),
        FigureBlock("sensitivity_grid", "First swing of the plant alone and BSTDNDO's "
                    "overshoot without ADS versus bulk modulus and dead volume; white: the "
                    "paper's 15.2 mm.", sens_report.figure(s)),
        *(Text(x) for x in sens_report.sentences(s)),
    ]
