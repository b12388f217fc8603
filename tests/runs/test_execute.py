"""One set of defaults: a scenario that leaves a key out runs as the Python API runs with its
defaults, on both simulators."""

from __future__ import annotations

import numpy as np
import pytest

from legvs import (
    QUADRILATERAL,
    T_WO_DEFAULT,
    CameraModel,
    PointsTarget,
    TargetModel,
    desired_pose,
    make_eye_in_hand,
    make_feature_set,
    offset_pose,
    robot_description,
    simulate_arm,
    simulate_kinematic,
)
from legvs.loop.runner import RunConfig
from legvs.runs import build, execute
from legvs.scenario.spec import from_mapping

START = {"translation": [0.04, -0.03, -0.1], "rpy_deg": [6.0, -4.0, 12.0]}


def test_the_api_and_the_command_line_give_the_same_free_flying_run():
    sc = from_mapping({"backend": "kinematic", "start": START}, "defaults")
    cli = execute.simulate(build.prepare(sc))
    target = PointsTarget(QUADRILATERAL)
    goal = desired_pose(target, 0.5)
    start = offset_pose(target, goal, START["translation"], START["rpy_deg"])
    api = simulate_kinematic(make_feature_set("legendre"), target, start)
    assert cli.status == api.status == "converged"
    assert np.array_equal(cli.s, api.s) and np.array_equal(cli.v_c, api.v_c)
    assert cli.feature_tol == api.feature_tol and cli.settle_iterations == api.settle_iterations


@pytest.mark.slow
def test_the_api_and_the_command_line_give_the_same_arm_run():
    budget = {"max_iterations": 40}
    sc = from_mapping({"backend": "mujoco", "start": START, "control": budget}, "defaults")
    cli = execute.simulate(build.prepare(sc))
    target = PointsTarget(QUADRILATERAL)
    features = make_feature_set("legendre")
    sim = make_eye_in_hand(
        robot_description("ur5"), CameraModel(), TargetModel(target, T_WO_DEFAULT),
        features.moment_order(),
    )  # fmt: skip
    goal = desired_pose(target, 0.5)
    start = offset_pose(target, goal, START["translation"], START["rpy_deg"])
    try:
        api = simulate_arm(features, sim, goal, start, config=RunConfig(max_iterations=40))
    finally:
        sim.close()
    assert cli.iterations == api.iterations == 40
    print("max |ds|", np.abs(cli.s - api.s).max(), "max |dv|", np.abs(cli.v_c - api.v_c).max())
    assert np.allclose(cli.s, api.s, rtol=0, atol=1e-12)
    assert np.allclose(cli.v_c, api.v_c, rtol=0, atol=1e-12)
    assert cli.feature_floor == pytest.approx(api.feature_floor, rel=1e-9)
