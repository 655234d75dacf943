"""Tests of the FMI 2.0 Co-Simulation FMUs (smehs_sym/codegen/fmu.py, fmu_table.py).

Checked by routes independent of the generator: FMPy's validator on every FMU; FMPy
loading the binaries and reading back every start value, compared with the XML and
with the Python objects the table came from; the FMUs driven by FMPy against the
simulator (open loop with recorded signals, and both FMUs in a closed loop run by the
small master of this file); the FMI API misused on purpose; the same C fuzzed under
ASan + UBSan by codegen/host/fmu_fuzz.c; and ``fmpy compile`` rebuilding the binary
from ``sources/``.
"""

from __future__ import annotations

import dataclasses
import functools
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")

from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import (  # noqa: E402
    FMU2Slave,
    defaultCallbacks,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2True,
)
from fmpy.validation import validate_fmu  # noqa: E402

from smehs_sym import codegen as cg  # noqa: E402
from smehs_sym.cli import run as run_cli  # noqa: E402
from smehs_sym.codegen import fmu as cg_fmu  # noqa: E402
from smehs_sym.codegen.exported import CONTROLLER_CHOICES, exported_controller  # noqa: E402
from smehs_sym.codegen.fmu_table import si_exponents, variable_table_markdown  # noqa: E402
from smehs_sym.loop.metrics import load_step_metrics  # noqa: E402
from smehs_sym.loop.plant_step import STATE_SCALE, rk4_increment  # noqa: E402
from smehs_sym.loop.simulate import compare_trajectories, simulate  # noqa: E402
from smehs_sym.paper.scenarios import DAMPING_LOAD_STEP_TIME, damping_scenario  # noqa: E402
from smehs_sym.plant.model import STATES, plant  # noqa: E402
from smehs_sym.plant.params import PAPER_RIG, RigParameters  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
DOUBLE_RTOL = 1e-12
"""FMU (double C) vs the simulator, relative to the entry's scale (as test_codegen)."""
RK4_VS_CVODES = 1e-3
"""The fast path's stated accuracy: scaled-state difference of the fixed-step RK4 and
CVODES runs (tests/test_simulate.py::test_cvodes_idas_and_rk4_agree)."""
TS = 1e-3

needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")
pytestmark = [needs_gcc, pytest.mark.toolchain]


def _bstdndo_fast(names):
    """``names`` as parameters: BSTDNDO in make test-fast, the other controllers' FMUs
    (a build of 3-4 s each, on 2 cores) only in make test."""
    return [pytest.param(n, marks=() if n == "bstdndo" else pytest.mark.slow)
            for n in names]


# --- Fixtures: the FMUs, built once -------------------------------------------------------


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    """``fmus(kind)``: the FMU of controller ``kind`` or of the plant (``"plant"``)."""
    root = tmp_path_factory.mktemp("fmus")

    @functools.cache
    def get(kind: str) -> cg_fmu.GeneratedFmu:
        if kind == "plant":
            return cg_fmu.plant_fmu(root / kind)
        return cg_fmu.controller_fmu(exported_controller(kind), root / kind)

    return get


@pytest.fixture(scope="session")
def runs():
    """``runs(name)``: the damping experiment of controller ``name`` (1.3 s, RK4)."""

    @functools.cache
    def get(name: str):
        return simulate(exported_controller(name), damping_scenario(duration=1.3),
                        solver="rk4")

    return get


