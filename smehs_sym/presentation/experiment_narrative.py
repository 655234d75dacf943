"""Sentences generated from the numbers of the paper's experiments.

:func:`explain` says how our numbers compare with the paper's, which controller tracks
best and what sets it apart, what each does after the load drop next to what the plant
alone does, which runs are not numbers (unstable or failed), how the loops fare under
plant/model mismatch, and why the numbers may differ from the paper's. Every figure in a
sentence is read from :class:`~smehs_sym.paper.experiments.PaperExperiments`.
"""

from __future__ import annotations

import math

import numpy as np

from smehs_sym.loop.tuning import TuningResult
from smehs_sym.paper.experiments import (
    OVERSHOOT_LEVEL,
    ComparisonRow,
    ControllerOutcome,
    PaperExperiments,
)
from smehs_sym.presentation.parameter_docs import shared_doc

OVERSHOOT_TARGET_RATIO = 1.6
"""The design target: overshoot after the drop at most this many times the plant's own
first swing (issue 10)."""
DURATION_TARGET = 0.25
"""The design target of the oscillation duration (±1 mm), s."""
EXCURSION_TARGET = 5e-3
"""The design target: u1 beyond ±0.5 towards the overshoot for at most this long, s."""
LAG_SHARE = 0.02
"""A lag (sampling, sensing, valve) is named as a reason for the gap between design and
rig when it exceeds this share of the design's time to peak."""
SAMPLING_SHARE = 0.1
"""η_i2·Ts above which the sampling is named as a reason (the design is continuous)."""


def _verdict(r: ComparisonRow) -> str:
    ours, theirs = r.ours_change_percent, r.paper_change_percent
    if not math.isfinite(ours):
        return "cannot be compared (our baseline is zero)"
    if abs(ours) < 0.5:
        return "shows no difference where the paper reports one"
    if (ours > 0) != (theirs > 0):
        return "disagrees with the paper in direction"
    if abs(ours) > 2 * abs(theirs):
        return "agrees with the paper in direction, with a larger change"
    if abs(ours) < 0.5 * abs(theirs):
        return "agrees with the paper in direction, with a smaller change"
    return "agrees with the paper in direction and roughly in size"


def row_sentence(r: ComparisonRow) -> str:
    """One of the paper's rows: ours, the paper's, and the verdict.

    Parameters
    ----------
    r : ComparisonRow
        One row of the comparison with the paper (a metric, its unit, ours and the
        paper's for the proposed and the baseline controller).

    Returns
    -------
    str
        The sentence, values in the row's unit and changes in %, with the verdict.
    """
    return (f"{r.metric}: ours {r.ours_proposed:.3g} vs {r.ours_baseline:.3g} {r.unit} "
            f"({r.proposed_label} vs {r.baseline_label}, {r.ours_change_percent:+.1f} %), "
            f"paper {r.paper_proposed:g} vs {r.paper_baseline:g} {r.unit} "
            f"({r.paper_change_percent:+.1f} %): {_verdict(r)}.")


@shared_doc
def tracking_sentence(data: PaperExperiments) -> str:
    """Who tracks best in §5.2, by how much, and the loop speeds beside it.

    {{paper_experiments}}

    Returns
    -------
    str
        The best max tracking error (mm) against the others', the slowest loop mode's
        decay rate per controller (1/s) and where the best one's error peaks; a sentence
        saying no loop held if none did.
    """
    good = [c for c in data.controllers if c.tracking.metrics is not None]
    if not good:
        return "Tracking (§5.2): no controller's loop held in this experiment."
    ranked = sorted(good, key=lambda c: c.tracking.metrics.max_abs_error)
    best = ranked[0]
    err = {c.name: c.tracking.metrics.max_abs_error * 1e3 for c in good}
    others = ", ".join(f"{c.label} {err[c.name]:.3g} mm" for c in ranked[1:])
    rates = {c.name: c.loop_decay_rate for c in good if math.isfinite(c.loop_decay_rate)}
    speeds = ", ".join(f"{c.label} {rates[c.name]:.3g} 1/s" for c in ranked
                       if c.name in rates)
    why = f"; slowest loop mode at mid-stroke: {speeds}" if speeds else ""
    where = _where_the_error_peaks(best)
    if where:
        why += f"; {best.label}'s largest error comes {where}"
    tuned = {t.controller_name for t in data.tuning}
    effort = (f" (each tuned with {data.settings.tune_budget} evaluations)"
              if tuned else " (untuned default gains)")
    return (f"Tracking (§5.2): {best.label} follows the reference best, max error "
            f"{err[best.name]:.3g} mm against {others}{effort}{why}.")


