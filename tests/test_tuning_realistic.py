"""Tuning on the realistic rig (issue 12): command activity, the realistic evaluation
(limit cycles rejected, common random numbers), the paper-level draws and the options."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from smehs_sym.cli import run
from smehs_sym.loop.rig_effects import RigEffects
from smehs_sym.loop.simulate import SimulationResult
from smehs_sym.loop.tuning import (
    DEFAULT_CRITERION,
    REALISTIC_REJECTION_KINDS,
    RealisticRig,
    TuningDraw,
    command_activity,
    evaluate_gain_set,
    evaluate_on_realistic_rig,
    with_gains,
)
from smehs_sym.paper.controllers import CONTROLLERS
from smehs_sym.paper.scenarios import damping_scenario, tracking_scenario
from smehs_sym.plant.params import PAPER_RIG

PERFECT_RIG_TUNED = {"k1": 220.0, "k2": 140.0, "k3": 460.0, "eta_i2": 4000.0,
                     "eta_i3": 1200.0, "eta_o1": 1200.0}
"""BSTDNDO's gains tuned on the perfect rig (docs/rig_effects.md, ``--tune-budget 24``)."""


def _with_commands(u1: np.ndarray, u2: np.ndarray, ts: float = 1e-3) -> SimulationResult:
    n = u1.size
    t = np.arange(n + 1) * ts
    return SimulationResult(
        time=t, states=np.zeros((n + 1, 8)), commands=np.column_stack([u1, u2]),
        references=np.zeros((n + 1, 1)), load_force=np.zeros(n),
        controller_states=np.zeros((n + 1, 0)), diagnostics=np.zeros((n, 0)),
        state_names=("x_L", "v_L", "p1", "p2", "x_v1", "v_v1", "x_v2", "v_v2"),
        reference_names=("x_d",), controller_state_names=(), diagnostic_names=(),
        controller_name="hand", scenario_name="hand", solver="none", sample_time=ts,
        rig=PAPER_RIG, controller_parameters=np.zeros(0))


def test_command_activity_is_the_total_variation_per_second():
    # u1 a triangle of amplitude 0.5 at 10 Hz: 4 x 0.5 per period = 20 1/s; u2 held.
    ts = 1e-3
    t = np.arange(2000) * ts
    phase = (t * 10.0) % 1.0
    u1 = 0.5 * (2 * np.abs(2 * phase - 1) - 1)
    u2 = np.full(t.size, -1.0)
    result = _with_commands(u1, u2)
    brute = sum(abs(u1[k + 1] - u1[k]) for k in range(t.size - 1)) / (t[-1] - t[0])
    assert command_activity(result) == pytest.approx(brute, rel=1e-12)
    assert command_activity(result) == pytest.approx(20.0, rel=0.01)
    assert command_activity(result, end=1.0) == pytest.approx(20.0, rel=0.01)
    assert command_activity(_with_commands(u2, u2)) == 0.0


def test_bad_realistic_rig_names_the_field():
    with pytest.raises(ValueError, match="draws is empty"):
        RealisticRig(())
    draw = TuningDraw(PAPER_RIG, RigEffects(seed=1))
    with pytest.raises(ValueError, match="activity_weight"):
        RealisticRig((draw,), activity_weight=-1.0)
    assert "1 draw(s)" in RealisticRig((draw,)).describe()
    with pytest.raises(ValueError, match="cycle_penalty"):
        RealisticRig((draw,), cycle_penalty=0.0)
    assert "1 m added per draw" in RealisticRig((draw,), cycle_penalty=1.0).describe()


@pytest.mark.slow  # four compiled 5 s runs and one eigenvalue check (about 10 s)
def test_realistic_evaluation_rejects_the_perfect_rig_tuned_limit_cycle():
    spec = CONTROLLERS["bstdndo"]
    default = spec.build(PAPER_RIG, 1e-3, "full_open")
    tuned = with_gains(default, PERFECT_RIG_TUNED)
    scenario = tracking_scenario()
    realistic = RealisticRig((TuningDraw(PAPER_RIG, RigEffects(seed=1), label="n"),))
    names = tuple(PERFECT_RIG_TUNED)
    # on the perfect rig the tuned set is admissible (that is how it was picked) ...
    perfect = evaluate_gain_set(tuned, scenario, PAPER_RIG, DEFAULT_CRITERION)
    assert perfect.admissible
    # ... on the realistic rig its loop limit-cycles: rejected, with the verdict's reason
    bad = evaluate_on_realistic_rig(tuned, scenario, PAPER_RIG, DEFAULT_CRITERION,
                                    realistic, names)
    assert not bad.admissible and bad.rejected_by == ("limit cycle",)
    assert bad.failure.startswith("draw n: still oscillating")
    assert bad.command_activity > 100.0 and math.isnan(bad.spectral_radius)
    assert set(bad.rejected_by) <= set(REALISTIC_REJECTION_KINDS)
    # penalised instead of rejected: finite, above the penalty, the cycle counted
    soft = evaluate_on_realistic_rig(tuned, scenario, PAPER_RIG, None,
                                     replace(realistic, cycle_penalty=1.0), names)
    assert soft.admissible and soft.limit_cycles == 1 and soft.objective > 1.0
    assert soft.failure.startswith("penalised 1 x 1 m: draw n: still oscillating")
    # the default gains pass; the objective is e + w*a of the one draw
    ok = evaluate_on_realistic_rig(default, scenario, PAPER_RIG, DEFAULT_CRITERION,
                                   realistic, names)
    assert ok.admissible and ok.rejected_by == () and ok.draws_evaluated == 1
    assert ok.objective == pytest.approx(
        ok.tracking_error + realistic.activity_weight * ok.command_activity, rel=1e-12)
    assert ok.spectral_radius < DEFAULT_CRITERION.max_spectral_radius
    assert ok.command_activity < 0.5 * bad.command_activity
    # common random numbers: the same draw gives the same numbers again
    again = evaluate_on_realistic_rig(default, scenario, PAPER_RIG, DEFAULT_CRITERION,
                                      realistic, names)
    assert again == ok


