"""The Python API as a user meets it: top-level names, short reprs, one spelling,
StateSpace inputs, the K_a keyword, the scaled realisation."""

from __future__ import annotations

import pydoc

import control
import numpy as np
import pytest

import smehs_sym
from smehs_sym.linear import linearize, modes
from smehs_sym.plant.params import PAPER_RIG, RigParameters


def test_the_main_names_are_importable_from_the_package() -> None:
    for name in smehs_sym.__all__:
        assert getattr(smehs_sym, name) is not None, name
    assert set(smehs_sym.__all__) <= set(dir(smehs_sym))
    from smehs_sym.plant.model import plant

    assert smehs_sym.plant_functions is plant
    from smehs_sym import plant as subpackage

    assert subpackage.__name__ == "smehs_sym.plant"  # the subpackage is not hidden
    with pytest.raises(AttributeError):
        smehs_sym.no_such_name  # noqa: B018


def test_controllers_package_exports_the_builders_gains_and_presets() -> None:
    import smehs_sym.controllers as c

    for name in c.__all__:
        assert getattr(c, name) is not None
    assert c.bstdndo_controller is smehs_sym.bstdndo_controller
    assert c.PAPER_FRONT_END.eta_i2 == 200.0


def test_rig_repr_names_only_what_differs_from_the_paper_rig() -> None:
    assert repr(PAPER_RIG) == "RigParameters()"
    rig = PAPER_RIG.replace(bulk_modulus=1.2e9, moving_mass=250.0)
    assert repr(rig) == "RigParameters(moving_mass=250.0, bulk_modulus=1.2e9)"
    assert eval(repr(rig), {"RigParameters": RigParameters}) == rig  # noqa: S307
    text = pydoc.render_doc(smehs_sym.bstdndo_controller, renderer=pydoc.plaintext)
    signature = next(line for line in text.splitlines()
                     if line.startswith("bstdndo_controller("))
    assert "nominal: 'RigParameters' = RigParameters()" in signature
    assert "gains: 'BstdndoGains' = BstdndoGains()" in signature
    assert len(signature) < 800  # was 3 kB with the full reprs of the defaults (19 options now)
    assert "bulk_modulus : float" in RigParameters.__doc__  # every field documented


def test_damping_analysis_takes_a_linear_model_or_a_state_space(op_point_50kN) -> None:
    model = linearize.reduced_meter_in_model(op_point_50kN)
    ref = smehs_sym.analyze_damping(model).hydraulic
    for sys in (model.state_space(), model.state_space(scaled=True)):
        got = smehs_sym.analyze_damping(sys).hydraulic
        assert got.natural_frequency == pytest.approx(ref.natural_frequency, rel=1e-9)
        assert got.damping_ratio == pytest.approx(ref.damping_ratio, rel=1e-9)
    assert not hasattr(modes, "analyse")  # one spelling: python-control's "analyze"
    with pytest.raises(ValueError, match="p1"):
        smehs_sym.analyze_damping(control.ss(-np.eye(2), np.ones((2, 1)), np.ones((1, 2)), 0))
    with pytest.raises(ValueError, match="continuous-time"):
        smehs_sym.analyze_damping(control.sample_system(model.state_space(), 1e-3))
    with pytest.raises(TypeError, match="LinearModel or a control.StateSpace"):
        smehs_sym.analyze_damping(np.eye(3))


def test_the_ads_gain_is_given_by_keyword_with_its_unit(op_point_50kN) -> None:
    op = op_point_50kN
    with pytest.raises(TypeError):
        linearize.ideal_ads_model(op, 100.0)  # 100 Pa*s^2/m or 100 kg? Say which.
    by_mass = linearize.ideal_ads_model(op, added_mass=100.0)
    by_ka = linearize.ideal_ads_model(op, ka=100.0 / PAPER_RIG.annulus_area)
    np.testing.assert_allclose(by_mass.A, by_ka.A, rtol=1e-12)
    assert by_mass.ka == pytest.approx(100.0 / PAPER_RIG.annulus_area)
    for bad in ({}, {"ka": 1.0, "added_mass": 1.0}):
        with pytest.raises(ValueError, match="exactly one of ka= .* or added_mass="):
            linearize.ideal_ads_model(op, **bad)
    with pytest.raises(ValueError, match="effective mass"):
        linearize.full_ads_model(op, added_mass=-200.0, bandwidth=300.0)


def test_scaled_realisation_has_the_same_poles_and_better_conditioning(op_point_50kN):
    model = smehs_sym.linearize_plant(op_point_50kN)
    si, scaled = model.state_space(), model.state_space(scaled=True)
    assert scaled.state_labels == si.state_labels
    np.testing.assert_allclose(np.sort_complex(scaled.poles()), np.sort_complex(si.poles()),
                               rtol=1e-9, atol=1e-9)  # the integrator at 0: ±1e-15
    cond = [np.linalg.cond(np.linalg.eig(s.A)[1]) for s in (si, scaled)]
    assert cond[1] < 1e-4 * cond[0] and cond[1] < 100
    sx, su, sy = model.scales()
    assert sx[model.states.index("p1")] == 1e7 and su[model.inputs.index("f_L")] == 1e4
    # the scaled system is the SI one in other units: same frequency response
    w = np.array([10.0, 400.0])
    g_si = si(1j * w)[0, 0]
    g_sc = scaled(1j * w)[0, 0]
    np.testing.assert_allclose(g_sc * sy[0] / su[0], g_si, rtol=1e-9)


def test_the_simulator_state_scales_are_the_linear_unit_scales() -> None:
    from smehs_sym.loop.plant_step import STATE_SCALE
    from smehs_sym.plant.model import STATES

    np.testing.assert_array_equal([linearize.UNIT_SCALES[u] for u in STATES.units],
                                  STATE_SCALE)


def test_transfer_function_has_no_round_off_coefficients(op_point_50kN) -> None:
    model = linearize.reduced_meter_in_model(op_point_50kN)
    tf = model.transfer_function("x_L", "x_v1")
    num, den = tf.num[0][0], tf.den[0][0]
    assert len(num) == 1 and len(den) == 4 and den[-1] == 0.0  # k / (s (s^2 + ...))
    w = np.array([30.0, 300.0, 3000.0])
    np.testing.assert_allclose(tf(1j * w), model.state_space()[0, 0](1j * w), rtol=1e-9)
    with pytest.raises(ValueError, match="no channel"):
        model.transfer_function("p9", "x_v1")


def test_one_spelling_of_linearize() -> None:
    from smehs_sym.loop import linear_loop

    for old in ("ControllerLinearisation", "linearise_controller", "linearised_loop"):
        assert not hasattr(linear_loop, old), old

