"""Local stability of a sampled closed loop: plant held over Ts + controller step.

The closed loop maps (x_k, xc_k) to (x_{k+1}, xc_{k+1}): the controller's ``step`` at
the measurement of x_k, then the plant integrated over Ts with the commands held (RK4
substeps on ``plant().ode``). Its Jacobian, by ``casadi.jacobian`` of that composition,
has eigenvalues inside the unit circle iff the sampled loop is locally stable there.
This is the check used to choose k4, k5 and to report what the paper's gains do.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from smehs_sym.controllers.base import DiscreteController
from smehs_sym.model import plant
from smehs_sym.operating_point import OperatingPoint
from smehs_sym.params import RigParameters


@dataclass(frozen=True)
class LoopEigenvalues:
    """Eigenvalues of the sampled closed loop, largest modulus first.

    Attributes
    ----------
    eigenvalues : np.ndarray
        Complex eigenvalues of ∂(x, xc)_{k+1}/∂(x, xc)_k.
    sample_time : float
        Ts, s.
    """

    eigenvalues: np.ndarray
    sample_time: float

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


def sampled_loop_eigenvalues(
    controller: DiscreteController, point: OperatingPoint, rig: RigParameters,
    reference: tuple[float, float], load_force: float, substeps: int = 10,
) -> LoopEigenvalues:
    """Eigenvalues of the sampled loop at ``point`` with the controller started there.

    Parameters
    ----------
    controller : DiscreteController
        Any controller of the toolkit (its ``parameters`` are used).
    point : OperatingPoint
        Plant state to linearise at (the controller state is ``init`` there).
    rig : RigParameters
        Parameters of the simulated plant.
    reference : (x_d, p2_set)
        Constant reference, (m, Pa).
    load_force : float
        f_L, N.
    substeps : int
        RK4 substeps of the plant per sample.
    """
    if substeps < 1:
        raise ValueError(f"'substeps' = {substeps!r} must be a positive integer")
    ode, measure = plant().ode, plant().measure
    ts = controller.sample_time
    x = ca.SX.sym("x", len(point.state))
    xc = ca.SX.sym("xc", len(controller.state_names))
    pc = ca.DM(controller.parameters)
    p = ca.DM(rig.to_vector())
    u, xc_next, _diag = controller.step(xc, measure(x), ca.DM(reference), pc)
    inputs = ca.vertcat(u, load_force, 0, 0, 0)
    h, xk = ts / substeps, x
    for _ in range(substeps):
        k1 = ode(xk, inputs, p)
        k2 = ode(xk + h / 2 * k1, inputs, p)
        k3 = ode(xk + h / 2 * k2, inputs, p)
        k4 = ode(xk + h * k3, inputs, p)
        xk = xk + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    z = ca.vertcat(x, xc)
    jac = ca.Function("loop_jacobian", [z], [ca.jacobian(ca.vertcat(xk, xc_next), z)])
    x0 = np.asarray(point.state, dtype=float)
    xc0 = np.array(controller.init(measure(x0), ca.DM(reference), pc)).ravel()
    matrix = np.array(jac(np.concatenate([x0, xc0])))
    eig = np.linalg.eigvals(matrix)
    return LoopEigenvalues(eig[np.argsort(-np.abs(eig))], ts)
