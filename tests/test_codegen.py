"""Tests of smehs_sym/codegen/, codegen/generate.py and the C drivers in codegen/.

The C that ships is checked against the CasADi Functions it came from by independent
routes: ``casadi.external`` on the compiled generated code, a ctypes call of the
hand-written API, the Makefile-built CSV replay, the closed loop with the compiled
controller in the simulator, and the same replay program on the host and on a
Cortex-M4F under QEMU.
"""

from __future__ import annotations

import ctypes
import dataclasses
import functools
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from smehs_sym import codegen as cg
from smehs_sym.cli import run as run_cli
from smehs_sym.codegen import generate as cg_generate
from smehs_sym.codegen.exported import CONTROLLER_CHOICES, exported_controller
from smehs_sym.codegen.generate import _post_process
from smehs_sym.codegen.lean import fold_for_export
from smehs_sym.controllers.base import DiscreteController
from smehs_sym.loop.simulate import compare_trajectories, simulate
from smehs_sym.paper.experiments import damping_controller
from smehs_sym.paper.scenarios import damping_scenario
from smehs_sym.plant.model import plant
from smehs_sym.plant.params import PAPER_RIG, RigParameters

pytestmark = pytest.mark.slow  # compiles, runs QEMU, fuzzers and valgrind

ROOT = Path(__file__).resolve().parent.parent
CODEGEN = ROOT / "codegen"
PREFIX = "smehs"

DOUBLE_RTOL = 1e-12
"""Generated C (double) vs the CasADi Function, relative to the entry's scale."""
FLOAT_U_ATOL = 2e-3
FLOAT_STATE_RTOL = 1e-3  # next controller state vs double, scaled per entry
"""Float C vs the CasADi (double) Function for one step: commands, absolute (u is
normalised to [-1, 1]); measured maximum 1e-4 (see test output)."""
FLOAT_REPLAY_U_ATOL = 5e-3
"""The same over a 1.3 s open-loop replay of recorded measurements: without the plant to
correct it the rounding accumulates in the controller's own states; measured 3.7e-3."""
FLOAT_SIL_TOLERANCE = 2.5e-2
"""C-only closed loop in float vs the simulator, scaled states and commands: measured
1.6e-2 (a spool velocity of valve 2 after the load drop) and 5.3e-3 in the commands; the
exact derivatives of the controller carry float rounding of the estimates into the
commands, where the previous design's TD-filtered ones gave about 1e-4."""
TARGET_VS_HOST_RTOL = 1e-4
"""Cortex-M4F (newlib libm) vs host float (glibc libm): relative to the entry's scale."""
INSTRUCTIONS_CEILING = 40000
"""Generous ceiling of callgrind instructions per step (double, -O2). The issue's target
is 2000; the BSTDNDO+ADS step measured about 2.0e4 (not met, see docs/benchmarks.md)."""

needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None or shutil.which("make") is None,
                               reason="gcc/make not installed (.ci/system-deps.sh does)")
needs_arm = pytest.mark.skipif(
    not cg.CORTEX_M4F.available() or shutil.which("qemu-system-arm") is None,
    reason="arm-none-eabi-gcc or qemu-system-arm not installed (.ci/system-deps.sh does)")
needs_valgrind = pytest.mark.skipif(shutil.which("valgrind") is None,
                                    reason="valgrind not installed (.ci/system-deps.sh does)")


# --- Fixtures ---------------------------------------------------------------------------

FOLDED = "bstdndo_folded"
"""The shipped controller as ``smehs-sym codegen`` exports it by default: its rig folded
into the code (:func:`smehs_sym.codegen.lean.fold_for_export`); the other choices are the
unfolded controllers (``--no-fold-rig``)."""
CONTROLLERS = (*CONTROLLER_CHOICES, FOLDED)
"""Every exportable controller: the CasADi-equality, QEMU and fuzz checks run for each;
the other C checks (float, CMake, valgrind, SIL, callgrind) for the one that ships."""


class Export:
    """One exported controller, its recorded damping run and its generated code, each
    built on first use (session-wide, so that tests share them)."""

    def __init__(self, name: str, root: Path) -> None:
        self.name = name
        self.root = root
        self._generated: dict[str, cg.GeneratedCode] = {}
        self._libraries: dict[str, Path] = {}

    @functools.cached_property
    def controller(self) -> DiscreteController:
        if self.name == FOLDED:
            c = fold_for_export(exported_controller("bstdndo"))
            return dataclasses.replace(c, name=FOLDED)
        return exported_controller(self.name)

    @functools.cached_property
    def run(self):
        """The paper's ADS experiment, shortened to 1.3 s (load step at 1 s), RK4 plant."""
        return simulate(self.controller, damping_scenario(duration=1.3), solver="rk4")

    @functools.cached_property
    def recorded(self) -> cg.InputSequence:
        """Measurements and references the controller saw in the damping run."""
        y = np.array(plant().measure(self.run.states[:-1].T)).T
        return cg.InputSequence(y=y, r=self.run.references[:-1])

    @functools.cached_property
    def reference(self):
        """The CasADi Function's own replay of the recorded inputs: (u, diag, xc)."""
        return casadi_replay(self.controller, self.recorded)

    def generated(self, precision: str) -> cg.GeneratedCode:
        if precision not in self._generated:
            self._generated[precision] = cg.generate_c(
                self.controller, self.root / f"gen_{precision}", prefix=PREFIX,
                precision=precision)
        return self._generated[precision]

    def library(self, precision: str) -> Path:
        """Host shared library: controller, API and (double) plant."""
        if precision not in self._libraries:
            gen = self.generated(precision)
            sources = None if precision == "double" else gen.controller_sources
            self._libraries[precision] = cg.build_shared_library(
                gen, self.root / "lib" / f"lib{PREFIX}_{precision}.so", sources=sources)
        return self._libraries[precision]


@pytest.fixture(scope="session")
def exports(tmp_path_factory):
    """``exports(name)``: the :class:`Export` of controller ``name``."""
    cache: dict[str, Export] = {}

    def get(name: str) -> Export:
        if name not in cache:
            cache[name] = Export(name, tmp_path_factory.mktemp(f"export_{name}"))
        return cache[name]

    return get


@pytest.fixture(scope="session")
def shipped(exports) -> Export:
    """The controller codegen/generate.py exports by default (BSTDNDO + ADS, §5.3)."""
    return exports(CONTROLLERS[0])


