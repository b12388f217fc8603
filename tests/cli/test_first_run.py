"""A first run compiles only what pays (issue 23): the loops over points and pixels, not the
feature formulas, and it says what it compiled and how long that took."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
COMPILED = re.compile(r"legvs: compiled (\d+) numeric kernels in ([\d.]+) s \(([^;]+); cached")


def _run(tmp_path: Path, out: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, XDG_CACHE_HOME=str(tmp_path / "cache"), LEGVS_JIT="auto")
    env.pop("NUMBA_CACHE_DIR", None)
    env.pop("LEGVS_JIT_AFTER", None)
    cmd = [sys.executable, "-m", "legvs", "run", str(ROOT / "scenarios" / "sim_quad.yaml")]
    cmd += ["--out", str(tmp_path / out), "--set", "output.plots=false"]
    return subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=tmp_path)


def test_a_first_run_compiles_the_loops_over_data_and_says_so(tmp_path):
    first = _run(tmp_path, "first")
    assert first.returncode == 0, first.stderr
    assert "converged" in first.stdout
    assert "legvs: compiling numeric kernels for this machine, starting with" in first.stderr
    found = COMPILED.search(first.stderr)
    assert found, first.stderr
    names = found.group(3).split(", ")
    assert "power_sums" in names and "view" in names
    assert not any("features" in n for n in names)  # the formulas ran as Python
    assert 0 < float(found.group(2)) < 60
    second = _run(tmp_path, "second")  # the cache holds what the first compiled
    assert second.returncode == 0 and "compil" not in second.stderr, second.stderr
    assert second.stdout.splitlines()[1] == first.stdout.splitlines()[1]  # same status line
