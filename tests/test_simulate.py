"""Sampled-data simulation: CVODES vs an independent scipy loop, CVODES vs IDAS vs RK4,
zero-order hold bookkeeping, failures with partial trajectories, bad input, CSV."""

from __future__ import annotations

import csv
import json

import jsonschema
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from smehs_sym.loop.scenarios import Constant, PiecewiseConstant, PiecewiseLinear, Scenario
from smehs_sym.loop.simulate import (
    STATE_SCALE,
    SimulationError,
    compare_trajectories,
    simulate,
)
from smehs_sym.paper.scenarios import damping_scenario, tracking_scenario
from smehs_sym.plant.model import plant
from smehs_sym.plant.params import PAPER_RIG
from smehs_sym.presentation.output import load_schema

pytestmark = pytest.mark.slow  # compiles and simulates closed loops with every solver


def _short_step_scenario(duration=0.2, step=0.1):
    """Ramp reference and a 50 → 20 kN load step: excites every state quickly."""
    return Scenario(
        "short", duration,
        {"x_d": PiecewiseLinear((0.0, duration / 4, duration), (0.14, 0.14, 0.145)),
         "p2_set": Constant(2.5e6)},
        PiecewiseConstant((0.0, step), (50e3, 20e3)), 5e4)


def test_cvodes_matches_an_independent_scipy_loop(pi_position_controller):
    """Route 2: per-sample scipy BDF on the plant RHS with the PI written in numpy."""
    c = pi_position_controller
    sc = _short_step_scenario()
    # Tight tolerances on both sides: this checks the sample-and-hold loop, and the
    # rod-side chamber passes through the air-release zone where 1e-8 would leave
    # ~3e-5 (scaled) of integration error.
    res = simulate(c, sc, solver="cvodes", rtol=1e-11, atol=1e-11)
    f, pv = plant(), PAPER_RIG.to_vector()
    kp, ki, ts, lam = c.parameters
    x = res.states[0].copy()
    integral, filtered = 0.0, x[0]
    xs = [x]
    for k in range(res.commands.shape[0]):
        error = res.references[k, 0] - x[0]
        integral += ts * error
        filtered += ts * lam * (x[0] - filtered)
        u1 = min(max(kp * error + ki * integral, -1.0), 1.0)
        u = np.array([u1, -1.0, res.load_force[k], 0, 0, 0])
        sol = solve_ivp(lambda _t, z, u=u: np.array(f.ode(z, u, pv)).ravel(),
                        (0.0, ts), x, method="BDF", rtol=1e-10,
                        atol=1e-10 * STATE_SCALE)
        x = sol.y[:, -1]
        xs.append(x)
        assert res.commands[k, 0] == pytest.approx(u1, abs=1e-6)
    ref = np.array(xs) / STATE_SCALE
    assert np.max(np.abs(res.scaled_states() - ref)) < 1e-5
    # The load step really did something (so agreement is not trivial).
    assert np.ptp(res.signal("p1")) > 1e6


def test_commands_are_the_controller_step_on_the_sampled_measurement(pi_position_controller):
    """ZOH bookkeeping: u_k = step(xc_k, measure(x_k), r_k); xc_{k+1} its next state."""
    c = pi_position_controller
    res = simulate(c, _short_step_scenario(0.05, 0.02), solver="rk4")
    for k in (0, 7, 19, 33, 49):
        y = np.array(plant().measure(res.states[k])).ravel()
        u, xn, d = c.step(res.controller_states[k], y, res.references[k], c.parameters)
        assert np.allclose(np.array(u).ravel(), res.commands[k], rtol=1e-12, atol=1e-14)
        assert np.allclose(np.array(xn).ravel(), res.controller_states[k + 1], rtol=1e-12)
        assert np.allclose(np.array(d).ravel(), res.diagnostics[k], rtol=1e-12)
    assert res.signal("u2").tolist() == [-1.0] * 50


@pytest.mark.parametrize("scenario", [tracking_scenario(duration=1.5),
                                      damping_scenario(duration=1.5)],
                         ids=["tracking", "damping"])
