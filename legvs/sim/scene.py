"""The MuJoCo eye-in-hand scene: ``models/scene.xml`` + the URDF arm + camera + target.

Built with MuJoCo's model-editing API (:class:`mujoco.MjSpec`):

1. ``models/scene.xml`` (floor, lights, pedestal, ``robot_mount`` site, fast visuals);
2. the arm compiled from example-robot-data's URDF (:func:`legvs.robot.assets.urdf_for_mujoco`),
   attached at ``robot_mount``, with armature, damping, gravity compensation and one
   velocity actuator per joint set explicitly (:class:`ArmDynamics`);
3. ``models/camera.xml`` attached to the tool frame through the hand-eye transform, its
   MuJoCo frame turned by :data:`legvs.camera.intrinsics.R_MUJOCO_VISION` so that the vision
   frame is ``T_tool_c``;
4. the target (:class:`~legvs.sim.models.TargetModel`): a white plate, on which the
   target's kind draws itself (:meth:`legvs.targets.Target.add_to_scene`).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import pinocchio as pin

from legvs.camera.intrinsics import R_MUJOCO_VISION
from legvs.core.mj import mujoco
from legvs.errors import InputError
from legvs.robot.arm import Arm
from legvs.robot.assets import RobotDescription, urdf_for_mujoco
from legvs.sim.models import ArmDynamics, CameraModel, TargetModel


def _models_dir() -> Path:
    """``models/`` of the source tree (editable install), else the installed data files."""
    source = Path(__file__).resolve().parents[2] / "models"
    if (source / "scene.xml").is_file():
        return source
    return Path(sys.prefix) / "share" / "legvs" / "models"


#: Folder of the MJCF files shipped with legvs.
MODELS_DIR = _models_dir()

#: Half-thickness of the ink (dots, polygon) [m]: its top face is the plane z_o = 0.
INK_HALF_THICKNESS = 1e-4

ROBOT_PREFIX = "robot/"
CAMERA_NAME = "camera/eye"


def scene_file() -> Path:
    """``models/scene.xml`` (source tree, or ``<prefix>/share/legvs/models`` from a wheel)."""
    path = MODELS_DIR / "scene.xml"
    if not path.is_file():
        raise InputError(
            f"models: expected the scene at {path}, got no file (reinstall legvs: "
            "pip install -e . from its source tree, or pip install .)"
        )
    return path


def _quat_wxyz(R: np.ndarray) -> list[float]:
    q = pin.Quaternion(np.asarray(R, dtype=float))
    return [q.w, q.x, q.y, q.z]


@dataclass(frozen=True)
class Scene:
    """A compiled scene and the names and addresses the simulation needs.

    Attributes:
        model: The compiled MuJoCo model.
        joint_names: The arm's joints in the robot description's order (unprefixed).
        qpos_adr, dof_adr: Their addresses in ``qpos`` and ``qvel``.
        actuator_ids: Velocity actuator of each joint.
        camera_id: Id of the eye-in-hand camera.
        T_w_base: Pose of the robot's root (the mount site) in the world.
    """

    model: mujoco.MjModel
    joint_names: tuple[str, ...]
    qpos_adr: np.ndarray
    dof_adr: np.ndarray
    actuator_ids: np.ndarray
    camera_id: int
    T_w_base: pin.SE3


def _add_target(spec: mujoco.MjSpec, tm: TargetModel) -> None:
    """The target body: plate below ``z_o = 0`` (``z_o`` points into it), ink on top."""
    h = INK_HALF_THICKNESS
    body = spec.worldbody.add_body(
        name="target", pos=tm.T_wo.translation.tolist(), quat=_quat_wxyz(tm.T_wo.rotation)
    )
    lo, hi = tm.target.extent()
    lo, hi = lo - tm.plate_margin, hi + tm.plate_margin
    centre, half = (lo + hi) / 2, (hi - lo) / 2
    t = tm.plate_thickness / 2
    body.add_geom(
        name="plate",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        material="plate",
        pos=[centre[0], centre[1], h + t],
        size=[half[0], half[1], t],
        contype=0,
        conaffinity=0,
    )
    tm.target.add_to_scene(spec, body, h)


def target_scene(
    target: TargetModel,
    add_target: Callable[[mujoco.MjSpec, TargetModel], None] | None = None,
) -> mujoco.MjSpec:
    """The scene without an arm: ``models/scene.xml`` (lights, floor, pedestal) and one target.

    For rendering a target from any pose (a world camera added by the caller).

    Args:
        target: The target and its pose ``T_wo``.
        add_target: Builds the target's body in the spec (default: the white plate on which
            the target's kind draws itself, as in the eye-in-hand scene).

    Returns:
        The uncompiled :class:`mujoco.MjSpec`.
    """
    spec = mujoco.MjSpec.from_file(str(scene_file()))
    (add_target or _add_target)(spec, target)
    return spec


def build_scene(
    robot: RobotDescription,
    camera: CameraModel,
    target: TargetModel,
    dynamics: ArmDynamics,
    joint_names: tuple[str, ...],
    kv: np.ndarray,
    effort_limits: np.ndarray,
    velocity_limits: np.ndarray,
) -> Scene:
    """Compile the complete scene.

    Args:
        robot: The arm's description.
        camera: Camera and hand-eye transform.
        target: The target and its pose.
        dynamics: Joint and actuator settings.
        joint_names: The joints that move (the tool's chain, as in :class:`legvs.robot.arm.Arm`);
            the URDF's other joints are removed, welding their bodies.
        kv: Velocity-servo gain of each [N m s/rad].
        effort_limits, velocity_limits: Per joint, from the URDF (actuator force and control
            ranges) [N m], [rad/s].
    """
    spec = mujoco.MjSpec.from_file(str(scene_file()))
    spec.option.timestep = dynamics.timestep
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT  # nothing collides here
    spec.visual.global_.offwidth = max(camera.width * camera.supersample, 640)
    spec.visual.global_.offheight = max(camera.height * camera.supersample, 480)

    arm = mujoco.MjSpec.from_string(urdf_for_mujoco(robot.urdf_path))
    for j in list(arm.joints):
        if j.name not in joint_names:
            arm.delete(j)  # locked (e.g. gripper fingers): weld the body to its parent
    for j in arm.joints:
        j.armature = dynamics.armature
        j.damping = [dynamics.damping, 0.0, 0.0]  # linear term only
    for b in arm.bodies:
        b.gravcomp = 1.0 if dynamics.gravity_compensation else 0.0
    for g in arm.geoms:
        g.rgba = [0.72, 0.75, 0.8, 1.0]  # light, so the arm never passes the dark threshold
        g.contype = g.conaffinity = 0
    spec.site("robot_mount").attach_body(arm.worldbody.first_body(), ROBOT_PREFIX, "")

    cam = mujoco.MjSpec.from_file(str(MODELS_DIR / "camera.xml"))
    cam.camera("eye").fovy = camera.fovy_deg
    for b in cam.bodies:  # the camera's weight is the arm's payload: compensate it too
        b.gravcomp = 1.0 if dynamics.gravity_compensation else 0.0
    T_tool_mj = camera.T_tool_c * pin.SE3(R_MUJOCO_VISION, np.zeros(3))
    mount = spec.body(ROBOT_PREFIX + robot.tool_frame).add_frame(
        pos=T_tool_mj.translation.tolist(), quat=_quat_wxyz(T_tool_mj.rotation)
    )
    mount.attach_body(cam.body("camera_mount"), "camera/", "")

    _add_target(spec, target)

    for k, name in enumerate(joint_names):
        act = spec.add_actuator(
            name=f"v_{name}", target=ROBOT_PREFIX + name, trntype=mujoco.mjtTrn.mjTRN_JOINT
        )
        act.set_to_velocity(kv=float(kv[k]) * dynamics.kv_scale)
        act.ctrlrange = [-velocity_limits[k], velocity_limits[k]]
        act.ctrllimited = True
        act.forcerange = [-effort_limits[k], effort_limits[k]]
        act.forcelimited = True

    model = spec.compile()
    ids = [model.joint(ROBOT_PREFIX + n).id for n in joint_names]
    site = model.site("robot_mount")
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    T_w_base = pin.SE3(data.site_xmat[site.id].reshape(3, 3).copy(), data.site_xpos[site.id].copy())
    return Scene(
        model=model,
        joint_names=joint_names,
        qpos_adr=np.array([model.jnt_qposadr[i] for i in ids]),
        dof_adr=np.array([model.jnt_dofadr[i] for i in ids]),
        actuator_ids=np.array([model.actuator(f"v_{n}").id for n in joint_names]),
        camera_id=model.camera(CAMERA_NAME).id,
        T_w_base=T_w_base,
    )


def build_arm_scene(
    robot: RobotDescription,
    camera: CameraModel,
    target: TargetModel,
    dynamics: ArmDynamics | None = None,
) -> tuple[Scene, Arm]:
    """The compiled scene and the matching Pinocchio arm (its base at the scene's mount)."""
    arm = Arm(robot, camera.T_tool_c)
    scene = build_scene(
        robot,
        camera,
        target,
        dynamics or ArmDynamics(),
        arm.joint_names,
        arm.kv,
        arm.model.effortLimit.copy(),
        arm.model.velocityLimit.copy(),
    )
    arm.T_w_base = scene.T_w_base
    return scene, arm


def camera_pose(scene: Scene, data: mujoco.MjData) -> pin.SE3:
    """``T_wc``: the eye-in-hand camera's vision frame in the world, from MuJoCo's state."""
    i = scene.camera_id
    R_w_mj = data.cam_xmat[i].reshape(3, 3)
    return pin.SE3(R_w_mj @ R_MUJOCO_VISION, data.cam_xpos[i].copy())


@lru_cache(maxsize=1)
def mount_pose() -> pin.SE3:
    """Pose of ``models/scene.xml``'s ``robot_mount`` site: the robot's base in the world."""
    model = mujoco.MjSpec.from_file(str(scene_file())).compile()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    i = model.site("robot_mount").id
    return pin.SE3(data.site_xmat[i].reshape(3, 3).copy(), data.site_xpos[i].copy())
