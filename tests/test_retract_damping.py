"""Retraction: the retracting sympy closed forms against the python-control and CasADi
linearisations of the model at retracting operating points (roles swapped), and the
retracting operating point."""

from __future__ import annotations

import pytest

from smehs_sym.linear import retract as lr
from smehs_sym.linear.modes import analyze_damping
from smehs_sym.paper import derivation_retract as dr
from smehs_sym.paper import retract_damping as rd
from smehs_sym.plant.operating_point import (
    OperatingPointError,
    solve_retracting_operating_point,
)

# (velocity m/s, load N, p1 Pa): resisting the retraction, overrunning it, holding.
POINTS = [(-0.02, -30e3, 2.5e6), (-0.05, 10e3, 6e6), (0.0, -5e3, 1e6)]
ADDED_MASSES = [-40.0, 0.0, 50.0, 300.0]  # kg, K_a = m_a/A1
TOL = 1e-12


@pytest.fixture(scope="module", params=POINTS, ids=["resisting", "overrunning", "holding"])
def op(request, paper_rig):
    v, load, p1 = request.param
    return solve_retracting_operating_point(0.14, v, load, p1, paper_rig)


def test_operating_point_swaps_the_roles(op):
    assert op.velocity <= 0.0
    if op.velocity < 0.0:  # valve 2 feeds the rod side, valve 1 drains the cap side
        assert op.x_v2 > 0.0 > op.x_v1 and op.q2 > 0.0 > op.q1


@pytest.mark.parametrize("mass", ADDED_MASSES)
def test_sympy_equals_linearisation(op, mass):
    ka = lr.ka_from_added_mass_retract(mass, op.rig)
    w, z, s = rd.retract_closed_form_mode(op, ka)
    for model in (lr.retract_model_with_ads(op, ka), lr.ideal_ads_retract_model(op, ka)):
        mode = analyze_damping(model, hydraulic_states=lr.HYDRAULIC_STATES).hydraulic
        assert mode.oscillatory
        assert mode.natural_frequency == pytest.approx(w, rel=TOL)
        assert mode.damping_ratio == pytest.approx(z, rel=TOL)
        assert mode.decay_rate == pytest.approx(s, rel=TOL)


def test_sympy_without_ads_equals_the_reduced_model(op):
    w, z, _ = dr.derive_retract().evaluator("meter_in")(
        *rd.retract_coefficients(op).arguments(0.0))
    mode = analyze_damping(lr.reduced_retract_model(op),
                           hydraulic_states=lr.HYDRAULIC_STATES).hydraulic
    assert mode.natural_frequency == pytest.approx(float(w), rel=TOL)
    assert mode.damping_ratio == pytest.approx(float(z), rel=TOL)


def test_ads_on_p1_is_an_added_mass_of_ka_times_a1(op):
    ka = lr.ka_from_added_mass_retract(100.0, op.rig)
    a0 = lr.reduced_retract_model(op).A
    a = lr.ideal_ads_retract_model(op, ka).A
    ratio = op.rig.moving_mass / (op.rig.moving_mass + 100.0)
    assert a[1, 2] == pytest.approx(a0[1, 2] * ratio, rel=TOL)


@pytest.mark.parametrize("args, needle", [
    ((0.14, 0.01, -30e3, 2.5e6), "velocity <= 0"),
    ((0.14, -0.02, -60e3, 2.5e6), "no p1 within"),
    ((0.14, -0.02, 30e3, 2.5e6), "would hold it"),
    ((0.14, -0.02, 0.0, 3e7), "p1 = 3"),
])
def test_impossible_retracting_points(paper_rig, args, needle):
    with pytest.raises(OperatingPointError, match=needle):
        solve_retracting_operating_point(*args, paper_rig)


def test_bad_ka_names_the_retracting_effective_mass(op):
    with pytest.raises(ValueError, match=r"m \+ K_a\*A1"):
        lr.ideal_ads_retract_model(op, -op.rig.moving_mass / op.rig.piston_area * 1.01)


@pytest.mark.slow  # the report's retracting section built and written (3-9 s)
def test_report_blocks_write_the_retract_tables(tmp_path, paper_rig):
    from smehs_sym.presentation import build, document

    settings = build.ReportSettings(paper_rig, "test", True)
    blocks = build.retract_damping_blocks(settings, lambda _: None)
    document.write_report([document.Section("Damping", "damping", blocks)], ["test"],
                          tmp_path)
    md = (tmp_path / "index.md").read_text(encoding="utf-8")
    assert {p.stem for p in (tmp_path / "tables").glob("*.csv")} == {
        "damping_vs_ka_retract", "retract_forms"}
    assert "omega_h retracting is" in md and "A2^2/V2" in md


def test_full_model_feedback_law_on_p1(op):
    """u1 regulates p1: dv_v1/dt depends on p1 through K_p*(−1 − K_a*A1/m), with
    p1_ref = p1_set − K_a*a_L; the rows that do not see u1 are the plant's."""
    import numpy as np

    from smehs_sym.linear.linearize import linearize_plant

    bw, ka = 400.0, 3e4
    kp = lr.pressure_loop_gain_retract(op, bw)
    full = lr.full_ads_retract_model(op, ka=ka, bandwidth=bw)
    open_loop = linearize_plant(op)
    w1 = op.rig.meter_in_valve_natural_frequency
    m, a1 = op.rig.moving_mass, op.rig.piston_area
    want = w1**2 * kp * (-ka * (a1 / m) - 1)
    assert full.A[5, 2] == pytest.approx(want, rel=1e-12)
    rows = [k for k in range(8) if k != 5]
    np.testing.assert_allclose(full.A[rows], open_loop.A[rows], rtol=0, atol=0)
    with pytest.raises(ValueError, match="pressure_bandwidth"):
        lr.pressure_loop_gain_retract(op, 1e-3)
