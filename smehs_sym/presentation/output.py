"""The machine-readable output of every command: one JSON document of a versioned schema,
or one CSV file per table.

A command's result is a :class:`Document` (its command, parameters, tables, notes and
optional nested detail); :func:`render` gives it as JSON (``smehs-sym/1``, the schema
in ``smehs_sym/presentation/schema/smehs-sym-1.schema.json``, docs/outputs.md), as CSV (one
table to stdout; several only with a folder, :func:`write_csv_tables`), or as text or
Markdown, the tables one after the other followed by the notes.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from smehs_sym.atomic import write_text
from smehs_sym.presentation.table import FORMATS, Table

SCHEMA_ID = "smehs-sym/1"
"""Name and major version of the output schema (a new major version for any change that
could break a reader; added optional fields keep the version)."""

SCHEMA_FILE = Path(__file__).with_name("schema") / "smehs-sym-1.schema.json"
"""The JSON Schema (draft 2020-12) of :data:`SCHEMA_ID`."""


def load_schema() -> dict:
    """The JSON Schema of the output documents.

    Returns
    -------
    dict
        The parsed ``smehs-sym-1.schema.json``.
    """
    return json.loads(SCHEMA_FILE.read_text(encoding="utf-8"))


def jsonable(value: object) -> object:
    """``value`` as plain JSON data: paths and other objects as strings, tuples and sets
    as lists, nan as null, an infinite float as ``"inf"``/``"-inf"``.

    Parameters
    ----------
    value : object
        Any value (numbers, strings, mappings, sequences, paths, numpy scalars).

    Returns
    -------
    object
        The same value made of dict, list, str, int, float, bool and None.
    """
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        if math.isfinite(value):
            return value
        return None if math.isnan(value) else ("inf" if value > 0 else "-inf")
    if hasattr(value, "item") and callable(value.item) and not hasattr(value, "__len__"):
        return jsonable(value.item())  # numpy scalar
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, set, frozenset)):
        return [jsonable(v) for v in value]
    if hasattr(value, "tolist"):
        return jsonable(value.tolist())
    return str(value)


@dataclass(frozen=True)
class Document:
    """What one command run produced, in every output format.

    Attributes
    ----------
    command : str
        The command, e.g. ``"smehs-sym damping"``.
    parameters : Mapping
        Its options as used (defaults filled in).
    tables : tuple of Table
        The tables, each with its name (CSV file stem), columns with units and rows.
    notes : tuple of str
        Sentences that go with the tables (conclusions, settings, what is missing).
    data : Mapping or None
        Command-specific nested detail that is not a table (docs/outputs.md).
    """

    command: str
    parameters: Mapping[str, object]
    tables: tuple[Table, ...]
    notes: tuple[str, ...] = ()
    data: Mapping[str, object] | None = field(default=None)

    def __post_init__(self) -> None:
        object.__setattr__(self, "tables", tuple(self.tables))
        object.__setattr__(self, "notes", tuple(self.notes))
        names = [t.name for t in self.tables]
        if len(set(names)) != len(names):
            raise ValueError(f"{self.command}: table names {names} repeat (each is a "
                             "CSV file name)")

    def as_json(self) -> dict:
        """The document as JSON-ready data of the ``smehs-sym/1`` schema.

        Returns
        -------
        dict
            ``schema``, ``command``, ``parameters``, ``tables``, ``notes`` (and
            ``data`` when there is any).
        """
        doc = {"schema": SCHEMA_ID, "command": self.command,
               "parameters": jsonable(dict(self.parameters)),
               "tables": [t.as_json() for t in self.tables], "notes": list(self.notes)}
        if self.data is not None:
            doc["data"] = jsonable(dict(self.data))
        return doc

    def to_json(self) -> str:
        """The document as one indented JSON text (strict: no NaN or Infinity).

        Returns
        -------
        str
            The JSON text, ending in a newline.
        """
        return json.dumps(self.as_json(), indent=2, allow_nan=False) + "\n"


def csv_needs_folder(tables: Sequence[str] | int) -> str:
    """The message for ``--format csv`` with several tables and no ``--out``.

    Parameters
    ----------
    tables : sequence of str or int
        The tables' names, or their number when the names are not known yet.

    Returns
    -------
    str
        One line naming the options.
    """
    what = (f"{tables} tables" if isinstance(tables, int)
            else f"{len(tables)} tables ({', '.join(tables)})")
    return (f"--format csv: this command writes {what}, one CSV file each; give --out DIR "
            "for the folder to write them into (stdout holds one table only)")


def write_csv_tables(tables: Sequence[Table], folder: str | Path) -> list[Path]:
    """Write every table as ``folder/<name>.csv`` (full precision, ``name [unit]``
    headers), each file atomically; the folder is created if missing.

    Parameters
    ----------
    tables : sequence of Table
        The tables to write.
    folder : str or Path
        The folder (its parent must exist).

    Returns
    -------
    list of Path
        The files written, in table order.
    """
    folder = Path(folder)
    folder.mkdir(exist_ok=True)
    paths = []
    for t in tables:
        path = folder / f"{t.name}.csv"
        write_text(path, t.format("csv"))
        paths.append(path)
    return paths


def render_text(doc: Document, fmt: str) -> str:
    """The tables one after the other, then the notes, as ``text`` or ``markdown``.

    Parameters
    ----------
    doc : Document
        What to show.
    fmt : str
        ``"text"`` or ``"markdown"``.

    Returns
    -------
    str
        The text, ending in a newline.
    """
    parts = [t.format(fmt).rstrip("\n") for t in doc.tables]
    if doc.notes:
        head = "**Notes**\n\n" if fmt == "markdown" else "Notes\n=====\n"
        parts.append(head + "\n".join(f"- {n}" for n in doc.notes))
    return "\n\n".join(parts) + "\n"


def render(doc: Document, fmt: str, out: str | Path | None = None) -> tuple[str, list[Path]]:
    """The document in format ``fmt``: the text for stdout and the files written.

    Parameters
    ----------
    doc : Document
        What to output.
    fmt : str
        One of ``text``, ``csv``, ``json``, ``markdown``.
    out : str or Path, optional
        For ``csv``: the folder that receives one file per table. Without it the
        document must hold exactly one table, which goes to stdout.

    Returns
    -------
    text : str
        What to print (empty when the CSV files were written to ``out``).
    paths : list of Path
        The files written.

    Raises
    ------
    ValueError
        An unknown format, or CSV of several tables without ``out``.
    """
    if fmt == "json":
        return doc.to_json(), []
    if fmt == "csv":
        if out is not None:
            return "", write_csv_tables(doc.tables, out)
        if len(doc.tables) != 1:
            raise ValueError(csv_needs_folder([t.name for t in doc.tables]))
        return doc.tables[0].format("csv"), []
    if fmt in ("text", "markdown"):
        return render_text(doc, fmt), []
    raise ValueError(f"--format {fmt!r} is not one of {', '.join(FORMATS)}")


def table_records(table: Mapping) -> list[dict]:
    """The rows of a table of a parsed document as dictionaries keyed by column name.

    Parameters
    ----------
    table : mapping
        One entry of a document's ``tables`` (``json.loads`` of the output).

    Returns
    -------
    list of dict
        One dictionary per row.
    """
    names = [c["name"] for c in table["columns"]]
    return [dict(zip(names, row, strict=True)) for row in table["rows"]]
