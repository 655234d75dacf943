"""Sampled-data closed-loop simulation of the SMEHS plant with a discrete controller.

Every sample ``t_k = k·Ts``: the controller reads ``y_k = measure(x_k)`` and the
scenario's reference ``r_k``, returns the valve commands ``u_k``; the plant is then
integrated over ``[t_k, t_k+1]`` with ``u_k`` held (zero-order hold) and the load
``f_L`` of that interval. One CasADi "sample" Function is composed from the
controller's ``step`` and the plant integrator and ``mapaccum``-ed over the horizon,
so the whole run is a single CasADi call (compiled fixed-step modes: one call of a C
loop over the samples, :mod:`smehs_sym.loop.native_loop`). Plant integrators:

* ``"cvodes"`` — the ODE form ``plant().ode`` (BDF, Newton, dense QR on 8 states);
* ``"idas"`` — the DAE form ``plant().dae`` with the valve flows as algebraic
  variables, started from consistent flows ``plant().valve_flows``;
* ``"rk4"`` — fixed-step classical Runge–Kutta with ``substeps`` steps per sample on
  ``plant().ode`` (:mod:`smehs_sym.loop.plant_step`; fast mode for sweeps; optionally
  compiled to C with gcc).
* ``"rk4_adaptive"`` — RK4 with 1, 2, 4, 16 or 64 substeps per sample chosen by the state
  (:func:`~smehs_sym.loop.plant_step.rk4_adaptive_step_function`: an indicator from the
  RK4 stages and physical triggers at air release and the spool stops); the fastest
  compiled mode, checked against CVODES through the §5.3 load drop.
* ``"rk4_split"`` — the same levels with the spools advanced exactly over each substep
  (the zero-order-hold solution of their linear part) and the error indicators on the
  rest of the state (:mod:`smehs_sym.loop.spool_split`): under sensor noise, whose
  command jumps every sample made the spools' RK4 error escalate most samples, about
  a third of the RHS evaluations on the rig path's ladder (``python
  analysis/spool_split.py``).

Both adaptive integrators work on scaled states (positions/0.1 m, pressures/1e7 Pa,
spools/1, spool rates/100 s⁻¹; flows/1e-3 m³/s) so their absolute tolerance means the
same on every state. The controller is any Function with the ``step`` signature of
:class:`~smehs_sym.controllers.base.DiscreteController` (a compiled one from
``casadi.external`` too); the plant parameters are an input, so the plant can differ
from the controller's own model of it.

A failure of the integrator (or, in RK4 mode, a non-finite state) raises
:class:`SimulationError` naming the time, the state and the solver's message, with the
trajectory up to the last good sample attached as ``.partial``.
"""

from __future__ import annotations

import contextlib
import functools
import math
import tempfile
import time as _time
from collections import OrderedDict
from dataclasses import dataclass

import casadi as ca
import numpy as np

from smehs_sym.compiler_flags import JIT_FLAGS
from smehs_sym.controllers.base import DiscreteController
from smehs_sym.docstrings import fill_from
from smehs_sym.loop import rig_effects as rfx
from smehs_sym.loop.folded import folded_step
from smehs_sym.loop.native import (
    _c_compiler,
    _native_output_discarded,
    compile_function,
    evaluate_dense,
)
from smehs_sym.loop.native import (
    cache_directory as cache_directory,  # re-exported: where compiled Functions live
)
from smehs_sym.loop.native_loop import NativeHorizon, native_horizon
from smehs_sym.loop.plant_step import (
    ADAPTIVE_LEVELS as ADAPTIVE_LEVELS,  # re-exported with the solver
)
from smehs_sym.loop.plant_step import (
    DEFAULT_SUBSTEPS,
    STATE_SCALE,
    STEP_DOCS,
    rk4_adaptive_step_function,
    rk4_step_function,
)
from smehs_sym.loop.result import COMMAND_NAMES as COMMAND_NAMES  # re-exported
from smehs_sym.loop.result import SimulationError as SimulationError
from smehs_sym.loop.result import SimulationResult as SimulationResult
from smehs_sym.loop.result import Timing as Timing
from smehs_sym.loop.rig_step import plain_rig_plant_step
from smehs_sym.loop.sample import (
    _check_step_signature,
    closed_loop_sample_function,
)
from smehs_sym.loop.scenarios import Scenario, check_meter_out_set_points
from smehs_sym.loop.spool_split import rk4_split_step_function
from smehs_sym.plant.model import INPUTS, SMOOTH_FORMS, STATES, plant
from smehs_sym.plant.operating_point import solve_operating_point
from smehs_sym.plant.params import PAPER_RIG, RigParameters
from smehs_sym.plant.plausible import unusual_allowed

