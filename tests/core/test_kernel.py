"""The kernel cache is keyed on every kernel module, so it never serves stale code, and
kernels read nothing outside the kernel modules."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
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
        d = d.func if isinstance(d, ast.Call) else d  # @kernel(loop=True)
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


def test_a_switch_typed_none_keeps_its_branch_out_of_the_compilation():
    """What the batched loop relies on to compile only the feature kernel it runs
    (``legvs.loop.batched.set_features``): a branch on ``x is not None`` with ``x`` typed
    None is removed before typing, so its callee, which cannot compile, is never compiled."""
    import numba

    @numba.njit
    def fine():
        return 1.0

    @numba.njit
    def broken():
        return object()  # not nopython: compiling it raises

    @numba.njit
    def switch(a, b):
        if a is not None:
            return fine()
        if b is not None:
            return broken()
        raise ValueError("no switch on")

    assert switch(True, None) == 1.0
    with pytest.raises(numba.core.errors.TypingError):
        switch(None, True)


def _busy(n: int) -> float:
    s = 0.0
    for i in range(n):
        s += i * 0.5
    return s


def _busy2(n: int) -> float:
    return _busy(n)


def _busy3(n: int) -> float:
    return 2.0 * n


def test_a_kernel_runs_as_python_until_compiling_pays(tmp_path, monkeypatch):
    """``auto``: uncompiled calls until the kernel has spent ``after`` seconds as Python, then
    compiled; a later dispatcher of the same function loads the machine code from disk."""
    import numba

    from legvs.core.kernel import compiling, kernel, set_jit

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    previous = set_jit("auto", after=0.05)
    try:
        busy = kernel(_busy)
        with compiling() as log:
            assert busy(10) == 22.5
        assert log.kernels == [] and not busy.overloads and busy._legvs_spent > 0
        while busy._legvs_spent < 0.05:
            busy(20000)
        assert not busy.overloads
        with compiling() as log:
            assert busy(10) == 22.5  # the call after the budget compiles
        assert log.outer == ["_busy"] and len(busy.overloads) == 1
        again = kernel(_busy)  # as in a new process: the disk cache serves it
        with compiling() as log:
            assert again(10) == 22.5
        assert log.kernels == [] and len(again.overloads) == 1 and again._legvs_spent == 0
        set_jit("python", after=0.0)  # never compile from Python (the cache is still read)
        other = kernel(_busy2)
        with compiling() as log:
            assert other(10) == 22.5 and other(10) == 22.5
        assert log.kernels == [] and not other.overloads
    finally:
        set_jit(*previous)


def _sum_loop(x: np.ndarray) -> float:
    s = 0.0
    for v in x:
        s += v
    return s


def _sum_loop2(x: np.ndarray) -> float:
    s = 0.0
    for v in x:
        s += 2.0 * v
    return s


def _sum_loop3(x: np.ndarray) -> float:
    s = 0.0
    for v in x:
        s += 3.0 * v
    return s


def test_eager_kernels_compile_at_their_first_call(tmp_path, monkeypatch):
    import numba

    from legvs.core.kernel import compiling, kernel, set_jit

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    previous = set_jit("auto", after=1e9)
    try:
        with compiling() as log:
            assert kernel(eager=True)(_busy)(4) == 3.0
        assert log.outer == ["_busy"]
        set_jit("eager")
        with compiling() as log:
            assert kernel(_busy3)(4) == 8.0
        assert log.outer == ["_busy3"]
        with pytest.raises(ValueError, match="auto"):
            set_jit("sometimes")
    finally:
        set_jit(*previous)


def test_a_loop_compiles_at_once_on_many_elements_and_after_its_budget_on_few(
    tmp_path, monkeypatch
):
    """``loop=True``: a large input (a frame's pixels) compiles at the first call; a small
    one (a few points) runs as Python until the loop has spent LOOP_SECONDS so, whatever
    the formulas' budget."""
    import numba

    from legvs.core.kernel import LOOP_SECONDS, SMALL_INPUT, compiling, kernel, set_jit

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    previous = set_jit("auto", after=1e9)
    try:
        few, many = np.ones(8), np.ones(SMALL_INPUT + 1)
        loop = kernel(loop=True)(_sum_loop)
        with compiling() as log:
            assert loop(few) == 8.0
        assert log.kernels == [] and not loop.overloads and 0 < loop._legvs_spent < LOOP_SECONDS
        with compiling() as log:
            assert loop(many) == SMALL_INPUT + 1
        assert log.outer == ["_sum_loop"] and len(loop.overloads) == 1
        other = kernel(loop=True)(_sum_loop2)
        while other._legvs_spent < LOOP_SECONDS:
            assert other(few) == 16.0
        assert not other.overloads
        with compiling() as log:
            assert other(few) == 16.0  # the call after the budget compiles
        assert log.outer == ["_sum_loop2"] and len(other.overloads) == 1
        set_jit("python")  # never from Python, even on a large input
        third = kernel(loop=True)(_sum_loop3)
        with compiling() as log:
            assert third(np.ones(SMALL_INPUT + 1)) == 3.0 * (SMALL_INPUT + 1)
        assert log.kernels == [] and not third.overloads
    finally:
        set_jit(*previous)


_SAME_SCRIPT = """
import sys
import numpy as np, pinocchio as pin
from helpers import generic_pose, moments_of, observe
from legvs.features import make_feature_set
from legvs.targets import QUADRILATERAL
rng = np.random.default_rng(5)
rows = []
for kind in ("points", "region"):
    for name in ("legendre", "legendre-paper", "geometric", "legendre-redundant"):
        fs = make_feature_set(name)
        xy, _ = observe(pin.SE3(np.eye(3), np.r_[QUADRILATERAL.mean(0), -0.5]), QUADRILATERAL)
        b = fs.bind(moments_of(xy, kind, fs.moment_order()), 0.5)
        for _ in range(4):
            xy, plane = observe(generic_pose(rng, QUADRILATERAL.mean(0)), QUADRILATERAL)
            fv = b.evaluate(moments_of(xy, kind, b.moment_order()), plane)
            rows.append(np.c_[fv.s, fv.L])
np.save(sys.argv[1], np.concatenate(rows))
"""


def test_the_feature_kernels_compute_the_same_as_python_and_compiled(tmp_path):
    """What lets a run start uncompiled and compile midway: both forms of every moment set's
    kernel give the same ``s`` and ``L`` at generic tilted poses (points and regions)."""
    import os
    import subprocess
    import sys

    import numpy as np

    tests = Path(__file__).parents[1]
    out = {}
    for form, env in (("python", {"NUMBA_DISABLE_JIT": "1"}), ("compiled", {"LEGVS_JIT": "eager"})):
        path = tmp_path / f"{form}.npy"
        res = subprocess.run(
            [sys.executable, "-c", _SAME_SCRIPT, str(path)],
            env=dict(os.environ, PYTHONPATH=str(tests), **env), capture_output=True, text=True,
        )  # fmt: skip
        assert res.returncode == 0, res.stderr[-3000:]
        out[form] = np.load(path)
    a, b = out["python"], out["compiled"]
    assert a.shape == b.shape == (2 * 4 * (3 * 6 + 8), 7)  # two kinds, four poses, four sets
    assert np.abs(a - b).max() <= 1e-14 * np.abs(b).max()
