"""Sentences generated from numbers: what the damping study shows.

The computing modules return data only; the words that state which of the paper's
relations hold are written here from those data, so they cannot go stale (the
experiments' sentences: :mod:`smehs_sym.presentation.experiment_narrative`).
"""

from __future__ import annotations

import math

from smehs_sym.linear.linearize import KA_UNIT
from smehs_sym.paper.damping_study import (
    DISAGREEMENT,
    DampingStudy,
    StrokeStudy,
    relative_difference,
)


def _pct(x: float) -> str:
    return f"{100 * x:+.3g} %"


def conclusions(study: DampingStudy, stroke: StrokeStudy | None = None) -> tuple[str, ...]:
    """Sentences stating which of the paper's relations hold, computed from the data.

    Parameters
    ----------
    study : DampingStudy
        The damping study (:func:`smehs_sym.paper.damping_study.damping_study`).
    stroke : StrokeStudy or None
        The stroke study; None leaves out the sentence on where ω_h is lowest.

    Returns
    -------
    tuple of str
        Sentences on K_c, the agreement of the exact routes, whether eqs. (9), (10),
        (13)–(16) hold within the disagreement threshold, and (with ``stroke``) the
        position of the lowest ω_h; numbers in SI units.
    """
    rows = study.rows
    base = next((r for r in rows if r.ka == 0.0), None)
    out = []
    m = study.coefficients.m
    c = study.coefficients
    out.append(
        f"K_c fed to eq. (10) and to the sympy closed form is valve 1's exact "
        f"flow-pressure coefficient at the operating point, K_c = {c.K_c:.4g} m^3/(s*Pa) "
        f"(null leakage K_c0 = {study.operating_point.rig.valve_null_pressure_coefficient:.3g}"
        f" included); b = {c.b:.4g} N*s/m, V1 = {c.V_1:.4g} m^3."
    )
    # Internal consistency of the three exact routes.
    worst = max(max(abs(relative_difference(getattr(r, a), r.omega_dae)),
                    abs(relative_difference(getattr(r, z), r.zeta_dae)))
                for r in rows for a, z in (("omega_sympy", "zeta_sympy"),
                                           ("omega_reduced", "zeta_reduced")))
    out.append(
        f"The sympy closed form, the python-control reduced model and the ideal-ADS DAE "
        f"agree to {worst:.2g} (largest relative difference of omega, zeta over K_a)."
    )
    if base is not None:
        d9 = relative_difference(base.omega_eq15, base.omega_dae)
        out.append(
            f"Eq. (9) gives omega_h = {base.omega_eq15:.4g} rad/s; the reduced model gives "
            f"{base.omega_dae:.4g} rad/s ({_pct(d9)}): eq. (9) "
            + (f"holds within {DISAGREEMENT:.0%}" if abs(d9) <= DISAGREEMENT
               else f"does not hold (beyond {DISAGREEMENT:.0%})")
            + " (it omits the b*K_c/A1^2 term of the closed form)."
        )
        b0 = study.without_friction[rows.index(base)]
        d10 = relative_difference(base.zeta_eq16, base.zeta_dae)
        d10_b0 = relative_difference(study.zeta_eq10_without_friction, b0[1])
        holds, holds_b0 = abs(d10) <= DISAGREEMENT, abs(d10_b0) <= DISAGREEMENT
        verdict = ("holds with the model's friction and under assumption 1 (b = 0)"
                   if holds and holds_b0 else
                   "holds only under assumption 1 (b = 0)" if holds_b0 else
                   "holds with the model's friction but not with b = 0" if holds else
                   "does not hold, with or without friction")
        out.append(
            f"Eq. (10) gives zeta_h = {base.zeta_eq16:.4g}; the reduced model gives "
            f"{base.zeta_dae:.4g} ({_pct(d10)}); with b = 0 the model gives {b0[1]:.4g} "
            f"against eq. (10)'s {study.zeta_eq10_without_friction:.4g} ({_pct(d10_b0)}): "
            f"eq. (10) {verdict} (agreement within {DISAGREEMENT:.0%})."
        )
    with_ads = [r for r in rows if r.ka != 0.0]
    if base is not None and with_ads:
        big = max(with_ads, key=lambda r: abs(r.added_mass))
        ratio_w = big.omega_dae / base.omega_dae
        sqrt_w = math.sqrt(m / (m + big.added_mass))
        printed_w = m / (m + big.added_mass)
        d_sqrt = relative_difference(sqrt_w, ratio_w)
        d_printed = relative_difference(printed_w, ratio_w)

        def fits(d: float) -> str:
            return "holds" if abs(d) <= DISAGREEMENT else "does not hold"

        out.append(
            f"At K_a = {big.ka:.4g} {KA_UNIT} (m_a = {big.added_mass:.4g} kg) the model's "
            f"omega_h3/omega_h = {ratio_w:.6g}: sqrt(m/(m+m_a)) = {sqrt_w:.6g} "
            f"({_pct(d_sqrt)}, {fits(d_sqrt)}); the printed m/(m+K_a) of eq. (15) = "
            f"{printed_w:.6g} ({_pct(d_printed)}, {fits(d_printed)}; agreement within "
            f"{DISAGREEMENT:.0%})."
        )
        b0, b0_base = study.without_friction[rows.index(big)], study.without_friction[
            rows.index(base)]
        ratio_z0 = b0[1] / b0_base[1]
        sqrt_z = math.sqrt((m + big.added_mass) / m)
        d_sqrt_z = relative_difference(sqrt_z, ratio_z0)
        d16 = relative_difference((m + big.added_mass) / m, ratio_z0)
        out.append(
            f"With b = 0, zeta_h3/zeta_h = {ratio_z0:.6g} at m_a = {big.added_mass:.4g} kg; "
            f"sqrt((m+m_a)/m) = {sqrt_z:.6g} ({_pct(d_sqrt_z)}, {fits(d_sqrt_z)}); the "
            f"printed (m+K_a)/m of eq. (16) = {(m + big.added_mass) / m:.6g} "
            f"({_pct(d16)}, {fits(d16)})."
        )
        ratio_z = big.zeta_dae / base.zeta_dae
        out.append(
            f"With the model's b = {c.b:.4g} N*s/m the ideal ADS changes zeta_h by "
            f"{_pct(ratio_z - 1)} at m_a = {big.added_mass:.4g} kg "
            f"({'lower' if ratio_z < 1 else 'higher'} damping ratio), and the decay rate "
            f"zeta*omega goes from {base.decay_dae:.4g} to {big.decay_dae:.4g} 1/s "
            f"({_pct(big.decay_dae / base.decay_dae - 1)})"
            + (": the ideal ADS acts as an added mass; it does not make oscillations die "
               "out faster." if big.decay_dae <= base.decay_dae * (1 + 1e-9) else ".")
        )
        d13 = relative_difference(big.omega_eq13, big.omega_dae)
        d14 = relative_difference(big.zeta_eq14, big.zeta_dae)
        out.append(
            f"Eq. (13) read literally (omega_h3 on both sides) gives "
            f"{big.omega_eq13:.4g} at m_a = {big.added_mass:.4g} kg against the model's "
            f"{big.omega_dae:.4g} rad/s ({_pct(d13)}, {fits(d13)}); eq. (14) as printed "
            f"gives {big.zeta_eq14:.3g} against {big.zeta_dae:.3g} ({_pct(d14)}, "
            f"{fits(d14)}). (Read literally, (13) yields a fourth root, not a frequency, "
            "and (14) is not dimensionless: misprints, see docs/deviations.md.)"
        )
        bw_hz = study.pressure_bandwidth / (2 * math.pi)
        unstable = [r for r in rows if not r.full_stable]
        full_txt = ", ".join(f"m_a = {r.added_mass:.4g} kg: omega = {r.omega_full:.4g} rad/s, "
                             f"zeta = {r.zeta_full:.3g}" for r in rows)
        other = [r for r in rows
                 if abs(r.zeta_full_least - r.zeta_full) > 1e-9 * abs(r.zeta_full)]
        least_txt = (
            " The least damped pair of the full loop is then another mode (the p2-loop/"
            "valve mode): " + ", ".join(
                f"m_a = {r.added_mass:.4g} kg: omega = {r.omega_full_least:.4g} rad/s, "
                f"zeta = {r.zeta_full_least:.3g}" for r in other) + "."
            if other else "")
        out.append(
            f"Realised through valve 2 (full model, p2 loop of {bw_hz:.4g} Hz), hydraulic "
            f"mode: {full_txt}.{least_txt} "
            + ("The closed loop is unstable for m_a = "
               + ", ".join(f"{r.added_mass:.4g}" for r in unstable) + " kg"
               + (" (not in the hydraulic mode, which stays damped)."
                  if all(r.zeta_full > 0 for r in unstable) else ".")
               if unstable else "The closed loop is stable for all K_a listed.")
        )
        more = base.zeta_full > base.zeta_dae
        out.append(
            f"At K_a = 0 the full model with the finite p2 loop gives zeta = "
            f"{base.zeta_full:.3g} against {base.zeta_dae:.3g} with p2 held exactly"
            + (": the meter-out chamber's compliance behind a finite-bandwidth pressure "
               "regulator acts as a damper, so the realised ADS's damping comes from the "
               "valve-2 pressure loop, not from the added mass." if more else ".")
        )
    if stroke is not None:
        lo, hi = stroke.search_range

        def where(x: float) -> str:
            if min(abs(x - lo), abs(x - hi)) < 1e-6 * (hi - lo):
                return "at the end of the range searched"
            return "inside the stroke"

        out.append(
            f"Over the stroke ({lo:.4g} to {hi:.4g} m), the single-chamber omega_h (p2 "
            f"held) is lowest at x_L = {stroke.min_single_position:.4g} m "
            f"({stroke.min_single_omega:.4g} rad/s, {where(stroke.min_single_position)}); "
            f"the two-chamber omega is lowest at x_L = {stroke.min_two_position:.4g} m "
            f"({stroke.min_two_omega:.4g} rad/s, {where(stroke.min_two_position)})."
        )
    return tuple(s for s in out if s)
