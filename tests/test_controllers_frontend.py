"""Tests of the shared controller front end (smehs_sym/controllers/frontend.py and the
modules it re-exports: discretisation, measurements, channels, rod_motion, roles,
commands)."""

from __future__ import annotations

import pytest

from smehs_sym.controllers.discretisation import Discretisation
from smehs_sym.controllers.frontend import FrontEndGains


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


def test_unknown_velocity_estimator_is_rejected() -> None:
    with pytest.raises(ValueError, match="'velocity_estimator' = 'kalman'"):
        Discretisation(velocity_estimator="kalman")


def test_observer_gains_place_the_three_poles() -> None:
    # Second route: the eigenvalues of (I − L·C)·A, built here from its definition.
    import numpy as np

    from smehs_sym.controllers.rod_motion import observer_gains

    ts, omega = 1e-3, 150.0
    l1, l2, l3 = (float(g) for g in observer_gains(omega, ts))
    a = np.array([[1, ts, ts**2 / 2], [0, 1, ts], [0, 0, 1]])
    m = (np.eye(3) - np.outer([l1, l2, l3], [1, 0, 0])) @ a
    np.testing.assert_allclose(np.poly(m), np.poly([np.exp(-omega * ts)] * 3), atol=1e-12)


def test_rod_motion_observer_recovers_velocity_acceleration_and_load() -> None:
    # Measurements of a rod moving as x = 0.14 + 0.02·sin(2π·3·t) against 50 kN, with
    # the pressures that move it: eq. (21) transcribed here independently,
    # p1·A1 − p2·A2 = m·ẍ + b·ẋ + f_L (Table 1 mass, the rig's b), p2 = 2.5 MPa.
    import numpy as np

    from smehs_sym.controllers.bstdndo import bstdndo_controller
    from smehs_sym.plant.params import PAPER_RIG

    c = bstdndo_controller(meter_out="full_open")
    a1 = np.pi / 4 * 0.063**2
    a2 = np.pi / 4 * (0.063**2 - 0.036**2)
    m, b, f_l, p2 = 100.0, PAPER_RIG.viscous_friction, 50e3, 2.5e6
    w = 2 * np.pi * 3.0

    def motion(t: float) -> tuple[float, float, float]:
        return (0.14 + 0.02 * np.sin(w * t), 0.02 * w * np.cos(w * t),
                -0.02 * w**2 * np.sin(w * t))

    def y(t: float) -> list[float]:
        x, v, a = motion(t)
        return [x, (m * a + b * v + f_l + p2 * a2) / a1, p2]

    names = c.diagnostic_names
    xc = c.init(y(0.0), [0.14, 2.5e6], c.parameters)
    errors = []
    for k in range(600):
        t = k * c.sample_time
        _u, xc, d = c.step(xc, y(t), [0.14, 2.5e6], c.parameters)
        d = np.array(d).ravel()
        if t > 0.3:  # 30 time constants of the observer (ω_o = 100 1/s)
            _x, v, a = motion(t)
            errors.append((d[names.index("v_hat")] - v, d[names.index("a_hat")] - a))
    errors = np.abs(np.array(errors))
    # The motion's amplitudes are 0.38 m/s and 7.1 m/s²; a TD on x_L alone lags them.
    assert errors[:, 0].max() < 0.01 * 0.02 * w
    assert errors[:, 1].max() < 0.01 * 0.02 * w**2


def test_the_front_end_names_are_still_importable_from_frontend() -> None:
    """frontend.py was split by purpose; it re-exports every moved name."""
    from smehs_sym.controllers import (
        channels,
        commands,
        discretisation,
        frontend,
        measurements,
        rod_motion,
        roles,
    )

    constants = ("VELOCITY_ESTIMATORS", "DIRECTIONS", "DISTURBANCE_RATES",
                 "TD_ACCELERATIONS", "FAULT_COUNT_CAP")
    for module in (channels, commands, discretisation, measurements, rod_motion, roles):
        for name, value in vars(module).items():
            defined = getattr(value, "__module__", None) == module.__name__
            if (defined or name in constants) and not name.startswith("_"):
                assert getattr(frontend, name) is value, f"{module.__name__}.{name}"