class Slave:
    """An FMU instantiated by FMPy with a logger that keeps the messages."""

    def __init__(self, fmu: cg_fmu.GeneratedFmu, unzip: Path, name: str = "i",
                 guid: str | None = None) -> None:
        if not unzip.exists():
            extract(str(fmu.path), unzip)
        self.md = read_model_description(str(unzip))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages: list[tuple[int, str, str]] = []
        self._logger = fmi2CallbackLoggerTYPE(self._log)  # kept alive with the instance
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._logger
        self.callbacks.allocateMemory = defaultCallbacks.allocateMemory
        self.callbacks.freeMemory = defaultCallbacks.freeMemory
        self.fmu = FMU2Slave(guid=guid or self.md.guid, unzipDirectory=str(unzip),
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)

    def _log(self, env, name, status, category, message) -> None:
        self.messages.append((int(status), category.decode(), message.decode()))

    def start(self, values: dict[str, float] | None = None) -> None:
        """Instantiate, set ``values`` in initialisation mode and initialise at t = 0."""
        self.fmu.instantiate(callbacks=self.callbacks)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        if values:
            self.set(values)
        self.fmu.exitInitializationMode()

    def set(self, values: dict[str, float]) -> None:
        self.fmu.setReal([self.vr[n] for n in values], [float(v) for v in values.values()])

    def get(self, names) -> np.ndarray:
        return np.array(self.fmu.getReal([self.vr[n] for n in names]))

    def step(self, t: float, h: float = TS) -> int:
        """The status of fmi2DoStep(t, h)."""
        try:
            return self.fmu.fmi2DoStep(self.fmu.component, t, h, fmi2True)
        except FMICallException as exc:
            return exc.status

    def status(self, method: str, *args) -> int:
        """The status of a high-level FMPy call (it raises beyond fmi2Warning)."""
        try:
            getattr(self.fmu, method)(*args)
        except FMICallException as exc:
            return exc.status
        return 0

    def last(self) -> str:
        return self.messages[-1][2] if self.messages else ""

    def free(self) -> None:
        self.fmu.freeInstance()


def assert_close_scaled(actual, expected, rtol: float, what: str) -> float:
    actual, expected = np.atleast_2d(actual), np.atleast_2d(expected)
    scale = np.max(np.abs(expected), axis=0, keepdims=True) + 1e-300
    worst = float(np.max(np.abs(actual - expected) / (np.abs(expected) + scale)))
    assert worst <= rtol, f"{what}: worst scaled difference {worst:.3g} > {rtol:g}"
    return worst


MEASUREMENTS = ("x_L", "p1", "p2")


# --- What was written, and what FMPy's validator says -------------------------------------


@pytest.mark.slow  # fmpy validate per FMU, seconds each
@pytest.mark.parametrize("kind", [*CONTROLLER_CHOICES, "plant"])
def test_fmpy_validate_finds_no_problems(fmus, kind):
    written = fmus(kind)
    assert validate_fmu(str(written.path)) == []
    md = read_model_description(str(written.path))
    cs = md.coSimulation
    assert md.fmiVersion == "2.0" and md.modelExchange is None
    assert cs.modelIdentifier == written.model.model_identifier
    assert not cs.needsExecutionTool and not cs.canGetAndSetFMUstate
    assert cs.canHandleVariableCommunicationStepSize == (kind == "plant")
    assert float(md.defaultExperiment.stepSize) == TS
    with zipfile.ZipFile(written.path) as zf:
        names = set(zf.namelist())
    mid = written.model.model_identifier
    assert {"modelDescription.xml", f"binaries/linux64/{mid}.so",
            *[f"sources/{f}" for f in written.source_files],
            *[f"sources/{h}" for h in cg_fmu.FMI2_HEADERS]} <= names


@pytest.mark.parametrize("kind", [*_bstdndo_fast(CONTROLLER_CHOICES), "plant"])
def test_every_xml_start_value_is_the_c_default(fmus, kind, tmp_path):
    # Route 1: FMPy instantiates the binary and reads every variable in initialisation
    # mode; each must equal the XML's start exactly. Route 2: the XML against the Python
    # objects the table came from (controller parameters and units, rig, start point).
    written = fmus(kind)
    s = Slave(written, tmp_path / "u")
    s.fmu.instantiate(callbacks=s.callbacks)
    s.fmu.enterInitializationMode()
    variables = s.md.modelVariables
    values = np.array(s.fmu.getReal([v.valueReference for v in variables]))
    s.free()
    for v, got in zip(variables, values):
        if v.causality == "output":
            assert v.start is None and np.isfinite(got), v.name  # computed at init
        else:
            assert got == float(v.start), (v.name, got, v.start)
    assert [v.valueReference for v in variables] == list(range(len(variables)))
    xml = {v.name: v for v in variables}
    if kind == "plant":
        for name, value in zip(RigParameters.field_names(), PAPER_RIG.to_vector()):
            assert float(xml[name].start) == value and xml[name].unit == \
                RigParameters.unit(name)
        start = cg_fmu.damping_start(PAPER_RIG)
        assert [float(xml[f"{n}_0"].start) for n in STATES.names] == list(start.state)
        outputs = [v.name for v in variables if v.causality == "output"]
        assert outputs == list(STATES.names)
    else:
        c = exported_controller(kind)
        for name, value, unit in zip(c.parameter_names, c.parameters, c.parameter_units):
            assert float(xml[name].start) == value and xml[name].unit == unit, name
            assert xml[name].variability == "tunable"
        outputs = [v.name for v in variables if v.causality == "output"]
        assert outputs == ["u1", "u2", *c.diagnostic_names]
        inputs = [v.name for v in variables if v.causality == "input"]
        assert inputs == [*MEASUREMENTS, *c.reference_names]


