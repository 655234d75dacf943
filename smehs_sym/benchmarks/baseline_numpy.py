"""Plain numpy/scipy baselines for the benchmark (benchmark-only, not used by the library).

What an engineer without smehs-sym would write: the SMEHS plant of
``smehs_sym/plant/model.py``
transcribed by hand into plain Python/numpy, with its analytic Jacobian, for
``scipy.integrate.solve_ivp``. It transcribes the *whole* library model (regularised
orifice law, null leakage, anti-cavitation/relief paths, the bulk-modulus softening of
air release/cavitation, stroke end stops, spool travel limits, optional friction), so
that both sides of the benchmark integrate the same equations; ``smehs_sym.benchmarks``
checks the transcription against the CasADi model before it times anything, and
``tests/test_benchmark.py`` checks it (and its Jacobian) everywhere, limits included.

Scalar ``math`` is used inside (the fastest plain-Python form for an 8-state model);
the results are numpy arrays, as ``solve_ivp`` expects.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from smehs_sym.docstrings import fill_from
from smehs_sym.plant.params import RigParameters


def _softplus(z: float) -> float:
    """log(1 + e^z) without overflow."""
    return max(z, 0.0) + math.log1p(math.exp(-abs(z)))


def _logistic(z: float) -> float:
    """d softplus / dz = 1 / (1 + e^-z), without overflow."""
    return 0.5 * (1.0 + math.tanh(0.5 * z))


def _sign(z: float) -> float:
    return (z > 0.0) - (z < 0.0)


_DOC_STATE_INPUT = """\
Parameters
----------
x : numpy.ndarray
    State, 8 entries (x_L m, v_L m/s, p1 Pa, p2 Pa, x_v1 1, v_v1 1/s, x_v2 1,
    v_v2 1/s).
u : numpy.ndarray
    Input, 6 entries (u1, u2 normalised, f_L N, Delta1, Delta2 Pa/s, Delta3 N).
