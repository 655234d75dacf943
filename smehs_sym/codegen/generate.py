"""C code for firmware: the simulated controller, exported by CasADi's CodeGenerator.

:func:`generate_c` writes, for one :class:`~smehs_sym.controllers.base.DiscreteController`
and a C prefix ``P``, a self-contained folder of C99 sources:

* ``P_ctrl.c/.h``   CasADi output of the controller's ``step`` and ``init`` Functions
  (exactly the Functions the simulator runs), as ``P_ctrl_step`` and ``P_ctrl_init``;
* ``P_plant.c/.h``  CasADi output of the plant RHS ``P_plant_ode(x, u, p)`` and of the
  simulator's fixed-step RK4 plant step over one sample ``P_plant_step(x, u, p)``
  (software-in-the-loop only, not part of the firmware library);
* ``P.h``, ``P.c``  a small C API (templates ``templates/api.h.in``, ``api.c.in``):
  parameter struct with named fields,
  state struct with static work arrays, ``P_init``, ``P_reset``, ``P_set_params``,
  ``P_step``, ``P_work_sizes``; the header documents units, sample time and limits;
* ``P_real.h``      the scalar type; ``<math.h>``, in the float build with its functions
  mapped to the single-precision versions (``sqrt`` → ``sqrtf``, ...); ``fmin``/``fmax``
  as a comparison macro with C99's NaN rule (no libm call);
* ``manifest.json``, ``codegen.mk``, ``codegen.cmake`` for the build files in ``codegen/``.

The folder is written into a temporary sibling and renamed into place only when every
file was written (:func:`smehs_sym.atomic.replacing_folder`), so a failure leaves
nothing partial.

Two thin, checked edits are made to CasADi's text (:func:`_post_process`): ``(void)``
casts of unused arguments of the generated entry points (``-Wextra``) and, for the float
build, an ``f`` suffix on floating literals (``-Wconversion``), where the largest
finite double (the controllers' finiteness test ``|v| <= DBL_MAX``) becomes the largest
finite float; any other constant beyond the float range is an error. A third one, in
the controller step's body only (:func:`require_inputs`), tests the input pointers once
at its start instead of at every read (a NULL input is then an error, not zeros).

The C that is not CasADi's is written from the template files in ``templates/``
(package data); :mod:`smehs_sym.codegen.toolchain` builds and measures the result.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Callable, Sequence
from pathlib import Path

import casadi as ca
import numpy as np

from smehs_sym.atomic import replacing_folder
from smehs_sym.codegen.spec import (
    CONTROLLER_ONLY_DOC,
    FAULT_DIAGNOSTIC,
    SAFE_COMMAND,
    CodegenError,
    GeneratedCode,
    InputSequence,
    WorkSizes,
    _c_names,
    _check_controller,
    c_name,
    render_template,
    validate_precision,
    validate_prefix,
)
from smehs_sym.codegen.toolchain import CORTEX_M4F_FLAGS, HOST_WARNING_FLAGS, OPTIMISATION
from smehs_sym.controllers.base import DiscreteController
from smehs_sym.docstrings import fill_from
from smehs_sym.loop.plant_step import DEFAULT_SUBSTEPS, rk4_step_function
from smehs_sym.plant.model import OUTPUTS, plant
from smehs_sym.plant.params import PAPER_RIG, RigParameters

_FLT_MAX = 3.4028234663852886e38
_DBL_MAX = 1.7976931348623157e308


def _renamed(function: ca.Function, name: str) -> ca.Function:
    """``function`` under another name, same expression graph (SX) or a call (MX)."""
    sym = ca.SX.sym if function.is_a("SXFunction") else ca.MX.sym
    args = [sym(function.name_in(i), function.sparsity_in(i))
            for i in range(function.n_in())]
    return ca.Function(name, args, function.call(args),
                       list(function.name_in()), list(function.name_out()))


# --- Text generation ---------------------------------------------------------------------

_FLOAT_LITERAL = re.compile(
    r"(?<![A-Za-z0-9_.])((?:\d+\.\d*|\.\d+)(?:[eE][+-]?\d+)?|\d+[eE][+-]?\d+)(?![A-Za-z0-9_.])"
)
_ENTRY_POINT = re.compile(
    r"^(?:static )?int \w+\(const casadi_real\*\* arg, casadi_real\*\* res, "
    r"casadi_int\* iw, casadi_real\* w, int mem\) ?\{$"
)
_MEM_ONLY = re.compile(r"^void \w+_release\(int mem\) ?\{$")


def _float_suffixed(line: str) -> str:
    def repl(match: re.Match[str]) -> str:
        value = float(match.group(1))
        if value == _DBL_MAX:  # "largest finite" (finiteness tests) → FLT_MAX
            return "3.40282347e+38f"
        if math.isfinite(value) and abs(value) > _FLT_MAX:
            raise CodegenError(
                f"constant {match.group(1)} in the generated code exceeds the float range"
            )
        return match.group(1) + "f"

    return _FLOAT_LITERAL.sub(repl, line)


def _post_process(text: str, precision: str) -> str:
    """The two checked edits of CasADi's output (see the module docstring)."""
    out: list[str] = []
    in_comment = False
    for line in text.splitlines():
        stripped = line.lstrip()
        code = not (in_comment or stripped.startswith(("/*", "*", "#", "//")))
        if stripped.startswith("/*") and "*/" not in stripped:
            in_comment = True
        elif in_comment and "*/" in stripped:
            in_comment = False
        if code and precision == "float" and '"' not in line:
            line = _float_suffixed(line)
        out.append(line)
        if _ENTRY_POINT.match(stripped):
            out.append("  (void)arg; (void)res; (void)iw; (void)w; (void)mem;")
        elif _MEM_ONLY.match(stripped):
            out.append("  (void)mem;")
    return "\n".join(out) + "\n"


