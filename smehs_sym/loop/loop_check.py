"""Local stability of a sampled closed loop: plant held over Ts + controller step.

The closed loop maps z_k = (x_k, xc_k) to z_{k+1}: the controller's ``step`` at the
measurement of x_k, then the plant integrated over Ts with the commands held (RK4
substeps on ``plant().ode``, :func:`smehs_sym.loop.plant_step.rk4_step`). Its Jacobian,
by ``casadi.jacobian`` of that composition, has eigenvalues inside the unit circle iff
the sampled loop is locally stable there.

**Where it is linearised.** Only a fixed point z* = F(z*) of the loop is a meaningful
linearisation point. The given operating point (e.g. the 25 bar standstill of
``solve_operating_point``) with the controller's start-up state is not one in general:
the controller starts with its spool models at null while the plant's spool holds the
steady opening, its observers start from the rest estimate, and with valve 2 held fully
open the rod-side pressure at standstill is not 25 bar but the tank pressure. By default
(``equilibrium="closed_loop"``) the fixed point is therefore solved for by Newton's
method on F(z) − z, started from the operating point and
the controller's start-up state (and, if that stalls, from where the loop has run to
after ``SETTLE_SAMPLES`` samples, and from its mean over the next ``MEAN_SAMPLES``, the
centre of a limit cycle of a locally unstable loop); ``equilibrium="given"`` linearises
at that start as it is (the previous behaviour, kept to show the difference).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.linalg

from smehs_sym.controllers.base import DiscreteController
from smehs_sym.loop.plant_step import rk4_step
from smehs_sym.plant.model import STATES, plant
from smehs_sym.plant.operating_point import OperatingPoint
from smehs_sym.plant.params import RigParameters

EQUILIBRIA = ("closed_loop", "given")
NEWTON_ITERATIONS = 30
FIXED_POINT_TOLERANCE = 1e-9  # largest |F(z) − z| per scaled entry
ACCEPTED_RESIDUAL = 1e-6  # a point farther from a fixed point is not linearised at
SETTLE_SAMPLES = 1000  # samples the loop is run for when Newton from the start stalls
MEAN_SAMPLES = 200  # then averaged over this many (the centre of a limit cycle)


@dataclass(frozen=True)
class LoopEigenvalues:
    """Eigenvalues of the sampled closed loop, largest modulus first.

    Attributes
    ----------
    eigenvalues : np.ndarray
        Complex eigenvalues of ∂(x, xc)_{k+1}/∂(x, xc)_k.
    sample_time : float
        Ts, s.
    state : np.ndarray
        Plant state x* the loop was linearised at (``model.STATES`` order).
    controller_state : np.ndarray
        Controller state xc* there (``controller.state_names`` order).
    residual : float
        Largest scaled entry of F(z*) − z* (0 up to round-off at a fixed point; for
        ``equilibrium="given"`` it says how far the given point is from one).
    couples_to_plant : np.ndarray
        Per eigenvalue (same order): True if the mode is both excited by a disturbance
        of the plant state and visible in it (the plant part of its left and of its
        right eigenvector is not zero). False for modes of the controller alone, such
        as the tracking differentiator of the reference (driven only by x_d) or an
        integrator whose gain is zero: those are not modes the loop can damp.
    """

    eigenvalues: np.ndarray
    sample_time: float
    state: np.ndarray
    controller_state: np.ndarray
    residual: float
    couples_to_plant: np.ndarray | None = None

    @property
    def loop_eigenvalues(self) -> np.ndarray:
        """The eigenvalues of the modes that couple to the plant, largest modulus first."""
        if self.couples_to_plant is None:
            return self.eigenvalues
        return self.eigenvalues[self.couples_to_plant]

    @property
    def slowest_loop_mode(self) -> complex:
        """ln(λ)/Ts (1/s) of the loop mode of largest |λ| (modes coupled to the plant)."""
        lam = self.loop_eigenvalues[0]
        return complex(np.log(complex(lam)) / self.sample_time)

    @property
    def slowest_decay_rate(self) -> float:
        """−Re of :attr:`slowest_loop_mode`, 1/s: how fast the slowest loop mode decays
        (negative: it grows)."""
        return -self.slowest_loop_mode.real

    @property
    def spectral_radius(self) -> float:
        """max |λ|; below 1 means locally stable."""
        return float(np.abs(self.eigenvalues[0]))

    @property
    def growth_rate(self) -> float:
        """ln(max |λ|)/Ts, 1/s (positive: the worst mode grows)."""
        return float(np.log(self.spectral_radius) / self.sample_time)

    @property
    def worst_frequency(self) -> float:
        """|arg λ|/Ts of the worst mode, rad/s."""
        return float(abs(np.angle(self.eigenvalues[0])) / self.sample_time)

    @property
    def continuous_eigenvalues(self) -> np.ndarray:
        """ln(λ)/Ts, 1/s: the eigenvalues as continuous-time rates, same order."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.log(self.eigenvalues.astype(complex)) / self.sample_time