def _where_the_error_peaks(c: ControllerOutcome) -> str:
    """When the tracking error peaks, and what the reference does then (from the run)."""
    run, m = c.tracking.run.result, c.tracking.metrics
    if run is None or m is None:
        return ""
    t, x_d = run.time, run.signal("x_d")
    v = np.gradient(x_d, t)
    a = np.gradient(v, t)
    k = int(np.argmin(np.abs(t - m.time_of_max)))
    fv = abs(v[k]) / max(float(np.max(np.abs(v))), 1e-30)
    fa = abs(a[k]) / max(float(np.max(np.abs(a))), 1e-30)
    kind = ("a lag behind the reference's velocity" if fv > 0.8 else
            "a lag behind its acceleration" if fa > 0.8 else
            "between the two")
    return (f"at t = {m.time_of_max:.3g} s, where x_d moves at {fv:.0%} of its top speed "
            f"and accelerates at {fa:.0%} of its peak ({kind})")


def _alone(c: ControllerOutcome) -> float:
    for o in (c.without_ads, c.with_ads):
        if o.plant_alone is not None:
            return o.plant_alone.first_swing
    return math.nan


@shared_doc
def load_drop_sentences(data: PaperExperiments) -> list[str]:
    """Each controller after the drop, next to what the plant alone does.

    {{paper_experiments}}

    Returns
    -------
    list of str
        The plant alone's first swing (mm), one sentence per controller (overshoot mm,
        ratio to the plant alone, settling time s, without and with ADS), how long u1
        stayed towards the overshoot (ms), and BSTDNDO's design sentence and target
        verdicts.
    """
    out = []
    alone = [_alone(c) for c in data.controllers if math.isfinite(_alone(c))]
    if alone:
        span = (f"{min(alone) * 1e3:.3g}" if f"{min(alone) * 1e3:.3g}" ==
                f"{max(alone) * 1e3:.3g}" else
                f"{min(alone) * 1e3:.3g}-{max(alone) * 1e3:.3g}")
        out.append(
            f"After the 50 kN -> 0 drop the plant alone (both valves frozen at their "
            f"commands before the drop) swings {span} mm within about "
            f"{data.controllers[0].without_ads.plant_alone.time_of_first_swing * 1e3:.0f} ms"
            if data.controllers[0].without_ads.plant_alone is not None else
            f"After the drop the plant alone swings {min(alone) * 1e3:.3g} mm")
        out[-1] += (": that first swing is the chambers' compressibility and the mass, "
                    "before any valve can act.")
    for c in data.controllers:
        parts = []
        for label, o in (("without ADS", c.without_ads), ("with ADS", c.with_ads)):
            if o.metrics is None:
                parts.append(f"{label} {o.run.status} ({o.run.reason})")
                continue
            settled = ("" if o.metrics.settled else ", not settled by the end of the run")
            parts.append(f"{label} {o.metrics.max_overshoot * 1e3:.3g} mm "
                         f"({o.overshoot_ratio:.2f} x the plant alone), within ±"
                         f"{o.metrics.band * 1e3:g} mm after "
                         f"{o.metrics.oscillation_duration:.3g} s{settled}")
        out.append(f"{c.label}: " + "; ".join(parts) + ".")
    dwell = [(c.label, c.without_ads.u1_excursion.longest) for c in data.controllers
             if c.without_ads.u1_excursion is not None]
    if dwell:
        out.append(
            f"u1 stayed beyond {OVERSHOOT_LEVEL:g} towards the overshoot after the drop "
            "(without ADS) for " + ", ".join(f"{t * 1e3:.0f} ms ({label})"
                                             for label, t in dwell)
            + f"; the design target is at most {EXCURSION_TARGET * 1e3:.0f} ms.")
    b = next((c for c in data.controllers if c.name == "bstdndo"), None)
    if b is not None:
        verdicts = []
        for label, o in (("without ADS", b.without_ads), ("with ADS", b.with_ads)):
            if o.metrics is None:
                verdicts.append(f"{label}: no number (the run is {o.run.status})")
                continue
            met = (o.overshoot_ratio <= OVERSHOOT_TARGET_RATIO
                   and o.metrics.oscillation_duration <= DURATION_TARGET
                   and o.metrics.settled)
            verdicts.append(f"{label}: {'met' if met else 'not met'}")
        sentence = design_sentence(data)
        if sentence:
            out.append(sentence)
        out.append(f"BSTDNDO's load-drop targets (overshoot <= {OVERSHOOT_TARGET_RATIO:g} x "
                   f"the plant alone, ±1 mm within {DURATION_TARGET:g} s): "
                   + "; ".join(verdicts) + ".")
    return out