SOLVERS: tuple[str, ...] = ("cvodes", "idas", "rk4", "rk4_adaptive", "rk4_split")
"""Plant integrators of :func:`simulate`."""
FIXED_STEP_SOLVERS: tuple[str, ...] = ("rk4", "rk4_adaptive", "rk4_split")
"""The fixed-step ones (compiled as a whole horizon to C with ``compiled=True``)."""

DIVERGENCE_BOUND = 1e4
"""A state beyond this multiple of :data:`STATE_SCALE` (e.g. 1e11 Pa, 1 km) means the
integration diverged: an error, never a result."""
FLOW_SCALE = 1e-3
"""Typical magnitude of the valve flows (algebraic variables of the DAE), m³/s."""

INTERNAL_GROWTH_LIMIT = 0.05
"""Generic pre-check for a controller without a validator of its own: its update with the
measurement frozen may not grow faster than this per sample (an Euler observer with
η·Ts > 2 grows by η·Ts − 1 ≥ 100 %). The toolkit's controllers have validators with the
precise checks instead: in them the spool models and the observers of the pressure rates
respond to the controller's own commands, a loop that the real plant closes, so their
frozen-measurement update can grow without meaning anything."""

DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-10  # on the scaled states
# 1e-10: where a chamber passes through the air-release/cavitation zone (the meter-out
# chamber open to tank while retracting, the cap side after the 50 kN -> 0 step) 1e-8
# leaves ~3e-5 (scaled) of error, which a sensitive loop can amplify to millimetres.



# --- Plant integrators over one sample -------------------------------------------------


