"""The kernel cache is keyed on every kernel module, so it never serves stale code, and
kernels read nothing outside the kernel modules."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from legvs.core.kernel import cache_dir, kernel_modules

PACKAGE = Path(__file__).resolve().parents[2] / "legvs"
KERNEL_IMPORT = "from legvs.core.kernel import kernel\n"


def test_cache_folder_follows_every_kernel_module_and_no_other(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    src = tmp_path / "pkg"
    (src / "sub").mkdir(parents=True)
    (src / "a.py").write_text(KERNEL_IMPORT + "X = 1\n")
    (src / "sub" / "b.py").write_text(KERNEL_IMPORT + "def f():\n    return 2\n")
    (src / "c.py").write_text("Y = 1\n")  # no kernel
    first = cache_dir(src)
    assert first.parent == tmp_path / "cache" / "legvs"
    assert cache_dir(src) == first  # deterministic
    (src / "c.py").write_text("Y = 2\n")  # a module without kernels changes: same cache
    assert cache_dir(src) == first
    (src / "sub" / "b.py").write_text(KERNEL_IMPORT + "def f():\n    return 3\n")  # a callee
    assert cache_dir(src) != first
    assert cache_dir() != first  # the package's own tree has its own folder


def _kernels(tree: ast.Module) -> list[ast.FunctionDef]:
    def compiled(d: ast.expr) -> bool:
        name = d.id if isinstance(d, ast.Name) else getattr(d, "attr", "")
        return name in ("kernel", "inline_kernel")

    return [
        f
        for f in ast.walk(tree)
        if isinstance(f, ast.FunctionDef) and any(map(compiled, f.decorator_list))
    ]


def test_kernels_read_only_kernel_modules_numpy_and_math():
    """What the cache's digest relies on: a name a kernel reads from another module comes
    from a kernel module (or numpy, math), whose source the digest covers."""
    kernel_mods = {
        ".".join(p.relative_to(PACKAGE.parent).with_suffix("").parts) for p in kernel_modules()
    }
    allowed = kernel_mods | {"numpy", "math", "numba"}
    foreign = []
    for path in kernel_modules():
        tree = ast.parse(path.read_text())
        imported = {}
        for node in tree.body:
            if isinstance(node, ast.ImportFrom) and node.module:
                for a in node.names:
                    imported[a.asname or a.name] = node.module
            elif isinstance(node, ast.Import):
                for a in node.names:
                    imported[a.asname or a.name.split(".")[0]] = a.name
        for fn in _kernels(tree):
            for n in ast.walk(fn):
                if isinstance(n, ast.Name) and n.id in imported:
                    if imported[n.id] not in allowed:
                        foreign.append(f"{path.name}:{fn.name} reads {n.id} ({imported[n.id]})")
    assert kernel_mods and foreign == []


def test_first_use_is_announced_once(tmp_path, monkeypatch, capsys):
    from legvs.cli import main as cli

    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    cli._first_use_note()
    assert "compiling the numeric kernels" in capsys.readouterr().err
    (cache_dir() / "features_x").mkdir(parents=True)
    (cache_dir() / "features_x" / "base.area-1.py311.nbi").write_bytes(b"")
    cli._first_use_note()
    assert capsys.readouterr().err == ""


@pytest.mark.slow
def test_the_finite_difference_checks_pass_as_plain_python():
    """``NUMBA_DISABLE_JIT=1`` runs the kernels' source as Python (for reading and stepping
    through in a debugger, reports/speed.md): the interaction matrices must still match the
    geometry in that mode."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    tests = Path(__file__).parents[1]
    res = subprocess.run(
        [sys.executable, "-m", "pytest", "-o", "addopts=", "-q", "-p", "no:cacheprovider",
         "-k", "not scene",  # rendered frames: the warp as plain Python would take hours
         str(tests / "moments" / "test_interaction.py")],
        env=dict(os.environ, NUMBA_DISABLE_JIT="1"), cwd=tests.parent,
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    assert " passed" in res.stdout and "skipped" not in res.stdout


def test_compiling_records_what_compiled_and_how_long():
    import numba

    from legvs.core.kernel import compiling

    @numba.njit
    def twice(x):
        return 2 * x

    with compiling() as log:
        assert twice(3) == 6
        assert twice(1.5) == 3.0  # a second specialization
    assert log.kernels.count("twice") == 2 and log.seconds > 0
    with compiling() as again:
        twice(4)
    assert again.kernels == [] and again.seconds == 0.0
