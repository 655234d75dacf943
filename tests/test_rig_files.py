"""A rig file is a [rig] table: one loader (RigParameters.from_toml via load_toml) and
one error path for every command and every option that takes a rig file; a file without
the table, with the table misspelt, with keys outside it or unknown fields is refused in
one line naming the file, what is missing or unknown and the likely mistake (exit 2,
nothing written)."""

from __future__ import annotations

import pytest

from smehs_sym.cli import run
from smehs_sym.plant.params import PAPER_RIG, RigParameters

BAD_FILES = {
    "top_level.toml": ("bulk_modulus = 1.2e9\nmoving_mass = 250.0\n",
                       ("no [rig] table", "bulk_modulus", "missing [rig] header")),
    "empty.toml": ("# my rig\n", ("no [rig] table", "empty")),
    "misspelt.toml": ("[Rig]\nbulk_modulus = 1.2e9\n", ("[Rig]", "did you mean [rig]")),
    "plural.toml": ("[rigs]\nbulk_modulus = 1.2e9\n", ("[rigs]", "did you mean [rig]")),
    "other.toml": ("[tool.poetry]\nname = 'x'\n", ("no [rig] table", "'tool'")),
    "above.toml": ("moving_mass = 250.0\n[rig]\nbulk_modulus = 1.2e9\n",
                   ("'moving_mass'", "above the [rig] line")),
    "extra_table.toml": ("[rig]\nbulk_modulus = 1.2e9\n[controller]\nk1 = 5\n",
                         ("outside [rig]", "'controller'")),
    "unknown.toml": ("[rig]\nbulk_modulos = 1.2e9\n",
                     ("bulk_modulos", "did you mean 'bulk_modulus'")),
    "value.toml": ("rig = 5\n", ("'rig' = 5", "not a table")),
}


@pytest.mark.parametrize("name", sorted(BAD_FILES))
def test_the_loader_names_what_is_missing_or_unknown(name, tmp_path):
    text, needles = BAD_FILES[name]
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ValueError) as err:
        RigParameters.load_toml(path)
    message = str(err.value)
    assert message.startswith(f"{path}: ") and "\n" not in message
    for needle in needles:
        assert needle in message, message


def test_a_rig_table_still_loads_and_an_empty_one_is_the_base():
    assert RigParameters.from_toml("[rig]\n") == PAPER_RIG
    rig = RigParameters.from_toml("# units SI\n[rig]\nmoving_mass = 250.0  # kg\n")
    assert rig == PAPER_RIG.replace(moving_mass=250.0)
    assert RigParameters.from_toml(rig.to_toml()) == rig


RIG_FILE_OPTIONS = [
    ("summary", ["--params", "RIG"]),
    ("damping", ["--params", "RIG"]),
    ("bode", ["--params", "RIG"]),
    ("locus", ["--params", "RIG"]),
    ("experiments", ["--params", "RIG"]),
    ("experiments", ["--plant-params", "RIG"]),
    ("directions", ["--params", "RIG"]),
    ("energy", ["--params", "RIG"]),
    ("montecarlo", ["--params", "RIG", "--runs", "1"]),
    ("identify", ["--params", "RIG", "--fit", "bulk_modulus", "--log", "x.csv"]),
    ("identify", ["--fit", "bulk_modulus", "--suggest", "OUT/s.csv", "--simulate-on", "RIG"]),
    ("report", ["--params", "RIG", "--out", "OUT/report"]),
    ("codegen", ["--params", "RIG", "--out", "OUT/gen", "--no-report"]),
]


@pytest.mark.parametrize("name, argv", RIG_FILE_OPTIONS,
                         ids=[f"{n}:{a[0] if a[0] != '--fit' else a[-2]}"
                              for n, a in RIG_FILE_OPTIONS])
def test_every_rig_file_option_refuses_a_file_without_rig_table(name, argv, tmp_path,
                                                                capsys):
    rig = tmp_path / "rig.toml"
    rig.write_text("bulk_modulus = 1.2e9\n", encoding="utf-8")
    out = tmp_path / "out"
    out.mkdir()
    argv = [str(rig) if a == "RIG" else a.replace("OUT", str(out)) for a in argv]
    assert run(name, argv) == 2
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1, captured.err
    assert captured.err.startswith(f"error: {rig}: no [rig] table")
    assert list(out.iterdir()) == []
