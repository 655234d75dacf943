"""A table as data, and its formats: text, CSV, JSON, Markdown (and the cells of HTML).

The one table of the toolkit: the report writes every table as CSV and shows it in
Markdown and HTML; the command-line tools print the same tables in the format asked for.
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from smehs_sym.presentation.parameter_docs import shared_doc

FORMATS = ("text", "csv", "json", "markdown")


@dataclass(frozen=True)
class Column:
    """A column: its key (for JSON and :meth:`Table.column`), header and SI unit.

    Attributes
    ----------
    key : str
        Machine name (JSON ``name``, CSV ``key [unit]``), unique within a table.
    header : str
        Human-readable header.
    unit : str
        SI unit (``""`` for none; ``"1"`` for dimensionless).
    """

    key: str
    header: str
    unit: str = ""

    @property
    def label(self) -> str:
        """``header [unit]``, or the header alone for a column without a unit."""
        return f"{self.header} [{self.unit}]" if self.unit else self.header

    @property
    def csv_name(self) -> str:
        """The CSV column name: ``key [unit]``, or the key alone without a unit."""
        return f"{self.key} [{self.unit}]" if self.unit else self.key

    @staticmethod
    def parse(label: str) -> Column:
        """The column of a label ``"header [unit]"`` (or ``"header"``), keyed by the
        header (lower case, ``_`` for anything not a letter or digit).

        Parameters
        ----------
        label : str
            ``"header [unit]"`` or ``"header"``.

        Returns
        -------
        Column
            Key from the header, the header, and the unit (``""`` without brackets).
        """
        m = re.fullmatch(r"(.*?) \[([^\[\]]*)\]", label)
        header, unit = (m.group(1), m.group(2)) if m else (label, "")
        return Column(_slug(header), header, unit)


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "_", text.lower()).strip("_") or "column"


def _unique_keys(cols: tuple[Column, ...]) -> tuple[Column, ...]:
    """The columns with unique keys: a repeated key gains its unit, then a number."""
    seen: set[str] = set()
    out = []
    for c in cols:
        key = c.key
        if key in seen and c.unit:
            key = f"{key}_{_slug(c.unit)}"
        n = 2
        base = key
        while key in seen:
            key, n = f"{base}_{n}", n + 1
        seen.add(key)
        out.append(c if key == c.key else Column(key, c.header, c.unit))
    return tuple(out)


@shared_doc
def text_cell(value: object) -> str:
    """A cell as text: numbers to 6 significant digits, yes/no, n/a for nan or None.

    {{cell_value}}

    Returns
    -------
    str
        Its text.
    """
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if math.isnan(value):
            return "n/a"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return f"{value:.6g}"
    return str(value)


@shared_doc
def csv_cell(value: object) -> str:
    """A cell of the CSV: floats exactly (``repr``, so ``nan``, ``inf``, ``-inf`` as
    numpy and pandas read them), a missing value empty, booleans ``True``/``False``.

    {{cell_value}}

    Returns
    -------
    str
        The CSV text of the cell.
    """
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)


@shared_doc
def json_cell(value: object) -> object:
    """A cell as JSON: a number, string, boolean or null; nan is null (a missing value),
    an infinite float the string ``"inf"`` or ``"-inf"`` (JSON has no infinity).

    {{cell_value}}

    Returns
    -------
    object
        The JSON value of the cell.
    """
    if isinstance(value, float) and not math.isfinite(value):
        return None if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return value


@dataclass(frozen=True)
class Table:
    """A table: name, title, columns with units, rows of values, notes.

    Attributes
    ----------
    name : str
        File stem of its CSV in the report (``tables/<name>.csv``).
    title : str
        What the table shows.
    columns : tuple of Column
        Its columns; a label ``"header [unit]"`` given instead is parsed
        (:meth:`Column.parse`).
    rows : tuple of tuples
        The values (numbers stay numbers until formatted; float, str, bool or None).
    notes : tuple of str
        What the reader needs besides the numbers (operating point, definitions).
    """

    name: str
    title: str
    columns: tuple[Column, ...]
    rows: tuple[tuple[object, ...], ...]
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        cols = _unique_keys(tuple(c if isinstance(c, Column) else Column.parse(c)
                                  for c in self.columns))
        object.__setattr__(self, "columns", cols)
        for k, row in enumerate(self.rows):
            if len(row) != len(cols):
                raise ValueError(f"table {self.name!r}: row {k} has {len(row)} cells, "
                                 f"header has {len(cols)}")
        # numpy scalars become plain Python numbers (for CSV/JSON)
        object.__setattr__(self, "rows", tuple(
            tuple(c.item() if isinstance(c, np.generic) else c for c in row)
            for row in self.rows))
        object.__setattr__(self, "notes", tuple(self.notes))

    @property
    def header(self) -> tuple[str, ...]:
        """The column labels, ``header [unit]``."""
        return tuple(c.label for c in self.columns)

    @property
    def caption(self) -> str:
        """The title, followed by the notes in parentheses."""
        return self.title + (" (" + "; ".join(self.notes) + ")" if self.notes else "")

    def column(self, key: str) -> list:
        """The cells of the column ``key``.

        Parameters
        ----------
        key : str
            A column's :attr:`Column.key`.

        Returns
        -------
        list
            The cells, one per row.

        Raises
        ------
        ValueError
            If no column has that key.
        """
        k = [c.key for c in self.columns].index(key)
        return [r[k] for r in self.rows]

    def text_rows(self, cell: Callable[[object], str] = text_cell) -> list[list[str]]:
        """Every cell formatted as text.

        Parameters
        ----------
        cell : callable
            ``cell(value) -> str``; :func:`text_cell` (6 significant digits) unless a
            caller shows fewer digits.

        Returns
        -------
        list of list of str
            Per row, the ``cell`` of every cell.
        """
        return [[cell(c) for c in row] for row in self.rows]

    @shared_doc
    def markdown_grid(self, cell: Callable[[object], str] = text_cell) -> str:
        """The header and rows as a Markdown table (no title, no notes).

        {{cell_formatter}}

        Returns
        -------
        str
            The Markdown grid, ``|`` in cells escaped, newline-terminated.
        """
        lines = ["| " + " | ".join(self.header) + " |",
                 "|" + "|".join("---" for _ in self.columns) + "|"]
        lines += ["| " + " | ".join(c.replace("|", "\\|") for c in r) + " |"
                  for r in self.text_rows(cell)]
        return "\n".join(lines) + "\n"

    @shared_doc
    def text_grid(self, cell: Callable[[object], str] = text_cell) -> str:
        """The header, a rule of dashes and the rows, left-aligned in columns two spaces
        apart (no title, no notes): a table inside a longer text.

        {{cell_formatter}}

        Returns
        -------
        str
            The grid, every line padded to its column widths, newline-terminated.
        """
        body = self.text_rows(cell)
        widths = [max(len(x) for x in col) for col in zip(self.header, *body)]
        fmt = "  ".join(f"{{:<{w}}}" for w in widths)
        lines = [fmt.format(*self.header), fmt.format(*("-" * w for w in widths)),
                 *(fmt.format(*row) for row in body)]
        return "\n".join(lines) + "\n"

    def format(self, fmt: str) -> str:
        """The table as ``text``, ``csv``, ``json`` or ``markdown``.

        Parameters
        ----------
        fmt : str
            One of :data:`FORMATS`.

        Returns
        -------
        str
            The table; text and Markdown with title and notes, CSV with ``key [unit]``
            column names and exact floats, JSON as :meth:`as_json`.

        Raises
        ------
        ValueError
            If ``fmt`` is not one of :data:`FORMATS`.
        """
        if fmt == "csv":
            buf = io.StringIO()
            w = csv.writer(buf, lineterminator="\n")
            w.writerow([c.csv_name for c in self.columns])
            w.writerows([csv_cell(c) for c in row] for row in self.rows)
            return buf.getvalue()
        if fmt == "json":
            return json.dumps(self.as_json(), indent=2) + "\n"
        if fmt == "markdown":
            notes = "".join(f"- {n}\n" for n in self.notes)
            return f"**{self.title}**\n\n" + self.markdown_grid() + ("\n" + notes if notes
                                                                    else "")
        if fmt == "text":
            cells = self.text_rows()
            heads = self.header
            widths = [max(len(h), *(len(r[k]) for r in cells)) if cells else len(h)
                      for k, h in enumerate(heads)]
            lines = [self.title, "=" * len(self.title),
                     "  ".join(h.rjust(w) for h, w in zip(heads, widths))]
            lines += ["  ".join(v.rjust(w) for v, w in zip(r, widths)) for r in cells]
            lines += [f"  {n}" for n in self.notes]
            return "\n".join(lines) + "\n"
        raise ValueError(f"unknown table format {fmt!r}; choose one of {FORMATS}")

    def as_json(self) -> dict:
        """The table as JSON-ready data, a table of the ``smehs-sym/1`` schema
        (docs/outputs.md): name, title, columns (name, title, unit), rows as lists in
        column order, notes.

        Returns
        -------
        dict
            The table's JSON data.
        """
        return {
            "name": self.name, "title": self.title,
            "columns": [{"name": c.key, "title": c.header, "unit": c.unit}
                        for c in self.columns],
            "rows": [[json_cell(v) for v in row] for row in self.rows],
            "notes": list(self.notes),
        }

    def records(self) -> list[dict]:
        """The rows as dictionaries keyed by column name (JSON-ready cells).

        Returns
        -------
        list of dict
            One dictionary per row.
        """
        return [{c.key: json_cell(v) for c, v in zip(self.columns, row)}
                for row in self.rows]
