"""Exact linearisation of the SMEHS plant and of its active-damping (ADS) closures.

Every matrix here is an exact Jacobian (CasADi algorithmic differentiation) of the one
symbolic plant, :func:`smehs_sym.plant.model.plant`, at a solved operating point. Nothing of
the model is re-typed: the reduced models select rows and columns of the plant's
Jacobian, and the ADS closures compose the plant's own ``ode`` Function with the
feedback law before differentiating.

Models (all in deviation variables about the operating point)
-------------------------------------------------------------
``linearize_plant``
    The full 8-state plant, inputs u = (u1, u2, f_L, Δ1, Δ2, Δ3), outputs y.
``reduced_meter_in_model``
    §2 of the paper, eq. (8): states (x_L, v_L, p1); inputs (x_v1, p2, f_L) — the
    spool is an input (its dynamics removed) and the meter-out pressure p2 is an input
    (held by valve 2); outputs (x_L, p1, a_L) with a_L = ẍ_L.
``two_chamber_model``
    States (x_L, v_L, p1, p2) with both spools as inputs (x_v1, x_v2, f_L): both
    chambers' stiffness, valve 2 at a fixed opening.
``ideal_ads_model``
    ADS (a), eq. (11) as an exact algebraic relation p2 = p2_set + K_a·ẍ_L. Because ẍ_L
    depends on p2 this is a DAE (algebraic variable p2); it is linearised and the
    algebraic variable eliminated. Inputs (x_v1, p2_set, f_L).
``pressure_loop_model``
    ADS (b): valve 2 (spool as an input, no spool dynamics) regulates p2 to
    p2_ref = p2_set + K_a·ẍ_L by a proportional law of closed-loop bandwidth ω_p.
    States (x_L, v_L, p1, p2).
``full_ads_model``
    ADS (c): the full 8-state plant (both servo valves' dynamics) with u2 regulating
    p2 to the same reference; u1 held. Inputs (u1, p2_set, f_L).

Units of K_a
------------
In SI, p2 = p2_set + K_a·ẍ_L makes K_a a pressure per acceleration,
[K_a] = Pa/(m/s²) = Pa·s²/m = kg/m². Substituted into the force balance (7),
m·ẍ = p1·A1 − (p2_set + K_a·ẍ)·A2 − …, it gives (m + K_a·A2)·ẍ = …: the paper's
convention, K_a added to m as a mass (eqs. 13–16), is the added mass
m_a = K_a·A2 in kg (:func:`added_mass`, :func:`ka_from_added_mass`).

Pressure-loop bandwidth
-----------------------
ω_p (rad/s) is the closed-loop pole of the p2 regulator with the piston held and
K_a = 0 and an ideal (infinitely fast) valve: with a_pp = ∂ṗ2/∂p2 and
a_pv = ∂ṗ2/∂x_v2 from the plant's Jacobian, the spool law
x_v2 = x_v2,0 + K_p·(p2_ref − p2) with K_p = (ω_p + a_pp)/a_pv places that pole at
−ω_p. With ADS on, the acceleration in p2_ref contains −A2·p2/m, which multiplies the
loop gain on p2 by (m + m_a)/m; in the full model the valve's second-order dynamics
come on top. The regulator is tuned once (ADS off) and ADS then adds K_a·ẍ_L to its
reference, as in the paper's Figure 5.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import control
import numpy as np

from smehs_sym.docstrings import fill_from
from smehs_sym.linear.ads_gain import KA_UNIT as KA_UNIT  # re-exported
from smehs_sym.linear.ads_gain import added_mass as added_mass
from smehs_sym.linear.ads_gain import check_bandwidth as check_bandwidth
from smehs_sym.linear.ads_gain import check_ka as check_ka
from smehs_sym.linear.ads_gain import ka_from_added_mass as ka_from_added_mass
from smehs_sym.linear.ads_gain import resolve_ka as resolve_ka
from smehs_sym.linear.state_space import UNIT_SCALES as UNIT_SCALES  # re-exported
from smehs_sym.linear.state_space import LinearModel
from smehs_sym.plant.model import INPUTS, OUTPUTS, STATES, SymbolicParameters, plant
from smehs_sym.plant.operating_point import OperatingPoint
from smehs_sym.plant.params import RigParameters

_IX = {name: k for k, name in enumerate(STATES.names)}
_IU = {name: k for k, name in enumerate(INPUTS.names)}
_N_P = len(RigParameters.field_names())


@dataclass(frozen=True)
class ValveCoefficients:
    """Linearised orifice coefficients of both valves at an operating point (eqs. 4–5).

    q_i ≈ q_i0 + K_qi·Δx_vi − K_ci·Δp_i, from the exact Jacobian of the model's valve
    flows (the orifice law with null leakage; pressure limits and cylinder leakage are
    not part of it).

    Attributes
    ----------
    flow_gain_1, flow_gain_2 : float
        K_q1 = ∂q1/∂x_v1, K_q2 = ∂q2/∂x_v2, m³/s per unit (normalised) spool opening.
    flow_pressure_1, flow_pressure_2 : float
        K_c1 = −∂q1/∂p1, K_c2 = −∂q2/∂p2, m³/(s·Pa).
    """

    flow_gain_1: float
    flow_gain_2: float
    flow_pressure_1: float
    flow_pressure_2: float


# --- Added mass: the SI K_a and the paper's convention ------------------------------


def _symbols(**sizes: int) -> tuple[ca.SX, ...]:
    """One SX column symbol per keyword, named after it, of that length."""
    return tuple(ca.SX.sym(name, size) for name, size in sizes.items())


_AT_OP = {"x_op": len(STATES), "u_op": len(INPUTS), "ka": 1}
"""The symbols every ADS closure is built at: operating point state and inputs, K_a."""

_DOCS = {
    "Parameters: op": """\
