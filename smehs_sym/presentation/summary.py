"""The model summary as text: signals with units, parameters with their sources, and an
operating point."""

from __future__ import annotations

from smehs_sym.plant.model import INPUTS, OUTPUTS, STATES
from smehs_sym.plant.operating_point import OperatingPoint
from smehs_sym.plant.params import PAPER_RIG, RigParameters
from smehs_sym.presentation.parameter_docs import shared_doc
from smehs_sym.presentation.table import Table


@shared_doc
def parameter_source(rig: RigParameters, name: str) -> str:
    """Where the value of parameter ``name`` of ``rig`` comes from.

    A value that differs from the paper's rig was set by the user (a rig file or
    ``replace``), so its default's source would be wrong next to it.

    Parameters
    ----------
    {{rig}}
    name : str
        A field name.

    Returns
    -------
    str
        The default's source (:meth:`RigParameters.source`) when the value is the paper
        rig's; otherwise ``"this rig (paper rig: VALUE UNIT, SOURCE)"``.
    """
    source = rig.source(name)
    default = getattr(PAPER_RIG, name)
    if getattr(rig, name) == default:
        return source
    return f"this rig (paper rig: {default:g} {rig.unit(name)}, {source})"


@shared_doc
def format_parameters(rig: RigParameters) -> str:
    """Parameter table: name, value, unit, source.

    Parameters
    ----------
    {{rig}}

    Returns
    -------
    str
        One line per field (name, value, unit, source) under a header line, then the
        derived areas A1 and A2, m².
    """
    rows = [f"{'parameter':34s} {'value':>14s}  {'unit':12s} source"]
    for n in rig.field_names():
        rows.append(
            f"{n:34s} {getattr(rig, n):14.6g}  {rig.unit(n):12s} {parameter_source(rig, n)}"
        )
    rows.append(f"{'A1 (derived)':34s} {rig.piston_area:14.6g}  {'m^2':12s} pi/4*D^2")
    rows.append(f"{'A2 (derived)':34s} {rig.annulus_area:14.6g}  {'m^2':12s} "
                "pi/4*(D^2-d^2)")
    return "\n".join(rows)


def format_signals() -> str:
    """States, inputs and outputs of the model with units.

    Returns
    -------
    str
        One block per signal vector (states x, inputs u, outputs y): name, unit and
        description per line.
    """
    out = []
    for title, info in (("states x", STATES), ("inputs u", INPUTS), ("outputs y", OUTPUTS)):
        out.append(f"{title}:")
        for n, u, d in zip(info.names, info.units, info.descriptions):
            out.append(f"  {n:8s} [{u:6s}] {d}")
    return "\n".join(out)


def format_operating_point(op: OperatingPoint) -> str:
    """Operating point as a small text table.

    Parameters
    ----------
    op : OperatingPoint
        The steady state.

    Returns
    -------
    str
        Lines with x_L and v in mm and mm/s, f_L in kN, p1, p2 in MPa, spool
        openings (1), flows in L/min and the scaled residual.
    """
    return "\n".join([
        f"operating point: x_L = {op.position * 1e3:.1f} mm, v = {op.velocity * 1e3:.1f} mm/s,"
        f" f_L = {op.load_force / 1e3:.1f} kN",
        f"  p1   = {op.p1 / 1e6:10.4f} MPa   p2   = {op.p2 / 1e6:10.4f} MPa",
        f"  x_v1 = {op.x_v1:10.5f} [1]   x_v2 = {op.x_v2:10.5f} [1] (normalised spool "
        "positions)",
        f"  q1   = {_lpm(op.q1):10.4f} L/min q2   = {_lpm(op.q2):10.4f} L/min",
        f"  scaled residual of the steady-state equations: {op.residual:.1e}",
    ])


def _lpm(flow: float) -> float:
    """``flow`` (m³/s) in L/min rounded to the 4 printed decimals, without a "-0.0000"."""
    return round(flow * 6e4, 4) + 0.0


def signals_table() -> Table:
    """States, inputs and outputs of the model with units, as a table.

    Returns
    -------
    Table
        ``signals``: kind, name, unit, description.
    """
    rows = tuple((kind, n, u, d) for kind, info in (("state", STATES), ("input", INPUTS),
                                                    ("output", OUTPUTS))
                 for n, u, d in zip(info.names, info.units, info.descriptions))
    return Table("signals", "Signals of the model", ("kind", "name", "unit", "description"),
                 rows)


@shared_doc
def parameters_table(rig: RigParameters) -> Table:
    """The rig's parameters with units and sources, and the derived areas, as a table.

    Parameters
    ----------
    {{rig}}

    Returns
    -------
    Table
        ``parameters``: name, value (SI), unit, source.
    """
    rows = [(n, float(getattr(rig, n)), rig.unit(n), parameter_source(rig, n))
            for n in rig.field_names()]
    rows += [("piston_area", rig.piston_area, "m^2", "derived: pi/4*D^2"),
             ("annulus_area", rig.annulus_area, "m^2", "derived: pi/4*(D^2-d^2)")]
    return Table("parameters", "Rig parameters", ("name", "value", "unit", "source"),
                 tuple(rows))


def operating_point_table(op: OperatingPoint) -> Table:
    """The operating point in SI units, one quantity per row.

    Parameters
    ----------
    op : OperatingPoint
        The solved operating point.

    Returns
    -------
    Table
        ``operating_point``: quantity, value, unit.
    """
    rows = (("position", op.position, "m"), ("velocity", op.velocity, "m/s"),
            ("load_force", op.load_force, "N"), ("p1", op.p1, "Pa"), ("p2", op.p2, "Pa"),
            ("x_v1", op.x_v1, "1"), ("x_v2", op.x_v2, "1"), ("q1", op.q1, "m^3/s"),
            ("q2", op.q2, "m^3/s"), ("residual", op.residual, "1"))
    return Table("operating_point", "Operating point (steady state)",
                 ("quantity", "value", "unit"), rows,
                 ("residual: scaled residual of the steady-state equations",))