@functools.lru_cache(maxsize=64)  # a folded rig is part of the key: bounded
@fill_from(STEP_DOCS)
def plant_step_function(solver: str, sample_time: float, rtol: float = DEFAULT_RTOL,
                        atol: float = DEFAULT_ATOL, substeps: int = DEFAULT_SUBSTEPS,
                        max_num_steps: int = 20000, compiled: bool = False,
                        form: str = "exact", rig: tuple[float, ...] | None = None
                        ) -> ca.Function:
    """``plant_step(x, u, p) -> x_next``: the plant over one sample with u held.

    Built once per (solver, Ts, tolerances) and cached. ``rtol``/``atol`` apply to
    CVODES/IDAS on scaled states; ``substeps`` to RK4. ``compiled`` (CVODES/IDAS):
    the integrator's right-hand side and Jacobian Functions are compiled with gcc
    (CasADi's ``jit`` with the ``shell`` compiler) instead of run by CasADi's
    virtual machine; the same expressions, so the same steps and results up to
    rounding. (RK4 is compiled as a whole horizon by :func:`simulate` instead.)

    Parameters
    ----------
    solver : {"cvodes", "idas", "rk4", "rk4_adaptive", "rk4_split"}
        The plant integrator.
    sample_time : float
        Ts, s.
    rtol, atol : float
        Relative and absolute tolerances of CVODES/IDAS (on the scaled states).
    substeps : int
        RK4 steps per sample (``"rk4"``).
    max_num_steps : int
        Step limit of CVODES/IDAS per sample.
    compiled : bool
        Compile the CVODES/IDAS right-hand side and Jacobian with gcc.
    form : {"exact", "polynomial"}
        The plant's smooth limits (:func:`smehs_sym.plant.model.plant`): ``"exact"`` is
        the model, ``"polynomial"`` its transcendental-free fast form.
    rig : tuple of float, optional
        ``"rk4"``/``"rk4_adaptive"``: the rig vector folded into the RHS as constants
        (``p`` then ignored; :func:`~smehs_sym.loop.plant_step.rk4_adaptive_step_function`).

    {{plant_step_returns}}

    Raises
    ------
    ValueError
        If ``solver`` is not one of ``SOLVERS``.
    RuntimeError
        If ``compiled`` and no C compiler is found.
    """
    _check_solver(solver)
    ts = float(sample_time)
    if rig is not None and solver not in ("rk4", "rk4_adaptive"):
        raise ValueError(f"a folded rig needs solver 'rk4' or 'rk4_adaptive', not {solver!r}")
    if solver == "rk4":
        return rk4_step_function(ts, substeps, form, rig)
    if solver in ("rk4_adaptive", "rk4_split"):
        adaptive = (rk4_adaptive_step_function(ts, form=form, rig=rig)
                    if solver == "rk4_adaptive" else rk4_split_step_function(ts, form))
        xa = ca.MX.sym("x", len(STATES))
        ua = ca.MX.sym("u", len(INPUTS))
        pa = ca.MX.sym("p", len(plant().parameter_names))
        return ca.Function("plant_step", [xa, ua, pa], [adaptive(xa, ua, pa)[0]],
                           ["x", "u", "p"], ["x_next"])
    f = plant(form)
    x = ca.MX.sym("x", len(STATES))
    u = ca.MX.sym("u", len(INPUTS))
    p = ca.MX.sym("p", len(f.parameter_names))
    scale = ca.DM(STATE_SCALE)
    opts = {"reltol": rtol, "abstol": atol, "max_num_steps": max_num_steps,
            "disable_internal_warnings": True}
    if compiled:
        # Built in a private folder that is removed afterwards (see _integrator), so
        # CasADi's own clean-up of its files is switched off.
        opts.update(jit=True, compiler="shell", jit_cleanup=False,
                    jit_options={"compiler": _c_compiler(), "flags": list(JIT_FLAGS),
                                 "verbose": False, "cleanup": False})
    xs = ca.SX.sym("xs", len(STATES))
    us = ca.SX.sym("u", len(INPUTS))
    ps = ca.SX.sym("p", len(f.parameter_names))
    x_un = xs * scale
    if solver == "cvodes":
        dae = {"x": xs, "p": ca.vertcat(us, ps), "ode": f.ode(x_un, us, ps) / scale}
        integ = _integrator("plant_cvodes", "cvodes", dae, ts, opts, compiled)
        xf = integ(x0=x / scale, p=ca.vertcat(u, p))["xf"]
    else:
        zs = ca.SX.sym("zs", len(f.algebraic))
        ode, alg = f.dae(x_un, zs * FLOW_SCALE, us, ps)
        dae = {"x": xs, "z": zs, "p": ca.vertcat(us, ps), "ode": ode / scale,
               "alg": alg / FLOW_SCALE}
        integ = _integrator("plant_idas", "idas", dae, ts, opts, compiled)
        q1, q2 = f.valve_flows(x, u, p)
        xf = integ(x0=x / scale, z0=ca.vertcat(q1, q2) / FLOW_SCALE,
                   p=ca.vertcat(u, p))["xf"]
    return ca.Function("plant_step", [x, u, p], [xf * scale], ["x", "u", "p"], ["x_next"])


def _integrator(name: str, solver: str, dae: dict, ts: float, opts: dict,
                compiled: bool) -> ca.Function:
    if not compiled:
        return ca.integrator(name, solver, dae, 0.0, ts, opts)
    # CasADi's jit writes its C file and library into the working directory (and
    # leaves a placeholder behind); build in a private folder so nothing lands in the
    # user's. The loaded library stays mapped after the folder is removed.
    with tempfile.TemporaryDirectory(prefix="smehs_jit_") as tmp, contextlib.chdir(tmp):
        return ca.integrator(name, solver, dae, 0.0, ts, opts)


def _check_solver(solver: str) -> None:
    if solver not in SOLVERS:
        raise ValueError(f"solver = {solver!r} is not one of {SOLVERS}")


# --- Horizon Functions, cached -------------------------------------------------------

_HORIZON_CACHE: OrderedDict[tuple, tuple] = OrderedDict()
_HORIZON_CACHE_SIZE = 32


