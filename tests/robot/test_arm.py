"""Arm kinematics: MuJoCo/Pinocchio consistency, J_c by finite differences, IK, limits."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from legvs.errors import UnreachableError
from legvs.robot.assets import RobotDescription, robot_description
from legvs.sim.models import T_WO_DEFAULT, CameraModel, TargetModel
from legvs.sim.scene import build_arm_scene, camera_pose
from legvs.targets import QUADRILATERAL, PointsTarget, desired_pose

HAND_EYE = pin.SE3(pin.rpy.rpyToMatrix(0.05, -0.1, 0.2), np.array([0.01, 0.05, 0.03]))


PANDA = RobotDescription("panda", "panda_description/urdf/panda.urdf", "panda_hand_tcp")


def make_world(desc):
    tm = TargetModel(PointsTarget(QUADRILATERAL), T_WO_DEFAULT)
    scene, arm = build_arm_scene(desc, CameraModel(320, 240, 75.0, HAND_EYE), tm)
    return scene, arm, tm


@pytest.fixture(scope="module")
def world():
    return make_world(robot_description("ur5"))


@pytest.mark.parametrize("desc", [robot_description("ur5"), PANDA], ids=["ur5", "panda"])
def test_mujoco_camera_equals_pinocchio_camera(desc):
    scene, arm, _ = make_world(desc)
    data = mujoco.MjData(scene.model)
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(50):
        q = rng.uniform(arm.lower, arm.upper)
        data.qpos[scene.qpos_adr] = q
        mujoco.mj_kinematics(scene.model, data)
        mujoco.mj_camlight(scene.model, data)
        diff = camera_pose(scene, data).homogeneous - arm.camera_pose(q).homogeneous
        worst = max(worst, float(np.abs(diff).max()))
    assert worst < 1e-9


def test_camera_jacobian_matches_finite_differences(world):
    _, arm, _ = world
    rng = np.random.default_rng(1)
    h = 1e-6
    for _ in range(5):
        q = rng.uniform(-2.5, 2.5, arm.model.nq)
        J = arm.camera_jacobian(q)
        T0 = arm.camera_pose(q)
        for j in range(arm.model.nq):
            dq = np.zeros(arm.model.nq)
            dq[j] = h
            col = (
                pin.log6(T0.actInv(arm.camera_pose(q + dq))).vector
                - pin.log6(T0.actInv(arm.camera_pose(q - dq))).vector
            ) / (2 * h)
            assert np.allclose(J[:, j], col, atol=1e-7)


def test_inverse_kinematics_round_trip_and_unreachable(world):
    _, arm, tm = world
    T = tm.T_wo * desired_pose(tm.target, 0.5)
    q = arm.inverse_kinematics(T)
    assert arm.within_limits(q)
    assert np.allclose(arm.camera_pose(q).homogeneous, T.homogeneous, atol=1e-9)
    far = pin.SE3(T.rotation, T.translation + np.array([3.0, 0.0, 0.0]))
    with pytest.raises(UnreachableError, match="reach"):
        arm.inverse_kinematics(far)


def test_joint_velocities_realize_the_twist_and_respect_limits(world):
    _, arm, tm = world
    q = arm.inverse_kinematics(tm.T_wo * desired_pose(tm.target, 0.5))
    v = np.array([0.02, -0.01, 0.03, 0.05, -0.02, 0.1])
    cmd = arm.joint_velocities(q, v, 0.01)
    assert cmd.scale == 1.0 and not cmd.frozen.any()
    assert np.allclose(arm.camera_jacobian(q) @ cmd.q_dot, v, atol=1e-5)
    # A twist far too fast: scaled down, direction kept.
    fast = arm.joint_velocities(q, 100 * v, 0.01)
    assert fast.scale < 1.0
    assert np.all(np.abs(fast.q_dot) <= arm.velocity_limit + 1e-12)
    assert np.allclose(fast.q_dot / fast.scale, 100 * cmd.q_dot, rtol=1e-6)
    # A joint at its upper limit moving up is frozen; the others still move.
    q_lim = q.copy()
    j = int(np.argmax(np.abs(cmd.q_dot)))
    q_lim[j] = arm.upper[j] if cmd.q_dot[j] > 0 else arm.lower[j]
    stop = arm.joint_velocities(q_lim, v, 0.01)
    assert stop.frozen[j] and stop.q_dot[j] == 0.0 and np.abs(stop.q_dot).max() > 0


def test_another_arm_moves_only_its_tool_chain():
    scene, arm, tm = make_world(PANDA)
    assert arm.model.nq == 7  # the two finger joints are locked
    assert scene.model.njnt == 7 and scene.model.nu == 7
    q = arm.inverse_kinematics(tm.T_wo * desired_pose(tm.target, 0.5))  # generic seeds
    assert arm.within_limits(q)


@pytest.mark.parametrize("name", sorted(__import__("legvs.robot.assets").robot.assets.ROBOTS))
def test_every_named_arm_reaches_er2_from_its_home(name):
    """Each arm by name: its home within the limits, ER2's goal and start reachable inside
    them with the default hand-eye transform, the camera then facing the target."""
    from pathlib import Path

    from legvs.runs import build
    from legvs.scenario import spec

    er2 = str(Path(__file__).parents[2] / "scenarios" / "er2.yaml")
    prep = build.prepare(spec.load(er2, [f"robot.name={name}"]), er2)
    from legvs.robot.arm import Arm
    from legvs.sim.models import HAND_EYE_DEFAULT
    from legvs.sim.scene import mount_pose

    arm = Arm(robot_description(name), HAND_EYE_DEFAULT, mount_pose())
    assert arm.within_limits(arm.q_home)
    assert arm.within_limits(prep.plan.goal) and arm.within_limits(prep.plan.start)
    T_goal = arm.camera_pose(prep.plan.goal)  # the camera at ER2's goal looks at the plate
    z_c = T_goal.rotation[:, 2]
    assert z_c @ T_WO_DEFAULT.rotation[:, 2] > 0.99
