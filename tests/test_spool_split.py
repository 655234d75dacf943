"""The plant step with the spools advanced exactly (solver "rk4_split"): the exact spool
path against a fine RK4 of the model's spool equation, its refusal where the spools are
coupled, where it hands over to the whole model, and the step against CVODES (noisy
samples through the drop, and the closed loop)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from ladder_runs import rung_counts

from smehs_sym.loop import plant_step as ps
from smehs_sym.loop import spool_split as ss
from smehs_sym.loop.simulate import STATE_SCALE, simulate
from smehs_sym.paper.experiments import damping_controller
from smehs_sym.paper.scenarios import damping_scenario
from smehs_sym.plant.model import INPUTS, STATES, plant
from smehs_sym.plant.operating_point import solve_operating_point
from smehs_sym.plant.params import PAPER_RIG

TS = 1e-3
NU = len(INPUTS)


def _rhs(t, x, a):
    return plant().ode(x, a[:NU], a[NU:])


def _spool_path_function(points: int) -> ca.Function:
    n_args = NU + len(plant().parameter_names)
    linear = ss.spool_linear_part(_rhs, len(STATES), n_args)
    z, a = ca.SX.sym("z", 4), ca.SX.sym("a", n_args)
    return ca.Function("path", [z, a], [ss.spool_path(linear, z, a, TS, points)])


def test_exact_spool_path_is_a_fine_rk4_of_the_model_spool_equation():
    """Route 2: the model's own spool rows (plant().ode with the hydraulic states held,
    they do not read them) by RK4 with 4 000 steps per sample, from random spool states
    within the travel and random commands (saturated ones too), on rigs with other
    valve frequencies: the exact path agrees at every point to 1e-9 (scaled)."""
    rng = np.random.default_rng(11)
    path = _spool_path_function(ss.PATH_POINTS)
    ode = plant().ode
    x, u, p = ca.SX.sym("x", 8), ca.SX.sym("u", 6), ca.SX.sym("p", len(plant().parameter_names))
    n_fine = 4000
    h = TS / n_fine
    xx = x
    for _ in range(n_fine // ss.PATH_POINTS):
        k1 = ode(xx, u, p)
        k2 = ode(xx + h / 2 * k1, u, p)
        k3 = ode(xx + h / 2 * k2, u, p)
        k4 = ode(xx + h * k3, u, p)
        xx = xx + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    chunk = ca.Function("chunk", [x, u, p], [xx])
    for omega_factor in (0.8, 1.0, 1.2):
        rig = PAPER_RIG.replace(
            meter_in_valve_natural_frequency=PAPER_RIG.meter_in_valve_natural_frequency
            * omega_factor,
            meter_out_valve_natural_frequency=PAPER_RIG.meter_out_valve_natural_frequency
            / omega_factor)
        pv = rig.to_vector()
        for _ in range(3):
            state = np.array([0.1, 0.05, 5e6, 4e6, *rng.uniform(-0.3, 0.3, 1),
                              *rng.uniform(-100, 100, 1), *rng.uniform(-0.3, 0.3, 1),
                              *rng.uniform(-100, 100, 1)])
            cmd = np.array([*rng.uniform(-1.3, 1.3, 2) * 0.5, 2e4, 0, 0, 0])
            got = np.array(path(state[4:8], np.concatenate([cmd, pv])))
            xs = state.copy()
            for j in range(1, ss.PATH_POINTS + 1):
                xs = np.array(chunk(xs, cmd, pv)).ravel()
                err = np.abs(got[:, j] - xs[4:8]) / STATE_SCALE[4:8]
                assert err.max() < 1e-9, (omega_factor, j, err)


def test_coupled_spool_rows_are_refused():
    """A right-hand side whose spool rows read another state (here p1) is not the
    model's one-way coupling: the exact step must refuse it."""
    def coupled(t, x, a):
        f = _rhs(t, x, a)
        return ca.vertcat(f[:5], f[5] + 1e-9 * x[2], f[6:])

    with pytest.raises(ValueError, match="spool rows"):
        ss.spool_linear_part(coupled, 8, NU + len(plant().parameter_names))


@pytest.fixture(scope="module")
def standstill():
    return solve_operating_point(0.14, 0.0, 50e3, 2.5e6, PAPER_RIG)


def test_step_is_rk4_accurate_and_hands_over_to_the_model_at_the_stop(standstill):
    """A command step from standstill: one exact-spool step is within the adaptive
    step's tolerances of RK4 with 256 substeps, in one substep; a spool at 0.995 of its
    travel sends the sample to the whole model (stop included) with the finest level's
    RK4 substeps, bit for bit :func:`~smehs_sym.loop.plant_step.rk4_step`."""
    f = ss.rk4_split_step_function(TS)
    p = PAPER_RIG.to_vector()
    u = np.array([0.05, -0.06, 50e3, 0, 0, 0])
    x1, n1, e1 = f(standstill.state, u, p)
    ref = np.array(ps.rk4_step(standstill.state, u, p, TS, 256)).ravel()
    err = np.abs(np.array(x1).ravel() - ref) / STATE_SCALE
    assert (float(n1), float(e1)) in ((1, 4), (1, 6))
    assert err.max() < 2 * ps.ADAPTIVE_LOCAL_TOLERANCE
    assert err[4:].max() < 1e-10  # the spools: exact
    x = standstill.state.copy()
    x[4] = 0.995
    xs, ns, es = f(x, u, p)
    finest = ps.ADAPTIVE_LEVELS[-1]
    assert (float(ns), float(es)) == (finest, 4 * finest)
    assert np.array_equal(np.array(xs).ravel(),
                          np.array(ps.rk4_step(x, u, p, TS, finest)).ravel())


