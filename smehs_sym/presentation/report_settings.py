"""What a report is built for and how thoroughly: :class:`ReportSettings`, the fast
settings' smaller grids, and the progress callback's type."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from smehs_sym.plant.params import RigParameters

Progress = Callable[[str], None]
"""Told what the report is computing (one line each); prints nothing by itself."""


FAST_TRACKING = 2.0
"""Duration of the fast settings' tracking runs, s."""
FAST_MC_RUNS = 2
"""At most this many Monte-Carlo rigs with the fast settings."""
FAST_DIRECTIONS = ("bstdndo", "cascade")
"""Controllers of the fast settings' directions study."""
FAST_ENERGY_MASSES = (0.0, 100.0)
"""K_a grid of the fast settings' energy study, as added masses, kg."""
FAST_SENSITIVITY = {"bulk_moduli": (0.35e9, 0.7e9), "dead_volumes": (2e-4, 1e-3),
                    "release_times": (0.0, 0.01)}
"""Grid of the fast settings' rig-sensitivity study (Pa, m^3, s)."""


DEFAULT_MC_RUNS = 200
"""Rigs of the report's Monte-Carlo study (issue 12: a 200-run study of both experiments
for every controller in the report)."""


@dataclass(frozen=True)
class ReportSettings:
    """What the report is built for, and how thoroughly.

    Attributes
    ----------
    rig : RigParameters
        The rig every section is computed on.
    rig_source : str
        Where the rig comes from, for the report's text (a file name, or the paper's).
    fast : bool
        Fewer sweep points and shorter runs (:data:`FAST_NOTES` says what changes); for
        tests.
    mc_runs : int
        Rigs of the Monte-Carlo part of the experiments section (0: none).
    workers : int
        Worker processes of the Monte-Carlo part (1 with ``fast``).
    """

    rig: RigParameters
    rig_source: str
    fast: bool
    mc_runs: int = DEFAULT_MC_RUNS
    workers: int = 2
