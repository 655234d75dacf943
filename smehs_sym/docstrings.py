"""Docstrings that share wording: a line ``{{key}}`` stands for a table's entry.

Functions of one package that take the same arguments (or raise for the same reason)
describe them once, in a table of numpydoc pieces (parameter entries or whole sections,
unindented); :func:`fill_from` makes the decorator that puts the entries in at each
marker line's indent, so ``help()`` and the numpydoc test read the full text. An entry
may itself hold marker lines. Layer-neutral (like :mod:`smehs_sym.atomic`): any package
may keep its own table.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from typing import TypeVar

_T = TypeVar("_T", bound=Callable)

_MARKER = re.compile(r"^( *)\{\{(.+?)\}\}$", re.MULTILINE)
MARKER_LINE = re.compile(r"^\s*\{\{.+\}\}\s*$", re.MULTILINE)
"""A marker line left in a docstring (a function whose decorator is missing)."""


def fill_from(table: Mapping[str, str]) -> Callable[[_T], _T]:
    """The decorator that fills a function's or class's ``{{key}}`` lines from ``table``.

    Parameters
    ----------
    table : Mapping[str, str]
        Docstring pieces by key, unindented (the marker line's indent is added).

    Returns
    -------
    callable
        ``decorate(obj) -> obj``: ``obj.__doc__`` with every marker line replaced by its
        entry; a :class:`KeyError` for a key not in ``table``.
    """
    def filled(text: str) -> str:
        def entry(match: re.Match) -> str:
            indent = match.group(1)
            body = filled(table[match.group(2)])
            return "\n".join(indent + line if line else line for line in body.splitlines())

        return _MARKER.sub(entry, text)

    def decorate(obj: _T) -> _T:
        obj.__doc__ = filled(obj.__doc__ or "")
        return obj

    return decorate
