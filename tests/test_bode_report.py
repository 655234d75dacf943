"""Tests of the Bode study (smehs_sym/paper/bode_study.py, its tables and figures in
smehs_sym/presentation/bode.py, its CLI smehs_sym/cli/study.py):
Bode data against direct evaluation, tables, CLI."""

from __future__ import annotations

import csv
import io
import json
import math

import control
import numpy as np
import pytest

from smehs_sym.cli import study as study_cli
from smehs_sym.cli.common import run_cli
from smehs_sym.linear import linearize
from smehs_sym.linear.frequency import resonance_peak
from smehs_sym.linear.modes import lightly_damped_pair
from smehs_sym.loop.linear_loop import linearized_loop
from smehs_sym.paper import bode_study
from smehs_sym.presentation import bode
from smehs_sym.presentation.table import Table

pytestmark = pytest.mark.slow  # linearises the sampled BSTDNDO loop at its equilibrium


@pytest.fixture(scope="module")
def analysis(paper_rig) -> bode_study.BodeAnalysis:
    return bode_study.bode_study(paper_rig, fast=True)


def _direct(A, B, C, D, s: complex, i: int, o: int) -> complex:
    n = A.shape[0]
    return complex(C[o] @ np.linalg.solve(s * np.eye(n) - A, B[:, i]) + D[o, i])


def test_operating_point_is_the_papers(analysis) -> None:
    op = analysis.operating_point
    assert (op.position, op.load_force, op.p2) == (0.14, 50e3, 2.5e6)
    assert op.p1 == pytest.approx(17.72e6, rel=1e-3)


@pytest.mark.parametrize("which", ["valve_to_position", "compliance"])
def test_bode_magnitudes_agree_with_c_inverse_si_minus_a_b(analysis, which) -> None:
    """|C (jωI − A)^{-1} B + D| of the plant linearisation at a few plotted frequencies."""
    fr = getattr(analysis, which)
    lin = linearize.linearize_plant(analysis.operating_point)
    i = lin.inputs.index(fr.input_name)
    o = lin.outputs.index(fr.output_name)
    for k in (0, 37, 75, 110, len(fr.omega) - 1):
        g = _direct(lin.A, lin.B, lin.C, lin.D, 1j * fr.omega[k], i, o)
        assert fr.magnitude[k] == pytest.approx(abs(g), rel=1e-8)
        dphi = (fr.phase_deg[k] - math.degrees(np.angle(g)) + 180) % 360 - 180
        assert abs(dphi) < 1e-6


def test_ads_compliance_agrees_with_closing_p2_by_hand(analysis) -> None:
    """With p2 = K_a·s²·x_L: X/F = H_f / (1 − K_a s² H_p), H from the reduced model."""
    red = linearize.reduced_meter_in_model(analysis.operating_point)
    io_f, io_p = red.inputs.index("f_L"), red.inputs.index("p2")
    ox = red.outputs.index("x_L")
    for ka, fr in analysis.compliance_ads:
        for k in (5, 60, 100, 140):
            s = 1j * fr.omega[k]
            hf = _direct(red.A, red.B, red.C, red.D, s, io_f, ox)
            hp = _direct(red.A, red.B, red.C, red.D, s, io_p, ox)
            assert fr.magnitude[k] == pytest.approx(abs(hf / (1 - ka * s**2 * hp)), rel=1e-7)
    assert [ka for ka, _ in analysis.compliance_ads][0] == 0.0
    assert len(analysis.compliance_ads) == len(bode_study.ADDED_MASSES_KG)


def test_ads_lowers_the_resonance_frequency(analysis) -> None:
    """Eq. (13)/(15): the added mass K_a·A2 lowers the hydraulic eigenfrequency."""
    peaks = [resonance_peak(fr)[0] for _, fr in analysis.compliance_ads]
    assert all(b < a for a, b in zip(peaks, peaks[1:]))
    # and the peak is the hydraulic mode of each ideal-ADS linearisation (grid spacing)
    for (ka, _), f in zip(analysis.compliance_ads, peaks):
        pair = lightly_damped_pair(
            linearize.ideal_ads_model(analysis.operating_point, ka=ka).poles())
        assert f == pytest.approx(abs(pair[0]) / (2 * math.pi), rel=0.05)


