"""Monte-Carlo study: ranges and their errors, seeded draws, the same table from the same
seed, a fresh worker process (and a Dask LocalCluster) equal to the in-process run bit
for bit, failures recorded and never stopping the batch, files, the command line."""

from __future__ import annotations

import json
import math

import joblib
import numpy as np
import pytest

from smehs_sym.cli import run
from smehs_sym.loop.monte_carlo import (
    DEFAULT_RANGES,
    ParameterRange,
    draw_rig,
    draw_rigs,
    parse_range,
    run_batches,
    summarise,
)
from smehs_sym.paper import monte_carlo as mc
from smehs_sym.paper.scenarios import damping_scenario, tracking_scenario
from smehs_sym.plant.params import PAPER_RIG


def _settings(**kw) -> mc.MonteCarloSettings:
    """Short scenarios, the cheapest controller, compiled RK4: the real route."""
    base = dict(runs=3, seed=7, controllers=("cascade",),
                tracking=tracking_scenario(duration=0.4),
                damping=damping_scenario(duration=0.6, step_time=0.2, hold=0.05))
    return mc.MonteCarloSettings(**{**base, **kw})


@pytest.fixture(scope="module")
def in_process() -> mc.MonteCarloStudy:
    return mc.run_monte_carlo(_settings())


def test_default_ranges_are_the_issues():
    by = {r.name: r for r in DEFAULT_RANGES}
    assert (by["bulk_modulus"].low, by["bulk_modulus"].high) == (0.7, 1.3)
    assert (by["viscous_friction"].low, by["viscous_friction"].high,
            by["viscous_friction"].kind) == (0.5, 2.0, "log")
    assert (by["coulomb_friction"].kind, by["coulomb_friction"].high) == ("absolute", 500)
    assert {"dead_volume_cap", "dead_volume_rod", "meter_in_rated_flow",
            "meter_out_rated_flow", "moving_mass", "valve_null_pressure_coefficient",
            "meter_in_valve_natural_frequency", "meter_out_valve_natural_frequency"} <= set(by)


def test_draws_stay_in_their_ranges_and_depend_only_on_seed_and_index():
    draws = draw_rigs(400, 3)
    for r in DEFAULT_RANGES:
        v = np.array([d.values[r.name] for d in draws])
        nominal = getattr(PAPER_RIG, r.name)
        lo, hi = ((r.low, r.high) if r.kind == "absolute"
                  else (nominal * r.low, nominal * r.high))
        assert np.all((v >= lo) & (v <= hi))
        assert np.ptp(v) > 0.8 * (hi - lo)  # they fill the range
        if r.kind == "log":  # log-uniform: the median factor is the geometric mean
            assert np.median(v) / nominal == pytest.approx(math.sqrt(r.low * r.high),
                                                           rel=0.12)
    assert draw_rigs(5, 3)[4] == draws[4]  # run i does not depend on N
    assert draw_rigs(5, 4)[0] != draws[0]


def _draws_by_spawn(n: int, seed: int) -> list:
    """The draws as draw_rigs made them before draw_rig: children of one spawn(n)."""
    out = []
    for i, child in enumerate(np.random.SeedSequence(seed).spawn(n)):
        rng = np.random.default_rng(child)
        u = rng.random(len(DEFAULT_RANGES))
        effects_seed = int(rng.integers(0, 2**31 - 1))
        values = {r.name: r.draw(getattr(PAPER_RIG, r.name), float(ui))
                  for r, ui in zip(DEFAULT_RANGES, u)}
        out.append((i, values, effects_seed))
    return out


def test_one_run_s_draw_is_the_study_s():
    spawned = _draws_by_spawn(30, 11)
    for i in (0, 1, 17, 29):
        d = draw_rig(i, 11)
        assert (d.index, d.values, d.effects_seed) == spawned[i]
        assert d == draw_rigs(30, 11)[i]
    with pytest.raises(ValueError, match="run index"):
        draw_rig(-1, 11)


@pytest.mark.parametrize("text,field", [("bulk_modulus=1.3:0.7", "bulk_modulus"),
                                        ("moving_mass=-0.1:1.1", "moving_mass"),
                                        ("coulomb_friction=-1:500", "coulomb_friction"),
                                        ("bulk_moduls=0.7:1.3", "bulk_moduls")])
def test_bad_ranges_name_the_field(text, field):
    with pytest.raises(ValueError, match=field):
        parse_range(text)


@pytest.mark.parametrize("text", ["bulk_modulus=1.3:0.7", "moving_mass=-0.1:1.1",
                                  "coulomb_friction=-1:500", "nosuchfield=1:2"])