Parameters
----------
op : OperatingPoint
    The operating point to linearise at.""",
    "ka, added_mass": """\
ka : float, optional
    ADS gain K_a, Pa·s²/m (see :data:`KA_UNIT`). Keyword only, and exactly one of
    ``ka`` and ``added_mass``: ``100`` Pa·s²/m is only 0.2 kg of added mass.
added_mass : float, optional
    The ADS gain as the paper's K_a, the added mass m_a = K_a·A2, kg.""",
}
"""Docstring pieces the models and Jacobian builders share
(:func:`smehs_sym.docstrings.fill_from`)."""
_shared_docs = fill_from(_DOCS)


@functools.cache
def plant_jacobian_function() -> ca.Function:
    """``(x, u, p) -> (A, B, C, D)``: exact Jacobians of the plant's ode and measure.

    Returns
    -------
    ca.Function
        Of x (8 states, SI), u (6 inputs), p (the rig's parameter vector): A = ∂ẋ/∂x
        (8×8), B = ∂ẋ/∂u (8×6), C = ∂y/∂x (3×8), D = ∂y/∂u (3×6), SI units. Built once
        per process.
    """
    f = plant()
    x, u, p = _symbols(x=len(STATES), u=len(INPUTS), p=_N_P)
    xdot = f.ode(x, u, p)
    y = f.measure(x)
    return ca.Function(
        "smehs_jacobians", [x, u, p],
        [ca.jacobian(xdot, x), ca.jacobian(xdot, u), ca.jacobian(y, x), ca.jacobian(y, u)],
        ["x", "u", "p"], ["A", "B", "C", "D"],
    )


@functools.cache
def _valve_jacobian_function() -> ca.Function:
    f = plant()
    x, u, p = _symbols(x=len(STATES), u=len(INPUTS), p=_N_P)
    q1, q2 = f.valve_flows(x, u, p)
    return ca.Function(
        "valve_coefficients", [x, u, p],
        [ca.jacobian(q1, x[_IX["x_v1"]]), ca.jacobian(q2, x[_IX["x_v2"]]),
         -ca.jacobian(q1, x[_IX["p1"]]), -ca.jacobian(q2, x[_IX["p2"]])],
        ["x", "u", "p"], ["Kq1", "Kq2", "Kc1", "Kc2"],
    )


