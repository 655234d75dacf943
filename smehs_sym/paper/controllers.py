"""The controllers the paper's experiments compare, by name, with what the tuner may move.

Each :class:`ControllerSpec` names a builder of the toolkit (the same contract for all:
``controllers.base``) and the gains its own design exposes to the tracking experiment
(§5.2, valve 2 fully open): the tuner gives every controller the same number of
evaluations over these (:mod:`smehs_sym.loop.tuning`).

* **bstdndo** — the paper's controller: k1–k3, the observer speeds η_i2, η_i3, η_o1
  (all three enter the default structure's derivatives) and the reference TD's r.
* **smc** — the paper's comparison: λ, K, φ of the sliding surface, the TD's r and the
  observer speeds its estimates use (η_i2 for â, η_o1 for ṗ2).
* **cascade** — the practitioner's baseline: the position gain, the velocity
  feed-forward and the TD's r (its integral gains start at 0, which a log-scale search
  cannot move, and its pressure gains do not act with valve 2 open).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from smehs_sym.controllers.base import DiscreteController
from smehs_sym.controllers.bstdndo import bstdndo_controller
from smehs_sym.controllers.cascade import cascade_controller
from smehs_sym.controllers.smc import smc_controller
from smehs_sym.plant.params import RigParameters


@dataclass(frozen=True)
class ControllerSpec:
    """A controller of the comparison.

    Attributes
    ----------
    name : str
        Identifier (``bstdndo``, ``smc``, ``cascade``).
    label : str
        How tables and figures name it.
    builder : callable
        ``builder(nominal, sample_time=..., meter_out=..., ads_gain=...)``.
    free_gains : tuple[str, ...]
        The tuner's freedoms in the tracking experiment.
    takes_sensor_lag : bool
        Whether the builder has the ``pressure_sensor_lag`` option (the transducers'
        data-sheet τ, undone in the controller); the others read the lagged pressures
        as they are.
    """

    name: str
    label: str
    builder: Callable[..., DiscreteController]
    free_gains: tuple[str, ...]
    takes_sensor_lag: bool = False

    def build(self, nominal: RigParameters, sample_time: float, meter_out: str,
              ads_gain: float = 0.0, pressure_sensor_lag: float = 0.0
              ) -> DiscreteController:
        """The controller on the nominal rig with valve 2 ``meter_out``.

        Parameters
        ----------
        nominal : RigParameters
            The rig the controller's model is designed on.
        sample_time : float
            Controller sample time Ts, s.
        meter_out : str
            What valve 2 does: ``"regulate"`` (hold p2) or ``"full_open"``.
        ads_gain : float
            ADS gain K_a, Pa·s²/m (0: no active damping).
        pressure_sensor_lag : float
            The pressure transducers' data-sheet τ, s, passed on if the controller takes
            it (:attr:`takes_sensor_lag`); 0: sensors taken as ideal.

        Returns
        -------
        DiscreteController
            The builder's controller with its default gains.
        """
        told = ({"pressure_sensor_lag": pressure_sensor_lag}
                if self.takes_sensor_lag and pressure_sensor_lag > 0.0 else {})
        return self.builder(nominal, sample_time=sample_time, meter_out=meter_out,
                            ads_gain=ads_gain, **told)


CONTROLLERS: dict[str, ControllerSpec] = {
    "bstdndo": ControllerSpec("bstdndo", "BSTDNDO", bstdndo_controller,
                              ("k1", "k2", "k3", "eta_i2", "eta_i3", "eta_o1", "td_speed"),
                              takes_sensor_lag=True),
    "smc": ControllerSpec("smc", "SMC", smc_controller,
                          ("smc_lambda", "smc_switching_gain", "smc_boundary_layer",
                           "td_speed", "eta_i2", "eta_o1")),
    "cascade": ControllerSpec("cascade", "cascade", cascade_controller,
                              ("position_gain", "velocity_feedforward", "td_speed")),
}
"""The controllers of the comparison, in the order tables list them."""


def controller_specs(names: tuple[str, ...] | list[str]) -> tuple[ControllerSpec, ...]:
    """The specs of ``names`` (each once, in the given order); raise ValueError for an
    unknown one, naming the known.

    Parameters
    ----------
    names : tuple or list of str
        Controller names, keys of :data:`CONTROLLERS`.

    Returns
    -------
    tuple of ControllerSpec
        The specs, duplicates dropped, in the given order.

    Raises
    ------
    ValueError
        If a name is unknown or no name is given.
    """
    out = []
    for name in names:
        if name not in CONTROLLERS:
            raise ValueError(f"unknown controller {name!r}; choose from "
                             f"{', '.join(CONTROLLERS)}")
        if name not in (s.name for s in out):
            out.append(CONTROLLERS[name])
    if not out:
        raise ValueError(f"no controller given; choose from {', '.join(CONTROLLERS)}")
    return tuple(out)
