"""Tables and figures of the Bode study (:mod:`smehs_sym.paper.bode_study`)."""

from __future__ import annotations

import math

from matplotlib.figure import Figure

from smehs_sym.linear import linearize
from smehs_sym.linear.frequency import resonance_peak
from smehs_sym.paper.bode_study import BodeAnalysis
from smehs_sym.plant.operating_point import OperatingPoint
from smehs_sym.presentation.table import Table


def margins_table(analysis: BodeAnalysis) -> Table:
    """Gain/phase margins and bandwidths of the linearised closed loops.

    Parameters
    ----------
    analysis : BodeAnalysis
        The Bode study (:func:`smehs_sym.paper.bode_study.bode_study`); its
        loops' margins are tabulated.

    Returns
    -------
    Table
        ``margins``: one row per loop; sample time ms, gain margin (1 and dB), phase and gain
        crossovers Hz, phase margin deg, min |1+L|, bandwidth Hz, closed-loop stability.
    """
    rows = []
    for lp in analysis.loops:
        m = lp.margins
        rows.append((
            lp.name, m.sample_time * 1e3, m.gain_margin, m.gain_margin_db,
            m.phase_crossover / (2 * math.pi), m.phase_margin_deg,
            m.gain_crossover / (2 * math.pi), m.stability_margin,
            m.bandwidth / (2 * math.pi), m.closed_loop_stable,
        ))
    return Table(
        "margins",
        "Margins of the linearised sampled loop, broken at the meter-in valve command u1 "
        "(L = -u1_out/u1_in, meter-out pressure loop closed); bandwidth of x_d -> x_L",
        ("loop", "Ts [ms]", "gain margin [1]", "gain margin [dB]", "phase crossover [Hz]",
         "phase margin [deg]", "gain crossover [Hz]", "min |1+L| [1]",
         "bandwidth x_d->x_L [Hz]", "closed loop stable"),
        tuple(rows),
    )


def _chosen(margins) -> int | None:
    """Index in ``margins.gain_crossings`` of the reported gain crossover (or None)."""
    if not margins.gain_crossings or not math.isfinite(margins.gain_crossover):
        return None
    return min(range(len(margins.gain_crossings)),
               key=lambda k: abs(margins.gain_crossings[k] - margins.gain_crossover))


def crossing_sentences(analysis: BodeAnalysis) -> tuple[str, ...]:
    """What the gain crossovers of the margins table are, generated from the numbers.

    One sentence per loop: where |L| crosses 0 dB (every crossing, with its phase
    margin) and, when there are several, which one the table reports and why the
    reported crossover can jump between neighbouring gains; one more when two loops
    report crossings of different order (the crossover moved to another crossing).

    Parameters
    ----------
    analysis : BodeAnalysis
        The Bode study of :func:`smehs_sym.paper.bode_study.bode_study`.

    Returns
    -------
    tuple of str
        The sentences (empty when there are no loops).
    """
    out = []
    for lp in analysis.loops:
        m = lp.margins
        hz = [w / (2 * math.pi) for w in m.gain_crossings]
        if not hz:
            out.append(f"{lp.name}: |L| does not reach 1 below the Nyquist frequency "
                       "(no gain crossover, no phase margin).")
            continue
        if len(hz) == 1:
            out.append(f"{lp.name}: |L| crosses 0 dB once, at {hz[0]:.3g} Hz (phase margin "
                       f"{m.crossing_phase_margins_deg[0]:.3g} deg).")
            continue
        k = _chosen(m)
        listed = ", ".join(f"{f:.3g} Hz ({p:.3g} deg)"
                           for f, p in zip(hz, m.crossing_phase_margins_deg))
        out.append(
            f"{lp.name}: |L| crosses 0 dB {len(hz)} times, at {listed} (phase margins in "
            "brackets): past the first crossing a resonance lifts |L| above 1 again. The "
            f"table's gain crossover, {hz[k]:.3g} Hz, is the crossing whose phase margin "
            "is smallest in magnitude (python-control's rule)"
            + ("" if k == 0 else f", not the first one at {hz[0]:.3g} Hz")
            + "; when a gain moves another crossing's margin below it, the reported "
              "crossover jumps to that crossing: a real jump between crossings of the "
              "loop, not a numerical one.")
    loops = [lp for lp in analysis.loops if _chosen(lp.margins) is not None]
    for a, b in zip(loops, loops[1:]):
        ka, kb = _chosen(a.margins), _chosen(b.margins)
        if ka != kb:
            out.append(
                f"The gain crossover moves from {a.margins.gain_crossover / (2 * math.pi):.3g}"
                f" Hz ({a.name}) to {b.margins.gain_crossover / (2 * math.pi):.3g} Hz "
                f"({b.name}) because it is another 0 dB crossing (number {ka + 1} of "
                f"{len(a.margins.gain_crossings)}, then {kb + 1} of "
                f"{len(b.margins.gain_crossings)}), while the bandwidth of x_d -> x_L goes "
                f"from {a.margins.bandwidth / (2 * math.pi):.3g} to "
                f"{b.margins.bandwidth / (2 * math.pi):.3g} Hz.")
    return tuple(out)


