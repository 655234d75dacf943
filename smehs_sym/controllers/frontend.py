"""What every controller of the toolkit does before and after its control law.

The front end is split by purpose; this module holds the settings shared by all
controllers (:class:`FrontEndGains`) and re-exports the names of its parts, so
``from smehs_sym.controllers.frontend import ...`` keeps working:

* **Discretisation settings** (:class:`~smehs_sym.controllers.discretisation.Discretisation`,
  :mod:`~smehs_sym.controllers.discretisation`): Ts and the structural choices
  (TD scaling and substeps, NDO method, spool-model substeps), validated at
  construction.
* **Measurements and references** (:func:`~smehs_sym.controllers.measurements.read_inputs`,
  :mod:`~smehs_sym.controllers.measurements`): each sample of y = (x_L, p1,
  p2) and r = (x_d, p2_set) is checked; a NaN, ±Inf or implausible value is replaced by
  the last good value held in the controller state and raises the fault flag. The
  controller state is therefore never poisoned by a bad sample.
* **TDs and NDO channels** (:mod:`~smehs_sym.controllers.channels`): the state-carrying
  filters the estimators and control laws are built of.
* **Rod motion and disturbances** (:func:`~smehs_sym.controllers.rod_motion.rod_motion`,
  :mod:`~smehs_sym.controllers.rod_motion`): velocity v̂ and acceleration â
  of the rod and the disturbance estimates of the paper's three NDOs, eqs. (26)–(28),
  from the measured position and pressures only (nothing a rig cannot measure is
  read). By default (``velocity_estimator="ndo"``) v̂ comes from an observer of
  (x_L, ẋ_L) driven by the nominal acceleration plus the NDO's θ̂_i2, so the load enters
  the velocity estimate through one estimator only, at its own speed η_i2.
* **Metering roles** (:func:`~smehs_sym.controllers.roles.metering_roles`,
  :mod:`~smehs_sym.controllers.roles`): which valve meters in and which meters out.
* **Spool models** (:mod:`~smehs_sym.controllers.commands`): x_v1, ẋ_v1, x_v2, ẋ_v2 are
  not measured; :func:`~smehs_sym.controllers.commands.spool_models`
  carries the controller's own model of both servo valves, eqs. (17)–(18), driven by
  the controller's own (clipped) previous commands.
* **Commands** (:func:`~smehs_sym.controllers.commands.finish_commands`): non-finite
  values are replaced by the safe
  command, everything is clipped to [−1, 1]; after ``fault_limit`` consecutive faulty
  samples the controller falls back to u1 = 0 (meter-in valve closed: the rod is held
  hydraulically) and u2 held at its last value, until a good sample arrives.
"""

from __future__ import annotations

from dataclasses import dataclass

from smehs_sym.controllers.builder import (
    check_finite_fields,
    gain_entries,
    gain_field,
    require_positive,
)
from smehs_sym.controllers.channels import (  # noqa: F401  (re-exported)
    differentiate,
    differentiate_twice,
    estimate_rate,
    observe,
    zones,
)
from smehs_sym.controllers.commands import (  # noqa: F401  (re-exported)
    SpoolModels,
    finish_commands,
    resting_openings,
    spool_models,
)
from smehs_sym.controllers.discretisation import (  # noqa: F401  (re-exported)
    DIRECTIONS,
    DISTURBANCE_RATES,
    TD_ACCELERATIONS,
    VELOCITY_ESTIMATORS,
    Discretisation,
)
from smehs_sym.controllers.measurements import (  # noqa: F401  (re-exported)
    FAULT_COUNT_CAP,
    Inputs,
    read_inputs,
)
from smehs_sym.controllers.rod_motion import (  # noqa: F401  (re-exported)
    RodMotion,
    estimate_vector,
    observer_gains,
    rod_motion,
    rod_motion_ndo,
    rod_motion_observer,
)
from smehs_sym.controllers.roles import (  # noqa: F401  (re-exported)
    MeteringRoles,
    metering_roles,
)


@dataclass(frozen=True)
class FrontEndGains:
    """Settings of the measurement side shared by all controllers.

    The observer speeds are those of the paper's three NDOs (eqs. 26–28; the paper's
    values are η_i2 = 200, η_i3 = η_o1 = 100 1/s) and of the velocity observer. The
    defaults are faster: with the paper's η_i2 the estimate of a 50 kN load drop takes
    3/η_i2 = 15 ms, during which the position loop keeps feeding the cap side (see the
    ``docs/deviations.md`` and ``docs/controllers.md``). The linear zones δ of the TDs' fal
    (see ``td.py``) are per physical quantity, in its unit.
    """

    eta_i2: float = gain_field(
        500.0, "1/s", "NDO gain, velocity channel, eq. (26) (paper: 200)")
    eta_i3: float = gain_field(300.0, "1/s", "NDO gain, p1 channel, eq. (27) (paper: 100)")
    eta_o1: float = gain_field(300.0, "1/s", "NDO gain, p2 channel, eq. (28) (paper: 100)")
    measurement_td_speed: float = gain_field(
        300.0, "1/s",
        "TD speed r of the rod velocity/acceleration from x_L (velocity_estimator='td')",
    )
    eso_bandwidth: float = gain_field(
        100.0, "1/s",
        "triple pole of the extended-state observer (velocity_estimator='eso')",
    )
    role_switch_velocity: float = gain_field(
        5e-3, "m/s",
        "demanded speed at which the metering roles switch (directions='both'), hysteresis",
    )
    role_transfer_time: float = gain_field(
        0.05, "s",
        "the meter-out reference moves to the new set-point over this time after a switch",
    )
    zone_position: float = gain_field(1e-3, "m", "TD linear zone for positions")
    zone_velocity: float = gain_field(1e-2, "m/s", "TD linear zone for velocities")
    zone_pressure: float = gain_field(1e5, "Pa", "TD linear zone for pressures")
    zone_spool: float = gain_field(1e-2, "1", "TD linear zone for spool openings")
    zone_spool_rate: float = gain_field(1.0, "1/s", "TD linear zone for spool velocities")
    fault_limit: float = gain_field(
        10.0, "samples", "consecutive faulty samples before the safe fallback command"
    )
    stroke_margin: float = gain_field(
        1e-3, "m", "x_d is kept this far inside the stroke ends (the end stops)")

    def __post_init__(self) -> None:
        check_finite_fields(self)
        for name, _value, unit in gain_entries(self):
            require_positive(name, getattr(self, name), unit)
