"""The report as a document: blocks of text, tables and figures in titled sections,
written as Markdown and as one self-contained HTML page (figures embedded as PNG data
URIs), every figure also as PNG and SVG and every table as CSV, into a (staging) folder;
:func:`smehs_sym.presentation.build.build_report` replaces the report folder as a whole."""

from __future__ import annotations

import base64
import datetime as _dt
import html
import io
import math
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

from matplotlib.figure import Figure

from smehs_sym.presentation.table import Table

REPO = Path(__file__).resolve().parents[2]
"""The checkout the package runs from (for the commit named in the report)."""

@dataclass(frozen=True)
class FigureBlock:
    """A figure: written as ``figures/<name>.png`` and ``.svg``, embedded in the HTML.

    Attributes
    ----------
    name : str
        File name without suffix, also the HTML anchor ``fig-<name>``.
    caption : str
        The caption under the figure.
    figure : Figure
        The matplotlib figure.
    """

    name: str
    caption: str
    figure: Figure


@dataclass(frozen=True)
class Text:
    """A paragraph of plain text (markdown-safe, no markup).

    Attributes
    ----------
    text : str
        The paragraph.
    """

    text: str


@dataclass(frozen=True)
class Preformatted:
    """A block of preformatted text (fixed width).

    Attributes
    ----------
    text : str
        The text, shown as is (newlines kept).
    """

    text: str


@dataclass(frozen=True)
class Unavailable:
    """A part that could not be produced, with the reason (never faked content).

    Attributes
    ----------
    what : str
        The part that is missing.
    reason : str
        Why it could not be produced.
    """

    what: str
    reason: str


@dataclass(frozen=True)
class Finding:
    """A key finding: one generated sentence, listed in the summary at the top of the
    report with a link to the section that holds it (and to ``figure``, if given); it
    is not repeated in the section's body.

    Attributes
    ----------
    topic : str
        What it is about (:data:`smehs_sym.presentation.findings.TOPICS` orders the summary).
    text : str
        The sentence, generated from the numbers.
    figure : str or None
        Name of the figure of the section that shows it.
    """

    topic: str
    text: str
    figure: str | None = None


Block = Text | Preformatted | Table | FigureBlock | Unavailable | Finding

SUMMARY_ANCHOR = "summary"
"""HTML id (and Markdown anchor) of the summary of key findings at the top."""

WIDE_TABLE = 8
"""Tables with more columns than this are shown to :data:`WIDE_DIGITS` significant
digits (the CSV keeps full precision) and scroll inside their container."""
WIDE_DIGITS = 4


@dataclass
class Section:
    """A titled section of the report.

    Attributes
    ----------
    title : str
        The heading.
    anchor : str
        The HTML id and Markdown anchor.
    blocks : list of Block
        The content, in order.
    """

    title: str
    anchor: str
    blocks: list[Block] = field(default_factory=list)


def save_figures(figures: list[tuple[str, str, Figure]], folder: Path) -> list[Path]:
    """Write ``(name, caption, figure)`` figures as ``name.png`` and ``name.svg`` into
    ``folder`` (created if missing); returns the paths.

    Parameters
    ----------
    figures : list of tuple
        ``(name, caption, figure)`` triples (the caption is not written).
    folder : Path
        The folder to write into (created with its parents if missing).

    Returns
    -------
    list of Path
        The files written, ``name.png`` then ``name.svg`` per figure.
    """
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, _caption, fig in figures:
        for ext in ("png", "svg"):
            path = folder / f"{name}.{ext}"
            fig.savefig(path, dpi=110)
            paths.append(path)
    return paths


def _png_bytes(fig: Figure) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    return buf.getvalue()


def _svg_bytes(fig: Figure) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="svg", metadata={"Date": None})
    return buf.getvalue()


def _md_escape(text: str) -> str:
    return text.replace("|", "\\|")


def generated_line(mode: str) -> str:
    """The line "Generated <UTC time> from smehs-sym commit <commit>, <mode>."

    Parameters
    ----------
    mode : str
        What settings the report was made with, e.g. 'default settings'.

    Returns
    -------
    str
        The line, with the UTC time to the minute and the short commit hash of the
        checkout ('unknown' without git).
    """
    try:
        commit = subprocess.run(
            ["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"], capture_output=True,
            text=True, timeout=10, check=False,
        ).stdout.strip() or "unknown"
    except OSError:
        commit = "unknown"
    stamp = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    return f"Generated {stamp} from smehs-sym commit {commit}, {mode}."


