"""Case "controller_step": the generated C step (host, -O2) against the CasADi step
called from Python per sample, and instructions per step (callgrind)."""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from smehs_sym import codegen
from smehs_sym.benchmarks.harness import (
    _PROFILE,
    BaselineMismatchError,
    Figure,
    NotAvailableError,
    Report,
    Settings,
    Timing,
    ads_controller,
    ads_scenario,
    check_close,
    not_available,
    speedup_figure,
    time_repeated,
)
from smehs_sym.codegen.lean import (
    PREVIOUS_DEFAULT,
    UNFOLDED_DEFAULT,
    LeanVariant,
    fold_for_export,
)
from smehs_sym.codegen.spec import render_template
from smehs_sym.compiler_flags import EXPORT_LEAN_FLAGS
from smehs_sym.docstrings import fill_from
from smehs_sym.loop import simulate as sim
from smehs_sym.plant.model import plant
from smehs_sym.plant.params import PAPER_RIG


@dataclass(frozen=True)
class CBuild:
    """The generated controller compiled with the benchmark's driver.

    Attributes
    ----------
    gen : GeneratedCode
        The generated C package (:func:`smehs_sym.codegen.generate_c`).
    executable : Path
        The compiled driver.
    sequence_length : int
        Samples of the embedded input sequence.
    """

    gen: object           # codegen.GeneratedCode
    executable: Path
    sequence_length: int


_DOC_STEP_INPUTS = """\
controller : DiscreteController
    The controller (its step Function and parameters pc).
y : numpy.ndarray
    Measurements per sample, (N, 3): x_L m, p1 Pa, p2 Pa.
r : numpy.ndarray
    References per sample, (N, n_r), in the controller's reference units.
"""
"""Numpydoc entries shared by build_c_driver and python_step_loop
(:mod:`smehs_sym.docstrings`)."""


@fill_from({"step_inputs": _DOC_STEP_INPUTS})
def build_c_driver(controller, y: np.ndarray, r: np.ndarray, work_dir: Path,
                   precision: str = "double", optimisation: str = codegen.OPTIMISATION
                   ) -> CBuild:
    """Generate the controller's C (``smehs_sym.codegen``), compile it with the driver.

    Parameters
    ----------
    {{step_inputs}}
    work_dir : Path
        Folder for the generated code and the executable (created if missing).
    precision : str
        Scalar type of the generated code, ``double`` or ``float``.
    optimisation : str
        Compiler optimisation flags, e.g. ``-O2``.

    Returns
    -------
    CBuild
        The build, with the recorded (y, r) embedded as ``bench_seq.h``.

    Raises
    ------
    NotAvailableError
        If gcc is not on PATH.
    BuildError
        If the compilation fails.
    """
    if shutil.which("gcc") is None:
        raise NotAvailableError("gcc is not on PATH")
    prefix = "bench"
    work_dir.mkdir(parents=True, exist_ok=True)
    gen = codegen.generate_c(controller, work_dir / f"gen_{precision}", prefix=prefix,
                             precision=precision)
    seq = codegen.InputSequence(y=y, r=r)
    (gen.directory / "bench_seq.h").write_text(
        codegen.input_sequence_header(seq, prefix, precision), encoding="utf-8")
    driver = work_dir / f"bench_driver_{precision}.c"
    driver.write_text(render_template("step_driver.c.in", package="smehs_sym.benchmarks",
                                      folder="drivers", P=prefix, U=prefix.upper()),
                      encoding="utf-8")
    exe = work_dir / f"bench_driver_{precision}{optimisation.replace('-', '_').replace(' ', '')}"
    codegen.run_tool([codegen.HOST.cc, *codegen.HOST_WARNING_FLAGS, *optimisation.split(),
                      "-I", str(gen.directory), str(driver),
                      *[str(gen.path(s)) for s in gen.controller_sources],
                      "-o", str(exe), "-lm"])
    return CBuild(gen=gen, executable=exe, sequence_length=len(seq))


