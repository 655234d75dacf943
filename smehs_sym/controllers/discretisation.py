"""The structural choices of a discrete controller: :class:`Discretisation`.

Ts and the choices fixed when a controller is built (TD scaling, substeps and
acceleration, NDO method, velocity estimator, metering directions, treatment of the
disturbance rates, spool model, pressure-sensor lag), validated at construction, with
the tuples of the allowed values. Part of the controllers' front end
(:mod:`smehs_sym.controllers.frontend`, which re-exports these names).
"""

from __future__ import annotations

from dataclasses import dataclass

from smehs_sym.controllers.builder import validate_sample_time
from smehs_sym.controllers.ndo import NDO_METHODS
from smehs_sym.controllers.nominal import SPOOL_MODELS
from smehs_sym.controllers.sensor_lag import validate_sensor_lag
from smehs_sym.controllers.td import TD_SCALINGS

VELOCITY_ESTIMATORS = ("ndo", "eso", "td")
DIRECTIONS = ("extend", "both")
DISTURBANCE_RATES = ("held", "observed")
TD_ACCELERATIONS = ("state", "step")


@dataclass(frozen=True)
class Discretisation:
    """Structural (not tunable at run time) choices of a discrete controller.

    Attributes
    ----------
    sample_time : float
        Ts, s (default 1 ms).
    td_scaling : str
        ``"r2"`` (default, ẋ2 = −r²·fal − r·x2) or ``"r"`` (as printed in eq. 29).
    td_substeps : int
        Semi-implicit Euler substeps per sample of every TD (default 1).
    ndo_method : str
        ``"exact"`` (default) or ``"euler"`` discretisation of the observers.
    spool_model_substeps : int
        RK4 substeps per sample of the controller's spool models.
    velocity_estimator : str
        ``"ndo"`` (default): v̂ from an observer of (x_L, ẋ_L) driven by the nominal
        acceleration plus the velocity-channel NDO's θ̂_i2 (:func:`rod_motion_ndo`);
        ``"eso"``: an extended-state observer of (x_L, ẋ_L, d) on the measured position
        and pressures, with the NDO run on its v̂ (the previous default,
        :func:`rod_motion_observer`); ``"td"``: tracking differentiators on x_L and v̂
        (the first design). The last two are kept for comparison and for the paper's
        literal structure.
    directions : str
        ``"extend"`` (default, the paper's picture: valve 1 meters in and controls the
        position, valve 2 holds p2) or ``"both"``: the roles follow the demanded
        direction of motion (retracting, valve 2 meters into the rod side and controls
        the position, valve 1 holds p1), see :func:`metering_roles`.
    disturbance_rates : str
        How the exact derivatives of the virtual controls treat the NDO estimates:
        ``"held"`` (default, the paper's NDO: θ̂' = 0 between samples) or ``"observed"``
        (each observer's own rate estimate θ̂' of :func:`estimate_rate` is fed forward;
        see :mod:`smehs_sym.controllers.design_response` for what that changes).
    spool_model : str
        ``"rk4"``: the spool models integrated by ``spool_model_substeps`` RK4
        substeps; ``"exact"`` (default): one exact discrete-time step of their linear part,
        the travel stop a hard limit (:func:`~smehs_sym.controllers.nominal.spool_model_exact_step`;
        ``spool_model_substeps`` is then not used).
    td_acceleration : str
        ẍ_d of the reference TD: ``"step"`` (default) is the TD's own acceleration over
        the sample, (x2_next − x2)/Ts: no second fal (with one substep, the acceleration
        at the start of the sample); ``"state"`` is ẋ2 of the continuous TD at the state
        after the sample, −R·fal(x1 − v) − r·x2: one more fal, its power.
    pressure_sensor_lag : float
        τ of the pressure transducers' first-order lag, s, from their data sheet (default
        0: the readings are taken as the pressures, the controller as before, bit for
        bit). With τ > 0 the position controllers undo the lag with their own model
        (:mod:`smehs_sym.controllers.sensor_lag`) before anything reads p1, p2.
    """

    sample_time: float = 1e-3
    td_scaling: str = "r2"
    td_substeps: int = 1
    ndo_method: str = "exact"
    spool_model_substeps: int = 4
    velocity_estimator: str = "ndo"
    directions: str = "extend"
    disturbance_rates: str = "held"
    spool_model: str = "exact"
    pressure_sensor_lag: float = 0.0
    td_acceleration: str = "step"

    def __post_init__(self) -> None:
        object.__setattr__(self, "sample_time", validate_sample_time(self.sample_time))
        object.__setattr__(self, "pressure_sensor_lag", validate_sensor_lag(
            self.pressure_sensor_lag, self.sample_time))
        for name, choices, note in (
                ("td_scaling", TD_SCALINGS, ""), ("ndo_method", NDO_METHODS, ""),
                ("directions", DIRECTIONS, ""),
                ("disturbance_rates", DISTURBANCE_RATES, " (held: the paper's NDO, θ̂' = 0)"),
                ("spool_model", SPOOL_MODELS, ""), ("td_acceleration", TD_ACCELERATIONS, ""),
                ("velocity_estimator", VELOCITY_ESTIMATORS, "")):
            value = getattr(self, name)
            if value not in choices:
                raise ValueError(f"{name!r} = {value!r} must be one of {choices}{note}")
        for name in ("td_substeps", "spool_model_substeps"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name!r} = {value!r} must be a positive integer")
