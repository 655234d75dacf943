"""Command-line contracts of every script (issue 17, item 5).

Every ``smehs-sym`` subcommand (and so every ``analysis/*.py`` and
``codegen/generate.py`` wrapper): negative numbers in scientific notation are values,
output paths are checked before anything is computed with a message naming the option,
and random argument lists end with exit status 0 or 2, never a traceback.

Parsing is stopped right after ``parse_args`` (``_Parsed``), so that an argument list
that happens to be valid does not start a computation.
"""

from __future__ import annotations

import ast
import random
import subprocess
import sys
import time
from pathlib import Path

import pytest

from smehs_sym.cli import SUBCOMMANDS, run
from smehs_sym.cli.common import OneLineParser

ROOT = Path(__file__).resolve().parents[1]
BASE = {"codegen": ["--out", "/tmp/smehs_cli_contracts"], "identify": ["--fit", "bulk_modulus"]}
"""Arguments a subcommand requires (its output folder: checked, not created)."""
DOC_GENERATORS = ("design_response.py", "identify_coverage.py", "lean_step.py",
                  "sensor_lag.py", "tuning_comparison.py")
"""analysis/ scripts that regenerate a block of the docs rather than wrap a subcommand
(their bad-input contract is tested below)."""
SCRIPTS = sorted(p for p in (ROOT / "analysis").glob("*.py")
                 if p.name not in DOC_GENERATORS) + [ROOT / "codegen" / "generate.py"]


class _Parsed(BaseException):  # noqa: N818 - a signal, not an error
    """Raised instead of computing once the arguments parsed (BaseException: run_cli
    does not catch it)."""

    def __init__(self, namespace, parser) -> None:
        super().__init__()
        self.namespace, self.parser = namespace, parser


@pytest.fixture
def stop_after_parsing(monkeypatch):
    original = OneLineParser.parse_args

    def parse_args(self, args=None, namespace=None):
        parsed = original(self, args, namespace)
        raise _Parsed(parsed, self)

    monkeypatch.setattr(OneLineParser, "parse_args", parse_args)


def _parse(name: str, argv: list[str]):
    """The namespace and parser of ``smehs-sym name argv`` (no computation)."""
    try:
        status = run(name, [*BASE.get(name, []), *argv])
    except _Parsed as parsed:
        return parsed.namespace, parsed.parser
    raise AssertionError(f"{name} {argv}: did not parse (exit {status})")


def _options(name: str) -> dict[str, object]:
    """Option string -> argparse action of subcommand ``name``."""
    return _parse(name, [])[1]._option_string_actions


def test_every_script_is_a_wrapper_of_a_subcommand() -> None:
    for script in SCRIPTS:
        calls = [node for node in ast.walk(ast.parse(script.read_text()))
                 if isinstance(node, ast.Call) and getattr(node.func, "id", "") == "run"]
        assert len(calls) == 1, script
        assert calls[0].args[0].value in SUBCOMMANDS, script


@pytest.mark.parametrize("name", list(SUBCOMMANDS))
def test_every_subcommand_takes_negative_scientific_numbers(name, stop_after_parsing):
    options = _options(name)
    assert "--allow-unusual" in options
    numeric = [o for o, a in options.items() if o.startswith("--")
               and a.type in (float, int) and a.choices is None]
    for option in numeric:
        text = "-5e3" if options[option].type is float else "-5"
        args, _ = _parse(name, [option, text])
        value = getattr(args, options[option].dest)
        assert (value[0] if isinstance(value, list) else value) == float(text), option
        args, _ = _parse(name, [f"{option}={text}"])


@pytest.mark.parametrize("name", list(SUBCOMMANDS))
def test_every_output_path_is_checked_before_computing(name, stop_after_parsing,
                                                       capsys) -> None:
    options = _options(name)
    for option in ("--plot", "--out"):
        if option not in options:
            continue
        base = BASE.get(name, [])
        required = [] if option in base else base
        started = time.perf_counter()
        assert run(name, [*required, option, "/proc/nope/x"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and option in err and "/proc" in err
        assert time.perf_counter() - started < 2.0


def test_the_issue_examples_exit_2_with_a_message_the_user_can_act_on(capsys) -> None:
    assert run("summary", ["--load", "-50e3"]) == 2  # parsed; the physics refuses it
    assert "pulls the rod out" in capsys.readouterr().err
    assert run("experiments", ["--ts", "1.5e-3"]) == 2
    err = capsys.readouterr().err
    assert "--ts = 0.0015 s" in err and "--ts 0.00125" in err and "--ts 0.0016" in err
    for velocity in ("1.0", "-1.0"):
        assert run("summary", [f"--velocity={velocity}"]) == 2
        err = capsys.readouterr().err
        assert "is beyond the capacity of meter-in valve 1" in err, err


def test_an_unknown_key_lists_close_matches_only(tmp_path, capsys) -> None:
    path = tmp_path / "rig.toml"
    path.write_text("[rig]\nbulk_modulos = 7e8\n")
    assert run("summary", ["--params", str(path)]) == 2
    err = capsys.readouterr().err
    assert "did you mean 'bulk_modulus'" in err and len(err) < 300
    path.write_text("[rig]\nzzz = 1\n")
    assert run("summary", ["--params", str(path)]) == 2
    err = capsys.readouterr().err
    assert "zzz" in err and "piston_diameter" not in err and len(err) < 300


def test_a_script_runs_the_same_from_the_shell() -> None:
    done = subprocess.run([sys.executable, str(ROOT / "analysis" / "model_summary.py"),
                           "--load", "-50e3"], capture_output=True, text=True, timeout=60,
                          cwd=ROOT)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "pulls the rod out" in done.stderr


def _random_argv(rng: random.Random, options: list[str]) -> list[str]:
    values = ["-50e3", "-1e6", "1e-3", "0", "-0", "nan", "inf", "-inf", "1e309", "abc",
              "", "-", "--", "=", "/proc/nope", "/tmp", "1,2", "bstdndo", "x=1", "\x00",
              "-.5", "5.", "1e", "--=", "-x", "9" * 30]
    argv = []
    for _ in range(rng.randint(0, 5)):
        pick = rng.random()
        if pick < 0.5 and options:
            option = rng.choice(options)
            argv += [f"{option}={rng.choice(values)}"] if rng.random() < 0.3 else [option]
        elif pick < 0.6:
            argv.append("--" + "".join(rng.choice("abcxyz-") for _ in range(4)))
        else:
            argv.append(rng.choice(values))
    return [a for a in argv if a not in ("-h", "--help")]


def test_fuzz_of_the_argument_parsers(stop_after_parsing, capsys) -> None:
    rng = random.Random(17)
    started = time.perf_counter()
    tried = 0
    for name in SUBCOMMANDS:
        options = [o for o in _options(name) if o.startswith("--") and o != "--help"]
        for _ in range(60):
            argv = [*BASE.get(name, []), *_random_argv(rng, options)]
            try:
                status = run(name, argv)
            except _Parsed:
                status = 0
            except SystemExit as exc:  # argparse's own exit (--version, --help)
                status = exc.code
            assert status in (0, 2), (name, argv, capsys.readouterr().err)
            err = capsys.readouterr().err
            assert "Traceback" not in err and err.count("\n") <= 1, (name, argv, err)
            tried += 1
        assert time.perf_counter() - started < 20.0, f"fuzz too slow after {tried} runs"


def test_the_docs_generator_refuses_a_missing_file_in_one_line() -> None:
    done = subprocess.run([sys.executable, str(ROOT / "analysis" / "design_response.py"),
                           "--write", "/nonexistent/controllers.md"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "--write" in done.stderr
