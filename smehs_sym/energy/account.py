"""The energy account of a simulated run: every power term integrated over the run.

A :class:`~smehs_sym.loop.simulate.SimulationResult` has the plant state at the samples
t_k and the inputs held over each interval [t_k, t_k+1). :func:`energy_of_run`
re-integrates every interval from the recorded x_k with the recorded (u1, u2, f_L) by
classical RK4 (``substeps`` steps, the simulator's RK4 by default), carrying the
integrals of ``plant().power`` (and of each supply model's pump power) as quadrature
states evaluated on the same stages as the plant. So the energies are the integrals of
the model's own power terms along the run, to the RK4 quadrature error.

**The balance.** At every state ``supply + disturbance = losses + work + d(stored)/dt``
holds exactly (:data:`smehs_sym.plant.model.POWER`). Over a phase the account closes it
with the stored energies taken by a second route, from the recorded states alone:

* kinetic energy: ½·m·v² at the phase's first and last samples;
* compression energy of chamber i: ∫(p_i − p_0)·C_i·dp_i with C_i = V_i/β_eff(p_i) the
  model's compliance (with the air-release softening), by composite Simpson in p_i along
  the straight line between consecutive samples (:data:`COMPRESSION_SUBINTERVALS`).
  This is the integral the model's own dp/dt implies (C·dp = (q_net − dV/dt)·dt); it
  is not a function of the state alone, because oil enters a chamber already compressed.

The **residual** ``supply + disturbance − losses − work − Δkinetic − Δcompression`` is
then the disagreement of the two routes: the quadrature error plus, for runs integrated
by CVODES or IDAS, the difference between their trajectory and the RK4 re-integration
(``reintegration_defect``, the largest scaled jump between an interval's end and the
next recorded state; 0 for an RK4 run with the same substeps). ``integration_error``
estimates the quadrature error itself: the largest change of any term, relative to the
phase's supply energy, when the intervals are re-integrated with twice the substeps.

Sign conventions: energies in J, counted relative to tank (pressures minus p_0); inputs
(supply, disturbance) and losses positive; work on the load f_L·v_L positive when the
rod extends against the load; stored energies positive when they grow.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from smehs_sym.energy.supply import DEFAULT_SUPPLIES, Supply
from smehs_sym.loop.plant_step import DEFAULT_SUBSTEPS, STATE_SCALE
from smehs_sym.loop.simulate import SimulationResult, compile_function
from smehs_sym.plant.model import INPUTS, POWER, STATES, STORAGE, SymbolicParameters, plant
from smehs_sym.plant.params import RigParameters

THROTTLING_TERMS: tuple[str, ...] = ("valve1_supply_land", "valve1_tank_land",
                                     "valve2_supply_land", "valve2_tank_land")
"""Throttling losses q·Δp of the four metering edges."""
LEAKAGE_TERMS: tuple[str, ...] = ("valve1_null_leakage", "valve2_null_leakage",
                                  "cross_port_leakage")
"""Losses in the valves' null leakage and the piston seal."""
LIMIT_TERMS: tuple[str, ...] = ("relief", "anti_cavitation")
"""Losses in the chambers' relief and anti-cavitation paths."""
MECHANICAL_LOSS_TERMS: tuple[str, ...] = ("friction", "end_stops")
"""Friction and end-stop contact losses."""
LOSS_TERMS = THROTTLING_TERMS + LEAKAGE_TERMS + LIMIT_TERMS + MECHANICAL_LOSS_TERMS
WORK_TERMS: tuple[str, ...] = ("load", "tank_reference")
"""Work done on the load (and by the tank pressure on the rod section, 0 for p_0 = 0)."""
STORED_TERMS: tuple[str, ...] = ("kinetic", "compression1", "compression2")
"""Rates of stored energy (integrated here as the first route; the balance uses the
states' route)."""
INPUT_TERMS: tuple[str, ...] = ("supply", "disturbance")

GRID_TOLERANCE = 1e-9
"""Relative tolerance with which phase boundaries must lie on the sample grid."""


@dataclass(frozen=True)
class Phase:
    """A window [start, end] of a run, s (on the sample grid).

    Attributes
    ----------
    name : str
        The label of the phase in tables (e.g. ``0-1 s, f_L = 50 kN``).
    start : float
        Start of the window, s; a sample instant of the run, >= 0.
    end : float
        End of the window, s; a later sample instant, at most the run's end.
    """

    name: str
    start: float
    end: float


