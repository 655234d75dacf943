"""The energy account (smehs_sym.energy): balance, a hand-checked edge loss, supply
models, the Pareto study and the ``smehs-sym energy`` command."""

from __future__ import annotations

import csv
import io
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from smehs_sym.controllers.bstdndo import bstdndo_controller
from smehs_sym.controllers.smc import smc_controller
from smehs_sym.energy.account import Phase, energy_of_run, power_at
from smehs_sym.energy.cycle import DutyCycle, cycle_capacity, duty_cycle_scenario
from smehs_sym.energy.pareto import pareto_study
from smehs_sym.energy.supply import ConstantPressureSupply, LoadSensingSupply
from smehs_sym.loop.simulate import simulate
from smehs_sym.paper.constants import default_ads_gain
from smehs_sym.paper.scenarios import damping_scenario, tracking_scenario
from smehs_sym.plant.operating_point import solve_operating_point
from smehs_sym.plant.params import PAPER_RIG

BALANCE_TOLERANCE = 0.01
"""The issue's requirement: supply = work + losses + stored change within 1 %."""

LITRE_PER_MINUTE = 1e-3 / 60


@pytest.fixture(scope="module")
def damping_run_rk4():
    return simulate(bstdndo_controller(ads_gain=default_ads_gain()), damping_scenario(),
                    solver="rk4", compiled=True)


@pytest.fixture(scope="module")
def damping_run_cvodes():
    return simulate(bstdndo_controller(ads_gain=default_ads_gain()), damping_scenario(),
                    solver="cvodes")


# --- The balance ---------------------------------------------------------------------


QUADRATURE_TOLERANCE = 1e-4
"""RK4-16's quadrature error estimate, relative to the supply energy."""
GUARDED_DUTY_CYCLE_QUADRATURE_TOLERANCE = 5e-4
"""The same on the duty cycle with BSTDNDO's overshoot guard, whose four load drops take the
cap side to the cavitation floor for a few samples each (measured 2.7e-4; without the
guard, or on one drop, below 1e-4)."""


def _assert_closes(account, quadrature_tolerance: float = QUADRATURE_TOLERANCE) -> None:
    for ph in (*account.phases, account.total):
        assert ph.supply > 0
        assert ph.relative_residual < BALANCE_TOLERANCE, (ph.phase.name, ph.residual)
    assert account.integration_error < quadrature_tolerance


def test_balance_closes_on_the_damping_experiment_rk4(damping_run_rk4) -> None:
    account = energy_of_run(damping_run_rk4)
    _assert_closes(account)
    # The same RK4 as the simulation: the re-integration lands on every recorded state.
    assert account.reintegration_defect < 1e-12
    assert [p.phase.name for p in account.phases] == ["0-1 s, f_L = 50 kN",
                                                      "1-3 s, f_L = 0 kN"]


def test_balance_closes_on_the_damping_experiment_cvodes(damping_run_cvodes) -> None:
    account = energy_of_run(damping_run_cvodes)
    _assert_closes(account)
    assert account.reintegration_defect < 1e-3


def test_phases_add_up_to_the_whole_run(damping_run_rk4) -> None:
    account = energy_of_run(damping_run_rk4, phases=[Phase("a", 0.0, 0.6),
                                                     Phase("b", 0.6, 1.7),
                                                     Phase("c", 1.7, 3.0)])
    for name, total in account.total.terms.items():
        parts = sum(p.terms[name] for p in account.phases)
        assert parts == pytest.approx(total, rel=1e-12, abs=1e-9), name
    assert sum(p.kinetic_change for p in account.phases) == pytest.approx(
        account.total.kinetic_change, abs=1e-12)
    assert sum(p.residual for p in account.phases) == pytest.approx(
        account.total.residual, rel=1e-9, abs=1e-9)


