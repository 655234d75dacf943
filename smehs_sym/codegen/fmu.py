"""FMI 2.0 Co-Simulation FMUs of a controller and of the plant, in generated C.

:func:`controller_fmu` wraps the exported C controller (:func:`generate_c`'s API and
CasADi step, exactly the Functions the simulator runs); :func:`plant_fmu` the SMEHS
plant integrated by the simulator's RK4 formula
(:func:`smehs_sym.loop.plant_step.rk4_substep_function`). Each writes, into an output
folder, ``<model_identifier>.fmu`` (a zip of ``modelDescription.xml``,
``binaries/linux64/<model_identifier>.so`` built with the host gcc, and ``sources/``
buildable by ``fmpy compile``), ``fmu.json`` (what was written) and
``<model_identifier>_variables.md`` (the variable table).

The variables come from one table (:class:`~smehs_sym.codegen.fmu_table.FmuModel`,
built here by :func:`controller_fmu_model` / :func:`plant_fmu_model`), from which the
XML, the C defaults and ranges, and the documentation are all written; the C layer
(templates ``fmu_fmi2.c.in`` with ``fmu_controller.c.in`` or ``fmu_plant.c.in``) is
described in its header. The GUID is a hash of the XML and of every source, so a binary
only instantiates with its own description.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import inspect
import json
import math
import shutil
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from importlib import metadata, resources
from pathlib import Path

import casadi as ca
import numpy as np

from smehs_sym.atomic import replacing_folder
from smehs_sym.codegen.fmu_table import (
    FmuModel,
    FmuVariable,
    c_table_header,
    fuzz_table_text,
    model_description_xml,
    variable_table_markdown,
)
from smehs_sym.codegen.generate import (
    _renamed,
    casadi_source,
    generate_c,
    parameter_units,
    real_header_text,
    rig_sign_constraints,
    sign_constraints,
)
from smehs_sym.codegen.spec import (
    CodegenError,
    WorkSizes,
    _check_controller,
    render_template,
    validate_prefix,
)
from smehs_sym.codegen.toolchain import (
    CODEGEN_DIR,
    HOST,
    HOST_WARNING_FLAGS,
    OPTIMISATION,
    SANITIZE_FLAGS,
    run_tool,
)
from smehs_sym.compiler_flags import FUZZ_FLAGS
from smehs_sym.controllers.base import DiscreteController
from smehs_sym.loop.plant_step import DEFAULT_SUBSTEPS, rk4_substep_function
from smehs_sym.loop.scenarios import REFERENCE_UNITS
from smehs_sym.paper.scenarios import damping_scenario
from smehs_sym.plant.model import INPUTS, OUTPUTS, STATES, plant
from smehs_sym.plant.operating_point import solve_operating_point
from smehs_sym.plant.params import PAPER_RIG, RigParameters

FMI2_HEADERS: tuple[str, ...] = ("fmi2Functions.h", "fmi2FunctionTypes.h",
                                 "fmi2TypesPlatform.h")
"""The FMI 2.0.1 headers (Modelica Association, 2-clause BSD; package data in ``vendor/fmi2/``,
third-party files kept as the standard ships them), copied into every FMU's ``sources/``."""

PLATFORM = "linux64"
"""The FMI 2.0 platform folder of the binary built here."""

FMU_BUILD_FLAGS: tuple[str, ...] = (*HOST_WARNING_FLAGS, OPTIMISATION, "-fPIC", "-shared",
                                    "-fvisibility=hidden")
"""Flags of the shipped binary: the generated code's strict warning set, and only the
``fmi2*`` functions exported."""

REFERENCE_DESCRIPTIONS: dict[str, str] = {
    "x_d": "position reference (rod extension set point)",
    "p2_set": "rod-side pressure set point of the meter-out regulator",
}
"""Descriptions of the references the toolkit's controllers take."""

MARKER = "fmu.json"


