"""Tests of the modes, damping maps and the damping study: damp vs eig, hydraulic mode,
closed form, sweeps, study."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from smehs_sym.linear import damping_map as dmap
from smehs_sym.linear import linearize as lin
from smehs_sym.linear import modes
from smehs_sym.paper import damping_study as ds
from smehs_sym.paper import derivation as dv
from smehs_sym.plant.operating_point import OperatingPointError, solve_operating_point
from smehs_sym.plant.params import PAPER_RIG
from smehs_sym.presentation import narrative

P2 = 2.5e6  # meter-out pressure of the damping maps, Pa


@pytest.fixture(scope="module")
def study():
    return ds.damping_study()


@settings(max_examples=20, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(
    beta=st.floats(5e8, 1.6e9), v01=st.floats(5e-5, 5e-4), mass=st.floats(20.0, 2000.0),
    b=st.floats(0.0, 8000.0), diameter=st.floats(0.04, 0.1), rod_ratio=st.floats(0.3, 0.8),
    kc0=st.floats(0.0, 1e-11), leak=st.floats(0.0, 2e-13), flow=st.floats(2e-4, 2e-3),
    position_frac=st.floats(0.05, 0.95), p1_frac=st.floats(0.2, 0.85),
    velocity=st.one_of(st.just(0.0), st.floats(1e-3, 0.05)), added_mass_ratio=st.floats(-0.8, 5.0),
)
@pytest.mark.slow
def test_reduced_linearisation_equals_sympy_closed_form(
        beta, v01, mass, b, diameter, rod_ratio, kc0, leak, flow, position_frac, p1_frac,
        velocity, added_mass_ratio):
    rig = PAPER_RIG.replace(
        bulk_modulus=beta, dead_volume_cap=v01, moving_mass=mass, viscous_friction=b,
        piston_diameter=diameter, rod_diameter=rod_ratio * diameter,
        valve_null_pressure_coefficient=kc0, cross_port_leakage=leak,
        meter_in_rated_flow=flow, meter_out_rated_flow=0.6 * flow)
    p2 = 2.5e6
    load = p1_frac * rig.supply_pressure * rig.piston_area - p2 * rig.annulus_area
    position = position_frac * rig.stroke
    op = solve_operating_point(position, velocity * flow / 1e-3, load, p2, rig)
    ka = added_mass_ratio * mass / rig.annulus_area
    w, z, s = ds.closed_form_mode(op, ka)
    for model in (lin.ideal_ads_model(op, ka=ka), lin.reduced_model_with_ads(op, ka=ka)):
        mode = modes.analyze_damping(model).hydraulic
        assert mode.natural_frequency == pytest.approx(w, rel=1e-9)
        assert mode.damping_ratio == pytest.approx(z, rel=1e-9)
        assert mode.decay_rate == pytest.approx(s, rel=1e-9)
    # Without ADS: the reduced meter-in model against the closed form of eq. (8).
    w0, z0, _ = dv.derive().evaluator("meter_in")(*ds.linear_coefficients(op).arguments(0.0))
    mode0 = modes.analyze_damping(lin.reduced_meter_in_model(op)).hydraulic
    assert mode0.natural_frequency == pytest.approx(float(w0), rel=1e-9)
    assert mode0.damping_ratio == pytest.approx(float(z0), rel=1e-9)


@pytest.mark.parametrize("which", ["op_point_50kN", "op_point_extending"])
def test_damp_agrees_with_numpy_eigenvalues_of_the_casadi_jacobian(which, request):
    op = request.getfixturevalue(which)
    model = lin.linearize_plant(op)
    an = modes.analyze_damping(model)
    a = np.array(lin.plant_jacobian_function()(op.state, op.inputs,
                                               op.rig.to_vector())[0])
    eig = np.linalg.eigvals(a)
    scale = np.max(np.abs(eig))
    for p in an.poles:
        assert np.min(np.abs(eig - p)) <= 1e-12 * scale
    for p, wn, z in zip(an.poles, an.natural_frequencies, an.damping_ratios):
        assert wn == pytest.approx(abs(p), rel=1e-12, abs=1e-12 * scale)
        if abs(p) > 1e-9 * scale:
            assert z == pytest.approx(-p.real / abs(p), rel=1e-12)


def test_hydraulic_mode_is_not_a_valve_mode(op_point_50kN):
    """Full plant, valve 2 fixed: the hydraulic pair is the two-chamber oscillation."""
    full = modes.analyze_damping(lin.linearize_plant(op_point_50kN)).hydraulic
    two = modes.analyze_damping(lin.two_chamber_model(op_point_50kN)).hydraulic
    assert full.natural_frequency == pytest.approx(two.natural_frequency, rel=1e-9)
    assert full.oscillatory
    wv1 = op_point_50kN.rig.meter_in_valve_natural_frequency
    assert abs(full.natural_frequency - wv1) > 0.1 * wv1


def test_overdamped_mode_is_reported_as_a_real_pair():
    # A quadratic factor (s + 1)(s + 9) and an integrator: ω = 3, ζ = 5/3.
    a = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, -9.0, -10.0]])
    found = modes.hydraulic_modes(a, ("x_L", "v_L", "p1"))
    assert not found.oscillatory[0]
    assert found.omega[0] == pytest.approx(3.0)
    assert found.zeta[0] == pytest.approx(5 / 3)
    assert found.decay_rate[0] == pytest.approx(5.0)


def test_damping_map_equals_per_point_analysis():
    ka = [0.0, 3e4, 1.2e5]
    pos, loads, vel = [0.05, 0.2], [10e3, 45e3], [0.0, 0.04]
    for route, bw in (("ideal", None), ("pressure_loop", 700.0), ("full", 300.0)):
        fast = dmap.damping_map(ka, pos, loads, vel, route=route, pressure_bandwidth=bw, p2=P2)
        slow = dmap.damping_map_per_point(ka, pos, loads, vel, route=route,
                                        pressure_bandwidth=bw, p2=P2)
        assert fast.omega.shape == (3, 2, 2, 2)
        assert np.all(np.isfinite(fast.omega)) and np.all(np.isfinite(fast.zeta))
        np.testing.assert_allclose(fast.omega, slow.omega, rtol=1e-9)
        np.testing.assert_allclose(fast.zeta, slow.zeta, rtol=1e-9)
        np.testing.assert_allclose(fast.decay_rate, slow.decay_rate, rtol=1e-9)
        np.testing.assert_array_equal(fast.stable, slow.stable)
    # One point by hand: the map's (1, 0, 1, 1) entry is ideal_ads_model at that point.
    op = solve_operating_point(0.05, 0.04, 45e3, 2.5e6)
    h = modes.analyze_damping(lin.ideal_ads_model(op, ka=3e4)).hydraulic
    ideal = dmap.damping_map(ka, pos, loads, vel, p2=P2)
    assert ideal.omega[1, 0, 1, 1] == pytest.approx(h.natural_frequency, rel=1e-9)


def test_damping_map_splits_a_long_ka_axis_without_mixing_points(monkeypatch):
    # K_a axis longer than one mapped call takes: split into calls of 2 (and one of 1);
    # every (K_a, position, load, velocity) entry must still be its own point's mode.
    monkeypatch.setattr(dmap, "KA_PER_CALL", 2)
    ka = [0.0, 1e4, 3e4, 6e4, 1.2e5]
    pos, loads, vel = [0.05, 0.15, 0.2], [10e3, 45e3], [0.04]
    fast = dmap.damping_map(ka, pos, loads, vel, p2=P2)
    slow = dmap.damping_map_per_point(ka, pos, loads, vel, p2=P2)
    assert len({float(w) for w in fast.omega.ravel()}) == fast.omega.size  # all distinct
    np.testing.assert_allclose(fast.omega, slow.omega, rtol=1e-9)
    np.testing.assert_allclose(fast.zeta, slow.zeta, rtol=1e-9)


def test_damping_map_bad_input():
    with pytest.raises(ValueError, match="effective mass"):
        dmap.damping_map([-1e6], [0.1], [1e4], [0.0], p2=P2)
    with pytest.raises(OperatingPointError, match="outside the stroke"):
        dmap.damping_map([0.0], [0.1, 0.3], [1e4], [0.0], p2=P2)
    with pytest.raises(OperatingPointError, match="supply"):
        dmap.damping_map([0.0], [0.1], [1e6], [0.0], p2=P2)
    with pytest.raises(ValueError, match="route"):
        dmap.damping_map([0.0], [0.1], [1e4], [0.0], route="magic", p2=P2)
    with pytest.raises(ValueError, match="positions"):
        dmap.damping_map([0.0], [float("nan")], [1e4], [0.0], p2=P2)
    with pytest.raises(ValueError, match="pressure_bandwidth"):
        dmap.damping_map([0.0], [0.1], [1e4], [0.0], route="full", p2=P2)


def test_study_exact_routes_agree_and_paper_columns_are_as_printed(study):
    c = study.coefficients
    w9 = c.A_1 * math.sqrt(c.beta_e / (c.V_1 * c.m))  # eq. (9), typed from the paper
    z10 = c.K_c / (2 * c.A_1) * math.sqrt(c.beta_e * c.m / c.V_1)  # eq. (10)
    for r in study.rows:
        for key in ("omega_sympy", "omega_reduced"):
            assert getattr(r, key) == pytest.approx(r.omega_dae, rel=1e-9)
        for key in ("zeta_sympy", "zeta_reduced"):
            assert getattr(r, key) == pytest.approx(r.zeta_dae, rel=1e-9)
        assert r.omega_eq15 == pytest.approx(w9 * c.m / (c.m + r.added_mass), rel=1e-12)
        assert r.zeta_eq16 == pytest.approx(z10 * (c.m + r.added_mass) / c.m, rel=1e-12)
        flagged = {k for k, _ in r.disagreements}
        assert not flagged & {"omega_sympy", "omega_reduced", "zeta_sympy", "zeta_reduced"}
        for key, ref in ds._COMPARED:
            value = getattr(r, key)
            if value is not None and abs(value / getattr(r, ref) - 1) > ds.DISAGREEMENT:
                assert key in flagged
        assert r.added_mass == pytest.approx(r.ka * PAPER_RIG.annulus_area)
    base = study.rows[0]
    assert base.ka == 0.0 and base.zeta_eq14 is None
    assert "zeta_eq16" in {k for k, _ in base.disagreements}  # b ignored by eq. (10)


@pytest.mark.slow
def test_conclusions_are_computed_from_the_numbers(study):
    text = narrative.conclusions(study)
    assert any("sqrt(m/(m+m_a))" in s for s in text)
    assert any(f"{study.rows[0].zeta_dae:.4g}" in s for s in text)
    no_friction = ds.damping_study(position=0.1, load=20e3,
                                   rig=PAPER_RIG.replace(viscous_friction=0.0))
    other = narrative.conclusions(no_friction)
    assert other != text
    assert any("higher damping ratio" in s for s in other)
    # The verdicts follow the numbers: with the rig's friction eq. (10) fails and holds
    # only for b = 0; on a frictionless rig both comparisons agree.
    assert any("eq. (10) holds only under assumption 1 (b = 0)" in s for s in text)
    assert any("eq. (10) holds with the model's friction and under assumption 1" in s
               for s in other)
    assert any("eq. (9) holds within 1%" in s for s in text)
    assert any("of eq. (15) = " in s and "does not hold" in s for s in text)


def test_stroke_minimum_positions(paper_rig):
    stroke = ds.stroke_study(np.linspace(0.01, 0.27, 6))
    P = paper_rig
    r = (P.annulus_area / P.piston_area) ** 1.5  # textbook: A1^3/V1^2 = A2^3/V2^2
    x_star = (P.dead_volume_rod + P.annulus_area * P.stroke - r * P.dead_volume_cap) / (
        P.annulus_area + r * P.piston_area)
    assert stroke.min_two_position == pytest.approx(x_star, rel=1e-2)
    assert stroke.min_single_position == pytest.approx(0.27)
    omegas = [row.omega_single for row in stroke.rows]
    assert omegas == sorted(omegas, reverse=True)
    for row in stroke.rows:
        assert row.omega_single == pytest.approx(row.omega_eq9, rel=2e-3)
        assert row.omega_two == pytest.approx(row.omega_two_lossless, rel=2e-3)


def test_study_bad_input():
    with pytest.raises(ValueError, match="effective mass"):
        ds.damping_study([0.0, -1e5])
    with pytest.raises(OperatingPointError, match="outside the stroke"):
        ds.damping_study(position=0.29)
    with pytest.raises(OperatingPointError):
        ds.damping_study(load=2e5)


def test_bandwidth_sweep_tends_to_ideal(op_point_50kN):
    rows = dmap.bandwidth_sweep([1e6], [5e4], op_point_50kN)
    assert rows[0].omega_loop == pytest.approx(rows[0].omega_ideal, rel=1e-4)


def test_least_damped_pair_of_the_full_loop(study):
    for r in study.rows:
        assert r.zeta_full_least <= r.zeta_full + 1e-12
        assert (r.zeta_full_least < 0) == (not r.full_stable)


def test_eq10_holds_without_friction(study):
    """Assumption 1 (b = 0, no leakage): the model's ζ_h equals eq. (10) exactly."""
    assert study.without_friction[0][1] == pytest.approx(study.zeta_eq10_without_friction,
                                                         rel=1e-9)
