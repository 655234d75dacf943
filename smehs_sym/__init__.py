"""smehs-sym: symbolic modelling, analysis, simulation and C export for SMEHS.

Separating-metering electro-hydraulic systems: one servo valve meters oil into a
cylinder to control position, a second meters it out to hold the back-pressure.
"""

from smehs_sym.model import INPUTS, OUTPUTS, STATES, plant
from smehs_sym.operating_point import (
    OperatingPoint,
    OperatingPointError,
    solve_operating_point,
)
from smehs_sym.params import PAPER_RIG, RigParameters

__all__ = [
    "INPUTS", "OUTPUTS", "PAPER_RIG", "STATES", "OperatingPoint", "OperatingPointError",
    "RigParameters", "plant", "solve_operating_point",
]
__version__ = "0.1.0"