def _regulator_gain(x_op: ca.SX, u_op: ca.SX, bandwidth: ca.SX, p: ca.SX) -> ca.SX:
    """K_p = (ω_p + a_pp)/a_pv from the plant's Jacobian at the operating point."""
    a = plant_jacobian_function()(x_op, u_op, p)[0]
    return (bandwidth + a[_IX["p2"], _IX["p2"]]) / a[_IX["p2"], _IX["x_v2"]]


def _acceleration(x: ca.SX, u: ca.SX, p: ca.SX) -> ca.SX:
    """ẍ_L from the plant's ode (it does not depend on the valve commands)."""
    return plant().ode(x, u, p)[_IX["v_L"]]


@functools.cache
def ideal_ads_dae() -> ca.Function:
    """The nonlinear DAE of ADS (a): ``(xr, z, w, x_op, u_op, ka, p) -> (ode, alg)``.

    xr = (x_L, v_L, p1), z = p2 (algebraic), w = (x_v1, p2_set, f_L); x_op, u_op fix the
    meter-out spool and the valve commands (which do not enter these rows).
    ``alg = p2 − p2_set − K_a·ẍ_L(xr, p2)`` is eq. (11) as an exact relation.

    Returns
    -------
    ca.Function
        ``ode`` = d(x_L, v_L, p1)/dt (m/s, m/s², Pa/s) and ``alg`` (Pa), with ka in
        Pa·s²/m and p the rig's parameter vector. Built once per process.
    """
    f = plant()
    xr, z, w, x_op, u_op, ka, p = _symbols(xr=3, z=1, w=3, **_AT_OP, p=_N_P)
    x = ca.vertcat(xr, z, w[0], 0, x_op[_IX["x_v2"]], 0)
    u = ca.vertcat(u_op[0], u_op[1], w[2], 0, 0, 0)
    xdot = f.ode(x, u, p)
    alg = z - w[1] - ka * xdot[_IX["v_L"]]
    return ca.Function(
        "ideal_ads_dae", [xr, z, w, x_op, u_op, ka, p], [xdot[0:3], alg],
        ["xr", "z", "w", "x_op", "u_op", "ka", "p"], ["ode", "alg"],
    )


@functools.cache
def ideal_ads_jacobian_function() -> ca.Function:
    """``(x_op, u_op, ka, p) -> (A, B, G_z)`` of ADS (a), algebraic p2 eliminated.

    The DAE's exact Jacobians with p2 eliminated (:func:`_eliminated_dae_jacobians`);
    G_z = ∂alg/∂p2 = (m + K_a·A2)/m is the index-1 condition (effective mass ratio).

    Returns
    -------
    ca.Function
        Of the operating point's state x_op (8) and inputs u_op (6), ka (Pa·s²/m) and
        p: A (3×3, states x_L, v_L, p1), B (3×3, inputs x_v1, p2_set, f_L) and G_z
        (1×1, dimensionless), SI units. Built once per process.
    """
    dae = ideal_ads_dae()
    symbols = _symbols(xr=3, z=1, w=3, **_AT_OP, p=_N_P)
    ode, alg = dae(*symbols)
    x_op, u_op = symbols[3], symbols[4]
    w_op = ca.vertcat(x_op[_IX["x_v1"]], x_op[_IX["p2"]], u_op[_IU["f_L"]])
    return _eliminated_dae_jacobians("ideal_ads_jacobians", ode, alg, symbols, x_op[0:3],
                                    x_op[_IX["p2"]], w_op)


