"""The fitted parameters and the 'true' rig of the identification tests (shared by
test_identify.py and test_identify_calibration.py)."""

from __future__ import annotations

from smehs_sym.plant.params import PAPER_RIG

FIT4 = ("bulk_modulus", "viscous_friction", "meter_in_rated_flow", "meter_out_rated_flow")
TRUE = PAPER_RIG.replace(bulk_modulus=900e6, viscous_friction=3000.0,
                         meter_in_rated_flow=0.9 * PAPER_RIG.meter_in_rated_flow,
                         meter_out_rated_flow=1.1 * PAPER_RIG.meter_out_rated_flow)
"""The 'rig': the four fitted parameters differ from the start guess (the paper rig)."""