def c_commands(build: CBuild) -> np.ndarray:
    """(N, 2) commands of P_step over the whole sequence (and fail if a step fell back).

    Parameters
    ----------
    build : CBuild
        The compiled driver (:func:`build_c_driver`).

    Returns
    -------
    numpy.ndarray
        (N, 2) valve commands u1, u2 (normalised) per recorded sample.

    Raises
    ------
    BaselineMismatchError
        If any step returned the safe fallback command.
    subprocess.CalledProcessError
        If the driver exits non-zero.
    """
    out = subprocess.run([str(build.executable), str(build.sequence_length), "1", "dump"],
                         capture_output=True, text=True, check=True, timeout=120).stdout
    rows = np.array([[float(v) for v in line.split()] for line in out.splitlines()])
    if np.any(rows[:, 2] != 0):
        raise BaselineMismatchError(
            f"generated C fell back to the safe command in {int(np.sum(rows[:, 2] != 0))} "
            "of the recorded samples")
    return rows[:, :2]


def c_ns_per_step(build: CBuild, n_steps: int, repeats: int) -> Timing:
    """Per-step wall time of P_step, s, measured inside the C driver (one run per repeat).

    Parameters
    ----------
    build : CBuild
        The compiled driver (:func:`build_c_driver`).
    n_steps : int
        Steps per timed run (the driver cycles through the sequence).
    repeats : int
        Timed runs inside the driver.

    Returns
    -------
    Timing
        Wall time per step of each run, s.
    """
    out = subprocess.run([str(build.executable), str(n_steps), str(repeats)],
                         capture_output=True, text=True, check=True, timeout=300).stdout
    ns = [float(line.split()[1]) for line in out.splitlines() if line.startswith("ns_per")]
    return Timing(tuple(v * 1e-9 for v in ns))


_DOC_CALLGRIND_RUNS = """\
Parameters
----------
build : CBuild
    The compiled driver (:func:`build_c_driver`).
n_steps : int
    n of the n- and 2n-step runs.

Returns
-------
"""
"""Numpydoc entries shared by callgrind_instructions_per_step and callgrind_breakdown
(:mod:`smehs_sym.docstrings`)."""


@fill_from({"callgrind_runs": _DOC_CALLGRIND_RUNS})
def callgrind_instructions_per_step(build: CBuild, n_steps: int) -> float:
    """Instructions per P_step by ``valgrind --tool=callgrind``: runs of n and 2n steps
    over the recorded sequence, difference of the totals over n (removes start-up).

    {{callgrind_runs}}
    float
        Instructions per P_step.

    Raises
    ------
    NotAvailableError
        If valgrind is not installed.
    """
    if shutil.which("valgrind") is None:
        raise NotAvailableError("valgrind is not installed (make system-deps installs it)")
    return codegen.instructions_per_call(
        lambda n: [str(build.executable), str(n), "1"], n_steps, build.executable.parent)


def _callgrind_by_function(out_file: Path) -> dict[str, int]:
    """Exclusive instruction counts per function of a callgrind output file."""
    text = subprocess.run(["callgrind_annotate", "--inclusive=no", "--threshold=100",
                           str(out_file)], capture_output=True, text=True, check=True,
                          timeout=120).stdout
    counts: dict[str, int] = {}
    for line in text.splitlines():
        m = re.match(r"\s*([\d,]+) \([\s\d.]+%\)\s+(\S+?):(\S+)(?: \[(.*)\])?\s*$", line)
        if m is None or "PROGRAM TOTALS" in line:
            continue
        n = int(m.group(1).replace(",", ""))
        source, func, obj = m.group(2), m.group(3), m.group(4) or ""
        if "libm" in obj or "/math/" in source or "sysdeps" in source:
            base = Path(source).stem
            for pre in ("e_", "s_", "w_"):
                base = base.removeprefix(pre)
            base = base.removesuffix("_template")
            name = f"libm {base}" if base not in ("math_err", "math_config") else \
                "libm error/range handling"
        elif "bench_driver" in obj or func.startswith("bench_"):
            name = "generated controller code and API"
        else:
            name = "other (start-up, libc)"
        counts[name] = counts.get(name, 0) + n
    return counts


