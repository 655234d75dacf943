"""Numpydoc entries shared between docstrings, written once.

Functions often take the same argument (the study they format, the parser they extend)
and describe it in the same words. :func:`doc_entries` keeps that description in one
place: a docstring line that is only ``{name}`` is replaced, at import, by the entry
``name`` (a section heading and its first item, say), indented as the placeholder is.
The docstring a user reads (``help()``, :func:`inspect.getdoc`) is the complete one.

Example::

    _doc = doc_entries(study='''Parameters
    ----------
    study : DirectionsStudy
        The both-directions study.''')

    @_doc
    def format_text(study: DirectionsStudy) -> str:
        '''The study as plain text.

        {study}

        Returns
        -------
        str
            The text.
        '''

:mod:`smehs_sym.presentation.parameter_docs` holds the entries the presentation and
CLI modules share.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")

_PLACEHOLDER = re.compile(r"^(\s*)\{(\w+)\}\s*$")


def fill(doc: str, entries: dict[str, str]) -> str:
    """``doc`` with each line that is only ``{name}`` replaced by ``entries[name]``.

    Parameters
    ----------
    doc : str
        A docstring as written (indented like its source).
    entries : dict of str to str
        Name -> entry text: its first line at the left margin, later lines indented
        relative to it, as in a module-level string constant.

    Returns
    -------
    str
        The docstring with every entry in place, each line indented as its placeholder.

    Raises
    ------
    KeyError
        For a placeholder without an entry (a typo in the docstring).
    """
    out = []
    for line in doc.splitlines():
        m = _PLACEHOLDER.match(line)
        if m is None:
            out.append(line)
            continue
        indent, name = m.groups()
        if name not in entries:
            raise KeyError(f"docstring placeholder {{{name}}} has no entry "
                           f"(known: {', '.join(sorted(entries))})")
        out += [indent + ln if ln else ln
                for ln in entries[name].strip("\n").splitlines()]
    return "\n".join(out)


def doc_entries(**entries: str) -> Callable[[T], T]:
    """A decorator filling the ``{name}`` lines of a docstring (:func:`fill`).

    Parameters
    ----------
    **entries : str
        Name -> numpydoc entry (``name : type`` and its indented description).

    Returns
    -------
    callable
        Decorator returning its function or class with ``__doc__`` filled in.
    """
    def decorate(obj: T) -> T:
        if obj.__doc__:
            obj.__doc__ = fill(obj.__doc__, entries)
        return obj
    return decorate
