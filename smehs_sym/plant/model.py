"""The SMEHS plant, written once, symbolically, in CasADi.

Paper eqs. (1)–(3) (orifices), (17)–(18) (servo valves), (19)–(20) (chambers) and
(21) (piston and load), completed by the physical limits a simulation needs: a smooth
laminar/turbulent orifice law, anti-cavitation and relief paths, stroke end stops,
spool travel limits, valve null leakage and optional Coulomb/Stribeck friction.

Conventions
-----------
* ``x_L`` is the rod extension, 0 (retracted) … L (extended). Chamber 1 is the cap
  (piston) side, area A1; chamber 2 the rod side, area A2.
* Spool positions are normalised to the rated travel, ``x_v ∈ [−1, 1]``. For **both**
  valves a positive spool connects the chamber to supply and a negative spool connects
  it to tank (eq. 3). ``q1`` and ``q2`` are flows *into* chambers 1 and 2. Extending
  therefore means ``x_v1 > 0`` (meter-in) and ``x_v2 < 0`` (meter-out).
* Pressures are gauge, Pa.

Every equation lives in the symbolic building blocks of :mod:`smehs_sym.plant.blocks`,
assembled below; linearisation, simulation, tables and C code all use the CasADi
Functions returned by :func:`plant`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca

from smehs_sym.plant.blocks import (
    SMOOTH_FORMS,
    SPOOL_STOP_WIDTH,
    SymbolicParameters,
    cavitation_softening,
    chamber_volumes,
    end_stop_force,
    friction_force,
    orifice_flow,
    orifice_paths,
    pressure_limit_flow,
    pressure_limit_paths,
    regularised_sqrt,
    softplus,
    spool_acceleration,
    spool_stop_penetration,
)
from smehs_sym.plant.signals import (
    ALGEBRAIC,
    EDGE_FLOWS,
    INPUTS,
    OUTPUTS,
    PARAMETER_NAMES,
    POWER,
    POWER_INPUTS,
    POWER_OUTPUTS,
    STATES,
    STORAGE,
    SignalInfo,
)

__all__ = [
    "ALGEBRAIC",
    "EDGE_FLOWS",
    "INPUTS",
    "OUTPUTS",
    "PARAMETER_NAMES",
    "POWER",
    "POWER_INPUTS",
    "POWER_OUTPUTS",
    "PlantFunctions",
    "SPOOL_STOP_WIDTH",
    "STATES",
    "STORAGE",
    "SMOOTH_FORMS",
    "SignalInfo",
    "SymbolicParameters",
    "cavitation_softening",
    "chamber_volumes",
    "end_stop_force",
    "friction_force",
    "orifice_flow",
    "orifice_paths",
    "plant",
    "plant_equations",
    "pressure_limit_flow",
    "pressure_limit_paths",
    "regularised_sqrt",
    "softplus",
    "spool_acceleration",
    "spool_stop_penetration",
]


# --- The plant ------------------------------------------------------------------------


def plant_equations(
    x: ca.SX, u: ca.SX, p: ca.SX, flows: ca.SX | None = None, form: str = "exact"
) -> dict[str, ca.SX]:
    """All named plant expressions for state ``x``, input ``u`` and parameters ``p``.

    With ``flows`` = (q1, q2) given, the chamber equations use those valve flows
    instead of the orifice law (the DAE form); ``q1``, ``q2`` in the result are always
    the orifice law's values.

    Besides the equations (``xdot``, ``q1``, ``q2``, ``V1``, ``V2``, ``y``) the result
    holds the energy account's expressions: every path's flow by its
    :data:`EDGE_FLOWS` name, every power term as ``P_<name>`` (:data:`POWER`), and the
    vectors ``edge_flows``, ``power`` and ``storage`` (:data:`STORAGE`). They use the
    orifice law's flows and the rates ``xdot`` of this call (in the DAE form: on the
    consistent manifold z = orifice flows).

    Parameters
    ----------
    x : ca.SX
        State vector, 8 entries in :data:`STATES` order and units (m, m/s, Pa, Pa, 1,
        1/s, 1, 1/s).
    u : ca.SX
        Input vector, 6 entries in :data:`INPUTS` order (commands 1, load force N,
        uncertainties Pa/s, Pa/s, N).
    p : ca.SX
        Parameter vector in :data:`PARAMETER_NAMES` order (``RigParameters.to_vector()``).
    flows : ca.SX or None
        Valve flows (q1, q2) into chambers 1 and 2, m³/s, to use in the chamber
        equations instead of the orifice law; None uses the orifice law.
    form : {"exact", "polynomial"}
        How the smooth limits (pressure limits, end stops, Coulomb friction's sign, spool
        stops) are written, :data:`~smehs_sym.plant.blocks.SMOOTH_FORMS`; ``"exact"`` is
        the model, ``"polynomial"`` its transcendental-free fast form.

    Returns
    -------
    dict of str to ca.SX
        Named expressions: ``xdot`` (state rates, units of :data:`STATES` per second),
        ``q1``, ``q2`` (m³/s), ``V1``, ``V2`` (m³), ``y`` (x_L m, p1 Pa, p2 Pa), the
        :data:`EDGE_FLOWS` by name (m³/s), ``P_<name>`` power terms (W) and the vectors
        ``edge_flows``, ``power``, ``storage``.

    Raises
    ------
    ValueError
        If ``p`` does not have one entry per rig parameter, or ``form`` is unknown.
    """
    P = SymbolicParameters(p)
    x_l, v_l, p1, p2, xv1, vv1, xv2, vv2 = (x[k] for k in range(8))
    u1, u2, f_load, delta1, delta2, delta3 = (u[k] for k in range(6))
    a1, a2 = P.piston_area, P.annulus_area
    v1, v2 = chamber_volumes(x_l, P)

    q1 = orifice_flow(xv1, p1, P.meter_in_valve_coefficient, P)  # eqs. (1), (3)
    q2 = orifice_flow(xv2, p2, P.meter_out_valve_coefficient, P)  # eqs. (2), (3)
    q1_in, q2_in = (q1, q2) if flows is None else (flows[0], flows[1])
    leak12 = P.cross_port_leakage * (p1 - p2)

    beta1 = P.bulk_modulus * cavitation_softening(p1, P)
    beta2 = P.bulk_modulus * cavitation_softening(p2, P)
    dp1 = (q1_in + pressure_limit_flow(p1, P, form) - leak12 - a1 * v_l) * beta1 / v1 + delta1
    dp2 = (q2_in + pressure_limit_flow(p2, P, form) + leak12 + a2 * v_l) * beta2 / v2 + delta2
    force = (
        p1 * a1 - p2 * a2 - friction_force(v_l, P, form) - f_load
        + end_stop_force(x_l, v_l, P, form) + delta3
    )
    acc = force / P.moving_mass  # eq. (21)
    acc_v1 = spool_acceleration(
        xv1, vv1, u1, P.meter_in_valve_gain, P.meter_in_valve_natural_frequency,
        P.meter_in_valve_damping, P, form,
    )
    acc_v2 = spool_acceleration(
        xv2, vv2, u2, P.meter_out_valve_gain, P.meter_out_valve_natural_frequency,
        P.meter_out_valve_damping, P, form,
    )
    xdot = ca.vertcat(v_l, acc, dp1, dp2, vv1, acc_v1, vv2, acc_v2)
    eq = {"xdot": xdot, "q1": q1, "q2": q2, "V1": v1, "V2": v2,
          "y": ca.vertcat(x_l, p1, p2)}
    eq.update(_energy_expressions(x, u, P, v1 / beta1, v2 / beta2, xdot, form))
    return eq


def _energy_expressions(x: ca.SX, u: ca.SX, P: SymbolicParameters, c1: ca.SX, c2: ca.SX,
                        xdot: ca.SX, form: str = "exact") -> dict[str, ca.SX]:
    """Flows of every path, power terms and storage of the plant (named expressions).

    Built from the same building blocks as the equations above (:func:`orifice_paths`,
    :func:`pressure_limit_paths`, :func:`friction_force`, :func:`end_stop_force`) and the
    plant's own rates ``xdot``; nothing of the model is re-typed. Every flow is positive
    in its nominal direction, every loss is q·(p_from − p_to).
    """
    x_l, v_l, p1, p2, xv1, _, xv2, _ = (x[k] for k in range(8))
    f_load, delta1, delta2, delta3 = (u[k] for k in range(2, 6))
    ps, p0 = P.supply_pressure, P.tank_pressure
    a1, a2 = P.piston_area, P.annulus_area
    s1, t1, n1s, n1t = orifice_paths(xv1, p1, P.meter_in_valve_coefficient, P)
    s2, t2, n2s, n2t = orifice_paths(xv2, p2, P.meter_out_valve_coefficient, P)
    ac1, rl1 = pressure_limit_paths(p1, P, form)
    ac2, rl2 = pressure_limit_paths(p2, P, form)
    cross = P.cross_port_leakage * (p1 - p2)
    q_supply = s1 + n1s + s2 + n2s
    q_tank = t1 + n1t + t2 + n2t + rl1 + rl2 - ac1 - ac2
    g1, g2 = p1 - p0, p2 - p0  # pressures above tank
    flows = (q_supply, q_tank, s1, t1, n1s, n1t, s2, t2, n2s, n2t, cross, rl1, rl2, ac1, ac2)
    power = {
        "supply": (ps - p0) * q_supply,
        "disturbance": g1 * c1 * delta1 + g2 * c2 * delta2 + delta3 * v_l,
        "valve1_supply_land": s1 * (ps - p1),
        "valve1_tank_land": t1 * g1,
        "valve2_supply_land": s2 * (ps - p2),
        "valve2_tank_land": t2 * g2,
        "valve1_null_leakage": n1s * (ps - p1) + n1t * g1,
        "valve2_null_leakage": n2s * (ps - p2) + n2t * g2,
        "cross_port_leakage": cross * (p1 - p2),
        "relief": rl1 * g1 + rl2 * g2,
        "anti_cavitation": -(ac1 * g1 + ac2 * g2),
        "friction": friction_force(v_l, P, form) * v_l,
        "end_stops": -end_stop_force(x_l, v_l, P, form) * v_l,
        "load": f_load * v_l,
        "kinetic": P.moving_mass * xdot[1] * v_l,
        "compression1": g1 * c1 * xdot[2],
        "compression2": g2 * c2 * xdot[3],
        "tank_reference": -p0 * (a1 - a2) * v_l,
        "piston": (g1 * a1 - g2 * a2) * v_l,
    }
    return {
        **dict(zip(EDGE_FLOWS.names, flows)),
        **{f"P_{k}": v for k, v in power.items()},
        "edge_flows": ca.vertcat(*flows),
        "power": ca.vertcat(*(power[k] for k in POWER.names)),
        "storage": ca.vertcat(P.moving_mass * v_l**2 / 2, c1, c2),
    }


@dataclass(frozen=True)
class PlantFunctions:
    """CasADi Functions of the plant, all built from :func:`plant_equations`.

    Attributes
    ----------
    ode : ca.Function
        ``ode(x, u, p) -> xdot``.
    measure : ca.Function
        ``measure(x) -> y`` with y = (x_L, p1, p2).
    valve_flows : ca.Function
        ``valve_flows(x, u, p) -> (q1, q2)``.
    dae : ca.Function
        ``dae(x, z, u, p) -> (ode, alg)``: semi-explicit index-1 DAE with the valve
        flows z = (q1, q2) as algebraic variables (for IDAS).
    edge_flows : ca.Function
        ``edge_flows(x, u, p) -> q``: the flow of every path (:data:`EDGE_FLOWS`), m³/s.
    power : ca.Function
        ``power(x, u, p) -> w``: the power terms (:data:`POWER`), W.
    storage : ca.Function
        ``storage(x, p) -> s``: kinetic energy (J) and chamber compliances (m³/Pa)
        (:data:`STORAGE`).
    states : SignalInfo
        Names and units of the state vector x (:data:`STATES`).
    inputs : SignalInfo
        Names and units of the input vector u (:data:`INPUTS`).
    outputs : SignalInfo
        Names and units of the measurement y (:data:`OUTPUTS`).
    algebraic : SignalInfo
        Names and units of the DAE's algebraic variables z (:data:`ALGEBRAIC`).
    edge_flow_info : SignalInfo
        Names and units of the ``edge_flows`` output (:data:`EDGE_FLOWS`).
    power_info : SignalInfo
        Names and units of the ``power`` output (:data:`POWER`).
    storage_info : SignalInfo
        Names and units of the ``storage`` output (:data:`STORAGE`).
    parameter_names : tuple of str
        Rig parameter names in the order of the parameter vector p.
    """

    ode: ca.Function
    measure: ca.Function
    valve_flows: ca.Function
    dae: ca.Function
    edge_flows: ca.Function
    power: ca.Function
    storage: ca.Function
    states: SignalInfo = STATES
    inputs: SignalInfo = INPUTS
    outputs: SignalInfo = OUTPUTS
    algebraic: SignalInfo = ALGEBRAIC
    edge_flow_info: SignalInfo = EDGE_FLOWS
    power_info: SignalInfo = POWER
    storage_info: SignalInfo = STORAGE
    parameter_names: tuple[str, ...] = PARAMETER_NAMES


def _symbols() -> tuple[ca.SX, ca.SX, ca.SX, ca.SX]:
    x = ca.SX.sym("x", len(STATES))
    u = ca.SX.sym("u", len(INPUTS))
    p = ca.SX.sym("p", len(PARAMETER_NAMES))
    z = ca.SX.sym("z", len(ALGEBRAIC))
    return x, u, p, z


def plant(form: str = "exact") -> PlantFunctions:
    """The plant's CasADi Functions (built once per process and form).

    Parameters
    ----------
    form : {"exact", "polynomial"}
        How the smooth limits are written (:func:`plant_equations`); ``"exact"``, the
        default, is the model.

    Returns
    -------
    PlantFunctions
        ``ode(x, u, p)``, ``measure(x)``, ``valve_flows(x, u, p)`` and
        ``dae(x, z, u, p)``, with the rig parameters ``p`` a symbolic input
        (``RigParameters.to_vector()``); see ``docs/model.md``.
    """
    return _plant(form)  # plant() and plant("exact") are the same object


@functools.cache
def _plant(form: str) -> PlantFunctions:
    x, u, p, z = _symbols()
    eq = plant_equations(x, u, p, form=form)
    ode = ca.Function("smehs_ode", [x, u, p], [eq["xdot"]], ["x", "u", "p"], ["xdot"])
    measure = ca.Function("smehs_measure", [x], [eq["y"]], ["x"], ["y"])
    flows = ca.Function(
        "smehs_valve_flows", [x, u, p], [eq["q1"], eq["q2"]], ["x", "u", "p"], ["q1", "q2"]
    )
    # DAE: the same equations with the valve flows as algebraic variables z and the
    # orifice laws as the algebraic residual.
    eq_z = plant_equations(x, u, p, flows=z, form=form)
    alg = z - ca.vertcat(eq["q1"], eq["q2"])
    dae = ca.Function(
        "smehs_dae", [x, z, u, p], [eq_z["xdot"], alg], ["x", "z", "u", "p"], ["ode", "alg"]
    )
    edge_flows = ca.Function("smehs_edge_flows", [x, u, p], [eq["edge_flows"]],
                             ["x", "u", "p"], ["q"])
    power = ca.Function("smehs_power", [x, u, p], [eq["power"]], ["x", "u", "p"], ["w"])
    storage = ca.Function("smehs_storage", [x, p], [eq["storage"]], ["x", "p"], ["s"])
    return PlantFunctions(ode=ode, measure=measure, valve_flows=flows, dae=dae,
                          edge_flows=edge_flows, power=power, storage=storage)