def test_units_are_defined_in_si_base_units(fmus):
    md = read_model_description(str(fmus("plant").path))
    units = {u.name: u.baseUnit for u in md.unitDefinitions}
    pa, flow = units["Pa"], units["m^3/(s*Pa)"]
    assert (pa.kg, pa.m, pa.s) == (1, -1, -2)
    assert (flow.kg, flow.m, flow.s) == (-1, 4, 1)
    assert si_exponents("N*s/m") == {"kg": 1, "s": -1}
    assert si_exponents("Pa^2*s^2/m^2") == {"kg": 2, "m": -4, "s": -2}
    assert si_exponents("rad/s") == {"s": -1, "rad": 1}
    with pytest.raises(cg.CodegenError, match="unknown symbol 'bar'"):
        si_exponents("bar/s")


def test_binary_exports_fmi_only_and_references_no_heap_or_stdio(fmus, tmp_path):
    for kind in ("bstdndo", "plant"):
        written = fmus(kind)
        so = Path(extract(str(written.path), tmp_path / kind)) / "binaries" / "linux64" / \
            f"{written.model.model_identifier}.so"
        undefined = cg.run_tool(["nm", "-D", "--undefined-only", str(so)])
        for name in ("malloc", "calloc", "realloc", "free", "printf", "fprintf", "puts",
                     "fputs", "fwrite", "putchar", "perror", "write"):
            assert not re.search(rf"\b{name}\b", undefined), (kind, name)
        defined = cg.run_tool(["nm", "-D", "--defined-only", str(so)])
        exported = {line.split()[-1] for line in defined.splitlines()
                    if line.split()[1] == "T"}
        assert "fmi2DoStep" in exported and all(s.startswith("fmi2") for s in exported)


# --- Against the simulator ------------------------------------------------------------------


@pytest.mark.parametrize("name", _bstdndo_fast(CONTROLLER_CHOICES))
def test_controller_fmu_gives_the_simulators_commands(fmus, runs, name, tmp_path):
    run = runs(name)
    y = np.array(plant().measure(run.states[:-1].T)).T
    r = run.references[:-1]
    s = Slave(fmus(name), tmp_path / "u")
    inputs = [*MEASUREMENTS, *run.reference_names]
    s.start(dict(zip(inputs, [*y[0], *r[0]])))
    outputs = ["u1", "u2", *run.diagnostic_names]
    got = []
    for k in range(len(y)):
        s.set(dict(zip(inputs, [*y[k], *r[k]])))
        got.append(s.get(outputs))
        assert s.step(k * TS) == 0
    s.free()
    got = np.array(got)
    err = assert_close_scaled(got[:, :2], run.commands, DOUBLE_RTOL, "u")
    assert_close_scaled(got[:, 2:], run.diagnostics, DOUBLE_RTOL, "diag")
    print(f"{name} FMU vs simulator over {len(y)} samples: scaled command difference "
          f"{err:.3g}")
    assert not [m for m in s.messages if m[0] != 0]


def drive_plant(s: Slave, x0, commands, load, h: float = TS) -> np.ndarray:
    """States of the plant FMU from ``x0`` with piecewise-constant commands and load."""
    s.start({f"{n}_0": v for n, v in zip(STATES.names, x0)})
    xs = [s.get(STATES.names)]
    for k in range(len(commands)):
        s.set({"u1": commands[k][0], "u2": commands[k][1], "f_L": load[k]})
        assert s.step(k * h, h) == 0
        xs.append(s.get(STATES.names))
    s.free()
    return np.array(xs)


