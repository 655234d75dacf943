"""The Bode report's gain crossover, checked by a second route and explained.

On the paper rig the BSTDNDO loop broken at u1 crosses 0 dB once at small ADS gains and
three times at large ones (the hydraulic resonance lifts |L| above 1 again near 20-30
Hz). The reported crossover is the crossing whose phase margin is smallest in magnitude
(python-control's rule), so it jumps from ~6 Hz to ~30 Hz between m_a = 300 and 400 kg:
a real jump between crossings. Route 1: :func:`smehs_sym.linear.frequency.loop_margins`
(dense grid + root finding on the exact transfer); route 2: python-control's own
``stability_margins`` on the frequency response of the same loop sampled densely."""

from __future__ import annotations

import math
from types import SimpleNamespace

import control
import numpy as np
import pytest

from smehs_sym.controllers.bstdndo import bstdndo_controller
from smehs_sym.linear.frequency import loop_margins
from smehs_sym.loop.linear_loop import linearized_loop
from smehs_sym.paper.constants import PAPER_POINT
from smehs_sym.plant.params import PAPER_RIG
from smehs_sym.presentation.bode import crossing_sentences

TS = 1e-3
pytestmark = pytest.mark.slow  # two sampled loops linearised, ~20 s


@pytest.fixture(scope="module")
def loops():
    op = PAPER_POINT.solve(PAPER_RIG)
    out = {}
    for mass in (300.0, 400.0):
        ctrl = bstdndo_controller(PAPER_RIG, sample_time=TS, meter_out="regulate",
                                  ads_gain=mass / PAPER_RIG.annulus_area)
        _, sl = linearized_loop(op, ctrl)
        out[mass] = (sl.loop, loop_margins(sl.loop))
    return out


def _python_control_crossings(loop):
    w = np.logspace(math.log10(2 * math.pi * 0.1), math.log10(0.999 * math.pi / TS), 4000)
    frd = control.frd(control.frequency_response(loop, w).complex.ravel(), w)
    _, pm, _, _, wgc, _ = control.stability_margins(frd, returnall=True)
    return np.asarray(wgc), np.asarray(pm)


@pytest.mark.parametrize("mass", [300.0, 400.0])
def test_every_crossing_agrees_with_python_controls_margins_on_a_dense_sweep(loops, mass):
    loop, m = loops[mass]
    wgc, pm = _python_control_crossings(loop)
    assert len(m.gain_crossings) == len(wgc) == 3
    np.testing.assert_allclose(m.gain_crossings, np.sort(wgc), rtol=1e-3)
    np.testing.assert_allclose(m.crossing_phase_margins_deg, pm[np.argsort(wgc)], atol=0.5)
    for w in m.gain_crossings:  # each is |L| = 1 on the exact transfer
        g = complex(np.squeeze(control.frequency_response(loop, [w]).complex))
        assert abs(g) == pytest.approx(1.0, rel=1e-6)
    k = int(np.argmin(np.abs(pm)))  # python-control's choice among the crossings
    assert m.gain_crossover == pytest.approx(wgc[k], rel=1e-3)


def test_the_reported_crossover_jumps_to_another_crossing_and_the_report_says_so(loops):
    (_, m3), (_, m4) = loops[300.0], loops[400.0]
    hz3 = np.array(m3.gain_crossings) / (2 * math.pi)
    hz4 = np.array(m4.gain_crossings) / (2 * math.pi)
    assert abs(hz4[0] - hz3[0]) < 0.05 * hz3[0]  # the first crossing barely moves
    assert m3.gain_crossover == m3.gain_crossings[0]
    assert m4.gain_crossover == m4.gain_crossings[2]  # ... but the reported one jumps
    assert m4.gain_crossover > 4 * m3.gain_crossover
    analysis = SimpleNamespace(loops=(SimpleNamespace(name="m_a 300 kg", margins=m3),
                                      SimpleNamespace(name="m_a 400 kg", margins=m4)))
    sentences = crossing_sentences(analysis)
    assert len(sentences) == 3
    assert "crosses 0 dB 3 times" in sentences[1]
    assert f"{hz4[2]:.3g} Hz" in sentences[1] and "a real jump" in sentences[1]
    assert f"not the first one at {hz4[0]:.3g} Hz" in sentences[1]
    assert sentences[2].startswith(f"The gain crossover moves from {hz3[0]:.3g} Hz")
    assert "number 1 of 3, then 3 of 3" in sentences[2]


def test_one_crossing_is_one_plain_sentence():
    m = SimpleNamespace(gain_crossings=(2 * math.pi * 6.17,), gain_crossover=2 * math.pi * 6.17,
                        crossing_phase_margins_deg=(32.3,), bandwidth=2 * math.pi * 11.3)
    (s,) = crossing_sentences(SimpleNamespace(loops=(SimpleNamespace(name="L", margins=m),)))
    assert s == "L: |L| crosses 0 dB once, at 6.17 Hz (phase margin 32.3 deg)."
