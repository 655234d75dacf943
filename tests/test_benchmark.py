"""The benchmark (smehs_sym/benchmarks/, smehs-sym bench) and its plain numpy baselines
(smehs_sym/benchmarks/baseline_numpy.py).

No timing is asserted here (machines are noisy); the only performance assertion is the
deterministic instruction count of the generated controller step.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from smehs_sym.benchmarks import harness as benchmark
from smehs_sym.benchmarks.baseline_numpy import NumpyPlant
from smehs_sym.plant.model import plant
from smehs_sym.plant.params import PAPER_RIG

pytestmark = pytest.mark.slow  # runs the benchmark's quick mode (compiles, times, profiles)

ROOT = Path(__file__).resolve().parents[1]

RATE_SCALE = np.array([0.3, 100.0, 1e9, 1e9, 700.0, 5e5, 700.0, 5e5])
STATE_SCALE = np.array([0.28, 0.3, 2.1e7, 2.1e7, 1.0, 700.0, 1.0, 700.0])


def _casadi_jacobian() -> ca.Function:
    x = ca.SX.sym("x", 8)
    u = ca.SX.sym("u", 6)
    p = ca.SX.sym("p", len(PAPER_RIG.to_vector()))
    return ca.Function("J", [x, u, p], [ca.jacobian(plant().ode(x, u, p), x)])


def test_numpy_plant_equals_the_casadi_model_everywhere_including_the_limits():
    # Friction and cross-port leakage switched on so that every term is exercised.
    rig = PAPER_RIG.replace(coulomb_friction=300.0, stribeck_excess=90.0,
                               cross_port_leakage=1e-13)
    npl, pv, J = NumpyPlant(rig), rig.to_vector(), _casadi_jacobian()
    rng = np.random.default_rng(7)
    lo = np.array([-1e-3, -0.5, -0.5e6, -0.5e6, -1.2, -300, -1.2, -300])
    hi = np.array([0.281, 0.5, 24e6, 24e6, 1.2, 300, 1.2, 300])
    for k in range(400):
        x = rng.uniform(lo, hi)
        if k % 4 == 0:  # inside the laminar band of the meter-in supply land
            x[2] = rig.supply_pressure + rng.uniform(-2e5, 2e5)
        if k % 4 == 1:  # near the stroke ends and the cavitation floor
            x[0] = rng.choice([rng.uniform(-2e-4, 2e-4), rig.stroke + rng.uniform(-2e-4, 2e-4)])
            x[3] = rng.uniform(-0.2e6, 0.0)
        u = np.array([*rng.uniform(-1.5, 1.5, 2), rng.uniform(-6e4, 6e4),
                      *rng.uniform(-1e6, 1e6, 2), rng.uniform(-1e3, 1e3)])
        f, Jn = npl.rhs_and_jacobian(x, u)
        want_f = np.array(plant().ode(x, u, pv)).ravel()
        want_J = np.array(J(x, u, pv))
        np.testing.assert_allclose(f / RATE_SCALE, want_f / RATE_SCALE, rtol=0, atol=1e-11)
        jac_scale = RATE_SCALE[:, None] / STATE_SCALE[None, :]
        np.testing.assert_allclose(Jn / jac_scale, want_J / jac_scale, rtol=0, atol=1e-9)


def test_numpy_plant_measures_position_and_pressures():
    x = np.arange(8.0)
    np.testing.assert_array_equal(NumpyPlant(PAPER_RIG).measure(x),
                                  np.array(plant().measure(x)).ravel())


def test_check_close_rejects_a_mismatch_and_nan():
    benchmark.check_close("same", np.ones(3), np.ones(3) * (1 + 1e-9), 1.0, 1e-6)
    with pytest.raises(benchmark.BaselineMismatchError, match="differ by"):
        benchmark.check_close("off", np.ones(3), np.ones(3) * 1.1, 1.0, 1e-6)
    with pytest.raises(benchmark.BaselineMismatchError, match="non-finite"):
        benchmark.check_close("nan", np.array([np.nan]), np.array([1.0]), 1.0, 1e-6)


def test_time_repeated_reports_medians_of_all_repeats():
    calls = []
    t = benchmark.time_repeated(lambda: calls.append(1), repeats=3, warmup=2)
    assert len(calls) == 5 and len(t.samples) == 3
    assert t.spread[0] <= t.median <= t.spread[1]
    with pytest.raises(ValueError, match="repeats"):
        benchmark.time_repeated(lambda: None, repeats=0)


def test_speedup_figure_ratio_and_target():
    fast = benchmark.Timing((1.0, 2.0, 3.0))
    slow = benchmark.Timing((100.0, 120.0, 140.0))
    f = benchmark.speedup_figure("k", "t", fast, slow, "b", 50.0)
    assert f.ratio == pytest.approx(60.0) and f.met is True
    f = benchmark.speedup_figure("k", "t", fast, slow, "b", 100.0)
    assert f.met is False


EXPECTED_FIGURES = {
    "sim.cvodes", "sim.cvodes_compiled", "sim.idas", "sim.idas_compiled", "sim.rk4_compiled",
    "sim.rk4_compiled.realtime", "sim.rk4_adaptive_compiled.realtime",
    "sim.rk4_adaptive_compiled.accuracy", "sim.rk4_adaptive_fast_compiled.accuracy",
    "sim.rk4_adaptive_fast_compiled.realtime", "mc.runs_per_s.1", "mc.runs_per_s.2",
    "mc.linearity", "damping.scaling", "mem.montecarlo_tenth",
    "damping.map", "step.c_vs_python", "step.instructions.double", "step.instructions.unfolded",
    "step.instructions.previous", "mem.damping_map",
    "mem.montecarlo", "mc.parallel", "ident.fit4",
}


@pytest.fixture(scope="module")
def quick_run() -> dict:
    """One ``analysis/benchmark.py --quick --format json`` run, as ``make bench`` starts it."""
    done = subprocess.run(
        [sys.executable, str(ROOT / "analysis" / "benchmark.py"), "--quick", "--format",
         "json"], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert done.returncode == 0, done.stderr[-3000:]
    doc = json.loads(done.stdout)  # one document of the shared schema
    assert doc["schema"] == "smehs-sym/1" and doc["tables"][0]["name"] == "benchmark"
    return doc["data"]


def test_quick_run_reports_every_figure_with_a_number_or_a_reason(quick_run):
    figures = {f["key"]: f for f in quick_run["figures"]}
    assert EXPECTED_FIGURES <= set(figures), EXPECTED_FIGURES - set(figures)
    for f in figures.values():
        if f["available"]:
            assert np.isfinite(f["value"]) and f["value"] > 0, f
            if f["baseline"] is not None:
                assert np.isfinite(f["baseline"]) and f["ratio"] == pytest.approx(
                    f["baseline"] / f["value"])
            if f["target"]:
                assert isinstance(f["met"], bool), f
        else:
            assert f["note"].startswith("not available: ") and f["met"] is None, f
    assert quick_run["settings"]["quick"] is True
    for key in ("cpu", "nproc", "memory_gib", "date_utc"):
        assert quick_run["machine"][key], key


def test_quick_run_measured_the_toolkit_paths(quick_run):
    # Every toolkit part exists by now; a figure that is not available is a defect.
    missing = {f["key"]: f["note"] for f in quick_run["figures"] if not f["available"]
               and f["key"] in EXPECTED_FIGURES}
    if shutil.which("valgrind") is None:
        missing.pop("step.instructions.double", None)
    assert not missing, missing


def test_text_format_has_one_row_per_figure(quick_run):
    figures = [benchmark.Figure(**{k: (tuple(v) if isinstance(v, list) else v)
                                   for k, v in f.items() if k != "available"})
               for f in quick_run["figures"]]
    settings = benchmark.Settings(**quick_run["settings"])
    text = benchmark.format_text(figures, quick_run["machine"], settings, ["a note"])
    for f in figures:
        assert f"\n{f.key} " in text or f"\n{f.key}\n" in text
    assert "QUICK" in text and "a note" in text


# Regression ceiling of the deterministic instruction count (double build, callgrind,
# host gcc -O2, the benchmark's driver over the recorded run): the target, 2 000,
# which the default export meets with margin (lean defaults, folded rig, observer speeds
# and the off meter-out lead folded, input pointers tested once); a change that costs
# the margin fails here, not only in the benchmark's table.
INSTRUCTION_CEILING = 2_000


@pytest.mark.toolchain
def test_instructions_per_controller_step_stay_under_the_ceiling(quick_run):
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind is not installed (make system-deps installs it)")
    fig = {f["key"]: f for f in quick_run["figures"]}["step.instructions.double"]
    assert fig["available"], fig["note"]
    assert 100 < fig["value"] <= INSTRUCTION_CEILING
