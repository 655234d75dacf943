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

Every equation lives in the builders below; linearisation, simulation, tables and C
code all use the CasADi Functions returned by :func:`plant`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca

from smehs_sym.plant.params import RigParameters


@dataclass(frozen=True)
class SignalInfo:
    """Names, units and descriptions of the entries of a signal vector.

    Attributes
    ----------
    names : tuple of str
        Entry names in vector order (e.g. ``"x_L"``, ``"p1"``).
    units : tuple of str
        SI unit of each entry, same order (``"1"`` for dimensionless).
    descriptions : tuple of str
        One-line description of each entry, same order.
    """

    names: tuple[str, ...]
    units: tuple[str, ...]
    descriptions: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        """Position of entry ``name``.

        Parameters
        ----------
        name : str
            One of :attr:`names`.

        Returns
        -------
        int
            Zero-based index of ``name`` in the signal vector.

        Raises
        ------
        ValueError
            If ``name`` is not one of :attr:`names` (the message lists the known ones).
        """
        try:
            return self.names.index(name)
        except ValueError:
            raise ValueError(f"unknown signal {name!r}; known: {self.names}") from None


STATES = SignalInfo(
    names=("x_L", "v_L", "p1", "p2", "x_v1", "v_v1", "x_v2", "v_v2"),
    units=("m", "m/s", "Pa", "Pa", "1", "1/s", "1", "1/s"),
    descriptions=(
        "rod position (0 retracted, L extended)",
        "rod velocity",
        "cap-side (chamber 1) pressure, gauge",
        "rod-side (chamber 2) pressure, gauge",
        "meter-in spool position, normalised",
        "meter-in spool velocity",
        "meter-out spool position, normalised",
        "meter-out spool velocity",
    ),
)
INPUTS = SignalInfo(
    names=("u1", "u2", "f_L", "Delta1", "Delta2", "Delta3"),
    units=("1", "1", "N", "Pa/s", "Pa/s", "N"),
    descriptions=(
        "meter-in valve command, normalised [-1, 1]",
        "meter-out valve command, normalised [-1, 1]",
        "load force opposing extension",
        "uncertainty on dp1/dt, eq. (19)",
        "uncertainty on dp2/dt, eq. (20)",
        "uncertainty force, eq. (21)",
    ),
)
OUTPUTS = SignalInfo(
    names=("x_L", "p1", "p2"),
    units=("m", "Pa", "Pa"),
    descriptions=("measured rod position", "measured cap-side pressure",
                  "measured rod-side pressure"),
)
ALGEBRAIC = SignalInfo(
    names=("q1", "q2"),
    units=("m^3/s", "m^3/s"),
    descriptions=("meter-in valve flow into chamber 1",
                  "meter-out valve flow into chamber 2"),
)
PARAMETER_NAMES: tuple[str, ...] = RigParameters.field_names()

EDGE_FLOWS = SignalInfo(
    names=("q_supply", "q_tank", "q1_supply_land", "q1_tank_land", "q1_null_supply",
           "q1_null_tank", "q2_supply_land", "q2_tank_land", "q2_null_supply",
           "q2_null_tank", "q_cross", "q_relief1", "q_relief2", "q_anticav1",
           "q_anticav2"),
    units=("m^3/s",) * 15,
    descriptions=(
        "total flow drawn from the supply (both valves' supply lands and null paths)",
        "total flow returned to tank (tank lands, null paths and relief, less "
        "anti-cavitation)",
        "valve 1 supply land, supply -> chamber 1", "valve 1 tank land, chamber 1 -> tank",
        "valve 1 null leakage, supply -> chamber 1", "valve 1 null leakage, chamber 1 -> tank",
        "valve 2 supply land, supply -> chamber 2", "valve 2 tank land, chamber 2 -> tank",
        "valve 2 null leakage, supply -> chamber 2", "valve 2 null leakage, chamber 2 -> tank",
        "cross-port (piston seal) leakage, chamber 1 -> chamber 2",
        "relief, chamber 1 -> tank", "relief, chamber 2 -> tank",
        "anti-cavitation, tank -> chamber 1", "anti-cavitation, tank -> chamber 2",
    ),
)
"""The flow of every hydraulic path, m³/s, positive in the direction its description
names (negative when it runs backwards, e.g. a supply land whose chamber is above
p_s). The loss q·Δp of a land or a null path is never negative (φ is odd and
increasing); the smooth relief and anti-cavitation paths carry a negligible flow even
against their pressure difference, which makes their loss slightly negative there."""

