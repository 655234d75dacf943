"""pressure_sensor_lag: the lag inverse against an independently integrated lag, the
option bit-identical at 0, the lag-aware BSTDNDO on a lagging rig, its C export."""

from __future__ import annotations

import shutil

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from smehs_sym.controllers.bstdndo import bstdndo_controller
from smehs_sym.controllers.sensor_lag import lag_inverse, noise_gain

TS = 1e-3
TAU = 1.5e-3


def lagged(signal, slope, t_end: float, tau: float = TAU):
    """Samples of p and of the sensor reading s (ṡ = (p − s)/τ), s(0) = p(0) with the
    sensor at rest... integrated by scipy at tight tolerances (an independent route)."""
    t = np.arange(0.0, t_end + TS / 2, TS)
    s0 = signal(0.0) - tau * slope(0.0)  # the sensor in its steady lag at t = 0
    sol = solve_ivp(lambda tt, s: (signal(tt) - s) / tau, (0.0, t[-1]), [s0], t_eval=t,
                    rtol=1e-12, atol=1e-6, method="DOP853")
    return t, np.array([signal(tt) for tt in t]), sol.y[0]


def test_inverse_is_exact_for_a_ramp():
    p0, rate = 5e6, 2e8  # 200 MPa/s: a fast rise
    t, p, s = lagged(lambda tt: p0 + rate * tt, lambda tt: rate, 0.05)
    est = lag_inverse(s[1:], s[:-1], rate, TAU, TS)
    assert np.max(np.abs(est - p[1:])) <= 1e-9 * p0
    assert np.max(np.abs(s[1:] - p[1:])) > 0.25e6  # the lag itself: τ·ṗ = 0.3 MPa


def test_inverse_recovers_a_sine_with_last_samples_slope():
    """With the slope known only at the previous sample (what the controller has), a
    20 Hz, 2 MPa swing comes back within 5 % of the sensor's own error."""
    amp, w = 2e6, 2 * np.pi * 20.0
    sig = lambda tt: 1e7 + amp * np.sin(w * tt)  # noqa: E731
    der = lambda tt: amp * w * np.cos(w * tt)  # noqa: E731
    t, p, s = lagged(sig, der, 0.2)
    est = lag_inverse(s[1:], s[:-1], der(t[:-1]), TAU, TS)
    raw_error = np.max(np.abs(s[1:] - p[1:]))
    assert np.max(np.abs(est - p[1:])) <= 0.05 * raw_error


def test_noise_gain_matches_a_sampled_estimate():
    rng = np.random.default_rng(0)
    n = rng.standard_normal(200_000)
    got = np.std(lag_inverse(n[1:], n[:-1], 0.0, TAU, TS))
    assert got == pytest.approx(noise_gain(TAU, TS), rel=0.01)


@pytest.mark.parametrize("bad", [-1e-3, float("nan"), float("inf"), 0.02, True, "1.5e-3"])
def test_bad_lag_is_refused_naming_the_field(bad):
    with pytest.raises(ValueError, match="pressure_sensor_lag"):
        bstdndo_controller(pressure_sensor_lag=bad)


def _random_steps(controller, n=50, seed=3):
    rng = np.random.default_rng(seed)
    y = np.column_stack([rng.uniform(0.05, 0.2, n), rng.uniform(1e6, 2e7, n),
                         rng.uniform(1e6, 5e6, n)])
    r = np.column_stack([rng.uniform(0.05, 0.2, n), rng.uniform(1e6, 5e6, n)])
    xc = np.array(controller.init(y[0], r[0], controller.parameters)).ravel()
    out = []
    for k in range(n):
        u, xc, _d = controller.step(xc, y[k], r[k], controller.parameters)
        xc = np.array(xc).ravel()
        out.append(np.concatenate([np.array(u).ravel(), xc]))
    return np.array(out)


