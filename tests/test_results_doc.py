"""The dated results table of `smehs-sym bench --write`: its block, the replacement
between the markers, and the refusal of a file without them before anything runs."""

from __future__ import annotations

from smehs_sym.benchmarks import results_doc as rd
from smehs_sym.benchmarks.harness import Figure, Settings
from smehs_sym.cli import run
from smehs_sym.generated_block import replace_block

MACHINE = {"date_utc": "2026-12-21 17:00 UTC", "cpu": "Test CPU", "nproc": 2,
           "memory_gib": 8.0, "platform": "Linux", "python": "3.11", "numpy": "2",
           "scipy": "1", "casadi": "3.8", "control": "0.10"}


def _block() -> str:
    figures = [Figure("a.x", "a | figure", "x real time", value=120.0, target=">= 500x",
                      met=False),
               Figure("b.y", "b", "s", value=2e-3, baseline=1.0, ratio=500.0,
                      target=">= 50x faster", met=True),
               Figure("c.z", "c", "s", note="not available: no valgrind")]
    return rd.results_markdown(figures, MACHINE, Settings.full(), "abc1234", 600.0,
                               "1.0 / 1.0 / 1.0", "2.0 / 1.5 / 1.0", "smehs-sym bench")


def test_block_has_machine_commit_and_every_figure_with_its_verdict():
    text = _block()
    assert text.startswith(rd.BEGIN) and text.rstrip().endswith(rd.END)
    for want in ("2026-12-21 17:00 UTC", "Test CPU, 2 logical CPUs", "abc1234",
                 "10.0 min", "shared", "NOT met", "| met |", "not available: no valgrind",
                 "a \\| figure"):
        assert want in text, want
    assert text.count("\n| `") == 3


def test_write_replaces_only_the_block(tmp_path):
    doc = tmp_path / "b.md"
    doc.write_text(f"head\n{rd.BEGIN}\nold\n{rd.END}\ntail\n", encoding="utf-8")
    replace_block(doc, rd.BEGIN, rd.END, _block())
    text = doc.read_text(encoding="utf-8")
    assert text.startswith("head\n") and text.endswith(f"{rd.END}\ntail\n")
    assert "old" not in text and text.count(rd.BEGIN) == 1


def test_cli_refuses_a_file_without_markers_before_running(tmp_path, capsys):
    doc = tmp_path / "plain.md"
    doc.write_text("no markers\n", encoding="utf-8")
    assert run("bench", ["--quick", "--write", str(doc)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no '<!-- BEGIN" in err[0]
    assert doc.read_text(encoding="utf-8") == "no markers\n"