def test_plant_fmu_gives_the_simulators_states(fmus, runs, tmp_path):
    # Same integrator (RK4, 16 substeps per Ts) on the recorded commands: equal to 1e-12;
    # against CVODES on a CVODES run's commands: within the fast path's accuracy.
    run = runs("bstdndo")
    xs = drive_plant(Slave(fmus("plant"), tmp_path / "u"), run.states[0], run.commands,
                     run.load_force)
    same = float(np.max(np.abs(xs - run.states) / STATE_SCALE))
    assert same <= DOUBLE_RTOL
    cv = simulate(exported_controller("bstdndo"), damping_scenario(duration=1.3))
    xs = drive_plant(Slave(fmus("plant"), tmp_path / "u"), cv.states[0], cv.commands,
                     cv.load_force)
    scaled = xs / STATE_SCALE
    vs_cvodes = float(np.max(np.abs(scaled - cv.scaled_states()))
                      / max(np.max(np.abs(cv.scaled_states())), 1.0))
    position = float(np.max(np.abs(xs[:, 0] - cv.states[:, 0])))
    print(f"plant FMU vs simulator RK4: {same:.3g} (scaled states); vs CVODES on its "
          f"commands: {vs_cvodes:.3g} (compare_trajectories metric), position "
          f"{position * 1e6:.3g} um")
    assert vs_cvodes <= RK4_VS_CVODES


def test_plant_fmu_splits_any_step_into_equal_substeps_no_longer_than_the_fixed_one(
        fmus, runs, tmp_path):
    # The rule: n = ceil(h / h_max) equal RK4 substeps, h_max = Ts/16, checked against
    # the RK4 formula evaluated here with the same substeps.
    run = runs("bstdndo")
    written = fmus("plant")
    h_max = written.model.max_substep
    assert h_max == TS / 16
    p = PAPER_RIG.to_vector()
    for h, n_sub in ((0.4e-3, 7), (2e-3, 32), (TS, 16), (h_max / 3, 1)):
        steps = 6
        commands = run.commands[400:400 + steps]
        load = run.load_force[400:400 + steps]
        xs = drive_plant(Slave(written, tmp_path / "u"), run.states[400], commands, load, h)
        x = run.states[400].copy()
        ref = [x.copy()]
        for k in range(steps):
            u = [*commands[k], load[k], 0.0, 0.0, 0.0]
            for _ in range(n_sub):
                x = np.array(rk4_increment(x, u, p, h / n_sub)).ravel()
            ref.append(x.copy())
        assert np.max(np.abs(xs - np.array(ref)) / STATE_SCALE) <= DOUBLE_RTOL, h


class Master:
    """A small co-simulation master: both FMUs, values exchanged every Ts."""

    def __init__(self, controller: Slave, plant_fmu: Slave) -> None:
        self.c, self.p = controller, plant_fmu

    def run(self, x0, references: np.ndarray, load: np.ndarray, reference_names):
        self.p.start({f"{n}_0": v for n, v in zip(STATES.names, x0)})
        inputs = [*MEASUREMENTS, *reference_names]
        y0 = self.p.get(MEASUREMENTS)
        self.c.start(dict(zip(inputs, [*y0, *references[0]])))
        xs, us = [self.p.get(STATES.names)], []
        for k in range(len(load)):
            t = k * TS
            y = self.p.get(MEASUREMENTS)
            self.c.set(dict(zip(inputs, [*y, *references[k]])))
            u = self.c.get(["u1", "u2"])
            self.p.set({"u1": u[0], "u2": u[1], "f_L": load[k]})
            assert self.c.step(t) == 0 and self.p.step(t) == 0
            xs.append(self.p.get(STATES.names))
            us.append(u)
        self.c.free()
        self.p.free()
        return np.array(xs), np.array(us)


