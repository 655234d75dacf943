"""The shared numpydoc entries (:mod:`smehs_sym.docstrings`,
:mod:`smehs_sym.presentation.parameter_docs`): filled in where used, never left as a
bare ``{key}`` line in a docstring a user reads."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re

import pytest

import smehs_sym
from smehs_sym.docstrings import doc_entries, fill
from smehs_sym.presentation import directions
from smehs_sym.presentation.parameter_docs import ENTRIES

PLACEHOLDER = re.compile(r"^\s*\{\w+\}\s*$", re.MULTILINE)


def test_fill_indents_the_entry_as_its_placeholder() -> None:
    doc = "Summary.\n\n    {x}\n    y : int\n        Other.\n"
    entry = "Parameters\n----------\nx : float\n    Length, m.\n\n    More."
    assert fill(doc, {"x": entry}) == (
        "Summary.\n\n    Parameters\n    ----------\n    x : float\n        Length, m.\n\n"
        "        More.\n    y : int\n        Other.")


def test_an_unknown_placeholder_is_refused_at_import() -> None:
    def f() -> None:
        """Summary.

        {nope}
        """

    with pytest.raises(KeyError, match="nope"):
        doc_entries(x="x : int")(f)


def test_a_filled_docstring_reads_as_written_out() -> None:
    doc = inspect.getdoc(directions.format_text)
    assert "Parameters\n----------\nstudy : DirectionsStudy\n    The both-directions" in doc
    assert "\nReturns\n-------\nstr\n" in doc


def test_every_entry_is_a_section_heading_and_an_entry() -> None:
    for key, entry in ENTRIES.items():
        heading, dashes, first, description, *_ = entry.splitlines()
        assert heading in ("Parameters", "Raises") and dashes == "-" * len(heading), key
        assert first.strip() == first and description.startswith("    "), key
        assert heading != "Parameters" or " : " in first, key


def test_no_docstring_of_the_package_keeps_a_placeholder() -> None:
    left = []
    for info in pkgutil.walk_packages(smehs_sym.__path__, "smehs_sym."):
        if info.name.endswith("__main__"):
            continue
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            if getattr(obj, "__module__", None) != module.__name__:
                continue
            objs = [obj, *(vars(obj).values() if inspect.isclass(obj) else ())]
            for o in objs:
                o = getattr(o, "__func__", o)
                o = getattr(o, "__wrapped__", o)
                doc = o.__doc__ if inspect.isfunction(o) or inspect.isclass(o) else None
                if doc and PLACEHOLDER.search(doc):
                    left.append(f"{info.name}.{name}")
    assert not left, f"docstrings with an unfilled {{key}} line: {left}"