@pytest.mark.parametrize("meter_out", ["regulate", "full_open"])
def test_zero_lag_is_the_default_controller_bit_for_bit(meter_out):
    a = bstdndo_controller(meter_out=meter_out)
    b = bstdndo_controller(meter_out=meter_out, pressure_sensor_lag=0.0)
    assert a.state_names == b.state_names and a.parameter_names == b.parameter_names
    assert np.array_equal(_random_steps(a), _random_steps(b))


def test_lag_aware_controller_carries_the_readings_and_slopes_as_states():
    c = bstdndo_controller(pressure_sensor_lag=TAU)
    assert {"lag_p1_reading", "lag_p1_slope", "lag_p2_reading",
            "lag_p2_slope"} <= set(c.state_names)
    open_valve = bstdndo_controller(meter_out="full_open", pressure_sensor_lag=TAU)
    assert "lag_p1_reading" in open_valve.state_names
    assert "lag_p2_reading" not in open_valve.state_names


@pytest.mark.slow
def test_lag_aware_design_takes_back_what_the_lag_costs_the_first_swing():
    """§5.3 drop on a rig whose only effect is a 1.5 ms lag of both pressure sensors:
    the default BSTDNDO swings far more than with ideal sensors; told the lag it swings
    less than the default by a margin and is back near the lag-free swing."""
    from smehs_sym.loop.metrics import DEFAULT_SETTLING_BAND
    from smehs_sym.loop.rig_effects import PressureSensors, RigEffects
    from smehs_sym.paper.experiments import load_step_outcome
    from smehs_sym.paper.scenarios import damping_scenario
    from smehs_sym.plant.params import PAPER_RIG

    sc = damping_scenario()
    step = sc.load_force.event_times()[0]
    only_lag = RigEffects(pressure=PressureSensors(accuracy=0, noise=0, resolution=0,
                                                   time_constant=TAU),
                          position=None, valves=None, load_release=None, uncertainty=None)

    def swing(controller, effects):
        o = load_step_outcome(controller, sc, PAPER_RIG, "rk4", True, step,
                              DEFAULT_SETTLING_BAND, keep=False, effects=effects)
        assert o.metrics is not None, o.run.reason
        return o.metrics.max_overshoot

    ideal = swing(bstdndo_controller(), None)
    default = swing(bstdndo_controller(), only_lag)
    aware = swing(bstdndo_controller(pressure_sensor_lag=TAU), only_lag)
    assert default > 1.5 * ideal  # what the lag costs (measured 2.1x)
    assert aware < 0.75 * default
    assert aware < 1.1 * ideal


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")
def test_c_export_of_the_lag_aware_controller_equals_casadi(tmp_path):
    from smehs_sym import codegen as cg

    c = bstdndo_controller(pressure_sensor_lag=TAU)
    gen = cg.generate_c(c, tmp_path / "gen", prefix="smehs", precision="double")
    lib = cg.build_shared_library(gen, tmp_path / "libsmehs.so")
    ext = ca.external("smehs_ctrl_step", str(lib))
    rng = np.random.default_rng(5)
    n = 200
    xc0 = np.array(c.init([0.1, 8e6, 2.5e6], [0.1, 2.5e6], c.parameters)).ravel()
    xc = xc0 * (1 + 0.05 * rng.standard_normal((n, xc0.size)))
    y = np.column_stack([rng.uniform(0.0, 0.28, n), rng.uniform(-0.1e6, 23e6, n),
                         rng.uniform(-0.1e6, 23e6, n)])
    r = np.column_stack([rng.uniform(0.02, 0.26, n), rng.uniform(1e6, 5e6, n)])
    pc = np.tile(c.parameters[:, None], n)
    ref = c.step.map(n)(xc.T, y.T, r.T, pc)
    got = ext.map(n)(xc.T, y.T, r.T, pc)
    for a, b in zip(got, ref):
        a, b = np.array(a).T, np.array(b).T
        scale = np.max(np.abs(b), axis=0, keepdims=True) + 1e-300
        assert np.max(np.abs(a - b) / (np.abs(b) + scale)) <= 1e-12


