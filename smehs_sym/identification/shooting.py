"""The identification NLP: multiple shooting on the plant's own fixed-step integrator.

Decision variables are the fitted parameters in log form, θ_j = ln(p_j / p_j,start)
(positive by construction, scaled to relative changes, 0 at the start guess), and one
shooting node per sample of every log: the plant state at t_k divided by
:data:`~smehs_sym.loop.plant_step.STATE_SCALE`. The constraints are the continuity
conditions

    s_k+1 = Φ(s_k, u_k, θ) / scale,   k = 0 … N−1,

where Φ is one sample of :func:`smehs_sym.loop.plant_step.rk4_step` (the plant's RK4
step on ``plant().ode``) with the logged u1, u2, f_L held; the objective is
½·Σ ((y_k − C·x_k)/σ)² over the weighted signals, with σ the sensors' noise levels.
With a node at every sample the residuals are linear in the nodes, so the Gauss–Newton
Hessian of the objective is constant and exact; it is what Ipopt gets as the Hessian of
the Lagrangian (the constraints' curvature is left out, the generalised Gauss–Newton
method). The constraint Jacobian is assembled from the exact per-sample Jacobians
∂Φ/∂s, ∂Φ/∂θ (CasADi SX, one mapped evaluation per Ipopt iteration).

The measurements, commands, start values and weights are parameters of the NLP, so a
solver built once is reused for every problem of the same shape (:func:`shooting_solver`).
"""

from __future__ import annotations

import functools
import inspect
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from smehs_sym.docstrings import fill_from
from smehs_sym.identification.logs import MEASURED
from smehs_sym.loop.plant_step import STATE_SCALE, rk4_step
from smehs_sym.plant.model import INPUTS, STATES
from smehs_sym.plant.params import RigParameters

N_STATES = len(STATES)
N_HELD = 3
"""Held inputs per sample: u1, u2, f_L (the plant's Δ1, Δ2, Δ3 are zero)."""
MEASURED_STATE_INDEX: tuple[int, ...] = tuple(STATES.index(n) for n in MEASURED)
"""Where x_L, p1, p2 sit in the plant state."""
LOG_BOUND = float(np.log(1e3))
"""Bound on |θ| = |ln(p/p_start)|: a fitted value more than 1000x from its start is
refused (a safeguard for the integrator; a fit at the bound is reported as such)."""


