"""Time derivatives of a controller's virtual controls along its own model, exactly.

Backstepping needs the time derivatives α̇1, α̇2, … of its virtual controls. The paper
obtains them from tracking differentiators (TD, §4.2), which it introduces to avoid the
"computational explosion" of differentiating α_i by hand. With the controller written
as CasADi expressions the explosion is the computer's: α_i is an expression of the
signals the controller knows, and its derivative along the model is a directional
derivative (``casadi.jtimes``) of that expression, exact and free of the TD's lag::

    α̇ = (∂α/∂s) · ṡ,   s = (x_L, v_L, p1, p2, x_v1, v_v1, x_v2, v_v2, x_d, v_d, a_d,
                           θ_i2, θ_i3, θ_o1)

with ṡ from the controller's nominal plant (``plant().ode`` at s, no load) and the NDO
estimates: ẋ_L = v_L, v̇_L = f2(s) + θ_i2, ṗ1 = f3(s) + θ_i3, ṗ2 = f4(s) + θ_o1,
ẋ_v = v_v (the spool models' velocities; their accelerations are not used), the
reference's ẋ_d = v_d, v̇_d = a_d and ȧ_d = −r·a_d (the TD's own dynamics with its input
at its output), and the disturbances held constant (or, with
``disturbance_rates="observed"``, changing at the observers' own rate estimates).
Nested derivatives (α̇2 inside α3, α̇3 for the valve lead) follow by applying the same
operator again.

:class:`ModelSignals` holds the symbols, the rates and the values the controller
substitutes at each sample; nothing of the model is re-typed.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from smehs_sym.controllers.nominal import nominal_rates
from smehs_sym.plant.model import STATES

SIGNALS: tuple[str, ...] = STATES.names + ("x_d", "v_d", "a_d", "theta_i2", "theta_i3",
                                           "theta_o1")
"""The signals s a virtual control may depend on, in the order of ``ModelSignals.vector``."""
RATE_SIGNALS: tuple[str, ...] = ("theta_i2_rate", "theta_i3_rate", "theta_o1_rate")
"""The disturbance rates, signals after :data:`SIGNALS` with ``disturbance_rates``."""


@dataclass(frozen=True)
class ModelSignals:
    """Symbols s of the signals, their rates ṡ(s) along the nominal model, and values.

    Attributes
    ----------
    symbols : dict[str, ca.SX]
        One scalar symbol per entry of :data:`SIGNALS`.
    vector : ca.SX
        The symbols stacked, :data:`SIGNALS` order.
    rates : ca.SX
        ṡ as expressions of the symbols.
    values : ca.SX
        What the controller knows of each signal at this sample (measurements,
        estimates, model states), substituted by :meth:`evaluate`.
    """

    symbols: dict[str, ca.SX]
    vector: ca.SX
    rates: ca.SX
    values: ca.SX

    def __getitem__(self, name: str) -> ca.SX:
        return self.symbols[name]

    def plant_state(self) -> ca.SX:
        """The symbols of the eight plant states, ``model.STATES`` order.

        Returns
        -------
        ca.SX
            An 8×1 column (x_L m, v_L m/s, p1 Pa, p2 Pa, and the normalised spool
            positions x_v1, x_v2 (1) and velocities v_v1, v_v2 (1/s)).
        """
        return ca.vertcat(*(self.symbols[n] for n in STATES.names))

    def ddt(self, expression: ca.SX) -> ca.SX:
        """d/dt of an expression of the symbols along the nominal model.

        Parameters
        ----------
        expression : ca.SX
            An expression of :attr:`symbols` (any shape).

        Returns
        -------
        ca.SX
            Its directional derivative (∂expression/∂s)·ṡ, of the same shape, in the
            expression's unit per second.
        """
        return ca.jtimes(expression, self.vector, self.rates)

    def evaluate(self, *expressions: ca.SX) -> list[ca.SX]:
        """The expressions with the symbols replaced by this sample's values.

        Parameters
        ----------
        *expressions : ca.SX
            Expressions of :attr:`symbols`.

        Returns
        -------
        list of ca.SX
            One per expression, in the same order and units, as expressions of :attr:`values`.
        """
        return ca.substitute(list(expressions), [self.vector], [self.values])


def model_signals(p_nominal: ca.SX, td_speed: ca.SX, values: dict[str, ca.SX],
                  disturbance_rates: tuple[ca.SX, ca.SX, ca.SX] | None = None
                  ) -> ModelSignals:
    """Build :class:`ModelSignals` for the nominal rig ``p_nominal``.

    Parameters
    ----------
    p_nominal : ca.SX
        The controller's rig parameters (symbols of ``pc``).
    td_speed : ca.SX
        r of the reference TD, 1/s (for ȧ_d = −r·a_d).
    values : dict[str, ca.SX]
        The value of every entry of :data:`SIGNALS` at this sample.
    disturbance_rates : tuple of (ca.SX, ca.SX), optional
        Per disturbance θ_i2, θ_i3, θ_o1: (its rate estimate θ̂', m/s³ or Pa/s², and its
        observer's gain η, 1/s). None (default) holds the disturbances constant, the
        paper's NDO. Otherwise the rates become three more signals
        :data:`RATE_SIGNALS` (the rates of θ), each changing as its observer does with
        its input held, θ̂'' = −η·θ̂' (as ȧ_d = −r·a_d for the reference TD), so nested
        derivatives carry them through (``disturbance_rates="observed"``).

    Returns
    -------
    ModelSignals
        The symbols, their rates along the model and this sample's values.
    """
    missing = [n for n in SIGNALS if n not in values]
    if missing:
        raise ValueError(f"model_signals: no value for {missing}")
    names = SIGNALS if disturbance_rates is None else SIGNALS + RATE_SIGNALS
    symbols = {n: ca.SX.sym(n) for n in names}
    x = ca.vertcat(*(symbols[n] for n in STATES.names))
    f = nominal_rates(x, p_nominal)
    s = symbols
    rates = ca.vertcat(
        s["v_L"], f[1] + s["theta_i2"], f[2] + s["theta_i3"], f[3] + s["theta_o1"],
        s["v_v1"], 0, s["v_v2"], 0,
        s["v_d"], s["a_d"], -td_speed * s["a_d"],
    )
    values = dict(values)
    if disturbance_rates is None:
        rates = ca.vertcat(rates, 0, 0, 0)
    else:
        rates = ca.vertcat(rates, *(s[n] for n in RATE_SIGNALS),
                           *(-eta * s[n] for n, (_r, eta) in zip(RATE_SIGNALS,
                                                                 disturbance_rates)))
        values.update((n, rate) for n, (rate, _eta) in zip(RATE_SIGNALS, disturbance_rates))
    vector = ca.vertcat(*(symbols[n] for n in names))
    return ModelSignals(symbols, vector, rates, ca.vertcat(*(values[n] for n in names)))
