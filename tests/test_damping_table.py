"""Tests of the damping tables (smehs_sym/presentation/damping_tables.py) and their CLI
(smehs_sym/cli/damping.py): tables as data, formats, CLI errors."""

from __future__ import annotations

import csv
import io
import json

import pytest

from smehs_sym.cli import damping as damping_cli
from smehs_sym.cli.common import run_cli
from smehs_sym.linear import damping_map as dmap
from smehs_sym.paper import damping_study as ds
from smehs_sym.presentation import damping_tables as dt
from smehs_sym.presentation import narrative
from smehs_sym.presentation.output import Document, render, table_records
from smehs_sym.presentation.table import FORMATS


@pytest.fixture(scope="module")
def tables():
    study = ds.damping_study([0.0, 5e4])
    stroke = ds.stroke_study([0.05, 0.14, 0.25])
    sweep = dmap.bandwidth_sweep([300.0, 3000.0], [5e4], study.operating_point)
    return [dt.damping_table(study), dt.stroke_table(stroke), dt.bandwidth_table(sweep),
            dt.claims_table()], narrative.conclusions(study, stroke), study


def test_table_rows_are_the_study_numbers(tables):
    (main, stroke, sweep, claims), _, study = tables
    assert main.column("ka") == [0.0, 5e4]
    assert main.column("zeta_dae") == [r.zeta_dae for r in study.rows]
    assert main.column("zeta_eq14")[0] is None
    assert "z(10,16)" in main.column("flag")[0]
    assert len(stroke.rows) == 3 and len(sweep.rows) == 2
    assert dict(zip(claims.column("label"), claims.column("printed")))["(15)"] is False


@pytest.mark.parametrize("fmt", FORMATS)
def test_every_format(tables, fmt):
    tabs, sentences, _ = tables
    if fmt in ("json", "csv"):  # the shared machine-readable formats
        doc = Document("smehs-sym damping", {}, tabs, sentences)
        if fmt == "json":
            data = json.loads(render(doc, "json")[0])
            (ka,) = [k for k, c in enumerate(data["tables"][0]["columns"]) if c["name"] == "ka"]
            assert data["tables"][0]["rows"][1][ka] == 5e4
            assert data["notes"] == list(sentences)
        else:
            rows = list(csv.reader(io.StringIO(tabs[0].format("csv"))))
            assert rows[0][0] == "ka [Pa*s^2/m]" and len(rows) == 3
        return
    out = dt.format_all(tabs, sentences, fmt)
    assert "nan" not in out.lower()
    if fmt == "markdown":
        assert "| K_a [Pa*s^2/m] |" in out and "**Conclusions**" in out
    else:
        assert "Hydraulic mode versus K_a" in out and "n/a" in out


def test_cli_json_defaults(capsys):
    assert damping_cli.main(["--format", "json", "--added-mass", "0", "100",
                    "--bandwidths", "1000"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["schema"] == "smehs-sym/1" and doc["command"] == "smehs-sym damping"
    rows = table_records(doc["tables"][0])
    assert [r["added_mass"] for r in rows] == pytest.approx([0.0, 100.0])
    assert rows[1]["omega_dae"] < rows[0]["omega_dae"]


@pytest.mark.parametrize("argv, needle", [
    (["--position", "0.3"], "outside the stroke"),
    (["--ka=-6e4"], "--ka = -60000.0 Pa*s^2/m must be finite and >= 0"),
    (["--load", "8e4"], "supply"),
    (["--params", "/nonexistent.toml"], "cannot read"),
])
def test_cli_bad_input_is_one_line_and_exit_2(capsys, argv, needle):
    assert run_cli(damping_cli.main, argv) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err and err.startswith("error:")


@pytest.fixture(scope="module")
def retract_json():
    out = io.StringIO()
    import contextlib
    with contextlib.redirect_stdout(out):
        assert damping_cli.main(["--direction", "retract", "--format", "json",
                                 "--added-mass", "0", "100"]) == 0
    return json.loads(out.getvalue())


def test_cli_retract_runs_and_differs_from_extend(retract_json, capsys):
    assert damping_cli.main(["--format", "json", "--added-mass", "0", "100",
                             "--bandwidths", "1000"]) == 0
    extend = json.loads(capsys.readouterr().out)
    rows = table_records(retract_json["tables"][0])
    assert retract_json["tables"][0]["name"] == "damping_vs_ka_retract"
    assert [r["added_mass"] for r in rows] == pytest.approx([0.0, 100.0])  # K_a*A1
    ext = table_records(extend["tables"][0])
    assert rows[0]["omega_dae"] != pytest.approx(ext[0]["omega_dae"], rel=0.05)
    assert rows[0]["omega_dae"] < rows[0]["omega_extend"]  # A2 < A1 on the meter-in side
    for r in rows:
        assert r["omega_sympy"] == pytest.approx(r["omega_dae"], rel=1e-12)
        assert r["omega_reduced"] == pytest.approx(r["omega_dae"], rel=1e-12)
    forms = {r["label"]: r for r in table_records(retract_json["tables"][1])}
    assert all(r["holds"] for r in forms.values()) and forms["(9)"]["new"]
    assert any("extending" in s and "A2^2/V2" in s for s in retract_json["notes"])


@pytest.mark.parametrize("argv, needle", [
    (["--direction", "sideways"], "invalid choice: 'sideways'"),
    (["--direction", "retract", "--velocity", "0.01"], "velocity <= 0"),
    (["--direction", "retract", "--p2", "2e6"], "give --p1"),
    (["--p1", "2e6"], "give --p2"),
    (["--direction", "retract", "--load=-9e4"], "no p1 within"),
])
def test_cli_bad_direction_input_is_one_line_and_exit_2(capsys, argv, needle):
    assert run_cli(damping_cli.main, argv) == 2
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert needle in err and "\n" not in err and err.startswith("error:")
    assert captured.out == ""
