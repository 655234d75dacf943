"""The analysis report of a rig (``make report``): every section computed, then written.

:func:`build_report` computes the sections (the slow part) from the studies of
:mod:`smehs_sym.paper` and the code generator, and writes them with
:mod:`smehs_sym.presentation.document`; ``progress`` is told what it is doing.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from matplotlib.figure import Figure

from smehs_sym import codegen
from smehs_sym.atomic import replacing_folder
from smehs_sym.linear import damping_map as dmap
from smehs_sym.linear.linearize import ka_from_added_mass
from smehs_sym.paper import damping_study as ds
from smehs_sym.paper.bode_study import bode_study, frequency_grid
from smehs_sym.paper.constants import PAPER_POINT
from smehs_sym.paper.controllers import CONTROLLERS
from smehs_sym.paper.experiments import damping_controller
from smehs_sym.paper.locus_study import (
    gain_factors,
    ka_values,
    load_values,
    locus_study,
    position_values,
)
from smehs_sym.paper.retract_damping import retract_damping_study
from smehs_sym.plant.operating_point import OperatingPoint
from smehs_sym.plant.params import RigParameters
from smehs_sym.presentation import (
    bode,
    damping_tables,
    findings,
    locus,
    narrative,
)
from smehs_sym.presentation import report_settings as rs
from smehs_sym.presentation.closed_loop_parts import (
    part_directions,
    part_energy,
    part_experiments,
    part_sensitivity,
)
from smehs_sym.presentation.document import (
    REPORT_MARKER,
    Block,
    FigureBlock,
    Finding,
    Preformatted,
    Section,
    Text,
    Unavailable,
    generated_line,
    write_report,
)
from smehs_sym.presentation.parameter_docs import shared_doc
from smehs_sym.presentation.report_settings import Progress, ReportSettings
from smehs_sym.presentation.retract_narrative import retract_conclusions
from smehs_sym.presentation.summary import format_operating_point, format_signals, parameter_source
from smehs_sym.presentation.table import Table


def _parameters_table(rig: RigParameters) -> Table:
    rows = [(n, getattr(rig, n), rig.unit(n), parameter_source(rig, n))
            for n in rig.field_names()]
    rows.append(("A1 (derived)", rig.piston_area, "m^2", "pi/4*D^2"))
    rows.append(("A2 (derived)", rig.annulus_area, "m^2", "pi/4*(D^2-d^2)"))
    return Table("parameters", "Rig parameters used (SI units, pressures gauge)",
                 ("parameter", "value", "unit", "source"), tuple(rows))


def _operating_point_table(op: OperatingPoint) -> Table:
    rows = (
        ("x_L", op.position, "m"), ("v_L", op.velocity, "m/s"), ("f_L", op.load_force, "N"),
        ("p1", op.p1, "Pa"), ("p2", op.p2, "Pa"), ("u1", op.u1, "1"), ("u2", op.u2, "1"),
        ("x_v1", op.x_v1, "1"), ("x_v2", op.x_v2, "1"), ("q1", op.q1, "m^3/s"),
        ("q2", op.q2, "m^3/s"), ("scaled residual", op.residual, "1"),
    )
    return Table("operating_point", "The paper's operating point (section 5.3), solved on "
                 "the model", ("quantity", "value", "unit"), rows)


def section_model(settings: ReportSettings, op: OperatingPoint) -> Section:
    """Parameters (with sources), signals and the operating point.

    Parameters
    ----------
    settings : ReportSettings
        The rig and its source.
    op : OperatingPoint
        The paper's operating point solved on ``settings.rig``.

    Returns
    -------
    Section
        The appendix section (anchor ``model``).
    """
    return Section("Appendix: model, parameters and operating point", "model", [
        Text(f"Parameters: {settings.rig_source}. Every value carries its unit and the "
             "source it comes from (paper Table 1, or a documented default)."),
        _parameters_table(settings.rig),
        Preformatted(format_signals()),
        Text("Operating point of the paper's active-damping experiment: rod at mid-stroke, "
             f"constant {op.load_force / 1e3:.0f} kN load, meter-out pressure held at "
             f"{op.p2 / 1e5:.0f} bar; p1 and the valve commands are solved on the model's "
             "own equations."),
        Preformatted(format_operating_point(op)),
        _operating_point_table(op),
    ])


def _figure_blocks(figs: list[tuple[str, str, Figure]]) -> list[Block]:
    return [FigureBlock(name, caption, fig) for name, caption, fig in figs]


@shared_doc
def part_bode(settings: ReportSettings, op: OperatingPoint, progress: Progress) -> list[Block]:
    """Bode diagrams, compliance resonance and loop margins (smehs_sym.paper.bode_study).

    Parameters
    ----------
    {{report_settings}}
    op : OperatingPoint
        Not used: the Bode study solves the paper's operating point on ``settings.rig``.
    progress : callable
        Not used.

    Returns
    -------
    list of Block
        Text, the Bode figures, the compliance table and the margins table (or why the
        loop could not be computed).
    """
    analysis = bode_study(settings.rig, fast=settings.fast)
    blocks: list[Block] = [
        Text("Linearisations by exact CasADi Jacobians of the plant at the paper's "
             "operating point (smehs_sym.linear.linearize); frequency responses by "
             "python-control. Magnitudes carry the channel's units."),
        *_figure_blocks(bode.figures(analysis)),
        bode.compliance_table(analysis),
    ]
    if analysis.loop_unavailable:
        blocks.append(Unavailable("closed-loop margins with BSTDNDO",
                                  analysis.loop_unavailable))
    else:
        blocks += [
            Text("The closed loop is the controller's step Function linearised at its "
                 "equilibrium (exact CasADi Jacobians) with the zero-order-hold "
                 "discretised plant linearisation: y is sampled at t_k and u(t_k) is held "
                 "over one sample, as in the simulator. It is broken at the meter-in "
                 "valve command u1: a deviation u1_in is injected at the plant's u1 and "
                 "the controller's u1 is read back with the meter-out pressure loop "
                 "closed; L = -u1_out/u1_in."),
            bode.margins_table(analysis),
            *(Text(s) for s in bode.crossing_sentences(analysis)),
            *(Text(f"{lp.name}: {lp.note}") for lp in analysis.loops),
        ]
    return blocks


@shared_doc
def part_root_locus(settings: ReportSettings, op: OperatingPoint,
                    progress: Progress) -> list[Block]:
    """Pole loci along K_a, position, load and the gains (smehs_sym.paper.locus_study).

    Parameters
    ----------
    {{report_settings}}
    op : OperatingPoint
        Not used: this part reads ``settings.rig`` and ``settings.fast`` only.
    progress : callable
        Not used.

    Returns
    -------
    list of Block
        Text, the locus figures and tables, and a line per gain value left out.
    """
    analysis = locus_study(settings.rig, fast=settings.fast)
    blocks: list[Block] = [
        Text("K_a enters the ideal ADS, p2 = p2_set + K_a*a_L, as a loop gain: the closed "
             "loop's poles are the roots of 1 + K_a*G(s), G(s) = -s^2 X_L(s)/P2(s) of the "
             "reduced meter-in model. python-control's root locus of G and the poles of "
             "the DAE linearisation at every K_a (parameter locus) agree to a largest "
             f"relative pole distance of {analysis.ka_distance:.2e}."),
        *_figure_blocks(locus.figures(analysis)),
        *locus.tables(analysis),
    ]
    if analysis.gain_unavailable:
        blocks.append(Unavailable("closed-loop poles as the backstepping gains vary",
                                  analysis.gain_unavailable))
    for sw in analysis.gain_sweeps:
        for value, reason in sw.left_out:
            short = reason if len(reason) <= 300 else reason[:297] + "..."
            blocks.append(Text(f"{sw.gain_name} = {value:g} 1/s left out of the gain "
                               f"locus: {short}"))
    return blocks


@shared_doc
def part_damping(settings: ReportSettings, op: OperatingPoint,
                 progress: Progress) -> list[Block]:
    """Damping/natural-frequency tables and the generated conclusion.

    The damping study is made at ``op``, its stages told to ``progress``.

    {{report_part}}

    Returns
    -------
    list of Block
        The headline finding, the damping, stroke, bandwidth and claims tables, the
        generated conclusions and the retracting blocks.
    """
    rig = settings.rig
    ka = [ka_from_added_mass(m, rig) for m in ds.DEFAULT_ADDED_MASSES]
    study = ds.damping_study(ka, op.position, op.load_force, op.velocity, rig,
                                  p2=op.p2, pressure_bandwidth=ds.DEFAULT_PRESSURE_BANDWIDTH)
    progress("damping: stroke study and p2-loop bandwidth sweep")
    stroke = ds.stroke_study(None, op.load_force, op.velocity, rig, p2=op.p2)
    bandwidths = [2 * math.pi * f for f in ((10, 50, 1000) if settings.fast
                                            else (10, 20, 50, 100, 1000))]
    sweep = dmap.bandwidth_sweep(bandwidths, [k for k in ka if k != 0.0][-2:] or ka,
                                    study.operating_point)
    sentences = narrative.conclusions(study, stroke)
    headline = findings.damping_finding(study)
    return [
        *([Finding("damping", headline, "locus_ka")] if headline else []),
        Text("The hydraulic mode at the paper's operating point by every route: the "
             "paper's formulas as printed and as read, the sympy closed form, the "
             "python-control reduced model, the ideal-ADS DAE and the full model with a "
             "realised p2 loop (smehs_sym.paper.damping_study, analysis/damping_table.py)."),
        damping_tables.damping_table(study),
        damping_tables.stroke_table(stroke),
        damping_tables.bandwidth_table(sweep),
        damping_tables.claims_table(),
        Text("Conclusion (generated from the numbers above):"),
        *(Text("- " + c) for c in sentences),
        *retract_damping_blocks(settings, progress),
    ]


def retract_damping_blocks(settings: ReportSettings, progress: Progress) -> list[Block]:
    """The damping analysis while retracting, beside extension (smehs-sym damping
    --direction retract), at the default retracting point and the extending table's K_a.

    Parameters
    ----------
    settings : ReportSettings
    progress : callable
        Told what is computed.

    Returns
    -------
    list of Block
    """
    progress("damping: retracting table")
    rig = settings.rig
    ka = [ka_from_added_mass(m, rig) for m in ds.DEFAULT_ADDED_MASSES]
    study = retract_damping_study(ka, rig=rig)
    return [
        Text("Retracting, the roles swap (the paper's Fig. 3): the rod side meters in "
             "through valve 2, valve 1 holds the meter-out pressure p1 and ADS acts on p1, "
             "adding the mass K_a*A1. The same routes at a retracting operating point, with "
             "the extending closed form at the same K_a beside them, and the retracting "
             "closed forms beside the paper's equations, which are printed for extension "
             "only (smehs_sym.paper.retract_damping, smehs-sym damping --direction "
             "retract)."),
        damping_tables.retract_damping_table(study),
        damping_tables.retract_forms_table(),
        Text("Both directions (generated from the numbers above):"),
        *(Text("- " + c) for c in retract_conclusions(study)),
    ]


@shared_doc
def part_codegen(settings: ReportSettings, op: OperatingPoint,
                 progress: Progress) -> list[Block]:
    """Generated C code of the damping-experiment controller and its size report.

    The C code is written into a temporary folder, removed afterwards.

    Parameters
    ----------
    {{report_settings}}
    op : OperatingPoint
        Not used.
    progress : callable
        Told each build (one line each).

    Returns
    -------
    list of Block
        Text and the size report (with ``fast``: the work-array sizes only, not compiled).
    """
    controller = damping_controller(settings.rig)
    with tempfile.TemporaryDirectory(prefix="smehs_report_codegen_") as tmp:
        gen = codegen.generate_c(controller, Path(tmp) / "c", rig=settings.rig)
        if settings.fast:
            w = gen.work
            text = (f"generated {gen.controller_name} controller '{gen.prefix}' "
                    f"({gen.precision}): {gen.n_parameters} parameters, {gen.n_states} "
                    f"states, {gen.n_references} references, {gen.n_diagnostics} "
                    f"diagnostics; work arrays sz_arg {w.sz_arg}, sz_res {w.sz_res}, "
                    f"sz_iw {w.sz_iw}, sz_w {w.sz_w} = {w.bytes(gen.real_size)} bytes "
                    "(fast settings: not compiled, no size measurement)")
        else:
            progress("code generation: compiling for the size report")
            float_gen = codegen.generate_c(controller, Path(tmp) / "float",
                                           precision="float")
            report = codegen.size_report(gen, Path(tmp) / "build", float_gen)
            text = codegen.format_size_report(gen, report)
        text = text.replace(tmp, "<temporary folder>")
    return [
        Text("The paper's damping-experiment controller (BSTDNDO, p2 regulated, ADS on), "
             "exported to C by CasADi's code generator (smehs_sym/codegen/; "
             "python codegen/generate.py --out DIR writes the full package)."),
        Preformatted(text),
    ]


#: The computed parts of the report: (title, anchor, progress label, builder).
PARTS: tuple[tuple[str, str, str, Callable[..., list[Block]]], ...] = (
    ("Damping and natural frequency of the hydraulic mode", "damping", "damping tables",
     part_damping),
    ("Bode diagrams and loop margins", "bode", "Bode diagrams", part_bode),
    ("Root loci", "root-locus", "root loci", part_root_locus),
    ("The paper's experiments, simulated", "experiments", "paper experiments (slow)",
     part_experiments),
    ("Which rig gives the paper's numbers", "sensitivity", "rig sensitivity",
     part_sensitivity),
    ("Both directions of motion", "directions", "both directions", part_directions),
    ("The energy cost of active damping", "energy", "energy study", part_energy),
    ("Code generation", "codegen", "code generation", part_codegen),
)


def _fast_bode(settings: ReportSettings) -> tuple[str, tuple[str, ...]]:
    """The fast Bode grid against the default one: the plant's peak compliance on both."""
    def peaks(fast: bool) -> list[float]:
        analysis = bode_study(settings.rig, fast=fast, loop_builder=lambda op, f: ())
        return [row[-1] for row in bode.compliance_table(analysis).rows]
    diff = max(abs(a / b - 1.0) for a, b in zip(peaks(True), peaks(False)))
    return (f"{frequency_grid(True).size} instead of {frequency_grid(False).size} frequency "
            f"points; the plant's peak compliance differs by up to {100 * diff:.2g} % from "
            "the default grid's (computed); the loop margins are not compared", ())