def _horizon_functions(step: ca.Function, solver: str, sample_time: float, n: int,
                       rtol: float, atol: float, substeps: int, compiled: bool,
                       max_num_steps: int, structure: rfx.Structure | None = None,
                       form: str = "exact", fold: tuple | None = None
                       ) -> tuple[ca.Function, ca.Function | NativeHorizon, float, float]:
    """(sample Function, horizon Function or C loop, build s, compile s), cached per controller
    (and per rig-effects structure, None for the plain loop). ``fold``: ``(pc, rig)`` as
    tuples of numbers folded in as constants (rig None: the controller's alone)."""
    key = (id(step), solver, float(sample_time), n, rtol, atol, substeps, compiled,
           max_num_steps, structure, fold, form)
    hit = _HORIZON_CACHE.get(key)
    if hit is not None and hit[0] is step:
        _HORIZON_CACHE.move_to_end(key)
        _, sample, horizon = hit[:3]
        return sample, horizon, 0.0, 0.0
    t0 = _time.perf_counter()
    compile_s = 0.0
    symbolic_step = step  # what the cache entry is checked against
    fixed_step = solver in FIXED_STEP_SOLVERS
    if compiled and not fixed_step:
        # CVODES/IDAS cannot be turned into C; compile what they evaluate: the
        # controller step (cached library) and the integrator's DAE Functions (jit).
        step, compile_s = compile_function(step)
        t1 = _time.perf_counter()
        plant_step = plant_step_function(solver, sample_time, rtol, atol, substeps,
                                         max_num_steps, compiled=True, form=form)
        compile_s += _time.perf_counter() - t1
    else:
        plant_step = plant_step_function(solver, sample_time, rtol, atol, substeps,
                                         max_num_steps, form=form,
                                         rig=None if fold is None else fold[1])
    if fold is not None:
        step = folded_step(step, np.array(fold[0]))
    if structure is None:
        sample = closed_loop_sample_function(step, plant_step)
    else:
        aug = None
        if structure.pressure_lag or structure.load_interpolated:
            aug = rfx.augmented_plant_step(structure, solver, float(sample_time), rtol, atol,
                                           substeps, max_num_steps,
                                           compiled and not fixed_step, form)
        elif solver in ("rk4_adaptive", "rk4_split"):
            # rig effects without a lag or a ramped load: the rig path's ladder too
            plant_step = plain_rig_plant_step(solver, float(sample_time), form)
        sample = rfx.effects_sample_function(step, plant_step, structure, aug,
                                             float(sample_time))
    build = _time.perf_counter() - t0 - compile_s
    if compiled and fixed_step:
        # a C loop over the samples, parameters bound once (smehs_sym.loop.native_loop)
        horizon, compile_s = native_horizon(sample, n)
    else:
        horizon = sample.mapaccum("closed_loop", n, [0, 1], [0, 1])
    _HORIZON_CACHE[key] = (symbolic_step, sample, horizon)
    while len(_HORIZON_CACHE) > _HORIZON_CACHE_SIZE:
        _HORIZON_CACHE.popitem(last=False)
    return sample, horizon, build, compile_s


# --- Checks before simulating ------------------------------------------------------

_VALIDATED: OrderedDict[tuple, None] = OrderedDict()
_VALIDATED_SIZE = 64


def _validate_once(validator, parameters: np.ndarray) -> None:
    """``validator(parameters)``, skipped where the same validator passed the same numbers
    before (a Monte-Carlo study runs one controller on many rigs: its own checks cost
    a few ms a run). A failure is never remembered, and a pass is remembered together with
    whether implausible values were allowed then (:func:`~smehs_sym.plant.plausible.
    allow_unusual`): a pass inside ``allow_unusual()`` does not excuse the same numbers
    outside it."""
    key = (validator, np.asarray(parameters, float).tobytes(), unusual_allowed())
    if key in _VALIDATED:
        _VALIDATED.move_to_end(key)
        return
    validator(parameters)
    _VALIDATED[key] = None
    while len(_VALIDATED) > _VALIDATED_SIZE:
        _VALIDATED.popitem(last=False)



def controller_update_spectral_radius(controller: DiscreteController, xc: np.ndarray,
                                      y: np.ndarray, r: np.ndarray) -> tuple[float, str]:
    """Spectral radius of ∂xc_next/∂xc with y and r frozen, by central differences.

    With the measurement frozen the controller's own dynamics (tracking
    differentiator, disturbance observer, filters) should not grow fast: a radius well
    above one means Ts is too long for their gains (e.g. an Euler-discretised observer
    with η·Ts > 2 has |1 − η·Ts| > 1). Returns the radius and the name of the state
    that dominates that eigenvector. Works for any Function (no derivatives needed).

    Parameters
    ----------
    controller : DiscreteController
        The controller (its step Function and parameters ``pc``).
    xc : numpy.ndarray
        Controller state at which to linearise (its states' units).
    y : numpy.ndarray
        Measurement held fixed (x_L, m; p1, p2, Pa).
    r : numpy.ndarray
        Reference held fixed (x_d, m; pressure set-points, Pa).

    Returns
    -------
    tuple[float, str]
        The spectral radius (1; inf if the Jacobian is not finite) and the name of the
        dominant state ("" for a stateless controller).
    """
    xc = np.asarray(xc, float).ravel()
    n = xc.size
    if n == 0:
        return 0.0, ""
    pc = controller.parameters
    jac = np.zeros((n, n))
    for j in range(n):
        d = 1e-6 * max(abs(xc[j]), 1.0)
        xp, xm = xc.copy(), xc.copy()
        xp[j] += d
        xm[j] -= d
        fp = np.array(controller.step(xp, y, r, pc)[1]).ravel()
        fm = np.array(controller.step(xm, y, r, pc)[1]).ravel()
        jac[:, j] = (fp - fm) / (2 * d)
    if not np.all(np.isfinite(jac)):
        return math.inf, controller.state_names[int(np.argmax(~np.isfinite(jac).all(0)))]
    eigval, eigvec = np.linalg.eig(jac)
    k = int(np.argmax(np.abs(eigval)))
    names = controller.state_names or tuple(f"xc[{i}]" for i in range(n))
    return float(abs(eigval[k])), names[int(np.argmax(np.abs(eigvec[:, k])))]