def test_cvodes_idas_and_rk4_agree(pi_position_controller, scenario):
    c = pi_position_controller
    cv = simulate(c, scenario, solver="cvodes")
    ida = simulate(c, scenario, solver="idas")
    rk = simulate(c, scenario, solver="rk4")
    # Relative difference of scaled states (x/0.1 m, p/1e7 Pa, ...). At the default
    # tolerances (1e-10) each adaptive run is within ~1e-6 of a 1e-11 reference here,
    # where both chambers dip into the air-release zone (meter-out valve open).
    assert compare_trajectories(cv, ida) < 1e-5
    assert compare_trajectories(cv, rk) < 1e-3
    assert np.max(np.abs(cv.position_error - rk.position_error)) < 1e-5  # m


def test_compiled_rk4_equals_uncompiled(pi_position_controller):
    sc = _short_step_scenario()
    a = simulate(pi_position_controller, sc, solver="rk4")
    b = simulate(pi_position_controller, sc, solver="rk4", compiled=True)
    assert compare_trajectories(a, b) < 1e-12
    assert b.timing.run > 0.0


@pytest.mark.parametrize("solver", ["cvodes", "idas"])
def test_compiled_sundials_mode_equals_the_interpreted_one(pi_position_controller, solver):
    # Compiled controller step and jit-compiled DAE Functions: the same expressions, so
    # the same integrator steps; the compile time is reported apart from the run.
    sc = _short_step_scenario()
    a = simulate(pi_position_controller, sc, solver=solver)
    b = simulate(pi_position_controller, sc, solver=solver, compiled=True)
    assert compare_trajectories(a, b) < 1e-12
    assert np.max(np.abs(a.commands - b.commands)) <= 1e-12
    again = simulate(pi_position_controller, sc, solver=solver, compiled=True)
    assert again.timing.compile == 0.0 and again.timing.build == 0.0  # cached
    assert compare_trajectories(b, again) == 0.0


@pytest.mark.parametrize("solver", ["cvodes", "idas"])
def test_compiled_integrator_leaves_no_files_in_the_working_directory(
    tmp_path, monkeypatch, solver
):
    from smehs_sym.loop.simulate import plant_step_function

    monkeypatch.chdir(tmp_path)
    fresh = plant_step_function.__wrapped__(solver, 1e-3, compiled=True)  # not cached
    x0 = np.array([0.1, 0.01, 8e6, 3e6, 0.1, 0.0, -0.1, 0.0])
    u = np.array([0.3, -0.3, 5e4, 0.0, 0.0, 0.0])
    interpreted = plant_step_function(solver, 1e-3)
    assert np.array_equal(np.array(fresh(x0, u, PAPER_RIG.to_vector())),
                          np.array(interpreted(x0, u, PAPER_RIG.to_vector())))
    assert list(tmp_path.iterdir()) == []


def test_plant_parameters_are_those_of_the_simulated_plant(pi_position_controller):
    sc = _short_step_scenario()
    a = simulate(pi_position_controller, sc, solver="rk4")
    heavy = PAPER_RIG.replace(moving_mass=400.0)
    b = simulate(pi_position_controller, sc, heavy, solver="rk4")
    assert b.rig.moving_mass == 400.0
    assert compare_trajectories(a, b) > 1e-4


def test_integrator_failure_names_time_state_and_keeps_partial(pi_position_controller):
    sc = Scenario("violent", 0.1, {"x_d": Constant(0.14), "p2_set": Constant(2.5e6)},
                  PiecewiseConstant((0.0, 0.05), (50e3, -2e6)), 5e4)
    with pytest.raises(SimulationError) as info:
        simulate(pi_position_controller, sc, solver="cvodes", rtol=1e-8, atol=1e-8,
                 max_num_steps=100)
    err = info.value
    assert err.time == pytest.approx(0.05) and err.sample == 50
    assert "t = 0.05 s" in str(err) and "x_L = " in str(err) and "CV_TOO_MUCH_WORK" in str(err)
    part = err.partial
    assert not part.complete
    assert part.time.size == 51 and part.states.shape == (51, 8)
    assert part.commands.shape == (50, 2)
    assert np.array_equal(part.states[-1], err.state)
    assert np.all(np.isfinite(part.states))


def test_fixed_step_divergence_is_an_error(make_pi_position_controller):
    c = make_pi_position_controller(sample_time=1e-2, filter_gain=100.0)
    sc = _short_step_scenario()
    with pytest.raises(SimulationError, match="substeps") as info:
        simulate(c, sc, solver="rk4", substeps=1)
    assert np.all(np.isfinite(info.value.partial.states))
    assert not info.value.partial.complete


