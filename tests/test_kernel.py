"""The kernel cache is keyed on the whole source tree, so it never serves stale code."""

from __future__ import annotations

from legvs.core.kernel import cache_dir


def test_cache_folder_follows_every_source_file(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    src = tmp_path / "pkg"
    (src / "sub").mkdir(parents=True)
    (src / "a.py").write_text("X = 1\n")
    (src / "sub" / "b.py").write_text("def f():\n    return 2\n")
    first = cache_dir(src)
    assert first.parent == tmp_path / "cache" / "legvs"
    assert cache_dir(src) == first  # deterministic
    (src / "sub" / "b.py").write_text("def f():\n    return 3\n")  # a callee's file changes
    assert cache_dir(src) != first
    assert cache_dir() != first  # the package's own tree has its own folder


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


def test_the_finite_difference_checks_pass_as_plain_python():
    """``NUMBA_DISABLE_JIT=1`` runs the kernels' source as Python (for reading and stepping
    through in a debugger, reports/speed.md): the interaction matrices must still match the
    geometry in that mode."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    tests = Path(__file__).parent
    res = subprocess.run(
        [sys.executable, "-m", "pytest", "-o", "addopts=", "-q", "-p", "no:cacheprovider",
         str(tests / "test_interaction.py")],
        env=dict(os.environ, NUMBA_DISABLE_JIT="1"), cwd=tests.parent,
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    assert " passed" in res.stdout and "skipped" not in res.stdout