def compliance_table(analysis: BodeAnalysis) -> Table:
    """Resonance of the dynamic compliance f_L → x_L without and with ideal ADS.

    Parameters
    ----------
    analysis : BodeAnalysis
        The Bode study; its compliance responses, plant alone and with ideal ADS.

    Returns
    -------
    Table
        ``compliance_resonance``: per model, K_a (Pa·s²/m), added mass kg, peak
        frequency Hz and peak compliance m/N.
    """
    rig = analysis.operating_point.rig
    rows = []
    f0, m0 = resonance_peak(analysis.compliance)
    rows.append(("full plant, valves held", 0.0, 0.0, f0, m0))
    for ka, fr in analysis.compliance_ads:
        f, m = resonance_peak(fr)
        rows.append(("ideal ADS (reduced model)", ka, linearize.added_mass(ka, rig), f, m))
    return Table(
        "compliance_resonance",
        "Resonance peak of the dynamic compliance f_L -> x_L at the paper's operating "
        "point (largest local maximum of |x_L/f_L| on the plotted grid)",
        ("model", f"K_a [{linearize.KA_UNIT}]", "added mass K_a*A2 [kg]",
         "peak frequency [Hz]", "peak compliance [m/N]"),
        tuple(rows),
    )


def tables(analysis: BodeAnalysis) -> list[Table]:
    """Every table of the Bode study: the loop margins, the compliance resonance.

    Parameters
    ----------
    analysis : BodeAnalysis
        The Bode study (margins and compliance are tabulated).

    Returns
    -------
    list of Table
        ``[margins_table, compliance_table]``.
    """
    return [margins_table(analysis), compliance_table(analysis)]


def _bode_axes(fig: Figure) -> tuple:
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
    ax_m.set_xscale("log")
    ax_m.set_yscale("log")
    ax_p.set_xlabel("frequency [Hz]")
    ax_p.set_ylabel("phase [deg]")
    ax_m.grid(True, which="both", alpha=0.3)
    ax_p.grid(True, which="both", alpha=0.3)
    return ax_m, ax_p


def _mark_hydraulic(ax_m, ax_p, analysis: BodeAnalysis) -> None:
    pair = analysis.hydraulic_poles
    if pair.size:
        f = abs(pair[0]) / (2 * math.pi)
        zeta = -pair[0].real / abs(pair[0])
        for ax in (ax_m, ax_p):
            ax.axvline(f, color="0.4", ls=":", lw=1)
        ax_m.annotate(f"hydraulic mode {f:.1f} Hz, zeta = {zeta:.3f}", (f, 0.02),
                      xycoords=("data", "axes fraction"), rotation=90, fontsize=7,
                      ha="right", va="bottom", color="0.3")