def _fast_locus(settings: ReportSettings) -> tuple[str, tuple[str, ...]]:
    rig = settings.rig
    return (f"{ka_values(rig, True).size} instead of {ka_values(rig, False).size} K_a "
            f"values, {position_values(rig, True).size} instead of "
            f"{position_values(rig, False).size} positions, {load_values(rig, True).size} "
            f"instead of {load_values(rig, False).size} loads, "
            f"{gain_factors(True).size} instead of {gain_factors(False).size} gain factors: "
            "coarser loci, not comparable point by point", ())


#: What the fast settings change, by section anchor: ``settings -> (label, names of the
#: figures and tables, and topics of the findings, that do not change)``; shown on every
#: other figure, table and finding of the section.
FAST_NOTES: dict[str, Callable[[ReportSettings], tuple[str, tuple[str, ...]]]] = {
    "damping": lambda s: ("the p2-loop bandwidth sweep at fewer bandwidths",
                          ("damping_vs_ka", "damping_vs_stroke", "paper_equations_check",
                           "damping_vs_ka_retract", "retract_forms", "damping")),
    "bode": _fast_bode,
    "root-locus": _fast_locus,
    "experiments": lambda s: (f"RK4 instead of CVODES, a {rs.FAST_TRACKING:g} s tracking run, "
                              "the builders' gains untuned, no mismatch rows, "
                              f"{min(s.mc_runs, rs.FAST_MC_RUNS)} Monte-Carlo rigs: not "
                              "comparable with the default report", ()),
    "sensitivity": lambda s: (f"a {len(rs.FAST_SENSITIVITY['bulk_moduli'])} x "
                              f"{len(rs.FAST_SENSITIVITY['dead_volumes'])} grid, interpreted "
                              "plant: not comparable with the default report", ()),
    "directions": lambda s: (", ".join(CONTROLLERS[n].label for n in rs.FAST_DIRECTIONS)
                             + " only", ()),
    "energy": lambda s: (f"BSTDNDO at {len(rs.FAST_ENERGY_MASSES)} K_a values, one p2, the "
                         "load drop only: not comparable with the default report", ()),
}