def test_the_stored_energies_agree_by_both_routes(damping_run_rk4) -> None:
    """Quadrature of m*a*v and (p - p0)*C*dp/dt against the states' route.

    The states' route integrates the stored energy over the recorded samples only, so it
    is coarse where a chamber passes the cavitation zone (the effective bulk modulus
    falls 1000-fold within 0.2 MPa): a trapezoid on the samples was 7 % off on the cap
    side with the default BSTDNDO (its guard lets the load drop cavitate it for 6
    samples); composite Simpson between the samples converges to the quadrature."""
    total = energy_of_run(damping_run_rk4).total
    assert total.terms["kinetic"] == pytest.approx(total.kinetic_change, abs=1e-6)
    for k, name in enumerate(("compression1", "compression2")):
        assert total.terms[name] == pytest.approx(total.compression_change[k], rel=0.03)


def test_the_compiled_and_the_interpreted_integration_agree(damping_run_rk4) -> None:
    a = energy_of_run(damping_run_rk4, error_estimate=False)
    b = energy_of_run(damping_run_rk4, error_estimate=False, compiled=False)
    for name, value in a.total.terms.items():
        assert value == pytest.approx(b.total.terms[name], rel=1e-12, abs=1e-9), name


def test_bad_phases_and_supplies_are_rejected(damping_run_rk4) -> None:
    with pytest.raises(ValueError, match="phase 'late'"):
        energy_of_run(damping_run_rk4, phases=[Phase("late", 1.0, 5.0)])
    with pytest.raises(ValueError, match="not on the sample grid"):
        energy_of_run(damping_run_rk4, phases=[Phase("odd", 0.0, 1.0005)])
    with pytest.raises(ValueError, match="margin = -1.0 Pa"):
        energy_of_run(damping_run_rk4, supplies=[LoadSensingSupply(margin=-1.0)])
    with pytest.raises(ValueError, match="efficiency = 1.5 1"):
        energy_of_run(damping_run_rk4, supplies=[ConstantPressureSupply(efficiency=1.5)])


@pytest.mark.slow
@pytest.mark.parametrize("solver", ["rk4", "cvodes"])
def test_balance_closes_on_every_experiment(solver: str) -> None:
    """The paper's four runs and the duty cycle with both controllers (IDAS gave the
    residuals of CVODES to the 3 digits compared and takes 50 s more: left out)."""
    ka = default_ads_gain()
    guarded = GUARDED_DUTY_CYCLE_QUADRATURE_TOLERANCE
    runs = [
        (bstdndo_controller(meter_out="full_open"), tracking_scenario(), QUADRATURE_TOLERANCE),
        (smc_controller(meter_out="full_open"), tracking_scenario(), QUADRATURE_TOLERANCE),
        (bstdndo_controller(ads_gain=0.0), damping_scenario(), QUADRATURE_TOLERANCE),
        (bstdndo_controller(ads_gain=ka), damping_scenario(), QUADRATURE_TOLERANCE),
        (bstdndo_controller(ads_gain=ka), duty_cycle_scenario(), guarded),
        (smc_controller(ads_gain=ka), duty_cycle_scenario(), QUADRATURE_TOLERANCE),
    ]
    for controller, scenario, tolerance in runs:
        result = simulate(controller, scenario, solver=solver, compiled=solver == "rk4")
        _assert_closes(energy_of_run(result), tolerance)


# --- One metering edge by hand ---------------------------------------------------------


def test_meter_in_edge_loss_by_hand() -> None:
    """Valve 1's supply land at a steady extension, from Table 1 and the rating rule."""
    rig = PAPER_RIG
    op = solve_operating_point(0.14, 0.05, 50e3, 2.5e6, rig)
    snap = power_at(op.state, op.inputs, rig)
    p_s, p1, x_v1 = 21e6, op.p1, op.x_v1
    k_v1 = 63 * LITRE_PER_MINUTE / math.sqrt(35e5)  # Table 1: 63 L/min at 35 bar per land
    q_orifice = k_v1 * x_v1 * math.sqrt(p_s - p1)  # turbulent: p_s - p1 >> 1 bar
    assert snap.flows["q1_supply_land"] == pytest.approx(q_orifice, rel=1e-12)
    assert snap.terms["valve1_supply_land"] == pytest.approx(q_orifice * (p_s - p1),
                                                             rel=1e-12)
    # Second route, continuity of chamber 1 at rest of p1: the land feeds the piston's
    # displacement A1*v and the null leakage's net outflow K_c0/2*((p1 - p0) - (p_s - p1)).
    a1 = math.pi / 4 * 0.063**2
    k_c0 = 3e-12
    q_continuity = a1 * 0.05 + k_c0 / 2 * ((p1 - 0.0) - (p_s - p1))
    assert q_continuity == pytest.approx(q_orifice, rel=1e-6)
    assert snap.terms["valve1_supply_land"] == pytest.approx(q_continuity * (p_s - p1),
                                                             rel=1e-6)
    # The meter-out edge the same way: A2*v plus the null leakage's net inflow.
    a2 = math.pi / 4 * (0.063**2 - 0.036**2)
    p2 = op.p2
    q_out = a2 * 0.05 + k_c0 / 2 * ((p_s - p2) - (p2 - 0.0))
    assert snap.terms["valve2_tank_land"] == pytest.approx(q_out * p2, rel=1e-6)


