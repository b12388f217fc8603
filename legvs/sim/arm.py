"""Planning an eye-in-hand run: the arm's inverse kinematics, solved once, before anything runs.

:meth:`ArmPlan.settings_of` reads the arm from a scenario; :meth:`ArmPlan.resolve` checks
that the desired and start camera poses are reachable inside the joint limits (or that a
start configuration is valid) and returns an :class:`ArmPlan` whose placements are joint
configurations. Only :meth:`ArmPlan.build` loads MuJoCo.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.errors import InputError, UnreachableError
from legvs.robot.arm import Arm
from legvs.robot.assets import RobotDescription, robot_description
from legvs.sim.base import BackendPlan
from legvs.sim.models import MODES, ArmDynamics, World


@dataclass(frozen=True)
class ArmSettings:
    """How the arm is modelled and simulated.

    Attributes:
        robot: The arm's description (example-robot-data URDF and tool frame).
        dynamics: Joint and actuator settings.
        mode: ``dynamic`` (actuated physics) or ``kinematic`` (``q`` integrated exactly).
        threshold: Grey level (or ``"otsu"``) below which a pixel is ink.
        centroid: Dot centroids ``weighted`` or ``binary``
            (:class:`legvs.vision.segment.VisionConfig`).
        roi: Track a dense target in a region of interest of each frame
            (:meth:`legvs.sim.mujoco.EyeInHand.observe`).
    """

    robot: RobotDescription
    dynamics: ArmDynamics = field(default_factory=ArmDynamics)
    mode: str = "dynamic"
    threshold: float | str = 128.0
    centroid: str = "weighted"
    roi: bool = False

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise InputError(f"robot.mode: expected one of {list(MODES)}, got {self.mode!r}")


@dataclass(frozen=True)
class ArmPlan(BackendPlan):
    """An eye-in-hand run: goal and start are joint configurations [rad].

    Attributes:
        world: Camera, target (and its pose in the world), noise.
        settings: The arm.
        lower, upper: The arm's joint limits [rad].
    """

    renders: ClassVar[bool] = True
    joint_starts: ClassVar[bool] = True

    settings: ArmSettings
    lower: np.ndarray
    upper: np.ndarray

    @property
    def joint_limits(self) -> tuple[np.ndarray, np.ndarray]:
        return self.lower, self.upper

    @classmethod
    def settings_of(cls, scenario: Any) -> ArmSettings:
        """The arm of a scenario: ``robot`` (a named arm, or any example-robot-data URDF
        and its tool frame; ``q_home``, the joints' and actuators' settings, the mode) and
        how its frames are measured (``vision``)."""
        r, v = scenario.robot, scenario.vision
        robot = robot_description(r.name)
        if r.urdf is not None:  # any other example-robot-data arm: its own chain, gains by rule
            robot = RobotDescription("custom", r.urdf, r.tool_frame or "", None, None)
        if r.q_home is not None:
            robot = dataclasses.replace(robot, q_home=r.q_home)
        dynamics = ArmDynamics(
            r.armature, r.damping, r.gravity_compensation, r.kv_scale, r.timestep
        )
        return ArmSettings(robot, dynamics, r.mode, v.threshold, v.centroid, v.roi)

    def build(self, order: int):  # -> legvs.sim.mujoco.EyeInHand (imports MuJoCo)
        from legvs.sim.mujoco import make_eye_in_hand
        from legvs.vision.segment import VisionConfig

        w, s = self.world, self.settings
        vision = VisionConfig(
            threshold=s.threshold,
            centroid=s.centroid,
            frame_noise=w.noise.frame_sigma,
            centroid_noise_px=w.noise.pixel_sigma,
            lighting=w.noise.lighting,
        )
        return make_eye_in_hand(
            s.robot, w.camera, w.target, order, s.dynamics, vision, s.mode, w.noise.seed, s.roi
        )

    @classmethod
    def resolve(
        cls,
        world: World,
        T_oc_star: pin.SE3,
        start: pin.SE3 | npt.ArrayLike,
        settings: ArmSettings,
    ) -> ArmPlan:
        """Solve the inverse kinematics of the desired and start poses once.

        Args:
            world: Camera (with its hand-eye transform), target and its pose, noise.
            T_oc_star: Desired camera pose in the target frame.
            start: Start camera pose in the target frame, or ``(nq,)`` joint angles [rad].
            settings: The arm.

        Raises:
            UnreachableError: ``desired.pose: ...`` or ``start.pose: ...``.
            InputError: ``start.joints: ...`` for a configuration of the wrong size or out
                of the limits; the arm's own errors (``robot.tool_frame``, ``robot.q_home``).
        """
        from legvs.sim.scene import mount_pose

        arm = Arm(settings.robot, world.camera.T_tool_c, mount_pose())
        T_wo = world.target.T_wo
        try:
            q_star = arm.inverse_kinematics(T_wo * T_oc_star)
        except UnreachableError as exc:
            raise UnreachableError(f"desired.{exc}") from None
        if isinstance(start, pin.SE3):
            try:
                q0 = arm.inverse_kinematics(T_wo * start, seeds=[q_star, arm.q_home])
            except UnreachableError as exc:
                raise UnreachableError(f"start.{exc}") from None
        else:
            q0 = np.asarray(start, dtype=float)
            if q0.shape != (arm.model.nq,) or not arm.within_limits(q0):
                raise InputError(
                    f"start.joints: expected {arm.model.nq} angles inside the joint limits, "
                    f"got {q0.tolist()}"
                )
        return cls(q_star, q0, world, settings, arm.lower.copy(), arm.upper.copy())
