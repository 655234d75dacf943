"""The rig sensitivity of the §5.3 drop (:mod:`smehs_sym.paper.sensitivity`) as tables,
a figure and sentences."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from smehs_sym.paper.sensitivity import RigSensitivity, SensitivityPoint, paper_value
from smehs_sym.presentation.parameter_docs import shared_doc
from smehs_sym.presentation.table import Table

COLUMNS = ("beta_e [GPa]", "dead volume each [L]", "load ramp [ms]",
           "closed-chamber f_h [Hz]", "plant alone first swing [mm]",
           "overshoot without ADS [mm]", "overshoot with ADS [mm]",
           "duration without ADS [s]", "duration with ADS [s]", "matches the paper",
           "status")


def _row(p: SensitivityPoint) -> list[object]:
    hits = [k for k, v in p.matches().items() if v]
    return [p.bulk_modulus / 1e9, p.dead_volume * 1e3, p.release_time * 1e3,
            p.natural_frequency / (2 * math.pi), p.plant_alone * 1e3,
            p.overshoot_without * 1e3, p.overshoot_with * 1e3, p.duration_without,
            p.duration_with, ", ".join(hits) or "none", p.status]


@shared_doc
def tables(s: RigSensitivity) -> list[Table]:
    """The grid and the release sweep.

    {{rig_sensitivity}}

    Returns
    -------
    list of Table
        ``sensitivity_grid`` (bulk modulus GPa × dead volume L) and
        ``sensitivity_release`` (release time ms), one row per point.
    """
    return [
        Table("sensitivity_grid", "The 50 kN -> 0 drop versus bulk modulus and dead "
              "volume (BSTDNDO designed on each rig, load step)", COLUMNS,
              tuple(tuple(_row(p)) for p in s.grid)),
        Table("sensitivity_release", "The drop on the documented rig versus the time the "
              "load takes to fall (ramp)", COLUMNS, tuple(tuple(_row(p)) for p in s.release)),
    ]


@shared_doc
def figure(s: RigSensitivity) -> Figure:
    """Plant-alone first swing and closed-loop overshoot (without ADS) over the grid,
    with the paper's 15.2 mm as a contour.

    {{rig_sensitivity}}

    Returns
    -------
    Figure
        Two log-log maps over β_e (GPa) and dead volume (L), values in mm, the
        documented rig marked.
    """
    b = np.array(s.bulk_moduli) / 1e9
    v = np.array(s.dead_volumes) * 1e3
    target = paper_value("max overshoot", "baseline")
    fig = Figure(figsize=(10, 4.2), layout="constrained")
    axes = fig.subplots(1, 2, sharey=True)
    for ax, attr, title in ((axes[0], "plant_alone", "plant alone: first swing [mm]"),
                            (axes[1], "overshoot_without",
                             "BSTDNDO without ADS: overshoot [mm]")):
        z = np.array([[getattr(s.at(bb, vv), attr) * 1e3 for bb in s.bulk_moduli]
                      for vv in s.dead_volumes])
        mesh = ax.pcolormesh(b, v, z, shading="nearest", cmap="viridis")
        fig.colorbar(mesh, ax=ax)
        if np.nanmin(z) < target < np.nanmax(z) and min(z.shape) > 1:
            cs = ax.contour(b, v, z, levels=[target], colors="w", linewidths=1.5)
            ax.clabel(cs, fmt=f"paper {target:g} mm", fontsize=7)
        for i, vv in enumerate(v):
            for j, bb in enumerate(b):
                ax.text(bb, vv, f"{z[i, j]:.1f}", ha="center", va="center", fontsize=7,
                        color="w")
        ax.plot(s.base.bulk_modulus / 1e9, s.base.dead_volume_cap * 1e3, "r+", ms=12,
                label="documented rig")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("effective bulk modulus beta_e [GPa]")
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=7, loc="upper right")
    axes[0].set_ylabel("dead volume of each chamber [L]")
    return fig


@shared_doc
def sentences(s: RigSensitivity) -> list[str]:
    """What the grid says about the paper's 15.2 mm (every number computed).

    {{rig_sensitivity}}

    Returns
    -------
    list of str
        The sentences, every number computed from ``s``.
    """
    base = next((p for p in s.release if p.release_time == 0.0), None)
    target = paper_value("max overshoot", "baseline")
    out = []
    if base is not None:
        out.append(f"On the documented rig (beta_e {s.base.bulk_modulus / 1e9:g} GPa, "
                   f"{s.base.dead_volume_cap * 1e3:g} L each) the plant alone swings "
                   f"{base.plant_alone * 1e3:.3g} mm after the drop and BSTDNDO without ADS "
                   f"overshoots {base.overshoot_without * 1e3:.3g} mm; the paper measured "
                   f"{target:g} mm.")
    soft = s.matching("plant alone >= 15.2 mm")
    loop = s.matching("overshoot without ADS")
    fmt = "; ".join
    out.append("Rigs whose plant alone swings at least 80 % of 15.2 mm (a soft rig "
               "explains the paper's number by itself): "
               + (fmt(f"{p.bulk_modulus / 1e9:g} GPa with {p.dead_volume * 1e3:g} L "
                      f"({p.plant_alone * 1e3:.3g} mm)" for p in soft) or "none of the grid")
               + ".")
    out.append("Rigs on which BSTDNDO's overshoot without ADS is within ±20 % of 15.2 mm: "
               + (fmt(f"{p.bulk_modulus / 1e9:g} GPa with {p.dead_volume * 1e3:g} L "
                      f"({p.overshoot_without * 1e3:.3g} mm, plant alone "
                      f"{p.plant_alone * 1e3:.3g} mm)" for p in loop) or "none of the grid")
               + ".")
    ramps = [p for p in s.release if p.release_time > 0.0 and math.isfinite(p.plant_alone)]
    if ramps and base is not None:
        out.append("A load that falls over a finite time lowers the plant-alone swing ("
                   + ", ".join(f"{p.release_time * 1e3:g} ms: {p.plant_alone * 1e3:.3g} mm"
                               for p in ramps)
                   + f", against {base.plant_alone * 1e3:.3g} mm for the step), so a slow "
                   "release makes a 15.2 mm overshoot harder, not easier, to explain by "
                   "the rig alone; the closed-loop overshoot with these ramps: "
                   + ", ".join(f"{p.overshoot_without * 1e3:.3g} mm" for p in ramps) + ".")
    return out
