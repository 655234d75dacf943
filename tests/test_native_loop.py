"""The compiled horizon as a C loop over the samples (smehs_sym.loop.native_loop): the
same trajectory as CasADi's mapaccum of the same sample Function, one library for every
horizon length."""

from __future__ import annotations

import numpy as np
import pytest

from smehs_sym.loop.native_loop import NativeHorizon
from smehs_sym.loop.rig_effects import RigEffects
from smehs_sym.loop.simulate import _HORIZON_CACHE, simulate
from smehs_sym.paper.experiments import damping_controller
from smehs_sym.paper.scenarios import damping_scenario
from smehs_sym.plant.params import PAPER_RIG


def test_c_loop_equals_the_mapaccum_horizon_with_rig_effects():
    """Route 2: the interpreted mapaccum horizon (CasADi VM) and the C loop give the same
    run (adaptive RK4, every rig effect on, through a load drop); a second horizon
    length loads the same library (no compile)."""
    controller = damping_controller(PAPER_RIG)
    effects = RigEffects().with_seed(2)
    short = damping_scenario(duration=0.05, hold=0.01, step_time=0.025)
    a = simulate(controller, short, PAPER_RIG, solver="rk4_adaptive", effects=effects)
    b = simulate(controller, short, PAPER_RIG, solver="rk4_adaptive", compiled=True,
                 effects=effects)
    assert np.max(np.abs(a.states - b.states) / np.maximum(np.abs(a.states), 1e-3)) < 1e-12
    assert np.max(np.abs(a.commands - b.commands)) < 1e-12
    assert np.array_equal(a.rig_record.measurements, b.rig_record.measurements)
    longer = damping_scenario(duration=0.06, hold=0.01, step_time=0.025)
    c = simulate(controller, longer, PAPER_RIG, solver="rk4_adaptive", compiled=True,
                 effects=effects)
    assert c.timing.compile == 0.0  # the loop takes n as an argument: the same library
    horizons = [h[2] for h in _HORIZON_CACHE.values() if isinstance(h[2], NativeHorizon)]
    assert horizons
    with pytest.raises(ValueError, match="input 2 has"):
        horizons[-1].evaluate((np.zeros(12), np.zeros(23), np.zeros(3), np.zeros(8),
                               np.zeros(72), np.zeros(44)))
    h = horizons[-1]  # the outputs written into given trajectory arrays: the same numbers
    ins = tuple(a.reshape((h.sizes_in[i], -1), order="F") if i in (2, 3) else a
                for i, a in enumerate(h.last_inputs))
    rows = [np.empty((h.n, r)) for r in h.sizes_out]
    assert all(np.array_equal(u, v) for u, v in zip(h.evaluate(ins), h.evaluate(ins, rows)))
    with pytest.raises(ValueError, match="C-contiguous"):
        h.evaluate(ins, [np.empty((r, h.n)) for r in h.sizes_out])