def test_two_fmus_in_closed_loop_reproduce_the_damping_experiment(fmus, tmp_path):
    # §5.3 (3 s, load 50 kN -> 0 at 1 s) by the master above against the simulator with
    # the same controller and the same fixed-step plant integrator.
    c = exported_controller("bstdndo")
    scenario = damping_scenario()
    sim = simulate(c, scenario, solver="rk4")
    _, refs, load = scenario.sample(TS, c.reference_names)
    master = Master(Slave(fmus("bstdndo"), tmp_path / "c", "controller"),
                    Slave(fmus("plant"), tmp_path / "p", "plant"))
    xs, us = master.run(sim.states[0], refs, load, c.reference_names)
    diff = float(np.max(np.abs(xs - sim.states) / STATE_SCALE))
    du = float(np.max(np.abs(us - sim.commands)))
    cosim = dataclasses.replace(sim, states=xs, commands=us)
    ours = load_step_metrics(cosim, DAMPING_LOAD_STEP_TIME)
    theirs = load_step_metrics(sim, DAMPING_LOAD_STEP_TIME)
    print(f"co-simulation vs simulator, §5.3 3 s: scaled states {diff:.3g}, commands "
          f"{du:.3g}; overshoot {ours.max_overshoot * 1e3:.4f} vs "
          f"{theirs.max_overshoot * 1e3:.4f} mm, oscillation "
          f"{ours.oscillation_duration:.3f} vs {theirs.oscillation_duration:.3f} s")
    assert diff <= 1e-10 and du <= 1e-10
    assert compare_trajectories(cosim, sim) <= 1e-10
    assert abs(ours.max_overshoot - theirs.max_overshoot) <= 1e-9
    assert ours.oscillation_duration == theirs.oscillation_duration


# --- Bad use through the FMI API -----------------------------------------------------------


def test_bad_use_of_the_controller_fmu_is_refused_with_a_logged_reason(fmus, runs, tmp_path):
    name = "bstdndo"
    written = fmus(name)
    c = exported_controller(name)
    s = Slave(written, tmp_path / "u")
    fmu = s.fmu

    def refused(method, *args, pattern: str) -> None:
        assert s.status(method, *args) == 3, method  # fmi2Error
        assert re.search(pattern, s.last()), s.last()
        assert s.messages[-1][1] == "logStatusError"

    # Out of order
    fmu.instantiate(callbacks=s.callbacks)
    refused("exitInitializationMode", pattern="fmi2ExitInitializationMode called in state "
            "instantiated")
    assert s.status("reset") == 0
    refused("doStep", 0.0, TS, pattern="fmi2DoStep called in state instantiated")
    fmu.reset()
    refused("getReal", [0], pattern="fmi2GetReal called in state instantiated")
    fmu.reset()
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    refused("enterInitializationMode", pattern="called in state stepComplete")
    refused("doStep", 0.0, TS, pattern="called in state error")  # stays in error state
    fmu.reset()
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    y0 = s.get(MEASUREMENTS)
    # NaN and Inf inputs: refused, nothing taken (all or nothing)
    refused("setReal", [s.vr["x_L"], s.vr["p1"]], [0.12, float("nan")],
            pattern=r"p1 \(value reference 1\) = nan refused, nothing set: the value is "
                    "not finite")
    assert np.array_equal(s.get(MEASUREMENTS), y0)  # the getters still work
    fmu.reset()
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    refused("setReal", [s.vr["x_d"]], [float("inf")], pattern="x_d .* not finite")
    # Wrong step size and communication point
    for h in (TS / 2, 2 * TS, TS * (1 + 1e-4)):
        fmu.reset()
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        assert s.step(0.0, h) == 3
        assert "but this controller is sampled at Ts = 0.001 s" in s.last()
    fmu.reset()
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    assert s.step(0.0) == 0 and s.step(2 * TS) == 3
    assert "currentCommunicationPoint = 0.002 s, but the FMU is at 0.001 s" in s.last()
    # Parameters out of range: every sign rule of the controller's validator
    signs = cg.sign_constraints(c)
    assert len(signs) > 40
    for k, kind in signs.items():
        pname = c.parameter_names[k]
        for value in ((0.0, -1.0) if kind == "positive" else (-1.0,)):
            fmu.reset()
            refused("setReal", [s.vr[pname]], [value],
                    pattern=rf"{pname} .* refused, nothing set: it must be "
                            rf"{'>' if kind == 'positive' else '>='} 0")
        if kind == "non-negative":  # 0 itself is admissible
            fmu.reset()
            assert s.status("setReal", [s.vr[pname]], [0.0]) == 0
    # Tunable while stepping; outputs cannot be set; other types do not exist
    fmu.reset()
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    assert s.status("setReal", [s.vr["k1"]], [50.0]) == 0
    refused("setReal", [s.vr["u1"]], [0.0], pattern="u1 .* it is an output")
    fmu.reset()
    refused("setReal", [10_000], [0.0], pattern="value reference 10000 does not exist")
    fmu.reset()
    refused("getInteger", [0], pattern="Real variables only")
    fmu.reset()
    refused("getFMUstate", pattern="not supported")
    s.free()
    # Instantiation with another FMU's GUID, or for Model Exchange
    other = Slave(written, tmp_path / "u", guid="{00000000-0000-0000-0000-000000000000}")
    with pytest.raises(Exception, match="Failed to instantiate"):
        other.fmu.instantiate(callbacks=other.callbacks)
    assert "GUID does not match" in other.last()


