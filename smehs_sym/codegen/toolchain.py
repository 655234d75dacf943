"""Building and measuring the generated C: toolchains and their flags, compile, section
sizes (``size``), referenced symbols (``nm``), stack use (``-fstack-usage``) and
instructions per step (``valgrind --tool=callgrind``)."""

from __future__ import annotations

import inspect
import re
import shutil
import struct
import subprocess
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from smehs_sym.codegen.spec import GeneratedCode, WorkSizes, render_template, validate_precision
from smehs_sym.compiler_flags import EXPORT_FLAGS
from smehs_sym.docstrings import fill_from

HOST_WARNING_FLAGS: tuple[str, ...] = (
    "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-Wconversion",
)
"""The flags every generated file must compile with, warnings as errors."""

OPTIMISATION = " ".join(EXPORT_FLAGS)
"""Every measured or shipped build's :data:`smehs_sym.compiler_flags.EXPORT_FLAGS`, one string."""

CORTEX_M4F_FLAGS: tuple[str, ...] = (
    "-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16",
)
"""Target flags of the Cortex-M4F (MPS2-AN386) build."""

SANITIZE_FLAGS: tuple[str, ...] = (
    "-fsanitize=address,undefined,float-divide-by-zero,float-cast-overflow",
    "-fno-sanitize-recover=all", "-fno-omit-frame-pointer", "-g",
)
"""ASan + UBSan as the fuzz drivers are built with (the same as ``SANITIZE`` in
codegen/Makefile)."""

FORBIDDEN_SYMBOLS: tuple[str, ...] = (
    "malloc", "calloc", "realloc", "free", "printf", "fprintf", "sprintf", "puts",
)
"""Library functions the controller object must not reference (no heap, no stdio)."""


def parse_replay_output(text: str, precision: str, width: int
                        ) -> tuple[np.ndarray, np.ndarray]:
    """Status codes and (u, diag) rows from the hex output of ``replay_target.c``.

    Parameters
    ----------
    text : str
        The driver's output: a ``begin`` line, one line per sample (an 8-digit hex status,
        then ``width`` IEEE-754 values in hex), an ``end`` line.
    precision : str
        ``"double"`` (16 hex digits a value) or ``"float"`` (8).
    width : int
        Values per line: the two commands and the diagnostics.

    Returns
    -------
    status : np.ndarray
        (N,) int status of every sample.
    values : np.ndarray
        (N, width) floats decoded exactly from their IEEE-754 bits (commands normalised;
        diagnostics in their own units).

    Raises
    ------
    BuildError
        If the markers are missing or a line is malformed.
    """
    precision = validate_precision(precision)
    digits, fmt = (8, ">f") if precision == "float" else (16, ">d")
    body = text.split("begin\n", 1)
    if len(body) != 2 or "end\n" not in body[1]:
        raise BuildError(f"replay output has no begin/end markers:\n{text[-2000:]}")
    status, rows = [], []
    for line in body[1].split("end\n", 1)[0].splitlines():
        words = line.split()
        if len(words) != width + 1 or len(words[0]) != 8 or any(
                len(w) != digits for w in words[1:]):
            raise BuildError(f"malformed replay line {line!r}")
        status.append(struct.unpack(">i", bytes.fromhex(words[0]))[0])
        rows.append([struct.unpack(fmt, bytes.fromhex(w))[0] for w in words[1:]])
    return np.array(status, dtype=int), np.array(rows, dtype=float).reshape(-1, width)


@dataclass(frozen=True)
class Toolchain:
    """A C compiler with its binutils and target flags.

    Attributes
    ----------
    name : str
        Its name in reports (``host``, ``cortex-m4f``).
    cc : str
        The C compiler's command.
    size : str
        Its ``size`` command.
    nm : str
        Its ``nm`` command.
    flags : tuple of str
        Target flags given to every compile (default none).
    """

    name: str
    cc: str
    size: str
    nm: str
    flags: tuple[str, ...] = ()

    def available(self) -> bool:
        """Whether the compiler, ``size`` and ``nm`` are on PATH.

        Returns
        -------
        bool
            True if all three are found.
        """
        return all(shutil.which(t) for t in (self.cc, self.size, self.nm))


HOST = Toolchain("host", "gcc", "size", "nm")

CORTEX_M4F = Toolchain("cortex-m4f", "arm-none-eabi-gcc", "arm-none-eabi-size",
                       "arm-none-eabi-nm", CORTEX_M4F_FLAGS)


class BuildError(RuntimeError):
    """A compile, link or tool run failed (the message holds its output)."""