def _op_text(op: OperatingPoint) -> str:
    return (f"x_L = {op.position * 1e3:.0f} mm, f_L = {op.load_force / 1e3:.0f} kN, "
            f"p2 = {op.p2 / 1e5:.0f} bar (paper, section 5.3)")


def _finish(fig: Figure, ax_m, ax_p, analysis: BodeAnalysis, ylabel: str, title: str, *,
            legend_size: int = 7, mark_hydraulic: bool = True) -> Figure:
    """Label, legend and title a Bode figure (title + the operating point); mark the
    hydraulic mode unless told not to."""
    ax_m.set_ylabel(ylabel)
    if mark_hydraulic:
        _mark_hydraulic(ax_m, ax_p, analysis)
    ax_m.legend(fontsize=legend_size)
    ax_m.set_title(title + _op_text(analysis.operating_point), fontsize=9)
    return fig


def figure_valve(analysis: BodeAnalysis) -> Figure:
    """Bode diagram u1 → x_L.

    Parameters
    ----------
    analysis : BodeAnalysis
        The Bode study; its response ``valve_to_position`` is drawn.

    Returns
    -------
    Figure
        Magnitude (m per unit command) and phase (deg) over frequency (Hz).
    """
    fr = analysis.valve_to_position
    fig = Figure(figsize=(7.5, 6), layout="constrained")
    ax_m, ax_p = _bode_axes(fig)
    ax_m.plot(fr.frequency_hz, fr.magnitude, label=fr.name)
    ax_p.plot(fr.frequency_hz, fr.phase_deg, label=fr.name)
    return _finish(fig, ax_m, ax_p, analysis, "|x_L / u1| [m per unit command]",
                   "Valve command to rod position, ", legend_size=8)


def figure_compliance(analysis: BodeAnalysis) -> Figure:
    """Bode diagram of the dynamic compliance f_L → x_L, without and with ideal ADS.

    Parameters
    ----------
    analysis : BodeAnalysis
        The Bode study; its ``compliance`` responses, one per K_a.

    Returns
    -------
    Figure
        Magnitude (m/N) and phase (deg) over frequency (Hz), one line per K_a.
    """
    fig = Figure(figsize=(7.5, 6), layout="constrained")
    ax_m, ax_p = _bode_axes(fig)
    fr = analysis.compliance
    ax_m.plot(fr.frequency_hz, fr.magnitude, "k", lw=2, label=fr.name)
    ax_p.plot(fr.frequency_hz, fr.phase_deg, "k", lw=2)
    rig = analysis.operating_point.rig
    for ka, frk in analysis.compliance_ads:
        lab = (f"ideal ADS, K_a = {ka:.3g} {linearize.KA_UNIT} "
               f"(m_a = {linearize.added_mass(ka, rig):.0f} kg)")
        ax_m.plot(frk.frequency_hz, frk.magnitude, lw=1, label=lab)
        ax_p.plot(frk.frequency_hz, frk.phase_deg, lw=1)
    return _finish(fig, ax_m, ax_p, analysis, "|x_L / f_L| [m/N]", "Dynamic compliance, ")


