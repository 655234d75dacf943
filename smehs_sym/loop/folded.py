"""A controller step with its parameter values folded in as constants, for a compiled run
of one configuration (:func:`smehs_sym.loop.simulate.simulate` with ``fold=True``).

The same substitution as the firmware export's :func:`smehs_sym.codegen.fold.fold_rig`,
for every entry of ``pc``: CasADi's SX arithmetic evaluates each operation on
parameters alone when the Function is built (the nominal model's areas and volumes, the
observers' poles, the spool models' step matrices), common subexpressions are merged,
and the generated C computes only what depends on the state, the measurement and the
reference. The signature stays ``step(xc, y, r, pc)``; ``pc`` is ignored.
"""

from __future__ import annotations

import casadi as ca
import numpy as np


def with_pc(function: ca.Function, pc_value: ca.SX | ca.DM, pc_input: ca.SX | ca.MX,
            name: str | None = None) -> ca.Function:
    """``function(..., pc, ...)`` with its ``pc`` input replaced by ``pc_value``, a vector of
    numbers and symbols of the new ``pc_input`` (the one substitution behind
    :func:`folded_step` and the export's :func:`smehs_sym.codegen.fold.fold_rig`).

    Parameters
    ----------
    function : ca.Function
        A Function with an input named ``pc`` (SX: the result is simplified and its
        common subexpressions merged; MX: constants in the graph, no arithmetic saved).
    pc_value : ca.SX or ca.DM
        What ``pc`` becomes, as many entries as ``pc`` has.
    pc_input : ca.SX or ca.MX
        The new Function's ``pc`` input (the symbols ``pc_value`` holds, or an unused one).
    name : str, optional
        The new Function's name (default: ``function``'s).

    Returns
    -------
    ca.Function
        The same inputs and outputs by name, ``pc`` now ``pc_input``.
    """
    kind = ca.SX if function.is_a("SXFunction") else ca.MX
    i_pc = function.index_in("pc")
    syms = [kind.sym(function.name_in(i), function.sparsity_in(i))
            for i in range(function.n_in())]
    out = function.call([pc_value if i == i_pc else s for i, s in enumerate(syms)])
    if kind is ca.SX:
        out = ca.cse(out)
    return ca.Function(name or function.name(),
                       [pc_input if i == i_pc else s for i, s in enumerate(syms)], out,
                       list(function.name_in()), list(function.name_out()))


def folded_step(step: ca.Function, parameters: np.ndarray) -> ca.Function:
    """``step`` with ``pc`` replaced by the numbers ``parameters``.

    Parameters
    ----------
    step : ca.Function
        A controller's ``step(xc, y, r, pc) -> (u, xc_next, diag)``, an SX Function (an
        MX one is folded too, with constants in its graph but no arithmetic saved).
    parameters : np.ndarray
        The values of ``pc`` (the controller's units), as many as ``pc`` has.

    Returns
    -------
    ca.Function
        ``<name>_folded(xc, y, r, pc) -> (u, xc_next, diag)``, ``pc`` unused.

    Raises
    ------
    ValueError
        If ``parameters`` does not have ``pc``'s size.
    """
    values = np.asarray(parameters, dtype=float).ravel()
    if values.size != step.numel_in(3):
        raise ValueError(f"folded_step: {values.size} parameter values for "
                         f"{step.name()!r}, whose pc has {step.numel_in(3)}")
    kind = ca.SX if step.is_a("SXFunction") else ca.MX
    return with_pc(step, ca.DM(values), kind.sym("pc", step.sparsity_in(3)),
                   f"{step.name()}_folded")
