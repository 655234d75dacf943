"""Tests of the shared controller front end (smehs_sym/controllers/frontend.py)."""

from __future__ import annotations

import pytest

from smehs_sym.controllers.frontend import Discretisation, FrontEndGains


def test_discretisation_is_validated() -> None:
    assert Discretisation().sample_time == 1e-3
    with pytest.raises(ValueError, match=r"'sample_time' = -0.001 s"):
        Discretisation(sample_time=-1e-3)
    with pytest.raises(ValueError, match="td_scaling"):
        Discretisation(td_scaling="r3")
    with pytest.raises(ValueError, match="ndo_method"):
        Discretisation(ndo_method="rk4")
    with pytest.raises(ValueError, match="td_substeps"):
        Discretisation(td_substeps=0)


def test_front_end_gains_must_be_positive() -> None:
    with pytest.raises(ValueError, match=r"'zone_pressure' = 0.0 Pa"):
        FrontEndGains(zone_pressure=0.0)
    with pytest.raises(ValueError, match="not finite"):
        FrontEndGains(fault_limit=float("nan"))
