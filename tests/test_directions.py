"""Both directions of motion (issue 18): metering roles that follow the motion, the
meter-out pressure an overrunning load needs, the extend–retract cycle and the load drop
while retracting, for every position controller; the C export carries the roles."""

from __future__ import annotations

import shutil

import casadi as ca
import numpy as np
import pytest

from smehs_sym import codegen as cg
from smehs_sym.controllers.bstdndo import bstdndo_controller
from smehs_sym.controllers.cascade import cascade_controller
from smehs_sym.controllers.smc import smc_controller
from smehs_sym.loop.metrics import load_step_metrics, role_switch_metrics
from smehs_sym.loop.plant_alone import frozen_valve_response
from smehs_sym.loop.scenarios import Constant
from smehs_sym.loop.simulate import compare_trajectories, simulate
from smehs_sym.paper.constants import default_ads_gain
from smehs_sym.paper.scenarios import (
    cycle_scenario,
    damping_scenario,
    retracting_damping_scenario,
)
from smehs_sym.plant.operating_point import meter_out_pressure_range
from smehs_sym.plant.params import PAPER_RIG

BUILDERS = {"bstdndo": bstdndo_controller, "smc": smc_controller,
            "cascade": cascade_controller}
# make test-fast runs every two-way check with BSTDNDO (the paper's controller); SMC and
# cascade repeat them in make test (each is a 12 s cycle or two drops, 3-5 s a test).
EVERY_CONTROLLER = [pytest.param(n, marks=() if n == "bstdndo" else pytest.mark.slow)
                    for n in BUILDERS]
A1 = np.pi / 4 * 0.063**2
A2 = np.pi / 4 * (0.063**2 - 0.036**2)


def test_the_meter_out_pressure_an_overrunning_load_needs_by_hand() -> None:
    # Retracting at 60 mm/s with +15 kN pushing in (overrunning): the cap side holds it,
    # p1·A1 = f_L + p2·A2 + b·v with the rod side at the air-release pressure (0.1 MPa).
    v = -0.06
    r = meter_out_pressure_range(0.1, v, 15e3, False, PAPER_RIG)
    assert r.minimum == pytest.approx((15e3 + 0.1e6 * A2 + 2000 * v) / A1, rel=1e-9)
    assert r.maximum == pytest.approx((15e3 + 21e6 * A2 + 2000 * v) / A1, rel=1e-9)
    # Extending with 15 kN pulling out (overrunning): the rod side holds it.
    r = meter_out_pressure_range(0.1, 0.06, -15e3, True, PAPER_RIG)
    assert r.minimum == pytest.approx((15e3 + 0.1e6 * A1 - 2000 * 0.06) / A2, rel=1e-9)


def test_a_set_point_that_cannot_hold_an_overrunning_load_is_refused_before_the_run():
    import dataclasses

    c = bstdndo_controller(directions="both")
    low = dataclasses.replace(cycle_scenario(),
                              references={**cycle_scenario().references,
                                          "p1_set": Constant(3e6)})
    with pytest.raises(ValueError, match=r"p1_set = 3e\+06 Pa cannot hold the load: it "
                                         r"needs at least 4\.8\d+e\+06 Pa"):
        simulate(c, low, solver="rk4")


@pytest.mark.parametrize("name", EVERY_CONTROLLER)
def test_one_way_run_of_a_two_way_controller_equals_the_extending_controller(name) -> None:
    # §5.3 never retracts: the roles never switch, and the trajectory is the one of the
    # extending-only controller (the extra references and states change nothing).
    import dataclasses

    sc = damping_scenario()
    two = dataclasses.replace(sc, references={**sc.references, "p1_set": Constant(2.5e6)})
    build = BUILDERS[name]
    one_way = simulate(build(ads_gain=default_ads_gain()), sc, solver="rk4", compiled=True)
    both = simulate(build(ads_gain=default_ads_gain(), directions="both"), two,
                    solver="rk4", compiled=True)
    assert compare_trajectories(one_way, both) < 1e-12, name
    assert role_switch_metrics(both).switch_times == ()


@pytest.fixture(scope="module")
def cycle_run():
    """``cycle_run(name)``: the two-way controller ``name`` and its run through the
    extend-retract cycle (12 s), simulated once per module (the cycle test and the C
    export test both need the BSTDNDO run)."""
    runs = {}

    def get(name):
        if name not in runs:
            controller = BUILDERS[name](directions="both")
            runs[name] = controller, simulate(controller, cycle_scenario(), solver="rk4",
                                              compiled=True)
        return runs[name]
    return get


