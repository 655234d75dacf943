"""Replace the generated block of a Markdown file (text between two marker lines).

The docs carry blocks written by scripts (``--write FILE``), never typed by hand:
:func:`check_block` says before any computation whether FILE has the markers, and
:func:`replace_block` swaps the block atomically.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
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


def drawn_rig_study_main(description: str, begin: str, end: str,
                         study: Callable[[int, int, int], str], min_runs: int = 0,
                         argv: Sequence[str] | None = None) -> int:
    """The command line of a study over drawn rigs that prints or writes one block.

    ``--runs N --seed S --workers K [--write FILE]``: bad values are one line on stderr
    and exit status 2 (a ``--write`` file without the markers too, checked before the
    study runs, so nothing is half-written).

    Parameters
    ----------
    description : str
        The script's one-line description (``--help``).
    begin, end : str
        The block's markers.
    study : callable
        ``study(runs, seed, workers) -> str``: the block's Markdown, markers included.
    min_runs : int
        The fewest drawn rigs the study accepts.
    argv : sequence of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0, or 2 for a bad argument.
    """
    import argparse
    import sys

    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--runs", type=int, default=20, help="drawn rigs (default 20)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the drawn rigs")
    parser.add_argument("--workers", type=int, default=1, help="joblib workers")
    parser.add_argument("--write", type=Path, help="Markdown file with the markers")
    args = parser.parse_args(argv)
    if args.runs < min_runs:
        print(f"error: --runs = {args.runs}: give at least {min_runs} drawn "
              f"rig{'s' if min_runs != 1 else ''}", file=sys.stderr)
        return 2
    if args.workers < 1:
        print(f"error: --workers = {args.workers}: give at least 1", file=sys.stderr)
        return 2
    if args.write is not None:
        try:
            check_block(args.write, begin, end)
        except ValueError as exc:
            print(f"error: --write {exc}", file=sys.stderr)
            return 2
    block = study(args.runs, args.seed, args.workers)
    if args.write is None:
        sys.stdout.write(block)
    else:
        replace_block(args.write, begin, end, block)
    return 0
