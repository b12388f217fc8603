"""The package's layout by stage: no import circle, no import from a lower stage to a higher
one, at most 6 modules directly in ``legvs/`` (docs/architecture.md draws it)."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "legvs"

#: The stages, lowest first: a module may import its own stage and the stages below it.
STAGES: tuple[str, ...] = (
    "errors", "core", "camera", "moments", "vision", "targets", "features", "control",
    "robot", "sim", "loop", "scenario", "records", "output", "runs", "real", "cli",
)  # fmt: skip


def _module(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _graph() -> dict[str, set[str]]:
    """Every import between legvs modules: module level, in functions, under TYPE_CHECKING."""
    files = {_module(p): p for p in PACKAGE.rglob("*.py")}

    def resolve(name: str) -> str | None:
        while name and name not in files:
            name = name.rpartition(".")[0]
        return name or None

    graph: dict[str, set[str]] = {m: set() for m in files}
    for mod, path in files.items():
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names: list[str] = []
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            for name in names:
                if name.split(".")[0] == "legvs" and (target := resolve(name)) not in (None, mod):
                    graph[mod].add(target)  # type: ignore[arg-type]
    return graph


def _stage(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


def test_every_module_belongs_to_a_stage():
    for mod in _graph():
        assert mod == "legvs" or _stage(mod) in (*STAGES, "__main__"), mod


def test_no_import_runs_from_a_lower_stage_to_a_higher_one():
    upward = [
        f"{mod} -> {target}"
        for mod, targets in _graph().items()
        for target in targets
        if _stage(mod) in STAGES
        and _stage(target) in STAGES
        and STAGES.index(_stage(target)) > STAGES.index(_stage(mod))  # type: ignore[arg-type]
    ]
    assert upward == []


def test_no_import_circle():
    graph = {m: {t for t in ts if not t.endswith("__init__")} for m, ts in _graph().items()}
    faces = {m for m in graph if (PACKAGE.parent / m.replace(".", "/") / "__init__.py").exists()}
    graph = {m: ts - faces for m, ts in graph.items() if m not in faces}  # faces re-export
    state: dict[str, int] = {}
    circles: list[list[str]] = []

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for t in sorted(graph.get(m, ())):
            if state.get(t) == 1:
                circles.append([*path[path.index(t) :], t])
            elif t not in state:
                visit(t, [*path, t])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert circles == []


def test_at_most_six_modules_directly_in_the_package():
    top = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert len(top) <= 6, top