def _eliminated_dae_jacobians(name: str, ode: ca.SX, alg: ca.SX, symbols: tuple[ca.SX, ...],
                             xr_op: ca.SX, z_op: ca.SX, w_op: ca.SX) -> ca.Function:
    """``(x_op, u_op, ka, p) -> (A, B, G_z)``: a DAE with one algebraic state linearised.

    A = F_x − F_z·G_z⁻¹·G_x, B = F_w − F_z·G_z⁻¹·G_w from the exact Jacobians of
    ``ode`` (F) and ``alg`` (G, scalar) in the states xr, the algebraic z and the
    inputs w, evaluated at the operating point.

    Parameters
    ----------
    name : str
        Name of the Function.
    ode, alg : ca.SX
        ẋr and the algebraic residual, functions of ``symbols``.
    symbols : tuple of ca.SX
        ``(xr, z, w, x_op, u_op, ka, p)``.
    xr_op, z_op, w_op : ca.SX
        xr, z and w at the operating point, functions of x_op and u_op.

    Returns
    -------
    ca.Function
        ``(x_op, u_op, ka, p) -> (A, B, Gz)``, SI units.
    """
    xr, z, w, x_op, u_op, ka, p = symbols
    fx, fz, fw = ca.jacobian(ode, xr), ca.jacobian(ode, z), ca.jacobian(ode, w)
    gx, gz, gw = ca.jacobian(alg, xr), ca.jacobian(alg, z), ca.jacobian(alg, w)
    inner = ca.Function(f"{name}_inner", list(symbols),
                        [fx - fz @ gx / gz, fw - fz @ gw / gz, gz])
    outs = inner(xr_op, z_op, w_op, x_op, u_op, ka, p)
    return ca.Function(name, [x_op, u_op, ka, p], list(outs),
                       ["x_op", "u_op", "ka", "p"], ["A", "B", "Gz"])




@functools.cache
@_shared_docs
def pressure_loop_jacobian_function() -> ca.Function:
    """``(x_op, u_op, ka, bandwidth, p) -> (A, B)`` of ADS (b), states (x_L, v_L, p1, p2).

    Returns
    -------
    ca.Function
        Of the operating point's state (8) and inputs (6), ka (Pa·s²/m), bandwidth
        ω_p (rad/s) and p, built once per process; in SI units:
        A (4×4) and B (4×3, inputs x_v1, p2_set, f_L).
    """
    f = plant()
    # w = (x_v1, p2_set, f_L)
    xr, w, x_op, u_op, ka, kp, p = _symbols(xr=4, w=3, **_AT_OP, kp=1, p=_N_P)
    u = ca.vertcat(u_op[0], u_op[1], w[2], 0, 0, 0)
    x_held = ca.vertcat(xr, w[0], 0, x_op[_IX["x_v2"]], 0)
    p2_ref = w[1] + ka * _acceleration(x_held, u, p)  # eq. (11)
    xv2 = x_op[_IX["x_v2"]] + kp * (p2_ref - xr[3])
    x = ca.vertcat(xr, w[0], 0, xv2, 0)
    rhs = f.ode(x, u, p)[0:4]
    w_op = ca.vertcat(x_op[_IX["x_v1"]], x_op[_IX["p2"]], u_op[_IU["f_L"]])
    return _regulated_jacobians("pressure_loop_jacobians", rhs, (xr, w, x_op, u_op, ka, kp, p),
                                x_op[0:4], w_op)


@functools.cache
@_shared_docs
def full_ads_jacobian_function() -> ca.Function:
    """``(x_op, u_op, ka, bandwidth, p) -> (A, B)`` of ADS (c), the full 8 states.

    Returns
    -------
    ca.Function
        Of the operating point's state (8) and inputs (6), ka (Pa·s²/m), bandwidth
        ω_p (rad/s) and p, built once per process; in SI units:
        A (8×8) and B (8×3, inputs u1, p2_set, f_L).
    """
    f = plant()
    # w = (u1, p2_set, f_L)
    x, w, x_op, u_op, ka, kp, p = _symbols(x=len(STATES), w=3, **_AT_OP, kp=1, p=_N_P)
    P = SymbolicParameters(p)
    u_held = ca.vertcat(w[0], u_op[1], w[2], 0, 0, 0)
    p2_ref = w[1] + ka * _acceleration(x, u_held, p)  # eq. (11)
    u2 = u_op[1] + kp / P.meter_out_valve_gain * (p2_ref - x[_IX["p2"]])
    rhs = f.ode(x, ca.vertcat(w[0], u2, w[2], 0, 0, 0), p)
    w_op = ca.vertcat(u_op[_IU["u1"]], x_op[_IX["p2"]], u_op[_IU["f_L"]])
    return _regulated_jacobians("full_ads_jacobians", rhs, (x, w, x_op, u_op, ka, kp, p),
                                x_op, w_op)


