"""The coverage study's arithmetic and its generated docs block (fast: no fits)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from smehs_sym.generated_block import check_block, replace_block
from smehs_sym.identification.coverage import CoverageStudy, probability_at_least
from smehs_sym.presentation.coverage_table import BEGIN, END, coverage_markdown


@pytest.mark.parametrize(("k", "n", "p"), [(19, 20, 0.95), (70, 80, 0.95), (0, 5, 0.3),
                                           (5, 5, 0.3), (3, 10, 0.5)])
def test_the_binomial_tail_equals_scipys(k, n, p) -> None:
    assert probability_at_least(k, n, p) == pytest.approx(stats.binom.sf(k - 1, n, p),
                                                          rel=1e-12, abs=1e-15)


def _study() -> CoverageStudy:
    z = np.array([[0.1, 2.5], [-1.0, 0.3], [0.4, -0.2], [2.0, 0.0]])
    return CoverageStudy(("a", "b"), np.abs(z) <= 1.96, z, 0.95,
                         ("Solve_Succeeded",) * 3 + ("Solved_To_Acceptable_Level",))


def test_the_study_counts_per_parameter_and_at_once() -> None:
    s = _study()
    assert (s.repeats, s.covered_per_parameter, s.covered_total, s.all_covered) == (
        4, (3, 3), 6, 2)


def test_the_markdown_is_drawn_from_the_numbers() -> None:
    text = coverage_markdown(_study(), "cmd --x")
    assert text.startswith(BEGIN) and text.rstrip().endswith(END)
    assert "| a | 3 |" in text and "| b | 3 |" in text
    assert "6 of 8 cases" in text and "2 of 4 repeats" in text
    assert "probability 0.74 per parameter" in text
    assert "3 Solve_Succeeded, 1 Solved_To_Acceptable_Level" in text
    assert "`cmd --x`" in text


def test_a_generated_block_is_replaced_and_a_missing_one_named(tmp_path) -> None:
    doc = tmp_path / "doc.md"
    doc.write_text(f"head\n{BEGIN}\nold\n{END}\ntail\n")
    replace_block(doc, BEGIN, END, "new body\n")
    assert doc.read_text() == f"head\n{BEGIN}\nnew body\n{END}\ntail\n"
    replace_block(doc, BEGIN, END, coverage_markdown(_study(), "c"))
    assert doc.read_text().count(BEGIN) == 1 and doc.read_text().endswith(f"{END}\ntail\n")
    other = tmp_path / "other.md"
    other.write_text("no markers\n")
    with pytest.raises(ValueError, match="no '<!-- BEGIN"):
        check_block(other, BEGIN, END)
    with pytest.raises(ValueError, match="no such file"):
        check_block(tmp_path / "missing.md", BEGIN, END)
    assert other.read_text() == "no markers\n"
