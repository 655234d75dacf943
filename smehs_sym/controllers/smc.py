"""Sliding-mode position controller on valve 1: the paper's comparison baseline (§5.2).

The paper gives no SMC law or gains ("a large number of parameter sets were tested").
This is a standard boundary-layer SMC for a valve-controlled cylinder, relative degree
three from the spool to x_L, with the servo valve dynamics neglected in the design
(the spool is commanded directly, u1 = x_v1 wanted)::

    e = x_L − x_d,   s = ë + 2λ·ė + λ²·e            (ė = v̂ − ẋ_d, ë = â − ẍ_d)
    wanted jerk  J* = x⃛_d − 2λ·ë − λ²·ė − K·sat(s/φ)
    ṗ1*  from  (∂f2/∂p1)·ṗ1* + (∂f2/∂p2)·ṗ2 + (∂f2/∂v)·â + (∂f2/∂x)·v̂ = J*
    u1   = opening that gives ṗ1* (inverse of the nominal orifice law, eq. 3)

f2 is the nominal acceleration (``plant().ode`` at the estimate x̂), its Jacobian row
gives the jerk of the nominal plant; ṗ2 is the nominal ṗ2. A constant load drops out
of the jerk, so no observer is needed for it. v̂, â come from the same front end as
BSTDNDO (the rod-motion observer on x_L and the pressures by default: with TDs on x_L
alone the lagged â gives the loop a real unstable eigenvalue); ẋ_d, ẍ_d, x⃛_d from a
chain of TDs on the x_d samples. Defaults: largest |λ| of the sampled loop 0.9932 with
valve 2 open (140 mm, 50 kN, ``loop_check``).

Free gains (entries of ``pc``): λ (1/s), K (m/s³), φ (m/s²) — see :class:`SmcGains`.
Valve 2: the same meter-out options as BSTDNDO (regulator with ADS, or fully open).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from smehs_sym.controllers.base import DiscreteController
from smehs_sym.controllers.builder import (
    LawContext,
    check_finite_fields,
    gain_field,
    require_non_negative,
    require_positive,
)
from smehs_sym.controllers.channels import differentiate
from smehs_sym.controllers.discretisation import Discretisation
from smehs_sym.controllers.frontend import FrontEndGains
from smehs_sym.controllers.meter_out import MeterOutGains
from smehs_sym.controllers.nominal import (
    invert_flow_split,
    spool_flow_split,
)
from smehs_sym.controllers.position_loop import (
    LoopSymbols,
    build_position_controller,
    finish_position_loop,
    read_front_end,
    validate_position_loop,
)
from smehs_sym.controllers.shared_docs import shared_docs
from smehs_sym.controllers.td import validate_td_exponent
from smehs_sym.plant.params import PAPER_RIG, RigParameters

P1_INDEX, P2_INDEX, X_V1_INDEX, X_V2_INDEX = 2, 3, 4, 6


@dataclass(frozen=True)
class SmcGains:
    """Free gains of the sliding-mode baseline (to be tuned; defaults are a start).

    Inside the boundary layer the surface decays at K/φ = 100 1/s; the surface
    polynomial (s + λ)² places the sliding dynamics at λ = 30 1/s.
    """

    smc_lambda: float = gain_field(30.0, "1/s", "surface s = e'' + 2 lambda e' + lambda^2 e")
    smc_switching_gain: float = gain_field(200.0, "m/s^3", "switching gain K")
    smc_boundary_layer: float = gain_field(2.0, "m/s^2", "boundary layer width phi of sat(s/phi)")
    td_speed: float = gain_field(40.0, "1/s", "TD speed r of the x_d derivative chain")
    td_exponent: float = gain_field(0.8, "1", "TD power alpha of fal, eq. (29)")

    def __post_init__(self) -> None:
        check_finite_fields(self)
        require_positive("smc_lambda", self.smc_lambda, "1/s")
        require_non_negative("smc_switching_gain", self.smc_switching_gain, "m/s^3")
        require_positive("smc_boundary_layer", self.smc_boundary_layer, "m/s^2")
        require_positive("td_speed", self.td_speed, "1/s")
        validate_td_exponent(self.td_exponent)


@shared_docs
def smc_controller(
    nominal: RigParameters = PAPER_RIG,
    gains: SmcGains = SmcGains(),  # noqa: B008 (frozen dataclass default)
    sample_time: float = 1e-3,
    meter_out: str = "regulate",
    ads_gain: float = 0.0,
    meter_out_gains: MeterOutGains = MeterOutGains(),  # noqa: B008
    front_end: FrontEndGains = FrontEndGains(),  # noqa: B008
    td_scaling: str = "r2",
    ndo_method: str = "exact",
    td_substeps: int = 4,
    spool_model_substeps: int = 4,
    velocity_estimator: str = "ndo",
    directions: str = "extend",
    spool_model: str = "rk4",
) -> DiscreteController:
    """The sliding-mode baseline as a :class:`DiscreteController`.

    Same interface and valve-2 options as
    :func:`~smehs_sym.controllers.bstdndo.bstdndo_controller` (``directions="both"``
    included: the jerk is then taken from the meter-in chamber of the current roles);
    ``pc`` = SMC gains,
    meter-out gains (prefix ``mo_``), ``ads_gain``, front-end settings, nominal rig.

    Parameters
    ----------
    {{nominal}}
    gains : SmcGains
        λ, K, φ of the sliding surface and the reference TD's settings.
    {{sample_time}}
    meter_out : {"regulate", "full_open"}
        Valve 2: pressure regulator on p_d = p2_set + K_a·â, or u2 = −1.
    {{ads_gain}}
    {{meter_out_gains, front_end}}
    {{discretisation}}
    {{directions}}
    {{spool_model}}

    {{returns}}
    """
    return build_position_controller(
        "smc", gains, validate_position_loop, _smc_law, nominal, sample_time, meter_out, ads_gain,
        meter_out_gains, front_end, td_scaling, ndo_method, td_substeps,
        spool_model_substeps, velocity_estimator, "exact", directions,
        spool_model=spool_model)


def _smc_law(
    ctx: LawContext, sym: LoopSymbols, disc: Discretisation, meter_out: str,
    structure: str,
) -> tuple[ca.SX, dict[str, ca.SX]]:
    g, p_nom = sym.gains, sym.rig
    front = read_front_end(ctx, sym, disc)
    P, z, inp = front.P, front.zones, front.inputs
    v_hat, a_hat, v_d = front.v_hat, front.a_hat, front.v_d
    x_hat, rates, jac = front.x_hat, front.rates, front.jacobian
    alpha = g["td_exponent"]

    _vd, a_d = differentiate(ctx, "v_d", "m/s", v_d, g["td_speed"], alpha, z["velocity"],
                             disc)
    _ad, j_d = differentiate(ctx, "a_d", "m/s^2", a_d, g["td_speed"], alpha,
                             100 * z["velocity"], disc)

    theta_o1 = front.motion.theta_o1

    lam = g["smc_lambda"]
    e = inp.x_l - inp.x_d
    e_rate = v_hat - v_d
    e_acc = a_hat - a_d
    s = e_acc + 2 * lam * e_rate + lam**2 * e
    sat = ca.fmin(ca.fmax(s / ca.fmax(g["smc_boundary_layer"], 1e-30), -1), 1)
    jerk = j_d - 2 * lam * e_acc - lam**2 * e_rate - g["smc_switching_gain"] * sat
    # The meter-in chamber of the current roles (cap side extending, rod side
    # retracting) gives the jerk; the other chamber's pressure rate is estimated.
    pick = front.roles.pick
    dfdp_in = pick(ca.fmax(jac[1, P1_INDEX], 1e-12), ca.fmin(jac[1, P2_INDEX], -1e-12))
    dfdp_out = pick(jac[1, P2_INDEX], jac[1, P1_INDEX])
    rate_out = pick(rates[3] + theta_o1, rates[2] + front.motion.theta_i3)
    wanted_dp_in = (jerk - dfdp_out * rate_out - jac[1, 1] * a_hat
                    - jac[1, 0] * v_hat) / dfdp_in
    splits = [spool_flow_split(x_hat, p_nom, idx, spool)
              for idx, spool in ((P1_INDEX, X_V1_INDEX), (P2_INDEX, X_V2_INDEX))]
    base, gain_supply, gain_tank = (pick(a, b) for a, b in zip(*splits))
    floor = 1e-3 * ca.fmax(gain_supply, gain_tank) + 1.0
    u1_raw, _c3 = invert_flow_split(wanted_dp_in, base, gain_supply, gain_tank, floor)
    # K_s > 0; guarded for any pc
    u1_raw = u1_raw / ca.fmax(pick(P.meter_in_valve_gain, P.meter_out_valve_gain), 1e-9)

    commands, p_d, loop_diag = finish_position_loop(ctx, sym, front, u1_raw, disc,
                                                    meter_out, structure)
    diag = {
        "e1": e, "s": s, "v_hat": v_hat, "a_hat": a_hat, "v_d": v_d, "a_d": a_d,
        "theta_i2": front.motion.theta_i2, "theta_o1": theta_o1, "p_d": p_d,
        **loop_diag,
    }
    return commands, diag