@dataclass(frozen=True)
class GeneratedFmu:
    """What :func:`controller_fmu` or :func:`plant_fmu` wrote.

    Attributes
    ----------
    path : Path
        The ``.fmu`` file.
    directory : Path
        The output folder (holds ``fmu.json`` and the variable table too).
    model : FmuModel
        The variable table.
    guid : str
    source_files : tuple[str, ...]
        The C files in ``sources/`` (as listed in the XML).
    """

    path: Path
    directory: Path
    model: FmuModel
    guid: str
    source_files: tuple[str, ...]

    @property
    def fuzz_table(self) -> Path:
        """The variable table for ``codegen/host/fmu_fuzz.c``."""
        return self.directory / f"{self.model.model_identifier}_fuzz_table.txt"


# --- Start values: the §5.3 experiment's first sample -------------------------------------


@dataclass(frozen=True)
class StartPoint:
    """A rest state to start from: plant state, its inputs, the references there.

    Attributes
    ----------
    state : np.ndarray
        The plant state, ``model.STATES`` order (SI units).
    inputs : np.ndarray
        The plant inputs that hold it, ``model.INPUTS`` order (u1, u2 normalised; f_L N;
        Δ1, Δ2 Pa/s; Δ3 N).
    references : dict[str, float]
        The references there by name (x_d m, p2_set Pa, ...).
    """

    state: np.ndarray
    inputs: np.ndarray
    references: dict[str, float]


def damping_start(rig: RigParameters = PAPER_RIG, sample_time: float = 1e-3) -> StartPoint:
    """The first sample of the damping experiment (§5.3).

    The standstill operating point at x_d(0) with its load and p2, and the references
    there.

    Parameters
    ----------
    rig : RigParameters
        The rig (default the paper's).
    sample_time : float
        The sample time the scenario is sampled at, s (default 1e-3).

    Returns
    -------
    StartPoint
        The operating point's state and inputs and the references at t = 0.

    Raises
    ------
    OperatingPointError
        If the standstill point cannot exist on ``rig``.
    """
    scenario = damping_scenario()
    names = tuple(scenario.references)
    _, refs, load = scenario.sample(sample_time, names)
    x_d = float(refs[0][names.index("x_d")])
    op = solve_operating_point(x_d, 0.0, float(load[0]), scenario.initial_p2, rig)
    return StartPoint(state=np.array(op.state, dtype=float),
                      inputs=np.array(op.inputs, dtype=float),
                      references={n: float(v) for n, v in zip(names, refs[0])})


@functools.cache
def rig_descriptions() -> dict[str, str]:
    """The attribute docstrings of :class:`RigParameters` (its fields' descriptions).

    Returns
    -------
    dict[str, str]
        Field name -> its docstring, whitespace collapsed to single spaces.
    """
    tree = ast.parse(inspect.getsource(RigParameters))
    body = tree.body[0].body  # type: ignore[attr-defined]
    out: dict[str, str] = {}
    for node, nxt in zip(body, body[1:]):
        if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                and isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant)
                and isinstance(nxt.value.value, str)):
            out[node.target.id] = " ".join(nxt.value.value.split())
    return out


def _rig_description(name: str) -> str:
    return rig_descriptions().get(name, f"{name} ({RigParameters.source(name)})")


def _sign_range(kind: str | None) -> dict:
    if kind == "positive":
        return {"minimum": 0.0, "strict_minimum": True}
    if kind == "non-negative":
        return {"minimum": 0.0}
    return {}


# --- The two variable tables --------------------------------------------------------------