def _limited_time(result, start: float, window: float, signal: str, low: float,
                  high: float) -> float:
    """How long ``signal`` sat at (within 0.1 % of) ``low`` or ``high`` in
    [start, start + window], s."""
    if result is None or (signal not in result.diagnostic_names
                          and signal not in ("u1", "u2")):
        return 0.0
    t = result.time[:-1]
    v = result.signal(signal)[:t.size]
    inside = (t >= start) & (t <= start + window)
    margin = 1e-3 * (high - low)
    hit = inside & ((v <= low + margin) | (v >= high - margin))
    return float(np.count_nonzero(hit)) * result.sample_time


def design_caveats(data: PaperExperiments, c: ControllerOutcome) -> list[str]:
    """What separates the rig from the design's linear error dynamics, chosen from the
    numbers: limits hit after the step, and the lags the design leaves out.

    Parameters
    ----------
    data : PaperExperiments
        Gives the settings (Ts, nominal rig, step time).
    c : ControllerOutcome
        A controller with a ``design`` and its run without ADS.

    Returns
    -------
    list of str
        One clause per reason that applies (valve saturation, α2 at its limit,
        sampling, sensor lag, valve dynamics).
    """
    d, o, s = c.design, c.without_ads, data.settings
    window = 3 * d.time_of_peak
    out = []
    run = o.run.result
    valve = _limited_time(run, s.step_time, window, "u1", -1.0, 1.0)
    if valve > 0:
        out.append(f"valve 1 saturated for {valve * 1e3:.0f} ms of the first "
                   f"{window * 1e3:.0f} ms")
    rig = s.nominal
    pressure = _limited_time(run, s.step_time, window, "alpha2", rig.tank_pressure,
                             rig.supply_pressure)
    if pressure > 0:
        out.append(f"the desired p1 (alpha2) sat at tank or supply pressure for "
                   f"{pressure * 1e3:.0f} ms")
    ts = s.sample_time
    eta_ts = d.gain("eta_i2") * ts
    if eta_ts > SAMPLING_SHARE:
        out.append(f"sampling: eta_i2*Ts = {eta_ts:.2g} (the design is continuous)")
    sensing = 1.5 * ts
    if sensing > LAG_SHARE * d.time_of_peak:
        out.append(f"sensor lag: the load is seen through the second difference of x_L, "
                   f"about {sensing * 1e3:.2g} ms late against {d.time_of_peak * 1e3:.0f} "
                   "ms to the design's peak")
    lag = 1.0 / rig.meter_in_valve_natural_frequency
    if lag > LAG_SHARE * d.time_of_peak:
        out.append(f"valve 1's dynamics (1/omega_v = {lag * 1e3:.2g} ms, compensated to "
                   "first order only; the design takes the valve as static)")
    return out


