"""A default the user never set never aborts a run (issue 17, item 3).

The damping table's default p2-loop bandwidths are skipped (with a note) where they are
not above chamber 2's open-loop pole, which rises with the rod velocity; the same
values given by the user are an error naming the option. The paper's default operating
point on a rig that cannot hold it is an error naming the defaults to change.
"""

from __future__ import annotations

import argparse
import json

import pytest

from smehs_sym.cli import damping as damping_cli
from smehs_sym.cli import run
from smehs_sym.cli.damping import DEFAULT_BANDWIDTHS, _default_bandwidths
from smehs_sym.linear.linearize import chamber2_pole, pressure_loop_gain
from smehs_sym.paper.damping_study import DEFAULT_PRESSURE_BANDWIDTH
from smehs_sym.plant.operating_point import solve_operating_point


@pytest.fixture(scope="module")
def op_moving():
    """Extending at 0.1 m/s: chamber 2's pole (about 70 rad/s) is above 2*pi*10 rad/s."""
    return solve_operating_point(0.14, 0.1, 50e3, 2.5e6)


def test_the_pole_is_where_the_p2_loop_gain_changes_sign(op_moving) -> None:
    pole = chamber2_pole(op_moving)
    assert pressure_loop_gain(op_moving, pole * 1.01) > 0.0
    with pytest.raises(ValueError, match="open-loop pole"):
        pressure_loop_gain(op_moving, pole * 0.99)


def test_default_bandwidths_below_the_pole_are_skipped_with_a_note(op_moving) -> None:
    pole = chamber2_pole(op_moving)
    assert min(DEFAULT_BANDWIDTHS) < pole < DEFAULT_PRESSURE_BANDWIDTH  # the case
    args = argparse.Namespace(pressure_bandwidth=None, bandwidths=None)
    bandwidth, bandwidths, notes = _default_bandwidths(args, op_moving)
    assert bandwidth == DEFAULT_PRESSURE_BANDWIDTH
    assert bandwidths == [b for b in DEFAULT_BANDWIDTHS if b > pole]
    assert len(notes) == 1 and "skips the default entries 62.83 rad/s" in notes[0]


def test_a_default_pressure_bandwidth_below_the_pole_is_raised(op_moving,
                                                              monkeypatch) -> None:
    pole = chamber2_pole(op_moving)
    args = argparse.Namespace(pressure_bandwidth=None, bandwidths=None)
    monkeypatch.setattr(damping_cli, "DEFAULT_PRESSURE_BANDWIDTH", 0.5 * pole)
    bandwidth, _, notes = _default_bandwidths(args, op_moving)
    assert bandwidth == pytest.approx(2.0 * pole)
    assert "twice the pole" in notes[0]


@pytest.mark.parametrize("option", ["pressure_bandwidth", "bandwidths"])
def test_given_bandwidths_below_the_pole_are_an_error_naming_the_option(op_moving, option):
    args = argparse.Namespace(pressure_bandwidth=None, bandwidths=None)
    setattr(args, option, 62.8 if option == "pressure_bandwidth" else [62.8, 1000.0])
    with pytest.raises(ValueError, match=f"--{option.replace('_', '-')} 62.8 rad/s is not "
                                         "above chamber 2's open-loop pole"):
        _default_bandwidths(args, op_moving)


def test_the_paper_point_on_a_weak_rig_names_the_defaults(tmp_path, capsys) -> None:
    path = tmp_path / "weak.toml"
    path.write_text("[rig]\nsupply_pressure = 12e6\nrelief_pressure = 14e6\n")
    assert run("summary", ["--params", str(path)]) == 2
    err = capsys.readouterr().err
    assert "beyond what the supply can hold" in err and "--load 50000 N" in err
    assert run("summary", ["--params", str(path), "--load", "3e4"]) == 0


@pytest.mark.parametrize("name", ["bode", "locus"])
def test_a_study_at_the_paper_point_on_a_weak_rig_says_so_at_once(name, tmp_path,
                                                                  capsys) -> None:
    path = tmp_path / "weak.toml"
    path.write_text("[rig]\nsupply_pressure = 12e6\nrelief_pressure = 14e6\n")
    assert run(name, ["--fast", "--params", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"the {name} study runs at the paper's operating point" in err


@pytest.mark.slow
def test_damping_at_0_1_m_per_s_runs_with_the_note(capsys) -> None:
    assert run("damping", ["--velocity", "0.1", "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert any("skips the default entries 62.83 rad/s" in c for c in doc["notes"])
