"""The escalation ladder of the state-dependent RK4 plant steps (solvers ``"rk4_adaptive"``
and ``"rk4_split"``): one single step, its defect, then finer rungs tried in turn.

Both solvers build their sample from the same ladder (:func:`ladder`); they differ only
in what one rung integrates (the whole state, :mod:`smehs_sym.loop.plant_step`; the
hydraulics with the spools' exact path, :mod:`smehs_sym.loop.spool_split`) and in what
they do before it (a physical trigger at the start sends the sample straight to the
finest rung). The branches are CasADi conditionals (``if_else(..., short_circuit=True)``)
wrapped in Functions, so generated C evaluates only the branch taken.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import casadi as ca

SINGLE_EVALUATIONS = 4
"""RHS evaluations of the single RK4 step of length Ts."""
DEFECT_EVALUATIONS = 2
"""RHS evaluations of its Simpson–Hermite defect (:func:`~smehs_sym.loop.plant_step.rk4_defect`)."""


@dataclass(frozen=True)
class Rung:
    """One intermediate rung of the ladder.

    Attributes
    ----------
    substeps : int
        RK4 substeps per sample of the rung.
    step : ca.Function
        ``(ctx..., y_coarse, k1) -> (y, flag)``: the rung's result and whether it is
        rejected (its Richardson estimate against ``y_coarse``, the next coarser rung's
        result, too large, or a physical trigger); ``k1`` is the single step's first
        stage.
    evaluations : int
        RHS evaluations the rung costs.
    """

    substeps: int
    step: ca.Function
    evaluations: int


def ladder(name: str, ctx: Sequence[ca.MX], single: ca.Function, check: ca.Function,
           rungs: Sequence[Rung], finest: ca.Function, finest_substeps: int,
           finest_evaluations: int, result: Callable[[ca.MX, int, float], ca.MX]
           ) -> ca.Function:
    """``name_stepped(ctx...) -> [x_next; substeps; evaluations]``: the ladder over one
    sample.

    The single step is kept where its flag is off; where only its stage indicator
    flagged it, it is kept if ``check`` (its defect) passes; otherwise (``check``
    failed, or a trigger at its end) the rungs are tried in turn, each rejected rung
    passing its result as the next one's ``y_coarse``, and the last rung rejected gives
    way to ``finest``.

    Parameters
    ----------
    name : str
        Prefix of the Functions' names.
    ctx : sequence of ca.MX
        The sample's symbols (state, arguments and what the solver computes before the
        ladder), the leading inputs of every Function below.
    single : ca.Function
        ``(ctx...) -> (y1, flag, trigger, k1)``: the single step, its flag (indicator
        or trigger), the trigger alone and its first stage.
    check : ca.Function
        ``(ctx..., y1, k1) -> rejected``: the single step's defect test.
    rungs : sequence of Rung
        The intermediate rungs, coarse to fine.
    finest : ca.Function
        ``(ctx..., k1) -> y``: the finest rung, taken unconditionally.
    finest_substeps, finest_evaluations : int
        Its substeps and RHS evaluations.
    result : callable
        ``result(y, substeps, evaluations)`` -> the column ``[x_next; substeps;
        evaluations]`` (assembles the whole state from a rung's ``y``).

    Returns
    -------
    ca.Function
        ``name_stepped(ctx...)`` -> that column.
    """
    ctx = list(ctx)
    y1, flag1, trig1, k1 = single(*ctx)
    size = result(y1, 1, 0.0).numel()

    def extra(n: float) -> ca.DM:
        return ca.vertcat(ca.DM.zeros(size - 1), n)

    yc, kc = ca.MX.sym("y_coarse", y1.numel()), ca.MX.sym("k1", k1.numel())
    args = [*ctx, yc, kc]
    escalate = None
    for rung in reversed(rungs):
        yk, fk = rung.step(*args)
        if escalate is None:
            up = result(finest(*ctx, kc), finest_substeps,
                        rung.evaluations + finest_evaluations)
        else:
            up = escalate(*ctx, yk, kc) + extra(rung.evaluations)
        escalate = ca.Function(
            f"{name}_escalated{rung.substeps}", args,
            [ca.if_else(fk, up, result(yk, rung.substeps, rung.evaluations), True)])
    single_and_defect = SINGLE_EVALUATIONS + DEFECT_EVALUATIONS
    # the single step flagged by its indicator alone: accepted if its defect is small
    judged = ca.Function(
        f"{name}_judged", args,
        [ca.if_else(check(*args), escalate(*args) + extra(single_and_defect),
                    result(yc, 1, single_and_defect), True)])
    flagged = ca.if_else(trig1, escalate(*ctx, y1, k1) + extra(SINGLE_EVALUATIONS),
                         judged(*ctx, y1, k1), True)
    return ca.Function(
        f"{name}_stepped", ctx,
        [ca.if_else(flag1, flagged, result(y1, 1, SINGLE_EVALUATIONS), True)])