_LOOP_FUNCTIONS: dict[tuple[int, float, int], tuple[ca.Function, ca.Function, ca.Function]] = {}
"""Built loop Functions by (id of the controller's ``step``, Ts, substeps); each entry
holds that ``step`` too, so an id is not reused while its entry lives."""
LOOP_CACHE_SIZE = 16  # controllers whose loop Functions are kept (oldest dropped first)


def _loop_functions(controller: DiscreteController, substeps: int
                    ) -> tuple[ca.Function, ca.Function]:
    """``(z, p, r, f_L, pc) -> z_next`` and ``-> (z_next, dz_next/dz)`` of the sampled
    loop, built (and differentiated) once per controller structure and substeps: the
    rig vector p, the reference r, the load f_L (N) and the controller's parameters pc
    are inputs, so a new operating point, rig or gain costs no new graph."""
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ValueError(f"substeps = {substeps!r} must be a positive integer")
    key = (id(controller.step), float(controller.sample_time), substeps)
    entry = _LOOP_FUNCTIONS.get(key)
    if entry is not None and entry[0] is controller.step:
        return entry[1], entry[2]
    measure = plant().measure
    x = ca.SX.sym("x", len(STATES))
    step = controller.step
    xc = ca.SX.sym("xc", step.size1_in(0))
    r = ca.SX.sym("r", step.size1_in(2))
    pc = ca.SX.sym("pc", step.size1_in(3))
    p = ca.SX.sym("p", len(plant().parameter_names))
    load = ca.SX.sym("f_L")
    u, xc_next, _diag = step(xc, measure(x), r, pc)
    xk = rk4_step(x, ca.vertcat(u, load, 0, 0, 0), p, controller.sample_time, substeps)
    z = ca.vertcat(x, xc)
    z_next = ca.vertcat(xk, xc_next)
    names = ["z", "p", "r", "f_L", "pc"]
    value = ca.Function("sampled_loop_value", [z, p, r, load, pc], [z_next], names,
                        ["z_next"])
    full = ca.Function("sampled_loop_general", [z, p, r, load, pc],
                       [z_next, ca.jacobian(z_next, z)], names, ["z_next", "jacobian"])
    while len(_LOOP_FUNCTIONS) >= LOOP_CACHE_SIZE:
        _LOOP_FUNCTIONS.pop(next(iter(_LOOP_FUNCTIONS)))
    _LOOP_FUNCTIONS[key] = (controller.step, value, full)
    return value, full


def _bound(general: ca.Function, controller: DiscreteController, rig: RigParameters,
           reference: tuple[float, float], load_force: float, name: str) -> ca.Function:
    """``z -> outputs of general(z, p, r, f_L, pc)`` at this rig, reference, load and
    the controller's parameters."""
    z = ca.MX.sym("z", general.size1_in(0))
    out = general(z, ca.DM(rig.to_vector()), ca.DM(reference), float(load_force),
                  ca.DM(controller.parameters))
    out = list(out) if isinstance(out, (list, tuple)) else [out]
    return ca.Function(name, [z], out, ["z"], general.name_out())


def sampled_loop_map(
    controller: DiscreteController, rig: RigParameters, reference: tuple[float, float],
    load_force: float, substeps: int = 10,
) -> ca.Function:
    """``F(z) -> (z_next, dz_next/dz)`` of the sampled loop, z = (x, xc).

    The symbolic loop and its Jacobian are built once per controller and ``substeps``
    (rig, reference, load and gains are inputs of that Function) and kept; this binds
    them to the given values.

    Parameters
    ----------
    controller : DiscreteController
        The controller (its numeric ``parameters`` are used).
    rig : RigParameters
        Parameters of the simulated plant.
    reference : tuple of float
        The constant reference (x_d, p2_set), (m, Pa).
    load_force : float
        The constant load f_L, N.
    substeps : int
        RK4 substeps of the plant per sample (default 10).

    Returns
    -------
    casadi.Function
        ``z -> (z_next, jacobian)``: z the plant state (``model.STATES`` order, SI units)
        then the controller state, and the exact Jacobian ∂z_next/∂z.

    Raises
    ------
    ValueError
        If ``substeps`` is not a positive integer.
    """
    _value, full = _loop_functions(controller, substeps)
    return _bound(full, controller, rig, reference, load_force, "sampled_loop")


