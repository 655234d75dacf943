"""The symbolic sample step of a realistic rig: which elements are built in
(:class:`Structure`), the measurement, the valves' held-command non-idealities and the
augmented plant step as CasADi Functions (:mod:`smehs_sym.loop.rig_effects` draws their
inputs).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from smehs_sym.compiler_flags import JIT_FLAGS
from smehs_sym.docstrings import fill_from
from smehs_sym.loop.plant_step import (
    ADAPTIVE_LOCAL_TOLERANCE,
    ADAPTIVE_PRESSURE_MARGIN,
    ADAPTIVE_SPOOL_LIMIT,
    ADAPTIVE_TOLERANCE,
    STATE_SCALE,
    adaptive_rk4_function,
    ladder_plant_step,
)
from smehs_sym.loop.spool_split import adaptive_split_function
from smehs_sym.plant.model import INPUTS, STATES, plant

RIG_ADAPTIVE_LEVELS: tuple[int, ...] = (1, 2, 4, 16)
"""The adaptive ladder's rungs on a realistic rig (the Monte-Carlo studies): without the
64-substep rung of :data:`~smehs_sym.loop.plant_step.ADAPTIVE_LEVELS`, a physical trigger
sends the sample to 16 substeps."""

RIG_RICHARDSON_TOLERANCE = 1e-4
"""The Richardson threshold of the adaptive ladder on a realistic rig (scaled; the
noiseless simulator's is :data:`~smehs_sym.loop.plant_step.ADAPTIVE_RICHARDSON_TOLERANCE`,
1e-5). Under sensor noise every sample's command jumps, the spools' half steps disagree
and the simulator's tighter ladder costs 31.8 RHS evaluations per noisy sample instead of
19.2 (``rk4_adaptive``; ``rk4_split`` 13.0 instead of 6.9), on run 0 of the Monte-Carlo
throughput study (3 s, its drawn rig, polynomial plant form; ``python
analysis/spool_split.py``). With these settings every noisy sample of the 0.12 s run
through the §5.3 drop on the paper rig of tests/test_spool_split.py, replayed from the
same state, is within 2e-4 scaled of CVODES; on the 3 s run 0 the largest one-sample
error against RK4 with 128 substeps is 3.9e-4 (both solvers; the same script). Every
Monte-Carlo study of the docs was made with them. The simulator's 1e-3 of CVODES over
the whole guarded §5.3 run (issue 13) is a claim about the noiseless run only."""

RIG_SPLIT_LOCAL_TOLERANCE = 3e-5
"""The ``rk4_split`` defect threshold on a realistic rig (the simulator's
:data:`~smehs_sym.loop.spool_split.SPLIT_LOCAL_TOLERANCE` is 1e-5), with
:data:`RIG_RICHARDSON_TOLERANCE` for the same reason."""

ELEMENT_NAMES = ("pressure_time_constant", "position_resolution", "p1_resolution",
                 "p2_resolution", "null_shift_1", "null_shift_2", "threshold",
                 "play_half_width")
EXOGENOUS_NAMES = ("f_L_start", "f_L_end", "Delta1", "Delta2", "Delta3", "e_x_L", "e_p1",
                   "e_p2")
"""Rows of the per-sample input matrix of an effects run: the load at t_k and t_(k+1),
Δ1–Δ3 held, and the measurement error (offset + noise) of each channel."""


@dataclass(frozen=True)
class Structure:
    """The elements built into an effects sample Function (a cache key).

    Attributes
    ----------
    pressure_lag : bool
        The pressure sensors' first-order lags (two more states).
    pressure_quantised : bool
        The pressure converters' resolution.
    position_quantised : bool
        The position sensor's resolution.
    deadzone : bool
        The valves' threshold.
    play : bool
        The valves' hysteresis (two more states).
    null_shift : bool
        The valves' null shift.
    load_interpolated : bool
        The load linearly interpolated within each sample (a finite release).
    """

    pressure_lag: bool
    pressure_quantised: bool
    position_quantised: bool
    deadzone: bool
    play: bool
    null_shift: bool
    load_interpolated: bool

    @property
    def extra_states(self) -> tuple[str, ...]:
        """Names of the states the rig adds to the plant's eight."""
        return ((("p1_sensor", "p2_sensor") if self.pressure_lag else ())
                + (("play_u1", "play_u2") if self.play else ()))


