"""Exact linearisation of the SMEHS plant in the retracting roles, with ADS on p1.

Retracting (the paper's Fig. 3) the rod side meters in through valve 2 and the cap
side meters out through valve 1, which regulates p1; ADS raises p1 when the rod
decelerates, p1_ref = p1_set − K_a·ẍ_L (the cap side's force p1·A1 now damps, so the
sign is the opposite of eq. 11 and the added mass is m_a = K_a·A1). As in
:mod:`smehs_sym.linear.linearize`, every matrix is an exact Jacobian (CasADi) of the one
plant at a solved operating point
(:func:`~smehs_sym.plant.operating_point.solve_retracting_operating_point`); nothing of
the model is re-typed.

Models (deviation variables)
----------------------------
``reduced_retract_model``
    States (x_L, v_L, p2), inputs (x_v2, p1, f_L): spool 2 an input, p1 held by
    valve 1. Outputs (x_L, p2, a_L).
``retract_model_with_ads``
    python-control: the reduced model with p1 = p1_set − K_a·a_L fed back.
``ideal_ads_retract_model``
    The same closure as a DAE (algebraic p1) linearised by CasADi, p1 eliminated.
``full_ads_retract_model``
    The full 8-state plant, u1 regulating p1 to p1_set − K_a·ẍ_L with a proportional
    law of closed-loop bandwidth ω_p (ADS off, piston held, ideal valve), u2 held.

Their hydraulic mode is identified by the participation of p2 and v_L
(:data:`HYDRAULIC_STATES`).
"""

from __future__ import annotations

import functools

import casadi as ca
import control
import numpy as np

from smehs_sym.docstrings import fill_from
from smehs_sym.linear.ads_gain import _checked_ka, conversion_docs
from smehs_sym.linear.linearize import (
    _IU,
    _IX,
    _N_P,
    KA_UNIT,
    _acceleration,
    _eliminated_dae_jacobians,
    _jacobians,
    _measured_model,
    _regulated_model,
    _select,
    _symbols,
    check_bandwidth,
    plant_jacobian_function,
)
from smehs_sym.linear.state_space import LinearModel
from smehs_sym.plant.model import STATES, SymbolicParameters, plant
from smehs_sym.plant.operating_point import OperatingPoint
from smehs_sym.plant.params import RigParameters

HYDRAULIC_STATES = ("p2", "v_L")
"""States whose participation identifies the retracting hydraulic mode (meter-in p2)."""

_AT_OP = {"x_op": len(STATES), "u_op": 6, "ka": 1}


_DOCS = {
    "Parameters: op": """\
Parameters
----------
op : OperatingPoint
    A retracting operating point.""",
    "Parameters: op, ka": """\
{{Parameters: op}}
ka : float
    ADS gain K_a, Pa·s²/m (added mass K_a·A1).""",
}
"""Parameter entries the retracting models share (:func:`smehs_sym.docstrings.fill_from`)."""
_shared_docs = fill_from(_DOCS)
_conversion_docs = fill_from(conversion_docs("piston area A1", "check_ka_retract"))


@_conversion_docs
def added_mass_retract(ka: float, rig: RigParameters) -> float:
    """Mass ADS on p1 adds while retracting: m_a = K_a·A1, kg.

    {{added_mass}}
    """
    return float(ka) * rig.piston_area


@_conversion_docs
def ka_from_added_mass_retract(mass: float, rig: RigParameters) -> float:
    """K_a = m_a/A1 (Pa·s²/m) for an added mass m_a (kg) while retracting.

    {{ka_from_added_mass}}
    """
    return float(mass) / rig.piston_area


@_conversion_docs
def check_ka_retract(ka: float, rig: RigParameters) -> float:
    """Validate an ADS gain for retraction: finite, and m + K_a·A1 positive.

    {{check_ka}}
    """
    return _checked_ka(ka, rig, rig.piston_area, "A1", "retracting effective mass")


