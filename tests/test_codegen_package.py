"""The exported firmware folder as a package a user builds on its own (issue 17, item 6).

``smehs-sym codegen --out DIR`` writes a folder with its own ``Makefile``: ``make check``
builds the CSV replay, runs it on the recorded inputs and compares its output, column by
column by name, with ``expected_output.csv`` (the CasADi step in Python). The header
documents every parameter field with its unit and meaning, from the metadata; the
folder is an ordinary 0755 one; CMake builds optimised by default.
"""

from __future__ import annotations

import csv
import os
import re
import shutil
import stat
import subprocess
from pathlib import Path

import pytest

from smehs_sym.cli import run
from smehs_sym.codegen.exported import exported_controller
from smehs_sym.codegen.generate import REPLAY_TOLERANCE, parameter_docs
from smehs_sym.codegen.lean import fold_for_export
from smehs_sym.codegen.toolchain import HOST_WARNING_FLAGS
from smehs_sym.plant.params import PAPER_RIG, RigParameters

ROOT = Path(__file__).resolve().parents[1]
needs_cc = pytest.mark.skipif(shutil.which("cc") is None or shutil.which("make") is None,
                              reason="no C compiler or make")


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("export") / "nested" / "smehs"
    old = os.umask(0o022)
    try:
        assert run("codegen", ["--out", str(out), "--no-report"]) == 0
    finally:
        os.umask(old)
    return out


def test_folders_are_ordinary_0755(exported) -> None:
    for folder in (exported, exported.parent):
        assert stat.S_IMODE(folder.stat().st_mode) == 0o755, folder


def test_every_header_field_has_a_unit_and_a_meaning(exported) -> None:
    header = (exported / "smehs.h").read_text()
    struct = header[header.index("typedef struct {"):header.index("} smehs_params_t;")]
    fields = re.findall(r"smehs_real_t (\w+); /\* \[([^\]]+)\] (.+?) \*/", struct)
    # the default export folds the rig model and the observer speeds (fold_for_export)
    controller = fold_for_export(exported_controller("bstdndo", PAPER_RIG, None))
    assert len(fields) == len(controller.parameter_names)
    for (name, unit, meaning), original in zip(fields, controller.parameter_names):
        assert unit != "?" and meaning and meaning != name, name
        if original in RigParameters.field_names():
            assert unit == RigParameters.unit(original)
    assert header.isascii()
    assert "Ts is not one of" in header  # no field promised that does not exist
    # folded: what the step does not use is not a field, nor is any model numeric
    assert "k4" not in [n for n, _, _ in fields] and "k1" in [n for n, _, _ in fields]
    assert not [n for n, _, m in fields if m.startswith("model numerics")]


def test_the_unfolded_header_marks_unused_fields_and_model_numerics(tmp_path) -> None:
    out = tmp_path / "smehs"
    assert run("codegen", ["--out", str(out), "--no-report", "--no-fold-rig"]) == 0
    header = (out / "smehs.h").read_text()
    struct = header[header.index("typedef struct {"):header.index("} smehs_params_t;")]
    fields = re.findall(r"smehs_real_t (\w+); /\* \[([^\]]+)\] (.+?) \*/", struct)
    controller = exported_controller("bstdndo", PAPER_RIG, None)
    assert len(fields) == len(controller.parameter_names)
    unused = [n for n, _, m in fields if m.endswith("(not used by this controller: no "
                                                     "effect)")]
    assert "k4" in unused and "k1" not in unused  # k4: the "paper" structure's only
    numerics = [n for n, _, m in fields if m.startswith("model numerics")]
    assert "pressure_limit_conductance" in numerics and "bulk_modulus" not in numerics


def test_every_controller_documents_its_parameters() -> None:
    for name in ("bstdndo", "smc", "cascade"):
        controller = exported_controller(name, PAPER_RIG, None)
        docs = parameter_docs(controller)
        assert all(d and d != n for d, n in zip(docs, controller.parameter_names)), name


@pytest.mark.slow  # make builds and runs the exported replay
@needs_cc
def test_make_check_in_the_exported_folder_passes(exported) -> None:
    done = subprocess.run(["make", "-s", "check"], cwd=exported, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "check passed: 1300 rows" in done.stdout
    assert f"tolerance {REPLAY_TOLERANCE['double']:g}" in done.stdout
    with open(exported / "replay_output.csv") as f, \
            open(exported / "expected_output.csv") as g:
        replay, expected = next(csv.reader(f)), next(csv.reader(g))
    assert replay == ["k", "status", *expected]  # the same names, in the same order


@needs_cc
def test_make_check_fails_on_a_wrong_replay(exported, tmp_path) -> None:
    work = tmp_path / "copy"
    shutil.copytree(exported, work)
    subprocess.run(["make", "-s", "compare"], cwd=work, check=True, timeout=120)
    header, *data = (work / "expected_output.csv").read_text().splitlines()
    cells = data[699].split(",")
    cells[0] = repr(float(cells[0]) + 1e-3)  # u1 off by 1e-3 at one sample
    data[699] = ",".join(cells)
    (work / "wrong.csv").write_text("\n".join(
        ["k,status," + header] + [f"{k},0,{r}" for k, r in enumerate(data)]) + "\n")
    done = subprocess.run(["./compare", "expected_output.csv", "wrong.csv", "1e-9"],
                          cwd=work, capture_output=True, text=True, timeout=60)
    assert done.returncode == 1 and "u1 differs at row 700" in done.stderr


@needs_cc
def test_the_exported_c_drivers_compile_with_the_strict_flags(exported, tmp_path) -> None:
    for source in ("replay.c", "compare.c"):
        subprocess.run(["cc", *HOST_WARNING_FLAGS, "-I", str(exported), "-c",
                        str(exported / source), "-o", str(tmp_path / "x.o")],
                       check=True, capture_output=True, timeout=120)


@pytest.mark.skipif(shutil.which("cmake") is None, reason="cmake is not installed")
def test_cmake_defaults_to_an_optimised_build(exported, tmp_path) -> None:
    subprocess.run(["cmake", "-S", str(ROOT / "codegen"), "-B", str(tmp_path / "b"),
                    f"-DSMEHS_GEN={exported}"], check=True, capture_output=True, timeout=120)
    cache = (tmp_path / "b" / "CMakeCache.txt").read_text()
    assert "CMAKE_BUILD_TYPE:STRING=Release" in cache