def _body_of(text: str, name: str) -> str:
    """The static function (``casadi_fN``) the generated entry point ``name`` calls."""
    match = re.search(rf"^int {re.escape(name)}\(const casadi_real\*\* arg,[^\n]*\n"
                      r"(?:  \(void\)[^\n]*\n)?  return (casadi_f\d+)\(arg, res, iw, w, mem\);$",
                      text, re.MULTILINE)
    if match is None:
        raise CodegenError(f"the generated {name} is not a call of a casadi_f body")
    return match.group(1)


def require_inputs(text: str, name: str, n_in: int) -> str:
    """``text`` with the body of the generated entry point ``name`` refusing NULL inputs.

    CasADi's code reads every input as ``arg[i]? arg[i][k] : 0`` (a NULL input is zeros),
    one test and branch per read. With ``if (!arg[0] || ...) return 1;`` first in the
    body, the compiler knows the pointers are set and drops every later test (the stores
    of the body are to ``casadi_real``, which cannot change the ``arg`` pointers). The
    arithmetic is untouched; a NULL input becomes an evaluation error (return 1, which
    ``P_step`` answers with its fallback) instead of zeros. ``P_step`` always passes
    all inputs.

    Parameters
    ----------
    text : str
        A post-processed CasADi source (:func:`_post_process`).
    name : str
        The entry point, e.g. ``P_ctrl_step``.
    n_in : int
        Its number of inputs.

    Returns
    -------
    str
        The source with the test inserted after the body's ``(void)`` line.

    Raises
    ------
    CodegenError
        If the entry point or its body is not found in the expected form.
    """
    body = _body_of(text, name)
    head = re.compile(rf"^static int {body}\(const casadi_real\*\* arg,[^\n]*\{{\n"
                      r"  \(void\)[^\n]*\n", re.MULTILINE)
    match = head.search(text)
    if match is None or n_in < 1:
        raise CodegenError(f"the body {body} of the generated {name} is not in the "
                           "expected form")
    test = " || ".join(f"!arg[{i}]" for i in range(n_in))
    line = f"  if ({test}) return 1; /* every input is needed (smehs_sym: require_inputs) */\n"
    return text[:match.end()] + line + text[match.end():]