"""
"""Numpydoc entries shared by rhs_and_jacobian, rhs and jacobian (:mod:`smehs_sym.docstrings`)."""
_state_input_docs = fill_from({"state_input": _DOC_STATE_INPUT})


class NumpyPlant:
    """Hand transcription of the SMEHS plant, eqs. (1)-(3), (17)-(21) with the limits.

    Parameters
    ----------
    rig : RigParameters
        Rig parameters (the same object the CasADi model is evaluated with).
    """

    def __init__(self, rig: RigParameters) -> None:
        self.rig = rig
        self.a1 = math.pi / 4 * rig.piston_diameter**2
        self.a2 = math.pi / 4 * (rig.piston_diameter**2 - rig.rod_diameter**2)
        self.kv1 = rig.meter_in_rated_flow / math.sqrt(rig.rated_land_pressure_drop)
        self.kv2 = rig.meter_out_rated_flow / math.sqrt(rig.rated_land_pressure_drop)

    # --- pieces, each returning (value, derivatives) ------------------------------
    def _rsqrt(self, dp: float) -> tuple[float, float]:
        """Regularised signed square root and its slope."""
        t = self.rig.orifice_transition_pressure
        if abs(dp) >= t:
            s = math.sqrt(abs(dp))
            return _sign(dp) * s, 0.5 / s
        r = dp / t
        st = math.sqrt(t)
        return st * (1.25 * r - 0.25 * r**3), st * (1.25 - 0.75 * r * r) / t

    def _orifice(self, spool: float, p: float, kv: float) -> tuple[float, float, float]:
        """Valve flow into a chamber, eqs. (1)-(3): (q, dq/dspool, dq/dp)."""
        rig = self.rig
        o = min(max(spool, -1.0), 1.0)
        inside = 1.0 if -1.0 < spool < 1.0 else 0.0
        sup = (o + abs(o)) / 2
        tank = (o - abs(o)) / 2
        s_sup, ds_sup = self._rsqrt(rig.supply_pressure - p)
        s_tank, ds_tank = self._rsqrt(p - rig.tank_pressure)
        sg = _sign(o)
        q = kv * (sup * s_sup + tank * s_tank)
        q += rig.valve_null_pressure_coefficient * (
            (rig.supply_pressure - p) - (p - rig.tank_pressure)) / 2
        dq_ds = inside * kv * ((1 + sg) / 2 * s_sup + (1 - sg) / 2 * s_tank)
        dq_dp = kv * (-sup * ds_sup + tank * ds_tank) - rig.valve_null_pressure_coefficient
        return q, dq_ds, dq_dp

    def _limit_flow(self, p: float) -> tuple[float, float]:
        """Anti-cavitation and relief inflow and its slope."""
        rig = self.rig
        w, g = rig.pressure_limit_width, rig.pressure_limit_conductance
        lo = (rig.cavitation_pressure - p) / w
        hi = (p - rig.relief_pressure) / w
        return g * w * (_softplus(lo) - _softplus(hi)), -g * (_logistic(lo) + _logistic(hi))

    def _softening(self, p: float) -> tuple[float, float]:
        """Bulk-modulus factor for air release/cavitation at low pressure, and its slope."""
        rig = self.rig
        span = rig.air_release_pressure - rig.cavitation_pressure
        r = (p - rig.cavitation_pressure) / span
        s_min = rig.cavitated_bulk_modulus_ratio
        if r <= 0.0 or r >= 1.0:
            return (s_min if r <= 0.0 else 1.0), 0.0
        return s_min + (1 - s_min) * r * r * (3 - 2 * r), (1 - s_min) * 6 * r * (1 - r) / span

    def _friction(self, v: float) -> tuple[float, float]:
        rig = self.rig
        th = math.tanh(v / rig.friction_smoothing_velocity)
        e = math.exp(-((v / rig.stribeck_velocity) ** 2))
        c = rig.coulomb_friction + rig.stribeck_excess * e
        f = rig.viscous_friction * v + c * th
        df = (rig.viscous_friction
              + rig.stribeck_excess * e * (-2 * v / rig.stribeck_velocity**2) * th
              + c * (1 - th * th) / rig.friction_smoothing_velocity)
        return f, df

    def _end_stop(self, x: float, v: float) -> tuple[float, float, float]:
        rig = self.rig
        w = rig.end_stop_width
        below = -x / w
        beyond = (x - rig.stroke) / w
        tb, ty = math.tanh(below / 2), math.tanh(beyond / 2)
        engaged = (1 + tb) / 2 + (1 + ty) / 2
        f = rig.end_stop_stiffness * w * (_softplus(below) - _softplus(beyond))
        f -= rig.end_stop_damping * v * engaged
        dengaged = (1 - tb * tb) / 4 * (-1 / w) + (1 - ty * ty) / 4 * (1 / w)
        dfdx = (-rig.end_stop_stiffness * (_logistic(below) + _logistic(beyond))
                - rig.end_stop_damping * v * dengaged)
        return f, dfdx, -rig.end_stop_damping * engaged

    def _spool(self, xv: float, vv: float, u: float, gain: float, wn: float,
               zeta: float) -> tuple[float, float, float]:
        """Servo valve spool acceleration, eqs. (17)-(18): (a, da/dxv, da/dvv)."""
        w2 = wn * wn
        k = self.rig.spool_stop_frequency_ratio * w2
        width = 2e-4
        hi, lo = (xv - 1) / width, (-1 - xv) / width
        stop = k * width * (_softplus(hi) - _softplus(lo))
        sat = min(max(u, -1.0), 1.0)
        a = w2 * (gain * sat - xv) - 2 * zeta * wn * vv - stop
        return a, -w2 - k * (_logistic(hi) + _logistic(lo)), -2 * zeta * wn

    # --- the model ----------------------------------------------------------------
    @_state_input_docs
    def rhs_and_jacobian(self, x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """State derivative and its Jacobian d xdot / d x (8 x 8).

        {{state_input}}

        Returns
        -------
        tuple of numpy.ndarray
            ``(xdot, J)``: state rates (units of x per second) and the 8 × 8 Jacobian.
        """
        rig = self.rig
        xl, v, p1, p2, xv1, vv1, xv2, vv2 = (float(s) for s in x)
        u1, u2, fl, d1, d2, d3 = (float(s) for s in u)
        a1, a2, be, ci = self.a1, self.a2, rig.bulk_modulus, rig.cross_port_leakage
        vol1 = rig.dead_volume_cap + a1 * xl
        vol2 = rig.dead_volume_rod + a2 * (rig.stroke - xl)
        q1, dq1_ds, dq1_dp = self._orifice(xv1, p1, self.kv1)  # eqs. (1), (3)
        q2, dq2_ds, dq2_dp = self._orifice(xv2, p2, self.kv2)  # eqs. (2), (3)
        ql1, dql1 = self._limit_flow(p1)
        ql2, dql2 = self._limit_flow(p2)
        n1 = q1 + ql1 - ci * (p1 - p2) - a1 * v
        n2 = q2 + ql2 + ci * (p1 - p2) + a2 * v
        s1, ds1 = self._softening(p1)  # air release / cavitation softening of beta_e
        s2, ds2 = self._softening(p2)
        g1, g2 = be * s1 / vol1, be * s2 / vol2
        dp1 = n1 * g1 + d1  # eq. (19)
        dp2 = n2 * g2 + d2  # eq. (20), with A2 (docs/deviations.md)
        fr, dfr = self._friction(v)
        fs, dfs_dx, dfs_dv = self._end_stop(xl, v)
        m = rig.moving_mass
        acc = (p1 * a1 - p2 * a2 - fr - fl + fs + d3) / m  # eq. (21)
        av1, dav1_dx, dav1_dv = self._spool(
            xv1, vv1, u1, rig.meter_in_valve_gain, rig.meter_in_valve_natural_frequency,
            rig.meter_in_valve_damping)  # eq. (17)
        av2, dav2_dx, dav2_dv = self._spool(
            xv2, vv2, u2, rig.meter_out_valve_gain, rig.meter_out_valve_natural_frequency,
            rig.meter_out_valve_damping)  # eq. (18)
        f = np.array([v, acc, dp1, dp2, vv1, av1, vv2, av2])
        J = np.zeros((8, 8))
        J[0, 1] = 1.0
        J[1, 0] = dfs_dx / m
        J[1, 1] = (dfs_dv - dfr) / m
        J[1, 2] = a1 / m
        J[1, 3] = -a2 / m
        J[2, 0] = -n1 * g1 / vol1 * a1
        J[2, 1] = -a1 * g1
        J[2, 2] = (dq1_dp + dql1 - ci) * g1 + n1 * be * ds1 / vol1
        J[2, 3] = ci * g1
        J[2, 4] = dq1_ds * g1
        J[3, 0] = n2 * g2 / vol2 * a2
        J[3, 1] = a2 * g2
        J[3, 2] = ci * g2
        J[3, 3] = (dq2_dp + dql2 - ci) * g2 + n2 * be * ds2 / vol2
        J[3, 6] = dq2_ds * g2
        J[4, 5] = 1.0
        J[5, 4], J[5, 5] = dav1_dx, dav1_dv
        J[6, 7] = 1.0
        J[7, 6], J[7, 7] = dav2_dx, dav2_dv
        return f, J

    @_state_input_docs
    def rhs(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """State derivative xdot = f(x, u).

        {{state_input}}

        Returns
        -------
        numpy.ndarray
            xdot, units of x per second.
        """
        return self.rhs_and_jacobian(x, u)[0]

    @_state_input_docs
    def jacobian(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Jacobian d xdot / d x.

        {{state_input}}

        Returns
        -------
        numpy.ndarray
            The 8 × 8 Jacobian ∂ẋ/∂x.
        """
        return self.rhs_and_jacobian(x, u)[1]

    def measure(self, x: np.ndarray) -> np.ndarray:
        """Outputs y = (x_L, p1, p2).

        Parameters
        ----------
        x : numpy.ndarray
            State, 8 entries (x_L m, v_L m/s, p1 Pa, p2 Pa, x_v1 1, v_v1 1/s, x_v2 1,
            v_v2 1/s).

        Returns
        -------
        numpy.ndarray
            ``(x_L m, p1 Pa, p2 Pa)``.
        """
        return np.array([x[0], x[2], x[3]])

    def held_input_functions(
        self, u: np.ndarray
    ) -> tuple[Callable[[float, np.ndarray], np.ndarray],
               Callable[[float, np.ndarray], np.ndarray]]:
        """``fun(t, x)`` and ``jac(t, x)`` for ``solve_ivp`` with the input held at ``u``.

        Parameters
        ----------
        u : numpy.ndarray
            Input, 6 entries (u1, u2 normalised, f_L N, Delta1, Delta2 Pa/s, Delta3 N).

        Returns
        -------
        tuple of callable
            ``(fun, jac)``, each ``(t, x) -> array``.
        """
        u = np.array(u, dtype=float)
        return (lambda t, x: self.rhs(x, u)), (lambda t, x: self.jacobian(x, u))


