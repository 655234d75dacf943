"""A controller with its rig model folded into the expressions as constants, for firmware.

The controllers carry their own copy of the rig parameters in ``pc`` (their model of the
plant), so that one Function serves every rig. On a target the rig does not change at
run time: a firmware engineer retunes gains, limits and set-points, not the piston area.
:func:`fold_rig` substitutes the numeric values of the rig entries (and of entries that
the Functions do not depend on) into the step and init expressions *before* C is
generated, so CasADi's SX arithmetic folds every operation on constants (the nominal
model's areas, volumes, valve coefficients, the spool models' step matrices) and common
subexpression elimination runs on what is left. The folded controller's ``pc`` holds only
the entries that remain tunable; the numbers it computes are those of the original
controller with ``pc`` at its values (the same operations, fewer of them: equal to
rounding, see ``tests/test_fold.py``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping

import casadi as ca
import numpy as np

from smehs_sym.codegen.spec import CONTROLLER_ONLY_DOC, CodegenError
from smehs_sym.controllers.base import DiscreteController
from smehs_sym.docstrings import fill_from
from smehs_sym.loop.folded import with_pc
from smehs_sym.plant.params import RigParameters


@fill_from({"controller_only": CONTROLLER_ONLY_DOC})
def rig_entries(controller: DiscreteController) -> tuple[str, ...]:
    """Entries of ``pc`` that are the controller's copy of a rig parameter.

    {{controller_only}}
    tuple of str
        Their names, in ``pc`` order.
    """
    rig = set(RigParameters.field_names())
    return tuple(n for n in controller.parameter_names if n in rig)


def _used_entries(controller: DiscreteController) -> frozenset[str]:
    from smehs_sym.codegen.generate import unused_parameters

    return frozenset(controller.parameter_names) - unused_parameters(controller)


def with_values(controller: DiscreteController, values: Mapping[str, float]
                ) -> DiscreteController:
    """``controller`` with entries of ``pc`` set by name, which its validator does not
    check (it sees the controller's own values for them): the model simplifications of
    :func:`fold_rig`'s ``values``, e.g. a conductance of 0 that the rig's own validation
    refuses.

    Parameters
    ----------
    controller : DiscreteController
        The controller.
    values : mapping of str to float
        Entry name -> value, in the entry's unit.

    Returns
    -------
    DiscreteController
        A copy with those entries of ``parameters`` replaced.

    Raises
    ------
    CodegenError
        For a name that is not an entry of ``pc``.
    """
    original = np.array(controller.parameters, dtype=float)
    pc = original.copy()
    for name, value in values.items():
        if name not in controller.parameter_names:
            raise CodegenError(f"{name!r} is not a parameter of the {controller.name} "
                               "controller")
        pc[controller.parameter_names.index(name)] = float(value)
    if not values:
        return controller
    changed = [controller.parameter_names.index(n) for n in values]
    validator = controller.validator

    def validate(vector: np.ndarray) -> None:
        if validator is not None:
            checked = np.array(vector, dtype=float).ravel()
            checked[changed] = original[changed]
            validator(checked)

    return dataclasses.replace(controller, parameters=pc, validator=validate)


def fold_rig(controller: DiscreteController, keep: Iterable[str] = (),
             drop_unused: bool = True, values: Mapping[str, float] | None = None,
             also: Iterable[str] = ()) -> DiscreteController:
    """``controller`` with its rig entries (and unused entries) of ``pc`` as constants.

    Parameters
    ----------
    controller : DiscreteController
        A controller whose Functions are SX Functions (every controller of the toolkit).
    keep : iterable of str
        Rig entries to keep tunable at run time (e.g. ``"supply_pressure"``); every other
        rig entry is folded at its value in ``controller.parameters``.
    drop_unused : bool
        Also fold the entries neither Function depends on (gains of another structure):
        setting them would change nothing, so the firmware struct does not carry them.
    values : mapping of str to float, optional
        Rig entries folded at another value than the controller's (a simplification of
        the controller's model, e.g. a rig entry at 0);
        the validator still checks the controller's own values for them.
    also : iterable of str
        Entries that are not rig entries to fold as well, at their values (e.g. the
        observer speeds, whose poles e^(−η·Ts) then become constants).

    Returns
    -------
    DiscreteController
        Same name, states, references, diagnostics and sample time; ``pc`` is the kept
        entries in their original order, with their units and meanings; its validator
        checks the full vector (kept entries set, folded ones at their values).

    Raises
    ------
    CodegenError
        For a name in ``keep`` that is not a rig entry of ``pc``, or a controller whose
        Functions are not SX Functions.
    """
    keep = tuple(keep)
    also = tuple(also)
    values = dict(values or {})
    rig = rig_entries(controller)
    unknown = [k for k in (*keep, *values) if k not in rig or k in keep and k in values]
    strangers = [a for a in also if a not in controller.parameter_names]
    if strangers:
        raise CodegenError(f"fold_rig: {strangers} are not parameters of the "
                           f"{controller.name} controller")
    if unknown:
        raise CodegenError(f"fold_rig: {unknown} are not rig entries of the "
                           f"{controller.name} controller's pc, or are kept and given values "
                           "(rig entries: "
                           f"{', '.join(rig[:4])}, ...)")
    step, init = controller.step, controller.init
    if not (step.is_a("SXFunction") and init.is_a("SXFunction")):
        raise CodegenError("fold_rig needs SX Functions (the toolkit's controllers are)")
    used = _used_entries(controller) if drop_unused else frozenset(controller.parameter_names)
    folded = (frozenset(rig) - frozenset(keep) | (frozenset(controller.parameter_names) - used)
              | frozenset(also))
    names = controller.parameter_names
    numeric = with_values(controller, values).parameters
    kept = tuple(k for k, n in enumerate(names) if n not in folded)
    symbols = {k: ca.SX.sym(names[k]) for k in kept}
    pc_full = ca.vertcat(*[symbols[k] if k in symbols else ca.SX(float(v))
                           for k, v in enumerate(numeric)])
    pc = ca.vertcat(*[symbols[k] for k in kept]) if kept else ca.SX(0, 1)
    new_step = with_pc(step, pc_full, pc)
    unguarded = controller.unguarded_step
    new_unguarded = None if unguarded is None else with_pc(unguarded, pc_full, pc)
    new_init = with_pc(init, pc_full, pc)
    full = np.array(controller.parameters, dtype=float)
    validator = controller.validator

    def validate(values: np.ndarray) -> None:
        if validator is not None:
            vector = full.copy()
            vector[list(kept)] = np.asarray(values, dtype=float).ravel()
            validator(vector)

    def pick(entries: tuple[str, ...]) -> tuple[str, ...]:
        return tuple(entries[k] for k in kept) if entries else ()

    return dataclasses.replace(
        controller, step=new_step, unguarded_step=new_unguarded, init=new_init,
        parameters=full[list(kept)], parameter_names=pick(names), validator=validate,
        parameter_units=pick(controller.parameter_units),
        parameter_docs=pick(controller.parameter_docs))
