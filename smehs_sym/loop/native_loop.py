"""The compiled closed-loop horizon as a C loop over the samples.

CasADi's ``mapaccum`` of the sample Function nests maps of ten (for 3 000 samples four
levels deep) and copies every sample's outputs into the enclosing level's results at each
level; the parameter inputs must be repeated for every column. The loop here calls the
sample Function's generated C once per sample with pointers straight into the result
arrays: the states and controller states of sample k are read where sample k − 1 wrote
them, the parameters are bound once, nothing is copied. The sample Function's C is the
same code the ``mapaccum`` horizon calls, so the trajectory is the same.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import casadi as ca
import numpy as np

from smehs_sym.loop.native import COMPILE_FLAGS, compiled_library

_LOOP = """
/* smehs-sym: the horizon as a loop over the samples (no copies) */
#include <stdlib.h>
#ifdef __cplusplus
extern "C"
#endif
CASADI_SYMBOL_EXPORT int smehs_horizon(const casadi_real* x0, const casadi_real* xc0,
    const casadi_real* r, const casadi_real* w_in, const casadi_real* pc,
    const casadi_real* p, casadi_real* x, casadi_real* xc, casadi_real* u,
    casadi_real* diag, casadi_int n) {{
  const casadi_real* arg[{sz_arg}];
  casadi_real* res[{sz_res}];
  casadi_int* iw = (casadi_int*)malloc(sizeof(casadi_int) * {sz_iw});
  casadi_real* w = (casadi_real*)malloc(sizeof(casadi_real) * {sz_w});
  casadi_int k;
  int status = 0;
  if (!iw || !w) status = -1;
  for (k = 0; k < n && !status; ++k) {{
    arg[0] = k ? x + (k - 1) * {nx} : x0;
    arg[1] = k ? xc + (k - 1) * {nxc} : xc0;
    arg[2] = r + k * {nr};
    arg[3] = w_in + k * {nw};
    arg[4] = pc;
    arg[5] = p;
    res[0] = x + k * {nx};
    res[1] = xc + k * {nxc};
    res[2] = u + k * {nu};
    res[3] = diag + k * {nd};
    if ({name}(arg, res, iw, w, 0)) status = (int)(k + 1);
  }}
  free(iw);
  free(w);
  return status;
}}
"""


class NativeHorizon:
    """``evaluate((x0, xc0, R, W, pc, p)) -> [X, XC, U, D]`` over ``n`` samples, the
    sample Function compiled with the loop of this module (see the module docstring).

    Every call allocates its own work arrays, so threads may share the library.

    Parameters
    ----------
    sample : ca.Function
        ``sample(x, xc, r, w, pc, p) -> (x_next, xc_next, u, diag)``, dense, column
        inputs and outputs.
    n : int
        Samples of the horizon.
    library : Path
        The compiled library (:func:`native_horizon`).
    """

    def __init__(self, sample: ca.Function, n: int, library: Path) -> None:
        self.n = int(n)
        self.sizes_in = tuple(sample.size1_in(i) for i in range(6))
        self.sizes_out = tuple(sample.size1_out(i) for i in range(4))
        self.library = Path(library)
        fun = ctypes.CDLL(str(self.library)).smehs_horizon
        dp = ctypes.POINTER(ctypes.c_double)
        fun.argtypes = [dp] * 10 + [ctypes.c_longlong]
        fun.restype = ctypes.c_int
        self._fun = fun
        self.last_inputs: list[np.ndarray] | None = None
        """The flat inputs of the last call (column-major, as the C loop reads them), kept
        for profiling (:mod:`smehs_sym.benchmarks.horizon_profile`)."""

    def name(self) -> str:
        """The loop's name, as a CasADi Function's ``name()`` gives it.

        Returns
        -------
        str
            ``"smehs_horizon"``.
        """
        return "smehs_horizon"

    def evaluate(self, args: tuple, out: list[np.ndarray] | None = None
                 ) -> list[np.ndarray]:
        """Run the horizon.

        Parameters
        ----------
        args : tuple
            ``(x0, xc0, R, W, pc, p)``: the initial states (columns), the references and
            per-sample inputs (rows × n, column k for sample k) and the parameters.
        out : list of np.ndarray, optional
            Four C-contiguous float arrays of shape (n, rows) to write the outputs into
            (row k is sample k's output, the layout of a trajectory), e.g. rows 1..n of
            the states array, so nothing is copied afterwards.

        Returns
        -------
        list of np.ndarray
            ``[X, XC, U, D]``, each (rows, n): column k is sample k's output (views of
            ``out`` transposed, if given).

        Raises
        ------
        RuntimeError
            If the sample Function returns an error at some sample.
        """
        ins = []
        for i, a in enumerate(args):
            rows = self.sizes_in[i]
            cols = self.n if i in (2, 3) else 1
            flat = np.ascontiguousarray(np.asarray(a, float).ravel(order="F"))
            if flat.size == rows and cols > 1:
                flat = np.tile(flat, cols)
            if flat.size != rows * cols:
                raise ValueError(f"smehs_horizon: input {i} has {flat.size} numbers, "
                                 f"expected {rows} x {cols}")
            ins.append(flat)
        self.last_inputs = ins
        if out is None:
            outs = [np.empty(rows * self.n) for rows in self.sizes_out]
        else:
            outs = list(out)
            for i, (o, rows) in enumerate(zip(outs, self.sizes_out)):
                if (o.dtype != np.float64 or not o.flags.c_contiguous
                        or o.shape != (self.n, rows)):
                    raise ValueError(f"smehs_horizon: output {i} must be a C-contiguous "
                                     f"float array of shape ({self.n}, {rows}), got "
                                     f"{o.dtype} {o.shape}")
        dp = ctypes.POINTER(ctypes.c_double)
        code = self._fun(*(a.ctypes.data_as(dp) for a in ins),
                         *(o.ctypes.data_as(dp) for o in outs), self.n)
        if code < 0:
            raise MemoryError("smehs_horizon: no memory for the work arrays")
        if code != 0:
            raise RuntimeError(f"smehs_horizon: the sample Function failed at sample "
                               f"{code - 1}")
        if out is not None:
            return [o.T for o in outs]
        return [o.reshape((rows, self.n), order="F")
                for o, rows in zip(outs, self.sizes_out)]


def native_horizon(sample: ca.Function, n: int,
                   flags: tuple[str, ...] = COMPILE_FLAGS) -> tuple[NativeHorizon, float]:
    """Generate C for ``sample`` with the loop of this module, compile it (cached like
    :func:`~smehs_sym.loop.native.compile_function`, one library for every ``n``) and
    load it.

    Parameters
    ----------
    sample : ca.Function
        The closed-loop sample Function (6 inputs, 4 outputs, dense columns).
    n : int
        Samples of the horizon.
    flags : tuple of str
        gcc flags.

    Returns
    -------
    tuple
        ``(NativeHorizon, seconds spent compiling)`` (0 on a cache hit).
    """
    if sample.n_in() != 6 or sample.n_out() != 4:
        raise ValueError(f"native_horizon: {sample.name()!r} must have 6 inputs and 4 "
                         f"outputs, it has {sample.n_in()} and {sample.n_out()}")
    loop = _LOOP.format(
        name=sample.name(), sz_arg=sample.sz_arg(), sz_res=sample.sz_res(),
        sz_iw=max(sample.sz_iw(), 1), sz_w=max(sample.sz_w(), 1),
        nx=sample.size1_in(0), nxc=sample.size1_in(1), nr=sample.size1_in(2),
        nw=sample.size1_in(3), nu=sample.size1_out(2), nd=sample.size1_out(3))
    lib, elapsed = compiled_library(sample, flags, "_loop", loop,
                                    f"the horizon loop of {sample.name()}")
    return NativeHorizon(sample, n, lib), elapsed