def _regulated_jacobians(name: str, rhs: ca.SX, symbols: tuple[ca.SX, ...], x_at: ca.SX,
                         w_op: ca.SX) -> ca.Function:
    """``(x_op, u_op, ka, bandwidth, p) -> (A, B)``: the Jacobians of ``rhs`` (a p2 loop
    with gain K_p) in its states and inputs w, at the operating point (states ``x_at``,
    inputs ``w_op``), K_p from the bandwidth ω_p. ``symbols`` = (states, w, x_op, u_op,
    ka, K_p, p)."""
    states, w, x_op, u_op, ka, _kp, p = symbols
    inner = ca.Function(f"{name}_inner", list(symbols),
                        [ca.jacobian(rhs, states), ca.jacobian(rhs, w)])
    bandwidth = ca.SX.sym("bandwidth")
    a, b = inner(x_at, w_op, x_op, u_op, ka, _regulator_gain(x_op, u_op, bandwidth, p), p)
    return ca.Function(
        name, [x_op, u_op, ka, bandwidth, p], [a, b],
        ["x_op", "u_op", "ka", "bandwidth", "p"], ["A", "B"],
    )


# --- Numeric models at an operating point --------------------------------------------


def _jacobians(op: OperatingPoint) -> tuple[np.ndarray, ...]:
    out = plant_jacobian_function()(op.state, op.inputs, op.rig.to_vector())
    return tuple(np.array(m, dtype=float) for m in out)


def _units(info, names: tuple[str, ...]) -> tuple[str, ...]:
    return tuple(info.units[info.index(n)] for n in names)


def valve_coefficients(op: OperatingPoint) -> ValveCoefficients:
    """K_q and K_c of both valves at ``op`` (exact Jacobian of the model's orifice law).

    Parameters
    ----------
    op : OperatingPoint
        The operating point (its state, inputs and rig).

    Returns
    -------
    ValveCoefficients
        K_q1, K_q2 in m³/s per unit spool opening and K_c1, K_c2 in m³/(s·Pa).
    """
    kq1, kq2, kc1, kc2 = (
        float(v) for v in _valve_jacobian_function()(op.state, op.inputs, op.rig.to_vector())
    )
    return ValveCoefficients(kq1, kq2, kc1, kc2)


def linearize_plant(op: OperatingPoint) -> LinearModel:
    """The full 8-state plant linearised exactly at ``op`` (inputs u, outputs y).

    Parameters
    ----------
    op : OperatingPoint
        The operating point (from :func:`~smehs_sym.solve_operating_point`).

    Returns
    -------
    LinearModel
        All 8 states, inputs u = (u1, u2, f_L, Δ1, Δ2, Δ3), outputs y = (x_L, p1, p2).
    """
    a, b, c, d = _jacobians(op)
    return LinearModel(
        A=a, B=b, C=c, D=d, states=STATES.names, inputs=INPUTS.names,
        outputs=OUTPUTS.names, state_units=STATES.units, input_units=INPUTS.units,
        output_units=OUTPUTS.units, operating_point=op,
        description="full plant, eqs. (17)-(21), exact Jacobian",
    )