def _fast_labelled(blocks: list[Block], label: str, unchanged: tuple[str, ...]
                   ) -> list[Block]:
    """``blocks`` with the fast-mode label on each figure and table that it changes."""
    tag = f"fast mode: {label}"
    out: list[Block] = [Text(f"Fast mode (--fast): {label}.")]
    for b in blocks:
        if isinstance(b, FigureBlock) and b.name not in unchanged:
            b = replace(b, caption=f"{b.caption} [{tag}]")
        elif isinstance(b, Table) and b.name not in unchanged:
            b = replace(b, notes=(*b.notes, tag))
        elif isinstance(b, Finding) and b.topic not in unchanged:
            b = replace(b, text=f"{b.text} [fast mode]")
        out.append(b)
    return out


COMPARISON_TABLES = ("paper_comparison",)
"""Tables moved from their section into the comparison with the paper, right after the
summary."""


def build_sections(settings: ReportSettings, progress: Progress) -> list[Section]:
    """Compute every section of the report (the slow part).

    The comparison with the paper comes first, then the computed parts (:data:`PARTS`),
    then the model, parameters and operating point as an appendix; with the fast
    settings every figure and table they change is labelled (:data:`FAST_NOTES`).

    Parameters
    ----------
    settings : ReportSettings
        The rig and how thoroughly.
    progress : callable
        Told what is being computed (one line each).

    Returns
    -------
    list of Section
        The sections in reading order.

    Raises
    ------
    OperatingPointError
        If the rig cannot hold the paper's operating point.
    """
    progress("operating point")
    op = PAPER_POINT.solve(settings.rig)
    progress(f"operating point: x_L = {op.position * 1e3:.4g} mm, v_L = {op.velocity:g} m/s,"
             f" f_L = {op.load_force / 1e3:.4g} kN -> p1 = {op.p1 / 1e6:.6g} MPa, p2 = "
             f"{op.p2 / 1e6:.6g} MPa, u1 = {op.u1:.4g}, u2 = {op.u2:.4g}")
    parts = []
    for title, anchor, what, builder in PARTS:
        progress(f"{what} ...")
        blocks = builder(settings, op, progress)
        if settings.fast and anchor in FAST_NOTES:
            blocks = _fast_labelled(blocks, *FAST_NOTES[anchor](settings))
        parts.append(Section(title, anchor, blocks))
    lead = Section("The paper's results and ours", "paper-comparison", [])
    for sec in parts:
        moved = [b for b in sec.blocks if isinstance(b, Table) and b.name in COMPARISON_TABLES]
        if moved:
            sec.blocks[:] = [b for b in sec.blocks if not any(b is m for m in moved)]
            lead.blocks += [Text(f"From the section '{sec.title}' (how the runs were "
                                 "made, the figures and every controller are there)."),
                            *moved]
    return ([lead] if lead.blocks else []) + parts + [section_model(settings, op)]


