"""Tests of the report (smehs_sym/presentation/build.py, document.py; CLI smehs_sym/cli/report.py):
the whole report, built into a temporary folder (fast)."""

from __future__ import annotations

import base64
import csv
import html
import re
import struct
import subprocess
import sys
from pathlib import Path

import pytest

from smehs_sym.cli import report as report_cli
from smehs_sym.cli.common import run_cli
from smehs_sym.paper.constants import PAPER_POINT
from smehs_sym.plant.params import PAPER_RIG
from smehs_sym.presentation import build, document, findings

pytestmark = pytest.mark.slow  # builds a whole report

ANALYSIS = Path(__file__).resolve().parent.parent / "analysis"

EXPECTED_SECTIONS = (
    "The paper's results and ours",
    "Damping and natural frequency of the hydraulic mode",
    "Bode diagrams and loop margins",
    "Root loci",
    "The paper's experiments, simulated",
    "Both directions of motion",
    "The energy cost of active damping",
    "Code generation",
    "Appendix: model, parameters and operating point",
)
EXPECTED_FIGURES = ("bode_valve_to_position", "bode_compliance", "bode_loop",
                    "bode_closed_loop_compliance", "locus_ka",
                    "locus_position", "locus_load", "locus_gains", "experiment_tracking",
                    "experiment_damping", "experiment_damping_controllers",
                    "directions_cycle", "energy_pareto")
EXPECTED_TABLES = ("parameters", "operating_point", "damping_vs_ka", "damping_vs_stroke",
                   "damping_vs_ka_retract", "retract_forms",
                   "compliance_resonance", "margins", "locus_ka", "locus_position",
                   "locus_load", "locus_gains", "paper_comparison", "controllers",
                   "directions", "energy_pareto", "energy_balance", "energy_supplies")


