"""The plant's transcendental-free fast form (``form="polynomial"``) of its smooth limits:
the polynomial softplus and tanh against the functions they replace, the fast plant
against the model, and the fast compiled loop against CVODES on the model (through the
§5.3 load drop, rig effects on too)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from smehs_sym.loop import plant_step as ps
from smehs_sym.loop.simulate import STATE_SCALE, simulate
from smehs_sym.paper.experiments import damping_controller
from smehs_sym.paper.scenarios import damping_scenario
from smehs_sym.plant import blocks
from smehs_sym.plant.model import plant
from smehs_sym.plant.params import PAPER_RIG

TS = 1e-3


def _on_grid(expr_of, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s = ca.SX.sym("z")
    e = expr_of(s)
    f = ca.Function("f", [s], [e, ca.jacobian(e, s)]).map(z.size)
    v, d = f(z)
    return np.array(v).ravel(), np.array(d).ravel()


def test_polynomial_limits_follow_softplus_and_tanh():
    """Against numpy's log(1 + e^z) and tanh (another route): within the fitted largest
    deviations, exactly the asymptotes beyond the polynomials' reach, slopes 1/2 and 1 at
    0, and continuous slopes (C¹; a jump of the slope would show on the fine grid)."""
    z = np.linspace(-40.0, 40.0, 160001)
    v, d = _on_grid(lambda s: blocks.softplus(s, "polynomial"), z)
    assert np.max(np.abs(v - np.logaddexp(0.0, z))) < 6e-3
    far = np.abs(z) >= blocks.SOFTPLUS_POLYNOMIAL[0]
    assert np.array_equal(v[far], np.maximum(z[far], 0.0))
    assert np.max(np.abs(np.diff(d))) < 1e-3 and np.all(v >= 0.0)
    v, d = _on_grid(lambda s: blocks.smooth_sign(s, "polynomial"), z)
    assert np.max(np.abs(v - np.tanh(z))) < 3.2e-3
    far = np.abs(z) >= blocks.TANH_POLYNOMIAL[0]
    assert np.array_equal(v[far], np.sign(z[far]))
    assert np.max(np.abs(np.diff(d))) < 1e-3 and np.max(np.abs(v)) <= 1.0
    assert d[z.size // 2] == pytest.approx(1.0)  # at z = 0 exactly (not sign's 0)
    with pytest.raises(ValueError, match="form"):
        blocks.softplus(ca.SX.sym("z"), "cubic")


def test_fast_plant_is_the_model_where_the_limits_rest():
    """Away from the limits (pressures between cavitation and relief, rod off its stops,
    spools within their travel, moving faster than the friction's smoothing) both forms
    compute the same rates; at the limits they differ by the polynomials' deviations only
    (relative to the limit terms)."""
    rng = np.random.default_rng(7)
    n = 400
    x = np.column_stack([rng.uniform(0.02, 0.18, n), rng.choice([-1, 1], n) * rng.uniform(
        0.02, 0.3, n), rng.uniform(0.5e6, 15e6, n), rng.uniform(0.5e6, 15e6, n),
        rng.uniform(-0.95, 0.95, n), rng.uniform(-50, 50, n), rng.uniform(-0.95, 0.95, n),
        rng.uniform(-50, 50, n)])
    u = np.column_stack([rng.uniform(-1, 1, (n, 2)), rng.uniform(0, 5e4, n),
                         np.zeros((n, 3))])
    rig = PAPER_RIG.replace(coulomb_friction=300.0)
    p = rig.to_vector()
    exact, fast = (np.array(plant(f).ode.map(n)(x.T, u.T, p)).T
                   for f in ("exact", "polynomial"))
    rate_scale = STATE_SCALE * 1e3  # a rate of one state scale per millisecond
    assert np.max(np.abs(fast - exact) / rate_scale) < 1e-12


@pytest.mark.slow  # a 3 s CVODES run and the compile of the fast horizon (~15 s)
def test_fast_loop_matches_cvodes_on_the_model_through_the_load_drop():
    """§5.3 (3 s, 50 kN → 0 at 1 s, the experiments' controller): the compiled adaptive
    RK4 loop on the fast plant against CVODES on the model (rtol = atol = 1e-10): max
    |x_L − x_L,ref| < 0.1 mm and max |x − x_ref| / STATE_SCALE < 1e-3 over the run, as
    issue 13 asks (measured 6.0e-4, of which the fast step against CVODES on the fast
    form 1.4e-4); and the model change alone (CVODES on both forms) below 1e-3: 4.4e-7
    with the law without the overshoot guard, 4.6e-4 with it (the guarded drop
    amplifies any difference for a few samples)."""
    controller = damping_controller(PAPER_RIG)
    scenario = damping_scenario()
    ref = simulate(controller, scenario, PAPER_RIG, solver="cvodes")
    fast = simulate(controller, scenario, PAPER_RIG, solver="rk4_adaptive", compiled=True,
                    plant_form="polynomial")
    assert np.max(np.abs(fast.signal("x_L") - ref.signal("x_L"))) < 1e-4
    assert np.max(np.abs(fast.states - ref.states) / STATE_SCALE) < 1e-3
    model = simulate(controller, scenario, PAPER_RIG, solver="cvodes",
                     plant_form="polynomial")
    assert np.max(np.abs(model.states - ref.states) / STATE_SCALE) < 1e-3
    assert np.ptp(ref.signal("p1")[990:1100]) > 1e6  # the drop excited the loop


def test_fast_rig_effects_samples_match_cvodes_on_the_model_through_the_load_drop():
    """Rig effects on (noisy sensors: the valve inputs jump every sample; sensor lags;
    the ramped release): every sample of a run through the drop, replayed from the same
    augmented state and inputs through the adaptive step on the fast plant and through
    CVODES on the model, agrees to the bound of the exact form's own test
    (test_adaptive_rk4.py): twice the larger of the step's error tolerances."""
    from smehs_sym.loop import rig_effects as rfx
    from smehs_sym.loop import rig_step

    controller = damping_controller(PAPER_RIG)
    scenario = damping_scenario(duration=0.12, hold=0.01, step_time=0.06)
    effects = rfx.RigEffects().with_seed(5)
    res = simulate(controller, scenario, PAPER_RIG, solver="rk4_adaptive", effects=effects,
                   plant_form="polynomial")
    rec = res.rig_record
    n = res.commands.shape[0]
    s = effects.structure()
    x_aug = np.column_stack([res.states, rec.extra_states[:, :2]])[:-1]
    inputs = np.column_stack([rec.valve_inputs[:n], rec.load_start, rec.uncertainty])
    slope = (rec.load_end - rec.load_start) / TS
    tau = effects.pressure.time_constant
    p = PAPER_RIG.to_vector()
    steps = {
        "fast": rfx.augmented_plant_step(s, "rk4_adaptive", TS, 1e-10, 1e-10, 16, 20000,
                                         False, "polynomial"),
        "cvodes": rfx.augmented_plant_step(s, "cvodes", TS, 1e-10, 1e-10, 16, 20000, False)}
    out = {k: np.array(f.map(n)(x_aug.T, inputs.T, slope[None, :], p, tau)).T
           for k, f in steps.items()}
    scale = np.concatenate([STATE_SCALE, [1e7, 1e7]])
    err = np.abs(out["fast"] - out["cvodes"]) / scale
    assert np.ptp(res.signal("p1")) > 1e6  # through the drop
    # the rig path's own ladder tolerances (smehs_sym.loop.rig_step, looser than the
    # noiseless simulator's Richardson threshold)
    assert err.max() < 2 * max(ps.ADAPTIVE_LOCAL_TOLERANCE, rig_step.RIG_RICHARDSON_TOLERANCE)
