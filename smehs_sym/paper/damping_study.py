"""The paper's §2 damping claims against the model: every route side by side.

The comparison study (:func:`damping_study`) puts side by side, per K_a: the paper's
printed formulas, the sympy closed form (:mod:`smehs_sym.paper.derivation`, fed with the
linearised coefficients of the CasADi model), the python-control reduced model, the
ideal-ADS DAE and the full model with a realised pressure loop; :func:`stroke_study`
gives ω_h, ζ_h over the stroke. Both return frozen dataclasses of numbers; the sentences
that state what they show are :func:`smehs_sym.presentation.narrative.conclusions`.
"""

from __future__ import annotations

import functools
import inspect
import math
from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np
import sympy as sp
from scipy.optimize import minimize_scalar

from smehs_sym.docstrings import fill_from
from smehs_sym.linear import linearize
from smehs_sym.linear.damping_map import as_axis
from smehs_sym.linear.linearize import KA_UNIT
from smehs_sym.linear.modes import (
    DampingAnalysis,
    Mode,
    analyze_damping,
    hydraulic_modes,
    least_damped_pair,
)
from smehs_sym.paper import derivation
from smehs_sym.paper.constants import PAPER_POINT
from smehs_sym.plant.model import SymbolicParameters, chamber_volumes, friction_force
from smehs_sym.plant.operating_point import OperatingPoint, solve_operating_point
from smehs_sym.plant.params import PAPER_RIG, RigParameters

DISAGREEMENT = 0.01
"""Relative difference above which two routes are flagged as disagreeing (1 %)."""


@dataclass(frozen=True)
class LinearCoefficients:
    """Numbers for the symbols of :mod:`smehs_sym.paper.derivation`, from the CasADi model.

    K_q, K_c: exact Jacobian of valve 1's orifice flow (with null leakage); V1 from the
    model's chamber volumes; b: slope of the model's friction at the operating
    velocity (the viscous b when Coulomb friction is off); the rest from the rig.
    All SI (:data:`smehs_sym.paper.derivation.COEFFICIENT_UNITS`).

    Attributes
    ----------
    K_q : float
        Flow gain ∂q1/∂x_v1 of valve 1, m³/s per unit opening.
    K_c : float
        Flow-pressure coefficient −∂q1/∂p1 of valve 1, m³/(s·Pa).
    C_i : float
        Cross-port leakage coefficient, m³/(s·Pa).
    A_1 : float
        Piston (cap-side) area, m².
    A_2 : float
        Annulus (rod-side) area, m².
    beta_e : float
        Effective bulk modulus, Pa.
    V_1 : float
        Cap-side chamber volume at the operating point, m³.
    m : float
        Moving mass, kg.
    b : float
        Friction slope ∂F_f/∂v at the operating velocity, N·s/m.
    """

    K_q: float
    K_c: float
    C_i: float
    A_1: float
    A_2: float
    beta_e: float
    V_1: float
    m: float
    b: float

    def arguments(self, ka: float | np.ndarray) -> tuple:
        """Arguments in the order of :data:`smehs_sym.paper.derivation.COEFFICIENTS`.

        Parameters
        ----------
        ka : float or numpy.ndarray
            ADS gain K_a, Pa·s²/m (the last argument).

        Returns
        -------
        tuple
            ``(K_q, K_c, C_i, A_1, A_2, beta_e, V_1, m, b, ka)``.
        """
        return (self.K_q, self.K_c, self.C_i, self.A_1, self.A_2, self.beta_e, self.V_1,
                self.m, self.b, ka)


@functools.cache
def _friction_slope_function() -> ca.Function:
    v = ca.SX.sym("v")
    p = ca.SX.sym("p", len(RigParameters.field_names()))
    return ca.Function("friction_slope", [v, p],
                       [ca.jacobian(friction_force(v, SymbolicParameters(p)), v)])


@functools.cache
def _volume_function() -> ca.Function:
    x = ca.SX.sym("x")
    p = ca.SX.sym("p", len(RigParameters.field_names()))
    v1, v2 = chamber_volumes(x, SymbolicParameters(p))
    return ca.Function("chamber_volumes", [x, p], [v1, v2])


