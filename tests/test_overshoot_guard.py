"""The overshoot guard of BSTDNDO (``overshoot_guard=OvershootGuard()``): off it is the
controller of before bit for bit, its bounds by hand, inert at a fixed point (the loop's
modes unchanged), the §5.3 dwell criterion met with margin, its C export."""

from __future__ import annotations

import hashlib
import shutil

import casadi as ca
import numpy as np
import pytest

from smehs_sym.controllers.bstdndo import OvershootGuard, _guard_bounds, bstdndo_controller
from smehs_sym.plant.params import PAPER_RIG


def _random_steps(controller, n=200, seed=5):
    rng = np.random.default_rng(seed)
    y = np.column_stack([rng.uniform(0.05, 0.2, n), rng.uniform(1e6, 2e7, n),
                         rng.uniform(1e6, 5e6, n)])
    r = np.column_stack([rng.uniform(0.05, 0.2, n), rng.uniform(1e6, 5e6, n)])
    xc = np.array(controller.init(y[0], r[0], controller.parameters)).ravel()
    out = []
    for k in range(n):
        u, xc, _d = controller.step(xc, y[k], r[k], controller.parameters)
        xc = np.array(xc).ravel()
        out.append(np.concatenate([np.array(u).ravel(), xc]))
    return np.array(out)


MAIN_DIGEST = "0ff70a4f88c518c1eac2ea6f13c2f6cec7d8a12b9bdcb78cb9eef28f5de6f7cd"
"""sha256 of 200 random steps of bstdndo_controller(meter_out=m), m = regulate, full_open,
recorded on main at 75b1b02 (before the guard existed; after the lean defaults and the
controllers' model without limit paths)."""


def test_without_the_guard_the_controller_is_the_one_before_bit_for_bit():
    out = np.concatenate([_random_steps(bstdndo_controller(meter_out=m, overshoot_guard=None))
                          for m in ("regulate", "full_open")])
    assert hashlib.sha256(out.tobytes()).hexdigest() == MAIN_DIGEST


def test_the_bounds_by_hand():
    g = OvershootGuard(position=1e-3, velocity=0.05)
    e1, rate, ext = ca.SX.sym("e1"), ca.SX.sym("rate"), ca.SX.sym("ext")
    f = ca.Function("b", [e1, rate, ext], list(_guard_bounds(g, e1, rate, ext)))

    def bounds(a, b, extending=1.0):
        lo, hi = f(a, b, extending)
        return float(lo), float(hi)

    assert bounds(0.0, 0.0) == (-1.0, 1.0)                   # at rest: no bound
    assert bounds(2e-3, 0.1) == (-1.0, 0.0)                  # ahead, moving away: no supply
    assert bounds(0.5e-3, 0.025) == pytest.approx((-1.0, 0.75))  # 0.5 * 0.5 on
    assert bounds(2e-3, -0.1) == (-1.0, 1.0)                 # ahead but coming back
    assert bounds(-2e-3, -0.1) == (0.0, 1.0)                 # behind, falling back: no tank
    assert bounds(2e-3, 0.1, 0.0) == (0.0, 1.0)              # retracting: roles swap


@pytest.mark.parametrize("bad", [0.0, -1e-3, float("nan"), float("inf")])
def test_bad_thresholds_are_refused_naming_the_field(bad):
    with pytest.raises(ValueError, match=r"overshoot_guard\.position = .* m must be"):
        OvershootGuard(position=bad)
    with pytest.raises(ValueError, match=r"overshoot_guard\.velocity = .* m/s must be"):
        OvershootGuard(velocity=bad)


def test_the_guard_needs_the_exact_structure():
    with pytest.raises(ValueError, match="'overshoot_guard' needs structure = 'exact'"):
        bstdndo_controller(structure="paper", overshoot_guard=OvershootGuard())


def test_the_guard_is_inert_at_a_fixed_point(op_point_50kN):
    """e1 = ė1 = 0: the bounds sit at ±1 and their slope vanishes, so the sampled loop
    linearises to the same modes (slowest-mode criterion of issue 10 unchanged)."""
    from smehs_sym.loop.loop_check import sampled_loop_eigenvalues

    rates = [sampled_loop_eigenvalues(bstdndo_controller(overshoot_guard=g), op_point_50kN,
                                      PAPER_RIG, (0.14, 2.5e6), 50e3).slowest_decay_rate
             for g in (None, OvershootGuard())]
    assert rates[1] == pytest.approx(rates[0], rel=1e-9) and rates[1] >= 25.0