def node_bounds(rig: RigParameters) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of one shooting node (scaled states): beyond them the state is physically
    impossible for ``rig`` (the rod more than 10 % of the stroke outside it, faster than
    10 m/s; a pressure 1 MPa below cavitation or 10 MPa above relief; a spool beyond
    twice its travel or faster than 1e4 1/s). They are never active at a sane fit; they
    keep iterates that the data do not hold (an unweighted pressure) from running away.

    Parameters
    ----------
    rig : RigParameters
        The start guess: its stroke (m), cavitation and relief pressures (Pa) set the
        bounds.

    Returns
    -------
    lower, upper : np.ndarray
        ``(8,)`` each: bounds of the node states divided by
        :data:`~smehs_sym.loop.plant_step.STATE_SCALE` (dimensionless).
    """
    lo = np.array([-0.1 * rig.stroke, -10.0, rig.cavitation_pressure - 1e6,
                   rig.cavitation_pressure - 1e6, -2.0, -1e4, -2.0, -1e4])
    hi = np.array([1.1 * rig.stroke, 10.0, rig.relief_pressure + 1e7,
                   rig.relief_pressure + 1e7, 2.0, 1e4, 2.0, 1e4])
    return lo / STATE_SCALE, hi / STATE_SCALE


@dataclass(frozen=True)
class SampleFunctions:
    """One sample of the plant, in scaled states, with the fitted parameters in log form.

    Attributes
    ----------
    step : ca.Function
        ``step(s, u, theta, p) -> s_next``: s scaled state (8), u = (u1, u2, f_L),
        theta the log-parameters, p the full parameter vector at the start guess.
    step_jacobian : ca.Function
        ``(s, u, theta, p) -> (s_next, a_nz, b_nz)``: also the nonzeros of
        A = ∂s_next/∂s and B = ∂s_next/∂theta.
    a_sparsity, b_sparsity : ca.Sparsity
        Structural sparsity of A (8×8) and B (8×n_fit).
    """

    step: ca.Function
    step_jacobian: ca.Function
    a_sparsity: ca.Sparsity
    b_sparsity: ca.Sparsity

    def dense_blocks(self, a_nz: np.ndarray, b_nz: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray]:
        """``(N, 8, 8)`` A and ``(N, 8, n_fit)`` B from mapped nonzeros (columns).

        Parameters
        ----------
        a_nz : np.ndarray
            ``(nnz(A), N)`` nonzeros of A = ∂s_next/∂s, one column per sample, in the
            order of :attr:`a_sparsity` (``step_jacobian.map(N)``'s ``a_nz``).
        b_nz : np.ndarray
            ``(nnz(B), N)`` nonzeros of B = ∂s_next/∂θ, likewise.

        Returns
        -------
        a : np.ndarray
            ``(N, 8, 8)`` dense A_k (scaled states, dimensionless).
        b : np.ndarray
            ``(N, 8, n_fit)`` dense B_k (scaled state per ln-unit of the parameter).
        """
        n = a_nz.shape[1]
        a = np.zeros((n, N_STATES, N_STATES))
        ra, ca_ = self.a_sparsity.get_triplet()
        a[:, ra, ca_] = a_nz.T
        b = np.zeros((n, N_STATES, self.b_sparsity.size2()))
        rb, cb = self.b_sparsity.get_triplet()
        b[:, rb, cb] = b_nz.T
        return a, b


def full_parameters(theta: ca.SX, p: ca.SX, fit: Sequence[str]) -> ca.SX:
    """The plant's parameter vector with the fitted entries p_j·exp(θ_j).

    Parameters
    ----------
    theta : ca.SX
        ``(n_fit,)`` symbolic log-parameters θ_j = ln(p_j/p_j,start).
    p : ca.SX
        The full parameter vector at the start guess, in the order of
        ``RigParameters.field_names()`` (SI units).
    fit : sequence of str
        The fitted fields, in the order of ``theta``.

    Returns
    -------
    ca.SX
        The parameter vector the plant is evaluated at: ``p`` with each fitted entry
        multiplied by exp(θ_j).
    """
    names = RigParameters.field_names()
    entries = [p[k] for k in range(len(names))]
    for j, name in enumerate(fit):
        k = names.index(name)
        entries[k] = p[k] * ca.exp(theta[j])
    return ca.vertcat(*entries)


@functools.cache
def sample_functions(sample_time: float, substeps: int, fit: tuple[str, ...]
                     ) -> SampleFunctions:
    """The :class:`SampleFunctions` of one sample time, substep count and fit (cached).

    Parameters
    ----------
    sample_time : float
        Sample interval Ts over which the inputs are held, s.
    substeps : int
        RK4 steps per sample (step h = Ts/substeps).
    fit : tuple of str
        The fitted :class:`RigParameters` fields (the θ inputs, in order).

    Returns
    -------
    SampleFunctions
        The one-sample step and its Jacobians in scaled states (built once per
        argument triple, then taken from the cache).
    """
    s = ca.SX.sym("s", N_STATES)
    u = ca.SX.sym("u", N_HELD)
    theta = ca.SX.sym("theta", len(fit))
    p = ca.SX.sym("p", len(RigParameters.field_names()))
    scale = ca.DM(STATE_SCALE)
    inputs = ca.vertcat(u, ca.SX.zeros(len(INPUTS) - N_HELD))
    s_next = rk4_step(s * scale, inputs, full_parameters(theta, p, fit), sample_time,
                      substeps) / scale
    a = ca.jacobian(s_next, s)
    b = ca.jacobian(s_next, theta)
    step = ca.Function("ident_step", [s, u, theta, p], [s_next],
                       ["s", "u", "theta", "p"], ["s_next"])
    step_jacobian = ca.Function(
        "ident_step_jacobian", [s, u, theta, p],
        [s_next, ca.vertcat(*a.nonzeros()), ca.vertcat(*b.nonzeros())],
        ["s", "u", "theta", "p"], ["s_next", "a_nz", "b_nz"])
    return SampleFunctions(step, step_jacobian, a.sparsity(), b.sparsity())



def _experiment_index_doc(total: str) -> str:
    """The ``Parameters``/``Returns`` head of a layout offset of experiment ``e``, whose
    value at e = n_experiments is the ``total``."""
    return inspect.cleandoc(f"""
        Parameters
        ----------
        e : int
            Experiment index, 0 … n_experiments (n_experiments gives the {total}).

        Returns
        -------
        int
        """)

@dataclass(frozen=True)
class Layout:
    """Where each experiment's nodes, constraints and data sit in the NLP vectors.

    The decision vector is θ (n_fit) followed by each experiment's (N+1)·8 scaled node
    states, sample-major; the constraints are each experiment's N·8 continuity
    conditions; the NLP parameter vector is the full start parameter vector, the three
    weights, then each experiment's held inputs (N·3) and measurements ((N+1)·3).
    Hashable: it is the cache key of the solver, with the settings.

    Attributes
    ----------
    fit : tuple of str
        The fitted :class:`RigParameters` fields.
    samples : tuple of int
        Sample intervals N of each experiment.
    sample_times : tuple of float
        Sample interval Ts of each experiment, s.
    substeps : tuple of int
        RK4 steps per sample of each experiment.
    signals : tuple of int
        Indices into (x_L, p1, p2) of the weighted signals.
    """

    fit: tuple[str, ...]
    samples: tuple[int, ...]
    sample_times: tuple[float, ...]
    substeps: tuple[int, ...]
    signals: tuple[int, ...]

    @property
    def n_fit(self) -> int:
        """Number of fitted parameters (the first entries of the decision vector)."""
        return len(self.fit)

    @fill_from({"experiment_index": _experiment_index_doc(
        "length of the\n            decision vector")})
    def node_offset(self, e: int) -> int:
        """Index of experiment e's first node entry in the decision vector.

        {{experiment_index}}
            n_fit plus 8·(N+1) for each earlier experiment.
        """
        return self.n_fit + sum(N_STATES * (n + 1) for n in self.samples[:e])

    @fill_from({"experiment_index": _experiment_index_doc("number of\n            constraints")})
    def constraint_offset(self, e: int) -> int:
        """Index of experiment e's first continuity constraint.

        {{experiment_index}}
            8·N summed over the earlier experiments.
        """
        return sum(N_STATES * n for n in self.samples[:e])

    @property
    def n_variables(self) -> int:
        """Length of the decision vector: n_fit + 8·Σ(N+1)."""
        return self.node_offset(len(self.samples))

    @property
    def n_constraints(self) -> int:
        """Number of continuity constraints: 8·ΣN."""
        return self.constraint_offset(len(self.samples))

    @fill_from({"experiment_index": _experiment_index_doc(
        "length of the\n            parameter vector")})
    def data_offset(self, e: int) -> int:
        """Index of experiment e's data in the NLP parameter vector (after the full
        start parameter vector and the three weights).

        {{experiment_index}}
            Where the experiment's held inputs start; its measurements follow them.
        """
        base = len(RigParameters.field_names()) + len(MEASURED)
        return base + sum(N_HELD * n + len(MEASURED) * (n + 1) for n in self.samples[:e])

    @property
    def n_parameters(self) -> int:
        """Length of the NLP parameter vector (:func:`parameter_vector`)."""
        return self.data_offset(len(self.samples))


@dataclass(frozen=True)
class IpoptSettings:
    """Bounds on every solve and the convergence tolerances.

    Besides Ipopt's ``tol``, a solve also ends ("Solved_To_Acceptable_Level") after
    ``acceptable_iter`` iterations in a row in which the objective changes by less than
    ``acceptable_obj_change_tol`` (relative; with f ≈ n/2 at the solution that is a
    change of χ² below 1e-6·n per iteration, far below the 1 that separates
    statistically distinct fits) while the continuity constraints hold to
    ``acceptable_constr_viol_tol`` (in scaled states: 1e-6 is 0.1 µm, 10 Pa). The dual
    infeasibility is not part of this criterion: where a spool crosses null the orifice
    law has a kink (|x_v|), the dual infeasibility cannot vanish there, and the
    iterates cycle at the minimum; along a direction the data do not determine the
    damped steps creep on and on.

    Attributes
    ----------
    max_iter : int
        Largest number of Ipopt iterations (``ipopt.max_iter``).
    max_wall_time : float or None
        Wall-clock limit of one solve, s (``ipopt.max_wall_time``); None (default): none,
        ``max_iter`` bounds the solve, so that its result does not depend on how loaded
        the machine is.
    tol : float
        Ipopt's convergence tolerance on the scaled NLP error (``ipopt.tol``).
    damping : float
        Levenberg–Marquardt term added to the θ block of the Gauss–Newton Hessian
        (1/ln-unit²): it changes the steps, not the solution; without it a direction the
        data do not determine has no curvature and Ipopt's steps along it are unbounded.
    acceptable_obj_change_tol : float
        Relative change of the objective per iteration below which an iterate counts
        as acceptable (``ipopt.acceptable_obj_change_tol``).
    acceptable_constr_viol_tol : float
        Largest continuity-constraint violation of an acceptable iterate, scaled
        states (``ipopt.acceptable_constr_viol_tol``).
    acceptable_iter : int
        Acceptable iterations in a row after which Ipopt stops
        (``ipopt.acceptable_iter``).
    """

    max_iter: int = 100
    max_wall_time: float | None = None
    tol: float = 1e-8
    damping: float = 1.0
    acceptable_obj_change_tol: float = 1e-6
    acceptable_constr_viol_tol: float = 1e-6
    acceptable_iter: int = 3

    def options(self) -> dict:
        """The options of ``casadi.nlpsol`` for Ipopt (without the Hessian and Jacobian
        callbacks).

        Returns
        -------
        dict
            The ``ipopt.*`` settings above, with ``acceptable_tol`` and
            ``acceptable_dual_inf_tol`` disabled (1e20: only the objective change and
            constraint violation decide acceptability), MUMPS as linear solver and
            Ipopt's output silenced.
        """
        wall = {} if self.max_wall_time is None else {"ipopt.max_wall_time":
                                                       self.max_wall_time}
        return {"ipopt.max_iter": self.max_iter, **wall,
                "ipopt.tol": self.tol, "ipopt.acceptable_tol": 1e20,
                "ipopt.acceptable_dual_inf_tol": 1e20,
                "ipopt.acceptable_obj_change_tol": self.acceptable_obj_change_tol,
                "ipopt.acceptable_constr_viol_tol": self.acceptable_constr_viol_tol,
                "ipopt.acceptable_iter": self.acceptable_iter,
                "ipopt.linear_solver": "mumps",
                "ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False}


@dataclass(frozen=True)
class ShootingSolver:
    """An Ipopt solver of the identification NLP and the layout of its vectors.

    Attributes
    ----------
    solver : ca.Function
        The ``casadi.nlpsol`` Ipopt solver: called with ``x0``, ``p``
        (:func:`parameter_vector`), ``lbx``, ``ubx``, ``lbg = ubg = 0``.
    layout : Layout
        Where nodes, constraints and data sit in its vectors.
    """

    solver: ca.Function
    layout: Layout


_SOLVERS: OrderedDict[tuple, ShootingSolver] = OrderedDict()
_SOLVER_CACHE_SIZE = 4


def shooting_solver(layout: Layout, settings: IpoptSettings) -> ShootingSolver:
    """The Ipopt solver for problems of this layout (built once, then reused).

    Parameters
    ----------
    layout : Layout
        The shape of the problem (fit, samples, sample times, substeps, signals).
    settings : IpoptSettings
        Bounds and tolerances of the solve.

    Returns
    -------
    ShootingSolver
        The solver, from a small LRU cache (four entries) keyed on ``layout`` and
        ``settings``, or newly built.
    """
    key = (layout, settings)
    hit = _SOLVERS.get(key)
    if hit is not None:
        _SOLVERS.move_to_end(key)
        return hit
    built = ShootingSolver(_build(layout, settings), layout)
    _SOLVERS[key] = built
    while len(_SOLVERS) > _SOLVER_CACHE_SIZE:
        _SOLVERS.popitem(last=False)
    return built


def _build(layout: Layout, settings: IpoptSettings) -> ca.Function:
    n_fit = layout.n_fit
    w = ca.MX.sym("w", layout.n_variables)
    par = ca.MX.sym("par", layout.n_parameters)
    n_par = len(RigParameters.field_names())
    p_start = par[:n_par]
    weights = par[n_par:n_par + len(MEASURED)]
    theta = w[:n_fit]
    g_parts, g_value_parts, jac_values, rows, cols, residuals = [], [], [], [], [], []
    sel = np.zeros((len(layout.signals), N_STATES))
    for i, j in enumerate(layout.signals):
        sel[i, MEASURED_STATE_INDEX[j]] = STATE_SCALE[MEASURED_STATE_INDEX[j]]
    for e, (n, ts, m) in enumerate(zip(layout.samples, layout.sample_times,
                                       layout.substeps)):
        fns = sample_functions(ts, m, layout.fit)
        off = layout.node_offset(e)
        nodes = ca.reshape(w[off:off + N_STATES * (n + 1)], N_STATES, n + 1)
        d0 = layout.data_offset(e)
        u = ca.reshape(par[d0:d0 + N_HELD * n], N_HELD, n)
        y = ca.reshape(par[d0 + N_HELD * n:d0 + N_HELD * n + len(MEASURED) * (n + 1)],
                       len(MEASURED), n + 1)
        mapped = fns.step_jacobian.map(f"ident_jac_{e}", "serial", n, [2, 3], [])
        s_next, a_nz, b_nz = mapped(nodes[:, :-1], u, theta, p_start)
        g_parts.append(ca.vec(s_next - nodes[:, 1:]))
        g_value_parts.append(ca.vec(fns.step.map(f"ident_step_{e}", "serial", n, [2, 3], [])(
            nodes[:, :-1], u, theta, p_start) - nodes[:, 1:]))
        # Triplets of this experiment's constraint Jacobian, in the order of the values.
        r0 = layout.constraint_offset(e)
        k = np.arange(n)
        ra, ca_ = (np.asarray(v) for v in fns.a_sparsity.get_triplet())
        rb, cb = (np.asarray(v) for v in fns.b_sparsity.get_triplet())
        rows += [(r0 + N_STATES * k[:, None] + ra[None, :]).ravel(),
                 (r0 + N_STATES * k[:, None] + rb[None, :]).ravel(),
                 (r0 + N_STATES * k[:, None] + np.arange(N_STATES)[None, :]).ravel()]
        cols += [(off + N_STATES * k[:, None] + ca_[None, :]).ravel(),
                 np.broadcast_to(cb[None, :], (n, cb.size)).ravel(),
                 (off + N_STATES * (k[:, None] + 1) + np.arange(N_STATES)[None, :]).ravel()]
        jac_values += [ca.vec(a_nz), ca.vec(b_nz), ca.DM(-np.ones(N_STATES * n))]
        y_sel = y[list(layout.signals), :]
        w_sel = weights[list(layout.signals)]
        predicted = ca.mtimes(ca.DM(sel), nodes)
        residuals.append(ca.vec((y_sel - predicted) * ca.repmat(w_sel, 1, n + 1)))
    rows_all = np.concatenate(rows)
    cols_all = np.concatenate(cols)
    order = np.lexsort((rows_all, cols_all))
    colind = np.concatenate([[0], np.cumsum(np.bincount(cols_all, minlength=layout.n_variables))])
    sparsity = ca.Sparsity(layout.n_constraints, layout.n_variables, colind.tolist(),
                           rows_all[order].tolist())
    values = ca.vertcat(*jac_values)
    jac_g = ca.MX(sparsity, values[order.tolist()])
    g_jac = ca.vertcat(*g_parts)
    g = ca.vertcat(*g_value_parts)
    r = ca.vertcat(*residuals)
    f = 0.5 * ca.sumsqr(r)
    jr = ca.jacobian(r, w)
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", layout.n_constraints)
    damping = np.zeros(layout.n_variables)
    damping[:n_fit] = settings.damping
    hess = ca.Function("nlp_hess_l", [w, par, lam_f, lam_g],
                       [lam_f * (ca.triu(ca.mtimes(jr.T, jr)) + ca.diag(ca.DM(damping)))],
                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
    jac = ca.Function("nlp_jac_g", [w, par], [g_jac, jac_g], ["x", "p"], ["g", "jac_g_x"])
    return ca.nlpsol("smehs_identify", "ipopt", {"x": w, "p": par, "f": f, "g": g},
                     {**settings.options(), "hess_lag": hess, "jac_g": jac})


def parameter_vector(layout: Layout, start: RigParameters, weights: np.ndarray,
                     experiments: Sequence[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """The NLP parameter vector: start parameters, weights 1/σ (1/unit), then per
    experiment its held inputs ``(N, 3)`` and measurements ``(N+1, 3)``.

    Parameters
    ----------
    layout : Layout
        The problem's layout (the sample counts N of the experiments).
    start : RigParameters
        The start guess p_start (SI units).
    weights : np.ndarray
        ``(3,)`` 1/noise of x_L (1/m), p1 and p2 (1/Pa).
    experiments : sequence of (np.ndarray, np.ndarray)
        Per experiment: held inputs ``(N, 3)`` u1 (1), u2 (1), f_L (N), and
        measurements ``(N+1, 3)`` x_L (m), p1 (Pa), p2 (Pa).

    Returns
    -------
    np.ndarray
        ``(layout.n_parameters,)`` the vector, row-major per block.
    """
    parts = [start.to_vector(), np.asarray(weights, float)]
    for (u, y), n in zip(experiments, layout.samples):
        parts += [np.asarray(u, float).reshape(n, N_HELD).ravel(),
                  np.asarray(y, float).reshape(n + 1, len(MEASURED)).ravel()]
    return np.concatenate(parts)