def test_hydraulic_pair_is_the_lightly_damped_mode(analysis) -> None:
    pair = analysis.hydraulic_poles
    assert pair.shape == (2,)
    f = abs(pair[0]) / (2 * math.pi)
    # eq. (9)-type estimate with both chambers: ω² = β(A1²/V1 + A2²/V2)/m
    p = analysis.operating_point.rig
    v1 = p.dead_volume_cap + p.piston_area * 0.14
    v2 = p.dead_volume_rod + p.annulus_area * (p.stroke - 0.14)
    w = math.sqrt(p.bulk_modulus * (p.piston_area**2 / v1 + p.annulus_area**2 / v2)
                  / p.moving_mass)
    assert f == pytest.approx(w / (2 * math.pi), rel=0.05)


def test_table_formats_round_trip() -> None:
    t = Table("t", "a table", ("a [m]", "b", "c"),
              ((np.float64(1.5), "x|y", True), (math.inf, "z", False),
               (math.nan, "w", np.bool_(True))))
    assert t.header == ("a [m]", "b", "c") and t.columns[0].unit == "m"
    rows = list(csv.reader(io.StringIO(t.format("csv"))))
    assert rows[0] == ["a [m]", "b", "c"]
    assert float(rows[1][0]) == 1.5 and rows[2][0] == "inf" and rows[3][0] == "nan"
    data = json.loads(t.format("json"))
    assert [(c["name"], c["title"], c["unit"]) for c in data["columns"]] == [
        ("a", "a", "m"), ("b", "b", ""), ("c", "c", "")]
    assert data["rows"][0] == [1.5, "x|y", True]
    assert data["rows"][1][0] == "inf" and data["rows"][2][0] is None
    grid = t.markdown_grid().splitlines()
    assert len(grid) == 5 and "x\\|y" in grid[2]
    assert t.format("markdown").startswith("**a table**")
    assert "a table" in t.format("text")
    with pytest.raises(ValueError, match="unknown table format 'xml'"):
        t.format("xml")
    with pytest.raises(ValueError, match="row 0 has 1 cells"):
        Table("u", "bad", ("a", "b"), ((1.0,),))


def test_tables_and_figures_have_units_and_legends(analysis) -> None:
    comp = bode.compliance_table(analysis)
    assert len(comp.rows) == 1 + len(analysis.compliance_ads)
    assert all("[" in h for h in comp.header[1:])
    figs = bode.figures(analysis)
    assert {n for n, _, _ in figs} >= {"bode_valve_to_position", "bode_compliance"}
    for _name, caption, fig in figs:
        assert caption
        ax_m, ax_p = fig.axes[:2]
        assert "[" in ax_m.get_ylabel() and "[" in ax_p.get_ylabel()
        assert ax_p.get_xlabel() == "frequency [Hz]"
        assert ax_m.get_legend() is not None


def test_cli_prints_json_tables(capsys) -> None:
    assert study_cli.bode(["--format", "json", "--fast"]) == 0
    doc = json.loads(capsys.readouterr().out)  # one document
    assert doc["schema"] == "smehs-sym/1" and doc["command"] == "smehs-sym bode"
    assert [t["name"] for t in doc["tables"]] == ["margins", "compliance_resonance"]