def controller_fmu_model(controller: DiscreteController, start: StartPoint,
                         model_identifier: str) -> FmuModel:
    """The variable table of the controller FMU.

    Inputs the measurements ``y`` (``OUTPUTS``) and references; outputs ``u1``, ``u2``
    and every diagnostic; tunable parameters every entry of ``pc`` with its unit and the
    sign rule of the controller's validator (:func:`sign_constraints`). Start values of
    the inputs: the measurements and references at ``start``.

    Parameters
    ----------
    controller : DiscreteController
        The controller (its numeric parameters become the parameters' start values).
    start : StartPoint
        The rest state whose measurement and references are the inputs' start values.
    model_identifier : str
        The FMU's model identifier (a C identifier).

    Returns
    -------
    FmuModel
        The table, step size Ts (s), fixed communication step.

    Raises
    ------
    CodegenError
        If the controller's Functions and names disagree, or ``start`` has no value for
        one of its references.
    """
    _check_controller(controller)
    y0 = np.array(plant().measure(start.state)).ravel()
    rig_names = RigParameters.field_names()
    signs = sign_constraints(controller)
    units = parameter_units(controller)
    v: list[FmuVariable] = []
    for k, name in enumerate(OUTPUTS.names):
        v.append(FmuVariable(name, "input", "continuous", float(y0[k]), OUTPUTS.units[k],
                             f"{OUTPUTS.descriptions[k]} (measurement)", "y"))
    for name in controller.reference_names:
        if name not in start.references:
            raise CodegenError(f"{controller.name}: no start value for reference {name!r}")
        v.append(FmuVariable(name, "input", "continuous", start.references[name],
                             REFERENCE_UNITS.get(name, ""),
                             REFERENCE_DESCRIPTIONS.get(name, f"reference {name}"), "r"))
    for k in range(2):
        v.append(FmuVariable(INPUTS.names[k], "output", "discrete", None, INPUTS.units[k],
                             INPUTS.descriptions[k] + " (the controller's command)", "u"))
    for name in controller.diagnostic_names:
        v.append(FmuVariable(name, "output", "discrete", None, "",
                             f"diagnostic '{name}' of the {controller.name} controller", "diag"))
    for k, (name, value) in enumerate(zip(controller.parameter_names, controller.parameters)):
        what = (f"the controller's model of the rig: {_rig_description(name)}"
                if name in rig_names else f"{controller.name} controller parameter {name}")
        v.append(FmuVariable(name, "parameter", "tunable", float(value), units[k], what, "pc",
                             **_sign_range(signs.get(k))))
    return FmuModel(
        kind="controller", model_identifier=model_identifier,
        description=(f"{controller.name} controller of the separating-metering "
                     f"electro-hydraulic cylinder (smehs-sym), sampled at Ts = "
                     f"{controller.sample_time:g} s: one fmi2DoStep per sample, step "
                     "size Ts only"),
        step_size=float(controller.sample_time), variables=tuple(v), variable_step=False)


def plant_fmu_model(rig: RigParameters, start: StartPoint, sample_time: float,
                    substeps: int, model_identifier: str) -> FmuModel:
    """The variable table of the plant FMU.

    Inputs every plant input (``INPUTS``: u1, u2, f_L and the uncertainty terms);
    outputs every state (``STATES``, which include the measurements x_L, p1, p2); fixed
    parameters the initial state ``<state>_0`` and every rig parameter with
    :class:`RigParameters`' sign rules. Start values: ``start`` and ``rig``.

    Parameters
    ----------
    rig : RigParameters
        The rig (the parameters' start values).
    start : StartPoint
        The rest state (the inputs' and the initial state's start values).
    sample_time : float
        The default communication step, s (positive).
    substeps : int
        RK4 substeps per default step (positive); the longest substep is
        ``sample_time/substeps``, s.
    model_identifier : str
        The FMU's model identifier (a C identifier).

    Returns
    -------
    FmuModel
        The table, variable communication step.

    Raises
    ------
    CodegenError
        If ``substeps`` is not a positive integer or ``sample_time`` not positive.
    """
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise CodegenError(f"plant_substeps = {substeps!r} must be a positive integer")
    if not (math.isfinite(sample_time) and sample_time > 0):
        raise CodegenError(f"sample_time = {sample_time!r} s must be positive")
    signs = rig_sign_constraints()
    v: list[FmuVariable] = []
    for k, name in enumerate(INPUTS.names):
        limits = {"minimum": -1.0, "maximum": 1.0} if name in ("u1", "u2") else {}
        v.append(FmuVariable(name, "input", "continuous", float(start.inputs[k]),
                             INPUTS.units[k], INPUTS.descriptions[k], "in", **limits))
    for k, name in enumerate(STATES.names):
        v.append(FmuVariable(name, "output", "continuous", None, STATES.units[k],
                             STATES.descriptions[k], "x"))
    for k, name in enumerate(STATES.names):
        v.append(FmuVariable(f"{name}_0", "parameter", "fixed", float(start.state[k]),
                             STATES.units[k], f"initial value: {STATES.descriptions[k]}",
                             "x0"))
    for k, (name, value) in enumerate(zip(RigParameters.field_names(), rig.to_vector())):
        v.append(FmuVariable(name, "parameter", "fixed", float(value),
                             RigParameters.unit(name), _rig_description(name), "p",
                             **_sign_range(signs.get(k))))
    h = float(sample_time) / substeps
    return FmuModel(
        kind="plant", model_identifier=model_identifier,
        description=("separating-metering electro-hydraulic cylinder (smehs-sym plant), "
                     f"fixed-step RK4 with substeps of at most {h:g} s; outputs are the "
                     "states"),
        step_size=float(sample_time), variables=tuple(v), variable_step=True,
        max_substep=h)


