"""Compare Monte-Carlo studies run with differently tuned gains (issue 12).

Usage: python analysis/tuning_comparison.py LABEL=DIR [LABEL=DIR ...]

Each DIR is the ``--out`` folder of a ``smehs-sym montecarlo`` run (its results.csv).
Prints one Markdown row per study and controller: for each experiment the runs that gave
a number, the runs the verdict called unstable (limit cycle, growth or failure) and the
chattering ones (which keep their numbers), the median of the experiment's headline
metric, and the median plant-alone first swing of the same rigs.
"""

from __future__ import annotations

import csv
import statistics
import sys
from pathlib import Path

VARIANTS = (("tracking", "tracking.max_error", "max tracking error"),
            ("without_ads", "without_ads.overshoot", "overshoot without ADS"),
            ("with_ads", "with_ads.overshoot", "overshoot with ADS"))


def _number(text: str) -> float | None:
    return None if text in ("", "None") else float(text)


def rows(label: str, folder: Path) -> list[str]:
    """The Markdown rows of one study."""
    with (folder / "results.csv").open(newline="") as f:
        table = list(csv.DictReader(f))
    out = []
    for controller in dict.fromkeys(r["controller"] for r in table):
        mine = [r for r in table if r["controller"] == controller]
        cells = []
        for variant, key, _ in VARIANTS:
            good = [_number(r[key]) for r in mine if r[f"{variant}.status"] == "ok"]
            good = [v * 1e3 for v in good if v is not None]
            bad = sum(r[f"{variant}.status"] != "ok" for r in mine)
            chatter = sum(r[f"{variant}.chattering"] == "True" for r in mine)
            median = f"{statistics.median(good):.3g}" if good else "no number"
            cells.append(f"{len(good)} / {bad} / {chatter} | {median}")
        alone = [_number(r["without_ads.plant_alone"]) for r in mine]
        alone = [v * 1e3 for v in alone if v is not None]
        swing = f"{statistics.median(alone):.3g}" if alone else "no number"
        out.append(f"| {label} | {controller} | " + " | ".join(cells) + f" | {swing} |")
    return out


def main(argv: list[str]) -> int:
    """Print the comparison of the studies ``LABEL=DIR``."""
    if not argv or any("=" not in a for a in argv):
        print("usage: python analysis/tuning_comparison.py LABEL=DIR [LABEL=DIR ...]",
              file=sys.stderr)
        return 2
    head = "| gains | controller | " + " | ".join(
        f"{name}: numbers / unstable / chattering | median mm" for _, _, name in VARIANTS)
    print(head + " | plant-alone swing mm |")
    print("|" + "---|" * (3 + 2 * len(VARIANTS)))
    for arg in argv:
        label, folder = arg.split("=", 1)
        path = Path(folder)
        if not (path / "results.csv").is_file():
            print(f"{folder}: no results.csv (the --out folder of smehs-sym montecarlo)",
                  file=sys.stderr)
            return 2
        print("\n".join(rows(label, path)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