@dataclass(frozen=True)
class SupplyEnergy:
    """What one supply model makes of a phase.

    Attributes
    ----------
    name, description : str
        The model (``constant`` or ``load-sensing``) and its parameters in words.
    hydraulic_output : float
        Hydraulic energy delivered by the pump, ∫(p_pump − p_0)·Q_pump dt, J.
    input : float
        Energy taken from the pump's drive, hydraulic_output/η, J.
    mean_pump_pressure : float
        Time average of p_pump over the phase, Pa (gauge).
    peak_demand : float
        Largest supply flow the valves drew at the samples of the phase, m³/s.
    pump_flow : float
        The pump's delivery for a fixed pump (nan for flow on demand), m³/s.
    """

    name: str
    description: str
    hydraulic_output: float
    input: float
    mean_pump_pressure: float
    peak_demand: float
    pump_flow: float = math.nan

    @property
    def flow_exceeded(self) -> bool:
        """A fixed pump could not have held p_s: the valves drew more than it delivers."""
        return math.isfinite(self.pump_flow) and self.peak_demand > self.pump_flow


@dataclass(frozen=True)
class PhaseEnergy:
    """The energy account of one phase (all energies in J).

    Attributes
    ----------
    phase : Phase
        The window.
    terms : dict
        Every :data:`~smehs_sym.plant.model.POWER` term integrated over the phase,
        by name (the stored terms by the quadrature route).
    kinetic_change : float
        ½·m·v² at the end minus at the start (states' route).
    compression_change : tuple of float
        Compression energy change of chambers 1 and 2, ∫(p − p_0)·C·dp by
        composite Simpson between the samples (states' route).
    supplies : tuple of SupplyEnergy
        The supply models' view of the phase.
    """

    phase: Phase
    terms: dict[str, float]
    kinetic_change: float
    compression_change: tuple[float, float]
    supplies: tuple[SupplyEnergy, ...]

    @property
    def supply(self) -> float:
        """Hydraulic energy the valves drew from the supply at p_s, (p_s − p_0)·∫q_supply."""
        return self.terms["supply"]

    @property
    def throttling(self) -> float:
        """Throttling loss of the four metering edges."""
        return sum(self.terms[k] for k in THROTTLING_TERMS)

    @property
    def leakage(self) -> float:
        """Null-leakage and piston-seal losses."""
        return sum(self.terms[k] for k in LEAKAGE_TERMS)

    @property
    def losses(self) -> float:
        """All losses: throttling, leakage, relief, anti-cavitation, friction, end stops."""
        return sum(self.terms[k] for k in LOSS_TERMS)

    @property
    def work(self) -> float:
        """Work done on the load (incl. the tank-pressure term, 0 for p_0 = 0)."""
        return sum(self.terms[k] for k in WORK_TERMS)

    @property
    def stored_change(self) -> float:
        """Change of kinetic plus compression energy (states' route)."""
        return self.kinetic_change + sum(self.compression_change)

    @property
    def residual(self) -> float:
        """supply + disturbance − losses − work − Δstored, J."""
        return (self.terms["supply"] + self.terms["disturbance"] - self.losses - self.work
                - self.stored_change)

    @property
    def relative_residual(self) -> float:
        """|residual| / supply energy (nan when the supply energy is 0)."""
        return abs(self.residual) / self.supply if self.supply > 0 else math.nan

    def supply_energy(self, name: str) -> SupplyEnergy:
        """The account of supply model ``name``.

        Parameters
        ----------
        name : str
            A supply model's name (``constant`` or ``load-sensing``).

        Returns
        -------
        SupplyEnergy
            That model's energies over this phase.

        Raises
        ------
        ValueError
            The account has no model of that name.
        """
        for s in self.supplies:
            if s.name == name:
                return s
        raise ValueError(f"no supply {name!r} in this account; known: "
                         f"{[s.name for s in self.supplies]}")