def _findings(sections: list[Section], order: tuple[str, ...]
              ) -> list[tuple[Finding, Section]]:
    found = [(b, sec) for sec in sections for b in sec.blocks if isinstance(b, Finding)]
    return sorted(found, key=lambda fs: order.index(fs[0].topic) if fs[0].topic in order
                  else len(order))


def _summary(sections: list[Section], order: tuple[str, ...], md: list[str],
             body: list[str]) -> None:
    found = _findings(sections, order)
    number = {id(sec): k for k, sec in enumerate(sections, start=1)}
    md += [f'<a id="{SUMMARY_ANCHOR}"></a>', "", "## Key findings", ""]
    body.append(f'<section id="{SUMMARY_ANCHOR}" class="summary"><h2>Key findings</h2><ul>')
    if not found:
        md += ["No study of this report gave a key finding.", ""]
        body.append("<li>No study of this report gave a key finding.</li>")
    for f, sec in found:
        where = f"section {number[id(sec)]}"
        fig_md = f", [figure](#fig-{f.figure})" if f.figure else ""
        fig_html = f', <a href="#fig-{f.figure}">figure</a>' if f.figure else ""
        md.append(f"- {_md_escape(f.text)} ([{where}](#{sec.anchor}){fig_md})")
        body.append(f'<li>{html.escape(f.text)} (<a href="#{sec.anchor}">{where}</a>'
                    f"{fig_html})</li>")
    md.append("")
    body.append("</ul></section>")


def write_report(sections: list[Section], head: list[str], folder: Path,
                 order: tuple[str, ...] = ()) -> None:
    """Write index.md, index.html, figures/ and tables/ into ``folder`` (must exist).

    The page opens with the title, ``head``, the key findings (every :class:`Finding`
    of the sections, sorted by ``order`` of their topics, each linked to its section)
    and the contents; then the sections.

    Parameters
    ----------
    sections : list of Section
        The sections, in the order written.
    head : list of str
        The lines under the title (what the report was made from).
    folder : Path
        The (staging) folder to write into.
    order : tuple of str
        Topics of the findings in the order the summary lists them (others last).
    """
    (folder / "figures").mkdir()
    (folder / "tables").mkdir()
    (folder / REPORT_MARKER).write_text(
        "written by smehs-sym analysis/report.py; the next report replaces this folder\n",
        encoding="utf-8")
    md: list[str] = ["# smehs-sym analysis report", ""]
    body: list[str] = []
    md += [*head, ""]
    body.append("<h1>smehs-sym analysis report</h1>")
    body += [f'<p class="head">{html.escape(h)}</p>' for h in head]
    _summary(sections, order, md, body)
    md += ["## Contents", ""]
    md += [f"{k}. [{s.title}](#{s.anchor})" for k, s in enumerate(sections, start=1)]
    md.append("")
    body.append("<h2>Contents</h2><ol>")
    body += [f'<li><a href="#{s.anchor}">{html.escape(s.title)}</a></li>' for s in sections]
    body.append("</ol>")
    for sec in sections:
        md += [f'<a id="{sec.anchor}"></a>', "", f"## {sec.title}", ""]
        body.append(f'<h2 id="{sec.anchor}">{html.escape(sec.title)}</h2>')
        for block in sec.blocks:
            _write_block(block, folder, md, body)
    (folder / "index.md").write_text("\n".join(md) + "\n", encoding="utf-8")
    page = (
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
        "<title>smehs-sym analysis report</title><style>"
        "body{font-family:sans-serif;max-width:72em;margin:2em auto;padding:0 1em;"
        "line-height:1.4}h1{margin:.2em 0}p.head{margin:.2em 0;font-size:90%;color:#444}"
        ".summary{border:1px solid #9ab;background:#f4f8fb;padding:.1em 1em;margin:.6em 0}"
        ".summary h2{margin:.4em 0}.summary ul{margin:.3em 0;padding-left:1.2em}"
        ".summary li{margin:.25em 0;font-size:95%}"
        "p.caption{font-size:90%;margin:1em 0 .2em}"
        ".table-scroll{max-width:100%;overflow-x:auto;margin:0 0 1em}"
        "table{border-collapse:collapse;font-size:90%}td.long{min-width:20em}"
        "td,th{border:1px solid #bbb;padding:2px 6px;text-align:left}"
        "table.wide{font-size:80%}table.wide th{min-width:5em}"
        "th{background:#eee}pre{background:#f6f6f6;padding:.5em;overflow-x:auto}"
        "figure{margin:1em 0}img{max-width:100%}figcaption{font-size:90%;color:#333}"
        ".unavailable{border-left:4px solid #c60;padding:.3em .8em;background:#fff4e6}"
        "</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n"
    )
    (folder / "index.html").write_text(page, encoding="utf-8")


