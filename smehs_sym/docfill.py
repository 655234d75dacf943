"""Numpydoc wording written once and shared by functions with the same parameters.

A docstring names a shared block on a line of its own, ``{name}``, where the block's
entries stand (indented as the section's entries); :func:`fill_doc` puts the block there.
The result is an ordinary docstring: ``help()``, ``inspect.getdoc`` and the numpydoc test
see every entry.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")


def filled(doc: str, parts: dict[str, str]) -> str:
    """``doc`` (cleaned of its indentation) with every line ``{name}`` replaced by
    ``parts[name]`` at that line's indentation.

    Parameters
    ----------
    doc : str
        A docstring.
    parts : dict of str to str
        Block name to block text (its own indentation is removed first).

    Returns
    -------
    str
        The filled docstring.

    Raises
    ------
    KeyError
        If ``doc`` names a block that ``parts`` lacks, or a block of ``parts`` is not
        used (a misspelt name would otherwise leave the entries out silently).
    """
    out: list[str] = []
    used: set[str] = set()
    for line in inspect.cleandoc(doc).splitlines():
        key = line.strip()
        if key.startswith("{") and key.endswith("}") and key[1:-1].isidentifier():
            name = key[1:-1]
            indent = line[:len(line) - len(line.lstrip())]
            out += [indent + ln if ln else ln
                    for ln in inspect.cleandoc(parts[name]).splitlines()]
            used.add(name)
        else:
            out.append(line)
    unused = set(parts) - used
    if unused:
        raise KeyError(f"docstring blocks not used: {sorted(unused)}")
    return "\n".join(out)


def fill_doc(**parts: str) -> Callable[[T], T]:
    """Decorator: the function's or class's docstring filled by :func:`filled`.

    Parameters
    ----------
    **parts : str
        Block name to block text.

    Returns
    -------
    callable
        The decorator; it returns the object itself with ``__doc__`` filled.
    """
    def decorate(obj: T) -> T:
        obj.__doc__ = filled(obj.__doc__ or "", parts)
        return obj
    return decorate
