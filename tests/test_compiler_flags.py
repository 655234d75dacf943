"""One compiler-flag set per purpose (smehs_sym/compiler_flags.py), spelt nowhere else.

``python tests/test_compiler_flags.py`` prints what a NaN/Inf probe compiled with every set
returns (the reason the export keeps strict IEEE 754).
"""

from __future__ import annotations

import ast
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import smehs_sym
from smehs_sym import compiler_flags as cf

FLAG = re.compile(r"-(O[0-3sgz]|ffast-math|ffinite-math-only|fno-math-errno|fno-signed-zeros"
                  r"|fno-trapping-math|fno-semantic-interposition|march=\S+)")

PROBE = r"""
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
__attribute__((noinline)) static double by_bound(double x, double held) {
    return fabs(x) <= DBL_MAX ? x : held; }
__attribute__((noinline)) static double by_self(double x, double held) {
    return x == x ? x : held; }
__attribute__((noinline)) static double by_isnan(double x, double held) {
    return isnan(x) ? held : x; }
int main(int argc, char **argv) {
    double x = strtod(argc > 1 ? argv[1] : "nan", NULL);
    printf("%g %g %g\n", by_bound(x, 1.0), by_self(x, 1.0), by_isnan(x, 1.0));
    return 0; }
"""
"""Three ways C detects a bad sample: the controllers' own (``fabs(x) <= DBL_MAX``,
controllers.nominal.is_finite), ``x == x`` and ``isnan``; each returns the held 1.0 for
a NaN."""


def _docstring_nodes(tree: ast.AST) -> set[int]:
    ids = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value,
                                                                    ast.Constant):
                ids.add(id(body[0].value))
        # attribute docstrings: a string expression right after an assignment
        for field in ("body", "orelse"):
            stmts = getattr(node, field, None)
            if isinstance(stmts, list):
                for prev, stmt in zip(stmts, stmts[1:]):
                    if (isinstance(prev, (ast.Assign, ast.AnnAssign))
                            and isinstance(stmt, ast.Expr)
                            and isinstance(stmt.value, ast.Constant)):
                        ids.add(id(stmt.value))
    return ids


def flag_spellings() -> list[str]:
    """Compiler flags written as string constants (not docstrings) outside
    compiler_flags.py, as ``path:line: text`` lines."""
    root = Path(smehs_sym.__file__).parent
    found = []
    for path in sorted(root.rglob("*.py")):
        if path.name == "compiler_flags.py":
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        docs = _docstring_nodes(tree)
        for node in ast.walk(tree):
            if (isinstance(node, ast.Constant) and isinstance(node.value, str)
                    and id(node) not in docs and FLAG.search(node.value)):
                found.append(f"{path.relative_to(root.parent)}:{node.lineno}: "
                             f"{node.value.strip()[:70]!r}")
    return found


def test_the_old_names_are_the_sets() -> None:
    from smehs_sym import codegen
    from smehs_sym.benchmarks import controller_step
    from smehs_sym.codegen import fmu
    from smehs_sym.loop import native, rig_step, simulate

    assert codegen.OPTIMISATION == " ".join(cf.EXPORT_FLAGS)
    assert fmu.FMU_BUILD_FLAGS.count(codegen.OPTIMISATION) == 1
    assert controller_step.LEAN_FLAGS == " ".join(cf.EXPORT_LEAN_FLAGS)
    assert native.COMPILE_FLAGS is cf.SIMULATOR_FLAGS
    assert simulate.JIT_FLAGS is cf.JIT_FLAGS
    assert rig_step.JIT_FLAGS is cf.JIT_FLAGS


def test_the_export_sets_relax_no_ieee_rule() -> None:
    relaxing = {"-ffast-math", "-ffinite-math-only", "-fno-signed-zeros",
                "-fno-trapping-math", "-funsafe-math-optimizations", "-Ofast"}
    for flags in (cf.EXPORT_FLAGS, cf.EXPORT_LEAN_FLAGS, cf.FUZZ_FLAGS):
        assert not relaxing & set(flags), flags
    assert relaxing & set(cf.SIMULATOR_FLAGS)  # the simulator's set is the fast one


