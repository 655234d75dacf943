"""The shared CLI prologue: :meth:`OneLineParser.command` and
:func:`smehs_sym.cli.output.parse_rig_command`."""

from __future__ import annotations

import pytest

from smehs_sym.cli.common import ArgumentsError, OneLineParser
from smehs_sym.cli.output import parse_rig_command
from smehs_sym.plant.params import RigParameters


def test_command_parser_is_named_and_described_by_the_module_doc() -> None:
    parser = OneLineParser.command("demo", "First line.\n\nMore text.")
    assert parser.prog == "smehs-sym demo"
    assert parser.description == "First line."


def test_parse_rig_command_adds_the_common_options_last_and_loads_the_rig() -> None:
    parser = OneLineParser.command("demo", "Demo.")
    parser.add_argument("--own", type=float, default=1.0)
    args, rig = parse_rig_command(parser, ["--own", "2"], 1)
    assert args.own == 2.0 and args.format == "text" and args.out is None
    assert isinstance(rig, RigParameters)
    options = [a.option_strings[0] for a in parser._actions if a.option_strings]
    assert options[-4:] == ["--format", "--out", "--params", "--allow-unusual"]


def test_parse_rig_command_refuses_the_output_choice_before_reading_the_rig(
        tmp_path) -> None:
    parser = OneLineParser.command("demo", "Demo.")
    missing = str(tmp_path / "missing.toml")
    with pytest.raises(ValueError, match="--format csv"):
        parse_rig_command(parser, ["--format", "csv", "--params", missing], 2)
    with pytest.raises(ArgumentsError, match="smehs-sym demo"):
        parse_rig_command(OneLineParser.command("demo", "Demo."), ["--bogus"], 1)
