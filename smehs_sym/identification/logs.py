"""Rig logs for identification: reading the simulator's CSV format and checking it.

A log is what a rig records at a constant sample rate: the valve commands u1, u2 (held
over each sample interval, zero-order hold), optionally the load force f_L, and the
measured signals x_L, p1, p2 at the sample instants. The file format is the simulator's
own (:meth:`smehs_sym.loop.simulate.SimulationResult.to_csv`): optional comment lines
starting with ``#``, one header row of names (``x_L``) or ``name [unit]`` labels, then
one row per sample. A name without a unit is in SI, or in the unit the JSON side file
``<stem>.json`` of ``to_csv`` gives it (docs/outputs.md).
Only the columns ``time``, ``u1``, ``u2``, ``x_L``, ``p1``, ``p2`` and (if present)
``f_L`` are read; every other column (the simulator's unmeasured states, references,
diagnostics) is ignored, so a fit never sees what a rig cannot measure.

A bad log raises :class:`LogError` (a ``ValueError``) with one line that names the file,
the column and the row (the line number in the file, counting from 1 as an editor
does): missing columns, a unit other than the SI one, empty or non-numeric cells, NaN,
time not increasing, non-constant sampling, pressures that look like bar or MPa,
positions that look like mm, commands outside [−1, 1].
"""

from __future__ import annotations

import csv
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from smehs_sym.loop.simulate import SimulationResult
from smehs_sym.plant.params import RigParameters

MEASURED: tuple[str, ...] = ("x_L", "p1", "p2")
"""The measured signals, in the order of the plant's ``measure(x)``."""
MEASURED_UNITS: tuple[str, ...] = ("m", "Pa", "Pa")
"""The SI units of :data:`MEASURED`."""

REQUIRED_UNITS: dict[str, str] = {"time": "s", "u1": "1", "u2": "1", "x_L": "m",
                                  "p1": "Pa", "p2": "Pa"}
"""The columns a log must have, with their SI units."""
OPTIONAL_UNITS: dict[str, str] = {"f_L": "N"}
"""The columns a log may have (the load force; 0 N if absent)."""

SAMPLING_TOLERANCE = 0.01
"""Largest relative deviation of one sample interval from the median interval; beyond
it the sampling is not constant."""

PRESSURE_UNIT_LIMIT = 1000.0
"""A pressure column whose largest magnitude is below this (Pa) is in bar or MPa."""

MINIMUM_SAMPLES = 10
"""Fewest sample intervals a log must have."""

COMMAND_TOLERANCE = 1e-9
"""Slack on the command range [−1, 1]."""


class LogError(ValueError):
    """A log cannot be used; the message is one line naming file, column and row.

    Attributes
    ----------
    source : str
        The file (or the name of the in-memory log).
    column : str or None
        The offending column.
    row : int or None
        The line number in the file (1-based, header and comment lines counted).
    """

    def __init__(self, source: str, message: str, column: str | None = None,
                 row: int | None = None) -> None:
        where = [source]
        if column is not None:
            where.append(f"column {column!r}")
        if row is not None:
            where.append(f"row {row}")
        super().__init__(", ".join(where) + ": " + message)
        self.source = source
        self.column = column
        self.row = row


@dataclass(frozen=True)
class RigLog:
    """One experiment on the rig, on its sample grid (SI units, pressures gauge).

    Attributes
    ----------
    name : str
        Where it came from (file path), used in messages and tables.
    time : np.ndarray
        ``(N+1,)`` sample instants, s.
    commands : np.ndarray
        ``(N, 2)`` valve commands (u1, u2), held over [t_k, t_k+1), 1.
    load_force : np.ndarray
        ``(N,)`` load force held over [t_k, t_k+1), N (zeros if the log has none).
    measurements : np.ndarray
        ``(N+1, 3)`` measured x_L (m), p1 (Pa), p2 (Pa) at the sample instants.
    sample_time : float
        The constant sample interval Ts, s.
    has_load : bool
        Whether the log had an ``f_L`` column.
    """

    name: str
    time: np.ndarray
    commands: np.ndarray
    load_force: np.ndarray
    measurements: np.ndarray
    sample_time: float
    has_load: bool

    @property
    def samples(self) -> int:
        """Number of sample intervals N."""
        return self.commands.shape[0]

    @property
    def duration(self) -> float:
        """t_N − t_0, s."""
        return float(self.time[-1] - self.time[0])


_LABEL = re.compile(r"\s*([^\[\]]*?)\s*(?:\[([^\[\]]*)\])?\s*")


def _parse_label(label: str) -> tuple[str, str | None]:
    m = _LABEL.fullmatch(label)
    if m is None:
        return label.strip(), None
    return m.group(1), m.group(2)