@dataclass(frozen=True)
class EnergyAccount:
    """The energy account of a run: per phase, over the whole run, and its accuracy.

    Attributes
    ----------
    controller_name, scenario_name, solver : str
        What was simulated.
    sample_time : float
        Ts, s.
    substeps : int
        RK4 steps per interval of the re-integration.
    phases : tuple of PhaseEnergy
        The phases asked for (default: split at the load steps).
    total : PhaseEnergy
        The whole run (phase ``whole run``, from 0 to the last accounted sample).
    integration_error : float
        Largest change of any term, relative to its phase's supply energy, with twice
        the substeps (nan when not estimated).
    reintegration_defect : float
        Largest |x_end − x_k+1| / STATE_SCALE over the intervals.
    """

    controller_name: str
    scenario_name: str
    solver: str
    sample_time: float
    substeps: int
    phases: tuple[PhaseEnergy, ...]
    total: PhaseEnergy
    integration_error: float
    reintegration_defect: float

    def phase(self, name: str) -> PhaseEnergy:
        """The phase called ``name``.

        Parameters
        ----------
        name : str
            The :attr:`Phase.name` of one of :attr:`phases`.

        Returns
        -------
        PhaseEnergy
            Its account.

        Raises
        ------
        ValueError
            No phase of that name.
        """
        for ph in self.phases:
            if ph.phase.name == name:
                return ph
        raise ValueError(f"no phase {name!r}; known: {[p.phase.name for p in self.phases]}")

    @property
    def max_relative_residual(self) -> float:
        """Largest relative balance residual over the phases and the whole run (phases
        without supply energy, whose relative residual is nan, left out)."""
        values = [p.relative_residual for p in (*self.phases, self.total)]
        finite = [v for v in values if not math.isnan(v)]
        return max(finite) if finite else math.nan


# --- The integration ------------------------------------------------------------------


@functools.cache
def interval_function(supply_types: tuple[type, ...], sample_time: float, substeps: int,
                      compiled: bool = True) -> ca.Function:
    """``interval(x, u, p, theta) -> (x_end, energy)``: one sample with ``u`` held.

    ``substeps`` classical RK4 steps of ``plant().ode`` (the same stages as
    :func:`smehs_sym.loop.plant_step.rk4_step`), with the integrals of ``plant().power``
    and of each supply model's (pump output, pump pressure) carried along: ``energy`` is
    the POWER terms in J, then per supply type its hydraulic output (J) and ∫p_pump dt
    (Pa·s). ``theta`` holds the supply models' parameters in order. Compiled with gcc
    (cached by its C code) unless ``compiled`` is False.

    Parameters
    ----------
    supply_types : tuple of type
        The supply model classes whose pump integrals are carried
        (:class:`~smehs_sym.energy.supply.ConstantPressureSupply`,
        :class:`~smehs_sym.energy.supply.LoadSensingSupply`), in the order of
        ``theta`` and of the extra ``energy`` entries.
    sample_time : float
        Length of the interval with ``u`` held, s.
    substeps : int
        RK4 steps per interval (>= 1).
    compiled : bool
        Compile with gcc; False keeps CasADi's virtual machine.

    Returns
    -------
    ca.Function
        ``interval(x, u, p, theta) -> (x_end, energy)``: x (8 states, SI), u (the 6
        plant inputs), p (the rig's parameter vector), theta (the supplies'
        parameters); x_end the state after the interval, energy the integrals above.
        Cached per argument tuple.

    Raises
    ------
    ValueError
        ``substeps`` not a positive integer.
    """
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ValueError(f"substeps = {substeps!r} must be a positive integer")
    f = plant()
    n_theta = sum(len(t.theta_names) for t in supply_types)
    x = ca.SX.sym("x", len(STATES))
    u = ca.SX.sym("u", len(INPUTS))
    p = ca.SX.sym("p", len(f.parameter_names))
    theta = ca.SX.sym("theta", n_theta)
    P = SymbolicParameters(p)
    q_index = f.edge_flow_info.index("q_supply")

    def rates(xx: ca.SX) -> tuple[ca.SX, ca.SX]:
        extra, k = [], 0
        q_supply = f.edge_flows(xx, u, p)[q_index]
        for t in supply_types:
            th = theta[k:k + len(t.theta_names)]
            k += len(t.theta_names)
            extra += list(t.pump_power(xx, q_supply, P, th))
        return f.ode(xx, u, p), ca.vertcat(f.power(xx, u, p), *extra)

    h = float(sample_time) / substeps
    k1, w1 = rates(x)
    k2, w2 = rates(x + h / 2 * k1)
    k3, w3 = rates(x + h / 2 * k2)
    k4, w4 = rates(x + h * k3)
    substep = ca.Function("energy_rk4_substep", [x, u, p, theta],
                          [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4),
                           h / 6 * (w1 + 2 * w2 + 2 * w3 + w4)], {"cse": True})
    xm = ca.MX.sym("x", len(STATES))
    um = ca.MX.sym("u", len(INPUTS))
    pm = ca.MX.sym("p", len(f.parameter_names))
    tm = ca.MX.sym("theta", n_theta)
    xk, ek = xm, 0
    for _ in range(substeps):
        xk, de = substep(xk, um, pm, tm)
        ek = ek + de
    name = f"energy_interval_{len(supply_types)}_{substeps}"
    fun = ca.Function(name, [xm, um, pm, tm], [xk, ek], ["x", "u", "p", "theta"],
                      ["x_end", "energy"])
    if compiled:
        fun, _ = compile_function(fun)
    return fun