def test_no_flag_is_spelt_outside_the_flag_module() -> None:
    found = flag_spellings()
    assert not found, "compiler flags outside smehs_sym/compiler_flags.py:\n" + "\n".join(found)


def test_the_spelling_check_finds_what_it_should() -> None:
    tree = ast.parse('"""Built with -O2."""\nX = 1\n"""-O2 here too."""\nf(["-O2"])\n')
    docs = _docstring_nodes(tree)
    flagged = [n.value for n in ast.walk(tree) if isinstance(n, ast.Constant)
               and isinstance(n.value, str) and id(n) not in docs and FLAG.search(n.value)]
    assert flagged == ["-O2"]


def _probe(flags: tuple[str, ...], work: Path) -> dict[str, list[float]]:
    source = work / "probe.c"
    source.write_text(PROBE, encoding="utf-8")
    exe = work / ("probe" + "".join(f.replace("-", "_") for f in flags))
    subprocess.run(["gcc", *flags, str(source), "-o", str(exe), "-lm"], check=True,
                   capture_output=True, timeout=60)
    return {x: [float(v) for v in subprocess.run(
        [str(exe), x], check=True, capture_output=True, text=True, timeout=10).stdout.split()]
        for x in ("nan", "inf", "-inf", "0.5")}


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
@pytest.mark.parametrize("flags", [cf.EXPORT_FLAGS, cf.EXPORT_LEAN_FLAGS])
def test_the_export_sets_keep_nan_and_inf_detection(flags: tuple[str, ...],
                                                     tmp_path: Path) -> None:
    out = _probe(flags, tmp_path)
    assert out["nan"] == [1.0, 1.0, 1.0]          # every form holds the last value
    assert out["inf"][0] == out["-inf"][0] == 1.0  # the controllers' form catches ±Inf
    assert out["0.5"] == [0.5, 0.5, 0.5]


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_the_jit_set_leaves_the_compiled_cvodes_run_unchanged(monkeypatch) -> None:
    """§5.3 with the CVODES DAE Functions jit-compiled with JIT_FLAGS and with ``-O2``
    alone: the same trajectory to the last bit (and a bogus flag fails the build, so the
    flags do reach the compiler)."""
    from smehs_sym.loop import simulate as sim
    from smehs_sym.paper.experiments import damping_controller
    from smehs_sym.paper.scenarios import damping_scenario

    controller, scenario = damping_controller(), damping_scenario()

    def run(flags: tuple[str, ...]):
        monkeypatch.setattr(sim, "JIT_FLAGS", flags)
        sim.plant_step_function.cache_clear()
        sim._HORIZON_CACHE.clear()
        try:
            return sim.simulate(controller, scenario, solver="cvodes", compiled=True)
        finally:
            sim.plant_step_function.cache_clear()
            sim._HORIZON_CACHE.clear()

    with pytest.raises(RuntimeError, match="bogus"):
        run(("-O2", "-fbogus-flag-of-the-test"))
    ours, plain = run(cf.JIT_FLAGS), run(("-O2",))
    assert np.array_equal(ours.states, plain.states)
    assert np.array_equal(ours.commands, plain.commands)


if __name__ == "__main__":
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        for name in ("EXPORT_FLAGS", "EXPORT_LEAN_FLAGS", "SIMULATOR_FLAGS"):
            flags = getattr(cf, name)
            out = _probe(flags, Path(tmp))
            print(f"{name} {' '.join(flags)}")
            for x, (bound, self_, isnan) in out.items():
                print(f"  x = {x:>4}: fabs(x) <= DBL_MAX -> {bound:g}, x == x -> {self_:g}, "
                      f"isnan(x) -> {isnan:g}   (1 = held: detected)")
    sys.exit(0)