def chamber_volume_values(position: float, rig: RigParameters) -> tuple[float, float]:
    """(V1, V2) in m³ at ``position``, from the model's own volume equations.

    Parameters
    ----------
    position : float
        Rod position x_L, m.
    rig : RigParameters
        The rig.

    Returns
    -------
    tuple of float
        ``(V1, V2)``, m³.
    """
    v1, v2 = _volume_function()(position, rig.to_vector())
    return float(v1), float(v2)


OP_DOCS = {
    "op": "Parameters\n----------\nop : OperatingPoint\n    The operating point to linearise at.",
    "retract_op": "Parameters\n----------\nop : OperatingPoint\n    A retracting operating point.",
}
"""The ``Parameters`` head of the paper's functions of one operating point, extending and
retracting (:mod:`smehs_sym.docstrings`)."""


@fill_from(OP_DOCS)
def linear_coefficients(op: OperatingPoint) -> LinearCoefficients:
    """The linearised coefficients of eqs. (4)–(7) at ``op``, from the CasADi model.

    {{op}}

    Returns
    -------
    LinearCoefficients
        The coefficients at ``op``, SI units.
    """
    rig = op.rig
    vc = linearize.valve_coefficients(op)
    v1, _ = chamber_volume_values(op.position, rig)
    b = float(_friction_slope_function()(op.velocity, rig.to_vector()))
    return LinearCoefficients(
        K_q=vc.flow_gain_1, K_c=vc.flow_pressure_1, C_i=rig.cross_port_leakage,
        A_1=rig.piston_area, A_2=rig.annulus_area, beta_e=rig.bulk_modulus, V_1=v1,
        m=rig.moving_mass, b=b,
    )


@fill_from(OP_DOCS)
def closed_form_mode(op: OperatingPoint, ka: float) -> tuple[float, float, float]:
    """(ω, ζ, σ) of the sympy closed form (ideal ADS; ka = 0: eq. 8) at ``op``.

    {{op}}
    ka : float
        ADS gain K_a, Pa·s²/m (0: no ADS).

    Returns
    -------
    tuple of float
        ``(ω rad/s, ζ 1, σ = ζω 1/s)`` of the hydraulic mode.

    Raises
    ------
    ValueError
        If ``ka`` is negative or not finite.
    """
    ka = linearize.check_ka(ka, op.rig)
    fn = derivation.derive().evaluator("ads")
    w, z, d = fn(*linear_coefficients(op).arguments(ka))
    return float(w), float(z), float(d)


def route_modes_doc(direction: str, reduced: str, pressure: str, valve: str,
                    least_note: str = "") -> str:
    """The ``Attributes`` entries of the :class:`RouteModes` fields, worded for one
    direction (for :func:`smehs_sym.docstrings.fill_from`).

    Parameters
    ----------
    direction : str
        Prefix of the closed form's name (``""`` extending, ``"Retracting "``
        retracting).
    reduced : str
        What the reduced python-control model is and what it feeds back.
    pressure : str
        The pressure ADS acts on (``"p2"`` extending, ``"p1"`` retracting).
    valve : str
        The valve regulating it in the full model (``"2"`` extending, ``"1"``
        retracting).
    least_note : str
        A sentence more on the least damped pair (may be empty).

    Returns
    -------
    str
        The entries, indented as a docstring section's.
    """
    note = f"\n            {least_note}" if least_note else ""
    closed_form = f"{direction}sympy" if direction else "Sympy"
    return inspect.cleandoc(f"""
        omega_sympy, zeta_sympy, decay_sympy : float
            {closed_form} closed form with the linearised coefficients (b, C_i included).
        omega_reduced, zeta_reduced : float
            python-control: {reduced}, ``damp``.
        omega_dae, zeta_dae, decay_dae : float
            Ideal-ADS DAE on {pressure} (CasADi) linearised, algebraic {pressure} eliminated.
        omega_full, zeta_full, decay_full : float
            Full 8-state model, {pressure} regulated by valve {valve} with bandwidth ω_p.
        full_stable : bool
            Every pole of the full closed loop in the closed left half plane.
        omega_full_least, zeta_full_least : float
            The least damped complex pair of the full closed loop, whichever mode it is
            (the hydraulic one, or the {pressure}-loop/valve mode), rad/s and 1; ζ < 0 if it
            is unstable.{note}
        """)


