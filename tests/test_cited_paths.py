"""Every file, test and module the docs cite exists: the links of docs/*.md and README.md,
the repository paths they name (``tests/x.py::test_name`` included) and the dotted names
of ``legvs.*`` and ``studies.*`` they quote; and those the docstrings (and ``#:`` comments) of
``legvs/`` and ``studies/`` cite."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [*sorted((ROOT / "docs").glob("*.md")), ROOT / "README.md"]
#: The top-level folders of the repository: a path starting with one is a repository path.
TOP = ("legvs", "studies", "tests", "docs", "scripts", "scenarios", "models", "reports",
       "examples", ".ci")  # fmt: skip
LINK = re.compile(r"\]\(([^)\s]+)\)")
PATH = re.compile(
    r"(?<![\w./<-])((?:" + "|".join(re.escape(t) for t in TOP) + r")/[\w./-]*[\w/])"
    r"(?:::(\w+))?"
)
DOTTED = re.compile(r"`((?:legvs|studies)(?:\.\w+)+)(?:\(\))?`")
#: A dotted name in a docstring or a ``#:`` comment: a Sphinx role (``:func:`~legvs.x.y```)
#: or a literal.
CITED = re.compile(
    r":\w+:`~?((?:legvs|studies)(?:\.\w+)*)`|``((?:legvs|studies)(?:\.\w+)+)(?:\(\))?``"
)
SOURCES = sorted([*(ROOT / "legvs").rglob("*.py"), *(ROOT / "studies").rglob("*.py")])


def links(doc: Path) -> list[str]:
    """The relative link targets of ``doc`` (no URL, no bare anchor), anchors cut."""
    out = []
    for target in LINK.findall(doc.read_text()):
        if not re.match(r"[a-z]+:|#", target):
            out.append(target.split("#")[0])
    return out


def paths(doc: Path) -> list[tuple[str, str | None]]:
    """The repository paths ``doc`` names, with the test name after ``::`` if any; paths
    with placeholders (``<kind>``, ``*``, ``{...}``) are left out."""
    text = doc.read_text()
    out = []
    for m in PATH.finditer(text):
        after = text[m.end() : m.end() + 1]
        if after in "<*{" and after:
            continue
        out.append((m.group(1).rstrip("/."), m.group(2)))
    return out


def cited(source: str) -> list[str]:
    """The dotted ``legvs.*`` and ``studies.*`` names the docstrings of ``source`` cite, and
    its documentation comments (``#:``)."""
    texts = [
        ast.get_docstring(node, clean=False) or ""
        for node in ast.walk(ast.parse(source))
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
    ]
    texts += [line for line in source.splitlines() if line.lstrip().startswith("#:")]
    return [role or literal for text in texts for role, literal in CITED.findall(text)]


def resolves(dotted: str) -> bool:
    """Whether ``a.b.c.name`` is a module of the repository, or a name defined (or
    re-exported) in the longest module of its prefix."""
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        base = ROOT.joinpath(*parts[:i])
        source = (
            base.with_suffix(".py") if base.with_suffix(".py").is_file() else base / "__init__.py"
        )
        if source.is_file():
            rest = parts[i:]
            if not rest:
                return True
            return re.search(rf"\b{re.escape(rest[0])}\b", source.read_text()) is not None
    return False


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.name)
def test_every_cited_file_exists(doc):
    missing = [t for t in links(doc) if t and not (doc.parent / t).exists()]
    for path, test in paths(doc):
        file = ROOT / path
        if not file.exists():
            missing.append(path)
        elif test and not re.search(rf"def {test}\b", file.read_text()):
            missing.append(f"{path}::{test}")
    assert missing == []


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.name)
def test_every_quoted_module_and_name_exists(doc):
    assert [d for d in DOTTED.findall(doc.read_text()) if not resolves(d)] == []


def test_every_name_a_docstring_cites_exists():
    missing = [
        f"{f.relative_to(ROOT)}: {d}"
        for f in SOURCES
        for d in cited(f.read_text())
        if not resolves(d)
    ]
    assert missing == []


def test_the_checks_catch_what_is_missing(tmp_path):
    doc = tmp_path / "x.md"
    doc.write_text(
        "[a](gone.md) [b](https://example.org) `legvs/nothing.py`, tests/test_api.py::no_test "
        "and `legvs/targets/<kind>.py`"
    )
    assert links(doc) == [
        "gone.md",
    ]
    assert paths(doc) == [("legvs/nothing.py", None), ("tests/test_api.py", "no_test")]
    assert resolves("legvs.runs.sweep.run_sweep") and resolves("studies.probes.FreeCamera")
    assert not resolves("legvs.runs.sweep.no_such_name") and not resolves("legvs.nothing.x")
    source = (
        '"""See :func:`~legvs.runs.sweep.run_sweep` and ``legvs.nothing.x()``."""\n'
        'def f():\n    """:mod:`legvs`, not legvs.bare nor `legvs.single`."""\n'
        "#: :data:`legvs.targets.TARGET_KINDS`\n# not ``legvs.comment``\n"
    )
    assert cited(source) == [
        "legvs.runs.sweep.run_sweep",
        "legvs.nothing.x",
        "legvs",
        "legvs.targets.TARGET_KINDS",
    ]