@_shared_docs
def reduced_retract_model(op: OperatingPoint) -> LinearModel:
    """The retracting reduced model: states (x_L, v_L, p2), inputs (x_v2, p1, f_L).

    Rows and columns of the plant's exact Jacobian; spool 2 an input, p1 held by
    valve 1. Outputs (x_L, p2, a_L).

    {{Parameters: op}}

    Returns
    -------
    LinearModel
    """
    a, b, _, _ = _jacobians(op)
    rows = [_IX["x_L"], _IX["v_L"], _IX["p2"]]
    ar, br = _select(a, b, rows, [("x", _IX["x_v2"]), ("x", _IX["p1"]), ("u", _IU["f_L"])])
    return _measured_model(
        op, ar, br, ("x_L", "v_L", "p2"), ("x_v2", "p1", "f_L"), ("1", "Pa", "N"),
        "reduced retracting model: rod side meters in, p1 held, spool 2 as input")


@_shared_docs
def retract_model_with_ads(op: OperatingPoint, ka: float) -> LinearModel:
    """python-control: :func:`reduced_retract_model` with p1 = p1_set − K_a·a_L.

    {{Parameters: op, ka}}

    Returns
    -------
    LinearModel
        Inputs (x_v2, p1_set, f_L), outputs (x_L, p2, a_L).
    """
    ka = check_ka_retract(ka, op.rig)
    red = reduced_retract_model(op)
    gain = np.zeros((len(red.inputs), len(red.outputs)))
    gain[red.inputs.index("p1"), red.outputs.index("a_L")] = -ka
    closed = control.feedback(red.state_space(), gain, sign=1)
    return LinearModel(
        A=closed.A, B=closed.B, C=closed.C, D=closed.D, states=red.states,
        inputs=("x_v2", "p1_set", "f_L"), outputs=red.outputs,
        state_units=red.state_units, input_units=red.input_units,
        output_units=red.output_units, operating_point=op, ka=ka,
        description="reduced retracting model with -K_a*a_L fed back to p1 (python-control)")


@functools.cache
def _ideal_ads_retract_function() -> ca.Function:
    """``(x_op, u_op, ka, p) -> (A, B, G_z)``: the DAE p1 = p1_set − K_a·ẍ_L linearised,
    xr = (x_L, v_L, p2), z = p1, w = (x_v2, p1_set, f_L), p1 eliminated."""
    f = plant()
    symbols = _symbols(xr=3, z=1, w=3, **_AT_OP, p=_N_P)
    xr, z, w, x_op, u_op, ka, p = symbols
    x = ca.vertcat(xr[0], xr[1], z, xr[2], x_op[_IX["x_v1"]], 0, w[0], 0)
    u = ca.vertcat(u_op[0], u_op[1], w[2], 0, 0, 0)
    xdot = f.ode(x, u, p)
    ode = ca.vertcat(xdot[_IX["x_L"]], xdot[_IX["v_L"]], xdot[_IX["p2"]])
    alg = z - w[1] + ka * xdot[_IX["v_L"]]
    w_op = ca.vertcat(x_op[_IX["x_v2"]], x_op[_IX["p1"]], u_op[_IU["f_L"]])
    return _eliminated_dae_jacobians("ideal_ads_retract_jacobians", ode, alg, symbols,
                                    ca.vertcat(x_op[0], x_op[1], x_op[3]), x_op[_IX["p1"]],
                                    w_op)


@_shared_docs
def ideal_ads_retract_model(op: OperatingPoint, ka: float) -> LinearModel:
    """ADS on p1 as an exact algebraic relation p1 = p1_set − K_a·ẍ_L (CasADi DAE).

    {{Parameters: op, ka}}

    Returns
    -------
    LinearModel
        States (x_L, v_L, p2), inputs (x_v2, p1_set, f_L), outputs (x_L, p2, a_L).

    Raises
    ------
    ValueError
        If m + K_a·A1 ≤ 0.
    """
    ka = check_ka_retract(ka, op.rig)
    a, b, gz = (np.array(m, dtype=float) for m in _ideal_ads_retract_function()(
        op.state, op.inputs, ka, op.rig.to_vector()))
    if not float(gz.item()) > 0.0:
        raise ValueError(f"ka = {ka!r} {KA_UNIT}: the retracting ADS DAE is singular")
    return _measured_model(
        op, a, b, ("x_L", "v_L", "p2"), ("x_v2", "p1_set", "f_L"), ("1", "Pa", "N"),
        "ideal ADS on p1: p1 = p1_set - K_a*a_L as an algebraic relation (DAE)", ka=ka)