# --- Writing and building ------------------------------------------------------------------


def _generation_tool() -> str:
    try:
        version = metadata.version("smehs_sym")
    except metadata.PackageNotFoundError:  # pragma: no cover - running from a checkout
        version = "unknown"
    return f"smehs-sym {version} (CasADi {ca.__version__})"


def _guid(xml_without_guid: str, sources: dict[str, str]) -> str:
    digest = hashlib.sha256(xml_without_guid.encode())
    for name in sorted(sources):
        digest.update(name.encode() + b"\0" + sources[name].encode() + b"\0")
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "smehs-sym:" + digest.hexdigest())) + "}"


def _fmi2_header(name: str) -> str:
    return resources.files("smehs_sym.codegen").joinpath("vendor", "fmi2", name).read_text(
        encoding="utf-8")


def _write_fmu(model: FmuModel, sources: dict[str, str], out_dir: str | Path,
               build: bool) -> GeneratedFmu:
    """Table header, XML, binary and zip of ``model`` with its C ``sources`` (name ->
    text, without the table header), into ``out_dir`` (atomically)."""
    mid = model.model_identifier
    sources = {**sources, **{h: _fmi2_header(h) for h in FMI2_HEADERS}}
    c_files = tuple(sorted(n for n in sources if n.endswith(".c")))
    xml_of = functools.partial(model_description_xml, model, source_files=c_files,
                               generation_tool=_generation_tool())
    guid = _guid(xml_of(guid="") + c_table_header(model, ""), sources)
    sources[f"{mid}_table.h"] = c_table_header(model, guid)
    xml = xml_of(guid=guid)
    out_dir = Path(out_dir).absolute()
    with replacing_folder(out_dir, marker=MARKER, owner="an FMU written by smehs-sym",
                          error=CodegenError) as staging:
        tree = staging / "fmu"
        (tree / "sources").mkdir(parents=True)
        for name, text in sources.items():
            (tree / "sources" / name).write_text(text, encoding="utf-8")
        (tree / "modelDescription.xml").write_text(xml, encoding="utf-8")
        if build:
            binary = tree / "binaries" / PLATFORM / f"{mid}.so"
            binary.parent.mkdir(parents=True)
            run_tool([HOST.cc, *FMU_BUILD_FLAGS, "-I", str(tree / "sources"),
                      *[str(tree / "sources" / f) for f in c_files], "-o", str(binary),
                      "-lm"], timeout=300)
        path = staging / f"{mid}.fmu"
        with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
            for file in sorted(p for p in tree.rglob("*") if p.is_file()):
                info = zipfile.ZipInfo(file.relative_to(tree).as_posix(), (1980, 1, 1, 0, 0, 0))
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o644 << 16
                zf.writestr(info, file.read_bytes())
        shutil.rmtree(tree)
        (staging / f"{mid}_variables.md").write_text(variable_table_markdown(model),
                                                     encoding="utf-8")
        (staging / f"{mid}_fuzz_table.txt").write_text(fuzz_table_text(model, guid),
                                                       encoding="utf-8")
        manifest = {"kind": model.kind, "model_identifier": mid, "guid": guid,
                    "fmi_version": "2.0", "interface": "CoSimulation",
                    "file": f"{mid}.fmu", "step_size": model.step_size,
                    "max_substep": model.max_substep, "binary": PLATFORM if build else None,
                    "source_files": list(c_files), "variables": len(model.variables)}
        (staging / MARKER).write_text(json.dumps(manifest, indent=1) + "\n", encoding="utf-8")
    return GeneratedFmu(out_dir / f"{mid}.fmu", out_dir, model, guid, c_files)


def _wrapper(model: FmuModel, what: str, model_includes: str, model_code: str) -> str:
    return render_template("fmu_fmi2.c.in", ID=model.model_identifier, what=what,
                           model_includes=model_includes, model_code=model_code)


