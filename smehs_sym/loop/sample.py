"""One closed-loop sample as a CasADi Function: the controller step composed with a plant
step over one sample (:func:`closed_loop_sample_function`), and the check of a step's
signature."""

from __future__ import annotations

from collections import OrderedDict

import casadi as ca

from smehs_sym.plant.model import INPUTS, OUTPUTS, STATES, plant


def closed_loop_sample_function(step: ca.Function, plant_step: ca.Function) -> ca.Function:
    """``sample(x, xc, r, f_L, pc, p) -> (x_next, xc_next, u, diag)``: one sample.

    ``y = measure(x)``; ``(u, xc_next, diag) = step(xc, y, r, pc)``; the plant with
    inputs (u1, u2, f_L, 0, 0, 0) is integrated over one sample by ``plant_step``.

    Parameters
    ----------
    step : casadi.Function
        A controller's ``step(xc, y, r, pc) -> (u, xc_next, diag)``.
    plant_step : casadi.Function
        ``(x, inputs, p) -> x_next``: the plant integrated over one sample with the inputs
        held (``model.STATES``, ``model.INPUTS`` orders, SI units).

    Returns
    -------
    casadi.Function
        The composed MX Function, named ``closed_loop_sample``; x in ``model.STATES``
        order, f_L in N, u the normalised valve commands (1), p the rig parameters.

    Raises
    ------
    ValueError
        If ``step`` does not have the controller step's signature and sizes.
    """
    _check_step_signature(step)
    nxc, nr, npc = (step.size1_in(k) for k in range(4) if k != 1)
    x = ca.MX.sym("x", len(STATES))
    xc = ca.MX.sym("xc", nxc)
    r = ca.MX.sym("r", nr)
    f_load = ca.MX.sym("f_L")
    pc = ca.MX.sym("pc", npc)
    p = ca.MX.sym("p", len(plant().parameter_names))
    y = plant().measure(x)
    u, xc_next, diag = step(xc, y, r, pc)
    inputs = ca.vertcat(u, f_load, ca.MX.zeros(len(INPUTS) - 3))
    x_next = plant_step(x, inputs, p)
    return ca.Function("closed_loop_sample", [x, xc, r, f_load, pc, p],
                       [x_next, xc_next, u, diag],
                       ["x", "xc", "r", "f_L", "pc", "p"], ["x_next", "xc_next", "u", "diag"])


_CHECKED: OrderedDict[int, ca.Function] = OrderedDict()
"""Step Functions whose signature passed, by id (each kept, so its id is not reused): a
Monte-Carlo study checks one step on every run, and the check (SWIG calls) cost ~1 ms."""
_CHECKED_SIZE = 32


def _check_step_signature(step: ca.Function) -> None:
    if _CHECKED.get(id(step)) is step:
        _CHECKED.move_to_end(id(step))
        return
    _check_signature_now(step)
    _CHECKED[id(step)] = step
    while len(_CHECKED) > _CHECKED_SIZE:
        _CHECKED.popitem(last=False)


def _check_signature_now(step: ca.Function) -> None:
    if step.n_in() != 4 or step.n_out() != 3:
        raise ValueError(
            f"controller step {step.name()!r} must be step(xc, y, r, pc) -> (u, xc_next, "
            f"diag); it has {step.n_in()} inputs and {step.n_out()} outputs"
        )
    if step.size1_in(1) != len(OUTPUTS) or step.size_out(0) != (2, 1):
        raise ValueError(
            f"controller step {step.name()!r}: y must be {len(OUTPUTS)}x1 and u 2x1, got "
            f"y {step.size_in(1)} and u {step.size_out(0)}"
        )
    if step.size_out(1) != step.size_in(0):
        raise ValueError(
            f"controller step {step.name()!r}: xc_next {step.size_out(1)} differs from "
            f"xc {step.size_in(0)}"
        )