def casadi_source(functions: Sequence[ca.Function], basename: str, precision: str,
                   real_header: str, folder: Path, required: Sequence[str] = ()) -> None:
    """Write ``basename.c``/``.h`` with CasADi's CodeGenerator, then post-process.

    The generated files include ``real_header`` first (:func:`real_header_text`); the
    result compiles with :data:`~smehs_sym.codegen.toolchain.HOST_WARNING_FLAGS`.

    Parameters
    ----------
    functions : sequence of casadi.Function
        The Functions to generate, in order.
    basename : str
        Name of the two files, without suffix.
    precision : {"double", "float"}
        The scalar type ``casadi_real``.
    real_header : str
        File name of the scalar-type header to include first (e.g. ``P_real.h``).
    folder : pathlib.Path
        Where the files are written.
    required : sequence of str
        Names of the Functions whose inputs must all be given (:func:`require_inputs`).
    """
    cg = ca.CodeGenerator(f"{basename}.c", {
        "casadi_real": precision, "with_header": True, "with_export": False,
        "include_math": False, "static_aux": True, "verbose": False,
    })
    cg.add_include(real_header, True, "")
    for function in functions:
        cg.add(function)
    cg.generate(str(folder) + os.sep)
    for suffix in (".c", ".h"):
        path = folder / f"{basename}{suffix}"
        text = _post_process(path.read_text(encoding="utf-8"), precision)
        if suffix == ".c":
            for function in functions:
                if function.name() in required:
                    text = require_inputs(text, function.name(), function.n_in())
        path.write_text(text, encoding="utf-8")


def _real_literal(value: float) -> str:
    return f"P_REAL({float(value)!r})"


def parameter_units(controller: DiscreteController) -> tuple[str, ...]:
    """Unit of every entry of ``pc``: the controller's own
    (``DiscreteController.parameter_units``), else the rig's for entries named as a rig
    parameter and ``""`` (not known) for the others.

    Parameters
    ----------
    controller : DiscreteController
        The controller (its parameter names and units).

    Returns
    -------
    tuple[str, ...]
        SI unit of each ``pc`` entry, ``""`` where not known.
    """
    if controller.parameter_units:
        return tuple(controller.parameter_units)
    rig = RigParameters.field_names()
    return tuple(RigParameters.unit(n) if n in rig else "" for n in controller.parameter_names)


_ASCII = str.maketrans({"β": "beta", "ω": "omega", "ξ": "xi", "α": "alpha", "η": "eta",
                        "Δ": "d", "∂": "d", "³": "^3", "²": "^2", "·": "*", "−": "-",
                        "μ": "u", "≥": ">=", "≤": "<=", "×": "x", "…": "..."})


def _comment(text: str) -> str:
    """``text`` safe inside a C comment, in ASCII (every compiler's source set)."""
    text = text.replace("*/", "* /").translate(_ASCII)
    return text.encode("ascii", "replace").decode("ascii")


@fill_from({"controller_only": CONTROLLER_ONLY_DOC})
def parameter_docs(controller: DiscreteController) -> tuple[str, ...]:
    """What every entry of ``pc`` is: the controller's own
    (``DiscreteController.parameter_docs``, from the gains' and the rig's metadata),
    else the rig's meaning for entries named as a rig parameter and the name otherwise.

    {{controller_only}}
    tuple of str
        One text per entry of ``pc``.
    """
    if controller.parameter_docs:
        return tuple(d or n for d, n in zip(controller.parameter_docs,
                                            controller.parameter_names))
    rig = RigParameters.field_names()
    return tuple(RigParameters.meaning(n) if n in rig else n
                 for n in controller.parameter_names)


@fill_from({"controller_only": CONTROLLER_ONLY_DOC})
def unused_parameters(controller: DiscreteController) -> frozenset[str]:
    """Entries of ``pc`` that neither the step nor the init Function depends on (gains of
    another controller structure, e.g. k4, k5 of the "paper" BSTDNDO in the "exact" one).

    {{controller_only}}
    frozenset of str
        Their names; the C header marks them, as setting them changes nothing.
    """
    step, init = controller.step, controller.init
    sym = ca.SX.sym if step.is_a("SXFunction") else ca.MX.sym
    args = [sym(step.name_in(i), step.sparsity_in(i)) for i in range(step.n_in())]
    pc = args[step.index_in("pc")]
    init_args = [args[step.index_in("y")], args[step.index_in("r")], pc]
    outs = [*step.call(args), *init.call(init_args)]
    every = ca.vertcat(*[ca.vec(o) for o in outs])
    return frozenset(n for k, n in enumerate(controller.parameter_names)
                     if not ca.depends_on(every, pc[k]))


