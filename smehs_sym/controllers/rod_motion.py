"""Rod velocity, acceleration and disturbances from the measurements: :func:`rod_motion`.

Velocity v̂ and acceleration â of the rod and the disturbance estimates of the paper's
three NDOs, eqs. (26)–(28), from the measured position and pressures only (nothing a
rig cannot measure is read). By default (``velocity_estimator="ndo"``,
:func:`rod_motion_ndo`) v̂ comes from an observer of (x_L, ẋ_L) driven by the nominal
acceleration plus the NDO's θ̂_i2, so the load enters the velocity estimate through one
estimator only, at its own speed η_i2; the extended-state observer
(:func:`rod_motion_observer`) and TDs on x_L are kept for comparison. Part of the
controllers' front end (:mod:`smehs_sym.controllers.frontend`, which re-exports these
names).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca

from smehs_sym.controllers.builder import LawContext
from smehs_sym.controllers.channels import differentiate, estimate_rate, observe, zones
from smehs_sym.controllers.commands import SpoolModels
from smehs_sym.controllers.discretisation import Discretisation
from smehs_sym.controllers.injection import injected, injecting
from smehs_sym.controllers.measurements import Inputs
from smehs_sym.controllers.nominal import nominal_rates
from smehs_sym.controllers.shared_docs import shared_docs


def observer_gains(bandwidth: ca.SX, sample_time: float) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Gains (L1, L2, L3) placing the rod-motion observer's three poles at e^{−ω_o·Ts}.

    The observer's error dynamics are ε_k = (I − L·C)·A·ε_{k−1}, A the prediction over
    one sample of (x, v, d) with d constant (A = [[1, T, T²/2], [0, 1, T], [0, 0, 1]])
    and C = [1, 0, 0]. Equating det(zI − (I − LC)A) to (z − z0)³ gives (sympy)::

        L1 = 1 − z0³,   L2 = 3·(1 − z0)²·(1 + z0)/(2T),   L3 = (1 − z0)³/T²

    Parameters
    ----------
    bandwidth : ca.SX
        ω_o, the observer's triple pole, 1/s.
    sample_time : float
        Ts, s.

    Returns
    -------
    tuple[ca.SX, ca.SX, ca.SX]
        L1 (1), L2 (1/s), L3 (1/s²).
    """
    z0 = ca.exp(-bandwidth * sample_time)
    t = sample_time
    return 1 - z0**3, 3 * (1 - z0) ** 2 * (1 + z0) / (2 * t), (1 - z0) ** 3 / t**2


