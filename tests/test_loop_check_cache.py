"""The sampled-loop map is built once per controller and bound to each operating point:
it must give what a map built for that point alone gives (smehs_sym/loop/loop_check.py)."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

from smehs_sym.controllers.bstdndo import bstdndo_controller
from smehs_sym.loop import loop_check
from smehs_sym.loop.loop_check import sampled_loop_map
from smehs_sym.loop.plant_step import rk4_step
from smehs_sym.plant.model import STATES, plant
from smehs_sym.plant.operating_point import solve_operating_point
from smehs_sym.plant.params import PAPER_RIG

# Scales of z = (x, xc) for the comparison: positions 0.1 m, pressures 1e7 Pa, spools 1
# (and their rates 100 1/s), controller states by their own magnitude (at least 1).
PLANT_SCALE = np.array([0.1, 0.1, 1e7, 1e7, 1.0, 100.0, 1.0, 100.0])


def _map_for_this_point(controller, rig, reference, load, substeps=10) -> ca.Function:
    """Independent route: the map with the rig, reference, load and gains folded in as
    constants, built and differentiated for this point alone (the former construction)."""
    x = ca.SX.sym("x", len(STATES))
    xc = ca.SX.sym("xc", len(controller.state_names))
    u, xc_next, _d = controller.step(xc, plant().measure(x), ca.DM(reference),
                                     ca.DM(controller.parameters))
    x_next = rk4_step(x, ca.vertcat(u, load, 0, 0, 0), ca.DM(rig.to_vector()),
                      controller.sample_time, substeps)
    z = ca.vertcat(x, xc)
    z_next = ca.vertcat(x_next, xc_next)
    return ca.Function("point_map", [z], [z_next, ca.jacobian(z_next, z)])


@pytest.mark.parametrize(("position", "load", "rig_edit", "k1_factor"), [
    (0.14, 50e3, {}, 1.0),
    (0.05, 0.0, {"moving_mass": 150.0}, 1.0),
    (0.25, 25e3, {"bulk_modulus": 1.2e9}, 1.3),
])
def test_the_shared_map_equals_a_map_built_for_the_point(position, load, rig_edit,
                                                         k1_factor) -> None:
    # Same controller Functions, another rig, load and gain vector each time: the cached
    # graph takes them as inputs. z_next is the same to the last bit; the Jacobian to
    # round-off (1e-12 of its largest scaled entry; the constant-folded graph rounds
    # differently), so the eigenvalues agree to their conditioning.
    base = bstdndo_controller(meter_out="regulate")
    gains = np.array(base.parameters, dtype=float)
    gains[base.parameter_names.index("k1")] *= k1_factor
    c = base.with_parameters(gains)
    rig = dataclasses.replace(PAPER_RIG, **rig_edit)
    reference = (position, 2.5e6)
    op = solve_operating_point(position, 0.0, load, 2.5e6, rig)
    xc0 = np.array(c.init(plant().measure(op.state), ca.DM(reference),
                          ca.DM(c.parameters))).ravel()
    z = np.concatenate([op.state, xc0])
    scale = np.concatenate([PLANT_SCALE, np.maximum(np.abs(xc0), 1.0)])
    shared = [np.array(v) for v in sampled_loop_map(c, rig, reference, load)(z)]
    alone = [np.array(v) for v in _map_for_this_point(c, rig, reference, load)(z)]
    np.testing.assert_array_equal(shared[0], alone[0])
    scaled = [j * scale[None, :] / scale[:, None] for j in (shared[1], alone[1])]
    assert np.max(np.abs(scaled[0] - scaled[1])) <= 1e-12 * np.max(np.abs(scaled[1]))
    rho = [np.max(np.abs(np.linalg.eigvals(j))) for j in (shared[1], alone[1])]
    assert rho[0] == pytest.approx(rho[1], rel=1e-9)


def test_the_map_is_built_once_per_controller_and_substeps() -> None:
    # (1 and 2 substeps: the graphs are cheap to build; the count is what is checked)
    c = bstdndo_controller(meter_out="full_open")
    loop_check._LOOP_FUNCTIONS.clear()
    for load in (0.0, 25e3, 50e3):
        sampled_loop_map(c, PAPER_RIG, (0.14, 2.5e6), load, substeps=1)
    sampled_loop_map(c.with_parameters(c.parameters), PAPER_RIG, (0.1, 3e6), 1e3,
                     substeps=1)
    assert len(loop_check._LOOP_FUNCTIONS) == 1
    sampled_loop_map(c, PAPER_RIG, (0.14, 2.5e6), 0.0, substeps=2)
    assert len(loop_check._LOOP_FUNCTIONS) == 2
    for bad in (0, 2.5, True):
        with pytest.raises(ValueError, match="substeps"):
            sampled_loop_map(c, PAPER_RIG, (0.14, 2.5e6), 0.0, substeps=bad)