@pytest.fixture(scope="session")
def shipped_controller(shipped) -> DiscreteController:
    return shipped.controller


@pytest.fixture(scope="session")
def damping_run(shipped):
    return shipped.run


@pytest.fixture(scope="session")
def recorded_inputs(shipped) -> cg.InputSequence:
    return shipped.recorded


@pytest.fixture(scope="session")
def generated(shipped) -> dict[str, cg.GeneratedCode]:
    """The shipped controller generated in double and in float."""
    return {p: shipped.generated(p) for p in cg.PRECISIONS}


@pytest.fixture(scope="session")
def double_library(shipped) -> Path:
    return shipped.library("double")


@pytest.fixture(scope="session")
def float_library(shipped) -> Path:
    return shipped.library("float")


def casadi_replay(controller: DiscreteController, seq: cg.InputSequence):
    """(u, diag, xc) of the CasADi step Function over ``seq`` from ``init``."""
    pc = controller.parameters
    xc = np.array(controller.init(seq.y[0], seq.r[0], pc)).ravel()
    us, ds, xs = [], [], []
    for y, r in zip(seq.y, seq.r):
        u, xc_next, d = controller.step(xc, y, r, pc)
        xs.append(xc)
        xc = np.array(xc_next).ravel()
        us.append(np.array(u).ravel())
        ds.append(np.array(d).ravel())
    return np.array(us), np.array(ds), np.array(xs)


@pytest.fixture(scope="session")
def casadi_reference(shipped):
    """The CasADi Function's own replay of the recorded inputs."""
    return shipped.reference


class CApi:
    """The hand-written C API of a generated controller, called through ctypes."""

    def __init__(self, library: Path, gen: cg.GeneratedCode) -> None:
        self.gen = gen
        self.lib = ctypes.CDLL(str(library))
        self.real = ctypes.c_double if gen.precision == "double" else ctypes.c_float
        sizes = (ctypes.c_long * 7)()
        getattr(self.lib, f"{gen.prefix}_work_sizes")(sizes)
        self.state = ctypes.create_string_buffer(int(sizes[5]))
        self.rig = ctypes.c_char.in_dll(self.lib, f"{gen.prefix}_default_params")
        self._init = getattr(self.lib, f"{gen.prefix}_init")
        self._step = getattr(self.lib, f"{gen.prefix}_step")

    def _arr(self, values) -> ctypes.Array:
        values = np.asarray(values, dtype=float).ravel()
        return (self.real * max(1, values.size))(*values)

    def init(self, y0, r0, rig: np.ndarray | None = None) -> int:
        """Status of ``P_init`` with the default parameters, or with ``rig``."""
        chosen = ctypes.byref(self.rig) if rig is None else self._arr(rig)
        return self._init(self.state, chosen, self._arr(y0), self._arr(r0))

    def step(self, y, r) -> tuple[int, np.ndarray, np.ndarray]:
        """(status, u, diag) of one ``P_step``."""
        u = (self.real * 2)()
        d = (self.real * max(1, self.gen.n_diagnostics))()
        status = self._step(self.state, self._arr(y), self._arr(r), u, d)
        return status, np.array(u[:]), np.array(d[: self.gen.n_diagnostics])

    @property
    def xc(self) -> np.ndarray:
        """The controller state held in the state struct (its first member)."""
        return np.array((self.real * self.gen.n_states).from_buffer(self.state)[:])

    def replay(self, seq: cg.InputSequence):
        """(status, u, diag) over ``seq``, initialised from its first sample."""
        assert self.init(seq.y[0], seq.r[0]) == 0
        out = [self.step(y, r) for y, r in zip(seq.y, seq.r)]
        return (np.array([o[0] for o in out]), np.array([o[1] for o in out]),
                np.array([o[2] for o in out]))


def assert_close_scaled(actual: np.ndarray, expected: np.ndarray, rtol: float,
                        what: str) -> float:
    """Entry-wise |a − e| ≤ rtol·(|e| + scale of the column); returns the worst ratio."""
    actual, expected = np.atleast_2d(actual), np.atleast_2d(expected)
    scale = np.max(np.abs(expected), axis=0, keepdims=True) + 1e-300
    ratio = np.abs(actual - expected) / (np.abs(expected) + scale)
    worst = float(np.max(ratio))
    assert worst <= rtol, f"{what}: worst scaled difference {worst:.3g} > {rtol:g}"
    return worst


# --- Validation: bad input writes nothing ----------------------------------------------


@pytest.mark.parametrize("prefix", ["1x", "a-b", "", "int", "casadi_ctrl", "__x",
                                    "x" * 30, "a b", None])
def test_bad_prefix_is_refused_and_nothing_is_written(tmp_path, prefix, shipped_controller):
    with pytest.raises(cg.CodegenError, match="prefix"):
        cg.generate_c(shipped_controller, tmp_path / "out", prefix=prefix)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("precision", ["quad", "single", "Double", "", None])
def test_unknown_precision_is_refused(tmp_path, precision, shipped_controller):
    with pytest.raises(cg.CodegenError, match="precision"):
        cg.generate_c(shipped_controller, tmp_path / "out", precision=precision)
    assert list(tmp_path.iterdir()) == []


def test_unwritable_or_foreign_output_folder_is_refused(tmp_path, shipped_controller):
    a_file = tmp_path / "file"
    a_file.write_text("x", encoding="utf-8")
    with pytest.raises(cg.CodegenError, match="is not a folder"):
        cg.generate_c(shipped_controller, a_file / "sub" / "out")
    with pytest.raises(cg.CodegenError, match="cannot write output folder"):
        cg.generate_c(shipped_controller, "/proc/smehs_codegen_out")
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine", encoding="utf-8")
    with pytest.raises(cg.CodegenError, match="refusing to replace"):
        cg.generate_c(shipped_controller, foreign)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "foreign"]
    assert [p.name for p in foreign.iterdir()] == ["notes.txt"]


def test_inconsistent_controller_is_refused(tmp_path, shipped_controller):
    c = shipped_controller
    broken = DiscreteController(c.name, c.step, c.init, c.sample_time, c.parameters,
                                c.parameter_names, c.state_names[:-1], c.reference_names,
                                c.diagnostic_names)
    n = len(c.state_names)
    with pytest.raises(cg.CodegenError, match=f"xc has {n} entries, its names say {n - 1}"):
        cg.generate_c(broken, tmp_path / "out")
    assert list(tmp_path.iterdir()) == []