@shared_docs
def rod_motion_observer(
    ctx: LawContext, inputs: Inputs, spools: SpoolModels, p_nominal: ca.SX,
    bandwidth: ca.SX, disc: Discretisation,
) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Rod velocity and acceleration from the measured position AND pressures.

    An extended-state observer of (x_L, ẋ_L, d) whose acceleration is the controller's
    nominal plant, ``plant().ode`` row v̇ at (x_L, v̂, p1, p2) with no load, plus an
    estimated disturbance d (load, friction and mass errors, m/s², constant between
    samples)::

        predict   v⁻ = v̂ + Ts·(½(a_{k−1} + a_k) + d̂),  x⁻ = x̂ + Ts·½(v̂ + v⁻)
        correct   ε = x_L − x⁻;  x̂ = x⁻ + L1·ε,  v̂ = v⁻ + L2·ε,  d̂ = d̂ + L3·ε

    with a_k the nominal acceleration at this sample's pressures and the previous v̂
    (trapezoidal mean over the sample, as in the NDO) and L from :func:`observer_gains`.
    The measured pressures carry the hydraulic mode into â and v̂ without the lag of a
    differentiator of x_L; the observer bandwidth only has to follow the disturbance.
    States ``obs_x_L``, ``obs_v_L``, ``obs_disturbance``, ``obs_acceleration``; it starts
    at rest at the measured position with d̂ = −(nominal acceleration), i.e. whatever
    holds the rod still is disturbance (the same policy as the NDOs).

    Parameters
    ----------
    {{ctx, inputs, spools, p_nominal}}
    bandwidth : ca.SX
        ω_o, the observer's triple pole, 1/s (:func:`observer_gains`).
    {{disc}}

    Returns
    -------
    (v̂, â, d̂) : m/s, m/s², m/s².
    """
    nominal_acceleration = _nominal_acceleration(inputs, spools, p_nominal)

    at_rest = nominal_acceleration(ca.SX(0))
    x_prev = ctx.state("obs_x_L", "m", start=inputs.x_l)
    v_prev = ctx.state("obs_v_L", "m/s", start=0.0)
    d_prev = ctx.state("obs_disturbance", "m/s^2", start=-at_rest)
    a_prev = ctx.state("obs_acceleration", "m/s^2", start=at_rest)
    ts = disc.sample_time
    l1, l2, l3 = observer_gains(bandwidth, ts)
    a_now = nominal_acceleration(v_prev)
    v_pred = v_prev + ts * ((a_prev + a_now) / 2 + d_prev)
    x_pred = x_prev + ts * (v_prev + v_pred) / 2
    error = inputs.x_l - x_pred
    x_new = x_pred + l1 * error
    v_new = v_pred + l2 * error
    d_new = d_prev + l3 * error
    a_new = nominal_acceleration(v_new)
    ctx.set_next("obs_x_L", x_new)
    ctx.set_next("obs_v_L", v_new)
    ctx.set_next("obs_disturbance", d_new)
    ctx.set_next("obs_acceleration", a_new)
    return v_new, a_new + d_new, d_new


@dataclass
class RodMotion:
    """What the front end estimates of the rod and the disturbances at this sample.

    Attributes
    ----------
    v_hat, a_hat : ca.SX
        Rod velocity and acceleration, m/s and m/s².
    theta_i2, theta_i3, theta_o1 : ca.SX
        The paper's NDO estimates, eqs. (26)–(28): of the acceleration (m/s²), of ṗ1 and
        of ṗ2 (Pa/s) not explained by the nominal model.
    theta_rates : tuple[ca.SX, ca.SX, ca.SX]
        Their rates over the last sample (:func:`estimate_rate`), m/s³, Pa/s².
    rates : ca.SX
        The nominal plant rates at the estimate x̂ (no load, no disturbance).
    x_hat : ca.SX
        The estimate x̂ = (x_L, v̂, p1, p2, spool models) the rates are evaluated at.
    """

    v_hat: ca.SX
    a_hat: ca.SX
    theta_i2: ca.SX
    theta_i3: ca.SX
    theta_o1: ca.SX
    rates: ca.SX
    x_hat: ca.SX
    theta_rates: tuple[ca.SX, ca.SX, ca.SX] = (ca.SX(0), ca.SX(0), ca.SX(0))


def estimate_vector(inputs: Inputs, spools: SpoolModels, velocity: ca.SX) -> ca.SX:
    """x̂ = (x_L, v̂, p1, p2, x̂_v1, v̂_v1, x̂_v2, v̂_v2): measured, estimated and modelled.

    Parameters
    ----------
    inputs : Inputs
        The checked measurements (x_L, m; p1, p2, Pa).
    spools : SpoolModels
        The modelled spool openings (1) and velocities (1/s).
    velocity : ca.SX
        The estimated rod velocity v̂, m/s.

    Returns
    -------
    ca.SX
        The 8-vector x̂ in the plant's state order.
    """
    return ca.vertcat(inputs.x_l, velocity, inputs.p1, inputs.p2, spools.x_v1, spools.v_v1,
                      spools.x_v2, spools.v_v2)


def _nominal_acceleration(inputs: Inputs, spools: SpoolModels, p_nominal: ca.SX
                          ) -> Callable[[ca.SX], ca.SX]:
    """v̇ of the nominal plant (no load) at the measured state, as a function of v̂."""
    return lambda velocity: nominal_rates(estimate_vector(inputs, spools, velocity),
                                          p_nominal)[1]


@shared_docs
def rod_motion_ndo(
    ctx: LawContext, inputs: Inputs, spools: SpoolModels, p_nominal: ca.SX, eta: ca.SX,
    disc: Discretisation,
) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Rod velocity v̂ and the velocity-channel NDO θ̂_i2 (eq. 26), decoupled.

    The NDO's input is the acceleration of the measured position, the second difference
    a_m = (v_m,k − v_m,k−1)/Ts of the mean velocities v_m,k = (x_k − x_{k−1})/Ts (the
    acceleration at t_{k−1}), minus the nominal acceleration f_{k−1} there::

        θ̂_k = e^{−η·Ts}·θ̂_{k−1} + (1 − e^{−η·Ts})·(a_m − f_{k−1})

    so θ̂_i2 follows a load step at its own η_i2, one sample late, without overshoot
    (no other estimator sits in its loop). The velocity is the last interval's mean
    extrapolated by half a sample with the modelled acceleration,
    v̂_k = v_m,k + (Ts/2)·(f_k + θ̂_k). States ``obs_x_L``, ``obs_mean_velocity``,
    ``obs_acceleration`` (f_{k−1}) and ``ndo_theta_i2``; at start-up the rod is at
    rest and θ̂_i2 = −(nominal acceleration), as for every NDO.

    Parameters
    ----------
    {{ctx, inputs, spools, p_nominal}}
    eta : ca.SX
        η_i2, the NDO gain of the velocity channel, 1/s.
    {{disc}}

    Returns
    -------
    (v̂, θ̂_i2, θ̂_i2') : m/s, m/s², m/s³ (the last by :func:`estimate_rate`).
    """
    nominal_acceleration = _nominal_acceleration(inputs, spools, p_nominal)

    at_rest = nominal_acceleration(ca.SX(0))
    x_prev = ctx.state("obs_x_L", "m", start=inputs.x_l)
    v_mean_prev = ctx.state("obs_mean_velocity", "m/s", start=0.0)
    f_prev = ctx.state("obs_acceleration", "m/s^2", start=at_rest)
    theta_prev = ctx.state("ndo_theta_i2", "m/s^2", start=-at_rest)
    ts = disc.sample_time
    v_mean = (inputs.x_l - x_prev) / ts
    measured = (v_mean - v_mean_prev) / ts
    if disc.ndo_method == "exact":
        decay = ca.exp(-eta * ts)
    else:
        decay = 1 - eta * ts
    theta = decay * theta_prev + (1 - decay) * (measured - f_prev)
    v_hat = v_mean + ts / 2 * (nominal_acceleration(v_mean) + theta)
    ctx.set_next("obs_x_L", inputs.x_l)
    ctx.set_next("obs_mean_velocity", v_mean)
    ctx.set_next("obs_acceleration", nominal_acceleration(v_hat))
    ctx.set_next("ndo_theta_i2", theta)
    return v_hat, theta, estimate_rate(theta, theta_prev, disc)


