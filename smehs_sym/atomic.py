"""Writing files and folders atomically: the whole new result appears, or nothing changes.

The one writer of the toolkit's outputs: the parameter files, trajectories and figures
(:func:`replacing_file`, :func:`write_text`), and the folders of the C generator and of
the report (:func:`replacing_folder`). It imports nothing of smehs_sym, so every layer
may use it.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path


@contextlib.contextmanager
def replacing_file(path: str | Path) -> Iterator[Path]:
    """A temporary path next to ``path`` (same suffix) for the block to write.

    When the block succeeds the temporary file replaces ``path`` (``os.replace``: a
    reader sees the old file or the new one, never part of one); when it fails the
    temporary file is removed and ``path`` is as it was.

    Parameters
    ----------
    path : str or Path
        The file to write (its folder must exist).

    Yields
    ------
    Path
        The temporary file ``.<name>.<random>.tmp<suffix>`` in the same folder (same
        file system, so the final rename is atomic); the block writes it.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp{path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path: str | Path, text: str, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` atomically (:func:`replacing_file`).

    Parameters
    ----------
    path : str or Path
        The file to write or replace.
    text : str
        Its whole content.
    encoding : str
        Text encoding of the file.
    """
    with replacing_file(path) as tmp:
        tmp.write_text(text, encoding=encoding)


@contextlib.contextmanager
def replacing_folder(out: str | Path, *, marker: str, owner: str,
                     error: type[Exception] = OSError) -> Iterator[Path]:
    """An empty staging folder next to ``out`` for the block to fill.

    When the block succeeds the staging folder replaces ``out`` as a whole (an earlier
    one is moved aside first and removed after); when it fails the staging folder is
    removed, and so are the missing parent folders that were created for it. ``out``
    must not exist, be an empty folder, or hold the file ``marker`` (an earlier output
    of the same ``owner``, e.g. "a smehs-sym report"); anything else is refused, never
    replaced.

    Parameters
    ----------
    out : str or Path
        The output folder to create or replace (missing parents are created).
    marker : str
        Name of the file by which an earlier output of ``owner`` is recognised; the
        block must write it into the staging folder for a later run to replace it.
    owner : str
        Who writes such folders, for the refusal message (e.g. "a smehs-sym report").
    error : type of Exception
        The exception raised on a refusal or a folder that cannot be written (e.g. a
        ``ValueError`` subclass for a command-line error, exit status 2).

    Yields
    ------
    Path
        The empty staging folder ``.<name>.partial-*`` next to ``out``.

    Raises
    ------
    error
        (default ``OSError``) naming the folder and the reason, before anything is
        written: ``out`` is not a folder or holds others' files, or cannot be written.
    """
    out = Path(out).absolute()
    if out.exists() and not out.is_dir():
        raise error(f"output folder {str(out)!r} exists and is not a folder")
    if out.is_dir() and not (out / marker).is_file():
        entries = sorted(p.name for p in out.iterdir())
        if entries:
            shown = ", ".join(repr(e) for e in entries[:3]) + (", ..." if len(entries) > 3
                                                                 else "")
            raise error(
                f"output folder {str(out)!r} already holds files that are not {owner} "
                f"({shown}); refusing to replace it: choose a new or empty folder")
    existing = out.parent
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise error(f"cannot write output folder {str(out)!r}: {str(existing)!r} is not "
                    "a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise error(f"cannot write output folder {str(out)!r}: folder {str(existing)!r} "
                    "is not writable")
    created = _make_parents(out.parent, error)
    try:
        staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
        # mkdtemp makes it 0700; the output is an ordinary folder (0777 & ~umask)
        os.chmod(staging, 0o777 & ~_umask())
    except OSError as exc:
        _remove_folders(created)
        raise error(f"cannot write output folder {str(out)!r}: {exc.strerror or exc}"
                    ) from exc
    try:
        yield staging
        _move_into_place(staging, out)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        _remove_folders(created)
        raise


def _umask() -> int:
    """The process's file-mode creation mask (read by setting and restoring it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _make_parents(folder: Path, error: type[Exception]) -> list[Path]:
    """Create the missing ancestors of the output folder; return them, outermost first."""
    missing = []
    while not folder.exists():
        missing.append(folder)
        folder = folder.parent
    created: list[Path] = []
    for path in reversed(missing):
        try:
            path.mkdir()
        except OSError as exc:
            _remove_folders(created)
            raise error(f"cannot create folder {str(path)!r}: {exc}") from exc
        created.append(path)
    return created


def _remove_folders(created: list[Path]) -> None:
    for path in reversed(created):
        try:
            path.rmdir()
        except OSError:
            pass


def _move_into_place(staging: Path, out: Path) -> None:
    """Rename ``staging`` to ``out``; an earlier ``out`` is replaced as a whole."""
    old = None
    if out.exists():
        old = out.with_name(f".{out.name}.previous-{os.getpid()}")
        out.rename(old)
    try:
        staging.rename(out)
    except OSError:
        if old is not None:
            old.rename(out)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
