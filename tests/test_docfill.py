"""The shared numpydoc blocks of :mod:`smehs_sym.docfill`."""

from __future__ import annotations

import inspect

import pytest

from smehs_sym.docfill import fill_doc, filled

BLOCK = """
    a : float
        First, m.
    """


def test_a_block_line_is_replaced_at_its_indentation() -> None:
    @fill_doc(shared=BLOCK)
    def f(a: float, b: float) -> None:
        """Summary.

        Parameters
        ----------
        {shared}
        b : float
            Second, s.
        """

    assert inspect.getdoc(f) == ("Summary.\n\nParameters\n----------\na : float\n    First, m."
                                 "\nb : float\n    Second, s.")


def test_braces_inside_text_are_left_alone() -> None:
    doc = "Summary.\n\n    kind : {'x', 'y'}\n        A set ``{a}`` in text.\n"
    assert filled(doc, {}) == inspect.cleandoc(doc)


def test_a_missing_or_unused_block_is_an_error() -> None:
    with pytest.raises(KeyError):
        filled("Summary.\n\n{nope}\n", {})
    with pytest.raises(KeyError, match="not used"):
        filled("Summary.\n", {"shared": BLOCK})