def build_report(out: Path, settings: ReportSettings, progress: Progress) -> None:
    """Compute and write the report to ``out``, replacing an earlier report as a whole.

    The report is assembled in a temporary folder next to ``out`` and renamed into place
    only when complete (:func:`smehs_sym.atomic.replacing_folder`): a failure leaves the
    previous report (or nothing), never a half-written one. A folder that is not a
    report (no :data:`~smehs_sym.presentation.document.REPORT_MARKER`) is never replaced.

    Parameters
    ----------
    out : Path
        The report folder (``index.html``, ``index.md``, ``figures/``, ``tables/``).
    settings : ReportSettings
        The rig and how thoroughly.
    progress : callable
        Told what is being computed (one line each).

    Raises
    ------
    OSError
        If ``out`` is not a folder, holds files that are not a report, or cannot be
        written (before anything is computed).
    """
    with replacing_folder(out, marker=REPORT_MARKER, owner="a smehs-sym report") as tmp:
        sections = build_sections(settings, progress)
        progress("writing figures and tables")
        mode = ("fast settings (fewer points, shorter runs: for tests)" if settings.fast
                else "default settings")
        head = [generated_line(mode), f"Parameters: {settings.rig_source}."]
        write_report(sections, head, tmp, order=findings.TOPICS)