def test_bad_use_of_the_plant_fmu_is_refused_with_a_logged_reason(fmus, tmp_path):
    s = Slave(fmus("plant"), tmp_path / "u")
    fmu = s.fmu
    fmu.instantiate(callbacks=s.callbacks)
    for k, kind in cg.rig_sign_constraints().items():
        pname = RigParameters.field_names()[k]
        fmu.reset()
        assert s.status("setReal", [s.vr[pname]], [-1.0]) == 3, pname
        rule = ">" if kind == "positive" else ">="
        assert f"{pname} (value reference" in s.last() and f"it must be {rule} 0" in s.last()
    fmu.reset()
    assert s.status("setReal", [s.vr["u1"]], [1.5]) == 3 and "<= 1" in s.last()
    fmu.reset()
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    assert s.status("setReal", [s.vr["bulk_modulus"]], [8e8]) == 3
    assert "fixed parameter: set it before fmi2ExitInitializationMode" in s.last()
    for h in (0.0, -TS, float("nan")):
        fmu.reset()
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        assert s.step(0.0, h) == 3 and "must be positive" in s.last()
    s.free()


def test_a_tunable_gain_changed_while_stepping_takes_effect_at_the_next_sample(
        fmus, runs, tmp_path):
    name = "bstdndo"
    c = exported_controller(name)
    run = runs(name)
    y = np.array(plant().measure(run.states[:-1].T)).T
    r = run.references[:-1]
    s = Slave(fmus(name), tmp_path / "u")
    inputs = [*MEASUREMENTS, *run.reference_names]
    s.start(dict(zip(inputs, [*y[0], *r[0]])))
    k_change = 300
    for k in range(k_change):
        s.set(dict(zip(inputs, [*y[k], *r[k]])))
        assert s.step(k * TS) == 0
    pc = c.parameters.copy()
    pc[c.parameter_names.index("k1")] *= 1.5
    s.set({"k1": pc[c.parameter_names.index("k1")]})
    s.set(dict(zip(inputs, [*y[k_change], *r[k_change]])))
    got = s.get(["u1", "u2"])
    s.free()
    u_ref, _, _ = c.step(run.controller_states[k_change], y[k_change], r[k_change], pc)
    u_old, _, _ = c.step(run.controller_states[k_change], y[k_change], r[k_change],
                         c.parameters)
    assert_close_scaled(got, np.array(u_ref).ravel(), DOUBLE_RTOL, "u after tuning")
    assert np.max(np.abs(np.array(u_ref) - np.array(u_old))) > 1e-6  # it mattered