@fill_from({"route_modes": route_modes_doc(
    "", "reduced model, K_a·a_L fed back to p_a", "p_a", "2 or 1",
    "p_a is the pressure ADS acts on: p2 extending (valve 2), p1 retracting (valve 1).")})
@dataclass(frozen=True)
class RouteModes:
    """The model-route columns of a damping row, one direction's as the other's (SI
    units): :func:`route_values` makes them.

    Attributes
    ----------
    {{route_modes}}
    """

    omega_sympy: float
    zeta_sympy: float
    decay_sympy: float
    omega_reduced: float
    zeta_reduced: float
    omega_dae: float
    zeta_dae: float
    decay_dae: float
    omega_full: float
    zeta_full: float
    decay_full: float
    full_stable: bool
    omega_full_least: float
    zeta_full_least: float


@fill_from({"route_modes": route_modes_doc(
    "", "reduced meter-in StateSpace, K_a·a_L fed back to p2", "p2", "2")})
@dataclass(frozen=True)
class DampingRow(RouteModes):
    """All routes at one K_a (SI units; None where a formula is undefined).

    Attributes
    ----------
    ka : float
        K_a, Pa·s²/m.
    added_mass : float
        m_a = K_a·A2, kg (the paper's K_a convention).
    omega_eq15, zeta_eq16 : float
        Eqs. (9)·(15) and (10)·(16) as printed (eqs. 9, 10 at K_a = 0).
    omega_eq13 : float
        Eq. (13) solved as printed (a fourth root).
    zeta_eq14 : float or None
        Eq. (14) as printed (None at K_a = 0).
    {{route_modes}}
    disagreements : tuple of (str, float)
        (column, relative difference to the ideal-ADS DAE) where it exceeds 1 %.
    """

    ka: float
    added_mass: float
    omega_eq15: float
    zeta_eq16: float
    omega_eq13: float
    zeta_eq14: float | None
    disagreements: tuple[tuple[str, float], ...]


_COMPARED = (
    ("omega_eq15", "omega_dae"), ("omega_eq13", "omega_dae"), ("omega_sympy", "omega_dae"),
    ("omega_reduced", "omega_dae"), ("omega_full", "omega_dae"),
    ("zeta_eq16", "zeta_dae"), ("zeta_eq14", "zeta_dae"), ("zeta_sympy", "zeta_dae"),
    ("zeta_reduced", "zeta_dae"), ("zeta_full", "zeta_dae"),
    ("decay_sympy", "decay_dae"), ("decay_full", "decay_dae"),
)


def relative_difference(value: float, reference: float) -> float:
    """(value − reference)/|reference|.

    Parameters
    ----------
    value : float
        The value compared.
    reference : float
        The reference (non-zero).

    Returns
    -------
    float
        The signed relative difference, dimensionless.
    """
    return (value - reference) / abs(reference)


@dataclass(frozen=True)
class DampingStudy:
    """The §2 comparison at one operating point, over K_a.

    Attributes
    ----------
    rows : tuple of DampingRow
    operating_point : OperatingPoint
    coefficients : LinearCoefficients
        What fed the sympy and the paper columns (K_c = K_c1 of valve 1, exact).
    pressure_bandwidth : float
        ω_p of the full-model column, rad/s.
    without_friction : tuple of (float, float)
        (ω, ζ) of the DAE route with b = 0 per row (the paper's assumption 1), at the
        operating point of the frictionless rig.
    zeta_eq10_without_friction : float
        Eq. (10) with the K_c and V1 of that frictionless operating point.
    """

    rows: tuple[DampingRow, ...]
    operating_point: OperatingPoint
    coefficients: LinearCoefficients
    pressure_bandwidth: float
    without_friction: tuple[tuple[float, float], ...]
    zeta_eq10_without_friction: float


