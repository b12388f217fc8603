"""The examples run as a newcomer runs them."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_the_real_camera_walkthrough_runs_end_to_end(tmp_path):
    """Frames rendered to disk, measured by legvs detect, servoed through legvs.Servo with
    the sample calibration; the servo's twists drive the arm, which closes the loop."""
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "real_camera.py"), "--frames", "60",
         "--out", str(tmp_path / "ex")],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert out.returncode in (0, 1), out.stderr[-2000:]
    lines = out.stdout.splitlines()
    assert "detect: frame 0: ok" in out.stdout and "detect: frame 1: ok" in out.stdout, lines
    first, last = (float(line.rsplit("=", 1)[1]) for line in lines if line.startswith("detect"))
    assert last < 0.5 * first  # the servo's own twists brought the camera closer to the goal
    summary = json.loads((tmp_path / "ex" / "record" / "summary.json").read_text())
    assert summary["iterations"] == 60 and summary["status"] in ("stopped", "converged")
    assert len(list((tmp_path / "ex" / "frames").glob("frame_*.png"))) == 60