POWER = SignalInfo(
    names=("supply", "disturbance",
           "valve1_supply_land", "valve1_tank_land", "valve2_supply_land",
           "valve2_tank_land", "valve1_null_leakage", "valve2_null_leakage",
           "cross_port_leakage", "relief", "anti_cavitation", "friction", "end_stops",
           "load", "kinetic", "compression1", "compression2", "tank_reference", "piston"),
    units=("W",) * 19,
    descriptions=(
        "hydraulic power drawn from the supply, (p_s - p_0)*q_supply",
        "power injected by the uncertainty inputs: (p_i - p_0)*C_i*Delta_i + Delta3*v_L",
        "throttling loss q*dp of valve 1's supply land", "throttling loss of valve 1's tank land",
        "throttling loss of valve 2's supply land", "throttling loss of valve 2's tank land",
        "loss in valve 1's null leakage paths", "loss in valve 2's null leakage paths",
        "loss in the cross-port leakage, C_i*(p1 - p2)^2",
        "loss in the relief paths, q_relief*(p - p_0)",
        "loss in the anti-cavitation paths, q_anticav*(p_0 - p)",
        "friction power F_f*v_L", "power absorbed by the end stops, -F_stop*v_L",
        "power delivered to the load, f_L*v_L",
        "rate of kinetic energy of the moving mass, m*a_L*v_L",
        "rate of compression energy of chamber 1, (p1 - p_0)*C_1*dp1/dt",
        "rate of compression energy of chamber 2, (p2 - p_0)*C_2*dp2/dt",
        "tank pressure on the rod cross-section, -p_0*(A1 - A2)*v_L (0 for p_0 = 0)",
        "hydraulic power on the piston, ((p1 - p_0)*A1 - (p2 - p_0)*A2)*v_L (information)",
    ),
)
"""Power terms of the plant, W. Energies are counted relative to tank (gauge pressure
minus p_0); C_i = V_i/β_eff,i is the chamber compliance of eqs. (19)–(20) with the
air-release softening. Balance, exact at every state by construction:
``supply + disturbance = Σ POWER_OUTPUTS`` (``piston`` is not part of it: it is the
sum of the mechanical terms)."""

POWER_INPUTS: tuple[str, ...] = ("supply", "disturbance")
"""The terms that bring energy into the plant."""
POWER_OUTPUTS: tuple[str, ...] = POWER.names[2:18]
"""The terms the input energy goes to: losses, work on the load, stored energy."""

STORAGE = SignalInfo(
    names=("kinetic_energy", "C1", "C2"),
    units=("J", "m^3/Pa", "m^3/Pa"),
    descriptions=("kinetic energy of the moving mass, m*v_L^2/2",
                  "compliance V1/beta_eff(p1) of chamber 1",
                  "compliance V2/beta_eff(p2) of chamber 2"),
)
"""What the stored energies are made of: ½·m·v² and the chamber compliances (the
compression energy of a chamber is ∫(p − p_0)·C(x, p)·dp along the run)."""