def _select(a: np.ndarray, b: np.ndarray, rows: list[int],
            inputs: list[tuple[str, int]]) -> tuple[np.ndarray, np.ndarray]:
    """Rows/columns of the plant Jacobian; inputs name ('x', k) state or ('u', k) columns."""
    ar = a[np.ix_(rows, rows)]
    br = np.column_stack([(a if kind == "x" else b)[rows, k] for kind, k in inputs])
    return ar, br


def _with_acceleration_output(
    ar: np.ndarray, br: np.ndarray, measured: list[int]
) -> tuple[np.ndarray, np.ndarray]:
    """Outputs: the listed states, then a_L = ẍ_L (the v_L row of A and B)."""
    n = ar.shape[0]
    c = np.vstack([np.eye(n)[measured], ar[1]])
    d = np.vstack([np.zeros((len(measured), br.shape[1])), br[1]])
    return c, d


def _measured_model(op: OperatingPoint, a: np.ndarray, b: np.ndarray,
                    states: tuple[str, ...], inputs: tuple[str, ...],
                    input_units: tuple[str, ...], description: str,
                    **extra: float) -> LinearModel:
    """A model whose outputs are its measured states (x_L, p1, and p2 where it is a
    state), then a_L = ẍ_L."""
    measured = [states.index(n) for n in OUTPUTS.names if n in states]
    c, d = _with_acceleration_output(a, b, measured)
    outputs = tuple(states[k] for k in measured)
    return LinearModel(
        A=a, B=b, C=c, D=d, states=states, inputs=inputs, outputs=(*outputs, "a_L"),
        state_units=_units(STATES, states), input_units=input_units,
        output_units=(*_units(STATES, outputs), "m/s^2"), operating_point=op,
        description=description, **extra,
    )


def _regulated_model(op: OperatingPoint, function: ca.Function, ka: float, bandwidth: float,
                     states: tuple[str, ...], inputs: tuple[str, ...], description: str
                     ) -> LinearModel:
    """:func:`_measured_model` of a pressure-loop Jacobian ``function``, ``(x_op, u_op,
    ka, bandwidth, p) -> (A, B)``, at ``op``; inputs in (1, Pa, N)."""
    a, b = (np.array(m, dtype=float) for m in function(
        op.state, op.inputs, ka, bandwidth, op.rig.to_vector()))
    return _measured_model(op, a, b, states, inputs, ("1", "Pa", "N"), description, ka=ka,
                           pressure_bandwidth=float(bandwidth))


@_shared_docs
def reduced_meter_in_model(op: OperatingPoint) -> LinearModel:
    """The paper's §2 model (eq. 8): states (x_L, v_L, p1), inputs (x_v1, p2, f_L).

    Selected from the exact Jacobian of the plant: rows and columns of x_L, v_L, p1;
    the columns of x_v1 and p2 (states of the plant, inputs here) and of f_L. The
    spool dynamics are removed (x_v1 is an input) and p2 is held by valve 2.
    Outputs (x_L, p1, a_L).

    {{Parameters: op}}

    Returns
    -------
    LinearModel
        States (x_L, v_L, p1), inputs (x_v1 [1], p2 [Pa], f_L [N]), outputs
        (x_L [m], p1 [Pa], a_L [m/s²]).
    """
    a, b, _, _ = _jacobians(op)
    rows = [_IX["x_L"], _IX["v_L"], _IX["p1"]]
    ar, br = _select(a, b, rows, [("x", _IX["x_v1"]), ("x", _IX["p2"]), ("u", _IU["f_L"])])
    return _measured_model(
        op, ar, br, ("x_L", "v_L", "p1"), ("x_v1", "p2", "f_L"), ("1", "Pa", "N"),
        "reduced meter-in model (paper eq. 8): p2 held, spool as input")


