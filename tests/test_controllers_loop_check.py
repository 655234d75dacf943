"""Tests of the sampled-loop stability check (smehs_sym/controllers/loop_check.py)."""

from __future__ import annotations

import numpy as np
import pytest

from smehs_sym.controllers.bstdndo import BstdndoGains, bstdndo_controller
from smehs_sym.controllers.loop_check import sampled_loop_eigenvalues
from smehs_sym.params import PAPER_RIG


def test_chosen_spool_gains_are_stable_and_fast_ones_are_not(op_point_50kN) -> None:
    # The measured facts the README reports (paper gains k1..k3, r, η; valve 2 open).
    chosen = sampled_loop_eigenvalues(bstdndo_controller(meter_out="full_open"),
                                      op_point_50kN, PAPER_RIG, (0.14, 2.5e6), 50e3)
    fast = sampled_loop_eigenvalues(
        bstdndo_controller(meter_out="full_open", gains=BstdndoGains(k4=300.0, k5=300.0)),
        op_point_50kN, PAPER_RIG, (0.14, 2.5e6), 50e3)
    assert chosen.spectral_radius < 1.0
    assert fast.spectral_radius > 1.01
    assert fast.growth_rate > 10.0


def test_eigenvalues_of_a_known_loop_agree_with_its_time_response(
    op_point_50kN, sampled_plant_stepper
) -> None:
    # Second route: a fast k4=k5=300 loop must show the growth the eigenvalue predicts.
    c = bstdndo_controller(meter_out="full_open", gains=BstdndoGains(k4=300.0, k5=300.0))
    eig = sampled_loop_eigenvalues(c, op_point_50kN, PAPER_RIG, (0.14, 2.5e6), 50e3)
    from smehs_sym.model import plant

    x = np.array(op_point_50kN.state, dtype=float)
    xc = c.init(plant().measure(x), [0.14, 2.5e6], c.parameters)
    peak = []
    for _ in range(150):
        u, xc, _d = c.step(xc, plant().measure(x), [0.14, 2.5e6], c.parameters)
        x = np.array(sampled_plant_stepper(x, [float(u[0]), float(u[1]), 50e3, 0, 0, 0],
                                           PAPER_RIG.to_vector())).ravel()
        peak.append(abs(x[0] - 0.14))
    assert eig.spectral_radius > 1.0
    assert max(peak[100:]) > 3 * max(peak[:50])  # it grows, as predicted


def test_bad_substeps_rejected(op_point_50kN) -> None:
    with pytest.raises(ValueError, match="substeps"):
        sampled_loop_eigenvalues(bstdndo_controller(), op_point_50kN, PAPER_RIG,
                                 (0.14, 2.5e6), 50e3, substeps=0)
