"""A 20-rig study of the throughput benchmark gives the rows it gave before the
Monte-Carlo runner's per-run Python was cut (main 2383622, issue 13): the draws, the
rig effects, the verdict and the metrics are unchanged. The runs are short and not
compiled (CasADi's VM: the same arithmetic on every machine, to libm), so the check is fast.
"""

from __future__ import annotations

import math

import pytest

from smehs_sym.benchmarks.throughput import StudySpec, damping_batch
from smehs_sym.loop.monte_carlo import summarise

PINNED = [
    ('ok', 0.004663370002121553, 0.136),
    ('ok', 0.005694316485592529, 0.07599999999999998),
    ('unstable', 0.005171112022693658, 0.157),
    ('ok', 0.006307765705889479, 0.19999999999999998),
    ('unstable', 0.005478274900591232, 0.18200000000000002),
    ('ok', 0.007235070992760856, 0.05099999999999999),
    ('ok', 0.00740303219255134, 0.145),
    ('ok', 0.006181276082412562, 0.136),
    ('unstable', 0.005739387821480882, 0.152),
    ('ok', 0.006931426029783583, 0.04000000000000001),
    ('ok', 0.005312032400834818, 0.11399999999999999),
    ('ok', 0.007490605413020851, 0.11399999999999999),
    ('unstable', 0.005212954496062391, 0.164),
    ('ok', 0.007381100872839039, 0.10999999999999999),
    ('ok', 0.00644778232221889, 0.05199999999999999),
    ('ok', 0.006150229385655362, 0.061),
    ('ok', 0.005079994237267793, 0.07300000000000001),
    ('ok', 0.005565041557381703, 0.099),
    ('ok', 0.00854432282273554, 0.11199999999999999),
    ('ok', 0.007572099685586017, 0.065),
]
"""(status, max overshoot m, oscillation duration s) of runs 0-19, seed 0, before."""


def test_the_20_rig_study_gives_the_rows_and_summary_it_gave_before() -> None:
    spec = StudySpec(runs=20, seed=0, duration=0.3, step_time=0.1, hold=0.03,
                     compiled=False)
    rows = damping_batch(spec, list(range(20)))
    assert [r[0] for r in rows] == [r[0] for r in PINNED]
    for got, want in zip(rows, PINNED):
        assert got[1:] == pytest.approx(want[1:], rel=1e-12, abs=0.0, nan_ok=True)
    for k in (1, 2):
        now = summarise([None if math.isnan(r[k]) else r[k] for r in rows])
        before = summarise([None if math.isnan(r[k]) else r[k] for r in PINNED])
        assert (now.count, now.failures) == (before.count, before.failures)
        assert [now.median, now.p5, now.p95, now.worst] == pytest.approx(
            [before.median, before.p5, before.p95, before.worst], rel=1e-12)