# --- The sample Function -----------------------------------------------------------


def _measure(x_aug: ca.MX, error: ca.MX, elements: ca.MX, s: Structure) -> ca.MX:
    """y as the controller reads it, from the augmented state and the error."""
    pressures = x_aug[8:10] if s.pressure_lag else x_aug[2:4]
    y = ca.vertcat(x_aug[0], pressures) + error
    parts = [y[0], y[1], y[2]]
    if s.position_quantised:
        q = elements[1]
        parts[0] = q * ca.floor(y[0] / q + 0.5)
    if s.pressure_quantised:
        for i in (1, 2):
            q = elements[1 + i]
            parts[i] = q * ca.floor(y[i] / q + 0.5)
    return ca.vertcat(*parts)


@functools.cache
def measurement_function(s: Structure) -> ca.Function:
    """``measure(x_aug, error, elements) -> y`` (also used for the controller's init);
    built once per structure (a run used to build it twice, ~2 ms of its set-up).

    Parameters
    ----------
    s : Structure
        The elements built in.

    Returns
    -------
    casadi.Function
        ``(x_aug, error, elements) -> y``: the augmented state (plant states, then
        :attr:`Structure.extra_states`), the measurement errors (m, Pa, Pa), the
        :data:`ELEMENT_NAMES` values; y = (x_L m, p1 Pa, p2 Pa) as the controller reads it.
    """
    n = 8 + len(s.extra_states)
    x = ca.MX.sym("x", n)
    e = ca.MX.sym("e", 3)
    el = ca.MX.sym("el", len(ELEMENT_NAMES))
    return ca.Function("rig_measure", [x, e, el], [_measure(x, e, el, s)])


def _valves(u: ca.MX, play_state: ca.MX | None, elements: ca.MX, s: Structure
            ) -> tuple[ca.MX, ca.MX | None]:
    v = u
    if s.null_shift:
        v = v + elements[4:6]
    if s.deadzone:
        d = elements[6]
        v = v - ca.fmin(ca.fmax(v, -d), d)
    if s.play:
        h = elements[7]
        v = ca.fmin(ca.fmax(play_state, v - h), v + h)
        return v, v
    return v, None


def _augmented_ode(s: Structure, form: str = "exact") -> ca.Function:
    """``f(t, x_aug, u, slope, p, tau) -> x_aug_dot``: the plant (``plant(form).ode``) with
    the load ``u[2] + slope·t`` and, with a lag, the two pressure sensors."""
    f = plant(form)
    n_lag = 2 if s.pressure_lag else 0
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", 8 + n_lag)
    u = ca.SX.sym("u", len(INPUTS))
    slope = ca.SX.sym("slope")
    p = ca.SX.sym("p", len(f.parameter_names))
    tau = ca.SX.sym("tau")
    load = u[2] + slope * t if s.load_interpolated else u[2]
    xdot = f.ode(x[:8], ca.vertcat(u[0], u[1], load, u[3], u[4], u[5]), p)
    if n_lag:
        xdot = ca.vertcat(xdot, (x[2:4] - x[8:10]) / tau)
    return ca.Function("rig_ode", [t, x, u, slope, p, tau], [xdot])


_plain_docs = fill_from({"plain_step_parameters": """Parameters
----------
solver : {"rk4_adaptive", "rk4_split"}
    The integrator over the sample.
sample_time : float
    The sample time Ts, s.
form : {"exact", "polynomial"}
    The plant's smooth limits (:func:`smehs_sym.plant.model.plant`)."""})


def rig_ladder_options(solver: str) -> dict:
    """The adaptive ladder's settings on a realistic rig, as keyword arguments of
    :func:`~smehs_sym.loop.plant_step.adaptive_rk4_function` and
    :func:`~smehs_sym.loop.spool_split.adaptive_split_function`.

    Parameters
    ----------
    solver : {"rk4_adaptive", "rk4_split"}
        The ladder's solver (their defect thresholds differ).

    Returns
    -------
    dict
        ``richardson_tolerance`` (:data:`RIG_RICHARDSON_TOLERANCE`), ``local_tolerance``
        (the adaptive step's own, or :data:`RIG_SPLIT_LOCAL_TOLERANCE`) and ``levels``
        (:data:`RIG_ADAPTIVE_LEVELS`).
    """
    return {"richardson_tolerance": RIG_RICHARDSON_TOLERANCE,
            "local_tolerance": (ADAPTIVE_LOCAL_TOLERANCE if solver == "rk4_adaptive"
                                else RIG_SPLIT_LOCAL_TOLERANCE),
            "levels": RIG_ADAPTIVE_LEVELS}


