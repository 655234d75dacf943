"""Whether a closed-loop run still oscillates at its end: the loop verdict.

A run's last ``window`` seconds of p1, p2, u1 and u2 are high-passed (a centred moving
average of :data:`OSCILLATION_HIGH_PASS` removed) and their peak-to-peak swings compared
with :data:`SUSTAINED_PRESSURE_SWING` and :data:`SUSTAINED_COMMAND_SWING`. A swing above
its limit is a sustained oscillation (a limit cycle or a growing mode) when it is periodic
(:func:`periodicity`, :data:`PERIODIC_CORRELATION`), growing (:data:`GROWTH_FACTOR`) or
a narrow line of its Welch spectrum (:func:`spectral_line`, :data:`LINE_RATIO`);
otherwise it is chattering (sensor noise through the controller). :func:`loop_verdict`
returns the judgement as a :class:`LoopVerdict`. (Moved from
:mod:`smehs_sym.loop.metrics`, which re-exports every name.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from smehs_sym.loop.result import SimulationResult

SUSTAINED_PRESSURE_SWING = 0.5e6
"""A high-passed p1 or p2 swinging more than this (peak-to-peak, Pa) in a run's last
second, periodically or growing, means a sustained oscillation (a limit cycle or a growing
mode), not a settled or tracking loop (whose pressures follow the slow reference within a
few kPa)."""
SUSTAINED_COMMAND_SWING = 0.2
"""The same for the high-passed commands u1, u2 (normalised)."""
OSCILLATION_HIGH_PASS = 0.05
"""Length of the centred moving average removed before measuring the swings, s: keeps
oscillations faster than ~20 Hz (the hydraulic and valve modes) and drops the motion
that follows the reference."""
PERIODIC_CORRELATION = 0.5
"""A swing counts as an oscillation when its normalised autocorrelation comes back above
this after its first zero crossing (a limit cycle returns to ~1 one period later); a
swing that does not is broadband activity: sensor noise passed to the commands
("chattering"), which wears valves but is no loss of stability. For a sinusoid in white
noise the return is about S/(S + N) (S, N the powers), so a limit cycle is recognised
while its power is at least the noise's; a weaker one is reported as chattering (flagged,
counted, never silent). On the realistic rig (``RigEffects()``) the default BSTDNDO's
tail swings are of the second kind and the cascade with ADS's of the first:
``loop_verdict(simulate(..., effects=RigEffects(seed=1))).periodicity`` shows it, and
the Monte-Carlo study counts both (docs/rig_effects.md)."""
LINE_RATIO = 8.0
"""A swing also counts as an oscillation when its Welch spectrum has a narrow line this
many times the local noise floor on *both* sides (:func:`spectral_line`): a limit cycle
weaker than the noise, which the autocorrelation (:data:`PERIODIC_CORRELATION`) misses.
Over a 1 s tail at 1 kHz (256-sample segments, 3.9 Hz bins, 6-7 averaged) the largest
ratio of white noise stays a few times below this and a sinusoid of 0.3 times the noise's
power in it lies above it; a broad hump of a coloured spectrum (a damped loop mode driven
by noise) stays low because one side's floor rises with it (tests/test_metrics.py checks
all three on seeded signals)."""
LINE_MIN_FREQUENCY = 1.0 / OSCILLATION_HIGH_PASS
"""Lines below this frequency (Hz) are not searched: the verdict's swings leave them out
(the motion that follows the reference); with the floors' reach the lowest line judged
over a 1 s tail at 1 kHz is at about 27 Hz."""
LINE_GAP = 1
"""Bins either side of a candidate line left out of its floor (the Hann window's leakage)."""
LINE_SIDE = 6
"""Bins on each side, after the gap, whose median is that side's noise floor."""
GROWTH_FACTOR = 2.0
"""A swing whose last quarter of the window is this many times its first quarter is a
growing mode, periodic or not."""


def periodicity(signal: np.ndarray) -> float:
    """How periodic a zero-mean-ish signal is: the largest normalised autocorrelation after
    its first zero crossing, up to half its length.

    Parameters
    ----------
    signal : numpy.ndarray
        Samples at a constant rate (any unit).

    Returns
    -------
    float
        In [−1, 1]: near 1 for a sustained oscillation, near 0 for broadband noise; 0 for a
        signal without a zero crossing in its first half or of zero variance.
    """
    x = np.asarray(signal, dtype=float) - float(np.mean(signal))
    n = x.size
    if n < 8 or not np.any(x):
        return 0.0
    spectrum = np.fft.rfft(x, 2 * n)
    correlation = np.fft.irfft(spectrum * np.conj(spectrum))[:n]
    correlation = correlation / correlation[0]
    half = correlation[: n // 2]
    negative = np.flatnonzero(half <= 0.0)
    if negative.size == 0:
        return 0.0
    return float(np.max(half[negative[0]:]))


@dataclass(frozen=True)
class SpectralLine:
    """The strongest narrow line of a signal's spectrum against its local noise floor.

    Attributes
    ----------
    frequency : float
        Centre of the line's bin, Hz (NaN if no bin could be judged).
    ratio : float
        Power of the line's bin over the larger of the two side floors (0 if none).
    resolution : float
        Bin width of the Welch estimate, Hz.
    """

    frequency: float
    ratio: float
    resolution: float


def welch_density(x: np.ndarray, rate: float, segment: int
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Welch's one-sided power spectral density with a periodic Hann window, segments of
    ``segment`` samples overlapping by half, each segment's least-squares line removed:
    what ``scipy.signal.welch(x, fs=rate, window="hann", nperseg=segment,
    detrend="linear")`` computes (to rounding, tests/test_metrics.py), in a few numpy
    operations on all segments at once (scipy's took ~3 ms per call, most of the verdict
    of a Monte-Carlo run).

    Parameters
    ----------
    x : numpy.ndarray
        Samples at a constant rate (any unit), at least ``segment``.
    rate : float
        Sample rate, Hz.
    segment : int
        Samples per segment (even, ≥ 4).

    Returns
    -------
    tuple of numpy.ndarray
        ``(frequency Hz, power unit²/Hz)``, ``segment // 2 + 1`` bins each.
    """
    step = segment - segment // 2
    count = (x.size - segment) // step + 1
    idx = np.arange(segment)
    segments = x[step * np.arange(count)[:, None] + idx]
    centred = idx - (segment - 1) / 2.0  # the line fit: mean and slope per segment
    slope = segments @ centred / (centred @ centred)
    detrended = segments - segments.mean(axis=1, keepdims=True) - slope[:, None] * centred
    window = 0.5 - 0.5 * np.cos(2.0 * np.pi * idx / segment)
    spectrum = np.fft.rfft(detrended * window, axis=1)
    power = (spectrum.real**2 + spectrum.imag**2).mean(axis=0) / (rate * (window @ window))
    power[1:-1 if segment % 2 == 0 else None] *= 2.0
    return np.fft.rfftfreq(segment, 1.0 / rate), power


def spectral_line(signal: np.ndarray, sample_time: float,
                  min_frequency: float = LINE_MIN_FREQUENCY) -> SpectralLine:
    """The bin of the Welch power spectrum that stands highest above the noise on both
    sides of it.

    Welch's estimate (Hann window, segments of the largest power of two up to a third
    of the signal, 50 % overlap, each segment's linear trend removed) is taken; for
    every bin at or above ``min_frequency`` whose neighbours exist the floor on each
    side is the median of
    :data:`LINE_SIDE` bins beyond a gap of :data:`LINE_GAP`, and the ratio is the bin's
    power over the larger floor. A sinusoid is a line (its power falls in one or two
    bins); noise, white or coloured, is not, and a broad hump is not either (the floor
    on one side rises with it).

    Parameters
    ----------
    signal : numpy.ndarray
        Samples at a constant rate (any unit), at least 64.
    sample_time : float
        Their spacing, s.
    min_frequency : float, optional
        Lowest frequency searched, Hz.

    Returns
    -------
    SpectralLine
        The best bin (ratio 0 and frequency NaN for a constant or too short signal).
    """
    x = np.asarray(signal, dtype=float)
    if not (math.isfinite(sample_time) and sample_time > 0.0):
        raise ValueError(f"sample_time = {sample_time!r} s must be positive and finite")
    if x.size < 64 or not np.all(np.isfinite(x)) or not np.any(x - x.mean()):
        return SpectralLine(math.nan, 0.0, math.nan)
    segment = 2 ** int(math.floor(math.log2(x.size / 3)))
    frequency, power = welch_density(x, 1.0 / sample_time, segment)
    reach = LINE_GAP + LINE_SIDE
    resolution = float(frequency[1] - frequency[0])
    centres = np.arange(reach, frequency.size - reach)
    centres = centres[frequency[centres] >= min_frequency]
    if centres.size == 0:
        return SpectralLine(math.nan, 0.0, resolution)
    # the floors of every candidate bin at once (one median per row of a sliding window;
    # a loop of two np.median calls per bin cost more than the compiled run itself)
    windows = np.lib.stride_tricks.sliding_window_view(power, LINE_SIDE)
    left = _row_medians(windows[centres - reach])
    right = _row_medians(windows[centres + LINE_GAP + 1])
    floor = np.maximum(left, right)
    ratio = np.where(floor > 0.0, power[centres] / np.where(floor > 0.0, floor, 1.0), 0.0)
    k = int(np.argmax(ratio))  # the first of equal ratios, as the loop over the bins took
    if not ratio[k] > 0.0:
        return SpectralLine(math.nan, 0.0, resolution)
    return SpectralLine(float(frequency[centres[k]]), float(ratio[k]), resolution)


def _row_medians(rows: np.ndarray) -> np.ndarray:
    """``np.median(rows, axis=1)`` by sorting the short rows: the same numbers (the middle
    one, or the mean of the two middle ones, (a + b) / 2 as numpy takes it), in less time
    than numpy's general median (tests/test_metrics.py)."""
    ordered = np.sort(rows, axis=1)
    m = rows.shape[1]
    if m % 2:
        return ordered[:, m // 2]
    return (ordered[:, m // 2 - 1] + ordered[:, m // 2]) / 2.0


@dataclass(frozen=True)
class LoopVerdict:
    """Whether a run's loop kept working to its end, and why not if it did not.

    Attributes
    ----------
    stable : bool
        False if the pressures or commands still oscillate (periodically, or growing) at
        the end of the run.
    pressure_swing, command_swing : float
        High-passed peak-to-peak over the run's last second, Pa and normalised.
    reason : str
        A sentence when ``stable`` is False, else ''.
    periodicity : float
        :func:`periodicity` of the signal whose swing is largest against its limit.
    chattering : bool
        The swings exceed their limits but are aperiodic and not growing: sensor noise
        driven through the controller (``stable`` stays True; :attr:`note` says it).
    note : str
        A sentence when ``chattering``, else ''.
    line_frequency : float
        :func:`spectral_line` of the signal whose swing is largest against its limit:
        the line's frequency, Hz (NaN if none was judged).
    line_ratio : float
        Its power over the local noise floor (0 if none was judged).
    """

    stable: bool
    pressure_swing: float
    command_swing: float
    reason: str
    periodicity: float = 0.0
    chattering: bool = False
    note: str = ""
    line_frequency: float = math.nan
    line_ratio: float = 0.0


def loop_verdict(result: SimulationResult, window: float = 1.0) -> LoopVerdict:
    """Sustained oscillation at the end of a run, from the high-passed signals of its last
    ``window`` seconds.

    A swing above its limit (:data:`SUSTAINED_PRESSURE_SWING`,
    :data:`SUSTAINED_COMMAND_SWING`) that is periodic (:data:`PERIODIC_CORRELATION`) or
    growing (:data:`GROWTH_FACTOR`), or whose tail has a narrow spectral line
    (:func:`spectral_line`, :data:`LINE_RATIO`: a limit cycle weaker than the noise) is a
    loop that limit-cycles or diverges, reported as such, never as a tracking or
    overshoot number; one that is none of these is chattering (noise through the
    controller), reported in :attr:`LoopVerdict.note`.

    Parameters
    ----------
    result : SimulationResult
        The run.
    window : float, optional
        Length of the judged tail, s (at most half the run).

    Returns
    -------
    LoopVerdict
    """
    t = result.time
    window = min(window, 0.5 * float(t[-1]))
    n = max(3, int(round(OSCILLATION_HIGH_PASS / result.sample_time)) | 1)
    kernel = np.ones(n) / n

    def high_passed(signal: np.ndarray) -> np.ndarray:
        if not np.all(np.isfinite(signal)):
            return np.array([np.inf])
        smooth = np.convolve(signal, kernel, mode="same")
        return (signal - smooth)[n:-n] if signal.size > 2 * n + 2 else signal - smooth

    def swing(x: np.ndarray) -> float:
        return float(np.ptp(x)) if np.all(np.isfinite(x)) else math.inf

    def growing(x: np.ndarray) -> bool:
        if not np.all(np.isfinite(x)):
            return True
        q = x.size // 4
        return q >= 4 and swing(x[-q:]) > GROWTH_FACTOR * max(swing(x[:q]), 1e-300)

    tail = t >= t[-1] - window - n * result.sample_time
    raw = {name: result.signal(name)[tail] for name in ("p1", "p2")}
    raw.update({name: result.signal(name)[tail[:-1]] for name in ("u1", "u2")})
    signals = {name: high_passed(x) for name, x in raw.items()}
    limits = {"p1": SUSTAINED_PRESSURE_SWING, "p2": SUSTAINED_PRESSURE_SWING,
              "u1": SUSTAINED_COMMAND_SWING, "u2": SUSTAINED_COMMAND_SWING}
    p_swing = max(swing(signals["p1"]), swing(signals["p2"]))
    u_swing = max(swing(signals["u1"]), swing(signals["u2"]))
    over = [name for name in signals if swing(signals[name]) > limits[name]]
    worst = max(signals, key=lambda name: swing(signals[name]) / limits[name])
    periodicities: dict[str, float] = {}

    def periodicity_of(name: str) -> float:
        # each signal's once (the worst one was computed twice, ~0.4 ms a run)
        if name not in periodicities:
            periodicities[name] = periodicity(signals[name])
        return periodicities[name]

    worst_periodicity = (periodicity_of(worst) if np.all(np.isfinite(signals[worst]))
                         else 1.0)
    found_lines: dict[str, SpectralLine] = {}

    def line(name: str) -> SpectralLine:
        # on the tail itself (each Welch segment detrended), not the high-passed signal,
        # whose rising edge near 1/OSCILLATION_HIGH_PASS would shape a broad hump into a
        # one-sided peak; each signal's once
        if name not in found_lines:
            x = raw[name][-round(window / result.sample_time):]
            found_lines[name] = (spectral_line(x, result.sample_time)
                                 if np.all(np.isfinite(x))
                                 else SpectralLine(math.nan, 0.0, math.nan))
        return found_lines[name]

    worst_line = line(worst)
    periodic = [name for name in over if growing(signals[name]) or
                periodicity_of(name) >= PERIODIC_CORRELATION]
    # a limit cycle weaker than the noise: a narrow line well above the local floor
    lines = {name: line(name) for name in over if name not in periodic}
    by_line = [name for name, found in lines.items() if found.ratio >= LINE_RATIO]
    oscillating = periodic + by_line
    stable = not oscillating
    swings = (f"high-passed p-p over the last {window:g} s: pressure {p_swing / 1e6:.3g} MPa, "
              f"command {u_swing:.3g}")
    reason = "" if stable else f"still oscillating at the end of the run ({swings})"
    if by_line and not periodic:
        strongest = max(by_line, key=lambda name: lines[name].ratio)
        found = lines[strongest]
        reason += (f"; weaker than the noise: a spectral line of {strongest} at "
                   f"{found.frequency:.3g} Hz, {found.ratio:.3g} times the local floor "
                   f"(limit {LINE_RATIO:g})")
    chattering = stable and bool(over)
    which = " and ".join(sorted({"pressures" if name[0] == "p" else "commands"
                                  for name in over}))
    note = "" if not chattering else (
        f"{which} chatter at the end of the run ({swings}; aperiodic, autocorrelation "
        f"{worst_periodicity:.2f} < {PERIODIC_CORRELATION:g}): sensor noise through the "
        "controller, not an oscillation")
    return LoopVerdict(stable, p_swing, u_swing, reason, worst_periodicity, chattering, note,
                       worst_line.frequency, worst_line.ratio)
