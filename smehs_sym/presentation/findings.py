"""The report's key findings: one sentence each, generated from the studies' numbers.

The summary at the top of the report (:func:`smehs_sym.presentation.document.write_report`)
lists these sentences, each with a link to the section (and figure) it comes from; a
study that did not give the number gives no sentence rather than a made-up one.
"""

from __future__ import annotations

import math

from smehs_sym.energy.pareto import ParetoStudy
from smehs_sym.linear.linearize import KA_UNIT
from smehs_sym.paper.constants import PAPER_RESULTS
from smehs_sym.paper.controllers import CONTROLLERS
from smehs_sym.paper.damping_study import DampingStudy
from smehs_sym.paper.experiments import ControllerOutcome, PaperExperiments
from smehs_sym.paper.monte_carlo import VARIANTS, MonteCarloStudy
from smehs_sym.presentation.monte_carlo import claim_rows
from smehs_sym.presentation.parameter_docs import shared_doc

TOPICS = ("damping", "load drop", "tracking", "energy", "Monte-Carlo")
"""The topics of the summary, in the order it lists them."""


def _g(value: float, digits: int = 3) -> str:
    return f"{value:.{digits}g}" if math.isfinite(value) else "n/a"


def _pct(value: float, base: float) -> str:
    if not (math.isfinite(value) and math.isfinite(base)) or base == 0.0:
        return "n/a"
    return f"{100 * (value / base - 1):+.2g} %"


def damping_finding(study: DampingStudy) -> str | None:
    """ω_h and ζ_h of the hydraulic mode at K_a = 0 and at the largest K_a studied.

    Parameters
    ----------
    study : DampingStudy
        The damping study at the paper's operating point.

    Returns
    -------
    str or None
        The sentence (ω in rad/s, decay rate ζω in 1/s), or None without a K_a = 0 row
        and a K_a > 0 row.
    """
    base = next((r for r in study.rows if r.ka == 0.0), None)
    with_ads = [r for r in study.rows if r.ka != 0.0]
    if base is None or not with_ads:
        return None
    big = max(with_ads, key=lambda r: abs(r.added_mass))
    faster = big.decay_dae > base.decay_dae * (1 + 1e-9)
    return (f"Ideal ADS (K_a = {big.ka:.3g} {KA_UNIT}, an added mass of "
            f"{big.added_mass:.3g} kg) moves the hydraulic mode from omega_h = "
            f"{base.omega_dae:.4g} to {big.omega_dae:.4g} rad/s and zeta_h from "
            f"{base.zeta_dae:.3g} to {big.zeta_dae:.3g}; the decay rate zeta*omega goes "
            f"from {base.decay_dae:.4g} to {big.decay_dae:.4g} 1/s "
            f"({_pct(big.decay_dae, base.decay_dae)})"
            + (": oscillations die out faster." if faster else
               ": it acts as an added mass, not as added damping."))


def _by_name(data: PaperExperiments, name: str) -> ControllerOutcome | None:
    return next((c for c in data.controllers if c.name == name), None)


def _overshoot_mm(c: ControllerOutcome | None, with_ads: bool) -> float:
    if c is None:
        return math.nan
    o = c.with_ads if with_ads else c.without_ads
    return o.metrics.max_overshoot * 1e3 if o.metrics is not None else math.nan


@shared_doc
def load_drop_finding(data: PaperExperiments) -> str | None:
    """Overshoot after the load drop of section 5.3: BSTDNDO, cascade and the plant alone.

    {{paper_experiments}}

    Returns
    -------
    str or None
        The sentence (overshoot in mm), or None without a BSTDNDO run.
    """
    bst, cas = _by_name(data, "bstdndo"), _by_name(data, "cascade")
    if bst is None:
        return None
    alone = next((o.plant_alone.first_swing * 1e3 for o in (bst.without_ads, bst.with_ads)
                  if o.plant_alone is not None), math.nan)
    parts = [f"BSTDNDO {_g(_overshoot_mm(bst, True))} mm with ADS and "
             f"{_g(_overshoot_mm(bst, False))} mm without"]
    if cas is not None:
        parts.append(f"the cascade {_g(_overshoot_mm(cas, True))} mm with ADS and "
                     f"{_g(_overshoot_mm(cas, False))} mm without")
    parts.append(f"the plant alone (valves frozen) {_g(alone)} mm first swing")
    failed = [c.label for c in (bst, cas) if c is not None
              and (c.with_ads.metrics is None or c.without_ads.metrics is None)]
    tail = (f" (no number where a run failed or did not settle: {', '.join(failed)})"
            if failed else "")
    paper = next(p for p in PAPER_RESULTS if p.metric == "max overshoot")
    return ("Load drop of section 5.3, max overshoot: " + "; ".join(parts)
            + f" (the paper: {paper.proposed:g} {paper.unit} with ADS, {paper.baseline:g} "
            f"{paper.unit} without){tail}.")