def run_tool(cmd: Sequence[str], *, timeout: float = 120.0, cwd: Path | None = None,
             input_text: str | None = None) -> str:
    """Run ``cmd``; return stdout, raise :class:`BuildError` with the output on failure.

    Parameters
    ----------
    cmd : sequence of str
        The program and its arguments.
    timeout : float
        Longest the run may take, s (default 120).
    cwd : pathlib.Path, optional
        The working folder (default the current one).
    input_text : str, optional
        Text fed to its standard input.

    Returns
    -------
    str
        Its standard output.

    Raises
    ------
    BuildError
        If it cannot be started, times out or exits non-zero (the tail of its output is
        quoted).
    """
    try:
        done = subprocess.run(list(cmd), capture_output=True, text=True, timeout=timeout,
                              cwd=cwd, input=input_text, check=False)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise BuildError(f"{' '.join(cmd)}: {exc}") from exc
    if done.returncode != 0:
        raise BuildError(f"{' '.join(cmd)} exited with {done.returncode}:\n"
                         f"{done.stdout[-4000:]}\n{done.stderr[-4000:]}")
    return done.stdout


def _created(folder: str | Path) -> Path:
    """``folder`` as a Path, created (with its parents) if missing."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    return folder


_GEN_DOC = {"gen": """\
Parameters
----------
gen : GeneratedCode
    The generated folder."""}
"""The first parameter of the functions that build a generated folder
(:mod:`smehs_sym.docstrings`)."""


@fill_from(_GEN_DOC)
def compile_objects(gen: GeneratedCode, build_dir: str | Path, toolchain: Toolchain = HOST,
                    *, sources: Sequence[str] | None = None,
                    extra_flags: Sequence[str] = (OPTIMISATION,)) -> tuple[Path, ...]:
    """Compile generated sources (default: the controller library) to objects.

    Always with :data:`HOST_WARNING_FLAGS` (warnings are errors) and
    ``-fstack-usage``; objects and ``.su`` files go to ``build_dir``.

    {{gen}}
    build_dir : str or pathlib.Path
        Where the objects go (created if missing).
    toolchain : Toolchain
        The compiler and its target flags (default :data:`HOST`).
    sources : sequence of str, optional
        The files to compile, relative to the generated folder (default
        ``gen.controller_sources``).
    extra_flags : sequence of str
        More flags (default the optimisation :data:`OPTIMISATION`).

    Returns
    -------
    tuple of pathlib.Path
        The object files, one per source.

    Raises
    ------
    BuildError
        If a compile fails.
    """
    build_dir = _created(build_dir)
    objects = []
    for src in sources if sources is not None else gen.controller_sources:
        obj = build_dir / (Path(src).stem + ".o")
        run_tool([toolchain.cc, *HOST_WARNING_FLAGS, *toolchain.flags, *extra_flags,
                  "-fstack-usage", "-I", str(gen.directory), "-c", str(gen.path(src)),
                  "-o", str(obj)])
        objects.append(obj)
    return tuple(objects)


@fill_from(_GEN_DOC)
def build_shared_library(gen: GeneratedCode, path: str | Path, *,
                         sources: Sequence[str] | None = None,
                         extra_flags: Sequence[str] = (OPTIMISATION,)) -> Path:
    """Host shared library of generated sources (default: controller and plant).

    {{gen}}
    path : str or pathlib.Path
        The library to write (its folder is created if missing).
    sources : sequence of str, optional
        The files to build, relative to the generated folder (default the controller's
        and the plant's sources).
    extra_flags : sequence of str
        More flags (default the optimisation :data:`OPTIMISATION`).

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    BuildError
        If the build fails.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    srcs = list(sources) if sources is not None else [
        *gen.controller_sources, *gen.plant_sources]
    run_tool([HOST.cc, *HOST_WARNING_FLAGS, *extra_flags, "-fPIC", "-shared",
              "-I", str(gen.directory), *[str(gen.path(s)) for s in srcs],
              "-o", str(path), "-lm"])
    return path


@dataclass(frozen=True)
class SectionSizes:
    """``size`` of a set of objects, bytes.

    Attributes
    ----------
    text : int
        Code and read-only data, bytes.
    data : int
        Initialised data, bytes.
    bss : int
        Zero-initialised data, bytes.
    """

    text: int
    data: int
    bss: int


def _objects_doc(tool: str) -> str:
    """The ``Parameters`` of a function that runs ``tool`` on object files."""
    return inspect.cleandoc(f"""
    Parameters
    ----------
    objects : sequence of pathlib.Path
        Object files.
    toolchain : Toolchain
        Whose ``{tool}`` to run (default :data:`HOST`).
    """)


@fill_from({"objects": _objects_doc("size")})
def section_sizes(objects: Sequence[Path], toolchain: Toolchain = HOST) -> SectionSizes:
    """Sum of the ``.text``, ``.data`` and ``.bss`` of ``objects`` (``size -t``).

    {{objects}}

    Returns
    -------
    SectionSizes
        The totals, bytes.

    Raises
    ------
    BuildError
        If ``size`` fails.
    """
    out = run_tool([toolchain.size, "-t", *map(str, objects)])
    total = out.strip().splitlines()[-1].split()
    return SectionSizes(int(total[0]), int(total[1]), int(total[2]))


@fill_from({"objects": _objects_doc("nm")})
def undefined_symbols(objects: Sequence[Path], toolchain: Toolchain = HOST) -> tuple[str, ...]:
    """Symbols the objects reference but do not define (``nm -u``).

    {{objects}}

    Returns
    -------
    tuple of str
        The symbol names (version suffixes removed), sorted.

    Raises
    ------
    BuildError
        If ``nm`` fails.
    """
    out = run_tool([toolchain.nm, "-u", *map(str, objects)])
    names = set()
    for line in out.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[-2] in ("U", "w"):
            names.add(parts[-1].split("@")[0])
    return tuple(sorted(names))


@fill_from({"objects": _objects_doc("nm")})
def forbidden_references(objects: Sequence[Path], toolchain: Toolchain = HOST
                         ) -> tuple[str, ...]:
    """Which of :data:`FORBIDDEN_SYMBOLS` the objects reference (should be none).

    {{objects}}

    Returns
    -------
    tuple of str
        The forbidden symbols referenced, in :data:`FORBIDDEN_SYMBOLS` order.
    """
    undefined = set(undefined_symbols(objects, toolchain))
    return tuple(s for s in FORBIDDEN_SYMBOLS if s in undefined)


def stack_usage(objects: Sequence[Path]) -> dict[str, int]:
    """Static stack frame per function from the ``.su`` files next to ``objects``.

    Parameters
    ----------
    objects : sequence of pathlib.Path
        Object files compiled with ``-fstack-usage``.

    Returns
    -------
    dict[str, int]
        Function name -> its stack frame, bytes.

    Raises
    ------
    BuildError
        If a frame is dynamic or unbounded (no static estimate possible).
    """
    frames: dict[str, int] = {}
    for obj in objects:
        su = obj.with_suffix(".su")
        for line in su.read_text(encoding="utf-8").splitlines():
            location, size, kind = line.rsplit("\t", 2)
            if "dynamic" in kind and "bounded" not in kind:
                raise BuildError(f"{location}: unbounded dynamic stack use")
            frames[location.rsplit(":", 1)[-1]] = int(size)
    return frames


@dataclass(frozen=True)
class TargetReport:
    """Sizes of the controller library for one toolchain.

    Attributes
    ----------
    toolchain : str
        The toolchain's name.
    precision : str
        The scalar type of the build (``double`` or ``float``).
    sections : SectionSizes
        Its ``.text``, ``.data`` and ``.bss``, bytes.
    stack_bound : int
        The sum of the static frames of every function, bytes (an upper bound of any
        call chain).
    forbidden : tuple of str
        The heap and stdio functions it references (should be none).
    """

    toolchain: str
    precision: str
    sections: SectionSizes
    stack_bound: int
    forbidden: tuple[str, ...]


@dataclass(frozen=True)
class SizeReport:
    """The size report of a generated controller.

    Attributes
    ----------
    work_entries : WorkSizes
        The work-array lengths, entries.
    work_bytes : int
        The work arrays on the host, bytes.
    state_bytes_host : int
        ``sizeof(P_state_t)`` on the host, bytes.
    targets : tuple of TargetReport
        One per toolchain measured (host, and Cortex-M4F if installed).
    """

    work_entries: WorkSizes
    work_bytes: int
    state_bytes_host: int
    targets: tuple[TargetReport, ...] = field(default_factory=tuple)


@fill_from(_GEN_DOC)
def measure_target(gen: GeneratedCode, build_dir: str | Path,
                   toolchain: Toolchain) -> TargetReport:
    """Compile the controller library with ``toolchain`` (-O2) and measure it.

    ``stack_bound`` is the sum of the static frames of every function in the library:
    an upper bound of any call chain (no recursion, no function pointers).

    {{gen}}
    build_dir : str or pathlib.Path
        Where the objects go.
    toolchain : Toolchain
        The compiler and binutils to use.

    Returns
    -------
    TargetReport
        Section sizes and stack bound (bytes) and forbidden references.

    Raises
    ------
    BuildError
        If a compile or tool run fails, or a stack frame is unbounded.
    """
    objects = compile_objects(gen, build_dir, toolchain)
    frames = stack_usage(objects)
    return TargetReport(toolchain.name, gen.precision, section_sizes(objects, toolchain),
                        sum(frames.values()), forbidden_references(objects, toolchain))


@fill_from(_GEN_DOC)
def host_struct_sizes(gen: GeneratedCode, build_dir: str | Path) -> dict[str, int]:
    """``P_work_sizes()`` of the generated code, compiled and run on the host.

    {{gen}}
    build_dir : str or pathlib.Path
        Where the driver is written and built (created if missing).

    Returns
    -------
    dict[str, int]
        ``sz_arg``, ``sz_res``, ``sz_iw``, ``sz_w`` (entries) and ``work_bytes``,
        ``state_bytes``, ``params_bytes`` (bytes).

    Raises
    ------
    BuildError
        If the build or the run fails.
    """
    build_dir = _created(build_dir)
    P = gen.prefix
    src = build_dir / "sizes_main.c"
    src.write_text(render_template("sizes_main.c.in", P=P), encoding="utf-8")
    exe = build_dir / "sizes_main"
    run_tool([HOST.cc, *HOST_WARNING_FLAGS, "-I", str(gen.directory), str(src),
              *[str(gen.path(s)) for s in gen.controller_sources], "-o", str(exe), "-lm"])
    values = [int(v) for v in run_tool([str(exe)]).split()]
    keys = ("sz_arg", "sz_res", "sz_iw", "sz_w", "work_bytes", "state_bytes", "params_bytes")
    return dict(zip(keys, values))


CALLGRIND_TIMEOUT = 600.0
"""Longest a callgrind run may take, s."""


def run_callgrind(argv: Sequence[str], out_file: str | Path, *,
                  timeout: float = CALLGRIND_TIMEOUT) -> int:
    """Run ``argv`` under ``valgrind --tool=callgrind`` (output to ``out_file``).

    Parameters
    ----------
    argv : sequence of str
        The program and its arguments.
    out_file : str or pathlib.Path
        Callgrind's output file.
    timeout : float
        Longest the run may take, s (default :data:`CALLGRIND_TIMEOUT`).

    Returns
    -------
    int
        The total instructions it executed.

    Raises
    ------
    BuildError
        If valgrind fails or reports no count.
    """
    try:
        done = subprocess.run(
            ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out_file}", *argv],
            capture_output=True, text=True, timeout=timeout, check=False)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise BuildError(f"callgrind of {' '.join(argv)}: {exc}") from exc
    match = re.search(r"Collected : (\d+)", done.stderr)
    if done.returncode != 0 or match is None:
        raise BuildError(f"callgrind of {' '.join(argv)} failed: {done.stderr[-2000:]}")
    return int(match.group(1))