class SymbolicParameters:
    """Attribute access to the entries of a symbolic parameter vector ``p``.

    ``P = SymbolicParameters(p); P.bulk_modulus`` is ``p[k]`` for the right ``k``.
    Derived quantities (areas, valve coefficients) are properties, so every module
    that needs them derives them here and nowhere else.
    """

    def __init__(self, p: ca.SX | ca.MX) -> None:
        if p.numel() != len(PARAMETER_NAMES):
            raise ValueError(
                f"parameter vector has {p.numel()} entries, expected {len(PARAMETER_NAMES)}"
            )
        self._p = p

    def __getattr__(self, name: str) -> ca.SX:
        try:
            k = PARAMETER_NAMES.index(name)
        except ValueError:
            raise AttributeError(name) from None
        return self._p[k]

    @property
    def piston_area(self) -> ca.SX:
        """A1 = π/4·D², m²."""
        return ca.pi / 4 * self.piston_diameter**2

    @property
    def annulus_area(self) -> ca.SX:
        """A2 = π/4·(D² − d²), m²."""
        return ca.pi / 4 * (self.piston_diameter**2 - self.rod_diameter**2)

    @property
    def meter_in_valve_coefficient(self) -> ca.SX:
        """K_v1 = Q_rated,1 / √Δp_land, m³/(s·√Pa) per unit spool opening."""
        return self.meter_in_rated_flow / ca.sqrt(self.rated_land_pressure_drop)

    @property
    def meter_out_valve_coefficient(self) -> ca.SX:
        """K_v2 = Q_rated,2 / √Δp_land, m³/(s·√Pa) per unit spool opening."""
        return self.meter_out_rated_flow / ca.sqrt(self.rated_land_pressure_drop)


# --- Building blocks (symbolic, used by the plant and by the controllers) -------------


def softplus(z: ca.SX) -> ca.SX:
    """log(1 + e^z), evaluated without overflow.

    Parameters
    ----------
    z : ca.SX
        Argument, dimensionless.

    Returns
    -------
    ca.SX
        max(z, 0) + log1p(exp(−|z|)), dimensionless, positive.
    """
    return ca.fmax(z, 0) + ca.log1p(ca.exp(-ca.fabs(z)))


def regularised_sqrt(dp: ca.SX, transition: ca.SX) -> ca.SX:
    """Signed square root sign(Δp)·√|Δp|, blended to a laminar law near Δp = 0.

    Exactly the turbulent law of eqs. (1)–(3) for |Δp| ≥ Δp_t. Inside the band a cubic
    √Δp_t·(5/4·r − 1/4·r³), r = Δp/Δp_t, joins it with matching value and slope, so
    the function is odd, C¹, and has the finite slope 5/(4√Δp_t) at Δp = 0.

    Parameters
    ----------
    dp : ca.SX
        Pressure difference across the orifice Δp, Pa.
    transition : ca.SX
        Half-width Δp_t of the laminar band, Pa (positive).

    Returns
    -------
    ca.SX
        The regularised root φ(Δp), √Pa.
    """
    r = dp / transition
    laminar = ca.sqrt(transition) * (1.25 * r - 0.25 * r**3)
    turbulent = ca.sign(dp) * ca.sqrt(ca.fmax(ca.fabs(dp), transition))
    return ca.if_else(ca.fabs(dp) >= transition, turbulent, laminar)


def _orifice_terms(
    spool: ca.SX, pressure: ca.SX, P: SymbolicParameters
) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX, ca.SX, ca.SX]:
    """The pieces of eqs. (1)–(3) for one valve port: ``(x⁺, x⁻, φ(Δp_s), φ(Δp_t),
    Δp_s, Δp_t)`` with Δp_s = p_s − p (supply land), Δp_t = p − p_0 (tank land).

    The opening is clipped to the rated travel [−1, 1] and split into the two lands with
    x⁺ = (x + |x|)/2, x⁻ = (x − |x|)/2.
    """
    opening = ca.fmin(ca.fmax(spool, -1), 1)
    to_supply = (opening + ca.fabs(opening)) / 2
    to_tank = (opening - ca.fabs(opening)) / 2
    dpt = P.orifice_transition_pressure
    dp_supply = P.supply_pressure - pressure
    dp_tank = pressure - P.tank_pressure
    return (to_supply, to_tank, regularised_sqrt(dp_supply, dpt),
            regularised_sqrt(dp_tank, dpt), dp_supply, dp_tank)


