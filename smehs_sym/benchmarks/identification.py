"""Case "identification": a 4-parameter fit on 1 kHz data (issue 15: < 60 s, 2 cores).

The log is the suggested closed-loop experiment run on a rig whose bulk modulus,
viscous friction and both rated flows differ from the start guess (+29 %, +50 %, −10 %,
+10 %), with seeded sensor noise; :func:`~smehs_sym.identification.fit.identify` is
timed from a fresh process's point of view (its first call builds the NLP). There is
no baseline: the figure has the issue's target only. That the fit recovers the rig
within its intervals is checked and reported in the notes.
"""

from __future__ import annotations

import time

from smehs_sym.benchmarks.harness import Figure, Report, Settings
from smehs_sym.identification.excitation import ExcitationDesign, run_on, suggest_experiment
from smehs_sym.identification.fit import identify
from smehs_sym.identification.logs import log_from_simulation
from smehs_sym.plant.params import PAPER_RIG

FIT = ("bulk_modulus", "viscous_friction", "meter_in_rated_flow", "meter_out_rated_flow")
TARGET_S = 60.0
"""Issue 15: a 4-parameter fit on 3 s of 1 kHz data finishes in under this, s."""


def benchmark_rig():
    """The rig the log comes from (the start guess is the paper rig).

    Returns
    -------
    RigParameters
        The paper rig with bulk modulus 900 MPa, viscous friction 3000 N·s/m, the
        meter-in rated flow −10 % and the meter-out rated flow +10 %.
    """
    return PAPER_RIG.replace(bulk_modulus=900e6, viscous_friction=3000.0,
                             meter_in_rated_flow=0.9 * PAPER_RIG.meter_in_rated_flow,
                             meter_out_rated_flow=1.1 * PAPER_RIG.meter_out_rated_flow)


def case_identification(settings: Settings, report: Report) -> None:
    """Time one 4-parameter fit (build + solve + confidence analysis).

    Parameters
    ----------
    settings : Settings
        The run's settings (``ident_duration``: seconds of 1 kHz data; ``quick``:
        no target).
    report : Report
        Gets the figure ``ident.fit4`` (wall time, s) and a note on the intervals.
    """
    duration = settings.ident_duration
    exp = suggest_experiment(FIT, PAPER_RIG, ExcitationDesign(duration=duration))
    rig = benchmark_rig()
    log = log_from_simulation(run_on(exp, rig, seed=1), name="benchmark log")
    t0 = time.perf_counter()
    result = identify([log], FIT, PAPER_RIG)
    wall = time.perf_counter() - t0
    s = result.solver
    covered = [p.name for p in result.parameters if p.contains(getattr(rig, p.name))]
    target = TARGET_S if not settings.quick else None
    report.figures.append(Figure(
        key="ident.fit4",
        title=f"identify(): {len(FIT)}-parameter fit ({', '.join(FIT)}) on {duration:g} s "
              f"of 1 kHz data, {log.samples} samples, RK4 {result.experiments[0].substeps} "
              "substeps per sample; wall time of the first call in the process (building "
              "the NLP, the solve, the confidence analysis)",
        unit="s", value=wall,
        target="" if target is None else f"< {target:g} s",
        met=None if target is None else bool(wall < target),
        note=f"Ipopt {s.status}, {s.iterations} iterations, solve {s.solve_time:.3g} s, "
             f"build {s.build_time:.3g} s"))
    errors = ", ".join(f"{p.name} {100 * p.relative_standard_error:.2g} %"
                       for p in result.parameters)
    report.notes.append(
        f"identification: {len(covered)} of {len(FIT)} true parameters inside their 95 % "
        f"intervals (relative SE: {errors}), s^2 = {result.variance_factor:.3g}, "
        f"cond(J'J) = {result.condition:.3g}; {s.variables} variables, {s.constraints} "
        "constraints")