def instructions_per_call(command: Callable[[int], Sequence[str]], n: int,
                          work_dir: str | Path) -> float:
    """Instructions per call of what ``command(k)`` runs k times, by callgrind.

    Runs ``command(n)`` and ``command(2n)`` and divides the difference of the totals by
    ``n``, which removes start-up and initialisation.

    Parameters
    ----------
    command : callable
        ``command(k) -> argv`` of a run that makes k calls.
    n : int
        Calls of the shorter run.
    work_dir : str or pathlib.Path
        Where callgrind's files go (created if missing).

    Returns
    -------
    float
        Instructions per call.

    Raises
    ------
    BuildError
        If a callgrind run fails.
    """
    work_dir = Path(work_dir)
    work_dir.mkdir(parents=True, exist_ok=True)
    totals = [run_callgrind(command(m), work_dir / f"callgrind.{m}.out") for m in (n, 2 * n)]
    return (totals[1] - totals[0]) / n


@fill_from(_GEN_DOC)
def count_instructions_per_step(gen: GeneratedCode, build_dir: str | Path, *,
                                n_steps: int = 2000, optimisation: str = OPTIMISATION
                                ) -> float:
    """Instructions per ``P_step`` call of the timing driver ``codegen/host/bench.c``.

    On a fixed input (:func:`instructions_per_call`).

    {{gen}}
    build_dir : str or pathlib.Path
        Where the driver is built and callgrind's files go.
    n_steps : int
        Calls of the shorter run (default 2000).
    optimisation : str
        The optimisation flag of the build (default :data:`OPTIMISATION`).

    Returns
    -------
    float
        Instructions per step.

    Raises
    ------
    BuildError
        If the build or a callgrind run fails.
    """
    exe = build_bench_driver(gen, build_dir, optimisation=optimisation)
    return instructions_per_call(lambda n: [str(exe), str(n)], n_steps, build_dir)