# --- Supply models ---------------------------------------------------------------------


def _two_set_points(rig, v: float = 0.05, p2=(2.5e6, 4.0e6)):
    ops = [solve_operating_point(0.14, v, 50e3, p, rig) for p in p2]
    return ops, [power_at(op.state, op.inputs, rig) for op in ops]


def test_raising_p2_moves_loss_between_edges_and_load_sensing_pays_it() -> None:
    """Without null leakage the documented relations are exact at a steady extension:
    the meter-in land loses A2*v*dp2 of loss, the meter-out land gains it, the
    constant-pressure input and the drawn power are unchanged, the load-sensing input
    rises by A2*v*dp2/eta."""
    rig = PAPER_RIG.replace(valve_null_pressure_coefficient=0.0)
    (lo, hi), (a, b) = _two_set_points(rig)
    moved = rig.annulus_area * 0.05 * (hi.p2 - lo.p2)  # q_out * dp_out
    d = {k: b.terms[k] - a.terms[k] for k in a.terms}
    assert d["valve1_supply_land"] == pytest.approx(-moved, rel=1e-6)
    assert d["valve2_tank_land"] == pytest.approx(moved, rel=1e-6)
    assert d["supply"] == pytest.approx(0.0, abs=1e-6 * a.terms["supply"])
    assert b.pump_input["constant"] == a.pump_input["constant"]
    eta = LoadSensingSupply().efficiency
    assert b.pump_input["load-sensing"] - a.pump_input["load-sensing"] == pytest.approx(
        moved / eta, rel=1e-6)


def test_the_relations_hold_about_with_the_rigs_null_leakage() -> None:
    """With the paper rig's K_c0 the lands also carry the null leakage, which shifts
    with the pressures: the loss moved is about q_out*dp_out (within 15 %), the pump
    still delivers the same flow, and the load-sensing input rises by the whole supply
    draw times the fed chamber's pressure rise, q_supply*dp1/eta (q_supply is A1*v
    plus both valves' null leakage from supply: 35 % above A1*v here; within 10 %, since
    that leakage itself falls as the chamber pressures rise)."""
    (lo, hi), (a, b) = _two_set_points(PAPER_RIG)
    moved = PAPER_RIG.annulus_area * 0.05 * (hi.p2 - lo.p2)
    d = {k: b.terms[k] - a.terms[k] for k in a.terms}
    assert d["valve1_supply_land"] == pytest.approx(-moved, rel=0.15)
    assert d["valve2_tank_land"] == pytest.approx(moved, rel=0.15)
    assert abs(d["supply"]) < 0.01 * a.terms["supply"]
    assert b.pump_input["constant"] == a.pump_input["constant"]
    eta = LoadSensingSupply().efficiency
    q_supply = (a.flows["q_supply"] + b.flows["q_supply"]) / 2
    rise = (b.pump_input["load-sensing"] - a.pump_input["load-sensing"]) * eta
    assert rise == pytest.approx(q_supply * (hi.p1 - lo.p1), rel=0.1)
    assert q_supply / (PAPER_RIG.piston_area * 0.05) == pytest.approx(1.35, abs=0.05)


