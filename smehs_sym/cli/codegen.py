"""Generate the firmware C code of a controller as the damping experiment runs it, or an
FMI 2.0 Co-Simulation FMU of a controller or of the plant.

    smehs-sym codegen --out DIR [--controller bstdndo|smc|cascade]
                               [--precision double|float] [--params FILE.toml]
                               [--prefix NAME] [--ads-gain K_A] [--td-substeps N]
                               [--spool-model-substeps N] [--spool-model rk4|exact]
                               [--no-fold-rig] [--pressure-sensor-lag SECONDS]
                               [--set NAME=VALUE ...]
                               [--plant-substeps N] [--no-report] [--no-recording]
    smehs-sym codegen --fmu controller --out DIR [--controller ...] [controller options]
    smehs-sym codegen --fmu plant --out DIR [--params FILE.toml] [--plant-substeps N]

The controller (default ``bstdndo``, the one that ships) is built by
:func:`smehs_sym.codegen.exported.exported_controller`: valve 2 regulating p2, active
damping with the ADS gain K_a. Writes DIR (see ``smehs_sym/codegen/``) atomically: into
a temporary sibling first, renamed into place only when everything succeeded. Unless
``--no-recording``, DIR also gets the inputs the controller sees in the damping experiment
simulated on the same rig (``input_sequence.h``/``.csv``, for ``make -C codegen GEN=DIR
run-arm`` and the host replay) and the CasADi step's outputs on them
(``expected_output.csv``).
Then prints the size report: work-array bytes, stack bound, .text/.data/.bss on the
host and on the Cortex-M4F (float), and whether the controller objects reference
malloc/calloc/free/printf.

With ``--fmu`` DIR gets ``<prefix>_<controller>.fmu`` or ``<prefix>_plant.fmu``
(:mod:`smehs_sym.codegen.fmu`; docs/fmu.md), built for linux64 with the host gcc, its
variable table (``*_variables.md``) and ``fmu.json``; ``--params`` is then the
controller's model of the rig, or the plant's default rig.
By default the controller's rig model is folded into the generated C code as constants
(:func:`smehs_sym.codegen.lean.fold_for_export`, after ``--set``): the parameter struct
keeps only what is tuned on the target (gains, limits, set-points), and the step is
cheaper; ``--no-fold-rig`` keeps the full struct (every rig parameter of the controller's
model a field, as before the lean default). ``--fold-rig`` (the default) is still
accepted. ``--spool-model rk4`` replaces the exact spool-model step (the default) by RK4
substeps.
``--pressure-sensor-lag τ``
(bstdndo only) exports the BSTDNDO told its pressure transducers' first-order lag τ
(:mod:`smehs_sym.controllers.sensor_lag`; τ ≤ 10·Ts, as the builder checks).
Bad arguments give one clear line on stderr and exit status 2, and nothing is written.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np

from smehs_sym import codegen
from smehs_sym.cli.common import OneLineParser, add_allow_unusual_option, load_rig, output_folder
from smehs_sym.codegen import fmu
from smehs_sym.codegen.exported import CONTROLLER_CHOICES, exported_controller
from smehs_sym.codegen.lean import fold_for_export
from smehs_sym.controllers.nominal import SPOOL_MODELS
from smehs_sym.loop.plant_step import DEFAULT_SUBSTEPS
from smehs_sym.loop.simulate import simulate
from smehs_sym.paper.scenarios import damping_scenario
from smehs_sym.plant.model import plant
from smehs_sym.plant.params import RigParameters


def record_damping_inputs(controller, nominal: RigParameters) -> codegen.InputSequence:
    """What the controller measures in the damping experiment (1.3 s, load step at 1 s).

    The experiment is simulated with the rk4 plant on ``nominal``.

    Parameters
    ----------
    controller : Controller
        The controller to export (it closes the loop in the simulation).
    nominal : RigParameters
        The rig simulated.

    Returns
    -------
    InputSequence
        Per sample: the measurement y = (x_L m, p1 Pa, p2 Pa) and the references the
        controller receives (the last sample dropped).
    """
    run = simulate(controller, damping_scenario(duration=1.3), nominal, solver="rk4")
    y = np.array(plant().measure(run.states[:-1].T)).T
    return codegen.InputSequence(y=y, r=run.references[:-1])


def with_settings(controller, settings: list[str]):
    """``controller`` with the ``NAME=VALUE`` entries of ``settings`` in its ``pc``.

    Parameters
    ----------
    controller : Controller
        The controller to change.
    settings : list of str
        ``--set`` values, ``"NAME=VALUE"`` with NAME one of
        ``controller.parameter_names`` and VALUE in that parameter's unit.

    Returns
    -------
    Controller
        A copy with those parameters set (``controller`` itself when ``settings`` is empty).

    Raises
    ------
    CodegenError
        If an entry is not NAME=VALUE, names no parameter, or VALUE is not a number.
    ValueError
        If the controller's validator refuses a value (it names the value and unit).
    """
    if not settings:
        return controller
    pc = np.array(controller.parameters, dtype=float)
    for item in settings:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or name not in controller.parameter_names:
            raise codegen.CodegenError(
                f"--set {item!r}: expected NAME=VALUE with NAME one of the controller's "
                f"parameters ({', '.join(controller.parameter_names[:8])}, ...)")
        try:
            value = float(text)
        except ValueError:
            raise codegen.CodegenError(f"--set {item!r}: {text!r} is not a number") from None
        pc[controller.parameter_names.index(name)] = value
    return controller.with_parameters(pc)  # the validator names a bad value and its unit


FMU_KINDS: tuple[str, ...] = ("controller", "plant")
CONTROLLER_OPTIONS: tuple[str, ...] = ("controller", "ads_gain", "td_substeps",
                                       "spool_model_substeps", "spool_model", "set",
                                       "pressure_sensor_lag")
"""Options that only the controller takes (refused with ``--fmu plant``)."""


def _print_fmu(written: fmu.GeneratedFmu) -> int:
    m = written.model
    counts = {c: sum(v.causality == c for v in m.variables)
              for c in ("input", "output", "parameter")}
    step = (f"communication step {m.step_size:g} s only" if not m.variable_step else
            f"any communication step, RK4 substeps <= {m.max_substep:g} s")
    print(f"wrote {written.path} (FMI 2.0 Co-Simulation, {m.model_identifier}: "
          f"{counts['input']} inputs, {counts['output']} outputs, {counts['parameter']} "
          f"parameters; {step}; binary linux64, sources/ for fmpy compile)")
    print(f"  variable table: {written.directory / (m.model_identifier + '_variables.md')}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status.

    Parameters
    ----------
    argv : list of str or None
        Where to (``--out``), what (``--controller`` or ``--fmu``), how (``--precision``,
        ``--set``, ...); None: the process's arguments.

    Returns
    -------
    int
        0, or 1 when a generated controller object references malloc, calloc, free or
        printf (the size report lists them).

    Raises
    ------
    CodegenError
        For a bad option value (``--fmu``, ``--controller``, ``--precision``,
        ``--prefix``, substeps, ``--ads-gain``, ``--set``); a ValueError, so exit 2.
    """
    parser = OneLineParser.command("codegen", __doc__)
    parser.add_argument("--out", required=True, metavar="DIR", type=output_folder,
                        help="output folder")
    parser.add_argument("--fmu", default=None, metavar="controller|plant",
                        help="write an FMI 2.0 Co-Simulation FMU of the controller or of "
                             "the plant instead of the firmware C sources")
    parser.add_argument("--controller", default=None,
                        help=f"controller to export: {', '.join(CONTROLLER_CHOICES)} "
                             f"(default {CONTROLLER_CHOICES[0]})")
    parser.add_argument("--precision", default="double",
                        help="scalar type of the generated code: double or float")
    parser.add_argument("--params", metavar="FILE.toml", default=None,
                        help="rig parameters of the controller's model (default: paper rig)")
    add_allow_unusual_option(parser)
    parser.add_argument("--prefix", default="smehs", help="C prefix of all symbols and files")
    parser.add_argument("--ads-gain", type=float, default=None, metavar="K_A",
                        help="ADS gain K_a, Pa*s^2/m (default: added mass = moving mass)")
    parser.add_argument("--td-substeps", type=int, default=None, metavar="N",
                        help="substeps of every tracking differentiator per sample "
                             "(default: the controller's, 4; fewer = cheaper step)")
    parser.add_argument("--spool-model-substeps", type=int, default=None, metavar="N",
                        help="RK4 substeps of the controller's spool models per sample "
                             "(default: the controller's, 4; fewer = cheaper step)")
    parser.add_argument("--spool-model", default=None, metavar="rk4|exact",
                        help="the controller's spool models: one exact discrete step of "
                             "their linear part (the default, cheaper) or RK4 substeps")
    parser.add_argument("--fold-rig", action="store_true",
                        help="fold the controller's rig model into the C code as constants "
                             "(the default for C sources): the parameter struct keeps only "
                             "gains, limits and set-points")
    parser.add_argument("--no-fold-rig", action="store_true",
                        help="keep the controller's rig model in the parameter struct (one "
                             "field per rig parameter, tunable at run time)")
    parser.add_argument("--pressure-sensor-lag", type=float, default=None, metavar="SECONDS",
                        help="bstdndo only: the pressure transducers' first-order time "
                             "constant tau, s, which the exported controller undoes "
                             "(at most 10 sample times; default 0: ideal sensors)")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="set a controller parameter by name (repeatable), e.g. the "
                             "gains analysis/paper_experiments.py reports as tuned "
                             "(--set k4=... for bstdndo); checked by the controller's "
                             "validator")
    parser.add_argument("--plant-substeps", type=int, default=DEFAULT_SUBSTEPS, metavar="N",
                        help="RK4 substeps of the plant per 1 ms sample (the SIL plant step "
                             f"and the plant FMU; default {DEFAULT_SUBSTEPS}, as the "
                             "simulator)")
    parser.add_argument("--no-report", action="store_true",
                        help="skip compiling for the size report")
    parser.add_argument("--no-recording", action="store_true",
                        help="do not embed the recorded damping-experiment inputs")
    args = parser.parse_args(argv)
    if args.fmu not in (None, *FMU_KINDS):
        raise codegen.CodegenError(f"--fmu {args.fmu!r} is not one of {', '.join(FMU_KINDS)}")
    if args.fmu == "plant":
        given = [f"--{o.replace('_', '-')}" for o in CONTROLLER_OPTIONS
                 if getattr(args, o) not in (None, [])]
        if given:
            raise codegen.CodegenError(f"{given[0]} applies to the controller, not to "
                                       "--fmu plant")
    if args.fold_rig and args.no_fold_rig:
        raise codegen.CodegenError("--fold-rig and --no-fold-rig contradict each other")
    if args.fmu and args.fold_rig:
        raise codegen.CodegenError("--fold-rig applies to the firmware C sources, not to "
                                   f"--fmu {args.fmu} (the FMU keeps the rig parameters)")
    if args.spool_model not in (None, *SPOOL_MODELS):
        raise codegen.CodegenError(f"--spool-model {args.spool_model!r} is not one of "
                                   f"{', '.join(SPOOL_MODELS)}")
    if args.controller is None:
        args.controller = CONTROLLER_CHOICES[0]
    if args.controller not in CONTROLLER_CHOICES:
        raise codegen.CodegenError(f"--controller {args.controller!r} is not one of "
                                   f"{', '.join(CONTROLLER_CHOICES)}")
    codegen.validate_prefix(args.prefix)
    codegen.validate_precision(args.precision)
    if args.fmu and args.precision != "double":
        raise codegen.CodegenError(f"--precision {args.precision!r}: an FMU is double "
                                   "(fmi2Real)")
    if args.plant_substeps < 1:
        raise codegen.CodegenError(
            f"--plant-substeps = {args.plant_substeps} must be a positive integer")
    nominal = load_rig(args.params, args.allow_unusual)
    if args.fmu == "plant":
        return _print_fmu(fmu.plant_fmu(args.out, rig=nominal, prefix=args.prefix,
                                        plant_substeps=args.plant_substeps))
    if args.ads_gain is not None and not (math.isfinite(args.ads_gain)
                                          and args.ads_gain >= 0):
        raise codegen.CodegenError(
            f"--ads-gain = {args.ads_gain!r} Pa*s^2/m must be finite and not negative")
    discretisation = {}
    for option, value in (("td_substeps", args.td_substeps),
                          ("spool_model_substeps", args.spool_model_substeps)):
        if value is None:
            continue
        if value < 1:
            raise codegen.CodegenError(
                f"--{option.replace('_', '-')} = {value} must be a positive integer")
        discretisation[option] = value
    if args.spool_model is not None:
        discretisation["spool_model"] = args.spool_model
    if args.pressure_sensor_lag is not None:
        if args.controller != "bstdndo":
            raise codegen.CodegenError(
                f"--pressure-sensor-lag applies to --controller bstdndo only (the "
                f"{args.controller} controller has no sensor-lag option)")
        discretisation["pressure_sensor_lag"] = args.pressure_sensor_lag
    controller = exported_controller(args.controller, nominal, args.ads_gain,
                                     **discretisation)
    controller = with_settings(controller, args.set)
    if not (args.fmu or args.no_fold_rig):
        controller = fold_for_export(controller)
    if args.fmu == "controller":
        return _print_fmu(fmu.controller_fmu(controller, args.out, prefix=args.prefix,
                                             rig=nominal))
    recording = None if args.no_recording else record_damping_inputs(controller, nominal)
    gen = codegen.generate_c(controller, args.out, prefix=args.prefix,
                             precision=args.precision, rig=nominal,
                             plant_substeps=args.plant_substeps, recording=recording)
    print(f"wrote {', '.join(gen.controller_sources + gen.plant_sources + gen.headers)}")
    if args.no_report:
        return 0
    with tempfile.TemporaryDirectory(prefix="smehs_size_") as tmp:
        float_gen = None
        if gen.precision != "float":
            float_gen = codegen.generate_c(controller, Path(tmp) / "float",
                                           prefix=args.prefix, precision="float")
        report = codegen.size_report(gen, Path(tmp) / "build", float_gen)
    print(codegen.format_size_report(gen, report))
    if not codegen.CORTEX_M4F.available():
        print("  cortex-m4f: arm-none-eabi-gcc not installed, not measured")
    return 1 if any(t.forbidden for t in report.targets) else 0
