"""Which rungs of the adaptive RK4 ladder a closed-loop run took (shared by the tests of
rk4_adaptive and rk4_split)."""

from __future__ import annotations

import numpy as np

from smehs_sym.loop import plant_step as ps
from smehs_sym.plant.params import PAPER_RIG


def rung_counts(result, step) -> tuple[dict[int, tuple[int, int, int]], float]:
    """Samples per rung of ``step`` on a closed-loop run (its own states and commands
    replayed: the step is deterministic, so these are the rungs the loop took), each as
    (count, first sample, last sample), and the mean RHS evaluations per sample."""
    n = result.commands.shape[0]
    inputs = np.column_stack([result.commands, result.load_force, np.zeros((n, 3))])
    _, levels, evals = step.map(n)(result.states[:-1].T, inputs.T, PAPER_RIG.to_vector())
    levels = np.array(levels).ravel()
    counts = {}
    for k in ps.ADAPTIVE_LEVELS:
        at = np.flatnonzero(levels == k)
        counts[k] = (at.size, int(at.min()), int(at.max())) if at.size else (0, -1, -1)
    return counts, float(np.mean(np.array(evals)))