def _header_text(gen: dict, controller: DiscreteController) -> str:
    """``P.h``: the firmware API (template ``api.h.in``)."""
    P = gen["prefix"]
    U = P.upper()
    real = gen["precision"]
    indices = [f"#define {U}_Y_{c_name(n).upper()} {k} /* {unit} */"
               for k, (n, unit) in enumerate(zip(OUTPUTS.names, OUTPUTS.units))]
    indices += [f"#define {U}_U_U1 0", f"#define {U}_U_U2 1"]
    indices += [f"#define {U}_R_{n.upper()} {k}" for k, n in enumerate(gen["reference_fields"])]
    indices += [f"#define {U}_DIAG_{n.upper()} {k}"
                for k, n in enumerate(gen["diagnostic_fields"])]
    fields = []
    unused = unused_parameters(controller)
    for n, original, unit, doc in zip(gen["parameter_fields"], controller.parameter_names,
                                      parameter_units(controller), parameter_docs(controller)):
        note = " (not used by this controller: no effect)" if original in unused else ""
        fields.append(f"  {P}_real_t {n}; /* [{_comment(unit or '?')}] {_comment(doc)}"
                      f"{note} */")
    w = gen["work"]
    rig = set(RigParameters.field_names())
    if rig & set(controller.parameter_names):
        summary = ("the gains, the ADS gain, the\n * front end's settings and the controller's "
                   "own model of the rig. Entries marked\n * \"model numerics\" are "
                   "regularisations of the model's equations, not rig\n * properties: keep "
                   "them.")
    else:
        summary = ("what is tuned on the target\n * (gains, the ADS gain, limits, the front "
                   "end's settings). The controller's\n * model of the rig is folded into "
                   "the code as constants (smehs_sym.codegen.fold).")
    return render_template(
        "api.h.in", P=P, U=U, real=real, REAL=real.upper(), controller_name=controller.name,
        parameter_summary=summary,
        sample_time=repr(controller.sample_time), rate=f"{1.0 / controller.sample_time:g}",
        n_y=len(OUTPUTS), n_references=gen["n_references"],
        n_diagnostics=gen["n_diagnostics"], n_states=gen["n_states"],
        n_parameters=gen["n_parameters"], safe_u1=repr(SAFE_COMMAND[0]),
        safe_u2=repr(SAFE_COMMAND[1]), sz_arg=w.sz_arg, sz_res=w.sz_res, sz_iw=w.sz_iw,
        sz_w=w.sz_w, indices="\n".join(indices), parameter_fields="\n".join(fields),
        diag_names=",".join(gen["diagnostic_fields"]),
        state_fields=", ".join(gen["state_fields"]),
        diag_length=max(1, gen["n_diagnostics"]), arg_length=max(1, w.sz_arg),
        res_length=max(1, w.sz_res), iw_length=max(1, w.sz_iw), w_length=max(1, w.sz_w))


def probe_sign_rules(defaults: Sequence[float], validator: Callable[[np.ndarray], object]
                     ) -> dict[int, str]:
    """Entries of a parameter vector that ``validator`` requires positive or non-negative.

    Found by asking the validator (the one source of the rules), every other entry at
    its default: an entry with a non-negative default whose negative values (just below 0
    and at minus the default) are rejected is "positive" if 0 is rejected too, else
    "non-negative". (An entry whose bound is another entry, such as the air-release
    pressure above the cavitation pressure, is not a sign rule and is left out.) A
    rejection is a ``ValueError`` or an ``ArithmeticError`` raised by ``validator``.

    Parameters
    ----------
    defaults : sequence of float
        The default parameter vector (each entry in its own unit).
    validator : callable
        Raises ``ValueError`` (or ``ArithmeticError``) for a vector it rejects.

    Returns
    -------
    dict[int, str]
        ``{index: "positive" | "non-negative"}``.
    """
    base = np.array(defaults, dtype=float)

    def rejects(k: int, value: float) -> bool:
        pc = base.copy()
        pc[k] = value
        try:
            validator(pc)
        except (ValueError, ArithmeticError):
            return True
        return False

    found: dict[int, str] = {}
    for k, default in enumerate(base):
        if default < 0.0:
            continue
        size = max(float(default), 1.0)
        below = (-1e-9 * size, -size)  # just below 0, and far below
        if all(rejects(k, v) for v in below):
            found[k] = "positive" if rejects(k, 0.0) else "non-negative"
    return found


