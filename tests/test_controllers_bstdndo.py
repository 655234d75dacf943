"""Tests of the BSTDNDO controller (smehs_sym/controllers/bstdndo.py)."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from smehs_sym.controllers.bstdndo import BstdndoGains, bstdndo_controller
from smehs_sym.controllers.meter_out import MeterOutGains
from smehs_sym.plant.model import plant
from smehs_sym.plant.params import PAPER_RIG


@pytest.fixture(scope="module")
def tracking_controller():
    """BSTDNDO as in the paper's tracking experiment: valve 2 fully open (§5.2)."""
    return bstdndo_controller(meter_out="full_open")


@pytest.fixture(scope="module")
def regulating_controller():
    return bstdndo_controller(meter_out="regulate", ads_gain=2e4)


def _close_loop(ctrl, stepper, op, x_d, seconds, load=50e3, rig=PAPER_RIG):
    x = np.array(op.state, dtype=float)
    p = rig.to_vector()
    pc = ctrl.parameters
    measure = plant().measure
    xc = np.array(ctrl.init(measure(x), [x_d(0.0), 2.5e6], pc)).ravel()
    rows = []
    for k in range(int(round(seconds / ctrl.sample_time))):
        t = k * ctrl.sample_time
        u, xc, diag = ctrl.step(xc, measure(x), [x_d(t), 2.5e6], pc)
        u = np.array(u).ravel()
        x = np.array(stepper(x, [u[0], u[1], load, 0, 0, 0], p)).ravel()
        rows.append(np.concatenate([[t + ctrl.sample_time], x, u, np.array(diag).ravel()]))
    return np.array(rows)


def test_interface_names_and_sizes(tracking_controller) -> None:
    c = tracking_controller
    assert c.reference_names == ("x_d", "p2_set")
    assert c.step.size1_in(0) == len(c.state_names)
    assert c.step.size1_in(3) == len(c.parameter_names) == c.parameters.size
    assert c.step.size1_out(2) == len(c.diagnostic_names)
    for name in ("theta_i2", "theta_i3", "theta_o1", "v_hat", "a_hat", "p_d", "e1",
                 "fault", "saturated"):
        assert name in c.diagnostic_names
    # paper gains are the defaults, and the rig parameters close pc in field order
    index = dict(zip(c.parameter_names, c.parameters))
    assert (index["k1"], index["k2"], index["k3"], index["td_speed"]) == (55, 35, 230, 40)
    # the paper's observer gains are a preset; the defaults are faster (front end)
    assert (index["eta_i2"], index["eta_i3"], index["eta_o1"]) == (500, 300, 300)
    n = len(PAPER_RIG.to_vector())
    np.testing.assert_array_equal(c.parameters[-n:], PAPER_RIG.to_vector())
    # measurements only: the step Function takes y = (x_L, p1, p2), nothing else
    assert c.step.size1_in(1) == 3


def test_start_at_rest_puts_the_load_into_theta_i2(tracking_controller, op_point_50kN) -> None:
    c = tracking_controller
    y0 = plant().measure(op_point_50kN.state)
    xc0 = c.init(y0, [0.14, 2.5e6], c.parameters)
    _u, _xc, diag = c.step(xc0, y0, [0.14, 2.5e6], c.parameters)
    d = dict(zip(c.diagnostic_names, np.array(diag).ravel()))
    # at rest the net hydraulic force (p1·A1 − p2·A2 = 50 kN) is balanced by the
    # unknown load: θ_i2 = −f_L/m = −500 m/s² (independent: Table 1 mass, 50 kN)
    assert d["theta_i2"] == pytest.approx(-50e3 / 100.0, rel=1e-3)
    assert d["v_hat"] == pytest.approx(0.0, abs=1e-12)
    assert d["fault"] == 0.0


