"""The named signals of the SMEHS plant (:mod:`smehs_sym.plant.model`): states, inputs,
outputs, algebraic flows, the flow of every hydraulic path, the power terms and the
stored energies, each with its units and descriptions.
"""

from __future__ import annotations

from dataclasses import dataclass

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