def figure_loop(analysis: BodeAnalysis) -> Figure | None:
    """Bode diagram of the loop transfer at u1 and of the closed loop x_d → x_L.

    Parameters
    ----------
    analysis : BodeAnalysis
        The Bode study; the loop transfer of each of its ``loops``.

    Returns
    -------
    Figure or None
        The figure with the margins marked; None when the study has no loops.
    """
    if not analysis.loops:
        return None
    fig = Figure(figsize=(7.5, 6), layout="constrained")
    ax_m, ax_p = _bode_axes(fig)
    for lp in analysis.loops:
        line, = ax_m.plot(lp.loop.frequency_hz, lp.loop.magnitude,
                          label=f"loop L at u1, {lp.name}")
        ax_p.plot(lp.loop.frequency_hz, lp.loop.phase_deg, color=line.get_color())
        ax_m.plot(lp.tracking.frequency_hz, lp.tracking.magnitude, "--",
                  color=line.get_color(), label=f"closed loop x_d -> x_L, {lp.name}")
        m = lp.margins
        if math.isfinite(m.gain_crossover):
            ax_m.plot(m.gain_crossover / (2 * math.pi), 1.0, "o", color=line.get_color())
            ax_p.annotate(f"PM = {m.phase_margin_deg:.1f} deg",
                          (m.gain_crossover / (2 * math.pi), m.phase_margin_deg - 180),
                          fontsize=7)
        if math.isfinite(m.phase_crossover):
            ax_p.plot(m.phase_crossover / (2 * math.pi), -180, "s", color=line.get_color())
            ax_m.annotate(f"GM = {m.gain_margin_db:.1f} dB",
                          (m.phase_crossover / (2 * math.pi), 1 / m.gain_margin), fontsize=7)
    ax_m.axhline(1.0, color="0.5", lw=0.8)
    ax_p.axhline(-180.0, color="0.5", lw=0.8)
    return _finish(fig, ax_m, ax_p, analysis, "|L|, |X_L/X_d| [1]",
                   "Sampled loop broken at u1 (paper gains), ", mark_hydraulic=False)


def figure_closed_loop_compliance(analysis: BodeAnalysis) -> Figure | None:
    """Compliance f_L → x_L of the controlled rod, next to the open plant's.

    Parameters
    ----------
    analysis : BodeAnalysis
        The Bode study; the closed-loop compliance of each loop that has one.

    Returns
    -------
    Figure or None
        Magnitude (m/N) and phase (deg); None when no loop has a closed-loop compliance.
    """
    loops = [lp for lp in analysis.loops if lp.compliance is not None]
    if not loops:
        return None
    fig = Figure(figsize=(7.5, 6), layout="constrained")
    ax_m, ax_p = _bode_axes(fig)
    fr = analysis.compliance
    ax_m.plot(fr.frequency_hz, fr.magnitude, "k", lw=1, label="open plant, valves held")
    ax_p.plot(fr.frequency_hz, fr.phase_deg, "k", lw=1)
    for lp in loops:
        c = lp.compliance
        ax_m.plot(c.frequency_hz, c.magnitude, label=f"closed loop, {lp.name}")
        ax_p.plot(c.frequency_hz, c.phase_deg)
    return _finish(fig, ax_m, ax_p, analysis, "|x_L / f_L| [m/N]",
                   "Controlled rod (paper gains): ")


def figures(analysis: BodeAnalysis) -> list[tuple[str, str, Figure]]:
    """``(name, caption, figure)`` of every Bode figure.

    Parameters
    ----------
    analysis : BodeAnalysis
        The study whose responses are drawn.

    Returns
    -------
    list of tuple
        ``(file name without suffix, caption, Figure)``; the loop figures only when the
        study has loops.
    """
    out = [
        ("bode_valve_to_position", "Bode diagram of the linearised full plant, meter-in "
         "valve command u1 to rod position x_L (valve 2 held at its operating opening); "
         "dotted: the lightly damped hydraulic mode.", figure_valve(analysis)),
        ("bode_compliance", "Dynamic compliance f_L -> x_L: full plant with both valves "
         "held (black) and the reduced meter-in model with ideal ADS, "
         "p2 = p2_set + K_a*a_L, for several K_a (K_a*A2 is the mass the paper's "
         "eqs. (13)-(16) add to m).", figure_compliance(analysis)),
    ]
    loop = figure_loop(analysis)
    if loop is not None:
        out.append(("bode_loop", "Loop transfer L(e^{jwTs}) of the linearised sampled loop "
                    "broken at u1, and the closed-loop response x_d -> x_L; margins marked.",
                    loop))
    comp = figure_closed_loop_compliance(analysis)
    if comp is not None:
        out.append(("bode_closed_loop_compliance", "Compliance f_L -> x_L of the rod "
                    "under BSTDNDO control (linearised sampled loop, without and with ADS) "
                    "next to the open plant's: how a load change moves the controlled rod.",
                    comp))
    return out


