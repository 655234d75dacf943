"""Machine-readable outputs (issue 17, item 4): every script's ``--format json`` is one
document of the shared schema (smehs_sym/presentation/schema/smehs-sym-1.schema.json,
docs/outputs.md); ``--format csv`` is one table per file with full precision; the
readable formats include Markdown everywhere."""

from __future__ import annotations

import contextlib
import csv
import importlib
import io
import json
import re
from pathlib import Path

import jsonschema
import pytest
from analysis_scripts import STUDY_SCRIPTS

from smehs_sym.cli import SUBCOMMANDS, run
from smehs_sym.presentation.output import SCHEMA_ID, Document, load_schema, render, table_records
from smehs_sym.presentation.table import Table

ROOT = Path(__file__).resolve().parents[1]

FAST_ARGUMENTS: dict[str, list[str]] = {
    "summary": [],
    "damping": ["--added-mass", "0", "100", "--bandwidths", "1000"],
    "bode": ["--fast"],
    "locus": ["--fast"],
    "experiments": ["--controllers", "cascade", "--solver", "rk4", "--compiled",
                    "--tune-budget", "0", "--no-mismatch"],
    "directions": ["--controllers", "cascade"],
    "energy": ["--controller", "BSTDNDO", "--scenario", "damping", "--ka", "0",
               "--supply", "constant", "--no-error-estimate"],
    "montecarlo": ["--runs", "1", "--controllers", "cascade", "--no-progress"],
    "bench": ["--quick", "--only", "damping"],
    "identify": ["--suggest", "{tmp}/experiment.csv", "--fit", "bulk_modulus",
                 "--duration", "0.25"],
}
"""The quickest arguments of every subcommand that prints results ({tmp}: a temporary
folder)."""

READABLE_ONLY_CSV_EXEMPT = {
    "identify": "--out is the fitted TOML file; its four tables are in the JSON document",
}
"""Subcommands without --format csv, and why."""

NO_FORMAT = {
    "report": "writes a folder (index.html, index.md, figures/, tables/*.csv)",
    "codegen": "writes a C folder and prints its size report",
}
"""Subcommands without --format, and what they write instead."""

SLOW = {"damping", "directions", "experiments", "montecarlo"}
"""Subcommands whose quickest run takes more than ~10 s here (experiments and montecarlo
compile their runs: a few seconds with a warm compile cache, more without)."""


def _run(name: str, argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = run(name, argv)
    return code, out.getvalue(), err.getvalue()


def _check_document(doc: dict, command: str) -> None:
    jsonschema.validate(doc, load_schema())
    assert doc["schema"] == SCHEMA_ID and doc["command"] == f"smehs-sym {command}"
    names = [t["name"] for t in doc["tables"]]
    assert doc["tables"] and len(set(names)) == len(names), names
    for t in doc["tables"]:
        keys = [c["name"] for c in t["columns"]]
        assert len(set(keys)) == len(keys), (t["name"], keys)
        assert all(len(r) == len(keys) for r in t["rows"]), t["name"]


def test_every_subcommand_is_covered() -> None:
    assert set(FAST_ARGUMENTS) | set(NO_FORMAT) == set(SUBCOMMANDS)


def test_every_analysis_script_is_a_subcommand() -> None:
    """analysis/*.py are wrappers of the subcommands, so the subcommands' tests are
    theirs; a script that is not one needs its own entry here."""
    for script in sorted((ROOT / "analysis").glob("*.py")):
        if script.name in STUDY_SCRIPTS:
            continue
        m = re.search(r'\brun\("([a-z]+)"\)', script.read_text(encoding="utf-8"))
        assert m and m.group(1) in SUBCOMMANDS, script.name


@pytest.mark.parametrize("name", sorted(FAST_ARGUMENTS))
def test_every_subcommand_offers_json_and_markdown(name: str) -> None:
    module, function = SUBCOMMANDS[name][0].split(":")
    main = getattr(importlib.import_module(module), function)
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), pytest.raises(SystemExit) as done:
        main(["--help"])
    assert done.value.code == 0
    formats = ("{text,json,markdown}" if name in READABLE_ONLY_CSV_EXEMPT
               else "{text,csv,json,markdown}")
    assert formats in buf.getvalue(), name


@pytest.mark.parametrize("name", [
    pytest.param(n, marks=pytest.mark.slow) if n in SLOW else n
    for n in sorted(FAST_ARGUMENTS)])
def test_json_is_one_document_of_the_schema(name: str, tmp_path) -> None:
    argv = [a.replace("{tmp}", str(tmp_path)) for a in FAST_ARGUMENTS[name]]
    code, out, err = _run(name, [*argv, "--format", "json"])
    assert code == 0, err
    _check_document(json.loads(out), name)  # json.loads: one document, nothing after it


