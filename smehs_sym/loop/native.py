"""Native code for the simulator: Functions compiled to cached shared libraries, and
native output kept off the terminal while a horizon runs."""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
import time as _time
from collections.abc import Iterator
from pathlib import Path

import casadi as ca
import numpy as np

from smehs_sym.atomic import replacing_file
from smehs_sym.compiler_flags import SIMULATOR_FLAGS
from smehs_sym.docstrings import fill_from


def cache_directory() -> Path:
    """Where compiled Functions are cached: ``$SMEHS_SYM_CACHE`` or
    ``<tmp>/smehs_sym_cache``.

    Returns
    -------
    pathlib.Path
        The directory (created if missing).
    """
    d = Path(os.environ.get("SMEHS_SYM_CACHE",
                            Path(tempfile.gettempdir()) / "smehs_sym_cache"))
    d.mkdir(parents=True, exist_ok=True)
    return d


def _c_compiler() -> str:
    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None:
        raise RuntimeError("compiled simulation needs a C compiler (gcc or cc) on PATH")
    return compiler


COMPILE_FLAGS: tuple[str, ...] = SIMULATOR_FLAGS
"""Flags of the simulator's compiled Functions: :data:`smehs_sym.compiler_flags.SIMULATOR_FLAGS`
(why each flag, and why not for the exported C, is said there)."""

_DOCS = {"fun_flags": """\
fun : casadi.Function
    The Function to compile.
flags : tuple[str, ...]
    Compiler flags (part of the cache key).""",
         "compile_raises": """\
Raises
------
RuntimeError
    If no C compiler is found or the compilation fails."""}
"""The compilers' shared docstring pieces (:func:`smehs_sym.docstrings.fill_from`)."""
_compile_docs = fill_from(_DOCS)


@_compile_docs
def compile_function(fun: ca.Function, flags: tuple[str, ...] = COMPILE_FLAGS
                     ) -> tuple[ca.Function, float]:
    """Generate C for ``fun``, compile it with gcc into a shared library and load it.

    The library is cached under :func:`cache_directory` by a hash of the C code and the
    flags, so an identical Function is compiled only once. Returns the loaded Function
    (``casadi.external``) and the seconds spent compiling (0 on a cache hit).

    Parameters
    ----------
    {{fun_flags}}

    Returns
    -------
    tuple[casadi.Function, float]
        The loaded Function and the compile time, s.

    {{compile_raises}}
    """
    lib, elapsed = compiled_library(fun, flags)
    return ca.external(fun.name(), str(lib)), elapsed


@_compile_docs
def compiled_library(fun: ca.Function, flags: tuple[str, ...], suffix: str = "",
                     appended: str = "", what: str | None = None) -> tuple[Path, float]:
    """Generate C for ``fun`` (and ``appended`` after it), compile it with gcc into a
    shared library cached by a hash of the code and the flags; not loaded.

    Parameters
    ----------
    {{fun_flags}}
    suffix : str
        Added to the Function's name in the C file's and the library's names.
    appended : str
        C code written after CasADi's (e.g. a loop calling ``fun``); part of the key.
    what : str, optional
        What failed to compile, for the error message (default: the Function's name).

    Returns
    -------
    tuple[pathlib.Path, float]
        The library's path and the compile time, s (0 on a cache hit).

    {{compile_raises}}
    """
    compiler = _c_compiler()
    stem = fun.name() + suffix
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp, f"{stem}.c")
        cg = ca.CodeGenerator(path.name, {"with_header": False})
        cg.add(fun)
        cg.generate(tmp + os.sep)
        code = path.read_text(encoding="utf-8")
        if appended:
            code += appended
            path.write_text(code, encoding="utf-8")
        digest = hashlib.sha256((code + " ".join(flags)).encode()).hexdigest()[:20]
        lib = cache_directory() / f"{stem}_{digest}.so"
        elapsed = 0.0
        if not lib.exists():
            t0 = _time.perf_counter()
            with replacing_file(lib) as out:  # a concurrent reader never sees half a file
                proc = subprocess.run(
                    [compiler, *flags, "-shared", "-fPIC", "-o", str(out), str(path), "-lm"],
                    capture_output=True, text=True, check=False)
                if proc.returncode != 0:
                    raise RuntimeError(f"compiling {what or fun.name()} failed:\n"
                                       f"{proc.stderr[-2000:]}")
            elapsed = _time.perf_counter() - t0
    return lib, elapsed


@contextlib.contextmanager
def _native_output_discarded() -> Iterator[None]:
    """Discard what native code writes to stdout/stderr while a horizon runs.

    When an integrator fails inside a composed MX Function, CasADi dumps the numeric
    inputs of every enclosing Function to the C-level output streams before raising;
    the library must not print, and the error raised here carries time and state.
    """
    saved: list[tuple[int, int]] = []
    try:
        for fd in (1, 2):
            saved.append((fd, os.dup(fd)))
    except OSError:  # no usable descriptors: nothing to protect
        for _, copy in saved:
            os.close(copy)
        yield
        return
    sink = os.open(os.devnull, os.O_WRONLY)
    try:
        for fd, _ in saved:
            os.dup2(sink, fd)
        yield
    finally:
        _flush_native_stdout()
        for fd, copy in saved:
            os.dup2(copy, fd)
            os.close(copy)
        os.close(sink)


def _flush_native_stdout() -> None:
    """fflush(NULL): push C/C++ buffered output to the current file descriptor."""
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):
        pass


def evaluate_dense(fun: ca.Function, args: tuple) -> list[np.ndarray]:
    """``fun(*args)`` with numpy arrays in and out, through a CasADi ``FunctionBuffer``.

    Converting large DM results to numpy element by element costs more than a compiled
    horizon itself (about 30 ms for the §5.3 run's 3000 samples); the buffer lets
    ``fun`` write straight into numpy arrays. Inputs and outputs must be dense (else the
    ordinary call is used). Matrices are column-major, as CasADi stores them; a column
    given for a matrix input is repeated in every column, as the ordinary call does.

    Parameters
    ----------
    fun : ca.Function
        The Function.
    args : tuple
        Its inputs (numbers or arrays of its input sizes).

    Returns
    -------
    list of np.ndarray
        Its outputs, each of the output's (rows, columns).

    Raises
    ------
    RuntimeError
        If the evaluation fails (as the ordinary call would).
    """
    dense = all(fun.sparsity_in(i).is_dense() for i in range(fun.n_in())) and all(
        fun.sparsity_out(i).is_dense() for i in range(fun.n_out()))
    ins = []
    for i, a in enumerate(args):
        flat = np.ascontiguousarray(np.asarray(a, float).ravel(order="F"))
        rows, cols = fun.size_in(i)
        if flat.size == rows and cols > 1:  # a column for every column (a mapped input)
            flat = np.tile(flat, cols)
        ins.append(flat)
    if not dense or any(a.size != fun.numel_in(i) for i, a in enumerate(ins)):
        return [np.array(v) for v in fun(*args)]
    buffer, trigger = fun.buffer()
    outs = [np.empty(fun.numel_out(i)) for i in range(fun.n_out())]
    for i, a in enumerate(ins):
        buffer.set_arg(i, memoryview(a))
    for i, o in enumerate(outs):
        buffer.set_res(i, memoryview(o))
    trigger()
    if buffer.ret() != 0:
        raise RuntimeError(f"evaluating {fun.name()} failed (return code {buffer.ret()})")
    return [o.reshape(fun.size_out(i), order="F") for i, o in enumerate(outs)]
