"""Every public name of the package has a numpydoc docstring, checked the way
python-control checks its own (``control/tests/docstrings_test.py``: walk the package,
and for each public function and class require a summary line and every argument named
in the ``Parameters`` section).

A small checker of our own rather than ``numpydoc.validate``: numpydoc needs Sphinx and
a dozen packages more in the test environment, and its full rule set (imperative mood,
full stops, section order, ...) is style, not the contract we test. What is checked:

* a docstring whose first line is a summary;
* functions and methods: every parameter (but ``self``/``cls``) named in a
  ``Parameters`` section (``a, b : type`` lines count for both; ``*args``/``**kwargs``
  too), and a ``Returns`` (or ``Yields``) section when the annotated return is not None;
* classes: every dataclass field named in an ``Attributes`` or ``Parameters`` section;
  public methods as functions; properties a summary line.

"Public" is what a user reaches: modules of ``smehs_sym`` (not ``__main__``), names not
starting with ``_``, defined in that module.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil
import re

import smehs_sym

SECTION = re.compile(r"^\s*([A-Z][A-Za-z ]+)\n\s*-{3,}\s*$", re.MULTILINE)


def _modules():
    for info in pkgutil.walk_packages(smehs_sym.__path__, "smehs_sym."):
        if info.name.endswith("__main__"):
            continue
        yield importlib.import_module(info.name)


def _sections(doc: str) -> dict[str, str]:
    """Section title -> body of a numpydoc docstring."""
    doc = inspect.cleandoc(doc)
    lines = doc.splitlines()
    out: dict[str, list[str]] = {}
    current = None
    for i, line in enumerate(lines):
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if line.strip() and re.fullmatch(r"\s*-{3,}\s*", nxt) and len(
                nxt.strip()) >= len(line.strip()) - 1:
            current = line.strip()
            out[current] = []
            continue
        if current is not None and not re.fullmatch(r"\s*-{3,}\s*", line):
            out[current].append(line)
    return {k: "\n".join(v) for k, v in out.items()}


def _documented_names(body: str) -> set[str]:
    """Names of the entries of a Parameters/Attributes section."""
    lines = [ln for ln in body.splitlines() if ln.strip()]
    if not lines:
        return set()
    indent = min(len(ln) - len(ln.lstrip()) for ln in lines)
    names: set[str] = set()
    for ln in lines:
        if len(ln) - len(ln.lstrip()) != indent:
            continue
        head = ln.strip().split(" : ")[0].split(":")[0] if " : " in ln else ln.strip()
        for name in head.split(","):
            name = name.strip().strip("`")
            if name:
                names.add(name.lstrip("*"))
    return names


def _summary_problem(obj) -> str | None:
    doc = inspect.getdoc(obj)
    if not doc or not doc.strip():
        return "no docstring"
    if not doc.strip().splitlines()[0].strip():
        return "no summary line"
    return None


def _function_problems(func, name: str) -> list[str]:
    problem = _summary_problem(func)
    if problem:
        return [f"{name}: {problem}"]
    doc = inspect.getdoc(func)
    sections = _sections(doc)
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):
        return []
    params = [p for p in sig.parameters.values() if p.name not in ("self", "cls")]
    problems = []
    if params:
        documented = _documented_names(sections.get("Parameters", ""))
        for p in params:
            if p.name not in documented:
                problems.append(f"{name}: parameter {p.name!r} not in 'Parameters'")
    ret = sig.return_annotation
    returns_something = ret is not inspect.Signature.empty and ret not in (None, "None")
    if returns_something and not ({"Returns", "Yields"} & set(sections)):
        problems.append(f"{name}: no 'Returns' section")
    return problems


def _class_problems(cls, name: str) -> list[str]:
    problem = _summary_problem(cls)
    if problem:
        return [f"{name}: {problem}"]
    problems = []
    if dataclasses.is_dataclass(cls):
        sections = _sections(inspect.getdoc(cls))
        documented = (_documented_names(sections.get("Attributes", ""))
                      | _documented_names(sections.get("Parameters", "")))
        for f in dataclasses.fields(cls):
            if not f.name.startswith("_") and f.name not in documented:
                problems.append(f"{name}: field {f.name!r} not in 'Attributes'")
    for attr, value in vars(cls).items():
        if attr.startswith("_"):
            continue
        if isinstance(value, property):
            problem = _summary_problem(value)
            if problem:
                problems.append(f"{name}.{attr}: {problem}")
        elif isinstance(value, (staticmethod, classmethod)):
            problems += _function_problems(value.__func__, f"{name}.{attr}")
        elif inspect.isfunction(value):
            problems += _function_problems(value, f"{name}.{attr}")
    return problems


def _problems_of(obj, qual: str) -> list[str]:
    if inspect.isclass(obj):
        return _class_problems(obj, qual)
    func = getattr(obj, "__wrapped__", obj)  # functools.cache keeps the function here
    if inspect.isfunction(func):
        return _function_problems(func, qual)
    return []


def api_problems() -> list[str]:
    """Violations among the names a user meets first: ``smehs_sym.__all__`` and
    ``smehs_sym.controllers.__all__`` (with their classes' methods)."""
    import smehs_sym.controllers

    problems: list[str] = []
    for package in (smehs_sym, smehs_sym.controllers):
        for attr in package.__all__:
            obj = getattr(package, attr)
            problems += _problems_of(obj, f"{package.__name__}.{attr}")
    return problems


def public_problems() -> list[str]:
    """Every violation in the package, as ``module.name: what`` lines."""
    problems: list[str] = []
    for module in _modules():
        if _summary_problem(module):
            problems.append(f"{module.__name__}: module {_summary_problem(module)}")
        for attr, obj in vars(module).items():
            if attr.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
                continue
            problems += _problems_of(obj, f"{module.__name__}.{attr}")
    return problems


PACKAGE_BACKLOG = 0
"""Violations left in the rest of the package (internal helpers, report and benchmark
modules): a ratchet. It may only go down; ``python tests/test_docstrings.py`` lists
them. (1262 on the docs branch; 1455 after merging the energy and both-directions
modules, 1692 with the rig-effects and Monte-Carlo modules, 1749 with the FMU
modules, all written before the
ratchet existed; 1940 with the identification modules, 1750 once they were
documented, 1661 with the energy modules and atomic.py too, 1581 with smehs_sym.linear;
1544 once the two derivations shared their evaluator and as_text; 759 with plant, cli,
report, paper and benchmarks documented, 630 with controllers/{builder, derivatives,
meter_out, ndo, td}, 450 with the loop modules (but metrics, tuning, plant_step,
simulate), 300 with codegen/{fmu, fmu_table, spec, toolchain} and loop/native.py back as
on main; 202 with controllers/frontend.py, 151 with controllers/nominal.py,
122 with controllers/{position_loop, smc, cascade},
82 with loop/{metrics, plant_step},
54 with loop/{simulate, native},
23 with loop/tuning_{criteria, objective},
0 with codegen/{generate, exported}, paper/{experiments,
experiment_records, monte_carlo}: every public name documented.)"""


def test_the_public_api_has_numpydoc_docstrings() -> None:
    problems = api_problems()
    assert not problems, f"{len(problems)} docstring problems:\n" + "\n".join(problems)


def test_the_rest_of_the_package_does_not_get_worse() -> None:
    problems = public_problems()
    assert len(problems) <= PACKAGE_BACKLOG, (
        f"{len(problems)} docstring problems in the package, more than the backlog of "
        f"{PACKAGE_BACKLOG}: document what you add (python tests/test_docstrings.py "
        "lists them all)")


def test_no_docstring_keeps_a_shared_wording_marker() -> None:
    """A ``{{key}}`` line left in a docstring: its :mod:`smehs_sym.docstrings` decorator
    is missing (the checks above would pass it, reading the key as a name)."""
    from smehs_sym.docstrings import MARKER_LINE

    left = []
    for module in _modules():
        for attr, obj in vars(module).items():
            if getattr(obj, "__module__", None) != module.__name__:
                continue
            members = [obj, *vars(obj).values()] if inspect.isclass(obj) else [obj]
            for member in members:
                doc = getattr(getattr(member, "__func__", member), "__doc__", None)
                if isinstance(doc, str) and MARKER_LINE.search(doc):
                    left.append(f"{module.__name__}.{attr}")
    assert not left, left


def test_the_checker_finds_what_it_should() -> None:
    def good(a: int, b: int = 0) -> int:
        """Add.

        Parameters
        ----------
        a, b : int
            Terms.

        Returns
        -------
        int
            The sum.
        """
        return a + b

    def bad(a: int, c: int) -> int:
        """Add.

        Parameters
        ----------
        a : int
            Term.
        """
        return a + c

    assert _function_problems(good, "good") == []
    assert _function_problems(bad, "bad") == ["bad: parameter 'c' not in 'Parameters'",
                                              "bad: no 'Returns' section"]


if __name__ == "__main__":
    print("\n".join(public_problems()))
