"""The studies use legvs as a user would: only its flat public API (``from legvs import ...``).

Every module under ``studies/`` and every script in ``scripts/`` (but the benchmarks, which
time legvs's internals) imports ``legvs`` itself, never a submodule, and only names that
``legvs.__all__`` declares.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import legvs

ROOT = Path(__file__).resolve().parents[2]
#: Benchmarks of internals (the loops, the sweep's table and cluster): scripts/bench.py says why.
BENCHMARKS = {"bench.py", "cluster_bench.py", "scaling_bench.py"}
#: Report scripts still to be written over studies/ (their internal imports are allowed).
PENDING: set[str] = set()


def legvs_imports(path: Path) -> list[tuple[int, str, str | None]]:
    """``(line, module, name)`` of every import of legvs in ``path`` (module level, in
    functions, under ``TYPE_CHECKING``); ``name`` is None for ``import legvs...``."""
    out: list[tuple[int, str, str | None]] = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [
                (node.lineno, a.name, None) for a in node.names if a.name.split(".")[0] == "legvs"
            ]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            if node.module.split(".")[0] == "legvs":
                out += [(node.lineno, node.module, a.name) for a in node.names]
    return out


def offences(path: Path) -> list[str]:
    """Each import of ``path`` that goes past the public API, as ``file:line: what``."""
    rel = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path.name
    bad = []
    for line, module, name in legvs_imports(path):
        if module != "legvs":
            bad.append(f"{rel}:{line}: {module} (a submodule of legvs)")
        elif name is not None and name not in legvs.__all__:
            bad.append(f"{rel}:{line}: legvs.{name} (not in legvs.__all__)")
    return bad


STUDIES = sorted((ROOT / "studies").rglob("*.py"))
SCRIPTS = sorted(p for p in (ROOT / "scripts").rglob("*.py") if p.name not in BENCHMARKS | PENDING)


def test_there_are_studies_and_scripts_to_check():
    assert len(STUDIES) >= 10 and len(SCRIPTS) >= 10
    assert {p.name for p in (ROOT / "scripts").glob("*.py")} >= BENCHMARKS | PENDING


@pytest.mark.parametrize("path", STUDIES + SCRIPTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_only_the_public_api_is_imported(path):
    assert offences(path) == []


def test_a_pending_script_leaves_the_list_once_it_is_converted():
    clean = [name for name in PENDING if not offences(ROOT / "scripts" / name)]
    assert clean == [], f"{clean}: now on the public API, remove from PENDING"


def test_the_check_catches_a_submodule_and_an_undeclared_name(tmp_path):
    bad = tmp_path / "study.py"
    bad.write_text(
        "import legvs\nimport legvs.core\nfrom legvs.runs import sweep\n"
        "from legvs import prepare, _EXPORTS\n"
        "def f():\n    from legvs.core.stats import rate_text\n"
    )
    found = sorted(f.split(": ", 1)[1] for f in offences(bad))
    assert found == [
        "legvs._EXPORTS (not in legvs.__all__)",
        "legvs.core (a submodule of legvs)",
        "legvs.core.stats (a submodule of legvs)",
        "legvs.runs (a submodule of legvs)",
    ]