def controller_fmu(controller: DiscreteController, out_dir: str | Path, *,
                   prefix: str = "smehs", start: StartPoint | None = None,
                   rig: RigParameters = PAPER_RIG, build: bool = True) -> GeneratedFmu:
    """Write the FMI 2.0 Co-Simulation FMU of ``controller`` into ``out_dir``.

    Parameters
    ----------
    controller : DiscreteController
        Exported by :func:`~smehs_sym.codegen.generate.generate_c` (double) unchanged.
    out_dir : str or Path
        Output folder: must not exist, be empty, or hold an earlier output of this
        function (``fmu.json``), which is then replaced as a whole.
    prefix : str
        The model identifier is ``<prefix>_<controller.name>``; also the C prefix.
    start : StartPoint, optional
        Start values of the inputs; default :func:`damping_start` on ``rig``.
    rig : RigParameters
        The rig the default start point is solved on.
    build : bool
        Build ``binaries/linux64`` with the host gcc (else a source-only FMU).

    Returns
    -------
    GeneratedFmu

    Raises
    ------
    CodegenError
        Bad prefix, controller or output folder (nothing is written then).
    BuildError
        If the compiler fails.
    """
    validate_prefix(prefix)
    mid = validate_prefix(f"{prefix}_{controller.name}")
    model = controller_fmu_model(controller, start or damping_start(rig), mid)
    sources: dict[str, str] = {}
    with tempfile.TemporaryDirectory(prefix="smehs_fmu_") as scratch:
        gen = generate_c(controller, Path(scratch) / "c", prefix=mid, precision="double",
                         rig=rig)
        for name in (*gen.controller_sources, f"{mid}.h", f"{mid}_ctrl.h", f"{mid}_real.h"):
            sources[name] = gen.path(name).read_text(encoding="utf-8")
    code = render_template("fmu_controller.c.in", P=mid, U=mid.upper())
    sources[f"{mid}_fmi2.c"] = _wrapper(
        model, f"the generated '{controller.name}' controller ({mid}.h)",
        f'#include "{mid}.h"', code)
    return _write_fmu(model, sources, out_dir, build)


def plant_fmu(out_dir: str | Path, *, rig: RigParameters = PAPER_RIG,
              sample_time: float = 1e-3, plant_substeps: int = DEFAULT_SUBSTEPS,
              prefix: str = "smehs", start: StartPoint | None = None,
              build: bool = True) -> GeneratedFmu:
    """Write the FMI 2.0 Co-Simulation FMU of the plant into ``out_dir``.

    Parameters
    ----------
    out_dir : str or Path
        As for :func:`controller_fmu`.
    rig : RigParameters
        Default values of the rig parameters (all settable before initialisation).
    sample_time : float
        Default communication step, s (``DefaultExperiment``).
    plant_substeps : int
        RK4 substeps per ``sample_time``: the longest substep is
        ``sample_time / plant_substeps`` (the simulator's default, 16 per 1 ms).
    prefix : str
        The model identifier is ``<prefix>_plant``.
    start : StartPoint, optional
        Initial state and inputs; default :func:`damping_start` on ``rig``.
    build : bool
        Build ``binaries/linux64`` with the host gcc.

    Returns
    -------
    GeneratedFmu
    """
    validate_prefix(prefix)
    mid = validate_prefix(f"{prefix}_plant")
    model = plant_fmu_model(rig, start or damping_start(rig, sample_time), sample_time,
                            plant_substeps, mid)
    substep = _renamed(rk4_substep_function(), f"{mid}_plant_substep")
    work = WorkSizes.of(substep)
    sources: dict[str, str] = {}
    with tempfile.TemporaryDirectory(prefix="smehs_fmu_") as scratch:
        real_h = f"{mid}_real.h"
        sources[real_h] = real_header_text(mid, "double")
        (Path(scratch) / real_h).write_text(sources[real_h], encoding="utf-8")
        casadi_source([substep], f"{mid}_plant", "double", real_h, Path(scratch))
        for name in (f"{mid}_plant.c", f"{mid}_plant.h"):
            sources[name] = (Path(scratch) / name).read_text(encoding="utf-8")
    code = render_template("fmu_plant.c.in", P=mid, n_inputs=len(INPUTS),
                           n_parameters=len(RigParameters.field_names()),
                           sz_arg=max(1, work.sz_arg), sz_res=max(1, work.sz_res),
                           sz_iw=max(1, work.sz_iw), sz_w=max(1, work.sz_w))
    sources[f"{mid}_fmi2.c"] = _wrapper(model, "the generated SMEHS plant RK4 step",
                                        f'#include "{mid}_plant.h"', code)
    return _write_fmu(model, sources, out_dir, build)


