"""The README stays a five-minute read and names only commands and docs that exist."""

from __future__ import annotations

import re
from pathlib import Path

from smehs_sym.cli import SUBCOMMANDS

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


def test_readme_is_at_most_10_kb() -> None:
    assert README.stat().st_size <= 10_000


def test_every_command_and_document_the_readme_names_exists() -> None:
    text = README.read_text(encoding="utf-8")
    for sub in re.findall(r"smehs-sym ([a-z]+)", text):
        if sub != "sym":
            assert sub in SUBCOMMANDS, sub
    for target in re.findall(r"\]\(([^)#]+)\)", text):
        assert (ROOT / target).exists(), target
    for name in ("make report", "make test", "--params rig.toml", "docs/deviations.md"):
        assert name in text


def test_the_readme_python_example_runs_on_the_readme_rig_file(tmp_path, monkeypatch) -> None:
    # The newcomer's first lines of Python: the README's rig file and its example, as
    # printed there, run in a folder of their own (0.1 s once the package is imported).
    import contextlib
    import io

    text = README.read_text(encoding="utf-8")
    (toml,) = re.findall(r"```toml\n(.*?)```", text, re.S)
    (code,) = re.findall(r"```python\n(.*?)```", text, re.S)
    (tmp_path / "rig.toml").write_text(toml, encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    with contextlib.redirect_stdout(io.StringIO()) as out:
        exec(compile(code, "README.md", "exec"), {})
    printed = out.getvalue()
    assert "Mode(pole=" in printed and "damping_ratio=" in printed
    assert "Eigenvalue (pole)" in printed  # control.damp's own table