@pytest.mark.slow
def test_backstepping_with_perfect_knowledge_tracks_to_a_small_neighbourhood(
    tracking_controller, sampled_plant_stepper, op_point_50kN
) -> None:
    # Nominal = plant; sinusoid of 20 mm at 0.5 Hz about mid-stroke, 50 kN (§5.2 set-up).
    def x_d(t: float) -> float:
        return 0.14 + 0.02 * np.sin(np.pi * t)

    rows = _close_loop(tracking_controller, sampled_plant_stepper, op_point_50kN, x_d, 2.5)
    t, x_l = rows[:, 0], rows[:, 1]
    error = x_l - np.array([x_d(s) for s in t])
    # eq. (53): bounded in a small neighbourhood (measured 0.15 mm: the exact
    # derivatives leave the loop at its design speed).
    assert np.max(np.abs(error[t > 0.5])) < 0.5e-3
    assert np.max(np.abs(error[t > 1.5])) < 0.5e-3  # not growing
    assert np.all(np.abs(rows[:, 9:11]) <= 1.0)


def test_a_sample_time_that_makes_a_loop_piece_unstable_is_rejected() -> None:
    with pytest.raises(ValueError, match=r"'eta_i2' = 500.0 1/s .*unstable"):
        bstdndo_controller(sample_time=0.0041, ndo_method="euler", structure="paper")
    with pytest.raises(ValueError, match=r"'sample_time' = 0.0025 s is too long"):
        bstdndo_controller(sample_time=0.0025)  # the valves' sampling limit
    with pytest.raises(ValueError, match=r"'meter_in_valve_natural_frequency' = .* rad/s"):
        bstdndo_controller(sample_time=0.01, structure="paper", spool_model="rk4", td_substeps=4,
                           ndo_method="exact")  # the spool model's RK4
    with pytest.raises(ValueError, match=r"'td_speed_o' = 1000.0 1/s .*unstable"):
        bstdndo_controller(sample_time=0.005, meter_out_gains=MeterOutGains(td_speed=1e3),
                           structure="paper", spool_model="rk4", td_substeps=4,
                           ndo_method="exact")  # the discretisation before the lean defaults
    with pytest.raises(ValueError, match=r"'measurement_td_speed' = 300.0 1/s .*unstable"):
        bstdndo_controller(sample_time=0.02, spool_model_substeps=32, velocity_estimator="td",
                           structure="paper", ndo_method="exact", td_substeps=4)
    with pytest.raises(ValueError, match="sample_time"):
        bstdndo_controller(sample_time=0.0)
    with pytest.raises(ValueError, match=r"'k1' = -1.0 1/s"):
        bstdndo_controller(gains=BstdndoGains(k1=-1.0))
    with pytest.raises(ValueError, match="meter_out"):
        bstdndo_controller(meter_out="closed")
    with pytest.raises(ValueError, match="ads_gain"):
        bstdndo_controller(ads_gain=-1.0)


def test_with_parameters_validates_the_new_vector(tracking_controller) -> None:
    c = tracking_controller
    pc = c.parameters.copy()
    pc[c.parameter_names.index("k1")] = 60.0
    assert c.with_parameters(pc).parameters[c.parameter_names.index("k1")] == 60.0
    pc[c.parameter_names.index("td_speed")] = 1e5
    with pytest.raises(ValueError, match="'td_speed' = 100000.0 1/s"):
        c.with_parameters(pc)


def test_full_open_commands_valve_2_to_tank(tracking_controller, op_point_50kN) -> None:
    c = tracking_controller
    y0 = plant().measure(op_point_50kN.state)
    xc = c.init(y0, [0.14, 2.5e6], c.parameters)
    u, _xc, _d = c.step(xc, y0, [0.15, 2.5e6], c.parameters)
    assert float(u[1]) == -1.0


BAD = st.sampled_from([float("nan"), float("inf"), -float("inf"), 1e300, -1e300, 1e-300,
                       0.0, -5.0, 1e9])
GOOD_Y = st.tuples(st.floats(0.0, 0.28), st.floats(0.0, 2.2e7), st.floats(0.0, 2.2e7))


@settings(max_examples=25, deadline=None)
@given(sequence=st.lists(st.tuples(st.one_of(BAD, st.floats(0.0, 0.28)),
                                   st.one_of(BAD, st.floats(0.0, 2.2e7)),
                                   st.one_of(BAD, st.floats(0.0, 2.2e7)),
                                   st.one_of(BAD, st.floats(0.0, 0.28)),
                                   st.one_of(BAD, st.floats(0.0, 5e6))),
                         min_size=5, max_size=40))
