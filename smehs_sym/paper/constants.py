"""The paper's numbers, typed once: its operating point, its published results, and the
ADS strength the toolkit uses where the paper gives none."""

from __future__ import annotations

from dataclasses import dataclass

from smehs_sym.docstrings import fill_from
from smehs_sym.plant.operating_point import (
    POINT_DOCS,
    OperatingPoint,
    solve_operating_point,
)
from smehs_sym.plant.params import PAPER_RIG, RigParameters


@fill_from(POINT_DOCS)
@dataclass(frozen=True)
class OperatingConditions:
    """What defines a steady operating point: rod position (m), rod velocity (m/s), load
    force (N) and meter-out pressure p2 (Pa, gauge); p1 and the valve commands follow.

    Attributes
    ----------
    {{motion}}
    p2 : float
        Meter-out (rod-side) pressure, Pa gauge.
    """

    position: float
    velocity: float
    load_force: float
    p2: float

    def solve(self, rig: RigParameters = PAPER_RIG) -> OperatingPoint:
        """The operating point of ``rig`` at these conditions (:func:`solve_operating_point`).

        Parameters
        ----------
        rig : RigParameters
            The rig.

        Returns
        -------
        OperatingPoint
            The steady state (p1 in Pa, valve commands and openings, flows in m³/s).

        Raises
        ------
        OperatingPointError
            If ``rig`` cannot hold these conditions.
        """
        return solve_operating_point(self.position, self.velocity, self.load_force, self.p2,
                                     rig)


PAPER_POINT = OperatingConditions(position=0.14, velocity=0.0, load_force=50e3, p2=2.5e6)
"""The paper's operating point (§5.3): mid-stroke (x_L = 140 mm), standstill, 50 kN load,
meter-out pressure held at 25 bar."""


DEFAULT_ADS_MASS = 100.0
"""Default ADS strength as the paper's added mass m_a = K_a·A2, kg: equal to the moving
mass, which by the paper's eq. (16) doubles the hydraulic damping ratio (the paper gives
no value of K_a, §5.3)."""


def default_ads_gain(rig: RigParameters = PAPER_RIG) -> float:
    """K_a in Pa·s²/m for the added mass :data:`DEFAULT_ADS_MASS`: K_a = m_a / A2.

    Parameters
    ----------
    rig : RigParameters
        The rig (its annulus area A2, m²).

    Returns
    -------
    float
        K_a, Pa·s²/m.
    """
    return DEFAULT_ADS_MASS / rig.annulus_area


@dataclass(frozen=True)
class PaperResult:
    """A number the paper reports: proposed (BSTDNDO / with ADS) vs baseline.

    Attributes
    ----------
    metric : str
        What is measured, e.g. ``"max overshoot"``.
    unit : str
        The unit as printed (mm or s).
    proposed : float
        The proposed side's value (BSTDNDO, or with ADS), in ``unit``.
    baseline : float
        The baseline's value (SMC, or without ADS), in ``unit``.
    change_percent : float
        The change the paper prints, %.
    where : str
        Section and figures of the paper.
    """

    metric: str
    unit: str
    proposed: float
    baseline: float
    change_percent: float
    where: str


PAPER_RESULTS: tuple[PaperResult, ...] = (
    PaperResult("max tracking error", "mm", 2.35, 3.62, -35.0, "§5.2, Figs. 10-11"),
    PaperResult("oscillation duration", "s", 0.13, 0.22, -41.0, "§5.3, Fig. 15"),
    PaperResult("max overshoot", "mm", 13.6, 15.2, -10.5, "§5.3, Fig. 15"),
)
"""The paper's reported results (units as printed there)."""