def sign_constraints(controller: DiscreteController) -> dict[int, str]:
    """Entries of ``pc`` the controller's own validator requires positive or non-negative
    (:func:`probe_sign_rules` on ``controller.validator``; empty without a validator).

    The C API's ``P_set_params`` and the controller FMU check these signs (the stability
    limits that depend on Ts stay the Python validator's).

    Parameters
    ----------
    controller : DiscreteController
        The controller (its parameters and validator).

    Returns
    -------
    dict[int, str]
        ``{index: "positive" | "non-negative"}`` of ``pc`` entries.
    """
    if controller.validator is None:
        return {}
    return probe_sign_rules(controller.parameters, controller.validator)


def rig_sign_constraints() -> dict[int, str]:
    """The sign rules of :class:`RigParameters` (:func:`probe_sign_rules` on its own
    validation), by index of ``RigParameters.field_names()``.

    Returns
    -------
    dict[int, str]
        ``{index: "positive" | "non-negative"}``.
    """
    return probe_sign_rules(PAPER_RIG.to_vector(), RigParameters.from_vector)


def _api_source_text(gen: dict, controller: DiscreteController) -> str:
    """``P.c``: the API around the CasADi controller (template ``api.c.in``)."""
    P = gen["prefix"]
    U = P.upper()
    signs = sign_constraints(controller)
    sign_checks = "".join(
        f"\n  if (!(pc[{k}] {'>' if kind == 'positive' else '>='} P_REAL(0))) "
        f"return {U}_ERROR_PARAMETER; /* {gen['parameter_fields'][k]} must be {kind} */"
        for k, kind in sorted(signs.items()))
    fault = [k for k, n in enumerate(controller.diagnostic_names) if n == FAULT_DIAGNOSTIC]
    defaults = ",\n".join(
        f"  {_real_literal(v)} /* {n} */"
        for n, v in zip(gen["parameter_fields"], controller.parameters)
    )
    copy_params = "\n".join(
        f"  pc[{k}] = params->{n};" for k, n in enumerate(gen["parameter_fields"])
    )
    mark_fault = "".join(f"\n    diag[{k}] = 1;" for k in fault)
    guard = (f"\n  if (flag == 0) {P}_guard_state(s->xc_next, s->xc);"
             if gen.get("state_guard") else "")
    # after the guard xc_next is finite for any input: no second test of it
    check_next = ("" if gen.get("state_guard") else
                  f" && {P}_all_finite(s->xc_next, {U}_N_XC)")
    diag_target = "diag" if gen["n_diagnostics"] else "s->diag_new"
    # written out (N_XC is small): the compiler merges the copies, no loop counter
    n_xc = gen["n_states"]
    terms = [f"next[{k}]" for k in range(n_xc)]
    state_sum = "\n      + ".join(" + ".join(terms[k:k + 8])
                                  for k in range(0, n_xc, 8)) or "P_REAL(0)"
    commit_state = "\n".join(f"  s->xc[{k}] = s->xc_next[{k}];" for k in range(n_xc))
    guard_function = (render_template("state_guard.c.in", P=P, U=U, state_sum=state_sum)
                      if gen.get("state_guard") else "")
    return render_template("api.c.in", P=P, U=U, defaults=defaults, copy_params=copy_params,
                           sign_checks=sign_checks, mark_fault=mark_fault, state_guard=guard,
                           check_next=check_next, diag_target=diag_target,
                           guard_function=guard_function, commit_state=commit_state)


_FLOAT_MATH_1 = (
    "sqrt", "cbrt", "exp", "expm1", "log", "log1p", "log10", "sin", "cos", "tan", "asin",
    "acos", "atan", "sinh", "cosh", "tanh", "asinh", "acosh", "atanh", "fabs", "floor",
    "ceil", "erf", "round", "trunc",
)
_FLOAT_MATH_2 = ("atan2", "pow", "fmod", "copysign", "hypot", "remainder")

_MIN_MAX = (
    "/* fmin/fmax without libm calls (CasADi's casadi_fmin/fmax call them with plain\n"
    " * variables): C99's results, a NaN operand ignored, a tie giving y as glibc's\n"
    " * maxsd/minsd do. A comparison and a select, in either precision. */\n"
    "#define fmax(x, y) (((x) > (y) || isnan(y)) ? (x) : (y))\n"
    "#define fmin(x, y) (((x) < (y) || isnan(y)) ? (x) : (y))\n"
)


