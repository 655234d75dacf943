"""Sentences generated from the retracting damping study: the routes agree, how the
two directions differ and why (A2 < A1 on the meter-in side, K_a·A1 on the meter-out
side), and where the realised p1 loop loses stability. Written from the numbers of
:func:`smehs_sym.paper.retract_damping.retract_damping_study`, so they cannot go stale.
"""

from __future__ import annotations

import math

from smehs_sym.linear.linearize import KA_UNIT
from smehs_sym.paper import derivation_retract
from smehs_sym.paper.damping_study import DISAGREEMENT, relative_difference
from smehs_sym.paper.retract_damping import RetractDampingStudy


def retract_conclusions(study: RetractDampingStudy) -> tuple[str, ...]:
    """Sentences on the retracting study, computed from its numbers.

    Parameters
    ----------
    study : RetractDampingStudy

    Returns
    -------
    tuple of str
    """
    rows, c, op = study.rows, study.coefficients, study.operating_point
    out = []
    worst = max(abs(relative_difference(getattr(r, k), getattr(r, ref)))
                for r in rows for k, ref in (("omega_sympy", "omega_dae"),
                                             ("zeta_sympy", "zeta_dae"),
                                             ("omega_reduced", "omega_dae"),
                                             ("zeta_reduced", "zeta_dae")))
    out.append(
        f"Retracting at v = {op.velocity:.4g} m/s (the rod side meters in through valve 2, "
        f"valve 1 holds p1 = {op.p1 / 1e6:.4g} MPa): the retracting sympy closed form, the "
        f"python-control reduced model and the ideal-ADS DAE on p1 agree to {worst:.2g} "
        f"(largest relative difference of omega, zeta over K_a).")
    base = next((r for r in rows if r.ka == 0.0), rows[0])
    stiff = (c.A_2**2 / c.V_2) / (c.A_1**2 / study.volume_cap)
    out.append(
        f"At K_a = {base.ka:.4g} {KA_UNIT} omega_h retracting is {base.omega_dae:.4g} rad/s "
        f"against {base.omega_extend:.4g} rad/s extending "
        f"({base.omega_dae / base.omega_extend:.3g} times): the meter-in chamber is the rod "
        f"side, whose stiffness beta*A2^2/V2 is {stiff:.3g} of the cap side's beta*A1^2/V1 "
        f"(A2/A1 = {c.A_2 / c.A_1:.3g}, V2/V1 = {c.V_2 / study.volume_cap:.3g} at x_L = "
        f"{op.position:.4g} m), and omega_h goes with its square root, "
        f"{math.sqrt(stiff):.3g}.")
    with_ads = [r for r in rows if r.ka > 0.0]
    if with_ads and base.ka == 0.0:
        big = max(with_ads, key=lambda r: r.ka)
        m = c.m
        r_ret = big.omega_dae / base.omega_dae
        r_ext = big.omega_extend / base.omega_extend
        out.append(
            f"ADS on p1 adds K_a*A1, A1/A2 = {c.A_1 / c.A_2:.3g} times the mass the same "
            f"K_a adds on p2 extending: at K_a = {big.ka:.4g} {KA_UNIT} (m_a = "
            f"{big.added_mass:.4g} kg) omega_h3/omega_h is {r_ret:.4g} retracting against "
            f"{r_ext:.4g} extending; sqrt(m/(m + K_a*A1)) = "
            f"{math.sqrt(m / (m + big.added_mass)):.4g}, the paper's eq. (15) as read. "
            f"zeta_h3 is {big.zeta_dae:.3g} retracting against {big.zeta_extend:.3g} "
            f"extending ({base.zeta_dae:.3g} and {base.zeta_extend:.3g} without ADS).")
    d_w = relative_difference(base.omega_form, base.omega_dae)
    d_z = relative_difference(base.zeta_form, base.zeta_dae)
    forms = derivation_retract.retract_forms()
    new = ", ".join(f.label for f in forms if f.new)
    kept = ", ".join(f.label for f in forms if not f.new and f.holds)
    out.append(
        f"The retracting forms of eqs. {new} (chamber 2's A2, V2, K_c2; not in the paper) "
        f"give omega_h = {base.omega_form:.4g} rad/s ({100 * d_w:+.3g} % from the DAE) and "
        f"zeta_h = {base.zeta_form:.4g} ({100 * d_z:+.3g} %): "
        + ("both within" if max(abs(d_w), abs(d_z)) <= DISAGREEMENT else "not both within")
        + f" {DISAGREEMENT:.0%}; they omit friction (b = {c.b:.4g} N*s/m) and leakage. "
        f"Eqs. {kept} as read (with their square roots) hold unchanged with "
        f"m_a = K_a*A1.")
    unstable = [r for r in rows if not r.full_stable]
    bw = study.pressure_bandwidth
    if unstable:
        first = min(unstable, key=lambda r: r.ka)
        out.append(
            f"Through a p1 loop of bandwidth {bw:.4g} rad/s on valve 1 (full model, valve "
            f"dynamics) the loop is unstable from K_a = {first.ka:.4g} {KA_UNIT} "
            f"(m_a = {first.added_mass:.4g} kg) in this table: its least damped pair "
            f"(omega = {first.omega_full_least:.4g} rad/s, zeta = "
            f"{first.zeta_full_least:.3g}) is "
            + ("the hydraulic mode." if abs(first.omega_full_least - first.omega_full)
               <= 1e-9 * abs(first.omega_full) else
               f"another mode, not the hydraulic one (zeta_full = {first.zeta_full:.3g} "
               "there): the loop fails before the hydraulic mode loses its damping."))
    else:
        out.append(f"Through a p1 loop of bandwidth {bw:.4g} rad/s on valve 1 the full "
                   "model is stable at every K_a of the table.")
    return tuple(out)