@_plain_docs
def plain_rig_ladder(solver: str, sample_time: float, form: str = "exact") -> ca.Function:
    """The rig path's ladder step on the plant alone, load held over the sample (the
    rungs :data:`RIG_ADAPTIVE_LEVELS` and the tolerances of :func:`rig_ladder_options`,
    as :func:`augmented_plant_step` builds them).

    {{plain_step_parameters}}

    Returns
    -------
    casadi.Function
        ``(x, a) -> (x_next, substeps, evaluations)``, ``a`` the six plant inputs
        (``INPUTS``) then the rig vector.
    """
    ode = plant(form).ode
    nu, names = len(INPUTS), plant().parameter_names
    build = adaptive_rk4_function if solver == "rk4_adaptive" else adaptive_split_function
    return build(f"rig_plain_{solver}", lambda t_, x_, a_: ode(x_, a_[:nu], a_[nu:]),
                 len(STATES), nu + len(names), nu + names.index("air_release_pressure"),
                 float(sample_time), ADAPTIVE_TOLERANCE, ADAPTIVE_PRESSURE_MARGIN,
                 ADAPTIVE_SPOOL_LIMIT, **rig_ladder_options(solver))


@functools.cache
@_plain_docs
def plain_rig_plant_step(solver: str, sample_time: float, form: str = "exact"
                         ) -> ca.Function:
    """``plant_step(x, u, p) -> x_next``: :func:`plain_rig_ladder` as the loop's plant
    step, for rig effects without a sensor lag or an interpolated load (which need
    :func:`augmented_plant_step`), so that every run with rig effects takes the same
    ladder.

    {{plain_step_parameters}}

    Returns
    -------
    casadi.Function
        ``(x, u, p) -> x_next``: the plant states (SI units), its inputs (``INPUTS``) and
        the rig parameters.
    """
    step = ladder_plant_step(plain_rig_ladder(solver, sample_time, form))
    x = ca.MX.sym("x", len(STATES))
    u = ca.MX.sym("u", len(INPUTS))
    p = ca.MX.sym("p", len(plant().parameter_names))
    return ca.Function("plant_step", [x, u, p], [step(x, u, p)[0]], ["x", "u", "p"],
                       ["x_next"])