def test_any_input_gives_finite_commands_in_range_and_a_finite_state(
    regulating_controller, sequence
) -> None:
    c = regulating_controller
    xc = np.array(c.init([0.14, 1.772e7, 2.5e6], [0.14, 2.5e6], c.parameters)).ravel()
    i_fault = c.diagnostic_names.index("fault")
    for x_l, p1, p2, x_d, p2_set in sequence:
        u, xc, diag = c.step(xc, [x_l, p1, p2], [x_d, p2_set], c.parameters)
        u, xc, diag = (np.array(v).ravel() for v in (u, xc, diag))
        assert np.all(np.isfinite(u)) and np.all(np.abs(u) <= 1.0)
        assert np.all(np.isfinite(xc))
        bad_y = not (-0.028 <= x_l <= 0.308 and -0.2e6 <= p1 <= 3.45e7
                     and -0.2e6 <= p2 <= 3.45e7)
        bad_r = not (np.isfinite(x_d) and np.isfinite(p2_set))
        assert diag[i_fault] == float(bad_y or bad_r)


def test_one_bad_sample_does_not_poison_the_state(regulating_controller) -> None:
    c = regulating_controller
    y, r = [0.14, 1.772e7, 2.5e6], [0.14, 2.5e6]
    xc0 = np.array(c.init(y, r, c.parameters)).ravel()
    _u, xc_good, _d = c.step(xc0, y, r, c.parameters)
    _u, xc_nan, d = c.step(xc0, [float("nan"), 1.772e7, 2.5e6], r, c.parameters)
    # the held measurement equals the good one, so the two states agree exactly,
    # except for the consecutive-fault counter
    keep = [k for k, n in enumerate(c.state_names) if n != "fault_count"]
    np.testing.assert_array_equal(np.array(xc_nan).ravel()[keep],
                                  np.array(xc_good).ravel()[keep])
    assert np.array(xc_nan).ravel()[c.state_names.index("fault_count")] == 1.0
    assert np.array(d).ravel()[c.diagnostic_names.index("fault")] == 1.0


def test_fallback_after_consecutive_faults_closes_valve_1(regulating_controller) -> None:
    c = regulating_controller
    y, r = [0.14, 1.772e7, 2.5e6], [0.2, 2.5e6]
    xc = c.init(y, r, c.parameters)
    limit = int(dict(zip(c.parameter_names, c.parameters))["fault_limit"])
    for k in range(limit + 2):
        u, xc, d = c.step(xc, [float("nan")] * 3, r, c.parameters)
        fallback = np.array(d).ravel()[c.diagnostic_names.index("fallback")]
        assert fallback == float(k + 1 >= limit)
    assert float(u[0]) == 0.0


def test_step_is_pure_sx_and_exportable(tracking_controller) -> None:
    # C-exportable: generation must succeed without Python callbacks.
    cg = ca.CodeGenerator("bstdndo_probe.c")
    cg.add(tracking_controller.step)
    assert "bstdndo_step" in cg.dump()
    assert not dataclasses.is_dataclass(tracking_controller.step)


@pytest.mark.parametrize(
    ("meter_out", "ads"),
    [("full_open", False), ("regulate", False), ("regulate", True)],
    ids=["valve2_open", "regulated", "regulated_with_ads"],
)
@pytest.mark.slow
def test_default_loop_is_stable_with_margin(meter_out, ads, op_point_50kN) -> None:
    # Sampled closed loop (plant RK4 over Ts + this step) at its fixed point near 140 mm,
    # 50 kN; the ADS gain is the damping experiment's default (experiments.py).
    from smehs_sym.loop.loop_check import sampled_loop_eigenvalues
    from smehs_sym.paper.constants import default_ads_gain

    c = bstdndo_controller(meter_out=meter_out,
                           ads_gain=default_ads_gain(PAPER_RIG) if ads else 0.0)
    check = sampled_loop_eigenvalues(c, op_point_50kN, PAPER_RIG, (0.14, 2.5e6), 50e3)
    # the design speed: the slowest loop mode decays at ≥ 25 1/s (measured 38.9 / 40.0 /
    # 39.8 1/s); the reference TD's own mode (−20 ± 35j, driven only by x_d) is not one
    assert check.slowest_decay_rate >= 25.0
    assert check.spectral_radius < 1.0


