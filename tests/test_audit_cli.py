"""Defects a newcomer found driving the README's commands (the audit of the main tasks):
each test pins one fix, on the command line where that is where it showed."""

from __future__ import annotations

import shutil
import subprocess
from dataclasses import replace

import pytest

from smehs_sym.cli import run
from smehs_sym.plant.params import PAPER_RIG, RigParameters
from smehs_sym.presentation import summary


def test_a_value_set_by_the_rig_file_is_not_credited_to_the_paper(tmp_path, capsys) -> None:
    rig_file = tmp_path / "rig.toml"
    rig_file.write_text("[rig]\nmoving_mass = 180.0\n")
    assert run("summary", ["--params", str(rig_file)]) == 0
    rows = {line.split()[0]: line for line in capsys.readouterr().out.splitlines()
            if line.split()}
    assert "this rig (paper rig: 100 kg" in rows["moving_mass"]
    assert rows["stroke"].endswith(RigParameters.source("stroke"))  # untouched: its source


def test_the_parameter_tables_give_the_same_source() -> None:
    rig = replace(PAPER_RIG, bulk_modulus=1.0e9)
    table = {row[0]: row[3] for row in summary.parameters_table(rig).rows}
    assert table["bulk_modulus"] == summary.parameter_source(rig, "bulk_modulus")
    assert table["bulk_modulus"].startswith("this rig (paper rig: 7e+08 Pa, default:")
    assert table["stroke"] == RigParameters.source("stroke")


def _fails_with(capsys, args: list[str]) -> str:
    """Run ``smehs-sym experiments ARGS``; assert exit 2 and one line; return it."""
    from smehs_sym.cli import main

    try:
        status = main(["experiments", *args])
    except SystemExit as done:
        status = done.code
    err = capsys.readouterr().err.strip()
    assert status == 2 and len(err.splitlines()) == 1, (status, err)
    return err


def test_a_settling_band_in_mm_is_caught_before_any_run(capsys) -> None:
    assert "--band = 1 m" in _fails_with(capsys, ["--band", "1"])
    assert "did you give mm?" in _fails_with(capsys, ["--band", "1"])
    assert "did you give mm?" not in _fails_with(capsys, ["--band", "0"])


def test_the_workers_message_names_only_the_bad_option(capsys) -> None:
    err = _fails_with(capsys, ["--workers", "0"])
    assert "--workers = 0" in err and "--mc-runs" not in err
    assert "--mc-runs = -1" in _fails_with(capsys, ["--mc-runs", "-1"])


def test_a_rig_too_small_for_the_papers_load_says_what_the_experiments_need(
        tmp_path, capsys) -> None:
    rig_file = tmp_path / "small.toml"
    rig_file.write_text("[rig]\npiston_diameter = 0.050\nrod_diameter = 0.028\n")
    err = _fails_with(capsys, ["--params", str(rig_file), "--tune-budget", "0",
                               "--no-mismatch", "--controllers", "bstdndo"])
    assert "beyond what the supply can hold" in err
    assert "the experiments hold the paper's load of 50 kN" in err


def test_the_suggested_runs_signal_ranges_carry_units() -> None:
    from types import SimpleNamespace

    from smehs_sym.presentation import identification

    predicted = SimpleNamespace(log_standard_errors=(0.01,), quantile=1.96, condition=1.0,
                                weak_directions=lambda: ())
    exp = SimpleNamespace(fit=("bulk_modulus",), predicted=predicted,
                          signal_range=lambda name: (0.0, 1.0))
    ranges = {t.name: t for t in identification._suggestion_tables(exp)}["experiment_ranges"]
    assert [c.key for c in ranges.columns][:2] == ["signal", "unit"]
    assert {row[0]: row[1] for row in ranges.rows} == {
        "x_L": "m", "p1": "Pa", "p2": "Pa", "u1": "1", "u2": "1"}


def test_a_file_option_into_a_missing_folder_fails_before_the_run(tmp_path, capsys) -> None:
    from smehs_sym.cli import main

    target = tmp_path / "no_such_folder" / "experiment.csv"
    for option in ("--suggest", "--out", "--plot"):
        args = ["identify", option, str(target), "--fit", "bulk_modulus"]
        try:
            status = main(args)
        except SystemExit as done:
            status = done.code
        captured = capsys.readouterr()
        assert status == 2 and captured.out == "", option
        assert f"argument {option}" in captured.err and "does not exist" in captured.err
    assert not target.parent.exists()