@pytest.mark.slow  # six compiled runs
def test_companion_runs_get_the_gains_and_are_judged():
    spec = CONTROLLERS["bstdndo"]
    default = spec.build(PAPER_RIG, 1e-3, "full_open")
    regulate = spec.build(PAPER_RIG, 1e-3, "regulate", 0.0)
    draw = TuningDraw(PAPER_RIG, RigEffects(seed=2), label="n")
    alone = RealisticRig((draw,))
    paired = RealisticRig((draw,), companions=((regulate, damping_scenario()),))
    names = ("k1", "k2", "k3")
    a = evaluate_on_realistic_rig(default, tracking_scenario(), PAPER_RIG, None, alone,
                                  names)
    b = evaluate_on_realistic_rig(default, tracking_scenario(), PAPER_RIG, None, paired,
                                  names)
    assert a.admissible and b.admissible
    assert b.tracking_error == a.tracking_error  # the same tracking run
    assert b.command_activity >= a.command_activity  # the largest of the draw's runs
    # the companion gets the candidate's gains: a limit-cycling set is caught there too
    tuned = with_gains(default, PERFECT_RIG_TUNED)
    c = evaluate_on_realistic_rig(tuned, tracking_scenario(), PAPER_RIG, None,
                                  replace(paired, draws=(draw,)), tuple(PERFECT_RIG_TUNED))
    assert not c.admissible


def test_paper_realistic_rig_draws_and_bad_options(capsys):
    from smehs_sym.paper.experiments import run_paper_experiments
    from smehs_sym.paper.robust_tuning import TUNING_SEED, realistic_rig

    rr = realistic_rig(tracking_scenario(), 1e-3, draws=3)
    assert [d.label for d in rr.draws] == ["nominal", "drawn 1", "drawn 2"]
    assert rr.draws[0].rig == PAPER_RIG and rr.draws[1].rig != PAPER_RIG
    assert len({d.effects.seed for d in rr.draws}) == 3
    assert rr == realistic_rig(tracking_scenario(), 1e-3, draws=3)  # seeded
    assert str(TUNING_SEED) in rr.description
    with pytest.raises(ValueError, match="tune draws"):
        realistic_rig(tracking_scenario(), 1e-3, draws=0)
    with pytest.raises(ValueError, match="tune_on = 'ideal'"):
        run_paper_experiments(PAPER_RIG, tune_on="ideal")
    with pytest.raises(ValueError, match="tune companions"):
        run_paper_experiments(PAPER_RIG, tune_companions=("with_ADS",))
    for option, value in (("--tune-on", "ideal"), ("--tune-companions", "ads"),
                          ("--tune-cycle-penalty", "-1"), ("--tune-draws", "0")):
        assert run("montecarlo", [option, value, "--runs", "1"]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and option in err, err


def test_tuning_comparison_counts_the_rows(tmp_path, capsys):
    import csv
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location(
        "tuning_comparison", Path(__file__).parents[1] / "analysis" / "tuning_comparison.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    fields = ["controller", "without_ads.plant_alone"] + [
        f"{v}.{k}" for v, key, _ in module.VARIANTS
        for k in ("status", "chattering", key.split(".")[1])]
    good = {"controller": "a", "without_ads.plant_alone": "0.004"}
    bad = {"controller": "a", "without_ads.plant_alone": "0.006"}
    for v, key, _ in module.VARIANTS:
        good.update({f"{v}.status": "ok", f"{v}.chattering": "True", key: "0.002"})
        bad.update({f"{v}.status": "unstable", f"{v}.chattering": "False", key: "None"})
    rows = [good, bad]
    with (tmp_path / "results.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
    assert module.main([f"x={tmp_path}"]) == 0
    line = capsys.readouterr().out.splitlines()[-1]
    assert line == ("| x | a | 1 / 1 / 1 | 2 | 1 / 1 / 1 | 2 | 1 / 1 / 1 | 2 | 5 |")
    assert module.main([str(tmp_path)]) == 2
    assert module.main([f"x={tmp_path / 'none'}"]) == 2
