"""The C compiler flags of the toolkit: one named set per purpose, defined here only.

Three kinds of C are built, with different contracts:

* **The exported controller** (:mod:`smehs_sym.codegen`: the firmware library, the FMU,
  the measured builds): :data:`EXPORT_FLAGS`, strict IEEE 754. Its fault path relies on
  NaN semantics at run time: a NaN or ±Inf measurement is detected by a comparison that
  is false for it (``fabs(x) <= DBL_MAX``, :func:`smehs_sym.controllers.nominal.is_finite`)
  and replaced by the held value, and the last-resort state guard does the same for the
  controller state. ``-ffinite-math-only`` (part of ``-ffast-math``) lets the compiler
  assume that no value is NaN or ±Inf: gcc 12.2 folds ``isnan(x)`` and ``x == x`` to
  constants under it, and ``fmin``/``fmax`` become min/max instructions whose result for
  a NaN depends on the operand order (``python tests/test_compiler_flags.py`` prints a
  probe built with every set); the guard's own comparison survived there, but nothing
  promises it, so no flag that relaxes IEEE 754 may build the export.
  :data:`EXPORT_LEAN_FLAGS` adds the one flag that keeps those semantics and only drops
  ``errno`` (measured, not shipped: the benchmark's "what flags alone give").
* **The simulator's own compiled Functions** (:mod:`smehs_sym.loop.native`: the compiled
  horizons and controller steps of a run): :data:`SIMULATOR_FLAGS`, finite-math flags
  that change no floating-point operation on finite numbers (outputs identical to the
  last bit) and make the simulator faster; a simulated run feeds those libraries no NaN
  (the rig effects inject none) and its states are checked for finiteness in Python.
* **CasADi's jit of the CVODES/IDAS right-hand sides and Jacobians**
  (:func:`smehs_sym.loop.simulate.plant_step_function` and
  :func:`smehs_sym.loop.rig_step.augmented_plant_step` with ``compiled=True``):
  :data:`JIT_FLAGS`, the simulator's set as well: the compiled CVODES and IDAS runs
  are the same to the last bit as with ``-O2`` alone (see there).

The sanitizer builds of the fuzz drivers use :data:`FUZZ_FLAGS`.

The codegen names :data:`smehs_sym.codegen.OPTIMISATION` (the export set as one string
for Makefiles and ``optimisation=`` arguments) and
:data:`smehs_sym.loop.native.COMPILE_FLAGS` are these sets under their old names.
"""

from __future__ import annotations

EXPORT_FLAGS: tuple[str, ...] = ("-O2",)
"""Optimisation of every build of the exported C that is measured or shipped: ``-O2`` and
nothing that relaxes IEEE 754 (no ``-ffast-math``, ``-ffinite-math-only``,
``-fno-signed-zeros``, ``-fno-trapping-math``): the step's fault path detects and
replaces NaN and ±Inf inputs at run time, which a finite-math build may compile away."""

EXPORT_LEAN_FLAGS: tuple[str, ...] = (*EXPORT_FLAGS, "-fno-math-errno")
""":data:`EXPORT_FLAGS` plus ``-fno-math-errno`` (libm need not set ``errno``, so gcc may
inline ``sqrt`` and drop the error paths): NaN semantics are kept, the results are the
same. The controller-step benchmark measures this build next to the shipped one
(:mod:`smehs_sym.benchmarks.controller_step`); a firmware that never reads ``errno`` may
use it."""

SIMULATOR_FLAGS: tuple[str, ...] = ("-O2", "-fno-semantic-interposition", "-fno-math-errno",
                                    "-ffinite-math-only", "-fno-signed-zeros",
                                    "-fno-trapping-math")
"""Flags of the simulator's compiled Functions. In a shared library gcc may not inline
an exported function (another library could interpose it), and CasADi's generated
helpers (``casadi_fmax``, ``casadi_sign``, ``casadi_copy``, …) are exported:
``-fno-semantic-interposition`` lets them be inlined. ``-fno-math-errno``: libm calls
need not set ``errno`` (nothing reads it), so gcc may inline ``sqrt`` and skip the
error paths. ``-ffinite-math-only
-fno-signed-zeros -fno-trapping-math``: gcc may compile ``fmin``/``fmax`` to single
min/max instructions instead of libm calls (they differ only for NaN operands and the
sign of a zero; what that saves per sample: ``smehs-sym bench --only mc_throughput``
prints the horizon's callgrind count). None of these changes a floating-point
operation on finite numbers: the horizons' outputs are identical to the last bit (checked
on the §5.3 run with and without rig effects, both plant forms; ``-march=native`` would
not be: it fuses multiply-adds). A diverging run is still caught: its states are checked
in Python. Not for the exported C (:data:`EXPORT_FLAGS`)."""

JIT_FLAGS: tuple[str, ...] = SIMULATOR_FLAGS
"""Flags of CasADi's ``jit`` of the CVODES/IDAS DAE Functions (right-hand side, Jacobian)
in the compiled CVODES/IDAS modes: the simulator's set, :data:`SIMULATOR_FLAGS` (these
libraries are part of the simulator; SUNDIALS checks its own steps). With it the compiled
CVODES §5.3 run is identical to the last bit to the one built with ``-O2`` alone
(tests/test_compiler_flags.py)."""

FUZZ_FLAGS: tuple[str, ...] = ("-O1",)
"""Optimisation of the sanitizer (ASan + UBSan) builds of the fuzz drivers: ``-O1``
(AddressSanitizer asks for -O1 or higher for a reasonable speed; -O1 keeps the reports'
stack traces close to the source); the fuzz target of ``codegen/Makefile`` spells the
same ``-O1`` for make. These builds check the
exported C for memory and undefined-behaviour errors; they are never shipped."""