def real_header_text(prefix: str, precision: str) -> str:
    """``P_real.h``: the scalar type (template ``real.h.in``).

    Parameters
    ----------
    prefix : str
        The prefix of every generated C name (``P``).
    precision : {"double", "float"}
        The scalar type (``float`` also maps the math functions to their ``f`` forms).

    Returns
    -------
    str
        The header's text.
    """
    float_math = _MIN_MAX
    if precision == "float":
        # <tgmath.h> would do this, but newlib's (arm-none-eabi) is unusable in C99.
        lines = ["/* Float build: the math functions CasADi emits, in single precision */"]
        lines += [f"#define {f}(x) {f}f(x)" for f in _FLOAT_MATH_1]
        lines += [f"#define {f}(x, y) {f}f(x, y)" for f in _FLOAT_MATH_2]
        float_math += "".join(line + "\n" for line in lines)
    return render_template("real.h.in", P=prefix, U=prefix.upper(), real=precision,
                           float_math=float_math)


def generate_c(
    controller: DiscreteController,
    out_dir: str | Path,
    *,
    prefix: str = "smehs",
    precision: str = "double",
    rig: RigParameters = PAPER_RIG,
    plant_substeps: int = DEFAULT_SUBSTEPS,
    recording: InputSequence | None = None,
) -> GeneratedCode:
    """Write the C sources of ``controller`` (and of the plant) to ``out_dir``.

    Parameters
    ----------
    controller : DiscreteController
        The controller whose ``step`` and ``init`` Functions are exported unchanged.
    out_dir : str or Path
        Output folder. It must not exist, be empty, or hold an earlier output of this
        function (``manifest.json``), which is then replaced as a whole. Missing parent
        folders are created (and removed again if generation fails).
    prefix : str
        C identifier prefix of every exported symbol and file name.
    precision : {"double", "float"}
        Scalar type of the generated code.
    rig : RigParameters
        Only recorded in the manifest for software-in-the-loop drivers (the plant's
        C functions take ``p`` as an argument).
    plant_substeps : int
        RK4 substeps of ``P_plant_step`` per call (one call = one sample Ts).
    recording : InputSequence, optional
        Measurements and references to embed as ``input_sequence.h`` (for
        ``codegen/mps2_an386/replay_target.c``) and ``input_sequence.csv`` (for the
        host replay), with the CasADi step's own commands as ``expected_output.csv``.

    Returns
    -------
    GeneratedCode
        What was written, with the work-array sizes.

    Raises
    ------
    CodegenError
        Bad prefix, precision, controller or output folder. Nothing is written then.
    """
    prefix = validate_prefix(prefix)
    precision = validate_precision(precision)
    _check_controller(controller)
    if not isinstance(rig, RigParameters):
        raise CodegenError(f"rig must be RigParameters, got {type(rig)}")
    if precision == "float":
        big = [n for n, v in zip(controller.parameter_names, controller.parameters)
               if abs(v) > _FLT_MAX]
        if big:
            raise CodegenError(f"parameters {big} exceed the float range")
    out_dir = Path(out_dir).absolute()
    guarded = controller.unguarded_step is not None
    step = _renamed(controller.unguarded_step if guarded else controller.step,
                    f"{prefix}_ctrl_step")
    init = _renamed(controller.init, f"{prefix}_ctrl_init")
    ode = _renamed(plant().ode, f"{prefix}_plant_ode")
    if not isinstance(plant_substeps, int) or plant_substeps < 1:
        raise CodegenError(f"plant_substeps = {plant_substeps!r} must be a positive integer")
    rk4 = _renamed(rk4_step_function(controller.sample_time, plant_substeps),
                   f"{prefix}_plant_step")
    gen = {
        "prefix": prefix,
        "precision": precision,
        "controller_name": controller.name,
        "sample_time": float(controller.sample_time),
        "controller_sources": (f"{prefix}.c", f"{prefix}_ctrl.c"),
        "plant_sources": (f"{prefix}_plant.c",),
        "headers": (f"{prefix}.h", f"{prefix}_ctrl.h", f"{prefix}_plant.h", f"{prefix}_real.h",
                    "ctrl_alias.h", "plant_alias.h"),
        "work": WorkSizes.of(step).merged(WorkSizes.of(init)),
        "n_parameters": len(controller.parameter_names),
        "n_states": len(controller.state_names),
        "n_references": len(controller.reference_names),
        "n_diagnostics": len(controller.diagnostic_names),
        "parameter_fields": _c_names(controller.parameter_names, "parameter"),
        "reference_fields": _c_names(controller.reference_names, "reference"),
        "diagnostic_fields": _c_names(controller.diagnostic_names, "diagnostic"),
        "state_fields": _c_names(controller.state_names, "state"),
        "plant_substeps": plant_substeps,
        "state_guard": guarded,
    }
    with replacing_folder(out_dir, marker="manifest.json", owner="an output of the generator",
                          error=CodegenError) as staging:
        real_h = f"{prefix}_real.h"
        (staging / real_h).write_text(real_header_text(prefix, precision), encoding="utf-8")
        casadi_source([step, init], f"{prefix}_ctrl", precision, real_h, staging,
                      required=(step.name(),))
        casadi_source([ode, rk4], f"{prefix}_plant", precision, real_h, staging)
        (staging / f"{prefix}.h").write_text(_header_text(gen, controller), encoding="utf-8")
        (staging / f"{prefix}.c").write_text(_api_source_text(gen, controller),
                                             encoding="utf-8")
        manifest = dict(gen, work=gen["work"].__dict__,
                        parameter_names=list(controller.parameter_names),
                        parameter_values=[float(v) for v in controller.parameters],
                        plant_parameters=rig.to_vector().tolist())
        (staging / "ctrl_alias.h").write_text(_alias_header_text(gen), encoding="utf-8")
        (staging / "plant_alias.h").write_text(
            _plant_alias_header_text(prefix, WorkSizes.of(rk4), plant_substeps),
            encoding="utf-8")
        (staging / "manifest.json").write_text(json.dumps(manifest, indent=1) + "\n",
                                               encoding="utf-8")
        (staging / "codegen.mk").write_text(_build_fragment("codegen.mk.in", gen),
                                            encoding="utf-8")
        (staging / "codegen.cmake").write_text(_build_fragment("codegen.cmake.in", gen),
                                               encoding="utf-8")
        (staging / "replay.c").write_text(render_template("replay.c.in"), encoding="utf-8")
        (staging / "compare.c").write_text(render_template("compare.c.in"), encoding="utf-8")
        (staging / "Makefile").write_text(_build_fragment("Makefile.in", gen),
                                          encoding="utf-8")
        if recording is not None:
            _write_recording(staging, controller, recording, prefix, precision)
    data = {k: v for k, v in gen.items() if k != "state_guard"}
    return GeneratedCode(directory=out_dir, **data)