def test_missing_parents_are_created_and_removed_again_on_failure(tmp_path,
                                                                   shipped_controller,
                                                                   monkeypatch):
    gen = cg.generate_c(shipped_controller, tmp_path / "a" / "b" / "out")
    assert gen.path(f"{PREFIX}.h").is_file()

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(cg_generate, "_header_text", broken)
    with pytest.raises(OSError, match="disk full"):
        cg.generate_c(shipped_controller, tmp_path / "c" / "d" / "out")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a"]


def test_regeneration_replaces_the_folder_as_a_whole(tmp_path, shipped_controller):
    out = tmp_path / "out"
    cg.generate_c(shipped_controller, out, prefix="first")
    gen = cg.generate_c(shipped_controller, out, prefix="second", precision="float")
    assert not list(out.glob("first*"))
    assert cg.GeneratedCode.load(out) == gen
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no staging left


def run_generate(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(CODEGEN / "generate.py"), *args],
                          capture_output=True, text=True, timeout=300, check=False)


@pytest.mark.parametrize("args, message, in_process", [
    (["--precision", "quad"], "precision 'quad' is not supported", False),
    (["--prefix", "9lives"], "prefix '9lives' is not a C identifier", True),
    (["--params", "BAD"], "parameter 'stroke' = -1.0 m must be positive", True),
    (["--ads-gain", "nan"], "--ads-gain", True),
    (["--td-substeps", "0"], "--td-substeps = 0 must be a positive integer", True),
    (["--spool-model-substeps", "-2"], "--spool-model-substeps = -2 must be a positive", True),
    (["--set", "k9=1"], "--set 'k9=1': expected NAME=VALUE with NAME one of", True),
    (["--set", "k4=fast"], "--set 'k4=fast': 'fast' is not a number", True),
    (["--set", "k4=-3"], "'k4' = -3.0", True),
    (["--controller", "pid"], "--controller 'pid' is not one of bstdndo, smc, cascade", True),
    (["--controller", "cascade", "--set", "k4=1"], "--set 'k4=1': expected NAME=VALUE", True),
])
def test_generate_cli_errors_name_the_problem(tmp_path, capsys, args, message, in_process):
    # One case through generate.py in a fresh interpreter (the script's exit status and
    # stderr); the others through the same CLI in this process (cli.run: the same
    # parsing, checks and exit code, without ~0.6 s of interpreter start-up each).
    bad_params = tmp_path / "bad.toml"
    bad_params.write_text("[rig]\nstroke = -1.0\n", encoding="utf-8")
    args = ["--out", str(tmp_path / "out"), "--no-report",
            *(str(bad_params) if a == "BAD" else a for a in args)]
    if in_process:
        returncode, stderr = run_cli("codegen", args), capsys.readouterr().err
    else:
        done = run_generate(*args)
        returncode, stderr = done.returncode, done.stderr
    assert returncode == 2
    assert message in stderr and stderr.startswith("error: ")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_generate_cli_builds_a_leaner_controller_on_request(tmp_path):
    # Fewer TD and spool-model substeps: a smaller step Function, same interface
    # (measured 1728 against 2498 SX instructions: only the reference TD and the spool
    # models are substepped in the default structure).
    full = damping_controller(td_substeps=4, spool_model="rk4")
    lean = damping_controller(td_substeps=1, spool_model="rk4", spool_model_substeps=1)
    assert lean.step.n_instructions() < 0.8 * full.step.n_instructions()
    assert lean.parameter_names == full.parameter_names
    assert lean.diagnostic_names == full.diagnostic_names
    done = run_generate("--out", str(tmp_path / "out"), "--no-report", "--no-recording",
                        "--td-substeps", "1", "--spool-model", "rk4",
                        "--spool-model-substeps", "1", "--no-fold-rig")
    assert done.returncode == 0, done.stderr
    # The CLI exported exactly the lean controller, not the default one.
    cg.generate_c(lean, tmp_path / "lean")
    cg.generate_c(full, tmp_path / "full")
    ctrl = f"{PREFIX}_ctrl.c"
    cli_code = (tmp_path / "out" / ctrl).read_text(encoding="utf-8")
    assert cli_code == (tmp_path / "lean" / ctrl).read_text(encoding="utf-8")
    assert cli_code != (tmp_path / "full" / ctrl).read_text(encoding="utf-8")


@pytest.mark.parametrize("name", CONTROLLER_CHOICES[1:])
def test_generate_cli_exports_the_chosen_controller(tmp_path, exports, name):
    # unfolded, to compare with the session's export of the same controller
    done = run_generate("--out", str(tmp_path / "out"), "--no-report", "--no-recording",
                        "--controller", name, "--no-fold-rig")
    assert done.returncode == 0, done.stderr
    gen = cg.GeneratedCode.load(tmp_path / "out")
    assert gen.controller_name == name
    ctrl = f"{PREFIX}_ctrl.c"
    assert (tmp_path / "out" / ctrl).read_text(encoding="utf-8") == \
        exports(name).generated("double").path(ctrl).read_text(encoding="utf-8")


def test_generate_cli_sets_parameters_by_name(tmp_path):
    done = run_generate("--out", str(tmp_path / "out"), "--no-report", "--no-recording",
                        "--set", "k4=80", "--set", "k5=10", "--no-fold-rig")
    assert done.returncode == 0, done.stderr  # the full struct: k4, k5 kept though unused
    api = (tmp_path / "out" / f"{PREFIX}.c").read_text(encoding="utf-8")
    assert "P_REAL(80.0) /* k4 */" in api and "P_REAL(10.0) /* k5 */" in api  # defaults


def test_float_literals_get_a_suffix_and_comments_do_not():
    text = "/* CasADi 3.8.2 */\n  a1=1.0000000000000001e-01;\n  a2=(2.*a1);\n  a3=-1.;\n" \
           "  a4=1.7976931348623157e+308;\n  a5=3e+10;\n  x1=a10;\n"
    out = _post_process(text, "float")
    assert "CasADi 3.8.2" in out
    assert "a1=1.0000000000000001e-01f;" in out and "(2.f*a1)" in out and "-1.f;" in out
    assert "a4=3.40282347e+38f;" in out and "a5=3e+10f;" in out and "x1=a10;" in out
    assert _post_process(text, "double") == text
    with pytest.raises(cg.CodegenError, match="exceeds the float range"):
        _post_process("  a=1e+300;\n", "float")


