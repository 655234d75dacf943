"""The shared numpydoc wording (:mod:`smehs_sym.controllers.shared_docs`) is put in
where it is asked for, and no docstring of the controllers (the package that uses it)
keeps a ``{{key}}`` marker unfilled."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re

import pytest

import smehs_sym.controllers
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


def test_no_docstring_in_the_controllers_keeps_a_marker() -> None:
    left = []
    for info in pkgutil.walk_packages(smehs_sym.controllers.__path__,
                                      "smehs_sym.controllers."):
        if info.name.endswith("__main__"):
            continue
        module = importlib.import_module(info.name)
        for attr, obj in vars(module).items():
            if getattr(obj, "__module__", None) != module.__name__:
                continue
            members = [obj] + (list(vars(obj).values()) if inspect.isclass(obj) else [])
            for member in members:
                doc = getattr(member, "__doc__", None)
                if isinstance(doc, str) and MARKER_LINE.search(doc):
                    left.append(f"{module.__name__}.{attr}")
    assert not left, left