def _png_size(data: bytes) -> tuple[int, int]:
    """Width and height of a PNG; raises AssertionError if it is not a valid PNG."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG signature"
    length, kind = struct.unpack(">I4s", data[8:16])
    assert kind == b"IHDR" and length == 13
    width, height = struct.unpack(">II", data[16:24])
    assert data.endswith(b"IEND\xaeB`\x82"), "PNG is truncated"
    return width, height


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("rep") / "report"
    assert report_cli.main(["--out", str(out), "--fast"]) == 0
    return out


def test_the_operating_point_is_printed_as_the_report_starts(monkeypatch) -> None:
    op = PAPER_POINT.solve(PAPER_RIG)
    lines: list[str] = []
    monkeypatch.setattr(build, "PARTS", ())  # only the model section
    build.build_sections(build.ReportSettings(PAPER_RIG, "test", True), lines.append)
    line = next(x for x in lines if x.startswith("operating point:"))
    assert f"p1 = {op.p1 / 1e6:.6g} MPa" in line and "f_L = 50 kN" in line


def test_every_section_is_in_both_documents(built) -> None:
    md = (built / "index.md").read_text(encoding="utf-8")
    page = (built / "index.html").read_text(encoding="utf-8")
    for title in EXPECTED_SECTIONS:
        assert f"## {title}" in md
        assert f">{html.escape(title)}</h2>" in page
    # parameters with sources and the operating point
    assert "paper Table 1 (63 mm)" in md and "17.72" in md
    assert page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")


def test_the_report_opens_with_its_findings_then_the_paper_comparison(built) -> None:
    md = (built / "index.md").read_text(encoding="utf-8").splitlines()
    page = (built / "index.html").read_text(encoding="utf-8")
    # the summary comes before the contents, within the first lines of the Markdown
    start = md.index("## Key findings")
    assert start < 10 and start < md.index("## Contents")
    items = [x for x in md[start:md.index("## Contents")] if x.startswith("- ")]
    # one sentence per topic, in TOPICS order, each linked to its section
    topics = ["damping", "load drop", "tracking", "energy", "Monte-Carlo"]
    assert list(findings.TOPICS) == topics and len(items) == len(topics)
    for item, word in zip(items, ("omega_h", "Load drop", "Tracking", "Energy cost",
                                  "Monte-Carlo")):
        assert word in item and "](#" in item and item.rstrip().endswith(")")
        assert ("[fast mode]" in item) == (word != "omega_h")  # damping: not changed
    # the sections in the order of EXPECTED_SECTIONS: comparison first, parameters last
    heads = re.findall(r'<h2 id="([^"]+)">', page)
    assert heads[0] == "paper-comparison" and heads[-1] == "model"
    assert page.index('id="table-paper_comparison"') < page.index('<h2 id="damping">')
    assert page.index('id="table-parameters"') > page.index('<h2 id="codegen">')
    # with --fast every section that it changes says so, with the computed Bode figure
    assert re.search(r"peak compliance differs by up to [0-9.]+ % from the default", page)
    assert page.count("Fast mode (--fast):") == len(build.FAST_NOTES)


def test_the_whole_report_reads_well_in_chromium(built, tmp_path) -> None:
    from browser import check_page, chromium_driver

    driver = chromium_driver()
    try:
        check = check_page(driver, built / "index.html", tmp_path / "top.png")
    finally:
        driver.quit()
    assert check.problems() == []
    assert len(check.images) == len(list((built / "figures").glob("*.png")))


def test_figures_are_written_and_embedded_as_valid_pngs(built) -> None:
    page = (built / "index.html").read_text(encoding="utf-8")
    pngs = sorted((built / "figures").glob("*.png"))
    assert {p.stem for p in pngs} >= set(EXPECTED_FIGURES)
    for p in pngs:
        assert p.with_suffix(".svg").read_text(encoding="utf-8").lstrip().startswith("<?xml")
        w, h = _png_size(p.read_bytes())
        assert 300 <= w <= 3000 and 200 <= h <= 3000, (p.name, w, h)
    srcs = re.findall(r'<img src="([^"]*)"', page)
    assert len(srcs) == len(pngs)
    for src in srcs:
        assert src.startswith("data:image/png;base64,"), "HTML must be self-contained"
        w, h = _png_size(base64.b64decode(src.split(",", 1)[1]))
        assert 300 <= w <= 3000 and 200 <= h <= 3000
    # nothing else is loaded from outside the page
    assert not re.search(r'<(script|link)\b', page)


def test_every_table_is_a_csv_next_to_the_report(built) -> None:
    md = (built / "index.md").read_text(encoding="utf-8")
    csvs = {p.stem: p for p in (built / "tables").glob("*.csv")}
    assert set(EXPECTED_TABLES) <= set(csvs)
    for name, path in csvs.items():
        rows = list(csv.reader(path.read_text(encoding="utf-8").splitlines()))
        assert len(rows) >= 2 and all(len(r) == len(rows[0]) for r in rows)
        assert f"tables/{name}.csv" in md


def test_missing_parts_are_said_to_be_missing_not_faked(tmp_path) -> None:
    # A part that cannot be computed is written as "Not available" with its reason, in
    # both documents, and nothing else stands in for it.
    sections = [document.Section("Root loci", "loci", [
        document.Text("Before."),
        document.Unavailable("closed-loop poles as the gains vary", "no stable loop found"),
    ])]
    document.write_report(sections, ["Parameters: test."], tmp_path)
    md = (tmp_path / "index.md").read_text(encoding="utf-8")
    page = (tmp_path / "index.html").read_text(encoding="utf-8")
    assert ("> **Not available: closed-loop poles as the gains vary.** no stable loop "
            "found") in md
    assert ("<strong>Not available: closed-loop poles as the gains vary.</strong> no "
            "stable loop found") in page
    assert list((tmp_path / "figures").iterdir()) == []


def test_a_folder_that_is_not_a_report_is_never_replaced(tmp_path, capsys) -> None:
    mine = tmp_path / "thesis"
    mine.mkdir()
    (mine / "thesis.txt").write_text("three years of work")
    assert run_cli(report_cli.main, ["--out", str(mine), "--fast"]) == 2
    err = capsys.readouterr().err
    assert "already holds files that are not a smehs-sym report ('thesis.txt')" in err
    assert [p.name for p in mine.iterdir()] == ["thesis.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis"]


def test_a_report_folder_is_marked_so_it_can_be_replaced(built) -> None:
    assert (built / document.REPORT_MARKER).is_file()


def test_no_temporary_folder_is_left_behind(built) -> None:
    assert [p.name for p in built.parent.iterdir()] == ["report"]


def test_a_failure_leaves_the_previous_report_untouched(built, monkeypatch, capsys) -> None:
    before = {p: p.read_bytes() for p in built.rglob("*") if p.is_file()}

    def broken(settings, op, progress):
        raise ValueError("simulated failure in a part of the report")

    monkeypatch.setattr(build, "PARTS", (("Broken", "broken", "broken", broken),))
    assert run_cli(report_cli.main, ["--out", str(built), "--fast"]) == 2
    assert "simulated failure" in capsys.readouterr().err
    after = {p: p.read_bytes() for p in built.rglob("*") if p.is_file()}
    assert after == before
    assert [p.name for p in built.parent.iterdir()] == ["report"]


def test_unwritable_output_folder_is_one_clear_error(tmp_path, capsys) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    assert run_cli(report_cli.main, ["--out", str(blocker / "report"), "--fast"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0] and "is not a folder" in err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]
    assert run_cli(report_cli.main, ["--out", str(blocker), "--fast"]) == 2
    assert "is not a folder" in capsys.readouterr().err


def test_bad_parameter_file_and_unknown_option_exit_non_zero(tmp_path) -> None:
    bad = tmp_path / "rig.toml"
    bad.write_text("[rig]\nmoving_mass = 'heavy'\n")
    out = tmp_path / "report"
    cmd = [sys.executable, str(ANALYSIS / "report.py"), "--out", str(out), "--fast"]
    proc = subprocess.run([*cmd, "--params", str(bad)], capture_output=True, text=True,
                          timeout=120, check=False)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [proc.stderr.strip()]  # one line
    assert "moving_mass" in proc.stderr and "kg" in proc.stderr
    proc = subprocess.run([*cmd, "--colour"], capture_output=True, text=True, timeout=120,
                          check=False)
    assert proc.returncode == 2 and "unrecognized arguments: --colour" in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rig.toml"]
