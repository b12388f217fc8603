"""The one servo step: what it computes and when it stops, for every loop alike."""

from __future__ import annotations

import numpy as np
import pytest

from legvs.camera.intrinsics import Intrinsics
from legvs.control.law import ServoLaw, servo
from legvs.errors import TargetLost
from legvs.features import make_feature_set
from legvs.loop.step import STOPPING_ERRORS, ServoStep, as_pose, bind_goal, stop_status
from legvs.sim.kinematic import FreeFlyingCamera
from legvs.targets import QUADRILATERAL, PointsTarget, desired_pose, offset_pose

INTR = Intrinsics.from_fovy(640, 480, 75.0)


@pytest.fixture(scope="module")
def setup():
    target = PointsTarget(QUADRILATERAL)
    T_star = desired_pose(target, 0.5)
    cam = FreeFlyingCamera(target, T_star, INTR, 6)
    goal = bind_goal(make_feature_set("legendre"), cam.observe(noisy=False), T_star)
    cam.reset(offset_pose(target, T_star, [0.02, -0.01, 0.05], [3, -2, 8]))
    return cam, goal


def test_one_step_is_the_law_on_the_features_error(setup):
    cam, goal = setup
    obs = cam.observe(noisy=False)
    law = ServoLaw(gain=0.7)
    it = ServoStep(goal, law, INTR, feature_tol=1e-9)(obs)
    fv = goal.features.evaluate(obs.moments, obs.plane)
    assert np.array_equal(it.error, fv.error(goal.s_star))
    assert np.array_equal(it.v_c, servo(it.error, fv.L, goal.L_star, law).v_c)
    assert it.verdict is None and it.norm == pytest.approx(np.linalg.norm(it.error))


def test_converged_only_after_settling_and_diverged_beyond_the_bound(setup):
    cam, goal = setup
    obs = cam.observe(noisy=False)
    step = ServoStep(goal, ServoLaw(), INTR, feature_tol=10.0, settle=3)
    steps = [step(obs) for _ in range(3)]
    assert [it.verdict for it in steps] == [None, None, "converged"]
    assert steps[-1].message == "converged after 3 iterations"
    far = ServoStep(goal, ServoLaw(), INTR, feature_tol=1e-12, divergence=1.0)
    far.first_norm = 1e-9  # as if the first frame had been almost at the goal
    assert far(obs).verdict == "diverged"


def test_a_pose_test_can_end_the_run_at_the_goal(setup):
    cam, goal = setup
    it = ServoStep(goal, ServoLaw(), INTR, feature_tol=1e-12)(cam.observe(), lambda: True)
    assert it.verdict == "converged"


def test_stopping_errors_and_poses():
    assert stop_status(TargetLost("gone")) == ("target_lost", "gone")
    assert TargetLost in STOPPING_ERRORS
    assert np.isnan(as_pose(None)).all() and as_pose(np.eye(4)).shape == (4, 4)
    with pytest.raises(Exception, match="T_wc"):
        as_pose(np.eye(3))