def _phases(result: SimulationResult, phases: Sequence[Phase] | None) -> list[Phase]:
    t = result.time
    end = float(t[-1])
    if phases is None:
        load = result.load_force
        cuts = [0] + [k for k in range(1, load.size) if load[k] != load[k - 1]] + [t.size - 1]
        return [Phase(f"{t[a]:g}-{t[b]:g} s, f_L = {load[a] / 1e3:g} kN", float(t[a]),
                      float(t[b])) for a, b in zip(cuts[:-1], cuts[1:])]
    out = list(phases)
    for ph in out:
        if not (math.isfinite(ph.start) and math.isfinite(ph.end)
                and 0.0 <= ph.start < ph.end <= end * (1 + GRID_TOLERANCE)):
            raise ValueError(f"phase {ph.name!r}: window [{ph.start!r}, {ph.end!r}] s must "
                             f"satisfy 0 <= start < end <= {end!r} s (the run)")
    return out


def _index(result: SimulationResult, time: float, name: str) -> int:
    ts = result.sample_time
    k = round(time / ts)
    if abs(k * ts - time) > GRID_TOLERANCE * max(abs(time), ts):
        raise ValueError(f"phase {name!r}: {time!r} s is not on the sample grid of Ts = "
                         f"{ts!r} s")
    return min(k, result.time.size - 1)


def _integrate(result: SimulationResult, supplies: Sequence[Supply], substeps: int,
               compiled: bool) -> tuple[np.ndarray, np.ndarray]:
    n = result.commands.shape[0]
    types = tuple(type(s) for s in supplies)
    fun = interval_function(types, result.sample_time, substeps, compiled)
    x0 = result.states[:n].T
    u = np.vstack([result.commands.T, result.load_force[None, :n],
                   np.zeros((len(INPUTS) - 3, n))])
    theta = np.concatenate([np.asarray(s.theta(result.rig), float) for s in supplies]
                           ) if supplies else np.zeros(0)
    x_end, energy = fun.map(n)(x0, u, result.rig.to_vector(), theta)
    return np.array(x_end), np.array(energy)


COMPRESSION_SUBINTERVALS = 16
"""Subintervals per sample of the states' route to the compression energies (composite
Simpson along the straight line between consecutive recorded states). Where a chamber
passes the cavitation zone the compliance changes a thousandfold within 0.2 MPa, so a
trapezoid on the samples alone was off by 7 % there (the guarded BSTDNDO's cap side
cavitates for 6 samples after the §5.3 drop)."""