@dataclass(frozen=True)
class SampledRun:
    """A sampled-data closed-loop run of the baseline: states at the samples, commands.

    Attributes
    ----------
    time : numpy.ndarray
        Sample times, (N+1,), s.
    states : numpy.ndarray
        Plant state at the samples, (N+1, 8), SI units.
    commands : numpy.ndarray
        Valve commands held over each sample, (N, 2), normalised.
    steps : int
        BDF steps taken in all.
    rhs_evaluations : int
        Right-hand-side evaluations in all.
    jacobian_evaluations : int
        Jacobian evaluations in all.
    """

    time: np.ndarray      # (N+1,) s
    states: np.ndarray    # (N+1, 8) plant state at t_k
    commands: np.ndarray  # (N, 2) valve commands held over [t_k, t_k+1)
    steps: int            # BDF steps taken in all
    rhs_evaluations: int
    jacobian_evaluations: int


def simulate_sampled_bdf(
    plant: NumpyPlant,
    controller_step: Callable[[np.ndarray, np.ndarray, np.ndarray],
                              tuple[np.ndarray, np.ndarray]],
    controller_state: np.ndarray,
    initial_state: np.ndarray,
    references: np.ndarray,
    load_force: np.ndarray,
    sample_time: float,
    rtol: float,
    atol: float | np.ndarray,
    analytic_jacobian: bool = True,
) -> SampledRun:
    """Closed loop with ``solve_ivp(method="BDF")``: what a scipy user would write.

    For each sample k: measure y_k, run the controller once (``controller_step(xc, y,
    r) -> (u, xc_next)``), then integrate the plant over [t_k, t_k + Ts] with the valve
    commands and the load held (zero-order hold), restarting BDF at each sample.

    Parameters
    ----------
    plant : NumpyPlant
        The hand-written plant.
    controller_step : callable
        ``(xc, y, r) -> (u, xc_next)``; ``u[:2]`` are the valve commands.
    controller_state : numpy.ndarray
        Initial controller state xc.
    initial_state : numpy.ndarray
        Initial plant state, 8 entries, SI units.
    references : numpy.ndarray
        References per sample (row k goes to the k-th controller call).
    load_force : numpy.ndarray
        Load force f_L per sample, N (its length is the number of samples).
    sample_time : float
        Sample time Ts, s.
    rtol : float
        Relative tolerance of ``solve_ivp``.
    atol : float or numpy.ndarray
        Absolute tolerance, in the states' units (per state if an array).
    analytic_jacobian : bool
        Give BDF the hand-written Jacobian (else finite differences).

    Returns
    -------
    SampledRun
        States at the samples, the commands and the integrator's work counts.

    Raises
    ------
    RuntimeError
        If ``solve_ivp`` fails in a sample (the message names it).
    """
    n = len(load_force)
    x = np.array(initial_state, dtype=float)
    xc = np.array(controller_state, dtype=float)
    states = np.empty((n + 1, x.size))
    commands = np.empty((n, 2))
    states[0] = x
    steps = nfev = njev = 0
    for k in range(n):
        u_valves, xc = controller_step(xc, plant.measure(x), references[k])
        u = np.array([u_valves[0], u_valves[1], load_force[k], 0.0, 0.0, 0.0])
        fun, jac = plant.held_input_functions(u)
        sol = solve_ivp(fun, (k * sample_time, (k + 1) * sample_time), x, method="BDF",
                        rtol=rtol, atol=atol, jac=jac if analytic_jacobian else None)
        if sol.status != 0:
            raise RuntimeError(f"solve_ivp failed in sample {k}: {sol.message}")
        x = sol.y[:, -1]
        states[k + 1] = x
        commands[k] = u_valves[:2]
        steps += sol.t.size - 1
        nfev += sol.nfev
        njev += sol.njev
    return SampledRun(np.arange(n + 1) * sample_time, states, commands, steps, nfev, njev)


