"""CLI start-up: commands whose option errors and help need no linear analysis, plots or
symbolic algebra do not import python-control, pyplot, scipy.signal/stats or SymPy (each
costs ~0.3-1 s of CPU at every start of a fresh interpreter)."""

from __future__ import annotations

import subprocess
import sys

HEAVY = ("control", "matplotlib.pyplot", "scipy.signal", "scipy.stats", "sympy")
LEAN_COMMANDS = ("codegen", "energy", "report")


def test_lean_commands_import_no_heavy_module() -> None:
    code = ("import sys\n"
            + "".join(f"import smehs_sym.cli.{c}\n" for c in LEAN_COMMANDS)
            + f"print(sorted(m for m in {HEAVY!r} if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]", done.stdout