@dataclass(frozen=True)
class InitialCondition:
    """Where a run starts: a standstill operating point and the controller's init.

    Attributes
    ----------
    state : numpy.ndarray
        Plant state at t = 0 (``STATES`` order and units).
    controller_state : numpy.ndarray
        Controller state at t = 0, from its ``init`` Function.
    """

    state: np.ndarray
    controller_state: np.ndarray


def initial_condition(controller: DiscreteController, scenario: Scenario,
                      rig: RigParameters, reference0: np.ndarray,
                      load0: float) -> InitialCondition:
    """Standstill operating point at x_d(0) with the scenario's load and initial p2.

    Parameters
    ----------
    controller : DiscreteController
        The controller whose ``init`` gives the start-up state.
    scenario : Scenario
        The run's scenario (needs an ``x_d`` reference, m; initial p2, Pa).
    rig : RigParameters
        The simulated rig.
    reference0 : numpy.ndarray
        The controller's reference vector at t = 0 (m, Pa).
    load0 : float
        External load at t = 0, N.

    Returns
    -------
    InitialCondition
        The plant and controller states at t = 0.

    Raises
    ------
    ValueError
        If the scenario has no ``x_d`` reference (or no operating point exists there).
    """
    if "x_d" not in scenario.references:
        raise ValueError(f"scenario {scenario.name!r} has no reference 'x_d' to start from")
    x_d0 = float(scenario.references["x_d"].evaluate(np.array(0.0)))
    op = solve_operating_point(x_d0, 0.0, load0, scenario.initial_p2, rig)
    y0 = np.array(plant().measure(op.state)).ravel()
    xc0 = np.array(controller.init(y0, reference0, controller.parameters)).ravel()
    return InitialCondition(state=op.state.copy(), controller_state=xc0)


@dataclass(frozen=True)
class _Prepared:
    """What :func:`simulate` computes from (controller, scenario, rig) before the horizon:
    the checks passed, the sampled scenario and the initial condition."""

    time: np.ndarray
    references: np.ndarray
    load: np.ndarray
    references_all: np.ndarray
    initial: InitialCondition
    rig_vector: np.ndarray


_PREPARED: OrderedDict[tuple, tuple] = OrderedDict()
_PREPARED_SIZE = 32


