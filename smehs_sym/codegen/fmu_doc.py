"""Rewrite the generated variable tables of ``docs/fmu.md``.

    python -m smehs_sym.codegen.fmu_doc docs/fmu.md

Replaces the text between the markers :data:`smehs_sym.codegen.fmu.DOC_BEGIN` and
``DOC_END`` with :func:`smehs_sym.codegen.fmu.documentation_tables` (the FMUs' own
variable tables); tests/test_fmu.py checks that the file carries them.
"""

from __future__ import annotations

import sys
from pathlib import Path

from smehs_sym.codegen.fmu import DOC_BEGIN, DOC_END, documentation_tables
from smehs_sym.generated_block import replace_block


def update(path: str | Path) -> bool:
    """Put the current tables into ``path``.

    Parameters
    ----------
    path : str or Path
        The Markdown file with the :data:`~smehs_sym.codegen.fmu.DOC_BEGIN` ...
        ``DOC_END`` markers (``docs/fmu.md``).

    Returns
    -------
    bool
        Whether the file changed.

    Raises
    ------
    ValueError
        The file is missing or has no such markers.
    """
    return replace_block(path, DOC_BEGIN, DOC_END, documentation_tables())


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print("usage: python -m smehs_sym.codegen.fmu_doc docs/fmu.md", file=sys.stderr)
        sys.exit(2)
    try:
        changed = update(sys.argv[1])
    except (OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
    print(f"{sys.argv[1]}: {'updated' if changed else 'up to date'}")
