"""Metrics on hand-made trajectories whose answers are known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from smehs_sym.loop.metrics import load_step_metrics, relative_change, tracking_metrics
from smehs_sym.loop.simulate import SimulationResult
from smehs_sym.plant.params import PAPER_RIG


def _result(t: np.ndarray, error: np.ndarray, x_d: float = 0.1) -> SimulationResult:
    n = t.size - 1
    states = np.zeros((t.size, 8))
    states[:, 0] = x_d + error
    return SimulationResult(
        time=t, states=states, commands=np.zeros((n, 2)),
        references=np.column_stack([np.full(t.size, x_d), np.full(t.size, 2.5e6)]),
        load_force=np.zeros(n), controller_states=np.zeros((t.size, 0)),
        diagnostics=np.zeros((n, 0)),
        state_names=("x_L", "v_L", "p1", "p2", "x_v1", "v_v1", "x_v2", "v_v2"),
        reference_names=("x_d", "p2_set"), controller_state_names=(),
        diagnostic_names=(), controller_name="hand", scenario_name="hand", solver="none",
        sample_time=float(t[1] - t[0]), rig=PAPER_RIG,
        controller_parameters=np.zeros(0))


def test_tracking_metrics_of_a_sine():
    t = np.arange(2001) * 1e-3
    e = 2e-3 * np.sin(2 * np.pi * t)  # max 2 mm at t = 0.25 s, RMS 2/sqrt(2) mm
    m = tracking_metrics(_result(t, e))
    assert m.max_abs_error == pytest.approx(2e-3, rel=1e-9)
    assert m.time_of_max == pytest.approx(0.25)
    assert m.rms_error == pytest.approx(2e-3 / math.sqrt(2), rel=1e-3)
    window = tracking_metrics(_result(t, e), start=0.5, end=0.6)
    assert window.max_abs_error == pytest.approx(abs(e[600]), rel=1e-9)
    with pytest.raises(ValueError, match="contains no sample"):
        tracking_metrics(_result(t, e), start=5.0, end=6.0)


def test_load_step_metrics_of_a_damped_oscillation():
    # e = A·exp(−στ)·sin(ωτ) after the step at 1 s; before it, 0.
    ts, a, sigma, omega = 1e-4, 15e-3, 20.0, 2 * np.pi * 12
    t = np.arange(int(round(2.0 / ts)) + 1) * ts
    tau = np.maximum(t - 1.0, 0.0)
    e = np.where(t >= 1.0, a * np.exp(-sigma * tau) * np.sin(omega * tau), 0.0)
    m = load_step_metrics(_result(t, e), 1.0, band=1e-3)
    # Peak: tan(ωτ) = ω/σ.
    tau_peak = math.atan(omega / sigma) / omega
    assert m.max_overshoot == pytest.approx(a * math.exp(-sigma * tau_peak)
                                            * math.sin(omega * tau_peak), rel=1e-4)
    assert m.time_of_max_overshoot == pytest.approx(1.0 + tau_peak, abs=ts)
    # Settling: the last sample with |e| > band, brute force independently of the code.
    outside = np.flatnonzero((np.abs(e) > 1e-3) & (t >= 1.0))
    assert m.oscillation_duration == pytest.approx(t[outside[-1] + 1] - 1.0, abs=1e-12)
    # The envelope bounds it: A·exp(−στ) = band at τ = ln(A/band)/σ.
    assert m.oscillation_duration <= math.log(a / 1e-3) / sigma
    assert m.settled and m.band == 1e-3


def test_no_excursion_settles_at_once_and_late_excursion_is_not_settled():
    t = np.arange(2001) * 1e-3
    quiet = load_step_metrics(_result(t, np.full(t.size, 1e-4)), 1.0)
    assert quiet.oscillation_duration == 0.0 and quiet.settled
    late = np.where(t > 1.9, 5e-3, 0.0)
    m = load_step_metrics(_result(t, late), 1.0)
    assert not m.settled and m.max_overshoot == pytest.approx(5e-3, rel=1e-12)
    short_hold = np.where((t > 1.0) & (t < 1.9), 5e-3, 0.0)  # back in band 0.1 s before end
    m2 = load_step_metrics(_result(t, short_hold), 1.0, minimum_hold=0.2)
    assert not m2.settled and m2.oscillation_duration == pytest.approx(0.9)


def test_bad_metric_input():
    t = np.arange(11) * 0.1
    with pytest.raises(ValueError, match="settling band = 0.0 m must be positive"):
        load_step_metrics(_result(t, np.zeros(11)), 0.5, band=0.0)
    with pytest.raises(ValueError, match="step_time = 2.0 s is not inside the run"):
        load_step_metrics(_result(t, np.zeros(11)), 2.0)
    bad = np.zeros(11)
    bad[3] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        tracking_metrics(_result(t, bad))


def test_relative_change_reproduces_the_papers_percentages():
    assert relative_change(2.35, 3.62) == pytest.approx(-35.08, abs=0.01)
    assert relative_change(0.13, 0.22) == pytest.approx(-40.9, abs=0.1)
    assert relative_change(13.6, 15.2) == pytest.approx(-10.5, abs=0.05)
    with pytest.raises(ValueError, match="undefined"):
        relative_change(1.0, 0.0)


def test_tail_oscillation_of_known_swings():
    # p1 = 10 MPa + 0.05 MPa·sin(2π·25 t) (peaks on the 1 ms grid), p2 swinging only
    # before the tail, a command square wave of ±0.02 only in the tail: closed-form
    # peak-to-peaks.
    from smehs_sym.loop.metrics import tail_oscillation

    t = np.arange(2001) * 1e-3
    res = _result(t, 1e-5 * np.sin(2 * np.pi * 25 * t))
    states = res.states.copy()
    states[:, 2] = 10e6 + 0.05e6 * np.sin(2 * np.pi * 25 * t)
    states[:, 3] = np.where(t < 1.4, 1e6 * np.cos(t), 0.3e6)
    commands = np.zeros((t.size - 1, 2))
    commands[:, 0] = np.where(t[:-1] >= 1.5, 0.02 * np.sign(np.sin(2 * np.pi * 10 * t[:-1])),
                              0.5)
    from dataclasses import replace

    res = replace(res, states=states, commands=commands)
    tail = tail_oscillation(res, 0.5)
    assert (tail.start, tail.end) == (1.5, 2.0)
    assert tail.pressure_swing == pytest.approx(0.1e6, rel=1e-6)  # p1's 2·0.05 MPa
    assert tail.command_swing == pytest.approx(0.04, rel=1e-12)  # 0.5 before is outside
    assert tail.position_swing == pytest.approx(2e-5, rel=1e-6)
    with pytest.raises(ValueError, match="tail window = 3.0 s"):
        tail_oscillation(res, 3.0)


def test_load_step_judged_up_to_an_end_time():
    """A duty cycle judges each step within its hold: what follows the hold (the next
    stroke's tracking error) does not count."""
    t = np.arange(3001) * 1e-3
    e = np.where((t >= 1.0) & (t < 1.2), 5e-3, 0.0) + np.where(t > 2.0, 4e-3, 0.0)
    whole = load_step_metrics(_result(t, e), 1.0)
    held = load_step_metrics(_result(t, e), 1.0, end=2.0)
    assert not whole.settled and whole.oscillation_duration == pytest.approx(2.0)
    assert held.settled and held.oscillation_duration == pytest.approx(0.2)
    assert held.max_overshoot == pytest.approx(5e-3)
    with pytest.raises(ValueError, match="end = 0.5 s"):
        load_step_metrics(_result(t, e), 1.0, end=0.5)


def _with_commands(t: np.ndarray, u1: np.ndarray) -> SimulationResult:
    from dataclasses import replace

    res = _result(t, np.zeros(t.size))
    states = res.states.copy()
    states[:, 2], states[:, 3] = 10e6, 2.5e6
    commands = np.zeros((t.size - 1, 2))
    commands[:, 0] = u1
    return replace(res, states=states, commands=commands)


def test_verdict_tells_a_limit_cycle_from_noise_chatter_and_growth():
    # The same 0.3 peak-to-peak command swing, above the 0.2 limit in all three cases: a
    # 25 Hz limit cycle (autocorrelation back to ~1 after 40 ms) is unstable; white noise
    # of the same swing (autocorrelation ~0 after lag 0) is chattering, stable; a growing
    # aperiodic swing (x2 per quarter window) is unstable.
    from smehs_sym.loop.oscillation import PERIODIC_CORRELATION, loop_verdict, periodicity

    t = np.arange(3001) * 1e-3
    tk = t[:-1]
    cycle = 0.15 * np.sin(2 * np.pi * 25 * tk)
    noise = np.random.default_rng(0).uniform(-0.15, 0.15, tk.size)
    growing = noise * np.exp(np.maximum(tk - 2.0, 0.0) * 4 * np.log(2.0))
    assert periodicity(cycle[-1000:]) > 0.9
    assert abs(periodicity(noise[-1000:])) < 0.2 < PERIODIC_CORRELATION

    limit_cycle = loop_verdict(_with_commands(t, cycle))
    assert not limit_cycle.stable and "oscillating" in limit_cycle.reason
    assert not limit_cycle.chattering and limit_cycle.periodicity > 0.9

    chatter = loop_verdict(_with_commands(t, noise))
    assert chatter.stable and chatter.chattering and chatter.reason == ""
    assert chatter.command_swing > 0.2 and "sensor noise" in chatter.note

    grows = loop_verdict(_with_commands(t, growing))
    assert not grows.stable and not grows.chattering

    # A limit cycle with twice the noise's power is still recognised (return ~ S/(S+N)).
    rng = np.random.default_rng(1)
    buried = 0.1 * np.sin(2 * np.pi * 30 * tk) + rng.normal(0.0, 0.05, tk.size)
    mixed = loop_verdict(_with_commands(t, buried))
    assert mixed.command_swing > 0.2 and not mixed.stable, mixed

    quiet = loop_verdict(_with_commands(t, 0.1 * noise))
    assert quiet.stable and not quiet.chattering and quiet.note == ""


def _coloured(rng: np.random.Generator, size: int) -> np.ndarray:
    """First-order low-passed white noise (pole 0.9) and a damped resonance (AR(2) with
    poles of radius 0.89 near 90 Hz at 1 kHz): coloured, a broad hump, no line."""
    from scipy.signal import lfilter

    low = lfilter([1.0], [1.0, -0.9], rng.standard_normal(size))
    hump = lfilter([1.0], [1.0, -1.6, 0.8], rng.standard_normal(size))
    return low / low.std() + hump / hump.std()


def test_spectral_line_finds_a_sinusoid_weaker_than_the_noise_and_no_line_in_noise():
    from smehs_sym.loop.oscillation import LINE_RATIO, spectral_line

    rng = np.random.default_rng(12)
    t = np.arange(1000) * 1e-3
    found, noise_only, coloured_only = [], [], []
    for _trial in range(40):
        white = rng.standard_normal(t.size)  # power 1
        f0 = rng.uniform(30.0, 450.0)
        # power 0.3 of the noise's: amplitude sqrt(2*0.3)
        sine = math.sqrt(0.6) * np.sin(2 * np.pi * f0 * t + rng.uniform(0, 2 * np.pi))
        line = spectral_line(white + sine, 1e-3)
        found.append(line.ratio)
        assert abs(line.frequency - f0) <= line.resolution, (f0, line)
        noise_only.append(spectral_line(white, 1e-3).ratio)
        coloured = _coloured(rng, t.size)
        coloured_only.append(spectral_line(coloured, 1e-3).ratio)
        # the same line in coloured noise of the same power, above its low-frequency bulk
        if f0 > 200.0:
            assert spectral_line(coloured / coloured.std() + sine, 1e-3).ratio >= LINE_RATIO
    assert min(found) >= LINE_RATIO > max(noise_only) and max(coloured_only) < LINE_RATIO
    # the autocorrelation alone misses such a line (its return is about S/(S+N) = 0.23)
    from smehs_sym.loop.oscillation import PERIODIC_CORRELATION, periodicity

    assert periodicity(white + sine) < PERIODIC_CORRELATION
    # degenerate input: nothing to judge
    assert spectral_line(np.ones(1000), 1e-3).ratio == 0.0
    assert spectral_line(np.zeros(10), 1e-3).ratio == 0.0
    with pytest.raises(ValueError, match="sample_time"):
        spectral_line(white, 0.0)


def test_verdict_sees_a_limit_cycle_weaker_than_the_noise():
    from smehs_sym.loop.oscillation import LINE_RATIO, loop_verdict

    t = np.arange(3001) * 1e-3
    tk = t[:-1]
    rng = np.random.default_rng(3)
    noise = rng.normal(0.0, 0.06, tk.size)  # p-p about 0.4: above the 0.2 limit
    weak = math.sqrt(0.3 * 2) * 0.06 * np.sin(2 * np.pi * 74 * tk)  # 0.3 x the power
    buried = loop_verdict(_with_commands(t, noise + weak))
    assert not buried.stable and not buried.chattering, buried
    assert buried.periodicity < 0.5  # the autocorrelation alone would call it chatter
    assert "spectral line of u1 at" in buried.reason and buried.line_ratio >= LINE_RATIO
    assert abs(buried.line_frequency - 74.0) < 4.0
    chatter = loop_verdict(_with_commands(t, noise))
    assert chatter.stable and chatter.chattering and chatter.line_ratio < LINE_RATIO
    coloured = loop_verdict(_with_commands(t, 0.06 * _coloured(rng, tk.size)))
    assert coloured.stable and coloured.chattering, coloured
    grows = loop_verdict(_with_commands(
        t, noise * np.exp(np.maximum(tk - 2.0, 0.0) * 4 * np.log(2.0))))
    assert not grows.stable


def _spectral_line_by_loop(x: np.ndarray, ts: float):
    """The line search bin by bin, as first written (an independent route)."""
    from scipy.signal import welch

    from smehs_sym.loop.oscillation import LINE_GAP, LINE_MIN_FREQUENCY, LINE_SIDE

    segment = 2 ** int(math.floor(math.log2(x.size / 3)))
    f, power = welch(x, fs=1.0 / ts, window="hann", nperseg=segment, detrend="linear")
    reach = LINE_GAP + LINE_SIDE
    best, where = 0.0, math.nan
    for i in range(reach, f.size - reach):
        if f[i] < LINE_MIN_FREQUENCY:
            continue
        floor = max(np.median(power[i - reach:i - LINE_GAP]),
                    np.median(power[i + LINE_GAP + 1:i + reach + 1]))
        if floor > 0.0 and power[i] / floor > best:
            best, where = float(power[i] / floor), float(f[i])
    return where, best


def test_welch_density_is_scipys_welch():
    from scipy.signal import welch

    from smehs_sym.loop.oscillation import welch_density

    rng = np.random.default_rng(0)
    for _ in range(40):
        n = int(rng.integers(64, 4000))
        seg = 2 ** int(math.floor(math.log2(n / 3)))
        x = (rng.normal(size=n) + np.linspace(0.0, 10.0 * rng.normal(), n)
             + 3.0 * np.sin(np.arange(n) * rng.uniform(0.0, 3.0)))
        f, p = welch(x, fs=1e3, window="hann", nperseg=seg, detrend="linear")
        g, q = welch_density(x, 1e3, seg)
        assert np.allclose(f, g, rtol=1e-15, atol=0.0)
        assert np.max(np.abs(p - q)) < 1e-12 * np.max(p)


def test_spectral_line_vectorised_equals_the_bin_by_bin_search():
    """Route 2: scipy's Welch and a loop over the bins (the search as first written)."""
    from smehs_sym.loop.oscillation import spectral_line

    rng = np.random.default_rng(3)
    for trial in range(60):
        n = int(rng.integers(64, 2500))
        t = np.arange(n) * 1e-3
        x = rng.normal(size=n) * rng.uniform(0.0, 1.0) + rng.uniform(0.0, 3.0) * np.sin(
            2 * np.pi * rng.uniform(1.0, 400.0) * t)
        if trial % 5 == 0:
            x = np.round(x * 3) / 3  # quantised: equal powers, ties in the medians
        where, best = _spectral_line_by_loop(x, 1e-3)
        line = spectral_line(x, 1e-3)
        assert line.ratio == pytest.approx(best, rel=1e-9, abs=0.0)
        assert (math.isnan(where) and math.isnan(line.frequency)) or line.frequency == where


def test_the_verdict_names_are_still_importable_from_metrics() -> None:
    """The loop verdict moved to loop/oscillation.py; loop.metrics re-exports it."""
    from smehs_sym.loop import metrics, oscillation

    for name in ("loop_verdict", "LoopVerdict", "spectral_line", "SpectralLine",
                 "periodicity", "welch_density", "LINE_RATIO", "PERIODIC_CORRELATION",
                 "SUSTAINED_PRESSURE_SWING", "SUSTAINED_COMMAND_SWING", "GROWTH_FACTOR",
                 "OSCILLATION_HIGH_PASS", "LINE_GAP", "LINE_SIDE", "LINE_MIN_FREQUENCY"):
        assert getattr(metrics, name) is getattr(oscillation, name), name


def test_row_medians_are_numpy_s_to_the_bit() -> None:
    from smehs_sym.loop.oscillation import _row_medians

    rng = np.random.default_rng(5)
    for width in (1, 2, 5, 6, 7):
        rows = rng.lognormal(0.0, 3.0, size=(200, width)) * 10.0 ** rng.integers(-8, 8)
        rows[::7, :] = rows[::7, :1]  # ties
        assert np.array_equal(_row_medians(rows), np.median(rows, axis=1))