@shared_docs
def rod_motion(
    ctx: LawContext, inputs: Inputs, spools: SpoolModels, p_nominal: ca.SX,
    fe: dict[str, ca.SX], td_exponent: ca.SX, disc: Discretisation,
) -> RodMotion:
    """v̂, â and the three NDO estimates by the estimator ``disc.velocity_estimator``.

    ``"ndo"``: :func:`rod_motion_ndo`, â = nominal acceleration at x̂ + θ̂_i2.
    ``"eso"``: :func:`rod_motion_observer` (â its own), θ̂_i2 an NDO on its v̂.
    ``"td"``: TDs on x_L and v̂, θ̂_i2 an NDO on v̂. θ̂_i3 and θ̂_o1 are NDOs on the
    measured p1 and p2 with the nominal rates at x̂ (eqs. 27–28) in every case.

    Parameters
    ----------
    {{ctx, inputs, spools, p_nominal}}
    {{fe}}
    td_exponent : ca.SX
        Exponent α of the TDs' fal, 1 (used by ``"td"`` only).
    {{disc}}

    Returns
    -------
    RodMotion
        v̂, â, the NDO estimates and their rates, the nominal rates and x̂.
    """
    if disc.velocity_estimator == "ndo":
        v_hat, theta_i2, rate_i2 = rod_motion_ndo(ctx, inputs, spools, p_nominal,
                                                  fe["eta_i2"], disc)
        if injecting():  # an oracle study writes the true v, θ_i2 (never on a rig)
            v_hat, theta_i2 = injected(ctx, v_hat, theta_i2)
        x_hat = estimate_vector(inputs, spools, v_hat)
        rates = nominal_rates(x_hat, p_nominal)
        a_hat = rates[1] + theta_i2
    else:
        if injecting():
            raise ValueError(f"injected estimates need velocity_estimator = 'ndo' (got "
                             f"{disc.velocity_estimator!r}): the oracle replaces the NDO's "
                             "v̂ and θ̂_i2")
        if disc.velocity_estimator == "eso":
            v_hat, a_hat, _d = rod_motion_observer(ctx, inputs, spools, p_nominal,
                                                   fe["eso_bandwidth"], disc)
        else:
            z = zones(fe)
            _x_f, v_hat = differentiate(ctx, "x_L", "m", inputs.x_l,
                                        fe["measurement_td_speed"], td_exponent,
                                        z["position"], disc)
            _v_f, a_hat = differentiate(ctx, "v_hat", "m/s", v_hat,
                                        fe["measurement_td_speed"], td_exponent,
                                        z["velocity"], disc)
        x_hat = estimate_vector(inputs, spools, v_hat)
        rates = nominal_rates(x_hat, p_nominal)
        theta_i2, rate_i2 = observe(ctx, "theta_i2", "m/s", v_hat, rates[1], fe["eta_i2"],
                                    disc)
    theta_i3, rate_i3 = observe(ctx, "theta_i3", "Pa", inputs.p1, rates[2], fe["eta_i3"],
                                disc)
    theta_o1, rate_o1 = observe(ctx, "theta_o1", "Pa", inputs.p2, rates[3], fe["eta_o1"],
                                disc)
    return RodMotion(v_hat, a_hat, theta_i2, theta_i3, theta_o1, rates, x_hat,
                     (rate_i2, rate_i3, rate_o1))
