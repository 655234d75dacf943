"""Does the issue-12 Monte-Carlo study say the same with another plant integrator?

Usage: python analysis/solver_agreement.py [--runs 20] [--solvers rk4,rk4_adaptive]
       [--workers 1] [--trajectories CONTROLLER]

A solver may carry the simulated plant's smooth-limit form after a colon, e.g.
``--solvers rk4_adaptive,rk4_adaptive:polynomial`` (the model against its fast form,
:data:`smehs_sym.plant.blocks.SMOOTH_FORMS`; default ``exact``).

Runs the study (``smehs_sym.paper.monte_carlo.run_monte_carlo``, default settings: every
controller, rig effects on, compiled) once per solver on the same draws and noise, and
prints per controller and metric the medians, the 95th percentiles and the runs without
a number under each solver, the relative difference of the medians, the median and
largest per-run relative difference and how many runs differ by more than 10 % (or have
a number under one solver only), then the runs whose verdict differs and how many of the
summary's printed cells (median, p5, p95 and worst to the 3 significant digits the study
prints, and the count of runs without a number) differ. The first solver is the
reference: ``--solvers cvodes,rk4_adaptive,rk4_split`` measures each fast solver's
distance to CVODES (rtol 1e-10; about 4 minutes for 20 rigs).

``--trajectories CONTROLLER`` instead compares the with-ADS §5.3 runs of that controller
(the study's rigs, rig effects and controllers) as trajectories: per rig and solver the
largest |x_L − x_L,ref| (mm) and max over samples and states of |x − x_ref|/STATE_SCALE
against the first solver, then their medians and maxima over the rigs: how far the
closed loop itself moves when only the integrator changes.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from smehs_sym.loop.plant_step import STATE_SCALE
from smehs_sym.loop.simulate import simulate
from smehs_sym.paper import monte_carlo as mc


def _rel(a: float, b: float) -> float:
    if not (math.isfinite(a) and math.isfinite(b)):
        return math.nan
    return abs(a - b) / max(abs(a), abs(b), 1e-300)


def _printed(value: float) -> str:
    # as the study's tables print a number (smehs_sym.presentation.monte_carlo)
    return "nan" if not math.isfinite(value) else f"{value:.3g}"


def _has(v: float | None) -> bool:
    return v is not None and math.isfinite(v)


def _trajectories(controller: str, runs: int, solvers: list[str]) -> None:
    settings = mc.MonteCarloSettings(runs=runs, controllers=(controller,))
    draws = mc.draw_rigs(runs, settings.seed, settings.ranges, settings.nominal)
    built = mc._controllers(controller, settings.nominal, settings.sample_time,
                            settings.gain(), None, settings.sensor_lag())["with_ads"]
    _, damping = settings.scenarios()
    dist: dict[str, list[tuple[float, float]]] = {s: [] for s in solvers[1:]}
    for d in draws:
        effects = settings.effects.with_seed(d.effects_seed)
        runs_ = {s: simulate(built, damping, d.rig, solver=s, compiled=True, effects=effects)
                 for s in solvers}
        ref = runs_[solvers[0]]
        line = f"rig {d.index:3d}"
        for s in solvers[1:]:
            x = runs_[s].states[:, :8]
            x_l = float(np.max(np.abs(x[:, 0] - ref.states[:, 0]))) * 1e3
            scaled = float(np.max(np.abs(x - ref.states[:, :8]) / STATE_SCALE))
            dist[s].append((x_l, scaled))
            line += f"; {s} {x_l:.4f} mm, {scaled:.3g} scaled"
        print(line)
    print(f"{controller} with ADS, {runs} rigs, against {solvers[0]}:")
    for s, v in dist.items():
        a = np.array(v)
        print(f"  {s}: max |x_L - x_L,ref| median {np.median(a[:, 0]):.4f} mm, largest "
              f"{a[:, 0].max():.4f} mm; max |x - x_ref|/STATE_SCALE median "
              f"{np.median(a[:, 1]):.3g}, largest {a[:, 1].max():.3g}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=20, help="rigs (default 20)")
    parser.add_argument("--solvers", default="rk4,rk4_adaptive",
                        help="comma-separated; the first is the reference")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--trajectories", metavar="CONTROLLER",
                        help="compare the with-ADS runs of CONTROLLER as trajectories")
    args = parser.parse_args()
    solvers = [s.strip() for s in args.solvers.split(",") if s.strip()]
    if len(solvers) < 2 or args.runs < 1:
        print("error: --solvers needs two solvers and --runs a positive number",
              file=sys.stderr)
        return 2
    if args.trajectories is not None:
        if args.trajectories not in mc.DEFAULT_CONTROLLERS:
            print(f"error: --trajectories {args.trajectories!r} is not one of "
                  f"{', '.join(mc.DEFAULT_CONTROLLERS)}", file=sys.stderr)
            return 2
        _trajectories(args.trajectories, args.runs, solvers)
        return 0

    def settings(entry: str) -> mc.MonteCarloSettings:
        solver, _, form = entry.partition(":")
        return mc.MonteCarloSettings(runs=args.runs, solver=solver,
                                     plant_form=form or "exact")

    studies = {s: mc.run_monte_carlo(settings(s), workers=args.workers) for s in solvers}
    ref_name = solvers[0]
    ref = studies[ref_name]
    print(f"{args.runs} rigs, seed {ref.settings.seed}; wall: " + ", ".join(
        f"{s} {st.wall_time:.0f} s" for s, st in studies.items()))
    for other in solvers[1:]:
        st = studies[other]
        print(f"\n{other} against {ref_name} (relative differences)")
        cells = total_cells = 0
        for name in ref.settings.controllers:
            for key, label, _unit, scale in mc.METRICS:
                a, b = ref.summary(name, key), st.summary(name, key)
                ra = [r[key] for r in ref.rows if r["controller"] == name]
                rb = [r[key] for r in st.rows if r["controller"] == name]
                per_run = [_rel(x, y) for x, y in zip(ra, rb)
                           if x is not None and y is not None]
                per_run = [d for d in per_run if math.isfinite(d)]
                apart = (sum(d > 0.1 for d in per_run)
                         + sum(_has(x) != _has(y) for x, y in zip(ra, rb)))
                cells += sum(_printed(getattr(a, q) * scale) != _printed(getattr(b, q) * scale)
                             for q in ("median", "p5", "p95", "worst"))
                cells += a.failures != b.failures
                total_cells += 5
                print(f"  {name:8s} {label:34s} median {a.median:.4g} / {b.median:.4g} "
                      f"({_rel(a.median, b.median):.1%}); p95 {a.p95:.4g} / {b.p95:.4g}; "
                      f"no number {a.failures} / {b.failures}; per run: median "
                      f"{np.median(per_run) if per_run else math.nan:.1%}, largest "
                      f"{max(per_run) if per_run else math.nan:.1%}; runs > 10 % apart or with "
                      f"a number under one only: {apart}")
        flips = [(ra["rig"], ra["controller"], v, ra[f"{v}.status"], rb[f"{v}.status"])
                 for ra, rb in zip(ref.rows, st.rows) for v in mc.VARIANTS
                 if ra[f"{v}.status"] != rb[f"{v}.status"]]
        total = len(ref.rows) * len(mc.VARIANTS)
        print(f"  verdicts that differ: {len(flips)} of {total} runs: " + "; ".join(
            f"rig {i} {c} {v}: {x} / {y}" for i, c, v, x, y in flips))
        print(f"  printed summary cells that differ: {cells} of {total_cells}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