def _prepared_run(controller: DiscreteController, scenario: Scenario,
                  rig: RigParameters) -> _Prepared:
    """The checks, the sampled scenario and the initial condition of a run, remembered per
    (controller, scenario, rig) objects (frozen dataclasses; the controller's parameter
    values, the scenario's reference signals and
    :func:`~smehs_sym.plant.plausible.allow_unusual` are part of the key): a
    repeated run of one configuration (a benchmark, a study that reruns a case) skips the
    operating-point search and the checks, about 1 ms of a 3 s compiled run. A failed
    check is never remembered. The arrays are the cache's: callers copy what they hand
    out."""
    key = (id(controller), id(scenario), id(rig),
           np.asarray(controller.parameters, float).tobytes(), unusual_allowed())
    # The scenario is frozen but its ``references`` is a dict a caller can change in
    # place: the entry remembers which signal objects (frozen) it was made with.
    signals = tuple(scenario.references.items())
    hit = _PREPARED.get(key)
    if (hit is not None and hit[0] is controller and hit[1] is scenario and hit[2] is rig
            and len(hit[3]) == len(signals)
            and all(k == k0 and v is v0 for (k, v), (k0, v0) in zip(signals, hit[3]))):
        _PREPARED.move_to_end(key)
        return hit[4]
    ts = controller.sample_time
    scenario.validate(rig, ts, controller.reference_names)
    if "p1_set" in controller.reference_names and "role_switch_velocity" in \
            controller.parameter_names:  # roles that follow the motion: set-points that hold
        switch = float(controller.parameters[
            controller.parameter_names.index("role_switch_velocity")])
        check_meter_out_set_points(scenario, rig, ts, switch)
    time, refs_k, load = scenario.sample(ts, controller.reference_names)
    refs_all = np.vstack([refs_k, np.column_stack(
        [scenario.references[n].evaluate(time[-1:]) for n in controller.reference_names]
    ) if controller.reference_names else np.zeros((1, 0))])
    ic = initial_condition(controller, scenario, rig, refs_k[0], float(load[0]))
    validator = getattr(controller, "validator", None)
    if validator is not None:  # the controller's own, precise checks (TD, NDO vs Ts)
        _validate_once(validator, controller.parameters)
        radius, worst = 0.0, ""
    else:
        y0 = np.array(plant().measure(ic.state)).ravel()
        radius, worst = controller_update_spectral_radius(controller, ic.controller_state,
                                                          y0, refs_k[0])
    if radius > 1.0 + INTERNAL_GROWTH_LIMIT:
        raise ValueError(
            f"{controller.name}: sample_time = {ts!r} s makes the controller's own update "
            f"unstable (spectral radius {radius:.4g} of d xc_next / d xc with the "
            f"measurement frozen, i.e. growth by more than {INTERNAL_GROWTH_LIMIT:.0%} per "
            f"sample, dominated by state {worst!r}); shorten Ts or lower that "
            "observer/differentiator gain"
        )
    prepared = _Prepared(time, refs_k, load, refs_all, ic, rig.to_vector())
    for a in (time, refs_k, load, refs_all, ic.state, ic.controller_state,
              prepared.rig_vector):
        a.flags.writeable = False  # shared by every run of the configuration
    _PREPARED[key] = (controller, scenario, rig, signals, prepared)
    while len(_PREPARED) > _PREPARED_SIZE:
        _PREPARED.popitem(last=False)
    return prepared


# --- The simulation ------------------------------------------------------------------


