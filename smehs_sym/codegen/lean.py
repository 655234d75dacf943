"""Leaner exports of the shipped controller, and what each does to the paper's experiments.

A variant is a discretisation of the BSTDNDO (:class:`LeanVariant`: the spool models'
scheme, the reference TD's substeps) and whether the rig is folded into the generated code
(:func:`smehs_sym.codegen.fold.fold_rig`). Folding does not change the numbers the
controller computes, the discretisation does: :func:`experiment_metrics` runs both
experiments of the paper (the tracking experiment with valve 2 fully open, the §5.3 load
drop with ADS) with a variant, for the table beside the default
(``analysis/lean_step.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from smehs_sym.codegen.fold import fold_rig
from smehs_sym.codegen.spec import CONTROLLER_ONLY_DOC
from smehs_sym.controllers.base import DiscreteController
from smehs_sym.docstrings import fill_from
from smehs_sym.loop.metrics import DEFAULT_SETTLING_BAND
from smehs_sym.plant.params import PAPER_RIG, RigParameters

OBSERVER_SPEEDS: tuple[str, ...] = ("eta_i2", "eta_i3", "eta_o1")
"""The disturbance observers' speeds η: folded in the default export, so that the exact
observers' poles e^(−η·Ts) are constants instead of three ``exp`` per step."""


SWITCHED_OFF: tuple[str, ...] = ("mo_valve_lead", "valve_lead")
"""Gains that switch a term of the step off at 0: the valve leads λ_v·(2ξ/ω)·α̇ of the
meter-out and meter-in commands, each an exact derivative along the model (the meter-out
one is off by default). The default export
folds an entry of these at 0, where the term is multiplied by an exact zero and drops out
(CasADi simplifies 0·x to 0); at any other value (``--set mo_valve_lead=0.5``) it stays
tunable in the struct, as with ``--no-fold-rig``."""


@fill_from({"controller_only": CONTROLLER_ONLY_DOC})
def switched_off(controller: DiscreteController) -> tuple[str, ...]:
    """The entries of :data:`SWITCHED_OFF` that ``controller`` has at exactly 0.

    {{controller_only}}
    tuple of str
        Their names (the terms they scale are off).
    """
    values = dict(zip(controller.parameter_names, controller.parameters))
    return tuple(n for n in SWITCHED_OFF if n in values and float(values[n]) == 0.0)


def fold_for_export(controller: DiscreteController) -> DiscreteController:
    """What ``smehs-sym codegen`` exports by default: ``controller`` with its rig model
    folded into the code (:func:`~smehs_sym.codegen.fold.fold_rig`; the controllers'
    model has no pressure-limit paths or end stops,
    :data:`smehs_sym.controllers.nominal.MODEL_WITHOUT_LIMITS`, so those entries are
    unused and drop out), the observer speeds folded in (:data:`OBSERVER_SPEEDS`) and
    the gains of terms that are off folded at 0 (:func:`switched_off`), each where the
    controller has them.

    Parameters
    ----------
    controller : DiscreteController
        The controller (SX Functions, e.g. from
        :func:`~smehs_sym.codegen.exported.exported_controller`).

    Returns
    -------
    DiscreteController
        The folded controller: ``pc`` holds the entries tuned on the target only.
    """
    return fold_rig(controller,
                    also=[*(n for n in OBSERVER_SPEEDS if n in controller.parameter_names),
                          *switched_off(controller)])


@dataclass(frozen=True)
class LeanVariant:
    """One export of the shipped controller.

    Attributes
    ----------
    name : str
        Short label.
    spool_model : str
        ``"rk4"`` or ``"exact"`` (:class:`~smehs_sym.controllers.frontend.Discretisation`).
    td_substeps : int
        Substeps of the reference TD per sample.
    folded : bool
        Rig parameters folded into the code as constants.
    ndo_method : str
        ``"exact"`` (its poles e^(−η·Ts) are computed from the gains every step, three
        exp, unless the observer speeds are folded) or ``"euler"`` (1 − η·Ts).
    td_acceleration : str
        ẍ_d of the reference TD: ``"state"`` (a second fal at the new state) or
        ``"step"`` (the TD's own step, the default).
    fold_observer_speeds : bool
        Folded: the observer speeds :data:`OBSERVER_SPEEDS` are folded too (their poles
        e^(−η·Ts) constants, not tunable on the target).
    fold_switched_off : bool
        Folded: the gains of terms that are off are folded at 0 too
        (:func:`switched_off`).
    """

    name: str
    spool_model: str = "rk4"
    td_substeps: int = 4
    folded: bool = False
    ndo_method: str = "exact"
    td_acceleration: str = "state"
    fold_observer_speeds: bool = False
    fold_switched_off: bool = False

    @property
    def discretisation(self) -> dict[str, int | str]:
        """Keyword arguments of the controller factories for this variant."""
        return {"spool_model": self.spool_model, "td_substeps": self.td_substeps,
                "ndo_method": self.ndo_method, "td_acceleration": self.td_acceleration}

    def controller(self, nominal: RigParameters = PAPER_RIG) -> DiscreteController:
        """The exported controller (BSTDNDO, p2 regulated, ADS) of this variant.

        Parameters
        ----------
        nominal : RigParameters
            The controller's model of the rig.

        Returns
        -------
        DiscreteController
            Folded when :attr:`folded`.
        """
        from smehs_sym.codegen.exported import exported_controller

        c = exported_controller("bstdndo", nominal, **self.discretisation)
        if self.folded:
            also = OBSERVER_SPEEDS if self.fold_observer_speeds else ()
            off = switched_off(c) if self.fold_switched_off else ()
            return fold_rig(c, also=(*also, *off))
        return c