CODEGEN_DIR = Path(__file__).resolve().parents[2] / "codegen"
"""The repository's ``codegen/`` folder (Makefile, C drivers, target example): the C
harnesses stay in the checkout, next to the package."""


@fill_from(_GEN_DOC)
def build_bench_driver(gen: GeneratedCode, build_dir: str | Path, *,
                       optimisation: str = OPTIMISATION) -> Path:
    """Compile ``codegen/host/bench.c`` against the generated controller (host).

    {{gen}}
    build_dir : str or pathlib.Path
        Where the executable goes (created if missing).
    optimisation : str
        The optimisation flag (default :data:`OPTIMISATION`).

    Returns
    -------
    pathlib.Path
        The executable, ``<prefix>_bench``.

    Raises
    ------
    BuildError
        If the build fails.
    """
    build_dir = _created(build_dir)
    exe = build_dir / f"{gen.prefix}_bench"
    run_tool([HOST.cc, *HOST_WARNING_FLAGS, optimisation, "-I", str(gen.directory),
              str(CODEGEN_DIR / "host" / "bench.c"),
              *[str(gen.path(s)) for s in gen.controller_sources], "-o", str(exe), "-lm"])
    return exe


@fill_from(_GEN_DOC)
def size_report(gen: GeneratedCode, build_dir: str | Path,
                float_gen: GeneratedCode | None = None) -> SizeReport:
    """Measure ``gen`` on the host, and its float version on the Cortex-M4F if available.

    ``float_gen`` is the float build of the same controller (``gen`` itself when it is
    float). Toolchains that are not installed are left out of ``targets``.

    {{gen}}
    build_dir : str or pathlib.Path
        Where the builds go (one subfolder per measurement).
    float_gen : GeneratedCode, optional
        The float build, for the Cortex-M4F.

    Returns
    -------
    SizeReport
        Work arrays, state size and per-toolchain sizes, bytes.

    Raises
    ------
    BuildError
        If a build or tool run fails.
    """
    build_dir = Path(build_dir)
    sizes = host_struct_sizes(gen, build_dir / "sizes")
    targets = [measure_target(gen, build_dir / "host", HOST)]
    arm_gen = gen if gen.precision == "float" else float_gen
    if arm_gen is not None and CORTEX_M4F.available():
        targets.append(measure_target(arm_gen, build_dir / "cortex-m4f", CORTEX_M4F))
    return SizeReport(work_entries=gen.work, work_bytes=sizes["work_bytes"],
                      state_bytes_host=sizes["state_bytes"], targets=tuple(targets))


