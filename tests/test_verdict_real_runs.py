"""The loop verdict on two real runs of the realistic rig (issue 12): the default BSTDNDO's
commands chatter (sensor noise through the controller, no line), and BSTDNDO with the gains
the perfect-rig tuner picked limit-cycles (a line far above the floor)."""

from __future__ import annotations

import pytest

from smehs_sym.loop.oscillation import LINE_RATIO, loop_verdict, spectral_line
from smehs_sym.loop.rig_effects import RigEffects
from smehs_sym.loop.simulate import simulate
from smehs_sym.loop.tuning import with_gains
from smehs_sym.paper.controllers import CONTROLLERS
from smehs_sym.paper.scenarios import damping_scenario, tracking_scenario
from smehs_sym.plant.params import PAPER_RIG

PERFECT_RIG_TUNED = {"k1": 220.0, "k2": 140.0, "k3": 460.0, "eta_i2": 4000.0,
                     "eta_i3": 1200.0, "eta_o1": 1200.0}
"""BSTDNDO's gains tuned on the perfect rig (docs/rig_effects.md, ``--tune-budget 24``)."""


@pytest.mark.slow  # two compiled 3-4 s runs (about 10 s with the compile)
def test_verdict_on_a_chattering_and_a_limit_cycling_real_run():
    spec = CONTROLLERS["bstdndo"]
    chattering = simulate(spec.build(PAPER_RIG, 1e-3, "regulate", 0.0), damping_scenario(),
                          PAPER_RIG, solver="rk4", compiled=True,
                          effects=RigEffects(seed=1))
    v = loop_verdict(chattering)
    assert v.stable and v.chattering, v
    assert v.line_ratio < LINE_RATIO / 2
    tuned = with_gains(spec.build(PAPER_RIG, 1e-3, "full_open"), PERFECT_RIG_TUNED)
    cycling = simulate(tuned, tracking_scenario(), PAPER_RIG, solver="rk4", compiled=True,
                       effects=RigEffects(seed=1))
    w = loop_verdict(cycling)
    assert not w.stable and not w.chattering, w
    # an independent route: the line of the pressure p1 over the last second is at the
    # same frequency as the command's, far above the floor
    p1 = spectral_line(cycling.signal("p1")[-1000:], 1e-3)
    assert p1.ratio > 10 * LINE_RATIO
    assert abs(p1.frequency - w.line_frequency) <= p1.resolution