def test_csv_writes_one_file_per_table_at_full_precision(tmp_path) -> None:
    code, out, _ = _run("summary", ["--format", "json"])
    doc = json.loads(out)
    folder = tmp_path / "tables"
    code, out, err = _run("summary", ["--format", "csv", "--out", str(folder)])
    assert code == 0 and out == ""
    assert sorted(p.name for p in folder.iterdir()) == sorted(
        f"{t['name']}.csv" for t in doc["tables"])
    for t in doc["tables"]:
        assert f"wrote {folder / (t['name'] + '.csv')}" in err
        with (folder / f"{t['name']}.csv").open(newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
        assert rows[0] == [f"{c['name']} [{c['unit']}]" if c["unit"] else c["name"]
                           for c in t["columns"]]
        assert len(rows) == 1 + len(t["rows"])
        for text_row, json_row in zip(rows[1:], t["rows"]):
            for cell, value in zip(text_row, json_row):
                if isinstance(value, float):
                    assert float(cell) == value  # repr: every digit
                elif value is None:
                    assert cell == ""
                elif not isinstance(value, bool):
                    assert cell == str(value)


def test_csv_of_several_tables_needs_a_folder_and_is_refused_before_computing() -> None:
    code, out, err = _run("damping", ["--format", "csv", "--load", "1e9"])
    assert code == 2 and out == ""
    assert "--out DIR" in err and "--format csv" in err and len(err.splitlines()) == 1
    code, out, err = _run("summary", ["--format", "json", "--out", "somewhere"])
    assert code == 2 and "--out" in err and "--format csv" in err


def test_csv_of_one_table_goes_to_stdout() -> None:
    t = Table("one", "one table", ("x [m]", "flag"), ((0.1 + 0.2, True), (None, False)))
    text, paths = render(Document("smehs-sym test", {}, (t,)), "csv")
    assert paths == [] and text == "x [m],flag\n0.30000000000000004,True\n,False\n"
    with pytest.raises(ValueError, match="--out DIR"):
        render(Document("smehs-sym test", {}, (t, Table("two", "", ("a",), ()))), "csv")


def test_json_cells_are_strict_json_and_read_back_as_records() -> None:
    t = Table("t", "cells", ("a [m]", "b"), ((float("nan"), "x"), (float("inf"), None)))
    doc = Document("smehs-sym test", {"path": Path("/tmp/x"), "values": (1.0, 2)}, (t,),
                   ("a note",), {"nested": {"v": float("-inf")}})
    text = doc.to_json()
    data = json.loads(text)
    jsonschema.validate(data, load_schema())
    assert "NaN" not in text and "Infinity" not in text
    assert table_records(data["tables"][0]) == [{"a": None, "b": "x"}, {"a": "inf", "b": None}]
    assert data["parameters"] == {"path": "/tmp/x", "values": [1.0, 2]}
    assert data["data"] == {"nested": {"v": "-inf"}}
    with pytest.raises(ValueError, match="repeat"):
        Document("smehs-sym test", {}, (t, t))


def test_a_text_grid_is_left_aligned_under_a_rule_with_the_callers_digits() -> None:
    # The studies print their tables inside a longer text (smehs-sym montecarlo,
    # experiments, directions) as this grid, at 3 significant digits: one Table, their
    # formatter passed in. Expected strings written out by hand.
    t = Table("t", "ignored here", ("name", "x [mm]"), (("a", 1.23456), ("long name", None)))

    def three(v: object) -> str:
        return f"{v:.3g}" if isinstance(v, float) else str(v)

    assert t.text_grid(three) == ("name       x [mm]\n---------  ------\n"
                                  "a          1.23  \nlong name  None  \n")
    assert t.text_grid().splitlines()[2] == "a          1.23456"
    assert t.markdown_grid(three) == ("| name | x [mm] |\n|---|---|\n| a | 1.23 |\n"
                                      "| long name | None |\n")


def test_markdown_is_offered_where_text_is() -> None:
    code, out, _ = _run("summary", ["--format", "markdown"])
    assert code == 0 and "| kind | name | unit | description |" in out
    assert "**Rig parameters**" in out


def test_the_schema_is_documented_and_shipped() -> None:
    doc = (ROOT / "docs" / "outputs.md").read_text(encoding="utf-8")
    assert SCHEMA_ID in doc and "smehs_sym/presentation/schema/smehs-sym-1.schema.json" in doc
    assert "docs/outputs.md" in (ROOT / "README.md").read_text(encoding="utf-8")
    assert '"smehs_sym.presentation" = ["schema/*.json"]' in (ROOT / "pyproject.toml").read_text()
    jsonschema.Draft202012Validator.check_schema(load_schema())
