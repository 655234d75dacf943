"""What the exact spool step saves: RHS evaluations per sample under sensor noise.

Usage: python analysis/spool_split.py [--form polynomial|exact] [--quick]

Runs run 0 of the Monte-Carlo throughput study (the 3 s §5.3 load drop on rig 0 of
``draw_rigs``, rig effects on: sensor noise makes the valve commands jump every sample;
``smehs_sym.benchmarks.throughput``), replays its plant samples (state, valve inputs,
load at the sample's start) through the adaptive RK4 step (``rk4_adaptive``) and the
exact-spool step (``rk4_split``), each on two ladders: the noiseless simulator's
(``smehs_sym.loop.plant_step``: five rungs to 64 substeps, Richardson 1e-5) and the rig
path's, which the Monte-Carlo runs take (``rig:``; ``smehs_sym.loop.rig_step``
``RIG_*`` settings, as ``augmented_plant_step`` builds it, read through
``throughput.rig_ladder_step``). For each it prints the samples per level, the RHS
evaluations per sample and the one-sample error against RK4 with 128 substeps (max over
states of |x − x_ref| / STATE_SCALE: the largest and the 99th percentile over samples).
``--quick`` replays a 0.25 s run instead (a smoke test: its figures are not the study's).
"""

from __future__ import annotations

import argparse
import sys

import casadi as ca
import numpy as np

from smehs_sym.benchmarks import throughput as tp
from smehs_sym.loop.plant_step import (
    ADAPTIVE_LEVELS,
    STATE_SCALE,
    rk4_adaptive_step_function,
    rk4_step,
)
from smehs_sym.loop.rig_effects import RigEffects
from smehs_sym.loop.rig_step import RIG_ADAPTIVE_LEVELS
from smehs_sym.loop.spool_split import rk4_split_step_function
from smehs_sym.paper.experiments import run_outcome


def _rig_ladder(solver: str, sample_time: float, form: str) -> ca.Function:
    """The rig path's ladder as ``(x, u, p) -> (x_next, substeps, evaluations)``."""
    f = tp.rig_ladder_step(solver, sample_time, form)
    x, u = ca.MX.sym("x", 8), ca.MX.sym("u", 6)
    p = ca.MX.sym("p", f.size1_in(1) - 6)
    return ca.Function(f"rig_{solver}", [x, u, p], list(f(x, ca.vertcat(u, p))))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--form", default=tp.PLANT_FORM, choices=("exact", "polynomial"))
    parser.add_argument("--quick", action="store_true",
                        help="a 0.25 s run (drop at 0.1 s), uncompiled: a smoke test")
    args = parser.parse_args()
    timing = (0.25, 0.1, 0.05) if args.quick else (3.0, 1.0, 0.25)
    spec = tp.StudySpec(runs=1, seed=0, duration=timing[0], step_time=timing[1],
                        hold=timing[2], plant_form=args.form, compiled=not args.quick)
    scenario = tp.damping_scenario(duration=spec.duration, hold=spec.hold,
                                   step_time=spec.step_time)
    draw = tp._draw(0, spec.seed)
    run = run_outcome(tp._controller(), scenario, draw.rig, spec.solver, spec.compiled,
                      keep=True, effects=RigEffects().with_seed(draw.effects_seed),
                      plant_form=args.form)
    res = run.result
    if res is None or res.rig_record is None:
        print("error: run 0 gave no trajectory", file=sys.stderr)
        return 2
    n = res.commands.shape[0]
    rec = res.rig_record
    inputs = np.column_stack([rec.valve_inputs[:n], rec.load_start[:n], np.zeros((n, 3))])
    p = draw.rig.to_vector()
    x, u = ca.MX.sym("x", 8), ca.MX.sym("u", 6)
    fine = ca.Function("fine", [x, u], [rk4_step(x, u, p, res.sample_time, 128, args.form)])
    ref = np.array(fine.map(n)(res.states[:-1].T, inputs.T)).T
    print(f"run 0 of the throughput study ({args.form} plant form, {spec.duration:g} s), "
          f"{n} samples with sensor noise, replayed:")
    ts = res.sample_time
    steps = (("rk4_adaptive", rk4_adaptive_step_function(ts, form=args.form), ADAPTIVE_LEVELS),
             ("rk4_split", rk4_split_step_function(ts, args.form), ADAPTIVE_LEVELS),
             ("rig:rk4_adaptive", _rig_ladder("rk4_adaptive", ts, args.form),
              RIG_ADAPTIVE_LEVELS),
             ("rig:rk4_split", _rig_ladder("rk4_split", ts, args.form), RIG_ADAPTIVE_LEVELS))
    for solver, f, rungs in steps:
        xn, levels, evals = (np.array(v) for v in f.map(n)(res.states[:-1].T, inputs.T, p))
        levels = levels.ravel()
        err = (np.abs(xn.T - ref) / STATE_SCALE).max(axis=1)
        counts = ", ".join(f"{int(np.sum(levels == k))} at {k}" for k in rungs)
        print(f"  {solver:16s} samples per substeps: {counts}; RHS evaluations per sample "
              f"{evals.mean():.2f}; one-sample error against RK4-128: largest "
              f"{err.max():.2e}, 99th percentile {np.percentile(err, 99):.2e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