PREVIOUS_DEFAULT = LeanVariant("previous default (RK4 spool, TD 4 substeps, exact NDO)")
"""The controllers' discretisation before the lean defaults (unfolded)."""

LEAN_DEFAULT = LeanVariant("default export (exact spool, TD 1 substep, TD step "
                           "acceleration), folded, observer speeds and the gains of terms "
                           "that are off folded", spool_model="exact",
                           td_substeps=1, folded=True, td_acceleration="step",
                           fold_observer_speeds=True, fold_switched_off=True)
"""What ``smehs-sym codegen`` exports by default: the controllers' default discretisation,
folded by :func:`fold_for_export`."""

UNFOLDED_DEFAULT = LeanVariant("the default unfolded (smehs-sym codegen --no-fold-rig)",
                               spool_model="exact", td_substeps=1, td_acceleration="step")
"""The default controller with the full parameter struct."""

LEAN_VARIANTS: tuple[LeanVariant, ...] = (
    PREVIOUS_DEFAULT,
    LeanVariant("folded", folded=True),
    LeanVariant("exact spool", spool_model="exact"),
    LeanVariant("exact spool, folded", spool_model="exact", folded=True),
    LeanVariant("exact spool, TD 1 substep, folded", spool_model="exact", td_substeps=1,
                folded=True),
    LeanVariant("exact spool, TD 1 substep, Euler NDO, folded",
                spool_model="exact", td_substeps=1, folded=True, ndo_method="euler"),
    LeanVariant("exact spool, TD 1 substep, TD step acceleration, folded",
                spool_model="exact", td_substeps=1, folded=True, td_acceleration="step"),
    LeanVariant("exact spool, TD 1 substep, TD step acceleration, Euler NDO, folded "
                "(observer speeds kept)", spool_model="exact", td_substeps=1, folded=True,
                ndo_method="euler", td_acceleration="step"),
    UNFOLDED_DEFAULT,
    LEAN_DEFAULT,
)
"""The variants ``analysis/lean_step.py`` compares; the last is the default export."""


@dataclass(frozen=True)
class ExperimentMetrics:
    """Both experiments' figures of one discretisation (NaN where a run was not good).

    Attributes
    ----------
    tracking_max_error, tracking_rms_error : float
        Tracking experiment: largest and RMS |x_d − x_L|, m.
    tracking_status, load_status : str
        ``"ok"``, ``"unstable"`` or ``"failed"``.
    overshoot : float
        §5.3 load drop with ADS: largest overshoot after the drop (the first swing), m.
    overshoot_ratio : float
        That over the plant-alone first swing (valves frozen), 1.
    oscillation_duration : float
        Time after the drop until the error stays within the settling band, s.
    u1_excursion : float
        How long u1 stayed beyond the overshoot level the way the rod overshoots, s.
    """

    tracking_max_error: float
    tracking_rms_error: float
    tracking_status: str
    overshoot: float
    overshoot_ratio: float
    oscillation_duration: float
    u1_excursion: float
    load_status: str


def experiment_metrics(variant: LeanVariant, rig: RigParameters = PAPER_RIG,
                       solver: str = "cvodes") -> ExperimentMetrics:
    """Run the tracking experiment and the §5.3 load drop with ``variant``'s discretisation.

    Parameters
    ----------
    variant : LeanVariant
        The discretisation (folding is irrelevant: it does not change the numbers).
    rig : RigParameters
        Simulated plant and the controller's model of it.
    solver : str
        Plant integrator (:func:`~smehs_sym.loop.simulate.simulate`).

    Returns
    -------
    ExperimentMetrics
        The figures of both runs.
    """
    from smehs_sym.controllers.bstdndo import bstdndo_controller
    from smehs_sym.paper.constants import default_ads_gain
    from smehs_sym.paper.experiments import load_step_outcome, tracking_outcome
    from smehs_sym.paper.scenarios import (
        DAMPING_LOAD_STEP_TIME,
        damping_scenario,
        tracking_scenario,
    )

    disc = variant.discretisation
    tracker = bstdndo_controller(rig, meter_out="full_open", **disc)
    damper = bstdndo_controller(rig, meter_out="regulate", ads_gain=default_ads_gain(rig),
                                **disc)
    tr = tracking_outcome(tracker, tracking_scenario(), rig, solver, False, keep=False)
    ld = load_step_outcome(damper, damping_scenario(), rig, solver, False,
                           DAMPING_LOAD_STEP_TIME, DEFAULT_SETTLING_BAND, keep=False)
    nan = math.nan
    return ExperimentMetrics(
        tracking_max_error=tr.metrics.max_abs_error if tr.metrics else nan,
        tracking_rms_error=tr.metrics.rms_error if tr.metrics else nan,
        tracking_status=tr.run.status,
        overshoot=ld.metrics.max_overshoot if ld.metrics else nan,
        overshoot_ratio=ld.overshoot_ratio,
        oscillation_duration=ld.metrics.oscillation_duration if ld.metrics else nan,
        u1_excursion=ld.u1_excursion.longest if ld.u1_excursion else nan,
        load_status=ld.run.status)