def pressure_loop_gain_retract(op: OperatingPoint, bandwidth: float) -> float:
    """Spool gain K_p (1/Pa) of the p1 regulator on valve 1 with bandwidth ω_p (rad/s).

    Parameters
    ----------
    op : OperatingPoint
    bandwidth : float
        Closed-loop pole of p1 with the piston held, K_a = 0, ideal valve, rad/s.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        If ω_p is not above the open-loop pole of chamber 1.
    """
    bandwidth = check_bandwidth(bandwidth)
    a = _jacobians(op)[0]
    a_pp, a_pv = a[_IX["p1"], _IX["p1"]], a[_IX["p1"], _IX["x_v1"]]
    kp = (bandwidth + a_pp) / a_pv if a_pv != 0.0 else 0.0
    if kp <= 0.0:
        raise ValueError(
            f"pressure_bandwidth = {bandwidth!r} rad/s is not above the open-loop pole of "
            f"chamber 1 ({-a_pp:.6g} rad/s)")
    return float(kp)


@functools.cache
def _full_ads_retract_function() -> ca.Function:
    """``(x_op, u_op, ka, bandwidth, p) -> (A, B)``: u1 regulates p1, u2 held."""
    f = plant()
    x, w, x_op, u_op, ka, p = _symbols(x=len(STATES), w=3, **_AT_OP, p=_N_P)
    bandwidth = ca.SX.sym("bandwidth")
    P = SymbolicParameters(p)
    a_op = plant_jacobian_function()(x_op, u_op, p)[0]
    kp = (bandwidth + a_op[_IX["p1"], _IX["p1"]]) / a_op[_IX["p1"], _IX["x_v1"]]
    u_held = ca.vertcat(u_op[0], w[0], w[2], 0, 0, 0)
    p1_ref = w[1] - ka * _acceleration(x, u_held, p)
    u1 = u_op[0] + kp / P.meter_in_valve_gain * (p1_ref - x[_IX["p1"]])
    rhs = f.ode(x, ca.vertcat(u1, w[0], w[2], 0, 0, 0), p)
    inner = ca.Function("ads_retract_full_inner", [x, w, x_op, u_op, ka, bandwidth, p],
                        [ca.jacobian(rhs, x), ca.jacobian(rhs, w)])
    w_op = ca.vertcat(u_op[_IU["u2"]], x_op[_IX["p1"]], u_op[_IU["f_L"]])
    a, b = inner(x_op, w_op, x_op, u_op, ka, bandwidth, p)
    return ca.Function("full_ads_retract_jacobians", [x_op, u_op, ka, bandwidth, p], [a, b],
                       ["x_op", "u_op", "ka", "bandwidth", "p"], ["A", "B"])


@_shared_docs
def full_ads_retract_model(op: OperatingPoint, *, ka: float,
                           bandwidth: float) -> LinearModel:
    """The full 8-state plant, u1 regulating p1 to p1_set − K_a·ẍ_L, u2 held.

    {{Parameters: op, ka}}
    bandwidth : float
        ω_p of the p1 regulator (:func:`pressure_loop_gain_retract`), rad/s.

    Returns
    -------
    LinearModel
        All 8 states, inputs (u2, p1_set, f_L), outputs (x_L, p1, p2, a_L).
    """
    ka = check_ka_retract(ka, op.rig)
    pressure_loop_gain_retract(op, bandwidth)
    return _regulated_model(op, _full_ads_retract_function(), ka, bandwidth, STATES.names,
                            ("u2", "p1_set", "f_L"),
                            "full plant retracting: u1 regulates p1 (ADS on p1), u2 held")