def format_size_report(gen: GeneratedCode, report: SizeReport) -> str:
    """The size report as text (for ``codegen/generate.py``).

    Parameters
    ----------
    gen : GeneratedCode
        The generated folder the report is of.
    report : SizeReport
        Its measurements.

    Returns
    -------
    str
        Lines of text, sizes in bytes.
    """
    w = report.work_entries
    lines = [
        f"generated {gen.controller_name} controller '{gen.prefix}' ({gen.precision}) "
        f"in {gen.directory}",
        f"  sample time {gen.sample_time:g} s; {gen.n_parameters} parameters, "
        f"{gen.n_states} states, {gen.n_references} references, {gen.n_diagnostics} "
        "diagnostics",
        f"  work arrays: sz_arg {w.sz_arg}, sz_res {w.sz_res}, sz_iw {w.sz_iw}, "
        f"sz_w {w.sz_w} = {report.work_bytes} bytes (host); "
        f"{gen.prefix}_state_t {report.state_bytes_host} bytes (host)",
    ]
    for t in report.targets:
        s = t.sections
        lines.append(
            f"  {t.toolchain:<11} ({t.precision}): .text {s.text} .data {s.data} "
            f".bss {s.bss} bytes; stack <= {t.stack_bound} bytes (sum of all frames)")
        lines.append(
            f"  {t.toolchain:<11} heap/stdio references (malloc, calloc, free, printf, ...): "
            + (", ".join(t.forbidden) if t.forbidden else "none"))
    return "\n".join(lines)