@functools.cache
def augmented_plant_step(s: Structure, solver: str, sample_time: float, rtol: float,
                         atol: float, substeps: int, max_num_steps: int,
                         compiled: bool, form: str = "exact") -> ca.Function:
    """``step(x_aug, u, slope, p, tau) -> x_aug_next`` over one sample.

    The plant with an interpolated load and/or the pressure sensors' lags (built once per
    setting).

    Parameters
    ----------
    s : Structure
        The elements built in (a sensor lag adds two states).
    solver : {"cvodes", "idas", "rk4", "rk4_adaptive", "rk4_split"}
        The integrator over the sample.
    sample_time : float
        The sample time Ts, s.
    rtol : float
        Relative tolerance of CVODES/IDAS.
    atol : float
        Absolute tolerance of CVODES/IDAS on the scaled states, dimensionless.
    substeps : int
        Fixed RK4 substeps per sample (``"rk4"`` only).
    max_num_steps : int
        Largest number of CVODES/IDAS internal steps per sample.
    compiled : bool
        Compile the CVODES/IDAS right-hand side with gcc.
    form : {"exact", "polynomial"}
        The plant's smooth limits (:func:`smehs_sym.plant.model.plant`).

    Returns
    -------
    casadi.Function
        ``(x_aug, u, slope, p, tau) -> x_aug_next``: the plant states (SI units) and the
        sensor states (Pa), the six plant inputs (the load at t_k), the load's slope over
        the sample (N/s), the rig parameters and the sensors' time constant (s).
    """
    from smehs_sym.loop import simulate as sim

    ts = float(sample_time)
    n_aug = 8 + (2 if s.pressure_lag else 0)
    rhs = _augmented_ode(s, form)
    npar = len(plant().parameter_names)
    x = ca.MX.sym("x", n_aug)
    u = ca.MX.sym("u", len(INPUTS))
    slope = ca.MX.sym("slope")
    p = ca.MX.sym("p", npar)
    tau = ca.MX.sym("tau")
    scale = np.concatenate([STATE_SCALE, np.full(n_aug - 8, 1e7)])
    if solver == "rk4":
        h = ts / substeps
        ts_ = ca.SX.sym("t")
        xs = ca.SX.sym("x", n_aug)
        us, ss, ps, taus = (ca.SX.sym("u", len(INPUTS)), ca.SX.sym("s"),
                            ca.SX.sym("p", npar), ca.SX.sym("tau"))
        k1 = rhs(ts_, xs, us, ss, ps, taus)
        k2 = rhs(ts_ + h / 2, xs + h / 2 * k1, us, ss, ps, taus)
        k3 = rhs(ts_ + h / 2, xs + h / 2 * k2, us, ss, ps, taus)
        k4 = rhs(ts_ + h, xs + h * k3, us, ss, ps, taus)
        sub = ca.Function("rig_rk4_substep", [ts_, xs, us, ss, ps, taus],
                          [xs + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
        xk = x
        for j in range(substeps):
            xk = sub(j * h, xk, u, slope, p, tau)
        return ca.Function("rig_plant_step", [x, u, slope, p, tau], [xk])
    if solver in ("rk4_adaptive", "rk4_split"):
        nu = len(INPUTS)
        air = nu + 1 + plant().parameter_names.index("air_release_pressure")
        build = adaptive_rk4_function if solver == "rk4_adaptive" else adaptive_split_function
        adaptive = build(
            f"rig_{solver}",
            lambda t_, x_, a_: rhs(t_, x_, a_[:nu], a_[nu], a_[nu + 1:nu + 1 + npar],
                                   a_[nu + 1 + npar]),
            n_aug, nu + 2 + npar, air, ts, ADAPTIVE_TOLERANCE, ADAPTIVE_PRESSURE_MARGIN,
            ADAPTIVE_SPOOL_LIMIT, **rig_ladder_options(solver))
        return ca.Function("rig_plant_step", [x, u, slope, p, tau],
                           [adaptive(x, ca.vertcat(u, slope, p, tau))[0]])
    opts = {"reltol": rtol, "abstol": atol, "max_num_steps": max_num_steps,
            "disable_internal_warnings": True}
    if compiled:
        opts.update(jit=True, compiler="shell", jit_cleanup=False,
                    jit_options={"compiler": sim._c_compiler(), "flags": list(JIT_FLAGS),
                                 "verbose": False, "cleanup": False})
    t_s = ca.SX.sym("t")
    xs = ca.SX.sym("xs", n_aug)
    us, ss, ps, taus = (ca.SX.sym("u", len(INPUTS)), ca.SX.sym("s"),
                        ca.SX.sym("p", npar), ca.SX.sym("tau"))
    theta = ca.vertcat(us, ss, ps, taus)
    xdot = rhs(t_s, xs * scale, us, ss, ps, taus) / scale
    if solver == "cvodes":
        dae = {"t": t_s, "x": xs, "p": theta, "ode": xdot}
        integ = sim._integrator("rig_cvodes", "cvodes", dae, ts, opts, compiled)
        xf = integ(x0=x / scale, p=ca.vertcat(u, slope, p, tau))["xf"]
    else:
        f = plant(form)
        zs = ca.SX.sym("zs", len(f.algebraic))
        load = us[2] + ss * t_s if s.load_interpolated else us[2]
        u_t = ca.vertcat(us[0], us[1], load, us[3], us[4], us[5])
        ode, alg = f.dae(xs[:8] * scale[:8], zs * sim.FLOW_SCALE, u_t, ps)
        scaled = ode / ca.DM(scale[:8])
        dae = {"t": t_s, "x": xs, "z": zs, "p": theta,
               "ode": ca.vertcat(scaled, xdot[8:]) if n_aug > 8 else scaled,
               "alg": alg / sim.FLOW_SCALE}
        integ = sim._integrator("rig_idas", "idas", dae, ts, opts, compiled)
        q1, q2 = f.valve_flows(x[:8], u, p)
        xf = integ(x0=x / scale, z0=ca.vertcat(q1, q2) / sim.FLOW_SCALE,
                   p=ca.vertcat(u, slope, p, tau))["xf"]
    return ca.Function("rig_plant_step", [x, u, slope, p, tau], [xf * scale])


def effects_sample_function(step: ca.Function, plain_plant_step: ca.Function,
                            s: Structure, aug_step: ca.Function | None,
                            sample_time: float) -> ca.Function:
    """``sample(x, xc, r, w, pc, p) -> (x_next, xc_next, u, diag)`` with the rig effects.

    ``x`` = plant states and :attr:`Structure.extra_states`; ``w`` the per-sample inputs
    (:data:`EXOGENOUS_NAMES`); ``p`` = rig parameters followed by the element values
    (:data:`ELEMENT_NAMES`); ``diag`` = the controller's diagnostics followed by the
    measurement y (3) and the valve inputs (2).

    Parameters
    ----------
    step : casadi.Function
        The controller's ``step(xc, y, r, pc) -> (u, xc_next, diag)``.
    plain_plant_step : casadi.Function
        ``(x, u, p) -> x_next``, the plant over one sample, used when ``aug_step`` is None.
    s : Structure
        The elements built in.
    aug_step : casadi.Function or None
        :func:`augmented_plant_step`, used when the rig has a sensor lag or an
        interpolated load.
    sample_time : float
        The sample time Ts, s (for the load's slope).

    Returns
    -------
    casadi.Function
        The composed MX Function ``rig_closed_loop_sample``.
    """
    nxc, nr, npc = (step.size1_in(k) for k in range(4) if k != 1)
    npar = len(plant().parameter_names)
    n_lag = 2 if s.pressure_lag else 0
    n_aug = 8 + n_lag + (2 if s.play else 0)
    x = ca.MX.sym("x", n_aug)
    xc = ca.MX.sym("xc", nxc)
    r = ca.MX.sym("r", nr)
    w = ca.MX.sym("w", len(EXOGENOUS_NAMES))
    pc = ca.MX.sym("pc", npc)
    p_all = ca.MX.sym("p", npar + len(ELEMENT_NAMES))
    p, el = p_all[:npar], p_all[npar:]
    y = _measure(x, w[5:8], el, s)
    u, xc_next, diag = step(xc, y, r, pc)
    play = x[8 + n_lag:] if s.play else None
    v, play_next = _valves(u, play, el, s)
    inputs = ca.vertcat(v, w[0], w[2:5])
    if aug_step is not None:
        slope = (w[1] - w[0]) / sample_time
        x_plant = aug_step(x[:8 + n_lag], inputs, slope, p, el[0])
    else:
        x_plant = plain_plant_step(x[:8], inputs, p)
    x_next = ca.vertcat(x_plant, play_next) if s.play else x_plant
    return ca.Function("rig_closed_loop_sample", [x, xc, r, w, pc, p_all],
                       [x_next, xc_next, u, ca.vertcat(diag, y, v)],
                       ["x", "xc", "r", "f_L", "pc", "p"],
                       ["x_next", "xc_next", "u", "diag"])


def initial_extra_states(s: Structure, state: np.ndarray, commands: np.ndarray
                         ) -> np.ndarray:
    """Rig states at the start: sensors at the true pressures, the play at the spool commands.

    The play starts at the operating point's spool commands (a start at rest).

    Parameters
    ----------
    s : Structure
        The elements built in.
    state : np.ndarray
        The plant state at the start, ``model.STATES`` order (SI units).
    commands : np.ndarray
        ``(2,)`` the commands (u1, u2) that hold the spools where they are, normalised.

    Returns
    -------
    np.ndarray
        The extra states, :attr:`Structure.extra_states` order (Pa for the sensors,
        normalised commands for the play); empty without either.
    """
    parts = []
    if s.pressure_lag:
        parts.append(state[2:4])
    if s.play:
        parts.append(commands)
    return np.concatenate(parts) if parts else np.zeros(0)
