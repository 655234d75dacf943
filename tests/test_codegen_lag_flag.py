"""``smehs-sym codegen --pressure-sensor-lag SECONDS``: the BSTDNDO told its pressure
transducers' lag, exported from the command line (validated as the builder validates:
τ ≤ 10·Ts, one line, exit 2, nothing written); the generated step equals the CasADi step
of the lag-aware controller built on its own (the folder's ``make check``), and it is the
lag-aware controller (its CasADi replay differs from the ideal-sensor one)."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from smehs_sym.cli import run
from smehs_sym.paper.experiments import damping_controller

TAU = 1.5e-3


@pytest.mark.parametrize("argv, needles", [
    (["--pressure-sensor-lag", "0.02"], ("'pressure_sensor_lag' = 0.02 s", "10 sample times",
                                         "ms instead of s")),
    (["--pressure-sensor-lag", "-1e-3"], ("'pressure_sensor_lag' = -0.001 s", ">= 0")),
    (["--pressure-sensor-lag", "1e-3", "--controller", "smc"], ("bstdndo only",)),
    (["--pressure-sensor-lag", "1e-3", "--fmu", "plant"], ("--pressure-sensor-lag",
                                                          "--fmu plant")),
])
def test_a_bad_lag_is_one_line_exit_2_and_nothing_written(argv, needles, tmp_path, capsys):
    out = tmp_path / "gen"
    assert run("codegen", ["--out", str(out), "--no-report", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1, err
    for needle in needles:
        assert needle in err, err
    assert not out.exists() and list(tmp_path.iterdir()) == []


def _replay(controller, y, r):
    pc = controller.parameters
    xc = np.array(controller.init(y[0], r[0], pc)).ravel()
    us = []
    for yk, rk in zip(y, r):
        u, xc, _ = controller.step(xc, yk, rk, pc)
        xc = np.array(xc).ravel()
        us.append(np.array(u).ravel())
    return np.array(us)


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("cc") is None or shutil.which("make") is None,
                    reason="cc/make not installed")
def test_the_generated_lag_aware_step_equals_the_casadi_step(tmp_path, capsys):
    out = tmp_path / "gen"
    assert run("codegen", ["--out", str(out), "--no-report",
                           "--pressure-sensor-lag", str(TAU)]) == 0
    capsys.readouterr()
    check = subprocess.run(["make", "-s", "-C", str(out), "check"], capture_output=True,
                           text=True, timeout=300)
    assert check.returncode == 0, check.stdout + check.stderr
    seq = np.loadtxt(out / "input_sequence.csv", delimiter=",", skiprows=1)
    expected = np.loadtxt(out / "expected_output.csv", delimiter=",", skiprows=1)
    y, r = seq[:, :3], seq[:, 3:]
    aware = _replay(damping_controller(pressure_sensor_lag=TAU), y, r)
    ideal = _replay(damping_controller(), y, r)
    scale = np.max(np.abs(aware), axis=0)
    np.testing.assert_allclose(expected[:, :2], aware, rtol=0, atol=1e-12 * scale.max())
    assert np.max(np.abs(aware - ideal)) > 1e-3  # the lag is in the exported step
