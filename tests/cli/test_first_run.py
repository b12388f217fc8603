"""A first run compiles only what pays: the loops over a frame's pixels, not the
feature formulas nor the loops over a few points, and it says what it compiled and how long
that took."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
COMPILED = re.compile(r"legvs: compiled (\d+) numeric kernels in ([\d.]+) s \(([^;]+); cached")


def _run(tmp_path: Path, scenario: str, out: str, *sets: str) -> subprocess.CompletedProcess:
    # the calls meter: what compiles follows from the calls made, not from how busy the
    # machine is (the policy's CPU-time meter is tested in tests/core/test_kernel_meter.py)
    env = dict(
        os.environ,
        XDG_CACHE_HOME=str(tmp_path / "cache"),
        LEGVS_JIT="auto",
        LEGVS_JIT_METER="calls",
    )
    env.pop("NUMBA_CACHE_DIR", None)
    env.pop("LEGVS_JIT_AFTER", None)
    cmd = [sys.executable, "-m", "legvs", "run", str(ROOT / "scenarios" / scenario)]
    cmd += ["--out", str(tmp_path / out), "--set", "output.plots=false"]
    for s in sets:
        cmd += ["--set", s]
    return subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=tmp_path)


def test_a_first_run_on_four_points_compiles_nothing(tmp_path):
    first = _run(tmp_path, "sim_quad.yaml", "first")
    assert first.returncode == 0, first.stderr
    assert "converged" in first.stdout
    assert "compil" not in first.stderr, first.stderr  # formulas and loops ran as Python


def test_a_first_run_on_a_frame_compiles_the_loop_over_its_pixels_and_says_so(tmp_path):
    # the free-flying poster: the warp of the camera's frame loops over its 320x240 pixels
    sets = ("control.max_iterations=3",)
    first = _run(tmp_path, "sim_scene.yaml", "first", *sets)
    assert first.returncode == 1, first.stderr  # not converged in 3 iterations
    assert "legvs: compiling numeric kernels for this machine, starting with" in first.stderr
    found = COMPILED.search(first.stderr)
    assert found, first.stderr
    names = found.group(3).split(", ")
    assert "_warp" in names
    assert not any("features" in n for n in names)  # the formulas ran as Python
    assert 0 < float(found.group(2)) < 60
    second = _run(tmp_path, "sim_scene.yaml", "second", *sets)  # the cache holds them
    assert second.returncode == 1 and "compil" not in second.stderr, second.stderr
    assert second.stdout.splitlines()[1] == first.stdout.splitlines()[1]  # same status line
