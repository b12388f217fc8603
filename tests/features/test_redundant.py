"""legendre-redundant: the legendre set plus features that break its false equilibria."""

from __future__ import annotations

import json

import numpy as np
import pytest

from legvs.cli import main as cli
from legvs.errors import InputError
from legvs.features import make_feature_set
from legvs.loop.runner import DEFAULT_INTRINSICS, desired_state
from legvs.targets import QUADRILATERAL, SQUARE, PointsTarget


@pytest.mark.parametrize("pts", [QUADRILATERAL, SQUARE])
@pytest.mark.parametrize("extra", [2, 3])
def test_structure_at_the_goal(pts, extra):
    fs = make_feature_set("legendre-redundant", {"extra": extra})
    goal = desired_state(fs, PointsTarget(pts), DEFAULT_INTRINSICS)
    names = goal.features.names()
    assert len(names) == 6 + extra and names[6:8] == ("r3", "r4")
    assert goal.L_star.shape == (6 + extra, 6)
    assert np.linalg.matrix_rank(goal.L_star) == 6
    # translation, scale and rotation invariant: no vx, vy, vz, wz at the parallel goal
    assert np.abs(goal.L_star[6:, [0, 1, 2, 5]]).max() < 1e-9
    # the first six are the legendre set
    base = desired_state(make_feature_set("legendre"), PointsTarget(pts), DEFAULT_INTRINSICS)
    assert np.allclose(goal.s_star[:6], base.s_star) and np.allclose(goal.L_star[:6], base.L_star)


def test_options_are_validated():
    with pytest.raises(InputError, match=r"options\.extra"):
        make_feature_set("legendre-redundant", {"extra": 4})


def test_the_reported_false_equilibrium_start_reaches_the_goal(tmp_path):
    """A start where legendre stops at s = s* 345 mm away; the redundant set does not."""
    args = [
        "run", "scenarios/sim_quad.yaml", "--features", "legendre-redundant",
        "--set", "noise.pixel_sigma=0", "--set", "control.max_iterations=1500",
        "--set", "start.translation=[-0.1146,-0.1047,-0.0387]",
        "--set", "start.rpy_deg=[-10.01,-14.46,10.89]", "--set", "output.plots=false",
        "--out", str(tmp_path),
    ]  # fmt: skip
    assert cli.main(args) == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["status"] == "converged" and s["final_translation_error_m"] < 2e-3
