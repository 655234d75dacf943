"""Leaner exports of the shipped controller: instructions per step and both experiments.

Usage: python analysis/lean_step.py [--skip-instructions] [--skip-experiments]

For every variant of :data:`smehs_sym.codegen.lean.LEAN_VARIANTS` (rig folded into the
code, exact spool-model step, fewer TD substeps) prints, as Markdown, the callgrind
instructions per ``P_step`` (double and float, host gcc -O2, over the recorded §5.3 run)
and the figures of the tracking experiment and of the §5.3 load drop with ADS (CVODES),
beside the default. Folding does not change the controller's numbers, so a folded
variant's experiments are those of its discretisation (run once). A few minutes.
"""

import argparse
import sys
import tempfile
from pathlib import Path

from smehs_sym.benchmarks.controller_step import (
    build_c_driver,
    callgrind_instructions_per_step,
    recorded_closed_loop,
)
from smehs_sym.benchmarks.harness import Settings
from smehs_sym.codegen.lean import LEAN_VARIANTS, experiment_metrics

TARGET = 2000


def _instructions(variant, y, r, work: Path) -> tuple[float, float]:
    controller = variant.controller()
    counts = []
    for precision in ("double", "float"):
        build = build_c_driver(controller, y, r, work / f"{len(counts)}", precision)
        counts.append(callgrind_instructions_per_step(build, min(len(y), 1000)))
        work = work / "f"
    return counts[0], counts[1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-instructions", action="store_true")
    parser.add_argument("--skip-experiments", action="store_true")
    args = parser.parse_args()
    rows = []
    y = r = None
    if not args.skip_instructions:
        from smehs_sym.benchmarks.harness import ads_controller

        y, r, _ = recorded_closed_loop(ads_controller(), Settings.full())
    metrics = {}
    with tempfile.TemporaryDirectory(prefix="smehs_lean_") as tmp:
        for k, v in enumerate(LEAN_VARIANTS):
            row = [v.name]
            if not args.skip_instructions:
                d, f = _instructions(v, y[:1000], r[:1000], Path(tmp) / str(k))
                row += [f"{d:,.0f}", f"{f:,.0f}", "met" if d <= TARGET else "not met"]
            if not args.skip_experiments:
                key = (v.spool_model, v.td_substeps, v.ndo_method, v.td_acceleration)
                if key not in metrics:
                    metrics[key] = experiment_metrics(v)
                m = metrics[key]
                row += [f"{m.tracking_max_error * 1e3:.3f}", f"{m.tracking_rms_error * 1e3:.3f}",
                        m.tracking_status, f"{m.overshoot * 1e3:.3f}",
                        f"{m.overshoot_ratio:.3f}", f"{m.oscillation_duration:.3f}",
                        f"{m.u1_excursion * 1e3:.1f}", m.load_status]
            rows.append(row)
            print(" | ".join(row), file=sys.stderr, flush=True)
    head = ["variant"]
    if not args.skip_instructions:
        head += ["instructions double", "instructions float", f"<= {TARGET}"]
    if not args.skip_experiments:
        head += ["tracking max error [mm]", "tracking RMS [mm]", "tracking run",
                 "§5.3 first swing [mm]", "× plant alone", "settling (1 mm band) [s]",
                 "u1 overshooting [ms]", "§5.3 run"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for row in rows:
        print("| " + " | ".join(row) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