def test_observer_unstable_sample_time_is_rejected_before_simulating(
        make_pi_position_controller):
    c = make_pi_position_controller(sample_time=5e-3, filter_gain=500.0)  # λ·Ts = 2.5
    with pytest.raises(ValueError, match=r"sample_time = 0\.005 s.*'x_filtered'"):
        simulate(c, _short_step_scenario(0.1, 0.05))


def test_bad_input_is_rejected(pi_position_controller):
    c = pi_position_controller
    outside = Scenario("out", 0.1, {"x_d": Constant(0.30), "p2_set": Constant(2.5e6)},
                       PiecewiseConstant((0.0,), (50e3,)), 5e4)
    with pytest.raises(ValueError, match=r"x_d reaches 0\.3 m, outside the stroke"):
        simulate(c, outside)
    with pytest.raises(ValueError, match="solver"):
        simulate(c, _short_step_scenario(), solver="euler")
    off_grid = Scenario("grid", 0.1, {"x_d": Constant(0.14), "p2_set": Constant(2.5e6)},
                        PiecewiseConstant((0.0, 0.0505), (50e3, 0.0)), 5e4)
    with pytest.raises(ValueError, match="not on the sample grid"):
        simulate(c, off_grid)


def test_csv_export(tmp_path, pi_position_controller):
    res = simulate(pi_position_controller, _short_step_scenario(0.02, 0.01), solver="rk4")
    path = tmp_path / "run.csv"
    assert res.to_csv(path) == (path, tmp_path / "run.json")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv", "run.json"]  # no temp
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    header = rows[0]  # one plain header row: names only, the units in the side file
    assert header[:3] == ["time", "x_L", "v_L"]
    data = rows[1:]
    assert len(data) == 21
    col = header.index("p1")
    assert np.allclose([float(r[col]) for r in data], res.signal("p1"), rtol=1e-15)
    ucol = header.index("u1")
    assert data[-1][ucol] == ""  # nothing is held after the last sample
    assert float(data[3][ucol]) == res.commands[3, 0]
    # numpy reads the names as they are, the floats exactly, the empty cells as nan
    table = np.genfromtxt(path, delimiter=",", names=True)
    assert table.dtype.names == tuple(header)
    assert np.array_equal(table["time"], res.time)
    assert np.array_equal(table["p1"], res.signal("p1"))
    assert np.isnan(table["u1"][-1]) and np.array_equal(table["u1"][:-1], res.commands[:, 0])
    # csv.DictReader: the same names as keys
    with path.open(newline="") as fh:
        records = list(csv.DictReader(fh))
    assert [float(r["x_L"]) for r in records] == list(res.signal("x_L"))
    # the side file: a document of the output schema, the units of every column
    side = json.loads((tmp_path / "run.json").read_text(encoding="utf-8"))
    jsonschema.validate(side, load_schema())
    (t,) = side["tables"]
    assert t["file"] == "run.csv" and t["rows"] == []
    assert [c["name"] for c in t["columns"]] == header
    units = {c["name"]: c["unit"] for c in t["columns"]}
    assert units["time"] == "s" and units["p1"] == "Pa" and units["u1"] == "1"
    assert side["parameters"]["controller"] == "pi" and side["parameters"]["complete"]
    assert side["parameters"]["sample_time"] == res.sample_time


def test_signal_lookup(pi_position_controller):
    res = simulate(pi_position_controller, _short_step_scenario(0.01, 0.005), solver="rk4")
    assert res.signal("x_d").shape == (11,)
    assert res.signal("error").shape == (10,)
    assert np.allclose(res.position_error, res.signal("x_L") - res.signal("x_d"))
    with pytest.raises(ValueError, match="unknown signal 'nope'"):
        res.signal("nope")


def test_any_function_with_the_step_signature_can_run_the_loop(pi_position_controller):
    """A compiled controller (casadi.external, as from the C generator) in the loop."""
    from smehs_sym.loop.simulate import compile_function

    c = pi_position_controller
    external, _ = compile_function(c.step)
    sc = _short_step_scenario()
    a = simulate(c, sc, solver="cvodes")
    b = simulate(c, sc, solver="cvodes", step=external)
    assert compare_trajectories(a, b) < 1e-12
    with pytest.raises(ValueError, match="needs a symbolic step Function"):
        simulate(c, sc, solver="rk4", step=external, compiled=True)