DEFAULT_ADDED_MASSES = (0.0, 25.0, 50.0, 100.0, 200.0, 400.0)
"""Default K_a of the table, as added masses m_a in kg (K_a = m_a/A2)."""

DEFAULT_PRESSURE_BANDWIDTH = 2 * math.pi * 50.0
"""Default ω_p of the realised pressure loop, rad/s (50 Hz)."""


def default_ka_values(rig: RigParameters = PAPER_RIG) -> list[float]:
    """K_a of :data:`DEFAULT_ADDED_MASSES` for ``rig`` (m_a/A2, Pa·s²/m).

    Parameters
    ----------
    rig : RigParameters
        The plant (its annulus area A2 converts the added masses).

    Returns
    -------
    list of float
        One K_a per default added mass, Pa·s²/m.
    """
    return [linearize.ka_from_added_mass(mm, rig) for mm in DEFAULT_ADDED_MASSES]


def route_columns(reduced: Mode, dae: Mode, full: Mode) -> dict[str, float]:
    """The model-route columns of a damping row, from the three hydraulic modes.

    Parameters
    ----------
    reduced, dae, full : Mode
        Hydraulic mode of the reduced python-control model, of the ideal-ADS DAE and of
        the full model with a realised pressure loop.

    Returns
    -------
    dict
        ``omega_*`` (rad/s), ``zeta_*`` (1) and ``decay_*`` (1/s) columns by name.
    """
    return {
        "omega_reduced": reduced.natural_frequency, "zeta_reduced": reduced.damping_ratio,
        "omega_dae": dae.natural_frequency, "zeta_dae": dae.damping_ratio,
        "decay_dae": dae.decay_rate,
        "omega_full": full.natural_frequency, "zeta_full": full.damping_ratio,
        "decay_full": full.decay_rate,
    }


def route_values(sympy_mode: tuple[float, float, float], reduced: Mode, dae: Mode,
                 full: DampingAnalysis) -> dict[str, float | bool]:
    """The :class:`RouteModes` columns by name, from the closed form and the three models.

    Parameters
    ----------
    sympy_mode : tuple of float
        ``(ω rad/s, ζ 1, σ 1/s)`` of the sympy closed form.
    reduced, dae : Mode
        Hydraulic mode of the reduced python-control model and of the ideal-ADS DAE.
    full : DampingAnalysis
        The full model with a realised pressure loop (its hydraulic mode, stability and
        least damped pair).

    Returns
    -------
    dict
        Every :class:`RouteModes` field by name (rad/s, 1, 1/s; ``full_stable`` bool).
    """
    w_s, z_s, d_s = sympy_mode
    w_least, z_least = least_damped_pair(full)
    return {"omega_sympy": w_s, "zeta_sympy": z_s, "decay_sympy": d_s,
            **route_columns(reduced, dae, full.hydraulic), "full_stable": full.stable,
            "omega_full_least": w_least, "zeta_full_least": z_least}


def disagreements(values: dict[str, float | None],
                  compared: tuple[tuple[str, str], ...]) -> tuple[tuple[str, float], ...]:
    """The routes that differ from their reference by more than :data:`DISAGREEMENT`.

    Parameters
    ----------
    values : dict
        Column name to value (None: the route does not apply, skipped).
    compared : tuple of (str, str)
        (column, reference column) pairs.

    Returns
    -------
    tuple of (str, float)
        (column, relative difference to its reference) beyond the threshold.
    """
    out = []
    for key, ref in compared:
        if values[key] is None:
            continue
        rel = relative_difference(values[key], values[ref])
        if abs(rel) > DISAGREEMENT:
            out.append((key, rel))
    return tuple(out)