@fill_from({"callgrind_runs": _DOC_CALLGRIND_RUNS})
def callgrind_breakdown(build: CBuild, n_steps: int) -> dict[str, float]:
    """Instructions per P_step by where they are spent (libm function or generated code),
    from the difference of callgrind runs of n and 2n steps.

    {{callgrind_runs}}
    dict of str to float
        Instructions per step by where they are spent (libm function, generated code,
        other), largest first; entries below 0.5 left out.
    """
    runs = []
    for n in (n_steps, 2 * n_steps):
        out_file = build.executable.parent / f"callgrind.breakdown.{n}.out"
        codegen.run_callgrind([str(build.executable), str(n), "1"], out_file)
        runs.append(_callgrind_by_function(out_file))
    keys = set(runs[0]) | set(runs[1])
    per_step = {k: (runs[1].get(k, 0) - runs[0].get(k, 0)) / n_steps for k in keys}
    return dict(sorted(((k, v) for k, v in per_step.items() if v > 0.5),
                       key=lambda kv: -kv[1]))


_RECORDING: dict[tuple, tuple] = {}


def recorded_closed_loop(controller, settings: Settings) -> tuple[np.ndarray, np.ndarray,
                                                                  np.ndarray]:
    """(y, r, u) of every sample of the ADS experiment (CVODES run), for replaying.

    Parameters
    ----------
    controller : DiscreteController
        The controller (its step Function and parameters pc).
    settings : Settings
        Its ``sim_horizon`` (s) sets the run's length.

    Returns
    -------
    tuple of numpy.ndarray
        ``(y, r, u)`` per sample: measurements (x_L m, p1 Pa, p2 Pa), references and
        the commands of the run (cached per controller and horizon).
    """
    key = (id(controller), settings.sim_horizon)
    if key not in _RECORDING:

        res = sim.simulate(controller, ads_scenario(settings), PAPER_RIG, solver="cvodes")
        y = np.array(plant().measure.map(res.states.shape[0] - 1)(res.states[:-1].T)).T
        _RECORDING[key] = (y, res.references[:-1], res.commands)
    return _RECORDING[key]


@fill_from({"step_inputs": _DOC_STEP_INPUTS})
def python_step_loop(controller, y: np.ndarray, r: np.ndarray) -> np.ndarray:
    """The baseline: the controller's CasADi step Function called from Python per sample.

    Parameters
    ----------
    {{step_inputs}}

    Returns
    -------
    numpy.ndarray
        (N, 2) valve commands per sample, normalised.
    """
    step, pc = controller.step, controller.parameters
    xc = np.array(controller.init(y[0], r[0], pc)).ravel()
    out = np.empty((y.shape[0], 2))
    for k in range(y.shape[0]):
        u, xc_next, _ = step(xc, y[k], r[k], pc)
        out[k] = np.array(u).ravel()
        xc = np.array(xc_next).ravel()
    return out


LEAN_FLAGS = " ".join(EXPORT_LEAN_FLAGS)
"""Flags of the full run's second build of the step, what compile flags alone give:
:data:`smehs_sym.compiler_flags.EXPORT_LEAN_FLAGS` as one string."""

LEAN_DISCRETISATIONS: tuple[tuple[int, int], ...] = ((4, 4), (4, 1), (1, 1))
"""(td_substeps, spool_model_substeps) of the RK4 spool-model variants (unfolded) counted in
the full run: what the substeps cost before the exact spool step."""

FOLDED_VARIANTS: tuple[tuple[str, LeanVariant], ...] = (
    ("step.instructions.unfolded", UNFOLDED_DEFAULT),
    ("step.instructions.previous", PREVIOUS_DEFAULT),
)
"""The exports counted beside the default (folded) one in every run: the same controller
with the full parameter struct (``--no-fold-rig``), and the discretisation before the lean
defaults (RK4 spool models, 4 TD substeps, exact NDO; their effect on the experiments:
``analysis/lean_step.py``)."""

STEP_MATCH_ATOL = 1e-9
"""Largest allowed |u_C − u_Python| (commands are normalised to [−1, 1])."""