@_shared_docs
def two_chamber_model(op: OperatingPoint) -> LinearModel:
    """States (x_L, v_L, p1, p2), inputs (x_v1, x_v2, f_L): both chambers compliant.

    Valve 2 at a fixed opening (no pressure regulation); its flow-pressure coefficient
    acts. Outputs (x_L, p1, p2, a_L).

    {{Parameters: op}}

    Returns
    -------
    LinearModel
        States (x_L, v_L, p1, p2), inputs (x_v1 [1], x_v2 [1], f_L [N]), outputs
        (x_L [m], p1 [Pa], p2 [Pa], a_L [m/s²]).
    """
    a, b, _, _ = _jacobians(op)
    rows = [_IX["x_L"], _IX["v_L"], _IX["p1"], _IX["p2"]]
    ar, br = _select(a, b, rows,
                     [("x", _IX["x_v1"]), ("x", _IX["x_v2"]), ("u", _IU["f_L"])])
    return _measured_model(
        op, ar, br, ("x_L", "v_L", "p1", "p2"), ("x_v1", "x_v2", "f_L"), ("1", "1", "N"),
        "two-chamber model: spools as inputs, valve 2 at fixed opening")


@_shared_docs
def ideal_ads_model(op: OperatingPoint, *, ka: float | None = None,
                    added_mass: float | None = None) -> LinearModel:
    """ADS (a): p2 = p2_set + K_a·ẍ_L exactly (DAE, algebraic p2 eliminated).

    {{Parameters: op}}
    {{ka, added_mass}}

    Returns
    -------
    LinearModel
        States (x_L, v_L, p1), inputs (x_v1, p2_set, f_L), outputs (x_L, p1, a_L).

    Raises
    ------
    ValueError
        If m + K_a·A2 ≤ 0 (the algebraic equation has no unique solution), or the gain
        is not given as exactly one of ``ka``, ``added_mass``.
    """
    ka = resolve_ka(op.rig, ka, added_mass)
    a, b, gz = (np.array(m, dtype=float) for m in ideal_ads_jacobian_function()(
        op.state, op.inputs, ka, op.rig.to_vector()))
    gz = float(gz.item())
    if not gz > 0.0:  # the same condition as check_ka, from the DAE itself
        raise ValueError(
            f"ka = {ka!r} {KA_UNIT}: the ADS DAE is singular (dalg/dp2 = {gz:.3g})"
        )
    return _measured_model(
        op, a, b, ("x_L", "v_L", "p1"), ("x_v1", "p2_set", "f_L"), ("1", "Pa", "N"),
        "ideal ADS (a): p2 = p2_set + K_a*a_L as an algebraic relation (DAE)", ka=ka)


@_shared_docs
def reduced_model_with_ads(op: OperatingPoint, *, ka: float | None = None,
                           added_mass: float | None = None) -> LinearModel:
    """ADS (a) by python-control: the reduced model with p2 = p2_set + K_a·a_L fed back.

    A second route to :func:`ideal_ads_model`: the StateSpace of
    :func:`reduced_meter_in_model` with the static positive feedback K_a from its
    output a_L to its input p2 (python-control ``feedback`` solves the algebraic loop
    through the direct feed-through of p2 into a_L).

    {{Parameters: op}}
    {{ka, added_mass}}

    Returns
    -------
    LinearModel
        The same signals as :func:`ideal_ads_model`.
    """
    ka = resolve_ka(op.rig, ka, added_mass)
    red = reduced_meter_in_model(op)
    gain = np.zeros((len(red.inputs), len(red.outputs)))
    gain[red.inputs.index("p2"), red.outputs.index("a_L")] = ka
    closed = control.feedback(red.state_space(), gain, sign=1)
    return LinearModel(
        A=closed.A, B=closed.B, C=closed.C, D=closed.D, states=red.states,
        inputs=("x_v1", "p2_set", "f_L"), outputs=red.outputs,
        state_units=red.state_units, input_units=red.input_units,
        output_units=red.output_units, operating_point=op, ka=ka,
        description="reduced meter-in model with K_a*a_L fed back to p2 (python-control)",
    )


