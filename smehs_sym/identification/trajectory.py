"""Trajectories along a log: the start of the shooting nodes, single-shooting runs and
the integrator check.

Start of the nodes: x_L, p1, p2 are the logged values; the rod velocity is the slope of
a local straight-line fit to x_L over ±5 ms; the spool states come from the plant's own
step run along the log with the hydraulic states reset to the logged ones at every
sample (the spools depend only on the commands), after a 20 ms pre-roll at the first
command. Single shooting (:func:`simulate_log`) uses
:func:`smehs_sym.loop.plant_step.rk4_step_function`, the simulator's step.
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from smehs_sym.identification.logs import RigLog
from smehs_sym.identification.shooting import (
    MEASURED_STATE_INDEX,
    N_HELD,
    sample_functions,
)
from smehs_sym.loop.plant_step import STATE_SCALE, rk4_step_function
from smehs_sym.plant.model import INPUTS
from smehs_sym.plant.params import RigParameters

VELOCITY_WINDOW = 5e-3
"""Half-width of the straight-line fit that starts the rod-velocity nodes, s."""

SPOOL_PREROLL = 20e-3
"""Time the spool states are run at the first command before the log starts, s."""


def held_inputs(log: RigLog) -> np.ndarray:
    """``(N, 3)`` u1, u2, f_L.

    Parameters
    ----------
    log : RigLog
        The log.

    Returns
    -------
    np.ndarray
        ``(N, 3)`` the inputs held over each sample interval: valve commands u1, u2
        (normalised, 1) and load force f_L (N; zeros if the log has none).
    """
    return np.column_stack([log.commands, log.load_force])


def rod_velocity(position: np.ndarray, sample_time: float) -> np.ndarray:
    """Slope of a straight line fitted to x_L over ±:data:`VELOCITY_WINDOW`, m/s
    (central differences at the ends).

    Parameters
    ----------
    position : np.ndarray
        ``(N+1,)`` measured rod position x_L at the sample instants, m.
    sample_time : float
        Sample interval Ts, s.

    Returns
    -------
    np.ndarray
        ``(N+1,)`` rod velocity estimate, m/s (the start of the v_L nodes).
    """
    v = np.gradient(position, sample_time)
    w = max(1, round(VELOCITY_WINDOW / sample_time))
    if position.size > 2 * w + 1:
        j = np.arange(-w, w + 1, dtype=float)
        v[w:position.size - w] = np.correlate(position, j / (sample_time * np.sum(j * j)),
                                              mode="valid")
    return v


@functools.lru_cache(maxsize=8)
def _spool_tracker(sample_time: float, substeps: int, fit: tuple[str, ...], n: int
                   ) -> ca.Function:
    """The plant step over ``n`` samples with the hydraulic states reset each sample:
    ``(spool0, hydraulic, u, p) -> spool`` (scaled states)."""
    fns = sample_functions(sample_time, substeps, fit)
    spool = ca.SX.sym("spool", 4)
    hyd = ca.SX.sym("hyd", 4)
    u = ca.SX.sym("u", N_HELD)
    p = ca.SX.sym("p", len(RigParameters.field_names()))
    nxt = fns.step(ca.vertcat(hyd, spool), u, ca.DM.zeros(len(fit)), p)
    one = ca.Function("spool_track", [spool, hyd, u, p], [nxt[4:]])
    return one.mapaccum("spool_track_log", n)


def initial_nodes(log: RigLog, substeps: int, fit: tuple[str, ...], p: np.ndarray
                  ) -> np.ndarray:
    """``(N+1, 8)`` scaled start of the shooting nodes (see the module).

    Parameters
    ----------
    log : RigLog
        The log whose nodes are started.
    substeps : int
        RK4 steps per sample of the spool tracking.
    fit : tuple of str
        The fitted fields (the spool step is the fit's, with θ = 0).
    p : np.ndarray
        The full plant parameter vector at the start guess (SI units).

    Returns
    -------
    np.ndarray
        ``(N+1, 8)`` node start values divided by
        :data:`~smehs_sym.loop.plant_step.STATE_SCALE`: logged x_L, p1, p2, the
        fitted-line rod velocity, and the tracked spool positions and velocities.
    """
    n = log.samples
    x = log.measurements
    hyd = np.column_stack([x[:, 0], rod_velocity(x[:, 0], log.sample_time), x[:, 1],
                           x[:, 2]]) / STATE_SCALE[:4]
    u = held_inputs(log)
    pre = max(1, round(SPOOL_PREROLL / log.sample_time))
    hyd_all = np.vstack([np.repeat(hyd[:1], pre, axis=0), hyd[:-1]])
    u_all = np.vstack([np.repeat(u[:1], pre, axis=0), u])
    track = _spool_tracker(log.sample_time, substeps, fit, pre + n)
    spool = np.array(track(np.zeros(4), hyd_all.T, u_all.T,
                           np.repeat(p[:, None], pre + n, axis=1))).T
    spool = np.vstack([spool[pre - 1:pre], spool[pre:]]) if pre else spool
    return np.column_stack([hyd, spool[:n + 1]])


def simulate_log(log: RigLog, initial_state: np.ndarray, rig: RigParameters,
                 substeps: int) -> np.ndarray:
    """``(N+1, 8)`` plant states (SI) under the log's held inputs from
    ``initial_state``, single shooting with :func:`~smehs_sym.loop.plant_step.rk4_step`.

    Parameters
    ----------
    log : RigLog
        The log whose commands and load are applied (zero-order hold).
    initial_state : np.ndarray
        ``(8,)`` plant state at the first sample, SI units.
    rig : RigParameters
        The plant parameters of the run.
    substeps : int
        RK4 steps per sample.

    Returns
    -------
    np.ndarray
        ``(N+1, 8)`` plant states at the sample instants, SI, the first row
        ``initial_state``.
    """
    step = rk4_step_function(log.sample_time, substeps)
    inputs = np.zeros((log.samples, len(INPUTS)))
    inputs[:, :N_HELD] = held_inputs(log)
    run = step.mapaccum("ident_simulate", log.samples)
    xs = run(np.asarray(initial_state, float), inputs.T,
             np.repeat(rig.to_vector()[:, None], log.samples, axis=1))
    return np.vstack([initial_state, np.array(xs).T])


def integration_error(log: RigLog, initial_state: np.ndarray, rig: RigParameters,
                      substeps: int) -> np.ndarray:
    """``(3,)`` largest |Δ| of x_L, p1, p2 over the log between ``substeps`` and twice as
    many RK4 steps per sample (SI units).

    Parameters
    ----------
    log : RigLog
        The log whose held inputs drive both runs.
    initial_state : np.ndarray
        ``(8,)`` plant state at the first sample, SI units.
    rig : RigParameters
        The plant parameters of both runs (the fitted ones).
    substeps : int
        RK4 steps per sample of the coarse run; the fine run has twice as many.

    Returns
    -------
    np.ndarray
        ``(3,)`` largest |coarse − fine| of x_L (m), p1 (Pa), p2 (Pa) over the log
        (inf where a run is not finite).
    """
    idx = list(MEASURED_STATE_INDEX)
    coarse = simulate_log(log, initial_state, rig, substeps)[:, idx]
    fine = simulate_log(log, initial_state, rig, 2 * substeps)[:, idx]
    diff = np.abs(coarse - fine)
    return np.where(np.isfinite(diff), diff, np.inf).max(axis=0)