def test_noisy_samples_match_cvodes_through_the_drop_with_fewer_evaluations():
    """Rig effects on (sensor noise makes the valve inputs jump every sample, sensor
    lags, the ramped release): every sample of a run through the §5.3 drop, replayed
    from the same augmented state and inputs through the exact-spool step and through
    CVODES (rtol = atol = 1e-10), agrees to twice the larger of the rig path's ladder
    tolerances (smehs_sym.loop.rig_step); and the plain plant's samples of that
    run's noisy hold before the drop cost the exact-spool step fewer than half the RHS
    evaluations of the adaptive RK4 step."""
    from smehs_sym.loop import rig_effects as rfx
    from smehs_sym.loop import rig_step

    controller = damping_controller(PAPER_RIG)
    scenario = damping_scenario(duration=0.12, hold=0.01, step_time=0.06)
    effects = rfx.RigEffects().with_seed(5)
    res = simulate(controller, scenario, PAPER_RIG, solver="rk4_split", effects=effects)
    rec = res.rig_record
    n = res.commands.shape[0]
    s = effects.structure()
    x_aug = np.column_stack([res.states, rec.extra_states[:, :2]])[:-1]
    inputs = np.column_stack([rec.valve_inputs[:n], rec.load_start, rec.uncertainty])
    slope = (rec.load_end - rec.load_start) / TS
    tau = effects.pressure.time_constant
    p = PAPER_RIG.to_vector()
    steps = {solver: rfx.augmented_plant_step(s, solver, TS, 1e-10, 1e-10, 16, 20000, False)
             for solver in ("rk4_split", "cvodes")}
    out = {k: np.array(f.map(n)(x_aug.T, inputs.T, slope[None, :], p, tau)).T
           for k, f in steps.items()}
    scale = np.concatenate([STATE_SCALE, [1e7, 1e7]])
    err = np.abs(out["rk4_split"] - out["cvodes"]) / scale
    assert np.ptp(res.signal("p1")) > 1e6  # through the drop
    assert np.median(np.abs(np.diff(rec.valve_inputs, axis=0))) > 1e-3  # the inputs jump
    # the rig path's own ladder settings (smehs_sym.loop.rig_step), looser than the
    # noiseless simulator's
    assert err.max() < 2 * max(rig_step.RIG_SPLIT_LOCAL_TOLERANCE,
                               rig_step.RIG_RICHARDSON_TOLERANCE)
    before = 50  # the noisy hold before the drop (the drop's samples take the finest)
    evals = {}
    for name, f in (("split", ss.rk4_split_step_function(TS)),
                    ("adaptive", ps.rk4_adaptive_step_function(TS))):
        evals[name] = float(np.mean(np.array(
            f.map(before)(res.states[:before].T, inputs[:before].T, p)[2])))
    assert evals["split"] < 0.5 * evals["adaptive"], evals


@pytest.mark.slow  # a 3 s CVODES run and the compile of the horizon (~20 s together)
def test_closed_loop_matches_cvodes_through_the_load_drop():
    """§5.3 (3 s, 50 kN → 0 at 1 s, the experiments' controller, overshoot guard on),
    compiled exact-spool loop against CVODES (rtol = atol = 1e-10): max |x_L − x_L,ref|
    < 0.1 mm and max |x − x_ref| / STATE_SCALE < 1e-3 (measured 4.3e-4; 3.7e-3 with the
    ladder ending at sixteen substeps, which erred by up to 3.7e-4 in one sample while a
    spool reached its stiff stop or a chamber the air-release zone). The sixty-four-
    substep rung is taken only at a handful of samples within 30 ms of the drop."""
    controller = damping_controller(PAPER_RIG)
    scenario = damping_scenario()
    ref = simulate(controller, scenario, PAPER_RIG, solver="cvodes")
    fast = simulate(controller, scenario, PAPER_RIG, solver="rk4_split", compiled=True)
    assert np.max(np.abs(fast.signal("x_L") - ref.signal("x_L"))) < 1e-4
    assert np.max(np.abs(fast.states - ref.states) / STATE_SCALE) < 1e-3
    assert np.ptp(ref.signal("p1")[990:1100]) > 1e6
    counts, evals = rung_counts(fast, ss.rk4_split_step_function(TS))
    n64, first, last = counts[64]
    assert 1 <= n64 <= 20 and 1000 <= first and last < 1030, counts
    assert counts[1][0] > 0.95 * fast.commands.shape[0], counts
    assert evals < 6.0, evals


def test_the_study_script_replays_both_ladders(monkeypatch, capsys):
    """analysis/spool_split.py --quick (a 0.25 s run, ~2 s): a line per solver on the
    simulator's ladder and on the rig path's (``rig:``, its rungs only), every sample
    counted once."""
    import runpy
    import sys
    from pathlib import Path

    from smehs_sym.loop.rig_step import RIG_ADAPTIVE_LEVELS

    script = Path(__file__).resolve().parents[1] / "analysis" / "spool_split.py"
    main = runpy.run_path(str(script), run_name="spool_split_script")["main"]
    monkeypatch.setattr(sys, "argv", [str(script), "--quick"])
    assert main() == 0
    head, *lines = capsys.readouterr().out.splitlines()
    n = int(head.split("), ")[1].split()[0])
    assert [ln.split()[0] for ln in lines] == ["rk4_adaptive", "rk4_split", "rig:rk4_adaptive",
                                               "rig:rk4_split"]
    for line in lines:
        counts = line.split("substeps: ")[1].split(";")[0].split(", ")
        rungs = tuple(int(c.split(" at ")[1]) for c in counts)
        rig = line.lstrip().startswith("rig:")
        assert rungs == (RIG_ADAPTIVE_LEVELS if rig else ps.ADAPTIVE_LEVELS)
        assert sum(int(c.split(" at ")[0]) for c in counts) == n
