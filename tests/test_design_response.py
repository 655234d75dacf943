"""Tests of the BSTDNDO design response (smehs_sym/controllers/design_response.py)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from smehs_sym.controllers.bstdndo import bstdndo_controller
from smehs_sym.controllers.design_response import (
    design_error_system,
    design_load_response,
)
from smehs_sym.loop.scenarios import Constant, PiecewiseConstant, Scenario
from smehs_sym.loop.simulate import simulate
from smehs_sym.plant.params import PAPER_RIG

DROP = 2e3  # N: small enough for the linear regime (no valve or pressure limit reached)


@pytest.fixture(scope="module")
def controller():
    return bstdndo_controller(meter_out="regulate")


def _values(c):
    return dict(zip(c.parameter_names, c.parameters))


def _fast_valves(factor: float):
    return dataclasses.replace(
        PAPER_RIG,
        meter_in_valve_natural_frequency=factor * PAPER_RIG.meter_in_valve_natural_frequency,
        meter_out_valve_natural_frequency=factor * PAPER_RIG.meter_out_valve_natural_frequency)


def _sampled_peak(mode: str, rig, ts: float, step: float = 0.05, duration: float = 0.15):
    """Peak |e1| of the sampled loop on the plant after a DROP at ``step``."""
    c = bstdndo_controller(rig, sample_time=ts, meter_out="regulate", disturbance_rates=mode)
    scenario = Scenario("drop", duration, {"x_d": Constant(0.1), "p2_set": Constant(2.5e6)},
                        PiecewiseConstant((0.0, step), (50e3, 50e3 - DROP)), 2.5e6)
    result = simulate(c, scenario, rig, solver="rk4")
    e = result.position_error
    before = e[np.searchsorted(result.time, step) - 1]
    peak = float(np.max(np.abs(e[result.time >= step] - before)))
    return peak, design_load_response(c, -DROP, disturbance_rates=mode,
                                      horizon=duration - step)


@pytest.mark.slow
def test_held_sampled_loop_with_fast_valve_matches_the_design() -> None:
    # 10x faster valves and Ts = 0.1 ms: the design's assumptions (static valve,
    # continuous time) nearly hold, so the plant's peak is the design's.
    peak, design = _sampled_peak("held", _fast_valves(10.0), 1e-4)
    assert peak == pytest.approx(design.peak, rel=0.03)


@pytest.mark.slow
def test_observed_sampled_loop_with_fast_valve_matches_the_design() -> None:
    # 'observed' steps alpha3 at the load step (the fed-forward rate jumps), so the
    # valve must be 100x faster (10x leaves about 10 %) for the static-valve design.
    from smehs_sym import allow_unusual
    from smehs_sym.plant.params import UnusualParameterWarning

    # a 100x valve (8 kHz) is outside a real valve's range on purpose
    with allow_unusual(), pytest.warns(UnusualParameterWarning):
        peak, design = _sampled_peak("observed", _fast_valves(100.0), 2e-5)
    assert peak == pytest.approx(design.peak, rel=0.03)


def test_held_promises_more_than_twice_the_observed_peak(controller) -> None:
    held = design_load_response(controller, -DROP, disturbance_rates="held")
    observed = design_load_response(controller, -DROP, disturbance_rates="observed")
    assert held.peak > 2 * observed.peak
    assert held.disturbance_rates == "held"
    # the forcing of the z3 equation differs by eta_i2, as derived
    assert held.gain("forcing") - observed.gain("forcing") == pytest.approx(
        held.gain("eta_i2"))


def _independent_trace(values, mode, load_change, release_time, t_eval):
    """The error ODE typed again from the derivation, integrated by scipy."""
    k1, k2, k3, eta = (values[n] for n in ("k1", "k2", "k3", "eta_i2"))
    w12, w23 = values["coupling_12"], values["coupling_23"]
    m, b = values["moving_mass"], values["viscous_friction"]
    a1 = np.pi / 4 * values["piston_diameter"] ** 2
    c1 = a1 / m
    forcing = k1 + k2 - b / m + (eta if mode == "held" else 0.0)
    jump = load_change / m * -1.0

    def rhs(t, z):
        e1, e2, z3, th = z
        rate = jump / release_time if (release_time > 0 and t < release_time) else 0.0
        return [-k1 * e1 + e2, -w12 * e1 - k2 * e2 + z3 + th,
                -w23 * c1**2 * e2 - k3 * z3 + forcing * th, -eta * th + rate]

    z0 = [0, 0, 0, jump if release_time == 0 else 0.0]
    sol = solve_ivp(rhs, (0, t_eval[-1]), z0, t_eval=t_eval, method="LSODA",
                    rtol=1e-10, atol=1e-12, max_step=release_time / 20 or np.inf)
    return sol.y[0]


@pytest.mark.parametrize("mode", ["held", "observed"])
@pytest.mark.parametrize("release_time", [0.0, 0.01])
def test_response_matches_an_independent_transcription(controller, mode,
                                                       release_time) -> None:
    r = design_load_response(controller, -DROP, release_time=release_time, horizon=0.2,
                             resolution=1e-4, disturbance_rates=mode)
    other = _independent_trace(_values(controller), mode, -DROP, release_time, r.time)
    scale = np.max(np.abs(other))
    assert np.max(np.abs(r.position_error - other)) / scale < 1e-4


def test_response_is_linear_in_the_load_change(controller) -> None:
    small = design_load_response(controller, -DROP)
    large = design_load_response(controller, -25 * DROP)
    assert large.peak == pytest.approx(25 * small.peak, rel=1e-9)
    assert large.time_of_peak == small.time_of_peak
    up = design_load_response(controller, DROP)
    np.testing.assert_allclose(up.position_error, -small.position_error, rtol=0, atol=1e-15)
    # a drop of a load opposing extension lets the rod run ahead: e1 > 0
    assert small.position_error[np.argmax(np.abs(small.position_error))] > 0


def test_a_release_ramp_lowers_the_peak(controller) -> None:
    step = design_load_response(controller, -DROP)
    ramp = design_load_response(controller, -DROP, release_time=0.01)
    slower = design_load_response(controller, -DROP, release_time=0.05)
    assert slower.peak < ramp.peak < step.peak
    assert 0 < step.settling_time < 0.3


def test_state_space_has_the_design_structure(controller) -> None:
    sys = design_error_system(_values(controller), "held")
    poles = np.linalg.eigvals(np.asarray(sys.A))
    assert np.all(poles.real < 0)
    # the NDO pole is eta_i2 itself
    assert np.min(np.abs(poles + _values(controller)["eta_i2"])) < 1e-9


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"load_change": float("nan")}, "'load_change'"),
    ({"release_time": -1e-3}, "'release_time'"),
    ({"horizon": 0.0}, "'horizon'"),
    ({"resolution": -1.0}, "'resolution'"),
    ({"resolution": 1.0}, "'resolution'"),
    ({"resolution": 1e-9}, "resolution"),
    ({"disturbance_rates": "fed"}, "'disturbance_rates'"),
])
def test_bad_arguments_raise_clearly(controller, kwargs, message) -> None:
    args = {"load_change": -DROP, **kwargs}
    with pytest.raises(ValueError, match=message):
        design_load_response(controller, **args)


def test_a_controller_without_the_design_is_refused() -> None:
    paper = bstdndo_controller(meter_out="regulate", structure="paper")
    with pytest.raises(ValueError, match="'controller'"):
        design_load_response(paper, -DROP)
    with pytest.raises(ValueError, match="no value for"):
        design_error_system({"k1": 1.0})
    with pytest.raises(ValueError, match="'disturbance_rates'"):
        bstdndo_controller(disturbance_rates="obs")


def _study():
    from smehs_sym.paper.design_study import DesignRow, DesignStudy, OptionCost

    rows = (DesignRow(2e3, "held", 1.1e-3, 0.97e-3, 1.1e-3),
            DesignRow(2e3, "observed", 0.42e-3, 0.47e-3, 0.47e-3))
    costs = (OptionCost("held", 2e-4, 0.04, "ok", 2.8e-3, 0.07, 3e-6),
             OptionCost("observed", 2e-4, 0.07, "unstable", 3.5e-3, 0.02, 5e-5))
    return DesignStudy(rows, costs, 11.7e-3, 8.3e-3, 200.0, 500.0)


def test_design_table_is_generated_from_the_study() -> None:
    from smehs_sym.presentation.design_table import BEGIN, END, design_markdown

    text = design_markdown(_study())
    assert text.startswith(BEGIN) and text.rstrip().endswith(END)
    assert "| 2 | held | 1.1 | 0.97 | 0.88 | 1.1 | 1.00 |" in text
    assert "ok with 'held' and unstable with 'observed'" in text
    assert "The default stays 'held': 'observed' loses the tracking run." in text
    assert "11.7 mm at the paper's eta_i2 = 200 1/s" in text
    assert "needs a faster valve" in text  # 12 % off against 0 %


def test_design_script_refuses_a_file_without_the_block(tmp_path) -> None:
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    target = tmp_path / "doc.md"
    target.write_text("# no markers\n")
    run = subprocess.run([sys.executable, str(root / "analysis" / "design_response.py"),
                          "--write", str(target)], capture_output=True, text=True,
                         env={"PYTHONPATH": str(root)}, timeout=120)
    assert run.returncode == 2
    assert run.stderr.count("\n") == 1 and "no '<!-- BEGIN" in run.stderr
    assert target.read_text() == "# no markers\n"