def _side_units(path: Path) -> dict[str, str]:
    """The column units of the JSON side file ``to_csv`` writes next to a CSV (none if
    there is no side file or it does not describe this CSV)."""
    side = path.with_suffix(".json")
    if side == path or not side.is_file():
        return {}
    try:
        doc = json.loads(side.read_text(encoding="utf-8"))
        table = next(t for t in doc["tables"] if t.get("file") == path.name)
        return {c["name"]: c["unit"] for c in table["columns"] if c["unit"]}
    except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError, StopIteration):
        return {}


def read_log(path: str | Path, rig: RigParameters | None = None) -> RigLog:
    """Read and check one log in the simulator's CSV format.

    Parameters
    ----------
    path : str or Path
        The CSV file.
    rig : RigParameters, optional
        If given, positions are checked against its stroke.

    Returns
    -------
    RigLog
        The checked log, named by ``path``; the held signals of the last row (which
        the simulator leaves empty) are dropped.

    Raises
    ------
    LogError
        One line naming the file, the column and the row of the first problem.
    """
    path = Path(path)
    source = str(path)
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            lines = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise LogError(source, f"cannot read the log: {exc}") from exc
    header_at = next((k for k, row in enumerate(lines)
                      if row and row[0].strip() and not row[0].lstrip().startswith("#")),
                     None)
    if header_at is None:
        raise LogError(source, "no header row (expected labels such as 'time [s]', "
                               "'x_L [m]', 'p1 [Pa]', 'p2 [Pa]', 'u1 [1]', 'u2 [1]')")
    header = lines[header_at]
    side = _side_units(path)
    columns: dict[str, int] = {}
    for k, label in enumerate(header):
        name, unit = _parse_label(label)
        if unit is None:
            unit = side.get(name)
        want = REQUIRED_UNITS.get(name, OPTIONAL_UNITS.get(name))
        if want is None:
            continue
        if name in columns:
            raise LogError(source, "appears twice in the header", name, header_at + 1)
        if unit is not None and unit != want:
            raise LogError(source, f"unit [{unit}] given; the log must be in SI, "
                                   f"[{want}]", name, header_at + 1)
        columns[name] = k
    missing = [n for n in REQUIRED_UNITS if n not in columns]
    if missing:
        found = ", ".join(columns) or "none of them"
        raise LogError(source, f"missing in the header; a log needs the columns "
                               f"{', '.join(REQUIRED_UNITS)} (and optionally "
                               f"{', '.join(OPTIONAL_UNITS)}); found {found}", missing[0],
                       header_at + 1)
    body = [(k + 1, row) for k, row in enumerate(lines[header_at + 1:], start=header_at + 1)
            if any(c.strip() for c in row)]
    if len(body) < MINIMUM_SAMPLES + 1:
        raise LogError(source, f"{len(body)} data rows; a log needs at least "
                               f"{MINIMUM_SAMPLES + 1} samples")
    names = list(columns)
    values = np.full((len(body), len(names)), np.nan)
    held = ("u1", "u2", "f_L")
    for i, (line_no, row) in enumerate(body):
        last = i == len(body) - 1
        for j, name in enumerate(names):
            k = columns[name]
            cell = row[k].strip() if k < len(row) else ""
            if cell == "" and last and name in held:
                continue  # the simulator leaves the held signals of the last row empty
            if cell == "":
                raise LogError(source, "empty cell", name, line_no)
            try:
                v = float(cell)
            except ValueError:
                raise LogError(source, f"{cell!r} is not a number", name, line_no) from None
            if not math.isfinite(v):
                raise LogError(source, f"{cell!r} is not a finite number", name, line_no)
            values[i, j] = v
    rows = [line_no for line_no, _ in body]
    data = {n: values[:, j] for j, n in enumerate(names)}
    return make_log(source, data["time"], np.column_stack([data["u1"], data["u2"]])[:-1],
                    data["f_L"][:-1] if "f_L" in data else None,
                    np.column_stack([data["x_L"], data["p1"], data["p2"]]), rig=rig,
                    rows=rows)