def orifice_flow(
    spool: ca.SX, pressure: ca.SX, coefficient: ca.SX, P: SymbolicParameters
) -> ca.SX:
    """Flow into a chamber through one servo valve, eqs. (1)–(3), m³/s.

    A positive spool connects the chamber to supply (Δp = p_s − p), a negative spool to
    tank (Δp = p − p_0). The opening is clipped to the rated travel [−1, 1]. The split
    into the two lands uses x⁺ = (x + |x|)/2, x⁻ = (x − |x|)/2, so that at x_v = 0
    the derivative is the mean of the two lands' flow gains (a critically lapped valve
    has a kink there). Null leakage K_c0 is added as a laminar term.

    Parameters
    ----------
    spool : ca.SX
        Spool position x_v, units of rated travel (clipped to [−1, 1] here).
    pressure : ca.SX
        Chamber pressure p, Pa gauge.
    coefficient : ca.SX
        Valve flow coefficient K_v, m³/(s·√Pa) per unit opening
        (:attr:`SymbolicParameters.meter_in_valve_coefficient` or the meter-out one).
    P : SymbolicParameters
        Rig parameters (supply and tank pressure, transition pressure, null leakage).

    Returns
    -------
    ca.SX
        Flow into the chamber, m³/s (negative when the chamber drains).
    """
    to_supply, to_tank, root_supply, root_tank, dp_supply, dp_tank = _orifice_terms(
        spool, pressure, P)
    turbulent = coefficient * (to_supply * root_supply + to_tank * root_tank)
    null_leakage = P.valve_null_pressure_coefficient * (dp_supply - dp_tank) / 2
    return turbulent + null_leakage


def orifice_paths(
    spool: ca.SX, pressure: ca.SX, coefficient: ca.SX, P: SymbolicParameters
) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX]:
    """The four flow paths of one valve port, each positive in its own direction, m³/s.

    ``(supply land, tank land, null supply, null tank)``: the metering lands
    K_v·x⁺·φ(p_s − p) from supply into the chamber and −K_v·x⁻·φ(p − p_0) from the
    chamber to tank, and the null leakage of :func:`orifice_flow` read as two laminar
    paths, K_c0/2·(p_s − p) from supply and K_c0/2·(p − p_0) to tank. Their balance
    supply land − tank land + null supply − null tank is :func:`orifice_flow` (to
    rounding): the same terms, summed in another order.

    Parameters
    ----------
    spool : ca.SX
        Spool position x_v, units of rated travel (clipped to [−1, 1] here).
    pressure : ca.SX
        Chamber pressure p, Pa gauge.
    coefficient : ca.SX
        Valve flow coefficient K_v, m³/(s·√Pa) per unit opening.
    P : SymbolicParameters
        Rig parameters.

    Returns
    -------
    tuple of ca.SX
        ``(supply land, tank land, null supply, null tank)`` flows, m³/s each.
    """
    to_supply, to_tank, root_supply, root_tank, dp_supply, dp_tank = _orifice_terms(
        spool, pressure, P)
    half_leak = P.valve_null_pressure_coefficient / 2
    return (coefficient * (to_supply * root_supply), -coefficient * (to_tank * root_tank),
            half_leak * dp_supply, half_leak * dp_tank)


def _limit_terms(pressure: ca.SX, P: SymbolicParameters) -> tuple[ca.SX, ca.SX, ca.SX]:
    """``(g·w, softplus argument below p_cav, softplus argument above p_relief)``."""
    w = P.pressure_limit_width
    g = P.pressure_limit_conductance
    return g * w, (P.cavitation_pressure - pressure) / w, (pressure - P.relief_pressure) / w