def one_sample_maps(
    plant: NumpyPlant, states: np.ndarray, commands: np.ndarray, load_force: np.ndarray,
    sample_time: float, rtol: float, atol: float | np.ndarray,
) -> np.ndarray:
    """x_{k+1} from each given x_k with u_k held, by ``solve_ivp(BDF)`` (no feedback).

    Replays another simulator's samples one by one, so that the two integrations can be
    compared without the closed loop amplifying their differences.

    Parameters
    ----------
    plant : NumpyPlant
        The hand-written plant.
    states : numpy.ndarray
        The other simulator's states x_k, (N, 8) or longer.
    commands : numpy.ndarray
        Its valve commands u_k, (N, 2).
    load_force : numpy.ndarray
        Load force f_L per sample, N (its length is the number of samples).
    sample_time : float
        Sample time Ts, s.
    rtol : float
        Relative tolerance of ``solve_ivp``.
    atol : float or numpy.ndarray
        Absolute tolerance, in the states' units (per state if an array).

    Returns
    -------
    numpy.ndarray
        x_{k+1} from each x_k, (N, 8).

    Raises
    ------
    RuntimeError
        If ``solve_ivp`` fails in a sample.
    """
    out = np.empty((len(load_force), states.shape[1]))
    for k in range(len(load_force)):
        u = np.array([commands[k, 0], commands[k, 1], load_force[k], 0.0, 0.0, 0.0])
        fun, jac = plant.held_input_functions(u)
        sol = solve_ivp(fun, (k * sample_time, (k + 1) * sample_time), states[k],
                        method="BDF", rtol=rtol, atol=atol, jac=jac)
        if sol.status != 0:
            raise RuntimeError(f"solve_ivp failed in sample {k}: {sol.message}")
        out[k] = sol.y[:, -1]
    return out