@pytest.mark.parametrize("name, precision", [(CONTROLLERS[0], "float"),
                                             *[(n, "double") for n in CONTROLLERS[1:]]])
def test_manifest_and_header_document_the_interface(exports, name, precision):
    c = exports(name).controller
    gen = exports(name).generated(precision)
    assert cg.GeneratedCode.load(gen.directory) == gen
    assert gen.controller_name == name
    header = gen.path(f"{PREFIX}.h").read_text(encoding="utf-8")
    assert f"#define SMEHS_SAMPLE_TIME {c.sample_time!r} /* s */" in header
    assert "x_L [m], p1 [Pa gauge], p2 [Pa gauge]" in header
    assert "#define SMEHS_COMMAND_MIN (-1)" in header and "#define SMEHS_COMMAND_MAX (1)" in header
    if name == FOLDED:  # the rig is in the code, not in the struct
        assert "bulk_modulus" not in header and "folded into the code" in header
    else:
        assert ("smehs_real_t bulk_modulus; /* [Pa] controller's rig model: Effective bulk "
                "modulus beta_e, Pa */") in header
    assert len(c.parameter_units) == len(c.parameter_names)
    for name, unit in zip(c.parameter_names, c.parameter_units):  # gains with their units
        assert f"smehs_real_t {name}; /* [{unit}] " in header
    assert f"#define SMEHS_DIAG_FAULT {c.diagnostic_names.index('fault')}" in header
    assert f"#define SMEHS_SZ_W {gen.work.sz_w}" in header
    exported = c.unguarded_step if c.unguarded_step is not None else c.step  # P_step guards
    assert gen.work == cg.WorkSizes.of(exported).merged(cg.WorkSizes.of(c.init))
    # The wrapper's fallback raises the fault flag, and only that diagnostic.
    api = gen.path(f"{PREFIX}.c").read_text(encoding="utf-8")
    assert re.findall(r"diag\[(\d+)\] = 1;", api) == [str(c.diagnostic_names.index("fault"))]


# --- Host compile and equality with CasADi ---------------------------------------------


@needs_gcc
@pytest.mark.toolchain
@pytest.mark.parametrize("precision", cg.PRECISIONS)
def test_strict_host_compile_without_heap_or_stdio(generated, tmp_path, precision):
    gen = generated[precision]
    objects = cg.compile_objects(gen, tmp_path, sources=gen.controller_sources
                                 + gen.plant_sources, extra_flags=("-O0",))
    controller_objects = objects[: len(gen.controller_sources)]
    assert cg.forbidden_references(controller_objects) == ()
    undefined = set(cg.undefined_symbols(controller_objects))
    assert undefined <= {"sqrt", "exp", "tanh", "fabs", "fmin", "fmax", "log", "log1p",
                         "pow", "sqrtf", "expf", "tanhf", "fabsf", "fminf", "fmaxf",
                         "logf", "log1pf", "powf", f"{PREFIX}_ctrl_step",
                         f"{PREFIX}_ctrl_init", "memset", "memcpy"}, undefined


def perturbed_inputs(xc_recorded, y_recorded, r_recorded, n, seed):
    """Recorded controller states, measurements and references near each other, each
    perturbed a little (states by 0.1 %, x_L by 0.1 mm, pressures by 0.05 MPa): inputs a
    running controller meets, for comparing precisions away from saturation."""
    rng = np.random.default_rng(seed)
    k = rng.integers(0, len(xc_recorded), n)
    xc = xc_recorded[k] * (1 + 1e-3 * rng.standard_normal((n, xc_recorded.shape[1])))
    y = y_recorded[k] + rng.standard_normal((n, 3)) * [1e-4, 5e4, 5e4]
    return xc, y, r_recorded[k]


def random_inputs(controller, xc_recorded, n, seed):
    rng = np.random.default_rng(seed)
    xc = xc_recorded[rng.integers(0, len(xc_recorded), n)]
    xc = xc * (1 + 0.05 * rng.standard_normal(xc.shape))
    y = np.column_stack([rng.uniform(0.0, 0.28, n), rng.uniform(-0.1e6, 23e6, n),
                         rng.uniform(-0.1e6, 23e6, n)])
    r = np.column_stack([rng.uniform(0.02, 0.26, n), rng.uniform(1e6, 5e6, n)])
    return xc, y, r


@needs_gcc
@pytest.mark.toolchain
@pytest.mark.parametrize("name", CONTROLLERS)
def test_external_double_equals_casadi_on_random_and_recorded_inputs(exports, name):
    ex = exports(name)
    c, double_library, recorded_inputs = ex.controller, ex.library("double"), ex.recorded
    ext_step = ca.external(f"{PREFIX}_ctrl_step", str(double_library))
    ext_init = ca.external(f"{PREFIX}_ctrl_init", str(double_library))
    xc_rec = ex.run.controller_states[:-1]
    xc_rnd, y_rnd, r_rnd = random_inputs(c, xc_rec, 400, seed=1)
    for xc, y, r in ((xc_rnd, y_rnd, r_rnd), (xc_rec, recorded_inputs.y, recorded_inputs.r)):
        n = len(y)
        ref = c.step.map(n)(xc.T, y.T, r.T, np.tile(c.parameters[:, None], n))
        got = ext_step.map(n)(xc.T, y.T, r.T, np.tile(c.parameters[:, None], n))
        for name, a, b in zip(("u", "xc_next", "diag"), got, ref):
            assert_close_scaled(np.array(a).T, np.array(b).T, DOUBLE_RTOL, name)
    ref0 = c.init.map(400)(y_rnd.T, r_rnd.T, np.tile(c.parameters[:, None], 400))
    got0 = ext_init.map(400)(y_rnd.T, r_rnd.T, np.tile(c.parameters[:, None], 400))
    assert_close_scaled(np.array(got0).T, np.array(ref0).T, DOUBLE_RTOL, "xc0")