def closed_loop_fixed_point(
    loop: ca.Function, start: np.ndarray, scale: np.ndarray,
) -> tuple[np.ndarray, float]:
    """Newton's method on F(z) − z from ``start``; returns (z*, scaled residual).

    Steps solve (J − I)·δ = −(F(z) − z) in scaled coordinates (least squares where
    J − I is singular) and are halved until the scaled residual ‖(F(z) − z)/scale‖
    falls.

    Parameters
    ----------
    loop : casadi.Function
        ``z -> (z_next, jacobian)``, as :func:`sampled_loop_map` makes.
    start : np.ndarray
        The first iterate z, SI units.
    scale : np.ndarray
        The typical magnitude of each entry of z, in its unit (e.g. 1e7 for a pressure in
        Pa, 0.1 for a position in m).

    Returns
    -------
    (z, residual) : tuple of (np.ndarray, float)
        The last iterate (SI units) and its largest scaled entry of F(z) − z,
        dimensionless (at most ``FIXED_POINT_TOLERANCE`` when converged).
    """
    def residual(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        z_next, jac = loop(z)
        return np.array(z_next).ravel() - z, np.array(jac)

    z = np.array(start, dtype=float)
    r, jac = residual(z)
    merit = float(np.linalg.norm(r / scale))
    eye = np.eye(z.size)
    for _ in range(NEWTON_ITERATIONS):
        if np.max(np.abs(r / scale)) <= FIXED_POINT_TOLERANCE:
            break
        # In scaled coordinates (pressures and positions differ by 1e8). J − I is
        # singular where a controller state does not act on the loop (an integral whose
        # gain is zero has the eigenvalue 1 exactly): then the least-squares step, which
        # leaves such a state where it is.
        scaled = (jac - eye) * scale[None, :] / scale[:, None]
        try:
            step = np.linalg.solve(scaled, -r / scale) * scale
            if not np.all(np.isfinite(step)):
                raise np.linalg.LinAlgError("non-finite step")
        except np.linalg.LinAlgError:
            step = np.linalg.lstsq(scaled, -r / scale, rcond=1e-12)[0] * scale
        t = 1.0
        while t > 1e-4:
            trial = z + t * step
            r_t, jac_t = residual(trial)
            merit_t = float(np.linalg.norm(r_t / scale))
            if np.isfinite(merit_t) and merit_t < merit:
                z, r, jac, merit = trial, r_t, jac_t, merit_t
                break
            t /= 2
        else:
            break
    norm = float(np.max(np.abs(r / scale)))
    return z, norm


UNIT_SCALES = {"m": 0.1, "m/s": 0.1, "m/s^2": 100.0, "m/s/s": 100.0, "Pa": 1e7,
               "Pa/s": 1e9, "1": 1.0, "1/s": 100.0}
"""Typical magnitude of a controller state by its unit, for scaled residuals (the plant's
own states use the simulator's scales)."""


def _scales(point: OperatingPoint, xc0: np.ndarray, units: tuple[str, ...] = ()) -> np.ndarray:
    """Typical magnitudes of z for scaled residuals: plant states, then xc (by unit
    where known, else by the start value)."""
    x_scale = [0.1, 0.1, 1e7, 1e7, 1.0, 100.0, 1.0, 100.0][:len(point.state)]
    fallback = np.maximum(np.abs(xc0), 1.0)
    xc_scale = [max(UNIT_SCALES.get(u, 0.0), f) if u in UNIT_SCALES else f
                for u, f in zip(units or ("",) * len(xc0), fallback)]
    return np.concatenate([x_scale, xc_scale])


def sampled_loop_eigenvalues(
    controller: DiscreteController, point: OperatingPoint, rig: RigParameters,
    reference: tuple[float, float], load_force: float, substeps: int = 10,
    equilibrium: str = "closed_loop",
) -> LoopEigenvalues:
    """Eigenvalues of the sampled loop at its fixed point near ``point``.

    Parameters
    ----------
    controller : DiscreteController
        Any controller of the toolkit (its ``parameters`` are used).
    point : OperatingPoint
        Plant state the search starts from (the controller state starts at ``init``).
    rig : RigParameters
        Parameters of the simulated plant.
    reference : (x_d, p2_set)
        Constant reference, (m, Pa).
    load_force : float
        f_L, N.
    substeps : int
        RK4 substeps of the plant per sample.
    equilibrium : {"closed_loop", "given"}
        Linearise at the loop's fixed point (default) or at the start point as given.

    Returns
    -------
    LoopEigenvalues
        The eigenvalues of the loop's Jacobian at the fixed point (largest modulus first),
        the fixed point (x*, xc*), its scaled residual and which modes couple to the plant.

    Raises
    ------
    ValueError
        For bad ``substeps`` or ``equilibrium``, or if no fixed point is found (the
        residual is named).
    """
    if equilibrium not in EQUILIBRIA:
        raise ValueError(f"'equilibrium' = {equilibrium!r} must be one of {EQUILIBRIA}")
    loop = sampled_loop_map(controller, rig, reference, load_force, substeps)
    # The settling run needs no Jacobian: the value-only map (same z_next, bit for bit).
    advance = _bound(_loop_functions(controller, substeps)[0], controller, rig,
                     reference, load_force, "sampled_loop_value")
    measure = plant().measure
    x0 = np.asarray(point.state, dtype=float)
    xc0 = np.array(controller.init(measure(x0), ca.DM(reference),
                                   ca.DM(controller.parameters))).ravel()
    start = np.concatenate([x0, xc0])
    scale = _scales(point, xc0, getattr(controller, 'state_units', ()))
    if equilibrium == "closed_loop":
        z, residual = closed_loop_fixed_point(loop, start, scale)
        if not residual <= FIXED_POINT_TOLERANCE:
            # Newton from the start can stall on a non-smooth term (a spool on its
            # travel stop); the loop itself, run for SETTLE_SAMPLES, ends near its
            # fixed point if it is stable or slowly unstable. Polish from there.
            # A loop that is locally unstable but bounded (a limit cycle) circles its
            # fixed point: the mean over MEAN_SAMPLES more samples is a start near it.
            settled = start
            for _ in range(SETTLE_SAMPLES):
                settled = np.array(advance(settled)).ravel()
            total, running = np.zeros_like(settled), settled
            for _ in range(MEAN_SAMPLES):
                running = np.array(advance(running)).ravel()
                total += running
            for guess in (settled, total / MEAN_SAMPLES):
                if residual <= FIXED_POINT_TOLERANCE or not np.all(np.isfinite(guess)):
                    continue
                z_s, residual_s = closed_loop_fixed_point(loop, guess, scale)
                if residual_s < residual:
                    z, residual = z_s, residual_s
        if not residual <= ACCEPTED_RESIDUAL:
            raise ValueError(
                f"no fixed point of the sampled loop of {controller.name!r} found near "
                f"x_L = {x0[0]!r} m, f_L = {load_force!r} N: scaled residual {residual:.3g}"
            )
    else:
        z = start
        z_next, _ = loop(z)
        residual = float(np.max(np.abs((np.array(z_next).ravel() - z) / scale)))
    matrix = np.array(loop(z)[1])
    n_x = x0.size
    eig, coupled = _eigenvalues_coupled_to_plant(matrix, n_x)
    order = np.argsort(-np.abs(eig))
    return LoopEigenvalues(eig[order], controller.sample_time, z[:n_x].copy(),
                           z[n_x:].copy(), residual, coupled[order])


COUPLING_TOLERANCE = 1e-8
"""A mode couples to the plant if the plant part of its unit left and right eigenvectors
is larger than this (the controller-only modes measure ~1e-13)."""


def _eigenvalues_coupled_to_plant(matrix: np.ndarray, n_plant: int
                                  ) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues of the loop Jacobian and, per eigenvalue, whether it couples to the
    first ``n_plant`` (plant) states both ways."""
    eig, left, right = scipy.linalg.eig(matrix, left=True, right=True)
    left = left / np.linalg.norm(left, axis=0)
    right = right / np.linalg.norm(right, axis=0)
    excited = np.linalg.norm(left[:n_plant], axis=0) > COUPLING_TOLERANCE
    visible = np.linalg.norm(right[:n_plant], axis=0) > COUPLING_TOLERANCE
    return eig, excited & visible
