"""Plausibility ranges of every rig parameter and controller gain (issue 17, item 2).

A value outside its range is most likely a unit mistake (bar for Pa, mm for m, L/min
for m³/s): it is refused with one line naming field, value, unit and the mistake, and
passes with a warning only under ``allow_unusual`` (``--allow-unusual``).
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from pathlib import Path

import pytest

from smehs_sym import allow_unusual
from smehs_sym.cli import run
from smehs_sym.controllers.bstdndo import BstdndoGains
from smehs_sym.controllers.cascade import CascadeGains
from smehs_sym.controllers.frontend import FrontEndGains
from smehs_sym.controllers.meter_out import MeterOutGains
from smehs_sym.controllers.smc import SmcGains
from smehs_sym.plant.params import (
    PAPER_RIG,
    PLAUSIBLE_RANGES,
    RigParameters,
    UnusualParameterWarning,
    unusual_allowed,
)

FIELDS = RigParameters.field_names()
GAINS = (BstdndoGains, FrontEndGains, MeterOutGains, CascadeGains, SmcGains)
GAIN_FIELDS = [(cls, f) for cls in GAINS for f in dataclasses.fields(cls)]

# Independent of the table: the typical mistakes by unit, as (factor, hint fragment).
# A pressure given in bar is 1e-5 of the Pa value, a length in mm 1e3 times the m value.
MISTAKES = {
    "Pa": (1e-5, "bar"), "m": (1e3, "mm"), "m/s": (1e3, "mm/s"),
    "m^3/s": (6e4, "L/min"), "m^3": (1e6, "cm^3"), "kg": (1e3, " g "),
    "rad/s": (1 / (2 * math.pi), "Hz"), "N/m": (1e-3, "N/mm"),
    "m^3/(s*Pa)": (6e9, "L/(min*bar)"),
}
BY_NAME = {"meter_in_valve_damping": (100.0, "percentage"),
           "meter_out_valve_damping": (100.0, "percentage")}
NO_MISTAKE = {  # fields where the typical mistake lands inside the range (documented)
    "air_release_pressure",  # 0.1e6 Pa in bar is 1 Pa: a possible gauge pressure
    "tank_pressure",  # 0 Pa is 0 in any unit
}


def test_every_field_has_a_range_and_the_defaults_are_inside() -> None:
    assert set(PLAUSIBLE_RANGES) == set(FIELDS)
    for name in FIELDS:
        rule = PLAUSIBLE_RANGES[name]
        assert rule.low < rule.high
        assert rule.low <= getattr(PAPER_RIG, name) <= rule.high, name


@pytest.mark.parametrize("name", FIELDS)
def test_the_typical_unit_mistake_is_refused_naming_it(name: str) -> None:
    unit = RigParameters.unit(name)
    mistake = BY_NAME.get(name, MISTAKES.get(unit))
    if name in NO_MISTAKE or mistake is None or getattr(PAPER_RIG, name) == 0.0:
        pytest.skip(f"{name}: no unit mistake that leaves the range")
    factor, hint = mistake
    wrong = getattr(PAPER_RIG, name) * factor
    with pytest.raises(ValueError) as err:
        PAPER_RIG.replace(**{name: wrong})
    message = str(err.value)
    assert "\n" not in message
    assert f"{name!r} = {wrong!r} {unit}" in message
    assert "did you give" in message and hint.strip() in message


@pytest.mark.parametrize("name", FIELDS)
def test_far_outside_is_refused_and_passes_with_a_warning_when_allowed(name: str) -> None:
    rule = PLAUSIBLE_RANGES[name]
    value = rule.high * 1e3 if rule.high > 0 else rule.low - 1e3 * (rule.high - rule.low)
    changes = {name: value}
    # keep the cross-checks (relief above supply, rod below piston, ...) satisfied
    if name == "supply_pressure":
        changes["relief_pressure"] = value * 1.1
    if name == "rod_diameter":
        changes["piston_diameter"] = value * 1.1
    if name in ("tank_pressure", "air_release_pressure"):
        changes.update(supply_pressure=value * 2, relief_pressure=value * 3)
    if name == "cavitated_bulk_modulus_ratio":
        value = changes[name] = rule.low / 1e3
    with pytest.raises(ValueError, match="plausible range"):
        PAPER_RIG.replace(**changes)
    with allow_unusual(), warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rig = PAPER_RIG.replace(**changes)
    assert getattr(rig, name) == value
    assert any(issubclass(w.category, UnusualParameterWarning) and name in str(w.message)
               for w in caught)
    assert not unusual_allowed()  # the block ends it


def test_the_examples_of_the_issue() -> None:
    for name, value, fragment in (("bulk_modulus", 12000.0, "did you give bar"),
                                  ("piston_diameter", 63.0, "did you give mm"),
                                  ("supply_pressure", 210.0, "did you give bar")):
        with pytest.raises(ValueError, match=fragment):
            PAPER_RIG.replace(**{name: value})


def test_a_cross_check_failure_names_the_likely_mistake_too() -> None:
    # relief 230 (bar) fails "must be above supply" first; the message says why.
    with pytest.raises(ValueError, match="must be above supply_pressure.*did you give bar"):
        PAPER_RIG.replace(relief_pressure=230.0)


def test_every_gain_has_a_range_and_the_defaults_are_inside() -> None:
    for cls, f in GAIN_FIELDS:
        rule = f.metadata["plausible"]
        assert rule.low <= f.default <= rule.high or f.default <= 0.0, (cls, f.name)
        cls()  # the defaults construct


@pytest.mark.parametrize(("cls", "name", "value", "fragment"), [
    (FrontEndGains, "zone_position", 1.0, "did you give mm"),
    (FrontEndGains, "zone_pressure", 1.0, "did you give bar"),
    (FrontEndGains, "role_transfer_time", 50.0, "did you give ms"),
    (MeterOutGains, "pressure_margin", 10.0, "did you give bar"),
    (CascadeGains, "pressure_margin", 1.0, "did you give bar"),
    (BstdndoGains, "k1", 5.5e7, "plausible range"),
])
def test_gain_unit_mistakes_are_refused(cls, name, value, fragment) -> None:
    with pytest.raises(ValueError, match=fragment) as err:
        cls(**{name: value})
    assert f"{name!r} = {value!r}" in str(err.value)
    with allow_unusual(), pytest.warns(UnusualParameterWarning):
        assert getattr(cls(**{name: value}), name) == value


def test_cli_refuses_a_bar_file_and_accepts_it_with_allow_unusual(tmp_path, capsys) -> None:
    path = tmp_path / "rig.toml"
    path.write_text("[rig]\nbulk_modulus = 12000\n")
    assert run("summary", ["--params", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "bulk_modulus" in err and "12000.0 Pa" in err
    assert "did you give bar" in err and "--allow-unusual" in err
    assert run("summary", ["--params", str(path), "--allow-unusual"]) == 0
    out, err = capsys.readouterr()
    assert err.startswith("warning:") and "bulk_modulus" in err
    assert not unusual_allowed()  # only for that run


def test_p2_in_mpa_is_one_clear_line_without_casadi_noise(capfd) -> None:
    assert run("summary", ["--p2", "2.5"]) == 2
    out, err = capfd.readouterr()
    assert err.count("\n") == 1 and "p2" in err and "CasADi" not in err + out


def test_the_docs_example_is_the_real_message() -> None:
    docs = (Path(__file__).resolve().parents[1] / "docs" / "model.md").read_text()
    with pytest.raises(ValueError) as err:
        PAPER_RIG.replace(bulk_modulus=12000.0)
    assert f"\n{err.value}\n" in docs