def test_command_line_bad_range_is_one_line_and_exit_2(capsys, text):
    assert run("montecarlo", ["--range", text, "--runs", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and text.split("=")[0] in err


def test_summary_counts_failures_and_takes_percentiles():
    s = summarise([1.0, 2.0, 3.0, None, math.nan, 4.0, 5.0])
    assert (s.count, s.failures, s.median, s.worst, s.best) == (5, 2, 3.0, 5.0, 1.0)
    assert s.p5 == pytest.approx(1.2) and s.p95 == pytest.approx(4.8)
    assert summarise([None]).count == 0


def _same_rows(a, b):
    assert len(a.rows) == len(b.rows)
    for ra, rb in zip(a.rows, b.rows):
        assert ra.keys() == rb.keys()
        for k in ra:
            assert ra[k] == rb[k] or (ra[k] != ra[k] and rb[k] != rb[k]), k


def test_same_seed_same_table(in_process):
    again = mc.run_monte_carlo(_settings())
    _same_rows(in_process, again)
    assert mc.rows_csv(in_process) == mc.rows_csv(again)
    other = mc.run_monte_carlo(_settings(seed=8, runs=1))
    assert other.rows[0]["rig.bulk_modulus"] != in_process.rows[0]["rig.bulk_modulus"]


@pytest.mark.slow
def test_a_fresh_worker_process_gives_the_in_process_rows_bit_for_bit(in_process):
    # Two loky workers (fresh interpreters): they rebuild the controllers from names and
    # load or compile the compiled horizons themselves.
    parallel = mc.run_monte_carlo(_settings(), workers=2, batch_size=1)
    _same_rows(in_process, parallel)
    assert any(r["tracking.status"] == "ok" for r in parallel.rows)


@pytest.mark.slow
def test_dask_local_cluster_route_gives_the_same_rows(in_process):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster), joblib.parallel_config(backend="dask"):
        on_dask = mc.run_monte_carlo(_settings(), workers=-1, batch_size=2)
    _same_rows(in_process, on_dask)


def test_a_failed_run_is_recorded_with_its_parameters_and_the_batch_goes_on():
    # 14-15 MPa of supply cannot hold 50 kN: no operating point to start from.
    weak = ParameterRange("supply_pressure", 14e6, 15e6, "absolute", "too weak")
    study = mc.run_monte_carlo(_settings(runs=2, ranges=(weak,)))
    assert len(study.rows) == 2
    for r in study.rows:
        assert 14e6 <= r["rig.supply_pressure"] <= 15e6
        for v in mc.VARIANTS:
            assert r[f"{v}.status"] == "failed"
            assert "OperatingPointError" in r[f"{v}.reason"]
    assert len(study.failures()) == 6
    assert study.summary("cascade", "tracking.max_error").failures == 2


def test_progress_is_called_after_every_batch():
    seen = []
    run_batches(lambda payload, b: [payload * i for i in b], 2, [[0, 1], [2], [3]],
                progress=lambda done, total: seen.append((done, total)))
    assert seen == [(1, 3), (2, 3), (3, 3)]
    with pytest.raises(ValueError, match="workers"):
        run_batches(lambda p, b: b, None, [[0]], workers=0)



def test_more_workers_than_batches_start_no_idle_processes():
    # `montecarlo --runs 2 --workers 99` on 2 cores used to start 99 interpreters for one
    # batch (no answer within a minute); one batch now runs in this process.
    import os

    assert run_batches(lambda p, b: (os.getpid(), b), None, [[0, 1]], workers=99) == [
        (os.getpid(), [0, 1])]

def test_results_are_written_as_csv_and_json(tmp_path, in_process):
    csv_path, json_path = mc.write_results(in_process, tmp_path / "mc")
    lines = csv_path.read_text(encoding="utf-8").splitlines()
    assert len(lines) == 1 + len(in_process.rows)
    assert lines[0].startswith("rig,controller,effects_seed,rig.bulk_modulus")
    summary = json.loads(json_path.read_text(encoding="utf-8"))
    assert summary["runs"] == 3 and summary["seed"] == 7
    assert set(summary["metrics"]["cascade"]) == {k for k, *_ in mc.METRICS}
    assert not any(p.name.endswith(".tmp.csv") for p in (tmp_path / "mc").iterdir())


@pytest.mark.slow
def test_command_line_runs_a_tiny_study(tmp_path, capsys):
    assert run("montecarlo", ["--runs", "1", "--controllers", "cascade", "--no-progress",
                              "--no-compile", "--format", "json", "--out",
                              str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)["data"]
    assert out["runs"] == 1 and out["controllers"] == ["cascade"]
    assert (tmp_path / "results.csv").is_file()
    summary = json.loads((tmp_path / "summary.json").read_text(encoding="utf-8"))
    assert summary["plant_form"] == "exact"


@pytest.mark.slow
def test_command_line_passes_the_plant_form(tmp_path, capsys):
    assert run("montecarlo", ["--runs", "1", "--controllers", "cascade", "--no-progress",
                              "--plant-form", "polynomial", "--format", "json", "--out",
                              str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text(encoding="utf-8"))
    assert summary["plant_form"] == "polynomial"
    assert run("montecarlo", ["--runs", "1", "--plant-form", "fast"]) == 2


def test_without_nominal_numbers_the_claims_table_has_no_empty_column(in_process):
    # `smehs-sym montecarlo` has no nominal-rig run: its claims table printed an empty
    # "ours nominal" column (found by the newcomer audit); the report passes them.
    from smehs_sym.presentation import monte_carlo as mc_report

    claims = mc_report.tables(in_process)[0]
    assert "ours nominal" not in claims.header
    assert all(len(r) == len(claims.header) for r in claims.rows)
    assert "ours nominal" not in mc_report.FORMATTERS["markdown"](in_process)
    with_nominal = mc_report.tables(in_process, {"max tracking error": (1.0, 2.0)})[0]
    assert "ours nominal" in with_nominal.header