@pytest.mark.parametrize("name", EVERY_CONTROLLER)
def test_the_extend_retract_cycle_with_load_reversals(name, cycle_run) -> None:
    _, run = cycle_run(name)
    m = role_switch_metrics(run)
    # roles switch where the motion reverses (3.0, 6.5, 9.0 s), never at rest
    assert m.switch_times == pytest.approx((3.001, 6.501, 9.001), abs=2e-3)
    assert m.switches_at_standstill == 0
    # position and pressures continuous across a switch: measured 1.6 / 10 / 1.2 mm and
    # <= 0.19 MPa per sample (the switches sit at the corners of the reference, where
    # every controller lags a little anyway)
    assert m.largest_error_near_switch < (15e-3 if name == "smc" else 3e-3)
    assert m.largest_pressure_step_near_switch < 0.5e6
    # the meter-in chamber never cavitates (measured 0 s)
    assert m.meter_in_cavitation_time <= 5e-3
    e = np.abs(run.position_error)
    assert e[-500:].max() < 1e-3  # back on the reference at the end


@pytest.mark.parametrize("name", EVERY_CONTROLLER)
def test_the_load_drop_while_retracting_is_shown_beside_the_plant_alone(name) -> None:
    # -30 kN (resisting the retraction) -> 0 at 1 s; ADS raises p1 (the meter-out
    # pressure while retracting). Measured (overshoot, x plant alone): BSTDNDO 6.9 /
    # 7.0 mm, SMC 10.5 / 12.1, cascade 3.3 / 3.3 mm, the plant alone about 4 mm.
    runs = [simulate(BUILDERS[name](directions="both", ads_gain=ka),
                     retracting_damping_scenario(), solver="rk4", compiled=True)
            for ka in (0.0, default_ads_gain())]
    for run in runs:
        m = load_step_metrics(run, 1.0)
        alone = frozen_valve_response(run, 1.0)
        assert run.signal("extending")[-1] == 0.0  # retracting roles after the start
        assert m.settled and m.oscillation_duration < 0.5
        assert 0.002 < alone.first_swing < 0.01
        assert m.max_overshoot < 4.0 * alone.first_swing
    ads = [r.signal("p_d") for r in runs]
    assert np.max(np.abs(ads[1] - ads[0])) > 1e5  # ADS moves the p1 reference


@pytest.mark.slow  # generates and compiles the two-way controller
@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
@pytest.mark.toolchain
def test_the_c_export_carries_the_roles(tmp_path, cycle_run) -> None:
    c, run = cycle_run("bstdndo")
    gen = cg.generate_c(c, tmp_path / "gen", prefix="two")
    lib = cg.build_shared_library(gen, tmp_path / "libtwo.so")
    ext = ca.external("two_ctrl_step", str(lib))
    n = run.commands.shape[0]
    xc = run.controller_states[:-1].T
    from smehs_sym.plant.model import plant

    y = np.array(plant().measure(run.states[:-1].T))
    r = run.references[:-1].T
    pc = np.tile(c.parameters[:, None], n)
    ref = c.step.map(n)(xc, y, r, pc)
    got = ext.map(n)(xc, y, r, pc)
    for a, b in zip(got, ref):
        a, b = np.array(a), np.array(b)
        scale = np.maximum(np.max(np.abs(b), axis=1, keepdims=True), 1e-300)
        assert np.max(np.abs(a - b) / scale) < 1e-12


@pytest.mark.slow  # the command simulates the cycle and the retracting drop again
def test_the_directions_command_prints_one_parsable_document(capsys) -> None:
    import json

    from smehs_sym.cli import directions as cli
    from smehs_sym.cli.common import run_cli
    from smehs_sym.presentation.output import table_records

    assert cli.main(["--controllers", "cascade", "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["schema"] == "smehs-sym/1" and doc["command"] == "smehs-sym directions"
    (row,) = table_records(doc["tables"][0])
    assert row["controller"] == "cascade" and row["role_switches"] == 3
    assert row["switches_at_rest"] == 0 and row["cycle"] == "ok"
    assert run_cli(cli.main, ["--controllers", "pid"]) == 2
    assert "--controllers" in capsys.readouterr().err