def pressure_limit_flow(pressure: ca.SX, P: SymbolicParameters) -> ca.SX:
    """Flow into a chamber through the anti-cavitation and relief paths, m³/s.

    Smooth (softplus) conductances that feed the chamber below the cavitation pressure
    and vent it above the relief pressure; negligible between the two.

    Parameters
    ----------
    pressure : ca.SX
        Chamber pressure p, Pa gauge.
    P : SymbolicParameters
        Rig parameters (cavitation and relief pressures, limit width and conductance).

    Returns
    -------
    ca.SX
        Net flow into the chamber, m³/s (positive below p_cav, negative above p_relief).
    """
    scale, below, above = _limit_terms(pressure, P)
    return scale * (softplus(below) - softplus(above))


def pressure_limit_paths(pressure: ca.SX, P: SymbolicParameters) -> tuple[ca.SX, ca.SX]:
    """``(anti-cavitation inflow, relief outflow)`` of :func:`pressure_limit_flow`, m³/s.

    Both positive; their difference is :func:`pressure_limit_flow` (to rounding). For
    the energy account the anti-cavitation check valve draws from tank and the relief
    vents to tank, both at p_0.

    Parameters
    ----------
    pressure : ca.SX
        Chamber pressure p, Pa gauge.
    P : SymbolicParameters
        Rig parameters.

    Returns
    -------
    tuple of ca.SX
        ``(anti-cavitation flow into the chamber, relief flow out of it)``, m³/s each.
    """
    scale, below, above = _limit_terms(pressure, P)
    return scale * softplus(below), scale * softplus(above)


def cavitation_softening(pressure: ca.SX, P: SymbolicParameters) -> ca.SX:
    """Factor on the bulk modulus for air release and cavitation at low pressure, 1.

    Exactly 1 at and above the air-release pressure p_ar; s_min (the cavitated ratio) at
    and below the cavitation pressure p_cav; in between s_min + (1 − s_min)·r²(3 − 2r),
    r = (p − p_cav)/(p_ar − p_cav), which is C¹. A chamber whose volume grows faster
    than it is fed therefore forms a soft void near p_cav instead of reaching a
    negative absolute pressure, and the void is compressed away (reversibly) when the
    flow turns. Always positive, so the pressure can always rise again.

    Parameters
    ----------
    pressure : ca.SX
        Chamber pressure p, Pa gauge.
    P : SymbolicParameters
        Rig parameters (cavitation and air-release pressures, cavitated modulus ratio).

    Returns
    -------
    ca.SX
        Ratio β_eff/β in [s_min, 1], dimensionless.
    """
    r = (pressure - P.cavitation_pressure) / (P.air_release_pressure - P.cavitation_pressure)
    r = ca.fmin(ca.fmax(r, 0), 1)
    s_min = P.cavitated_bulk_modulus_ratio
    return s_min + (1 - s_min) * r**2 * (3 - 2 * r)


def chamber_volumes(position: ca.SX, P: SymbolicParameters) -> tuple[ca.SX, ca.SX]:
    """Chamber volumes V1 = V01 + A1·x_L and V2 = V02 + A2·(L − x_L), m³.

    Eq. (19) and the physically right form of eq. (20): the paper's V_L2 uses A1 where
    the rod-side area A2 is meant. V02 is the dead volume at full extension, so the
    paper's V_L02 (volume at x_L = 0) equals V02 + A2·L.

    Parameters
    ----------
    position : ca.SX
        Rod extension x_L, m (0 retracted, L extended).
    P : SymbolicParameters
        Rig parameters (dead volumes, areas, stroke).

    Returns
    -------
    tuple of ca.SX
        ``(V1, V2)``: cap-side and rod-side chamber volumes, m³.
    """
    v1 = P.dead_volume_cap + P.piston_area * position
    v2 = P.dead_volume_rod + P.annulus_area * (P.stroke - position)
    return v1, v2


