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
    syms = [kind.sym(step.name_in(i), step.sparsity_in(i)) for i in range(step.n_in())]
    out = step.call([*syms[:3], ca.DM(values)])
    if kind is ca.SX:
        out = ca.cse(out)
    return ca.Function(f"{step.name()}_folded", syms, out, list(step.name_in()),
                       list(step.name_out()))