def chamber2_pole(op: OperatingPoint) -> float:
    """The open-loop pole of chamber 2, −∂ṗ2/∂p2 at the operating point, rad/s.

    A p2 loop of bandwidth ω_p needs ω_p above it (:func:`pressure_loop_gain`).

    Parameters
    ----------
    op : OperatingPoint
        The operating point.

    Returns
    -------
    float
        The pole's magnitude, rad/s.
    """
    return float(-_jacobians(op)[0][_IX["p2"], _IX["p2"]])


@_shared_docs
def pressure_loop_gain(op: OperatingPoint, bandwidth: float) -> float:
    """Spool gain K_p (1/Pa) of the p2 regulator with closed-loop bandwidth ω_p (rad/s).

    K_p = (ω_p + a_pp)/a_pv from the plant's Jacobian at ``op`` (see the module).

    {{Parameters: op}}
    bandwidth : float
        Closed-loop bandwidth ω_p of the regulator (piston held, ideal valve), rad/s.

    Returns
    -------
    float
        K_p, normalised spool opening per Pa of p2 error (1/Pa), > 0.

    Raises
    ------
    ValueError
        If ω_p is not positive and finite or not above the open-loop pole of
        chamber 2 (K_p would be ≤ 0), or valve 2 has no flow gain at ``op``.
    """
    bandwidth = check_bandwidth(bandwidth)
    a = _jacobians(op)[0]
    a_pp, a_pv = a[_IX["p2"], _IX["p2"]], a[_IX["p2"], _IX["x_v2"]]
    if a_pv == 0.0:
        raise ValueError("valve 2 has no flow gain at this operating point (dq2/dx_v2 = 0)")
    kp = (bandwidth + a_pp) / a_pv
    if kp <= 0.0:
        raise ValueError(
            f"pressure_bandwidth = {bandwidth!r} rad/s is not above the open-loop pole of "
            f"chamber 2 ({-a_pp:.6g} rad/s)"
        )
    return float(kp)


@_shared_docs
def pressure_loop_model(op: OperatingPoint, *, bandwidth: float, ka: float | None = None,
                        added_mass: float | None = None) -> LinearModel:
    """ADS (b): valve 2 (no spool dynamics) regulates p2 to p2_set + K_a·ẍ_L.

    {{Parameters: op}}
    bandwidth : float
        Closed-loop bandwidth ω_p of the p2 regulator (ADS off, piston held), rad/s.
    {{ka, added_mass}}

    Returns
    -------
    LinearModel
        States (x_L, v_L, p1, p2), inputs (x_v1, p2_set, f_L), outputs
        (x_L, p1, p2, a_L).
    """
    ka = resolve_ka(op.rig, ka, added_mass)
    pressure_loop_gain(op, bandwidth)  # validates the bandwidth
    return _regulated_model(op, pressure_loop_jacobian_function(), ka, bandwidth,
                            ("x_L", "v_L", "p1", "p2"), ("x_v1", "p2_set", "f_L"),
                            "ADS (b): p2 loop of finite bandwidth on valve 2, spool as input")


@_shared_docs
def full_ads_model(op: OperatingPoint, *, bandwidth: float, ka: float | None = None,
                   added_mass: float | None = None) -> LinearModel:
    """ADS (c): the full 8-state plant, u2 regulating p2 to p2_set + K_a·ẍ_L, u1 held.

    {{Parameters: op}}
    bandwidth : float
        Closed-loop bandwidth ω_p of the p2 regulator (ADS off, piston held, ideal
        valve), rad/s.
    {{ka, added_mass}}

    Returns
    -------
    LinearModel
        All 8 states, inputs (u1, p2_set, f_L), outputs the plant's y = (x_L, p1, p2)
        and a_L.
    """
    ka = resolve_ka(op.rig, ka, added_mass)
    pressure_loop_gain(op, bandwidth)
    return _regulated_model(op, full_ads_jacobian_function(), ka, bandwidth, STATES.names,
                            ("u1", "p2_set", "f_L"),
                            "ADS (c): full plant with valve dynamics, u2 regulates p2")