@needs_gcc
@pytest.mark.toolchain
def test_external_plant_equals_casadi(double_library, damping_run, shipped_controller):
    from smehs_sym.loop.simulate import DEFAULT_SUBSTEPS, plant_step_function

    ode = ca.external(f"{PREFIX}_plant_ode", str(double_library))
    step = ca.external(f"{PREFIX}_plant_step", str(double_library))
    x = damping_run.states[:-1:10]
    n = len(x)
    u = np.column_stack([damping_run.commands[::10], damping_run.load_force[::10],
                         np.zeros((n, 3))])
    p = np.tile(PAPER_RIG.to_vector()[:, None], n)
    assert_close_scaled(np.array(ode.map(n)(x.T, u.T, p)).T,
                        np.array(plant().ode.map(n)(x.T, u.T, p)).T, DOUBLE_RTOL, "xdot")
    rk4 = plant_step_function("rk4", shipped_controller.sample_time,
                              substeps=DEFAULT_SUBSTEPS)
    assert_close_scaled(np.array(step.map(n)(x.T, u.T, p)).T,
                        np.array(rk4.map(n)(x.T, u.T, p)).T, DOUBLE_RTOL, "x_next")


@needs_gcc
@pytest.mark.toolchain
@pytest.mark.parametrize("name", CONTROLLERS)
def test_c_api_double_replay_equals_casadi(exports, name):
    ex = exports(name)
    api = CApi(ex.library("double"), ex.generated("double"))
    status, u, diag = api.replay(ex.recorded)
    assert np.all(status == 0)
    assert_close_scaled(u, ex.reference[0], DOUBLE_RTOL, "u")
    assert_close_scaled(diag, ex.reference[1], DOUBLE_RTOL, "diag")


@needs_gcc
@pytest.mark.toolchain
def test_c_api_float_replay_is_within_the_float_tolerance(float_library, generated,
                                                          recorded_inputs, casadi_reference):
    api = CApi(float_library, generated["float"])
    status, u, _ = api.replay(recorded_inputs)
    assert np.all(status == 0)
    assert np.all(np.abs(u) <= 1.0)
    err = float(np.max(np.abs(u - casadi_reference[0])))
    print(f"float build vs CasADi double: max |du| = {err:.3g} over {len(u)} samples")
    assert err <= FLOAT_REPLAY_U_ATOL


@needs_gcc
@pytest.mark.toolchain
def test_c_api_float_step_on_random_inputs_is_within_the_float_tolerance(
        float_library, generated, shipped_controller, damping_run, recorded_inputs):
    # One float P_step from 400 perturbed recorded controller states and measurements
    # (the state written into the state struct, whose first member it is) against the
    # CasADi double step from the same state: commands and next state, scaled per entry.
    c = shipped_controller
    api = CApi(float_library, generated["float"])
    xc_rnd, y_rnd, r_rnd = perturbed_inputs(damping_run.controller_states[:-1],
                                            recorded_inputs.y, recorded_inputs.r, 400, seed=2)
    assert api.init(y_rnd[0], r_rnd[0]) == 0
    held = (api.real * generated["float"].n_states).from_buffer(api.state)
    got_u, got_x = [], []
    for xc, y, r in zip(xc_rnd, y_rnd, r_rnd):
        held[:] = [float(v) for v in xc]
        status, u, _ = api.step(y, r)
        assert status == 0
        got_u.append(u)
        got_x.append(api.xc)
    n = len(y_rnd)
    ref_u, ref_x, _ = c.step.map(n)(xc_rnd.T, y_rnd.T, r_rnd.T,
                                     np.tile(c.parameters[:, None], n))
    err_u = float(np.max(np.abs(np.array(got_u) - np.array(ref_u).T)))
    inside = float(np.mean(np.abs(np.array(ref_u)) < 1.0))
    print(f"float step on random inputs: max |du| = {err_u:.3g}, {inside:.0%} of the "
          "commands inside (-1, 1)")
    assert inside > 0.2  # not only saturated commands
    assert err_u <= FLOAT_U_ATOL
    assert_close_scaled(np.array(got_x), np.array(ref_x).T, FLOAT_STATE_RTOL, "xc_next")


@needs_gcc
@pytest.mark.toolchain
def test_sil_damping_experiment_with_compiled_controller(double_library, shipped_controller):
    """The paper's ADS experiment (§5.3, 2 s, CVODES) with the compiled controller."""
    ext_step = ca.external(f"{PREFIX}_ctrl_step", str(double_library))
    pure = simulate(shipped_controller, damping_scenario())
    sil = simulate(shipped_controller, damping_scenario(), step=ext_step)
    assert sil.complete and pure.complete
    difference = compare_trajectories(sil, pure)
    print(f"SIL vs pure CasADi (CVODES, 2 s): scaled state difference {difference:.3g}")
    assert difference <= 1e-10
    assert np.max(np.abs(sil.commands - pure.commands)) <= 1e-10
    assert np.max(np.abs(sil.diagnostics - pure.diagnostics)
                  / (np.max(np.abs(pure.diagnostics), axis=0) + 1e-300)) <= 1e-10


@needs_gcc
@pytest.mark.toolchain
@pytest.mark.parametrize("precision, tolerance", [("double", 1e-12),
                                                  ("float", FLOAT_SIL_TOLERANCE)])