def damping_study(
    ka_values: Sequence[float] | None = None, position: float = PAPER_POINT.position,
    load: float = PAPER_POINT.load_force, velocity: float = PAPER_POINT.velocity,
    rig: RigParameters = PAPER_RIG, *, p2: float = PAPER_POINT.p2,
    pressure_bandwidth: float = DEFAULT_PRESSURE_BANDWIDTH,
) -> DampingStudy:
    """All routes side by side over K_a at one operating point (defaults: the paper's).

    Parameters
    ----------
    ka_values : sequence of float, optional
        K_a in Pa·s²/m; default :data:`DEFAULT_ADDED_MASSES` converted by m_a/A2.
    position, load, velocity, p2 : float
        Operating point: m, N, m/s, Pa.
    rig : RigParameters
        The rig (also, without friction, for the assumption-1 column).
    pressure_bandwidth : float
        ω_p of the full-model p2 loop, rad/s.

    Returns
    -------
    DampingStudy
        One :class:`DampingRow` per K_a, the operating point, the coefficients and the
        frictionless columns.

    Raises
    ------
    ValueError
        For a negative or non-finite K_a or bandwidth, or an empty K_a axis.
    OperatingPointError
        If the rig cannot hold the operating point.
    """
    if ka_values is None:
        ka_values = default_ka_values(rig)
    ka_arr = as_axis("ka_values", ka_values, KA_UNIT)
    kas = [linearize.check_ka(float(k), rig) for k in ka_arr]
    bw = linearize.check_bandwidth(pressure_bandwidth)
    op = solve_operating_point(position, velocity, load, p2, rig)
    linearize.pressure_loop_gain(op, bw)
    coeff = linear_coefficients(op)
    op_b0 = solve_operating_point(position, velocity, load, p2,
                                  rig.replace(viscous_friction=0.0,
                                                 coulomb_friction=0.0))
    rows, no_friction = [], []
    for ka in kas:
        m_a = linearize.added_mass(ka, rig)
        printed = derivation.evaluate_paper_claims(
            K_c_value=coeff.K_c, A_1_value=coeff.A_1, beta_value=coeff.beta_e,
            V_1_value=coeff.V_1, m_value=coeff.m, added_mass_value=m_a)
        red = analyze_damping(linearize.reduced_model_with_ads(op, ka=ka)).hydraulic
        dae = analyze_damping(linearize.ideal_ads_model(op, ka=ka)).hydraulic
        full = analyze_damping(linearize.full_ads_model(op, ka=ka, bandwidth=bw))
        b0 = analyze_damping(linearize.ideal_ads_model(op_b0, ka=ka)).hydraulic
        no_friction.append((b0.natural_frequency, b0.damping_ratio))
        values = {
            "omega_eq15": printed.omega_h3_eq15, "zeta_eq16": printed.zeta_h3_eq16,
            "omega_eq13": printed.omega_h3_eq13, "zeta_eq14": printed.zeta_h3_eq14,
            **route_values(closed_form_mode(op, ka), red, dae, full),
        }
        rows.append(DampingRow(ka=ka, added_mass=m_a,
                               disagreements=disagreements(values, _COMPARED), **values))
    c0 = linear_coefficients(op_b0)
    z10_b0 = derivation.evaluate_paper_claims(
        K_c_value=c0.K_c, A_1_value=c0.A_1, beta_value=c0.beta_e, V_1_value=c0.V_1,
        m_value=c0.m, added_mass_value=0.0).zeta_h_eq10
    return DampingStudy(tuple(rows), op, coeff, bw, tuple(no_friction), z10_b0)


@dataclass(frozen=True)
class StrokeRow:
    """Hydraulic mode at one position: single chamber (p2 held) and two chambers.

    Attributes
    ----------
    position, V1, V2 : float
        m, m³, m³.
    omega_single, zeta_single : float
        Reduced meter-in model (p2 held by valve 2), python-control ``damp``.
    omega_eq9 : float
        Eq. (9) with the model's V1.
    omega_two, zeta_two : float
        Two-chamber model (valve 2 at fixed opening).
    omega_two_lossless : float
        √(β(A1²/V1 + A2²/V2)/m) (sympy, lossless).
    """

    position: float
    V1: float
    V2: float
    omega_single: float
    zeta_single: float
    omega_eq9: float
    omega_two: float
    zeta_two: float
    omega_two_lossless: float


