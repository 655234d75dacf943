"""Shared fixtures, named by meaning."""

from __future__ import annotations

import pytest

from smehs_sym.operating_point import OperatingPoint, solve_operating_point
from smehs_sym.params import PAPER_RIG, RigParameters


@pytest.fixture(scope="session")
def paper_rig() -> RigParameters:
    """The paper's rig (Table 1 with the documented defaults)."""
    return PAPER_RIG


@pytest.fixture(scope="session")
def op_point_50kN(paper_rig: RigParameters) -> OperatingPoint:
    """Standstill at mid-stroke, 50 kN load, meter-out pressure 25 bar (paper §5.3)."""
    return solve_operating_point(0.14, 0.0, 50e3, 2.5e6, paper_rig)


@pytest.fixture(scope="session")
def op_point_extending(paper_rig: RigParameters) -> OperatingPoint:
    """Extending at 50 mm/s at mid-stroke against 50 kN with 25 bar back-pressure."""
    return solve_operating_point(0.14, 0.05, 50e3, 2.5e6, paper_rig)
