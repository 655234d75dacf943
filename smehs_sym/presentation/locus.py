"""Tables and figures of the root-locus study (:mod:`smehs_sym.paper.locus_study`)."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from smehs_sym.linear import linearize
from smehs_sym.linear.locus import PoleLocus
from smehs_sym.linear.modes import lightly_damped_pair
from smehs_sym.paper.constants import PAPER_POINT, default_ads_gain
from smehs_sym.paper.locus_study import LocusAnalysis
from smehs_sym.presentation.table import Table


def _mode_rows(locus: PoleLocus, scale: float) -> list[tuple[float, float, float]]:
    rows = []
    for v, poles in zip(locus.values, locus.poles):
        pair = lightly_damped_pair(poles)
        if pair.size:
            s = pair[0] if not locus.sample_time else np.log(pair[0]) / locus.sample_time
            rows.append((v * scale, abs(s) / (2 * math.pi), -s.real / abs(s)))
        else:
            rows.append((v * scale, math.nan, math.nan))
    return rows


def ka_table(analysis: LocusAnalysis) -> Table:
    """Hydraulic mode along K_a by both routes.

    Parameters
    ----------
    analysis : LocusAnalysis
        The root-locus study (:func:`smehs_sym.paper.locus_study.locus_study`);
        its two K_a loci side by side.

    Returns
    -------
    Table
        ``locus_ka``: per K_a (Pa·s²/m) and added mass (kg), the hydraulic mode's
        natural frequency (Hz) and damping ratio (1) by both routes.
    """
    rig = analysis.operating_point.rig
    par = _mode_rows(analysis.ka_parameter, 1.0)
    rl = _mode_rows(analysis.ka_root_locus, 1.0)
    rows = tuple(
        (ka, linearize.added_mass(ka, rig), f1, z1, f2, z2)
        for (ka, f1, z1), (_, f2, z2) in zip(par, rl)
    )
    return Table(
        "locus_ka",
        "Hydraulic mode of the ideal-ADS linearisation vs K_a: parameter locus (poles of "
        "the DAE linearisation) and python-control root locus of 1 + K_a*G(s), "
        f"G = -s^2 X_L/P2; largest relative pole distance {analysis.ka_distance:.2e}",
        (f"K_a [{linearize.KA_UNIT}]", "added mass K_a*A2 [kg]",
         "f_n parameter locus [Hz]", "zeta parameter locus [1]",
         "f_n root locus [Hz]", "zeta root locus [1]"),
        rows,
    )


def position_table(analysis: LocusAnalysis) -> Table:
    """Hydraulic mode of the full plant along the stroke.

    Parameters
    ----------
    analysis : LocusAnalysis
        The root-locus study; its locus along the stroke.

    Returns
    -------
    Table
        ``locus_position``: per rod position (mm), the hydraulic mode's natural
        frequency (Hz) and damping ratio (1); nan where no lightly damped pair exists.
    """
    return Table(
        "locus_position",
        "Hydraulic mode of the full plant vs rod position (f_L = "
        f"{PAPER_POINT.load_force / 1e3:.0f} kN, p2 = {PAPER_POINT.p2 / 1e5:.0f} bar, valves "
        "held)",
        ("x_L [mm]", "f_n [Hz]", "zeta [1]"),
        tuple(_mode_rows(analysis.position, 1e3)),
    )


def load_table(analysis: LocusAnalysis) -> Table:
    """Hydraulic mode of the full plant along the load force.

    Parameters
    ----------
    analysis : LocusAnalysis
        The root-locus study; its locus along the load force.

    Returns
    -------
    Table
        ``locus_load``: per load force (kN), natural frequency (Hz) and damping
        ratio (1).
    """
    return Table(
        "locus_load",
        f"Hydraulic mode of the full plant vs load force (x_L = {PAPER_POINT.position * 1e3:.0f} "
        f"mm, p2 = {PAPER_POINT.p2 / 1e5:.0f} bar, valves held)",
        ("f_L [kN]", "f_n [Hz]", "zeta [1]"),
        tuple(_mode_rows(analysis.load, 1e-3)),
    )


def gains_table(analysis: LocusAnalysis) -> Table | None:
    """Slowest and least damped closed-loop poles as each backstepping gain varies.

    Parameters
    ----------
    analysis : LocusAnalysis
        The root-locus study; its sweeps of the backstepping gains.

    Returns
    -------
    Table or None
        ``locus_gains``: per gain and value (1/s, and its ratio to the paper's), the
        largest pole radius |z| (1) and the least damped mode's frequency (Hz) and
        damping ratio (1); None without gain sweeps.
    """
    if not analysis.gain_sweeps:
        return None
    rows = []
    for sw in analysis.gain_sweeps:
        loc = sw.locus
        rad = np.abs(loc.poles)
        for k, v in enumerate(loc.values):
            s = _z_to_s(loc.poles[k], loc.sample_time)
            s = s[np.isfinite(s) & (np.abs(s) > 1e-6)]
            zeta = -s.real / np.abs(s)
            j = int(np.argmin(zeta))
            rows.append((sw.gain_name, v, v / sw.paper_value, float(rad[k].max()),
                         abs(s[j]) / (2 * math.pi), float(zeta[j])))
    return Table(
        "locus_gains",
        "Linearised sampled closed loop (BSTDNDO + p2 regulator) as each backstepping "
        "gain varies, the others at the paper's values: largest pole radius |z| (stable "
        "below 1) and the least damped mode (s = ln z / Ts; poles at z = 0, the "
        "controller's one-sample delays, left out)",
        ("gain", "value [1/s]", "value / paper [1]", "max |z| [1]",
         "least damped f_n [Hz]", "least damped zeta [1]"),
        tuple(rows),
    )


def tables(analysis: LocusAnalysis) -> list[Table]:
    """Every table of the root-locus report.

    Parameters
    ----------
    analysis : LocusAnalysis
        The root-locus study (all its loci are tabulated).

    Returns
    -------
    list of Table
        The K_a, position and load tables, and the gains table if there are sweeps.
    """
    out = [ka_table(analysis), position_table(analysis), load_table(analysis)]
    g = gains_table(analysis)
    if g is not None:
        out.append(g)
    return out


def _z_to_s(z: np.ndarray, sample_time: float) -> np.ndarray:
    """s = ln(z)/Ts; poles at z = 0 (pure delays of the controller) map to nan."""
    z = np.asarray(z, dtype=complex)
    out = np.full(z.shape, np.nan, dtype=complex)
    nz = np.abs(z) > 1e-12
    out[nz] = np.log(z[nz]) / sample_time
    return out


def _s_plane_axes(fig: Figure, title: str):
    ax = fig.subplots()
    ax.set_xlabel("Re s [1/s]")
    ax.set_ylabel("Im s [rad/s]")
    ax.grid(True, alpha=0.3)
    ax.axvline(0.0, color="0.5", lw=0.8)
    ax.set_title(title, fontsize=9)
    return ax


def _mark(ax, poles: np.ndarray, label: str) -> None:
    ax.plot(poles.real, poles.imag, "r*", ms=12, mfc="none", mew=1.5, label=label)


def _hydraulic_branches(poles: np.ndarray, k: int) -> np.ndarray:
    """Columns of the tracked branches that form the lightly damped pair at row ``k``."""
    pair = lightly_damped_pair(poles[k])
    if not pair.size:
        return np.array([], dtype=int)
    return np.array([int(np.argmin(np.abs(poles[k] - p))) for p in pair])


def _zoom_to(ax, poles: np.ndarray) -> None:
    re, im = poles.real.ravel(), poles.imag.ravel()
    dx = max(float(re.max() - re.min()), 1.0)
    dy = max(float(im.max() - im.min()), 1.0)
    ax.set_xlim(float(re.min()) - 0.15 * dx, float(re.max()) + 0.15 * dx)
    ax.set_ylim(float(im.min()) - 0.1 * dy, float(im.max()) + 0.1 * dy)


def _point_text(op) -> str:
    """``x_L = 140 mm, 50 kN, 25 bar`` of an operating point."""
    return (f"x_L = {op.position * 1e3:.0f} mm, {op.load_force / 1e3:.0f} kN, "
            f"{op.p2 / 1e5:.0f} bar")


def figure_ka(analysis: LocusAnalysis) -> Figure:
    """K_a locus: parameter locus (lines) and python-control's root locus (markers).

    Parameters
    ----------
    analysis : LocusAnalysis
        The root-locus study; its K_a loci in the s-plane.

    Returns
    -------
    Figure
        The s-plane (Re 1/s, Im rad/s) with both loci, K_a = 0 and the experiments'
        K_a marked.
    """
    rig = analysis.operating_point.rig
    fig = Figure(figsize=(7.5, 6), layout="constrained")
    ax = _s_plane_axes(fig, "Ideal ADS: hydraulic poles as K_a grows from 0 (reduced model, "
                       f"{_point_text(analysis.operating_point)})")
    par, rl = analysis.ka_parameter, analysis.ka_root_locus
    for j in range(par.poles.shape[1]):
        ax.plot(par.poles[:, j].real, par.poles[:, j].imag, "-", color="C0", lw=1.5,
                label="parameter locus (DAE linearisation)" if j == 0 else None)
    ax.plot(rl.poles.real.ravel(), rl.poles.imag.ravel(), "o", ms=4, mfc="none",
            color="C1", label="python-control root_locus of 1 + K_a G(s)")
    _mark(ax, par.poles[0], "K_a = 0 (no ADS)")
    ax.plot(par.poles[-1].real, par.poles[-1].imag, "kx", ms=8,
            label=f"K_a = {par.values[-1]:.3g} {linearize.KA_UNIT} "
                  f"(m_a = {linearize.added_mass(par.values[-1], rig):.0f} kg)")
    ka_exp = default_ads_gain(rig)
    ka_poles = linearize.ideal_ads_model(analysis.operating_point, ka=ka_exp).poles()
    ax.plot(ka_poles.real, ka_poles.imag, "gD", ms=7, mfc="none",
            label=f"K_a of the experiments, {ka_exp:.3g} {linearize.KA_UNIT} "
                  f"(m_a = {linearize.added_mass(ka_exp, rig):.0f} kg)")
    ax.legend(fontsize=7, loc="upper left")
    ax.annotate("paper: K_a not given", (0.02, 0.02), xycoords="axes fraction", fontsize=7)
    return fig


def figure_plant_locus(locus: PoleLocus, mark_value: float, scale: float, unit_label: str,
                       title: str, mark_label: str) -> Figure:
    """Poles of the full plant along a parameter, coloured by its value.

    Left: all poles (valve modes included); right: the upper hydraulic branch enlarged.

    Parameters
    ----------
    locus : PoleLocus
        Poles of the full plant along one parameter (continuous time).
    mark_value : float
        The parameter value to mark (the paper's), in the locus's SI unit.
    scale : float
        Factor from the SI value to the colour bar's unit (1e3 for mm, 1e-3 for kN).
    unit_label : str
        Colour bar label, e.g. ``"x_L [mm]"``.
    title : str
        Start of both panels' titles.
    mark_label : str
        Legend label of the marked poles.

    Returns
    -------
    Figure
        Two s-plane panels (Re 1/s, Im rad/s) coloured by the parameter.
    """
    fig = Figure(figsize=(11, 5), layout="constrained")
    ax_all, ax_zoom = fig.subplots(1, 2)
    k = int(np.argmin(np.abs(locus.values - mark_value)))
    values = np.repeat(locus.values[:, None] * scale, locus.poles.shape[1], axis=1)
    for ax, sub in ((ax_all, "all poles"), (ax_zoom, "hydraulic mode (upper branch)")):
        ax.set_xlabel("Re s [1/s]")
        ax.set_ylabel("Im s [rad/s]")
        ax.grid(True, alpha=0.3)
        ax.set_title(f"{title}: {sub}", fontsize=9)
    sc = ax_all.scatter(locus.poles.real.ravel(), locus.poles.imag.ravel(), c=values.ravel(),
                        s=9, cmap="viridis")
    ax_all.axvline(0.0, color="0.5", lw=0.8)
    _mark(ax_all, locus.poles[k], mark_label)
    cols = _hydraulic_branches(locus.poles, k)
    upper = [c for c in cols if locus.poles[k, c].imag > 0]
    if upper:
        branch = locus.poles[:, upper[0]]
        ax_zoom.plot(branch.real, branch.imag, "-", color="0.6", lw=0.8)
        ax_zoom.scatter(branch.real, branch.imag, c=locus.values * scale, s=14,
                        cmap="viridis")
        _mark(ax_zoom, branch[k:k + 1], mark_label)
        _zoom_to(ax_zoom, branch)
    fig.colorbar(sc, ax=[ax_all, ax_zoom], label=unit_label)
    ax_all.legend(fontsize=7, loc="upper left")
    return fig


def figure_gains(analysis: LocusAnalysis) -> Figure | None:
    """Closed-loop poles (s = ln z/Ts) as k1, k2, k3 vary; paper gains marked.

    Top row: every pole; bottom row: the slow and lightly damped region near the
    imaginary axis, where stability is decided.

    Parameters
    ----------
    analysis : LocusAnalysis
        The root-locus study; its gain sweeps in the z-plane.

    Returns
    -------
    Figure or None
        One column of s-plane panels (Re 1/s, Im rad/s) per gain, all poles above and
        the slow poles below, coloured by log2(gain / paper value); None without gain
        sweeps.
    """
    if not analysis.gain_sweeps:
        return None
    n = len(analysis.gain_sweeps)
    fig = Figure(figsize=(4.4 * n, 8.4), layout="constrained")
    axes = np.atleast_2d(fig.subplots(2, n)).reshape(2, n)
    for col, sw in enumerate(analysis.gain_sweeps):
        loc = sw.locus
        s = _z_to_s(loc.poles, loc.sample_time)
        ratio = np.repeat((loc.values / sw.paper_value)[:, None], s.shape[1], axis=1)
        k = int(np.argmin(np.abs(loc.values - sw.paper_value)))
        for row, (xlim, ylim, sub) in enumerate((
                ((-1600.0, 100.0), (-20.0, 1700.0), "all poles"),
                ((-60.0, 20.0), (-5.0, 80.0), "slow poles near the imaginary axis"))):
            ax = axes[row, col]
            sc = ax.scatter(s.real.ravel(), s.imag.ravel(), c=np.log2(ratio).ravel(), s=12,
                            cmap="coolwarm", vmin=-2, vmax=2)
            ax.plot(s[k].real, s[k].imag, "k+", ms=9, mew=1.2,
                    label=f"paper {sw.gain_name} = {sw.paper_value:g} 1/s")
            ax.set_xlabel("Re s [1/s]")
            ax.set_ylabel("Im s [rad/s]")
            ax.grid(True, alpha=0.3)
            ax.axvline(0.0, color="0.3", lw=0.8)
            ax.set_xlim(*xlim)
            ax.set_ylim(*ylim)
            ax.set_title(f"varying {sw.gain_name}: {sub}", fontsize=9)
            ax.legend(fontsize=7, loc="upper left")
    # One colour bar for every column (same colour map and limits), below the axes so
    # that it never sits between the columns' titles.
    names = ", ".join(sw.gain_name for sw in analysis.gain_sweeps)
    fig.colorbar(sc, ax=axes, location="bottom", shrink=0.5, pad=0.02, aspect=40,
                 label=f"log2(gain / paper value), gain = {names}")
    return fig


def figures(analysis: LocusAnalysis) -> list[tuple[str, str, Figure]]:
    """``(name, caption, figure)`` of every root-locus figure.

    Parameters
    ----------
    analysis : LocusAnalysis
        The study whose loci are drawn.

    Returns
    -------
    list of tuple
        ``(file name without suffix, caption, Figure)``: K_a, position, load and (with
        sweeps) gains.
    """
    op = analysis.operating_point
    out = [
        ("locus_ka", "Poles of the ideal-ADS linearisation (reduced meter-in model, "
         "p2 = p2_set + K_a*a_L) as K_a grows: the parameter locus (lines) and "
         "python-control's root locus of 1 + K_a*G(s) with G = -s^2 X_L/P2 (circles) "
         f"coincide (largest relative distance {analysis.ka_distance:.1e}). The paper "
         "gives no value of K_a.", figure_ka(analysis)),
        ("locus_position", "Poles of the full plant (valves held) along the stroke, "
         f"f_L = {op.load_force / 1e3:.0f} kN, p2 = {op.p2 / 1e5:.0f} bar; star: the "
         f"paper's x_L = {PAPER_POINT.position * 1e3:.0f} mm.",
         figure_plant_locus(analysis.position, PAPER_POINT.position, 1e3, "x_L [mm]",
                            "Full-plant poles vs rod position",
                            f"paper: x_L = {PAPER_POINT.position * 1e3:.0f} mm")),
        ("locus_load", "Poles of the full plant (valves held) along the load force, "
         f"x_L = {op.position * 1e3:.0f} mm, p2 = {op.p2 / 1e5:.0f} bar; star: the paper's "
         f"{PAPER_POINT.load_force / 1e3:.0f} kN.",
         figure_plant_locus(analysis.load, PAPER_POINT.load_force, 1e-3, "f_L [kN]",
                            "Full-plant poles vs load force",
                            f"paper: f_L = {PAPER_POINT.load_force / 1e3:.0f} kN")),
    ]
    g = figure_gains(analysis)
    if g is not None:
        out.append(("locus_gains", "Poles of the linearised sampled closed loop (BSTDNDO "
                    "and meter-out pressure regulator), mapped to s = ln(z)/Ts, as each "
                    "backstepping gain is scaled from 1/4 to 4 times the paper's value; "
                    "star: the paper's gains.", g))
    return out