@pytest.mark.slow
def test_regulated_loop_rides_out_the_load_step_and_settles(
    sampled_plant_stepper, op_point_50kN
) -> None:
    # The damping experiment's disturbance (§5.3): 50 kN → 0 at t = 1 s, x_d held at
    # 140 mm, p2_set = 25 bar, ADS at its default gain. Independent plant stepper.
    from smehs_sym.paper.constants import default_ads_gain

    c = bstdndo_controller(meter_out="regulate", ads_gain=default_ads_gain(PAPER_RIG))
    x = np.array(op_point_50kN.state, dtype=float)
    measure, pc, p = plant().measure, c.parameters, PAPER_RIG.to_vector()
    xc = c.init(measure(x), [0.14, 2.5e6], pc)
    rows = []
    for k in range(2500):
        load = 50e3 if k * c.sample_time < 1.0 else 0.0
        u, xc, _d = c.step(xc, measure(x), [0.14, 2.5e6], pc)
        u = np.array(u).ravel()
        x = np.array(sampled_plant_stepper(x, [u[0], u[1], load, 0, 0, 0], p)).ravel()
        rows.append([x[0] - 0.14, x[3]])
    error, p2 = np.array(rows).T
    assert np.all(np.isfinite(error))
    assert np.max(np.abs(error[:1000])) < 1e-3  # start-up transient: measured 0.3 mm
    assert np.max(np.abs(error[500:1000])) < 1e-4  # at rest before the step
    # the plant alone swings 5.8 mm (valves frozen); measured 8.1 mm, back within ±1 mm
    # 0.1 s after the step
    assert np.max(np.abs(error)) < 1.6 * 5.84e-3
    assert np.max(np.abs(error[1250:])) < 1e-3  # settled within ±1 mm by 0.25 s
    assert p2[-1] == pytest.approx(2.5e6, rel=0.02)  # and p2 back at its set-point


def test_derivative_along_the_model_equals_finite_differences_of_the_plant_motion() -> None:
    # Second route: integrate plant().ode (no load, no disturbance: the nominal model)
    # a step ±h from a state and difference an expression of the plant signals.
    from smehs_sym.controllers.derivatives import SIGNALS, model_signals

    p = ca.DM(PAPER_RIG.to_vector())
    values = dict.fromkeys(SIGNALS, ca.SX(0))
    signals = model_signals(p, ca.SX(40.0), values)
    s = signals
    expression = (s["p1"] * s["x_L"] - 3e3 * s["v_L"] ** 2 + 1e6 * s["x_v1"] * s["p2"] / 1e7
                  + ca.sqrt(s["p1"] / 1e6))
    f_expr = ca.Function("e", [s.vector], [expression])
    f_ddt = ca.Function("de", [s.vector], [s.ddt(expression)])
    ode = plant().ode
    rng = np.random.default_rng(3)
    for _ in range(5):
        x = np.array([rng.uniform(0.05, 0.25), rng.uniform(-0.1, 0.1), rng.uniform(5e6, 18e6),
                      rng.uniform(1e6, 5e6), rng.uniform(-0.3, 0.3), rng.uniform(-5, 5),
                      rng.uniform(-0.3, 0.3), rng.uniform(-5, 5)])

        def moved(h: float, x=x) -> np.ndarray:  # RK4 over h of the plant, u = 0
            u = np.zeros(6)
            def f(z):
                return np.array(ode(z, u, p)).ravel()
            k1 = f(x)
            k2 = f(x + h / 2 * k1)
            k3 = f(x + h / 2 * k2)
            k4 = f(x + h * k3)
            return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

        h = 1e-7
        full = lambda z: np.concatenate([z, np.zeros(len(SIGNALS) - 8)])  # noqa: E731
        fd = (float(f_expr(full(moved(h)))) - float(f_expr(full(moved(-h))))) / (2 * h)
        assert float(f_ddt(full(x))) == pytest.approx(fd, rel=1e-5)


