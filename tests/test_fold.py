"""The folded export (rig parameters as constants) and the exact spool-model step."""

from __future__ import annotations

import math
import re
import shutil

import casadi as ca
import numpy as np
import pytest

from smehs_sym import codegen as cg
from smehs_sym.codegen.fold import fold_rig, rig_entries
from smehs_sym.codegen.generate import unused_parameters
from smehs_sym.codegen.lean import fold_for_export
from smehs_sym.controllers.nominal import spool_model_exact_step, spool_model_step
from smehs_sym.paper.experiments import damping_controller
from smehs_sym.plant.model import SymbolicParameters
from smehs_sym.plant.params import PAPER_RIG, RigParameters

STATE_RTOL = 1e-12
"""Folded vs original step, relative to each entry's scale (same operations, fewer)."""


@pytest.fixture(scope="module")
def shipped():
    return damping_controller()


@pytest.fixture(scope="module")
def folded(shipped):
    return fold_rig(shipped)


def _inputs(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Measurements around the §5.3 operating point, with a load-drop-like pressure swing."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 1e-3
    x = 0.15 + 0.01 * np.sin(12 * t) + 1e-5 * rng.standard_normal(n)
    p1 = 8e6 + 3e6 * np.tanh(20 * (t - 0.1)) + 2e4 * rng.standard_normal(n)
    p2 = 2.5e6 + 1e6 * np.sin(30 * t) + 2e4 * rng.standard_normal(n)
    y = np.column_stack([x, p1, p2])
    r = np.column_stack([0.15 + 0.02 * np.sin(5 * t), np.full(n, 2.5e6)])
    return y, r


def _replay(controller, y, r):
    pc = controller.parameters
    xc = np.array(controller.init(y[0], r[0], pc)).ravel()
    rows = []
    for yk, rk in zip(y, r):
        u, xc, d = controller.step(xc, yk, rk, pc)
        xc = np.array(xc).ravel()
        rows.append(np.concatenate([np.array(u).ravel(), xc, np.array(d).ravel()]))
    return np.array(rows)


def _worst_scaled(a: np.ndarray, b: np.ndarray) -> float:
    scale = np.max(np.abs(b), axis=0, keepdims=True) + 1e-300
    return float(np.max(np.abs(a - b) / (np.abs(b) + scale)))


def test_folded_step_equals_the_original_on_a_replay(shipped, folded):
    y, r = _inputs(300)
    worst = _worst_scaled(_replay(folded, y, r), _replay(shipped, y, r))
    assert worst <= STATE_RTOL, worst


def test_folded_pc_keeps_only_the_tuned_entries_with_units(shipped, folded):
    rig = set(RigParameters.field_names())
    unused = unused_parameters(shipped)
    expected = tuple(n for n in shipped.parameter_names if n not in rig and n not in unused)
    assert folded.parameter_names == expected
    assert not set(folded.parameter_names) & rig
    assert len(folded.parameter_units) == len(expected) and all(folded.parameter_units)
    assert all("model numerics" not in d for d in folded.parameter_docs)
    assert folded.step.n_instructions() < shipped.step.n_instructions()
    by_name = dict(zip(shipped.parameter_names, shipped.parameters))
    assert [by_name[n] for n in folded.parameter_names] == list(folded.parameters)


def test_folded_validator_checks_the_kept_entries(folded):
    pc = folded.parameters.copy()
    pc[folded.parameter_names.index("k1")] = -1.0
    with pytest.raises(ValueError, match="k1"):
        folded.with_parameters(pc)
    folded.with_parameters(folded.parameters)  # the defaults pass


def test_keep_leaves_a_rig_entry_tunable_and_unknown_names_are_refused(shipped):
    kept = fold_rig(shipped, keep=("supply_pressure",))
    assert "supply_pressure" in kept.parameter_names
    assert "supply_pressure" in rig_entries(shipped)
    with pytest.raises(cg.CodegenError, match="k1"):
        fold_rig(shipped, keep=("k1",))


def _spool_symbols():
    p = ca.SX.sym("p", len(RigParameters.field_names()))
    return p, SymbolicParameters(p)


@pytest.mark.parametrize("valve", [1, 2])
def test_exact_spool_step_equals_fine_rk4_inside_the_travel(valve):
    """Two routes: the ZOH matrix exponential against RK4 with 256 substeps of the full
    model (the stop is e^-5000 = 0 inside the travel)."""
    p, P = _spool_symbols()
    x, v, u = ca.SX.sym("x"), ca.SX.sym("v"), ca.SX.sym("u")
    exact = ca.Function("e", [x, v, u, p], [*spool_model_exact_step(x, v, u, valve, P, 1e-3)])
    fine = ca.Function("f", [x, v, u, p], [*spool_model_step(x, v, u, valve, P, 1e-3, 256)])
    rig = PAPER_RIG.to_vector()
    rng = np.random.default_rng(valve)
    for _ in range(50):
        x0, u0 = rng.uniform(-0.5, 0.5), rng.uniform(-0.6, 0.6)
        v0 = rng.uniform(-50.0, 50.0)
        a = np.array([float(e) for e in exact(x0, v0, u0, rig)])
        b = np.array([float(e) for e in fine(x0, v0, u0, rig)])
        assert abs(a[0] - b[0]) <= 1e-9 and abs(a[1] - b[1]) <= 1e-9 * 100, (a, b)


def test_exact_spool_step_stops_at_the_travel_limit():
    p, P = _spool_symbols()
    x, v, u = ca.SX.sym("x"), ca.SX.sym("v"), ca.SX.sym("u")
    exact = ca.Function("e", [x, v, u, p], [*spool_model_exact_step(x, v, u, 1, P, 1e-3)])
    rig = PAPER_RIG.to_vector()
    xn, vn = (float(e) for e in exact(0.99, 200.0, 1.0, rig))
    assert xn == 1.0 and vn == 0.0
    xn, vn = (float(e) for e in exact(-0.99, -200.0, -1.0, rig))
    assert xn == -1.0 and vn == 0.0


def test_exact_spool_option_builds_and_is_validated():
    c = damping_controller(spool_model="exact")
    assert c.step.n_instructions() < damping_controller(spool_model="rk4").step.n_instructions()
    with pytest.raises(ValueError, match="spool_model"):
        damping_controller(spool_model="euler")
    with pytest.raises(ValueError, match="meter_in_valve_damping"):
        damping_controller(PAPER_RIG.replace(meter_in_valve_damping=1.5),
                           spool_model="exact")


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")
def test_folded_c_step_equals_casadi(tmp_path, folded):
    """The generated C (double) of the folded export against its CasADi step, 1e-12
    scaled, commands and diagnostics over a replay; the header carries only kept fields."""
    import ctypes

    gen = cg.generate_c(folded, tmp_path / "gen", prefix="fold")
    lib = cg.build_shared_library(gen, tmp_path / "libfold.so", sources=gen.controller_sources)
    dll = ctypes.CDLL(str(lib))
    sizes = (ctypes.c_long * 7)()
    dll.fold_work_sizes(sizes)
    state = ctypes.create_string_buffer(int(sizes[5]))
    params = ctypes.c_char.in_dll(dll, "fold_default_params")
    real = ctypes.c_double

    def arr(v):
        v = np.asarray(v, dtype=float).ravel()
        return (real * max(1, v.size))(*v)

    y, r = _inputs(200, seed=3)
    assert dll.fold_init(state, ctypes.byref(params), arr(y[0]), arr(r[0])) == 0
    n_d = len(folded.diagnostic_names)
    rows = []
    for yk, rk in zip(y, r):
        u, d = (real * 2)(), (real * n_d)()
        assert dll.fold_step(state, arr(yk), arr(rk), u, d) == 0
        rows.append(np.concatenate([u[:], d[:]]))
    ref = _replay(folded, y, r)
    expected = np.concatenate([ref[:, :2], ref[:, 2 + len(folded.state_names):]], axis=1)
    assert _worst_scaled(np.array(rows), expected) <= STATE_RTOL
    header = gen.path("fold.h").read_text(encoding="utf-8")
    assert "model numerics" not in header and "supply_pressure" not in header
    for name in folded.parameter_names:
        assert f"fold_real_t {name}; /* [" in header and f"{name}; /* [?]" not in header
    assert math.isfinite(sum(folded.parameters))


def test_folded_closed_loop_equals_the_original(folded, shipped):
    """Software in the loop in Python: the §5.3 run to past the load drop with the folded
    controller and with the original, same states (the numbers are the same to rounding)."""
    from smehs_sym.loop.simulate import simulate
    from smehs_sym.paper.scenarios import damping_scenario

    scenario = damping_scenario(duration=1.1)
    a = simulate(folded, scenario, solver="rk4")
    b = simulate(shipped, scenario, solver="rk4")
    assert _worst_scaled(a.states, b.states) <= 1e-9
    assert _worst_scaled(a.commands, b.commands) <= 1e-9


def _count(function: ca.Function, op: int) -> int:
    return sum(function.instruction_id(k) == op for k in range(function.n_instructions()))


def test_the_controllers_model_has_no_limit_paths(shipped, folded):
    """MODEL_WITHOUT_LIMITS: the controllers' own model leaves the pressure-limit paths and
    end stops out, so the step does not depend on those pc entries at all (the simulated
    controller is the exported one, through the cavitation after the drop too) and, with
    the exact spool step, has no log1p left."""
    from smehs_sym.controllers.nominal import MODEL_WITHOUT_LIMITS as LIMIT_NUMERICS

    exact = damping_controller(spool_model="exact")  # no spool-stop softplus left
    pc = ca.SX.sym("pc", len(exact.parameter_names))
    xc, y, r = (ca.SX.sym(n, exact.step.size1_in(k)) for k, n in enumerate("xyr"))
    outputs = ca.vertcat(*exact.step(xc, y, r, pc))
    for name in LIMIT_NUMERICS:
        k = exact.parameter_names.index(name)
        assert not ca.depends_on(outputs, pc[k]), name
    lean, full = fold_rig(exact, values=LIMIT_NUMERICS), fold_rig(exact)
    assert _count(full.step, ca.OP_LOG1P) == 0 == _count(lean.step, ca.OP_LOG1P)
    with pytest.raises(cg.CodegenError, match="k1"):
        fold_rig(shipped, values={"k1": 0.0})


def test_the_default_export_folds_the_observer_speeds_at_equal_numbers(shipped):
    """fold_for_export: no η (and no exp) left in the step; over random states and
    plausible measurements (within the rated pressures, where the limit paths would be exactly
    zero) the same outputs as the unfolded controller, 1e-12 scaled."""
    from smehs_sym.codegen.lean import OBSERVER_SPEEDS, fold_for_export

    lean = fold_for_export(shipped)
    assert not set(OBSERVER_SPEEDS) & set(lean.parameter_names)
    assert _count(lean.step, ca.OP_EXP) == 0 < _count(shipped.step, ca.OP_EXP)
    rng = np.random.default_rng(3)
    n = 200
    xc0 = np.array(shipped.init([0.1, 8e6, 2.5e6], [0.1, 2.5e6], shipped.parameters)).ravel()
    xc = xc0 * (1 + 0.05 * rng.standard_normal((n, xc0.size)))
    y = np.column_stack([rng.uniform(0.01, 0.27, n), rng.uniform(1e6, 20e6, n),
                         rng.uniform(1e6, 20e6, n)])
    r = np.column_stack([rng.uniform(0.02, 0.26, n), rng.uniform(1e6, 5e6, n)])
    ref = shipped.step.map(n)(xc.T, y.T, r.T, np.tile(shipped.parameters[:, None], n))
    got = lean.step.map(n)(xc.T, y.T, r.T, np.tile(lean.parameters[:, None], n))
    for a, b in zip(got, ref):
        assert _worst_scaled(np.array(a).T, np.array(b).T) <= 1e-12
    with pytest.raises(cg.CodegenError, match="not_a_gain"):
        fold_rig(shipped, also=("not_a_gain",))


def test_cli_folds_the_rig_on_request(tmp_path, capsys):
    from smehs_sym.cli.codegen import main

    assert main(["--out", str(tmp_path / "out"), "--no-report", "--no-recording",
                 "--fold-rig", "--spool-model", "exact", "--set", "k1=60"]) == 0
    gen = cg.GeneratedCode.load(tmp_path / "out")
    header = gen.path("smehs.h").read_text(encoding="utf-8")
    assert "bulk_modulus" not in header and "folded into the code" in header
    assert gen.n_parameters == len(fold_for_export(damping_controller()).parameter_names)
    api = gen.path("smehs.c").read_text(encoding="utf-8")
    assert re.search(r"P_REAL\(60(\.0*)?\) /\* k1 \*/", api)  # --set applied before folding
    # folding is the default; --no-fold-rig gives the full struct (every rig field, the η)
    assert main(["--out", str(tmp_path / "default"), "--no-report", "--no-recording"]) == 0
    assert cg.GeneratedCode.load(tmp_path / "default").n_parameters == gen.n_parameters
    assert main(["--out", str(tmp_path / "full"), "--no-report", "--no-recording",
                 "--no-fold-rig"]) == 0
    full = cg.GeneratedCode.load(tmp_path / "full")
    assert full.n_parameters == len(damping_controller().parameter_names)
    assert "bulk_modulus" in full.path("smehs.h").read_text(encoding="utf-8")
    for bad, message in ((["--spool-model", "euler"], "--spool-model"),
                         (["--fold-rig", "--no-fold-rig"], "contradict"),
                         (["--fold-rig", "--fmu", "controller"], "--fold-rig")):
        with pytest.raises(cg.CodegenError, match=message):
            main(["--out", str(tmp_path / "bad"), "--no-report", "--no-recording", *bad])
    assert not (tmp_path / "bad").exists()


def test_the_default_export_folds_a_lead_that_is_off_and_keeps_one_that_is_on(shipped):
    """mo_valve_lead = 0 (its default): folded, its term (an exact derivative) gone, the
    replay that of the export without this fold bit for bit; at 0.5 it stays in the struct."""
    from smehs_sym.codegen.lean import switched_off

    assert switched_off(shipped) == ("mo_valve_lead",)
    lean = fold_for_export(shipped)
    assert "mo_valve_lead" not in lean.parameter_names
    assert "valve_lead" in lean.parameter_names  # 1: the meter-in lead is on
    observer_only = fold_rig(shipped, values={k: 0.0 for k in ("pressure_limit_conductance",
                                                                 "end_stop_stiffness",
                                                                 "end_stop_damping")},
                             also=("eta_i2", "eta_i3", "eta_o1"))
    assert lean.step.n_instructions() < observer_only.step.n_instructions() - 60
    y, r = _inputs(150)
    # u and xc_next: those of the export without this fold, bit for bit (0·x is dropped),
    # and the unfolded controller's to rounding
    got = _replay(lean, y, r)[:, :25]
    np.testing.assert_array_equal(got, _replay(observer_only, y, r)[:, :25])
    assert _worst_scaled(got, _replay(shipped, y, r)[:, :25]) <= STATE_RTOL
    on = fold_for_export(_with_gain(shipped, "mo_valve_lead", 0.5))
    assert "mo_valve_lead" in on.parameter_names


def _with_gain(controller, name, value):
    import dataclasses

    pc = np.array(controller.parameters, dtype=float)
    pc[controller.parameter_names.index(name)] = value
    return dataclasses.replace(controller, parameters=pc)


def test_the_exported_step_refuses_null_inputs_instead_of_testing_every_read():
    """generate.require_inputs: one test of the four input pointers first in the step's
    body (the compiler then drops the per-read tests); a text not in CasADi's form is an
    error, not silently left."""
    from smehs_sym.codegen.generate import require_inputs

    text = ("static int casadi_f0(const casadi_real** arg, casadi_real** res, casadi_int* iw,"
            " casadi_real* w, int mem) {\n  (void)arg; (void)res; (void)iw; (void)w; "
            "(void)mem;\n  casadi_real a0;\n  a0=arg[1]? arg[1][0] : 0;\n  return 0;\n}\n"
            "int p_ctrl_step(const casadi_real** arg, casadi_real** res, casadi_int* iw, "
            "casadi_real* w, int mem){\n  (void)arg; (void)res; (void)iw; (void)w; "
            "(void)mem;\n  return casadi_f0(arg, res, iw, w, mem);\n}\n")
    out = require_inputs(text, "p_ctrl_step", 2)
    lines = out.splitlines()
    assert lines[2].startswith("  if (!arg[0] || !arg[1]) return 1;")
    assert out.replace(lines[2] + "\n", "") == text
    with pytest.raises(cg.CodegenError, match="other_step"):
        require_inputs(text, "other_step", 2)
