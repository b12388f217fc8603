"""The rendered eye-in-hand loop: projection, region moments, closed-loop convergence."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from legvs.control.law import ServoLaw
from legvs.core.geometry import project, transform_points
from legvs.features import make_feature_set
from legvs.loop.runner import RunConfig, simulate_arm
from legvs.moments.geometric import central_moments, polygon_moments
from legvs.robot.assets import robot_description
from legvs.sim.models import T_WO_DEFAULT, CameraModel, TargetModel
from legvs.sim.mujoco import make_eye_in_hand
from legvs.targets import QUADRILATERAL, PointsTarget, RegionTarget, desired_pose, offset_pose

UR5 = robot_description("ur5")
REGION = np.array([[-0.12, 0.08], [0.1, 0.05], [0.15, -0.1], [0.0, -0.02], [-0.1, -0.12]])
#: Centre, tilted, and a pose putting a dot near the image corner.
POSES = {
    "centre": ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
    "tilted": ((0.1, -0.1, -0.3), (15.0, -10.0, 30.0)),
    "corner": ((0.1, 0.1, -0.2), (-20.0, 10.0, 0.0)),
}


def projected(sim):
    T_co = sim.T_wc.actInv(sim.target.T_wo)
    return project(transform_points(T_co, sim.target.target.points_3d))


def place(sim, name):
    tg = sim.target.target
    tr, rpy = POSES[name]
    T_oc = offset_pose(tg, desired_pose(tg, 0.5), tr, rpy)
    sim.reset(sim.arm.inverse_kinematics(sim.target.T_wo * T_oc))


@pytest.fixture(scope="module")
def dots_640():
    tm = TargetModel(PointsTarget(QUADRILATERAL, dot_radius=0.01), T_WO_DEFAULT)
    sim = make_eye_in_hand(UR5, CameraModel(640, 480), tm, order=3)
    yield sim
    sim.close()


@pytest.mark.parametrize("pose", list(POSES))
def test_dot_centroids_are_the_projected_centres(dots_640, pose):
    sim = dots_640
    place(sim, pose)
    uv = sim.intrinsics.to_pixels(projected(sim))
    det = sim.detect(sim.render(), noisy=False)
    err = np.linalg.norm(det.uv[:, None] - uv[None], axis=2).min(0)
    assert err.max() < 0.25, err
    if pose == "corner":  # the check really covers the image's edge region
        assert np.max(np.abs(uv - [319.5, 239.5]) / [320, 240]) > 0.8


@pytest.mark.parametrize("pose", list(POSES))
def test_region_moments_match_the_projected_polygon(pose):
    tm = TargetModel(RegionTarget(REGION), T_WO_DEFAULT, plate_margin=0.6)  # plate all around
    sim = make_eye_in_hand(UR5, CameraModel(640, 480), tm, order=3)
    try:
        place(sim, pose)
        m = sim.detect(sim.render()).moments
        exact = polygon_moments(projected(sim), 3)
        mu, mu_ex = central_moments(m), central_moments(exact)
        g, g_ex = m.m[[1, 0], [0, 1]] / m.m[0, 0], exact.m[[1, 0], [0, 1]] / exact.m[0, 0]
        size = mu_ex[2, 0] + mu_ex[0, 2]
        assert abs(m.m[0, 0] / exact.m[0, 0] - 1) < 0.01
        assert np.all(np.abs(g - g_ex) < 0.01 * np.sqrt(exact.m[0, 0]))
        for p, q in ((2, 0), (1, 1), (0, 2)):
            assert abs(mu[p, q] - mu_ex[p, q]) < 0.01 * size
    finally:
        sim.close()


def test_closed_loop_converges_from_er2_within_joint_limits():
    tm = TargetModel(PointsTarget(QUADRILATERAL), T_WO_DEFAULT)
    features = make_feature_set("legendre")
    sim = make_eye_in_hand(UR5, CameraModel(640, 480), tm, features.moment_order())
    try:
        Ts = desired_pose(tm.target, 0.5)
        T0 = offset_pose(tm.target, Ts, [0.1, -0.1, -0.3], [15.0, -10.0, 30.0])
        tr = simulate_arm(
            features, sim, Ts, T0, ServoLaw(gain=0.5), RunConfig(dt=1 / 30, max_iterations=1500)
        )
    finally:
        sim.close()
    assert tr.status == "converged", tr.message
    assert tr.translation_error[-1] < 1e-3 and tr.rotation_error[-1] < 0.1
    q = tr.extra["q"]
    assert np.all(q >= sim.arm.lower) and np.all(q <= sim.arm.upper)
    assert tr.translation_error[0] > 0.3  # it really started far away


def test_kinematic_mode_and_target_lost_at_320():
    tm = TargetModel(PointsTarget(QUADRILATERAL), T_WO_DEFAULT)
    features = make_feature_set("legendre")
    sim = make_eye_in_hand(
        UR5, CameraModel(320, 240), tm, features.moment_order(), mode="kinematic"
    )
    try:
        Ts = desired_pose(tm.target, 0.5)
        T0 = offset_pose(tm.target, Ts, [0.0, 0.0, -0.3])
        tr = simulate_arm(features, sim, Ts, T0, config=RunConfig(dt=1 / 30, max_iterations=800))
        assert tr.status == "converged", tr.message
        assert tr.translation_error[-1] < 3e-3  # 320x240: coarser pixels, coarser final pose
        # Looking away: the dots leave the image and the run says so instead of crashing.
        away = Ts * pin.SE3(pin.rpy.rpyToMatrix(0.0, np.radians(50), 0.0), np.zeros(3))
        lost = simulate_arm(features, sim, Ts, away, config=RunConfig(dt=1 / 30))
        assert lost.status == "target_lost" and "dots" in lost.message
    finally:
        sim.close()