def design_sentence(data: PaperExperiments) -> str:
    """What BSTDNDO's gains promise for the load drop, what the plant alone does, what
    the sampled loop on the rig delivers (as a ratio of the promise), and why they
    differ (:func:`design_caveats`).

    Parameters
    ----------
    data : PaperExperiments
        The experiments; the first controller with a ``design`` is described.

    Returns
    -------
    str
        One sentence ('' if no controller has a design).
    """
    c = next((c for c in data.controllers if c.design is not None), None)
    if c is None:
        return ""
    d, o = c.design, c.without_ads
    gains = ", ".join(f"{n} = {d.gain(n):.4g}" for n in ("k1", "k2", "k3", "eta_i2"))
    text = (f"As designed (the linear error dynamics of its gains, {gains} 1/s, "
            f"disturbance rates {d.disturbance_rates}), {c.label}'s error after the "
            f"{abs(d.load_change) / 1e3:.3g} kN load change would peak at "
            f"{d.peak * 1e3:.3g} mm {d.time_of_peak * 1e3:.0f} ms after it")
    alone = _alone(c)
    if math.isfinite(alone):
        text += f"; the plant alone swings {alone * 1e3:.3g} mm"
    if o.metrics is None:
        return text + f"; the loop on the rig is {o.run.status} ({o.run.reason})."
    ratio = o.metrics.max_overshoot / d.peak
    text += (f"; the sampled loop on the rig (without ADS) overshoots "
             f"{o.metrics.max_overshoot * 1e3:.3g} mm, {ratio:.2f} x the promise")
    caveats = design_caveats(data, c)
    if abs(ratio - 1.0) < 0.05:
        return text + " (the design holds)" + (
            f"; its assumptions are strained by {'; '.join(caveats)}." if caveats else ".")
    if not caveats:
        return text + "; none of the design's assumptions is visibly broken in this run."
    size = "larger" if ratio > 1 else "smaller"
    beyond = (" (with a valve at its limit the loop is no longer the linear design, and "
              "the chambers' own stiffness bounds the error)"
              if ratio < 1 and caveats[0].startswith("valve 1 saturated") else "")
    return (text + f"; the rig's error is {size} than the design's{beyond}. What the "
            f"design leaves out here: {'; '.join(caveats)}.")


@shared_doc
def failure_sentences(data: PaperExperiments) -> list[str]:
    """Runs that are not reported as numbers, and why.

    {{paper_experiments}}

    Returns
    -------
    list of str
        One sentence per run whose status is not ``ok`` (empty if all are).
    """
    out = []
    for c in data.controllers:
        for label, run in (("tracking", c.tracking.run), ("damping without ADS",
                                                          c.without_ads.run),
                           ("damping with ADS", c.with_ads.run)):
            if run.status != "ok":
                out.append(f"{c.label}, {label}: {run.status}, not a number: {run.reason}.")
    return out


@shared_doc
def mismatch_sentence(data: PaperExperiments) -> str:
    """How the loops fare on rigs that differ from their model.

    {{paper_experiments}}

    Returns
    -------
    str
        Which loops failed on which mismatch case and the largest overshoot with ADS
        (mm) per controller; empty without mismatch rows.
    """
    if not data.mismatch:
        return ""
    bad = [m for m in data.mismatch
           if m.tracking.run.status != "ok" or m.with_ads.run.status != "ok"]
    worst = {}
    for m in data.mismatch:
        if m.with_ads.metrics is not None:
            value = m.with_ads.metrics.max_overshoot
            if value > worst.get(m.label, (0.0, ""))[0]:
                worst[m.label] = (value, m.case)
    text = ("Plant/model mismatch (" + ", ".join(sorted({m.case for m in data.mismatch}))
            + "): ")
    if not bad:
        text += "every loop held in both experiments"
    else:
        def status(m) -> str:
            return (m.tracking.run.status if m.tracking.run.status != "ok"
                    else m.with_ads.run.status)

        text += "; ".join(f"{m.label} on '{m.case}' is {status(m)}" for m in bad)
    if worst:
        text += "; the largest overshoot with ADS: " + ", ".join(
            f"{label} {v * 1e3:.3g} mm ({case})" for label, (v, case) in worst.items())
    return text + "."


@shared_doc
def ads_sentence(data: PaperExperiments) -> str:
    """What ADS changes for BSTDNDO, with the reason where it changes little.

    {{paper_experiments}}

    Returns
    -------
    str
        The change in BSTDNDO's max overshoot with ADS (%), with the reason when it is
        less than 0.5 %; empty when the comparison has no finite overshoot row.
    """
    rows = {r.metric: r for r in data.rows}
    r = rows.get("max overshoot")
    if r is None or not math.isfinite(r.ours_change_percent):
        return ""
    if r.ours_change_percent > -0.5:
        return (f"ADS (K_a = {data.settings.ads_gain:.4g} Pa*s^2/m) changes BSTDNDO's "
                f"overshoot by {r.ours_change_percent:+.1f} %: the first swing is over "
                "before the meter-out pressure loop can raise p2, and after it the "
                "position loop itself damps the motion; try other K_a (--ka) or see the "
                "damping tables for the linear prediction.")
    return (f"ADS (K_a = {data.settings.ads_gain:.4g} Pa*s^2/m) lowers BSTDNDO's overshoot "
            f"by {-r.ours_change_percent:.1f} %.")


