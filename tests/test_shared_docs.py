"""The shared numpydoc wording (:mod:`smehs_sym.docstrings`, the controllers' table
:mod:`smehs_sym.controllers.shared_docs`) is put in where it is asked for. That no
docstring keeps a marker is checked with the package walk of ``test_docstrings.py``."""

from __future__ import annotations

import inspect
import re

import pytest

from smehs_sym.controllers.shared_docs import SHARED_DOCS, shared_docs

MARKER_LINE = re.compile(r"^\s*\{\{.+\}\}\s*$", re.MULTILINE)


def test_a_marker_line_becomes_its_entry_at_its_indent_nested_ones_too() -> None:
    @shared_docs
    def f(ctx, name, unit, signal, speed, exponent, linear_zone, disc) -> None:
        """Do.

        Parameters
        ----------
        {{td signal}}
        """

    doc = inspect.getdoc(f)
    assert "{{" not in doc
    assert "    The control law's context (y, r, pc and its states)." in doc
    assert "ctx : LawContext\n" in doc and "\ndisc : Discretisation\n" in doc
    assert SHARED_DOCS["ctx"].splitlines()[0] in doc.splitlines()


def test_an_unknown_key_is_refused() -> None:
    def g() -> None:
        """Do.

        {{no such entry}}
        """

    with pytest.raises(KeyError):
        shared_docs(g)