def test_the_velocity_channel_ndo_follows_a_load_at_its_own_eta() -> None:
    # A rod that starts accelerating at a0 = 5 m/s² with the pressures held (so the
    # nominal acceleration stays 0 on a rig without viscous friction): the unexplained
    # acceleration is disturbance, and θ̂_i2 must follow it through a first-order lag of
    # pole e^{−η·Ts}, one sample late (the second difference of the position is the
    # acceleration at the previous sample: a0/2 at the sample where it starts, a0 after),
    # with no overshoot.
    rig = dataclasses.replace(PAPER_RIG, viscous_friction=0.0)
    c = bstdndo_controller(rig, meter_out="full_open", ndo_method="exact")  # pole e^{−η·Ts}
    eta = c.parameters[c.parameter_names.index("eta_i2")]
    a1, a2 = rig.piston_area, rig.annulus_area
    p2 = 1e6
    p1 = p2 * a2 / a1  # no net force: nominal acceleration 0 at rest
    ts, a0, k0 = c.sample_time, 5.0, 10
    y0 = [0.14, p1, p2]
    xc = c.init(y0, [0.14, 2.5e6], c.parameters)
    theta = []
    for k in range(40):
        t = max(0.0, (k - k0) * ts)
        y = [0.14 + 0.5 * a0 * t * t, p1, p2]
        _u, xc, d = c.step(xc, y, [0.14, 2.5e6], c.parameters)
        theta.append(float(d[c.diagnostic_names.index("theta_i2")]))
    theta = np.array(theta)
    assert np.all(np.abs(theta[:k0]) < 1e-9)
    decay, expected, seen = np.exp(-eta * ts), [], 0.0
    for j in range(40 - k0 - 1):
        seen = decay * seen + (1 - decay) * (a0 / 2 if j == 0 else a0)
        expected.append(seen)
    np.testing.assert_allclose(theta[k0 + 1:], expected, atol=1e-6 * a0)
    assert np.max(theta) <= a0 * (1 + 1e-9)


@pytest.mark.slow
def test_the_estimates_recover_within_a_few_ms_of_the_50kN_load_drop() -> None:
    # The §5.3 experiment in CVODES: compare v̂, â, θ̂_i2 with the plant's own velocity,
    # acceleration (plant().ode at the sampled state and held inputs) and disturbance
    # (−f_L/m: the nominal model is the plant, so that is all it does not explain).
    from smehs_sym.loop.simulate import simulate
    from smehs_sym.paper.constants import default_ads_gain
    from smehs_sym.paper.scenarios import DAMPING_LOAD_STEP_TIME, damping_scenario

    # The bounds above were measured on the law without the overshoot guard (the guard
    # clamps u1 after the drop, and the trajectory the estimator sees is another one).
    run = simulate(bstdndo_controller(ads_gain=default_ads_gain(), overshoot_guard=None),
                   damping_scenario())
    ode, p = plant().ode, PAPER_RIG.to_vector()
    n = run.commands.shape[0]
    held = np.column_stack([run.commands, run.load_force, np.zeros((n, 3))])
    acceleration = np.array([float(ode(run.states[k], held[k], p)[1]) for k in range(n)])
    v_error = np.abs(run.signal("v_hat") - run.signal("v_L")[:-1])
    a_error = np.abs(run.signal("a_hat") - acceleration)
    theta_error = np.abs(run.signal("theta_i2") + run.load_force / PAPER_RIG.moving_mass)
    k = int(round(DAMPING_LOAD_STEP_TIME / run.sample_time))
    before = slice(300, k)
    assert v_error[before].max() < 1e-3 and a_error[before].max() < 0.1

    def worst(error: np.ndarray, ms: int) -> float:  # from ms after the drop on
        return float(error[k + ms:k + 300].max())

    # Measured (η_i2 = 500 1/s): from 5 ms on 0.048 m/s and 55 m/s² (11 % of the
    # 500 m/s² step), from 10 ms on 0.0099 m/s and 2.4 m/s² (0.5 %), from 20 ms on
    # 0.3 mm/s and 0.09 m/s².
    assert worst(v_error, 5) < 0.06 and worst(a_error, 5) < 70.0
    assert worst(v_error, 10) < 0.015 and worst(a_error, 10) < 5.0
    assert worst(theta_error, 10) < 5.0 and worst(theta_error, 20) < 0.5


