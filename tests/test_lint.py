"""The lint verdict does not depend on what a user's own runs leave in the tree."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
LEFTOVERS = ("report", "report/figures", "build", "build/cmake", "codegen/out/smehs",
             ".venv/lib/python3/site-packages", "smehs_sym/__pycache__", ".pytest_cache",
             ".ruff_cache", ".hypothesis/examples")
"""Folders a user's own runs leave in the tree: make report (report/), make (.venv),
the firmware and CMake builds of docs/codegen.md (codegen/out/, build/), Python, pytest,
ruff and hypothesis caches."""


def _tracked_copy(dest: Path) -> None:
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True,
                           check=True, timeout=60).stdout.split()
    for name in files:
        target = dest / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, target)


@pytest.mark.skipif(shutil.which("git") is None, reason="needs git to list the tracked files")
def test_ruff_passes_with_the_folders_make_report_and_builds_leave(tmp_path):
    # `make report` then `make test` failed at lint: with a report/ folder in the tree
    # ruff sorted `import report` in tests/test_report.py as first-party.
    _tracked_copy(tmp_path)
    for folder in LEFTOVERS:
        (tmp_path / folder).mkdir(parents=True, exist_ok=True)
        # a file ruff would flag (unused imports, unsorted) if it looked there
        (tmp_path / folder / "left_behind.py").write_text("import sys, os\n",
                                                         encoding="utf-8")
    (tmp_path / "report" / "index.html").write_text("<html></html>", encoding="utf-8")
    proc = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "."],
                          cwd=tmp_path, capture_output=True, text=True, check=False,
                          timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr


@pytest.mark.slow  # a second pytest session in a fresh interpreter
def test_pytest_collects_only_tests_whatever_a_run_left_in_the_tree(tmp_path):
    # The project's pytest configuration (testpaths) on a tree holding one passing test
    # and, in every leftover folder, a failing test and a conftest that breaks collection.
    (tmp_path / "pyproject.toml").write_bytes((ROOT / "pyproject.toml").read_bytes())
    (tmp_path / "tests").mkdir()
    (tmp_path / "tests" / "test_ok.py").write_text("def test_ok():\n    pass\n",
                                                   encoding="utf-8")
    for folder in LEFTOVERS:
        (tmp_path / folder).mkdir(parents=True, exist_ok=True)
        (tmp_path / folder / "test_left_behind.py").write_text(
            "def test_left_behind():\n    raise AssertionError('collected')\n",
            encoding="utf-8")
        (tmp_path / folder / "conftest.py").write_text("raise ImportError('loaded')\n",
                                                       encoding="utf-8")
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           "-p", "no:xdist"], cwd=tmp_path, capture_output=True, text=True,
                          timeout=120, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "1 passed" in proc.stdout, proc.stdout