def _write_block(block: Block, folder: Path, md: list[str], body: list[str]) -> None:
    if isinstance(block, Text):
        md += [block.text, ""]
        body.append(f"<p>{html.escape(block.text)}</p>")
    elif isinstance(block, Preformatted):
        md += ["```", block.text, "```", ""]
        body.append(f"<pre>{html.escape(block.text)}</pre>")
    elif isinstance(block, Table):
        csv_path = folder / "tables" / f"{block.name}.csv"
        if csv_path.exists():
            raise ValueError(f"two tables of the report are named {block.name!r}")
        csv_path.write_text(block.format("csv"), encoding="utf-8")
        wide = len(block.columns) > WIDE_TABLE
        shown = _rounded(block) if wide else block
        md += [f"**{_md_escape(block.caption)}** ([CSV](tables/{block.name}.csv))", "",
               shown.markdown_grid(), ""]
        rows = "".join("<tr>" + "".join(_td(c) for c in row) + "</tr>"
                       for row in shown.text_rows())
        heads = "".join(f"<th>{html.escape(h)}</th>" for h in block.header)
        cls = ' class="wide"' if wide else ""
        digits = (f"; shown to {WIDE_DIGITS} significant digits, the CSV has them all"
                  if wide else "")
        # The caption sits above the scrolling box (it wraps at the page's width, not
        # the table's) and the box scrolls sideways when the table is wider than the page.
        body.append(
            f'<p class="caption">{html.escape(block.caption)} '
            f'(<a href="tables/{block.name}.csv">CSV</a>{digits})</p>'
            f'<div class="table-scroll"><table id="table-{block.name}"{cls}>'
            f"<thead><tr>{heads}</tr></thead><tbody>{rows}</tbody></table></div>"
        )
    elif isinstance(block, FigureBlock):
        png = _png_bytes(block.figure)
        stem = folder / "figures" / block.name
        if stem.with_suffix(".png").exists():
            raise ValueError(f"two figures of the report are named {block.name!r}")
        stem.with_suffix(".png").write_bytes(png)
        stem.with_suffix(".svg").write_bytes(_svg_bytes(block.figure))
        md += [f"![{_md_escape(block.caption)}](figures/{block.name}.png)", "",
               f"*{_md_escape(block.caption)}* ([SVG](figures/{block.name}.svg))", ""]
        uri = "data:image/png;base64," + base64.b64encode(png).decode("ascii")
        body.append(
            f'<figure id="fig-{block.name}"><img src="{uri}" alt="{html.escape(block.caption)}">'
            f"<figcaption>{html.escape(block.caption)} "
            f'(<a href="figures/{block.name}.svg">SVG</a>)</figcaption></figure>'
        )
    elif isinstance(block, Finding):
        pass  # listed in the summary at the top (see _summary)
    elif isinstance(block, Unavailable):
        md += [f"> **Not available: {_md_escape(block.what)}.** {_md_escape(block.reason)}", ""]
        body.append(
            f'<p class="unavailable"><strong>Not available: {html.escape(block.what)}.'
            f"</strong> {html.escape(block.reason)}</p>"
        )
    else:  # pragma: no cover - a programming error
        raise TypeError(f"unknown report block {block!r}")


LONG_CELL = 30
"""Cells of more characters than this (words, not numbers) get a minimum width, so that
a table squeezed into the page does not fold them into a tall narrow column."""


def _td(cell: str) -> str:
    cls = ' class="long"' if len(cell) > LONG_CELL else ""
    return f"<td{cls}>{html.escape(cell)}</td>"


def _rounded(table: Table) -> Table:
    """The table with its floats rounded to :data:`WIDE_DIGITS` significant digits."""
    def cell(v: object) -> object:
        if isinstance(v, float) and math.isfinite(v) and v != 0.0:
            return float(f"{v:.{WIDE_DIGITS}g}")
        return v
    return Table(table.name, table.title, table.columns,
                 tuple(tuple(cell(c) for c in row) for row in table.rows), table.notes)


REPORT_MARKER = ".smehs-sym-report"
"""File in every report folder: only such a folder (or an empty one) is replaced."""


