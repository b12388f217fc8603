"""Rendered measurements move continuously: along a whole stretch of servo path on the arm,
no feature of a dense scenario jumps against its local trend (a region of interest, a
window that changes size or a threshold would show as one step many times its neighbours)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from legvs.runs import build, execute
from legvs.scenario import spec

ROOT = Path(__file__).resolve().parents[2]
DENSE = ("region", "region_hole", "curve", "image_region", "texture", "scene")
#: A start from which the region of interest made the curve's measured features jump (xn
#: 35 times its neighbours with ``vision.roi: true``; 5 times without).
CURVE_PXPY = [
    "features.set=geometric", 'features.options={"invariants": "pxpy"}',
    "start.translation=[-0.000137,0.012482,-0.195863]", "start.rpy_deg=[18.158,-6.133,8.887]",
]  # fmt: skip
CASES = [(name, []) for name in DENSE] + [("curve", CURVE_PXPY)]

#: Largest step of a feature over the median of its ten neighbouring steps, on the first
#: 120 iterations (far from the floor, where the steps are the motion's, not its jitter):
#: a smooth path stays within a few times it; a jump of the measurement (a region of
#: interest that cuts the target) is a hundred times and more.
MAX_RATIO = 12.0


def largest_step_ratios(s: np.ndarray) -> np.ndarray:
    """Per feature: the largest ``|s[k+1] - s[k]|`` over the median of its ten neighbours."""
    steps = np.abs(np.diff(s, axis=0))
    out = []
    for d in steps.T:
        local = np.array([np.median(d[max(0, i - 5) : i + 6]) for i in range(len(d))])
        out.append(float(np.max(d / np.maximum(local, 1e-12))))
    return np.array(out)


@pytest.mark.slow
@pytest.mark.parametrize(("name", "start"), CASES)
def test_dense_measurements_have_no_jump_along_the_path(name, start):
    path = ROOT / "scenarios" / f"{name}.yaml"
    # a slow gain: 120 iterations of motion, none ending at the goal before the last
    overrides = [*start, "robot.mode=kinematic", "control.max_iterations=120", "control.gain=0.5"]
    overrides += ["output.plots=false"]
    overrides += ["noise.pixel_sigma=0", "noise.frame_sigma=0", "control.floor_factor=0"]
    tr = execute.simulate(build.prepare(spec.load(path, overrides), str(path)))
    assert tr.iterations == 120, tr.message
    ratios = largest_step_ratios(tr.s)
    assert ratios.max() < MAX_RATIO, dict(zip(tr.names, ratios.round(1), strict=True))