def test_cli_bad_parameter_file_is_one_clear_error(tmp_path, capsys) -> None:
    bad = tmp_path / "rig.toml"
    bad.write_text("[rig]\nbulk_modulus = -1.0\n")
    assert run_cli(study_cli.bode, ["--params", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bulk_modulus" in err[0] and "Pa" in err[0]


@pytest.fixture(scope="module")
def paper_loop(analysis):
    """The paper-gain BSTDNDO (+ p2 regulator) loop, linearised at its equilibrium.

    On the paper rig the loop's equilibrium exists: a LookupError from its search is a
    failure of the tests that use it, never a skip."""
    name, ctrl = bode_study.paper_controllers(analysis.operating_point.rig)[0]
    lin, sl = linearized_loop(analysis.operating_point, ctrl)
    return ctrl, lin, sl


def test_equilibrium_of_the_loop_gives_the_plants_steady_command(analysis, paper_loop) -> None:
    ctrl, lin, _ = paper_loop
    op = analysis.operating_point
    np.testing.assert_allclose(lin.command, op.inputs[:2], rtol=0, atol=1e-7)
    nxt = np.array(ctrl.step(lin.state, lin.measurement, lin.reference,
                             ctrl.parameters)[1]).ravel()
    # per entry, relative to the size that entry takes at start-up or at equilibrium
    init = np.array(ctrl.init(lin.measurement, lin.reference, ctrl.parameters)).ravel()
    scale = np.maximum(1.0, np.maximum(np.abs(init), np.abs(lin.state)))
    assert np.max(np.abs(nxt - lin.state) / scale) < 1e-7


def test_sampled_loop_poles_agree_with_an_rk4_jacobian_of_the_loop(analysis, paper_loop) -> None:
    """Second route: casadi.jacobian of (controller step, then the nonlinear plant
    integrated over Ts by RK4 with the command held) at the loop's equilibrium."""
    import casadi as ca

    from smehs_sym.linear.locus import PoleLocus, locus_distance
    from smehs_sym.plant.model import plant

    ctrl, lin, sl = paper_loop
    op = analysis.operating_point
    f = plant()
    x = ca.SX.sym("x", 8)
    xc = ca.SX.sym("xc", len(lin.state))
    u, xc_next, _ = ctrl.step(xc, f.measure(x), ca.DM(lin.reference), ca.DM(ctrl.parameters))
    inputs = ca.vertcat(u, op.load_force, 0, 0, 0)
    pv = ca.DM(op.rig.to_vector())
    n_sub = 40
    h, xk = ctrl.sample_time / n_sub, x
    for _ in range(n_sub):
        k1 = f.ode(xk, inputs, pv)
        k2 = f.ode(xk + h / 2 * k1, inputs, pv)
        k3 = f.ode(xk + h / 2 * k2, inputs, pv)
        k4 = f.ode(xk + h * k3, inputs, pv)
        xk = xk + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    z = ca.vertcat(x, xc)
    jac = ca.Function("loop_rk4_jacobian", [z], [ca.jacobian(ca.vertcat(xk, xc_next), z)])
    m = np.array(jac(np.concatenate([op.state, lin.state])))
    rk4 = np.linalg.eigvals(m)
    ours = np.asarray(sl.closed_loop.poles())
    a = PoleLocus("k", "1", np.array([1.0]), ours[None, :], ctrl.sample_time)
    b = PoleLocus("k", "1", np.array([1.0]), rk4[None, :], ctrl.sample_time)
    assert locus_distance(a, b) < 1e-6
    assert (np.max(np.abs(ours)) < 1) == (np.max(np.abs(rk4)) < 1)


def test_margins_table_reports_the_paper_gain_loops(analysis, paper_loop) -> None:
    assert not analysis.loop_unavailable, analysis.loop_unavailable
    t = bode.margins_table(analysis)
    assert len(t.rows) == len(analysis.loops) == 2
    for lp, row in zip(analysis.loops, t.rows):
        assert row[0] == lp.name and row[1] == 1.0
    # the first row is the paper-gain loop without ADS: |L| = 1 at its gain crossover,
    # and the phase there is the phase margin
    _, _, sl = paper_loop
    m = analysis.loops[0].margins
    g = complex(np.squeeze(control.frequency_response(sl.loop, [m.gain_crossover]).complex))
    assert abs(g) == pytest.approx(1.0, rel=1e-6)
    assert (math.degrees(np.angle(g)) % 360.0) - 180.0 == pytest.approx(m.phase_margin_deg,
                                                                        abs=1e-6)


def test_closed_loop_compliance_is_the_f_l_channel_of_the_sampled_loop(analysis,
                                                                       paper_loop) -> None:
    assert not analysis.loop_unavailable, analysis.loop_unavailable
    _, _, sl = paper_loop
    c = analysis.loops[0].compliance
    cl = sl.closed_loop
    i, o = cl.input_labels.index("f_L"), cl.output_labels.index("x_L")
    for k in (3, 70, 140):
        z = np.exp(1j * c.omega[k] * sl.sample_time)
        g = _direct(cl.A, cl.B, cl.C, cl.D, z, i, o)
        assert c.magnitude[k] == pytest.approx(abs(g), rel=1e-8)
    # integral action of the observers: the static load is rejected
    assert c.magnitude[0] < analysis.compliance.magnitude[0]
    names = [n for n, _, _ in bode.figures(analysis)]
    assert "bode_closed_loop_compliance" in names