@dataclass(frozen=True)
class StrokeStudy:
    """ω_h, ζ_h over the stroke and the positions of minimum natural frequency.

    Attributes
    ----------
    rows : tuple of StrokeRow
    min_single_position, min_single_omega : float
        Minimum of the single-chamber ω over the searched range (m, rad/s).
    min_two_position, min_two_omega : float
        Minimum of the two-chamber ω (m, rad/s).
    search_range : tuple of float
        The positions searched (m).
    load, velocity, p2 : float
        Operating conditions (N, m/s, Pa).
    """

    rows: tuple[StrokeRow, ...]
    min_single_position: float
    min_single_omega: float
    min_two_position: float
    min_two_omega: float
    search_range: tuple[float, float]
    load: float
    velocity: float
    p2: float


def _omega_at(position: float, which: str, load: float, velocity: float, p2: float,
              rig: RigParameters) -> float:
    op = solve_operating_point(position, velocity, load, p2, rig)
    model = (linearize.reduced_meter_in_model(op) if which == "single"
             else linearize.two_chamber_model(op))
    return float(hydraulic_modes(model.A, model.states).omega[0])


def stroke_study(
    positions: Sequence[float] | None = None, load: float = PAPER_POINT.load_force,
    velocity: float = PAPER_POINT.velocity, rig: RigParameters = PAPER_RIG, *,
    p2: float = PAPER_POINT.p2,
) -> StrokeStudy:
    """ω_h, ζ_h over the stroke for single-chamber and two-chamber stiffness.

    ``positions`` default: 15 points from 2 % to 98 % of the stroke. The minima are
    refined by a bounded scalar search on the same linearisation within that range.

    Parameters
    ----------
    positions : sequence of float, optional
        Rod positions x_L, m.
    load : float
        Load force f_L, N.
    velocity : float
        Rod velocity, m/s.
    rig : RigParameters
        The rig.
    p2 : float
        Meter-out pressure, Pa gauge.

    Returns
    -------
    StrokeStudy
        One :class:`StrokeRow` per position, the minima of both ω (rad/s) and where they
        are (m), the searched range and the conditions.

    Raises
    ------
    ValueError
        For an empty or non-finite ``positions``.
    OperatingPointError
        If a position cannot be held at these conditions.
    """
    if positions is None:
        positions = np.linspace(0.02, 0.98, 15) * rig.stroke
    pos = as_axis("positions", positions, "m")
    w_two = derivation.derive().omega_two_chamber
    two_fn = sp.lambdify((derivation.beta_e, derivation.A_1, derivation.A_2, derivation.V_1,
                          derivation.V_2, derivation.m), w_two)
    eq9 = {c.label: c for c in derivation.paper_claims()}["(9)"].equation.rhs
    eq9_fn = sp.lambdify((derivation.A_1, derivation.beta_e, derivation.V_1, derivation.m),
                         eq9)
    rows = []
    for x in pos:
        op = solve_operating_point(float(x), velocity, load, p2, rig)
        single = analyze_damping(linearize.reduced_meter_in_model(op)).hydraulic
        two = analyze_damping(linearize.two_chamber_model(op)).hydraulic
        v1, v2 = chamber_volume_values(float(x), rig)
        rows.append(StrokeRow(
            float(x), v1, v2, single.natural_frequency, single.damping_ratio,
            float(eq9_fn(rig.piston_area, rig.bulk_modulus, v1, rig.moving_mass)),
            two.natural_frequency, two.damping_ratio,
            float(two_fn(rig.bulk_modulus, rig.piston_area, rig.annulus_area, v1, v2,
                         rig.moving_mass)),
        ))
    lo, hi = float(pos.min()), float(pos.max())
    minima = []
    for which in ("single", "two"):
        res = minimize_scalar(_omega_at, bounds=(lo, hi), method="bounded",
                              args=(which, load, velocity, p2, rig),
                              options={"xatol": 1e-6})
        # The bounded search does not evaluate the end points themselves.
        cands = [(float(res.fun), float(res.x))] + [
            (_omega_at(e, which, load, velocity, p2, rig), e) for e in (lo, hi)]
        minima.append(min(cands))
    return StrokeStudy(tuple(rows), minima[0][1], minima[0][0], minima[1][1],
                       minima[1][0], (lo, hi), float(load), float(velocity), float(p2))
