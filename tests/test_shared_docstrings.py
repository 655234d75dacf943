"""The presentation and CLI table of shared numpydoc entries
(:mod:`smehs_sym.presentation.parameter_docs`, filled by
:func:`smehs_sym.docstrings.fill_from`; that no marker is left anywhere is checked by
``test_docstrings.py``)."""

from __future__ import annotations

import inspect

from smehs_sym.cli import common
from smehs_sym.docstrings import fill_from
from smehs_sym.presentation import build, directions
from smehs_sym.presentation.parameter_docs import ENTRIES


def _filled(entry: str) -> str:
    """The entry with its own markers filled (an entry may hold other entries)."""
    def holder() -> None:
        pass

    holder.__doc__ = entry
    return fill_from(ENTRIES)(holder).__doc__


def test_every_entry_is_a_section_or_a_whole_item() -> None:
    # An entry is either a section heading with its first item, or one whole item
    # (the heading then stays in the source): never a fragment of a sentence.
    for key, entry in ENTRIES.items():
        lines = _filled(entry).splitlines()
        if lines[0] in ("Parameters", "Raises"):
            heading, dashes, first, description, *_ = lines
            assert dashes == "-" * len(heading), key
        else:
            heading, (first, description, *_) = "Parameters", lines
        assert first.strip() == first and description.startswith("    "), key
        assert heading != "Parameters" or " : " in first, key


def test_a_filled_docstring_reads_as_written_out() -> None:
    doc = inspect.getdoc(directions.format_text)
    assert "Parameters\n----------\nstudy : DirectionsStudy\n    The both-directions" in doc
    assert "\nReturns\n-------\nstr\n" in doc
    doc = inspect.getdoc(directions.document)  # a further entry after the shared one
    assert "run_directions_study`).\nparameters : dict\n    The command's options." in doc


def test_methods_and_report_parts_are_filled_at_their_indent() -> None:
    doc = inspect.getdoc(build.part_codegen)
    assert "\nop : OperatingPoint\n    Not used.\n" in doc  # its own entry, not the shared one
    assert "\nsettings : ReportSettings\n" in doc and "\nprogress : callable\n" in doc
    assert "parser : argparse.ArgumentParser\n    The parser to extend." in inspect.getdoc(
        common.add_params_option)
