"""Tables of the damping study (:mod:`smehs_sym.paper.damping_study`) and their formats.

(1) the hydraulic mode versus K_a by every route, with a flag wherever a route differs
from the ideal-ADS DAE by more than 1 %; (2) ω_h, ζ_h over the stroke; (3) ADS realised
through p2 loops of several bandwidths; (4) the paper's equations as printed versus the
derivation; while retracting, (1) with the extending closed form beside it and the
retracting forms beside the paper's equations.
"""

from __future__ import annotations

import functools
import math

import sympy as sp

from smehs_sym.linear.linearize import KA_UNIT
from smehs_sym.paper import derivation, derivation_retract
from smehs_sym.paper.damping_study import DampingStudy, StrokeStudy
from smehs_sym.paper.retract_damping import RetractDampingStudy
from smehs_sym.presentation.table import Column, Table

_SHORT = {
    "omega_eq15": "w(9,15)", "omega_eq13": "w(13)", "omega_sympy": "w sympy",
    "omega_reduced": "w reduced", "omega_full": "w full", "zeta_eq16": "z(10,16)",
    "zeta_eq14": "z(14)", "zeta_sympy": "z sympy", "zeta_reduced": "z reduced",
    "zeta_full": "z full", "decay_sympy": "s sympy", "decay_full": "s full",
}


def _route_columns(loop: str) -> tuple[Column, ...]:
    """The sympy, reduced, DAE and full-model columns of a damping table; ``loop`` names
    the regulated pressure of the full model ("p2" extending, "p1" retracting)."""
    return (
        Column("omega_sympy", "w sympy", "rad/s"), Column("zeta_sympy", "z sympy", "1"),
        Column("omega_reduced", "w reduced (ctrl)", "rad/s"),
        Column("zeta_reduced", "z reduced (ctrl)", "1"),
        Column("omega_dae", "w ideal-ADS DAE", "rad/s"),
        Column("zeta_dae", "z ideal-ADS DAE", "1"),
        Column("decay_dae", "z*w ideal", "1/s"),
        Column("omega_full", f"w full+{loop} loop", "rad/s"),
        Column("zeta_full", f"z full+{loop} loop", "1"),
        Column("decay_full", "z*w full", "1/s"),
        Column("full_stable", "full stable", ""),
        Column("omega_full_least", "w least-damped pair, full", "rad/s"),
        Column("zeta_full_least", "z least-damped pair, full", "1"),
    )


def _flagged_rows(rows: tuple, cols: tuple[Column, ...],
                  short: dict[str, str]) -> list[tuple]:
    """Table rows: the values of every column but the last, then the disagreement flags
    (``short`` names the columns; a column it lacks is named by its key)."""
    out = []
    for r in rows:
        flag = "; ".join(f"{short.get(k, k)} {100 * v:+.3g}%" for k, v in r.disagreements)
        out.append(tuple(getattr(r, c.key) for c in cols[:-1]) + (flag,))
    return out


def damping_table(study: DampingStudy) -> Table:
    """Table (1): all routes per K_a.

    Parameters
    ----------
    study : DampingStudy
        The damping study at one operating point
        (:func:`smehs_sym.paper.damping_study.damping_study`).

    Returns
    -------
    Table
        ``damping_vs_ka``: per K_a (Pa·s²/m) and added mass (kg), the natural frequencies
        (rad/s), damping ratios (1) and decay rates (1/s) of every route, and a flag where
        a route differs from the ideal-ADS DAE by more than 1 %.
    """
    cols = (
        Column("ka", "K_a", KA_UNIT), Column("added_mass", "m_a=K_a*A2 (paper K_a)", "kg"),
        Column("omega_eq15", "w eq.(9)*(15)", "rad/s"),
        Column("zeta_eq16", "z eq.(10)*(16)", "1"),
        Column("omega_eq13", "w eq.(13) as printed", "rad/s"),
        Column("zeta_eq14", "z eq.(14) as printed", "1"),
        *_route_columns("p2"),
        Column("flag", "differs from DAE by >1 % (relative)", ""),
    )
    rows = _flagged_rows(study.rows, cols, _SHORT)
    op = study.operating_point
    c = study.coefficients
    notes = (
        f"operating point: x_L = {op.position:.4g} m, v = {op.velocity:.4g} m/s, "
        f"f_L = {op.load_force:.4g} N, p2 = {op.p2:.4g} Pa, p1 = {op.p1:.6g} Pa",
        f"K_c (valve 1, exact Jacobian, feeds the eq. and sympy columns) = {c.K_c:.6g} "
        f"m^3/(s*Pa); K_q = {c.K_q:.6g} m^3/s; V1 = {c.V_1:.6g} m^3; b = {c.b:.6g} N*s/m",
        f"K_a in SI: p2 = p2_set + K_a*a_L, [K_a] = {KA_UNIT} = kg/m^2; the paper adds "
        f"K_a to m as a mass: m_a = K_a*A2 (A2 = {op.rig.annulus_area:.6g} m^2)",
        f"full model: p2 loop of bandwidth {study.pressure_bandwidth:.6g} rad/s "
        f"({study.pressure_bandwidth / (2 * math.pi):.4g} Hz) on valve 2, u1 held",
        "w = natural frequency, z = damping ratio, z*w = decay rate of the hydraulic mode",
    )
    return Table("damping_vs_ka", "Hydraulic mode versus K_a (routes side by side)", cols,
                 tuple(rows), notes)