def extract_sources(fmu: GeneratedFmu, folder: str | Path) -> Path:
    """Unpack the FMU's ``sources/`` into ``folder``/sources; returns that folder.

    Parameters
    ----------
    fmu : GeneratedFmu
        The written FMU.
    folder : str or pathlib.Path
        Where to unpack.

    Returns
    -------
    pathlib.Path
        ``folder/sources``.
    """
    folder = Path(folder)
    with zipfile.ZipFile(fmu.path) as zf:
        for name in zf.namelist():
            if name.startswith("sources/"):
                zf.extract(name, folder)
    return folder / "sources"


FMU_FUZZ_SANITIZE_FLAGS: tuple[str, ...] = tuple(
    f.replace(",float-divide-by-zero", "") for f in SANITIZE_FLAGS)
"""The C API fuzz's ASan + UBSan flags without ``float-divide-by-zero``. Through the
FMI API a master can set a parameter to an absurd value its sign rule admits (a
conductance of DBL_MAX, say); the controller's CasADi code then meets inf·0 and divides
0 by 0, which IEEE 754 defines (NaN, not undefined behaviour in C with Annex F) and the
C API's finiteness check turns into the safe command with a logged fmi2Warning. Every
other check of the sanitizers stays on."""


def build_fmu_fuzz(fmu: GeneratedFmu, build_dir: str | Path) -> Path:
    """``codegen/host/fmu_fuzz.c`` linked with the FMU's own sources under ASan + UBSan.

    Built with :data:`FMU_FUZZ_SANITIZE_FLAGS`; run it as
    ``fmu_fuzz <fmu.fuzz_table> N_CALLS SEED``.

    Parameters
    ----------
    fmu : GeneratedFmu
        The written FMU.
    build_dir : str or pathlib.Path
        Where the sources are unpacked and the executable goes.

    Returns
    -------
    pathlib.Path
        The executable, ``<model_identifier>_fuzz``.

    Raises
    ------
    BuildError
        If the build fails (or takes more than 300 s).
    """
    build_dir = Path(build_dir)
    sources = extract_sources(fmu, build_dir)
    exe = build_dir / f"{fmu.model.model_identifier}_fuzz"
    run_tool([HOST.cc, *HOST_WARNING_FLAGS, *FUZZ_FLAGS, *FMU_FUZZ_SANITIZE_FLAGS,
              "-I", str(sources),
              str(CODEGEN_DIR / "host" / "fmu_fuzz.c"),
              *[str(sources / f) for f in fmu.source_files], "-o", str(exe), "-lm"],
             timeout=300)
    return exe


DOC_BEGIN = "<!-- BEGIN generated by smehs_sym.codegen.fmu.documentation_tables -->"
DOC_END = "<!-- END generated -->"


def documentation_tables() -> str:
    """The variable tables of the default FMUs for ``docs/fmu.md``.

    The ``bstdndo`` controller and the plant on the paper rig, between :data:`DOC_BEGIN`
    and :data:`DOC_END`.

    Returns
    -------
    str
        Markdown: the markers, a heading and a table per FMU.
    """
    from smehs_sym.codegen.exported import exported_controller

    start = damping_start(PAPER_RIG)
    controller = controller_fmu_model(exported_controller(), start, "smehs_bstdndo")
    plant_model = plant_fmu_model(PAPER_RIG, start, 1e-3, DEFAULT_SUBSTEPS, "smehs_plant")
    return "\n".join([
        DOC_BEGIN, "",
        "### Controller FMU `smehs_bstdndo` (`--fmu controller`, default controller)", "",
        variable_table_markdown(controller),
        "### Plant FMU `smehs_plant` (`--fmu plant`, paper rig)", "",
        variable_table_markdown(plant_model) + DOC_END])
