"""Tests of the root-locus study (smehs_sym/paper/locus_study.py, its tables and figures in
smehs_sym/presentation/locus.py, its CLI smehs_sym/cli/study.py):
the K_a locus by two routes, plant loci, CLI."""

from __future__ import annotations

import csv
import io
import math

import numpy as np
import pytest

from smehs_sym.cli import study as study_cli
from smehs_sym.cli.common import run_cli
from smehs_sym.linear import linearize
from smehs_sym.linear.locus import locus_distance, parameter_locus
from smehs_sym.paper import locus_study
from smehs_sym.presentation import locus

pytestmark = pytest.mark.slow  # sweeps the sampled loop over the gains


@pytest.fixture(scope="module")
def analysis(paper_rig) -> locus_study.LocusAnalysis:
    return locus_study.locus_study(paper_rig, fast=True)


def test_ka_parameter_locus_and_python_control_root_locus_coincide(analysis) -> None:
    assert analysis.ka_distance < 1e-8
    assert locus_distance(analysis.ka_parameter, analysis.ka_root_locus) < 1e-8
    assert analysis.ka_parameter.values[0] == 0.0
    assert analysis.ka_parameter.poles.shape == analysis.ka_root_locus.poles.shape


def test_ka_loop_gain_is_minus_s2_xl_over_p2(analysis) -> None:
    """G(jω) = −(jω)²·X_L/P2 of the reduced model, evaluated by hand."""
    op = analysis.operating_point
    g = locus_study.ads_loop_gain_system(op)
    red = linearize.reduced_meter_in_model(op)
    i, o = red.inputs.index("p2"), red.outputs.index("x_L")
    for w in (10.0, 300.0, 2000.0):
        s = 1j * w
        xp = complex(red.C[o] @ np.linalg.solve(s * np.eye(3) - red.A, red.B[:, i]))
        lib = complex(np.squeeze(g(s)))
        assert lib == pytest.approx(-(s**2) * xp, rel=1e-8)


def test_ka_locus_matches_a_third_route_python_control_feedback(analysis) -> None:
    """linearize's reduced-model-with-feedback route gives the same poles."""
    op = analysis.operating_point
    third = parameter_locus(lambda ka: linearize.reduced_model_with_ads(op, ka=ka).A,
                            analysis.ka_parameter.values, "K_a", linearize.KA_UNIT)
    assert locus_distance(analysis.ka_parameter, third) < 1e-8


def test_a_wrongly_scaled_gain_would_be_detected(analysis) -> None:
    op = analysis.operating_point
    wrong = parameter_locus(lambda ka: linearize.ideal_ads_model(op, ka=1.2 * ka).A,
                            analysis.ka_parameter.values, "K_a", linearize.KA_UNIT)
    assert locus_distance(analysis.ka_root_locus, wrong) > 1e-3


def test_ka_lowers_the_hydraulic_frequency_as_eq_15_says(analysis) -> None:
    """ω_h3/ω_h → the mass ratio: f_n falls monotonically with K_a (added mass)."""
    t = locus.ka_table(analysis)
    f = [row[2] for row in t.rows]
    assert all(b < a for a, b in zip(f, f[1:]))
    # parameter and root-locus columns agree
    for row in t.rows:
        assert row[4] == pytest.approx(row[2], rel=1e-8)
        assert row[5] == pytest.approx(row[3], rel=1e-6)


def test_plant_loci_contain_the_papers_point(analysis) -> None:
    assert np.any(np.isclose(analysis.position.values, 0.14, rtol=0, atol=1e-12))
    assert np.any(np.isclose(analysis.load.values, 50e3, rtol=0, atol=1e-9))
    k = int(np.argmin(np.abs(analysis.position.values - 0.14)))
    direct = np.linalg.eigvals(linearize.linearize_plant(analysis.operating_point).A)
    assert locus_distance(
        type(analysis.position)("x_L", "m", np.array([0.14]), analysis.position.poles[k:k + 1]),
        type(analysis.position)("x_L", "m", np.array([0.14]), direct[None, :]),
    ) < 1e-9
    # the hydraulic mode stiffens towards the ends of the stroke (smaller chamber volume)
    fn = [row[1] for row in locus.position_table(analysis).rows]
    assert fn[0] > min(fn) and fn[-1] > min(fn)


def test_tables_and_figures(analysis) -> None:
    tables = locus.tables(analysis)
    names = [t.name for t in tables]
    assert names[:3] == ["locus_ka", "locus_position", "locus_load"]
    for t in tables:
        rows = list(csv.reader(io.StringIO(t.format("csv"))))
        assert len(rows) == len(t.rows) + 1
        numeric = [k for k, h in enumerate(rows[0]) if "[" in h]
        assert numeric and all(math.isfinite(float(rows[1][k])) for k in numeric)
    figs = locus.figures(analysis)
    assert {n for n, _, _ in figs} >= {"locus_ka", "locus_position", "locus_load"}
    for _name, _caption, fig in figs:
        ax = fig.axes[0]
        assert ax.get_xlabel() == "Re s [1/s]" and ax.get_ylabel() == "Im s [rad/s]"
        assert ax.get_legend() is not None
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert any("paper" in lab or "K_a = 0" in lab for lab in labels)


def test_cli_writes_figures_and_rejects_bad_input(tmp_path, capsys) -> None:
    assert study_cli.locus(["--fast", "--format", "markdown", "--plot", str(tmp_path / "f")]) == 0
    out = capsys.readouterr().out
    assert out.count("| K_a [") == 1
    for name in ("locus_ka", "locus_position", "locus_load"):
        assert (tmp_path / "f" / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert (tmp_path / "f" / f"{name}.svg").read_text().lstrip().startswith("<?xml")
    bad = tmp_path / "rig.toml"
    bad.write_text("[rig]\nno_such_field = 1.0\n")
    assert run_cli(study_cli.locus, ["--params", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no_such_field" in err[0]
    assert run_cli(study_cli.locus, ["--no-such-option"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--no-such-option" in err[0]


def test_gain_sweeps_pass_through_the_paper_gain_loop(analysis) -> None:
    """At the paper's gains the swept loop is the Bode report's loop; the marked point
    is in every sweep and the other gains stay at the paper's values."""
    assert not analysis.gain_unavailable, analysis.gain_unavailable
    from smehs_sym.loop.linear_loop import linearized_loop
    from smehs_sym.paper.bode_study import paper_controllers

    assert [sw.gain_name for sw in analysis.gain_sweeps] == list(locus_study.SWEPT_GAINS)
    name, ctrl = paper_controllers(analysis.operating_point.rig)[0]
    _, sl = linearized_loop(analysis.operating_point, ctrl)
    direct = np.asarray(sl.closed_loop.poles())
    for sw in analysis.gain_sweeps:
        assert sw.paper_value == ctrl.parameters[ctrl.parameter_names.index(sw.gain_name)]
        k = int(np.argmin(np.abs(sw.locus.values - sw.paper_value)))
        assert sw.locus.values[k] == pytest.approx(sw.paper_value, rel=1e-12)
        one = type(sw.locus)("k", "1", np.array([1.0]), sw.locus.poles[k:k + 1])
        ref = type(sw.locus)("k", "1", np.array([1.0]), direct[None, :])
        assert locus_distance(one, ref) < 1e-8
    t = locus.gains_table(analysis)
    assert t is not None and {r[0] for r in t.rows} == set(locus_study.SWEPT_GAINS)