_ALIASED_TYPES = ("real_t", "int_t", "params_t", "state_t", "sizes_t")
_ALIASED_FUNCTIONS = ("init", "reset", "set_params", "step", "work_sizes", "default_params")
_ALIASED_MACROS = (
    "DIAG_NAMES", "SAMPLE_TIME", "N_Y", "N_U", "N_R", "N_DIAG", "N_XC", "N_PC", "COMMAND_MIN",
    "COMMAND_MAX", "SAFE_U1", "SAFE_U2", "STATUS_OK", "STATUS_FALLBACK", "SZ_W",
)


def _alias_header_text(gen: dict) -> str:
    """``ctrl_alias.h``: prefix-free names for the single-controller C drivers."""
    P, U = gen["prefix"], gen["prefix"].upper()
    lines = [f"typedef {P}_{t} ctrl_{t};" for t in _ALIASED_TYPES]
    lines += [f"#define ctrl_{f} {P}_{f}" for f in _ALIASED_FUNCTIONS]
    lines += [f"#define CTRL_{m} {U}_{m}" for m in _ALIASED_MACROS]
    return render_template("ctrl_alias.h.in", P=P, U=U, REAL=gen["precision"].upper(),
                           aliases="\n".join(lines))


def _plant_alias_header_text(prefix: str, work: WorkSizes, substeps: int) -> str:
    """``plant_alias.h``: the plant step for the software-in-the-loop driver."""
    return render_template(
        "plant_alias.h.in", P=prefix, n_p=len(RigParameters.field_names()),
        substeps=substeps, sz_arg=max(1, work.sz_arg), sz_res=max(1, work.sz_res),
        sz_iw=max(1, work.sz_iw), sz_w=max(1, work.sz_w))


