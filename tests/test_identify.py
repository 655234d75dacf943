"""Parameter identification from rig logs (smehs_sym.identification, smehs-sym identify).

Synthetic logs come from the simulator: the suggested closed-loop experiment run on a
rig whose parameters differ from the start guess, with seeded Gaussian sensor noise on
x_L, p1, p2. The fit's model is the simulator's RK4 plant step, so with the default
substeps the data contain no model error and the intervals must cover the truth at
their nominal rate.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from identify_cases import FIT4, TRUE

from smehs_sym.cli import run
from smehs_sym.controllers.bstdndo import bstdndo_controller
from smehs_sym.identification.covariance import fit_uncertainty
from smehs_sym.identification.excitation import (
    ExcitationDesign,
    run_on,
    suggest_experiment,
)
from smehs_sym.identification.fit import identify
from smehs_sym.identification.logs import LogError, log_from_simulation, read_log
from smehs_sym.identification.request import DEFAULT_NOISE
from smehs_sym.identification.trajectory import simulate_log
from smehs_sym.loop.plant_step import STATE_SCALE
from smehs_sym.loop.scenarios import Constant, PiecewiseConstant, Scenario
from smehs_sym.loop.simulate import simulate
from smehs_sym.plant.params import PAPER_RIG, RigParameters

SIGMA = np.array([DEFAULT_NOISE[n] for n in ("x_L", "p1", "p2")])


@pytest.fixture(scope="module")
def short_experiment():
    """A 0.3 s suggested experiment for the four parameters, on the start guess."""
    return suggest_experiment(FIT4, PAPER_RIG, ExcitationDesign(duration=0.3))


@pytest.fixture(scope="module")
def short_log(short_experiment, tmp_path_factory):
    """The short experiment run on TRUE with sensor noise, as a CSV file."""
    path = tmp_path_factory.mktemp("logs") / "short.csv"
    run_on(short_experiment, TRUE, seed=11).to_csv(path)
    return path


@pytest.fixture(scope="module")
def small_fit(short_log):
    """Two parameters from the short log (the others are right in the start guess)."""
    start = TRUE.replace(bulk_modulus=PAPER_RIG.bulk_modulus,
                         viscous_friction=PAPER_RIG.viscous_friction)
    return identify([short_log], ("bulk_modulus", "viscous_friction"), start), start


# --- The fit ------------------------------------------------------------------------


@pytest.mark.slow  # the small fit: a shooting NLP solved by Ipopt (5-8 s on 2 cores)
def test_a_small_fit_recovers_the_rig_within_its_intervals(small_fit) -> None:
    result, _ = small_fit
    assert result.solver.success, result.solver.status
    assert result.solver.iterations < 30
    for p in result.parameters:
        assert p.contains(getattr(TRUE, p.name)), (p.name, p.lower, p.upper)
        assert p.relative_standard_error < 0.05
    assert 0.7 < result.variance_factor < 1.4
    for r in result.residuals:
        assert 0.8 < r.rms / r.noise < 1.2, r
    assert not result.warnings, result.warnings
    assert result.fitted.bulk_modulus == result.estimate("bulk_modulus").value


@pytest.mark.slow  # on the small fit
def test_the_gauss_newton_covariance_matches_finite_differences(small_fit, short_log) -> None:
    # Independent route: central differences of the weighted residuals of a
    # single-shooting run (the simulator's MX RK4 step) instead of the exact
    # per-sample Jacobians propagated along the shooting nodes.
    result, start = small_fit
    log = read_log(short_log)
    x0 = result.experiments[0].initial_state
    idx = [0, 2, 3]
    m = result.experiments[0].substeps

    def weighted(rig: RigParameters, x_start: np.ndarray) -> np.ndarray:
        y = simulate_log(log, x_start, rig, m)[:, idx]
        return ((log.measurements - y) / SIGMA).ravel()

    h = 1e-5
    cols = []
    for name in result.names:
        value = getattr(result.fitted, name)
        plus = weighted(result.fitted.replace(**{name: value * math.exp(h)}), x0)
        minus = weighted(result.fitted.replace(**{name: value * math.exp(-h)}), x0)
        cols.append((plus - minus) / (2 * h))
    j_theta = np.column_stack(cols)
    cols = []
    for k in range(8):
        d = np.zeros(8)
        d[k] = h * STATE_SCALE[k]
        cols.append((weighted(result.fitted, x0 + d) - weighted(result.fitted, x0 - d))
                    / (2 * h))
    j_x0 = np.column_stack(cols)
    fd = fit_uncertainty(result.names, j_theta, j_x0, weighted(result.fitted, x0))
    se_fd = fd.log_standard_errors
    se = np.sqrt(np.diag(result.log_covariance))
    np.testing.assert_allclose(se, se_fd, rtol=0.02)
    np.testing.assert_allclose(result.correlation, fd.correlation, atol=0.02)
    assert fd.variance_factor == pytest.approx(result.variance_factor, rel=1e-3)


@pytest.mark.slow  # a second fit and a figure (4-7 s); the fit itself: small_fit
def test_the_fitted_toml_loads_back_and_the_cli_writes_plot_and_json(
        short_log, tmp_path, capsys) -> None:
    out, plot = tmp_path / "fitted.toml", tmp_path / "fit.png"
    start = tmp_path / "start.toml"
    TRUE.replace(bulk_modulus=PAPER_RIG.bulk_modulus).save_toml(start)
    code = run("identify", ["--log", str(short_log), "--fit", "bulk_modulus",
                            "--params", str(start), "--out", str(out), "--plot", str(plot),
                            "--format", "json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    doc = json.loads(captured.out)
    assert doc["schema"] == "smehs-sym/1" and doc["command"] == "smehs-sym identify"
    data = doc["data"]
    (p,) = data["parameters"]
    assert p["name"] == "bulk_modulus" and p["lower"] <= TRUE.bulk_modulus <= p["upper"]
    assert data["solver"]["success"] and data["weak_combinations"] == []
    fitted = RigParameters.load_toml(out)
    assert fitted.bulk_modulus == pytest.approx(p["value"], rel=1e-12)
    assert fitted.viscous_friction == TRUE.viscous_friction
    assert plot.stat().st_size > 10_000
    assert sorted(x.name for x in tmp_path.iterdir()) == ["fit.png", "fitted.toml",
                                                         "start.toml"]


@pytest.mark.slow  # each builds the shooting NLP again (2-4 s); the fit: small_fit
@pytest.mark.parametrize(("bound", "status"), [
    (["--max-iter", "1"], "Maximum_Iterations_Exceeded"),
    (["--max-wall-time", "0.001"], "Maximum_WallTime_Exceeded"),
])
def test_a_fit_stopped_at_a_limit_says_so_and_writes_the_marked_last_iterate(
        short_log, tmp_path, capsys, bound, status) -> None:
    out = tmp_path / "fitted.toml"
    code = run("identify", ["--log", str(short_log), "--fit", "bulk_modulus", *bound,
                            "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    limit = "wall" if "WallTime" in status else "iteration"
    headline = captured.out.splitlines()[1]
    assert status in headline and f"stopped at the {limit} limit" in headline
    assert f"warning: stopped at the {limit} limit" in captured.out
    assert "the last iterate, not a converged fit" in captured.out
    text = out.read_text()
    assert text.startswith("# NOT CONVERGED: the identification stopped at the")
    assert RigParameters.load_toml(out).bulk_modulus > 0
    assert "wrote" in captured.err and "(the last iterate)" in captured.err


def test_no_wall_clock_limit_unless_one_is_given() -> None:
    from smehs_sym.identification.request import check_settings

    assert check_settings(100, None, 1e-8, 0.95).max_wall_time is None
    assert "ipopt.max_wall_time" not in check_settings(100, None, 1e-8, 0.95).options()
    assert check_settings(100, 5.0, 1e-8, 0.95).options()["ipopt.max_wall_time"] == 5.0


@pytest.mark.slow  # a joint multiple-shooting fit of three logs (was test-fast's slowest)
def test_several_logs_at_different_rates_are_fitted_jointly() -> None:
    # A 1 kHz and a 500 Hz log (16 and 32 substeps): their information adds up.
    true = PAPER_RIG.replace(bulk_modulus=900e6)
    fit = ("bulk_modulus",)
    designs = (ExcitationDesign(duration=0.25),
               ExcitationDesign(duration=0.3, sample_time=2e-3, seed=4, p2_set=5e6))
    logs = [log_from_simulation(run_on(suggest_experiment(fit, PAPER_RIG, d), true,
                                       seed=k), name=f"log {k}")
            for k, d in enumerate(designs)]
    alone = [identify([lg], fit, PAPER_RIG) for lg in logs]
    joint = identify(logs, fit, PAPER_RIG)
    assert [x.substeps for x in joint.experiments] == [16, 32]
    assert joint.solver.success and joint.parameters[0].contains(true.bulk_modulus)
    information = sum(r.variance_factor / r.parameters[0].relative_standard_error ** 2
                      for r in alone)
    expected = math.sqrt(joint.variance_factor / information)
    assert joint.parameters[0].relative_standard_error == pytest.approx(expected, rel=0.05)
    assert joint.parameters[0].relative_standard_error < min(
        r.parameters[0].relative_standard_error for r in alone)


# --- The request ----------------------------------------------------------------------


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"fit": ("bulk_modulus", "bulk_modulus")}, "named twice"),
    ({"fit": ("bulk_modulu",)}, "not a parameter"),
    ({"fit": ("cross_port_leakage",)}, "must start positive"),
    ({"fit": ("bulk_modulus",), "noise": {"p1": -1.0}}, "p1 = -1.0 Pa"),
    ({"fit": ("bulk_modulus",), "noise": {"x_v1": 1.0}}, "not a measured signal"),
    ({"fit": ("bulk_modulus",), "signals": ("q1",)}, "not a measured signal"),
    ({"fit": ("bulk_modulus",), "substeps": 0}, "substeps = 0"),
    ({"fit": ("bulk_modulus",), "max_wall_time": 0.0}, "max_wall_time"),
])
def test_a_bad_request_names_the_field(short_log, kwargs, message) -> None:
    fit = kwargs.pop("fit")
    with pytest.raises(ValueError, match=message):
        identify([short_log], fit, PAPER_RIG, **kwargs)


# --- Bad logs -------------------------------------------------------------------------


def _rewrite(src, dst, edit) -> None:
    lines = src.read_text(encoding="utf-8").splitlines()
    dst.write_text("\n".join(edit(lines)) + "\n", encoding="utf-8")


def _cell(lines, line_no, column, value):
    header = lines[0].split(",")  # to_csv: one plain header row, no comment line
    k = next(i for i, h in enumerate(header) if h.split(" [")[0] == column)
    cells = lines[line_no - 1].split(",")
    cells[k] = value
    lines[line_no - 1] = ",".join(cells)
    return lines


def _drop_column(lines, column):
    header = lines[0].split(",")
    k = next(i for i, h in enumerate(header) if h.split(" [")[0] == column)
    return [",".join(c for i, c in enumerate(ln.split(",")) if i != k) for ln in lines]


def _scale_column(lines, column, factor):
    header = lines[0].split(",")
    k = next(i for i, h in enumerate(header) if h.split(" [")[0] == column)
    out = lines[:1]
    for ln in lines[1:]:
        cells = ln.split(",")
        cells[k] = repr(float(cells[k]) * factor)
        out.append(",".join(cells))
    return out


BAD_LOGS = {
    "missing column": (lambda ls: _drop_column(ls, "p2"), "column 'p2', row 1", "missing"),
    "NaN row": (lambda ls: _cell(ls, 40, "p1", "nan"), "column 'p1', row 40", "finite"),
    "empty cell": (lambda ls: _cell(ls, 41, "u1", ""), "column 'u1', row 41", "empty"),
    "time not increasing": (lambda ls: _cell(ls, 50, "time", "0.0"),
                            "column 'time', row 50", "does not increase"),
    "non-constant sampling": (lambda ls: _cell(ls, 60, "time", "0.05755"),
                              "column 'time', row 60", "constant"),
    "pressures in bar": (lambda ls: _scale_column(ls, "p1", 1e-5), "column 'p1', row",
                         "did you give bar"),
    "wrong unit": (lambda ls: [ls[0].replace(",x_L,", ",x_L [mm],")] + ls[1:],
                   "column 'x_L', row 1", "[mm]"),
    "position in mm": (lambda ls: _scale_column(ls, "x_L", 1e3), "column 'x_L', row",
                       "did you give mm"),
    "command in percent": (lambda ls: _cell(ls, 70, "u2", "35.0"), "column 'u2', row 70",
                           "outside [-1, 1]"),
}


@pytest.mark.parametrize("case", sorted(BAD_LOGS))
def test_a_bad_log_is_one_line_naming_column_and_row_and_exit_2(
        case, short_log, tmp_path, capsys) -> None:
    edit, where, why = BAD_LOGS[case]
    bad = tmp_path / "bad.csv"
    _rewrite(short_log, bad, edit)
    out = tmp_path / "fitted.toml"
    code = run("identify", ["--log", str(bad), "--fit", "bulk_modulus", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.strip().splitlines()) == 1, err
    assert where in err and why in err, err
    assert not out.exists()
    with pytest.raises(LogError) as info:
        read_log(bad, PAPER_RIG)
    assert isinstance(info.value, ValueError)
    assert info.value.column == where.split("'")[1]


def test_the_simulators_csv_is_read_without_its_unmeasured_columns(short_log,
                                                                   short_experiment) -> None:
    log = read_log(short_log)
    assert log.samples == short_experiment.simulation.commands.shape[0]
    assert log.sample_time == pytest.approx(1e-3)
    assert log.has_load
    # Only x_L, p1, p2 of the states are read: they carry the added noise.
    clean = log_from_simulation(run_on(short_experiment, TRUE))
    noise = (log.measurements - clean.measurements) / SIGMA
    assert 0.8 < np.std(noise) < 1.2
    np.testing.assert_array_equal(log.commands, clean.commands)


def test_a_log_without_f_L_is_read_with_zero_load_and_a_rig_log_may_fill_the_last_row(
        short_log, tmp_path) -> None:
    path = tmp_path / "no_load.csv"
    _rewrite(short_log, path, lambda ls: _drop_column(ls, "f_L"))
    log = read_log(path)
    assert not log.has_load and np.all(log.load_force == 0.0)
    # A rig logs a command in every row; the last row's command acts after the log.
    lines = path.read_text(encoding="utf-8").splitlines()
    last = lines[-1].split(",")
    header = lines[0].split(",")
    for name in ("u1", "u2"):
        last[header.index(name)] = "0.1"
    path.write_text("\n".join(lines[:-1] + [",".join(last)]) + "\n", encoding="utf-8")
    filled = read_log(path)
    np.testing.assert_array_equal(filled.commands, log.commands)


# --- The excitation helper --------------------------------------------------------


def test_the_suggested_experiment_stays_within_the_rig_limits(short_experiment,
                                                              tmp_path) -> None:
    exp = short_experiment
    lo, hi = exp.signal_range("x_L")
    assert exp.design.margin <= lo and hi <= PAPER_RIG.stroke - exp.design.margin
    for name in ("u1", "u2"):
        a, b = exp.signal_range(name)
        assert -1.0 <= a and b <= 1.0
    for name in ("p1", "p2"):
        a, b = exp.signal_range(name)
        assert PAPER_RIG.air_release_pressure < a and b < PAPER_RIG.relief_pressure
    assert not exp.warnings
    # It identifies the four parameters: predicted relative errors below 5 %.
    assert np.all(exp.predicted_relative_errors < 0.05)
    assert not exp.predicted.weak_directions()
    path = tmp_path / "exp.csv"
    exp.simulation.to_csv(path)
    assert read_log(path).samples == exp.simulation.commands.shape[0]


@pytest.mark.parametrize(("design", "message"), [
    ({"load": 80e3}, "load_force = 80000.0 N is beyond what the supply can hold"),
    ({"centre": 0.01}, "centre = 0.01 m leaves no room inside the stroke"),
    ({"p2_set": 22e6}, "p2_set reaches 22000000.0 Pa"),
    ({"velocity": -0.1}, "velocity = -0.1 m/s"),
])
def test_a_design_beyond_the_rig_limits_is_refused(design, message) -> None:
    with pytest.raises(ValueError, match=message):
        suggest_experiment(("bulk_modulus",), PAPER_RIG,
                           ExcitationDesign(duration=0.3, **design))


def test_the_cli_suggests_an_experiment_and_a_synthetic_log(tmp_path, capsys) -> None:
    rig = tmp_path / "rig.toml"
    TRUE.save_toml(rig)
    path = tmp_path / "exp.csv"
    code = run("identify", ["--suggest", str(path), "--fit", "bulk_modulus,viscous_friction",
                            "--duration", "0.25", "--simulate-on", str(rig),
                            "--noise-seed", "3"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "Predicted confidence" in captured.out and "bulk_modulus" in captured.out
    assert "sensor noise seed 3" in captured.err
    assert read_log(path).samples == 250


# --- The covariance analysis on its own -------------------------------------------


def test_the_covariance_of_a_linear_model_is_the_textbook_one() -> None:
    rng = np.random.default_rng(0)
    n = 400
    j = rng.normal(size=(n, 2))
    nuisance = rng.normal(size=(n, 1))
    r = rng.normal(size=n)
    unc = fit_uncertainty(("a", "b"), j, nuisance, r)
    full = np.column_stack([j, nuisance])
    s2 = r @ r / (n - 3)
    cov = s2 * np.linalg.inv(full.T @ full)[:2, :2]
    np.testing.assert_allclose(unc.log_covariance, cov, rtol=1e-10)
    assert unc.variance_factor == pytest.approx(s2)
    assert unc.degrees_of_freedom == n - 3


def test_collinear_columns_are_named_as_a_combination() -> None:
    rng = np.random.default_rng(1)
    a = rng.normal(size=300)
    j = np.column_stack([a, -2.0 * a + 1e-7 * rng.normal(size=300), rng.normal(size=300)])
    unc = fit_uncertainty(("p", "q", "r"), j, np.zeros((300, 0)), rng.normal(size=300))
    (weak,) = unc.weak_directions()
    weights = dict(weak.weights)
    assert abs(weights["r"]) < 1e-3
    # J·d = 0 for d ∝ (2, 1, 0): ln p +1 % goes with ln q +0.5 %.
    assert weights["p"] == pytest.approx(1.0) and weights["q"] == pytest.approx(0.5, rel=1e-3)
    assert unc.condition > 1e10
    assert weak.describe().startswith("p +1 % with q +0.5 %")


# --- Slow: an unidentifiable request (coverage and shrinking intervals:
# test_identify_calibration.py, a file of their own so that xdist can run them beside this one)


@pytest.mark.slow
def test_an_unidentifiable_request_is_reported_not_a_confident_number(capsys, tmp_path) -> None:
    # At standstill V1 and V2 do not change, so only bulk_modulus/V1 and
    # bulk_modulus/V2 are visible: bulk_modulus and both dead volumes cannot be
    # separated.
    true = PAPER_RIG.replace(bulk_modulus=900e6, dead_volume_cap=2.6e-4,
                             dead_volume_rod=1.7e-4)
    standstill = Scenario("standstill", 0.5, {
        "x_d": Constant(0.14),
        "p2_set": PiecewiseConstant((0.0, 0.15, 0.3), (3e6, 4e6, 2.5e6))},
        PiecewiseConstant((0.0,), (20e3,)), 3e6)
    controller = bstdndo_controller(PAPER_RIG, meter_out="regulate")
    held = simulate(controller, standstill, true, solver="rk4")
    assert np.ptp(held.signal("x_L")) < 1e-3  # the rod barely moves
    states = held.states.copy()
    states[:, [0, 2, 3]] += np.random.default_rng(2).normal(size=(states.shape[0], 3)) * SIGMA
    path = tmp_path / "standstill.csv"
    dataclasses.replace(held, states=states).to_csv(path)
    code = run("identify", ["--log", str(path), "--fit",
                            "bulk_modulus,dead_volume_cap,dead_volume_rod"])
    out = capsys.readouterr().out
    assert code == 0
    warning = next(ln for ln in out.splitlines() if ln.startswith("warning: cond("))
    assert "cannot separate" in warning
    for name in ("dead_volume_cap", "dead_volume_rod"):
        assert name in warning
    result = identify([path], ("bulk_modulus", "dead_volume_cap", "dead_volume_rod"),
                      PAPER_RIG)
    print(f"\nstandstill: cond(J'J) = {result.condition:.3g}, weak: "
          f"{[d.describe() for d in result.weak]}, relative SE: "
          f"{[round(p.relative_standard_error, 3) for p in result.parameters]}")
    assert result.condition > 1e4 and result.weak
    assert max(p.relative_standard_error for p in result.parameters) > 1.0
    assert all(p.relative_standard_error > 0.1 for p in result.parameters)