@pytest.mark.slow
def test_monte_carlo_tells_bstdndo_the_data_sheet_lag_and_nobody_else():
    from smehs_sym.loop.rig_effects import RigEffects
    from smehs_sym.paper import monte_carlo as mc
    from smehs_sym.plant.params import PAPER_RIG

    s = mc.MonteCarloSettings(runs=1)
    assert s.sensor_lag() == RigEffects().pressure.time_constant
    assert mc.MonteCarloSettings(runs=1, tell_sensor_lag=False).sensor_lag() == 0.0
    assert mc.MonteCarloSettings(runs=1, effects=RigEffects.off()).sensor_lag() == 0.0
    told = mc._controllers("bstdndo", PAPER_RIG, 1e-3, 0.0, None, s.sensor_lag())
    assert "lag_p2_reading" in told["without_ads"].state_names
    assert "lag_p2_reading" not in told["tracking"].state_names
    cascade = mc._controllers("cascade", PAPER_RIG, 1e-3, 0.0, None, s.sensor_lag())
    assert not any(n.startswith("lag_") for n in cascade["without_ads"].state_names)



def test_a_short_sample_time_caps_the_lag_told_instead_of_aborting():
    # the default tell_sensor_lag must not make a short Ts refuse the run
    from smehs_sym.controllers.bstdndo import bstdndo_controller
    from smehs_sym.controllers.sensor_lag import MAX_LAG_RATIO
    from smehs_sym.paper import monte_carlo as mc

    s = mc.MonteCarloSettings(runs=1, sample_time=1e-4)
    assert s.sensor_lag() == pytest.approx(MAX_LAG_RATIO * 1e-4)
    bstdndo_controller(sample_time=1e-4, pressure_sensor_lag=s.sensor_lag())

def test_the_study_block_is_generated_from_the_numbers():
    from smehs_sym.paper.sensor_lag_study import (
        CONTROLLERS,
        LagCell,
        PerfectRigCheck,
        SensorLagStudy,
    )
    from smehs_sym.presentation.sensor_lag_table import BEGIN, END, sensor_lag_markdown

    def cells(name_swing):
        return tuple(LagCell(lag, n, swing * (1 + 1e3 * lag), 1e-3, 8e-3, 4e-3, 0)
                     for lag in (0.0, 1.5e-3) for n, swing in name_swing.items())

    swings = dict(zip(CONTROLLERS, (3e-3, 8e-3, 7e-3)))
    slow = tuple(LagCell(lag, "bstdndo_slow_pressure", 9e-3, 6e-3, 8e-3, 4e-3, 0)
                 for lag in (0.0, 1.5e-3))
    study = SensorLagStudy(cells(swings), cells(swings), 3, 0,
                           (PerfectRigCheck("bstdndo", False, 1.45, 0.1, 8e-3),), slow,
                           LagCell(1.5e-3, "bstdndo_lag_aware", 5e-3, 1e-3, 8e-3, 5e-3, 0))
    text = sensor_lag_markdown(study)
    assert text.startswith(BEGIN) and text.rstrip().endswith(END)
    assert "| 1.5 | 4 | 7.5 | 1 | 20 | 1 | 17.5 | 1 | 8 | 8 | 0/0/0 |" in text
    assert "told the lag 17.5 mm (0.88 x)" in text
    assert "mostly the rig's finite load release" in text


@pytest.mark.parametrize("args", [["--write", "/nonexistent/controllers.md"],
                                  ["--runs", "0"]])
def test_the_docs_generator_refuses_bad_arguments_in_one_line(args, monkeypatch, capsys):
    # In this process (the script's main with its argv): a subprocess paid 3-7 s of
    # imports per case in make test-fast for a check that computes nothing.
    import runpy
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parent.parent / "analysis" / "sensor_lag.py"
    main = runpy.run_path(str(script), run_name="sensor_lag_script")["main"]
    monkeypatch.setattr(sys, "argv", [str(script), *args])
    assert main() == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and args[0] in err