def case_controller_step(settings: Settings, report: Report) -> None:
    """Controller step: generated C (host, -O2) vs CasADi from Python; instructions.

    Parameters
    ----------
    settings : Settings
        How many steps and repeats.
    report : Report
        Receives the figures and the same-answer notes.
    """
    titles = {
        "step.c_vs_python": (f"controller step, generated C (host gcc {codegen.OPTIMISATION}, "
                             "P_step) per "
                             "sample", "s"),
        "step.instructions.double": ("instructions per P_step, double build, callgrind, "
                                     "over the recorded ADS run, the default export "
                                     "(smehs-sym codegen: rig folded)", "instructions"),
        "step.instructions.unfolded": ("instructions per P_step, double, the same controller "
                                       "with the full parameter struct (--no-fold-rig)",
                                       "instructions"),
        "step.instructions.previous": ("instructions per P_step, double, the discretisation "
                                       "before the lean defaults, unfolded "
                                       f"({PREVIOUS_DEFAULT.name})", "instructions"),
        "step.instructions.float": ("instructions per P_step, float build, callgrind "
                                    "(host; for reference)", "instructions"),
    }
    simulated = ads_controller()
    y, r, u_sim = recorded_closed_loop(simulated, settings)
    controller = fold_for_export(simulated)  # what smehs-sym codegen exports
    n = min(settings.step_samples, y.shape[0])
    y, r = y[:n], r[:n]
    work = Path(tempfile.mkdtemp(prefix="smehs_bench_c_"))
    try:
        try:
            build = build_c_driver(controller, y, r, work)
        except NotAvailableError as exc:
            for key, (title, unit) in titles.items():
                report.figures.append(not_available(key, title, unit, str(exc)))
            return
        u_py = python_step_loop(controller, y, r)
        e_sim = check_close("Python step loop vs the simulation's commands", u_py,
                            u_sim[:n], 1.0, STEP_MATCH_ATOL)
        e_c = check_close("generated C vs Python step loop", c_commands(build), u_py, 1.0,
                          STEP_MATCH_ATOL)
        report.notes.append(
            f"controller step: replaying the {n} recorded samples (y, r) of the CVODES ADS "
            f"run, the Python loop reproduces the simulated commands to {e_sim:.2g} and "
            f"the generated C (double) the Python loop to {e_c:.2g} (tolerance "
            f"{STEP_MATCH_ATOL:g} on u in [-1, 1])")
        py = time_repeated(lambda: python_step_loop(controller, y, r), settings.step_repeats)
        py_step = Timing(tuple(t / n for t in py.samples))
        c_step = c_ns_per_step(build, max(n, 20000), settings.step_repeats)
        report.figures.append(speedup_figure(
            "step.c_vs_python", titles["step.c_vs_python"][0] + f", {n} recorded samples",
            c_step, py_step, "controller.step (CasADi Function) called from Python per "
            "sample, numpy in/out", None))
        try:
            ipc = callgrind_instructions_per_step(build, min(n, 1000))
            report.figures.append(Figure(
                key="step.instructions.double", title=titles["step.instructions.double"][0],
                unit="instructions", value=ipc, target="<= 2000 instructions",
                met=bool(ipc <= 2000)))
            _PROFILE.update(controller_instructions=ipc)
            for key, variant in FOLDED_VARIANTS:
                folded = variant.controller()
                fb = build_c_driver(folded, y, r, work / key)
                e_f = check_close(f"generated C vs Python step loop ({variant.name})",
                                  c_commands(fb), python_step_loop(folded, y, r), 1.0,
                                  STEP_MATCH_ATOL)
                count = callgrind_instructions_per_step(fb, min(n, 1000))
                report.figures.append(Figure(
                    key=key, title=titles[key][0] + f" (default {ipc:,.0f}; C = CasADi to "
                    f"{e_f:.2g}; {len(folded.parameter_names)} parameters in its struct, "
                    f"the default export's {len(controller.parameter_names)})",
                    unit="instructions", value=count, target="<= 2000 instructions",
                    met=bool(count <= 2000)))
            if ipc > 2000:  # the target is missed: where the instructions go
                try:
                    parts = callgrind_breakdown(build, min(n, 1000))
                    total = sum(parts.values())
                    report.notes.append(
                        "controller step, where the instructions go (callgrind, double, "
                        "per step): " + "; ".join(f"{k} {v:,.0f} ({100 * v / total:.0f} %)"
                                                  for k, v in parts.items()))
                except (OSError, subprocess.SubprocessError, codegen.BuildError) as exc:
                    report.notes.append(f"controller step: no callgrind breakdown: {exc}")
            if "adaptive_evaluations" in _PROFILE and "rhs_instructions" in _PROFILE:
                plant_i = _PROFILE["adaptive_evaluations"] * _PROFILE["rhs_instructions"]
                per_sample = plant_i + ipc
                kernel = _PROFILE.get("adaptive_kernel_per_sample")
                rate = "" if kernel is None else (
                    f"; the horizon call ran them at "
                    f"{per_sample / (kernel * 1e9):.2g} instructions/ns, "
                    f"{kernel * 1e6:.2f} us per sample")
                report.notes.append(
                    f"compiled adaptive RK4 mode, where the time goes: a sample is "
                    f"{_PROFILE['adaptive_evaluations']:.2f} RHS x "
                    f"{_PROFILE['rhs_instructions']:,.0f} = {plant_i:,.0f} (plant) + "
                    f"{ipc:,.0f} (controller step) = {per_sample:,.0f} instructions "
                    f"({100 * ipc / per_sample:.0f} % controller){rate}")
            if not settings.extras:
                return
            if "rhs_instructions" in _PROFILE:
                per_sample = (_PROFILE["rk4_evaluations"] * _PROFILE["rhs_instructions"]
                              + ipc)
                rate = per_sample / (_PROFILE["kernel_per_sample"] * 1e9)
                report.notes.append(
                    f"compiled RK4 mode, where the time goes: a sample is "
                    f"{_PROFILE['rk4_evaluations']:.0f} RHS x "
                    f"{_PROFILE['rhs_instructions']:,.0f} + one controller step "
                    f"{ipc:,.0f} = {per_sample:,.0f} instructions "
                    f"({100 * ipc / per_sample:.0f} % controller); the horizon call ran "
                    f"them at {rate:.2g} instructions/ns. 500x real time leaves 2 us per "
                    f"1 ms sample, about {2e3 * rate:,.0f} instructions at that rate: "
                    f"{per_sample / (2e3 * rate):.0f}x fewer than the model and controller "
                    "need")
            from smehs_sym.paper.experiments import damping_controller

            lean = []
            for td, spool in LEAN_DISCRETISATIONS:
                variant = damping_controller(PAPER_RIG, td_substeps=td, spool_model="rk4",
                                             spool_model_substeps=spool)
                vb = build_c_driver(variant, y, r, work / f"lean_{td}_{spool}")
                lean.append(f"td_substeps = {td}, spool_model_substeps = {spool}: "
                            f"{callgrind_instructions_per_step(vb, min(n, 1000)):,.0f}")
            report.notes.append(
                "controller step, the substeps' share with RK4 spool models (double, "
                f"{codegen.OPTIMISATION}, "
                f"unfolded; the default export, exact spool step, 1 TD substep, folded: "
                f"{ipc:,.0f}; these variants change the controller: their effect on both "
                "experiments is measured by python analysis/lean_step.py): "
                + "; ".join(lean))
            flagged = build_c_driver(controller, y, r, work / "flags",
                                     optimisation=LEAN_FLAGS)
            report.notes.append(
                f"controller step: with {LEAN_FLAGS} (errno not set by libm, so fmax/fmin "
                "and the error paths need no calls; same results) the double step is "
                f"{callgrind_instructions_per_step(flagged, min(n, 1000)):,.0f} "
                f"instructions instead of {ipc:,.0f} with {codegen.OPTIMISATION}")
            theirs = codegen.count_instructions_per_step(build.gen, work / "cg")
            report.notes.append(
                f"controller step: codegen.count_instructions_per_step (the codegen "
                f"module's own driver, fixed input) gives {theirs:,.0f} instructions "
                f"per step; the benchmark's driver over the recorded run {ipc:,.0f}")
            fbuild = build_c_driver(controller, y, r, work, precision="float")
            fipc = callgrind_instructions_per_step(fbuild, min(n, 1000))
            report.figures.append(Figure(
                key="step.instructions.float", title=titles["step.instructions.float"][0],
                unit="instructions", value=fipc))
        except NotAvailableError as exc:
            for key in ("step.instructions.double", "step.instructions.float"):
                report.figures.append(not_available(key, titles[key][0], titles[key][1],
                                                    str(exc)))
    finally:
        shutil.rmtree(work, ignore_errors=True)