def simulate(controller: DiscreteController, scenario: Scenario,
             rig: RigParameters = PAPER_RIG, *, solver: str = "cvodes",
             rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL,
             substeps: int = DEFAULT_SUBSTEPS, compiled: bool = False,
             max_num_steps: int = 20000, step: ca.Function | None = None,
             effects: rfx.RigEffects | None = None, plant_form: str = "exact",
             fold: bool = False) -> SimulationResult:
    """Simulate ``controller`` on the plant with ``rig`` through ``scenario``.

    Parameters
    ----------
    controller : DiscreteController
        Gives Ts, the parameter vector, names, ``init`` and (unless ``step`` is given)
        the ``step`` Function.
    scenario : Scenario
        References, load and duration; validated before anything is simulated.
    rig : RigParameters
        The simulated plant (the controller keeps its own nominal model in ``pc``).
    solver : {"cvodes", "idas", "rk4", "rk4_adaptive", "rk4_split"}
        Plant integrator between samples.
    rtol, atol : float
        CVODES/IDAS tolerances (atol on scaled states).
    substeps : int
        RK4 steps per sample (``"rk4"``; ``"rk4_adaptive"`` chooses its own).
    compiled : bool
        RK4 (both forms): generate C for the whole horizon, compile with gcc (cached), run it.
        CVODES/IDAS: compile the controller step (cached) and the integrator's DAE
        right-hand side and Jacobian (CasADi ``jit``, once per process and tolerance
        set; the cost is in ``result.timing.compile``); the integrator itself stays
        SUNDIALS and the trajectory is the same. Needs gcc (or cc) on PATH.
    max_num_steps : int
        CVODES/IDAS: most internal steps within one sample before giving up.
    step : ca.Function, optional
        Another Function with the ``step`` signature to use instead of
        ``controller.step`` (e.g. the generated C controller via ``casadi.external``).
    effects : RigEffects, optional
        Sensors, valve non-idealities, load release and Δ signals on the plant side
        (:mod:`smehs_sym.loop.rig_effects`); the controller reads the measured y and is
        initialised from the first measurement. None: the plain loop of before.
    plant_form : {"exact", "polynomial"}
        How the simulated plant's smooth limits are written
        (:data:`~smehs_sym.plant.blocks.SMOOTH_FORMS`): ``"exact"``, the model, or
        ``"polynomial"``, its transcendental-free fast form for the compiled fixed-step
        loop (the initial operating point is the exact model's, where the limits are
        inactive).
    fold : bool
        ``compiled=True`` with ``"rk4"`` or ``"rk4_adaptive"``: fold the controller's
        parameter values (:func:`~smehs_sym.loop.folded.folded_step`) and, without
        ``effects``, the rig's into the generated C as constants, as the firmware export
        does; the same trajectory to the bit on the §5.3 run (tested to 1e-12 scaled,
        tests/test_fold_run.py), fewer instructions per sample, and one
        compilation per parameter set (cached on disk): for repeated runs of one
        configuration, not for sweeps over parameters.

    Returns
    -------
    SimulationResult

    Raises
    ------
    ValueError
        Bad scenario, Ts, solver, an impossible initial operating point, or a Ts for
        which the controller's own update is unstable — before anything is simulated.
    SimulationError
        The integrator failed or the state became non-finite; ``.partial`` holds the
        trajectory up to there.
    """
    _check_solver(solver)
    if plant_form not in SMOOTH_FORMS:
        raise ValueError(f"plant_form = {plant_form!r} is not one of {SMOOTH_FORMS}")
    ts = controller.sample_time
    prepared = _prepared_run(controller, scenario, rig)
    time, refs_k, load, refs_all = (prepared.time, prepared.references, prepared.load,
                                    prepared.references_all)
    ic = prepared.initial
    step = controller.step if step is None else step
    _check_step_signature(step)
    if compiled and step.class_name() not in ("SXFunction", "MXFunction"):
        raise ValueError(
            f"compiled = True needs a symbolic step Function to generate C from; "
            f"{step.name()!r} is a {step.class_name()} (run it with compiled = False)")
    n = time.size - 1
    structure = None if effects is None else effects.structure()
    folded = None
    if fold:
        if not compiled or solver not in ("rk4", "rk4_adaptive"):
            raise ValueError(f"fold = True needs compiled = True and solver 'rk4' or "
                             f"'rk4_adaptive' (got compiled = {compiled}, solver = "
                             f"{solver!r})")
        folded = (tuple(map(float, controller.parameters)),
                  None if effects is not None else tuple(map(float, prepared.rig_vector)))
    sample, horizon, build, compile_s = _horizon_functions(
        step, solver, ts, n, rtol, atol, substeps, compiled, max_num_steps, structure,
        plant_form, folded)
    pc, pv = controller.parameters, prepared.rig_vector
    x0, xc0, exo_in, p_in = ic.state, ic.controller_state, load[None, :], pv
    rig_run = None
    if effects is not None:
        rig_run = rfx.RigRun.prepare(effects, structure, controller, scenario, rig, time, load,
                                  ic, refs_k[0])
        x0, xc0, exo_in, p_in = rig_run.x0, rig_run.xc0, rig_run.exo.matrix, rig_run.p_in
        load = rig_run.held_load
    meta = dict(
        state_names=STATES.names, reference_names=controller.reference_names,
        controller_state_names=controller.state_names,
        diagnostic_names=controller.diagnostic_names, controller_name=controller.name,
        scenario_name=scenario.name, solver=solver, sample_time=ts,
        rig=rig, controller_parameters=pc,
    )
    t0 = _time.perf_counter()
    try:
        args = (x0, xc0, refs_k.T, exo_in, pc, p_in)
        if isinstance(horizon, NativeHorizon):  # generated C: prints nothing
            # the C loop writes straight into the trajectory arrays (rows 1..n)
            states, xc_all = np.empty((n + 1, np.size(x0))), np.empty((n + 1, np.size(xc0)))
            states[0], xc_all[0] = x0, xc0
            cmds, diags = (np.empty((n, rows)) for rows in horizon.sizes_out[2:])
            horizon.evaluate(args, [states[1:], xc_all[1:], cmds, diags])
        else:
            with _native_output_discarded():
                xs, xcs, us, ds = evaluate_dense(horizon, args)
            states = np.vstack([x0, np.array(xs).T])
            xc_all = np.vstack([xc0, np.array(xcs).T])
            cmds = np.array(us).T
            diags = np.array(ds).T.reshape(n, -1)
        failed = None
    except RuntimeError as exc:
        failed = exc
    run = _time.perf_counter() - t0
    if failed is None:
        if rig_run is not None:
            states, diags, meta["rig_record"] = rig_run.split(states, diags, n)
        good = np.isfinite(states) & (np.abs(states) < DIVERGENCE_BOUND * STATE_SCALE)
        if good.all():  # (a per-row reduction of 3000 x 8 costs 0.6 ms: only on failure)
            return SimulationResult(
                time=time.copy(), states=states, commands=cmds, references=refs_all.copy(),
                load_force=load.copy(), controller_states=xc_all, diagnostics=diags,
                timing=Timing(build, compile_s, run), **meta)
        k = int(np.argmax(~good.all(axis=1))) - 1  # the interval of the first bad state
        what = (f"plant state non-finite or beyond {DIVERGENCE_BOUND:g} x its typical size "
                "after the step")
        message = (f"{what} (the fixed-step integrator diverged; try more substeps than "
                   f"{substeps})" if solver == "rk4" else what)
        partial = _partial(time, states, xc_all, cmds, diags, refs_all, load, k, meta)
        raise _error(solver, time[k], k, states[k], message, partial)
    # Locate the failure sample by sample with the same sample Function.
    x, xc = np.array(x0, float), np.array(xc0, float)
    st, xcl, cm, dg = [x], [xc], [], []
    for k in range(n):
        try:
            with _native_output_discarded():
                xn, xcn, u, d = sample(x, xc, refs_k[k], exo_in[:, k], pc, p_in)
        except RuntimeError as exc:
            n_diag = len(controller.diagnostic_names) + (5 if rig_run is not None else 0)
            states, diags = np.array(st), np.array(dg).reshape(k, n_diag)
            if rig_run is not None:
                states, diags, meta["rig_record"] = rig_run.split(states, diags, k)
            partial = _partial(time, states, np.array(xcl),
                               np.array(cm).reshape(k, 2), diags, refs_all, load, k, meta)
            raise _error(solver, time[k], k, x[:8], _short(str(exc)), partial) from exc
        x, xc = np.array(xn).ravel(), np.array(xcn).ravel()
        st.append(x)
        xcl.append(xc)
        cm.append(np.array(u).ravel())
        dg.append(np.array(d).ravel())
    raise RuntimeError(  # the horizon call failed but every single sample succeeded
        f"the closed-loop horizon call failed but no single sample did: {failed}")


