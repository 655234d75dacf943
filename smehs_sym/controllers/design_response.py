"""What the BSTDNDO gains promise for a load change: the design's linear error dynamics.

The "exact" BSTDNDO law (:mod:`smehs_sym.controllers.bstdndo`) is a backstepping design;
with ideal measurements, a static valve and the NDO as the only imperfect element, its
closed loop is linear in the errors. This module builds that linear system from the
controller's own gains and nominal model and computes its response to a change of the
load force, the number the design *promises* beside what the sampled loop delivers.

**Derivation** (from the code's control law, extending roles). Plant channel
v̇ = f2(x) + θ, θ = θ_i2 the acceleration not in the nominal model (the load:
∂v̇/∂f_L = −1/m), ṗ1 = f3(x, x_v1) + θ_i3. The law (eqs. 30–37)::

    e1 = x_L − x_d,   α1 = −k1·e1 + ẋ_d,   α̇1 = −k1·(v − ẋ_d) + ẍ_d
    e2 = v − α1,      c1·(α2 − p1) + f2 + θ̂ = −k2·e2 − w12·e1 + α̇1
    e3 = p1 − α2,     f3(α3) + θ̂_i3 = −k3·e3 − w23·c1·e2 + α̇2,comp

with c1 = ∂f2/∂p1 = A1/m. f2 is linear in p1, so f2(p1) = f2(α2) + c1·e3, and

    ė1 = −k1·e1 + e2
    ė2 = v̇ − α̇1 = −w12·e1 − k2·e2 + c1·e3 + θ̃,          θ̃ = θ − θ̂

α̇1 depends on (x_L, v, x_d, ẋ_d, ẍ_d) only, so the controller computes it exactly.
α̇2 is taken along the controller's model (:mod:`.derivatives`), where v̇ = f2 + θ̂ and
the disturbance rate is θ̂' = 0 ("held", the paper's NDO) or the observer's own rate
estimate ("observed"). α2 depends on v with ∂α2/∂v = −(k1 + k2 + ∂f2/∂v)/c1 and on θ̂
with ∂α2/∂θ̂ = −1/c1, so the computed α̇2 misses the true one by::

    α̇2,comp − α̇2,true = (k1 + k2 + ∂f2/∂v)·θ̃/c1 + (θ̂'_true − θ̂'_used)/c1

With the valve static (ṗ1 = f3(α3) + θ_i3, the lead term cancelling its lag) and the
p1 channel exact (θ̃_i3 = 0), and writing z3 = c1·e3 (the design's third error in
acceleration units)::

    ż3 = −w23·c1²·e2 − k3·z3 + F·θ̃
    F  = k1 + k2 + ∂f2/∂v + η_i2      ("held":  θ̂'_used = 0, θ̂'_true = η_i2·θ̃)
    F  = k1 + k2 + ∂f2/∂v             ("observed": θ̂'_used = θ̂'_true)

∂f2/∂v = −b/m without Coulomb friction. The NDO (eq. 26, dθ̂/dt = η_i2·(θ − θ̂)) closes
the system::

    θ̃' = −η_i2·θ̃ + θ'

driven by the disturbance rate θ' = −(df_L/dt)/m. A load change Δf_L released over
``release_time`` T_r is θ' = −Δf_L/(m·T_r) on [0, T_r]; T_r = 0 is a jump of θ̃ by
−Δf_L/m at t = 0. c1, ∂f2/∂v and ∂v̇/∂f_L are taken from the plant's symbolic model
(the controller's nominal rig) at rest, never re-typed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np
import scipy.linalg

from smehs_sym.controllers.base import DiscreteController
from smehs_sym.plant.model import INPUTS, STATES, plant
from smehs_sym.plant.params import RigParameters

if TYPE_CHECKING:
    import control

DISTURBANCE_RATES = ("held", "observed")
"""How α̇ treats the disturbance rate: held at zero (the paper's NDO) or the observer's
own rate estimate fed forward."""
DESIGN_GAINS = ("k1", "k2", "k3", "eta_i2", "coupling_12", "coupling_23")
"""The controller parameters the design's error dynamics depend on (with the rig)."""
ERROR_STATES = ("e1", "e2", "z3", "theta_error")
"""States of :func:`design_error_system`: e1 (m), e2 (m/s), z3 = c1·e3 (m/s²),
θ̃_i2 (m/s²)."""
SETTLING_FRACTION = 0.05
"""The design's settling time: |e1| within this fraction of its peak from then on."""
MAX_SAMPLES = 10_000_000
"""Most time points of one response (horizon / resolution), bounding the work."""


@dataclass(frozen=True)
class DesignResponse:
    """The design's position error after a load change (linear error dynamics).

    Attributes
    ----------
    time : np.ndarray
        Time after the load change starts, s.
    position_error : np.ndarray
        e1 = x_L − x_d, m, at ``time``.
    peak : float
        max |e1|, m.
    time_of_peak : float
        When |e1| peaks, s after the change.
    settling_time : float
        From when on |e1| stays within :data:`SETTLING_FRACTION` of ``peak``, s (inf if
        not within the horizon).
    gains : tuple[tuple[str, float], ...]
        The controller parameters used (:data:`DESIGN_GAINS`), with c1 (m²/kg),
        the velocity slope ∂v̇/∂v (1/s) and the forcing F of the z3 equation (1/s).
    disturbance_rates : str
        ``"held"`` or ``"observed"``.
    load_change : float
        Δf_L, N (negative: a drop of a load opposing extension).
    release_time : float
        T_r, s.
    """

    time: np.ndarray
    position_error: np.ndarray
    peak: float
    time_of_peak: float
    settling_time: float
    gains: tuple[tuple[str, float], ...]
    disturbance_rates: str
    load_change: float
    release_time: float

    def gain(self, name: str) -> float:
        """The value of ``name`` in :attr:`gains`.

        Parameters
        ----------
        name : str
            A name of :attr:`gains` (e.g. ``"k1"``, ``"forcing"``).

        Returns
        -------
        float
            Its value, in its unit.
        """
        return dict(self.gains)[name]


def _check_rates(disturbance_rates: str) -> None:
    if disturbance_rates not in DISTURBANCE_RATES:
        raise ValueError(f"'disturbance_rates' = {disturbance_rates!r} must be one of "
                         f"{DISTURBANCE_RATES}")


def model_slopes(rig: RigParameters) -> tuple[float, float, float]:
    """(c1, ∂v̇/∂v, ∂v̇/∂f_L) of the plant model with ``rig``, at rest at mid-stroke.

    Parameters
    ----------
    rig : RigParameters
        The controller's nominal rig.

    Returns
    -------
    tuple of float
        c1 = ∂v̇/∂p1 in m²/kg, ∂v̇/∂v in 1/s (−b/m without Coulomb friction) and
        ∂v̇/∂f_L in 1/kg (−1/m).
    """
    x = ca.SX.sym("x", len(STATES))
    u = ca.SX.sym("u", len(INPUTS))
    acceleration = plant().ode(x, u, rig.to_vector())[1]
    slopes = ca.Function("slopes", [x, u], [ca.jacobian(acceleration, x),
                                            ca.jacobian(acceleration, u)])
    x0 = np.zeros(len(STATES))
    x0[0] = rig.stroke / 2
    x0[2] = x0[3] = rig.supply_pressure / 2
    dx, du = (np.array(v).ravel() for v in slopes(x0, np.zeros(len(INPUTS))))
    return (float(dx[STATES.names.index("p1")]), float(dx[STATES.names.index("v_L")]),
            float(du[INPUTS.names.index("f_L")]))


def _design_values(values: Mapping[str, float]) -> tuple[dict[str, float], RigParameters]:
    missing = [n for n in DESIGN_GAINS + RigParameters.field_names() if n not in values]
    if missing:
        raise ValueError(f"design_error_system: no value for {missing} (pass a BSTDNDO "
                         "controller's parameters by name)")
    gains = {n: float(values[n]) for n in DESIGN_GAINS}
    for name, v in gains.items():
        if not math.isfinite(v) or v < 0 or (v == 0 and not name.startswith("coupling")):
            raise ValueError(f"{name!r} = {v!r} must be finite and positive")
    rig = RigParameters(**{n: float(values[n]) for n in RigParameters.field_names()})
    return gains, rig


def design_error_system(values: Mapping[str, float], disturbance_rates: str = "held"
                        ) -> control.StateSpace:
    """The linear error dynamics the BSTDNDO design promises (module docstring).

    Parameters
    ----------
    values : Mapping[str, float]
        The controller's parameters by name: :data:`DESIGN_GAINS` and the nominal rig
        (``RigParameters.field_names()``), e.g. ``dict(zip(c.parameter_names,
        c.parameters))``.
    disturbance_rates : {"held", "observed"}
        Whether the controller's α̇ holds the disturbance rate at zero or uses the
        observer's rate estimate.

    Returns
    -------
    control.StateSpace
        States :data:`ERROR_STATES` (e1 m, e2 m/s, z3 = c1·e3 m/s², θ̃_i2 m/s²), input
        the disturbance rate θ' (m/s³), outputs all four states.

    Raises
    ------
    ValueError
        For a missing or non-positive gain or an unknown ``disturbance_rates``.
    """
    import control  # python-control costs seconds to import; only this function needs it

    _check_rates(disturbance_rates)
    g, rig = _design_values(values)
    c1, dv, _dload = model_slopes(rig)
    forcing = g["k1"] + g["k2"] + dv + (g["eta_i2"] if disturbance_rates == "held" else 0.0)
    a = np.array([
        [-g["k1"], 1.0, 0.0, 0.0],
        [-g["coupling_12"], -g["k2"], 1.0, 1.0],
        [0.0, -g["coupling_23"] * c1**2, -g["k3"], forcing],
        [0.0, 0.0, 0.0, -g["eta_i2"]],
    ])
    b = np.array([[0.0], [0.0], [0.0], [1.0]])
    return control.ss(a, b, np.eye(4), np.zeros((4, 1)), states=list(ERROR_STATES),
                      inputs=["theta_rate"], outputs=list(ERROR_STATES))


def _check_positive(name: str, value: float, unit: str, allow_zero: bool = False) -> float:
    value = float(value)
    if not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        kind = "non-negative" if allow_zero else "positive"
        raise ValueError(f"{name!r} = {value!r} {unit} must be finite and {kind}")
    return value


def design_load_response(
    controller: DiscreteController, load_change: float, release_time: float = 0.0,
    horizon: float = 0.3, resolution: float = 1e-5, disturbance_rates: str = "held",
) -> DesignResponse:
    """The position error the design promises after a load change Δf_L.

    Parameters
    ----------
    controller : DiscreteController
        A BSTDNDO controller of the "exact" structure (its gains and nominal rig are read
        from its parameters).
    load_change : float
        Δf_L, N (the load opposes extension; −2e3 is a 2 kN drop).
    release_time : float
        T_r, s: the load changes linearly over T_r (0: a step).
    horizon : float
        Length of the response, s.
    resolution : float
        Time step of the returned trace, s (the response is exact at the points: the
        rate input is constant between them when T_r is a multiple of it).
    disturbance_rates : {"held", "observed"}
        As the controller was built with (see :func:`design_error_system`).

    Returns
    -------
    DesignResponse

    Raises
    ------
    ValueError
        Naming the argument: a controller without the backstepping gains or of the
        "paper" structure, a non-finite load change, a negative release time, a
        non-positive horizon or resolution, more than :data:`MAX_SAMPLES` points.
    """
    _check_rates(disturbance_rates)
    if not math.isfinite(float(load_change)):
        raise ValueError(f"'load_change' = {load_change!r} N must be finite")
    release_time = _check_positive("release_time", release_time, "s", allow_zero=True)
    horizon = _check_positive("horizon", horizon, "s")
    resolution = _check_positive("resolution", resolution, "s")
    if resolution > horizon:
        raise ValueError(f"'resolution' = {resolution!r} s must not exceed horizon = "
                         f"{horizon!r} s")
    n = int(round(horizon / resolution))
    if n > MAX_SAMPLES:
        raise ValueError(f"horizon / resolution = {n} points exceeds {MAX_SAMPLES}: use a "
                         "coarser 'resolution' (s) or a shorter 'horizon'")
    if "e4" in controller.diagnostic_names or "k1" not in controller.parameter_names:
        raise ValueError(f"'controller' {controller.name!r}: the design response needs a "
                         "BSTDNDO controller of the 'exact' structure")
    values = dict(zip(controller.parameter_names, controller.parameters))
    system = design_error_system(values, disturbance_rates)
    _g, rig = _design_values(values)
    c1, dv, dload = model_slopes(rig)
    jump = dload * float(load_change)  # Δθ, m/s²

    # Exact zero-order-hold propagation of the error states with the rate input.
    a, b = np.asarray(system.A), np.asarray(system.B)
    block = np.zeros((5, 5))
    block[:4, :4], block[:4, 4:] = a * resolution, b * resolution
    phi = scipy.linalg.expm(block)
    ad, bd = phi[:4, :4], phi[:4, 4]
    time = np.arange(n + 1) * resolution
    ramp_steps = int(round(release_time / resolution))
    state = np.zeros(4)
    if ramp_steps == 0:
        state[3] = jump
    rate = jump / (ramp_steps * resolution) if ramp_steps else 0.0
    trace = np.empty((n + 1, 4))
    trace[0] = state
    for k in range(n):
        state = ad @ state + bd * (rate if k < ramp_steps else 0.0)
        trace[k + 1] = state
    e1 = trace[:, 0]
    k_peak = int(np.argmax(np.abs(e1)))
    peak = float(abs(e1[k_peak]))
    outside = np.nonzero(np.abs(e1) > SETTLING_FRACTION * peak)[0]
    if peak == 0.0 or outside.size == 0:
        settling = 0.0
    elif outside[-1] == n:
        settling = math.inf
    else:
        settling = float(time[outside[-1] + 1])
    forcing = float(system.A[2, 3])
    gains = tuple((name, float(values[name])) for name in DESIGN_GAINS) + (
        ("c1", c1), ("velocity_slope", dv), ("forcing", forcing))
    return DesignResponse(time, e1, peak, float(time[k_peak]), settling, gains,
                          disturbance_rates, float(load_change), release_time)