def friction_force(velocity: ca.SX, P: SymbolicParameters) -> ca.SX:
    """Friction opposing motion: viscous b·v (eq. 21) + optional Coulomb/Stribeck, N.

    The Coulomb and Stribeck terms switch sign through tanh(v/v_s), v_s the friction
    smoothing velocity.

    Parameters
    ----------
    velocity : ca.SX
        Rod velocity v_L, m/s.
    P : SymbolicParameters
        Rig parameters (viscous, Coulomb and Stribeck friction, smoothing velocity).

    Returns
    -------
    ca.SX
        Friction force, N, with the sign of the velocity (it enters eq. 21 with a minus).
    """
    direction = ca.tanh(velocity / P.friction_smoothing_velocity)
    stribeck = P.stribeck_excess * ca.exp(-((velocity / P.stribeck_velocity) ** 2))
    return P.viscous_friction * velocity + (P.coulomb_friction + stribeck) * direction


def end_stop_force(position: ca.SX, velocity: ca.SX, P: SymbolicParameters) -> ca.SX:
    """Contact force of the stroke end stops at 0 and L (positive pushes outward), N.

    Smooth spring–damper contacts: penetration measured by w·softplus(·/w), damping
    switched on by the logistic function of the same argument.

    Parameters
    ----------
    position : ca.SX
        Rod extension x_L, m.
    velocity : ca.SX
        Rod velocity v_L, m/s.
    P : SymbolicParameters
        Rig parameters (stroke, end-stop width, stiffness and damping).

    Returns
    -------
    ca.SX
        Contact force on the rod, N (positive in the extending direction, i.e. pushing
        back from the retracted stop; negative at the extended stop).
    """
    w = P.end_stop_width
    below = (0 - position) / w
    beyond = (position - P.stroke) / w
    spring = P.end_stop_stiffness * w * (softplus(below) - softplus(beyond))
    engaged = (1 + ca.tanh(below / 2)) / 2 + (1 + ca.tanh(beyond / 2)) / 2  # logistic
    return spring - P.end_stop_damping * velocity * engaged


SPOOL_STOP_WIDTH = 2e-4
"""Onset of the spools' travel limit, in units of rated travel."""


def spool_stop_penetration(spool: ca.SX) -> ca.SX:
    """softplus((x_v − 1)/w) − softplus((−1 − x_v)/w), w = :data:`SPOOL_STOP_WIDTH`, with
    one softplus: sign(x_v)·softplus((|x_v| − 1)/w).

    The same number in double precision: the argument of the far stop is at most
    −1/w = −5 000, where exp underflows to exactly 0 and that softplus is exactly 0;
    (|x_v| − 1) equals both (x_v − 1) and −(−1 − x_v) bit for bit on its side. Half the
    exp and log1p calls of the spool models (the controller's step evaluates them 32
    times per sample).

    Parameters
    ----------
    spool : ca.SX
        Spool position x_v, units of rated travel.

    Returns
    -------
    ca.SX
        The penetration into the travel stops, in units of w (positive beyond +1,
        negative beyond −1).
    """
    return ca.sign(spool) * softplus((ca.fabs(spool) - 1) / SPOOL_STOP_WIDTH)


def spool_acceleration(
    spool: ca.SX, spool_velocity: ca.SX, command: ca.SX, gain: ca.SX,
    natural_frequency: ca.SX, damping: ca.SX, P: SymbolicParameters
) -> ca.SX:
    """Second-order servo valve, eqs. (17)–(18), with travel limited to [−1, 1].

    ẍ_v = ω²(K_s·sat(u) − x_v) − 2ξω·ẋ_v − spool stop. The amplifier saturates the
    command to [−1, 1]; a stiff smooth stop holds the spool within its rated travel.
    The paper prints 2ξ·ẋ_v in (17)–(18); its own c7 = −2ω_vξ_v shows 2ξω is meant.

    Parameters
    ----------
    spool : ca.SX
        Spool position x_v, units of rated travel.
    spool_velocity : ca.SX
        Spool velocity ẋ_v, rated travel per second (1/s).
    command : ca.SX
        Valve command u, normalised (saturated to [−1, 1] here).
    gain : ca.SX
        Valve gain K_s, spool opening per unit command (dimensionless).
    natural_frequency : ca.SX
        Valve natural frequency ω_v, rad/s.
    damping : ca.SX
        Valve damping ratio ξ_v, dimensionless.
    P : SymbolicParameters
        Rig parameters (the spool stop frequency ratio).

    Returns
    -------
    ca.SX
        Spool acceleration ẍ_v, rated travel per second squared (1/s²).
    """
    w2 = natural_frequency**2
    sat_u = ca.fmin(ca.fmax(command, -1), 1)
    stop = P.spool_stop_frequency_ratio * w2 * SPOOL_STOP_WIDTH * spool_stop_penetration(spool)
    return w2 * (gain * sat_u - spool) - 2 * damping * natural_frequency * spool_velocity - stop