@pytest.mark.slow
def test_sample_times_from_0_2_to_2_ms_give_a_stable_loop_at_the_design_speed(
        op_point_50kN) -> None:
    from smehs_sym.loop.loop_check import sampled_loop_eigenvalues
    from smehs_sym.paper.constants import default_ads_gain

    for ts in (2e-4, 5e-4, 2e-3):
        c = bstdndo_controller(meter_out="regulate", ads_gain=default_ads_gain(),
                               sample_time=ts)
        check = sampled_loop_eigenvalues(c, op_point_50kN, PAPER_RIG, (0.14, 2.5e6), 50e3,
                                         substeps=max(4, round(10 * ts / 1e-3)))
        assert check.slowest_decay_rate >= 15.0  # measured 33.7 / 38.9 / 33.2 1/s


def test_the_paper_literal_structure_is_still_available(op_point_50kN) -> None:
    from smehs_sym.controllers.presets import paper_literal_bstdndo

    c = paper_literal_bstdndo(meter_out="full_open")
    for name in ("td_alpha1", "td_alpha4", "ndo_theta_i2", "obs_disturbance"):
        assert name in c.state_names  # TD-filtered α̇, the ESO front end
    assert "e5" in c.diagnostic_names
    index = dict(zip(c.parameter_names, c.parameters))
    assert (index["eta_i2"], index["eta_i3"], index["eta_o1"]) == (200, 100, 100)


@pytest.mark.slow
@pytest.mark.parametrize("preset", ["default", "paper_gains"])
def test_slowest_loop_mode_over_stroke_and_load(preset) -> None:
    # Issue 10: at 50, 140, 250 mm x 0, 25, 50 kN, valve 2 open and regulated, K_a = 0 and
    # the default K_a, the sampled loop's slowest mode (the reference TD's own pair not
    # counted) decays at >= 15 1/s at the paper's gains and >= 25 1/s at the defaults
    # (measured 34.1-43.4 and 34.1-43.3 1/s). With valve 2 open and no load the rod has
    # no force to retract it (both chambers near tank pressure) and the loop has no
    # fixed point at 50 and 250 mm: those two points are checked to be that, not hidden.
    from smehs_sym.controllers.presets import PAPER_FRONT_END
    from smehs_sym.loop.loop_check import sampled_loop_eigenvalues
    from smehs_sym.paper.constants import default_ads_gain
    from smehs_sym.plant.operating_point import solve_operating_point

    front_end = PAPER_FRONT_END if preset == "paper_gains" else None
    bound = 15.0 if preset == "paper_gains" else 25.0
    rates, no_fixed_point = [], []
    for meter_out, ka in (("full_open", 0.0), ("regulate", 0.0),
                          ("regulate", default_ads_gain())):
        kwargs = {"front_end": front_end} if front_end is not None else {}
        c = bstdndo_controller(meter_out=meter_out, ads_gain=ka, **kwargs)
        for x in (0.05, 0.14, 0.25):
            for load in (0.0, 25e3, 50e3):
                op = solve_operating_point(x, 0.0, load, 2.5e6, PAPER_RIG)
                try:
                    check = sampled_loop_eigenvalues(c, op, PAPER_RIG, (x, 2.5e6), load)
                except ValueError:
                    no_fixed_point.append((meter_out, x, load))
                    continue
                rates.append(check.slowest_decay_rate)
    assert min(rates) >= bound
    assert all(m == "full_open" and load == 0.0 for m, _x, load in no_fixed_point)
    assert len(rates) >= 25


def test_a_reference_at_the_stroke_end_is_held_off_the_end_stop() -> None:
    # x_d = 0.1 mm: the end stop is a contact, not a position to hold (it drove the rod
    # into the stop with the cap side at relief): x_d is kept stroke_margin = 1 mm inside.
    from smehs_sym.loop.scenarios import Constant, PiecewiseConstant, PiecewiseLinear, Scenario
    from smehs_sym.loop.simulate import simulate

    sc = Scenario("end", 1.0, {"x_d": PiecewiseLinear((0, 0.2, 0.5), (0.02, 0.02, 1e-4)),
                               "p2_set": Constant(2.5e6)},
                  PiecewiseConstant((0.0,), (20e3,)), 2.5e6)
    run = simulate(bstdndo_controller(), sc, solver="rk4", compiled=True)
    assert run.signal("x_L")[-1] == pytest.approx(1e-3, abs=2e-5)
    assert run.signal("p1").max() < PAPER_RIG.relief_pressure