def test_load_sensing_pump_pressure_follows_the_fed_chamber() -> None:
    op = solve_operating_point(0.14, 0.05, 50e3, 2.5e6, PAPER_RIG)  # extending: 1 fed
    snap = power_at(op.state, op.inputs, PAPER_RIG)
    assert snap.pump_pressure["load-sensing"] == pytest.approx(op.p1 + 2e6, rel=1e-12)
    back = solve_operating_point(0.14, -0.05, 10e3, 2.5e6, PAPER_RIG)  # retracting: 2 fed
    assert back.x_v1 < 0 < back.x_v2
    snap = power_at(back.state, back.inputs, PAPER_RIG)
    assert snap.pump_pressure["load-sensing"] == pytest.approx(2.5e6 + 2e6, rel=1e-12)
    assert snap.pump_pressure["constant"] == 21e6


def test_constant_pressure_input_is_fixed_by_the_pump(damping_run_rk4) -> None:
    account = energy_of_run(damping_run_rk4, error_estimate=False)
    cp = account.total.supply_energy("constant")
    assert cp.input == pytest.approx(21e6 * 63 * LITRE_PER_MINUTE * 3.0 / 0.9, rel=1e-12)
    # After the 50 kN -> 0 step the valves draw more than a 63 L/min pump delivers.
    assert cp.flow_exceeded
    assert not account.phases[0].supply_energy("constant").flow_exceeded


# --- Duty cycle and Pareto -----------------------------------------------------------


def test_duty_cycle_is_inside_the_valves_capacity() -> None:
    for p2 in (1.5e6, 2.5e6, 4.0e6):
        strokes = cycle_capacity(DutyCycle(p2_set=p2))
        assert {s.stroke for s in strokes} == {"extend", "retract"}
        assert all(s.utilisation < 0.8 for s in strokes)
    extend, retract = cycle_capacity()
    assert extend.u1 > 0 > extend.u2  # valve 2 meters out
    assert retract.u1 < 0 < retract.u2  # valve 2 feeds the rod side
    sc = duty_cycle_scenario()
    assert sc.duration == pytest.approx(8.0)
    assert sc.load_force.event_times() == (1.0, 3.0, 5.0, 7.0)


def test_pareto_study_points_and_front() -> None:
    # The law without the overshoot guard: with it (the default) the guard, not ADS,
    # shapes the transient after the drop, and ADS then costs the meter-out edge less.
    study = pareto_study({"BSTDNDO": lambda rig, ka: bstdndo_controller(
        rig, ads_gain=ka, overshoot_guard=None)},
                         ads_gains=[0.0, default_ads_gain()], scenarios=["damping"],
                         error_estimate=False)
    assert len(study.points) == 2
    for p in study.points:
        assert not p.failure
        assert p.relative_residual < BALANCE_TOLERANCE
        assert p.inputs["constant"] == pytest.approx(21e6 * 63 * LITRE_PER_MINUTE * 3 / 0.9)
        assert p.inputs["load-sensing"] < p.inputs["constant"]
    off, on = study.points
    assert on.added_mass == pytest.approx(100.0)
    # ADS raises p2 during the transient: the meter-out edge and the load-sensing
    # input pay for it, the constant-pressure input does not.
    assert on.meter_out_loss > off.meter_out_loss
    assert on.inputs["load-sensing"] > off.inputs["load-sensing"]
    assert on.inputs["constant"] == off.inputs["constant"]
    front = study.front("BSTDNDO", "damping", "load-sensing")
    assert off in front


def test_pareto_records_a_failing_controller_and_rejects_bad_grids() -> None:
    def broken(rig, ka):
        raise ValueError("gain 'k1' = -1 1/s must be positive")

    study = pareto_study({"broken": broken}, ads_gains=[0.0], scenarios=["damping"])
    assert study.points[0].failure.startswith("gain 'k1'")
    assert math.isnan(study.points[0].oscillation_duration)
    with pytest.raises(ValueError, match="ads_gain = -1.0 Pa"):
        pareto_study(ads_gains=[-1.0])
    with pytest.raises(ValueError, match="p2 set-point = 30000000.0 Pa"):
        pareto_study(p2_sets=[30e6])


