"""Performance metrics of closed-loop runs, defined precisely.

All metrics are computed on the sample grid t_k = k·Ts of a
:class:`~smehs_sym.loop.simulate.SimulationResult`, from the position error
``e_k = x_L(t_k) − x_d(t_k)`` (m).

* **Max tracking error** (§5.2): ``max_k |e_k|`` over ``start ≤ t_k ≤ end``
  (default: the whole run; the runs start at a standstill operating point on the
  reference, so there is no start-up transient to exclude).
* **Max overshoot after a load step** (§5.3): ``max |e_k|`` over ``t_k ≥ t_step``: the
  largest excursion of the rod from the reference caused by the step.
* **Oscillation duration after a load step** (§5.3): ``t_settle − t_step``, where
  ``t_settle`` is the first sample time after which ``|e_k|`` stays within the band
  (default 1 mm) up to the end of the run: the time from the step until the rod is
  back and stays within ±1 mm of the reference. It is 0 if the error never leaves the
  band. The run counts as settled only if the error is inside the band for at least
  ``minimum_hold`` (default 0.2 s) before the run ends; otherwise ``settled`` is False
  and the duration is only a lower bound.
* **Tail oscillation** (the tuner's admissibility, not a paper metric): the
  peak-to-peak of p1, p2 (Pa), of u1, u2 and of ``e_k`` over the last ``window``
  seconds of a run whose reference is held there: a settled loop leaves almost
  nothing, a limit cycle its full swing.
* **Relative change** (the paper's percentages): ``(ours − baseline)/baseline·100 %``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from smehs_sym.loop.simulate import SimulationResult

DEFAULT_SETTLING_BAND = 1e-3
"""Half-width of the band around the reference within which the rod counts as settled, m."""
DEFAULT_MINIMUM_HOLD = 0.2
"""How long the error must stay in the band before the run ends to count as settled, s."""


@dataclass(frozen=True)
class TrackingMetrics:
    """Tracking accuracy over a window of a run.

    Attributes
    ----------
    max_abs_error : float
        max |x_L − x_d|, m.
    time_of_max : float
        Sample time at which it occurs, s.
    rms_error : float
        Root mean square of x_L − x_d over the window, m.
    start, end : float
        The window, s.
    """

    max_abs_error: float
    time_of_max: float
    rms_error: float
    start: float
    end: float


@dataclass(frozen=True)
class LoadStepMetrics:
    """Response to a load step (paper §5.3).

    Attributes
    ----------
    step_time : float
        Time of the load step, s.
    max_overshoot : float
        max |x_L − x_d| for t ≥ step_time, m.
    time_of_max_overshoot : float
        When it occurs, s.
    oscillation_duration : float
        Time from the step until |x_L − x_d| stays within ``band`` to the end, s.
    settled : bool
        Whether it stayed within the band for at least ``minimum_hold`` before the end.
    band : float
        Settling band half-width, m.
    minimum_hold : float
        Required time inside the band before the end of the run, s.
    """

    step_time: float
    max_overshoot: float
    time_of_max_overshoot: float
    oscillation_duration: float
    settled: bool
    band: float
    minimum_hold: float


def _finite_result(result: SimulationResult) -> tuple[np.ndarray, np.ndarray]:
    e = result.position_error
    if not np.all(np.isfinite(e)):
        raise ValueError(f"{result.controller_name} on {result.scenario_name}: the position "
                         "error has non-finite samples; no metric can be computed")
    return result.time, e


def tracking_metrics(result: SimulationResult, start: float = 0.0,
                     end: float | None = None) -> TrackingMetrics:
    """Max and RMS tracking error over ``start ≤ t ≤ end`` (default: whole run).

    Parameters
    ----------
    result : SimulationResult
        A closed-loop run.
    start : float
        Start of the window, s.
    end : float or None
        End of the window, s (None: the end of the run).

    Returns
    -------
    TrackingMetrics
        max |x_L − x_d| (m) and its time (s), the RMS error (m) and the window.

    Raises
    ------
    ValueError
        If the position error has non-finite samples, or the window is empty, not finite
        or holds no sample.
    """
    t, e = _finite_result(result)
    end = float(t[-1]) if end is None else float(end)
    if not (math.isfinite(start) and math.isfinite(end)) or start > end:
        raise ValueError(f"tracking window [{start!r}, {end!r}] s is empty or not finite")
    mask = (t >= start - 1e-12) & (t <= end + 1e-12)
    if not mask.any():
        raise ValueError(f"tracking window [{start!r}, {end!r}] s contains no sample of the "
                         f"run (0 … {t[-1]!r} s)")
    ew, tw = e[mask], t[mask]
    k = int(np.argmax(np.abs(ew)))
    return TrackingMetrics(max_abs_error=float(abs(ew[k])), time_of_max=float(tw[k]),
                           rms_error=float(np.sqrt(np.mean(ew**2))), start=float(start),
                           end=end)


def load_step_metrics(result: SimulationResult, step_time: float,
                      band: float = DEFAULT_SETTLING_BAND,
                      minimum_hold: float = DEFAULT_MINIMUM_HOLD,
                      end: float | None = None) -> LoadStepMetrics:
    """Max overshoot and oscillation duration after a load step at ``step_time``.

    The step is judged up to ``end`` (default: the end of the run), e.g. the end of
    the hold in which a duty cycle changes its load: "settled" then means inside the
    band for ``minimum_hold`` before ``end``.

    Parameters
    ----------
    result : SimulationResult
        A closed-loop run.
    step_time : float
        Time of the load step, s (inside the run).
    band : float
        Settling band of |x_L − x_d|, m (> 0).
    minimum_hold : float
        Time inside the band before ``end`` needed to count as settled, s (≥ 0).
    end : float or None
        End of the judged interval, s (None: the end of the run).

    Returns
    -------
    LoadStepMetrics
        Max overshoot (m) and its time (s), oscillation duration (s), whether settled.

    Raises
    ------
    ValueError
        For non-finite position errors, a non-positive band, a negative hold, or a
        ``step_time``/``end`` outside the run.
    """
    t, e = _finite_result(result)
    if not band > 0.0:
        raise ValueError(f"settling band = {band!r} m must be positive")
    if not minimum_hold >= 0.0:
        raise ValueError(f"minimum_hold = {minimum_hold!r} s must not be negative")
    if not 0.0 <= step_time < t[-1]:
        raise ValueError(f"step_time = {step_time!r} s is not inside the run (0 … "
                         f"{t[-1]!r} s)")
    if end is not None:
        if not step_time < end <= t[-1] + 1e-12:
            raise ValueError(f"end = {end!r} s must lie after step_time = {step_time!r} s "
                             f"and inside the run (… {t[-1]!r} s)")
        keep = t <= end + 1e-12
        t, e = t[keep], e[keep]
    after = t >= step_time - 1e-12
    ta, ea = t[after], np.abs(e[after])
    k = int(np.argmax(ea))
    outside = np.flatnonzero(ea > band)
    if outside.size == 0:
        settle_time = float(ta[0])
    elif outside[-1] + 1 < ta.size:
        settle_time = float(ta[outside[-1] + 1])
    else:
        settle_time = float(ta[-1])
    settled = bool(ea[-1] <= band and float(t[-1]) - settle_time >= minimum_hold)
    return LoadStepMetrics(
        step_time=float(step_time), max_overshoot=float(ea[k]),
        time_of_max_overshoot=float(ta[k]),
        oscillation_duration=settle_time - float(ta[0]), settled=settled, band=float(band),
        minimum_hold=float(minimum_hold))


def relative_change(value: float, baseline: float) -> float:
    """``(value − baseline)/baseline·100``, percent (the paper's −35 %, −41 %, −10.5 %).

    Parameters
    ----------
    value, baseline : float
        The two figures, same unit.

    Returns
    -------
    float
        The change, %.

    Raises
    ------
    ValueError
        If ``baseline`` is 0 or either figure is not finite.
    """
    if baseline == 0.0 or not (math.isfinite(value) and math.isfinite(baseline)):
        raise ValueError(f"relative change of {value!r} against baseline {baseline!r} is "
                         "undefined")
    return (value - baseline) / baseline * 100.0


@dataclass(frozen=True)
class TailOscillation:
    """Peak-to-peak swings over the last ``window`` seconds of a run (a sustained
    oscillation, e.g. a limit cycle, keeps them large; a settled loop does not).

    Attributes
    ----------
    start, end : float
        The window, s.
    pressure_swing : float
        Largest peak-to-peak of p1 and p2 over the window, Pa.
    command_swing : float
        Largest peak-to-peak of the commands u1 and u2 over the window (normalised).
    position_swing : float
        Peak-to-peak of x_L − x_d over the window, m.
    """

    start: float
    end: float
    pressure_swing: float
    command_swing: float
    position_swing: float


def tail_oscillation(result: SimulationResult, window: float) -> TailOscillation:
    """Peak-to-peak of p1, p2, u1, u2 and of x_L − x_d over ``end − window ≤ t ≤ end``.

    The commands are held from t_k to t_{k+1}, so the ones of the samples t_k in the
    window are used.

    Parameters
    ----------
    result : SimulationResult
        A closed-loop run.
    window : float
        Length of the tail window, s (positive, shorter than the run).

    Returns
    -------
    TailOscillation
        The peak-to-peak swings (Pa, normalised command, m) and the window.

    Raises
    ------
    ValueError
        If the window is not in (0, run length), or the position error, pressures or
        commands are not finite in it.
    """
    t, e = _finite_result(result)
    end = float(t[-1])
    if not (math.isfinite(window) and 0.0 < window < end):
        raise ValueError(f"tail window = {window!r} s must be positive and shorter than the "
                         f"run ({end!r} s)")
    start = end - window
    states = (t >= start - 1e-12)
    commands = (t[:-1] >= start - 1e-12)
    pressures = np.stack([result.signal("p1")[states], result.signal("p2")[states]])
    inputs = np.stack([result.signal("u1")[commands], result.signal("u2")[commands]])
    if not (np.all(np.isfinite(pressures)) and np.all(np.isfinite(inputs))):
        raise ValueError(f"{result.controller_name} on {result.scenario_name}: pressures or "
                         "commands are not finite in the tail window")
    return TailOscillation(
        start=start, end=end, pressure_swing=float(np.ptp(pressures, axis=1).max()),
        command_swing=float(np.ptp(inputs, axis=1).max()),
        position_swing=float(np.ptp(e[states])))


@dataclass(frozen=True)
class CommandExcursion:
    """How long a command stayed beyond a level after an event.

    Attributes
    ----------
    command : str
        ``u1`` or ``u2``.
    level : float
        The level, normalised command; ``direction`` · u > level counts.
    direction : float
        +1 or −1: which side of the level counts.
    longest : float
        Longest uninterrupted time beyond the level after ``start``, s.
    start : float
        The event, s.
    """

    command: str
    level: float
    direction: float
    longest: float
    start: float


def command_excursion(result: SimulationResult, start: float, command: str = "u1",
                      level: float = 0.5, direction: float = 1.0) -> CommandExcursion:
    """Longest run of samples t_k ≥ ``start`` with ``direction``·u_k > ``level``, as time.

    Each command is held over one sample, so a run of n samples lasts n·Ts. With
    ``direction`` the sign of the overshoot after a load step this measures how long a
    controller kept pushing the rod the way it was already overshooting.

    Parameters
    ----------
    result : SimulationResult
        A closed-loop run.
    start : float
        The event (e.g. a load step), s.
    command : str
        ``"u1"`` or ``"u2"``.
    level : float
        The level, normalised command.
    direction : float
        +1 or −1: which side of the level counts.

    Returns
    -------
    CommandExcursion
        The longest time beyond the level, s, with the settings.

    Raises
    ------
    ValueError
        If ``direction`` is not ±1.
    """
    if direction not in (1.0, -1.0):
        raise ValueError(f"direction = {direction!r} must be +1 or -1")
    u = result.signal(command)
    t = result.time[:-1]
    beyond = (t >= start - 1e-12) & (direction * u > level)
    longest = run = 0
    for flag in beyond:
        run = run + 1 if flag else 0
        longest = max(longest, run)
    return CommandExcursion(command, float(level), float(direction),
                            longest * result.sample_time, float(start))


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
    left = np.median(windows[centres - reach], axis=1)
    right = np.median(windows[centres + LINE_GAP + 1], axis=1)
    floor = np.maximum(left, right)
    ratio = np.where(floor > 0.0, power[centres] / np.where(floor > 0.0, floor, 1.0), 0.0)
    k = int(np.argmax(ratio))  # the first of equal ratios, as the loop over the bins took
    if not ratio[k] > 0.0:
        return SpectralLine(math.nan, 0.0, resolution)
    return SpectralLine(float(frequency[centres[k]]), float(ratio[k]), resolution)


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
    worst_periodicity = (periodicity(signals[worst]) if np.all(np.isfinite(signals[worst]))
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
                periodicity(signals[name]) >= PERIODIC_CORRELATION]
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


@dataclass(frozen=True)
class RoleSwitchMetrics:
    """How a run whose metering roles follow the motion switched them.

    Attributes
    ----------
    switch_times : tuple[float, ...]
        Samples at which the roles switched, s.
    switches_at_standstill : int
        Switches at a sample where the reference was not moving (|ẋ_d| below
        ``standstill_speed``): chattering between roles at rest.
    largest_error_near_switch : float
        max |x_L − x_d| within ``window`` of a switch, m (0 without switches).
    largest_pressure_step_near_switch : float
        Largest change of p1 or p2 from one sample to the next within ``window`` of a
        switch, Pa.
    meter_in_cavitation_time : float
        Longest uninterrupted time the chamber that meters in was at or below the
        cavitation pressure (+ ``margin``), s.
    """

    switch_times: tuple[float, ...]
    switches_at_standstill: int
    largest_error_near_switch: float
    largest_pressure_step_near_switch: float
    meter_in_cavitation_time: float


def role_switch_metrics(result: SimulationResult, window: float = 0.05,
                        standstill_speed: float = 1e-4, margin: float = 1e4
                        ) -> RoleSwitchMetrics:
    """Switches, continuity across them and meter-in cavitation of a two-way run (one
    whose controller reports the diagnostic ``extending``).

    Parameters
    ----------
    result : SimulationResult
        A closed-loop run.
    window : float
        Half-width of the interval around each switch that is examined, s.
    standstill_speed : float
        |ẋ_d| below which a switch counts as at standstill, m/s.
    margin : float
        Added to the cavitation pressure for the meter-in cavitation time, Pa.

    Returns
    -------
    RoleSwitchMetrics
        Switch times, standstill switches and the continuity and cavitation figures.

    Raises
    ------
    ValueError
        If the run has no ``extending`` diagnostic or its position error is not finite.
    """
    if "extending" not in result.diagnostic_names:
        raise ValueError(f"{result.controller_name}: the run has no 'extending' diagnostic "
                         "(its roles do not follow the motion)")
    t, e = _finite_result(result)
    extending = result.signal("extending") > 0.5
    switched = np.flatnonzero(np.diff(extending.astype(int)) != 0) + 1
    x_d = result.signal("x_d")
    slope = np.gradient(x_d, t)
    standstill = sum(1 for k in switched if abs(slope[k]) < standstill_speed)
    ts = result.sample_time
    half = int(round(window / ts))
    p = np.column_stack([result.signal("p1"), result.signal("p2")])
    err, step = 0.0, 0.0
    for k in switched:
        lo, hi = max(0, k - half), min(len(t) - 1, k + half)
        err = max(err, float(np.max(np.abs(e[lo:hi + 1]))))
        step = max(step, float(np.max(np.abs(np.diff(p[lo:hi + 1], axis=0)))))
    meter_in = np.where(extending, p[:-1, 0], p[:-1, 1])
    floor = result.rig.cavitation_pressure + margin
    run = longest = 0
    for low in meter_in <= floor:
        run = run + 1 if low else 0
        longest = max(longest, run)
    return RoleSwitchMetrics(tuple(float(t[k]) for k in switched), standstill, err, step,
                             longest * ts)