def stroke_table(stroke: StrokeStudy) -> Table:
    """Table (2): ω_h, ζ_h over the stroke.

    Parameters
    ----------
    stroke : StrokeStudy
        The stroke study (:func:`smehs_sym.paper.damping_study.stroke_study`).

    Returns
    -------
    Table
        ``damping_vs_stroke``: per position x_L (m), the chamber volumes (m³), natural
        frequencies (rad/s) and damping ratios (1); the notes give the minima.
    """
    cols = (
        Column("position", "x_L", "m"), Column("V1", "V1", "m^3"), Column("V2", "V2", "m^3"),
        Column("omega_single", "w single (p2 held)", "rad/s"),
        Column("zeta_single", "z single", "1"), Column("omega_eq9", "w eq.(9)", "rad/s"),
        Column("omega_two", "w two-chamber", "rad/s"), Column("zeta_two", "z two", "1"),
        Column("omega_two_lossless", "w two lossless", "rad/s"),
    )
    rows = tuple(tuple(getattr(r, c.key) for c in cols) for r in stroke.rows)
    notes = (
        f"minimum single-chamber w = {stroke.min_single_omega:.6g} rad/s at x_L = "
        f"{stroke.min_single_position:.6g} m",
        f"minimum two-chamber w = {stroke.min_two_omega:.6g} rad/s at x_L = "
        f"{stroke.min_two_position:.6g} m",
        f"f_L = {stroke.load:.4g} N, v = {stroke.velocity:.4g} m/s, p2 = {stroke.p2:.4g} Pa;"
        " two-chamber: valve 2 at its fixed steady opening",
    )
    return Table("damping_vs_stroke", "Hydraulic mode over the stroke", cols, rows, notes)


def bandwidth_table(rows_in) -> Table:
    """Table (3): ADS realised through a p2 loop of bandwidth ω_p.

    Parameters
    ----------
    rows_in : sequence of BandwidthRow
        Rows of :func:`smehs_sym.linear.damping_map.bandwidth_sweep`.

    Returns
    -------
    Table
        ``ads_p2_loop_bandwidth``: per bandwidth ω_p (rad/s) and added mass (kg), the
        frequencies (rad/s) and damping ratios (1) of routes (b), (c) and (a).
    """
    cols = (
        Column("bandwidth", "w_p", "rad/s"), Column("added_mass", "m_a", "kg"),
        Column("omega_loop", "w loop (b)", "rad/s"), Column("zeta_loop", "z loop (b)", "1"),
        Column("omega_full", "w full (c)", "rad/s"), Column("zeta_full", "z full (c)", "1"),
        Column("full_stable", "full stable", ""),
        Column("omega_ideal", "w ideal (a)", "rad/s"), Column("zeta_ideal", "z ideal (a)", "1"),
    )
    rows = tuple(tuple(getattr(r, c.key) for c in cols) for r in rows_in)
    return Table("ads_p2_loop_bandwidth", "ADS through a p2 loop of finite bandwidth", cols,
                 rows,
                 ("(b): valve 2 without spool dynamics; (c): full model with both valves' "
                  "dynamics; (a): p2 = p2_set + K_a*a_L exactly",))


def claims_table() -> Table:
    """Table (4): the paper's equations, as printed and as read, against the derivation.

    Returns
    -------
    Table
        ``paper_equations_check``: per equation label, whether it holds as printed and as
        read, and the remark.
    """
    remarks = {c.label: c.remark for c in derivation.paper_claims()}
    cols = (Column("label", "eq.", ""), Column("printed", "holds as printed", ""),
            Column("read", "holds as read", ""), Column("remark", "remark", ""))
    rows = tuple((c.label, c.holds_as_printed, c.holds_as_read, remarks[c.label])
                 for c in derivation.check_paper_claims())
    return Table("paper_equations_check",
                 "The paper's eqs. (8)-(16) against the sympy derivation (b = C_i = 0)",
                 cols, rows)


def format_conclusions(sentences: tuple[str, ...], fmt: str) -> str:
    """The conclusions as a list, as ``text`` or ``markdown``.

    Parameters
    ----------
    sentences : tuple of str
        The generated conclusions.
    fmt : str
        ``"markdown"`` for a bold heading; anything else gives the text heading.

    Returns
    -------
    str
        A heading and one ``- sentence`` line per conclusion.
    """
    head = "**Conclusions**\n" if fmt == "markdown" else "Conclusions\n===========\n"
    return head + "\n".join(f"- {s}" for s in sentences)


READABLE = ("text", "markdown")
"""The formats of :func:`format_all`; JSON and CSV are :mod:`smehs_sym.presentation.output`'s."""