@shared_doc
def tracking_finding(data: PaperExperiments) -> str | None:
    """The max tracking error of the proposed controller against the baseline's.

    {{paper_experiments}}

    Returns
    -------
    str or None
        The sentence (mm, with the paper's numbers), or None without that row.
    """
    r = next((r for r in data.rows if r.metric == "max tracking error"), None)
    if r is None:
        return None
    others = [f"{c.label} {_g(c.tracking.metrics.max_abs_error * 1e3)} mm"
              for c in data.controllers
              if c.label not in (r.proposed_label, r.baseline_label)
              and c.tracking.metrics is not None]
    return (f"Tracking (section 5.2), max error: {r.proposed_label} "
            f"{_g(r.ours_proposed)} {r.unit} against {r.baseline_label} "
            f"{_g(r.ours_baseline)} {r.unit} ({_g(r.ours_change_percent, 2)} %; the paper: "
            f"{r.paper_proposed:g} against {r.paper_baseline:g} {r.unit}, "
            f"{r.paper_change_percent:g} %)"
            + (f"; {', '.join(others)}" if others else "") + ".")


def energy_finding(study: ParetoStudy) -> str | None:
    """What ADS costs in supply energy for the first controller's load-drop runs.

    Parameters
    ----------
    study : ParetoStudy
        The energy study (K_a grid at one or more p2 set-points).

    Returns
    -------
    str or None
        The sentence (kJ per cycle, relative change), or None without a K_a = 0 run and
        a K_a > 0 run of the same controller, scenario and p2.
    """
    good = [p for p in study.points if not p.failure]
    for controller, scenario, p2 in dict.fromkeys((p.controller, p.scenario, p.p2_set)
                                                  for p in good):
        pts = sorted((p for p in good if (p.controller, p.scenario, p.p2_set)
                      == (controller, scenario, p2)), key=lambda p: p.ads_gain)
        if len(pts) < 2 or pts[0].ads_gain != 0.0:
            continue
        base, top = pts[0], pts[-1]
        return (f"Energy cost of ADS ({controller}, {scenario}, p2 {p2 / 1e5:g} bar): from "
                f"K_a = 0 to m_a = {top.added_mass:g} kg the supply energy per cycle goes "
                f"from {base.supply_energy / 1e3:.4g} to {top.supply_energy / 1e3:.4g} kJ "
                f"({_pct(top.supply_energy, base.supply_energy)}) and the oscillation "
                f"duration from {_g(base.oscillation_duration)} to "
                f"{_g(top.oscillation_duration)} s.")
    return None


def monte_carlo_finding(study: MonteCarloStudy,
                        nominal: dict[str, tuple[float, float]] | None = None) -> str | None:
    """On how many uncertain rigs each of the paper's claims holds, and how many runs of
    each controller gave a number at all.

    Parameters
    ----------
    study : MonteCarloStudy
        The Monte-Carlo study.
    nominal : dict, optional
        Metric -> (proposed, baseline) on the nominal rig, display units.

    Returns
    -------
    str or None
        The sentence, or None if no claim could be compared.
    """
    rows = claim_rows(study, nominal)
    if not rows:
        return None
    held = [f"{claim} holds on {share} of {total} rigs"
            for claim, _p, _n, _mc, share, total in rows if total]
    none = [claim for claim, *_rest, total in rows if not total]
    if none:
        held.append(f"no rig gave both numbers for {', '.join(none)}")
    runs = []
    for name in study.settings.controllers:
        n = sum(1 for r in study.rows if r["controller"] == name) * len(VARIANTS)
        runs.append(f"{CONTROLLERS[name].label} {n - len(study.failures(name))} of {n}")
    return (f"Monte-Carlo over {study.settings.runs} uncertain rigs with the rig effects: "
            + "; ".join(held) + "; runs that gave a number: " + ", ".join(runs) + ".")