def test_c_only_sil_closes_the_loop_like_the_simulator(generated, tmp_path, damping_run,
                                                       precision, tolerance):
    """codegen/host/sil.c: generated controller around the generated plant RK4 step."""
    from smehs_sym.loop.simulate import DEFAULT_SUBSTEPS, STATE_SCALE

    gen = generated[precision]
    assert gen.plant_substeps == DEFAULT_SUBSTEPS  # the simulator's RK4 in damping_run
    make(gen, tmp_path / "build", "sil")
    lines = ["x0; p; then x_d,p2_set,f_L per sample",
             ",".join(repr(float(v)) for v in damping_run.states[0]),
             ",".join(repr(float(v)) for v in damping_run.rig.to_vector())]
    lines += [",".join(repr(float(v)) for v in (*r, f))
              for r, f in zip(damping_run.references[:-1], damping_run.load_force)]
    (tmp_path / "in.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    out = cg.run_tool([str(tmp_path / "build" / "host" / "sil"), str(tmp_path / "in.csv")])
    rows = np.loadtxt(out.splitlines(), delimiter=",")
    assert rows.shape == (len(damping_run.time), 12) and np.all(rows[:, 1] == 0)
    state_error = np.max(np.abs(rows[:, 2:10] - damping_run.states) / STATE_SCALE)
    command_error = np.max(np.abs(rows[:-1, 10:12] - damping_run.commands))
    print(f"C-only SIL ({precision}) vs simulator: scaled state error {state_error:.3g}, "
          f"command error {command_error:.3g}")

    assert state_error <= tolerance and command_error <= tolerance


# --- Safety of the step -----------------------------------------------------------------

BAD_VALUES = {"nan p1": (1, np.nan), "+inf p1": (1, np.inf), "-inf p2": (2, -np.inf),
              "huge p2": (2, 1e30), "negative p1": (1, -5e6), "nan x_L": (0, np.nan),
              "beyond stroke": (0, 1.0), "before stroke": (0, -1.0)}


def _closed_loop(c, stepper, damping_run, samples, corrupt=None):
    """The shipped controller on the tests' own plant stepper, from the damping run's
    start with its references and load; ``corrupt = (k, column, value)`` replaces one
    measurement. Returns commands, diagnostics and plant states."""
    x = np.array(damping_run.states[0], dtype=float)
    p = damping_run.rig.to_vector()
    measure = plant().measure
    xc = c.init(measure(x), damping_run.references[0], c.parameters)
    us, ds, xs = [], [], []
    for k in range(samples):
        y = np.array(measure(x)).ravel()
        if corrupt is not None and k == corrupt[0]:
            y[corrupt[1]] = corrupt[2]
        u, xc, d = c.step(xc, y, damping_run.references[k], c.parameters)
        u = np.array(u).ravel()
        x = np.array(stepper(x, [u[0], u[1], damping_run.load_force[k], 0, 0, 0], p)).ravel()
        us.append(u)
        ds.append(np.array(d).ravel())
        xs.append(x)
    return np.array(us), np.array(ds), np.array(xs)


@pytest.fixture(scope="module")
def nominal_closed_loop(shipped_controller, sampled_plant_stepper, damping_run):
    return _closed_loop(shipped_controller, sampled_plant_stepper, damping_run, 950)


@pytest.mark.parametrize("which", list(BAD_VALUES))
def test_one_bad_measurement_faults_and_does_not_poison_the_state(
        which, shipped_controller, sampled_plant_stepper, damping_run, nominal_closed_loop):
    # In closed loop (the tests' own plant stepper): one bad sample raises the fault flag
    # for that sample only, is replaced by the last good one, and 0.3 s later the loop is
    # back on the nominal run. (An open-loop replay cannot show this: without the plant
    # the controller's own states, which the plant's response corrects, keep the glitch.)
    c = shipped_controller
    k_bad = 600
    column, value = BAD_VALUES[which]
    u, diag, x = _closed_loop(c, sampled_plant_stepper, damping_run, 950,
                              (k_bad, column, value))
    u_ref, diag_ref, x_ref = nominal_closed_loop
    assert np.all(np.isfinite(u)) and np.all(np.abs(u) <= 1.0)
    assert np.all(np.isfinite(x)) and np.all(np.isfinite(diag))
    fault = c.diagnostic_names.index("fault")
    assert diag[k_bad, fault] == 1.0 and diag[k_bad + 1, fault] == 0.0
    assert np.all(diag[:k_bad, fault] == diag_ref[:k_bad, fault])
    later = slice(k_bad + 300, 950)
    assert np.max(np.abs(u[later] - u_ref[later])) <= 1e-4
    assert np.max(np.abs(x[later, 0] - x_ref[later, 0])) <= 1e-6  # metres


@needs_gcc
@pytest.mark.toolchain
def test_c_api_bad_measurements_give_finite_limited_commands(double_library, generated,
                                                             recorded_inputs):
    api = CApi(double_library, generated["double"])
    assert api.init(recorded_inputs.y[0], recorded_inputs.r[0]) == 0
    r = recorded_inputs.r[0]
    for bad in (np.nan, np.inf, -np.inf, 1e300, -1e300):
        for column in range(3):
            y = recorded_inputs.y[0].copy()
            y[column] = bad
            status, u, diag = api.step(y, r)
            assert status == 0  # handled by the controller itself, no wrapper fallback
            assert np.all(np.isfinite(u)) and np.all(np.abs(u) <= 1.0)
            assert np.all(np.isfinite(api.xc))
    status, u, _ = api.step(recorded_inputs.y[0], [np.nan, np.inf])  # bad references
    assert status in (0, 1) and np.all(np.isfinite(u)) and np.all(np.abs(u) <= 1.0)


SIGN_EXPECTATIONS = {  # independent expectations: physics and the gains' definitions
    "bstdndo": (("k1", "k5", "mo_k_o1", "virtual_control_td_speed"),
                ("coupling_12", "mo_coupling_o12", "valve_lead")),
    "smc": (("smc_lambda", "smc_boundary_layer", "mo_k_o1"), ("smc_switching_gain",)),
    "cascade": (("position_gain", "pressure_gain"),
                ("position_integral_gain", "pressure_integral_gain", "velocity_feedforward")),
}


@pytest.mark.parametrize("name", CONTROLLERS)
def test_sign_constraints_come_from_the_validator(exports, name):
    c = exports(name).controller
    signs = cg.sign_constraints(c)
    kind = {c.parameter_names[k]: v for k, v in signs.items()}
    own_positive, own_non_negative = SIGN_EXPECTATIONS["bstdndo" if name == FOLDED else name]
    # only the folded export lacks rig entries (and the observer speeds); every other
    # export must have each of these with its sign rule
    present = set(c.parameter_names) if name == FOLDED else None
    for positive in ("moving_mass", "bulk_modulus", "piston_diameter", "eta_i2", "td_speed",
                     "meter_in_valve_natural_frequency", *own_positive):
        if present is None or positive in present:
            assert kind[positive] == "positive", positive
    for non_negative in ("ads_gain", "viscous_friction", "coulomb_friction",
                         "cross_port_leakage", *own_non_negative):
        if present is None or non_negative in present:
            assert kind[non_negative] == "non-negative", non_negative
    # the default export folds the observer speeds (lean.OBSERVER_SPEEDS) with the rig
    assert {"eta_i2", "td_speed", "ads_gain"} & set(c.parameter_names) <= set(kind)
    assert {"td_speed", "ads_gain"} <= set(kind)
    for free in ("tank_pressure", "cavitation_pressure", "air_release_pressure"):
        assert free not in kind, free  # bounded by other entries, not by a sign
    # The plant's own rules, by the same probe of RigParameters' validation.
    rig = cg.rig_sign_constraints()
    rig_kind = {RigParameters.field_names()[k]: v for k, v in rig.items()}
    assert rig_kind["moving_mass"] == "positive" and "tank_pressure" not in rig_kind
    assert rig_kind["viscous_friction"] == "non-negative"


@needs_gcc
@pytest.mark.toolchain
@pytest.mark.parametrize("name", CONTROLLERS)
def test_c_api_rejects_a_parameter_of_the_wrong_sign(exports, name):
    ex = exports(name)
    api = CApi(ex.library("double"), ex.generated("double"))
    names = ex.controller.parameter_names
    y0, r0 = ex.recorded.y[0], ex.recorded.r[0]
    base = np.array(ex.controller.parameters, dtype=float)
    assert api.init(y0, r0, base) == 0
    signs = cg.sign_constraints(ex.controller)
    cases = [("moving_mass", 0.0, -2), ("moving_mass", -300.0, -2), ("ads_gain", -1.0, -2),
             ("tank_pressure", -1e4, 0)]
    cases = [case for case in cases if case[0] in names]  # no rig entries when folded
    for k, kind in signs.items():  # every rule, at 0 and below
        cases += [(names[k], 0.0, -2 if kind == "positive" else 0),
                  (names[k], -1.0 - abs(base[k]), -2)]
    for pname, value, status in cases:
        pc = base.copy()
        pc[names.index(pname)] = value
        assert api.init(y0, r0, pc) == status, (pname, value)
        if status == 0:
            code, u, _ = api.step(y0, r0)
            assert code in (0, 1) and np.all(np.isfinite(u)), (pname, value)


# --- Builds with the codegen/ Makefile and CMake ------------------------------------------


def make(gen: cg.GeneratedCode, build: Path, *targets: str, **variables: str) -> str:
    cmd = ["make", "-s", "-C", str(CODEGEN), f"GEN={gen.directory}", f"BUILD={build}",
           *[f"{k}={v}" for k, v in variables.items()], *targets]
    return cg.run_tool(cmd, timeout=300)


@needs_gcc
@pytest.mark.toolchain
def test_makefile_csv_replay_equals_casadi(generated, tmp_path, recorded_inputs,
                                           casadi_reference, shipped_controller):
    gen = generated["double"]
    make(gen, tmp_path / "build", "lib", "plant-lib", "replay")
    assert (tmp_path / "build" / "host" / f"lib{PREFIX}.a").is_file()
    csv = tmp_path / "inputs.csv"
    recorded_inputs.to_csv(csv, shipped_controller.reference_names)
    out = cg.run_tool([str(tmp_path / "build" / "host" / "replay"), str(csv)])
    rows = np.loadtxt(out.splitlines()[1:], delimiter=",")
    assert np.all(rows[:, 1] == 0)
    assert_close_scaled(rows[:, 2:4], casadi_reference[0], DOUBLE_RTOL, "u")
    assert_close_scaled(rows[:, 4:], casadi_reference[1], DOUBLE_RTOL, "diag")


@needs_gcc
@pytest.mark.toolchain
@pytest.mark.skipif(shutil.which("cmake") is None, reason="cmake is not installed")
def test_cmake_builds_the_library_and_replay(generated, tmp_path):
    build = tmp_path / "cmake"
    cg.run_tool(["cmake", "-S", str(CODEGEN), "-B", str(build),
                 f"-DSMEHS_GEN={generated['float'].directory}"])
    cg.run_tool(["cmake", "--build", str(build), "-j", "2"], timeout=300)
    assert (build / f"lib{PREFIX}.a").is_file() and (build / f"{PREFIX}_replay").is_file()


@needs_gcc
@pytest.mark.toolchain
def test_two_prefixes_link_into_one_image(tmp_path, shipped_controller, recorded_inputs,
                                          casadi_reference):
    gens = [cg.generate_c(shipped_controller, tmp_path / "a", prefix="ctl_a"),
            cg.generate_c(shipped_controller, tmp_path / "b", prefix="ctl_b",
                          precision="float")]
    main = tmp_path / "main.c"
    main.write_text("""#include <stdio.h>
#include "ctl_a.h"
#include "ctl_b.h"
static ctl_a_state_t a;
static ctl_b_state_t b;
int main(void) {
  const double ya[3] = {@Y@}, ra[2] = {@R@};
  const float yb[3] = {(float)ya[0], (float)ya[1], (float)ya[2]};
  const float rb[2] = {(float)ra[0], (float)ra[1]};
  double ua[2], da[CTL_A_N_DIAG];
  float ub[2], db[CTL_B_N_DIAG];
  if (ctl_a_init(&a, &ctl_a_default_params, ya, ra) || ctl_b_init(&b, &ctl_b_default_params,
      yb, rb)) return 1;
  if (ctl_a_step(&a, ya, ra, ua, da) || ctl_b_step(&b, yb, rb, ub, db)) return 1;
  printf("%.17g %.17g %.9g %.9g\\n", ua[0], ua[1], (double)ub[0], (double)ub[1]);
  return 0;
}
""".replace("@Y@", ", ".join(repr(float(v)) for v in recorded_inputs.y[0]))
       .replace("@R@", ", ".join(repr(float(v)) for v in recorded_inputs.r[0])),
        encoding="utf-8")
    sources = [str(g.path(s)) for g in gens for s in g.controller_sources]
    exe = tmp_path / "two"
    cg.run_tool(["gcc", *cg.HOST_WARNING_FLAGS, "-I", str(gens[0].directory), "-I",
                 str(gens[1].directory), str(main), *sources, "-o", str(exe), "-lm"])
    values = np.array(cg.run_tool([str(exe)]).split(), dtype=float)
    assert_close_scaled(values[:2], casadi_reference[0][0], DOUBLE_RTOL, "u (ctl_a)")
    assert np.max(np.abs(values[2:] - casadi_reference[0][0])) <= FLOAT_U_ATOL


# --- Sanitizers, valgrind, instruction count ----------------------------------------------


@needs_gcc
@pytest.mark.toolchain
@pytest.mark.slow
@pytest.mark.parametrize("name, precision, calls", [
    *[(CONTROLLERS[0], p, 1_000_000) for p in cg.PRECISIONS],
    *[(n, "double", 200_000) for n in CONTROLLERS[1:]]])  # shorter for the baselines
def test_fuzz_a_million_calls_under_asan_and_ubsan(exports, tmp_path, name, precision, calls):
    gen = exports(name).generated(precision)
    make(gen, tmp_path / "build", "fuzz")
    done = subprocess.run([str(tmp_path / "build" / "host" / "fuzz"), str(calls), "20260101"],
                          capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stdout + done.stderr[-3000:]
    assert "runtime error" not in done.stderr and "AddressSanitizer" not in done.stderr
    stats = dict(kv.split("=") for kv in done.stdout.split())
    print(f"fuzz {name} ({precision}): {done.stdout.strip()}")
    assert int(stats["calls"]) == calls and int(stats["bad_measurement_calls"]) > calls // 5
    assert int(stats["fallbacks_good_reference"]) == 0
    assert float(stats["max_abs_u"]) <= 1.0


@needs_gcc
@needs_valgrind
@pytest.mark.toolchain
def test_valgrind_memcheck_is_clean(generated, tmp_path):
    gen = generated["double"]
    make(gen, tmp_path / "build", "fuzz-plain", OPT="-O1")
    done = subprocess.run(["valgrind", "--error-exitcode=3", "--leak-check=full",
                           "--errors-for-leak-kinds=all",
                           str(tmp_path / "build" / "host" / "fuzz_plain"), "10000", "7"],
                          capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stdout + done.stderr[-3000:]
    assert "ERROR SUMMARY: 0 errors" in done.stderr
    assert "calls=10000 " in done.stdout


@needs_gcc
@needs_valgrind
@pytest.mark.toolchain
@pytest.mark.slow
def test_instructions_per_step_stay_under_the_ceiling(generated, tmp_path):
    per_step = cg.count_instructions_per_step(generated["double"], tmp_path, n_steps=2000)
    print(f"callgrind: {per_step:.0f} instructions per step (double, -O2)")
    assert 100 < per_step <= INSTRUCTIONS_CEILING


# --- Cortex-M4F under QEMU -------------------------------------------------------------------


@needs_gcc
@needs_arm
@pytest.mark.toolchain
@pytest.mark.parametrize("name", CONTROLLERS)
def test_cortex_m4f_replay_under_qemu_matches_the_host_float_build(exports, tmp_path, name):
    ex = exports(name)
    gen, recorded_inputs, casadi_reference = ex.generated("float"), ex.recorded, ex.reference
    seq_dir = tmp_path / "seq"
    seq_dir.mkdir()
    (seq_dir / "input_sequence.h").write_text(
        cg.input_sequence_header(recorded_inputs, PREFIX, "float"), encoding="utf-8")
    build = tmp_path / "build"
    make(gen, build, "arm", "replay-target", SEQ=str(seq_dir))
    elf = build / "arm" / "replay_target.elf"
    done = subprocess.run(
        ["qemu-system-arm", "-M", "mps2-an386", "-cpu", "cortex-m4", "-nographic",
         "-monitor", "none", "-serial", "null", "-semihosting-config",
         "enable=on,target=native", "-kernel", str(elf)],
        capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    width = 2 + gen.n_diagnostics
    status_t, target = cg.parse_replay_output(done.stdout + done.stderr, "float", width)
    host_out = cg.run_tool([str(build / "host" / "replay_target")])
    status_h, host = cg.parse_replay_output(host_out, "float", width)
    assert len(target) == len(recorded_inputs) and np.all(status_t == 0)
    assert np.array_equal(status_t, status_h)
    identical = float(np.mean(np.all(target == host, axis=1)))
    print(f"Cortex-M4F vs host float: {identical:.1%} of samples bit-identical")
    assert_close_scaled(target, host, TARGET_VS_HOST_RTOL, "target vs host float")
    assert np.max(np.abs(target[:, :2] - casadi_reference[0])) <= FLOAT_REPLAY_U_ATOL
    arm_objects = sorted((build / "arm").glob("*.o"))
    assert cg.forbidden_references(arm_objects, cg.CORTEX_M4F) == ()
    nm = cg.run_tool(["arm-none-eabi-nm", str(elf)])
    assert not re.search(r"\b(malloc|calloc|realloc|free|_sbrk|printf)\b", nm)


# --- The generator's size report ---------------------------------------------------------------


@needs_gcc
@pytest.mark.toolchain
@pytest.mark.slow
def test_generate_cli_writes_the_folder_and_prints_the_size_report(tmp_path):
    out = tmp_path / "out"
    done = run_generate("--out", str(out), "--precision", "double", "--prefix", "fw")
    assert done.returncode == 0, done.stderr
    gen = cg.GeneratedCode.load(out)
    assert gen.prefix == "fw" and gen.controller_name == "bstdndo"
    assert all(gen.path(f).is_file() for f in gen.controller_sources + gen.headers)
    text = done.stdout
    assert re.search(r"work arrays: .* = \d+ bytes", text)
    assert re.search(r"host +\(double\): \.text \d+ \.data \d+ \.bss \d+ bytes; stack <= \d+",
                     text)
    if cg.CORTEX_M4F.available():
        assert re.search(r"cortex-m4f +\(float\): \.text \d+", text)
    assert text.count("(malloc, calloc, free, printf, ...): none") >= 1
    assert os.listdir(tmp_path) == ["out"]
    # the firmware engineer's check: the host replay of the embedded recording gives
    # the CasADi step's outputs written next to it
    make(gen, tmp_path / "build", "replay")
    out = cg.run_tool([str(tmp_path / "build" / "host" / "replay"),
                       str(out / "input_sequence.csv")])
    rows = np.loadtxt(out.splitlines()[1:], delimiter=",")
    expected = np.loadtxt(gen.path("expected_output.csv"), delimiter=",", skiprows=1)
    assert gen.path("input_sequence.h").is_file() and len(expected) == 1300
    assert_close_scaled(rows[:, 2:], expected, DOUBLE_RTOL, "replay vs expected_output.csv")