# --- The command -----------------------------------------------------------------------


def _energy(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "smehs_sym.cli", "energy", *args],
                          capture_output=True, text=True, check=False, timeout=120)


def test_energy_command_outputs_parse(tmp_path) -> None:
    from smehs_sym.cli.energy import main

    buf = io.StringIO()
    import contextlib

    args = ["--controller", "BSTDNDO", "--scenario", "damping", "--ka", "2e4",
            "--no-error-estimate"]  # one K_a: one run per call (the study: test_pareto_*)
    with contextlib.redirect_stdout(buf):
        assert main([*args, "--format", "json"]) == 0
    data = json.loads(buf.getvalue())
    names = {t["name"] for t in data["tables"]}
    assert {"energy_balance", "energy_pareto"} <= names
    buf = io.StringIO()
    assert data["schema"] == "smehs-sym/1" and data["command"] == "smehs-sym energy"
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(io.StringIO()):
        assert main([*args, "--format", "csv", "--supply", "load-sensing", "--out",
                     str(tmp_path)]) == 0
    rows = list(csv.reader(io.StringIO((tmp_path / "energy_balance.csv").read_text())))
    assert rows[0][0] == "controller"


@pytest.mark.parametrize("args, fragment", [
    (["--ka", "-5"], "--ka = -5.0 Pa*s^2/m"),
    (["--p2", "3e7"], "--p2 = 30000000.0 Pa"),
    (["--supply", "hydrogen"], "--supply"),
    (["--ka", "abc"], "--ka"),
    (["--margin", "-1"], "margin = -1.0 Pa"),
])
def test_energy_command_bad_values_exit_2_with_one_line(args, fragment, capsys) -> None:
    # In this process (the command's own entry point, as the shell reaches it): each
    # interpreter start costs seconds; the shell route is checked once below.
    from smehs_sym.cli import run

    assert run("energy", args) == 2
    out, err = capsys.readouterr()
    assert err.count("\n") == 1, err
    assert fragment in err
    assert out == ""


@pytest.mark.slow  # a fresh interpreter's imports (3-6 s); the refusals in-process above
def test_energy_command_from_the_shell_refuses_a_bad_value_in_one_line() -> None:
    proc = _energy("--margin", "-1")
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1, proc.stderr
    assert "margin = -1.0 Pa" in proc.stderr
    assert proc.stdout == ""


def test_every_interval_is_a_whole_number_of_samples() -> None:
    """The sample grid of the duty cycle holds every load step (validated)."""
    sc = duty_cycle_scenario(DutyCycle(cycles=1))
    sc.validate(PAPER_RIG, 1e-3, ("x_d", "p2_set"))
    t = np.array(sc.references["x_d"].times)
    assert np.all(np.diff(t) > 0)


def _tokens(text: str) -> list[object]:
    import re

    out: list[object] = []
    for tok in re.split(r"(-?\d+(?:\.\d+)?(?:e[+-]?\d+)?)", text):
        if not tok.strip():
            continue
        try:
            out.append(float(tok))
        except ValueError:
            out.append(" ".join(tok.split()))
    return out


def test_the_docs_example_is_what_the_command_prints() -> None:
    """docs/energy.md's example output is the command's (numbers to 1 %)."""
    import contextlib
    import re
    from pathlib import Path

    from smehs_sym.cli.energy import main

    doc = (Path(__file__).resolve().parent.parent / "docs" / "energy.md").read_text(
        encoding="utf-8")
    m = re.search(r"<!-- example: smehs-sym energy (.*?) -->\n(.*?)<!-- end of example -->",
                  doc, re.S)
    assert m, "docs/energy.md has no example block"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(m.group(1).split()) == 0
    documented, printed = _tokens(m.group(2)), _tokens(buf.getvalue())
    assert len(documented) == len(printed)
    for a, b in zip(documented, printed):
        if isinstance(a, float) and isinstance(b, float):
            assert b == pytest.approx(a, rel=0.01, abs=1e-5)
        else:
            assert a == b
