"""Parameters: validation names the field, TOML round trip, vector form."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from smehs_sym.plant.params import PAPER_RIG, RigParameters

# Independent list (not read from params.py): every field that must be positive, and
# every field that may be zero but not negative.
POSITIVE = [
    "piston_diameter", "rod_diameter", "stroke", "moving_mass", "bulk_modulus",
    "dead_volume_cap", "dead_volume_rod", "supply_pressure", "meter_in_rated_flow",
    "meter_out_rated_flow", "rated_land_pressure_drop", "meter_in_valve_gain",
    "meter_out_valve_gain", "meter_in_valve_natural_frequency",
    "meter_out_valve_natural_frequency", "meter_in_valve_damping",
    "meter_out_valve_damping", "stribeck_velocity", "friction_smoothing_velocity",
    "orifice_transition_pressure", "pressure_limit_conductance", "pressure_limit_width",
    "end_stop_stiffness", "end_stop_width", "spool_stop_frequency_ratio",
    "cavitated_bulk_modulus_ratio",
]
NON_NEGATIVE = [
    "viscous_friction", "coulomb_friction", "stribeck_excess",
    "valve_null_pressure_coefficient", "cross_port_leakage", "end_stop_damping",
]


def test_paper_rig_geometry_matches_table_1():
    # Table 1: 63 mm piston, 36 mm rod -> hand calculation of the areas.
    assert PAPER_RIG.piston_area == pytest.approx(math.pi / 4 * 0.063**2, rel=1e-12)
    assert PAPER_RIG.piston_area == pytest.approx(3.117e-3, rel=1e-3)
    assert PAPER_RIG.annulus_area == pytest.approx(2.099e-3, rel=1e-3)
    assert PAPER_RIG.meter_in_rated_flow == pytest.approx(1.05e-3, rel=1e-12)


def test_every_field_documents_unit_and_source():
    for name in RigParameters.field_names():
        assert RigParameters.unit(name)
        assert RigParameters.source(name)


@settings(max_examples=60, deadline=None)
@given(name=st.sampled_from(POSITIVE),
       value=st.one_of(st.floats(max_value=0.0, allow_nan=False), st.just(-0.0)))
def test_non_positive_values_are_rejected_naming_the_field(name, value):
    with pytest.raises(ValueError) as err:
        PAPER_RIG.replace(**{name: value})
    msg = str(err.value)
    assert name in msg and RigParameters.unit(name) in msg and repr(float(value)) in msg


@pytest.mark.parametrize("name", POSITIVE)
def test_each_positive_field_rejects_zero_naming_field_value_and_unit(name):
    with pytest.raises(ValueError) as err:
        PAPER_RIG.replace(**{name: 0.0})
    assert str(err.value) == (f"parameter {name!r} = 0.0 {RigParameters.unit(name)} "
                              "must be positive")


@pytest.mark.parametrize("name", NON_NEGATIVE)
def test_each_non_negative_field_accepts_zero_and_rejects_negative(name):
    assert getattr(PAPER_RIG.replace(**{name: 0.0}), name) == 0.0
    with pytest.raises(ValueError) as err:
        PAPER_RIG.replace(**{name: -1e-3})
    assert str(err.value) == (f"parameter {name!r} = -0.001 {RigParameters.unit(name)} "
                              "must not be negative")


def test_fields_are_all_accounted_for():
    # Every field not in the two lists is a pressure that may be negative gauge (tank,
    # cavitation, air release) or the relief/supply pair checked against each other.
    rest = set(RigParameters.field_names()) - set(POSITIVE) - set(NON_NEGATIVE)
    assert rest == {"tank_pressure", "cavitation_pressure", "air_release_pressure",
                    "relief_pressure"}


@pytest.mark.parametrize(("changes", "name", "value", "why"), [
    ({"rod_diameter": 0.063}, "rod_diameter", "0.063 m",
     "must be smaller than piston_diameter = 0.063 m"),
    ({"tank_pressure": 21e6, "relief_pressure": 30e6}, "tank_pressure", "21000000.0 Pa",
     "must be below supply_pressure"),
    ({"cavitation_pressure": PAPER_RIG.tank_pressure}, "cavitation_pressure",
     f"{PAPER_RIG.tank_pressure!r} Pa", "must be below tank_pressure"),
    ({"air_release_pressure": PAPER_RIG.cavitation_pressure}, "air_release_pressure",
     f"{PAPER_RIG.cavitation_pressure!r} Pa", "must be above cavitation_pressure"),
    ({"cavitated_bulk_modulus_ratio": 1.5}, "cavitated_bulk_modulus_ratio", "1.5 1",
     "must not exceed 1"),
    ({"relief_pressure": PAPER_RIG.supply_pressure}, "relief_pressure",
     f"{PAPER_RIG.supply_pressure!r} Pa", "must be above supply_pressure"),
    ({"stroke": 101.0}, "stroke", "101.0 m", "is outside its plausible range"),
])
def test_cross_checks_name_field_value_and_unit(changes, name, value, why):
    with pytest.raises(ValueError) as err:
        PAPER_RIG.replace(**changes)
    msg = str(err.value)
    assert msg.startswith(f"parameter {name!r} = {value} ") and why in msg


@settings(max_examples=40, deadline=None)
@given(name=st.sampled_from(RigParameters.field_names()),
       value=st.sampled_from([math.nan, math.inf, -math.inf]))
def test_non_finite_values_are_rejected(name, value):
    with pytest.raises(ValueError, match=name):
        PAPER_RIG.replace(**{name: value})


@settings(max_examples=30, deadline=None)
@given(rod=st.floats(min_value=0.063, max_value=1.0))
def test_rod_not_smaller_than_piston_is_rejected(rod):
    with pytest.raises(ValueError, match="rod_diameter"):
        PAPER_RIG.replace(rod_diameter=rod)


@settings(max_examples=30, deadline=None)
@given(p0=st.floats(min_value=21e6, max_value=1e9))
def test_tank_pressure_at_or_above_supply_is_rejected(p0):
    with pytest.raises(ValueError, match="tank_pressure"):
        PAPER_RIG.replace(tank_pressure=p0, relief_pressure=2e9)


def test_non_number_is_rejected():
    with pytest.raises(ValueError, match="moving_mass"):
        RigParameters(moving_mass="100")  # type: ignore[arg-type]


def test_toml_round_trip_is_lossless(tmp_path):
    changed = PAPER_RIG.replace(bulk_modulus=1.234567891234e9, dead_volume_cap=1e-5 / 3)
    path = tmp_path / "rig.toml"
    changed.save_toml(path)
    assert RigParameters.load_toml(path) == changed
    assert (RigParameters.load_toml(path).to_vector() == changed.to_vector()).all()


def test_toml_unknown_key_is_an_error_naming_key_and_value():
    with pytest.raises(ValueError) as err:
        RigParameters.from_toml("[rig]\nbulk_modulos = 1e9\n")
    msg = str(err.value)
    assert "unknown parameter(s) bulk_modulos = 1000000000.0" in msg
    assert "did you mean 'bulk_modulus'" in msg


def test_toml_invalid_value_names_field_and_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[rig]\nmoving_mass = -5.0\n")
    with pytest.raises(ValueError) as err:
        RigParameters.load_toml(path)
    assert "moving_mass" in str(err.value) and "bad.toml" in str(err.value)


def test_toml_partial_file_keeps_defaults():
    p = RigParameters.from_toml("[rig]\nbulk_modulus = 1.4e9\n")
    assert p.bulk_modulus == 1.4e9 and p.moving_mass == PAPER_RIG.moving_mass


def test_vector_round_trip():
    v = PAPER_RIG.to_vector()
    assert len(v) == len(RigParameters.field_names())
    assert RigParameters.from_vector(v) == PAPER_RIG
    with pytest.raises(ValueError, match="entries"):
        RigParameters.from_vector(v[:-1])