def _compression_changes(states: np.ndarray, pv: np.ndarray, p0: float
                         ) -> list[np.ndarray]:
    """∫(p_i − p_0)·C_i·dp_i over each sample interval, for both chambers, J.

    The integrand is evaluated on :data:`COMPRESSION_SUBINTERVALS` + 1 points of the
    straight line from x_k to x_k+1 (every state interpolated, so C_i sees the volume
    and the pressure) and integrated by composite Simpson in p_i.
    """
    m = COMPRESSION_SUBINTERVALS
    n = states.shape[0] - 1
    s = np.linspace(0.0, 1.0, m + 1)
    points = (states[:-1, None, :] * (1 - s)[None, :, None]
              + states[1:, None, :] * s[None, :, None]).reshape(n * (m + 1), -1)
    storage = np.array(plant().storage.map(points.shape[0])(points.T, pv))
    weights = np.ones(m + 1)
    weights[1:-1:2], weights[2:-1:2] = 4.0, 2.0
    weights /= 3.0 * m
    out = []
    for i in (1, 2):
        pi = points[:, STATES.index(f"p{i}")]
        g = ((pi - p0) * storage[STORAGE.index(f"C{i}")]).reshape(n, m + 1)
        dp = np.diff(states[:, STATES.index(f"p{i}")])
        out.append((g @ weights) * dp)
    return out


def energy_of_run(result: SimulationResult, *, supplies: Sequence[Supply] = DEFAULT_SUPPLIES,
                  phases: Sequence[Phase] | None = None, substeps: int = DEFAULT_SUBSTEPS,
                  error_estimate: bool = True, compiled: bool = True) -> EnergyAccount:
    """The energy account of ``result`` (see the module docstring).

    Parameters
    ----------
    result : SimulationResult
        A run (any solver; a partial run's recorded intervals are accounted).
    supplies : sequence of supply models
        Supply models to evaluate (:mod:`smehs_sym.energy.supply`); at most one per type.
    phases : sequence of Phase, optional
        Windows on the sample grid; default: the run split at its load steps.
    substeps : int
        RK4 steps per sample interval of the re-integration.
    error_estimate : bool
        Also re-integrate with ``2·substeps`` to estimate the quadrature error.
    compiled : bool
        Compile the interval Function with gcc (cached); False evaluates it in CasADi's
        virtual machine (slower, same numbers to rounding).

    Returns
    -------
    EnergyAccount
        Per phase and over the whole run: every power term integrated (J), the stored
        energy changes by the states' route, the supply models' energies, with the
        balance residual, the quadrature error estimate and the re-integration defect.

    Raises
    ------
    ValueError
        Two supply models of one type, a bad supply parameter, a run without a sample
        interval, or a phase off the sample grid or outside the run.
    """
    names = [s.name for s in supplies]
    if len(set(map(type, supplies))) != len(supplies):
        raise ValueError(f"supplies {names}: at most one model of each type per account")
    for s in supplies:
        s.validate(result.rig)
    n = result.commands.shape[0]
    if n < 1:
        raise ValueError(f"{result.controller_name} on {result.scenario_name}: the run has "
                         "no sample interval to account")
    windows = _phases(result, phases)
    x_end, energy = _integrate(result, supplies, substeps, compiled)
    defect = float(np.max(np.abs((x_end - result.states[1:n + 1].T)
                                 / STATE_SCALE[:, None])))
    f = plant()
    pv = result.rig.to_vector()
    storage = np.array(f.storage.map(n + 1)(result.states[:n + 1].T, pv))
    kinetic = storage[STORAGE.index("kinetic_energy")]
    comp = _compression_changes(result.states[:n + 1], pv, result.rig.tank_pressure)
    # The supply flow at the samples, with the inputs held from each sample (the last
    # sample keeps the last interval's): the peak demand a fixed pump must cover.
    held = np.vstack([result.commands.T[:, :n], result.load_force[None, :n],
                      np.zeros((len(INPUTS) - 3, n))])
    held = np.hstack([held, held[:, -1:]])
    q_supply = np.array(f.edge_flows.map(n + 1)(result.states[:n + 1].T, held, pv)
                        )[f.edge_flow_info.index("q_supply")]

    def account(window: Phase, e: np.ndarray) -> PhaseEnergy:
        a, b = _index(result, window.start, window.name), _index(result, window.end,
                                                                 window.name)
        b = min(b, n)
        part = e[:, a:b].sum(axis=1)
        terms = {name: float(part[k]) for k, name in enumerate(POWER.names)}
        duration = (b - a) * result.sample_time
        out, k = [], len(POWER.names)
        for s in supplies:
            hydraulic, pressure_time = float(part[k]), float(part[k + 1])
            k += 2
            fixed = getattr(s, "resolved_flow", None)
            out.append(SupplyEnergy(
                name=s.name, description=s.describe(result.rig),
                hydraulic_output=hydraulic, input=hydraulic / s.efficiency,
                mean_pump_pressure=pressure_time / duration if duration > 0 else math.nan,
                peak_demand=float(np.max(q_supply[a:b + 1])),
                pump_flow=fixed(result.rig) if fixed is not None else math.nan))
        return PhaseEnergy(
            phase=window, terms=terms, kinetic_change=float(kinetic[b] - kinetic[a]),
            compression_change=(float(comp[0][a:b].sum()), float(comp[1][a:b].sum())),
            supplies=tuple(out))

    whole = Phase("whole run", 0.0, float(result.time[n]))
    parts = tuple(account(w, energy) for w in windows)
    total = account(whole, energy)
    error = math.nan
    if error_estimate:
        _, fine = _integrate(result, supplies, 2 * substeps, compiled)
        joules = list(range(len(POWER.names))) + [len(POWER.names) + 2 * i
                                                  for i in range(len(supplies))]
        error = 0.0
        for w in (*windows, whole):
            a = _index(result, w.start, w.name)
            b = min(_index(result, w.end, w.name), n)
            diff = np.abs(fine[joules, a:b].sum(axis=1) - energy[joules, a:b].sum(axis=1))
            scale = abs(float(energy[0, a:b].sum())) or 1.0
            error = max(error, float(diff.max() / scale))
    return EnergyAccount(
        controller_name=result.controller_name, scenario_name=result.scenario_name,
        solver=result.solver, sample_time=result.sample_time, substeps=substeps,
        phases=parts, total=total, integration_error=error, reintegration_defect=defect)


