"""Every CLI option that takes a physical quantity refuses what cannot be meant: a
negative added mass or K_a, a velocity of the wrong direction, a pressure given in bar
or MPa where Pa are asked (one line naming the option, value and unit; exit 2; nothing
written), and lets a meant unusual pressure pass with --allow-unusual."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from smehs_sym.cli import run
from smehs_sym.plant.plausible import (
    UnusualParameterWarning,
    allow_unusual,
    check_pressure_scale,
)


@pytest.mark.parametrize("name, argv, needles", [
    ("damping", ["--added-mass", "-5"], ("--added-mass = -5.0 kg", ">= 0")),
    ("damping", ["--added-mass", "0", "100", "-5"], ("--added-mass = -5.0 kg",)),
    ("damping", ["--ka", "-5"], ("--ka = -5.0 Pa*s^2/m", ">= 0")),
    ("damping", ["--direction", "retract", "--added-mass", "-5"], ("--added-mass = -5.0 kg",)),
    ("damping", ["--velocity", "-0.1"], ("--velocity = -0.1 m/s", "--direction retract")),
    ("damping", ["--direction", "retract", "--p1", "25"], ("p1 = 25.0 Pa", "bar")),
    ("energy", ["--added-mass", "-5"], ("--added-mass = -5.0 kg",)),
    ("energy", ["--p2", "25"], ("--p2 = 25.0 Pa", "bar")),
    ("energy", ["--margin", "20"], ("--margin = 20.0 Pa", "bar")),
    ("energy", ["--pump-flow", "60"], ("--pump-flow", "60.0 m^3/s", "L/min")),
])
def test_impossible_or_mis_scaled_quantities_are_one_line_exit_2(name, argv, needles,
                                                                   tmp_path, capsys):
    out = tmp_path / "out"
    assert run(name, [*argv, "--format", "csv", "--out", str(out)]) == 2
    captured = capsys.readouterr()
    err = captured.err
    assert err.startswith("error: ") and err.count("\n") == 1, err
    for needle in needles:
        assert needle in err, (argv, err)
    assert captured.out == "" and not out.exists()


def test_pressure_scale_check_passes_zero_and_real_pressures_and_warns_when_allowed():
    check_pressure_scale("p2", 0.0)          # at tank: meant
    check_pressure_scale("p2", 2.5e6)        # 25 bar in Pa
    check_pressure_scale("p2", 1e5 + 20.0, floor=1e5 + 20.0)
    with pytest.raises(ValueError, match=r"p2 = 2\.5 Pa .* did you give MPa or bar"):
        check_pressure_scale("p2", 2.5)
    with allow_unusual(), warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_pressure_scale("p2", 2.5)
    assert [w.category for w in caught] == [UnusualParameterWarning]


@pytest.mark.filterwarnings("always::smehs_sym.plant.plausible.UnusualParameterWarning")
def test_a_meant_unusual_pressure_passes_with_allow_unusual_as_one_warning_line(capsys):
    # summary solves the point at once: p2 = 2 kPa is taken (with one warning line), then
    # the rig cannot hold it against the paper's load: that error, not the scale refusal
    assert run("summary", ["--p2", "2000", "--allow-unusual"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[0] == ("warning: p2 = 2000.0 Pa is within 10000 Pa of tank pressure (0.0 Pa): "
                      "did you give MPa or bar? (1 MPa = 1e6 Pa, 1 bar = 1e5 Pa) "
                      "(accepted: --allow-unusual)")
    assert len(err) == 2 and "no steady state" in err[1]


def test_a_pass_inside_allow_unusual_is_not_remembered_outside_it():
    """simulate() skips a validator it ran on the same numbers before; a pass granted by
    allow_unusual() must not excuse the same implausible numbers later (review finding)."""
    from smehs_sym.controllers.bstdndo import bstdndo_controller
    from smehs_sym.loop.simulate import _validate_once

    c = bstdndo_controller()
    pc = np.array(c.parameters, dtype=float)
    pc[c.parameter_names.index("bulk_modulus")] = 1.4e5  # MPa typed as kPa: implausible
    with allow_unusual(), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _validate_once(c.validator, pc)
    with pytest.raises(ValueError, match="bulk_modulus"):
        _validate_once(c.validator, pc)