# --- The plant ------------------------------------------------------------------------


def plant_equations(
    x: ca.SX, u: ca.SX, p: ca.SX, flows: ca.SX | None = None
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
        If ``p`` does not have one entry per rig parameter.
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
    dp1 = (q1_in + pressure_limit_flow(p1, P) - leak12 - a1 * v_l) * beta1 / v1 + delta1
    dp2 = (q2_in + pressure_limit_flow(p2, P) + leak12 + a2 * v_l) * beta2 / v2 + delta2
    force = (
        p1 * a1 - p2 * a2 - friction_force(v_l, P) - f_load
        + end_stop_force(x_l, v_l, P) + delta3
    )
    acc = force / P.moving_mass  # eq. (21)
    acc_v1 = spool_acceleration(
        xv1, vv1, u1, P.meter_in_valve_gain, P.meter_in_valve_natural_frequency,
        P.meter_in_valve_damping, P,
    )
    acc_v2 = spool_acceleration(
        xv2, vv2, u2, P.meter_out_valve_gain, P.meter_out_valve_natural_frequency,
        P.meter_out_valve_damping, P,
    )
    xdot = ca.vertcat(v_l, acc, dp1, dp2, vv1, acc_v1, vv2, acc_v2)
    eq = {"xdot": xdot, "q1": q1, "q2": q2, "V1": v1, "V2": v2,
          "y": ca.vertcat(x_l, p1, p2)}
    eq.update(_energy_expressions(x, u, P, v1 / beta1, v2 / beta2, xdot))
    return eq


def _energy_expressions(x: ca.SX, u: ca.SX, P: SymbolicParameters, c1: ca.SX, c2: ca.SX,
                        xdot: ca.SX) -> dict[str, ca.SX]:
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
    ac1, rl1 = pressure_limit_paths(p1, P)
    ac2, rl2 = pressure_limit_paths(p2, P)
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
        "friction": friction_force(v_l, P) * v_l,
        "end_stops": -end_stop_force(x_l, v_l, P) * v_l,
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


@functools.cache
def plant() -> PlantFunctions:
    """The plant's CasADi Functions (built once per process).

    Returns
    -------
    PlantFunctions
        ``ode(x, u, p)``, ``measure(x)``, ``valve_flows(x, u, p)`` and
        ``dae(x, z, u, p)``, with the rig parameters ``p`` a symbolic input
        (``RigParameters.to_vector()``); see ``docs/model.md``.
    """
    x, u, p, z = _symbols()
    eq = plant_equations(x, u, p)
    ode = ca.Function("smehs_ode", [x, u, p], [eq["xdot"]], ["x", "u", "p"], ["xdot"])
    measure = ca.Function("smehs_measure", [x], [eq["y"]], ["x"], ["y"])
    flows = ca.Function(
        "smehs_valve_flows", [x, u, p], [eq["q1"], eq["q2"]], ["x", "u", "p"], ["q1", "q2"]
    )
    # DAE: the same equations with the valve flows as algebraic variables z and the
    # orifice laws as the algebraic residual.
    eq_z = plant_equations(x, u, p, flows=z)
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