@shared_doc
def differ_sentence(data: PaperExperiments) -> str:
    """Why our numbers may differ from the paper's.

    {{paper_experiments}}

    Returns
    -------
    str
        What the paper does not give and what this run assumed instead (reference
        signals, K_a in Pa·s²/m, settling band in mm).
    """
    s = data.settings
    return (
        "Why the numbers may differ from the paper's: it does not give its reference "
        f"signals (ours: {s.tracking_description}; {s.damping_description}), nor the "
        "rig parameters beyond Table 1 (bulk modulus, dead volumes, friction, valve "
        "dynamics are documented defaults here), nor the meter-out regulator, the SMC "
        f"law and gains, K_a (ours {s.ads_gain:.4g} Pa*s^2/m), or how it measured "
        f"'oscillation' and 'overshoot' (ours: ±{s.settling_band * 1e3:g} mm band, max "
        "|x_L - x_d| after the step); the simulation has no sensor noise or valve "
        "nonlinearity beyond the orifice law unless configured, and the plant equals "
        "the controllers' model unless a mismatch case or --plant-params says otherwise.")


def tuning_criterion_sentence(tuning: tuple[TuningResult, ...]) -> str:
    """Which criterion the tuner applied and, per controller, how many of its evaluated
    gain sets were rejected and by which check (counted from the tuning record).

    Parameters
    ----------
    tuning : tuple of TuningResult
        The tuning records of the controllers (not empty; the first one's criterion
        is named).

    Returns
    -------
    str
        The criterion and, per controller, the rejected gain sets of its evaluations
        by check.
    """
    criterion = tuning[0].criterion
    if criterion is None:
        head = ("Tuning criterion: tracking error alone (no admissibility check; a "
                "limit-cycling gain set may win)")
    else:
        head = f"Tuning criterion (the same for every controller): {criterion.describe()}"
    if tuning[0].realistic is not None:
        head += f"; {tuning[0].realistic.describe()}"
    parts = []
    for t in tuning:
        counts = t.rejection_counts()
        why = ", ".join(f"{counts[k]} {k}" for k in counts if k != "rejected" and counts[k])
        parts.append(f"{t.controller_name} {counts['rejected']} of {len(t.evaluations)} "
                     "rejected" + (f" ({why})" if why else "")
                     + ("" if t.found_admissible else
                        ", none admissible: its start gains are kept"))
    return f"{head}. Rejected: " + "; ".join(parts) + "."


@shared_doc
def tuning_sentences(data: PaperExperiments) -> list[str]:
    """The tuning criterion and the gains each controller ended with.

    {{paper_experiments}}

    Returns
    -------
    list of str
        The criterion sentence and the gains each controller ended with (max error in
        mm before and after); one sentence saying tuning was not run otherwise.
    """
    tuning = data.tuning
    if not tuning:
        return ["Tuning: not run (default gains; give every controller the same tune "
                "budget to compare fairly)."]
    return [tuning_criterion_sentence(tuning),
            "Tuning: " + "; ".join(
                f"{t.controller_name} over {', '.join(t.gain_names)}: "
                + ", ".join(f"{n} = {g:.4g}" for n, g in zip(t.gain_names, t.best_gains))
                + f" (max error {t.initial_objective * 1e3:.3g} -> "
                f"{t.best_objective * 1e3:.3g} mm in {len(t.evaluations)} evaluations)"
                for t in tuning) + "."]


@shared_doc
def explain(data: PaperExperiments) -> tuple[str, ...]:
    """All sentences of the experiments, in reading order.

    {{paper_experiments}}

    Returns
    -------
    tuple of str
        The non-empty sentences: the comparison rows, tracking, load drop, ADS,
        failures, mismatch, why numbers differ, tuning.
    """
    out = [row_sentence(r) for r in data.rows]
    out.append(tracking_sentence(data))
    out += load_drop_sentences(data)
    out.append(ads_sentence(data))
    out += failure_sentences(data)
    out.append(mismatch_sentence(data))
    out.append(differ_sentence(data))
    out += tuning_sentences(data)
    return tuple(s for s in out if s)
