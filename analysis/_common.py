"""Shared helpers of the analysis scripts: argument parsing and error reporting."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path

from smehs_sym.params import PAPER_RIG, RigParameters


def load_params(path: str | None) -> RigParameters:
    """The paper rig, or the parameters of a TOML file (errors name the file and field)."""
    if path is None:
        return PAPER_RIG
    return RigParameters.load_toml(Path(path))


def add_params_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--params FILE.toml``."""
    parser.add_argument(
        "--params", metavar="FILE.toml", default=None,
        help="rig parameter file (TOML, [rig] table; default: the paper's rig)",
    )


def run_cli(main: Callable[[list[str] | None], int], argv: list[str] | None = None) -> int:
    """Run ``main`` and turn a ValueError/OSError into one clear line and exit code 2."""
    try:
        return main(argv)
    except (ValueError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