def format_all(tables: list[Table], sentences: tuple[str, ...], fmt: str) -> str:
    """All tables and the conclusions, as ``text`` or ``markdown``.

    Parameters
    ----------
    tables : list of Table
        The tables, in order.
    sentences : tuple of str
        The generated conclusions (last).
    fmt : str
        ``"text"`` or ``"markdown"`` (:data:`READABLE`).

    Returns
    -------
    str
        The tables and conclusions separated by blank lines, newline-terminated.

    Raises
    ------
    ValueError
        If ``fmt`` is not one of :data:`READABLE`.
    """
    if fmt not in READABLE:
        raise ValueError(f"format = {fmt!r} is not one of {READABLE} (JSON and CSV: "
                         "smehs_sym.presentation.output)")
    parts = [t.format(fmt).rstrip("\n") for t in tables] + [format_conclusions(sentences, fmt)]
    return "\n\n".join(parts) + "\n"


def retract_damping_table(study: RetractDampingStudy) -> Table:
    """The retracting table: all routes per K_a, beside the extending closed form.

    Parameters
    ----------
    study : RetractDampingStudy
        From :func:`smehs_sym.paper.retract_damping.retract_damping_study`.

    Returns
    -------
    Table
    """
    cols = (
        Column("ka", "K_a", KA_UNIT), Column("added_mass", "m_a=K_a*A1", "kg"),
        Column("omega_form", "w A2*sqrt(beta/(V2(m+m_a))) (new)", "rad/s"),
        Column("zeta_form", "z K_c2/(2A2)*sqrt(beta(m+m_a)/V2) (new)", "1"),
        *_route_columns("p1"),
        Column("omega_extend", "w extending, same K_a", "rad/s"),
        Column("zeta_extend", "z extending, same K_a", "1"),
        Column("flag", "differs from DAE by >1 % (relative)", ""),
    )
    rows = _flagged_rows(study.rows, cols, _SHORT_RETRACT)
    op, ext, c = study.operating_point, study.extend_point, study.coefficients
    notes = (
        f"retracting point: x_L = {op.position:.4g} m, v = {op.velocity:.4g} m/s, "
        f"f_L = {op.load_force:.4g} N, p1 = {op.p1:.4g} Pa (meter-out, held by valve 1), "
        f"p2 = {op.p2:.6g} Pa (meter-in)",
        f"K_c2 (valve 2, exact Jacobian) = {c.K_c2:.6g} m^3/(s*Pa); K_q2 = {c.K_q2:.6g} "
        f"m^3/s; V2 = {c.V_2:.6g} m^3; b = {c.b:.6g} N*s/m",
        f"ADS on p1: p1 = p1_set - K_a*a_L adds m_a = K_a*A1 (A1 = {c.A_1:.6g} m^2, "
        f"{c.A_1 / c.A_2:.4g} times the K_a*A2 it adds extending)",
        f"full model: p1 loop of bandwidth {study.pressure_bandwidth:.6g} rad/s on valve 1, "
        "u2 held",
        f"extending columns: sympy closed form at x_L = {ext.position:.4g} m, v = "
        f"{ext.velocity:.4g} m/s, f_L = {ext.load_force:.4g} N, p2 = {ext.p2:.4g} Pa",
        "the 'new' columns are the paper's eqs. (9)/(13), (10)/(14) with chamber 2's "
        "A2, V2, K_c2: the paper prints extension only",
    )
    return Table("damping_vs_ka_retract",
                 "Hydraulic mode versus K_a while retracting (routes side by side)", cols,
                 tuple(rows), notes)


_SHORT_RETRACT = {**_SHORT, "omega_form": "w new form", "zeta_form": "z new form"}


def retract_forms_table() -> Table:
    """The retracting closed forms beside the paper's (extending) equations.

    Returns
    -------
    Table
        Per eq. (9), (10), (13)–(16): the retracting form, whether it is new, whether it
        equals the retracting sympy derivation, whether the paper's print does.
    """
    cols = (Column("label", "eq.", ""), Column("form", "retracting form (b = C_i = 0)", ""),
            Column("new", "new (not in the paper)", ""),
            Column("holds", "= sympy derivation", ""),
            Column("printed", "paper's print holds", ""), Column("remark", "remark", ""))
    rows = tuple((f.label, f"{sp.sstr(f.form.lhs)} = {sp.sstr(f.form.rhs)}", f.new,
                  f.holds, f.holds_as_printed, f.remark)
                 for f in derivation_retract.retract_forms())
    return Table("retract_forms",
                 "Retracting closed forms beside the paper's eqs. (9)-(16)", cols, rows,
                 ("m_a = K_a*A1 (ADS on p1); K_c2 = -dq2/dp2 of valve 2, V2 the rod-side "
                  "volume",))




def readable(tables: list[Table], sentences: tuple[str, ...]) -> dict:
    """:func:`format_all` by format, for :func:`smehs_sym.cli.output.emit`.

    Parameters
    ----------
    tables : list of Table
        The tables.
    sentences : tuple of str
        The conclusions.

    Returns
    -------
    dict
        ``"text"`` and ``"markdown"`` to a function returning that text.
    """
    return {f: functools.partial(format_all, tables, sentences, f) for f in READABLE}
