"""Which controllers the C generator and the FMU export, built as the §5.3 experiment runs
them.

:func:`exported_controller` is the one place that turns a name of
:data:`CONTROLLER_CHOICES` into a :class:`~smehs_sym.controllers.base.DiscreteController`
for ``smehs-sym codegen --controller`` (C sources) and ``--fmu controller`` (FMU): every
choice regulates p2 with valve 2 and has active damping with the same ADS gain, the
configuration of the damping experiment (:func:`~smehs_sym.paper.scenarios.damping_scenario`)
whose recorded inputs the generated folder carries.
"""

from __future__ import annotations

from smehs_sym.codegen.spec import CodegenError
from smehs_sym.controllers.base import DiscreteController
from smehs_sym.controllers.cascade import cascade_controller
from smehs_sym.controllers.smc import smc_controller
from smehs_sym.paper.constants import default_ads_gain
from smehs_sym.paper.experiments import damping_controller
from smehs_sym.plant.params import PAPER_RIG, RigParameters

CONTROLLER_CHOICES: tuple[str, ...] = ("bstdndo", "smc", "cascade")
"""Controllers that can be exported; the first is the default (the one that ships)."""


def exported_controller(name: str = "bstdndo", nominal: RigParameters = PAPER_RIG,
                        ads_gain: float | None = None, sample_time: float = 1e-3,
                        **discretisation: int | str | float) -> DiscreteController:
    """The controller ``name`` as the damping experiment (§5.3) runs it.

    Parameters
    ----------
    name : {"bstdndo", "smc", "cascade"}
        ``"bstdndo"`` is :func:`~smehs_sym.paper.experiments.damping_controller` (the
        controller that ships); ``"smc"`` and ``"cascade"`` are
        :func:`~smehs_sym.controllers.smc.smc_controller` and
        :func:`~smehs_sym.controllers.cascade.cascade_controller` with the same valve-2
        regulation and ADS gain.
    nominal : RigParameters
        The controller's model of the rig.
    ads_gain : float, optional
        K_a, Pa·s²/m; default :func:`~smehs_sym.paper.constants.default_ads_gain`.
    sample_time : float
        Ts, s.
    **discretisation : int, str or float
        ``td_substeps``, ``spool_model_substeps``, ``spool_model`` (the controllers' defaults
        otherwise); for ``"bstdndo"`` also ``pressure_sensor_lag`` (s).

    Returns
    -------
    DiscreteController
        The controller, built and validated.

    Raises
    ------
    CodegenError
        For an unknown ``name``.
    ValueError
        From the controller's own validation (names the field, value and unit).
    """
    if name not in CONTROLLER_CHOICES:
        raise CodegenError(f"controller {name!r} is not one of {', '.join(CONTROLLER_CHOICES)}")
    if name == "bstdndo":
        return damping_controller(nominal, ads_gain, sample_time, **discretisation)
    gain = default_ads_gain(nominal) if ads_gain is None else float(ads_gain)
    factory = smc_controller if name == "smc" else cascade_controller
    return factory(nominal, sample_time=sample_time, meter_out="regulate", ads_gain=gain,
                   **discretisation)