@pytest.mark.slow
@pytest.mark.parametrize("ads", [False, True])
def test_the_dwell_criterion_is_met_with_margin_on_the_perfect_rig(ads):
    """§5.3 drop (measured, Ts 1 ms: 3 ms dwell, first swing 1.13 x the plant alone,
    0.069 s / 0.082 s to ±1 mm; without the guard 8 ms, 1.45 x): target 5 ms."""
    from smehs_sym.loop.metrics import DEFAULT_SETTLING_BAND
    from smehs_sym.paper.constants import default_ads_gain
    from smehs_sym.paper.experiments import load_step_outcome
    from smehs_sym.paper.scenarios import damping_scenario

    sc = damping_scenario()
    step = sc.load_force.event_times()[0]
    ka = default_ads_gain(PAPER_RIG) if ads else 0.0
    out = {}
    for g in (None, OvershootGuard()):
        o = load_step_outcome(bstdndo_controller(ads_gain=ka, overshoot_guard=g), sc,
                              PAPER_RIG, "rk4", True, step, DEFAULT_SETTLING_BAND,
                              keep=False)
        out[g is not None] = o
    guarded, plain = out[True], out[False]
    assert guarded.u1_excursion.longest <= 4e-3 + 1e-9  # a whole sample below the target
    assert plain.u1_excursion.longest >= 7e-3 - 1e-9
    assert guarded.overshoot_ratio <= 1.2 < plain.overshoot_ratio
    assert guarded.metrics.oscillation_duration <= 0.15


@pytest.mark.slow
@pytest.mark.parametrize("ts", [2e-4, 2e-3])
def test_the_default_meets_the_drop_criteria_at_other_sample_times(ts):
    """Issue 10: the default BSTDNDO (guard on) stays stable with metrics of the same
    order from Ts = 0.2 to 2 ms; the §5.3 criteria (1.6 x the plant alone, 0.25 s to
    ±1 mm, u1 dwell 5 ms) with and without ADS at both ends of the range."""
    from smehs_sym.loop.metrics import DEFAULT_SETTLING_BAND
    from smehs_sym.paper.constants import default_ads_gain
    from smehs_sym.paper.experiments import load_step_outcome
    from smehs_sym.paper.scenarios import damping_scenario

    sc = damping_scenario()
    step = sc.load_force.event_times()[0]
    for ka in (0.0, default_ads_gain(PAPER_RIG)):
        o = load_step_outcome(bstdndo_controller(ads_gain=ka, sample_time=ts), sc,
                              PAPER_RIG, "rk4", True, step, DEFAULT_SETTLING_BAND,
                              keep=False)
        assert o.run.status == "ok", (ts, ka, o.run.reason)
        assert o.overshoot_ratio <= 1.6, (ts, ka)
        assert o.metrics.oscillation_duration <= 0.25, (ts, ka)
        assert o.u1_excursion.longest <= 5e-3 + 1e-9, (ts, ka)


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")
def test_c_export_of_the_guarded_controller_equals_casadi(tmp_path):
    from smehs_sym import codegen as cg

    c = bstdndo_controller(overshoot_guard=OvershootGuard())
    gen = cg.generate_c(c, tmp_path / "gen", prefix="smehs", precision="double")
    lib = cg.build_shared_library(gen, tmp_path / "libsmehs.so")
    ext = ca.external("smehs_ctrl_step", str(lib))
    rng = np.random.default_rng(7)
    n = 300
    xc0 = np.array(c.init([0.1, 8e6, 2.5e6], [0.1, 2.5e6], c.parameters)).ravel()
    xc = xc0 * (1 + 0.05 * rng.standard_normal((n, xc0.size)))
    # positions a few mm either side of x_d: the guard's bounds act in part of the samples
    y = np.column_stack([0.1 + rng.uniform(-4e-3, 4e-3, n), rng.uniform(-0.1e6, 23e6, n),
                         rng.uniform(-0.1e6, 23e6, n)])
    r = np.column_stack([np.full(n, 0.1), rng.uniform(1e6, 5e6, n)])
    pc = np.tile(c.parameters[:, None], n)
    ref = c.step.map(n)(xc.T, y.T, r.T, pc)
    got = ext.map(n)(xc.T, y.T, r.T, pc)
    for a, b in zip(got, ref):
        a, b = np.array(a).T, np.array(b).T
        scale = np.max(np.abs(b), axis=0, keepdims=True) + 1e-300
        assert np.max(np.abs(a - b) / (np.abs(b) + scale)) <= 1e-12
