"""The damping analysis while retracting: every route side by side, beside extension.

Retracting, the rod side meters in (valve 2) and valve 1 holds the meter-out pressure
p1; ADS raises p1 as the rod decelerates (added mass K_a·A1). :func:`retract_damping_study`
puts side by side, per K_a, at a retracting operating point: the retracting forms of the
paper's eqs. (9)·(15) and (10)·(16) (chamber 2's A2, V2, K_c2; new, the paper prints
extension only; :mod:`smehs_sym.paper.derivation_retract`), the sympy closed form with
the linearised coefficients, the python-control reduced model, the ideal-ADS DAE and the
full model with a realised p1 loop (:mod:`smehs_sym.linear.retract`), and, for the
comparison, the extending closed form at the same K_a at the mirrored extending point
(same position, speed and meter-out pressure). Data only; the sentences are
:func:`smehs_sym.presentation.retract_narrative.retract_conclusions`.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp

from smehs_sym.docstrings import fill_from
from smehs_sym.linear import linearize
from smehs_sym.linear import retract as lr
from smehs_sym.linear.damping_map import as_axis
from smehs_sym.linear.linearize import KA_UNIT
from smehs_sym.linear.modes import analyze_damping
from smehs_sym.paper import derivation as dv
from smehs_sym.paper import derivation_retract as dr
from smehs_sym.paper.constants import PAPER_POINT
from smehs_sym.paper.damping_study import (
    DEFAULT_PRESSURE_BANDWIDTH,
    OP_DOCS,
    RouteModes,
    _friction_slope_function,
    chamber_volume_values,
    closed_form_mode,
    default_ka_values,
    disagreements,
    route_modes_doc,
    route_values,
)
from smehs_sym.paper.scenarios import RETRACTING_DROP_LOAD
from smehs_sym.plant.operating_point import (
    OperatingPoint,
    solve_operating_point,
    solve_retracting_operating_point,
)
from smehs_sym.plant.params import PAPER_RIG, RigParameters


@dataclass(frozen=True)
class RetractConditions:
    """A retracting operating point.

    Attributes
    ----------
    position : float
        Rod position, m.
    velocity : float
        Rod velocity, m/s (≤ 0).
    load_force : float
        Load force opposing extension, N (negative resists the retraction).
    p1 : float
        Meter-out (cap-side) pressure, Pa (gauge).
    """

    position: float
    velocity: float
    load_force: float
    p1: float


RETRACT_POINT = RetractConditions(position=PAPER_POINT.position, velocity=-0.02,
                                  load_force=RETRACTING_DROP_LOAD, p1=PAPER_POINT.p2)
"""The default retracting point: the §5.3 point mirrored — mid-stroke, retracting at
20 mm/s against the 30 kN of the retracting load drop, p1 held at 25 bar."""


@dataclass(frozen=True)
class RetractCoefficients:
    """Numbers for :data:`~smehs_sym.paper.derivation_retract.RETRACT_COEFFICIENTS`, from
    the CasADi model.

    Attributes
    ----------
    K_q2 : float
        Valve 2's flow gain ∂q2/∂x_v2 (exact Jacobian), m³/s.
    K_c2 : float
        Valve 2's flow-pressure coefficient −∂q2/∂p2, m³/(s·Pa).
    C_i : float
        Cross-port leakage coefficient, m³/(s·Pa).
    A_1, A_2 : float
        Piston and annulus areas, m².
    beta_e : float
        Bulk modulus, Pa.
    V_2 : float
        Rod-side volume at the position (the model's), m³.
    m : float
        Moving mass, kg.
    b : float
        Slope of the model's friction at the operating velocity, N·s/m.
    """

    K_q2: float
    K_c2: float
    C_i: float
    A_1: float
    A_2: float
    beta_e: float
    V_2: float
    m: float
    b: float

    def arguments(self, ka: float | np.ndarray) -> tuple:
        """Arguments of the retracting evaluators, K_a last.

        Parameters
        ----------
        ka : float or np.ndarray
            K_a, Pa·s²/m.

        Returns
        -------
        tuple
        """
        return (self.K_q2, self.K_c2, self.C_i, self.A_1, self.A_2, self.beta_e, self.V_2,
                self.m, self.b, ka)


@fill_from(OP_DOCS)
def retract_coefficients(op: OperatingPoint) -> RetractCoefficients:
    """The linearised coefficients of the retracting equations at ``op``.

    {{retract_op}}

    Returns
    -------
    RetractCoefficients
    """
    rig = op.rig
    vc = linearize.valve_coefficients(op)
    _, v2 = chamber_volume_values(op.position, rig)
    b = float(_friction_slope_function()(op.velocity, rig.to_vector()))
    return RetractCoefficients(
        K_q2=vc.flow_gain_2, K_c2=vc.flow_pressure_2, C_i=rig.cross_port_leakage,
        A_1=rig.piston_area, A_2=rig.annulus_area, beta_e=rig.bulk_modulus, V_2=v2,
        m=rig.moving_mass, b=b)


@fill_from(OP_DOCS)
def retract_closed_form_mode(op: OperatingPoint, ka: float) -> tuple[float, float, float]:
    """(ω, ζ, σ) of the retracting sympy closed form (ADS on p1; ka = 0: p1 held).

    {{retract_op}}
    ka : float
        K_a, Pa·s²/m.

    Returns
    -------
    tuple of float
        ω (rad/s), ζ, σ (1/s).
    """
    ka = lr.check_ka_retract(ka, op.rig)
    w, z, d = dr.derive_retract().evaluator("ads")(*retract_coefficients(op).arguments(ka))
    return float(w), float(z), float(d)


@functools.cache
def _form_functions():
    """The new retracting forms (13), (14) (b = C_i = 0) as numpy functions of
    (K_c2, A2, β, V2, m, m_a)."""
    forms = {f.label: f.form for f in dr.retract_forms()}
    args = (dr.K_c2, dv.A_2, dv.beta_e, dv.V_2, dv.m, dv.m_a)
    return tuple(sp.lambdify(args, forms[k].rhs, "numpy") for k in ("(13)", "(14)"))


@fill_from({"route_modes": route_modes_doc(
    "Retracting ", "reduced retracting model, −K_a·a_L fed back to p1", "p1", "1",
    "Where it is not the hydraulic mode it is the one that limits the loop.")})
@dataclass(frozen=True)
class RetractDampingRow(RouteModes):
    """All routes at one K_a while retracting (SI units).

    Attributes
    ----------
    ka : float
        K_a, Pa·s²/m.
    added_mass : float
        m_a = K_a·A1, kg (what ADS on p1 adds).
    omega_form, zeta_form : float
        The retracting forms of eqs. (9)/(13), (10)/(14): A2·√(β/(V2(m + m_a))) and
        K_c2/(2A2)·√(β(m + m_a)/V2) (new; b = C_i = 0).
    {{route_modes}}
    omega_extend, zeta_extend : float
        Extending sympy closed form at the same K_a (added mass K_a·A2) at the mirrored
        extending point.
    disagreements : tuple of (str, float)
        (column, relative difference to the ideal-ADS DAE) beyond 1 %.
    """

    ka: float
    added_mass: float
    omega_form: float
    zeta_form: float
    omega_extend: float
    zeta_extend: float
    disagreements: tuple[tuple[str, float], ...]


_COMPARED = (
    ("omega_form", "omega_dae"), ("omega_sympy", "omega_dae"),
    ("omega_reduced", "omega_dae"), ("omega_full", "omega_dae"),
    ("zeta_form", "zeta_dae"), ("zeta_sympy", "zeta_dae"), ("zeta_reduced", "zeta_dae"),
    ("zeta_full", "zeta_dae"), ("decay_sympy", "decay_dae"), ("decay_full", "decay_dae"),
)


@dataclass(frozen=True)
class RetractDampingStudy:
    """The retracting comparison at one operating point, over K_a.

    Attributes
    ----------
    rows : tuple of RetractDampingRow
    operating_point : OperatingPoint
        The retracting point (velocity ≤ 0, p1 the meter-out pressure).
    coefficients : RetractCoefficients
    extend_point : OperatingPoint
        The mirrored extending point of the comparison columns: same position, speed
        −velocity, the paper's 50 kN load, p2 equal to this p1.
    volume_cap : float
        V1 at the position, m³ (for the A²/V comparison of the two directions).
    pressure_bandwidth : float
        ω_p of the full-model p1 loop, rad/s.
    """

    rows: tuple[RetractDampingRow, ...]
    operating_point: OperatingPoint
    coefficients: RetractCoefficients
    extend_point: OperatingPoint
    volume_cap: float
    pressure_bandwidth: float


def retract_damping_study(
    ka_values: Sequence[float] | None = None, position: float = RETRACT_POINT.position,
    load: float = RETRACT_POINT.load_force, velocity: float = RETRACT_POINT.velocity,
    rig: RigParameters = PAPER_RIG, *, p1: float = RETRACT_POINT.p1,
    pressure_bandwidth: float = DEFAULT_PRESSURE_BANDWIDTH,
) -> RetractDampingStudy:
    """All retracting routes side by side over K_a (defaults: :data:`RETRACT_POINT`).

    Parameters
    ----------
    ka_values : sequence of float, optional
        K_a in Pa·s²/m; default the extending table's, :data:`DEFAULT_ADDED_MASSES`
        over A2 (so both tables have the same K_a; retracting it adds K_a·A1).
    position, load, velocity, p1 : float
        Retracting operating point: m, N, m/s (≤ 0), Pa.
    rig : RigParameters
    pressure_bandwidth : float
        ω_p of the full-model p1 loop, rad/s.

    Returns
    -------
    RetractDampingStudy

    Raises
    ------
    OperatingPointError, ValueError
        On a point that cannot exist (velocity > 0, p1 outside [p_0, p_s), a load the
        rod side cannot hold) or a bad K_a or bandwidth.
    """
    if ka_values is None:
        ka_values = default_ka_values(rig)
    kas = [lr.check_ka_retract(float(k), rig) for k in as_axis("ka_values", ka_values,
                                                                  KA_UNIT)]
    bw = linearize.check_bandwidth(pressure_bandwidth)
    op = solve_retracting_operating_point(position, velocity, load, p1, rig)
    lr.pressure_loop_gain_retract(op, bw)
    coeff = retract_coefficients(op)
    ext = solve_operating_point(position, -velocity, PAPER_POINT.load_force, p1, rig)
    w_fn, z_fn = _form_functions()
    rows = []
    for ka in kas:
        m_a = lr.added_mass_retract(ka, rig)
        form = (coeff.K_c2, coeff.A_2, coeff.beta_e, coeff.V_2, coeff.m, m_a)
        hs = lr.HYDRAULIC_STATES
        red = analyze_damping(lr.retract_model_with_ads(op, ka), hydraulic_states=hs)
        dae = analyze_damping(lr.ideal_ads_retract_model(op, ka), hydraulic_states=hs)
        full = analyze_damping(lr.full_ads_retract_model(op, ka=ka, bandwidth=bw),
                               hydraulic_states=hs)
        # m + K_a·A1 > 0 implies m + K_a·A2 > 0 (A1 > A2): the extending form exists.
        w_e, z_e, _ = closed_form_mode(ext, ka)
        values = {
            "omega_form": float(w_fn(*form)), "zeta_form": float(z_fn(*form)),
            **route_values(retract_closed_form_mode(op, ka), red.hydraulic, dae.hydraulic,
                           full),
        }
        rows.append(RetractDampingRow(ka=ka, added_mass=m_a, omega_extend=w_e,
                                      zeta_extend=z_e,
                                      disagreements=disagreements(values, _COMPARED),
                                      **values))
    v1, _ = chamber_volume_values(position, rig)
    return RetractDampingStudy(tuple(rows), op, coeff, ext, v1, bw)
