"""The common shape of every discrete-time controller of the toolkit.

A controller is a CasADi Function evaluated once per sample, Ts seconds apart::

    step(xc, y, r, pc) -> (u, xc_next, diag)

* ``xc``   controller state (TD, NDO, filters, last good measurement, ...);
* ``y``    measurements only, ``(x_L, p1, p2)`` in (m, Pa, Pa) = ``model.OUTPUTS``;
* ``r``    reference vector, entries named by ``reference_names`` (e.g. x_d, p2_set);
* ``pc``   controller parameters: gains, Ts, and the controller's *own* copy of the rig
  parameters (its model of the plant, which may differ from the simulated plant);
* ``u``    valve commands ``(u1, u2)``, always finite and within [−1, 1];
* ``diag`` diagnostics (estimates, virtual controls, fault flag), named by
  ``diagnostic_names``.

``init(y0, r0, pc) -> xc0`` gives the controller state for a start at rest.

The simulator and the C code generator only use this interface, so exactly the
Function that is simulated is the one exported to C.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class DiscreteController:
    """A discrete-time controller as CasADi Functions plus its metadata.

    Attributes
    ----------
    name : str
        Short identifier, also a valid C identifier (``bstdndo``, ``smc``, ...).
    step : ca.Function
        ``step(xc, y, r, pc) -> (u, xc_next, diag)``.
    init : ca.Function
        ``init(y0, r0, pc) -> xc0``.
    sample_time : float
        Ts, s.
    parameters : np.ndarray
        Numeric value of ``pc`` this controller was built with.
    parameter_names, state_names, reference_names, diagnostic_names : tuple[str, ...]
        Names of the entries of ``pc``, ``xc``, ``r`` and ``diag``.
    validator : callable or None
        ``validator(pc)`` raises ValueError (naming the entry, value and unit) for a
        parameter vector the Functions cannot run safely with (e.g. an observer gain
        unstable at Ts); :meth:`with_parameters` calls it.
    state_units : tuple[str, ...]
        Units of the entries of ``xc`` ('' where unknown), for scaling them.
    parameter_units : tuple[str, ...]
        SI unit of every entry of ``pc`` (``"1"`` for a ratio), empty when not known; the
        C header and the FMU's ``modelDescription.xml`` carry them.
    parameter_docs : tuple[str, ...]
        What every entry of ``pc`` is (from the gains' and the rig's field metadata),
        empty when not known; the C header documents each field with it.
    unguarded_step : ca.Function or None
        ``step`` without its last-resort state guard
        (:func:`smehs_sym.controllers.nominal.finite_state_guard`), same signature: the
        C export runs it and applies the guard in ``P_step`` (a fast path the SX
        expression cannot have); None for a controller without it.
    """

    name: str
    step: ca.Function
    init: ca.Function
    sample_time: float
    parameters: np.ndarray
    parameter_names: tuple[str, ...]
    state_names: tuple[str, ...]
    reference_names: tuple[str, ...]
    diagnostic_names: tuple[str, ...]
    validator: Callable[[np.ndarray], None] | None = None
    state_units: tuple[str, ...] = ()
    parameter_units: tuple[str, ...] = ()
    parameter_docs: tuple[str, ...] = ()
    unguarded_step: ca.Function | None = None

    def with_parameters(self, parameters: np.ndarray) -> DiscreteController:
        """The same Functions with another numeric parameter vector.

        Parameters
        ----------
        parameters : array_like
            A new ``pc``, in ``parameter_names`` order; checked by the controller's
            ``validator`` where it has one.

        Returns
        -------
        DiscreteController
            A copy with ``parameters`` replaced.
        """
        parameters = np.asarray(parameters, dtype=float).ravel()
        if parameters.size != len(self.parameter_names):
            raise ValueError(
                f"{self.name}: {parameters.size} parameters given, "
                f"expected {len(self.parameter_names)}"
            )
        if self.validator is not None:
            self.validator(parameters)
        return dataclasses.replace(self, parameters=parameters)
