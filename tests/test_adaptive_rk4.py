"""The state-dependent RK4 plant step (solver "rk4_adaptive"): its branches against the
fixed-step RK4 it is made of, where it escalates, and its closed loop against CVODES
through the §5.3 load drop with the experiments' default controller."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ladder_runs import rung_counts

from smehs_sym.loop import plant_step as ps
from smehs_sym.loop.simulate import STATE_SCALE, simulate
from smehs_sym.paper.experiments import damping_controller
from smehs_sym.paper.scenarios import damping_scenario
from smehs_sym.plant.operating_point import solve_operating_point
from smehs_sym.plant.params import PAPER_RIG

TS = 1e-3


def _inputs(u1: float, u2: float, load: float) -> np.ndarray:
    return np.array([u1, u2, load, 0.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def standstill():
    return solve_operating_point(0.14, 0.0, 50e3, 2.5e6, PAPER_RIG)


def _rk4(x, u, n):
    return np.array(ps.rk4_step(x, u, PAPER_RIG.to_vector(), TS, n)).ravel()


def test_branches_are_the_fixed_step_rk4(standstill):
    """Route 2: forcing each branch gives exactly the RK4 of that many substeps."""
    p = PAPER_RIG.to_vector()
    x = standstill.state
    u = _inputs(0.3, -0.4, 50e3)  # a command step from standstill: a sharp transient
    never = ps.rk4_adaptive_step_function(TS, math.inf, -math.inf, math.inf)
    halves = ps.rk4_adaptive_step_function(TS, -1.0, -math.inf, math.inf, math.inf, -1.0)
    always = ps.rk4_adaptive_step_function(TS, -1.0, richardson_tolerance=-1.0,
                                           local_tolerance=-1.0)
    x1, n1, e1 = never(x, u, p)
    x2, n2, e2 = halves(x, u, p)
    x64, n64, e64 = always(x, u, p)
    assert ps.ADAPTIVE_LEVELS == (1, 2, 4, 16, 64)
    assert (float(n1), float(n2), float(n64)) == (1, 2, 64)
    # RHS evaluations: 4 for the single step, 2 for its defect, then 8, 16, 64, 256 for
    # the levels less the first stage each reuses
    assert (float(e1), float(e2), float(e64)) == (4, 4 + 2 + 7,
                                                  4 + 2 + 7 + 15 + 63 + 255)
    assert np.allclose(np.array(x1).ravel(), _rk4(x, u, 1), rtol=1e-13, atol=1e-13)
    assert np.allclose(np.array(x2).ravel(), _rk4(x, u, 2), rtol=1e-13, atol=1e-13)
    # four quarter steps: a Richardson tolerance between the levels' estimates
    x4_ref = _rk4(x, u, 4)
    est2 = np.max(np.abs(x2.full().ravel() - x1.full().ravel()) / STATE_SCALE) / 15
    est4 = np.max(np.abs(x4_ref - x2.full().ravel()) / STATE_SCALE) / 15
    assert est4 < est2
    quarters = ps.rk4_adaptive_step_function(TS, -1.0, -math.inf, math.inf,
                                             math.sqrt(est2 * est4), -1.0)
    x4, n4, _ = quarters(x, u, p)
    assert float(n4) == 4
    assert np.allclose(np.array(x4).ravel(), x4_ref, rtol=1e-13, atol=1e-13)
    # sixteen: a tolerance below the estimates of the two and four substeps, above that
    # of the sixteen against the four
    x16_ref = _rk4(x, u, 16)
    est16 = np.max(np.abs(x16_ref - x4_ref) / STATE_SCALE) / 15
    assert est16 < est4
    sixteenths = ps.rk4_adaptive_step_function(TS, -1.0, -math.inf, math.inf,
                                               math.sqrt(est16 * min(est2, est4)), -1.0)
    x16, n16, e16 = sixteenths(x, u, p)
    assert (float(n16), float(e16)) == (16, 4 + 2 + 7 + 15 + 63)
    assert np.allclose(np.array(x16).ravel(), x16_ref, rtol=1e-13, atol=1e-13)
    assert np.allclose(np.array(x64).ravel(), _rk4(x, u, 64), rtol=1e-13, atol=1e-13)


def test_escalates_on_a_transient_and_not_at_rest(standstill):
    """At rest one step per sample; after a load drop with the meter-in valve open the
    indicator (or a trigger) sends the sample to the finer levels."""
    f = ps.rk4_adaptive_step_function(TS)
    p = PAPER_RIG.to_vector()
    x = standstill.state
    _, n_rest, e_rest = f(x, standstill.inputs, p)
    assert (float(n_rest), float(e_rest)) == (1, 4)
    _, n_drop, _ = f(x, _inputs(1.0, -1.0, 0.0), p)
    assert float(n_drop) in ps.ADAPTIVE_LEVELS[1:]
    x_next, _, _ = f(x, _inputs(1.0, -1.0, 0.0), p)
    err = np.abs(np.array(x_next).ravel() - _rk4(x, _inputs(1.0, -1.0, 0.0), 64)) / STATE_SCALE
    assert err.max() < 1e-3


def test_trigger_near_air_release(standstill):
    """A chamber within the pressure margin of air release forces the finest level."""
    f = ps.rk4_adaptive_step_function(TS)
    x = standstill.state.copy()
    x[2] = PAPER_RIG.air_release_pressure + 0.5 * ps.ADAPTIVE_PRESSURE_MARGIN
    _, n, evals = f(x, standstill.inputs, PAPER_RIG.to_vector())
    assert (float(n), float(evals)) == (64, 256)  # straight to the finest level


def test_defect_estimates_the_single_step_error(standstill):
    """Route 2 for the defect: on command jumps from standstill of the size sensor noise
    makes (a few % of the rated command), the Simpson–Hermite defect of one RK4 step is
    within a factor 3 of its error against RK4 with 64 substeps, while the stage
    indicator overstates that error many times; where the defect is small the adaptive
    step keeps the single step."""
    import casadi as ca

    from smehs_sym.plant.model import plant

    p = PAPER_RIG.to_vector()
    ode = plant().ode
    x, u = ca.SX.sym("x", 8), ca.SX.sym("u", 6)

    def rhs(_t, xx):
        return ode(xx, u, p)

    x1, ind, k1 = ps._rk4_with_indicator(rhs, 0.0, x, TS)
    est = ca.Function("est", [x, u], [x1, ind, ps.rk4_defect(rhs, 0.0, x, x1, k1, TS)])
    f = ps.rk4_adaptive_step_function(TS)
    rng = np.random.default_rng(3)
    for _ in range(5):
        uj = standstill.inputs + np.concatenate([rng.uniform(-0.08, 0.08, 2), np.zeros(4)])
        xs, indicator, defect = (np.array(v).ravel() for v in est(standstill.state, uj))
        err = np.max(np.abs(xs - _rk4(standstill.state, uj, 64)) / STATE_SCALE)
        d = np.max(np.abs(defect) / STATE_SCALE)
        assert err / 3 < d < 3 * err
        assert indicator > 10 * err
        _, n, _ = f(standstill.state, uj, p)
        assert (float(n) == 1) == (d <= ps.ADAPTIVE_LOCAL_TOLERANCE)


@pytest.mark.slow  # a 3 s CVODES run and the compile of the horizon (~15 s together)
def test_closed_loop_matches_cvodes_through_the_load_drop():
    """§5.3 (3 s, 50 kN → 0 at 1 s, BSTDNDO + ADS as the experiments build it), compiled
    adaptive RK4 against CVODES (rtol = atol = 1e-10 on scaled states; at 1e-12 it moves
    by 2e-5). Metrics: max |x_L − x_L,ref| < 0.1 mm and max over samples and states of
    |x − x_ref| / STATE_SCALE (not divided by the largest scaled state) < 1e-3, with the
    overshoot guard (the default) and without it. With the guard the cap side cavitates
    and the spools reach their stops for a few samples after the drop, where RK4 with
    sixteen substeps errs by up to 3.7e-4 in one sample and the loop multiplies it
    about ten times (4.7e-3 with the ladder ending at sixteen); the sixty-four-substep
    rung takes those samples (measured 1.4e-4). The deeper rung is taken only there:
    a handful of samples within 30 ms of the drop."""
    scenario = damping_scenario()
    step = ps.rk4_adaptive_step_function(TS)
    for controller, guarded in ((damping_controller(PAPER_RIG), True),
                                (damping_controller(PAPER_RIG, overshoot_guard=None), False)):
        ref = simulate(controller, scenario, PAPER_RIG, solver="cvodes")
        fast = simulate(controller, scenario, PAPER_RIG, solver="rk4_adaptive",
                        compiled=True)
        assert np.max(np.abs(fast.signal("x_L") - ref.signal("x_L"))) < 1e-4
        assert np.max(np.abs(fast.states - ref.states) / STATE_SCALE) < 1e-3
        # the drop really excited the loop (so the agreement is not trivial)
        assert np.ptp(ref.signal("p1")[990:1100]) > 1e6
        counts, evals = rung_counts(fast, step)
        n64, first, last = counts[64]
        assert n64 >= guarded, counts  # the guarded drop needs the deeper rung
        assert n64 == 0 or (1000 <= first and last < 1030 and n64 <= 20), counts
        assert counts[1][0] > 0.95 * fast.commands.shape[0], counts
        assert evals < 6.0, evals


def test_rig_effects_plant_takes_the_adaptive_step_too():
    """With the rig effects (sensor lag, ramped load release) the augmented plant uses the
    same adaptive step: over a short run with the drop it stays with fixed-step RK4-16
    (same noise sequence; 1e-3 scaled, before the noisy loop parts the two)."""
    from smehs_sym.loop.rig_effects import RigEffects

    controller = damping_controller(PAPER_RIG)
    scenario = damping_scenario(duration=0.04, hold=0.01, step_time=0.02)
    runs = [simulate(controller, scenario, PAPER_RIG, solver=s, effects=RigEffects())
            for s in ("rk4", "rk4_adaptive")]
    err = np.abs(runs[0].states - runs[1].states) / STATE_SCALE
    assert err[:30].max() < 1e-3


def test_rig_effects_samples_match_cvodes_through_the_load_drop():
    """With the rig effects on (noisy sensors, so the valve inputs jump every sample; the
    pressure sensors' lags; the ramped load release), every sample of a run through the
    §5.3 drop replayed from the same augmented state and inputs through the adaptive
    step and through CVODES (rtol = atol = 1e-10) agrees to twice the larger of the
    tolerances of the step's error estimates (max over states of |x − x_ref| / scale;
    the estimates are within a factor of about 2 of the error). A whole noisy closed
    loop cannot be compared state by state: the quantised measurements part any two
    integrations (fixed-step RK4 with 16 substeps too, by the end of the run)."""
    from smehs_sym.loop import rig_effects as rfx
    from smehs_sym.loop import rig_step

    controller = damping_controller(PAPER_RIG)
    scenario = damping_scenario(duration=0.12, hold=0.01, step_time=0.06)
    effects = rfx.RigEffects().with_seed(5)
    res = simulate(controller, scenario, PAPER_RIG, solver="rk4_adaptive", effects=effects)
    rec = res.rig_record
    n = res.commands.shape[0]
    s = effects.structure()
    x_aug = np.column_stack([res.states, rec.extra_states[:, :2]])[:-1]  # the lags
    inputs = np.column_stack([rec.valve_inputs[:n], rec.load_start, rec.uncertainty])
    slope = (rec.load_end - rec.load_start) / TS
    tau = effects.pressure.time_constant
    p = PAPER_RIG.to_vector()
    steps = {solver: rfx.augmented_plant_step(s, solver, TS, 1e-10, 1e-10, 16, 20000, False)
             for solver in ("rk4_adaptive", "cvodes")}
    out = {k: np.array(f.map(n)(x_aug.T, inputs.T, slope[None, :], p, tau)).T
           for k, f in steps.items()}
    scale = np.concatenate([STATE_SCALE, [1e7, 1e7]])
    err = np.abs(out["rk4_adaptive"] - out["cvodes"]) / scale
    assert np.median(np.abs(np.diff(rec.valve_inputs, axis=0))) > 1e-3  # the inputs jump
    # the rig path's own ladder tolerances (smehs_sym.loop.rig_step, looser than the
    # noiseless simulator's Richardson threshold)
    assert err.max() < 2 * max(ps.ADAPTIVE_LOCAL_TOLERANCE, rig_step.RIG_RICHARDSON_TOLERANCE)