# --- Fuzz, sources, CLI, docs ----------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("kind, iterations", [("bstdndo", 300_000), ("plant", 150_000)])
def test_fmi_api_fuzz_under_asan_and_ubsan(fmus, tmp_path, kind, iterations):
    written = fmus(kind)
    exe = cg_fmu.build_fmu_fuzz(written, tmp_path)
    done = subprocess.run([str(exe), str(written.fuzz_table), str(iterations), "20260101"],
                          capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stdout + done.stderr[-3000:]
    assert "runtime error" not in done.stderr and "AddressSanitizer" not in done.stderr
    stats = {k: float(v) for k, v in (kv.split("=") for kv in done.stdout.split())}
    print(f"FMU fuzz {kind}: {done.stdout.strip()}")
    assert stats["calls"] >= iterations and stats["steps_ok"] > iterations / 10
    assert stats["error"] > 0.1 * stats["calls"]  # bad use was exercised, and refused
    assert stats["logged"] >= stats["error"] + stats["warning"] + stats["discard"]
    assert stats["allocations_outside"] == 0 and stats["allocations"] > 100
    if kind != "plant":
        assert stats["max_abs_u"] <= 1.0


def test_fuzz_sanitizers_are_the_c_apis(tmp_path):
    # The FMU fuzz is built with the C API fuzz's flags (codegen/Makefile), less one.
    makefile = (ROOT / "codegen" / "Makefile").read_text(encoding="utf-8")
    flags = " ".join(cg.SANITIZE_FLAGS)
    assert re.sub(r"\\\n\s*", "", makefile.split("SANITIZE := ", 1)[1].split("\nQEMU", 1)[0]
                  ).split() == flags.split()
    assert cg_fmu.FMU_FUZZ_SANITIZE_FLAGS[0] == \
        "-fsanitize=address,undefined,float-cast-overflow"


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("cmake") is None, reason="cmake is not installed")
def test_fmpy_compile_rebuilds_the_binary_from_sources(fmus, runs, tmp_path):
    written = fmus("plant")
    copy = tmp_path / "rebuilt.fmu"
    with zipfile.ZipFile(written.path) as src, zipfile.ZipFile(copy, "w") as dst:
        for item in src.infolist():
            if not item.filename.startswith("binaries/"):
                dst.writestr(item, src.read(item.filename))
    done = subprocess.run([sys.executable, "-m", "fmpy.cli", "compile", "--all-warnings",
                           "--warning-as-error", str(copy)], capture_output=True, text=True,
                          timeout=300, check=False)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert validate_fmu(str(copy)) == []
    run = runs("bstdndo")
    rebuilt = cg_fmu.GeneratedFmu(copy, tmp_path, written.model, written.guid,
                                  written.source_files)
    n = 200
    a = drive_plant(Slave(rebuilt, tmp_path / "r"), run.states[0], run.commands[:n],
                    run.load_force[:n])
    b = drive_plant(Slave(written, tmp_path / "s"), run.states[0], run.commands[:n],
                    run.load_force[:n])
    assert np.max(np.abs(a - b) / STATE_SCALE) <= DOUBLE_RTOL


def run_generate(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / "codegen" / "generate.py"), *args],
                          capture_output=True, text=True, timeout=300, check=False)


@pytest.mark.slow  # generate.py in a fresh interpreter builds and compiles an FMU
def test_generate_cli_writes_an_fmu_and_refuses_bad_options(fmus, tmp_path, capsys):
    done = run_generate("--fmu", "controller", "--controller", "cascade", "--out",
                        str(tmp_path / "c"))
    assert done.returncode == 0, done.stderr
    assert "smehs_cascade.fmu (FMI 2.0 Co-Simulation" in done.stdout
    with zipfile.ZipFile(tmp_path / "c" / "smehs_cascade.fmu") as a, \
            zipfile.ZipFile(fmus("cascade").path) as b:
        assert a.read("modelDescription.xml") == b.read("modelDescription.xml")
    for args, message in (
            (["--fmu", "gearbox"], "--fmu 'gearbox' is not one of controller, plant"),
            (["--fmu", "plant", "--set", "k1=2"], "--set applies to the controller"),
            (["--fmu", "plant", "--controller", "smc"], "--controller applies to the"),
            (["--fmu", "controller", "--precision", "float"], "an FMU is double"),
            (["--fmu", "plant", "--plant-substeps", "0"], "--plant-substeps = 0 must be")):
        assert run_cli("codegen", [*args, "--out", str(tmp_path / "bad")]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and err.count("\n") == 1 and message in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c"]


def test_docs_carry_the_generated_variable_tables():
    text = (ROOT / "docs" / "fmu.md").read_text(encoding="utf-8")
    assert cg_fmu.documentation_tables() in text, (
        "docs/fmu.md is out of date: python -m smehs_sym.codegen.fmu_doc docs/fmu.md")
    model = cg_fmu.plant_fmu_model(PAPER_RIG, cg_fmu.damping_start(), TS, 16, "smehs_plant")
    table = variable_table_markdown(model)
    assert table.count("\n") == len(model.variables) + 2
    assert "| 0 | `u1` | input | continuous |" in table