def test_a_missing_simulate_on_rig_fails_before_the_suggestion(tmp_path, capsys,
                                                             monkeypatch) -> None:
    from smehs_sym.cli import identify

    def no_suggestion(*args, **kwargs):
        raise AssertionError("the suggestion ran before the rig file was read")

    monkeypatch.setattr(identify, "suggest_experiment", no_suggestion)
    status = run("identify", ["--suggest", str(tmp_path / "x.csv"), "--fit", "bulk_modulus",
                              "--simulate-on", str(tmp_path / "nope.toml")])
    assert status == 2
    assert "cannot read parameter file" in capsys.readouterr().err


def test_an_unidentifiable_suggestion_prints_an_infinite_half_width() -> None:
    """The docs' standstill example: ln-SE of ~1e3 overflowed math.exp (a crash)."""
    import math
    from types import SimpleNamespace

    from smehs_sym.presentation import identification

    predicted = SimpleNamespace(log_standard_errors=(2e3,), quantile=1.96, condition=1e7,
                                weak_directions=lambda: ())
    exp = SimpleNamespace(fit=("dead_volume_rod",), predicted=predicted,
                          signal_range=lambda name: (0.0, 1.0))
    pred = identification._suggestion_tables(exp)[0]
    assert pred.rows[0][1] == 2e5 and math.isinf(pred.rows[0][2])


def test_the_cavitation_warning_says_it_counts_the_limits_smoothing() -> None:
    """-0.088 MPa was reported as 'reaches the cavitation pressure (-0.09 MPa)' bare."""
    from types import SimpleNamespace

    import numpy as np

    from smehs_sym.loop.edges import edge_warnings

    n = 50
    signals = {"x_L": np.full(n, 0.1), "p1": np.full(n, 2e6),
               "p2": np.r_[np.full(n - 5, 2e6), np.full(5, -0.0884e6)]}
    result = SimpleNamespace(rig=PAPER_RIG, time=np.arange(n) * 1e-3, sample_time=1e-3,
                             signal=signals.__getitem__, commands=np.zeros((n, 2)))
    (warning,) = edge_warnings(result)
    assert warning.kind == "cavitation" and warning.signal == "p2"
    assert "(-0.09 MPa, to within the limit's smoothing of 0.05 MPa)" in warning.message
    assert "(extreme -0.0884 MPa)" in warning.message


def _compare_binary(tmp_path):
    """The exported folder's compare.c, compiled with the host warning flags."""
    from smehs_sym.codegen.spec import render_template
    from smehs_sym.codegen.toolchain import HOST_WARNING_FLAGS

    if shutil.which("cc") is None:
        pytest.skip("no C compiler")
    source = tmp_path / "compare.c"
    source.write_text(render_template("compare.c.in"))
    binary = tmp_path / "compare"
    subprocess.run(["cc", *HOST_WARNING_FLAGS, str(source), "-lm", "-o", str(binary)],
                   check=True)
    return binary


def test_compare_checks_only_the_listed_columns(tmp_path) -> None:
    """The float make check compares u1,u2: a switched diagnostic (c3) does not fail it."""
    compare = _compare_binary(tmp_path)
    (tmp_path / "e.csv").write_text("u1,u2,c3\n0.5,0.1,1e9\n0.4,0.2,3e9\n")
    (tmp_path / "r.csv").write_text("k,status,u1,u2,c3\n0,0,0.5,0.1,3e9\n1,0,0.4,0.2,3e9\n")

    def check(*extra: str) -> subprocess.CompletedProcess:
        return subprocess.run([str(compare), str(tmp_path / "e.csv"), str(tmp_path / "r.csv"),
                               "0.005", *extra], capture_output=True, text=True)

    every = check()
    assert every.returncode == 1 and "c3 differs at row 1" in every.stderr
    commands = check("u1,u2")
    assert commands.returncode == 0, commands.stderr
    assert "2 columns u1,u2" in commands.stdout
    assert check("u1,c3").returncode == 1
    unknown = check("nosuch")
    assert unknown.returncode == 2 and "none of the columns nosuch" in unknown.stderr


@pytest.mark.slow
def test_the_float_folders_make_check_passes(tmp_path) -> None:
    """`codegen --precision float` then `make check` in the folder failed on c3."""
    if shutil.which("cc") is None or shutil.which("make") is None:
        pytest.skip("no C compiler or make")
    out = tmp_path / "f"
    assert run("codegen", ["--out", str(out), "--precision", "float", "--no-report"]) == 0
    done = subprocess.run(["make", "-C", str(out), "check"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "columns u1,u2" in done.stdout


def test_the_operating_point_prints_spool_units_and_no_negative_zero_flow(capsys) -> None:
    assert run("summary", ["--load", "0"]) == 0
    out = capsys.readouterr().out
    assert "x_v1 =" in out and "[1]" in out.split("x_v1 =")[1].splitlines()[0]
    assert "-0.0000" not in out
