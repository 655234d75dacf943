"""Where the fast paths' error through the §5.3 load drop comes from, and what they cost.

Usage: python analysis/drop_accuracy.py

The 3 s §5.3 run (50 kN → 0 at 1 s, the experiments' default controller, overshoot
guard on) by CVODES (rtol = atol = 1e-10) is the reference. Prints, as Markdown:

1. CVODES against itself at 1e-12 (closed loop), so the reference is converged;
2. the one-sample error of fixed-step RK4 with 16 to 128 substeps, each sample replayed
   from CVODES's state with its held inputs against CVODES at 1e-12 (max over states
   of |x − x_ref| / STATE_SCALE), at the samples where RK4-16's is largest;
3. the closed loops of fixed-step RK4 (16, 32, 64 substeps), ``rk4_adaptive`` and
   ``rk4_split`` (all compiled) against the reference: the largest scaled error and
   where, the largest x_L error, the largest one-sample error on the reference's
   samples, the samples per rung and the mean RHS evaluations per sample (the run's own
   samples replayed through its step: the step is deterministic).
"""

from __future__ import annotations

import numpy as np

from smehs_sym.loop import plant_step as ps
from smehs_sym.loop.simulate import STATE_SCALE, plant_step_function, simulate
from smehs_sym.loop.spool_split import rk4_split_step_function
from smehs_sym.paper.experiments import damping_controller
from smehs_sym.paper.scenarios import damping_scenario
from smehs_sym.plant.params import PAPER_RIG

TS = 1e-3
FIXED = (16, 32, 64, 128)


def _inputs(result) -> np.ndarray:
    n = result.commands.shape[0]
    return np.column_stack([result.commands, result.load_force, np.zeros((n, 3))])


def _scaled(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.max(np.abs(a - b) / STATE_SCALE, axis=1)


def main() -> int:
    controller, scenario = damping_controller(PAPER_RIG), damping_scenario()
    p = PAPER_RIG.to_vector()
    ref = simulate(controller, scenario, PAPER_RIG, solver="cvodes")
    fine = simulate(controller, scenario, PAPER_RIG, solver="cvodes", rtol=1e-12,
                    atol=1e-12)
    print("## The reference\n")
    print(f"CVODES at rtol = atol = 1e-10 against 1e-12, closed loop: "
          f"{_scaled(ref.states, fine.states).max():.1e} scaled.\n")
    x, u = ref.states[:-1].T, _inputs(ref).T
    n = u.shape[1]
    exact = np.array(plant_step_function("cvodes", TS, 1e-12, 1e-12).map(n)(x, u, p)).T
    one = {k: _scaled(np.array(ps.rk4_step_function(TS, k).map(n)(x, u, p)).T, exact)
           for k in FIXED}
    worst = np.sort(np.argsort(one[16])[-6:])
    print("## One-sample error of fixed-step RK4 (replayed from CVODES)\n")
    print("| sample | t (s) | " + " | ".join(f"RK4-{k}" for k in FIXED) + " |")
    print("|---:|---:|" + "---:|" * len(FIXED))
    for j in worst:
        print(f"| {j} | {j * TS:.3f} | " + " | ".join(f"{one[k][j]:.1e}" for k in FIXED)
              + " |")
    print("| all | | " + " | ".join(f"{one[k].max():.1e}" for k in FIXED) + " |\n")
    print("## Closed loop against CVODES\n")
    print("| solver | max scaled | at sample, state | max x_L (mm) | max one-sample | "
          "samples per rung | RHS evaluations per sample |")
    print("|---|---:|---|---:|---:|---|---:|")
    runs = [(f"rk4 ({k})", dict(solver="rk4", substeps=k), None) for k in FIXED[:3]]
    runs += [("rk4_adaptive", dict(solver="rk4_adaptive"), ps.rk4_adaptive_step_function(TS)),
             ("rk4_split", dict(solver="rk4_split"), rk4_split_step_function(TS))]
    for name, kw, step in runs:
        res = simulate(controller, scenario, PAPER_RIG, compiled=True, **kw)
        err = np.abs(res.states - ref.states) / STATE_SCALE
        k, i = np.unravel_index(err.argmax(), err.shape)
        x_l = 1e3 * np.max(np.abs(res.signal("x_L") - ref.signal("x_L")))
        if step is None:
            sub = kw["substeps"]
            rungs, evals, single = f"{sub}: all", 4.0 * sub, one[sub].max()
        else:
            _, levels, ev = step.map(n)(res.states[:-1].T, _inputs(res).T, p)
            levels = np.array(levels).ravel()
            rungs = ", ".join(f"{k_}: {int(np.sum(levels == k_))}" for k_ in ps.ADAPTIVE_LEVELS)
            evals = float(np.mean(np.array(ev)))
            single = _scaled(np.array(step.map(n)(x, u, p)[0]).T, exact).max()
        print(f"| {name} | {err.max():.1e} | {k}, {res.state_names[i]} | {x_l:.4f} | "
              f"{single:.1e} | {rungs} | {evals:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