def _write_recording(folder: Path, controller: DiscreteController, seq: InputSequence,
                     prefix: str, precision: str) -> None:
    """input_sequence.h/.csv and the CasADi step's outputs on them (expected_output.csv)."""
    if seq.r.shape[1] != len(controller.reference_names):
        raise CodegenError(f"recording has {seq.r.shape[1]} references, the controller "
                           f"{len(controller.reference_names)}")
    (folder / "input_sequence.h").write_text(input_sequence_header(seq, prefix, precision),
                                             encoding="utf-8")
    seq.to_csv(folder / "input_sequence.csv", controller.reference_names)
    pc = controller.parameters
    xc = np.array(controller.init(seq.y[0], seq.r[0], pc)).ravel()
    rows = []
    for y, r in zip(seq.y, seq.r):
        u, xc_next, diag = controller.step(xc, y, r, pc)
        xc = np.array(xc_next).ravel()
        rows.append(np.concatenate([np.array(u).ravel(), np.array(diag).ravel()]))
    header = ",".join(["u1", "u2", *controller.diagnostic_names])
    np.savetxt(folder / "expected_output.csv", np.array(rows), delimiter=",",
               header=header, comments="", fmt="%.17g")


def _build_fragment(template: str, gen: dict) -> str:
    """``codegen.mk`` or ``codegen.cmake``: what the build files build from the folder."""
    return render_template(template, P=gen["prefix"], precision=gen["precision"],
                           controller_sources=" ".join(gen["controller_sources"]),
                           plant_sources=" ".join(gen["plant_sources"]),
                           warning_flags=" ".join(HOST_WARNING_FLAGS),
                           optimisation=OPTIMISATION, arm_flags=" ".join(CORTEX_M4F_FLAGS),
                           rtol=f"{REPLAY_TOLERANCE[gen['precision']]:g}",
                           columns=REPLAY_COLUMNS[gen["precision"]],
                           columns_doc=REPLAY_COLUMNS[gen["precision"]] or "all")


REPLAY_TOLERANCE: dict[str, float] = {"double": 1e-9, "float": 5e-3}
"""Tolerance of the exported folder's ``make check``: the largest difference between the
C replay and ``expected_output.csv`` (the CasADi step in Python, double), relative to
each column's largest magnitude, by precision."""

REPLAY_COLUMNS: dict[str, str] = {"double": "", "float": "u1,u2"}
"""Columns the exported folder's ``make check`` compares, by precision ("": all). The
float build checks the commands, as the suite does: a piecewise diagnostic (c3, the
pressure-rate gain per unit opening, switches where the spool crosses null) may switch
one sample apart from the double run and differ by most of its scale there. In the
Makefile it is ``CHECK_COLUMNS`` (not ``COLUMNS``: shells export that as the terminal
width)."""


# --- Input sequences for the C drivers -----------------------------------------------------


def input_sequence_header(seq: InputSequence, prefix: str, precision: str) -> str:
    """C header embedding ``seq`` (e.g. ``input_sequence.h`` of ``replay_target.c``).

    Defines ``P_SEQ_LENGTH``, ``P_SEQ_N_R`` and ``static const P_real_t
    P_seq_y[P_SEQ_LENGTH][3], P_seq_r[P_SEQ_LENGTH][P_SEQ_N_R]`` as exact hex-float
    literals of the values rounded to ``precision`` (NaN and ±Inf as the C99 macros).
    Include it after ``P.h``.

    Parameters
    ----------
    seq : InputSequence
        The recorded measurements (m, Pa, Pa) and references.
    prefix : str
        The prefix of every generated C name (``P``).
    precision : {"double", "float"}
        The scalar type of the literals.

    Returns
    -------
    str
        The header's text.

    Raises
    ------
    CodegenError
        For an invalid ``prefix`` or ``precision``.
    """
    P, U = validate_prefix(prefix), prefix.upper()
    precision = validate_precision(precision)
    cast = np.float32 if precision == "float" else np.float64
    suffix = "f" if precision == "float" else ""

    def literal(v: float) -> str:
        v = float(cast(v))
        if math.isnan(v):
            return "NAN"
        if math.isinf(v):
            return "INFINITY" if v > 0 else "-INFINITY"
        return v.hex() + suffix

    def rows(data: np.ndarray) -> str:
        return ",\n".join("  {" + ", ".join(literal(v) for v in row) + "}" for row in data)

    r = seq.r if seq.r.shape[1] > 0 else np.zeros((len(seq), 1))
    return render_template("input_sequence.h.in", P=P, U=U, length=len(seq),
                           precision=precision, n_r=r.shape[1], y_rows=rows(seq.y),
                           r_rows=rows(r))
