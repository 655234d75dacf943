"""What a closed-loop run returns: the trajectory with its metadata, and its errors.

:class:`SimulationResult` holds the sampled states, commands, references, load,
controller states and diagnostics of a run (SI units), with signal access by name and a
CSV export (plain header + JSON side file); :class:`SimulationError` carries the partial
trajectory of a run that failed. :func:`smehs_sym.loop.simulate.simulate` makes them.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from smehs_sym.atomic import replacing_file, write_text
from smehs_sym.loop.plant_step import STATE_SCALE
from smehs_sym.loop.scenarios import REFERENCE_UNITS
from smehs_sym.plant.model import INPUTS, STATES
from smehs_sym.plant.params import RigParameters

if TYPE_CHECKING:
    from smehs_sym.loop import rig_effects as rfx

COMMAND_NAMES: tuple[str, ...] = INPUTS.names[:2]
"""The plant inputs a controller commands (u1, u2)."""


class SimulationError(RuntimeError):
    """The plant integration failed; the trajectory up to the failure is kept.

    Attributes
    ----------
    time : float
        Start of the sample interval that failed, s.
    sample : int
        Index k of that interval.
    state : np.ndarray
        Plant state at ``time``.
    solver_message : str
        What the integrator reported.
    partial : SimulationResult
        The trajectory up to ``time`` (``complete`` is False).
    """

    def __init__(self, message: str, *, time: float, sample: int, state: np.ndarray,
                 solver_message: str, partial: SimulationResult) -> None:
        super().__init__(message)
        self.time = time
        self.sample = sample
        self.state = state
        self.solver_message = solver_message
        self.partial = partial


@dataclass(frozen=True)
class Timing:
    """Wall-clock seconds spent building Functions, compiling C, and running.

    Attributes
    ----------
    build : float
        Building the CasADi Functions, s.
    compile : float
        Compiling them to C shared libraries, s (0 when cached or not compiled).
    run : float
        Running the horizon, s.
    """

    build: float = 0.0
    compile: float = 0.0
    run: float = 0.0


@dataclass(frozen=True)
class SimulationResult:
    """A closed-loop trajectory on the sample grid (SI units, pressures gauge).

    Attributes
    ----------
    time : np.ndarray
        ``(N+1,)`` sample instants, s.
    states : np.ndarray
        ``(N+1, 8)`` plant states at the samples, columns ``state_names``.
    commands : np.ndarray
        ``(N, 2)`` valve commands (u1, u2) held over [t_k, t_k+1).
    references : np.ndarray
        ``(N+1, n_r)`` reference signals at the samples, columns ``reference_names``.
    load_force : np.ndarray
        ``(N,)`` load force held over [t_k, t_k+1), N.
    controller_states : np.ndarray
        ``(N+1, n_xc)`` controller states, columns ``controller_state_names``.
    diagnostics : np.ndarray
        ``(N, n_d)`` controller diagnostics of each step, columns ``diagnostic_names``.
    controller_name, scenario_name, solver : str
        What was simulated, and with which plant integrator.
    sample_time : float
        Ts, s.
    rig : RigParameters
        Parameters of the simulated plant (the controller may assume others).
    controller_parameters : np.ndarray
        The controller's numeric parameter vector ``pc``.
    complete : bool
        False for the partial trajectory attached to a :class:`SimulationError`.
    timing : Timing
        Build, compile and run times.
    state_names, reference_names : tuple of str
        Column names of ``states`` and ``references``.
    controller_state_names, diagnostic_names : tuple of str
        Column names of ``controller_states`` and ``diagnostics``.
    rig_record : RigRecord or None
        With rig effects (``simulate(..., effects=...)``): what the controller measured,
        the noise sequences, the valve inputs, Δ and the load profile; else None.
    """

    time: np.ndarray
    states: np.ndarray
    commands: np.ndarray
    references: np.ndarray
    load_force: np.ndarray
    controller_states: np.ndarray
    diagnostics: np.ndarray
    state_names: tuple[str, ...]
    reference_names: tuple[str, ...]
    controller_state_names: tuple[str, ...]
    diagnostic_names: tuple[str, ...]
    controller_name: str
    scenario_name: str
    solver: str
    sample_time: float
    rig: RigParameters
    controller_parameters: np.ndarray
    complete: bool = True
    timing: Timing = field(default_factory=Timing)
    rig_record: rfx.RigRecord | None = None

    @property
    def edge_warnings(self) -> tuple:
        """The physical limits the run reached (end stop, relief, cavitation, supply
        margin, a saturated command), which the controller's fault flag does not show:
        :func:`smehs_sym.loop.edges.edge_warnings`; empty for a run inside every limit."""
        from smehs_sym.loop.edges import edge_warnings

        return edge_warnings(self)

    @property
    def position_error(self) -> np.ndarray:
        """``(N+1,)`` tracking error x_L − x_d at the samples, m."""
        return self.signal("x_L") - self.signal("x_d")

    def signal(self, name: str) -> np.ndarray:
        """One column by name: a state, ``u1``/``u2``, ``f_L``, a reference or a
        diagnostic (commands, load and diagnostics have one entry fewer than states).

        Parameters
        ----------
        name : str
            The signal's name.

        Returns
        -------
        np.ndarray
            Its samples, SI units.
        """
        if name in self.state_names:
            return self.states[:, self.state_names.index(name)]
        if name in COMMAND_NAMES:
            return self.commands[:, COMMAND_NAMES.index(name)]
        if name == "f_L":
            return self.load_force
        if name in self.reference_names:
            return self.references[:, self.reference_names.index(name)]
        if name in self.diagnostic_names:
            return self.diagnostics[:, self.diagnostic_names.index(name)]
        if name in self.controller_state_names:
            return self.controller_states[:, self.controller_state_names.index(name)]
        raise ValueError(
            f"unknown signal {name!r}; known: states {self.state_names}, commands "
            f"{COMMAND_NAMES}, f_L, references {self.reference_names}, diagnostics "
            f"{self.diagnostic_names}, controller states {self.controller_state_names}"
        )

    def scaled_states(self) -> np.ndarray:
        """States divided by :data:`STATE_SCALE` (for comparisons).

        Returns
        -------
        np.ndarray
            ``(N+1, 8)``, dimensionless.
        """
        return self.states / STATE_SCALE

    def csv_columns(self) -> tuple[tuple[str, str], ...]:
        """The columns of :meth:`to_csv`: (name, SI unit) in file order.

        Returns
        -------
        tuple of (str, str)
            ``time``, the plant states, the commands ``u1``, ``u2`` and ``f_L``, the
            references, the diagnostics and the controller states as ``xc_<name>``
            (unit ``""`` where the controller does not give one).
        """
        units = dict(zip(STATES.names, STATES.units))
        cols = [("time", "s"), *((n, units.get(n, "")) for n in self.state_names),
                *((n, "1") for n in COMMAND_NAMES), ("f_L", "N"),
                *((n, _reference_unit(n)) for n in self.reference_names),
                *((n, "") for n in self.diagnostic_names),
                *((f"xc_{n}", "") for n in self.controller_state_names)]
        names = [n for n, _ in cols]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise ValueError(f"to_csv: column names {repeated} repeat (a diagnostic named "
                             "like a state or reference?)")
        return tuple(cols)

    def to_csv(self, path: str | Path) -> tuple[Path, Path]:
        """Write the trajectory as CSV, one row per sample, and its metadata beside it.

        The CSV has one plain header row (:meth:`csv_columns`' names, read as they are
        by ``numpy.genfromtxt(names=True)``, ``csv.DictReader`` and pandas) and floats
        at full precision (``repr``). Commands, load and diagnostics of row k act over
        [t_k, t_k+1); they are empty in the last row. ``<path stem>.json`` holds the
        metadata (controller, scenario, solver, sample time, completeness) and every
        column's unit, as a document of the ``smehs-sym/1`` output schema
        (docs/outputs.md) whose one table points at the CSV (``file``). Each file is
        written atomically (temp file, then rename).

        Parameters
        ----------
        path : str or Path
            The CSV file to write.

        Returns
        -------
        tuple of Path
            The CSV file and the JSON side file.
        """
        from smehs_sym.presentation.output import Document
        from smehs_sym.presentation.table import Column, Table

        path = Path(path)
        side = path.with_suffix(".json")
        if side == path:
            raise ValueError(f"to_csv: {str(path)!r} ends in .json, the name of its side "
                             "file; give a .csv path")
        cols = self.csv_columns()
        n = self.commands.shape[0]
        with replacing_file(path) as tmp, open(tmp, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow([name for name, _ in cols])
            for k in range(self.time.size):
                held = (list(self.commands[k]) + [self.load_force[k]]
                        if k < n else [""] * 3)
                diag = list(self.diagnostics[k]) if k < n else [""] * len(
                    self.diagnostic_names)
                row = ([self.time[k]] + list(self.states[k]) + held
                       + list(self.references[k]) + diag
                       + list(self.controller_states[k]))
                w.writerow([repr(float(v)) if v != "" else "" for v in row])
        table = Table(path.stem, f"{self.controller_name} on {self.scenario_name}",
                      tuple(Column(name, name, unit) for name, unit in cols), (),
                      ("commands, load and diagnostics of row k act over [t_k, t_k+1); "
                       "empty in the last row",))
        doc = Document("SimulationResult.to_csv", {
            "controller": self.controller_name, "scenario": self.scenario_name,
            "solver": self.solver, "sample_time": self.sample_time,
            "sample_time_unit": "s", "complete": self.complete,
            "samples": int(self.time.size)}, (table,)).as_json()
        doc["tables"][0]["file"] = path.name
        write_text(side, json.dumps(doc, indent=2) + "\n")
        return path, side


def _reference_unit(name: str) -> str:
    return REFERENCE_UNITS.get(name, "")
