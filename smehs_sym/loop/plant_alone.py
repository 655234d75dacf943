"""What the plant alone does: a load step with both valves frozen at their commands.

Every overshoot a controller shows after a load step is shown next to the plant's own
response to the same step: the state the run had at the step, the valve commands it held
just before, the new load, and no controller. The first swing of that response is what
the chambers' compressibility and the mass give by themselves (after the 50 kN → 0 drop
of §5.3 the cap side decompresses and the rod jumps); a controller can only add to it or
take from it by moving the valves within their own dynamics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from smehs_sym.loop.simulate import SimulationResult, plant_step_function

MINIMUM_SWING = 1e-6
"""Smaller local maxima of the excursion (m) are round-off, not the first swing."""


@dataclass(frozen=True)
class FrozenValveResponse:
    """The plant's response to a load step with the valves frozen.

    Attributes
    ----------
    step_time : float
        When the load changed, s.
    commands : tuple[float, float]
        The frozen (u1, u2): the run's commands of the sample before the step.
    first_swing : float
        Largest |(x_L − x_d) − (x_L − x_d)(step)| up to the first turning point of the
        excursion, m.
    time_of_first_swing : float
        When it is reached, s after the step.
    time : np.ndarray
        Sample instants after the step, s.
    position : np.ndarray
        x_L at those instants, m.
    """

    step_time: float
    commands: tuple[float, float]
    first_swing: float
    time_of_first_swing: float
    time: np.ndarray
    position: np.ndarray


def frozen_valve_response(result: SimulationResult, step_time: float,
                          duration: float = 0.05, solver: str = "cvodes"
                          ) -> FrozenValveResponse:
    """Re-run the plant from ``result``'s state at ``step_time`` with the valves frozen.

    Parameters
    ----------
    result : SimulationResult
        A closed-loop run with a load step at ``step_time`` (on its sample grid).
    step_time : float
        The step, s.
    duration : float
        How long to follow the plant, s (the first swing of the §5.3 drop is over in
        about 8 ms).
    solver : {"cvodes", "idas", "rk4", "rk4_adaptive", "rk4_split"}
        Integrator of the plant over each sample.

    Returns
    -------
    FrozenValveResponse
        The frozen commands, the first swing of the excursion (m) and its time (s after
        the step), and x_L (m) on the sample instants after the step (s).

    Raises
    ------
    ValueError
        If ``step_time`` is not a sample instant strictly inside the run.
    """
    ts = result.sample_time
    k = int(round(step_time / ts))
    if not 0 < k < result.commands.shape[0] or abs(k * ts - step_time) > 1e-9 * max(
            1.0, step_time):
        raise ValueError(f"step_time = {step_time!r} s is not a sample inside the run "
                         f"(0 … {result.time[-1]!r} s, Ts = {ts!r} s)")
    n = max(1, int(round(duration / ts)))
    n = min(n, result.commands.shape[0] - k)
    step = plant_step_function(solver, ts)
    u = result.commands[k - 1]
    p = result.rig.to_vector()
    x = result.states[k].copy()
    positions = [x[0]]
    for j in range(n):
        inputs = np.array([u[0], u[1], result.load_force[k + j], 0.0, 0.0, 0.0])
        x = np.array(step(x, inputs, p)).ravel()
        positions.append(x[0])
    position = np.array(positions)
    x_d = result.signal("x_d")[k:k + n + 1]
    excursion = np.abs((position - x_d) - (position[0] - x_d[0]))
    turning = next((j for j in range(1, excursion.size - 1)
                    if excursion[j] >= excursion[j - 1] and excursion[j] > excursion[j + 1]
                    and excursion[j] > MINIMUM_SWING), excursion.size - 1)
    return FrozenValveResponse(
        step_time=float(step_time), commands=(float(u[0]), float(u[1])),
        first_swing=float(excursion[turning]), time_of_first_swing=turning * ts,
        time=result.time[k:k + n + 1] - step_time, position=position)
