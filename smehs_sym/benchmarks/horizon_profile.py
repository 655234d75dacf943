"""Instructions per sample of a compiled closed-loop horizon, by callgrind: the horizon's
library (:mod:`smehs_sym.loop.native_loop`) called by a small C driver on the inputs of
its last run, the count deterministic where wall times on a shared machine are not."""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from smehs_sym import codegen
from smehs_sym.benchmarks import harness
from smehs_sym.codegen.spec import render_template
from smehs_sym.loop.native_loop import NativeHorizon


def horizon_instructions(horizon: NativeHorizon) -> float:
    """Instructions per sample of ``horizon`` on the inputs of its last call.

    Parameters
    ----------
    horizon : NativeHorizon
        A horizon that has run at least once (its ``last_inputs``).

    Returns
    -------
    float
        Instructions of one horizon call over its samples (controller step, rig
        effects and plant together), per sample.

    Raises
    ------
    NotAvailableError
        If valgrind or gcc is missing, the horizon has not run, or the driver fails.
    """
    if shutil.which("valgrind") is None or shutil.which("gcc") is None:
        raise harness.NotAvailableError("valgrind or gcc missing")
    inputs = horizon.last_inputs
    if inputs is None:
        raise harness.NotAvailableError("the horizon has not run yet")
    work = Path(tempfile.mkdtemp(prefix="smehs_bench_horizon_"))
    try:
        data = work / "inputs.bin"
        data.write_bytes(b"".join(np.ascontiguousarray(a, float).tobytes() for a in inputs))
        (work / "horizon_driver.c").write_text(render_template(
            "horizon_driver.c", package="smehs_sym.benchmarks", folder="drivers"),
            encoding="utf-8")
        exe = work / "horizon_driver"
        codegen.run_tool([codegen.HOST.cc, *codegen.HOST_WARNING_FLAGS, codegen.OPTIMISATION,
                          str(work / "horizon_driver.c"), "-o", str(exe), "-ldl"])
        sizes = [str(a.size) for a in inputs] + [str(r * horizon.n)
                                                   for r in horizon.sizes_out]
        argv = [str(exe), str(horizon.library), str(data), str(horizon.n), *sizes]
        try:
            per_call = codegen.instructions_per_call(lambda m: [*argv, str(m)], 1, work)
        except (codegen.BuildError, subprocess.SubprocessError, OSError) as exc:
            raise harness.NotAvailableError(f"callgrind of the horizon failed: {exc}") \
                from exc
        return per_call / horizon.n
    finally:
        shutil.rmtree(work, ignore_errors=True)


def native_horizon_of(solver: str, form: str = "exact", folded: bool = False
                      ) -> NativeHorizon:
    """The most recently used compiled horizon of ``solver`` on the plant ``form`` that
    has run in this process (the simulator's cache), with the parameters folded in or
    not (``simulate(..., fold=...)``).

    Parameters
    ----------
    solver : str
        ``"rk4"`` or ``"rk4_adaptive"``.
    form : str
        The plant's smooth limits (:data:`smehs_sym.plant.blocks.SMOOTH_FORMS`).
    folded : bool
        A horizon of ``simulate(..., fold=True)`` (else one with parameter inputs).

    Returns
    -------
    NativeHorizon
        The horizon, with the inputs of its last call.

    Raises
    ------
    NotAvailableError
        If no such horizon has run.
    """
    from smehs_sym.loop.simulate import _HORIZON_CACHE

    for key, entry in reversed(_HORIZON_CACHE.items()):
        horizon = entry[2]
        if (key[1] == solver and key[-1] == form and (key[-2] is not None) == folded
                and isinstance(horizon, NativeHorizon) and horizon.last_inputs is not None):
            return horizon
    raise harness.NotAvailableError(f"no compiled {solver} horizon on the {form} plant "
                                    "has run")


def horizon_sentence(instructions: dict[str, float]) -> str:
    """``; callgrind of the compiled horizon: …`` for the profile notes ('' if empty).

    Parameters
    ----------
    instructions : dict of str to float
        Instructions per sample by plant form (:func:`horizon_instructions`).

    Returns
    -------
    str
        The sentence, with the controller step's count where the step case measured it.
    """
    if not instructions:
        return ""
    ctrl = harness._PROFILE.get("controller_instructions")
    parts = ", ".join(f"{v:,.0f} ({k} plant)" for k, v in instructions.items())
    tail = (f" (of them the controller step about {ctrl:,.0f}, step.instructions.double)"
            if ctrl is not None else " (the controller step: see step.instructions.double)")
    return (f"; callgrind of the compiled horizon (controller, rig effects and plant "
            f"together) on its last run's inputs, instructions per sample: {parts}" + tail)
