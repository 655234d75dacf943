"""The report page in a real headless browser (Debian chromium + chromium-driver, driven
by selenium): no console errors, every figure renders, no table wider than the window
outside a scrolling container, the summary of key findings above the fold of a
1366x768 window. A small report built from the document API (the whole report is
checked the same way in tests/test_report.py)."""

from __future__ import annotations

import numpy as np
import pytest
from browser import WINDOW, check_page, chromium_driver
from matplotlib.figure import Figure

from smehs_sym.presentation import document
from smehs_sym.presentation.table import Table


@pytest.fixture(scope="module")
def driver():
    d = chromium_driver()
    yield d
    d.quit()


def _figure() -> Figure:
    fig = Figure(figsize=(6, 3), layout="constrained")
    ax = fig.subplots()
    t = np.linspace(0.0, 1.0, 50)
    ax.plot(t, np.exp(-3 * t) * np.cos(20 * t))
    ax.set_xlabel("t [s]")
    return fig


def _wide_table(columns: int = 20) -> Table:
    cols = tuple(f"a rather long column header {k} [m/s]" for k in range(columns))
    rows = tuple(tuple(float(np.pi * 10.0 ** (k % 7 - 3) * (r + 1)) for k in range(columns))
                 for r in range(4))
    return Table("wide", "Twenty columns", cols, rows)


def _report(folder, findings: int = 5, text: str = "A sentence.") -> None:
    sec = document.Section("Results", "results", [
        *(document.Finding("damping", f"Finding {k}: omega_h = {100 + k:.4g} rad/s, "
                           "zeta_h = 0.05, a sentence as long as the report's, made of "
                           "words and figures that wrap over two lines in the summary.",
                           "curve") for k in range(findings)),
        document.Text(text),
        document.FigureBlock("curve", "A decaying oscillation.", _figure()),
        _wide_table(),
        Table("narrow", "Two columns", ("x [m]", "y [m]"), ((1.0, 2.0),)),
    ])
    appendix = document.Section("Appendix: parameters", "model", [
        Table("parameters", "36 rows", ("parameter", "value"),
              tuple((f"p{k}", float(k)) for k in range(36)))])
    document.write_report([sec, appendix], ["Generated for a test.", "Parameters: test."],
                          folder)


@pytest.mark.slow  # headless Chromium (2-3 s to start) and a small report
def test_a_small_report_reads_well_in_chromium(driver, tmp_path) -> None:
    _report(tmp_path)
    shot = tmp_path / "top.png"
    check = check_page(driver, tmp_path / "index.html", shot)
    assert check.problems() == []
    assert check.viewport[0] <= WINDOW[0] and check.viewport[1] <= WINDOW[1]
    assert len(check.images) == 1 and len(check.tables) == 3
    wide = next(t for t in check.tables if t[0] == "table-wide")
    assert wide[2], "the wide table must sit in a scrolling container"
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow  # headless Chromium (2-3 s to start)
def test_the_checks_find_what_is_wrong(driver, tmp_path) -> None:
    # The same checks on pages built to fail them: a broken image, a console error, a
    # table without its container, a summary pushed below the fold.
    _report(tmp_path, findings=30)
    page = tmp_path / "index.html"
    html = page.read_text(encoding="utf-8")
    html = html.replace('<div class="table-scroll">', "<div>", 1)
    html = html.replace("</body>", '<img src="data:image/png;base64,AAAA" alt="broken">'
                        "<script>console.error('boom')</script></body>")
    page.write_text(html, encoding="utf-8")
    problems = check_page(driver, page).problems()
    joined = "\n".join(problems)
    assert "figure does not render: 'broken'" in joined
    assert "boom" in joined
    assert "table table-wide overflows" in joined
    assert "the summary ends below the fold" in joined


def test_without_chromium_the_browser_tests_skip(monkeypatch, tmp_path) -> None:
    import browser

    monkeypatch.setattr(browser, "CHROMEDRIVER", tmp_path / "no-chromedriver")
    with pytest.raises(pytest.skip.Exception, match="chromium-driver are not installed"):
        browser.chromium_driver()
