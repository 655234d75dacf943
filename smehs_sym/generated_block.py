"""Replace the generated block of a Markdown file (text between two marker lines).

The docs carry blocks written by scripts (``--write FILE``), never typed by hand:
:func:`check_block` says before any computation whether FILE has the markers, and
:func:`replace_block` swaps the block atomically.
"""

from __future__ import annotations

from pathlib import Path

from smehs_sym.atomic import write_text


def check_block(path: str | Path, begin: str, end: str) -> str:
    """The text of ``path``, checked to hold a ``begin`` ... ``end`` block.

    Parameters
    ----------
    path : str or Path
        The Markdown file.
    begin, end : str
        The marker lines (HTML comments).

    Returns
    -------
    str
        The file's text.

    Raises
    ------
    ValueError
        The file does not exist or has no such block; the message names the file and
        the markers.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{str(path)!r}: no such file (give the Markdown file that holds "
                         f"the generated block '{begin}')")
    text = path.read_text(encoding="utf-8")
    if begin not in text or end not in text.split(begin, 1)[-1]:
        raise ValueError(f"{path}: no '{begin}' ... '{end}' block to replace")
    return text


def replace_block(path: str | Path, begin: str, end: str, block: str) -> bool:
    """Write ``block`` between the markers of ``path`` (atomically; markers kept).

    Parameters
    ----------
    path : str or Path
        The Markdown file.
    begin, end : str
        The marker lines.
    block : str
        The new text between them (a trailing newline is trimmed; the caller's block
        starts with ``begin`` and ends with ``end`` if it carries the markers itself,
        else they are added).

    Returns
    -------
    bool
        Whether the file changed (it is not rewritten when it did not).

    Raises
    ------
    ValueError
        As :func:`check_block`.
    """
    text = check_block(path, begin, end)
    head, rest = text.split(begin, 1)
    tail = rest.split(end, 1)[1]
    body = block.rstrip("\n")
    if not body.startswith(begin):
        body = f"{begin}\n{body}\n{end}"
    new = head + body + tail
    if new != text:
        write_text(path, new)
    return new != text