def make_log(name: str, time: np.ndarray, commands: np.ndarray,
             load_force: np.ndarray | None, measurements: np.ndarray,
             rig: RigParameters | None = None, rows: list[int] | None = None) -> RigLog:
    """A checked :class:`RigLog` from arrays (``time``, ``measurements``: N+1 rows;
    ``commands``, ``load_force``: N rows).

    Parameters
    ----------
    name : str
        Where the data came from (file path or a label), used in messages.
    time : np.ndarray
        ``(N+1,)`` sample instants, s; increasing, constant interval.
    commands : np.ndarray
        ``(N, 2)`` valve commands u1, u2, normalised to [−1, 1] (1).
    load_force : np.ndarray or None
        ``(N,)`` load force held over each interval, N; None: no load column (0 N).
    measurements : np.ndarray
        ``(N+1, 3)`` measured x_L (m), p1 (Pa gauge), p2 (Pa gauge).
    rig : RigParameters, optional
        If given, positions are checked against its stroke (m).
    rows : list of int, optional
        The file line numbers of the samples, for messages (default: the sample
        index).

    Returns
    -------
    RigLog
        The checked log, its sample time the median interval.

    Raises
    ------
    LogError
        As :func:`read_log`.
    """
    time = np.asarray(time, float).ravel()
    commands = np.asarray(commands, float).reshape(-1, 2)
    meas = np.asarray(measurements, float).reshape(-1, 3)
    rows = list(range(time.size)) if rows is None else rows
    if time.size < MINIMUM_SAMPLES + 1:
        raise LogError(name, f"{time.size} samples; a log needs at least "
                             f"{MINIMUM_SAMPLES + 1}")
    if meas.shape[0] != time.size or commands.shape[0] != time.size - 1:
        raise LogError(name, f"{time.size} times, {meas.shape[0]} measurement rows and "
                             f"{commands.shape[0]} command rows (expected N+1, N+1, N)")
    has_load = load_force is not None
    load = (np.zeros(time.size - 1) if load_force is None
            else np.asarray(load_force, float).ravel())
    if load.size != time.size - 1:
        raise LogError(name, f"{load.size} load rows, expected {time.size - 1}", "f_L")
    for col, vals in (("time", time), ("u1", commands[:, 0]), ("u2", commands[:, 1]),
                      ("f_L", load), ("x_L", meas[:, 0]), ("p1", meas[:, 1]),
                      ("p2", meas[:, 2])):
        bad = ~np.isfinite(vals)
        if bad.any():
            k = int(np.argmax(bad))
            raise LogError(name, f"{float(vals[k]):.6g} is not a finite number", col, rows[k])
    dt = np.diff(time)
    if np.any(dt <= 0.0):
        k = int(np.argmax(dt <= 0.0)) + 1
        raise LogError(name, f"time {float(time[k]):.6g} s does not increase (previous "
                             f"{float(time[k - 1]):.6g} s)", "time", rows[k])
    ts = float(np.median(dt))
    off = np.abs(dt - ts) > SAMPLING_TOLERANCE * ts
    if off.any():
        k = int(np.argmax(off)) + 1
        raise LogError(name, f"sample interval {float(dt[k - 1]):.6g} s differs from the "
                             f"median {ts:.6g} s by more than {SAMPLING_TOLERANCE * 100:g} %: "
                             "the sampling must be constant (resample the log first)",
                       "time", rows[k])
    for j, col in ((1, "p1"), (2, "p2")):
        peak = np.abs(meas[:, j])
        if peak.max() < PRESSURE_UNIT_LIMIT:
            k = int(np.argmax(peak))
            raise LogError(name, f"the largest |pressure| is {float(meas[k, j]):.6g}, below "
                                 f"{PRESSURE_UNIT_LIMIT:g} Pa: pressures must be gauge Pa; "
                                 "did you give bar (x 1e5) or MPa (x 1e6)?", col, rows[k])
    for j, col in ((0, "u1"), (1, "u2")):
        over = np.abs(commands[:, j]) > 1.0 + COMMAND_TOLERANCE
        if over.any():
            k = int(np.argmax(over))
            raise LogError(name, f"command {float(commands[k, j]):.6g} is outside [-1, 1] "
                                 "(commands are normalised to the rated spool travel; "
                                 "percent?)",
                           col, rows[k])
    if rig is not None:
        lo, hi = -0.1 * rig.stroke, 1.1 * rig.stroke
        out = (meas[:, 0] < lo) | (meas[:, 0] > hi)
        if out.any():
            k = int(np.argmax(out))
            hint = "; did you give mm?" if abs(meas[k, 0]) > 10.0 * rig.stroke else ""
            raise LogError(name, f"position {float(meas[k, 0]):.6g} m is outside the stroke "
                                 f"[0, {rig.stroke!r}] m (by more than 10 %){hint}",
                           "x_L", rows[k])
    return RigLog(name=name, time=time, commands=commands, load_force=load,
                  measurements=meas, sample_time=ts, has_load=has_load)


def log_from_simulation(result: SimulationResult, name: str | None = None) -> RigLog:
    """The measured part of a simulated run as a :class:`RigLog` (what a rig would log:
    time, u1, u2, f_L, x_L, p1, p2; the unmeasured states are dropped).

    Parameters
    ----------
    result : SimulationResult
        A run of the simulator (its states may carry added sensor noise, as from
        :func:`~smehs_sym.identification.excitation.run_on`).
    name : str, optional
        Name of the log (default ``"<controller> on <scenario>"``).

    Returns
    -------
    RigLog
        The checked log, with the run's load force as f_L.

    Raises
    ------
    LogError
        As :func:`make_log` (e.g. fewer than :data:`MINIMUM_SAMPLES` intervals).
    """
    idx = [result.state_names.index(n) for n in MEASURED]
    return make_log(name or f"{result.controller_name} on {result.scenario_name}",
                    result.time, result.commands, result.load_force, result.states[:, idx])
