"""The digital controller linearised, and closed with the sampled plant linearisation.

* :func:`linearize_controller` — the controller's ``step`` linearised at its equilibrium
  (exact CasADi Jacobians), as a discrete-time state space ``(y, r) -> u``;
* :func:`sampled_loop` — the zero-order-hold discretised plant closed with that
  controller; the loop is *broken at the meter-in valve command* ``u1`` (see there);
* :func:`linearized_loop` — both at a solved operating point of the plant.

The margins and Bode data of these loops are :mod:`smehs_sym.linear.frequency`'s.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import control
import numpy as np

from smehs_sym.controllers.base import DiscreteController
from smehs_sym.linear import linearize
from smehs_sym.plant.operating_point import OperatingPoint


@dataclass(frozen=True)
class ControllerLinearization:
    """A controller's ``step`` linearised at an equilibrium.

    Attributes
    ----------
    system : control.StateSpace
        Discrete-time (dt = Ts) deviation model with inputs ``y`` (model outputs
        x_L, p1, p2) then ``r`` (references), outputs ``u`` (u1, u2), states ``xc``.
    state, measurement, reference, command : np.ndarray
        The equilibrium (xc*, y*, r*) and the command u* it gives.
    fixed_point_residual : float
        max |step(xc*).xc_next − xc*| per entry, scaled by max(1, |xc at init|, |xc*|).
    command_residual : float
        max |u(xc*) − u*| when a steady command u* was required (else 0).
    """

    system: control.StateSpace
    state: np.ndarray
    measurement: np.ndarray
    reference: np.ndarray
    command: np.ndarray
    fixed_point_residual: float
    command_residual: float = 0.0


def _zoh_plant(plant_ss: control.StateSpace, sample_time: float) -> control.StateSpace:
    """Channels u1, u2, f_L -> x_L, p1, p2 of a plant linearisation, ZOH-discretised."""
    for needed in ("u1", "u2", "f_L"):
        if needed not in plant_ss.input_labels:
            raise ValueError(f"plant linearisation has no input {needed!r}")
    for needed in ("x_L", "p1", "p2"):
        if needed not in plant_ss.output_labels:
            raise ValueError(f"plant linearisation has no output {needed!r}")
    ins = [plant_ss.input_labels.index(n) for n in ("u1", "u2", "f_L")]
    outs = [plant_ss.output_labels.index(n) for n in ("x_L", "p1", "p2")]
    pc = control.ss(
        plant_ss.A, plant_ss.B[:, ins], plant_ss.C[outs, :], plant_ss.D[np.ix_(outs, ins)],
        inputs=["u1_p", "u2", "f_L"], outputs=["x_L", "p1", "p2"], name="plant",
    )
    return control.c2d(pc, sample_time, method="zoh", name="plant")


def _settle_with_linear_plant(
    ctrl: DiscreteController, y: np.ndarray, r: np.ndarray, command: np.ndarray,
    plant_ss: control.StateSpace, xc: np.ndarray, max_steps: int,
) -> np.ndarray | None:
    """Run the controller against the ZOH plant linearisation until the loop settles.

    The plant deviation obeys δx⁺ = A_d·δx + B_d·(u − u*), y = y* + C·δx. Returns the
    settled controller state, or None if the loop does not settle (unstable or slow).
    """
    pd = _zoh_plant(plant_ss, ctrl.sample_time)
    ad, bd, cd = pd.A, pd.B[:, :2], pd.C
    pc = ctrl.parameters
    dx = np.zeros(ad.shape[0])
    for _ in range(max_steps):
        u, nxt, _ = ctrl.step(xc, y + cd @ dx, r, pc)
        u, nxt = np.array(u).ravel(), np.array(nxt).ravel()
        dx_next = ad @ dx + bd @ (u - command)
        if not (np.all(np.isfinite(nxt)) and np.all(np.isfinite(dx_next))):
            return None
        change = max(np.max(np.abs(nxt - xc) / np.maximum(1.0, np.abs(xc)), initial=0.0),
                     float(np.max(np.abs(u - command))))
        xc, dx = nxt, dx_next
        if change < 1e-12:
            break
    return xc


_JACOBIAN_CACHE: dict[int, tuple[ca.Function, ca.Function]] = {}


def _step_jacobians(step: ca.Function) -> ca.Function:
    """``(xc, y, r, pc) -> (∂xc⁺/∂xc, ∂xc⁺/∂(y, r), ∂u/∂xc, ∂u/∂(y, r), u, xc⁺)``.

    Exact CasADi Jacobians of a controller's ``step``; built once per step Function
    (the gains are an input, so every gain value shares it).
    """
    hit = _JACOBIAN_CACHE.get(id(step))
    if hit is not None and hit[0] is step:
        return hit[1]
    nx, ny, nr, npc = (step.numel_in(k) for k in range(4))
    sx, sy, sr, sp = (ca.MX.sym(n, m) for n, m in
                      (("xc", nx), ("y", ny), ("r", nr), ("pc", npc)))
    u, xn, _ = step(sx, sy, sr, sp)
    w = ca.vertcat(sy, sr)
    fun = ca.Function(
        "controller_step_jacobians", [sx, sy, sr, sp],
        [ca.jacobian(xn, sx), ca.jacobian(xn, w), ca.jacobian(u, sx), ca.jacobian(u, w),
         u, xn],
    )
    _JACOBIAN_CACHE[id(step)] = (step, fun)
    return fun


def _iterate_frozen(ctrl: DiscreteController, y: np.ndarray, r: np.ndarray, xc: np.ndarray,
                    max_steps: int) -> np.ndarray:
    """Iterate xc -> step(xc, y, r).xc_next with y, r frozen until it stops changing."""
    pc = ctrl.parameters
    for _ in range(max_steps):
        nxt = np.array(ctrl.step(xc, y, r, pc)[1]).ravel()
        if not np.all(np.isfinite(nxt)):
            raise ValueError(f"controller {ctrl.name!r} produced a non-finite state")
        done = np.max(np.abs(nxt - xc) / np.maximum(1.0, np.abs(xc)), initial=0.0) < 1e-13
        xc = nxt
        if done:
            break
    return xc


def _polish(ctrl: DiscreteController, y: np.ndarray, r: np.ndarray,
            command: np.ndarray | None, xc: np.ndarray, scale: np.ndarray
            ) -> tuple[np.ndarray, float, float]:
    """Levenberg-Marquardt on xc_next(xc) = xc (and u(xc) = u*), variables scaled.

    Small, trusted steps keep the iterate where the (only piecewise smooth) law is well
    approximated by its exact Jacobian. Returns xc, fixed-point and command residuals.
    """
    jac = _step_jacobians(ctrl.step)
    pc = ctrl.parameters
    with_cmd = command is not None

    def fun(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a, _, c, _, u, xn = (np.array(m, dtype=float) for m in jac(v, y, r, pc))
        rv = np.concatenate([(xn.ravel() - v) / scale,
                             (u.ravel() - command) if with_cmd else np.zeros(0)])
        jf = (a - np.eye(v.size)) / scale[:, None]
        jv = np.vstack([jf, c]) if with_cmd else jf
        return rv, jv

    nf = xc.size

    def norms(vec: np.ndarray) -> tuple[float, float]:
        return (float(np.max(np.abs(vec[:nf]), initial=0.0)),
                float(np.max(np.abs(vec[nf:]), initial=0.0)))

    lam = 1e-6
    rv, jv = fun(xc)
    stalled = 0
    for _ in range(200):
        if max(norms(rv)) < 1e-14 or stalled >= 3:
            break
        js = jv * scale
        h = js.T @ js
        dz = np.linalg.solve(h + lam * (np.diag(np.diag(h)) + 1e-12 * np.eye(len(h))),
                             -js.T @ rv)
        trial = xc + scale * dz
        rt, jt = fun(trial)
        if np.all(np.isfinite(rt)) and np.linalg.norm(rt) < np.linalg.norm(rv):
            # count steps that gain less than 1 % (the rounding floor is reached)
            stalled = stalled + 1 if np.linalg.norm(rt) > 0.99 * np.linalg.norm(rv) else 0
            xc, rv, jv = trial, rt, jt
            lam = max(lam / 10, 1e-12)
        else:
            lam *= 10
            if lam > 1e12:
                break
    fp, cr = norms(rv)
    return xc, fp, cr


def _controller_equilibrium(
    ctrl: DiscreteController, y: np.ndarray, r: np.ndarray, command: np.ndarray | None,
    max_steps: int, plant_ss: control.StateSpace | None = None,
    initial_state: np.ndarray | None = None, tolerance: float = 1e-9,
) -> tuple[np.ndarray, float, float]:
    """Equilibrium xc* of the controller for fixed y, r (and, if given, command u*).

    A controller with integral action (e.g. a disturbance observer) has a family of
    fixed points for frozen y; the closed loop's equilibrium is the one whose command
    is the plant's steady command u*. Starting points, tried in turn:
    ``initial_state`` if given; else (with ``plant_ss`` and u*) the state after running
    the controller against the ZOH plant linearisation
    (:func:`_settle_with_linear_plant`), and the fixed point of the frozen-y iteration
    from init(y, r). From each, Levenberg-Marquardt with the exact Jacobian solves
    xc_next(xc*) = xc* together with u(xc*) = u* (least squares). Residuals are scaled
    per entry by the magnitude that entry takes at init (at least 1), i.e. relative to
    the size of the quantities it carries. Returns xc*, the scaled fixed-point residual
    and the command residual of the best start.
    """
    pc = ctrl.parameters
    xc0 = np.array(ctrl.init(y, r, pc)).ravel()
    starts: list[np.ndarray] = []
    if initial_state is not None:
        starts.append(np.asarray(initial_state, dtype=float).ravel().copy())
    else:
        if plant_ss is not None and command is not None:
            settled = _settle_with_linear_plant(ctrl, y, r, command, plant_ss, xc0.copy(),
                                                max_steps)
            if settled is not None:
                starts.append(settled)
        starts.append(_iterate_frozen(ctrl, y, r, xc0.copy(), max_steps))
    best = None
    for start in starts:
        scale = np.maximum(1.0, np.maximum(np.abs(xc0), np.abs(start)))
        xc, fp, cr = _polish(ctrl, y, r, command, start, scale)
        if best is None or max(fp, cr) < max(best[1], best[2]):
            best = (xc, fp, cr)
        if max(fp, cr) <= tolerance:
            break
    assert best is not None
    return best


def linearize_controller(
    ctrl: DiscreteController,
    measurement: np.ndarray,
    reference: np.ndarray,
    *,
    command: np.ndarray | None = None,
    plant: control.StateSpace | None = None,
    initial_state: np.ndarray | None = None,
    max_steps: int = 5000,
    tolerance: float = 1e-7,
) -> ControllerLinearization:
    """Linearise ``ctrl.step`` at the controller's equilibrium for fixed ``y``, ``r``.

    The equilibrium xc* is a fixed point of ``xc -> step(xc, y, r, pc).xc_next``,
    found by iterating from ``init(y, r, pc)`` and polishing with Gauss-Newton; with
    ``command`` given it is the fixed point whose command equals the plant's steady
    command u* (see :func:`_controller_equilibrium`). The Jacobians of ``step`` with
    respect to ``xc``, ``y`` and ``r`` are CasADi's exact ones.

    Parameters
    ----------
    ctrl : DiscreteController
        The controller (its numeric parameters are used).
    measurement : array_like
        y* = (x_L, p1, p2) of the plant's operating point, (m, Pa, Pa).
    reference : array_like
        r*, entries as ``ctrl.reference_names``.
    command : array_like, optional
        The plant's steady valve commands u* = (u1, u2) at the operating point.
    plant : control.StateSpace, optional
        Continuous plant linearisation at the operating point (inputs u1, u2, f_L;
        outputs x_L, p1, p2): with ``command``, the controller first settles against
        its ZOH discretisation, which picks the closed loop's equilibrium.
    initial_state : array_like, optional
        Start of the search (e.g. the equilibrium at neighbouring gains); skips the
        settling and iteration.
    max_steps : int
        Largest number of fixed-point iterations.
    tolerance : float
        Largest accepted scaled residual (fixed point, and command if given). The
        default 1e-7 is a relative change per sample far below anything that moves the
        Jacobian, and above the rounding floor of observers that cancel terms of 1e7.

    Returns
    -------
    ControllerLinearization
        The discrete-time deviation model ``(y, r) -> u`` (dt = Ts, s), the equilibrium
        (xc*, y*, r*, u*) in SI units and its scaled residuals.

    Raises
    ------
    ValueError
        If no equilibrium is found (the residuals are named).
    """
    y = np.asarray(measurement, dtype=float).ravel()
    r = np.asarray(reference, dtype=float).ravel()
    if r.size != len(ctrl.reference_names):
        raise ValueError(
            f"reference has {r.size} entries, controller {ctrl.name!r} expects "
            f"{len(ctrl.reference_names)}: {ctrl.reference_names}"
        )
    u_star = None if command is None else np.asarray(command, dtype=float).ravel()
    xc, res, cres = _controller_equilibrium(ctrl, y, r, u_star, max_steps, plant,
                                            initial_state, tolerance)
    if not (res <= tolerance and cres <= tolerance):
        want = "" if u_star is None else f" with command u = {u_star.tolist()}"
        raise ValueError(
            f"controller {ctrl.name!r} has no equilibrium{want} at y = {y.tolist()} "
            f"(m, Pa, Pa), r = {r.tolist()}: scaled fixed-point residual {res:.3g}, "
            f"command residual {cres:.3g} (tolerance {tolerance:g})"
        )
    nx, ny, nr = xc.size, y.size, r.size
    A, B, C, D, u, _ = (np.array(m, dtype=float) for m in
                        _step_jacobians(ctrl.step)(xc, y, r, ctrl.parameters))
    for name, m in (("A", A), ("B", B), ("C", C), ("D", D)):
        if not np.all(np.isfinite(m)):
            raise ValueError(
                f"controller {ctrl.name!r}: Jacobian {name} of step is not finite at its "
                "equilibrium (a non-smooth term, e.g. |e|^alpha with alpha < 1 at e = 0)"
            )
    y_names = ["x_L", "p1", "p2"][:ny] if ny <= 3 else [f"y{k}" for k in range(ny)]
    sys = control.ss(
        A.reshape(nx, nx), B.reshape(nx, ny + nr), C.reshape(-1, nx), D.reshape(-1, ny + nr),
        dt=ctrl.sample_time,
        inputs=[f"y_{n}" for n in y_names] + [f"r_{n}" for n in ctrl.reference_names],
        outputs=[f"u{k + 1}" for k in range(C.reshape(-1, nx).shape[0])],
        states=list(ctrl.state_names) if len(ctrl.state_names) == nx else None,
        name=f"{ctrl.name}_lin",
    )
    return ControllerLinearization(sys, xc, y, r, u.ravel(), res, cres)


@dataclass(frozen=True)
class SampledLoop:
    """Plant (ZOH-discretised) and linearised controller, closed and broken at u1.

    Attributes
    ----------
    loop : control.StateSpace
        Loop transfer L(z), SISO: inject a deviation ``u1_in`` at the plant's meter-in
        command, read the controller's meter-in command ``u1_out`` with every other
        connection (including the meter-out pressure loop through u2) closed and the
        references held; ``L = −u1_out/u1_in``, so the closed loop is stable iff
        ``1 + L`` has its zeros inside the unit circle and the margins are the usual ones.
    closed_loop : control.StateSpace
        All loops closed: inputs the references (``x_d``, ``p2_set``, … as named by the
        controller) and the load force ``f_L``,
        outputs the plant outputs ``x_L``, ``p1``, ``p2`` and the commands ``u1``, ``u2``.
    sample_time : float
        Ts, s.
    """

    loop: control.StateSpace
    closed_loop: control.StateSpace
    sample_time: float


def sampled_loop(
    plant_ss: control.StateSpace, ctrl_lin: ControllerLinearization
) -> SampledLoop:
    """Close the ZOH-discretised plant linearisation with a linearised controller.

    The controller samples y = (x_L, p1, p2) at t_k and applies u(t_k) through a
    zero-order hold over [t_k, t_k + Ts) — no computation delay, as in the simulator.

    Parameters
    ----------
    plant_ss : control.StateSpace
        Continuous-time plant linearisation with inputs including ``u1``, ``u2`` and
        ``f_L`` and outputs including ``x_L``, ``p1``, ``p2``.
    ctrl_lin : ControllerLinearization
        From :func:`linearize_controller`, at the same operating point.

    Returns
    -------
    SampledLoop
        The loop broken at u1 (L(z), SISO) and the loop with all connections closed
        (references and f_L in; x_L m, p1 Pa, p2 Pa, u1, u2 out), dt = Ts, s.
    """
    Ts = float(ctrl_lin.system.dt)
    pd = _zoh_plant(plant_ss, Ts)
    k = ctrl_lin.system
    k_in = list(k.input_labels)
    y_in = k_in[:3]
    r_in = k_in[3:]
    kc = control.ss(k.A, k.B, k.C, k.D, dt=Ts, inputs=k_in, outputs=["u1_c", "u2_c"],
                    name="controller")
    conn_common = [
        ["controller." + y_in[0], "plant.x_L"],
        ["controller." + y_in[1], "plant.p1"],
        ["controller." + y_in[2], "plant.p2"],
        ["plant.u2", "controller.u2_c"],
    ]
    opened = control.interconnect(
        [pd, kc], connections=conn_common,
        inplist=["plant.u1_p"], outlist=["-controller.u1_c"],
        inputs=["u1_in"], outputs=["minus_u1_out"], name="loop_at_u1", check_unused=False,
    )
    closed = control.interconnect(
        [pd, kc], connections=[*conn_common, ["plant.u1_p", "controller.u1_c"]],
        inplist=[f"controller.{n}" for n in r_in] + ["plant.f_L"],
        outlist=["plant.x_L", "plant.p1", "plant.p2", "controller.u1_c", "controller.u2_c"],
        inputs=[n.removeprefix("r_") for n in r_in] + ["f_L"],
        outputs=["x_L", "p1", "p2", "u1", "u2"],
        name="closed_loop",
    )
    return SampledLoop(loop=opened, closed_loop=closed, sample_time=Ts)


def linearized_loop(op: OperatingPoint, ctrl: DiscreteController,
                    initial_state: np.ndarray | None = None
                    ) -> tuple[ControllerLinearization, SampledLoop]:
    """Linearise ``ctrl`` at the closed loop's equilibrium at ``op`` and close the loop.

    Parameters
    ----------
    op : OperatingPoint
        A solved operating point of the plant (its position, m, and p2, Pa, become the
        references x_d and p2_set; its steady commands u1, u2 the required command).
    ctrl : DiscreteController
        The controller (its numeric parameters are used).
    initial_state : np.ndarray, optional
        Start of the equilibrium search, ``ctrl.state_names`` order (e.g. the equilibrium
        at neighbouring gains).

    Returns
    -------
    (ControllerLinearization, SampledLoop)
        The controller linearised at its equilibrium, and the sampled loop closed with
        the ZOH plant linearisation at ``op``.

    Raises
    ------
    LookupError
        With the reason, if the controller has no equilibrium there that the
        linearisation could be taken at.
    """
    plant_ss = linearize.linearize_plant(op).state_space()
    y = np.array([op.position, op.p1, op.p2])
    refs = {"x_d": op.position, "p2_set": op.p2}
    r = np.array([refs[n] for n in ctrl.reference_names])
    try:
        lin = linearize_controller(ctrl, y, r, command=op.inputs[:2], plant=plant_ss,
                                   initial_state=initial_state)
    except ValueError as exc:
        raise LookupError(
            "no closed-loop equilibrium found to linearise at, at the paper's operating "
            f"point ({exc})"
        ) from None
    return lin, sampled_loop(plant_ss, lin)
