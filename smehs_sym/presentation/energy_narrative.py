"""Sentences generated from the numbers of the energy study
(:mod:`smehs_sym.energy.pareto`): the balance, what ADS and the p2 set-point cost under
each supply, and the Pareto fronts."""

from __future__ import annotations

from smehs_sym.energy.pareto import ParetoStudy
from smehs_sym.linear.ads_gain import KA_UNIT


def _rel(value: float, base: float) -> str:
    return f"{100 * (value / base - 1):+.3g} %" if base else "n/a"


def energy_conclusions(study: ParetoStudy) -> tuple[str, ...]:
    """Sentences on the energy cost of ADS, computed from the Pareto study's numbers.

    Parameters
    ----------
    study : ParetoStudy
        The study.

    Returns
    -------
    tuple of str
        One sentence each: how well the balance closes, failed runs, per controller,
        scenario and p2 what K_a buys in damping and costs in energy, the load-sensing
        fronts, the effect of p2, and what a constant-pressure supply makes of it.
    """
    out: list[str] = []
    supplies = [n for n, _ in study.supplies]
    ls = "load-sensing" if "load-sensing" in supplies else None
    cp = "constant" if "constant" in supplies else None
    good = [p for p in study.points if not p.failure]
    if good:
        worst = max(good, key=lambda p: p.relative_residual)
        out.append(
            f"The energy balance closes on every run to {worst.relative_residual:.2g} of "
            f"the supply energy at worst ({worst.controller}, {worst.scenario}, m_a = "
            f"{worst.added_mass:g} kg); the largest quadrature error estimate is "
            f"{max(p.integration_error for p in good):.2g}.")
    failed = [p for p in study.points if p.failure]
    if failed:
        out.append(f"{len(failed)} run(s) failed and are left out: " + "; ".join(
            f"{p.controller} m_a = {p.added_mass:g} kg ({p.failure[:80]})" for p in failed))
    groups = dict.fromkeys((p.controller, p.scenario, p.p2_set) for p in good)
    for controller, scenario, p2 in groups:
        pts = sorted(study.select(controller, scenario, p2), key=lambda p: p.ads_gain)
        pts = [p for p in pts if not p.failure]
        base = pts[0]
        if len(pts) < 2 or base.ads_gain != 0.0:
            continue
        top = pts[-1]
        head = (f"{controller}, {scenario}, p2 {p2 / 1e5:g} bar: from K_a = 0 to m_a = "
                f"{top.added_mass:g} kg (K_a = {top.ads_gain:.4g} {KA_UNIT}) the "
                f"oscillation duration goes from {base.oscillation_duration:.3g} to "
                f"{top.oscillation_duration:.3g} s and the max overshoot from "
                f"{base.max_overshoot * 1e3:.3g} to {top.max_overshoot * 1e3:.3g} mm")
        costs = ["the valve-2 edges' loss per cycle "
                 f"{_rel(top.meter_out_loss, base.meter_out_loss)}"]
        if ls:
            costs.append(f"the load-sensing input {base.inputs[ls] / 1e3:.4g} -> "
                         f"{top.inputs[ls] / 1e3:.4g} kJ per cycle "
                         f"({_rel(top.inputs[ls], base.inputs[ls])})")
        if cp:
            same = top.inputs[cp] == base.inputs[cp]
            costs.append(f"the constant-pressure input {'stays at' if same else 'goes to'} "
                         f"{top.inputs[cp] / 1e3:.4g} kJ per cycle")
        unsettled = [p for p in pts if not p.settled]
        tail = (f" ({len(unsettled)} of {len(pts)} runs do not settle within their "
                "window: those durations are lower bounds)" if unsettled else "")
        out.append(head + "; " + ", ".join(costs) + "." + tail)
        best = min(pts, key=lambda p: (p.oscillation_duration, p.max_overshoot))
        if not any(p.settled for p in pts):
            low = min(pts, key=lambda p: p.max_overshoot)
            out.append(
                "None of these runs settles, so their durations do not rank them; the "
                f"smallest overshoot, {low.max_overshoot * 1e3:.3g} mm, is at m_a = "
                f"{low.added_mass:g} kg"
                + (f", with {_rel(low.inputs[ls], base.inputs[ls])} load-sensing input "
                   "per cycle against K_a = 0." if ls else "."))
        elif best is base:
            out.append("K_a = 0 has the shortest oscillation of these runs: ADS does "
                       "not buy damping here, it only costs energy"
                       + (" under load sensing." if ls else "."))
        elif best.oscillation_duration >= base.oscillation_duration:
            # a tie on the sampled duration, broken by the overshoot: no K_a shortens it
            out.append(f"No K_a shortens the oscillation below K_a = 0's "
                       f"{base.oscillation_duration:.3g} s (m_a = {best.added_mass:g} kg "
                       f"ties it with {best.max_overshoot * 1e3:.3g} mm overshoot against "
                       f"{base.max_overshoot * 1e3:.3g} mm): ADS does not buy damping here"
                       + (", it only costs energy under load sensing." if ls else "."))
        elif ls:
            out.append(
                f"The shortest oscillation, {best.oscillation_duration:.3g} s "
                f"({_rel(best.oscillation_duration, base.oscillation_duration)}), is at "
                f"m_a = {best.added_mass:g} kg, with "
                f"{_rel(best.inputs[ls], base.inputs[ls])} load-sensing input per cycle "
                "against K_a = 0.")
    if ls:
        for controller, scenario in dict.fromkeys((c, s) for c, s, _ in groups):
            front = study.front(controller, scenario, ls)
            out.append(
                f"{controller}, {scenario}: the load-sensing Pareto front (energy, "
                "oscillation duration) holds " + ", ".join(
                    f"m_a = {p.added_mass:g} kg at {p.p2_set / 1e5:g} bar" for p in front)
                + ".")
        p2s = sorted({p.p2_set for p in good})
        if len(p2s) > 1:
            for controller, scenario in dict.fromkeys((c, s) for c, s, _ in groups):
                zero = {p.p2_set: p for p in study.select(controller, scenario)
                        if p.ads_gain == 0.0 and not p.failure}
                if p2s[0] in zero and p2s[-1] in zero:
                    a, b = zero[p2s[0]], zero[p2s[-1]]
                    out.append(
                        f"{controller}, {scenario}, K_a = 0: raising p2 from "
                        f"{p2s[0] / 1e5:g} to {p2s[-1] / 1e5:g} bar changes the "
                        f"load-sensing input per cycle by {_rel(b.inputs[ls], a.inputs[ls])}"
                        f" and the oscillation duration from {a.oscillation_duration:.3g} "
                        f"to {b.oscillation_duration:.3g} s.")
    if cp:
        exceeded = [p for p in good if p.flow_exceeded.get(cp)]
        if exceeded:
            out.append(
                f"In {len(exceeded)} of {len(good)} runs the valves draw more than the "
                "fixed pump delivers (the transients after the load steps): a "
                "constant-pressure supply needs an accumulator there (not modelled; it "
                "does not change the fixed pump's input energy).")
        constant = all(len({p.inputs[cp] for p in good if p.scenario == sc}) == 1
                       for sc in {p.scenario for p in good})
        drawn = [(p.supply_energy, q.supply_energy) for p in good for q in good
                 if p.ads_gain == 0.0 and q.controller == p.controller
                 and q.scenario == p.scenario and q.p2_set == p.p2_set and q.ads_gain > 0]
        if good and constant:
            moved = max((abs(b / a - 1) for a, b in drawn), default=0.0)
            out.append(
                "With the fixed pump at constant pressure the input energy per cycle of a "
                "scenario is the same for every K_a and p2; ADS changes only where the "
                f"loss goes: the valves draw up to {100 * moved:.2g} % more or less energy "
                "than at K_a = 0 and the pump's relief spills that much less or more.")
    return tuple(out)
