"""Tests of smehs_sym.paper.derivation_retract: the retracting closed forms, the mirror of
the extending ones and the paper's forms that apply."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from smehs_sym.paper import derivation as dv
from smehs_sym.paper import derivation_retract as dr


def test_paper_assumption_forms_by_hand():
    d = dr.derive_retract()
    hand_w = dv.A_2 * sp.sqrt(dv.beta_e / (dv.V_2 * dv.m))
    hand_z = dr.K_c2 / (2 * dv.A_2) * sp.sqrt(dv.beta_e * dv.m / dv.V_2)
    m3 = dv.m + dv.A_1 * dv.K_a  # ADS on p1 adds K_a*A1
    assert sp.simplify(d.meter_in_paper.omega - hand_w) == 0
    assert sp.simplify(d.meter_in_paper.zeta - hand_z) == 0
    assert sp.simplify(d.ads_paper.omega
                       - dv.A_2 * sp.sqrt(dv.beta_e / dv.V_2) / sp.sqrt(m3)) == 0
    assert sp.simplify(d.frequency_ratio - sp.sqrt(dv.m) / sp.sqrt(dv.m + dv.m_a)) == 0
    assert sp.simplify(d.decay_rate_ratio - 1) == 0


def test_general_forms_are_the_extending_ones_mirrored():
    assert dr.check_mirror() == {"meter_in": True, "ads": True}


def test_general_closed_form_matches_numeric_roots():
    d = dr.derive_retract()
    values = {dr.K_q2: 6e-4, dr.K_c2: 3e-11, dv.C_i: 1e-13, dv.A_1: 3e-3, dv.A_2: 2e-3,
              dv.beta_e: 8e8, dv.V_2: 5e-4, dv.m: 120.0, dv.b: 3000.0, dv.K_a: 4e4}
    for mode in (d.meter_in, d.ads):
        c2, c1, c0 = (float(c.subs(values)) for c in mode.quadratic)
        pole = max(np.roots([c2, c1, c0]), key=lambda r: r.imag)
        assert float(mode.omega.subs(values)) == pytest.approx(abs(pole), rel=1e-12)
        assert float(mode.zeta.subs(values)) == pytest.approx(-pole.real / abs(pole),
                                                              rel=1e-10)
    fn = d.evaluator("ads")
    w, z, _ = fn(*(values[k] for k in dr.RETRACT_COEFFICIENTS))
    assert w == pytest.approx(float(d.ads.omega.subs(values)), rel=1e-12)


def test_forms_beside_the_paper():
    forms = {f.label: f for f in dr.retract_forms()}
    assert set(forms) == {"(9)", "(10)", "(13)", "(14)", "(15)", "(16)"}
    assert all(f.holds for f in forms.values())
    assert {k for k, f in forms.items() if f.new} == {"(9)", "(10)", "(13)", "(14)"}
    # (15), (16) as printed lack their square roots, in both directions.
    assert not forms["(15)"].holds_as_printed and not forms["(16)"].holds_as_printed
    assert forms["(9)"].form.rhs.has(dv.A_2, dv.V_2) and not forms["(9)"].form.rhs.has(dv.A_1)
