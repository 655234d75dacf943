"""Frequency responses and loop margins of linearised SMEHS systems, as data.

Everything here works on python-control LTI objects built elsewhere from the plant's and
the controllers' CasADi Functions (:mod:`smehs_sym.linear.linearize` for the plant,
:mod:`smehs_sym.loop.linear_loop` for a controller closed with it); no model equation is
written here.

* :func:`frequency_response` — Bode data (magnitude in the channel's own units, phase in
  degrees) of one input→output channel, as a frozen :class:`FrequencyResponse`.
* :func:`loop_margins` — gain/phase/stability margins and closed-loop bandwidth of a
  loop transfer as a frozen :class:`LoopMargins`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
from scipy.optimize import brentq, minimize_scalar


@dataclass(frozen=True)
class FrequencyResponse:
    """Bode data of one channel of a linear system.

    Attributes
    ----------
    name : str
        What the channel is (e.g. ``"u1 -> x_L"``).
    input_name, input_unit, output_name, output_unit : str
        The channel; the magnitude has the unit ``output_unit/input_unit``.
    omega : np.ndarray
        Angular frequencies, rad/s.
    magnitude : np.ndarray
        ``|G(jω)|`` (or ``|G(e^{jωTs})|`` for a sampled system), output unit per input
        unit.
    phase_deg : np.ndarray
        Phase of G, degrees, unwrapped along ``omega``.
    sample_time : float
        0 for a continuous-time system, Ts (s) for a sampled one.
    """

    name: str
    input_name: str
    input_unit: str
    output_name: str
    output_unit: str
    omega: np.ndarray
    magnitude: np.ndarray
    phase_deg: np.ndarray
    sample_time: float = 0.0

    @property
    def unit(self) -> str:
        """Unit of the magnitude, ``output_unit/input_unit``."""
        return f"{self.output_unit}/{self.input_unit}"

    @property
    def frequency_hz(self) -> np.ndarray:
        """``omega`` in Hz."""
        return self.omega / (2 * math.pi)


def _channel(sys: control.LTI, input_name: str, output_name: str) -> control.LTI:
    try:
        i = list(sys.input_labels).index(input_name)
    except ValueError:
        raise ValueError(
            f"input {input_name!r} is not an input of the system; inputs: {sys.input_labels}"
        ) from None
    try:
        o = list(sys.output_labels).index(output_name)
    except ValueError:
        raise ValueError(
            f"output {output_name!r} is not an output of the system; "
            f"outputs: {sys.output_labels}"
        ) from None
    return sys[o, i]


def check_frequencies(omega: np.ndarray, sample_time: float = 0.0) -> np.ndarray:
    """``omega`` as a 1-D float array; raise unless finite, positive and increasing.

    For a sampled system (``sample_time`` > 0) the frequencies must lie below the Nyquist
    frequency π/Ts.

    Parameters
    ----------
    omega : array_like
        Angular frequencies, rad/s.
    sample_time : float
        Ts of the system, s (0 for continuous time: no Nyquist bound).

    Returns
    -------
    np.ndarray
        The frequencies, flattened, rad/s.

    Raises
    ------
    ValueError
        Empty, non-finite, non-positive or not strictly increasing frequencies, or one
        at or above π/Ts.
    """
    w = np.asarray(omega, dtype=float).ravel()
    if w.size == 0 or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise ValueError(f"frequencies omega must be finite and positive rad/s, got {omega!r}")
    if np.any(np.diff(w) <= 0):
        raise ValueError("frequencies omega (rad/s) must be strictly increasing")
    if sample_time > 0 and w[-1] >= math.pi / sample_time:
        raise ValueError(
            f"frequency omega = {w[-1]!r} rad/s is not below the Nyquist frequency "
            f"pi/Ts = {math.pi / sample_time!r} rad/s of the sampled system"
        )
    return w


def frequency_response(
    sys: control.LTI,
    omega: np.ndarray,
    input_name: str,
    output_name: str,
    *,
    input_unit: str = "1",
    output_unit: str = "1",
    name: str | None = None,
) -> FrequencyResponse:
    """Bode data of the channel ``input_name -> output_name`` of ``sys``.

    Parameters
    ----------
    sys : control.LTI
        Continuous- or discrete-time system with named inputs and outputs.
    omega : array_like
        Angular frequencies, rad/s (positive, increasing; below π/Ts if sampled).
    input_name, output_name : str
        Labels of the channel in ``sys``.
    input_unit, output_unit : str
        Units of the channel, for the magnitude's unit.
    name : str, optional
        Label of the response (default ``"input -> output"``).

    Returns
    -------
    FrequencyResponse
        Magnitude (``output_unit/input_unit``) and unwrapped phase (deg) at ``omega``,
        with the system's sample time.

    Raises
    ------
    ValueError
        Bad frequencies (:func:`check_frequencies`), or a label that is not an input
        or output of ``sys``.
    """
    dt = float(sys.dt) if control.isdtime(sys, strict=True) else 0.0
    w = check_frequencies(omega, dt)
    g = _channel(sys, input_name, output_name)
    resp = control.frequency_response(g, w)
    value = np.asarray(resp.complex).ravel()
    return FrequencyResponse(
        name=name or f"{input_name} -> {output_name}",
        input_name=input_name, input_unit=input_unit,
        output_name=output_name, output_unit=output_unit,
        omega=w, magnitude=np.abs(value), phase_deg=np.degrees(np.unwrap(np.angle(value))),
        sample_time=dt,
    )


@dataclass(frozen=True)
class LoopMargins:
    """Stability margins of a loop transfer and the bandwidth of its closed loop.

    Attributes
    ----------
    gain_margin : float
        Factor by which the loop gain may grow before instability (inf if the phase
        never crosses −180° below the Nyquist frequency).
    phase_margin_deg : float
        Phase margin, degrees (inf if |L| never crosses 1).
    stability_margin : float
        min |1 + L|, the distance of the Nyquist curve from −1.
    phase_crossover : float
        Frequency of the gain margin, rad/s (nan if none).
    gain_crossover : float
        Frequency of the phase margin, rad/s (nan if none): the crossing of
        ``gain_crossings`` whose phase margin is smallest in magnitude.
    bandwidth : float
        First frequency where the closed-loop channel drops 3 dB below its DC gain,
        rad/s (nan if not computed or the DC gain is 0).
    closed_loop_stable : bool
        All closed-loop poles inside the unit circle (or left half-plane).
    sample_time : float
        Ts of the loop, s (0 for continuous time).
    gain_crossings : tuple of float
        Every frequency where |L| = 1 below the Nyquist frequency, rad/s, ascending: a
        resonance can lift |L| above 1 again, and the phase margin is then chosen among
        them (a choice that can jump from one crossing to another as a gain changes).
    crossing_phase_margins_deg : tuple of float
        The phase margin at each of ``gain_crossings``, degrees.
    """

    gain_margin: float
    phase_margin_deg: float
    stability_margin: float
    phase_crossover: float
    gain_crossover: float
    bandwidth: float
    closed_loop_stable: bool
    sample_time: float
    gain_crossings: tuple[float, ...] = ()
    crossing_phase_margins_deg: tuple[float, ...] = ()

    @property
    def gain_margin_db(self) -> float:
        """Gain margin in dB."""
        return 20 * math.log10(self.gain_margin) if self.gain_margin > 0 else -math.inf


def closed_loop_bandwidth(sys: control.LTI, max_omega: float | None = None,
                          drop_db: float = -3.0) -> float:
    """First frequency (rad/s) where |sys| falls ``drop_db`` below its DC gain.

    Works for sampled systems (searched below π/Ts). nan if the DC gain is zero or not
    finite; inf if the gain does not drop within the searched range.

    Parameters
    ----------
    sys : control.LTI
        A SISO closed-loop channel, continuous or sampled.
    max_omega : float, optional
        Top of the search, rad/s (default 0.999·π/Ts for a sampled system, 1e6 rad/s
        otherwise); the search spans 6 decades below it.
    drop_db : float
        Level relative to the DC gain, dB (negative: −3 dB is the usual bandwidth).

    Returns
    -------
    float
        The frequency, rad/s, located on a 600-point log grid and refined by root
        finding (nan or inf as above).
    """
    dt = float(sys.dt) if control.isdtime(sys, strict=True) else 0.0
    top = max_omega if max_omega is not None else (0.999 * math.pi / dt if dt else 1e6)
    with np.errstate(divide="ignore", invalid="ignore"):
        dc = abs(complex(np.squeeze(sys.dcgain())))
    if not math.isfinite(dc) or dc == 0.0:
        return math.nan
    level = dc * 10 ** (drop_db / 20)
    grid = np.logspace(math.log10(top) - 6, math.log10(top), 600)
    mag = np.abs(np.asarray(control.frequency_response(sys, grid).complex).ravel())
    below = np.nonzero(mag < level)[0]
    if below.size == 0:
        return math.inf
    k = int(below[0])
    if k == 0:
        return float(grid[0])

    def f(w: float) -> float:
        return abs(complex(np.squeeze(control.frequency_response(sys, [w]).complex))) - level

    return float(brentq(f, grid[k - 1], grid[k], xtol=1e-10 * grid[k]))


def _evaluate(sys: control.LTI, w: np.ndarray) -> np.ndarray:
    """G(jω) (continuous) or G(e^{jωTs}) (sampled) at the angular frequencies ``w``."""
    return np.asarray(control.frequency_response(sys, np.atleast_1d(w)).complex).ravel()


def _margin_grid(loop: control.LTI) -> np.ndarray:
    dt = float(loop.dt) if control.isdtime(loop, strict=True) else 0.0
    top = 0.9999 * math.pi / dt if dt else 1e6
    return np.logspace(math.log10(top) - 7, math.log10(top), 6000)


def loop_margins(loop: control.LTI, closed_channel: control.LTI | None = None,
                 closed_loop: control.LTI | None = None) -> LoopMargins:
    """Margins of the SISO loop transfer ``loop`` (closed loop is 1/(1 + L)).

    The definitions and the choice among several crossings are python-control's
    (:func:`control.stability_margins`: the gain margin closest to 1 in dB, the phase
    margin smallest in magnitude, the least distance of the Nyquist curve from −1), but
    every crossing is located on a dense logarithmic grid (7 decades below the Nyquist
    frequency of a sampled loop, 6000 points) and refined by root finding on the exact
    transfer function — python-control's own "frd" method interpolates a coarse grid
    and misplaces the crossings of high-order sampled loops.

    Parameters
    ----------
    loop : control.LTI
        Loop transfer L (SISO), continuous or sampled.
    closed_channel : control.LTI, optional
        SISO closed-loop channel whose −3 dB bandwidth is reported (e.g. x_d → x_L).
    closed_loop : control.LTI, optional
        The closed loop whose poles decide ``closed_loop_stable`` (default: the
        feedback of ``loop``).

    Returns
    -------
    LoopMargins
        Gain margin (factor), phase margin (deg), stability margin, their crossover
        frequencies (rad/s), the bandwidth of ``closed_channel`` (rad/s, nan if not
        given) and closed-loop stability.

    Raises
    ------
    ValueError
        ``loop`` is not SISO.
    """
    if loop.ninputs != 1 or loop.noutputs != 1:
        raise ValueError(f"loop transfer must be SISO, got {loop.noutputs}x{loop.ninputs}")
    dt = float(loop.dt) if control.isdtime(loop, strict=True) else 0.0
    w = _margin_grid(loop)
    g = _evaluate(loop, w)

    def one(x: float) -> complex:
        return complex(_evaluate(loop, np.array([x]))[0])

    # phase crossings: L on the negative real axis
    arg = np.angle(-g)
    k180 = np.nonzero(np.diff(np.sign(arg)) != 0)[0]
    k180 = k180[(g.real[k180] <= 0) & (np.abs(arg[k180] - arg[k180 + 1]) < math.pi)]
    w180 = np.array([brentq(lambda x: float(np.angle(-one(x))), w[i], w[i + 1])
                     for i in k180])
    # gain crossings: |L| = 1
    kc = np.nonzero(np.diff(np.sign(np.abs(g) - 1.0)) != 0)[0]
    wc = np.array([brentq(lambda x: abs(one(x)) - 1.0, w[i], w[i + 1]) for i in kc])
    # least distance from -1
    dist = np.abs(g + 1.0)
    j = int(np.argmin(dist))
    lo, hi = w[max(j - 1, 0)], w[min(j + 1, len(w) - 1)]
    res = minimize_scalar(lambda x: abs(one(x) + 1.0), bounds=(lo, hi), method="bounded")
    sm = min(float(res.fun), float(dist[j]))

    with np.errstate(divide="ignore"):
        gms = 1.0 / np.abs(np.array([one(x) for x in w180])) if w180.size else np.array([])
    pms = (np.remainder(np.degrees(np.angle(np.array([one(x) for x in wc]))), 360.0) - 180.0
           if wc.size else np.array([]))
    if gms.size and not np.all(np.isinf(gms)):
        with np.errstate(divide="ignore"):
            kg = int(np.argmin(np.abs(np.log(gms))))
        gm, wpc = float(gms[kg]), float(w180[kg])
    else:
        gm, wpc = math.inf, math.nan
    if pms.size:
        kp = int(np.argmin(np.abs(pms)))
        pm, wgc = float(pms[kp]), float(wc[kp])
    else:
        pm, wgc = math.inf, math.nan

    cl = closed_loop if closed_loop is not None else control.feedback(loop, 1)
    poles = np.asarray(cl.poles())
    stable = bool(np.all(np.abs(poles) < 1.0)) if dt else bool(np.all(poles.real < 0))
    bw = closed_loop_bandwidth(closed_channel) if closed_channel is not None else math.nan
    return LoopMargins(
        gain_margin=gm, phase_margin_deg=pm, stability_margin=sm, phase_crossover=wpc,
        gain_crossover=wgc, bandwidth=bw, closed_loop_stable=stable, sample_time=dt,
        gain_crossings=tuple(float(x) for x in wc),
        crossing_phase_margins_deg=tuple(float(p) for p in pms),
    )


def resonance_peak(fr: FrequencyResponse) -> tuple[float, float]:
    """(frequency in Hz, magnitude) of the largest interior local maximum of |G|.

    The low-frequency rise of a channel with a (near-)integrator is not a resonance;
    (nan, nan) if the magnitude has no interior maximum on the grid.

    Parameters
    ----------
    fr : FrequencyResponse
        Bode data of one channel.

    Returns
    -------
    frequency : float
        Frequency of the peak on the response's grid, Hz.
    magnitude : float
        |G| there, in the response's :attr:`~FrequencyResponse.unit`.
    """
    m = fr.magnitude
    k = np.nonzero((m[1:-1] > m[:-2]) & (m[1:-1] >= m[2:]))[0] + 1
    if k.size == 0:
        return math.nan, math.nan
    j = int(k[np.argmax(m[k])])
    return float(fr.frequency_hz[j]), float(m[j])