def _short(message: str) -> str:
    """The integrator's own words from a CasADi error chain (last line)."""
    lines = [ln.strip() for ln in message.strip().splitlines() if ln.strip()]
    return lines[-1] if lines else message


def _partial(time, states, xc_all, cmds, diags, refs_all, load, k, meta) -> SimulationResult:
    """Trajectory up to sample k (states 0..k, held signals 0..k-1)."""
    return SimulationResult(
        time=time[: k + 1].copy(), states=states[: k + 1], commands=cmds[:k],
        references=refs_all[: k + 1].copy(), load_force=load[:k].copy(),
        controller_states=xc_all[: k + 1], diagnostics=diags[:k], complete=False, **meta)


def _error(solver: str, t: float, k: int, state: np.ndarray, message: str,
           partial: SimulationResult) -> SimulationError:
    described = ", ".join(
        f"{n} = {v:.6g} {u}" for n, v, u in zip(STATES.names, state, STATES.units))
    return SimulationError(
        f"{solver} failed on the sample interval starting at t = {t:.6g} s (sample {k}) "
        f"from state {described}: {message}",
        time=float(t), sample=k, state=np.array(state, float), solver_message=message,
        partial=partial)


def compare_trajectories(a: SimulationResult, b: SimulationResult) -> float:
    """Largest difference of the scaled states of two runs on the same grid,
    relative to the largest scaled state magnitude (a single number ≥ 0).

    Parameters
    ----------
    a, b : SimulationResult
        The two runs, on the same time grid.

    Returns
    -------
    float
        The relative difference, 1.

    Raises
    ------
    ValueError
        If the runs are on different grids.
    """
    if a.states.shape != b.states.shape or not np.allclose(a.time, b.time):
        raise ValueError(f"trajectories are on different grids: {a.states.shape} vs "
                         f"{b.states.shape}")
    sa, sb = a.scaled_states(), b.scaled_states()
    return float(np.max(np.abs(sa - sb)) / max(np.max(np.abs(sa)), 1.0))