@dataclass(frozen=True)
class PowerSnapshot:
    """Every power term and each supply model's pump at one state (W, Pa).

    Attributes
    ----------
    terms : dict
        :data:`~smehs_sym.plant.model.POWER` term -> W.
    flows : dict
        :data:`~smehs_sym.plant.model.EDGE_FLOWS` path -> m³/s.
    pump_output, pump_input, pump_pressure : dict
        Supply model name -> hydraulic output (W), drive input (W), pump pressure (Pa).
    """

    terms: dict[str, float]
    flows: dict[str, float]
    pump_output: dict[str, float]
    pump_input: dict[str, float]
    pump_pressure: dict[str, float]


def power_at(state: np.ndarray, inputs: np.ndarray, rig: RigParameters,
             supplies: Sequence[Supply] = DEFAULT_SUPPLIES) -> PowerSnapshot:
    """The power terms at ``state`` with ``inputs`` (e.g. an operating point's).

    Parameters
    ----------
    state : np.ndarray
        ``(8,)`` plant state (x_L m, v_L m/s, p1, p2 Pa, spool positions 1 and
        velocities 1/s).
    inputs : np.ndarray
        ``(6,)`` plant inputs u1, u2 (1), f_L (N), Δ1, Δ2 (Pa/s), Δ3 (N).
    rig : RigParameters
        The plant parameters.
    supplies : sequence of supply models
        The supply models whose pump is evaluated (each validated on ``rig``).

    Returns
    -------
    PowerSnapshot
        Every power term (W), every edge flow (m³/s) and each supply's pump output,
        drive input (W) and pressure (Pa).

    Raises
    ------
    ValueError
        A bad supply parameter.
    """
    f = plant()
    pv = rig.to_vector()
    x = ca.DM(np.asarray(state, float))
    u = ca.DM(np.asarray(inputs, float))
    w = np.array(f.power(x, u, pv)).ravel()
    q = np.array(f.edge_flows(x, u, pv)).ravel()
    out, inp, pres = {}, {}, {}
    P = SymbolicParameters(ca.DM(pv))
    q_supply = ca.DM(q[f.edge_flow_info.index("q_supply")])
    for s in supplies:
        s.validate(rig)
        power, pressure = type(s).pump_power(x, q_supply, P, ca.DM(s.theta(rig)))
        out[s.name] = float(power)
        inp[s.name] = float(power) / s.efficiency
        pres[s.name] = float(pressure)
    return PowerSnapshot(terms=dict(zip(POWER.names, map(float, w))),
                         flows=dict(zip(f.edge_flow_info.names, map(float, q))),
                         pump_output=out, pump_input=inp, pump_pressure=pres)
