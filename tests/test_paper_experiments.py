"""The paper's experiments with the real controllers: solver agreement, robustness to
plant/model mismatch, computed (not typed) tables next to the plant alone, verdicts of
unstable runs, the CLI, bad input."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from smehs_sym.cli import experiments as experiments_cli
from smehs_sym.cli.common import run_cli
from smehs_sym.controllers.bstdndo import bstdndo_controller
from smehs_sym.loop.metrics import load_step_metrics, relative_change, tracking_metrics
from smehs_sym.loop.simulate import compare_trajectories, simulate
from smehs_sym.paper.constants import PAPER_RESULTS, default_ads_gain
from smehs_sym.paper.experiments import run_paper_experiments
from smehs_sym.paper.scenarios import damping_scenario, tracking_scenario
from smehs_sym.plant.params import PAPER_RIG
from smehs_sym.presentation import experiments as report_experiments
from smehs_sym.presentation.experiment_narrative import explain
from smehs_sym.presentation.output import table_records

pytestmark = pytest.mark.slow  # simulates and tunes the paper's experiments

ROOT = Path(__file__).resolve().parent.parent

STABLE_ERROR_BOUND = 10e-3
"""A loop counts as holding the reference if it never strays more than 10 mm from x_d
(4x the paper's 2.35 mm; an unstable loop grows into a limit cycle against the valve or
stroke limits, tens of mm)."""
REST_ERROR_BOUND = 0.5e-3
"""... and as stable if, once x_d stops, it comes to rest: within 0.5 mm over the last
0.5 s of a 1 s hold (a growing or sustained oscillation does not)."""


@pytest.fixture(scope="module")
def tracking_bstdndo():
    return bstdndo_controller(PAPER_RIG, meter_out="full_open")


@pytest.fixture(scope="module")
def damping_bstdndo_ads():
    return bstdndo_controller(PAPER_RIG, meter_out="regulate",
                              ads_gain=default_ads_gain(PAPER_RIG))


@pytest.mark.parametrize("which", ["tracking", "damping"])
def test_cvodes_idas_and_fixed_step_agree(which, tracking_bstdndo, damping_bstdndo_ads):
    c, sc = ((tracking_bstdndo, tracking_scenario()) if which == "tracking"
             else (damping_bstdndo_ads, damping_scenario()))
    cv = simulate(c, sc, solver="cvodes")
    ida = simulate(c, sc, solver="idas")
    rk = simulate(c, sc, solver="rk4", compiled=True)  # default 16 substeps, as the tuner
    # Relative, on scaled states (x/0.1 m, p/1e7 Pa, spools/1, spool rates/100 1/s).
    assert compare_trajectories(cv, ida) < 1e-4
    assert compare_trajectories(cv, rk) < 1e-3
    # The metrics the paper reports agree to well below their own size.
    assert np.max(np.abs(cv.position_error - ida.position_error)) < 1e-5  # m
    assert np.max(np.abs(cv.position_error - rk.position_error)) < 1e-4  # m


ROBUSTNESS_CASES = {
    "beta-20%": dict(bulk_modulus=0.8), "beta+20%": dict(bulk_modulus=1.2),
    "Kv-20%": dict(meter_in_rated_flow=0.8, meter_out_rated_flow=0.8),
    "Kv+20%": dict(meter_in_rated_flow=1.2, meter_out_rated_flow=1.2),
    "b-50%": dict(viscous_friction=0.5), "b+50%": dict(viscous_friction=1.5),
    "m-10%": dict(moving_mass=0.9), "m+10%": dict(moving_mass=1.1),
    "all-low": dict(bulk_modulus=0.8, meter_in_rated_flow=0.8, meter_out_rated_flow=0.8,
                    viscous_friction=0.5, moving_mass=1.1),
    "all-high": dict(bulk_modulus=1.2, meter_in_rated_flow=1.2, meter_out_rated_flow=1.2,
                     viscous_friction=1.5, moving_mass=0.9),
}


@pytest.mark.parametrize("case", list(ROBUSTNESS_CASES), ids=list(ROBUSTNESS_CASES))
def test_tracking_loop_is_robust_to_plant_model_mismatch(case, tracking_bstdndo):
    """Controller on the nominal rig, plant with β_e, K_v ±20 %, b ±50 %, m ±10 %."""
    factors = ROBUSTNESS_CASES[case]
    rig = PAPER_RIG.replace(
        **{k: getattr(PAPER_RIG, k) * f for k, f in factors.items()})
    res = simulate(tracking_bstdndo, tracking_scenario(hold=1.0), rig,
                   solver="rk4", compiled=True)
    assert res.complete
    err = np.abs(res.position_error)
    assert err.max() < STABLE_ERROR_BOUND, f"max error {err.max() * 1e3:.2f} mm"
    rest = err[res.time >= res.time[-1] - 0.5].max()
    assert rest < REST_ERROR_BOUND, f"not at rest after the hold: {rest * 1e3:.2f} mm"
    assert np.all(res.signal("p1") < PAPER_RIG.relief_pressure + 1e6)


@pytest.fixture(scope="module")
def fast_experiments():
    """Both experiments for the three controllers in compiled RK4, default gains."""
    return run_paper_experiments(PAPER_RIG, solver="rk4", compiled=True, tune_budget=0,
                                 mismatch=False)


def test_comparison_table_is_computed_from_the_runs(fast_experiments):
    data = fast_experiments
    assert [c.name for c in data.controllers] == ["bstdndo", "smc", "cascade"]
    rows = {r.metric: r for r in data.rows}
    b, s = data.outcome("bstdndo"), data.outcome("smc")
    tb = tracking_metrics(b.tracking.run.result).max_abs_error * 1e3
    ts = tracking_metrics(s.tracking.run.result).max_abs_error * 1e3
    assert rows["max tracking error"].ours_proposed == pytest.approx(tb, rel=1e-12)
    assert rows["max tracking error"].ours_baseline == pytest.approx(ts, rel=1e-12)
    assert rows["max tracking error"].ours_change_percent == pytest.approx(
        relative_change(tb, ts), rel=1e-12)
    on = load_step_metrics(b.with_ads.run.result, 1.0)
    off = load_step_metrics(b.without_ads.run.result, 1.0)
    assert rows["oscillation duration"].ours_proposed == on.oscillation_duration
    assert rows["oscillation duration"].ours_baseline == off.oscillation_duration
    assert rows["max overshoot"].ours_proposed == pytest.approx(on.max_overshoot * 1e3)
    assert rows["max overshoot"].ours_baseline == pytest.approx(off.max_overshoot * 1e3)
    for p in PAPER_RESULTS:
        assert rows[p.metric].paper_proposed == p.proposed
        assert rows[p.metric].paper_baseline == p.baseline
    # The ADS run differs from the one without (the switch reaches the loop).
    assert compare_trajectories(b.with_ads.run.result, b.without_ads.run.result) > 1e-6


def test_every_overshoot_is_shown_next_to_the_plant_alone(fast_experiments):
    # Second route for the plant-alone first swing: the 50 kN released into the two
    # chambers' hydraulic stiffness K = beta (A1^2/V1 + A2^2/V2) swings the mass to about
    # twice the static deflection, 2 F / K (the cap side then cavitates, which the
    # linear estimate ignores: within 25 %).
    a1, a2 = np.pi / 4 * 0.063**2, np.pi / 4 * (0.063**2 - 0.036**2)
    for c in fast_experiments.controllers:
        for o in (c.without_ads, c.with_ads):
            assert o.run.status == "ok" and o.plant_alone is not None
            x = o.run.result.signal("x_L")[1000]
            v1, v2 = 2e-4 + a1 * x, 2e-4 + a2 * (0.28 - x)
            stiffness = 700e6 * (a1**2 / v1 + a2**2 / v2)
            assert o.plant_alone.first_swing == pytest.approx(2 * 50e3 / stiffness, rel=0.25)
            assert o.overshoot_ratio == pytest.approx(
                o.metrics.max_overshoot / o.plant_alone.first_swing, rel=1e-12)
    # The design targets of the default BSTDNDO (issue 10): overshoot <= 1.6 x the plant
    # alone, within +-1 mm after <= 0.25 s, with and without ADS (measured 1.46 x, 0.10 s).
    b = fast_experiments.outcome("bstdndo")
    for o in (b.without_ads, b.with_ads):
        assert o.overshoot_ratio <= 1.6
        assert o.metrics.settled and o.metrics.oscillation_duration <= 0.25


def test_a_loop_that_does_not_hold_is_reported_as_such_not_as_a_number(fast_experiments):
    # An unstable gain set (the paper's literal structure with fast α-TDs and spool loops)
    # limit-cycles: its verdict says so, and the tables and sentences show the status.
    import dataclasses

    from smehs_sym.controllers.bstdndo import BstdndoGains
    from smehs_sym.controllers.presets import paper_literal_bstdndo
    from smehs_sym.loop.oscillation import loop_verdict
    from smehs_sym.paper.experiments import RunOutcome, TrackingOutcome

    unstable = paper_literal_bstdndo(meter_out="full_open", gains=BstdndoGains(
        virtual_control_td_speed=150.0, k4=50.0, k5=50.0))
    run = simulate(unstable, tracking_scenario(), solver="rk4", compiled=True)
    verdict = loop_verdict(run)
    assert not verdict.stable and "oscillating" in verdict.reason
    data = fast_experiments
    bad = dataclasses.replace(
        data.controllers[1], tracking=TrackingOutcome(RunOutcome(run, verdict), None))
    broken = dataclasses.replace(data, controllers=(data.controllers[0], bad,
                                                    data.controllers[2]))
    rows = report_experiments.controller_rows(broken)
    assert rows[1][1] == "unstable"
    assert any(s.startswith("SMC, tracking: unstable, not a number")
               for s in explain(broken))


def test_table_follows_the_plant_not_a_typed_number(fast_experiments):
    softer = run_paper_experiments(PAPER_RIG.replace(bulk_modulus=0.8 * 700e6),
                                   controllers=("bstdndo", "smc"), solver="rk4",
                                   compiled=True, tune_budget=0, mismatch=False)
    a = {r.metric: r.ours_proposed for r in fast_experiments.rows}
    b = {r.metric: r.ours_proposed for r in softer.rows}
    assert a["max tracking error"] != b["max tracking error"]
    assert a["max overshoot"] != b["max overshoot"]


def test_formats_and_plots(fast_experiments, tmp_path):
    data = fast_experiments
    text = report_experiments.format_text(data)
    assert "max tracking error" in text and "2.35 / 3.62 / -35.0 %" in text
    assert "tuner criterion: none (untuned)" in text  # tune_budget = 0 here
    assert "The controllers side by side" in text and "cascade" in text
    csv_text = report_experiments.format_csv(data)
    lines = csv_text.strip().splitlines()
    assert lines[0].startswith("controller,tracking_max_error [mm]") and len(lines) == 4
    doc = report_experiments.document(data, {}).as_json()
    assert table_records(doc["tables"][0])[0]["metric"] == "max tracking error"
    assert doc["notes"] == list(explain(data))
    detail = doc["data"]
    assert detail["settings"]["solver"] == "rk4"
    assert [c["name"] for c in detail["controllers"]] == ["bstdndo", "smc", "cascade"]
    assert detail["controllers"][0]["with_ads"]["plant_alone_first_swing_m"] > 0.004
    markdown = report_experiments.format_markdown(data)
    assert markdown.startswith("# Paper experiments") and "| controller |" in markdown
    paths = report_experiments.write_plots(data, tmp_path / "plots")
    assert len(paths) == 4  # tracking, the drop, the drop zoomed, every controller
    title, runs, step, alone, window = report_experiments.experiment_figures(
        data)["experiment_damping_drop"]
    fig = report_experiments.time_history_figure(title, runs, step, alone=alone,
                                                 window=window)
    error_axis = fig.axes[1]
    assert error_axis.get_xlim() == pytest.approx(window)
    swing = max(float(abs(r.position_error).max()) for _, r in runs) * 1e3
    low, high = error_axis.get_ylim()  # scaled to the window's data, not the run's
    assert high == pytest.approx(swing, rel=0.1) and low > -0.5 * swing
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(q.name for q in (tmp_path / "plots").iterdir()) == sorted(
        p.name for p in paths)  # no temp files left behind


def test_explanation_is_generated_from_the_numbers(fast_experiments):
    data = fast_experiments
    text = explain(data)
    rows = {r.metric: r for r in data.rows}
    assert f"{rows['max tracking error'].ours_proposed:.3g}" in text[0]
    assert any("reference signals" in s for s in text)
    best = min(data.controllers, key=lambda c: c.tracking.metrics.max_abs_error)
    tracking = next(s for s in text if s.startswith("Tracking (§5.2)"))
    assert f"{best.label} follows the reference best" in tracking
    assert f"{best.tracking.metrics.max_abs_error * 1e3:.3g} mm" in tracking
    for c in data.controllers:
        line = next(s for s in text if s.startswith(f"{c.label}:"))
        assert f"{c.with_ads.metrics.max_overshoot * 1e3:.3g} mm" in line
        assert f"{c.with_ads.overshoot_ratio:.2f} x the plant alone" in line
    # BSTDNDO's promise (the design's linear error dynamics) beside the rig, generated
    b = data.outcome("bstdndo")
    assert b.design is not None and data.outcome("smc").design is None
    assert b.design.load_change == -50e3
    design = next(s for s in text if s.startswith("As designed"))
    assert f"{b.design.peak * 1e3:.3g} mm" in design
    ratio = b.without_ads.metrics.max_overshoot / b.design.peak
    assert f"{ratio:.2f} x the promise" in design
    rows = report_experiments.controller_rows(data)
    column = report_experiments.CONTROLLER_COLUMNS.index(
        "as designed (linear error dynamics) [mm]")
    assert rows[0][column] == pytest.approx(b.design.peak * 1e3) and rows[1][column] == ""


def test_mismatch_rows_are_computed_and_the_loops_hold():
    data = run_paper_experiments(PAPER_RIG, controllers=("bstdndo", "cascade"),
                                 solver="rk4", compiled=True, tune_budget=0)
    cases = {(m.case, m.controller) for m in data.mismatch}
    assert len(cases) == 8 and {c for c, _ in cases} == {
        "K_v -20 %", "beta_e -30 %", "Coulomb 300 N", "m +10 %"}
    for m in data.mismatch:
        assert m.tracking.run.status == "ok", (m.case, m.controller, m.tracking.run.reason)
        assert m.with_ads.run.status == "ok", (m.case, m.controller, m.with_ads.run.reason)
        assert m.tracking.run.result is None  # trajectories of the mismatch runs not kept
    table = report_experiments.mismatch_rows(data)
    assert len(table) == 8 and all(row[-1] == "ok" for row in table)


def test_cli_with_tuning_gives_every_controller_the_same_budget(capsys):
    from smehs_sym.paper.controllers import CONTROLLERS

    code = experiments_cli.main(["--solver", "rk4", "--compiled", "--tune-budget", "3",
                                 "--no-mismatch", "--format", "json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    explanation, doc = out["notes"], out["data"]
    assert [t["controller"] for t in doc["tuning"]] == ["bstdndo", "smc", "cascade"]
    assert [len(t["evaluations"]) for t in doc["tuning"]] == [3, 3, 3]
    for t in doc["tuning"]:  # every gain its design exposes to the experiment
        assert tuple(t["gains"]) == CONTROLLERS[t["controller"]].free_gains
    criterion = doc["settings"]["tune_criterion"]
    assert criterion["max_spectral_radius"] == 0.998 and criterion["hold_s"] == 1.0
    sentence = next(s for s in explanation if s.startswith("Tuning criterion"))
    assert "the same for every controller" in sentence and "|lambda| < 0.998" in sentence
    for t in doc["tuning"]:
        objectives = [e["objective_m"] for e in t["evaluations"]
                      if isinstance(e["objective_m"], float)]
        assert t["best_objective_m"] == min(objectives)
        best = next(e for e in t["evaluations"] if e["gains"] == t["best"])
        assert t["found_admissible"] and best["rejected_by"] == []
        assert best["spectral_radius"] < 0.998
        rejected = sum(bool(e["rejected_by"]) for e in t["evaluations"])
        assert t["rejections"]["rejected"] == rejected
        assert f"{t['controller']} {rejected} of 3 rejected" in sentence


def test_cli_bad_input_is_one_clear_line(capsys, tmp_path):
    for argv, needles in (
            (["--ka", "-1"], ("ads_gain", "-1")),
            (["--ts", "0.05"], ("0.05", "too long")),
            (["--controllers", "bstdndo,pid"], ("--controllers", "pid")),
            (["--plant-params", str(tmp_path / "none.toml")], ("none.toml",)),
            (["--plot", "/proc/nope/x"], ("--plot",))):
        assert run_cli(experiments_cli.main, argv) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") or "error:" in err.splitlines()[-1]
        for needle in needles:
            assert needle in err, (argv, err)


def test_plant_params_simulate_another_rig_than_the_controllers_model(tmp_path, capsys):
    (tmp_path / "soft.toml").write_text("[rig]\nbulk_modulus = 5e8\n", encoding="utf-8")
    code = experiments_cli.main(["--controllers", "cascade", "--solver", "rk4",
                                 "--compiled", "--tune-budget", "0", "--no-mismatch",
                                 "--plant-params", str(tmp_path / "soft.toml"),
                                 "--format", "json"])
    assert code == 0
    soft = json.loads(capsys.readouterr().out)["data"]["controllers"][0]
    code = experiments_cli.main(["--controllers", "cascade", "--solver", "rk4",
                                 "--compiled", "--tune-budget", "0", "--no-mismatch",
                                 "--format", "json"])
    nominal = json.loads(capsys.readouterr().out)["data"]["controllers"][0]
    assert (soft["with_ads"]["plant_alone_first_swing_m"]
            > nominal["with_ads"]["plant_alone_first_swing_m"])  # a softer oil swings more


def test_default_ads_gain_is_an_added_mass_equal_to_the_moving_mass():
    assert default_ads_gain(PAPER_RIG) * PAPER_RIG.annulus_area == pytest.approx(100.0)
    assert math.isclose(default_ads_gain(PAPER_RIG), 4.764e4, rel_tol=1e-3)


@pytest.mark.slow
def test_default_tuning_budget_picks_admissible_gains_for_every_controller():
    from smehs_sym.paper.experiments import DEFAULT_TUNE_BUDGET

    data = run_paper_experiments(PAPER_RIG, solver="rk4", compiled=True, mismatch=False)
    for t in data.tuning:
        assert len(t.evaluations) == DEFAULT_TUNE_BUDGET and t.found_admissible
        best = next(e for e in t.evaluations if e.gains == t.best_gains)
        assert best.admissible and best.spectral_radius < 0.998
        assert t.best_objective <= t.initial_objective
